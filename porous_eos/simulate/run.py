"""``run_protocol``: the loading run with its checkpoints at each ρmax, then one unloading run
from each, one after the other or in worker processes (the branches are the same either way,
bit for bit: tests/test_simulate.py), then with ``simulation.strength.enabled`` one triaxial
test from each (triaxial.py)."""

from __future__ import annotations

import os
from pathlib import Path

from ..branches import Branches
from ..errors import Interrupted, SimulationError, UserError
from . import interrupt
from . import unloading as unloading_methods
from .loading import run_loading
from .protocol import peak_densities
from .rve import RunContext
from .triaxial import run_triaxial_tests
from .unloading import NoBranch, UnloadingJob
from .workfolder import (WorkFolder, no_branch_reason, read_branch, run_keys, write_branch,
                         write_no_branch)


def run_protocol(mesh, cfg, workdir: str | Path, *, resume: bool = False,
                 progress: bool = False, snapshot_dir: str | Path | None = None,
                 log=print, scheduler: str | None = None) -> Branches:
    """Loading to the target density with checkpoints at each ρmax, then one unloading run from
    each; returns the :class:`Branches`. ``mesh`` a GrainMesh as the mesher returns it.
    ``scheduler``: a Dask scheduler address whose workers run the unloadings (cluster.py)."""
    sim = cfg.simulation
    # the mesher already numbers nodes and tets in Morton order (meshing/topology.py)
    ctx = RunContext.of(mesh, cfg)
    work = WorkFolder(Path(workdir), run_keys(mesh, cfg), resume, log)
    if ctx.initial_density >= sim.target_density:
        raise UserError(f"simulation.target_density: {sim.target_density:g} kg/m^3 must exceed "
                        f"the initial density {ctx.initial_density:.1f} kg/m^3")
    peaks = peak_densities(sim, ctx.initial_density)
    # SIGINT / SIGTERM: the run stops at its next checkpoint (interrupt.py)
    with interrupt.catch_signals(), interrupt.deferred():
        try:
            loading = run_loading(ctx, work, peaks, resume=resume, progress=progress,
                                  snapshot_dir=snapshot_dir, log=log)
            unloading = run_unloadings(ctx, work, peaks, resume=resume, log=log,
                                       scheduler=scheduler)
            triaxial = run_triaxial_tests(ctx, work, peaks, resume=resume, log=log,
                                          scheduler=scheduler) \
                if sim.strength.enabled else []
        except Interrupted as exc:
            raise Interrupted(exc.signum, exc.where, exc.folder or str(workdir)) from None
    return Branches(loading=loading, unloading=unloading, solid_density=ctx.material.density,
                    bulk_modulus=ctx.material.bulk_modulus, triaxial=triaxial)


def run_unloadings(ctx: RunContext, work: WorkFolder, peaks: list[float], *, resume: bool,
                   log=print, scheduler: str | None = None) -> list:
    """One unloading branch from each peak's checkpoint, each written to its file (a resumed
    run keeps those done), in ``simulation.unloading.workers`` processes of one thread each
    over the serial run's chunks (limit_to_one_thread), or in this process when that is 1 (the
    kernels' threads share the cores); the branches in peak order, those without one left out
    with a warning."""
    todo = [(k, rho_max) for k, rho_max in enumerate(peaks)
            if not (resume and work.branch(k).exists())]
    for k, rho_max in enumerate(peaks):
        done = work.branch(k)
        if (k, rho_max) not in todo and no_branch_reason(done):
            log(f"warning: {no_branch_reason(done)}; ρmax {rho_max:.1f} kg/m^3 is left out")
    workers = min(ctx.cfg.simulation.unloading.workers or (os.cpu_count() or 1), len(todo))
    jobs = [(UnloadingJob(rho_max, work.peak_state(peaks.index(rho_max)),
                          work.partial_branch(k)), work.branch(k)) for k, rho_max in todo]
    left_out, stopped, signum = set(), [], 0

    def name(k, rho_max):
        return f"unloading {k + 1}/{len(peaks)} from ρmax {rho_max:.1f} kg/m^3"

    def report(k, rho_max, outcome):
        if isinstance(outcome, str):
            left_out.add(k)
            log(f"warning: {outcome}; ρmax {rho_max:.1f} kg/m^3 is left out")
        else:
            log(f"unloading {k + 1}/{len(peaks)} from ρmax {rho_max:.1f} kg/m^3: "
                f"{outcome[0]} rows, P {outcome[1] / 1e6:.2f} -> {outcome[2] / 1e6:.2f} MPa")

    def outcome_of(k, rho_max, get):
        # a blow-up names its branch; an interrupted branch is noted, the others go on to
        # their next stair (they were asked to stop too) so that every one is checkpointed
        nonlocal signum
        try:
            report(k, rho_max, get())
        except SimulationError as exc:
            raise exc.within(name(k, rho_max)) from None
        except Interrupted as exc:
            signum = signum or exc.signum
            stopped.append((k, f"{name(k, rho_max)} {exc.where}".rstrip()))

    if scheduler and jobs:
        from .cluster import unload_on_cluster

        outcomes = unload_on_cluster(scheduler, ctx, jobs, todo)
        try:
            for (k, rho_max), result in outcomes:
                job, done = jobs[todo.index((k, rho_max))]
                outcome_of(k, rho_max, lambda: record_outcome(job, done, result))
        except Interrupted as exc:
            signum = exc.signum
            stopped.append((len(peaks), "the unloadings, " + exc.where))
    elif workers > 1:
        # the densest branches cost most (smaller steps, more contact): they go first
        order = sorted(range(len(jobs)), key=lambda i: -todo[i][1])
        interrupt.in_worker_processes(
            workers, [(todo[i], unload_to_file, (ctx, *jobs[i])) for i in order],
            lambda peak, get: outcome_of(*peak, get))
    else:
        for job, (k, rho_max) in zip(jobs, todo):
            if not stopped:
                outcome_of(k, rho_max, lambda: unload_to_file(ctx, *job))
    if stopped:
        done = sum(work.branch(k).exists() for k in range(len(peaks)))
        raise Interrupted(signum or interrupt.requested(),
                          "in " + "; ".join(line for _, line in sorted(stopped)) +
                          f" ({done} of {len(peaks)} unloadings done)")
    branches = []
    for k in range(len(peaks)):
        done = work.branch(k)
        if k not in left_out and done.exists() and not no_branch_reason(done):
            branches.append(read_branch(done))
    return branches


def unload_to_file(ctx: RunContext, job: UnloadingJob, done: Path):
    """One unloading run (a process-pool task): the branch goes to ``done``, checkpointed in
    ``job.partial`` as it goes; returns (rows, first and last pressure), or the reason there is
    no branch (kept in the file too, so that a resumed run does not redo it)."""
    interrupt.check(lambda: "before it started")
    try:
        result = "branch", unloading_methods.unload(ctx, job)
    except NoBranch as exc:
        result = "none", str(exc)
    return record_outcome(job, done, result)


def record_outcome(job: UnloadingJob, done: Path, result: tuple):
    """Write a finished unloading (``("branch", Branch)`` or ``("none", reason)``) to
    ``done`` and drop its partial checkpoint; returns what :func:`unload_to_file` returns."""
    kind, value = result
    if kind == "none":
        write_no_branch(done, value)
    else:
        write_branch(done, value)
    job.partial.unlink(missing_ok=True)
    if kind == "none":
        return value
    return len(value), float(value.pressure[0]), float(value.pressure[-1])
