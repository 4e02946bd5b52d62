# expect: 5:18: synthetic.bar.diameter_mm: expected a number, got a mapping
version: 1
synthetic:
  bar:
    diameter_mm: {value: 190}
