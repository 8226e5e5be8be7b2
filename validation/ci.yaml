# The reduced validation CI runs on every change (.ci/run): a model small enough for the CI
# budget (a few minutes on 2 cores). Its metrics are reported, never judged: a model this small
# is not expected to match SJOBO. The paper-quality validation is `paper` (see README).
packing:
  grains: 12
mesh:
  elements_per_box: 10
  cache: false
simulation:
  strain_rate: 2.0e+4
  unloadings: 3
