# expect: 2:1: the top level must be a mapping of keys, not a scalar
hello
