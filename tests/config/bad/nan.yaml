# expect: 5:13: synthetic.timing.fps_hz: '.nan' is not a finite number
version: 1
synthetic:
  timing:
    fps_hz: .nan
