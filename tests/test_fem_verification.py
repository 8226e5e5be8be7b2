"""FEM core, physics: each test against an exact answer (patch, objectivity, wave speed, bulk
modulus, hardening law, energy balance), and the locking comparison of the two tet options."""

import dataclasses

import numpy as np
import pytest

from porous_eos.config import load_config
from porous_eos.fem import element as el
from porous_eos.fem.material import Material, to_tensor
from porous_eos.fem.solver import FemSolver, StopWhen
from porous_eos.fem.walls import WallProgramme
from porous_eos.meshing.box import box_tet_mesh

CFG = load_config()
QUARTZ = Material.from_config(CFG.material)
ELASTIC_QUARTZ = dataclasses.replace(QUARTZ, yield_stress=1e15)


def fem(**kw):
    return dataclasses.replace(CFG.fem, **kw)


def element_step(x_new, x_old, dt, stress, eps_p, mesh, vol0, mat):
    """The numba element pass for a prescribed motion x_old -> x_new; returns nodal forces."""
    n = len(x_new)
    force_buf = np.zeros((1, n, 3))
    out = np.zeros((1, el.N_ELEMENT_OUT))
    v = (x_new - x_old) / dt
    el.element_pass(np.ascontiguousarray(x_new), np.ascontiguousarray(v), mesh.tets, vol0,
                    stress, eps_p, np.zeros(n), 0.0, dt, mat.bulk_modulus, mat.shear_modulus,
                    mat.density, mat.yield_stress, mat.hardening, 0.0, 0.0, force_buf,
                    np.array([0, len(mesh.tets)]), out, np.ones(len(mesh.tets)))
    return force_buf[0]


def stretched_patch(mat, steps=50):
    """An irregular patch driven by a uniform symmetric stretch U per step (no rotation)."""
    mesh = box_tet_mesh(3, 1e-3, jitter=0.3, seed=3)
    U = np.eye(3) + 1e-4 * np.array([[2.0, 0.5, -0.3], [0.5, -1.0, 0.2], [-0.3, 0.2, 0.7]])
    vol0 = el.tet_volumes(mesh.nodes, mesh.tets)
    stress = np.zeros((6, mesh.n_tets))
    eps_p = np.zeros(mesh.n_tets)
    x = mesh.nodes.copy()
    dt = 1e-9
    for _ in range(steps):
        x_new = x @ U.T
        forces = element_step(x_new, x, dt, stress, eps_p, mesh, vol0, mat)
        x = x_new
    return mesh, x, stress, eps_p, forces, U, vol0


def test_patch_uniform_deformation_gives_exact_uniform_stress():
    steps = 50
    mesh, x, stress, _, forces, U, _ = stretched_patch(ELASTIC_QUARTZ, steps)
    # exact: linear elasticity in the logarithmic strain, eps = steps * ln U
    w, Q = np.linalg.eigh(U)
    eps = steps * (Q * np.log(w)) @ Q.T
    K, G = ELASTIC_QUARTZ.bulk_modulus, ELASTIC_QUARTZ.shear_modulus
    exact = K * np.trace(eps) * np.eye(3) + 2 * G * (eps - np.trace(eps) / 3 * np.eye(3))
    sigma = to_tensor(stress.T)
    scale = np.abs(exact).max()
    assert np.abs(sigma - sigma.mean(axis=0)).max() < 1e-10 * scale       # uniform
    assert np.abs(sigma.mean(axis=0) - exact).max() < 1e-6 * scale        # exact
    # uniform stress: the internal forces cancel at every interior node
    L = mesh.nodes.max()
    interior = np.all((mesh.nodes > 1e-9) & (mesh.nodes < L - 1e-9), axis=1)
    assert interior.sum() == 8
    assert np.abs(forces[interior]).max() < 1e-9 * np.abs(forces).max()


def test_patch_plastic_flow_stays_uniform():
    soft = dataclasses.replace(QUARTZ, yield_stress=20e6)
    _, _, stress, eps_p, _, _, _ = stretched_patch(soft, 50)
    assert eps_p.min() > 1e-4
    assert np.ptp(eps_p) < 1e-10 * eps_p.max()
    assert np.ptp(stress, axis=1).max() < 1e-9 * np.abs(stress).max()


def invariants(s6):
    s = to_tensor(s6)
    return np.stack([np.trace(s, axis1=-2, axis2=-1),
                     0.5 * (np.trace(s, axis1=-2, axis2=-1) ** 2
                            - np.einsum("...ij,...ji->...", s, s)),
                     np.linalg.det(s)], axis=-1)


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    Kx = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx


def test_rigid_rotation_leaves_stress_invariants_unchanged():
    mesh, x, stress, eps_p, _, _, vol0 = stretched_patch(ELASTIC_QUARTZ, 50)
    before = stress.T.copy()
    steps, total = 200, np.pi / 2
    R = rotation([1.0, 2.0, 0.5], total / steps)
    for _ in range(steps):
        x_new = x @ R.T
        element_step(x_new, x, 1e-9, stress, eps_p, mesh, vol0, ELASTIC_QUARTZ)
        x = x_new
    inv0, inv1 = invariants(before), invariants(stress.T)
    assert np.all(np.abs(inv1 - inv0).max(axis=0) < 1e-10 * np.abs(inv0).max(axis=0))
    # and the stress turned with the body: sigma = R_total sigma_0 R_total^T
    R_total = rotation([1.0, 2.0, 0.5], total)
    expected = R_total @ to_tensor(before) @ R_total.T
    assert np.abs(to_tensor(stress.T) - expected).max() < 1e-10 * np.abs(expected).max()


def test_elastic_bar_longitudinal_wave_speed():
    # uniaxial strain bar (fixed lateral walls): the front travels at sqrt((K + 4G/3)/rho)
    n, h = 120, 1e-4
    mesh = box_tet_mesh((n, 2, 2), (n * h, 2 * h, 2 * h))
    speed = 0.05
    solver = FemSolver(mesh, ELASTIC_QUARTZ, WallProgramme.uniaxial(speed, axis=0),
                       fem(output_steps=1))
    c = ELASTIC_QUARTZ.wave_speed
    solver.run(StopWhen(end_time=1.3 * n * h / c))
    hist = solver.history.arrays()
    area = hist["wall_area"][:, 0]
    plateau = 2.0 * ELASTIC_QUARTZ.density * c * speed      # reflected at the fixed wall
    stress_far = hist["wall_force"][:, 0] / area
    first = np.argmax(stress_far > 0.5 * plateau)       # the front's mid-height arrives
    assert first > 0
    arrival = np.interp(0.5 * plateau, stress_far[first - 1:first + 1],
                        hist["time"][first - 1:first + 1])
    assert n * h / arrival == pytest.approx(c, rel=0.02)
    assert hist["balance_error"][-1] < 0.01


@pytest.mark.parametrize("element, stabilization", [
    ("tet4", 0.0), ("tet4_nodal_pressure", 0.0), ("tet4_nodal_pressure", 0.1)])
def test_hydrostatic_compression_gives_bulk_modulus(element, stabilization):
    L = 1e-3
    mesh = box_tet_mesh(4, L, jitter=0.2, seed=1)
    c = ELASTIC_QUARTZ.wave_speed
    transit = L / c
    speed = 2e-3 * L / (60 * transit)           # 0.2 % strain per 60 transit times
    solver = FemSolver(mesh, ELASTIC_QUARTZ,
                       WallProgramme.triaxial(speed, ramp_time=20 * transit),
                       fem(output_steps=5, element=element,
                           nodal_pressure_stabilization=stabilization))
    solver.run(StopWhen(end_time=150 * transit))
    h = solver.history.arrays()
    strain = np.log(h["box_size"][0].prod() / h["box_size"].prod(axis=1))   # ln(V0/V)
    late = h["time"] > 50 * transit
    K_fit = np.sum(h["pressure"][late] * strain[late]) / np.sum(strain[late] ** 2)
    assert strain[-1] > 6e-3
    assert K_fit == pytest.approx(ELASTIC_QUARTZ.bulk_modulus, rel=0.01)
    assert solver.state.eps_p.max() == 0.0
    assert h["balance_error"][-1] < 0.01
    assert h["density"][-1] == pytest.approx(QUARTZ.density * np.exp(strain[-1]), rel=1e-9)


def _hydrostatic_hold(damping, transits):
    """An elastic cube squeezed by 0.3 % in a triangular wall pulse of four transit times (too
    quick to be quasi-static: it rings), then held for ``transits`` in all."""
    L = 1e-3
    mesh = box_tet_mesh(4, L, jitter=0.2, seed=1)
    transit = L / ELASTIC_QUARTZ.wave_speed
    speed = 2 * 3e-3 * L / (4 * transit)
    prog = WallProgramme(np.array([0.0, 2 * transit, 4 * transit]),
                         np.array([[0.0] * 6, [0, -speed] * 3, [0.0] * 6]))
    solver = FemSolver(mesh, ELASTIC_QUARTZ, prog, fem(output_steps=5), damping=damping)
    solver.run(StopWhen(end_time=transits * transit))
    return solver


def test_local_damping_settles_to_the_static_answer_and_books_its_energy():
    damped, undamped = _hydrostatic_hold(0.7, 40), _hydrostatic_hold(0.0, 40)
    for solver in (damped, undamped):
        box = solver.state.wall_hi - solver.state.wall_lo
        strain = np.log(1e-9 / box.prod())                  # ln(V0/V), V0 = (1 mm)^3
        static = ELASTIC_QUARTZ.bulk_modulus * strain
        solver.p_error = abs(solver.pressure() - static) / static
        solver.e = solver.energies()
        assert solver.e["balance_error"] < 0.01
    # damped: at rest and at the static pressure; the ringing's energy went into 'damping'
    assert damped.p_error < 1e-6
    assert damped.e["kinetic"] < 1e-12 * damped.e["internal"]
    assert damped.e["damping"] > 0.1 * damped.e["internal"]
    # the undamped cube still rings (bulk viscosity alone damps it slowly): off the static
    # answer by ~7e-4 after the same hold
    assert undamped.p_error > 100 * damped.p_error
    assert undamped.e["kinetic"] > 100 * damped.e["kinetic"] and undamped.e["damping"] == 0.0


def test_local_damping_does_not_touch_a_body_in_equilibrium():
    """A cube pre-stressed to its exact static state between fixed walls stays there: the
    damping force is a fraction of the unbalanced force, which is zero."""
    solver = _hydrostatic_hold(0.7, 60)
    x, p = solver.state.x.copy(), solver.pressure()
    solver.run(StopWhen(steps=200))
    assert np.max(np.abs(solver.state.x - x)) < 1e-6 * 1e-3 * 1e-3
    assert solver.pressure() == pytest.approx(p, rel=1e-6)


def test_uniaxial_stress_flow_follows_linear_hardening():
    L = 1e-3
    mesh = box_tet_mesh(3, L, jitter=0.2, seed=2)
    c = QUARTZ.wave_speed
    transit = L / c
    speed = 0.02 * L / (200 * transit)          # 2 % strain over 200 transit times
    # x_hi wall pushes; y_hi, z_hi walls off (free faces); the low walls are symmetry planes
    active = (True, True, True, False, True, False)
    solver = FemSolver(mesh, QUARTZ,
                       WallProgramme.uniaxial(speed, axis=0, ramp_time=20 * transit,
                                              active=active), fem(output_steps=10))
    E, beta, sy = QUARTZ.young_modulus, QUARTZ.hardening, QUARTZ.yield_stress
    checked = 0
    while solver.state.time < 220 * transit:
        solver.run(StopWhen(steps=200))
        s = solver.state
        strain = -np.log((s.wall_hi[0] - s.wall_lo[0]) / L)     # true compressive strain
        area = np.ptp(s.x[:, 1]) * np.ptp(s.x[:, 2])
        stress = 0.5 * (s.wall_force[0] + s.wall_force[1]) / area
        eps_p = strain - stress / E
        if eps_p > 2e-3:
            assert stress == pytest.approx(sy + beta * eps_p, rel=0.02)
            assert s.eps_p.mean() == pytest.approx(eps_p, rel=0.02)
            checked += 1
    assert checked >= 3
    e = solver.energies()
    # plastic dissipation = V integral of (sigma_y + beta eps_p) d eps_p
    eps_p = solver.state.eps_p.mean()
    volume = el.tet_volumes(solver.state.x, mesh.tets).sum()
    assert e["plastic"] == pytest.approx(volume * (sy * eps_p + 0.5 * beta * eps_p ** 2),
                                         rel=0.02)
    assert e["balance_error"] < 0.01


def test_nodal_pressure_tet_relieves_volumetric_locking():
    """Prescribed, nearly isochoric, non-affine motion x = X + a L (sin(pi Y/L), sin(pi Z/L),
    sin(pi X/L)) of a perfectly plastic cube. Exact: det F = 1 + (a pi)^3 cos(pi X/L)
    cos(pi Y/L) cos(pi Z/L), so p = -K ln det F, small and smooth. Constant-strain tets cannot
    follow an isochoric non-affine field (each tet's volume is pinned by K): they lock, with
    spurious pressures of the order of the flow stress and above. Averaging the pressure over
    the nodes (Bonet & Burton) removes most of it. Both kernels (nodal volumes, element pass)
    as the solver uses them."""
    L = 1e-3
    mesh = box_tet_mesh(8, L, jitter=0.2, seed=4)
    mat = dataclasses.replace(QUARTZ, hardening=0.0)
    X = mesh.nodes
    u = L * np.column_stack([np.sin(np.pi * X[:, 1] / L), np.sin(np.pi * X[:, 2] / L),
                             np.sin(np.pi * X[:, 0] / L)])
    vol0 = el.tet_volumes(X, mesh.tets)
    nodal_vol0 = el.nodal_volumes(X, mesh.tets, len(X))
    bounds = np.array([0, mesh.n_tets])
    amplitude, steps, dt = 0.02, 100, 1e-9
    centre = X[mesh.tets].mean(axis=1)
    det_f = 1 + (amplitude * np.pi) ** 3 * np.prod(np.cos(np.pi * centre / L), axis=1)
    exact = -mat.bulk_modulus * np.log(det_f)
    error = {}
    for weight in (0.0, 1.0, 0.9):     # 0.9: stabilized by 0.1 of the element's own
        stress = np.zeros((6, mesh.n_tets))
        eps_p = np.zeros(mesh.n_tets)
        x = X.copy()
        for i in range(steps):
            x_new = X + amplitude * (i + 1) / steps * u
            vol_buf = np.zeros((1, len(X)))
            p_nodal = np.zeros(len(X))
            el.volume_pass(x_new, mesh.tets, vol_buf, bounds)
            el.nodal_pressure(vol_buf, nodal_vol0, mat.bulk_modulus, p_nodal)
            el.element_pass(x_new, (x_new - x) / dt, mesh.tets, vol0, stress, eps_p, p_nodal,
                            weight, dt, mat.bulk_modulus, mat.shear_modulus, mat.density,
                            mat.yield_stress, mat.hardening, 0.0, 0.0,
                            np.zeros((1, len(X), 3)), bounds, np.zeros((1, el.N_ELEMENT_OUT)),
                            np.ones(mesh.n_tets))
            x = x_new
        assert eps_p.mean() > 0.02                      # plastic flow everywhere
        pressure = -stress[:3].mean(axis=0)
        error[weight] = np.sqrt(np.mean((pressure - exact) ** 2))
    locked, relieved = error[0.0], error[1.0]
    assert locked > 1.0 * mat.yield_stress
    assert relieved < 0.25 * locked
    assert error[0.9] < 0.25 * locked


def test_selective_mass_scaling_lifts_the_step_and_keeps_the_statics():
    """fem.mass_scaling: the smallest tets get the density that lifts their stable step to the
    target (exactly), the grains' mass and the reported density stay the true ones, and a slow
    hydrostatic compression still gives K within 1 % with the energy balanced."""
    L = 1e-3
    mesh = box_tet_mesh(4, L, jitter=0.35, seed=4)
    x0, tets = mesh.nodes, np.asarray(mesh.tets, np.int64)
    length = el.characteristic_length(x0, tets)
    fraction = 0.9
    scale = el.mass_scale_factors(x0, tets, fraction)
    target = fraction * np.median(length)
    scaled = scale > 1.0
    assert 0 < scaled.sum() < len(tets)
    assert np.allclose(length[scaled] * np.sqrt(scale[scaled]), target, rtol=1e-12)
    assert np.all(length[~scaled] >= target)
    assert np.array_equal(el.mass_scale_factors(x0, tets, 0.0), np.ones(len(tets)))

    c = ELASTIC_QUARTZ.wave_speed
    transit = L / c
    speed = 2e-3 * L / (60 * transit)
    runs = {}
    for f in (0.0, fraction):
        solver = FemSolver(mesh, ELASTIC_QUARTZ,
                           WallProgramme.triaxial(speed, ramp_time=20 * transit),
                           fem(output_steps=5, mass_scaling=f))
        solver.run(StopWhen(end_time=150 * transit))
        runs[f] = solver
    plain, fast = runs[0.0], runs[fraction]
    # the first step is set by the smallest tet before, by the target after
    ratio = fast.history.arrays()["dt"][1] / plain.history.arrays()["dt"][1]
    assert ratio == pytest.approx(target / length.min(), rel=0.05)
    assert fast.added_mass_fraction > 0.0 and plain.added_mass_fraction == 0.0
    assert fast.grain_mass == plain.grain_mass
    h = fast.history.arrays()
    strain = np.log(h["box_size"][0].prod() / h["box_size"].prod(axis=1))
    late = h["time"] > 50 * transit
    K_fit = np.sum(h["pressure"][late] * strain[late]) / np.sum(strain[late] ** 2)
    assert K_fit == pytest.approx(ELASTIC_QUARTZ.bulk_modulus, rel=0.01)
    assert h["balance_error"][-1] < 0.01
    assert h["density"][-1] == pytest.approx(QUARTZ.density * np.exp(strain[-1]), rel=1e-9)


def test_mass_scaling_redone_on_a_deformed_mesh_lifts_the_step_and_keeps_the_statics():
    """el.mass_scale_factors_deformed (the quasi-static unloading's): on a deformed mesh the
    scaled tets' stable steps reach the target exactly (never above ``longest``), the others
    keep theirs; FemSolver.rescale_mass books the kinetic energy the new masses carry, so the
    balance is the same before and after, and a cube held at its static state stays there."""
    ringing = _hydrostatic_hold(0.0, 6)          # moving nodes: the kinetic energy jumps
    x, tets, vol0 = ringing.state.x, ringing.tets, ringing.vol0
    base = ringing.density_scale
    length = el.characteristic_length(x, tets) * np.sqrt(base * vol0 / el.tet_volumes(x, tets))
    fraction = 0.9
    scale = el.mass_scale_factors_deformed(x, tets, vol0, base, fraction)
    target = fraction * np.median(length)
    scaled = scale > base
    assert 0 < scaled.sum() < len(tets)
    assert np.allclose(length[scaled] * np.sqrt(scale[scaled] / base[scaled]), target,
                       rtol=1e-12)
    assert np.all(length[~scaled] >= target)
    capped = el.mass_scale_factors_deformed(x, tets, vol0, base, fraction, 0.8 * target)
    assert np.min(length * np.sqrt(capped / base)) == pytest.approx(0.8 * target, rel=1e-12)
    assert 0 < np.sum(capped > base) < scaled.sum()

    before = ringing.energies()
    ringing.rescale_mass(scale)
    after = ringing.energies()
    assert after["kinetic"] > before["kinetic"] > 0.0
    assert after["balance_error"] == pytest.approx(before["balance_error"], abs=1e-12)
    ringing.run(StopWhen(steps=300))
    assert ringing.energies()["balance_error"] < 0.01

    held = _hydrostatic_hold(0.7, 40)
    p, dt = held.pressure(), held.state.dt
    held.rescale_mass(el.mass_scale_factors_deformed(held.state.x, held.tets, held.vol0,
                                                     held.density_scale, fraction))
    assert held.added_mass_fraction > 0.0
    held.run(StopWhen(steps=300))
    assert held.state.dt > 1.05 * dt
    assert held.pressure() == pytest.approx(p, rel=1e-6)
