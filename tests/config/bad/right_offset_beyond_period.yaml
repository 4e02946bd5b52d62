# expect: 6:5: synthetic.timing.right_offset_ms: |right_offset_ms| must be less than one frame period (1000 / fps_hz = 10 ms)
version: 1
synthetic:
  timing:
    fps_hz: 100
    right_offset_ms: -12
