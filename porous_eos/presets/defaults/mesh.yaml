# Stage 2 defaults: each grain meshed with 4-node tetrahedra by gmsh (paper section 2.4).
mesh:
  elements_per_box: 40     # h = L/40, the paper's ratio
  sliver_fraction: 0.25    # drop pieces thinner than 0.25 h
  surface_size_factor: 0.8 # sphere surfaces at 0.8 h: faceting volume deficit < 1% for the
                           # paper's 80 grains at n = 40 (1.0 = uniform h: about 1.4%)
  preserve_volume: true    # bodies hold their grains' solid volume (meshing/volume.py)
  min_elements_across: 3.0
  processes: 2
  cache: true
  cache_dir: ""            # empty = ~/.cache/porous-eos
