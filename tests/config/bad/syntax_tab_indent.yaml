# expect: 4:1: syntax error: tab in indentation (YAML indents with spaces only)
version: 1
station:
	low_board_height_mm: 0
