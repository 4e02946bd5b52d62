# expect: 4:3: measurement.max_radius_sensitivity_coefficient: unknown key; retired: the pair's diameter uncertainty decides now, measurement.max_diameter_sigma_mm (docs/accuracy.md, "Uncertainty"); remove the key
version: 1
measurement:
  max_radius_sensitivity_coefficient: 5
