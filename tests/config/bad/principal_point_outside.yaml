# expect: 9:7: cameras.left.intrinsics.cx_px: principal point outside the image (width_px 1920)
version: 1
cameras:
  left:
    width_px: 1920
    height_px: 1080
    intrinsics:
      fx_px: 2000
      cx_px: 2000
      fy_px: 2000
      cy_px: 540
