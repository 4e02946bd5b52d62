# expect: 5:5: synthetic.bar.diameter_mm: missing value
version: 1
synthetic:
  bar:
    diameter_mm:
    height_mm: 300
