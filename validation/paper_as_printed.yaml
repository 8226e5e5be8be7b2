# The paper's material exactly as printed (section 3.2: sigma_y = 40 MPa, beta = 400 GPa), for
# `porous-eos build --preset paper --config validation/paper_as_printed.yaml`. porous-eos's default
# reads beta as 400 MPa (porous_eos/presets/defaults/material.yaml says why); this file shows
# what the printed value gives (validation/results/paper_as_printed/).
material:
  yield_stress: 40.0e+6    # Pa
  hardening: 400.0e+9      # Pa
