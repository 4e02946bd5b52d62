# expect: 5:5: cameras.right.intrinsics.fx_px: required key is missing
version: 1
cameras:
  right:
    intrinsics:
