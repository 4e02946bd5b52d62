# expect: 1:1: the file is empty; a config needs at least 'version: 1'
