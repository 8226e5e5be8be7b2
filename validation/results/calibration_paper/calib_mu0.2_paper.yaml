# porous-eos 0.1.0 calibrate, 2026-12-24T01:59:36+00:00
# against: SJOBO dry sand (Laine 2001), 5 measured loading points 1739.5-2250 kg/m^3
#   compared at density relative to the solid: SJOBO density x 1.00341 (rho_s 2650 / 2641 kg/m^3)
# fitted: yield_stress, hardening (log space; bounds yield_stress 1e+07-1.6e+08 Pa, hardening 4e+07-4e+09 Pa)
# objective (RMS relative pressure error at the 5 points used): 0.02413 (the config's material: 0.1819)
# evaluations: 39 simulations: 23 on the coarse model (12 grains, h = L/10), 16 on the fine model (80 grains, h = L/40)
# wall time 8534.5 s on a local pool of 2 worker processes
# evaluations (stage, yield_stress [Pa], hardening [Pa], objective):
#   coarse  1e+07  4e+07  0.5727
#   coarse  1e+07  4e+08  0.1797
#   coarse  1e+07  4e+09  2.787
#   coarse  4e+07  4e+07  0.2794
#   coarse  4e+07  4e+08  0.429
#   coarse  4e+07  4e+09  3.04
#   coarse  1.6e+08  4e+07  1.936
#   coarse  1.6e+08  4e+08  2.18
#   coarse  1.6e+08  4e+09  4.31
#   fine    4e+07  4e+08  0.1819
#   coarse  1.05127e+07  4e+08  0.1701
#   coarse  1e+07  4.20508e+08  0.1744
#   coarse  2.683e+07  3.18976e+08  0.136
#   coarse  2.82056e+07  3.18976e+08  0.1601
#   coarse  2.683e+07  3.35331e+08  0.1484
#   coarse  2.128e+07  3.203e+08  0.0647
#   coarse  2.2371e+07  3.203e+08  0.07113
#   coarse  2.128e+07  3.36722e+08  0.07089
#   coarse  2.06943e+07  3.16253e+08  0.06173
#   coarse  2.17553e+07  3.16253e+08  0.06694
#   coarse  2.06943e+07  3.32468e+08  0.06448
#   coarse  1.99077e+07  3.2589e+08  0.06199
#   coarse  2.04948e+07  3.16546e+08  0.06179
#   coarse  2.06443e+07  3.16326e+08  0.06175
#   fine    2.06943e+07  3.16253e+08  0.2208
#   fine    2.17553e+07  3.16253e+08  0.2092
#   fine    2.06943e+07  3.32468e+08  0.2091
#   fine    2.13473e+07  7.76798e+08  0.1091
#   fine    2.24418e+07  7.76798e+08  0.1213
#   fine    2.13473e+07  8.16626e+08  0.1347
#   fine    2.09649e+07  6.38958e+08  0.02622
#   fine    2.20398e+07  6.38958e+08  0.03466
#   fine    2.09649e+07  6.71718e+08  0.04032
#   fine    2.0766e+07  6.27776e+08  0.02415
#   fine    2.18307e+07  6.27776e+08  0.02886
#   fine    2.0766e+07  6.59963e+08  0.03281
#   fine    2.07816e+07  6.26841e+08  0.02413
#   fine    2.18471e+07  6.26841e+08  0.02872
#   fine    2.07816e+07  6.5898e+08  0.0325
# use: porous-eos build --config calib_mu0.2_paper.yaml
material:
  name: quartz
  density: 2650.0
  bulk_modulus: 37700000000.0
  shear_modulus: 46900000000.0
  yield_stress: 20781600.0
  hardening: 626841000.0
