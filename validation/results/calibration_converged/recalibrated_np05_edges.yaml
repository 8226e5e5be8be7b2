# The recalibration on the nodal-pressure tet (stabilization 0.05) with the edge-to-edge pass:
# sigma_y and beta from calib_np05_edges_mu0.2.yaml (its provenance), with that run's element,
# contact and friction. check_recalibrated/ runs this config at L/24, L/40 and L/48.
contact:
  friction: 0.2
  edge_to_edge: true
fem:
  element: tet4_nodal_pressure
  nodal_pressure_stabilization: 0.05
material:
  name: quartz
  density: 2650.0           # kg/m^3
  bulk_modulus: 37.7e+9     # Pa
  shear_modulus: 46.9e+9    # Pa
  yield_stress: 48688100.0  # Pa, calibrated
  hardening: 988395000.0    # Pa, calibrated
