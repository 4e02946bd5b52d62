# expect: 4:9: synthetic.seed: '99999999999999999999999' is outside [0, 4294967295]
version: 1
synthetic:
  seed: 99999999999999999999999
