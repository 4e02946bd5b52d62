# expect: 6:1: station: duplicate key (first set at line 3, column 1)
version: 1
station:
  low_board_height_mm: 0
logging: {level: info}
station:
  high_board_height_mm: 600
