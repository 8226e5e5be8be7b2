"""Triaxial shear tests of the RVE: the granular strength Y(P) and the shear modulus G(ρ)
(``simulation.strength``; issue 19, item 2).

From the state saved at a peak density ρmax, one test

1. **settles** the RVE at rest, as an unloading does (the walls decelerate over
   ``unloading.stop_crossings``, then a damped hold): the settled axis stresses give the
   confinement σ3 (the mean of the two lateral ones);
2. **probes** it elastically, along each axis in turn: that axis's wall steps out (the others
   fixed) until its stress has dropped by ``strength.probe_drop`` of the pressure, holds,
   steps back and holds again. An unloading from a state on the compaction cap is elastic, so
   the stress changes over the strain give the stiffness matrix's normal columns; their
   isotropic average gives M (C_ii) and λ (C_ij), hence G = (M − λ)/2 and K = (M + 2λ)/3
   (``probe`` holds them). A packing of few grains is anisotropic, so one axis would not do;
3. **shears** it: the z wall moves in at ``strength.axial_strain_rate`` (ramped up over
   ``strength.ramp_strain``) while the x and y walls are servo-controlled to σ3 (a PI law whose
   response time is ``strength.servo_crossings`` crossings of the RVE's own wave
   sqrt(M/ρ)), until the deviator q = σz − σ3 has peaked (stayed ``strength.peak_drop`` below
   its largest value over ``strength.peak_strain_window`` of axial strain) or the axial strain
   reaches ``strength.max_axial_strain`` (ASTM D7181: failure is the peak deviator stress or
   that at 15 % axial strain).

The failure state (p_f, q_f) of each test, with p = (σz + σx + σy)/3, is a point of the
failure envelope Y(P) (Y the von Mises stress, q for axisymmetric stress); porous_eos.strength
turns the tests into the EOS file's tables. Stresses are the wall stresses (force over the
current wall area), positive in compression; strains are logarithmic, positive in compression.
Every test is written to the work folder when done; an interrupted build reruns only the test
it was in. The tests are independent: with ``simulation.unloading.workers`` > 1 they run in
one-thread worker processes, with ``build --scheduler`` on a Dask cluster (cluster.py), as the
unloadings do, with the same results bit for bit.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path

import h5py
import numpy as np

from ..branches import TRIAXIAL_PATH_UNITS, TriaxialTest
from ..errors import SimulationError
from ..fem.state import StopWhen
from ..fem.walls import WallProgramme
from ..io import atomic_h5
from . import interrupt
from .protocol import crossing_time, stop_programme, wall_pulse
from .rve import RunContext
from .unloading.equilibrium import DampedHold
from .workfolder import load_state

#: steps between two updates of the lateral servo (and between two rows of the stress path);
#: the wall stresses are averaged over them, which filters the nodes' chatter on the walls
SERVO_STEPS = 20
#: the PI servo's integral time, in its response times
INTEGRAL_TIMES = 2.0
#: the servo error is reported from this fraction of the axial strain limit on (at the start
#: the lateral walls bring the two lateral stresses, which differ at rest, to σ3)
SERVO_SETTLING_STRAIN_FACTOR = 0.1
#: the lateral walls move at most this many times the axial wall's speed
MAX_SERVO_SPEED_RATIO = 3.0
#: the probe's holds end when the pressure changes by less than this fraction of its drop
PROBE_HOLD_TOLERANCE = 0.02
#: the probe's first stair assumes this fraction of the solid's constrained modulus
PROBE_FIRST_MODULUS = 0.3
#: the probe's stress drop is at most this fraction of the grains' yield stress, so that the
#: grains unload elastically (a dense RVE at 500 MPa would yield back at 5 % of its pressure)
PROBE_MAX_DROP_OF_YIELD = 0.25
AXIAL_WALL = 5                      # z high wall
LATERAL_WALLS = (1, 3)              # x and y high walls (the low walls stay fixed)


class NoTest(Exception):
    """A peak state at which the RVE at rest keeps too little pressure to test."""


def strength_key(loading_key: str, cfg) -> str:
    """What a finished test depends on beyond the loading: the hold settings it borrows from
    the unloading and the strength settings."""
    d = cfg.to_dict()["simulation"]
    settings = {"unloading": {k: d["unloading"][k] for k in (
        "stop_crossings", "hold_tolerance", "hold_crossings", "stair_crossings",
        "mass_scaling", "min_settled_fraction")},
        "strength": {k: v for k, v in d["strength"].items() if k != "enabled"}}
    return hashlib.sha256((loading_key + json.dumps(settings, sort_keys=True)).encode()
                          ).hexdigest()[:20]


def run_triaxial_tests(ctx: RunContext, work, peaks: list[float], *, resume: bool,
                       log=print, scheduler: str | None = None) -> list[TriaxialTest]:
    """One test from each peak's checkpoint (module doc), each written to the work folder as it
    ends (a resumed build keeps those of the same settings): on the Dask cluster at
    ``scheduler`` as the unloadings (cluster.py), or in ``simulation.unloading.workers``
    one-thread processes, or here when that is 1 (the same tests bit for bit every way);
    those whose RVE keeps no pressure at rest are left out with a warning."""
    key = strength_key(work.keys[0], ctx.cfg)
    outcomes, todo = {}, []
    for k, rho_max in enumerate(peaks):
        done = work.triaxial_test(k)
        if resume and done.exists():
            with h5py.File(done, "r") as f:
                if f.attrs.get("key") == key:
                    outcomes[k] = _read_outcome(f)
                    continue
        todo.append((k, rho_max))

    def report(k, rho_max, outcome):
        outcomes[k] = outcome
        if isinstance(outcome, TriaxialTest):
            t = outcome
            log(f"triaxial test {k + 1}/{len(peaks)} at ρ {t.density:.1f} kg/m^3: σ3 "
                f"{t.confinement / 1e6:.2f} MPa, q_f {t.failure_deviator / 1e6:.2f} MPa at p "
                f"{t.failure_pressure / 1e6:.2f} MPa ("
                f"{'peak' if t.peaked else 'no peak, at the axial strain limit'}), G "
                f"{t.shear_modulus / 1e9:.3g} GPa ({t.attrs['wall_time_s']:.0f} s)")

    jobs = [(ctx, rho_max, work.peak_state(k), work.triaxial_test(k), key)
            for k, rho_max in todo]
    workers = min(ctx.cfg.simulation.unloading.workers or (os.cpu_count() or 1), len(todo))
    if scheduler and jobs:
        from .cluster import run_on_cluster, triaxial_task

        checkpoints = [Path(job[2]) for job in jobs]
        for (k, rho_max), result in run_on_cluster(scheduler, ctx, triaxial_task, checkpoints,
                                                   todo, ("triaxial test", "triaxial tests")):
            _write_outcome(work.triaxial_test(k), key, result)
            report(k, rho_max, result)
    elif workers > 1:
        # as the unloadings (run.py): densest (costliest) first
        order = sorted(range(len(jobs)), key=lambda i: -todo[i][1])
        interrupt.in_worker_processes(
            workers, [(todo[i], triaxial_to_file, jobs[i]) for i in order],
            lambda peak, get: report(*peak, get()))
    else:
        for job, (k, rho_max) in zip(jobs, todo):
            report(k, rho_max, triaxial_to_file(*job))
    tests = []
    for k, rho_max in enumerate(peaks):
        if isinstance(outcomes[k], TriaxialTest):
            tests.append(outcomes[k])
        else:
            log(f"warning: {outcomes[k]}; ρmax {rho_max:.1f} kg/m^3 is left out")
    return tests


def triaxial_to_file(ctx: RunContext, rho_max: float, checkpoint: Path, done: Path,
                 key: str):
    """One test (a process-pool task), written to ``done`` with ``key``: the TriaxialTest, or
    the reason there is none (kept in the file too, so that a resumed run does not redo it)."""
    interrupt.check(lambda: f"before the triaxial test at ρmax {rho_max:.1f} kg/m^3")
    t0 = time.perf_counter()
    try:
        test = triaxial_test(ctx, rho_max, checkpoint)
    except SimulationError as exc:
        raise exc.within(f"the triaxial test at ρmax {rho_max:.1f} kg/m^3") from None
    except NoTest as exc:
        return _write_outcome(done, key, str(exc))
    test.attrs["wall_time_s"] = time.perf_counter() - t0
    return _write_outcome(done, key, test)


def _write_outcome(done: Path, key: str, outcome):
    """A finished test (a TriaxialTest, or the reason there is none) to ``done`` with
    ``key``; returns ``outcome``."""
    with atomic_h5(done) as f:
        f.attrs["key"] = key
        if isinstance(outcome, TriaxialTest):
            outcome.write_group(f.create_group("test"))
        else:
            f.attrs["no_test"] = outcome
    return outcome


def _read_outcome(f):
    """A finished test file's TriaxialTest, or its reason for having none."""
    return TriaxialTest.read_group(f["test"]) if "test" in f else str(f.attrs["no_test"])


def triaxial_test(ctx: RunContext, rho_max: float, checkpoint: Path) -> TriaxialTest:
    """The test from the state at ``rho_max`` saved in ``checkpoint`` (module doc)."""
    cfg, material = ctx.cfg, ctx.material
    strength, unloading = cfg.simulation.strength, cfg.simulation.unloading
    crossing = crossing_time(ctx.mesh.box_length, material)
    # always the damped hold: dynamic relaxation's fictitious masses would leak into the shear
    # phase, whose dynamics matter (its rate)
    settle = DampedHold(unloading, cfg.fem)
    settle.damping = strength.damping
    state, _, _ = load_state(checkpoint)
    stop = stop_programme(state, unloading, crossing)
    solver = ctx.new_solver(stop, state, damping=strength.damping)
    settle.prepare(solver, resumed=False)
    p_loading = solver.pressure()
    solver.run(StopWhen(end_time=float(stop.times[-1])))
    tolerance = unloading.hold_tolerance * strength.probe_drop * max(p_loading, 1.0)
    settled, held = settle.settle(solver, crossing, tolerance, unloading.hold_crossings)
    settled_stress = solver.axis_stress().copy()
    p_rest = float(settled_stress.mean())
    if not p_rest > unloading.min_settled_fraction * p_loading:
        raise NoTest(f"triaxial test at ρmax {rho_max:.1f} kg/m^3: the RVE settled to "
                     f"{p_rest:.3g} Pa at rest (from {p_loading:.3g} Pa while loading; "
                     "simulation.unloading.min_settled_fraction "
                     f"{unloading.min_settled_fraction:g})")
    density = solver.density()
    unsettled = int(not settled)
    probe, probe_settled = elastic_probe(solver, settle, crossing, strength.probe_drop,
                                         unloading, material)
    unsettled += int(not probe_settled)
    confinement = float(0.5 * (settled_stress[0] + settled_stress[1]))
    # the servo's stiffness: the probe's M, or where a loose packing gave none, the first
    # stair's guess
    servo_modulus = probe["M"] if np.isfinite(probe["M"]) and probe["M"] > 0 \
        else PROBE_FIRST_MODULUS * material.constrained_modulus
    path, failure, peaked, servo = shear(solver, confinement, servo_modulus, strength)
    solver.check_energy_balance()
    return TriaxialTest(
        rho_max=float(rho_max), density=density, settled_stress=settled_stress,
        confinement=confinement, probe=probe, path=path, failure=failure, peaked=peaked,
        attrs=dict(loading_pressure=p_loading, settle_crossings=held,
                   unsettled_holds=unsettled, steps=int(solver.state.step),
                   servo_error_max=servo, servo_error_at_failure=float(
                       np.max(np.abs(path["stress"][failure, :2] - confinement))
                       / max(confinement, 1.0)),
                   axial_strain_rate=strength.axial_strain_rate,
                   energy_balance_error=solver.energies()["balance_error"]))


def elastic_probe(solver, settle, crossing: float, drop: float, unloading, material):
    """Step 2 of the module doc on a settled ``solver``: an elastic cycle along each axis
    (:func:`axis_cycle`), the stiffness matrix's normal columns C_ij = Δσ_i/Δε_j from them,
    and their isotropic average M = mean C_ii, λ = mean C_ij (i ≠ j), G = (M − λ)/2,
    K = (M + 2λ)/3. A packing of few grains is anisotropic (its stresses at rest differ by
    axis): one axis alone can even give λ > M. Returns ({M, lam, G, G_error, K, anisotropy,
    closure, axial_strain}, all holds settled); ``G_error`` is the standard error of G from the
    scatter of the C_ii and of the C_ij, ``anisotropy`` the spread of the C_ii over their mean,
    ``closure`` the largest of the cycles' closures (the state at rest still relaxes a little:
    each cycle's drift is taken out as linear), ``axial_strain`` the z cycle's."""
    columns, closures, strains, settled_all = [], [], [], True
    for axis in range(3):
        column, closure, strain, settled = axis_cycle(solver, settle, crossing, drop,
                                                      unloading, material, axis)
        columns.append(column)
        closures.append(closure)
        strains.append(strain)
        settled_all &= settled
    c = np.array(columns).T                  # c[i, j] = dσ_i / dε_j
    diagonal, off = np.diag(c), c[~np.eye(3, dtype=bool)]
    m, lam = float(np.mean(diagonal)), float(np.mean(off))
    # the standard error of G = (M - λ)/2 from the scatter of the entries it averages
    g_error = 0.5 * float(np.sqrt(np.var(diagonal, ddof=1) / 3 + np.var(off, ddof=1) / 6))
    return {"M": m, "lam": lam, "G": 0.5 * (m - lam), "G_error": g_error,
            "K": (m + 2.0 * lam) / 3.0,
            "anisotropy": float(np.std(np.diag(c)) / abs(m)) if m else np.inf,
            "closure": float(max(closures)), "axial_strain": float(strains[2])}, settled_all


def axis_cycle(solver, settle, crossing: float, drop: float, unloading, material, axis: int):
    """One elastic cycle in uniaxial strain along ``axis``: its high wall steps out until the
    axis stress has dropped by ``drop`` of the pressure (at most PROBE_MAX_DROP_OF_YIELD of the
    grains' yield stress), holds, steps back in by the same
    distance and holds. The change at the bottom of the cycle against the mean of its two ends
    (which cancels a slow drift of the state at rest) over the strain gives the stiffness
    column dσ/dε_axis. Returns (column (3,) Pa, closure, strain, all holds settled);
    ``closure`` is the largest stress change over the whole cycle against that at its bottom
    (0 for an elastic, drift-free RVE)."""
    wall = 2 * axis + 1
    s0 = solver.axis_stress().copy()
    size0 = float(solver.state.wall_hi[axis] - solver.state.wall_lo[axis])
    target = min(drop * float(s0.mean()), PROBE_MAX_DROP_OF_YIELD * material.yield_stress)
    tolerance = PROBE_HOLD_TOLERANCE * target
    duration = unloading.stair_crossings * crossing
    settled_all = True

    def size_now():
        return float(solver.state.wall_hi[axis] - solver.state.wall_lo[axis])

    def stair(distance):
        nonlocal settled_all
        start = solver.state.time
        distances = np.zeros(6)
        distances[wall] = distance
        solver.programme = wall_pulse(start, duration, distances)
        solver.run(StopWhen(end_time=start + duration))
        settled, _ = settle.settle(solver, crossing, tolerance, unloading.hold_crossings)
        settled_all &= settled

    # the first stair assumes a fraction of the solid's constrained modulus (a compacted
    # packing is softer; overshooting the drop by much would leave the elastic range), the
    # second completes the drop with the modulus the first measured
    modulus = PROBE_FIRST_MODULUS * material.constrained_modulus
    for _ in range(2):
        left = target - (s0[axis] - solver.axis_stress()[axis])
        if left <= 0.1 * target:
            break
        stair(size_now() * left / modulus)
        strain = np.log(size0 / size_now())
        change = s0[axis] - solver.axis_stress()[axis]
        if strain < 0 and change > 0:
            modulus = -change / strain
    s1 = solver.axis_stress().copy()
    size1 = size_now()
    strain = float(np.log(size0 / size1))
    stair(size0 - size1)
    s2 = solver.axis_stress().copy()
    column = (s1 - 0.5 * (s0 + s2)) / strain
    closure = float(np.max(np.abs(s2 - s0)) / max(np.max(np.abs(s1 - s0)), 1e-300))
    return column, closure, strain, settled_all


def shear(solver, confinement: float, modulus: float, strength):
    """Step 3 of the module doc, ``modulus`` (Pa, > 0) the lateral stiffness the servo
    assumes: (path arrays, failure row, peaked, the largest relative servo error from
    SERVO_SETTLING_STRAIN_FACTOR of the axial strain limit on)."""
    s = solver.state
    size0 = s.wall_hi - s.wall_lo
    rate = strength.axial_strain_rate
    speed = rate * size0[2]
    ramp_time = strength.ramp_strain / rate
    wave_speed = np.sqrt(modulus / solver.density())
    response = strength.servo_crossings * float(np.mean(size0[:2])) / wave_speed
    t_start = s.time
    v = np.zeros(6)
    integral = np.zeros(2)
    rows = {name: [] for name in TRIAXIAL_PATH_UNITS}
    q_max, peaked, servo_error, below_since = -np.inf, False, 0.0, None
    samples = []

    def sample(sv):
        samples.append(sv.axis_stress())
        return False

    while True:
        # between chunks: an interrupted test is not kept, it runs again on --resume
        interrupt.check(lambda: f"in a triaxial test at {100 * rows['axial_strain'][-1]:.1f} "
                                "% axial strain (it runs again on --resume)"
                        if rows["axial_strain"] else "at the start of a triaxial test")
        t = s.time
        # the axial speed at the chunk's start, ramped from rest; constant over the chunk
        v[AXIAL_WALL] = -speed * min(1.0, (t - t_start) / ramp_time) if ramp_time > 0 \
            else -speed
        solver.programme = WallProgramme(np.array([t, t + 1.0]), np.vstack([v, v]))
        samples.clear()
        solver.run(StopWhen(steps=SERVO_STEPS, predicate=sample))
        stress = np.mean(samples, axis=0)
        size = s.wall_hi - s.wall_lo
        axial = float(np.log(size0[2] / size[2]))
        rows["time"].append(s.time)
        rows["axial_strain"].append(axial)
        rows["lateral_strain"].append(np.log(size0[:2] / size[:2]))
        rows["stress"].append(stress)
        rows["density"].append(solver.density())
        # the lateral walls: out where the stress is above the confinement (PI law)
        dt = s.time - t
        for i, wall in enumerate(LATERAL_WALLS):
            error = stress[i] - confinement
            integral[i] += error * dt
            gain = size[i] / (modulus * response)
            limit = MAX_SERVO_SPEED_RATIO * speed
            v[wall] = float(np.clip(gain * (error + integral[i] / (INTEGRAL_TIMES * response)),
                                    -limit, limit))
        if axial > SERVO_SETTLING_STRAIN_FACTOR * strength.max_axial_strain:
            servo_error = max(servo_error, float(np.max(np.abs(stress[:2] - confinement)))
                              / max(confinement, 1.0))
        q = float(stress[2] - 0.5 * (stress[0] + stress[1]))
        q_max = max(q_max, q)
        # a peak is a fall that lasts: a few grains slipping make q dip and recover
        if q < (1.0 - strength.peak_drop) * q_max and axial > strength.ramp_strain:
            below_since = axial if below_since is None else below_since
            if axial - below_since >= strength.peak_strain_window:
                peaked = True
                break
        else:
            below_since = None
        if axial >= strength.max_axial_strain:
            break
    path = {name: np.asarray(values, dtype=np.float64) for name, values in rows.items()}
    q_path = path["stress"][:, 2] - 0.5 * (path["stress"][:, 0] + path["stress"][:, 1])
    return path, int(np.argmax(q_path)), peaked, servo_error
