"""Plain NumPy reference of one explicit step (the numba kernels are tested against it).

Written for reading, not for speed: whole-array operations, tensors as (n, 3, 3), forces
assembled with ``np.add.at``. It follows the same algorithm as solver.FemSolver.step (see there
and in element/, material.py, walls.py for the why).
"""

from __future__ import annotations

import numpy as np

from . import element as el
from .material import to_tensor, to_voigt, update_stress
from .solver import ENERGY_NAMES


def element_pass(x, v, tets, vol0, stress6, eps_p, dt_prev, mat, q1, q2, p_nodal=None,
                 nodal_weight=1.0):
    """Reference of element.element_pass (``p_nodal`` given: the nodal-pressure tet, stabilized
    by the element's own K ln(V0/V) where ``nodal_weight`` < 1). ``stress6`` is (n_tets, 6).
    Returns a dict: forces
    (n_nodes, 3), stress (n_tets, 6), eps_p, internal, plastic, viscous (J), dt_min (s),
    min_ratio."""
    x_mid = x - 0.5 * dt_prev * v
    g_mid, vol_mid = el.tet_gradients(x_mid, tets)
    L = np.einsum("eai,eaj->eij", v[tets], g_mid)
    g, vol = el.tet_gradients(x, tets)
    ratio = vol / vol0
    D = 0.5 * (L + np.swapaxes(L, 1, 2))
    tr_d = np.trace(D, axis1=1, axis2=2)
    old = to_tensor(stress6)
    p_old = -np.trace(old, axis1=1, axis2=2) / 3.0
    pressure = p_old - mat.bulk_modulus * dt_prev * tr_d       # rate form, p' = -K tr D
    if p_nodal is not None:
        pressure = p_nodal[tets].mean(axis=1)
        if nodal_weight != 1.0:
            own = mat.bulk_modulus * np.log(vol0 / vol)
            pressure = pressure + (1.0 - nodal_weight) * (own - pressure)
    new, eps_new, d_eps, rotated = update_stress(old, eps_p, L, dt_prev, pressure, mat)
    power = np.einsum("eij,eij->e", rotated + new, D)
    internal = np.sum(0.5 * power * vol_mid * dt_prev)
    flow = mat.yield_stress + mat.hardening * eps_p
    plastic = np.sum(vol_mid * d_eps * (flow + 0.5 * mat.hardening * d_eps))
    length = 1.0 / np.sqrt(np.einsum("eak,eak->e", g, g))
    rho = mat.density / ratio
    c = np.sqrt(mat.constrained_modulus / rho)
    compress = np.minimum(tr_d, 0.0)
    q = rho * length * (q2 * length * compress ** 2 - q1 * c * compress)
    viscous = np.sum(-q * tr_d * vol_mid * dt_prev)
    speed = np.where(compress < 0.0, q1 * c - q2 * length * compress, 0.0)
    dt_e = length / (speed + np.sqrt(speed ** 2 + c ** 2))
    total = new - q[:, None, None] * np.eye(3)
    f_el = -vol[:, None, None] * np.einsum("eij,eaj->eai", total, g)
    forces = np.zeros_like(x)
    np.add.at(forces, tets.ravel(), f_el.reshape(-1, 3))
    return dict(forces=forces, stress=to_voigt(new), eps_p=eps_new, internal=internal,
                plastic=plastic, viscous=viscous, dt_min=dt_e.min(), min_ratio=ratio.min())


def nodal_pressure(x, tets, nodal_vol0, K):
    """p_node = K ln(V0_node / V_node), V_node a quarter of each adjacent tet."""
    return K * np.log(nodal_vol0 / el.nodal_volumes(x, tets, len(x)))


def nodal_update(x, v, mass, forces, dt_prev, dt_next, wall_lo, wall_hi, wall_on,
                 damping=0.0):
    """Reference of walls.nodal_update. Returns new x, v, the six wall forces (N), the
    kinetic energy (J) at n+1/2 and the work of the local damping (J)."""
    dt_node = 0.5 * (dt_prev + dt_next)
    on = np.asarray(wall_on, dtype=float)

    def predict(f):
        v_new = v + dt_node * f / mass[:, None]
        x_new = x + dt_next * v_new
        return v_new, x_new, np.maximum(wall_lo - x_new, 0.0) * on[0::2], \
            np.maximum(x_new - wall_hi, 0.0) * on[1::2]

    v_new, x_new, pen_lo, pen_hi = predict(forces)
    # damping only where no wall holds the component in the undamped prediction
    free = (pen_lo == 0.0) & (pen_hi == 0.0)
    damping_force = np.where(free, -damping * np.abs(forces) * np.sign(v), 0.0)
    v_new, x_new, pen_lo, pen_hi = predict(forces + damping_force)
    x_new = x_new + pen_lo - pen_hi
    v_new = v_new + (pen_lo - pen_hi) / dt_next
    scale = 1.0 / (dt_next * dt_node)
    wall_force = np.empty(6)
    wall_force[0::2] = (mass[:, None] * pen_lo).sum(axis=0) * scale
    wall_force[1::2] = (mass[:, None] * pen_hi).sum(axis=0) * scale
    kinetic = 0.5 * np.sum(mass[:, None] * v_new ** 2)
    damping_work = np.sum(damping_force * 0.5 * (v + v_new)) * dt_node
    return x_new, v_new, wall_force, kinetic, damping_work


def step(solver, state):
    """One reference step of ``solver``'s problem from ``state`` (a FemState, left unchanged);
    returns the new FemState. Extra force terms are not supported here."""
    s = state.copy()
    mat, fem = solver.material, solver.fem
    p_nodal = None
    if solver.nodal_weight:
        p_nodal = nodal_pressure(s.x, solver.tets, solver.nodal_vol0, mat.bulk_modulus)
    res = element_pass(s.x, s.v, solver.tets, solver.vol0, s.stress.T, s.eps_p, s.dt, mat,
                       fem.bulk_viscosity_linear, fem.bulk_viscosity_quadratic, p_nodal,
                       solver.nodal_weight or 1.0)
    dt_next = fem.time_step_safety * res["dt_min"]
    if s.dt_reference == 0.0:
        s.dt_reference = dt_next
    u = solver.programme.velocity(s.time + 0.5 * dt_next)
    s.wall_lo = s.wall_lo + dt_next * u[0::2]
    s.wall_hi = s.wall_hi + dt_next * u[1::2]
    on = np.array(solver.programme.active, dtype=float)
    x, v, wall_force, kinetic, damping_work = nodal_update(
        s.x, s.v, solver.mass, res["forces"], s.dt, dt_next, s.wall_lo, s.wall_hi, on,
        solver.damping)
    wall_force = wall_force * on
    dt_node = 0.5 * (s.dt + dt_next)
    sign = np.array([1.0, -1.0] * 3)
    E = s.energy.copy()
    E[0] = kinetic
    E[1] += res["internal"]
    E[2] += res["plastic"]
    E[3] += res["viscous"]
    E[4] += dt_node * np.sum(sign * wall_force * 0.5 * (s.wall_velocity + u))
    E[ENERGY_NAMES.index("damping")] -= damping_work
    s.x, s.v, s.stress, s.eps_p, s.energy = x, v, np.ascontiguousarray(res["stress"].T), \
        res["eps_p"], E
    s.wall_force, s.wall_velocity = wall_force, u
    s.dt, s.time, s.step = dt_next, s.time + dt_next, s.step + 1
    return s
