# The bar's hottest part clips (exposure gain 1.5: the sensor saturates after the blur).
version: 1
synthetic:
  left_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  right_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  sensor: {exposure_gain_coefficient: 1.5}
  timing: {frame_count: 6}
