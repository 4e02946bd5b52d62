# expect: 5:5: cameras.left.intrinsics.fx_px: required key is missing
version: 1
cameras:
  left:
    intrinsics:
      fy_px: 2000
      cx_px: 1351.5
      cy_px: 759.5
