# expect: 5:11: synthetic.floor.z_mm: expected a number, got the string '-200'
version: 1
synthetic:
  floor:
    z_mm: !!str -200
