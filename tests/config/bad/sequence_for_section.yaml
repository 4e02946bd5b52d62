# expect: 4:3: station: expected a mapping of keys, got a sequence
version: 1
station:
  - low_board_height_mm: 0
