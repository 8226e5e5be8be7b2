"""Linear (4-node, constant-strain) tetrahedra: the element math of ``porous_eos.fem``.

tets.py          NumPy tet geometry: shape-function gradients, volumes, characteristic length,
                 lumped nodal volumes (set-up, diagnostics, tests; the meshing stage uses them too)
mass_scaling.py  selective mass scaling factors (NumPy, set-up)
kernel.py        the blocked element-pass kernel and the nodal-pressure passes (numba)

Conventions used throughout ``porous_eos.fem``:

* nodes ``x`` (n_nodes, 3) m, velocities ``v`` (n_nodes, 3) m/s, C-contiguous float64;
* ``tets`` (n_tets, 4) int64, positively oriented (det[x1-x0, x2-x0, x3-x0] > 0);
* stresses are stored *structure of arrays*, ``stress[k, e]`` with k = xx, yy, zz, xy, yz, zx
  (Cauchy stress, Pa, tension positive), so that the blocked kernel reads them contiguously.
"""

from .kernel import (BLOCK, FASTMATH, KERNEL_OPTIONS, N_ELEMENT_OUT, ONE, ORDERED_OPTIONS,
                     OUT_INTERNAL_WORK, OUT_MIN_DT, OUT_MIN_VOLUME_RATIO, OUT_PLASTIC_WORK,
                     OUT_VISCOUS_WORK, THREE, TWO, chunk_bounds, element_block, element_pass,
                     nodal_pressure, volume_pass)
from .mass_scaling import mass_scale_factors, mass_scale_factors_deformed
from .tets import characteristic_length, nodal_volumes, tet_gradients, tet_volumes

__all__ = ["BLOCK", "FASTMATH", "KERNEL_OPTIONS", "N_ELEMENT_OUT", "ONE", "ORDERED_OPTIONS",
           "OUT_INTERNAL_WORK", "OUT_MIN_DT", "OUT_MIN_VOLUME_RATIO", "OUT_PLASTIC_WORK",
           "OUT_VISCOUS_WORK", "THREE", "TWO", "characteristic_length", "chunk_bounds",
           "element_block", "element_pass", "mass_scale_factors", "mass_scale_factors_deformed",
           "nodal_pressure", "nodal_volumes", "tet_gradients", "tet_volumes", "volume_pass"]
