"""The compression protocol against exact answers: full closure gives the solid's bulk response,
unloading is elastic and returns to zero pressure, energy balances, and a killed run resumes to
the same curves."""

from __future__ import annotations

import dataclasses

import types

import numpy as np
import pytest

from porous_eos import simulate as sm
from porous_eos.config import load_config
from porous_eos.simulate import loading, workfolder
from porous_eos.simulate import unloading as unloading_methods
from porous_eos.simulate.unloading import equilibrium, quasi_static
from porous_eos.errors import UserError
from porous_eos.fem.solver import FemSolver
from porous_eos.fit import branch_sound_speed, tangent_sound_speed
from porous_eos.fem.element.tets import tet_volumes
from porous_eos.fem.state import StopWhen
from porous_eos.fem.walls import WallProgramme
from porous_eos.meshing import mesh_packing
from porous_eos.packing import pack
from porous_eos.packing.model import Packing
from porous_eos.porous_models.hollow_sphere import HollowSphere


def test_default_peak_densities_spread_from_initial_to_target():
    cfg = load_config("paper")
    peaks = sm.peak_densities(cfg.simulation, 1650.0)
    assert len(peaks) == cfg.simulation.unloadings == 8
    assert peaks[-1] == cfg.simulation.target_density
    assert np.allclose(np.diff(peaks), (cfg.simulation.target_density - 1650.0) / 8)


def test_peak_density_outside_the_run_is_one_clear_line():
    cfg = load_config(overrides={"simulation": {"rho_max": [1500.0]}})
    with pytest.raises(UserError, match=r"simulation.rho_max: 1500 kg/m\^3 must lie above"):
        sm.peak_densities(cfg.simulation, 1650.0)


def test_wall_programme_is_the_papers_boundary_condition():
    sim = load_config().simulation
    prog = sm.loading_programme(sim, 2e-3)
    ramp = sim.start_ramp_strain / sim.strain_rate
    v = prog.velocity(2 * ramp)
    # eq. (1): walls at x_i = 0 fixed, walls at x_i = l moving inward at v0 = rate * l
    assert np.allclose(v[0::2], 0.0)
    assert np.allclose(v[1::2], -sim.strain_rate * 2e-3)
    assert np.allclose(prog.velocity(0.0), 0.0)
    assert np.allclose(prog.velocity(ramp / 2), v / 2)
    uni = sm.loading_programme(load_config(overrides={"simulation": {"mode": "uniaxial"}})
                               .simulation, 2e-3).velocity(2 * ramp)
    assert uni[1] < 0 and np.allclose(uni[2:], 0.0)


@pytest.mark.parametrize("start_ramp_strain, spike", [(0.06, False), (0.002, True)])
def test_the_loading_starts_without_a_pressure_spike(start_ramp_strain, spike):
    """Walls starting at full speed drive the grain pieces they cut into the packing as an
    impact: the pressure before rho0 + 1 % tops the pressure at rho0 + 3 % (the paper's start,
    0.2 % ramp). The default ramp lets the pressure rise from zero: the largest value before
    rho0 + 1 % stays below half the pressure at rho0 + 3 %."""
    cfg = load_config("draft", overrides={
        "packing": {"grains": 12}, "mesh": {"elements_per_box": 10, "cache": False},
        "simulation": {"start_ramp_strain": start_ramp_strain}})
    mesh = mesh_packing(pack(cfg.packing), cfg.mesh)
    ctx = sm.RunContext.of(mesh, cfg)
    rho0 = ctx.initial_density
    solver = ctx.new_solver(sm.loading_programme(cfg.simulation, mesh.box_length))
    solver.run(StopWhen(density_at_least=1.031 * rho0))
    rows = solver.history.arrays()
    early = rows["pressure"][rows["density"] < 1.01 * rho0]
    at_3 = np.interp(1.03 * rho0, rows["density"], rows["pressure"])
    assert early[0] == 0.0 and at_3 > 0.0
    assert (early.max() > 0.5 * at_3) == spike, (early.max(), at_3)


def test_unloading_turns_the_walls_round_smoothly():
    sim = load_config().simulation
    v_load = sm.wall_programme(sim, 1e-3).velocity(1.0)
    prog = sm.wall_programme(sim, 1e-3, sim.unloading.rate_factor, start_time=5e-6,
                             direction=-1.0, start_velocity=v_load)
    assert np.allclose(prog.velocity(5e-6), v_load)
    assert np.allclose(prog.velocity(1.0), -v_load * sim.unloading.rate_factor)


def test_every_configured_unloading_method_has_its_module():
    from porous_eos.config import UnloadingConfig

    method = next(f for f in dataclasses.fields(UnloadingConfig) if f.name == "method")
    assert set(unloading_methods.METHODS) == set(method.metadata["choices"])


# ---- runs on a small exact packing ----------------------------------------------------------

def _cubic_packing(gap=1e-3):
    """8 spheres on a simple cubic lattice (2 x 2 x 2) in a periodic box of L = 1 mm, each
    sphere a hair smaller than touching: packing fraction pi/6 (1 - gap)^3."""
    length = 1e-3
    a = length / 2
    centres = np.array([[i, j, k] for i in range(2) for j in range(2) for k in range(2)],
                       float) * a + a / 2
    return Packing(centres, np.full(8, a / 2 * (1 - gap)), length, seed=0)


def _small_config(**simulation):
    # unloading.end_fraction 0: the branches must come down to zero pressure itself
    sim = dict(target_density=2750.0, rho_max=[2000.0, 2750.0], strain_rate=2.0e4,
               unloading=dict(end_fraction=0.0, rate_factor=0.5))
    sim.update(simulation)
    return load_config("draft", overrides={
        "mesh": {"elements_per_box": 12, "cache": False, "processes": 1},
        "fem": {"output_steps": 20, "mass_scaling": 0.0},
        "simulation": sim})



# Known defect, kept visible (measured on this 8-sphere cubic packing, h = L/12, sigma_y 40 MPa,
# beta 400 MPa; the grains no longer rattle: kinetic/wall work < 0.1 %):
# * unloading is not purely elastic: with the quasi-static stairs 5.9 % (rho_max 2023) and 23 %
#   (rho_max 2784) of the loading's plastic work is added while unloading (10 % and 18 % with
#   the continuous reversal; measured 2026-12-14 with penalty_scale 1), in the lower half of
#   each branch: the first 20 % of the pressure drop, which gives c, adds 0 and 0.7 %
#   (test_the_top_of_each_unloading_is_elastic). Reverse yielding on unloading of heavily
#   loaded elastic-plastic spheres is known (Kadin, Kligerman & Etsion 2006); whether the
#   paper's "unloading is elastic" holds at this compaction is open.
# strict=True: the day the physics passes, xfail turns into a failure, and the marker must go.
REYIELDING_ON_UNLOADING = pytest.mark.xfail(
    strict=True, reason="re-yielding in the lower half of each unloading (see above)")


def _cubic_loading(cfg, to_density: float):
    """The cubic packing's mesh and its solver, loaded to ``to_density`` (kg/m^3)."""
    mesh = mesh_packing(_cubic_packing(), cfg.mesh)
    solver = sm.RunContext.of(mesh, cfg).new_solver(
        sm.loading_programme(cfg.simulation, mesh.box_length),
        damping=cfg.simulation.loading_damping)
    solver.run(StopWhen(density_at_least=to_density))
    return mesh, solver


def _cubic_loading_curve(cfg, to_density: float):
    """Density (kg/m^3) and wall pressure (Pa) of one loading of the cubic packing."""
    _, solver = _cubic_loading(cfg, to_density)
    return np.asarray(solver.history["density"]), np.asarray(solver.history["pressure"])


def _closure_config(size: int, hardening: float, to_density: float,
                    stabilization: float = 0.05):
    """The nodal-pressure tet (stabilized by 0.05 unless told) with the edge-to-edge pass: the
    element that flows into the pores' corners, and the contact that keeps faceted grains
    apart."""
    return load_config("draft", overrides={
        "mesh": {"elements_per_box": size, "cache": False, "processes": 1},
        "fem": {"output_steps": 20, "mass_scaling": 0.0, "element": "tet4_nodal_pressure",
                "nodal_pressure_stabilization": stabilization},
        "contact": {"edge_to_edge": True},
        "material": {"hardening": hardening},
        "simulation": {"target_density": to_density, "rho_max": [to_density],
                       "strain_rate": 2.0e4}})


def _hollow_sphere(cfg):
    mat = cfg.material
    return HollowSphere(mat.yield_stress, mat.hardening, mat.bulk_modulus, mat.density,
                        porosity_0=_cubic_packing().porosity)


@pytest.mark.slow
def test_full_closure_gives_the_solid_bulk_response():
    """Beyond full pore closure dP/drho = K / rho: the loading's c is the solid's sqrt(K/rho)
    within 5 %. The pores must be closed for that, and with hardening grains they are not:
    the solid next to a pore has hardened by beta e_p with e_p of a few, and the hollow
    sphere (porous_models/hollow_sphere.py) puts 2 % of the box still empty at 2700 kg/m^3
    with beta = 400 MPa, and the loading slope 28 % below the solid's over 2680-2750
    (test_the_last_pores_close_as_a_hollow_sphere). So the grains here are perfectly
    plastic, as in Carroll & Holt's pore collapse, P = (2/3) sigma_y ln(1/f): at the
    pressure reached at 2680 kg/m^3 the pores are closed. What is left is the mesh at the
    pores' corners: c is 13-16 % low at L/12 with either element, and 9 % low at L/24 with
    tet4, which locks; the nodal-pressure tet is 2.7 % low at L/24
    (validation/results/contact/hollow_sphere.txt)."""
    cfg = _closure_config(24, 0.0, 2760.0)
    rho, p = _cubic_loading_curve(cfg, 2760.0)
    window = (rho > 2680.0) & (rho <= 2750.0)
    # the premise, from the analytic pore collapse at the pressure the run reached
    porosity_closed = np.exp(-1.5 * p[window][0] / cfg.material.yield_stress)
    assert porosity_closed < 1e-6
    slope = np.polyfit(rho[window], p[window], 1)[0]
    c_solid = np.sqrt(cfg.material.bulk_modulus / np.mean(rho[window]))
    assert np.sqrt(slope) == pytest.approx(c_solid, rel=0.05)


@pytest.mark.slow
def test_the_last_pores_close_as_a_hollow_sphere():
    """With hardening grains (beta = 400 MPa) the last pores close as the analytic hollow
    sphere says: the loading pressure at 2850 and 2900 kg/m^3 within 5 % of it. Where that
    holds, the sphere's idealization is small: its starting porosity f0 moves P there by
    -2.3 / +2.1 % over 0.3 < f0 < 0.6, and with the edge pass the nodal-pressure tet at L/12
    and L/24 and tet4 at L/24 stay within 3.1 % of it (tet4 at L/12 locks: 8-10 % above;
    validation/results/contact/hollow_sphere.txt). Nearer the
    solid's density the pores' shape matters (the meshes lie between 8 % above and 37 % below
    the sphere at 2700 kg/m^3), so the slope over 2680-2750 is only asserted to be no
    solid's: 28 % below it on the sphere, 12-25 % on the meshes."""
    cfg = _closure_config(12, 400.0e6, 2900.0)
    rho, p = _cubic_loading_curve(cfg, 2900.0)
    sphere = _hollow_sphere(cfg)
    for target in (2850.0, 2900.0):
        i = min(np.searchsorted(rho, target), len(rho) - 1)
        assert p[i] == pytest.approx(float(sphere.pressure(rho[i])), rel=0.05), target
    window = (rho > 2680.0) & (rho <= 2750.0)
    slope = np.polyfit(rho[window], p[window], 1)[0]
    assert np.sqrt(slope) < 0.95 * np.sqrt(cfg.material.bulk_modulus / np.mean(rho[window]))


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    cfg = _small_config()
    mesh = mesh_packing(_cubic_packing(), cfg.mesh)
    branches = sm.run_protocol(mesh, cfg, tmp_path_factory.mktemp("work"), log=lambda *_: None)
    return cfg, mesh, branches


def _unloaded_beyond_closure(tmp_path, contact=None):
    """The cubic packing loaded to 2850 kg/m^3 and unloaded from there, with the ``contact``
    overrides: (its branch, c(rho_max) of the branch, the compressed solid's sqrt(K/rho))."""
    cfg = _small_config(target_density=2850.0, rho_max=[2850.0])
    if contact:
        cfg = cfg.replace({"contact": contact})
    mesh = mesh_packing(_cubic_packing(), cfg.mesh)
    branch = sm.run_protocol(mesh, cfg, tmp_path, log=lambda *_: None).unloading[0]
    speed = branch_sound_speed(branch, cfg.fit.sound_speed_drop_fraction,
                               cfg.fit.sound_speed_min_points)
    assert branch.rho_max > 1.05 * cfg.material.density
    return branch, speed, np.sqrt(cfg.material.bulk_modulus / branch.rho_max)


@pytest.mark.slow
def test_the_solid_slope_beyond_closure_is_the_solids(tmp_path):
    """Unloaded from beyond pore closure (rho_max 2850 kg/m^3, above the solid's 2650), the
    RVE's c(rho_max) is the compressed solid's sqrt(K/rho) within 3 %: pores do not reopen
    elastically, so what could soften the slope is the contact's own gap, a compliance in
    series with every grain. With the previous penalty (penalty_scale 1, max_omega_dt 0.8) it
    was 5.1 % low here, and 11.7 % low on the 20-grain draft RVE at L/12."""
    branch, speed, c_solid = _unloaded_beyond_closure(tmp_path)
    assert speed.c == pytest.approx(c_solid, rel=0.03), (speed, c_solid)
    assert speed.error < 0.03 * c_solid
    # the static tangent of the same state (no stairs) gives the solid's slope too
    assert branch.attrs["top_tangent_sound_speed_m_s"] == pytest.approx(c_solid, rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize("closure", [1.0e-6, 0.0], ids=["closing_layer", "linear_layer"])
def test_only_a_rough_layer_that_closes_keeps_the_solid_slope_beyond_closure(tmp_path, closure):
    """Rough grains (contact.interface_stiffness 2e14 Pa/m, the layer that brings c(rho_max)
    onto SJOBO's at 2086-2300 kg/m^3, validation/results/rough_contact/) unloaded from
    2850 kg/m^3 as above. A linear layer keeps its gap t / k_n in series with every grain at
    any traction: c stays far below the solid's sqrt(K/rho). A layer that closes by at most
    u_max = 1 um (contact.interface_closure, the hyperbolic law) stiffens into the penalty
    alone, and c is the solid's within 3 %, as for smooth grains."""
    branch, speed, c_solid = _unloaded_beyond_closure(
        tmp_path, {"interface_stiffness": 2.0e14, "interface_closure": closure})
    if closure:
        assert speed.c == pytest.approx(c_solid, rel=0.03), (speed, c_solid)
        assert branch.attrs["top_tangent_sound_speed_m_s"] == pytest.approx(c_solid, rel=0.03)
    else:
        assert speed.c < 0.9 * c_solid, (speed, c_solid)


@pytest.mark.slow
def test_grains_beyond_closure_do_not_overlap_with_the_edge_pass():
    """Matter does not overlap: loaded past the solid's density (2850 kg/m^3), the grains'
    summed volume stays within the box, and the wall pressure is the box average of the
    grains' stress (at rest, the mean stress theorem). Node-to-surface contact alone lets
    faceted surfaces cross between their nodes, and the nodal-pressure tet's grains then
    exceed the box by about 2 % (validation/contact_closure.py --edges); the edge-to-edge pass
    (fem/contact/edges.py) pushes crossed edges apart."""
    cfg = _closure_config(12, 400.0e6, 2850.0, stabilization=0.0)
    mesh, solver = _cubic_loading(cfg, 2850.0)
    state = solver.state
    volumes = np.abs(tet_volumes(state.x, mesh.tets))
    box = solver.box_volume()
    assert volumes.sum() <= box
    mean_stress = -(state.stress[0] + state.stress[1] + state.stress[2]).dot(volumes) / 3.0
    assert solver.pressure() == pytest.approx(mean_stress / box, rel=0.03)
    assert solver.history.last_row()["balance_error"] < 0.02


@pytest.mark.slow
@REYIELDING_ON_UNLOADING
def test_unloading_is_elastic_and_returns_to_zero_pressure(small_run):
    cfg, _, branches = small_run
    for branch, checkpoint in zip(branches.unloading, (2000.0, 2750.0)):
        # the branch starts at its peak density, a little past the checkpoint (the walls
        # decelerate over simulation.unloading.stop_crossings)
        assert checkpoint <= branch.rho_max == branch.density.max() < checkpoint * 1.02
    for branch in branches.unloading:
        assert branch.pressure[0] > 1e6
        # down to its foot: flattened contacts keep a residual pressure of a few per cent
        assert branch.pressure[-1] <= 0.05 * branch.pressure[0]
        plastic = branch.energies["plastic"]
        # no new plastic work while unloading (paper section 3.3): < 1 % of what loading did
        assert plastic[-1] - plastic[0] < 0.01 * plastic[0]
        assert branch.energy_balance_error() < 0.02


@pytest.mark.slow
def test_the_top_of_each_unloading_is_elastic(small_run):
    """The part of a branch that gives c (its first fit.sound_speed_drop_fraction of pressure
    drop) adds no plastic work worth the name: eq. 5's c is an elastic wave speed."""
    cfg, _, branches = small_run
    for branch in branches.unloading:
        p, plastic = branch.pressure, branch.energies["plastic"]
        top = p >= p[0] * (1.0 - cfg.fit.sound_speed_drop_fraction)
        assert top.sum() >= cfg.fit.sound_speed_min_points
        assert plastic[top][-1] - plastic[0] < 0.01 * plastic[0]
        assert branch.attrs["unsettled_holds"] == 0


@pytest.mark.slow
def test_the_static_tangent_at_rest_gives_the_stairs_c(small_run):
    """Two independent measures of c(rho_max) on the same settled state: the stairs' fit
    (dynamic holds, fit.branch_sound_speed) and the RVE's static tangent (one sparse solve,
    fem/tangent.py) agree within twice the fit's error plus the order of the terms the tangent
    leaves out (fit.tangent_sound_speed: P / (2 rho c^2) of c; 3 % at 2.2 GPa). The triaxial
    move raises every axis's wall stress."""
    cfg, _, branches = small_run
    for branch in branches.unloading:
        speed = branch_sound_speed(branch, cfg.fit.sound_speed_drop_fraction,
                                   cfg.fit.sound_speed_min_points)
        tangent = tangent_sound_speed(branch)
        assert abs(tangent.c - speed.c) <= 2.0 * speed.error + tangent.error, \
            (branch.rho_max, tangent, speed)
        change = np.array(branch.attrs["top_tangent_stress_change_Pa"])
        assert np.all(change > 0)


@pytest.mark.slow
def test_loading_energy_balance(small_run):
    _, _, branches = small_run
    assert branches.loading.energy_balance_error() < 0.02


@pytest.mark.slow
def test_killed_run_resumes_to_the_same_curves(small_run, tmp_path, monkeypatch):
    cfg, mesh, reference = small_run
    cfg = cfg.replace({"simulation": {"checkpoint_seconds": 1.0}})
    calls = {"n": 0}
    real_run = FemSolver.run

    def dying_run(self, stop):
        calls["n"] += 1
        if calls["n"] == 6:
            raise KeyboardInterrupt  # the kill, after some chunks and at least one checkpoint
        return real_run(self, stop)

    clock = iter(range(0, 10 ** 6, 10))  # 10 s between polls: a checkpoint after every chunk
    monkeypatch.setattr(workfolder, "_clock", lambda: next(clock))
    monkeypatch.setattr(FemSolver, "run", dying_run)
    with pytest.raises(KeyboardInterrupt):
        sm.run_protocol(mesh, cfg, tmp_path, log=lambda *_: None)
    monkeypatch.setattr(FemSolver, "run", real_run)
    said = []
    resumed = sm.run_protocol(mesh, cfg, tmp_path, resume=True, log=said.append)
    assert any(line.startswith("resuming the loading run at step") for line in said), said
    np.testing.assert_array_equal(resumed.loading.pressure, reference.loading.pressure)
    np.testing.assert_array_equal(resumed.loading.density, reference.loading.density)
    for a, b in zip(resumed.unloading, reference.unloading):
        np.testing.assert_array_equal(a.pressure, b.pressure)


def test_unloading_walls_stop_hold_and_reverse():
    """With a dwell the walls decelerate to rest, hold for the configured wave crossings, then
    unload at the unloading speed; the branch starts at the release time."""
    from porous_eos.fem.material import Material
    cfg = load_config(overrides={"simulation": {"unloading": {"dwell": 10.0}}})
    sim, material = cfg.simulation, Material.from_config(cfg.material)
    box, t0 = 1e-3, 5e-6
    v_load = sm.wall_programme(sim, box).velocity(1.0)
    prog, release = sm.unloading_programme(sim, box, material, t0, v_load)
    crossing = box / np.sqrt(material.constrained_modulus / material.density)
    ramp = sim.ramp_strain / (sim.strain_rate * sim.unloading.rate_factor)
    assert release == pytest.approx(t0 + ramp + 10.0 * crossing)
    assert np.allclose(prog.velocity(t0), v_load)
    assert np.allclose(prog.velocity(t0 + ramp + 0.5 * (release - t0 - ramp)), 0.0)
    assert np.allclose(prog.velocity(release + 2 * ramp), -v_load * sim.unloading.rate_factor)
    none = cfg.replace({"simulation": {"unloading": {"dwell": 0.0}}}).simulation
    _, at_once = sm.unloading_programme(none, box, material, t0, v_load)
    assert at_once == t0


# ---- quasi-static unloading against the exact elastic answer --------------------------------

def _squeezed_elastic_cube(tmp_path, cfg):
    """One elastic quartz cube (no grains, no pores) compressed triaxially by the loading
    programme to about 1 % volume strain, its state saved as a rho_max checkpoint."""
    import dataclasses

    from porous_eos.meshing.box import box_tet_mesh
    from porous_eos.fem.material import Material
    from porous_eos.fem.solver import StopWhen

    material = dataclasses.replace(Material.from_config(cfg.material), yield_stress=1e15)
    mesh = box_tet_mesh(4, 1e-3, jitter=0.2, seed=2)
    lo, hi = sm.solid_wall_box(mesh)
    solver = sm.new_solver(mesh, cfg, material, sm.wall_programme(cfg.simulation, 1e-3), lo,
                           hi)
    rho_max = 1.01 * material.density
    solver.run(StopWhen(density_at_least=rho_max))
    checkpoint = tmp_path / "rho_max_0.h5"
    workfolder.save_state(checkpoint, solver, {"kind": "rho_max", "rho_max": rho_max})
    return mesh, material, checkpoint, rho_max


def _unload_cube(mesh, cfg, material, checkpoint, rho_max):
    """The unloading branch of the squeezed cube, its initial density below the solid's."""
    ctx = sm.RunContext(mesh, cfg, material, 0.9 * material.density)
    return sm.unload(ctx, sm.UnloadingJob(rho_max, checkpoint))


# the paper preset's finer stairs and holds (presets/paper.yaml), against the defaults
PAPER_STAIRS = {key: getattr(load_config("paper").simulation.unloading, key) for key in (
    "stair_drops", "hold_tolerance", "end_fraction")}


@pytest.mark.parametrize("method, stairs", [("quasi_static", "paper"),
                                            ("quasi_static", "default"),
                                            ("quasi_static", "relaxation"),
                                            ("continuous", "default")])
def test_unloading_an_elastic_cube_gives_its_bulk_sound_speed(tmp_path, method, stairs):
    """P = K ln(rho / rho_s) for a solid cube under hydrostatic strain, so the unloading branch
    must have dP/drho = K / rho and the sound speed sqrt(K / rho_max) (paper eq. 5). The
    quasi-static branch is equilibrium points, each on the exact curve to within what its holds
    allow (measured: 0.2 % of P(rho_max) with the paper's holds to 2 % of a stair's drop; the
    default's 5 % of a 35 % stair allow 1.75 %); the paper's continuous reversal at half the
    loading speed is a release wave and misses it."""
    unloading = {"method": method, **(PAPER_STAIRS if stairs == "paper" else {}),
                 **({"equilibrium": "relaxation"} if stairs == "relaxation" else {})}
    cfg = load_config("draft", overrides={"fem": {"mass_scaling": 0.0},
                                          "simulation": {"unloading": unloading}})
    mesh, material, checkpoint, rho_max = _squeezed_elastic_cube(tmp_path, cfg)
    branch = _unload_cube(mesh, cfg, material, checkpoint, rho_max)
    exact = material.bulk_modulus * np.log(branch.density / material.density)
    c_exact = np.sqrt(material.bulk_modulus / branch.rho_max)
    c = branch_sound_speed(branch, cfg.fit.sound_speed_drop_fraction,
                           cfg.fit.sound_speed_min_points).c
    # once the walls leave the cube (rho < rho_s) it is free, at P = 0, not in tension
    squeezed = exact > 0
    off_curve = np.max(np.abs(branch.pressure - exact)[squeezed]) / branch.pressure[0]
    allowed = 2e-3 if stairs == "paper" else \
        cfg.simulation.unloading.hold_tolerance * max(cfg.simulation.unloading.stair_drops)
    if method == "continuous":
        # it fails both bars the quasi-static branches meet (measured: 3.6 % off the curve, c
        # 2.6 % off, at fem.time_step_safety 0.8)
        assert off_curve > allowed and abs(c / c_exact - 1) > 0.01, (off_curve, c / c_exact)
        return
    assert off_curve < allowed and squeezed.sum() >= 5
    assert c == pytest.approx(c_exact, rel=0.01)
    assert branch.pressure[-1] <= cfg.simulation.unloading.end_fraction * branch.pressure[0]
    if stairs == "paper":  # its last stair goes past rho_s: the free cube is at P = 0
        assert abs(branch.pressure[~squeezed]).max() < 1e-3 * branch.pressure[0]
    assert branch.attrs["unsettled_holds"] == 0
    assert branch.energies["plastic"][-1] == 0.0
    # measured 0.12 % with the paper's stairs; 1.3 % with the defaults', all of it in the one
    # 35 % stair that releases half the elastic energy within a crossing (the bar: 2 %)
    assert branch.energy_balance_error() < (0.01 if stairs == "paper" else 0.02)


class _ScriptedRve:
    """What hold_at_top uses of a solver, with a pressure history given as a function of
    time: a creep that decays as exp(-t / tau) and a swing of its slow motion."""

    def __init__(self, p):
        self.p = p
        self.state = types.SimpleNamespace(time=0.0)
        self.damping = 0.0          # as under simulation.unloading.equilibrium: relaxation
        self.damped = []

    def run(self, stop):
        self.damped.append(self.damping)
        self.state.time = stop.end_time

    def pressure(self):
        return self.p(self.state.time)


@pytest.mark.parametrize("tau, creep", [(5.0, 1.0e6), (6.0, 1.0e6), (100.0, 3.0e6)])
def test_the_top_hold_waits_until_the_creep_would_not_pass_for_unloading(tau, creep):
    """At rho_max the walls stay at rest until the trend of the pressure, over a window as
    long as the settle before it took (a short one sees the swing of the slow motion, not the
    creep), would move it by at most top_drift_tolerance of the fine stairs' drop over their
    time; the trend it reports is the window's; a creep that outlasts hold_crossings is an
    unsettled hold."""
    from porous_eos.simulate.unloading.quasi_static import fine_stairs, hold_at_top

    unloading = load_config().simulation.unloading
    crossing, top = 1.0, 5.0e6                     # s (a unit crossing), Pa
    settle_took = 10.0                             # crossings: the window
    swing = 0.002 * top

    def p(t):
        return top - creep * (1.0 - np.exp(-t / tau)) + swing * np.sin(2 * np.pi * t / 7.0)

    def secant(t):   # the creep's own trend over the window ending at t (Pa per crossing)
        return creep * (np.exp(-(t - settle_took) / tau) - np.exp(-t / tau)) / settle_took

    rve = _ScriptedRve(p)
    held = hold_at_top(rve, crossing, unloading, settle_took)
    # it waits under the unloading's local damping, and gives the solver back as it was
    assert set(rve.damped) == {unloading.damping} and rve.damping == 0.0
    t = held["crossings"]
    n = fine_stairs(unloading.stair_drops)
    # Pa/s: the fine stairs' drop, of the pressure now, over the time they take
    allowed = unloading.top_drift_tolerance * n * unloading.stair_drops[0] * p(t) / (
        n * (unloading.stair_crossings + 0.5 * settle_took) * crossing)
    assert t >= settle_took and settle_took + t <= unloading.hold_crossings
    assert held["drift_rate_Pa_s"] == pytest.approx(-secant(t), rel=0.2)
    if tau == 100.0:   # still creeping at the cap
        assert not held["settled"] and settle_took + t == unloading.hold_crossings
        return
    # the most the swing alone can tilt a straight line through one window's samples
    samples = np.arange(0.0, settle_took + 0.25, 0.5)
    tilt = max(abs(np.polyfit(samples, swing * np.sin(2 * np.pi * (samples + phase) / 7.0),
                              1)[0]) for phase in np.linspace(0.0, 7.0, 29))
    assert held["settled"] and abs(held["drift_rate_Pa_s"]) <= allowed
    assert secant(t) <= allowed + tilt and secant(t - 0.5) > allowed - tilt   # no longer
    assert held["scatter_Pa"] < 2 * swing
    # no creep: one window of TOP_WINDOW_CROSSINGS and done
    still = hold_at_top(_ScriptedRve(lambda t: top), crossing, unloading, 1.0)
    assert still["settled"] and still["crossings"] == 3.0
    assert abs(still["drift_rate_Pa_s"]) < 1e-9 * top and still["scatter_Pa"] < 1e-9 * top


def test_quasi_static_stairs_follow_the_configured_drops(tmp_path):
    """The first stair assumes the solid's stiffness, later ones the slope just measured: on
    the elastic cube every stair lowers the pressure by its configured share of P(rho_max)."""
    cfg = load_config("draft", overrides={"fem": {"mass_scaling": 0.0}, "simulation": {
        "unloading": {"stair_drops": [0.1, 0.3]}}})
    mesh, material, checkpoint, rho_max = _squeezed_elastic_cube(tmp_path, cfg)
    branch = _unload_cube(mesh, cfg, material, checkpoint, rho_max)
    drops = -np.diff(branch.pressure) / branch.pressure[0]
    assert drops[0] == pytest.approx(0.1, rel=0.05)
    assert drops[1:-1] == pytest.approx(np.full(len(drops) - 2, 0.3), rel=0.05)
    assert branch.attrs["stairs"] == len(branch) - 1 == 4


def test_other_unloading_settings_reuse_the_loading_other_physics_is_refused(tmp_path):
    """The work folder keeps two keys: with only simulation.unloading changed, --resume keeps
    the loading run and runs the unloadings again (as a fresh run with the new settings would);
    another loading setting is refused in one line."""
    from porous_eos.errors import UserError
    from porous_eos.meshing.box import box_tet_mesh

    mesh = box_tet_mesh(3, 1e-3, jitter=0.2, seed=2)
    base = {"fem": {"mass_scaling": 0.0}, "material": {"yield_stress": 1e15},
            "simulation": {"rho_max": [2680.0], "target_density": 2680.0}}
    cfg = load_config("draft", overrides=base)
    other = cfg.replace({"simulation": {"unloading": {"stair_drops": [0.1, 0.4]}}})
    work = tmp_path / "work"
    first = sm.run_protocol(mesh, cfg, work, log=lambda *_: None)
    said = []
    again = sm.run_protocol(mesh, other, work, resume=True, log=said.append)
    fresh = sm.run_protocol(mesh, other, tmp_path / "fresh", log=lambda *_: None)
    assert any("the loading run is kept" in line for line in said), said
    np.testing.assert_array_equal(again.loading.pressure, first.loading.pressure)
    np.testing.assert_array_equal(again.unloading[0].pressure, fresh.unloading[0].pressure)
    assert len(again.unloading[0]) != len(first.unloading[0])
    with pytest.raises(UserError, match="holds a run of other settings"):
        sm.run_protocol(mesh, other.replace({"simulation": {"strain_rate": 5e3}}), work,
                        resume=True, log=lambda *_: None)


def test_a_first_stair_that_drops_too_far_restarts_the_branch_from_there(tmp_path,
                                                                         monkeypatch):
    """The first stair assumes the solid's stiffness, so a drop of more than twice its target
    means the grains slipped: the branch starts again from the slipped state, with the solid's
    slope again. Forced here by a first wall pulse 4x too long on the elastic cube: one
    restart, the branch begins at the state after it, its stairs take the configured drops of
    the new top pressure, and every point still lies on P = K ln(rho / rho_s)."""
    cfg = load_config("draft", overrides={"fem": {"mass_scaling": 0.0}, "simulation": {
        "unloading": {**PAPER_STAIRS, "stair_drops": [0.05, 0.3]}}})
    mesh, material, checkpoint, rho_max = _squeezed_elastic_cube(tmp_path, cfg)
    real_programme, calls = quasi_static.stair_programme, {"n": 0}

    def overshooting(sim, start, duration, box_size, density, new_density):
        calls["n"] += 1
        if calls["n"] == 1:
            new_density = density - 4.0 * (density - new_density)
        return real_programme(sim, start, duration, box_size, density, new_density)

    real_hold, held = equilibrium.DampedHold.settle, []

    def recording_hold(self, solver, *args):
        result = real_hold(self, solver, *args)
        held.append(solver.pressure())
        return result

    monkeypatch.setattr(quasi_static, "stair_programme", overshooting)
    monkeypatch.setattr(equilibrium.DampedHold, "settle", recording_hold)
    branch = _unload_cube(mesh, cfg, material, checkpoint, rho_max)
    assert branch.attrs["collapses"] == 1
    at_rest, slipped = held[0], held[1]
    assert at_rest - slipped > 2 * 0.05 * at_rest
    assert branch.pressure[0] == slipped == branch.attrs["settled_pressure"]
    assert len(branch) == len(held) - 1
    drops = -np.diff(branch.pressure) / branch.pressure[0]
    assert drops[0] == pytest.approx(0.05, rel=0.05)
    exact = material.bulk_modulus * np.log(branch.density / material.density)
    squeezed = exact > 0
    assert np.max(np.abs(branch.pressure - exact)[squeezed]) < 2e-3 * branch.pressure[0]


def test_a_rho_max_without_a_branch_is_left_out_with_a_warning(tmp_path, monkeypatch):
    """A ρmax where the RVE at rest carries (almost) nothing gives no branch: one warning line,
    the other branches are kept and the run goes on."""
    import dataclasses

    from porous_eos.meshing.box import box_tet_mesh

    cfg = load_config("draft", overrides={
        "fem": {"mass_scaling": 0.0},
        "material": {"yield_stress": 1e15},
        # in this process: a pool's workers would not see the monkeypatched unload
        "simulation": {"rho_max": [2670.0, 2680.0], "target_density": 2680.0,
                       "unloading": {"workers": 1}}})
    mesh = box_tet_mesh(3, 1e-3, jitter=0.2, seed=2)
    real_unload = unloading_methods.unload

    def unload(ctx, job):
        if job.rho_max == 2670.0:
            raise sm.NoBranch(f"unloading from ρmax {job.rho_max:.1f} kg/m^3: settled to 0 Pa")
        return real_unload(ctx, job)

    monkeypatch.setattr(unloading_methods, "unload", unload)
    said = []
    branches = sm.run_protocol(dataclasses.replace(mesh), cfg, tmp_path, log=said.append)
    assert [round(b.attrs["checkpoint_rho_max"]) for b in branches.unloading] == [2680]
    warnings = [line for line in said if line.startswith("warning:")]
    assert len(warnings) == 1 and "2670.0" in warnings[0] and "left out" in warnings[0]

    # resumed: the left-out ρmax is not run again, and says so again
    def no_rerun(ctx, job):
        raise AssertionError(f"unloading from {job.rho_max} run again")

    monkeypatch.setattr(unloading_methods, "unload", no_rerun)
    said = []
    resumed = sm.run_protocol(dataclasses.replace(mesh), cfg, tmp_path, resume=True,
                              log=said.append)
    assert [round(b.attrs["checkpoint_rho_max"]) for b in resumed.unloading] == [2680]
    assert len([line for line in said if line.startswith("warning:")]) == 1


def test_a_killed_unloading_resumes_between_stairs_to_the_same_branch(tmp_path, monkeypatch):
    """A quasi-static branch is checkpointed between stairs (simulation.checkpoint_seconds);
    killed in a hold and resumed, it gives the uninterrupted branch bit for bit, with the
    unloading's own mass scaling restored, and leaves no partial file."""
    from porous_eos.meshing.box import box_tet_mesh

    mesh = box_tet_mesh(3, 1e-3, jitter=0.2, seed=2)
    cfg = load_config("draft", overrides={
        "fem": {"mass_scaling": 0.0}, "material": {"yield_stress": 1e15},
        "simulation": {"rho_max": [2680.0], "target_density": 2680.0,
                       "unloading": {"workers": 1}, "checkpoint_seconds": 1.0}})

    def rescale(solver, fraction):
        # a uniformly squeezed cube has no squashed tet to lift: every fifth tet 1.5x heavier
        scale = solver.density_scale.copy()
        scale[::5] *= 1.5
        solver.rescale_mass(scale)

    monkeypatch.setattr(equilibrium, "rescale_mass", rescale)
    reference = sm.run_protocol(mesh, cfg, tmp_path / "reference", log=lambda *_: None)
    assert reference.unloading[0].attrs["added_mass_fraction"] > 0.0
    assert reference.unloading[0].attrs["stairs"] >= 4

    clock = iter(range(0, 10 ** 6, 10))  # 10 s between polls: a checkpoint after every stair
    monkeypatch.setattr(workfolder, "_clock", lambda: next(clock))
    real_hold, holds = equilibrium.DampedHold.settle, {"n": 0}

    def dying_hold(*args):
        holds["n"] += 1
        if holds["n"] == 4:
            raise KeyboardInterrupt   # in the third stair's hold, two stairs checkpointed
        return real_hold(*args)

    monkeypatch.setattr(equilibrium.DampedHold, "settle", dying_hold)
    work = tmp_path / "killed"
    with pytest.raises(KeyboardInterrupt):
        sm.run_protocol(mesh, cfg, work, log=lambda *_: None)
    assert (work / "unloading_0_partial.h5").exists()
    holds["n"] = -10 ** 6
    resumed = sm.run_protocol(mesh, cfg, work, resume=True, log=lambda *_: None)
    resumed_holds = holds["n"] + 10 ** 6
    assert resumed_holds == reference.unloading[0].attrs["stairs"] - 2  # from stair 3 on
    assert not (work / "unloading_0_partial.h5").exists()
    a, b = resumed.unloading[0], reference.unloading[0]
    np.testing.assert_array_equal(a.pressure, b.pressure)
    np.testing.assert_array_equal(a.density, b.density)
    assert a.attrs == b.attrs


def test_unloadings_in_worker_processes_equal_the_serial_ones(tmp_path):
    """simulation.unloading.workers runs the branches in one-thread processes; the branches
    are bit for bit those of the serial run, whose kernels run two chunks on two threads (the
    workers run the same two chunks on one)."""
    from porous_eos.meshing.box import box_tet_mesh

    mesh = box_tet_mesh(3, 1e-3, jitter=0.2, seed=2)
    runs = {}
    for workers in (1, 2):
        cfg = load_config("draft", overrides={
            "fem": {"mass_scaling": 0.0, "threads": 2}, "material": {"yield_stress": 1e15},
            "simulation": {"rho_max": [2670.0, 2680.0], "target_density": 2680.0,
                           "unloading": {"workers": workers}}})
        runs[workers] = sm.run_protocol(mesh, cfg, tmp_path / str(workers), log=lambda *_: None)
    assert len(runs[1].unloading) == len(runs[2].unloading) == 2
    for a, b in zip(runs[1].unloading, runs[2].unloading):
        np.testing.assert_array_equal(a.pressure, b.pressure)
        np.testing.assert_array_equal(a.density, b.density)


def test_progress_bar_stays_within_its_total_when_the_last_step_overshoots(recwarn):
    """The loading's last step passes the target density a little; the bar ends at its total
    (tqdm warns, and shows a negative time left, beyond it), with no time left."""
    class Overshoot:
        state = dataclasses.make_dataclass("S", ["step", "time", "wall_lo", "wall_hi"])(
            100, 1e-6, np.zeros(3), np.full(3, 1e-3))

        def density(self):
            return 1010.07

        def pressure(self):
            return 2.0e6

    bar = loading._Progress.open(True, total=10.0, desc="loading",
                                 programme=WallProgramme.triaxial(1.0), moving_axes=(0, 1, 2))
    bar.update(Overshoot(), start=1000.0, target=1010.0)
    Overshoot.state.step, Overshoot.state.time = 200, 2e-6
    bar.update(Overshoot(), start=1000.0, target=1010.0)
    assert bar.bar.n == bar.bar.total == 10.0
    assert "ETA 0:00" in bar.bar.postfix
    bar.close()
    assert not [w for w in recwarn if "clamping" in str(w.message)]


def test_progress_eta_counts_the_simulated_time_left_on_the_ramp_and_after():
    """Walls at rest ramping to 2 m/s over 1 s: the first metre takes the whole ramp, its
    first quarter (0.25 m) half of it; beyond, 2 m/s."""
    prog = WallProgramme.triaxial(2.0, 1.0)
    assert loading.time_to_travel(prog, 1, 0.0, 0.25) == pytest.approx(0.5)
    assert loading.time_to_travel(prog, 1, 0.0, 1.0) == pytest.approx(1.0)
    assert loading.time_to_travel(prog, 1, 0.0, 3.0) == pytest.approx(2.0)
    assert loading.time_to_travel(prog, 1, 0.5, 0.75) == pytest.approx(0.5)
    assert loading.time_to_travel(prog, 0, 0.0, 1.0) == np.inf   # the fixed low wall
