# Defaults of the 'contact' section (SI units). Every key of config.py's ContactConfig has its default here.
contact:
  # 40x LS-DYNA's default SLSFAC 0.1. The penalty's own gap is a compliance in series with every
  # grain: beyond pore closure it is what keeps c below sqrt(K/rho) (validation/results/contact/);
  # at 0.1 two spheres press with half the Hertz force (tests/test_contact_solver.py)
  penalty_scale: 4.0
  # Smooth grains. A rough grain's asperities are a compliance in series with the grain: per
  # unit area of contact, a traction t closes them by t / interface_stiffness (Pa/m); it is a
  # property of the surface, so it does not change with h as the penalty does
  interface_stiffness: 0.0
  # The layer's largest closure u_max (m): with it the layer stiffens as it closes (the
  # hyperbolic joint-closure law), so that beyond pore closure the grains meet as solids.
  # 0 = a linear layer, which never closes
  interface_closure: 0.0
  max_omega_dt: 1.4         # lets the stiffer springs act (at 0.8 the cap binds); needs
                            #   fem.time_step_safety <= 1/sqrt(1 + 1.4^2/4) = 0.819
  friction: 0.0             # frictionless by default
  friction_law: spring      # Coulomb with an elastic stick spring (holds at rest)
  friction_stiffness: 1.0   # stick spring / normal penalty: as stiff as the penalty allows
  friction_velocity: 1.0e-3 # m/s, regularisation of the velocity law
  penetration_limit: 0.5    # deepest penetration still in contact, times h
  search_margin: 0.3        # broad-phase margin, times h
  edge_to_edge: false        # edge-to-edge pass off: the presets' calibrations were made without it
  edge_penetration_limit: 0.1  # deepest edge crossing pushed apart, times h (crossings stay ~0.002 h)
