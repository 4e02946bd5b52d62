# expect: 5:5: synthetic.bar.diamter_mm: unknown key; did you mean 'diameter_mm'?
version: 1
synthetic:
  bar:
    diamter_mm: 150
