# The baseline along the bar (cameras at y = -1250 and +1250 mm): the geometry cannot fix the height, every pair refused.
version: 1
synthetic:
  left_camera: {width_px: 1014, height_px: 570, focal_px: 750, position_x_mm: 0, position_y_mm: -1250}
  right_camera: {width_px: 1014, height_px: 570, focal_px: 750, position_x_mm: 0, position_y_mm: 1250}
  timing: {frame_count: 4}
