# draft: a first answer in minutes on a laptop. Few grains, a coarse mesh, selective mass
# scaling (see standard.yaml), 3 unloadings (the paper's family has 8) with coarser stairs
# after the four fine ones that give c.
packing:
  grains: 20
mesh:
  elements_per_box: 16
fem:
  mass_scaling: 0.5
simulation:
  unloadings: 3
  unloading_stair_drops: [0.05, 0.05, 0.05, 0.05, 0.3]
