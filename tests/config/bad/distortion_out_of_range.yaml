# expect: 6:11: cameras.left.intrinsics.k1: '3' is outside [-2, 2]
version: 1
cameras:
  left:
    intrinsics: {fx_px: 2000, fy_px: 2000, cx_px: 1352, cy_px: 760,
      k1: 3}
