# expect: 3:1: synthetc: unknown key; did you mean 'synthetic'?
version: 1
synthetc:
  seed: 3
