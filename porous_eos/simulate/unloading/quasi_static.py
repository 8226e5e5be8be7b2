"""Quasi-static unloading: stop, settle, stairs.

Why not simply reverse the walls. The elastic part of an unloading is a strain of
P / (rho c^2), a few 1e-3; at the loading's strain rate the walls cover it in about one
crossing of the granular wave, and pulling a wall away at speed v drops the stress next to it
by the impedance rho c v (the 80-grain RVE of 0.5 mm sand at ρ 2250 kg/m^3: ~45 MPa at
10 m/s, of a 80 MPa pressure). The continuous branch is then a release wave, not the
material's unloading curve, and its slope is no sound speed. Slowing the walls until the
branch is quasi-static costs hundreds of crossings; instead the walls stop, the RVE settles
under local damping (fem/solver.py) and the walls then step out in small stairs, each
followed by a damped hold until the pressure no longer changes. Every branch point is an
equilibrium state, which is what a quasi-static unloading test measures.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

import numpy as np

from ...branches import Branch
from ...fem.solver import FemSolver
from ...fem.state import StopWhen
from ...fem.tangent import axes_strain, wall_tangent
from ...fem.walls import WallProgramme
from .. import interrupt, workfolder
from ..protocol import crossing_time, moving_axes, stair_programme, stop_programme
from ..rve import RunContext, to_branch_history
from ..workfolder import load_state, save_state
from .base import NoBranch, UnloadingJob, end_pressure
from .equilibrium import EQUILIBRIA


@dataclass
class StairState:
    """The branch between two stairs, in plain numbers and lists (checkpointed as JSON)."""

    loading_pressure: float   # P at ρmax while loading (Pa)
    top_pressure: float       # the settled P the stairs' drops are fractions of (Pa)
    rows: list                # solver rows of the branch's equilibrium states
    end_pressure: float       # the branch ends at or below it (Pa)
    unsettled_holds: int      # holds that ran out of time
    hold_crossings: list      # wave crossings each hold took
    slope: float              # dP/dρ the next stair assumes (m^2/s^2)
    density_step: float | None  # the last stair's density step (kg/m^3)
    top_slope: float | None   # the first measured slope
    collapses: int            # restarts after the grains slipped at the first stair
    stairs: int               # stairs on the branch since its (re)start
    tries: int                # stairs taken in all
    done: bool = False
    top: dict = dataclasses.field(default_factory=dict)  # the creep at rho_max (hold_at_top)

    def to_json(self) -> str:
        return json.dumps(dataclasses.asdict(self))

    @classmethod
    def from_json(cls, text: str) -> "StairState":
        return cls(**json.loads(text))


#: the top hold judges the pressure's trend over at least this many wave crossings, or over
#: as many as the settle before it took, if more: a loose RVE's slow motions (its own wave
#: crossings are several of the solid's) outlast a short window, whose trend is then their swing
TOP_WINDOW_CROSSINGS = 3.0


def fine_stairs(drops) -> int:
    """The leading stairs of equal drop (``stair_drops``' fine part): those c is fitted on."""
    n = 1
    while n < len(drops) and drops[n] == drops[0]:
        n += 1
    return n


def _trend(times, pressures) -> tuple[float, float]:
    """(dP/dt, the samples' standard deviation about that straight line) in Pa/s and Pa."""
    t = np.asarray(times) - times[-1]
    p = np.asarray(pressures)
    rate, offset = np.polyfit(t, p, 1)
    return float(rate), float(np.std(p - (rate * t + offset), ddof=2))


def hold_at_top(solver: FemSolver, crossing: float, unloading, held: float) -> dict:
    """After the settle at ρmax (which took ``held`` crossings): walls at rest, the pressure
    sampled every half crossing, until its trend over the last max(TOP_WINDOW_CROSSINGS, held)
    crossings would change it, over the time the fine stairs take, by at most
    ``unloading.top_drift_tolerance`` of their drop; at most ``unloading.hold_crossings`` in
    all. Returns the creep's figures, which the branch keeps and the fit turns into an error
    of c (fit.branch_sound_speed): ``drift_rate_Pa_s``, ``scatter_Pa``, ``crossings``,
    ``settled``."""
    tolerance = unloading.top_drift_tolerance
    if tolerance <= 0.0:
        return {}
    n_fine = fine_stairs(unloading.stair_drops)
    fit_drop = n_fine * unloading.stair_drops[0]           # of the pressure at rest
    # each fine stair, and its hold: a loose RVE's holds last about a third of the settle
    # (draft at 1835 kg/m^3: 10.5 crossings, then 6.5, 4, 2, 3), a dense one's a crossing or two
    fit_time = n_fine * (unloading.stair_crossings + max(1.0, 0.5 * held)) * crossing
    window = int(round(2 * max(TOP_WINDOW_CROSSINGS, held)))
    times, pressures = [solver.state.time], [solver.pressure()]
    extra = 0.0
    # the wait is damped whatever the equilibrium method (relaxation runs undamped between its
    # kinetic-damping resets, and an undamped RVE would ring through the window)
    damping, solver.damping = solver.damping, max(solver.damping, unloading.damping)
    try:
        while True:
            if len(times) > window:
                rate, scatter = _trend(times[-window - 1:], pressures[-window - 1:])
                settled = abs(rate) * fit_time <= tolerance * fit_drop * abs(pressures[-1])
                if settled or held + extra >= unloading.hold_crossings:
                    return {"drift_rate_Pa_s": rate, "scatter_Pa": scatter,
                            "crossings": extra, "settled": bool(settled)}
            solver.run(StopWhen(end_time=solver.state.time + 0.5 * crossing))
            times.append(solver.state.time)
            pressures.append(solver.pressure())
            extra += 0.5
    finally:
        solver.damping = damping


def tangent_at_rest(solver: FemSolver, sim) -> dict:
    """The static tangent of the RVE settled at ρmax (fem/tangent.py) for the protocol's move
    (its moving axes strained alike): c(ρmax) and each axis's wall stress change per unit
    strain, for the branch's attributes (``top_*``)."""
    axes = moving_axes(sim)
    tangent = wall_tangent(solver, [axes_strain(axes)])
    return {"tangent_sound_speed_m_s": tangent.sound_speed(axes),
            "tangent_converged": tangent.converged,
            "tangent_stress_change_Pa": tangent.stress_change[0].tolist(),
            "tangent_springs": tangent.springs, "tangent_iterations": list(tangent.iterations)}


def stop_and_settle(ctx: RunContext, checkpoint, settle, crossing: float, rho_max: float):
    """The RVE of ``checkpoint`` (the loading at ρmax) brought to rest: the walls decelerate
    over ``unloading.stop_crossings`` and ``settle`` holds it until its pressure moves by less
    than a small part of the first stair's drop. Returns (solver, the loading pressure at ρmax,
    settled, crossings held)."""
    unloading = ctx.cfg.simulation.unloading
    state, _, _ = load_state(checkpoint)
    stop = stop_programme(state, unloading, crossing)
    solver = ctx.new_solver(stop, state, damping=settle.damping)
    settle.prepare(solver, resumed=False)
    p_loading = solver.pressure()
    end_pressure(p_loading, unloading, rho_max)
    solver.run(StopWhen(end_time=float(stop.times[-1])))
    tolerance = unloading.hold_tolerance * unloading.stair_drops[0] * max(p_loading, 1.0)
    settled, held = settle.settle(solver, crossing, tolerance, unloading.hold_crossings)
    return solver, p_loading, settled, held


def settled_end_pressure(p_top, p_loading, unloading, rho_max, how: str) -> float:
    """The end pressure of a branch from the settled ``p_top`` (Pa); :class:`NoBranch` when
    the RVE at rest keeps too little of the loading pressure ``p_loading`` to unload."""
    if not p_top > max(unloading.end_pressure, unloading.min_settled_fraction * p_loading):
        raise NoBranch(f"unloading from ρmax {rho_max:.1f} kg/m^3: the RVE {how} to "
                       f"{p_top:.3g} Pa (from {p_loading:.3g} Pa while loading, "
                       "simulation.unloading.min_settled_fraction "
                       f"{unloading.min_settled_fraction:g}): the loading pressure there "
                       "was the grains' dynamics")
    return end_pressure(p_top, unloading, rho_max)


def _last_row(solver: FemSolver) -> dict:
    """The solver's latest history row as plain floats and lists (JSON round-trips them)."""
    return {name: value.tolist() for name, value in solver.history.last_row().items()}


def unload_quasi_static(ctx: RunContext, job: UnloadingJob) -> Branch:
    """Stop at ``job.rho_max``, settle, then stairs of pressure drops ``unloading.stair_drops``
    (of the settled pressure), each density step chosen from the slope the last stair
    measured; the branch is the settled state after the stop and after every stair.

    ``job.partial``: a file where the branch is checkpointed between stairs (every
    ``simulation.checkpoint_seconds``) and resumed from when it exists; the resumed branch is
    the uninterrupted one (tests/test_simulate.py)."""
    sim, unloading, material = ctx.cfg.simulation, ctx.cfg.simulation.unloading, ctx.material
    rho_max, partial = job.rho_max, job.partial
    crossing = crossing_time(ctx.mesh.box_length, material)
    settle = EQUILIBRIA[unloading.equilibrium](unloading, ctx.cfg.fem)
    if partial is not None and partial.exists():
        state, _, extra = load_state(partial)
        at_rest = WallProgramme(np.array([state.time, state.time + 1.0]), np.zeros((2, 6)))
        solver = ctx.new_solver(at_rest, state, damping=settle.damping,
                                density_scale=extra.get("density_scale"))
        stairs = StairState.from_json(extra["stairs"])
        settle.prepare(solver, resumed=True)
    else:
        solver, p_loading, settled, held = stop_and_settle(ctx, job.checkpoint, settle,
                                                           crossing, rho_max)
        top = hold_at_top(solver, crossing, unloading, held)
        settled &= top.get("settled", True)
        held += top.get("crossings", 0.0)
        if unloading.tangent:
            top.update(tangent_at_rest(solver, sim))
        p_top = solver.pressure()
        # The first density step assumes the solid's stiffness, K / rho_s (the stiffest a
        # branch can be: the first stair then undershoots its drop, and a short first stair is
        # what the tangent at rho_max needs); later ones the slope the last stair measured,
        # within a factor 3 of the step before.
        stairs = StairState(
            loading_pressure=p_loading, top_pressure=p_top, rows=[_last_row(solver)],
            end_pressure=settled_end_pressure(p_top, p_loading, unloading, rho_max,
                                              "settled at rest"),
            unsettled_holds=int(not settled), hold_crossings=[held],
            slope=_solid_slope(material), density_step=None, top_slope=None, collapses=0,
            stairs=0, tries=0, top=top)
    clock = workfolder.CheckpointClock(sim.checkpoint_seconds)

    def stop_if_asked():
        # between stairs: where the partial branch resumes bit for bit
        if interrupt.requested():
            saved = partial is not None
            if saved:
                save_state(partial, solver, {"kind": "unloading", "stairs": stairs.to_json()},
                           history=False)
            n = len(stairs.rows) - 1
            interrupt.check(lambda: f"at ρ {solver.density():.1f} kg/m^3 after {n} "
                                    f"stair{'' if n == 1 else 's'}"
                                    + (", checkpointed" if saved else ""))

    solver.check_energy_balance()
    stop_if_asked()
    while not stairs.done and stairs.tries < unloading.max_stairs:
        stairs.tries += 1
        stairs.done = _stair(ctx, solver, settle, stairs, rho_max, crossing)
        solver.check_energy_balance()   # before a checkpoint keeps the state
        if partial is not None and clock.due():
            save_state(partial, solver, {"kind": "unloading", "stairs": stairs.to_json()},
                       history=False)
            clock.saved()
        if not stairs.done:
            stop_if_asked()
    rows = {name: np.array([row[name] for row in stairs.rows]) for name in stairs.rows[0]}
    return to_branch_history(rows, rho_max=float(rows["density"][0]), attrs=dict(
        kind="unloading", method="quasi_static", steps=int(solver.state.step),
        checkpoint_rho_max=rho_max, loading_pressure=stairs.loading_pressure,
        settled_pressure=stairs.top_pressure, unsettled_holds=stairs.unsettled_holds,
        stairs=len(stairs.rows) - 1, collapses=stairs.collapses,
        added_mass_fraction=solver.added_mass_fraction,
        hold_crossings=[float(h) for h in stairs.hold_crossings],
        **{f"top_{key}": value for key, value in stairs.top.items()}))


def _solid_slope(material) -> float:
    """dP/dρ of the solid grains, K / rho_s: the stiffest a branch can be."""
    return material.bulk_modulus / material.density


def _stair(ctx: RunContext, solver: FemSolver, settle, stairs: StairState, rho_max: float,
           crossing: float) -> bool:
    """One stair of the quasi-static unloading and its hold; updates ``stairs``; True when the
    branch has ended."""
    sim, unloading = ctx.cfg.simulation, ctx.cfg.simulation.unloading
    drops, initial_density = unloading.stair_drops, ctx.initial_density
    rho, p = solver.density(), solver.pressure()
    # near the end the drop asked for is what is left above the end pressure
    target = min(drops[min(stairs.stairs, len(drops) - 1)] * stairs.top_pressure,
                 p - 0.5 * stairs.end_pressure)
    new_step = target / stairs.slope
    step = stairs.density_step
    step = new_step if step is None else float(np.clip(new_step, step / 3.0, 3.0 * step))
    stairs.density_step = step
    new_density = max(rho - step, initial_density)
    start = solver.state.time
    solver.programme = stair_programme(sim, start, unloading.stair_crossings * crossing,
                                       solver.state.wall_hi - solver.state.wall_lo, rho,
                                       new_density)
    solver.run(StopWhen(end_time=start + unloading.stair_crossings * crossing))
    settled, held = settle.settle(solver, crossing, unloading.hold_tolerance * target,
                         unloading.hold_crossings)
    stairs.unsettled_holds += int(not settled)
    stairs.hold_crossings.append(held)
    stairs.rows.append(_last_row(solver))
    measured = (p - solver.pressure()) / max(rho - solver.density(), 1e-300)
    if stairs.stairs == 0 and p - solver.pressure() > 2.0 * target and stairs.collapses < 3:
        # The first stair assumed the solid's stiffness, so an elastic response cannot
        # overshoot its drop: the grains rearranged (near jamming a frictionless packing is
        # marginally stable and a small release lets it slip). The branch starts again from
        # the state they slipped into, which is the one a reload would find.
        stairs.collapses += 1
        stairs.rows, stairs.top_pressure = [stairs.rows[-1]], solver.pressure()
        stairs.end_pressure = settled_end_pressure(stairs.top_pressure, stairs.loading_pressure,
                                                   unloading, rho_max,
                                                   "slipped at the first stair")
        stairs.slope, stairs.density_step = _solid_slope(ctx.material), None
        return False
    stairs.stairs += 1
    # a stair that did not lower the pressure (contacts opening, rattlers): take longer ones
    stairs.slope = measured if measured > 0 else stairs.slope / 3.0
    stairs.top_slope = stairs.top_slope or stairs.slope
    if solver.pressure() <= stairs.end_pressure or \
            solver.density() <= initial_density * (1 + 1e-9):
        return True
    # the foot: the grains have come apart but for a small residual pressure of flattened
    # contacts, which falls ever more slowly; the fitter continues the branch to zero
    return solver.pressure() < 0.1 * stairs.top_pressure and \
        stairs.slope < 0.05 * stairs.top_slope
