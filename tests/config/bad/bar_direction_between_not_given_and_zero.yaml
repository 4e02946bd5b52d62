# expect: 4:3: station.bar_direction_deg: a direction is from 0 to 180 degrees (-0.5 given; -1 = not given)
version: 1
station:
  bar_direction_deg: -0.5
