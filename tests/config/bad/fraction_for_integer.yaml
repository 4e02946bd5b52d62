# expect: 5:18: synthetic.timing.frame_count: expected an integer, got '60.5'
version: 1
synthetic:
  timing:
    frame_count: 60.5
