"""Many simulations at once (porous_eos.studies): the ``study`` group and ``calibrate``."""

from __future__ import annotations

import shlex
import sys
import time
from pathlib import Path

import click

from ..errors import UserError
from .common import UserErrorGroup, prune
from .config import config_options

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
    from ..studies.execute import ExecutionSettings
    from ..studies.inputs import resolve_study_config

    cfg, section = resolve_study_config(
        preset, config_file, prune(dict(overrides, packing=dict(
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


@click.group("study", cls=UserErrorGroup)
def study_group():
    """Studies of many simulations, in parallel (local pool or Dask cluster): realizations,
    size, rate, porosity, mesh. Each writes an HDF5 file and a PNG."""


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
    from ..studies.execute import TaskRunner
    from ..studies.inputs import check_out
    from ..studies.realizations import run_realizations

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
    from ..studies.comparisons import COMPARISONS, run_comparison
    from ..studies.execute import TaskRunner
    from ..studies.inputs import check_out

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
    from ..studies.comparisons import size_cases
    from ..studies.inputs import parse_list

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
    from ..studies.comparisons import rate_cases
    from ..studies.inputs import parse_list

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
    from ..studies.comparisons import porosity_cases
    from ..studies.inputs import parse_list

    values = parse_list(phi0, "--phi0", "initial porosities", low=0.0, high=1.0)
    _comparison("porosity", lambda cfg: porosity_cases(values, cfg), preset, config_file, seed,
                _model_overrides(elements_per_box, grains),
                (workers, scheduler, cache_dir, no_cache, progress), out)


@study_group.command("mesh", short_help="Mesh convergence: Richardson error of the tables.")
@config_options
@execution_options
@click.option("--elements-per-box", "sizes", default="12,16,24", show_default=True,
              help="Mesh sizes h = L/N, comma-separated (three or more give the observed "
                   "order).")
@click.option("--grains", default=None, metavar="N", help="Grains (packing.grains).")
@click.option("--out", type=click.Path(dir_okay=False), default="mesh.h5", show_default=True,
              help="The finest mesh's EOS file with /table/*/discretization_error (.h5); the "
                   "figure beside it (.png).")
@click.option("--converged", type=click.Path(dir_okay=False), default=None,
              help="Also write the tables with the loading extrapolated to h -> 0 to this "
                   "EOS file (.h5), where the sizes are in the asymptotic range (three or "
                   "more sizes; c and the unloading stay the finest mesh's).")
def mesh_cmd(preset, config_file, seed, workers, scheduler, cache_dir, no_cache, progress,
             sizes, grains, out, converged):
    """Mesh convergence: the same packing built at each mesh size; the finest tables with
    their discretization error (Richardson extrapolation with the observed order)."""
    from ..studies.execute import TaskRunner
    from ..studies.inputs import check_out, parse_list
    from ..studies.mesh_convergence import check_sizes, run_mesh_study

    t0 = time.perf_counter()
    values = parse_list(sizes, "--elements-per-box", "integers >= 4", integer=True, low=3)
    check_sizes(values)
    out = check_out(out, "EOS file")
    if converged is not None:
        converged = check_out(converged, "EOS file", option="--converged")
        if Path(converged).resolve() == Path(out).resolve():
            raise UserError(f"--converged: {converged} is the --out file; give it another name")
    cfg, settings = _study_setup(preset, config_file, seed, _model_overrides(None, grains),
                                 workers, scheduler, cache_dir, no_cache, progress)
    with TaskRunner(settings, log=click.echo) as runner:
        report = run_mesh_study(cfg, values, runner, out, log=click.echo, converged=converged)
    _report(report, t0)


@click.command("calibrate", short_help="Fit material parameters to a measured loading curve (paper Fig 5).")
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

    from ..studies.calibrate import (Calibration, parse_bounds, parse_params, plot_fit,
                                    write_material_file)
    from ..studies.execute import TaskRunner
    from ..studies.measured import measured_curve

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
    # the arguments the CLI group recorded (sys.argv is another program's under CliRunner)
    argv = click.get_current_context().meta.get("porous_eos.argv", [])
    write_material_file(out, cfg, result, command=shlex.join(["porous-eos", *argv]))
    figure = plot_fit(out.with_suffix(".png"), result)
    failed = [e for e in result.evaluations if e.failed]
    click.echo("calibrated: " + ", ".join(f"{n} = {v:.4g} Pa" for n, v in
                                          result.best.params.items())
               + f"; objective {result.best.objective:.4g} (start {result.start.objective:.4g}); "
               f"{len(result.evaluations)} simulations ({len(failed)} failed), "
               f"{time.perf_counter() - t0:.1f} s -> {out}, {figure}")

