# Stage 1 defaults: random periodic sphere packing (paper section 2.1, 3.4). SI units.
packing:
  grains: 80               # the paper's ensemble
  seed: 1
  grading:
    kind: equal            # equal | lognormal | sieve
    d50: 5.0e-4            # m, median diameter: 0.5 mm sand
    sigma_g: 1.5           # -, lognormal only
    sieve_diameters: []    # m, sieve only
    sieve_passing: []      # -, sieve only
  target_fraction: null    # null = grow to jamming (phi_J ~ 0.64 for equal spheres)
  growth_rate: 0.02        # -, d<d>/dt / v_thermal; 0.3..0.001 gives phi_J 0.634..0.65
  jam_pressure: 1.0e+6     # -, reduced pressure PV/(NkT) that counts as jammed
  max_events_per_grain: 2000000
  hardcore_fraction: 0.05  # -, Matern hard-core start
  insertion:
    min_diameter_ratio: 0.1   # keep an inserted sphere if d >= 0.1 d_max
    max_attempts: 20000
