# Defaults of the 'fit' section (SI units). Every key of config.py's FitConfig has its default here.
fit:
  loading_bins: 200
  sound_speed_drop_fraction: 0.2
  sound_speed_min_points: 4
  sound_speed_source: stairs  # or tangent: the RVE's static tangent at rest (fem/tangent.py)
  zero_pressure_fraction: 0.01
  extension_density_factor: 1.1
  knots: 10
  knot_candidates: 400
  surface_density_points: 64
  surface_rho_max_points: 48
