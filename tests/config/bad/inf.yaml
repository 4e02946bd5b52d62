# expect: 5:18: synthetic.bar.diameter_mm: '.inf' is not a finite number
version: 1
synthetic:
  bar:
    diameter_mm: .inf
