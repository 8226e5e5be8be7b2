# Stage 3c defaults: the compression protocol (paper sections 2.2, 3, 3.3). SI units.
simulation:
  mode: triaxial             # the paper's boundary conditions, eq. (1)
  strain_rate: 1.0e+4        # 1/s: the paper's converged "100 us^-1", read as 1/(100 us)
  ramp_strain: 0.002         # wall speed ramps up over the first 0.2 % strain
  target_density: 2820.0     # kg/m^3: the paper loads quartz sand (2650) to 2820
  rho_max: []                # empty = `unloadings` values spread from initial to target density
  unloadings: 8              # the paper's Fig. 7 family
  unloading_rate_factor: 0.5 # unload at half the loading rate
  unloading_end_pressure: 0.0
  unloading_dwell: 0.0           # wave crossings the walls hold at rho_max before unloading
                                 #   (0 = none). Tried at 10 on the standard RVE: the RVE rings
                                 #   on through the hold (P oscillates by a few %), so c(rho_max)
                                 #   did not improve; off until damping exists
  unloading_output_steps: 10     # steps between unloading history rows: the elastic drop that
                                 #   gives c spans ~2 loading rows (measured, 80 grains h = L/24)
  unloading_end_fraction: 0.01   # ... or 1 % of the pressure at rho_max
  checkpoint_seconds: 60.0
  snapshots: []
