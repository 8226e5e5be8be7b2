"""The pipeline's stages one by one (pack, mesh, simulate) and all at once (build)."""

from __future__ import annotations

import time

import click

from ..errors import UserError
from .common import prune
from .config import config_options, resolve

_OUT_FOLDERS = "; missing folders are created"


def size_check_option(f):
    """--no-size-check: skip the estimate of the run's memory against this machine's."""
    return click.option(
        "--no-size-check", "no_size_check", is_flag=True,
        help="Run even when the estimated memory (grains, elements, porous_eos/limits.py) "
             "exceeds 90% of this machine's.")(f)


@click.command("pack")
@config_options
@click.option("--grains", type=int, default=None, help="Number of spheres (packing.grains).")
@click.option("--grading", type=click.Choice(["equal", "lognormal", "sieve"]), default=None,
              help="Grain grading (packing.grading.kind).")
@click.option("--d50", type=float, default=None, help="Median grain diameter in m.")
@click.option("--target-fraction", type=float, default=None,
              help="Packing fraction to reach; above jamming, grains are inserted.")
@click.option("--from", "from_csv", type=click.Path(), default=None,
              help="Read spheres from a CSV (x_m,y_m,z_m,radius_m) instead of packing.")
@click.option("--box-length", type=float, default=None,
              help="Periodic box length in m for --from (else read from the CSV).")
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="Output .h5 file" + _OUT_FOLDERS + ".")
@click.option("--progress/--no-progress", default=True, show_default=True)
@size_check_option
def pack_cmd(preset, config_file, seed, grains, grading, d50, target_fraction, from_csv,
             box_length, out, progress, no_size_check):
    """Stage 1: random periodic sphere packing -> OUT (HDF5 /packing group)."""
    from ..io import prepare_output
    from ..limits import check_run_size
    from ..packing import pack
    from ..packing.model import Packing

    cfg = resolve(preset, config_file, {"packing": {
        "seed": seed, "grains": grains, "target_fraction": target_fraction,
        "grading": {"kind": grading, "d50": d50}}})
    prepare_output(out)
    t0 = time.perf_counter()
    if from_csv:
        packing = Packing.from_csv(from_csv, box_length)
        if not no_size_check:
            check_run_size(cfg, packing, what="pack")
    else:
        if not no_size_check:
            check_run_size(cfg, what="pack")
        packing = pack(cfg.packing, progress=progress)
    packing.save(out)
    s = packing.summary(cfg.material.density)
    click.echo(
        f"{s['grains']} grains in a {s['box_length_m'] * 1e3:.4g} mm box: "
        f"packing fraction {s['packing_fraction']:.4f}, porosity {s['porosity']:.4f}, "
        f"initial density {s['initial_density_kg_m3']:.1f} kg/m^3 ({cfg.material.name} "
        f"{cfg.material.density:g} kg/m^3), coordination {s['mean_coordination']:.2f} "
        f"({s['rattlers']} rattlers), {time.perf_counter() - t0:.2f} s -> {out}")

@click.command("mesh")
@config_options
@click.argument("packing_file", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="Output mesh: .vtu or .xdmf (ParaView), .h5 (the /mesh group)" + _OUT_FOLDERS
              + ".")
@click.option("--elements-per-box", type=int, default=None,
              help="Box length over element size, n = L/h (mesh.elements_per_box).")
@click.option("--processes", type=int, default=None,
              help="Worker processes meshing grains in parallel (mesh.processes).")
@click.option("--progress/--no-progress", default=True, show_default=True)
@size_check_option
def mesh_cmd(preset, config_file, seed, packing_file, out, elements_per_box, processes,
             progress, no_size_check):
    """Stage 2: each grain of PACKING_FILE (an HDF5 file with /packing) a tet body -> OUT."""
    from ..io import prepare_output
    from ..limits import check_run_size
    from ..meshing import mesh_packing, quality_summary, write_mesh
    from ..meshing.export import check_suffix
    from ..packing.model import Packing

    cfg = resolve(preset, config_file, {"packing": {"seed": seed}, "mesh": {
        "elements_per_box": elements_per_box, "processes": processes}})
    check_suffix(out)
    prepare_output(out)
    t0 = time.perf_counter()
    packing = Packing.load(packing_file)
    if not no_size_check:
        check_run_size(cfg, packing, what="mesh")
    mesh = mesh_packing(packing, cfg.mesh, progress=progress)
    write_mesh(mesh, out)
    click.echo(f"{quality_summary(mesh.quality)}; {time.perf_counter() - t0:.1f} s -> {out}")


def _float_list(text, option="--rho-max"):
    """'1800,2000, 2400' -> [1800.0, 2000.0, 2400.0] (None when the option is not given)."""
    if text is None:
        return None
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"{option}: {text[:80]!r} must be comma-separated densities in "
                        "kg/m^3") from None


def simulation_options(f):
    f = click.option("--rho-max", default=None,
                     help="Peak densities to unload from, kg/m^3, comma-separated.")(f)
    f = click.option("--mode", type=click.Choice(["triaxial", "uniaxial"]), default=None,
                     help="Wall programme (simulation.mode).")(f)
    f = click.option("--strain-rate", type=float, default=None,
                     help="Loading strain rate in 1/s (simulation.strain_rate).")(f)
    f = click.option("--resume", is_flag=True,
                     help="Continue an interrupted run from its work folder.")(f)
    f = click.option("--strength", is_flag=True, default=None,
                     help="Also run a triaxial shear test at each rho_max: the granular "
                          "strength Y(P) and shear modulus G(rho) the exporters then use "
                          "(simulation.strength.enabled).")(f)
    return f


def _simulation_overrides(mode, strain_rate, rho_max, strength=None):
    return {"mode": mode, "strain_rate": strain_rate, "rho_max": _float_list(rho_max),
            "strength": {"enabled": True} if strength else {}}


@click.command("simulate")
@click.argument("packing_file", type=click.Path(dir_okay=False))
@config_options
@simulation_options
@click.option("--elements-per-box", type=int, default=None, help="Mesh size h = L/N.")
@click.option("--snapshots", default=None, help="Densities (kg/m^3) of VTU snapshots.")
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="Output .h5 with /loading and /unloading/<k>" + _OUT_FOLDERS + ".")
@click.option("--progress/--no-progress", default=True, show_default=True)
@size_check_option
def simulate_cmd(packing_file, preset, config_file, seed, resume, strength, strain_rate, mode,
                 rho_max, elements_per_box, snapshots, out, progress, no_size_check):
    """Stage 3: mesh PACKING_FILE and run loading + unloadings -> OUT (branches)."""
    from pathlib import Path

    from ..io import prepare_output
    from ..limits import check_run_size
    from ..meshing import mesh_packing
    from ..packing.model import Packing
    from ..simulate import run_protocol
    from ..simulate.workfolder import locked

    cfg = resolve(preset, config_file, {
        "packing": {"seed": seed}, "mesh": {"elements_per_box": elements_per_box},
        "simulation": dict(_simulation_overrides(mode, strain_rate, rho_max, strength),
                           snapshots=_float_list(snapshots, "--snapshots"))})
    out = Path(out)
    work = out.with_name(out.name + ".work")
    prepare_output(out, work)
    packing = Packing.load(packing_file)
    if not no_size_check:
        check_run_size(cfg, packing, what="simulate")
    mesh = mesh_packing(packing, cfg.mesh, progress=progress)
    t0 = time.perf_counter()
    with locked(work, out):   # a second run with this --out is refused, as for build
        branches = run_protocol(mesh, cfg, work, resume=resume,
                                progress=progress, snapshot_dir=out.parent, log=click.echo)
        branches.save(out)
    click.echo(f"loading: {len(branches.loading)} rows to {branches.loading.density[-1]:.1f} "
               f"kg/m^3, {len(branches.unloading)} unloadings, energy-balance error "
               f"{branches.loading.energy_balance_error():.2%}, "
               f"{time.perf_counter() - t0:.1f} s -> {out}")


@click.command("build")
@config_options
@simulation_options
@click.option("--grains", type=int, default=None, help="Number of grains (packing.grains).")
@click.option("--elements-per-box", type=int, default=None, help="Mesh size h = L/N.")
@click.option("--keep-work", is_flag=True, help="Keep the work folder (checkpoints) at the end.")
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="EOS file (.h5)" + _OUT_FOLDERS + "; the work folder is OUT.work beside it.")
@click.option("--progress/--no-progress", default=True, show_default=True)
@click.option("--scheduler", default=None,
              help="Dask scheduler (tcp://host:8786) whose workers run the unloading branches "
                   "after the loading; default: the config file's studies.scheduler, else "
                   "this machine.")
@click.option("--estimate-error", is_flag=True,
              help="Also build the same packing at h x 1.5 first (about +20 % time) and store "
                   "the tables' discretization error (/table/*/discretization_error); "
                   "`porous-eos study mesh` gives it from three or more sizes.")
@size_check_option
def build_cmd(preset, config_file, seed, resume, strength, strain_rate, mode, rho_max, grains,
              elements_per_box, keep_work, out, progress, scheduler, estimate_error,
              no_size_check):
    """pack -> mesh -> simulate -> fit: one EOS file OUT, ready for `porous-eos export`."""
    from ..pipeline import build
    from ..studies.execute import check_scheduler_address
    from ..studies.inputs import resolve_study_config

    cfg, studies = resolve_study_config(preset, config_file, prune({
        "packing": {"seed": seed, "grains": grains},
        "mesh": {"elements_per_box": elements_per_box},
        "simulation": _simulation_overrides(mode, strain_rate, rho_max, strength)}))
    if scheduler is not None:
        scheduler = check_scheduler_address(scheduler, "--scheduler")
    elif studies.get("scheduler"):
        scheduler = check_scheduler_address(studies["scheduler"], "studies.scheduler")
    result = build(cfg, out, resume=resume, progress=progress, keep_work=keep_work,
                   log=click.echo, size_check=not no_size_check, scheduler=scheduler,
                   estimate_error=estimate_error)
    s = result.summary
    click.echo(
        f"initial density {s['initial_density_kg_m3']:.1f} kg/m^3 (porosity {s['porosity']:.4f}); "
        f"pressure at full closure ({cfg.material.density:g} kg/m^3) "
        f"{s['pressure_at_full_closure_Pa'] / 1e6:.1f} MPa; energy-balance error "
        f"{s['energy_balance_error']:.2%}; wall time {s['wall_time_s']:.1f} s -> {result.path}")
    for name, value in s["fit_errors"].items():
        click.echo(f"  fit {name}: {value:.4g}")
