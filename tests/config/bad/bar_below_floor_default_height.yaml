# expect: 5:5: synthetic.floor.z_mm: the bar's underside (height_mm - diameter_mm / 2 = 155 mm) must be above the floor (synthetic.floor.z_mm 200 mm)
version: 1
synthetic:
  floor:
    z_mm: 200
