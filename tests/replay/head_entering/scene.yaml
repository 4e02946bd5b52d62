# The bar's head enters at 4 m/s and reaches the measuring section after a few frames.
version: 1
synthetic:
  left_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  right_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  bar: {head_start_mm: -400, speed_mm_per_s: 4000}
  timing: {frame_count: 8}
