# draft: a first answer in a minute on a laptop. Few grains, a coarse mesh (h = L/12), selective
# mass scaling (see standard.yaml), 3 unloadings (the paper's family has 8). Measured on 2 cores:
# 33 s, loading RMS 25.7 %, c +8.6, +7.8, +6.3 % against SJOBO (h = L/16: 124 s, 21.7 %,
# +10.9, +10.1, +8.7 %).
packing:
  grains: 20
mesh:
  elements_per_box: 12
fem:
  mass_scaling: 0.5
simulation:
  unloadings: 3
