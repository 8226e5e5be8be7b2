"""The penalty springs' stiffness at a state (NumPy): the contact part of the RVE's static
tangent (porous_eos.fem.tangent).

An active record pushes its node p with k (q - p), q = sum_i w_i x_i the nearest point of the
face, k = F(g) / g the secant of its force law (contact/law.py). To first order in a
displacement u, q - p changes by P (sum_i w_i u_i - u_p): with q inside the face P = n n^T (n
the unit normal, (q - p) / |q - p|; q slides in the plane), with q on an edge of tangent t
P = I - t t^T (q slides along the edge), at a vertex P = I. So each spring
adds k c_a c_b P to the node blocks (a, b) of (p, face nodes), c = (-1, w_1, w_2, w_3), and
for a nonlinear law (a closing rough layer) (dF/dg - k) c_a c_b n n^T, n = (q - p) / g. The
turning of n or t under a move (a force times a rotation, relative size gap / h) is left out
with the elements' initial-stress part. Friction's stick springs (the spring law) resist the
relative move across u = (q - p) / |q - p|: they add k_t (I - u u^T), k_t their stiffness, to
every spring in contact (at the start of an unloading every contact sticks). The velocity law
adds nothing: its force follows the sliding velocity, and a state at rest has none.
A crossed edge pair (contact/edges.py) is a spring on d = p_B - p_A = sum_i c_i x_i over the
two edges' four nodes: it adds k c_a c_b n n^T, n = d / |d|, k its weighted tangent w dF/d|d|
(the closest points slide along their edges).
"""

from __future__ import annotations

import numpy as np

from ..element.stiffness import block_triplets


def spring_stiffness(x: np.ndarray, nodes: np.ndarray, weights: np.ndarray, k: np.ndarray,
                     k_tangential: np.ndarray | None = None,
                     k_normal: np.ndarray | None = None):
    """COO triplets (N/m) of springs between node ``nodes[:, 0]`` and the face point of
    ``nodes[:, 1:]`` (barycentric ``weights``, (n, 3)), stiffness ``k`` (n,) N/m (the secant
    F/g), the stick springs ``k_tangential`` (n,) N/m across them (None: none) and the
    springs' tangent dF/dg ``k_normal`` (n,) N/m (None: k, a linear spring)."""
    p = x[nodes[:, 0]]
    corners = x[nodes[:, 1:]]
    q = np.einsum("ri,rij->rj", weights, corners)
    n = q - p
    gap = np.linalg.norm(n, axis=1)
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    face /= np.linalg.norm(face, axis=1, keepdims=True)
    # a node on the face: the face's normal (the sign drops out)
    on_face = gap <= 1e-12 * np.linalg.norm(corners[:, 1] - corners[:, 0], axis=1)
    n[~on_face] /= gap[~on_face, None]
    n[on_face] = face[on_face]
    # which part of the face q lies on (Ericson's regions give exact zero weights): inside,
    # q - p follows the face's normal motion only; on an edge, everything across the edge;
    # at a vertex, the vertex
    zeros = np.sum(weights == 0.0, axis=1)
    along_n = np.einsum("ri,rj->rij", n, n)
    projector = along_n.copy()
    edge = np.flatnonzero(zeros == 1)
    if len(edge):
        ends = np.argsort(weights[edge] == 0.0, axis=1, kind="stable")[:, :2]
        t = corners[edge, ends[:, 1]] - corners[edge, ends[:, 0]]
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        projector[edge] = np.eye(3) - np.einsum("ri,rj->rij", t, t)
    projector[zeros == 2] = np.eye(3)
    spring = k[:, None, None] * projector
    if k_normal is not None:
        # F(g) along n: dF/dg across n's own direction, the secant F/g as n turns
        spring += (k_normal - k)[:, None, None] * along_n
    if k_tangential is not None:
        spring += k_tangential[:, None, None] * (np.eye(3) - along_n)
    return _coupled_triplets(nodes, np.column_stack([-np.ones(len(k)), weights]), spring)


def edge_spring_stiffness(x: np.ndarray, nodes: np.ndarray, coef: np.ndarray, k: np.ndarray):
    """COO triplets (N/m) of crossed-edge springs: ``nodes`` (n, 4) the two edges' ends,
    ``coef`` (n, 4) with d = sum_i c_i x_i, ``k`` (n,) N/m (contact/edges.py)."""
    d = np.einsum("ri,rij->rj", coef, x[nodes])
    n = d / np.maximum(np.linalg.norm(d, axis=1), np.finfo(float).tiny)[:, None]
    return _coupled_triplets(nodes, coef, k[:, None, None] * np.einsum("ri,rj->rij", n, n))


def _coupled_triplets(nodes, coef, spring):
    """COO triplets of springs (n, 3, 3) N/m acting on sum_a c_a x_a over each row's nodes:
    the node blocks c_a c_b spring."""
    blocks = np.einsum("ra,rb->rab", coef, coef)[:, :, :, None, None] * spring[:, None, None]
    return block_triplets(nodes, blocks)
