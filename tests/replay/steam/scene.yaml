# Three steam clouds per frame hide parts of the edges in one camera and not the other.
version: 1
synthetic:
  left_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  right_camera: {width_px: 1014, height_px: 570, focal_px: 750}
  steam: {blob_count: 3}
  timing: {frame_count: 6}
