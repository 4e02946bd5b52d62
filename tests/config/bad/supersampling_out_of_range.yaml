# expect: 5:26: synthetic.sensor.supersampling_count: '64' is outside [1, 32]
version: 1
synthetic:
  sensor:
    supersampling_count: 64
