# expect: 5:21: synthetic.sensor.gamma_exponent: '0.5' is outside [1, 3]
version: 1
synthetic:
  sensor:
    gamma_exponent: 0.5
