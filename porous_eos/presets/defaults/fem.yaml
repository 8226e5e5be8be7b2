# Stage 3a defaults: explicit FEM of the grains (paper sections 2.2-2.4). SI units.
fem:
  element: tet4                   # tet4 | tet4_nodal_pressure (Bonet & Burton, ELFORM 13)
  nodal_pressure_stabilization: 0.0  # -, element's own pressure weight (tet4_nodal_pressure)
  time_step_safety: 0.8           # -, of the proven stable step l/c; with the contact's cap
                                  #   (contact.max_omega_dt 1.4) at most 0.819
  min_time_step_ratio: 0.01       # -, a step below 1 % of the first step stops the run
  bulk_viscosity_linear: 0.06     # -, Q1 (LS-DYNA default)
  bulk_viscosity_quadratic: 1.5   # -, Q2 (LS-DYNA default)
  mass_scaling: 0.0               # -, selective mass scaling target (fraction of the median step)
  output_steps: 100               # steps between history rows
  threads: 0                      # 0 = numba's thread count
  max_energy_error: 0.1           # -, an energy-balance error above 10 % stops the run
