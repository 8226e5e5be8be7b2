simulation:
  target_density: 2450.0
  unloadings: 3
