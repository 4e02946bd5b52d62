# expect: 5:5: cameras.right.width_px: width_px and height_px must both be 0 (take from the images) or both set
version: 1
cameras:
  right:
    width_px: 1920
