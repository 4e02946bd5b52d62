# Both cameras drop a frame (drop fraction 0.25, seed 3: left 4 and right 6 are missing).
version: 1
synthetic:
  left_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  right_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  seed: 3
  timing: {frame_count: 8, drop_fraction: 0.25}
