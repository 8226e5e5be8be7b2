"""Plain NumPy reference of the grain-grain penalty contact (:mod:`porous_eos.fem.contact`).

Brute force, no broad phase: every surface node is tested against every surface triangle of
every other body. Slow (O(nodes x triangles)) and meant only for tests, which compare the numba
kernels against it on random configurations. The rules it implements are the contract:

* For a surface node p of body A and each other body B: among B's triangles at distance
  <= ``reach`` from p, the nearest one (closest point by Ericson's region method; ties within
  a relative 1e-9 go to the face p lies most squarely behind, the largest (q - p) . n/|n|,
  then to the lowest triangle index) carries the force. p is in contact with B when it lies
  behind B's surface at q, (p - q) . n_psi < 0, with n_psi the angle-weighted pseudo-normal
  of the faces tied at q (their unit normals, weighted by their angle at q when q is a vertex).
* The gap is g = |q - p|, the spring k = min(k_node[p], cap) with
  cap = beta^2 / (2 dt^2 (1/m_p + 1/m_B)), m_B the lightest surface node of body B; the force
  on p is
  k (q - p) (the closest-point direction, which is the face normal inside the face), and
  -w_i k (q - p) goes to the face's node i with the barycentric weights w of q. Forces sum to
  zero and, as q = sum w_i x_i and the force is parallel to q - p, so do their moments.
  With a rough layer (k_layer[p] > 0) the force's size is F(g) of :func:`normal_force`
  instead, the cap bounding its tangent, and k its secant F / g.
* Energy 1/2 k g^2 per node-body contact (with a closing layer :func:`normal_force`'s); -dE/dp
  is the force (q is the closest point, so the derivative of g does not involve dq/dp).
* Optional regularised Coulomb friction: with the relative velocity v_r = v_p - sum w_i v_i and
  its tangential part v_t, F_t = -mu k g v_t / sqrt(|v_t|^2 + v_eps^2), applied like the normal
  force; the dissipated power -F_t . v_t >= 0 (the velocity law).
* Or Coulomb friction with a stick spring (the spring law, stick_ratio > 0): each node-body
  contact keeps a stick force s on p (zero when the contact starts, dropped when it ends).
  Each step s is turned into the plane normal to n = (q - p)/g with its length kept, loaded
  by -k_t v_t dt (k_t = stick_ratio k, v_t dt the relative tangential move since the last
  step), and scaled back to mu k g where longer (a slip, which dissipates
  mu k g (|trial| - mu k g) / k_t); applied like the normal force, stored energy |s|^2 / 2 k_t.
  With a rough layer k_t = stick_ratio dF/dg.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

#: Region codes of the closest point on a triangle (a, b, c) (Ericson, Real-Time Collision
#: Detection, 2005, section 5.1.5): the face, three vertices, three edges.
FACE, VERTEX_A, VERTEX_B, VERTEX_C, EDGE_AB, EDGE_BC, EDGE_CA = range(7)

#: Relative tolerance under which two candidate distances count as equal (shared edges).
TIE_TOLERANCE = 1e-9


def closest_point_on_triangle(p, a, b, c):
    """Closest points of points p to triangles (a, b, c), all (..., 3) arrays (broadcast).

    Returns (q, w, region): q (..., 3), barycentric weights w (..., 3) with q = w0 a + w1 b + w2 c,
    and the Voronoi region code (FACE, VERTEX_*, EDGE_*).
    """
    p, a, b, c = np.broadcast_arrays(*(np.asarray(t, dtype=np.float64) for t in (p, a, b, c)))
    dot = lambda u, v: np.einsum("...i,...i->...", u, v)  # noqa: E731
    ab, ac, ap, bp, cp = b - a, c - a, p - a, p - b, p - c
    d1, d2 = dot(ab, ap), dot(ac, ap)
    d3, d4 = dot(ab, bp), dot(ac, bp)
    d5, d6 = dot(ab, cp), dot(ac, cp)
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4
    with np.errstate(divide="ignore", invalid="ignore"):
        t_ab = d1 / (d1 - d3)
        t_ca = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        denom = 1.0 / (va + vb + vc)
    v_face, w_face = vb * denom, vc * denom
    # Tests in Ericson's order: the first region whose condition holds wins.
    conditions = [
        (d1 <= 0) & (d2 <= 0),
        (d3 >= 0) & (d4 <= d3),
        (vc <= 0) & (d1 >= 0) & (d3 <= 0),
        (d6 >= 0) & (d5 <= d6),
        (vb <= 0) & (d2 >= 0) & (d6 <= 0),
        (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0),
    ]
    regions = [VERTEX_A, VERTEX_B, EDGE_AB, VERTEX_C, EDGE_CA, EDGE_BC]
    zero, one = np.zeros_like(d1), np.ones_like(d1)
    weights = [
        (one, zero, zero),
        (zero, one, zero),
        (1 - t_ab, t_ab, zero),
        (zero, zero, one),
        (1 - t_ca, zero, t_ca),
        (zero, 1 - t_bc, t_bc),
    ]
    face_w = (1 - v_face - w_face, v_face, w_face)
    w = np.stack([np.select(conditions, [wt[j] for wt in weights], default=face_w[j])
                  for j in range(3)], axis=-1)
    region = np.select(conditions, regions, default=FACE)
    q = w[..., 0:1] * a + w[..., 1:2] * b + w[..., 2:3] * c
    return q, w, region


def normal_force(gap, k_penalty, k_layer=0.0, closure=0.0, cap=np.inf):
    """(F N, E J, secant F/g N/m, tangent dF/dg N/m) of a spring closed by ``gap`` (m): the
    penalty (N/m, capped at ``cap``) in series with a rough layer of initial stiffness
    ``k_layer`` (N/m, 0: none). With a largest closure ``closure`` (m, > 0) the layer is
    hyperbolic, F = k_layer u / (1 - u/closure): F by root finding on gap = F / k_p + u(F),
    E = integral of F dg by quadrature over F (dg = (1/k_p + du/dF) dF), the tangent from the
    compliances, 1 / (1/k_p + du/dF). Else the two are linear springs in series, the cap
    bounding their series value."""
    if k_layer <= 0.0:
        k = min(k_penalty, cap)
        return k * gap, 0.5 * k * gap ** 2, k, k
    if closure <= 0.0:
        k = min(k_penalty * k_layer / (k_penalty + k_layer), cap)
        return k * gap, 0.5 * k * gap ** 2, k, k
    k_p = min(k_penalty, cap)

    def layer_closure(force):       # u(F), the inverse of F = k_l u / (1 - u/U)
        return force * closure / (k_layer * closure + force)

    def layer_compliance(force):    # du/dF
        return k_layer * closure ** 2 / (k_layer * closure + force) ** 2

    if gap <= 0.0:
        return 0.0, 0.0, k_p * k_layer / (k_p + k_layer), 1.0 / (1.0 / k_p + 1.0 / k_layer)
    force = brentq(lambda f: f / k_p + layer_closure(f) - gap, 0.0, k_p * gap,
                   xtol=1e-300, rtol=1e-15, maxiter=500)
    # E = integral of F dg, dg = (1/k_p + du/dF) dF
    energy = 0.5 * force ** 2 / k_p + quad(lambda f: f * layer_compliance(f), 0.0, force,
                                           epsabs=0.0, epsrel=1e-13)[0]
    return force, energy, force / gap, 1.0 / (1.0 / k_p + layer_compliance(force))


def contact_forces(x, v, tris, tri_body, snodes, snode_body, k_node, node_inv_mass, dt_solid,
                   max_omega_dt, reach, friction=0.0, friction_velocity=1e-3, stick_ratio=0.0,
                   dt=0.0, stick=None, k_layer=None, closure=0.0):
    """Brute-force penalty contact forces at positions x (n, 3) and velocities v (n, 3).

    tris (n_tris, 3) surface triangles (outward normal by the right-hand rule), tri_body
    their body, snodes the surface nodes and snode_body their body, k_node (n,) N/m,
    node_inv_mass (n,) 1/kg, dt_solid the solid's stable step (None = no stiffness cap),
    reach the largest penetration counted (m).

    Friction mu = ``friction``: the spring law where ``stick_ratio`` > 0 (``stick``: the
    stick forces of the step before, {(node, other body): (3,) N}; ``dt`` the step, s), else the
    velocity law. ``k_layer`` (n,) N/m, ``closure`` m: each node's rough layer and its largest
    closure (:func:`normal_force`; None: smooth).

    Returns dict: force (n, 3) N, energy J, friction_power W, contacts, a list of
    (surface node, triangle, gap, k) sorted by (node, body), and stick, the new stick forces.
    """
    stick = {} if stick is None else stick
    new_stick = {}
    x = np.asarray(x, dtype=np.float64)
    force = np.zeros_like(x)
    a, b, c = x[tris[:, 0]], x[tris[:, 1]], x[tris[:, 2]]
    normal = np.cross(b - a, c - a)
    body_inv_mass_max = {int(body_id): node_inv_mass[tris[tri_body == body_id]].max()
                         for body_id in np.unique(tri_body)}
    energy = power = 0.0
    contacts = []
    for node, body in zip(snodes, snode_body):
        p = x[node]
        q, w, _ = closest_point_on_triangle(p[None, :], a, b, c)
        d2 = np.sum((p - q) ** 2, axis=1)
        for other in np.unique(tri_body):
            if other == body:
                continue
            cand = np.flatnonzero((tri_body == other) & (d2 <= reach * reach))
            if len(cand) == 0:
                continue
            dmin = d2[cand].min()
            tied = cand[d2[cand] <= dmin * (1 + TIE_TOLERANCE)]
            unit_normal = normal[tied] / np.linalg.norm(normal[tied], axis=1)[:, None]
            align = np.einsum("ij,ij->i", q[tied] - p, unit_normal)
            t = tied[np.argmax(align)]    # first of the maxima: lowest index on exact ties
            pseudo = np.einsum("i,ij->j", _angle_weights(x, tris[tied], w[tied]), unit_normal)
            if np.dot(p - q[t], pseudo) >= 0:
                continue  # in front of body `other`'s surface at q: not inside it
            stiffness_cap = np.inf if dt_solid is None else \
                max_omega_dt ** 2 / (dt_solid ** 2 * 2 * (node_inv_mass[node]
                                                          + body_inv_mass_max[int(other)]))
            _, spring_energy, k, k_tangent = normal_force(
                np.sqrt(d2[t]), k_node[node], 0.0 if k_layer is None else k_layer[node],
                closure, stiffness_cap)
            f = k * (q[t] - p)
            energy += spring_energy
            if friction > 0 and d2[t] > 0:
                gap = np.sqrt(d2[t])
                n_hat = (q[t] - p) / gap
                v_rel = v[node] - w[t] @ v[tris[t]]
                v_t = v_rel - np.dot(v_rel, n_hat) * n_hat
                if stick_ratio > 0:
                    k_t, cap = stick_ratio * k_tangent, friction * k * gap
                    s_old = np.asarray(stick.get((int(node), int(other)), np.zeros(3)), float)
                    s_turned = s_old - np.dot(s_old, n_hat) * n_hat
                    if np.linalg.norm(s_turned) > 0:
                        s_turned *= np.linalg.norm(s_old) / np.linalg.norm(s_turned)
                    trial = s_turned - k_t * v_t * dt
                    length = np.linalg.norm(trial)
                    f_t = trial * min(1.0, cap / length) if length > 0 else trial
                    if dt > 0:
                        power += cap * max(0.0, length - cap) / k_t / dt
                    energy += 0.5 * np.dot(f_t, f_t) / k_t
                    new_stick[(int(node), int(other))] = f_t
                else:
                    f_t = -friction * k * gap * v_t / np.sqrt(np.dot(v_t, v_t)
                                                              + friction_velocity ** 2)
                    power -= float(np.dot(f_t, v_t))
                f = f + f_t
            force[node] += f
            for j in range(3):
                force[tris[t, j]] -= w[t, j] * f
            contacts.append((int(node), int(t), float(np.sqrt(d2[t])), float(k)))
    return dict(force=force, energy=energy, friction_power=power, contacts=contacts,
                stick=new_stick)


def _angle_weights(x, tris, w):
    """Pseudo-normal weights of faces sharing a closest point: the face's angle at q where q is
    one of its vertices (weight exactly 1 there), else 1 (q inside the face or on an edge)."""
    out = np.ones(len(tris))
    for i, (tri, wi) in enumerate(zip(tris, w)):
        at = np.flatnonzero(wi == 1.0)
        if len(at):
            o = int(at[0])
            u, v = x[tri[(o + 1) % 3]] - x[tri[o]], x[tri[(o + 2) % 3]] - x[tri[o]]
            cosine = np.dot(u, v) / np.sqrt(np.dot(u, u) * np.dot(v, v))
            out[i] = np.arccos(np.clip(cosine, -1.0, 1.0))
    return out


def broad_phase_pairs(x, tris, tri_body, snodes, snode_body, inflate):
    """All (surface node, triangle) pairs of different bodies within ``inflate`` of each other
    (closest-point distance; brute force)."""
    a, b, c = x[tris[:, 0]], x[tris[:, 1]], x[tris[:, 2]]
    pairs = set()
    for node, body in zip(snodes, snode_body):
        p = x[node]
        q, _, _ = closest_point_on_triangle(p[None, :], a, b, c)
        near = (np.sum((q - p) ** 2, axis=1) <= inflate * inflate) & (tri_body != body)
        pairs.update((int(node), int(t)) for t in np.flatnonzero(near))
    return pairs


def edge_contact_forces(x, tris, tri_body, k_node, node_inv_mass, dt_solid, beta, reach,
                        k_layer=None, closure=0.0):
    """The edge-to-edge pass of contact/edges.py, brute force over every pair of surface edges
    of different bodies: (forces (n_nodes, 3) N, energy J, number of crossed pairs). The
    weight's ramps written out: ends from 1 to 2 |d|, planes from |d| / 4 to |d| / 2. The
    spring: the softest of the four ends' at no load (penalty k_node with layer k_layer, None:
    smooth), with :func:`normal_force`'s law and cap."""
    k_layer = np.zeros(len(k_node)) if k_layer is None else np.asarray(k_layer)
    x = np.asarray(x, dtype=np.float64)
    tris = np.asarray(tris)
    ends = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    faces = np.tile(np.arange(len(tris)), 3)
    edges = {}
    for (i, j), t in zip(map(tuple, ends), faces):
        edges.setdefault((i, j), []).append(t)
    keys = list(edges)
    normal = np.cross(x[tris[:, 1]] - x[tris[:, 0]], x[tris[:, 2]] - x[tris[:, 0]])
    unit = normal / np.linalg.norm(normal, axis=1)[:, None]
    force = np.zeros_like(x)
    energy, crossed = 0.0, 0
    for m, (a0, a1) in enumerate(keys):
        for b0, b1 in keys[m + 1:]:
            fa, fb = edges[(a0, a1)], edges[(b0, b1)]
            if tri_body[fa[0]] == tri_body[fb[0]]:
                continue
            d1, d2, r = x[a1] - x[a0], x[b1] - x[b0], x[a0] - x[b0]
            aa, ee, bb = d1 @ d1, d2 @ d2, d1 @ d2
            denom = aa * ee - bb * bb
            if denom <= 1e-6 * aa * ee:
                continue
            s = (bb * (d2 @ r) - (d1 @ r) * ee) / denom
            t = (aa * (d2 @ r) - bb * (d1 @ r)) / denom
            if not (0.0 < s < 1.0 and 0.0 < t < 1.0):
                continue
            pa, pb = x[a0] + s * d1, x[b0] + t * d2
            d = pb - pa
            if d @ d > reach * reach:
                continue
            gap = np.sqrt(d @ d)
            if gap == 0.0:
                continue
            below = min([-(pb - x[tris[f, 0]]) @ unit[f] for f in fa]
                        + [-(pa - x[tris[f, 0]]) @ unit[f] for f in fb])
            end_ratio = min(min(s, 1 - s) * np.sqrt(aa), min(t, 1 - t) * np.sqrt(ee)) / gap
            weight = np.clip(end_ratio - 1.0, 0.0, 1.0) * np.clip(4.0 * below / gap - 1.0,
                                                                  0.0, 1.0)
            if weight <= 0.0:
                continue
            soft = min((a0, a1, b0, b1), key=lambda i: normal_force(1.0, k_node[i],
                                                                     k_layer[i])[2])
            stiffness_cap = np.inf
            if dt_solid is not None:
                inv_m = max(node_inv_mass[a0], node_inv_mass[a1]) \
                    + max(node_inv_mass[b0], node_inv_mass[b1])
                stiffness_cap = beta ** 2 / (2.0 * dt_solid ** 2 * inv_m)
            _, spring_energy, k, _ = normal_force(gap, k_node[soft], k_layer[soft], closure,
                                                  stiffness_cap)
            k *= weight
            for node, w in ((a0, 1.0 - s), (a1, s)):
                force[node] += w * k * d
            for node, w in ((b0, 1.0 - t), (b1, t)):
                force[node] -= w * k * d
            energy += weight * spring_energy
            crossed += 1
    return force, energy, crossed
