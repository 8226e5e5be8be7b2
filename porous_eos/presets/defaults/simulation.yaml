# Stage 3c defaults: the compression protocol (paper sections 2.2, 3, 3.3). SI units.
simulation:
  mode: triaxial             # the paper's boundary conditions, eq. (1)
  strain_rate: 1.0e+4        # 1/s: the paper's converged "100 us^-1", read as 1/(100 us)
  start_ramp_strain: 0.16    # loading speed ramps up from rest over the time of 16 % strain at
                             #   full speed (8 % travelled): no start spike, the loose states
                             #   loaded slowest (0.002 = the paper's start)
  ramp_strain: 0.002         # speed changes between loading and unloading over 0.2 % strain
  target_density: 2820.0     # kg/m^3: the paper loads quartz sand (2650) to 2820
  rho_max: []                # empty = `unloadings` values spread from initial to target density
  unloadings: 8              # the paper's Fig. 7 family
  loading_damping: 0.0       # local damping while loading (0 = none, as the paper)
  checkpoint_seconds: 60.0
  snapshots: []
  unloading:
    method: quasi_static     # stop, settle (damped), step out in stairs with a damped hold
                             #   after each: the branch is equilibrium points
    stair_drops: [0.05, 0.05, 0.05, 0.05, 0.35]  # of P(rho_max): 4 fine stairs over the
                             #   first 20 % (the c fit), then 35 % stairs (paper: 20 %)
    stop_crossings: 2.0      # decelerate to rest over 2 crossings
    min_settled_fraction: 0.05  # no branch where the RVE at rest keeps < 5 % of the loading
                             #   pressure (the loading pressure there was the grains' dynamics)
    hold_tolerance: 0.05     # hold until P changes < 5 % of the stair's drop in half a
                             #   crossing (paper: 2 %)
    hold_crossings: 40.0     # ... at most this many wave crossings L / c_L
    top_drift_tolerance: 0.1 # at rho_max: wait until the creep over the fine stairs' time is
                             #   < 10 % of their drop (a 5 % error of c at most)
    tangent: true            # at rho_max, settled: c also from the RVE's static tangent (one
                             #   sparse solve), beside the stairs' c
    stair_crossings: 1.0     # a stair's wall pulse lasts one crossing
    max_stairs: 40
    workers: 1               # branches one after the other; N: N one-thread processes (pays
                             #   where cores outnumber the kernels' threads)
    rate_factor: 0.5         # continuous method: unload at half the loading rate
    end_pressure: 0.0
    dwell: 0.0               # continuous method: wave crossings the walls hold at rho_max
                             #   before unloading (0 = none)
    mass_scaling: 0.5        # quasi-static method: mass scaling redone at rho_max (a few
                             #   squashed tets set the step near full closure)
    damping: 0.7             # ... while holding and unloading: PFC's usual 0.7 settles the
                             #   RVE within a few crossings
    output_steps: 10         # continuous method: steps between unloading history rows (the
                             #   elastic drop spans only a few loading rows)
    end_fraction: 0.03       # ... or 3 % of the pressure at rho_max (paper: 1 %; the fitter
                             #   continues a branch to zero)
    equilibrium: damped_hold # how a branch point comes to rest: damped_hold or relaxation
                             #   (benchmarks/bench_relaxation.py compares them)
    relaxation_force_tolerance: 0.01  # relaxation: out-of-balance force / wall force
    relaxation_check_crossings: 0.1   # relaxation: crossings between two checks
  strength:                  # triaxial tests at each rho_max: Y(P) and G(rho) (build --strength)
    enabled: false
    axial_strain_rate: 2000.0  # 1/s: the grain packing's overstress ~ rho c L rate stays small
    max_axial_strain: 0.15   # ASTM D7181: no peak -> failure at 15 % axial strain
    peak_drop: 0.05          # a peak: q 5 % below its largest value ...
    peak_strain_window: 0.02 # ... over 2 % axial strain
    probe_drop: 0.05         # elastic probe: 5 % axial stress drop at rest (uniaxial unloading)
    servo_crossings: 2.0
    ramp_strain: 0.002
    damping: 0.7             # as the unloading holds
