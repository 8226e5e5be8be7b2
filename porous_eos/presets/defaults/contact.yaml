# Defaults of the 'contact' section (SI units). Every key of config.py's ContactConfig has its default here.
contact:
  # 10x LS-DYNA's default SLSFAC 0.1. Measured on a 12-grain RVE (h = L/10) loaded to 2820 kg/m^3:
  # at 0.1 the grains interpenetrate (grain volume 1.049x the box at 2820, pressure flat near
  # 550 MPa, 80 % of the wall work in the penalty); at 1.0 the pressure rises to 5.4 GPa and the
  # penalty holds 20 %. Hertz is matched within 5 % at 1.0, at 0.1 the force is 0.52 of Hertz.
  penalty_scale: 1.0
  max_omega_dt: 0.8         # covered by fem.time_step_safety <= 1/sqrt(1 + 0.8^2/4) = 0.928
  friction: 0.0             # frictionless by default
  friction_velocity: 1.0e-3 # m/s, regularisation of the Coulomb law
  penetration_limit: 0.5    # deepest penetration still in contact, times h
  search_margin: 0.3        # broad-phase margin, times h
