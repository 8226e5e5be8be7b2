# Grain material: quartz (paper section 2.3). K, G and the density are the paper's [11].
#
# sigma_y and beta: the paper's calibration against SJOBO (its Fig. 5) prints sigma_y = 40 MPa,
# beta = 400 GPa. Run as printed, porous-eos gives a loading pressure 10-20x SJOBO's (149 MPa at
# 1800 kg/m^3 where SJOBO has 8; 20 grains, h = L/16): beta = 400 GPa is 4x Young's modulus,
# so the plastic tangent is 0.8 E and the contacts stay nearly elastic (a Hertz estimate gives
# the same ~100 MPa). With beta = 400 MPa the same model lands on the SJOBO points (+47 %, +21 %,
# +9 %, +7 %, 0 % at the measured densities 1740-2250 kg/m^3), i.e. it reproduces the paper's
# Fig. 5 agreement. We read the printed "GPa" as a unit slip (LS-DYNA's tangent modulus
# E_tan = 400 MPa gives beta = E E_tan / (E - E_tan) = 402 MPa, the same reading). The
# as-printed value is kept in validation/paper_as_printed.yaml; README "How close the model is".
material:
  name: quartz
  density: 2650.0          # kg/m^3
  bulk_modulus: 37.7e+9    # Pa
  shear_modulus: 46.9e+9   # Pa
  yield_stress: 40.0e+6    # Pa
  hardening: 400.0e+6      # Pa (see above: the paper prints 400 GPa)
