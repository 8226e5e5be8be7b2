"""Command line: a thin click layer over the Python API. No logic of its own lives here.

A user's mistake (a :class:`~porous_eos.errors.UserError`) prints one line and exits with 2.
"""

from __future__ import annotations

import sys
import time

import click

from . import __version__
from .config import DEFAULT_PRESET, PRESETS, load_config
from .errors import UserError


class _Group(click.Group):
    """Turns a UserError raised anywhere below into one ``Error: ...`` line, exit code 2."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except UserError as exc:
            err = click.ClickException(str(exc))
            err.exit_code = 2
            raise err from None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="porous-eos")
def cli():
    """Compaction equations of state of granular soils, computed from the grain scale.

    pack -> mesh -> simulate -> fit -> export; `porous-eos build` runs the whole pipeline.
    """


def config_options(f):
    """--preset / --config / --seed, shared by every command that resolves a config."""
    f = click.option("--seed", type=int, default=None,
                     help="Random seed (overrides packing.seed).")(f)
    f = click.option("--config", "config_file", type=click.Path(dir_okay=False), default=None,
                     help="YAML file overriding the preset.")(f)
    f = click.option("--preset", type=click.Choice(PRESETS), default=DEFAULT_PRESET,
                     show_default=True, help="Preset the config starts from.")(f)
    return f


def resolve(preset, config_file, overrides):
    """Config from preset <- file <- the CLI options that were given (None = not given)."""
    return load_config(preset, config_file, _prune(overrides))


def _prune(d: dict) -> dict:
    out = {}
    for key, value in d.items():
        if isinstance(value, dict):
            value = _prune(value)
            if value:
                out[key] = value
        elif value is not None:
            out[key] = value
    return out


@cli.command("config")
@config_options
def config_cmd(preset, config_file, seed):
    """Print the resolved configuration as YAML (SI units)."""
    cfg = resolve(preset, config_file, {"packing": {"seed": seed}})
    click.echo(cfg.to_yaml(), nl=False)


@cli.command("pack")
@config_options
@click.option("--grains", type=int, default=None, help="Number of spheres (packing.grains).")
@click.option("--grading", type=click.Choice(["equal", "lognormal", "sieve"]), default=None,
              help="Grain grading (packing.grading.kind).")
@click.option("--d50", type=float, default=None, help="Median grain diameter in m.")
@click.option("--target-fraction", type=float, default=None,
              help="Packing fraction to reach; above jamming, grains are inserted.")
@click.option("--from", "from_csv", type=click.Path(dir_okay=False), default=None,
              help="Read spheres from a CSV (x_m,y_m,z_m,radius_m) instead of packing.")
@click.option("--box-length", type=float, default=None,
              help="Periodic box length in m for --from (else read from the CSV).")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="Output .h5 file.")
@click.option("--progress/--no-progress", default=True, show_default=True)
def pack_cmd(preset, config_file, seed, grains, grading, d50, target_fraction, from_csv,
             box_length, out, progress):
    """Stage 1: random periodic sphere packing -> OUT (HDF5 /packing group)."""
    from .packing import pack
    from .packing.model import Packing

    cfg = resolve(preset, config_file, {"packing": {
        "seed": seed, "grains": grains, "target_fraction": target_fraction,
        "grading": {"kind": grading, "d50": d50}}})
    t0 = time.perf_counter()
    if from_csv:
        packing = Packing.from_csv(from_csv, box_length)
    else:
        packing = pack(cfg.packing, progress=progress)
    packing.save(out)
    s = packing.summary(cfg.material.density)
    click.echo(
        f"{s['grains']} grains in a {s['box_length_m'] * 1e3:.4g} mm box: "
        f"packing fraction {s['packing_fraction']:.4f}, porosity {s['porosity']:.4f}, "
        f"initial density {s['initial_density_kg_m3']:.1f} kg/m^3 ({cfg.material.name} "
        f"{cfg.material.density:g} kg/m^3), coordination {s['mean_coordination']:.2f} "
        f"({s['rattlers']} rattlers), {time.perf_counter() - t0:.2f} s -> {out}")


# --- mesh command ---------------------------------------------------------------------------

@cli.command("mesh")
@config_options
@click.argument("packing_file", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="Output mesh: .vtu or .xdmf (ParaView), .h5 (the /mesh group).")
@click.option("--elements-per-box", type=int, default=None,
              help="Box length over element size, n = L/h (mesh.elements_per_box).")
@click.option("--processes", type=int, default=None,
              help="Worker processes meshing grains in parallel (mesh.processes).")
@click.option("--progress/--no-progress", default=True, show_default=True)
def mesh_cmd(preset, config_file, seed, packing_file, out, elements_per_box, processes,
             progress):
    """Stage 2: each grain of PACKING_FILE (an HDF5 file with /packing) a tet body -> OUT."""
    from .meshing import mesh_packing, quality_summary, write_mesh
    from .meshing.export import check_suffix
    from .packing.model import Packing

    cfg = resolve(preset, config_file, {"packing": {"seed": seed}, "mesh": {
        "elements_per_box": elements_per_box, "processes": processes}})
    check_suffix(out)
    t0 = time.perf_counter()
    packing = Packing.load(packing_file)
    mesh = mesh_packing(packing, cfg.mesh, progress=progress)
    write_mesh(mesh, out)
    click.echo(f"{quality_summary(mesh.quality)}; {time.perf_counter() - t0:.1f} s -> {out}")


# --- simulate command -----------------------------------------------------------------------

def _float_list(text):
    """'1800,2000, 2400' -> [1800.0, 2000.0, 2400.0] (None when the option is not given)."""
    if text is None:
        return None
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"--rho-max: {text!r} must be comma-separated densities in kg/m^3") \
            from None


def simulation_options(f):
    f = click.option("--rho-max", default=None,
                     help="Peak densities to unload from, kg/m^3, comma-separated.")(f)
    f = click.option("--mode", type=click.Choice(["triaxial", "uniaxial"]), default=None,
                     help="Wall programme (simulation.mode).")(f)
    f = click.option("--strain-rate", type=float, default=None,
                     help="Loading strain rate in 1/s (simulation.strain_rate).")(f)
    f = click.option("--resume", is_flag=True,
                     help="Continue an interrupted run from its work folder.")(f)
    return f


def _simulation_overrides(mode, strain_rate, rho_max):
    return {"mode": mode, "strain_rate": strain_rate, "rho_max": _float_list(rho_max)}


@cli.command("simulate")
@click.argument("packing_file", type=click.Path(dir_okay=False))
@config_options
@simulation_options
@click.option("--elements-per-box", type=int, default=None, help="Mesh size h = L/N.")
@click.option("--snapshots", default=None, help="Densities (kg/m^3) of VTU snapshots.")
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="Output .h5 with /loading and /unloading/<k>.")
@click.option("--progress/--no-progress", default=True, show_default=True)
def simulate_cmd(packing_file, preset, config_file, seed, resume, strain_rate, mode, rho_max,
                 elements_per_box, snapshots, out, progress):
    """Stage 3: mesh PACKING_FILE and run loading + unloadings -> OUT (branches)."""
    from pathlib import Path

    from .meshing import mesh_packing
    from .packing.model import Packing
    from .simulate import run_protocol

    cfg = resolve(preset, config_file, {
        "packing": {"seed": seed}, "mesh": {"elements_per_box": elements_per_box},
        "simulation": dict(_simulation_overrides(mode, strain_rate, rho_max),
                           snapshots=_float_list(snapshots))})
    out = Path(out)
    packing = Packing.load(packing_file)
    mesh = mesh_packing(packing, cfg.mesh, progress=progress)
    t0 = time.perf_counter()
    branches = run_protocol(mesh, cfg, out.with_name(out.name + ".work"), resume=resume,
                            progress=progress, snapshot_dir=out.parent, log=click.echo)
    branches.save(out)
    click.echo(f"loading: {len(branches.loading)} rows to {branches.loading.density[-1]:.1f} "
               f"kg/m^3, {len(branches.unloading)} unloadings, energy-balance error "
               f"{branches.loading.energy_balance_error():.2%}, "
               f"{time.perf_counter() - t0:.1f} s -> {out}")


@cli.command("build")
@config_options
@simulation_options
@click.option("--grains", type=int, default=None, help="Number of grains (packing.grains).")
@click.option("--elements-per-box", type=int, default=None, help="Mesh size h = L/N.")
@click.option("--keep-work", is_flag=True, help="Keep the work folder (checkpoints) at the end.")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="EOS file (.h5).")
@click.option("--progress/--no-progress", default=True, show_default=True)
def build_cmd(preset, config_file, seed, resume, strain_rate, mode, rho_max, grains,
              elements_per_box, keep_work, out, progress):
    """pack -> mesh -> simulate -> fit: one EOS file OUT, ready for `porous-eos export`."""
    from .pipeline import build

    cfg = resolve(preset, config_file, {
        "packing": {"seed": seed, "grains": grains},
        "mesh": {"elements_per_box": elements_per_box},
        "simulation": _simulation_overrides(mode, strain_rate, rho_max)})
    result = build(cfg, out, resume=resume, progress=progress, keep_work=keep_work,
                   log=click.echo)
    s = result.summary
    click.echo(
        f"initial density {s['initial_density_kg_m3']:.1f} kg/m^3 (porosity {s['porosity']:.4f}); "
        f"pressure at full closure ({cfg.material.density:g} kg/m^3) "
        f"{s['pressure_at_full_closure_Pa'] / 1e6:.1f} MPa; energy-balance error "
        f"{s['energy_balance_error']:.2%}; wall time {s['wall_time_s']:.1f} s -> {result.path}")
    for name, value in s["fit_errors"].items():
        shown = value[0] if isinstance(value, tuple) else value
        click.echo(f"  fit {name}: {shown:.4g}")


# --- build / export / plot commands ---------------------------------------------------------


@cli.command("export")
@click.argument("eos_file", required=False, type=click.Path(dir_okay=False))
@click.option("--format", "fmt", default=None, help="Output format (see --list).")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Output file (default: EOS_FILE with the format's suffix).")
@click.option("--units", default=None, help="Unit system (default: the format's first).")
@click.option("--list", "list_formats", is_flag=True, help="List the formats and exit.")
def export_cmd(eos_file, fmt, out, units, list_formats):
    """Stage 5: EOS file -> hydrocode input (AUTODYN, LS-DYNA, CSV, HDF5)."""
    from pathlib import Path

    import exporters

    from .table import read_eos_file

    if list_formats:
        for name, exp in sorted(exporters.available().items()):
            click.echo(f"{name:10s} {exp.description}; units: {', '.join(exp.unit_systems)}")
        for name, why in sorted(exporters.broken().items()):
            click.echo(f"{name:10s} (not usable) {why}")
        return
    if eos_file is None or fmt is None:
        raise UserError("export: give EOS_FILE and --format NAME (or --list)")
    exporter = exporters.get_exporter(fmt)
    eos = read_eos_file(eos_file)
    target = Path(out) if out else Path(eos_file).with_suffix(exporter.suffix)
    path = exporters.export(eos.tables, fmt, target, units,
                            {"source": Path(eos_file).name, "created": eos.created})
    used = units or exporter.unit_systems[0]
    click.echo(f"{fmt} ({used}): {len(eos.tables.loading_knot_density)} compaction points, "
               f"{len(eos.tables.c_knot_density)} sound-speed points -> {path}")


@cli.command("plot")
@click.argument("eos_file", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="figs",
              show_default=True, help="Folder for the PNG files.")
def plot_cmd(eos_file, out_dir):
    """Figures of an EOS file: loading/unloading (Fig. 7), c(rho_max) (Fig. 8), energies."""
    from .plots import plot_eos_file

    for path in plot_eos_file(eos_file, out_dir):
        click.echo(str(path))


@cli.command("validate")
@click.argument("eos_file", type=click.Path(dir_okay=False))
@click.option("--against", type=click.Choice(["sjobo"]), default="sjobo", show_default=True,
              help="Measured soil data to compare with.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="report",
              show_default=True, help="Folder for the PNGs and metrics.json.")
def validate_cmd(eos_file, against, out_dir):
    """Compare an EOS file with SJOBO sand: loading (Fig. 5), c (Fig. 8), unloading (Fig. 7)."""
    from pathlib import Path

    from validation.sjobo import model_from_eos_file, write_report

    metrics = write_report(model_from_eos_file(eos_file), Path(out_dir))
    rms = metrics["loading_rms_rel_error"]
    c_err = [v for v in metrics["sound_speed_rel_error"].values() if v is not None]
    click.echo(f"{against}: loading RMS relative error {_pct(rms)} over "
               f"{metrics['loading_rms_range_kg_m3'][0]:g}-{metrics['loading_rms_range_kg_m3'][1]:g}"
               f" kg/m^3 (density relative to solid); sound speed relative errors "
               f"{', '.join(_pct(v) for v in c_err) or 'none in the model range'} -> {out_dir}")


def _pct(value):
    return "n/a (outside the model range)" if value is None else f"{value:+.1%}"


# --- studies and calibration (porous_eos.studies) ---------------------------------------------

#: exit code of a study that wrote what finished but misses some of its simulations
EXIT_INCOMPLETE = 3


def execution_options(f):
    """--workers / --scheduler / --cache / --no-cache / --progress, shared by every study."""
    f = click.option("--progress/--no-progress", default=True, show_default=True)(f)
    f = click.option("--no-cache", is_flag=True, help="Neither read nor write the result cache.")(f)
    f = click.option("--cache", "cache_dir", default=None, metavar="DIR",
                     help="Result cache folder (studies.cache; default "
                          "~/.cache/porous-eos/studies): a rerun reuses finished simulations.")(f)
    f = click.option("--scheduler", default=None, metavar="ADDRESS",
                     help="Run on a Dask cluster, e.g. tcp://host:8786 (studies.scheduler).")(f)
    f = click.option("--workers", default=None, metavar="N",
                     help="Local worker processes (studies.workers; default: the machine's "
                          "cores).")(f)
    return f


def _study_setup(preset, config_file, seed, overrides, workers, scheduler, cache_dir, no_cache,
                 progress, study_defaults=None):
    from .studies.execute import ExecutionSettings
    from .studies.inputs import resolve_study_config

    cfg, section = resolve_study_config(
        preset, config_file, _prune(dict(overrides, packing=dict(
            overrides.get("packing", {}), seed=seed))), study_defaults)
    settings = ExecutionSettings.resolve(workers, scheduler, cache_dir, no_cache, progress,
                                         section)
    return cfg, settings


def _int_option(value, option, low=1):
    try:
        number = int(str(value).strip())
    except ValueError:
        raise UserError(f"{option}: {value!r} must be an integer >= {low}") from None
    if number < low:
        raise UserError(f"{option}: {number} must be an integer >= {low}")
    return number


def _report(report, t0):
    """Print a study's lines; a study that misses simulations exits with EXIT_INCOMPLETE."""
    for line in report.lines:
        if line.startswith("missing: "):
            click.echo(line, err=True)
        else:
            click.echo(line)
    written = ", ".join(str(p) for p in (report.path, report.figure) if p)
    o = report.outcome
    click.echo(f"{o.computed} simulations run, {o.cached} from the cache, "
               f"{time.perf_counter() - t0:.1f} s" + (f" -> {written}" if written else ""))
    if not report.complete:
        click.echo(f"incomplete: {len(o.failures)} missing (see the lines above); a rerun "
                   "reuses what finished", err=True)
        sys.exit(EXIT_INCOMPLETE)


@cli.group("study", cls=_Group)
def study_group():
    """Studies of many simulations, in parallel (local pool or Dask cluster): realizations,
    size, rate, porosity. Each writes an HDF5 file and a PNG."""


def _model_options(f):
    f = click.option("--elements-per-box", default=None, metavar="N",
                     help="Mesh size h = L/N (mesh.elements_per_box).")(f)
    return f


def _model_overrides(elements_per_box, grains=None):
    return {"packing": {"grains": None if grains is None else _int_option(grains, "--grains", 2)},
            "mesh": {"elements_per_box": None if elements_per_box is None else
                     _int_option(elements_per_box, "--elements-per-box", 4)}}


@study_group.command("realizations", short_help="Mean EOS of n packings with its band and spread (paper Fig 6).")
@config_options
@execution_options
@_model_options
@click.option("--n", "count", default="9", show_default=True,
              help="Realizations: seeds seed .. seed+n-1.")
@click.option("--grains", default=None, metavar="N", help="Grains (packing.grains).")
@click.option("--out", type=click.Path(dir_okay=False), default="realizations.h5",
              show_default=True, help="The mean EOS file (.h5); the figure beside it (.png).")
def realizations_cmd(preset, config_file, seed, workers, scheduler, cache_dir, no_cache,
                     progress, elements_per_box, count, grains, out):
    """Mean EOS of n packings, its band and spread (/table/*/spread) (paper Fig. 6)."""
    from .studies.execute import TaskRunner
    from .studies.inputs import check_out
    from .studies.realizations import run_realizations

    t0 = time.perf_counter()
    n = _int_option(count, "--n", 2)
    out = check_out(out, "EOS file")
    cfg, settings = _study_setup(preset, config_file, seed,
                                 _model_overrides(elements_per_box, grains), workers, scheduler,
                                 cache_dir, no_cache, progress)
    with TaskRunner(settings, log=click.echo) as runner:
        report = run_realizations(cfg, n, runner, out, log=click.echo)
    _report(report, t0)


def _comparison(study_name, cases_of, preset, config_file, seed, overrides, execution, out):
    from .studies.comparisons import COMPARISONS, run_comparison
    from .studies.execute import TaskRunner
    from .studies.inputs import check_out

    t0 = time.perf_counter()
    study = COMPARISONS[study_name]
    out = check_out(out)
    cfg, settings = _study_setup(preset, config_file, seed, overrides, *execution,
                                 study_defaults=study.defaults)
    cases = cases_of(cfg)
    with TaskRunner(settings, log=click.echo) as runner:
        report = run_comparison(study, cfg, cases, runner, out, log=click.echo)
    _report(report, t0)


@study_group.command("size", short_help="Ensemble size (paper Fig 3): uniaxial, sigma_y 200 MPa.")
@config_options
@execution_options
@_model_options
@click.option("--grains", "grains_list", default="80,640", show_default=True,
              help="Ensemble sizes, comma-separated.")
@click.option("--out", type=click.Path(dir_okay=False), default="size.h5", show_default=True)
def size_cmd(preset, config_file, seed, workers, scheduler, cache_dir, no_cache, progress,
             elements_per_box, grains_list, out):
    """Ensemble size (paper Fig. 3): defaults uniaxial, sigma_y = 200 MPa, beta = 0."""
    from .studies.comparisons import size_cases
    from .studies.inputs import parse_list

    grains = parse_list(grains_list, "--grains", "grain numbers", integer=True, low=1)
    _comparison("size", lambda cfg: size_cases(grains), preset, config_file, seed,
                _model_overrides(elements_per_box),
                (workers, scheduler, cache_dir, no_cache, progress), out)


@study_group.command("rate", short_help="Strain-rate convergence (paper Fig 4).")
@config_options
@execution_options
@_model_options
@click.option("--rates", default="5e3,1e4,2e4", show_default=True,
              help="Loading strain rates in 1/s, comma-separated.")
@click.option("--grains", default=None, metavar="N", help="Grains (packing.grains).")
@click.option("--out", type=click.Path(dir_okay=False), default="rate.h5", show_default=True)
def rate_cmd(preset, config_file, seed, workers, scheduler, cache_dir, no_cache, progress,
             elements_per_box, rates, grains, out):
    """Strain-rate convergence (paper Fig. 4): one loading run per rate."""
    from .studies.comparisons import rate_cases
    from .studies.inputs import parse_list

    values = parse_list(rates, "--rates", "strain rates in 1/s", low=0.0)
    _comparison("rate", lambda cfg: rate_cases(values), preset, config_file, seed,
                _model_overrides(elements_per_box, grains),
                (workers, scheduler, cache_dir, no_cache, progress), out)


@study_group.command("porosity", short_help="Low against regular porosity (paper Fig 10).")
@config_options
@execution_options
@_model_options
@click.option("--phi0", default="0.30", show_default=True,
              help="Initial porosities, comma-separated: packing.target_fraction = 1 - phi0.")
@click.option("--grains", default=None, metavar="N", help="Grains (packing.grains).")
@click.option("--out", type=click.Path(dir_okay=False), default="porosity.h5",
              show_default=True)
def porosity_cmd(preset, config_file, seed, workers, scheduler, cache_dir, no_cache, progress,
                 elements_per_box, phi0, grains, out):
    """Low against regular porosity (paper Fig. 10): the configured sand and each phi0."""
    from .studies.comparisons import porosity_cases
    from .studies.inputs import parse_list

    values = parse_list(phi0, "--phi0", "initial porosities", low=0.0, high=1.0)
    _comparison("porosity", lambda cfg: porosity_cases(values, cfg), preset, config_file, seed,
                _model_overrides(elements_per_box, grains),
                (workers, scheduler, cache_dir, no_cache, progress), out)


@cli.command("calibrate", short_help="Fit material parameters to a measured loading curve (paper Fig 5).")
@config_options
@execution_options
@click.option("--against", default="sjobo", show_default=True,
              help="Measured loading curve: sjobo, or a CSV (density_kg_m3, pressure_Pa or "
                   "pressure_MPa; see README).")
@click.option("--params", default="yield_stress,hardening", show_default=True,
              help="Material parameters to fit, comma-separated.")
@click.option("--bounds", default=None, metavar="NAME=LO:HI,...",
              help="Search bounds in Pa (defaults: yield_stress 1e6:1e9, hardening 1e7:1e12).")
@click.option("--grid", default="5", show_default=True,
              help="Coarse grid points per parameter (log-spaced).")
@click.option("--coarse-grains", default="12", show_default=True,
              help="Grains of the coarse model.")
@click.option("--coarse-elements", default="10", show_default=True,
              help="Mesh of the coarse model, h = L/N.")
@click.option("--grains", default=None, metavar="N", help="Grains of the fine model.")
@click.option("--elements-per-box", default=None, metavar="N", help="Mesh of the fine model.")
@click.option("--out", type=click.Path(dir_okay=False), default="calib.yaml", show_default=True,
              help="The calibrated material (YAML for build --config); the figure beside it.")
def calibrate_cmd(preset, config_file, seed, workers, scheduler, cache_dir, no_cache, progress,
                  against, params, bounds, grid, coarse_grains, coarse_elements, grains,
                  elements_per_box, out):
    """Fit material parameters to a measured loading curve (paper Fig. 5), coarse to fine."""
    from pathlib import Path

    from .studies.calibrate import (Calibration, measured_curve, parse_bounds, parse_params,
                                    plot_fit, write_material_file)
    from .studies.execute import TaskRunner

    t0 = time.perf_counter()
    out = Path(out)
    if out.suffix not in (".yaml", ".yml"):
        raise UserError(f"--out: {str(out)!r} must end in .yaml or .yml (a config file)")
    names = parse_params(params)
    search_bounds = parse_bounds(bounds, names)
    grid_points = _int_option(grid, "--grid", 2)
    coarse = (_int_option(coarse_grains, "--coarse-grains", 2),
              _int_option(coarse_elements, "--coarse-elements", 4))
    cfg, settings = _study_setup(preset, config_file, seed,
                                 _model_overrides(elements_per_box, grains), workers, scheduler,
                                 cache_dir, no_cache, progress)
    target = measured_curve(against, cfg.material.density)
    with TaskRunner(settings, log=click.echo) as runner:
        result = Calibration(cfg, target, names, search_bounds, runner, grid=grid_points,
                             coarse_grains=coarse[0], coarse_elements=coarse[1],
                             log=click.echo).run()
    write_material_file(out, cfg, result)
    figure = plot_fit(out.with_suffix(".png"), result)
    failed = [e for e in result.evaluations if e.failed]
    click.echo("calibrated: " + ", ".join(f"{n} = {v:.4g} Pa" for n, v in
                                          result.best.params.items())
               + f"; objective {result.best.objective:.4g} (start {result.start.objective:.4g}); "
               f"{len(result.evaluations)} simulations ({len(failed)} failed), "
               f"{time.perf_counter() - t0:.1f} s -> {out}, {figure}")


def main(argv=None):
    try:
        cli.main(args=argv, prog_name="porous-eos", standalone_mode=True)
    except KeyboardInterrupt:  # pragma: no cover - interactive only
        click.echo("interrupted", err=True)
        sys.exit(130)


if __name__ == "__main__":  # pragma: no cover
    main()
