# expect: 5:5: synthetic.bar.height_mm: the bar's underside (height_mm - diameter_mm / 2 = -250 mm) must be above the floor (synthetic.floor.z_mm -200 mm)
version: 1
synthetic:
  bar:
    height_mm: 50
    diameter_mm: 600
