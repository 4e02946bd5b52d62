# expect: 2:10: version: expected an integer, got the string '1'
version: "1"
