# expect: 5:13: synthetic.timing.fps_hz: expected a number, got the string '30 '
version: 1
synthetic:
  timing:
    fps_hz: |
      30
