"""The linear tet's elastic stiffness at the current positions (NumPy): the material part of the
updated-Lagrangian tangent, for the static tangent of the RVE (porous_eos.fem.tangent).

With g_a the shape-function gradients (tets.tet_gradients) and V the current volume, the block
of nodes a, b is K_ab,ij = V (lambda g_ai g_bj + G g_aj g_bi + G (g_a . g_b) delta_ij): the
stress rate C : D (the element kernel's elastic law, Cauchy stress, true strain) integrated over
the current volume. The initial-stress (geometric) part is left out, together with the change of
the wall areas (fem/tangent.py says why the two go together). A plastic tet unloads
elastically, so this is its unloading tangent too.
"""

from __future__ import annotations

import numpy as np

from .tets import tet_gradients


def elastic_stiffness(x: np.ndarray, tets: np.ndarray, bulk_modulus: float,
                      shear_modulus: float):
    """COO triplets (rows, cols, values; N/m) of the tets' stiffness at positions x, in the
    degree-of-freedom numbering 3 node + axis; duplicates sum on assembly."""
    g, vol = tet_gradients(x, tets)
    lam = bulk_modulus - 2.0 * shear_modulus / 3.0
    gg = np.einsum("eai,ebj->eabij", g, g)
    blocks = lam * gg + shear_modulus * np.swapaxes(gg, 3, 4)
    blocks += shear_modulus * np.einsum("eak,ebk->eab", g, g)[:, :, :, None, None] * np.eye(3)
    blocks *= vol[:, None, None, None, None]
    return block_triplets(np.asarray(tets), blocks)


def block_triplets(nodes: np.ndarray, blocks: np.ndarray):
    """COO triplets of (n, k, k, 3, 3) node blocks over the (n, k) node lists ``nodes``."""
    dof = 3 * nodes[:, :, None].astype(np.int64) + np.arange(3)
    rows = np.broadcast_to(dof[:, :, None, :, None], blocks.shape)
    cols = np.broadcast_to(dof[:, None, :, None, :], blocks.shape)
    return rows.ravel(), cols.ravel(), blocks.ravel()
