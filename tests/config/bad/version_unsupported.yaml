# expect: 2:10: version: '2' is outside [1, 1]
version: 2
