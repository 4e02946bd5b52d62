# expect: 5:18: synthetic.bar.diameter_mm: expected a number, got the string '190'
version: 1
synthetic:
  bar:
    diameter_mm: "190"
