# Stage 3c defaults: the compression protocol (paper sections 2.2, 3, 3.3). SI units.
simulation:
  mode: triaxial             # the paper's boundary conditions, eq. (1)
  strain_rate: 1.0e+4        # 1/s: the paper's converged "100 us^-1", read as 1/(100 us)
  ramp_strain: 0.002         # wall speed ramps up over the first 0.2 % strain
  target_density: 2820.0     # kg/m^3: the paper loads quartz sand (2650) to 2820
  rho_max: []                # empty = `unloadings` values spread from initial to target density
  unloadings: 8              # the paper's Fig. 7 family
  unloading_method: quasi_static # stop, settle (damped), step out in stairs with a damped hold
                                 #   after each: the branch is equilibrium points (see below)
  unloading_stair_drops: [0.05, 0.05, 0.05, 0.05, 0.35]  # of P(rho_max): 4 fine stairs over
                                 #   the first 20 % (the c fit), then 35 % stairs (paper: 20 %)
  unloading_stop_crossings: 2.0      # decelerate to rest over 2 crossings
  unloading_min_settled_fraction: 0.05  # no branch where the RVE at rest keeps < 5 % of the
                                     #   loading pressure (standard RVE, 1811 kg/m^3: 0.8 %)
  unloading_hold_tolerance: 0.05     # hold until P changes < 5 % of the stair's drop in
                                     #   half a crossing (paper: 2 %)
  unloading_hold_crossings: 40.0     # ... at most this many wave crossings L / c_L
  unloading_stair_crossings: 1.0     # a stair's wall pulse lasts one crossing
  unloading_max_stairs: 40
  unloading_workers: 1               # branches one after the other; N: N one-thread processes
                                     #   (2 cores, paper mesh: +7 % steps/s in all; standard
                                     #   9:43 against 9:14; pays where cores outnumber threads)
  unloading_rate_factor: 0.5 # continuous method: unload at half the loading rate
  unloading_end_pressure: 0.0
  unloading_dwell: 0.0           # continuous method: wave crossings the walls hold at rho_max
                                 #   before unloading (0 = none)
  loading_damping: 0.0            # local damping while loading (0 = none, as the paper)
  unloading_mass_scaling: 0.5    # quasi-static method: mass scaling redone at rho_max (standard
                                 #   RVE at 2820 kg/m^3: 853 tets, +0.13 % mass, 3.5x the step)
  unloading_damping: 0.7          # ... while holding and unloading: PFC's usual 0.7 settles
                                 #   the 80-grain RVE to 1e-4 in P within ~5 crossings
  unloading_output_steps: 10     # continuous method: steps between unloading history rows (the
                                 #   elastic drop spans ~2 loading rows, 80 grains h = L/24)
  unloading_end_fraction: 0.03   # ... or 3 % of the pressure at rho_max (paper: 1 %; the
                                 #   fitter continues a branch to zero)
  checkpoint_seconds: 60.0
  snapshots: []
