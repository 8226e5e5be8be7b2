"""Closest point of a triangle to a point (Ericson 2005, section 5.1.5), for both phases."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def closest_point_weights(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """Barycentric weights (wa, wb, wc) of the closest point of triangle abc to p, and its
    Voronoi region (codes of :mod:`.reference`). Ericson 2005, section 5.1.5."""
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return 1.0, 0.0, 0.0, 1
    bpx, bpy, bpz = px - bx, py - by, pz - bz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return 0.0, 1.0, 0.0, 2
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        t = d1 / (d1 - d3)
        return 1.0 - t, t, 0.0, 4
    cpx, cpy, cpz = px - cx, py - cy, pz - cz
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return 0.0, 0.0, 1.0, 3
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        t = d2 / (d2 - d6)
        return 1.0 - t, 0.0, t, 6
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return 0.0, 1.0 - t, t, 5
    denom = 1.0 / (va + vb + vc)
    v = vb * denom
    w = vc * denom
    return 1.0 - v - w, v, w, 0


@njit(cache=True, error_model="numpy")
def closest_points(p, a, b, c):
    """Vectorised :func:`closest_point_weights` over rows of (m, 3) arrays: (q, w, region)."""
    m = p.shape[0]
    q = np.empty((m, 3))
    w = np.empty((m, 3))
    region = np.empty(m, dtype=np.int64)
    for i in range(m):
        wa, wb, wc, r = closest_point_weights(p[i, 0], p[i, 1], p[i, 2], a[i, 0], a[i, 1], a[i, 2],
                                              b[i, 0], b[i, 1], b[i, 2], c[i, 0], c[i, 1], c[i, 2])
        w[i, 0], w[i, 1], w[i, 2] = wa, wb, wc
        region[i] = r
        for j in range(3):
            q[i, j] = wa * a[i, j] + wb * b[i, j] + wc * c[i, j]
    return q, w, region


@njit(cache=True, error_model="numpy")
def _closest_point(x, tris, t, px, py, pz):
    """The closest point q of triangle t to p: its weights (wa, wb, wc) and (qx, qy, qz)."""
    ia, ib, ic = tris[t, 0], tris[t, 1], tris[t, 2]
    wa, wb, wc, _ = closest_point_weights(px, py, pz, x[ia, 0], x[ia, 1], x[ia, 2],
                                          x[ib, 0], x[ib, 1], x[ib, 2],
                                          x[ic, 0], x[ic, 1], x[ic, 2])
    qx = wa * x[ia, 0] + wb * x[ib, 0] + wc * x[ic, 0]
    qy = wa * x[ia, 1] + wb * x[ib, 1] + wc * x[ic, 1]
    qz = wa * x[ia, 2] + wb * x[ib, 2] + wc * x[ic, 2]
    return wa, wb, wc, qx, qy, qz


@njit(cache=True, error_model="numpy")
def _distance2(x, tris, t, px, py, pz):
    """Squared closest-point distance from p to triangle t."""
    _, _, _, qx, qy, qz = _closest_point(x, tris, t, px, py, pz)
    return (qx - px) ** 2 + (qy - py) ** 2 + (qz - pz) ** 2


@njit(cache=True, error_model="numpy")
def face_normal(x, a, b, c):
    """(x_b - x_a) x (x_c - x_a) of the triangle (a, b, c): its right-hand normal, of length
    twice its area (m^2)."""
    e1x, e1y, e1z = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
    e2x, e2y, e2z = x[c, 0] - x[a, 0], x[c, 1] - x[a, 1], x[c, 2] - x[a, 2]
    return e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
