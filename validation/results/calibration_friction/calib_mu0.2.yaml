# porous-eos 0.1.0 calibrate, 2026-12-23T19:14:15+00:00
# against: SJOBO dry sand (Laine 2001), 5 measured loading points 1739.5-2250 kg/m^3
#   compared at density relative to the solid: SJOBO density x 1.00341 (rho_s 2650 / 2641 kg/m^3)
# fitted: yield_stress, hardening (log space; bounds yield_stress 1e+07-1.6e+08 Pa, hardening 4e+07-4e+09 Pa)
# objective (RMS relative pressure error at the 5 points used): 0.01959 (the config's material: 0.3661)
# evaluations: 37 simulations: 24 on the coarse model (12 grains, h = L/10), 13 on the fine model (80 grains, h = L/24)
# wall time 1257.9 s on a local pool of 2 worker processes
# evaluations (stage, yield_stress [Pa], hardening [Pa], objective):
#   coarse  1e+07  4e+07  0.5748
#   coarse  1e+07  4e+08  0.1843
#   coarse  1e+07  4e+09  2.757
#   coarse  4e+07  4e+07  0.2754
#   coarse  4e+07  4e+08  0.427
#   coarse  4e+07  4e+09  3.002
#   coarse  1.6e+08  4e+07  1.927
#   coarse  1.6e+08  4e+08  2.161
#   coarse  1.6e+08  4e+09  4.294
#   fine    4e+07  4e+08  0.3661
#   coarse  1.05127e+07  4e+08  0.1749
#   coarse  1e+07  4.20508e+08  0.1789
#   coarse  2.99397e+07  3.09671e+08  0.1798
#   coarse  3.14747e+07  3.09671e+08  0.2058
#   coarse  2.99397e+07  3.25549e+08  0.1915
#   coarse  2.27607e+07  2.92049e+08  0.06851
#   coarse  2.39276e+07  2.92049e+08  0.07817
#   coarse  2.27607e+07  3.07023e+08  0.0702
#   coarse  2.06326e+07  3.22537e+08  0.06279
#   coarse  2.16904e+07  3.22537e+08  0.06832
#   coarse  2.06326e+07  3.39074e+08  0.06718
#   coarse  2.0325e+07  3.2131e+08  0.063
#   coarse  2.05552e+07  3.21649e+08  0.06272
#   coarse  2.16091e+07  3.21649e+08  0.06734
#   coarse  2.05552e+07  3.3814e+08  0.06624
#   fine    2.05552e+07  3.21649e+08  0.03554
#   fine    2.16091e+07  3.21649e+08  0.03996
#   fine    2.05552e+07  3.3814e+08  0.02879
#   fine    1.90544e+07  3.66244e+08  0.01974
#   fine    2.00313e+07  3.66244e+08  0.02831
#   fine    1.90544e+07  3.85022e+08  0.02855
#   fine    1.90148e+07  3.63347e+08  0.01961
#   fine    1.99897e+07  3.63347e+08  0.0266
#   fine    1.90148e+07  3.81976e+08  0.0263
#   fine    1.90122e+07  3.63328e+08  0.01959
#   fine    1.9987e+07  3.63328e+08  0.02658
#   fine    1.90122e+07  3.81957e+08  0.02615
# use: porous-eos build --config calib_mu02.yaml
material:
  name: quartz
  density: 2650.0
  bulk_modulus: 37700000000.0
  shear_modulus: 46900000000.0
  yield_stress: 19012200.0
  hardening: 363328000.0
