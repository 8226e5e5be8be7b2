"""``build``: pack -> mesh -> simulate -> fit -> EOS file, with resume.

The work folder ``<out>.work/`` keeps what a long run must not lose (the packing, the solver
checkpoints, the finished unloading branches; see :mod:`porous_eos.simulate`). It is removed once
the EOS file is written, unless ``keep_work``.
"""

from __future__ import annotations

import dataclasses
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

from .errors import Interrupted, SimulationError, UserError
from .quantity import Quantity


@dataclass
class BuildResult:
    """What :func:`build` made, in memory: what the EOS file ``path`` holds, and a summary."""
    path: Path
    packing: object          # porous_eos.packing.model.Packing
    mesh: object             # porous_eos.meshing.model.GrainMesh
    branches: object         # porous_eos.branches.Branches
    tables: object           # porous_eos.eos_tables.EosTables, with the file's whole /quality
    summary: dict = field(default_factory=dict)


def work_folder(out: Path) -> Path:
    return out.with_name(out.name + ".work")


def build(cfg, out: str | Path, *, resume: bool = False, progress: bool = False,
          keep_work: bool = False, snapshot_dir: str | Path | None = None,
          log=print, size_check: bool = True, scheduler: str | None = None,
          estimate_error: bool = False) -> BuildResult:
    """Run the whole pipeline for ``cfg``, write the EOS file ``out`` (atomically) and return
    what it holds (:class:`BuildResult`).

    Before any work: ``out`` must be writable (missing folders are created; a part of the path
    that is a file is one OutputError line) and, unless ``size_check`` is False, the run's
    estimated memory must fit this machine (porous_eos.limits, one SizeError line).

    The work folder is locked while the build runs (a second build with the same ``out`` is
    refused); SIGINT or SIGTERM stop it at the simulation's next checkpoint with
    :class:`~porous_eos.errors.Interrupted` (porous_eos.simulate.interrupt); a simulation that
    fails raises SimulationError and no EOS file is written. ``scheduler``: a Dask scheduler
    address whose workers run the unloading branches after the loading (simulate/cluster.py).
    ``estimate_error``: first build the same packing on a coarser mesh (h times
    :data:`ESTIMATE_ERROR_RATIO`, in the work folder, resumable) and store the tables'
    discretization error from the two (porous_eos.discretization)."""
    from .simulate import interrupt
    from .simulate.workfolder import holds_work, locked

    out = Path(out)
    if out.suffix not in (".h5", ".hdf5"):
        raise UserError(f"--out: {str(out)!r} must end in .h5 or .hdf5 (an HDF5 EOS file)")
    work = work_folder(out)
    from .io import prepare_output
    prepare_output(out, work)
    if size_check:
        from .limits import check_run_size
        check_run_size(cfg, what="build")
    with interrupt.catch_signals(), locked(work, out):
        if not resume and holds_work(work):
            raise UserError(f"{work}: an earlier run of {out.name} left its work folder; "
                            "continue it with --resume, or delete the folder to start again")
        interrupt.stage("starting the build")
        try:
            coarse = _coarse_tables(cfg, work, resume=resume, progress=progress, log=log,
                                    scheduler=scheduler) if estimate_error else None
            return _build(cfg, out, work, resume=resume, progress=progress,
                          keep_work=keep_work, snapshot_dir=snapshot_dir, log=log,
                          scheduler=scheduler, coarse=coarse)
        except Interrupted as exc:
            raise Interrupted(exc.signum, exc.where, str(work)) from None


#: ``build --estimate-error`` builds the coarser mesh at h times this (L/n -> L/round(n/1.5)):
#: about a fifth of the build's cost, and a ratio at which the two differ well above the fit
ESTIMATE_ERROR_RATIO = 1.5


def coarse_elements_per_box(n: int) -> int:
    return max(4, int(round(n / ESTIMATE_ERROR_RATIO)))


def _coarse_tables(cfg, work: Path, *, resume: bool, progress: bool, log, scheduler):
    """(elements_per_box, EosTables) of the coarser build of ``build --estimate-error``: built
    in the work folder (``coarse_<n>.h5``, kept with it, reused on --resume)."""
    from .errors import MeshError
    from .table import read_eos_file

    n = coarse_elements_per_box(cfg.mesh.elements_per_box)
    path = work / f"coarse_{n}.h5"
    if resume and path.exists():
        log(f"estimate-error: reusing the coarser build {path}")
        return n, read_eos_file(path).tables
    log(f"estimate-error: building the same packing at h = L/{n} first (the coarser mesh "
        f"of the error estimate)")
    coarse_cfg = cfg.replace({"mesh": {"elements_per_box": n}})
    try:
        result = build(coarse_cfg, path, resume=resume, progress=progress, log=log,
                       size_check=False, scheduler=scheduler)
    except MeshError as exc:
        raise MeshError(f"build --estimate-error: the coarser mesh L/{n} cannot be made "
                        f"({exc}); use a finer mesh.elements_per_box or leave the estimate "
                        "out") from None
    return n, result.tables


def _build(cfg, out: Path, work: Path, *, resume: bool, progress: bool, keep_work: bool,
           snapshot_dir, log, scheduler=None, coarse=None) -> BuildResult:
    from .fit import fit_branches
    from .kernel_cache import compile_notice
    from .meshing import mesh_packing
    from .packing import pack
    from .packing.model import Packing
    from .simulate import interrupt, run_protocol
    from .table import write_eos_file

    timings = {}
    notice = compile_notice()   # the first run after an install compiles for a minute or more
    if notice:
        log(notice)

    t0 = time.perf_counter()
    interrupt.stage("packing")
    packing_file = work / "packing.h5"
    if resume and packing_file.exists():
        packing = Packing.load(packing_file)
        log(f"pack: reusing {packing_file}")
    else:
        packing = pack(cfg.packing, progress=progress)
        packing.save(packing_file)
    timings["pack_s"] = time.perf_counter() - t0
    log(f"pack: {packing.n} grains, porosity {packing.porosity:.4f}, initial density "
        f"{packing.initial_density(cfg.material.density):.1f} kg/m^3 ({timings['pack_s']:.1f} s)")

    t0 = time.perf_counter()
    interrupt.stage("meshing")
    mesh = mesh_packing(packing, cfg.mesh, progress=progress)
    timings["mesh_s"] = time.perf_counter() - t0
    log(f"mesh: {mesh.n_tets} tets, {mesh.n_nodes} nodes, {mesh.n_bodies} bodies "
        f"({timings['mesh_s']:.1f} s)")

    t0 = time.perf_counter()
    branches = run_protocol(mesh, cfg, work / "simulation", resume=resume, progress=progress,
                            snapshot_dir=snapshot_dir, log=log, scheduler=scheduler)
    timings["simulate_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    interrupt.stage("fitting (the simulation is done: --resume only fits again)")
    _refuse_broken(branches, cfg)
    tables = fit_branches(branches, cfg.fit)
    for _, reason in tables.sound_speed_skipped:
        log(f"warning: {reason}; the branch is left out of c(ρmax)")
    if branches.triaxial:
        tables = _with_strength(tables, branches.triaxial, cfg, log)
    if coarse is not None:
        tables = _with_error_estimate(tables, coarse, cfg, packing.box_length, log)
    timings["fit_s"] = time.perf_counter() - t0

    energy_error = max([branches.loading.energy_balance_error()] +
                       [b.energy_balance_error() for b in branches.unloading])
    # quasi-static unloading: holds that ran out of time before the pressure settled
    unsettled = sum(int(b.attrs.get("unsettled_holds", 0)) for b in branches.unloading)
    if unsettled:
        log(f"warning: {unsettled} unloading holds did not settle within "
            f"simulation.unloading.hold_crossings = {cfg.simulation.unloading.hold_crossings:g}; "
            "their branch points are not equilibrium states")
    quality = {"energy_balance_error": Quantity(energy_error, "1"),
               "added_mass_fraction": Quantity(
                   branches.loading.attrs.get("added_mass_fraction", 0.0), "1"),
               "unloading_unsettled_holds": Quantity(unsettled, "1")}
    for name, seconds in timings.items():
        quality[f"wall_time_{name}"] = Quantity(seconds, "s")
    quality["peak_memory_bytes"] = Quantity(peak_memory_bytes(), "B")
    if branches.triaxial:
        quality.update(_triaxial_quality(branches.triaxial, log))
    fit_errors = {k: q.value for k, q in tables.quality.items()
                  if k != "energy_balance_error" and not k.startswith("discretization_")}
    tables = dataclasses.replace(tables, quality={**tables.quality, **quality})
    # a signal now lets the file and the clean-up finish: the build is done
    with interrupt.deferred():
        write_eos_file(out, config=cfg, packing=packing, mesh_summary=mesh, branches=branches,
                       tables=tables)
        if not keep_work:
            shutil.rmtree(work, ignore_errors=True)
    summary = {
        "initial_density_kg_m3": packing.initial_density(cfg.material.density),
        "porosity": packing.porosity,
        "pressure_at_full_closure_Pa": float(tables.loading_pressure_at(cfg.material.density)),
        "energy_balance_error": energy_error,
        "added_mass_fraction": quality["added_mass_fraction"].value,
        "fit_errors": fit_errors,
        "wall_time_s": sum(timings.values()),
        "peak_memory_bytes": quality["peak_memory_bytes"].value,
        **timings,
    }
    return BuildResult(out, packing, mesh, branches, tables, summary)


def _with_error_estimate(tables, coarse, cfg, box_length: float, log):
    from .discretization import discretization, with_discretization_error

    n_coarse, coarse_tables = coarse
    result = discretization({cfg.mesh.elements_per_box: tables, n_coarse: coarse_tables},
                            box_length)
    tables = with_discretization_error(tables, result)
    q = tables.quality
    log(f"estimate-error: L/{cfg.mesh.elements_per_box} against L/{n_coarse} (order 1 "
        f"assumed, Fs 3): error band up to "
        f"{q['discretization_loading_largest_relative_error'].value:.0%} of the loading "
        f"pressure and {q['discretization_sound_speed_largest_relative_error'].value:.0%} of "
        f"c(rho_max) (/table/*/discretization_error)")
    return tables


def _with_strength(tables, tests, cfg, log):
    """The tables with the strength the triaxial tests give (porous_eos.strength), and its
    summary line."""
    from .strength import fit_strength

    st = fit_strength(tests, tables, cfg.simulation.strength.max_axial_strain)
    log(f"strength: {len(tests)} triaxial tests, Y {st.test_failure_deviator.min() / 1e6:.3g}-"
        f"{st.test_failure_deviator.max() / 1e6:.3g} MPa at P "
        f"{st.test_failure_pressure.min() / 1e6:.3g}-"
        f"{st.test_failure_pressure.max() / 1e6:.3g} MPa (secant friction angles "
        f"{st.test_friction_angle.max():.0f}-{st.test_friction_angle.min():.0f} deg), G "
        f"{st.shear_modulus.min() / 1e9:.3g}-{st.shear_modulus.max() / 1e9:.3g} GPa")
    return dataclasses.replace(tables, strength=st)


def _triaxial_quality(tests, log) -> dict:
    """/quality's figures of the triaxial tests; a warning when a hold did not settle."""
    unsettled = sum(int(t.attrs.get("unsettled_holds", 0)) for t in tests)
    if unsettled:
        log(f"warning: {unsettled} triaxial-test holds did not settle within "
            "simulation.unloading.hold_crossings; their probe or confinement is not an "
            "equilibrium state")
    return {"triaxial_tests": Quantity(len(tests), "1"),
            "triaxial_unsettled_holds": Quantity(unsettled, "1"),
            "triaxial_servo_error_max": Quantity(
                max(t.attrs["servo_error_max"] for t in tests), "1"),
            "triaxial_probe_closure_max": Quantity(max(t.probe["closure"] for t in tests), "1"),
            "triaxial_energy_balance_error_max": Quantity(
                max(t.attrs["energy_balance_error"] for t in tests), "1")}


def _refuse_broken(branches, cfg) -> None:
    """No table from a broken state: every branch finite, its energy balance within
    fem.max_energy_error (the solver stops a run past it; this guards what reached here)."""
    import numpy as np

    named = [("the loading run", branches.loading)] + [
        (f"unloading {k + 1}", b) for k, b in enumerate(branches.unloading)]
    for name, b in named:
        if not (np.all(np.isfinite(b.density)) and np.all(np.isfinite(b.pressure))):
            raise SimulationError(f"{name}: the branch holds NaN or infinite values; no EOS "
                                  "file is written")
        error = b.energy_balance_error()
        if error > cfg.fem.max_energy_error:
            raise SimulationError(f"{name}: energy balance error {error:.3g} past "
                                  f"fem.max_energy_error = {cfg.fem.max_energy_error:g}; no EOS "
                                  "file is written")


def peak_memory_bytes() -> int:
    """The largest resident memory of this process or of any worker it waited for (bytes)."""
    import resource

    # ru_maxrss is in KiB on Linux
    return 1024 * max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                      resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
