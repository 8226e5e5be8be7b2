# draft: a first answer in minutes on a laptop. Few grains, a coarse mesh, selective mass
# scaling (see standard.yaml), 4 unloadings at the loading speed (the paper's family has 8, at
# half the speed).
packing:
  grains: 20
mesh:
  elements_per_box: 16
fem:
  mass_scaling: 0.5
simulation:
  unloadings: 4
  unloading_rate_factor: 1.0
