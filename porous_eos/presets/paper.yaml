# paper: the paper's set-up (80 equal grains, h = L/40, sigma_y = 40 MPa, 8 unloadings), with the
# hardening that reproduces its Fig. 5 (beta = 400 MPa; the paper prints 400 GPa, see
# presets/defaults/material.yaml; validation/paper_as_printed.yaml runs the printed value).
# Unloading stairs finer than the defaults': 20 % stairs after the four fine ones, holds to 2 %
# of a stair's drop, branches down to 1 % of P(rho_max). The defaults (35 %, 5 %, 3 %) take
# 0.52-0.68x the steps: standard RVE from rho_max 1939 / 2380 / 2820 kg/m^3, 13 876 / 12 459 /
# 12 219 -> 9 435 / 6 469 / 7 468 steps, c 1082 / 2687 / 3316 -> 1105 / 2688 / 3318 m/s.
packing:
  grains: 80
mesh:
  elements_per_box: 40
simulation:
  unloading_stair_drops: [0.05, 0.05, 0.05, 0.05, 0.2]
  unloading_hold_tolerance: 0.02
  unloading_end_fraction: 0.01
