# expect: 4:17: pairing.tolerance_ms: '-5' is outside [0, 10000]
version: 1
pairing:
  tolerance_ms: -5
