# expect: 2:1: version: required key is missing
station:
  low_board_height_mm: 0
