# sjobo_converged: SJOBO dry sand (Laine & Sandvik 2001) calibrated for the mesh-converged
# model. The standard packing (80 grains; h = L/24 for a single build) on the nodal-pressure
# tet stabilized by 0.05 with the edge-to-edge contact pass (the element that reaches the
# tables' 2820 kg/m^3), grain friction mu 0.2, and sigma_y and beta calibrated at L/24 against
# SJOBO's five loading points over r = P_inf / P_L24, the loading's mesh correction measured
# at L/24, L/40 and L/48: so it is the *converged* loading (h -> 0) that is calibrated.
# A build at L/24 lies above SJOBO by 1/r (README, "Mesh convergence"); the table to use is
#   porous-eos study mesh --preset sjobo_converged --elements-per-box ... --converged sand.h5
# Provenance (command, objective, every evaluation, date, commit):
# validation/results/calibration_converged/calib_np05_edges_mu0.2.yaml.
base: standard
fem:
  element: tet4_nodal_pressure
  nodal_pressure_stabilization: 0.05
contact:
  friction: 0.2
  edge_to_edge: true
material:
  yield_stress: 48688100.0   # Pa, calibrated (see above)
  hardening: 988395000.0     # Pa, calibrated (see above)
simulation:
  # peaks at SJOBO's measured sound-speed densities (1745.6, 2086.3, 2146.8, 2300 kg/m^3
  # relative to the solid: x 2650 / 2641), one between them and two above them for the table
  rho_max: [1751.6, 1950.0, 2093.4, 2154.1, 2307.8, 2607.0, 2820.0]
