# 1920x1080 cameras (f 1420 px) on a baseline 45 degrees to the bar.
version: 1
synthetic:
  left_camera: {width_px: 1920, height_px: 1080, focal_px: 1420, position_x_mm: -884, position_y_mm: -884}
  right_camera: {width_px: 1920, height_px: 1080, focal_px: 1420, position_x_mm: 884, position_y_mm: 884}
  timing: {frame_count: 2}
