# paper: the paper's set-up (80 equal grains, h = L/40, sigma_y = 40 MPa, beta = 400 GPa).
packing:
  grains: 80
mesh:
  elements_per_box: 40
