"""FEM core, numerics: kernels = NumPy reference, parallel = serial, exact resume, failures."""

import dataclasses

import numpy as np
import pytest

from porous_eos.config import load_config
from porous_eos.errors import ConfigError, SimulationError
from porous_eos.fem import reference
from porous_eos.fem.element import characteristic_length
from porous_eos.fem.material import Material
from porous_eos.fem.solver import ENERGY_NAMES, FemSolver, FemState, StopWhen
from porous_eos.fem.walls import WallProgramme
from porous_eos.meshing.box import box_tet_mesh, morton_renumbered

CFG = load_config()
QUARTZ = Material.from_config(CFG.material)


def fem(**kw):
    return dataclasses.replace(CFG.fem, **kw)


def plastic_problem(element="tet4", chunks=2, cells=3, seed=0, stabilization=0.0):
    """An irregular cube, plastic quartz, walls compressing it triaxially and a swirling initial
    velocity field strong enough to yield the grains in a few steps."""
    mesh = box_tet_mesh(cells, 1e-3, jitter=0.25, seed=seed)
    x = mesh.nodes / 1e-3
    rng = np.random.default_rng(seed)
    v0 = 3.0 * np.column_stack([-x[:, 0] + x[:, 1], -x[:, 1] - 0.5 * x[:, 2], -x[:, 2]])
    v0 += 0.3 * rng.standard_normal(v0.shape)
    prog = WallProgramme.triaxial(2.0)
    return FemSolver(mesh, QUARTZ, prog, fem(element=element,
                                             nodal_pressure_stabilization=stabilization),
                     chunks=chunks, initial_velocity=v0)


def rel_diff(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300)


@pytest.mark.parametrize("element, damping, stabilization", [
    ("tet4", 0.0, 0.0), ("tet4_nodal_pressure", 0.0, 0.0), ("tet4_nodal_pressure", 0.0, 0.2),
    ("tet4", 0.7, 0.0)])
def test_kernels_equal_numpy_reference(element, damping, stabilization):
    solver = plastic_problem(element, stabilization=stabilization)
    solver.damping = damping
    ref = solver.state.copy()
    for _ in range(25):
        solver.step()
        ref = reference.step(solver, ref)
    s = solver.state
    assert s.eps_p.max() > 0, "the problem must exercise plasticity"
    for name in ("x", "v", "stress", "eps_p", "wall_lo", "wall_hi"):
        assert rel_diff(getattr(s, name), getattr(ref, name)) < 1e-9, name
    assert rel_diff(s.energy[:5], ref.energy[:5]) < 1e-9
    damping_energy = s.energy[ENERGY_NAMES.index("damping")]
    assert (damping_energy > 0) == (damping > 0)
    assert damping_energy == pytest.approx(ref.energy[ENERGY_NAMES.index("damping")], rel=1e-9)
    assert rel_diff(s.wall_force, ref.wall_force) < 1e-9
    assert s.dt == pytest.approx(ref.dt, rel=1e-12)


@pytest.mark.parametrize("damping", [0.0, 0.7])
def test_blocked_nodal_update_equals_the_reference_and_zeroes_its_inputs(damping):
    """The nodal update in blocks of BLOCK nodes: chunks of several blocks and a partial last
    one, three force buffers and the extra forces summed, walls clamping some coordinates,
    local damping; the buffers and the extra forces it takes are zero afterwards."""
    from porous_eos.fem import walls as wl
    from porous_eos.fem.element import BLOCK, chunk_bounds

    rng = np.random.default_rng(3)
    n, n_buf = 5 * BLOCK + 7, 3
    x = rng.uniform(0.0, 1e-3, (n, 3))
    v = rng.standard_normal((n, 3))
    mass = rng.uniform(1e-9, 2e-9, n)
    force_buf = rng.standard_normal((n_buf, n, 3)) * 1e-3
    f_extra = rng.standard_normal((n, 3)) * 1e-4
    forces = force_buf.sum(axis=0) + f_extra
    extra_in = f_extra.copy()
    lo, hi = np.full(3, 0.05e-3), np.full(3, 0.95e-3)      # ~10 % of the nodes past a wall
    on = np.array([1.0, 1.0, 1.0, 0.0, 1.0, 1.0])          # the y_hi wall off
    dt_prev, dt_next = 1e-9, 1.1e-9
    ref_x, ref_v, ref_wall, ref_kinetic, ref_damping = reference.nodal_update(
        x, v, mass, forces, dt_prev, dt_next, lo, hi, on, damping)
    out = np.zeros((n_buf, wl.N_NODAL_OUT))
    bounds = chunk_bounds(n, n_buf)
    assert len(np.unique(bounds)) == n_buf + 1 and bounds[1] > BLOCK   # blocks in every chunk
    x_new, v_new = x.copy(), v.copy()
    wl.nodal_update(x_new, v_new, mass, force_buf, f_extra, True, dt_prev, dt_next, lo, hi, on,
                    bounds, out, damping)
    total = out.sum(axis=0)
    assert np.any(ref_wall[on > 0] > 0) and ref_wall[3] == 0.0
    assert rel_diff(x_new, ref_x) < 1e-14 and rel_diff(v_new, ref_v) < 1e-12
    assert rel_diff(total[:wl.N_WALLS], ref_wall) < 1e-12
    assert total[wl.OUT_KINETIC] == pytest.approx(ref_kinetic, rel=1e-12)
    assert total[wl.OUT_DAMPING_WORK] == pytest.approx(ref_damping, rel=1e-10, abs=0.0)
    assert (total[wl.OUT_DAMPING_WORK] < 0) == (damping > 0)
    extra_work = np.sum(extra_in * 0.5 * (v + v_new)) * 0.5 * (dt_prev + dt_next)
    assert total[wl.OUT_EXTRA_WORK] == pytest.approx(extra_work, rel=1e-12)
    assert not force_buf.any() and not f_extra.any()


def test_parallel_equals_serial_and_reruns_are_bit_identical():
    runs = {}
    for chunks in (1, 3, 3):
        solver = plastic_problem(chunks=chunks)
        solver.run(StopWhen(steps=40))
        runs.setdefault(chunks, []).append(solver.state)
    serial, par, par_again = runs[1][0], runs[3][0], runs[3][1]
    for name in ("x", "v", "stress", "eps_p", "energy"):
        assert rel_diff(getattr(par, name), getattr(serial, name)) < 1e-11, name
        assert np.array_equal(getattr(par, name), getattr(par_again, name)), name


def test_checkpoint_resume_is_bit_identical():
    solver = plastic_problem()
    solver.run(StopWhen(steps=30))
    saved = solver.checkpoint()
    solver.run(StopWhen(steps=30))
    resumed = FemSolver(solver.mesh, solver.material, solver.programme, solver.fem,
                        chunks=solver.n_chunks, state=FemState.from_arrays(saved))
    assert resumed.state.step == 30
    resumed.run(StopWhen(steps=30))
    for name, value in solver.state.to_arrays().items():
        assert np.array_equal(value, resumed.state.to_arrays()[name]), name


def test_run_stops_on_density_and_continues():
    mesh = box_tet_mesh(2, 1e-3)
    solver = FemSolver(mesh, QUARTZ, WallProgramme.triaxial(5.0), fem(output_steps=10))
    result = solver.run(StopWhen(density_at_least=2660.0, steps=100000))
    assert result.reason == "density" and 2660.0 <= solver.density() < 2661.0
    rows = len(solver.history)
    result = solver.run(StopWhen(steps=20))
    assert result.reason == "steps" and len(solver.history) > rows
    h = solver.history.arrays()
    assert np.all(np.diff(h["time"]) > 0) and h["wall_force"].shape[1] == 6


@pytest.mark.parametrize("speed, q1, what", [(1e6, 0.0, "inverted"),
                                             (2e4, 0.06, "time step collapsed")])
def test_failure_stops_with_one_clear_line_and_keeps_history(speed, q1, what):
    mesh = box_tet_mesh(2, 1e-3)
    v0 = np.zeros_like(mesh.nodes)
    centre = np.argmin(np.linalg.norm(mesh.nodes - 0.5e-3, axis=1))
    v0[centre] = [speed, 0.0, 0.0]   # the centre node shot through (or into) its neighbours
    # without bulk viscosity the step does not shrink ahead of the node: it inverts at once
    settings = fem(output_steps=1, bulk_viscosity_linear=q1, bulk_viscosity_quadratic=25 * q1)
    solver = FemSolver(mesh, QUARTZ, WallProgramme.triaxial(0.0), settings, initial_velocity=v0)
    with pytest.raises(SimulationError) as info:
        solver.run(StopWhen(steps=1000))
    message = str(info.value)
    assert "\n" not in message
    assert what in message and "at step" in message and "t = " in message
    assert "element" in message and "(body 0)" in message and "lower the wall speed" in message
    assert len(info.value.history) >= 2


def test_time_step_is_the_proven_stable_bound():
    # dt = safety * l / c at rest (no viscosity): l = 1/sqrt(sum |grad N|^2)
    mesh = box_tet_mesh(2, 1e-3, jitter=0.2)
    settings = fem()
    solver = FemSolver(mesh, QUARTZ, WallProgramme.triaxial(0.0), settings)
    solver.step()
    length = characteristic_length(mesh.nodes, mesh.tets).min()
    expected = settings.time_step_safety * length / QUARTZ.wave_speed
    assert solver.state.dt == pytest.approx(expected, rel=1e-12)


def test_renumbering_keeps_the_mesh():
    mesh = box_tet_mesh(4, 1e-3, jitter=0.2)
    out, node_order, tet_order = morton_renumbered(mesh)
    assert np.allclose(out.nodes, mesh.nodes[node_order])
    assert np.allclose(np.sort(out.tet_volumes()), np.sort(mesh.tet_volumes()))
    assert np.array_equal(node_order[out.tets], mesh.tets[tet_order])


def test_fem_config_errors_are_one_line():
    with pytest.raises(ConfigError, match=r"fem.element: 'tet10' is not allowed"):
        load_config(overrides={"fem": {"element": "tet10"}})
    with pytest.raises(ConfigError, match=r"fem.time_step_safety: 1.5 must be"):
        load_config(overrides={"fem": {"time_step_safety": 1.5}})
    # the contact's springs need the margin their cap leaves: 1/sqrt(1 + 2^2/4) = 0.707
    with pytest.raises(ConfigError, match=r"^fem.time_step_safety: 0.8 must be <= 0.707 with "
                                          r"contact.max_omega_dt 2 "):
        load_config(overrides={"contact": {"max_omega_dt": 2.0}})
    load_config(overrides={"contact": {"max_omega_dt": 2.0}, "fem": {"time_step_safety": 0.7}})


class ConstantPull:
    """An extra force term: a constant force on a few nodes (a stand-in for contact)."""

    name = "pull"

    def __init__(self, nodes, force):
        self.nodes, self.force, self.calls = nodes, np.asarray(force, float), 0

    def add_forces(self, x, v, f, dt, time):
        f[self.nodes] += self.force
        self.calls += 1

    def state_arrays(self):
        return {"calls": np.array(self.calls)}

    def restore_state(self, arrays):
        self.calls = int(arrays["calls"])


def test_extra_force_terms_enter_the_step_and_the_energy_balance():
    mesh = box_tet_mesh(2, 1e-3)
    top = np.nonzero(mesh.nodes[:, 2] > 1e-3 - 1e-9)[0]
    pull = ConstantPull(top, [0.0, 0.0, 50.0])           # pulls the top face off the wall
    active = (True, True, True, True, True, False)
    solver = FemSolver(mesh, QUARTZ, WallProgramme.triaxial(0.0, active=active),
                       fem(output_steps=10), force_terms=[pull])
    x0 = solver.state.x.copy()
    solver.run(StopWhen(steps=300))
    e = solver.energies()
    work_by_pull = np.sum(pull.force * (solver.state.x[top] - x0[top]))
    assert pull.calls == 300 and solver.state.terms["pull"]["calls"] == 300
    assert work_by_pull > 0
    # the term's work is what the solver books (as energy taken from 'contact'), and it closes
    assert -e["contact"] == pytest.approx(work_by_pull, rel=0.02)
    assert e["balance_error"] < 0.01


def test_boundary_faces_are_outward_and_renumbering_keeps_body_fields():
    from porous_eos.meshing.topology import boundary_faces

    mesh = box_tet_mesh(3, 2e-3, jitter=0.1, seed=3)
    tris, _ = boundary_faces(np.asarray(mesh.tets))
    a, b, c = (mesh.nodes[tris[:, k]] for k in range(3))
    # divergence theorem: sum over the boundary of (centroid . n) A / 3 is the enclosed volume
    enclosed = np.einsum("ij,ij->i", (a + b + c) / 3.0, np.cross(b - a, c - a)).sum() / 6.0
    assert enclosed == pytest.approx(mesh.volume, rel=1e-12)
    out, _, _ = morton_renumbered(mesh)
    np.testing.assert_array_equal(out.body_shift, mesh.body_shift)
    np.testing.assert_array_equal(out.body_sphere, mesh.body_sphere)


#: one solver run printed exactly (hex floats): the state and every energy after 60 steps
_EXACT_RUN = """
import dataclasses, numpy as np
from porous_eos.config import load_config
from porous_eos.fem.material import Material
from porous_eos.fem.solver import FemSolver, StopWhen
from porous_eos.fem.walls import WallProgramme
from porous_eos.meshing.box import box_tet_mesh
cfg = load_config()
mesh = box_tet_mesh(6, 1e-3, jitter=0.25, seed=0)
x = mesh.nodes / 1e-3
v0 = 3.0 * np.column_stack([-x[:, 0] + x[:, 1], -x[:, 1] - 0.5 * x[:, 2], -x[:, 2]])
solver = FemSolver(mesh, Material.from_config(cfg.material), WallProgramme.triaxial(2.0),
                   cfg.fem, chunks=2, initial_velocity=v0)
solver.damping = 0.7
solver.run(StopWhen(steps=60))
s = solver.state
for name in ("x", "v", "stress", "eps_p", "energy", "wall_force"):
    print(name, [float(value).hex() for value in np.ravel(getattr(s, name))[::7]])
"""


def test_kernels_compiled_now_and_loaded_from_the_cache_give_the_same_bits(tmp_path):
    """numba optimises a kernel it has just compiled and one it loads from its cache
    differently (numba issue 10617). Where that let LLVM re-split a sum, the energies of a
    resumed build differed from the uninterrupted one's in the last bits (the kernels' sums
    are now ordered: element/kernel.py ORDERED_OPTIONS)."""
    import os
    import subprocess
    import sys
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    runs = [subprocess.run([sys.executable, "-c", _EXACT_RUN], env=env, capture_output=True,
                           text=True, timeout=600) for _ in range(2)]
    for run in runs:
        assert run.returncode == 0, run.stderr[-2000:]
    assert any((tmp_path / "numba-cache").rglob("*.nbc")), "the first run cached no kernel"
    fresh, cached = (dict(line.split(" ", 1) for line in run.stdout.splitlines())
                     for run in runs)
    assert fresh.keys() == {"x", "v", "stress", "eps_p", "energy", "wall_force"}
    for name in fresh:
        assert fresh[name] == cached[name], name
