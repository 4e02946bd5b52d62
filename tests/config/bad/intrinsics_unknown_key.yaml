# expect: 10:7: cameras.left.intrinsics.k4: unknown key; did you mean 'k1'?
version: 1
cameras:
  left:
    intrinsics:
      fx_px: 2000
      fy_px: 2000
      cx_px: 1351.5
      cy_px: 759.5
      k4: 0.1
