"""Grain-grain contact through the explicit solver (porous_eos/fem/solver.py): Hertz and an
elastic impact, on small gmsh meshes.

Truths: Hertz, F = (4/3) E* sqrt(R*) delta^(3/2) for two equal spheres (R* = R/2,
E* = E / (2 (1 - nu^2))); conservation of energy in a frictionless elastic impact.
"""

from dataclasses import replace

import numpy as np
import pytest

from porous_eos.config import load_config
from porous_eos.fem import element as el
from porous_eos.fem import walls as wl
from porous_eos.fem.contact import GrainContact
from porous_eos.fem.material import Material
from porous_eos.fem.solver import FemSolver, StopWhen
from porous_eos.meshing.model import GrainMesh
from porous_eos.meshing.topology import boundary_faces

# quartz, kept elastic (no yield)
QUARTZ = Material(density=2650.0, bulk_modulus=37.7e9, shear_modulus=46.9e9, yield_stress=1e15,
                  hardening=0.0)


def gmsh_ball(radius, size_formula, hemisphere=False):
    """Nodes (m) and positively oriented tets of a gmsh ball (or its upper half, flat face on
    z = 0), element size given by a gmsh MathEval formula in x, y, z."""
    import gmsh
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("ball")
        if hemisphere:
            gmsh.model.occ.addSphere(0, 0, 0, radius, -1, 0.0, np.pi / 2, 2 * np.pi)
        else:
            gmsh.model.occ.addSphere(0, 0, 0, radius)
        gmsh.model.occ.synchronize()
        field = gmsh.model.mesh.field.add("MathEval")
        gmsh.model.mesh.field.setString(field, "F", size_formula)
        gmsh.model.mesh.field.setAsBackgroundMesh(field)
        for key in ("Mesh.MeshSizeExtendFromBoundary", "Mesh.MeshSizeFromPoints",
                    "Mesh.MeshSizeFromCurvature"):
            gmsh.option.setNumber(key, 0)
        gmsh.model.mesh.generate(3)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        _, conn = gmsh.model.mesh.getElementsByType(4)
    finally:
        gmsh.finalize()
    tags = np.asarray(tags, dtype=np.int64)
    index = np.full(tags.max() + 1, -1, dtype=np.int64)
    index[tags] = np.arange(len(tags))
    tets = index[np.asarray(conn, dtype=np.int64).reshape(-1, 4)]
    x = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    used = np.unique(tets)
    renumber = np.full(len(x), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    tets, x = renumber[tets], x[used]
    if hemisphere:
        x[np.abs(x[:, 2]) < 1e-9 * radius, 2] = 0.0      # the flat face exactly on z = 0
    return x, tets


def two_body_mesh(xa, ta, xb, tb, box_length):
    nodes = np.concatenate([xa, xb])
    tets = np.concatenate([ta, tb + len(xa)])
    vol = el.tet_volumes(nodes, tets)
    tets[vol < 0] = tets[vol < 0][:, [0, 2, 1, 3]]
    tet_body = np.repeat(np.arange(2, dtype=np.int32), [len(ta), len(tb)])
    node_body = np.repeat(np.arange(2, dtype=np.int32), [len(xa), len(xb)])
    surface, owner = boundary_faces(tets)
    return GrainMesh(nodes, tets, tet_body, node_body, surface, node_body[surface[:, 0]],
                     el.nodal_volumes(nodes, tets, len(nodes)), np.arange(2, dtype=np.int32),
                     box_length, surface_owner=owner)


def make_contact(mesh, **contact_overrides):
    cfg = replace(load_config().contact, **contact_overrides)
    dt_solid = el.characteristic_length(mesh.nodes, mesh.tets).min() / QUARTZ.wave_speed
    return GrainContact.from_mesh(mesh, QUARTZ.density * mesh.nodal_volume,
                                  QUARTZ.bulk_modulus, cfg, dt_solid=dt_solid)


class Recorder:
    """The contact as the solver's force term, recording the force it passes from body 0 to
    body 1 along z and the deepest penetration."""
    name = "contact"

    def __init__(self, contact, node_body):
        self.contact = contact
        self.on_upper = node_body == 1
        self.rows = []
        self.deepest = 0.0

    def add_forces(self, x, v, f, dt, time):
        self.contact.add_forces(x, v, f, dt, time)
        self.rows.append((time, f[self.on_upper, 2].sum()))
        if self.contact.records:
            self.deepest = max(self.deepest, max(c[2] for c in self.contact.contacts()))


class MassDamping:
    """Dynamic relaxation for the quasi-static Hertz test: a force -c m v on every node. It
    kills the slow mode of a ball on the Hertz spring (period ~ 7 us here, thousands of steps)
    and vanishes at rest, so the force on the hold is the static one."""
    name = "damping"

    def __init__(self, mass, rate):
        self.cm = rate * mass[:, None]

    def add_forces(self, x, v, f, dt, time):
        f -= self.cm * v


def hertz_stiffness(material, radius):
    K, G = material.bulk_modulus, material.shear_modulus
    nu = (3 * K - 2 * G) / (2 * (3 * K + G))
    e_star = material.young_modulus / (2 * (1 - nu ** 2))     # two equal spheres
    return 4.0 / 3.0 * e_star * np.sqrt(radius / 2)            # F = this * delta^1.5


def hertz_hemispheres(radius, h_pole, delta, t_load, t_hold, far=4, grow=0.25, damping=2e6,
                      **contact_overrides):
    """Two hemispheres, domes touching, flat faces on the z walls: the frictionless walls are
    the mirror planes of a chain of spheres, so the wall approach is the centre approach of two
    spheres in contact. The top wall moves down by delta (velocity ramped up and down), holds,
    and the contact force is averaged over the hold. Returns (F / F_Hertz, mesh size)."""
    size = f"Min({radius / far}, {h_pole} + {grow} * Sqrt(x*x + y*y + (z-{radius})^2))"
    xa, ta = gmsh_ball(radius, size, hemisphere=True)
    xb = xa * [1, 1, -1] + [0, 0, 2 * radius]                    # mirror: dome down on top
    mesh = two_body_mesh(xa, ta, xb, ta.copy(), 2 * radius)
    contact = make_contact(mesh, **contact_overrides)
    recorder = Recorder(contact, mesh.node_body)
    # top wall velocity: ramp to -u, hold, ramp to 0 (trapezoid of area delta), then rest
    ramp = 0.25 * t_load
    u = delta / (t_load - ramp)
    times = np.array([0.0, ramp, t_load - ramp, t_load])
    velocity = np.zeros((4, 6))
    velocity[1:3, 5] = -u
    programme = wl.WallProgramme(times, velocity, active=(False,) * 4 + (True, True))
    fem = replace(load_config().fem, output_steps=50)
    damper = MassDamping(QUARTZ.density * mesh.nodal_volume, damping)
    solver = FemSolver(mesh, QUARTZ, programme, fem, force_terms=[recorder, damper])
    solver.run(StopWhen(end_time=t_load + t_hold))
    approach = 2 * radius - (solver.state.wall_hi[2] - solver.state.wall_lo[2])
    assert approach == pytest.approx(delta, rel=1e-3)
    rows = np.array(recorder.rows)
    hold = rows[:, 0] >= t_load + 0.5 * t_hold        # the second half of the hold
    force = rows[hold, 1].mean()
    return force / (hertz_stiffness(QUARTZ, radius) * delta ** 1.5), len(mesh.tets), contact


@pytest.mark.slow
def test_hertz_two_spheres():
    """delta = 1% of R: contact radius a = sqrt(R delta / 2) = 0.071 R. Resolution: h = R/200 at
    the poles (a/h = 14), growing by 0.1 per distance to R/12, 94k tets.

    F/F_Hertz with the default penalty (penalty_scale 4), and with penalty_scale 1 beside it, as
    the mesh is refined (h at the poles, growth, largest element):
    R/50, 0.25, R/4: 1.159 (1.049); R/100, 0.15, R/8: 1.073 (1.012); R/200, 0.1, R/12: 1.029
    (1.003). The linear tets are too stiff at a coarse contact, and a softer penalty hides it:
    at penalty_scale 1 its own gap cancels most of it, and beyond pore closure the same gap
    makes c 5-11 % low (test_simulate.py). Both converge to Hertz; this mesh is where the
    default's own discretization error is below the tolerance."""
    radius = 1e-3
    ratio, n_tets, contact = hertz_hemispheres(radius, radius / 200, 0.01 * radius,
                                               t_load=2e-6, t_hold=1.5e-6, far=12, grow=0.1)
    assert ratio == pytest.approx(1.0, abs=0.05), f"F/F_Hertz = {ratio:.4f} ({n_tets} tets)"
    # the load went through the contact: dozens of springs on the pole, nothing released
    stats = contact.stats()
    assert stats.body_pairs == 1 and stats.contact_nodes > 20


@pytest.mark.slow
def test_elastic_impact_of_two_spheres_conserves_energy():
    """Two balls (R = 1 mm, h = R/4) meet head-on at 1 m/s each, frictionless, no bulk
    viscosity: after they separate the kinetic + elastic energy equals the initial kinetic
    energy within 2%, the penalty energy is back to zero, and no node went deeper than
    0.05 h into the other ball (the documented tolerance, a tenth of the reach)."""
    radius, h = 1e-3, 0.25e-3
    x, t = gmsh_ball(radius, f"{h}")
    gap = 1e-6                                        # m: they meet after 0.5 us
    mesh = two_body_mesh(x - [0, 0, radius + gap / 2], t, x + [0, 0, radius + gap / 2], t.copy(),
                         4 * radius)
    contact = make_contact(mesh)
    recorder = Recorder(contact, mesh.node_body)
    v0 = np.zeros_like(mesh.nodes)
    v0[mesh.node_body == 0, 2] = 1.0
    v0[mesh.node_body == 1, 2] = -1.0
    fem = replace(load_config().fem, output_steps=50, bulk_viscosity_linear=0.0,
                  bulk_viscosity_quadratic=0.0)
    solver = FemSolver(mesh, QUARTZ, wl.WallProgramme.triaxial(0.0, active=(False,) * 6), fem,
                       force_terms=[recorder], initial_velocity=v0,
                       wall_lo=[-1.0, -1.0, -1.0], wall_hi=[1.0, 1.0, 1.0])
    solver.run(StopWhen(end_time=12e-6))
    history = solver.history.arrays()
    e0 = history["kinetic"][0]
    # the collision did happen: at its height most of the kinetic energy is stored (in the
    # balls' strain more than in the penalty springs, which hold 14 % of it at penalty_scale 4)
    assert min(history["kinetic"]) < 0.5 * e0 and max(history["contact"]) > 0.05 * e0
    assert contact.records == 0 and contact.energy == 0.0   # and is over
    total = history["kinetic"][-1] + history["internal"][-1]
    assert total == pytest.approx(e0, rel=0.02)
    # the solver's measured contact work agrees with the penalty energy at all times
    assert abs(history["contact"][-1]) < 0.01 * e0
    m, vz = solver.mass, solver.state.v[:, 2]
    upper = mesh.node_body == 1
    assert (m * vz)[upper].sum() > 0                    # the upper ball bounced back up
    assert recorder.deepest < 0.05 * contact.element_size


def test_coherence_skip_gives_exactly_the_forces_of_evaluating_every_record():
    """A small RVE loaded past first contact: the contact forces with the coherence skip (records
    known to be clear are not evaluated) equal, bit for bit, those of evaluating every record
    every step, while the skip leaves most records unevaluated."""
    from porous_eos import simulate as sm
    from porous_eos.meshing import mesh_packing
    from porous_eos.packing import pack

    cfg = load_config("draft", overrides={"packing": {"grains": 12}, "mesh": {
        "elements_per_box": 8, "cache": False}, "simulation": {"strain_rate": 5e4}})
    mesh = mesh_packing(pack(cfg.packing), cfg.mesh)
    material = Material.from_config(cfg.material)
    lo, hi = sm.solid_wall_box(mesh)
    solvers = []
    for skip in (True, False):
        solver = sm.new_solver(mesh, cfg, material,
                                sm.wall_programme(cfg.simulation, mesh.box_length), lo, hi)
        solver.force_terms[0].coherence_skip = skip
        solvers.append(solver)
    skipped = evaluated = 0
    for _ in range(12):
        for solver in solvers:
            solver.run(StopWhen(steps=100))
        fast, full = (s.force_terms[0] for s in solvers)
        skipped += int(np.sum(fast.travel < fast.rec.clear_until))
        evaluated += len(fast.rec.clear_until)
        assert np.array_equal(solvers[0].state.x, solvers[1].state.x)
        assert np.array_equal(fast.rec.active, full.rec.active)
    assert fast.records > 0, "the run must reach contact for the comparison to mean anything"
    assert skipped > 0.3 * evaluated


@pytest.mark.slow
@pytest.mark.parametrize("law", ["spring", "velocity"])
def test_friction_block_slides_on_a_block_then_sticks(law):
    """A small elastic block B pressed on a larger block A between the frictionless z walls
    (normal force N), then set sliding along x at v0: Coulomb's law decelerates the relative
    velocity at mu N (1/mA + 1/mB) until it stops at t* = v0 / that; then the blocks stick (move
    together); the energy dissipated is the relative kinetic energy 1/2 m_red v0^2, and the
    solver's energy balance, which books it in the contact energy, stays closed. (The contact's
    own ``friction_work``, power x dt with the velocities of the half step before, is a
    diagnostic only: it reads 8 % high here, where the nodes chatter along the face.)"""
    from porous_eos.meshing.box import box_tet_mesh

    mu = 0.3
    a = box_tet_mesh((4, 4, 2), (1e-3, 1e-3, 0.5e-3))
    b = box_tet_mesh((2, 2, 1), (0.5e-3, 0.5e-3, 0.25e-3))
    overlap = 2e-9                                     # m: B starts pressed into A
    xb = b.nodes + [0.25e-3, 0.25e-3, 0.5e-3 - overlap]
    mesh = two_body_mesh(a.nodes, a.tets, xb, b.tets.copy(), 1e-3)
    contact = make_contact(mesh, friction=mu, friction_law=law, friction_velocity=1e-4)
    recorder = Recorder(contact, mesh.node_body)
    fem = replace(load_config().fem, output_steps=20)
    walls = dict(wall_lo=[-1.0, -1.0, 0.0], wall_hi=[1.0, 1.0, 0.75e-3 - overlap])
    fixed = wl.WallProgramme.triaxial(0.0, active=(False,) * 4 + (True, True))
    mass = QUARTZ.density * mesh.nodal_volume
    settle = FemSolver(mesh, QUARTZ, fixed, fem, force_terms=[recorder, MassDamping(mass, 2e7)],
                       **walls)
    settle.run(StopWhen(end_time=3e-6))
    upper = mesh.node_body == 1
    normal = abs(np.mean([f for _, f in recorder.rows[-20:]]))   # A pushes B up
    m_a, m_b = settle.mass[~upper].sum(), settle.mass[upper].sum()
    decel = mu * normal * (1 / m_a + 1 / m_b)
    v0 = decel * 2e-6                                  # stops after 2 us
    state = settle.state
    state.v[:] = 0.0
    state.v[upper, 0] = v0
    kick = 0.5 * m_b * v0 ** 2
    state.energy[6] += kick                            # booked as initial kinetic energy
    state.energy[0] = kick
    contact_work0, penalty0 = state.energy[5], contact.energy
    recorder.rows.clear()
    slide = FemSolver(mesh, QUARTZ, fixed, fem, force_terms=[recorder], state=state, **walls)

    def relative_velocity():
        v = slide.state.v[:, 0] * slide.mass
        return v[upper].sum() / m_b - v[~upper].sum() / m_a

    start = slide.state.time
    times, rel = [], []
    while slide.state.time < start + 6e-6:
        slide.run(StopWhen(steps=5))
        times.append(slide.state.time - start)
        rel.append(relative_velocity())
    times, rel = np.array(times), np.array(rel)
    slipping = (times > 0.2e-6) & (times < 1.5e-6)
    slope = np.polyfit(times[slipping], rel[slipping], 1)[0]
    # Coulomb: mu N while slipping, N the normal force over the same time (the blocks ring a
    # little once the settling damper is gone)
    rows = np.array(recorder.rows)
    window = (rows[:, 0] - start > 0.2e-6) & (rows[:, 0] - start < 1.5e-6)
    sliding_normal = np.abs(rows[window, 1]).mean()
    assert slope == pytest.approx(-mu * sliding_normal * (1 / m_a + 1 / m_b), rel=0.05)
    stuck = times > 3e-6
    assert np.all(np.abs(rel[stuck]) < 0.02 * v0)      # stopped, and stays stopped
    m_red = m_a * m_b / (m_a + m_b)
    # what the solver books as work against the contact forces, less the penalty energy
    # stored: the friction's dissipation
    dissipated = (slide.energies()["contact"] - contact_work0) - (contact.energy - penalty0)
    assert dissipated == pytest.approx(0.5 * m_red * v0 ** 2, rel=0.02)
    assert slide.energies()["balance_error"] < 0.01
    if law == "spring":   # its own booking is the slips' return to the cap: exact
        assert contact.friction_work == pytest.approx(dissipated, rel=0.01)


class ShearPair:
    """Equal and opposite tangential forces (N, along x) on the two bodies, spread by mass,
    ramped up smoothly over ``ramp`` (s) and then held: the pair shears the contact between
    them without moving their common centre of mass."""
    name = "shear"

    def __init__(self, mass, upper, force, ramp):
        self.share = np.where(upper, mass / mass[upper].sum(), -mass / mass[~upper].sum())
        self.force, self.ramp = force, ramp

    def add_forces(self, x, v, f, dt, time):
        scale = 0.5 - 0.5 * np.cos(np.pi * min(time / self.ramp, 1.0))
        f[:, 0] += self.force * scale * self.share


def _sheared_blocks():
    """Block B (2 x 2 x 1 cells) pressed 2 nm into block A (5 x 5 x 2) between the
    frictionless z walls, for the tests that shear the contact between them: B lies off A's
    grid (no node of one block on an edge of the other, whose penalty force would resist a
    pull by geometry alone), the centres level in y (a pull along x has no torque about z,
    which nothing but friction would resist). Returns (mesh, upper (B's nodes), the walls'
    keyword arguments, the wall programme, the fem config, the nodal masses)."""
    from porous_eos.meshing.box import box_tet_mesh

    overlap = 2e-9
    a = box_tet_mesh((5, 5, 2), (1e-3, 1e-3, 0.5e-3))
    b = box_tet_mesh((2, 2, 1), (0.5e-3, 0.5e-3, 0.25e-3))
    xb = b.nodes + [0.28e-3, 0.25e-3, 0.5e-3 - overlap]
    mesh = two_body_mesh(a.nodes, a.tets, xb, b.tets.copy(), 1e-3)
    walls = dict(wall_lo=[-1.0, -1.0, 0.0], wall_hi=[1.0, 1.0, 0.75e-3 - overlap])
    fixed = wl.WallProgramme.triaxial(0.0, active=(False,) * 4 + (True, True))
    fem = replace(load_config().fem, output_steps=20)
    return (mesh, mesh.node_body == 1, walls, fixed, fem,
            QUARTZ.density * mesh.nodal_volume)


@pytest.mark.slow
def test_stick_spring_holds_a_pull_below_mu_n_where_the_velocity_law_creeps():
    """Block B pressed on block A (_sheared_blocks), then pulled one way and A the other with half
    of mu N: Coulomb's law holds the blocks together. The spring law does: after the pull's
    ramp (2 us) their relative displacement stays where the stick springs and the blocks'
    shear put it, within 5 % of it over the next 6 us (measured: 1 %, the ringing of the ramp
    dying out). The velocity-regularized law cannot: it needs a sliding velocity for any
    force (0.577 v_eps at each contact for half of mu N) and creeps more than ten times that
    displacement over the same time (measured: 40 times; the blocks also turn a little)."""
    mu, v_eps = 0.3, 1e-4
    mesh, upper, walls, fixed, fem, mass = _sheared_blocks()
    creep = {}
    for law in ("spring", "velocity"):
        contact = make_contact(mesh, friction=mu, friction_law=law, friction_velocity=v_eps)
        recorder = Recorder(contact, mesh.node_body)
        settle = FemSolver(mesh, QUARTZ, fixed, fem,
                           force_terms=[recorder, MassDamping(mass, 2e7)], **walls)
        settle.run(StopWhen(end_time=3e-6))
        normal = abs(np.mean([f for _, f in recorder.rows[-20:]]))
        state = settle.state
        state.v[:] = 0.0
        state.time = 0.0
        pull = ShearPair(mass, upper, 0.5 * mu * normal, ramp=2e-6)
        held = FemSolver(mesh, QUARTZ, fixed, fem, force_terms=[recorder, pull], state=state,
                         **walls)

        def relative_x():
            x = held.state.x[:, 0] * held.mass
            return x[upper].sum() / held.mass[upper].sum() - x[~upper].sum() / held.mass[
                ~upper].sum()

        start = relative_x()
        held.run(StopWhen(end_time=3e-6))
        first = relative_x()
        held.run(StopWhen(end_time=9e-6))
        creep[law] = (first - start, relative_x() - first)
    held_at, drift = creep["spring"]
    assert held_at > 0 and abs(drift) < 0.05 * held_at
    assert creep["velocity"][1] > 10 * held_at


def test_a_checkpoint_keeps_the_stick_springs_bit_for_bit():
    """Two blocks pressed and sheared (spring law): a run resumed from a checkpoint with a
    fresh contact term, which gets the stick forces from the checkpoint, continues exactly as
    the uninterrupted run."""
    from porous_eos.fem.state import FemState

    mesh, upper, walls, fixed, fem, mass = _sheared_blocks()

    def solver(state=None):
        s = FemSolver(mesh, QUARTZ, fixed, fem, state=state, **walls)
        s.add_force_term(make_contact(mesh, friction=0.3))
        s.add_force_term(ShearPair(mass, upper, 0.01, ramp=1e-6))
        return s

    run = solver()
    run.run(StopWhen(steps=150))
    saved = run.checkpoint()
    assert len(saved["terms/contact/stick_keys"]) > 5
    run.run(StopWhen(steps=150))
    resumed = solver(FemState.from_arrays(saved))
    resumed.run(StopWhen(steps=150))
    for name, value in run.state.to_arrays().items():
        if not name.startswith("terms/"):
            np.testing.assert_array_equal(value, resumed.state.to_arrays()[name], err_msg=name)


#: the pressed blocks' squeeze (m), B's side and height (m), and the rough layers' k_n (Pa/m)
PRESS_OVERLAP, PRESS_SIDE, PRESS_HEIGHT, PRESS_K_N = 2e-9, 0.5e-3, 0.25e-3, 1e13


def _pressed_blocks():
    """Block B (0.5 x 0.5 mm) on block A, PRESS_OVERLAP into it. B's bottom nodes all lie on A's
    face, and the 5 x 5 of A's top nodes under B, each a cell's tributary area on the regular
    triangulation, tile B's face: the two passes' springs together carry exactly B's face."""
    from porous_eos.meshing.box import box_tet_mesh

    a = box_tet_mesh((10, 10, 2), (1e-3, 1e-3, 0.5e-3))
    b = box_tet_mesh((2, 2, 8), (PRESS_SIDE, PRESS_SIDE, PRESS_HEIGHT))
    # B's cells graded to H/64 at its bottom: a node's tributary area counts its side faces
    # too, and these then add < 1 % to the bottom's
    b.nodes[:, 2] = PRESS_HEIGHT * (b.nodes[:, 2] / PRESS_HEIGHT) ** 2
    # off A's grid: 5 x 5 of its nodes under B
    xb = b.nodes + [0.23e-3, 0.26e-3, 0.5e-3 - PRESS_OVERLAP]
    return two_body_mesh(a.nodes, a.tets, xb, b.tets.copy(), 1e-3)


def _pressed_blocks_compliance(mesh, **overrides):
    """The pressed blocks (:func:`_pressed_blocks`) between the fixed frictionless z walls,
    relaxed: squeeze / N, N the wall force, with the contact config's ``overrides``."""
    overlap, height = PRESS_OVERLAP, PRESS_HEIGHT
    walls = dict(wall_lo=[-1.0, -1.0, 0.0], wall_hi=[1.0, 1.0, 0.5e-3 + height - overlap])
    fixed = wl.WallProgramme.triaxial(0.0, active=(False,) * 4 + (True, True))
    fem = replace(load_config().fem, output_steps=20)
    mass = QUARTZ.density * mesh.nodal_volume
    contact = make_contact(mesh, **overrides)
    recorder = Recorder(contact, mesh.node_body)
    settle = FemSolver(mesh, QUARTZ, fixed, fem, force_terms=[recorder, MassDamping(mass, 2e7)],
                       **walls)
    settle.run(StopWhen(end_time=12e-6))
    rows = np.array(recorder.rows)
    normal = abs(rows[rows[:, 0] > 11e-6, 1].mean())
    return overlap / normal


def test_a_rough_layer_adds_its_compliance_one_over_k_n_a_in_series():
    """The pressed blocks (:func:`_pressed_blocks`): with a rough layer of k_n per unit area
    (contact.interface_stiffness) the same squeeze gives a smaller wall force N, and the
    compliance squeeze / N grows by the layer's 1 / (k_n A), A = B's face (Hooke's law for
    springs in series). k_n is chosen so that the layer is about 20 times the blocks' and the
    penalty's compliance, which the difference takes out."""
    from porous_eos.fem.contact.setup import interface_node_stiffness

    side, height, k_n = PRESS_SIDE, PRESS_HEIGHT, PRESS_K_N
    mesh = _pressed_blocks()
    surface = mesh.outward_surface(mesh.nodes)
    share = interface_node_stiffness(mesh.nodes, surface, len(mesh.nodes), k_n)
    b_area = 2 * side * side + 4 * side * height           # B's whole surface
    assert share[mesh.node_body == 1].sum() == pytest.approx(0.5 * k_n * b_area, rel=1e-12)

    smooth = _pressed_blocks_compliance(mesh)
    rough = _pressed_blocks_compliance(mesh, interface_stiffness=k_n)
    layer = 1.0 / (k_n * side * side)
    assert 10 * smooth < layer                           # the layer dominates, as designed
    assert rough - smooth == pytest.approx(layer, rel=0.02)


def test_a_closing_rough_layer_follows_the_hyperbola():
    """The pressed blocks with a layer that closes by at most u_max = 3 nm
    (contact.interface_closure), the hyperbolic law t = k_n u / (1 - u/u_max): the squeeze is
    N C + u(N / A), C the smooth blocks' and penalty's compliance (measured), u(t) =
    t u_max / (k_n u_max + t) the layer's closure under the traction t. The wall force N
    solving that is the measured one, to 2 %; it is 2.3 times the linear layer's, whose 2 nm
    squeeze the closing layer could not take alone."""
    from scipy.optimize import brentq

    closure, area = 3e-9, PRESS_SIDE ** 2
    mesh = _pressed_blocks()
    smooth = _pressed_blocks_compliance(mesh)
    linear = PRESS_OVERLAP / _pressed_blocks_compliance(mesh, interface_stiffness=PRESS_K_N)
    closing = PRESS_OVERLAP / _pressed_blocks_compliance(mesh, interface_stiffness=PRESS_K_N,
                                                         interface_closure=closure)

    def squeeze(force):
        traction = force / area
        return force * smooth + traction * closure / (PRESS_K_N * closure + traction)

    expected = brentq(lambda force: squeeze(force) - PRESS_OVERLAP, 0.0, PRESS_OVERLAP / smooth)
    assert closing == pytest.approx(expected, rel=0.02)
    assert closing > 2.0 * linear
