# expect: 5:11: synthetic.floor.z_mm: '-.Inf' is not a finite number
version: 1
synthetic:
  floor:
    z_mm: -.Inf
