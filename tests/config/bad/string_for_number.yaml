# expect: 5:18: synthetic.bar.diameter_mm: expected a number, got 'abc'
version: 1
synthetic:
  bar:
    diameter_mm: abc
