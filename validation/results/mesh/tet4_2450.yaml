simulation:
  target_density: 2450.0
