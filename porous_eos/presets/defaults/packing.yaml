# Stage 1 defaults: random periodic sphere packing (paper section 2.1, 3.4). SI units.
packing:
  grains: 80               # the paper's ensemble
  seed: 1
  grading:
    kind: equal            # equal | lognormal | sieve
    d50: 5.0e-4            # m, D50 by mass: the diameter (equal), the mass median (lognormal);
                           #   a sieve grading takes its D50 from its own curve
    sigma_g: 1.5           # -, lognormal only: geometric standard deviation of the diameter
    sieve_diameters: []    # m, sieve only: sieve sizes, ascending
    sieve_passing: []      # -, sieve only: mass fraction passing each sieve, 0..1
  target_fraction: null    # null = grow to jamming (phi_J ~ 0.64 for equal spheres); above the
                           #   jammed fraction, grains are inserted (paper Fig. 9)
  growth_rate: 0.02        # -, d<d>/dt over the thermal speed; equal spheres jam at phi ~ 0.637
                           #   (80 grains) to 0.640 (640) at 0.02, ~0.63 at 0.05
  jam_pressure: 1.0e+6     # -, reduced pressure PV/(NkT) that counts as jammed (phi within ~1e-5)
  max_events_per_grain: 2000000
  hardcore_fraction: 0.05  # -, Matern hard-core start
  insertion:
    min_diameter_ratio: 0.1   # keep an inserted sphere if d >= 0.1 d_max
    max_attempts: 20000       # failed attempts in a row before the space counts as full
