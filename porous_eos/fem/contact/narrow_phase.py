"""Narrow phase of the contact: one record per run (surface node x other body) per step.

Coherence skip: a record found outside the other body at clearance g cannot touch it before
node and face have moved g relative to each other; with S the running sum of each step's largest
surface-node displacement, a record found clear at S_r stays inactive while 2 (S - S_r) < g.
Nearest-face pruning: a record first evaluates the face nearest at its last evaluation and skips
every candidate that cannot be as near (distance at the build minus the moves since). Both give
exactly the forces of evaluating every candidate of every record (tests/test_contact_solver.py).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .closest_point import _closest_point
from .law import spring_force
from .reference import TIE_TOLERANCE


class Records(NamedTuple):
    """The contact records, one row per run of :class:`~.broad_phase.Candidates`."""
    active: np.ndarray       # (n_runs,) uint8, 1 = in contact now
    tri: np.ndarray          # (n_runs,) int64, the face carrying the force (-1: none)
    cand: np.ndarray         # (n_runs,) int64, the nearest candidate (index into cand.tri)
    w: np.ndarray            # (n_runs, 3) barycentric weights of the face point
    f: np.ndarray            # (n_runs, 3) N, force on the node
    k: np.ndarray            # (n_runs,) N/m, spring stiffness: the secant F_n / g
    k_tangent: np.ndarray    # (n_runs,) N/m, dF_n / dg (= k but for a closing layer, law.py)
    gap: np.ndarray          # (n_runs,) m, g = |q - p|
    energy: np.ndarray       # (n_runs,) J, the spring's (1/2 k g^2 but for a closing layer)
    power: np.ndarray        # (n_runs,) W, friction power (dissipated)
    clear_until: np.ndarray  # (n_runs,) m, travel up to which the record stays clear
    stick: np.ndarray        # (n_runs, 3) N, the stick spring's force on the node (spring law)


def new_records(n_runs: int) -> Records:
    """Records of a fresh build: none active, none evaluated yet."""
    return Records(active=np.zeros(n_runs, dtype=np.uint8),
                   tri=np.full(n_runs, -1, dtype=np.int64),
                   cand=np.full(n_runs, -1, dtype=np.int64),
                   w=np.zeros((n_runs, 3)), f=np.zeros((n_runs, 3)), k=np.zeros(n_runs),
                   k_tangent=np.zeros(n_runs), gap=np.zeros(n_runs),
                   energy=np.zeros(n_runs), power=np.zeros(n_runs),
                   clear_until=np.full(n_runs, -np.inf), stick=np.zeros((n_runs, 3)))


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


@njit(cache=True, error_model="numpy")
def _stick_force(sx, sy, sz, ux, uy, uz, dx, dy, dz, k_t, cap):
    """The spring law's step (module :mod:`porous_eos.fem.contact`): the stick force s (N) on
    the node, turned into the plane normal to u (its length kept: a rigid turn of the contact
    does no work), loaded by the relative tangential move d (m) with k_t (N/m), and returned
    to the Coulomb cap mu F_n = ``cap`` (N) when past it. Returns the new force and the energy
    the slip dissipates (J): cap (|trial| - cap) / k_t."""
    length2 = sx * sx + sy * sy + sz * sz
    if length2 > 0.0:
        sn = sx * ux + sy * uy + sz * uz
        sx, sy, sz = sx - sn * ux, sy - sn * uy, sz - sn * uz
        turned2 = sx * sx + sy * sy + sz * sz
        if turned2 > 0.0:
            scale = math.sqrt(length2 / turned2)
            sx, sy, sz = sx * scale, sy * scale, sz * scale
    sx, sy, sz = sx - k_t * dx, sy - k_t * dy, sz - k_t * dz
    trial = math.sqrt(sx * sx + sy * sy + sz * sz)
    if trial <= cap:
        return sx, sy, sz, 0.0
    back = cap / trial
    return sx * back, sy * back, sz * back, cap * (trial - cap) / k_t


def narrow_phase(x, v, surface, cand, rec, moved, tri_moved, cap_coeff, reach2, friction,
                 friction_velocity, travel, stick_ratio=0.0, dt=0.0):
    """Evaluate the contact records at positions x (m), velocities v (m/s): ``rec``
    (:class:`Records`) is updated in place. surface: :class:`~.setup.Surface`; cand:
    :class:`~.broad_phase.Candidates`; moved, tri_moved: each surface node's and each
    triangle's largest vertex displacement since the build (m); cap_coeff =
    beta^2 / (2 dt_solid^2) (0 = no stiffness cap); reach2 = reach^2 (m^2); travel: the summed
    largest surface-node displacement S so far (m). Friction (``friction`` = mu > 0): with
    ``stick_ratio`` > 0 the spring law (a stick spring of k_t = stick_ratio dF_n/dg on the
    relative tangential move v dt since the last step, capped at mu F_n), else the
    velocity-regularized law (``friction_velocity``, m/s); module :mod:`porous_eos.fem.contact`.

    Plain Python around the kernel, which takes the arrays one by one: numba types a tuple
    argument element by element on every call (slower than the arrays' fast path), and
    (0.68) loses writes to arrays taken out of a tuple inside a prange loop."""
    _evaluate_runs(x, v, surface.tris, surface.tri_body, surface.snodes, cand.run_start,
                   cand.run_snode, cand.tri, surface.k_node, surface.k_layer, surface.closure,
                   surface.node_inv_mass, surface.body_inv_mass_max, cap_coeff, reach2,
                   friction, friction_velocity, rec.active, rec.tri, rec.cand, rec.w, rec.f,
                   rec.k, rec.k_tangent, rec.gap, rec.energy, rec.power, travel,
                   rec.clear_until, cand.dist, moved, tri_moved, cand.d2, stick_ratio, dt,
                   rec.stick)


@njit(cache=True, parallel=True, error_model="numpy")
def _evaluate_runs(x, v, tris, tri_body, snodes, run_start, run_snode, cand_tri, k_node,
                   k_layer, closure, node_inv_mass, body_inv_mass_max, cap_coeff, reach2,
                   friction, friction_velocity, run_active, run_tri, run_cand, run_w, run_f,
                   run_k, run_k_tangent, run_gap, run_energy, run_power, travel,
                   run_clear_until, cand_dist, moved, tri_moved, cand_d2, stick_ratio, dt,
                   run_stick):
    """One contact record per run (surface node x other body): whether it is active, the face,
    the weights, the force on the node, the energy and the friction power. Parallel over runs,
    each run writing only its own record: race-free. The arrays of :func:`narrow_phase`, one by
    one (see there).

    cap_coeff = beta^2 / (2 dt_solid^2) (0 = no stiffness cap). travel: S, the summed largest
    surface-node displacement so far (m); run_clear_until: the S up to which each record is
    known to stay out of contact (coherence skip, module docstring; -inf = evaluate).
    cand_dist: each candidate's distance at the build (m); moved, tri_moved: each surface
    node's and each triangle's largest vertex displacement since the build (m); run_cand: on
    entry the candidate (index into cand_tri) nearest at the record's last evaluation (-1:
    none), on exit the nearest now, and run_tri its face; cand_d2: scratch, one per
    candidate. stick_ratio, dt, run_stick: the spring law's k_t / k, the step (s) the
    velocities move over, and each record's stick force on the node (N; in and out). k_node,
    k_layer, closure: each node's penalty and layer and the layer's largest closure (law.py)."""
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
        # a spring's stick force lives while its record stays in contact (frictionless and
        # velocity-law runs never touch the stick forces: they stay zero)
        sx = sy = sz = 0.0
        if stick_ratio > 0.0:
            sx, sy, sz = run_stick[r, 0], run_stick[r, 1], run_stick[r, 2]
            run_stick[r, 0] = run_stick[r, 1] = run_stick[r, 2] = 0.0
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
        cap = cap_coeff / (node_inv_mass[node] + body_inv_mass_max[tri_body[t]]) \
            if cap_coeff > 0.0 else np.inf
        _, energy, k, k_tan = spring_force(gap, k_node[node], k_layer[node], closure, cap)
        run_energy[r] = energy
        fx, fy, fz = k * (qx - px), k * (qy - py), k * (qz - pz)
        if friction > 0.0 and best_d2 > 0.0:
            ux, uy, uz = (qx - px) / gap, (qy - py) / gap, (qz - pz) / gap
            vx = v[node, 0] - (bwa * v[ia, 0] + bwb * v[ib, 0] + bwc * v[ic, 0])
            vy = v[node, 1] - (bwa * v[ia, 1] + bwb * v[ib, 1] + bwc * v[ic, 1])
            vz = v[node, 2] - (bwa * v[ia, 2] + bwb * v[ib, 2] + bwc * v[ic, 2])
            vn = vx * ux + vy * uy + vz * uz
            tx, ty, tz = vx - vn * ux, vy - vn * uy, vz - vn * uz
            if stick_ratio > 0.0:
                fsx, fsy, fsz, lost = _stick_force(sx, sy, sz, ux, uy, uz, tx * dt, ty * dt,
                                                   tz * dt, stick_ratio * k_tan,
                                                   friction * k * gap)
                fx += fsx
                fy += fsy
                fz += fsz
                run_stick[r, 0], run_stick[r, 1], run_stick[r, 2] = fsx, fsy, fsz
                run_power[r] = lost / dt if dt > 0.0 else 0.0
            else:
                scale = -friction * k * gap / math.sqrt(tx * tx + ty * ty + tz * tz
                                                        + friction_velocity * friction_velocity)
                fx += scale * tx
                fy += scale * ty
                fz += scale * tz
                run_power[r] = -scale * (tx * tx + ty * ty + tz * tz)
        run_active[r] = 1
        run_tri[r] = t
        run_k[r] = k
        run_k_tangent[r] = k_tan
        run_gap[r] = gap
        run_w[r, 0], run_w[r, 1], run_w[r, 2] = bwa, bwb, bwc
        run_f[r, 0], run_f[r, 1], run_f[r, 2] = fx, fy, fz


def scatter_forces(force, surface, cand, rec, stick_ratio=0.0):
    """Add the active records into force (N, in place): (energy J, friction power W, number of
    active records). The energy is the springs' (law.py) and the stick springs'
    |s|^2 / (2 k_t), k_t = stick_ratio dF_n/dg. Python around the kernel, as
    :func:`narrow_phase`."""
    return _scatter_forces(force, surface.tris, surface.snodes, cand.run_snode, rec.active,
                           rec.tri, rec.w, rec.f, rec.energy, rec.power, rec.k_tangent,
                           rec.stick, stick_ratio)


@njit(cache=True, error_model="numpy")
def _scatter_forces(force, tris, snodes, run_snode, run_active, run_tri, run_w, run_f,
                    run_energy, run_power, run_k_tangent, run_stick, stick_ratio):
    """Add the active records into force (serial: face nodes are shared between runs; the
    active records are few; in record order, so the sums do not depend on the threads or the
    last build). Returns (energy, friction power, number of active records)."""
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
        if stick_ratio > 0.0:
            energy += 0.5 * (run_stick[r, 0] ** 2 + run_stick[r, 1] ** 2
                             + run_stick[r, 2] ** 2) / (stick_ratio * run_k_tangent[r])
        power += run_power[r]
        n_active += 1
    return energy, power, n_active
