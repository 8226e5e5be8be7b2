fem:
  element: tet4_nodal_pressure
  nodal_pressure_stabilization: 0.05
contact:
  friction: 0.2
  edge_to_edge: true
  interface_stiffness: 2.0e14
  interface_closure: 0.5e-6
material:
  yield_stress: 48688100.0
  hardening: 988395000.0
simulation:
  rho_max: [2850.0]
  target_density: 2850.0
