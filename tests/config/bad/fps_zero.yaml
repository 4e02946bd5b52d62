# expect: 5:13: synthetic.timing.fps_hz: '0' is outside (0, 1000]
version: 1
synthetic:
  timing:
    fps_hz: 0
