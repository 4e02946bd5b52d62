# expect: 5:5: synthetic.right_camera.position_z_mm: the camera (300 mm) must be above the bar's top (345 mm)
version: 1
synthetic:
  right_camera:
    position_z_mm: 300
