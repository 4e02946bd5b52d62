# expect: 6:5: synthetic.bar.diameter_mm: duplicate key (first set at line 5, column 5)
version: 1
synthetic:
  bar:
    diameter_mm: 150
    diameter_mm: 160
