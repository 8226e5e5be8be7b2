# standard: the paper's 80 grains on a coarser mesh (h = L/24); minutes on a 2-core machine.
# Selective mass scaling lifts the few sliver tets to half the median tet's stable step (about
# 2x fewer steps; measured on the draft RVE: loading pressure within 1 % from 1870 kg/m^3 up,
# +9 % at the lowest SJOBO point, 1740 kg/m^3).
packing:
  grains: 80
mesh:
  elements_per_box: 24
fem:
  mass_scaling: 0.5
