# expect: 5:5: synthetic.floor.diameter_mm: unknown key; did you mean 'synthetic.bar.diameter_mm'?
version: 1
synthetic:
  floor:
    diameter_mm: 150
