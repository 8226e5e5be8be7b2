"""Edge-to-edge contact: the crossings of faceted surfaces that node-to-surface cannot see.

Two faceted surfaces pressed together can interleave with every node of each on or outside the
other: a ridge of one grain's mesh passes under a ridge of the other's, between their nodes
(egg-crate crossings). Node-to-surface contact gives no force there. Near pore closure this lets
grains overlap by percents of the box while no node lies deeper than the penalty's own gap
(validation/contact_closure.py measures it).

* **Which pairs.** A surface edge of body A and one of another body B whose closest points
  p_A, p_B (of the two lines) lie inside both segments, with d = p_B - p_A no longer than
  ``reach`` (``contact.edge_penetration_limit`` h), and crossed: p_B behind the planes of both
  faces that share A's edge, and p_A behind both of B's. Behind both planes of an edge's
  two faces is inside the body near that edge, away from its ends, whatever its dihedral
  angle (the inside of a convex edge is the wedge, of a concave one more than it); near the
  ends the weight below takes over. Nearly parallel edges (|e_A x e_B|^2 < 1e-6 |e_A|^2 |e_B|^2) are left to
  node-to-surface, whose nodes then meet the other's faces.
* **Weight.** Nearer an end than |d| the other faces around that end's vertex decide whether
  p_B is inside A, and with d along a face's plane the plane test says little: such crossings
  are left to node-to-surface (their node meets the other's face). A weight w ramps from 0 to
  1 as the distance of p_A and p_B from their ends over |d| goes from END_RATIO to
  END_RATIO + 1 and as their depth below the other edge's face planes over |d| goes from
  PLANE_RATIO to 2 PLANE_RATIO: a pair switches on and off without a jump in its force (a
  hard switch kicks the nodes of a crossing found already deep).
* **Force.** A spring of zero length between p_A and p_B: w F d/|d| on p_A, its opposite on
  p_B (F = k |d| for a linear spring; law.py), shared by each edge's two nodes with the
  segment parameters (1 - s, s) and (1 - t, t). p_A and p_B are the closest points, so where
  w = 1 it is -dE/dx of the spring's energy E(|d|); the pair's forces are collinear and
  opposite (no net force or moment). It vanishes as the edges touch, so it is continuous
  where a crossing starts. In the ramps the work of -E grad w is left
  out (of order |d| / h of the spring's own); the solver measures the work the forces do, so
  the energy balance shows it.
* **Stiffness.** The spring of the softer of the two edges, an edge's being that of its softer
  end node (the node-to-surface rule, contact/__init__.py; softer at no load, a rough layer
  included): its penalty and layer, with the node springs' force law (law.py) and cap:
  omega dt_solid <= beta / sqrt(2) with omega^2 = dF/d|d| (1/m_A + 1/m_B), m the lighter end
  of each edge.
* **Lists.** Pairs within reach + margin (exact segment distance) of one build, kept while no
  surface node has moved margin/2 since: a segment distance changes by at most the two
  segments' largest moves, so no pair within reach is missed. The builds are the node-to-surface
  lists' (grain_contact.py). A pair found farther than reach is skipped until the surface has
  travelled half the excess (the node records' coherence skip, narrow_phase.py): the same
  forces as evaluating every pair every step.
* **Frictionless**: friction acts in the node-to-surface records only.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange
from scipy.spatial import cKDTree

from .closest_point import face_normal
from .law import initial_stiffness, spring_force

#: 1 - cos^2 of the angle below which two edges count as parallel (left to node-to-surface)
PARALLEL_SINE2 = 1e-6
#: a crossing's weight ramps from 0 to 1 as (distance of p_A, p_B from their ends) / |d| goes
#: from END_RATIO to END_RATIO + 1, and as (depth below the faces' planes) / |d| goes from
#: PLANE_RATIO to 2 PLANE_RATIO
END_RATIO = 1.0
PLANE_RATIO = 0.25


class SurfaceEdges(NamedTuple):
    """The edges of closed oriented surfaces, each once."""
    nodes: np.ndarray       # (n_edges, 2) int64, node indices (the lower first)
    faces: np.ndarray       # (n_edges, 2) int64, the two triangles sharing the edge
    body: np.ndarray        # (n_edges,) int64
    k: np.ndarray           # (n_edges,) N/m, the penalty of its softer end
    k_layer: np.ndarray     # (n_edges,) N/m, that end's rough layer (0: none)
    inv_mass: np.ndarray    # (n_edges,) 1/kg, of its lighter end


class EdgePairs(NamedTuple):
    """The candidate edge pairs of one build and their evaluation (one row per pair)."""
    pairs: np.ndarray       # (n_pairs, 2) int64, edge indices (A, B), different bodies
    k: np.ndarray           # (n_pairs,) N/m, the penalty of the softer edge
    k_layer: np.ndarray     # (n_pairs,) N/m, its rough layer (0: none)
    cap: np.ndarray         # (n_pairs,) N/m, the stable step's bound on the tangent (inf: none)
    active: np.ndarray      # (n_pairs,) uint8, 1 = crossed now
    st: np.ndarray          # (n_pairs, 2) the segment parameters (s, t) of p_A, p_B
    f: np.ndarray           # (n_pairs, 3) N, force on p_A (p_B gets its opposite)
    energy: np.ndarray      # (n_pairs,) J, w E(|d|)
    k_tangent: np.ndarray   # (n_pairs,) N/m, w dF/d|d|
    clear_until: np.ndarray  # (n_pairs,) m, travel up to which the pair stays out of reach


def surface_edges(tris, tri_body, k_node, node_inv_mass, k_layer=None) -> SurfaceEdges:
    """The edges of surface triangles ``tris`` (each body's surface closed: every edge shared
    by exactly two triangles), with the nodes' penalty stiffness (N/m), inverse masses (1/kg)
    and rough layers (N/m; None: smooth)."""
    tris = np.asarray(tris, dtype=np.int64)
    ends = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    face = np.tile(np.arange(len(tris), dtype=np.int64), 3)
    ends = np.sort(ends, axis=1)
    order = np.lexsort((ends[:, 1], ends[:, 0]))
    ends, face = ends[order], face[order]
    first = np.flatnonzero(np.all(ends[1:] == ends[:-1], axis=1))
    if 2 * len(first) != len(ends) or np.any(np.diff(first) < 2):
        raise ValueError("edge contact: the surface is not closed (an edge not shared by "
                         "exactly two triangles)")
    nodes = np.ascontiguousarray(ends[first])
    k_node, node_inv_mass = np.asarray(k_node), np.asarray(node_inv_mass)
    k_layer = np.zeros(len(k_node)) if k_layer is None else np.asarray(k_layer, np.float64)
    softer = _softer(k_node, k_layer, nodes)
    return SurfaceEdges(nodes=nodes,
                        faces=np.ascontiguousarray(np.column_stack([face[first],
                                                                    face[first + 1]])),
                        body=np.asarray(tri_body, dtype=np.int64)[face[first]],
                        k=k_node[softer], k_layer=k_layer[softer],
                        inv_mass=np.maximum(node_inv_mass[nodes[:, 0]],
                                            node_inv_mass[nodes[:, 1]]))


@njit(cache=True, error_model="numpy")
def _dots(x, a0, a1, b0, b1):
    """With d1 = x_a1 - x_a0, d2 = x_b1 - x_b0, r = x_a0 - x_b0: d1.d1, d1.d2, d1.r, d2.d2,
    d2.r, the products that place the closest points of the two lines (Ericson 2005, 5.1.9)."""
    d1x, d1y, d1z = x[a1, 0] - x[a0, 0], x[a1, 1] - x[a0, 1], x[a1, 2] - x[a0, 2]
    d2x, d2y, d2z = x[b1, 0] - x[b0, 0], x[b1, 1] - x[b0, 1], x[b1, 2] - x[b0, 2]
    rx, ry, rz = x[a0, 0] - x[b0, 0], x[a0, 1] - x[b0, 1], x[a0, 2] - x[b0, 2]
    return (d1x * d1x + d1y * d1y + d1z * d1z, d1x * d2x + d1y * d2y + d1z * d2z,
            d1x * rx + d1y * ry + d1z * rz, d2x * d2x + d2y * d2y + d2z * d2z,
            d2x * rx + d2y * ry + d2z * rz)


@njit(cache=True, error_model="numpy")
def _point_on(x, a0, a1, s):
    """x_a0 + s (x_a1 - x_a0)."""
    return (x[a0, 0] + s * (x[a1, 0] - x[a0, 0]), x[a0, 1] + s * (x[a1, 1] - x[a0, 1]),
            x[a0, 2] + s * (x[a1, 2] - x[a0, 2]))


@njit(cache=True, error_model="numpy")
def segment_distance2(x, a0, a1, b0, b1):
    """Squared distance (m^2) of the segments x[a0] x[a1] and x[b0] x[b1] (Ericson 2005,
    5.1.9); scalar arithmetic, no temporary arrays (it runs once per pair and step)."""
    a, b, c, e, f = _dots(x, a0, a1, b0, b1)
    denom = a * e - b * b
    s = min(1.0, max(0.0, (b * f - c * e) / denom)) if denom > 0.0 else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t = 0.0
        s = min(1.0, max(0.0, -c / a))
    elif t > 1.0:
        t = 1.0
        s = min(1.0, max(0.0, (b - c) / a))
    pax, pay, paz = _point_on(x, a0, a1, s)
    pbx, pby, pbz = _point_on(x, b0, b1, t)
    return (pax - pbx) ** 2 + (pay - pby) ** 2 + (paz - pbz) ** 2


@njit(cache=True, parallel=True, error_model="numpy")
def _pair_distance2(x, ends, pairs, out):
    for r in prange(pairs.shape[0]):
        a, b = pairs[r, 0], pairs[r, 1]
        out[r] = segment_distance2(x, ends[a, 0], ends[a, 1], ends[b, 0], ends[b, 1])


def _softer(k, k_layer, ends):
    """Of each row's two ends (indices into k and k_layer), the one whose spring is softer at
    no load (the first on a tie): the spring an edge takes from its two end nodes, and an
    edge pair from its two edges."""
    soft = initial_stiffness(k, k_layer)
    return np.where(soft[ends[:, 1]] < soft[ends[:, 0]], ends[:, 1], ends[:, 0])


def build_edge_pairs(x, edges: SurfaceEdges, inflate, cap_coeff) -> EdgePairs:
    """The pairs of edges of different bodies within ``inflate`` (m) of each other at x, with
    their springs (cap_coeff = beta^2 / (2 dt_solid^2); 0 = no cap)."""
    ends = edges.nodes
    start, step = x[ends[:, 0]], x[ends[:, 1]] - x[ends[:, 0]]
    length = np.linalg.norm(step, axis=1)
    # points along each edge, every point of it within spacing/2 of one: two edges within
    # inflate have points within inflate + spacing (a few cut-face edges are 4 h long, so
    # their midpoints alone would need a search radius of all of that)
    spacing = 0.5 * float(np.median(length)) if len(length) else 1.0
    count = np.maximum(1, np.ceil(length / spacing)).astype(np.int64)
    owner = np.repeat(np.arange(len(ends)), count)
    first = np.cumsum(count) - count
    along = (np.arange(len(owner)) - first[owner] + 0.5) / count[owner]
    points = start[owner] + along[:, None] * step[owner]
    near = cKDTree(points).query_pairs(inflate + spacing, output_type="ndarray")
    a, b = owner[near[:, 0]], owner[near[:, 1]]
    keep = edges.body[a] != edges.body[b]
    a, b = np.minimum(a[keep], b[keep]), np.maximum(a[keep], b[keep])
    key = np.unique(a * len(ends) + b)
    near = np.ascontiguousarray(np.column_stack([key // len(ends), key % len(ends)]),
                                dtype=np.int64)
    d2 = np.empty(len(near))
    _pair_distance2(x, ends, near, d2)
    pairs = np.ascontiguousarray(near[d2 <= inflate * inflate])
    softer = _softer(edges.k, edges.k_layer, pairs)
    n = len(pairs)
    cap = cap_coeff / (edges.inv_mass[pairs[:, 0]] + edges.inv_mass[pairs[:, 1]]) \
        if cap_coeff > 0.0 else np.full(n, np.inf)
    return EdgePairs(pairs=pairs, k=np.ascontiguousarray(edges.k[softer]),
                     k_layer=np.ascontiguousarray(edges.k_layer[softer]),
                     cap=np.ascontiguousarray(cap, dtype=np.float64),
                     active=np.zeros(n, np.uint8), st=np.zeros((n, 2)), f=np.zeros((n, 3)),
                     energy=np.zeros(n), k_tangent=np.zeros(n),
                     clear_until=np.full(n, -np.inf))


@njit(cache=True, error_model="numpy")
def _ramp(u):
    return min(1.0, max(0.0, u))


@njit(cache=True, error_model="numpy")
def _height(x, tris, t, px, py, pz):
    """(p - a) . n of triangle t, a its first vertex, n its outward unit normal: negative
    when p lies behind its plane (m)."""
    a = tris[t, 0]
    nx, ny, nz = face_normal(x, a, tris[t, 1], tris[t, 2])
    return ((px - x[a, 0]) * nx + (py - x[a, 1]) * ny + (pz - x[a, 2]) * nz) \
        / np.sqrt(nx * nx + ny * ny + nz * nz)


@njit(cache=True, parallel=True, error_model="numpy")
def evaluate_edge_pairs(x, tris, ends, faces, pairs, k, k_layer, closure, cap, reach2, active,
                        st, f, energy, k_tangent, travel, clear_until):
    """Each pair's state at positions x (module docstring), written into its own row of
    active, st, f, energy and k_tangent: race-free in parallel. k, k_layer, cap: each pair's
    penalty, layer and cap, closure the layers' largest closure (law.py). A pair found farther
    than reach (segment distance g) cannot come within it before the surface has travelled
    (g - reach) / 2
    (``travel``: the summed largest surface-node move since the build, m): it is skipped
    until then (``clear_until``, m; -inf evaluates it)."""
    reach = np.sqrt(reach2)
    for r in prange(pairs.shape[0]):
        active[r] = 0
        energy[r] = 0.0
        if travel < clear_until[r]:
            continue
        clear_until[r] = -np.inf
        ea, eb = pairs[r, 0], pairs[r, 1]
        a0, a1, b0, b1 = ends[ea, 0], ends[ea, 1], ends[eb, 0], ends[eb, 1]
        aa, bb, cc, ee, ff = _dots(x, a0, a1, b0, b1)
        denom = aa * ee - bb * bb
        if denom <= PARALLEL_SINE2 * aa * ee:
            continue
        s = (bb * ff - cc * ee) / denom
        t = (aa * ff - bb * cc) / denom
        if s <= 0.0 or s >= 1.0 or t <= 0.0 or t >= 1.0:
            # an end is nearest (a node-to-surface case): out of reach until it comes nearer
            g = np.sqrt(segment_distance2(x, a0, a1, b0, b1))
            if g > reach:
                clear_until[r] = travel + 0.5 * (g - reach)
            continue
        pax, pay, paz = _point_on(x, a0, a1, s)
        pbx, pby, pbz = _point_on(x, b0, b1, t)
        dx, dy, dz = pbx - pax, pby - pay, pbz - paz
        g2 = dx * dx + dy * dy + dz * dz
        if g2 > reach2:
            clear_until[r] = travel + 0.5 * (np.sqrt(g2) - reach)
            continue
        # the weight: 0 nearer an end than deep (the end vertex's other faces decide there:
        # node-to-surface) or with d along a face's plane, 1 well inside both; in between a
        # ramp, so that a pair switches on and off without a jump in its force
        g = np.sqrt(g2)
        if g == 0.0:
            continue
        end_ratio = min(min(s, 1.0 - s) * np.sqrt(aa), min(t, 1.0 - t) * np.sqrt(ee)) / g
        below = np.inf     # the shallowest of p_B below A's two face planes, p_A below B's
        for j in range(2):
            below = min(below, -_height(x, tris, faces[ea, j], pbx, pby, pbz),
                        -_height(x, tris, faces[eb, j], pax, pay, paz))
        weight = _ramp(end_ratio - END_RATIO) * _ramp((below / g - PLANE_RATIO) / PLANE_RATIO)
        if weight <= 0.0:
            continue
        active[r] = 1
        st[r, 0], st[r, 1] = s, t
        _, spring_energy, secant, tangent = spring_force(g, k[r], k_layer[r], closure, cap[r])
        kw = secant * weight
        f[r, 0], f[r, 1], f[r, 2] = kw * dx, kw * dy, kw * dz
        energy[r] = weight * spring_energy
        k_tangent[r] = weight * tangent


@njit(cache=True, error_model="numpy")
def scatter_edge_forces(force, ends, pairs, active, st, f, energy):
    """Add the crossed pairs' forces into ``force`` (N, in place; serial, in pair order: nodes
    are shared between pairs). Returns (energy J, number of crossed pairs)."""
    total = 0.0
    n_active = 0
    for r in range(pairs.shape[0]):
        if active[r] == 0:
            continue
        ea, eb = pairs[r, 0], pairs[r, 1]
        s, t = st[r, 0], st[r, 1]
        for d in range(3):
            fa = f[r, d]
            force[ends[ea, 0], d] += (1.0 - s) * fa
            force[ends[ea, 1], d] += s * fa
            force[ends[eb, 0], d] -= (1.0 - t) * fa
            force[ends[eb, 1], d] -= t * fa
        total += energy[r]
        n_active += 1
    return total, n_active


def edge_springs(edges: SurfaceEdges, state: EdgePairs):
    """The crossed pairs as springs of the static tangent (contact/stiffness.py): nodes (n, 4)
    (A's two ends, B's two), coefficients (n, 4) with d = sum c_i x_i, k (n,) N/m."""
    on = np.flatnonzero(state.active)
    pairs = state.pairs[on]
    nodes = np.column_stack([edges.nodes[pairs[:, 0]], edges.nodes[pairs[:, 1]]])
    s, t = state.st[on, 0], state.st[on, 1]
    coef = np.column_stack([-(1.0 - s), -s, 1.0 - t, t])
    return nodes.astype(np.int64), coef, state.k_tangent[on].copy()

