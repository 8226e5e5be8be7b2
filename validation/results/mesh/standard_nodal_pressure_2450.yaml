fem:
  element: tet4_nodal_pressure
simulation:
  target_density: 2450.0
  unloadings: 3
