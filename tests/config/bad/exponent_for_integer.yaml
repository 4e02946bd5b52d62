# expect: 5:27: synthetic.calibration_shots.intrinsic_view_count: expected an integer, got '1e1'
version: 1
synthetic:
  calibration_shots:
    intrinsic_view_count: 1e1
