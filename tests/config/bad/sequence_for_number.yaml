# expect: 5:13: synthetic.timing.fps_hz: expected a number, got a sequence
version: 1
synthetic:
  timing:
    fps_hz: [30, 60]
