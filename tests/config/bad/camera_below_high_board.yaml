# expect: 7:5: synthetic.left_camera.position_z_mm: the camera (5000 mm) must be above the high board (station.high_board_height_mm 6000 mm)
version: 1
station:
  high_board_height_mm: 6000
synthetic:
  left_camera:
    position_z_mm: 5000
