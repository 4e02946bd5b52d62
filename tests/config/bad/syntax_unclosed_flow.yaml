# expect: 4:1: syntax error: end of sequence flow not found
version: 1
station: [1, 2
