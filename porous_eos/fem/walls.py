"""Rigid planar walls (the six faces of the box) and the nodal update that enforces them.

Walls are numbered ``w = 2 k + side``: axis k = 0, 1, 2 (x, y, z), side 0 the wall at the low
end (normal +e_k into the box), side 1 the wall at the high end (normal -e_k). A wall moves only
along its own axis; its velocity is signed along +e_k (a high wall compressing the box has a
negative velocity).

Contact is a *kinematic constraint* (as LS-DYNA's RIGIDWALL_PLANAR): after the central-difference
predictor, a node that would end beyond a wall is put back on it, its normal velocity becoming the
wall's; frictionless (tangential motion free), released as soon as the predictor moves the node
away. There is no penetration, hence no penalty stiffness to choose and no limit on the stable step:
the box measured by the wall positions is exactly the box the grains fill. The normal force of a
wall is the momentum it gives the nodes per unit time, m * penetration / (dt_half * dt_node),
summed over its nodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .element import BLOCK, ONE, ORDERED_OPTIONS, THREE, TWO

N_WALLS = 6
#: columns of the per-chunk output of :func:`nodal_update`: 6 wall forces, kinetic energy, work
#: of the extra force terms (contact), work of the local damping (<= 0)
OUT_KINETIC = N_WALLS
OUT_EXTRA_WORK = N_WALLS + 1
OUT_DAMPING_WORK = N_WALLS + 2
N_NODAL_OUT = N_WALLS + 3


@dataclass(frozen=True)
class WallProgramme:
    """Wall velocities (m/s, signed along +e_k) against time (s), piecewise linear in time and
    constant beyond the last time. ``velocities`` is (n_times, 6), walls in the order x_lo, x_hi,
    y_lo, y_hi, z_lo, z_hi. ``active`` (6 bools) switches walls off (a free face)."""

    times: np.ndarray
    velocities: np.ndarray
    active: tuple = (True,) * N_WALLS

    def __post_init__(self):
        times = np.atleast_1d(np.asarray(self.times, dtype=np.float64))
        vel = np.asarray(self.velocities, dtype=np.float64).reshape(len(times), N_WALLS)
        if np.any(np.diff(times) <= 0):
            raise ValueError("wall programme times must increase")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "velocities", vel)
        object.__setattr__(self, "active", tuple(bool(a) for a in self.active))

    def velocity(self, t: float) -> np.ndarray:
        """The six wall velocities at time t (m/s)."""
        times = self.times
        if t <= times[0]:
            return self.velocities[0].copy()
        if t >= times[-1]:
            return self.velocities[-1].copy()
        i = int(np.searchsorted(times, t, side="right")) - 1
        w = (t - times[i]) / (times[i + 1] - times[i])
        return (1.0 - w) * self.velocities[i] + w * self.velocities[i + 1]

    @classmethod
    def triaxial(cls, speed: float, ramp_time: float = 0.0, axes=(0, 1, 2), active=None,
                 start_time: float = 0.0, start_velocity=None):
        """The paper's set-up: walls at x_k = 0 fixed, walls at x_k = L moving inward at ``speed``
        (m/s, > 0 compresses, < 0 pulls out) on each of ``axes``, from ``start_velocity`` (six
        walls, default at rest) at ``start_time`` (s), ramped linearly over ``ramp_time`` (s;
        avoids a shock at the start), then constant. The one builder of such programmes (the
        protocol's, porous_eos.simulate.protocol, give it the config's speed)."""
        v = np.zeros(N_WALLS)
        for k in axes:
            v[2 * k + 1] = -speed
        active = active if active is not None else (True,) * N_WALLS
        if ramp_time > 0.0:
            v_start = np.zeros(N_WALLS) if start_velocity is None \
                else np.asarray(start_velocity, float)
            return cls(np.array([start_time, start_time + ramp_time]), np.vstack([v_start, v]),
                       active)
        return cls(np.array([start_time]), v[None, :], active)

    @classmethod
    def uniaxial(cls, speed: float, axis: int = 0, ramp_time: float = 0.0, active=None):
        """One wall (the high wall of ``axis``) moving inward; the other five fixed."""
        return cls.triaxial(speed, ramp_time, axes=(axis,), active=active)


def wall_areas(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Current area of the walls normal to x, y, z (m^2): the box cross-sections."""
    size = hi - lo
    return np.array([size[1] * size[2], size[2] * size[0], size[0] * size[1]])


def axis_stresses(forces: np.ndarray, lo: np.ndarray, hi: np.ndarray, active) -> np.ndarray:
    """Compressive normal stress on each axis (Pa): mean force of that axis's active walls over
    the current wall area. 0 where both walls of an axis are off."""
    areas = wall_areas(lo, hi)
    out = np.zeros(3)
    for k in range(3):
        on = [w for w in (2 * k, 2 * k + 1) if active[w]]
        if on:
            out[k] = np.mean([forces[w] for w in on]) / areas[k]
    return out


@njit(inline="always", **ORDERED_OPTIONS)
def _coordinate(xf, vf, j, f, extra, m, inv_m, dt_node, dt_next, inv_dt_next, lo, hi, on_lo,
                on_hi, damping, f_lo, f_hi, kinetic, extra_work, damping_work):
    """One coordinate j of one node (flat index 3 i + k, mass m) under its total force f (N),
    ``extra`` of it from the extra terms: the central-difference update, the local damping and
    the clamp to the walls of its axis; its terms are added to that axis's wall sums (f_lo,
    f_hi: mass x penetration) and to the node sums (kinetic energy, work of the extra force and
    of the damping), which it returns."""
    v_old = vf[j]
    v_new = v_old + dt_node * f * inv_m
    x_new = xf[j] + dt_next * v_new
    pen_lo = max(lo - x_new, 0.0) * on_lo
    pen_hi = max(x_new - hi, 0.0) * on_hi
    fd = 0.0
    if damping > 0.0 and pen_lo == 0.0 and pen_hi == 0.0:
        # a free component: opposed by a fraction of its unbalanced force, which vanishes in
        # equilibrium whatever the velocity, so a quasi-static state is not biased. A component
        # held by a wall moves with the wall and is not damped: its force is the wall's reading
        # of the grains' push (damping it would add +-damping |f| as the sign of its round-off
        # velocity flips).
        fd = -damping * abs(f) * ((v_old > 0.0) - (v_old < 0.0))
        v_new = v_old + dt_node * (f + fd) * inv_m
        x_new = xf[j] + dt_next * v_new
        pen_lo = max(lo - x_new, 0.0) * on_lo
        pen_hi = max(x_new - hi, 0.0) * on_hi
    shift = pen_lo - pen_hi
    xf[j] = x_new + shift
    v_new = v_new + shift * inv_dt_next
    vf[j] = v_new
    f_lo += m * pen_lo
    f_hi += m * pen_hi
    kinetic += 0.5 * m * v_new * v_new
    extra_work += extra * 0.5 * (v_old + v_new) * dt_node
    damping_work += fd * 0.5 * (v_old + v_new) * dt_node
    return f_lo, f_hi, kinetic, extra_work, damping_work


@njit(parallel=True, **ORDERED_OPTIONS)   # its sums: energies, wall forces
def nodal_update(x, v, mass, force_buf, f_extra, use_extra, dt_prev, dt_next, wall_lo, wall_hi,
                 wall_on, bounds, out, damping=0.0):
    """Central-difference update of the nodes from time n to n+1, with the wall constraints.

    f = sum of the per-chunk element force buffers + f_extra (the extra force terms, e.g.
    contact, when ``use_extra``), both zeroed here for the next step, less the local damping
    ``damping`` |f| sign(v^(n-1/2)) on each component that no wall holds (Cundall & Strack
    1979; 0 = none: the force is exactly f); v^(n+1/2) = v^(n-1/2) + dt_n f/m
    with dt_n = (dt_prev + dt_next)/2; x^(n+1) = x^n + dt_next v^(n+1/2); then each coordinate is
    put back inside [wall_lo, wall_hi] (the wall positions at n+1) where the wall is on.
    ``out[c]``: the chunk's wall forces on the grains (6, N, each >= 0, pushing into the box),
    kinetic energy at n+1/2, the work of f_extra and the work of the damping over the step.

    In blocks of BLOCK nodes (``bounds`` are block-aligned, el.chunk_bounds): the buffers are
    first summed over the block's coordinates in one contiguous loop per buffer (a loop over
    the buffers inside the loop over the nodes, whose trip count is known only at run time,
    cost twice as much), in the order buffer 0, 1, ..., then f_extra, as before; then each node.
    The positions and velocities are the same bits as a single loop's.
    """
    n_chunks = len(bounds) - 1
    n_buf = force_buf.shape[0]
    dt_node = 0.5 * (dt_prev + dt_next)
    inv_dt_next = 1.0 / dt_next
    force_scale = 1.0 / (dt_next * dt_node)
    # flat views indexed 3 i + k with unsigned indices (numba wraps negative signed indices
    # around, an extra three instructions per access)
    xf = x.reshape(x.size)
    vf = v.reshape(v.size)
    fef = f_extra.reshape(f_extra.size)
    fbf = force_buf.reshape(n_buf, force_buf.shape[1] * 3)
    lo0, lo1, lo2 = wall_lo[0], wall_lo[1], wall_lo[2]
    hi0, hi1, hi2 = wall_hi[0], wall_hi[1], wall_hi[2]
    on_lo0, on_lo1, on_lo2 = wall_on[0], wall_on[2], wall_on[4]
    on_hi0, on_hi1, on_hi2 = wall_on[1], wall_on[3], wall_on[5]
    for c in prange(n_chunks):
        force = np.empty(3 * BLOCK)       # the block's total force per coordinate
        extra = np.zeros(3 * BLOCK)       # its f_extra part (the extra terms' work)
        f_lo0 = 0.0
        f_lo1 = 0.0
        f_lo2 = 0.0
        f_hi0 = 0.0
        f_hi1 = 0.0
        f_hi2 = 0.0
        kinetic = 0.0
        extra_work = 0.0
        damping_work = 0.0
        for b0 in range(bounds[c], bounds[c + 1], BLOCK):
            n_nodes = min(BLOCK, bounds[c + 1] - b0)
            base = np.uintp(3 * b0)
            n_coords = np.uintp(3 * n_nodes)
            for q in range(n_coords):
                force[q] = 0.0
            for b in range(n_buf):
                for q in range(n_coords):
                    force[q] += fbf[b, base + q]
                    fbf[b, base + q] = 0.0
            if use_extra:
                for q in range(n_coords):
                    extra[q] = fef[base + q]
                    fef[base + q] = 0.0
                for q in range(n_coords):
                    force[q] += extra[q]
            for lane in range(n_nodes):
                i = np.uintp(b0 + lane)
                m = mass[i]
                inv_m = 1.0 / m
                j = i * THREE
                q = np.uintp(3 * lane)
                # the three coordinates, each with its axis's walls
                f_lo0, f_hi0, kinetic, extra_work, damping_work = _coordinate(
                    xf, vf, j, force[q], extra[q], m, inv_m, dt_node, dt_next, inv_dt_next,
                    lo0, hi0, on_lo0, on_hi0, damping, f_lo0, f_hi0, kinetic, extra_work,
                    damping_work)
                f_lo1, f_hi1, kinetic, extra_work, damping_work = _coordinate(
                    xf, vf, j + ONE, force[q + ONE], extra[q + ONE], m, inv_m, dt_node, dt_next,
                    inv_dt_next, lo1, hi1, on_lo1, on_hi1, damping, f_lo1, f_hi1, kinetic,
                    extra_work, damping_work)
                f_lo2, f_hi2, kinetic, extra_work, damping_work = _coordinate(
                    xf, vf, j + TWO, force[q + TWO], extra[q + TWO], m, inv_m, dt_node, dt_next,
                    inv_dt_next, lo2, hi2, on_lo2, on_hi2, damping, f_lo2, f_hi2, kinetic,
                    extra_work, damping_work)
        out[c, 0] = f_lo0 * force_scale
        out[c, 1] = f_hi0 * force_scale
        out[c, 2] = f_lo1 * force_scale
        out[c, 3] = f_hi1 * force_scale
        out[c, 4] = f_lo2 * force_scale
        out[c, 5] = f_hi2 * force_scale
        out[c, OUT_KINETIC] = kinetic
        out[c, OUT_EXTRA_WORK] = extra_work
        out[c, OUT_DAMPING_WORK] = damping_work
