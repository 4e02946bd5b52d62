# expect: 5:5: synthetic.right_camera.principal_offset_y_px: principal point outside the image (offset beyond height_px / 2 = 760)
version: 1
synthetic:
  right_camera:
    principal_offset_y_px: 800
