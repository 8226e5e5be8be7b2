"""Grain-grain penalty contact for the explicit solver (stage 3b).

The solver builds one :class:`GrainContact` from the mesh and calls :meth:`GrainContact.add_forces`
once per step; it adds the contact forces into the solver's force array and leaves the penalty
energy, the friction dissipation and the contact statistics on the object.

Model (the contract, implemented again in plain NumPy in :mod:`.contact_reference`, which the
tests compare against):

* **Node to surface, symmetric.** Every surface node of body A is tested against the surface
  triangles of every other body B, and the nodes of B against A's triangles: two passes, each its
  own spring. A body never contacts itself; pieces of one sphere cut by the box are different
  bodies and do contact each other.
* **Which face.** For a node p and a body B, the nearest triangle of B within ``reach`` (closest
  point q by Ericson's region method) decides. p is in contact when it lies behind B's surface
  at q: (p - q) . n_psi < 0 with n_psi the angle-weighted pseudo-normal at q (Baerentzen &
  Aanaes 2005) — the face normal inside a face, the sum of the unit normals of the faces that
  share q's edge, or their angle-weighted sum at a vertex (faces at equal distance within a
  relative 1e-9). Testing against one face's plane alone is wrong at convex edges: a node just
  outside the rim where a grain's flat cut face meets its sphere lies behind the sphere facet's
  plane, and was pushed by up to 0.35 h at t = 0 in an 80-grain RVE. The face whose weights
  carry the force is the tied face p lies most squarely behind, the largest (q - p) . n/|n|,
  then the lower triangle index; tied faces share q, so the force is the same.
* **Force.** With g = |q - p| the force on p is k (q - p): along the face normal when q is
  inside the face, along q - p on an edge or vertex. The face's nodes get -w_i k (q - p) with
  the barycentric weights w of q, so forces sum to zero and moments balance. Energy 1/2 k g^2,
  with -dE/dp equal to the force.
* **Stiffness.** LS-DYNA's default for a segment of a solid element: k = SLSFAC K A^2 / V
  (SLSFAC = ``penalty_scale`` = 0.1, A the face area, V the volume of the tet owning the face),
  carried by the nodes: a node's k is the mean over its own surface faces (:func:`node_stiffness`)
  and stays the same whichever face of the other body it meets, so the energy is continuous.
  Capped so that the spring keeps omega dt_solid <= beta / sqrt(2) (``max_omega_dt`` = beta),
  omega^2 = k (1/m_p + 1/m_B) with m_B the lightest surface node of the other body: in the
  symmetric scheme a node is a slave once and a face node of about one slave's worth of weight,
  so the rows of the assembled contact stiffness sum to about twice one spring's (Gershgorin),
  and the contact alone has omega dt_solid <= beta. With the element's own stiffest mode at
  omega_e = 2/dt_solid, a solver stepping at dt = s dt_solid stays stable (Weyl: the squares
  add) when s <= :func:`time_step_factor` (beta) = 1/sqrt(1 + beta^2/4): 0.928 for the default
  beta = 0.8, so the default fem.time_step_safety 0.9 needs no further cut. dt_solid is the
  solid's proven stable step min(l/c) (element.characteristic_length over the wave speed).
* **Energy.** Measured through the solver (tests/test_contact_solver.py), the work of the
  contact forces equals the change of the penalty energy to 0.1%; a frictionless elastic
  impact gives back its kinetic energy within 0.1%.
* **Friction** (optional): regularised Coulomb, F_t = -mu k g v_t / sqrt(|v_t|^2 + v_eps^2)
  with v_t the tangential velocity of p relative to the face point; its dissipated power is
  integrated into :attr:`GrainContact.friction_work`. Friction is applied at the node and at
  the face point, which are g apart: it leaves a couple of size g F_t (g << h), as in every
  node-to-segment scheme.
* **Broad phase.** A uniform grid whose cell is the median triangle box widened by
  reach + margin; each triangle registered in the cells its widened box touches, each surface
  node tests the triangles of its own cell (branch-free box test), and keeps those within
  reach + margin of it (exact closest-point distance: the box test alone let through twice as
  many). The candidate lists are kept until some surface node has moved more than margin/2
  since the build: a node and a face's vertices then moved by at most margin/2 each, and the
  distance from a point to a triangle changes by no more than the largest of those moves, so no
  pair within ``reach`` can be missed. O(N) in surface nodes.
* **Coherence skip.** A record (surface node x other body) found *outside* that body at clearance
  g (its distance to the body's nearest candidate face; g - reach when it lies inside beyond
  reach) cannot come into contact before the node and the face have moved g relative to each
  other. The contact sums, over its calls, the largest displacement of any surface node in each
  call, S; node and face together move at most 2 dS, so a record found clear at S_r is skipped
  (kept inactive) while 2 (S - S_r) < g. The forces are exactly those of evaluating every record
  every step (tests/test_contact.py compares the two over a dynamic run); in a loaded RVE most
  records are near but apart, and the narrow phase, 2.6x the element pass on a 12-grain RVE at
  h = L/12 before, evaluates only those that might touch.
* **Nearest-face pruning.** A record evaluates first the face that was nearest at its last
  evaluation, then skips every candidate that cannot be as near: a face at distance d from the
  node at the build is now at least d - (the node's displacement + the largest displacement of
  the face's vertices since the build) away. The nearest face and its ties are exactly those
  of the full scan (ties are within 1e-9, skips need 1e-6). At full closure, where most records
  touch and cannot be skipped, this cut the narrow phase 2x (standard RVE at 2820 kg/m^3:
  contact 17.8 -> 7.9 ms a step with the exact-distance broad phase, elements 6 ms). A record
  keeps the index of its nearest candidate, and the closest point of the nearest face found:
  when no other face had to be computed (1.15-1.4 closest points per record in a loaded RVE),
  no tie is possible and nothing is recomputed (paper RVE at 2676 kg/m^3, loading: narrow
  phase 11.3 -> 9.0 ns per element-step).
* **Assembly.** The active records add their forces serially in record order
  (:func:`scatter_forces`): the same sums whatever the threads and wherever the last build
  was. Split over two threads with per-thread buffers it ran no faster (paper RVE, 2 000 to
  44 000 active records: 0.12-1.2 ms either way; the scatter waits on memory).
* **Statistics.** Contacting nodes: distinct surface nodes in contact with at least one body.
  Body pairs: distinct unordered (A, B) with a contact in either pass. Contact area: the sum
  over contacting nodes of their tributary area (a third of each adjacent surface triangle),
  halved because both sides of an interface carry contacting nodes in the symmetric scheme.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from .contact_reference import TIE_TOLERANCE


def time_step_factor(max_omega_dt: float) -> float:
    """Largest fem.time_step_safety that keeps the solver stable with the contact when its
    springs obey the cap with beta = max_omega_dt: 1/sqrt(1 + beta^2/4) (module docstring)."""
    return 1.0 / math.sqrt(1.0 + 0.25 * max_omega_dt ** 2)


#: The factor for the default bound beta = 0.8.
TIME_STEP_FACTOR = time_step_factor(0.8)

_MAX_CELLS_PER_NODE = 8  # grid size cap: cells <= 8 x surface nodes (+ a floor), memory bound


# ----------------------------------------------------------------------------------------------
# Narrow-phase geometry
# ----------------------------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def closest_point_weights(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """Barycentric weights (wa, wb, wc) of the closest point of triangle abc to p, and its
    Voronoi region (codes of :mod:`.contact_reference`). Ericson 2005, section 5.1.5."""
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


# ----------------------------------------------------------------------------------------------
# Broad phase
# ----------------------------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def _cell_coord(value, origin, inv_cell, dim):
    i = int(math.floor((value - origin) * inv_cell))
    return min(max(i, 0), dim - 1)


@njit(cache=True, error_model="numpy")
def bin_triangles(x, tris, inflate, origin, inv_cell, dims):
    """A cell list (cell_start, cell_tris) with each triangle in every cell its box (widened
    by ``inflate``) touches, in ascending triangle order per cell, and the boxes copied in the
    same order (cell_box: lo x, hi x, lo y, hi y, lo z, hi z): the nodes then read the boxes of
    their cell as one contiguous stream instead of gathering them triangle by triangle."""
    n_tris = tris.shape[0]
    lo = np.empty((n_tris, 3))
    hi = np.empty((n_tris, 3))
    ranges = np.empty((n_tris, 6), dtype=np.int64)
    counts = np.zeros(dims[0] * dims[1] * dims[2] + 1, dtype=np.int64)
    for t in range(n_tris):
        for d in range(3):
            u, v, w = x[tris[t, 0], d], x[tris[t, 1], d], x[tris[t, 2], d]
            lo[t, d] = min(u, min(v, w)) - inflate
            hi[t, d] = max(u, max(v, w)) + inflate
            ranges[t, 2 * d] = _cell_coord(lo[t, d], origin[d], inv_cell, dims[d])
            ranges[t, 2 * d + 1] = _cell_coord(hi[t, d], origin[d], inv_cell, dims[d])
        for i in range(ranges[t, 0], ranges[t, 1] + 1):
            for j in range(ranges[t, 2], ranges[t, 3] + 1):
                for k in range(ranges[t, 4], ranges[t, 5] + 1):
                    counts[(i * dims[1] + j) * dims[2] + k + 1] += 1
    cell_start = np.cumsum(counts)
    fill = cell_start[:-1].copy()
    cell_tris = np.empty(cell_start[-1], dtype=np.int64)
    cell_box = np.empty((cell_start[-1], 6))
    for t in range(n_tris):
        for i in range(ranges[t, 0], ranges[t, 1] + 1):
            for j in range(ranges[t, 2], ranges[t, 3] + 1):
                for k in range(ranges[t, 4], ranges[t, 5] + 1):
                    cell = (i * dims[1] + j) * dims[2] + k
                    e = fill[cell]
                    cell_tris[e] = t
                    for d in range(3):
                        cell_box[e, 2 * d] = lo[t, d]
                        cell_box[e, 2 * d + 1] = hi[t, d]
                    fill[cell] += 1
    return cell_start, cell_tris, cell_box


@njit(cache=True, error_model="numpy")
def _node_cell(x, node, origin, inv_cell, dims):
    i = _cell_coord(x[node, 0], origin[0], inv_cell, dims[0])
    j = _cell_coord(x[node, 1], origin[1], inv_cell, dims[1])
    k = _cell_coord(x[node, 2], origin[2], inv_cell, dims[2])
    return (i * dims[1] + j) * dims[2] + k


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


@njit(cache=True, parallel=True, error_model="numpy")
def count_candidates(x, snodes, snode_body, tri_body, cell_start, cell_tris, cell_box, origin,
                     inv_cell, dims):
    """Per surface node: the number of other-body triangles whose widened box holds it (an
    upper bound on its candidates)."""
    counts = np.zeros(snodes.shape[0], dtype=np.int64)
    for s in prange(snodes.shape[0]):
        node = snodes[s]
        px, py, pz = x[node, 0], x[node, 1], x[node, 2]
        body = snode_body[s]
        cell = _node_cell(x, node, origin, inv_cell, dims)
        n = 0
        for c in range(cell_start[cell], cell_start[cell + 1]):
            t = cell_tris[c]
            # branch-free box test: 1.5x faster than short-circuit comparisons (PERFORMANCE.md)
            n += ((px >= cell_box[c, 0]) & (px <= cell_box[c, 1]) & (py >= cell_box[c, 2])
                  & (py <= cell_box[c, 3]) & (pz >= cell_box[c, 4]) & (pz <= cell_box[c, 5])
                  & (tri_body[t] != body))
        counts[s] = n
    return counts


@njit(cache=True, parallel=True, error_model="numpy")
def fill_candidates(x, tris, snodes, snode_body, tri_body, cell_start, cell_tris, cell_box,
                    origin, inv_cell, dims, inflate2, box_start):
    """The candidate triangles of each surface node, those within sqrt(inflate2) of it (of the
    box hits, counted by :func:`count_candidates` and laid out by box_start), with their
    distances at x, sorted by (body, triangle) so that each other body is one contiguous run;
    per node the number of candidates and of runs (distinct other bodies)."""
    cand_tri = np.empty(box_start[-1], dtype=np.int64)
    cand_dist = np.empty(box_start[-1])
    counts = np.zeros(snodes.shape[0], dtype=np.int64)
    runs = np.zeros(snodes.shape[0], dtype=np.int64)
    for s in prange(snodes.shape[0]):
        if box_start[s + 1] == box_start[s]:
            continue  # no box hit (most nodes away from other bodies): skip the cell scan
        node = snodes[s]
        px, py, pz = x[node, 0], x[node, 1], x[node, 2]
        body = snode_body[s]
        cell = _node_cell(x, node, origin, inv_cell, dims)
        first = box_start[s]
        pos = first
        for c in range(cell_start[cell], cell_start[cell + 1]):
            t = cell_tris[c]
            hit = ((px >= cell_box[c, 0]) & (px <= cell_box[c, 1]) & (py >= cell_box[c, 2])
                   & (py <= cell_box[c, 3]) & (pz >= cell_box[c, 4]) & (pz <= cell_box[c, 5])
                   & (tri_body[t] != body))
            if hit:
                d2 = _distance2(x, tris, t, px, py, pz)
                if d2 <= inflate2:
                    cand_tri[pos] = t
                    cand_dist[pos] = math.sqrt(d2)
                    pos += 1
        counts[s] = pos - first
        # stable insertion sort by body (triangles arrive in ascending order per cell)
        for i in range(first + 1, pos):
            t = cand_tri[i]
            d = cand_dist[i]
            j = i - 1
            while j >= first and tri_body[cand_tri[j]] > tri_body[t]:
                cand_tri[j + 1] = cand_tri[j]
                cand_dist[j + 1] = cand_dist[j]
                j -= 1
            cand_tri[j + 1] = t
            cand_dist[j + 1] = d
        r = 0
        for i in range(first, pos):
            r += (i == first) or (tri_body[cand_tri[i]] != tri_body[cand_tri[i - 1]])
        runs[s] = r
    return cand_tri, cand_dist, counts, runs


@njit(cache=True, error_model="numpy")
def compact_candidates(box_start, cand_start, cand_tri, cand_dist):
    """The candidates moved from their box-hit slots (box_start) to the CSR of cand_start."""
    out_tri = np.empty(cand_start[-1], dtype=np.int64)
    out_dist = np.empty(cand_start[-1])
    for s in range(cand_start.shape[0] - 1):
        for i in range(cand_start[s + 1] - cand_start[s]):
            out_tri[cand_start[s] + i] = cand_tri[box_start[s] + i]
            out_dist[cand_start[s] + i] = cand_dist[box_start[s] + i]
    return out_tri, out_dist


@njit(cache=True, error_model="numpy")
def fill_runs(cand_start, cand_tri, tri_body, node_run_start):
    """Runs of equal body: run_start (candidate index where each run begins, plus the end) and
    run_snode (the surface-node index that owns the run). Serial: one light pass over the
    candidates, cheaper than a parallel region on a shared machine."""
    n_runs = node_run_start[-1]
    run_start = np.empty(n_runs + 1, dtype=np.int64)
    run_snode = np.empty(n_runs, dtype=np.int64)
    run_start[n_runs] = cand_start[-1]
    for s in range(cand_start.shape[0] - 1):
        r = node_run_start[s]
        for i in range(cand_start[s], cand_start[s + 1]):
            if (i == cand_start[s]) or (tri_body[cand_tri[i]] != tri_body[cand_tri[i - 1]]):
                run_start[r] = i
                run_snode[r] = s
                r += 1
    return run_start, run_snode


@njit(cache=True, parallel=True, error_model="numpy")
def surface_travel(x, x_ref, x_last, snodes, moved, n_chunks):
    """(largest squared displacement of a surface node since the reference positions, largest
    displacement since x_last); x_last is updated to x and moved[s] set to each surface node's
    displacement since the reference positions. In ``n_chunks`` contiguous pieces on the
    threads (maxima are exact whatever the split): run serially it was a tenth of the contact's
    cost near full closure."""
    n = snodes.shape[0]
    per = -(-n // n_chunks)
    m_ref = np.zeros(n_chunks)
    m_last = np.zeros(n_chunks)
    for ch in prange(n_chunks):
        top_ref = 0.0
        top_last = 0.0
        for s in range(ch * per, min(n, (ch + 1) * per)):
            node = snodes[s]
            dx = x[node, 0] - x_ref[s, 0]
            dy = x[node, 1] - x_ref[s, 1]
            dz = x[node, 2] - x_ref[s, 2]
            d2 = dx * dx + dy * dy + dz * dz
            moved[s] = math.sqrt(d2)
            top_ref = max(top_ref, d2)
            dx = x[node, 0] - x_last[s, 0]
            dy = x[node, 1] - x_last[s, 1]
            dz = x[node, 2] - x_last[s, 2]
            top_last = max(top_last, dx * dx + dy * dy + dz * dz)
            x_last[s, 0] = x[node, 0]
            x_last[s, 1] = x[node, 1]
            x_last[s, 2] = x[node, 2]
        m_ref[ch] = top_ref
        m_last[ch] = top_last
    return m_ref.max(), math.sqrt(m_last.max())


@njit(cache=True, parallel=True, error_model="numpy")
def triangle_moves(tri_snode, moved, tri_moved):
    """The largest displacement of each triangle's vertices since the build (m), from the
    surface nodes' (tri_snode: the triangles' vertices as surface-node indices)."""
    for t in prange(tri_snode.shape[0]):
        tri_moved[t] = max(moved[tri_snode[t, 0]], max(moved[tri_snode[t, 1]],
                                                        moved[tri_snode[t, 2]]))


@njit(cache=True, error_model="numpy")
def grid_extent(x, tris, snodes):
    """(largest axis extent of each triangle's box, lower corner and upper corner of the
    surface nodes): what sizes the grid."""
    big = np.zeros(tris.shape[0])
    for t in range(tris.shape[0]):
        for d in range(3):
            u, v, w = x[tris[t, 0], d], x[tris[t, 1], d], x[tris[t, 2], d]
            big[t] = max(big[t], max(u, max(v, w)) - min(u, min(v, w)))
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for s in range(snodes.shape[0]):
        for d in range(3):
            lo[d] = min(lo[d], x[snodes[s], d])
            hi[d] = max(hi[d], x[snodes[s], d])
    return big, lo, hi


@njit(cache=True, error_model="numpy")
def tributary_areas(x, tris, snode_index):
    """A third of the area of each surface triangle to each of its nodes (m^2), per surface
    node (snode_index maps a node to its surface-node index)."""
    area = np.zeros(snode_index.max() + 1 if snode_index.shape[0] else 0)
    for t in range(tris.shape[0]):
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        e1x, e1y, e1z = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
        e2x, e2y, e2z = x[c, 0] - x[a, 0], x[c, 1] - x[a, 1], x[c, 2] - x[a, 2]
        nx = e1y * e2z - e1z * e2y
        ny = e1z * e2x - e1x * e2z
        nz = e1x * e2y - e1y * e2x
        third = math.sqrt(nx * nx + ny * ny + nz * nz) / 6.0
        area[snode_index[a]] += third
        area[snode_index[b]] += third
        area[snode_index[c]] += third
    return area


# ----------------------------------------------------------------------------------------------
# Narrow phase and assembly
# ----------------------------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def _alignment(x, ia, ib, ic, ux, uy, uz):
    """(q - p) . n / |n| for the face (ia, ib, ic): how squarely p lies behind it. Decides
    between faces at equal distance (a closest point on a shared edge or vertex) independently
    of the triangle numbering."""
    e1x, e1y, e1z = x[ib, 0] - x[ia, 0], x[ib, 1] - x[ia, 1], x[ib, 2] - x[ia, 2]
    e2x, e2y, e2z = x[ic, 0] - x[ia, 0], x[ic, 1] - x[ia, 1], x[ic, 2] - x[ia, 2]
    nx = e1y * e2z - e1z * e2y
    ny = e1z * e2x - e1x * e2z
    nz = e1x * e2y - e1y * e2x
    return (ux * nx + uy * ny + uz * nz) / math.sqrt(nx * nx + ny * ny + nz * nz)


@njit(cache=True, error_model="numpy")
def _pseudo_normal_part(x, ia, ib, ic, wa, wb, wc):
    """This face's share of the pseudo-normal at its closest point q (Baerentzen & Aanaes 2005):
    the unit normal, weighted by the face's angle at q when q is one of its vertices (1 inside
    the face or on an edge). The sign of (p - q) . (sum of the shares of all faces at q) tells
    inside from outside at edges and vertices, convex or concave alike."""
    e1x, e1y, e1z = x[ib, 0] - x[ia, 0], x[ib, 1] - x[ia, 1], x[ib, 2] - x[ia, 2]
    e2x, e2y, e2z = x[ic, 0] - x[ia, 0], x[ic, 1] - x[ia, 1], x[ic, 2] - x[ia, 2]
    nx = e1y * e2z - e1z * e2y
    ny = e1z * e2x - e1x * e2z
    nz = e1x * e2y - e1y * e2x
    inv = 1.0 / math.sqrt(nx * nx + ny * ny + nz * nz)
    weight = 1.0
    if wa == 1.0 or wb == 1.0 or wc == 1.0:
        if wa == 1.0:
            o, u, w = ia, ib, ic
        elif wb == 1.0:
            o, u, w = ib, ic, ia
        else:
            o, u, w = ic, ia, ib
        ux, uy, uz = x[u, 0] - x[o, 0], x[u, 1] - x[o, 1], x[u, 2] - x[o, 2]
        vx, vy, vz = x[w, 0] - x[o, 0], x[w, 1] - x[o, 1], x[w, 2] - x[o, 2]
        cosine = (ux * vx + uy * vy + uz * vz) / math.sqrt(
            (ux * ux + uy * uy + uz * uz) * (vx * vx + vy * vy + vz * vz))
        weight = math.acos(min(1.0, max(-1.0, cosine)))
    return nx * inv, ny * inv, nz * inv, weight


@njit(cache=True, parallel=True, error_model="numpy")
def narrow_phase(x, v, tris, tri_body, snodes, run_start, run_snode, cand_tri, k_node,
                 node_inv_mass, body_inv_mass_max, cap_coeff, reach2, friction, friction_velocity,
                 run_active, run_tri, run_cand, run_w, run_f, run_k, run_energy, run_power,
                 travel, run_clear_until, cand_dist, moved, tri_moved, cand_d2):
    """One contact record per run (surface node x other body): whether it is active, the face,
    the weights, the force on the node, the energy and the friction power. Parallel over runs,
    each run writing only its own record: race-free.

    cap_coeff = beta^2 / (2 dt_solid^2) (0 = no stiffness cap). travel: S, the summed largest
    surface-node displacement so far (m); run_clear_until: the S up to which each record is
    known to stay out of contact (module docstring, coherence skip; -inf = evaluate).
    cand_dist: each candidate's distance at the build (m); moved, tri_moved: each surface
    node's and each triangle's largest vertex displacement since the build (m); run_cand: on
    entry the candidate (index into cand_tri) nearest at the record's last evaluation (-1:
    none), on exit the nearest now, and run_tri its face; cand_d2: scratch, one per
    candidate."""
    tie_hi = 1.0 + TIE_TOLERANCE
    # a skipped face must be provably farther than the ties: a margin over round-off
    prune_hi = 1.0 + 1e3 * TIE_TOLERANCE
    reach = math.sqrt(reach2)
    for r in prange(run_snode.shape[0]):
        if travel < run_clear_until[r]:
            continue  # still clear since its last evaluation: inactive, record unchanged
        node = snodes[run_snode[r]]
        moved_p = moved[run_snode[r]]
        px, py, pz = x[node, 0], x[node, 1], x[node, 2]
        c0, c1 = run_start[r], run_start[r + 1]
        # Pass 1, the nearest distance. Seeded with the face that was nearest last time, the
        # others are skipped when they cannot be as near: a face at distance d from the node at
        # the build is now at least d - (the node's move + its vertices' largest move) away,
        # and a skipped face is farther than any tie. The nearest face's closest point is kept:
        # when it is the only one computed (most records), pass 2 recomputes nothing.
        best_d2 = np.inf
        best_c = -1
        n_computed = 0
        bwa = bwb = bwc = 0.0
        bqx = bqy = bqz = 0.0
        last_c = run_cand[r]
        if last_c >= 0:
            bwa, bwb, bwc, bqx, bqy, bqz = _closest_point(x, tris, cand_tri[last_c], px, py, pz)
            best_d2 = (bqx - px) ** 2 + (bqy - py) ** 2 + (bqz - pz) ** 2
            cand_d2[last_c] = best_d2
            best_c = last_c
            n_computed = 1
        for c in range(c0, c1):
            if c == last_c:
                continue
            t = cand_tri[c]
            bound = cand_dist[c] - moved_p - tri_moved[t]
            if bound > 0.0 and bound * bound > best_d2 * prune_hi:
                cand_d2[c] = np.inf
                continue
            wa, wb, wc, qx, qy, qz = _closest_point(x, tris, t, px, py, pz)
            d2 = (qx - px) ** 2 + (qy - py) ** 2 + (qz - pz) ** 2
            cand_d2[c] = d2
            n_computed += 1
            if d2 < best_d2:
                best_d2 = d2
                best_c = c
                bwa, bwb, bwc, bqx, bqy, bqz = wa, wb, wc, qx, qy, qz
        # Pass 2, the faces tied with the nearest (a closest point on a shared edge or vertex)
        # in triangle order: the pseudo-normal sums their shares, the force goes to the face p
        # lies most squarely behind, then the lowest index (the reference's rule).
        limit = best_d2 * tie_hi
        psx = psy = psz = 0.0
        if n_computed == 1:
            t = cand_tri[best_c]
            nx, ny, nz, weight = _pseudo_normal_part(x, tris[t, 0], tris[t, 1], tris[t, 2],
                                                     bwa, bwb, bwc)
            psx, psy, psz = weight * nx, weight * ny, weight * nz
        else:
            best_align = -np.inf
            best_c = -1
            for c in range(c0, c1):
                if not cand_d2[c] <= limit:
                    continue
                t = cand_tri[c]
                ia, ib, ic = tris[t, 0], tris[t, 1], tris[t, 2]
                wa, wb, wc, qx, qy, qz = _closest_point(x, tris, t, px, py, pz)
                align = _alignment(x, ia, ib, ic, qx - px, qy - py, qz - pz)
                nx, ny, nz, weight = _pseudo_normal_part(x, ia, ib, ic, wa, wb, wc)
                psx += weight * nx
                psy += weight * ny
                psz += weight * nz
                if align > best_align:
                    best_align = align
                    best_c = c
                    bwa, bwb, bwc = wa, wb, wc
                    bqx, bqy, bqz = qx, qy, qz
        best_t = cand_tri[best_c] if best_c >= 0 else -1
        run_cand[r] = best_c
        run_tri[r] = best_t
        run_active[r] = 0
        run_energy[r] = 0.0
        run_power[r] = 0.0
        run_clear_until[r] = -np.inf
        if best_t < 0:
            continue
        t = best_t
        ia, ib, ic = tris[t, 0], tris[t, 1], tris[t, 2]
        qx, qy, qz = bqx, bqy, bqz
        gap = math.sqrt(best_d2)
        if (px - qx) * psx + (py - qy) * psy + (pz - qz) * psz >= 0.0:
            # in front of the nearest feature of that body: outside it, by gap
            run_clear_until[r] = travel + 0.5 * gap
            continue
        if best_d2 > reach2:
            # behind it deeper than reach: ignored until it comes within reach
            run_clear_until[r] = travel + 0.5 * (gap - reach)
            continue
        k = k_node[node]
        if cap_coeff > 0.0:
            k = min(k, cap_coeff / (node_inv_mass[node] + body_inv_mass_max[tri_body[t]]))
        fx, fy, fz = k * (qx - px), k * (qy - py), k * (qz - pz)
        run_energy[r] = 0.5 * k * best_d2
        if friction > 0.0 and best_d2 > 0.0:
            ux, uy, uz = (qx - px) / gap, (qy - py) / gap, (qz - pz) / gap
            vx = v[node, 0] - (bwa * v[ia, 0] + bwb * v[ib, 0] + bwc * v[ic, 0])
            vy = v[node, 1] - (bwa * v[ia, 1] + bwb * v[ib, 1] + bwc * v[ic, 1])
            vz = v[node, 2] - (bwa * v[ia, 2] + bwb * v[ib, 2] + bwc * v[ic, 2])
            vn = vx * ux + vy * uy + vz * uz
            tx, ty, tz = vx - vn * ux, vy - vn * uy, vz - vn * uz
            scale = -friction * k * gap / math.sqrt(tx * tx + ty * ty + tz * tz
                                                    + friction_velocity * friction_velocity)
            fx += scale * tx
            fy += scale * ty
            fz += scale * tz
            run_power[r] = -scale * (tx * tx + ty * ty + tz * tz)
        run_active[r] = 1
        run_tri[r] = t
        run_k[r] = k
        run_w[r, 0], run_w[r, 1], run_w[r, 2] = bwa, bwb, bwc
        run_f[r, 0], run_f[r, 1], run_f[r, 2] = fx, fy, fz


@njit(cache=True, error_model="numpy")
def scatter_forces(force, tris, snodes, run_snode, run_active, run_tri, run_w, run_f,
                   run_energy, run_power):
    """Add the active records into force (serial: face nodes are shared between runs; the
    active records are few). Returns (energy, friction power, number of active records)."""
    energy = 0.0
    power = 0.0
    n_active = 0
    for r in range(run_snode.shape[0]):
        if run_active[r] == 0:
            continue
        node = snodes[run_snode[r]]
        t = run_tri[r]
        for d in range(3):
            f = run_f[r, d]
            force[node, d] += f
            force[tris[t, 0], d] -= run_w[r, 0] * f
            force[tris[t, 1], d] -= run_w[r, 1] * f
            force[tris[t, 2], d] -= run_w[r, 2] * f
        energy += run_energy[r]
        power += run_power[r]
        n_active += 1
    return energy, power, n_active


# ----------------------------------------------------------------------------------------------
# Set-up helpers (NumPy, once per mesh)
# ----------------------------------------------------------------------------------------------

def face_owners(tets, surface):
    """Index of the tetrahedron owning each surface triangle (matched by node set)."""
    tets = np.asarray(tets, dtype=np.int64)
    faces = np.concatenate([tets[:, [1, 2, 3]], tets[:, [0, 2, 3]], tets[:, [0, 1, 3]],
                            tets[:, [0, 1, 2]]])
    owner = np.tile(np.arange(len(tets)), 4)
    row = np.dtype((np.void, 3 * 8))
    face_keys = np.ascontiguousarray(np.sort(faces, axis=1)).view(row).ravel()
    surf_keys = np.ascontiguousarray(np.sort(np.asarray(surface, np.int64), axis=1)).view(row).ravel()
    order = np.argsort(face_keys, kind="stable")
    pos = np.minimum(np.searchsorted(face_keys[order], surf_keys), len(order) - 1)
    found = face_keys[order][pos] == surf_keys
    if not np.all(found):
        raise ValueError(f"surface triangle {int(np.flatnonzero(~found)[0])} is no face of a tet")
    return owner[order][pos]


def face_owner_volumes(nodes, tets, surface):
    """Volume (m^3) of the tetrahedron owning each surface triangle."""
    x = np.asarray(nodes, dtype=np.float64)[np.asarray(tets, np.int64)[face_owners(tets, surface)]]
    return np.abs(np.einsum("ij,ij->i", np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]),
                            x[:, 3] - x[:, 0])) / 6.0


def outward_surface(nodes, tets, surface):
    """The surface triangles reordered where needed so that their right-hand normal points
    away from the tet that owns them (the contact's inside test relies on it; a mesher's
    convention is not trusted)."""
    tets = np.asarray(tets, np.int64)
    tris = np.array(surface, dtype=np.int64, copy=True)
    x = np.asarray(nodes, dtype=np.float64)
    owner_tets = tets[face_owners(tets, tris)]
    # the owner's fourth node: the one not on the face
    on_face = (owner_tets[:, :, None] == tris[:, None, :]).any(axis=2)
    opposite = owner_tets[~on_face]
    a, b, c = x[tris[:, 0]], x[tris[:, 1]], x[tris[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), x[opposite] - a) > 0
    tris[inward] = tris[inward][:, [0, 2, 1]]
    return tris


def node_stiffness(tris, k_face, n_nodes):
    """Penalty stiffness of each surface node (N/m): the mean of its own faces' k_face (0 for
    nodes off the surface). A node keeps its k whichever face of the other body it meets, so
    the energy 1/2 k g^2 stays continuous when the nearest face changes; a per-face k jumps
    there and, in a graded mesh, pumps energy in (measured: a Hertz run gained 2x the penalty
    energy through 2000 such switches)."""
    total = np.bincount(tris.ravel(), np.repeat(k_face, 3), minlength=n_nodes)
    count = np.bincount(tris.ravel(), minlength=n_nodes)
    return np.where(count > 0, total / np.maximum(count, 1), 0.0)


def triangle_areas(x, tris):
    a, b, c = x[tris[:, 0]], x[tris[:, 1]], x[tris[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def face_stiffness(nodes, tets, surface, bulk_modulus, penalty_scale=0.1):
    """LS-DYNA's default penalty stiffness of a solid segment, k = SLSFAC K A^2 / V (N/m).

    bulk_modulus: Pa, a number or one value per surface triangle."""
    area = triangle_areas(np.asarray(nodes, np.float64), np.asarray(surface, np.int64))
    return penalty_scale * np.asarray(bulk_modulus, np.float64) * area ** 2 / \
        face_owner_volumes(nodes, tets, surface)


@dataclass(frozen=True)
class ContactStats:
    """Contact statistics at the state of the last :meth:`GrainContact.add_forces`."""
    body_pairs: int          # distinct unordered body pairs in contact
    contact_nodes: int       # distinct surface nodes in contact with some other body
    area: float              # m^2, tributary area of contacting nodes / 2 (both sides counted)
    records: int             # active node-body springs (a node may touch several bodies)
    energy: float            # J, penalty energy 1/2 k g^2 summed
    rebuilds: int            # broad-phase builds so far


class GrainContact:
    """Penalty contact between the bodies of a grain mesh; see the module docstring.

    tris (n_tris, 3) surface triangles (outward by the right-hand rule), tri_body their body,
    node_body (n_nodes,), k_face (n_tris,) N/m (see :func:`face_stiffness`), node_mass (n_nodes,)
    kg (lumped), element_size h (m) scaling reach and margin, dt_solid the solid's stable time
    step (s; None = no stiffness cap). The remaining arguments are the ``contact`` config keys.
    """

    def __init__(self, tris, tri_body, node_body, k_face, node_mass, element_size, *,
                 dt_solid=None, max_omega_dt=0.8, friction=0.0, friction_velocity=1e-3,
                 penetration_limit=0.5, search_margin=0.3):
        self.tris = np.ascontiguousarray(tris, dtype=np.int64)
        self.tri_body = np.ascontiguousarray(tri_body, dtype=np.int64)
        self.node_body = np.ascontiguousarray(node_body, dtype=np.int64)
        self.k_face = np.ascontiguousarray(k_face, dtype=np.float64)
        node_mass = np.asarray(node_mass, dtype=np.float64)
        if np.any(node_mass[self.tris] <= 0):
            raise ValueError("contact: every surface node needs a positive lumped mass")
        with np.errstate(divide="ignore"):
            self.node_inv_mass = np.where(node_mass > 0, 1.0 / node_mass, 0.0)
        self.k_node = node_stiffness(self.tris, self.k_face, len(self.node_body))
        n_bodies = int(self.tri_body.max()) + 1 if len(self.tri_body) else 0
        self.body_inv_mass_max = np.zeros(n_bodies)
        np.maximum.at(self.body_inv_mass_max, self.tri_body.repeat(3),
                      self.node_inv_mass[self.tris.ravel()])
        self.snodes = np.unique(self.tris)
        self.snode_body = self.node_body[self.snodes]
        self._snode_index = np.full(len(self.node_body), -1, dtype=np.int64)
        self._snode_index[self.snodes] = np.arange(len(self.snodes))
        self._tri_snode = self._snode_index[self.tris]
        self.element_size = float(element_size)
        self.reach = penetration_limit * self.element_size
        self.margin = search_margin * self.element_size
        self.max_omega_dt = float(max_omega_dt)
        self.friction = float(friction)
        self.friction_velocity = float(friction_velocity)
        self.set_solid_time_step(dt_solid)
        self.rebuilds = 0
        self.records = 0
        self.energy = 0.0
        self.friction_power = 0.0
        self.friction_work = 0.0
        self._x_build = None
        #: skip records known to be clear (module docstring); False evaluates every record
        #: every step (the reference the tests compare the skip against)
        self.coherence_skip = True
        self.travel = 0.0
        #: pieces of the per-step surface-travel loop, one per configured numba thread (its
        #: maxima are exact whatever the split)
        self._chunks = max(1, int(numba.config.NUMBA_NUM_THREADS))

    @classmethod
    def from_mesh(cls, mesh, node_mass, bulk_modulus, config, *, dt_solid=None, nodes=None):
        """From a :class:`~porous_eos.meshing.model.GrainMesh`, the lumped masses (kg), the
        grains' bulk modulus (Pa) and the ``contact`` config section. ``nodes`` (default the
        mesh's) are the reference positions that define A and V in the stiffness. The surface
        is re-oriented outward from its owner tets (:func:`outward_surface`). ``dt_solid``: the
        solid's stable step min(l/c), s (see the module docstring); None leaves k uncapped."""
        nodes = mesh.nodes if nodes is None else nodes
        surface = outward_surface(nodes, mesh.tets, mesh.surface)
        k_face = face_stiffness(nodes, mesh.tets, surface, bulk_modulus, config.penalty_scale)
        return cls(surface, mesh.surface_body, mesh.node_body, k_face, node_mass,
                   surface_element_size(nodes, surface), dt_solid=dt_solid,
                   max_omega_dt=config.max_omega_dt, friction=config.friction,
                   friction_velocity=config.friction_velocity,
                   penetration_limit=config.penetration_limit,
                   search_margin=config.search_margin)

    def set_solid_time_step(self, dt_solid):
        """The solid's stable step (s) that bounds the springs; None removes the cap."""
        self.dt_solid = None if dt_solid is None else float(dt_solid)
        self._cap_coeff = 0.0 if dt_solid is None else \
            self.max_omega_dt ** 2 / (2.0 * self.dt_solid ** 2)

    # ---- broad phase ----------------------------------------------------------------------
    def rebuild(self, x):
        """Build the grid and the candidate lists at positions x."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        inflate = self.reach + self.margin
        extents, origin, top = grid_extent(x, self.tris, self.snodes)
        # A cell of the median widened triangle box: each triangle is registered in every cell
        # its box touches, so any size is correct; sized on the largest box (a few cut-face
        # triangles reach 4 h), one cell held ~900 boxes in a dense RVE and every node scanned
        # them all (the rebuild took 6x a whole step). Smaller cells bin more slowly (serial)
        # than they save in box tests.
        cell = float(np.median(extents)) + 2.0 * inflate if len(extents) else 1.0
        extent = top - origin
        max_cells = max(_MAX_CELLS_PER_NODE * len(self.snodes), 4096)
        while np.prod(np.floor(extent / cell) + 1) > max_cells:
            cell *= 1.25
        dims = (np.floor(extent / cell) + 1).astype(np.int64)
        cell_start, cell_tris, cell_box = bin_triangles(x, self.tris, inflate, origin,
                                                        1.0 / cell, dims)
        box_hits = count_candidates(x, self.snodes, self.snode_body, self.tri_body, cell_start,
                                    cell_tris, cell_box, origin, 1.0 / cell, dims)
        box_start = np.concatenate(([0], np.cumsum(box_hits)))
        cand_tri, cand_dist, counts, runs = fill_candidates(
            x, self.tris, self.snodes, self.snode_body, self.tri_body, cell_start, cell_tris,
            cell_box, origin, 1.0 / cell, dims, inflate ** 2, box_start)
        self.cand_start = np.concatenate(([0], np.cumsum(counts)))
        self.cand_tri, self.cand_dist = compact_candidates(box_start, self.cand_start, cand_tri,
                                                           cand_dist)
        self.cand_d2 = np.empty(len(self.cand_tri))
        node_run_start = np.concatenate(([0], np.cumsum(runs)))
        self.run_start, self.run_snode = fill_runs(self.cand_start, self.cand_tri,
                                                   self.tri_body, node_run_start)
        n_runs = len(self.run_snode)
        self.run_active = np.zeros(n_runs, dtype=np.uint8)
        self.run_tri = np.full(n_runs, -1, dtype=np.int64)
        self.run_cand = np.full(n_runs, -1, dtype=np.int64)
        self.run_w = np.zeros((n_runs, 3))
        self.run_f = np.zeros((n_runs, 3))
        self.run_k = np.zeros(n_runs)
        self.run_energy = np.zeros(n_runs)
        self.run_power = np.zeros(n_runs)
        self.run_clear_until = np.full(n_runs, -np.inf)
        self.snode_area = tributary_areas(x, self.tris, self._snode_index)
        self._x_build = x[self.snodes]
        self._x_last = self._x_build.copy()
        self.snode_moved = np.zeros(len(self.snodes))
        self.tri_moved = np.zeros(len(self.tris))
        self.travel = 0.0
        self.rebuilds += 1

    # ---- per step ---------------------------------------------------------------------------
    #: key of this term's state in the solver's checkpoint (FemState.terms)
    name = "contact"

    def add_forces(self, x, v, force, dt=0.0, time=0.0):
        """Add the contact forces at positions x, velocities v (n_nodes, 3) into ``force``
        (in place, N); returns the penalty energy (J). ``dt`` (s) integrates friction work.
        The signature of the solver's extra force terms (porous_eos/fem/solver.py); ``time``
        is not used (the forces depend on the state only)."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        v = np.ascontiguousarray(v, dtype=np.float64)
        if self._x_build is None:
            self.rebuild(x)
        else:
            moved2, step = surface_travel(x, self._x_build, self._x_last, self.snodes,
                                          self.snode_moved, self._chunks)
            if moved2 > (0.5 * self.margin) ** 2:
                self.rebuild(x)
            else:
                self.travel += step
                triangle_moves(self._tri_snode, self.snode_moved, self.tri_moved)
        if not self.coherence_skip:
            self.run_clear_until.fill(-np.inf)
        narrow_phase(x, v, self.tris, self.tri_body, self.snodes, self.run_start, self.run_snode,
                     self.cand_tri, self.k_node, self.node_inv_mass, self.body_inv_mass_max,
                     self._cap_coeff,
                     self.reach ** 2, self.friction, self.friction_velocity, self.run_active,
                     self.run_tri, self.run_cand, self.run_w, self.run_f, self.run_k,
                     self.run_energy,
                     self.run_power, self.travel, self.run_clear_until, self.cand_dist,
                     self.snode_moved, self.tri_moved, self.cand_d2)
        energy, power, self.records = scatter_forces(
            force, self.tris, self.snodes, self.run_snode, self.run_active, self.run_tri,
            self.run_w, self.run_f, self.run_energy, self.run_power)
        self.energy = energy
        self.friction_power = power
        self.friction_work += power * dt
        return energy

    def state_arrays(self) -> dict:
        """What a checkpoint must keep: the forces depend on x alone (the candidate lists hold
        every pair within reach whatever the build positions), so only the counters."""
        return {"friction_work": np.array([self.friction_work]),
                "rebuilds": np.array([self.rebuilds], dtype=np.int64)}

    def restore_state(self, arrays: dict):
        self.friction_work = float(np.asarray(arrays["friction_work"])[0])
        self.rebuilds = int(np.asarray(arrays["rebuilds"])[0])
        self._x_build = None  # rebuilt at the next step

    def stats(self) -> ContactStats:
        active = self.run_active.astype(bool) if self._x_build is not None else np.zeros(0, bool)
        snode = np.unique(self.run_snode[active]) if active.any() else np.zeros(0, np.int64)
        if active.any():
            a = self.snode_body[self.run_snode[active]]
            b = self.tri_body[self.run_tri[active]]
            pairs = len(np.unique(np.minimum(a, b) * (self.tri_body.max() + 1) + np.maximum(a, b)))
        else:
            pairs = 0
        return ContactStats(body_pairs=int(pairs), contact_nodes=len(snode),
                            area=float(self.snode_area[snode].sum() / 2.0) if len(snode) else 0.0,
                            records=int(active.sum()), energy=float(self.energy),
                            rebuilds=self.rebuilds)

    def contacts(self):
        """Active records as (surface node, triangle, gap m, k N/m), sorted by (node, body):
        the same list the NumPy reference returns."""
        if self._x_build is None:
            return []
        return [(int(self.snodes[self.run_snode[r]]), int(self.run_tri[r]),
                 math.sqrt(2.0 * self.run_energy[r] / self.run_k[r]), float(self.run_k[r]))
                for r in np.flatnonzero(self.run_active)]


def surface_element_size(nodes, surface) -> float:
    """Median edge length of the surface triangles (m): the h that scales reach and margin."""
    x = np.asarray(nodes, dtype=np.float64)
    tris = np.asarray(surface, dtype=np.int64)
    edges = np.concatenate([x[tris[:, 1]] - x[tris[:, 0]], x[tris[:, 2]] - x[tris[:, 1]],
                            x[tris[:, 0]] - x[tris[:, 2]]])
    return float(np.median(np.linalg.norm(edges, axis=1)))
