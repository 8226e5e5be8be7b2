# draft: a first answer in about a minute on a laptop. Few grains, coarse mesh.
packing:
  grains: 20
mesh:
  elements_per_box: 16
