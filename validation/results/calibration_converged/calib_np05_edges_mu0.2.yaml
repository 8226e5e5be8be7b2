# porous-eos 0.1.0 calibrate, 2026-12-24T14:52:27+00:00
# command: porous-eos calibrate --preset standard --config np05_edges_mu0.2.yaml --against target_np05_edges.csv --grid 3 --bounds yield_stress=1e7:1.6e8,hardening=4e7:4e9 --workers 2 --cache /work/runs/cal21cache --no-progress --out calib_np05_edges_mu0.2.yaml
# source: commit ab13e2330ccd, source fingerprint 11ea7d26b55f2200
# against: target_np05_edges.csv, 5 points
#   compared at equal absolute density (no rhos_kg_m3 comment in the file)
# fitted: yield_stress, hardening (log space; bounds yield_stress 1e+07-1.6e+08 Pa, hardening 4e+07-4e+09 Pa)
# objective (RMS relative pressure error at the 5 points used): 0.06274 (the config's material: 0.3533)
# evaluations: 35 simulations: 23 on the coarse model (12 grains, h = L/10), 12 on the fine model (80 grains, h = L/24)
# wall time 2047.6 s on a local pool of 2 worker processes
# evaluations (stage, yield_stress [Pa], hardening [Pa], objective):
#   coarse  1e+07  4e+07  0.8117
#   coarse  1e+07  4e+08  0.5764
#   coarse  1e+07  4e+09  1.443
#   coarse  4e+07  4e+07  0.5001
#   coarse  4e+07  4e+08  0.2686
#   coarse  4e+07  4e+09  1.659
#   coarse  1.6e+08  4e+07  0.8624
#   coarse  1.6e+08  4e+08  1.024
#   coarse  1.6e+08  4e+09  2.608
#   fine    4e+07  4e+08  0.3533
#   coarse  4.20508e+07  4e+08  0.2528
#   coarse  4e+07  4.20508e+08  0.2567
#   coarse  3.91571e+07  1.00329e+09  0.1631
#   coarse  4.11647e+07  1.00329e+09  0.1741
#   coarse  3.91571e+07  1.05473e+09  0.1836
#   coarse  3.77265e+07  8.45427e+08  0.1145
#   coarse  3.96608e+07  8.45427e+08  0.1177
#   coarse  3.77265e+07  8.88773e+08  0.1193
#   coarse  3.90169e+07  8.02925e+08  0.1138
#   coarse  4.10173e+07  8.02925e+08  0.1122
#   coarse  3.90169e+07  8.44091e+08  0.116
#   coarse  4.37874e+07  7.41956e+08  0.1169
#   coarse  4.01584e+07  8.05308e+08  0.1139
#   coarse  3.92992e+07  8.0352e+08  0.1132
#   fine    4.10173e+07  8.02925e+08  0.1573
#   fine    4.31203e+07  8.02925e+08  0.1404
#   fine    4.10173e+07  8.44091e+08  0.1395
#   fine    4.82349e+07  9.80985e+08  0.0642
#   fine    5.07079e+07  9.80985e+08  0.0654
#   fine    4.82349e+07  1.03128e+09  0.06585
#   fine    4.86881e+07  9.88395e+08  0.06274
#   fine    5.11844e+07  9.88395e+08  0.0693
#   fine    4.86881e+07  1.03907e+09  0.07064
#   fine    4.86974e+07  9.71571e+08  0.06413
#   fine    4.85296e+07  9.84162e+08  0.06419
# use: porous-eos build --config calib_np05_edges_mu0.2.yaml
material:
  name: quartz
  density: 2650.0
  bulk_modulus: 37700000000.0
  shear_modulus: 46900000000.0
  yield_stress: 48688100.0
  hardening: 988395000.0
