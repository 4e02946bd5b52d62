# expect: 5:5: synthetic.floor.roller_width_mm: rollers wider than their pitch (roller_pitch_mm 300) would overlap
version: 1
synthetic:
  floor:
    roller_width_mm: 400
    roller_pitch_mm: 300
