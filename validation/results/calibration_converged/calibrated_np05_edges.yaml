material:
  name: quartz
  density: 2650.0
  bulk_modulus: 37700000000.0
  shear_modulus: 46900000000.0
  yield_stress: 35871100.0
  hardening: 1101970000.0
contact:
  friction: 0.2
  edge_to_edge: true
fem:
  element: tet4_nodal_pressure
  nodal_pressure_stabilization: 0.05
