# paper: the paper's set-up (80 equal grains, h = L/40, sigma_y = 40 MPa, 8 unloadings), with the
# hardening that reproduces its Fig. 5 (beta = 400 MPa; the paper prints 400 GPa, see
# presets/defaults/material.yaml; validation/paper_as_printed.yaml runs the printed value).
packing:
  grains: 80
mesh:
  elements_per_box: 40
