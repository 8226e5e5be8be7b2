# Stage 2 defaults: each grain meshed with 4-node tetrahedra by gmsh (paper section 2.4).
mesh:
  elements_per_box: 40     # h = L/40, the paper's ratio
  sliver_fraction: 0.25    # drop pieces thinner than 0.25 h
  min_elements_across: 3.0
  processes: 2
  cache: true
  cache_dir: ""            # empty = ~/.cache/porous-eos
