# expect: 5:20: synthetic.timing.drop_fraction: '0.5' is outside [0, 0.5)
version: 1
synthetic:
  timing:
    drop_fraction: 0.5
