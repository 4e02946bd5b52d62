# expect: 4:5: synthetic: a key must be a plain name, not a sequence
version: 1
synthetic:
  ? [a, b]
  : 1
