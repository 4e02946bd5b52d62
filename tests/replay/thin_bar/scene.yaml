# A 30 mm bar (6 px wide) on the default station at 1352x760.
version: 1
synthetic:
  left_camera: {width_px: 1352, height_px: 760, focal_px: 1000}
  right_camera: {width_px: 1352, height_px: 760, focal_px: 1000}
  bar: {diameter_mm: 30}
  timing: {frame_count: 4}
