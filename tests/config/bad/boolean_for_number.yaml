# expect: 5:23: synthetic.steam.opacity_fraction: expected a number, got 'yes'
version: 1
synthetic:
  steam:
    opacity_fraction: yes
