# standard: the paper's 80 grains on a coarser mesh; minutes on a 2-core machine.
packing:
  grains: 80
mesh:
  elements_per_box: 24
