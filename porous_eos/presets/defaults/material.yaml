# Grain material: quartz (paper section 2.3); sigma_y and beta are the paper's calibration.
material:
  name: quartz
  density: 2650.0          # kg/m^3
  bulk_modulus: 37.7e+9    # Pa
  shear_modulus: 46.9e+9   # Pa
  yield_stress: 40.0e+6    # Pa
  hardening: 400.0e+9      # Pa
