# expect: 5:18: synthetic.bar.diameter_mm: '1e999' is outside [1, 2000]
version: 1
synthetic:
  bar:
    diameter_mm: 1e999
