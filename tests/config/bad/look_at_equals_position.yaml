# expect: 5:17: synthetic.left_camera.look_at_x_mm: the look-at point equals the position, which leaves no viewing direction
version: 1
synthetic:
  left_camera: {position_x_mm: 0, position_y_mm: 0, position_z_mm: 3000,
                look_at_x_mm: 0, look_at_y_mm: 0, look_at_z_mm: 3000}
