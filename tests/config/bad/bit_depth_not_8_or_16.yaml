# expect: 5:5: synthetic.sensor.bit_depth_bits: must be 8 or 16, not 12
version: 1
synthetic:
  sensor:
    bit_depth_bits: 12
