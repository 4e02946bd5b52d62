# expect: 4:29: measurement.board_interpolation_mode: 'affine' is not one of exact, image
version: 1
measurement:
  board_interpolation_mode: affine
