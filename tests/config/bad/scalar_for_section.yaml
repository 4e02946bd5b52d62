# expect: 4:8: synthetic.bar: expected a mapping of keys, got a scalar
version: 1
synthetic:
  bar: 190
