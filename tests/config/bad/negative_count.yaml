# expect: 5:27: synthetic.calibration_shots.intrinsic_view_count: '-3' is outside [3, 200]
version: 1
synthetic:
  calibration_shots:
    intrinsic_view_count: -3
