# The default station (cameras 2.5 m apart across the bar, 5 m up, 190 mm bar) at 1014x570.
version: 1
synthetic:
  left_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  right_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  timing: {frame_count: 6}
