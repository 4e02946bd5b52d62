# expect: 4:3: station.high_board_height_mm: the high board (500 mm) must be above the low board (station.low_board_height_mm 600 mm)
version: 1
station:
  high_board_height_mm: 500
  low_board_height_mm: 600
