"""Studies: the local pool and a Dask cluster give the same numbers, failures are reported by
name while the rest is written, a rerun comes from the cache, calibration recovers parameters
the model itself was run with, bad options are one line.

Every simulation here is a TINY model (12 grains, h = L/8, loaded to 2000 kg/m^3 at 2e4 1/s: a
few seconds each); the material values the tests rely on are set explicitly.
"""

from __future__ import annotations

import dataclasses
import os

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from porous_eos import exporters
from porous_eos.exporters.units import SYSTEMS
from porous_eos.branches import synthetic_branches
from porous_eos.cli import EXIT_INCOMPLETE, cli
from porous_eos.config import load_config
from porous_eos.fit import fit_branches
from porous_eos.packing.model import Packing
from porous_eos.quantity import Quantity
from porous_eos.studies import execute
from porous_eos.studies.calibrate import TOP_MARGIN, Calibration, stage_config
from porous_eos.studies.comparisons import RATE, Case, monotone_curve, run_comparison
from porous_eos.studies.execute import ExecutionSettings, Task, TaskRunner
from porous_eos.studies.measured import MeasuredCurve, read_curve_csv
from porous_eos.studies.realizations import run_realizations
from porous_eos.studies.tasks import run_task
from porous_eos.table import read_eos_file, read_tables, write_eos_file

TRUE_YIELD_STRESS = 40.0e6   # Pa
TRUE_HARDENING = 400.0e6     # Pa

TINY = {
    "packing": {"grains": 12, "seed": 1},
    "mesh": {"elements_per_box": 8, "cache": False},
    "material": {"yield_stress": TRUE_YIELD_STRESS, "hardening": TRUE_HARDENING},
    "simulation": {"unloadings": 1, "target_density": 2000.0, "strain_rate": 2.0e4},
}


def tiny_config(**sections):
    from porous_eos.config import merge
    return load_config("draft", overrides=merge(TINY, sections))


def settings(workers, **kw):
    return ExecutionSettings(workers=workers, cache_dir=kw.pop("cache_dir", None),
                             progress=False, **kw)


# ---- the same numbers on the local pool and on a Dask cluster -------------------------------------

def test_a_dask_cluster_gives_the_same_realizations_as_the_local_pool(tmp_path):
    from dask.distributed import LocalCluster

    cfg = tiny_config()
    with TaskRunner(settings(2), log=lambda *a: None) as runner:
        pool = run_realizations(cfg, 2, runner, tmp_path / "pool.h5", log=lambda *a: None)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        with TaskRunner(settings(2, scheduler=cluster.scheduler_address),
                        log=lambda *a: None) as runner:
            assert "Dask cluster" in runner.description
            dask = run_realizations(cfg, 2, runner, tmp_path / "dask.h5", log=lambda *a: None)
    assert pool.complete and dask.complete
    assert pool.outcome.computed == dask.outcome.computed == 4   # 2 packings + 2 builds
    for name in ("realization/seed=1", "realization/seed=2"):
        a, b = pool.outcome.results[name], dask.outcome.results[name]
        for key in ("loading_density", "loading_pressure", "sound_speed_c", "surface_pressure"):
            np.testing.assert_array_equal(getattr(a["tables"], key), getattr(b["tables"], key),
                                          err_msg=key)
        np.testing.assert_array_equal(a["branches"].loading.pressure,
                                      b["branches"].loading.pressure)
    ta, tb = read_tables(pool.path), read_tables(dask.path)
    np.testing.assert_array_equal(ta.loading_pressure, tb.loading_pressure)
    for key in ("loading", "sound_speed", "unloading"):
        np.testing.assert_array_equal(ta.spread[key], tb.spread[key], err_msg=key)

    # the study's output is an EOS file like any other, with the spread in its tables
    eos = read_eos_file(pool.path)
    assert set(eos.tables.spread) == {"loading", "sound_speed", "unloading"}
    assert eos.quality["realizations"] == Quantity(2.0, "1")
    with h5py.File(pool.path, "r") as f:
        assert f["table/loading/spread"].attrs["units"] == "Pa"
        assert f["table/sound_speed/spread"].attrs["units"] == "m/s"
        assert len(f["study/realizations"]) == 2 and f["study"].attrs["complete"] == 1
        for seed_group in f["study/realizations"].values():
            for ds in seed_group.values():
                assert "units" in ds.attrs
    text = exporters.export(eos.tables, "autodyn", tmp_path / "mean.txt").read_text()
    assert "! realization spread (1 sigma, 2 realizations): compaction pressure" in text
    assert pool.figure.stat().st_size > 0


# ---- failures -------------------------------------------------------------------------------------

def test_a_task_that_raises_is_reported_by_name_and_the_study_writes_the_rest(tmp_path):
    cfg = tiny_config()
    cases = [Case("fine", 2.0e4, {"simulation": {"strain_rate": 2.0e4}}),
             Case("impossible", 2.0e4, {"simulation": {"target_density": 1000.0}})]
    with TaskRunner(settings(1), log=lambda *a: None) as runner:
        report = run_comparison(RATE, cfg, cases, runner, tmp_path / "rate.h5",
                                log=lambda *a: None)
    assert not report.complete
    assert list(report.outcome.failures) == ["rate/impossible"]
    (line,) = report.outcome.missing_lines()
    assert line.startswith("missing: rate/impossible: simulation.target_density: 1000 kg/m^3 "
                           "must exceed the initial density")
    with h5py.File(report.path, "r") as f:
        assert [g.attrs["label"] for g in f["cases"].values()] == ["fine"]
        assert f.attrs["complete"] == 0 and "rate/impossible" in f.attrs["missing"]
        assert f["cases/0/pressure"].attrs["units"] == "Pa"
    assert report.figure.exists()


def flaky(kind, config, parallel):
    """A worker function: seed 2 fails the first time (a marker file), seed 3 always, seed 4
    kills its worker process (after a pause, so that the others finish first)."""
    import time
    seed = config["packing"]["seed"]
    marker = os.path.join(config["mesh"]["cache_dir"], "seen")
    if seed == 2 and not os.path.exists(marker):
        open(marker, "w").close()
        raise RuntimeError("transient failure")
    if seed == 3:
        raise RuntimeError("always fails")
    if seed == 4:
        time.sleep(1.0)
        os._exit(1)
    return {"seed": seed}


def flaky_tasks(tmp_path, seeds):
    return [Task(f"t{s}", tiny_config(packing={"seed": s},
                                      mesh={"cache_dir": str(tmp_path)}).to_dict(), "loading")
            for s in seeds]


def test_a_failed_task_is_retried_once_then_reported_by_name(tmp_path):
    lines = []
    with TaskRunner(settings(1), log=lines.append, function=flaky) as runner:
        outcome = runner.run(flaky_tasks(tmp_path, (1, 2, 3)))
    assert outcome.results == {"t1": {"seed": 1}, "t2": {"seed": 2}}
    assert outcome.failures == {"t3": "failed twice: RuntimeError: always fails"}
    assert lines == ["tasks: 3 tasks, 0 from the cache, 3 to run on this process (1 worker)",
                     "t2: failed (RuntimeError: transient failure); trying once more",
                     "t3: failed (RuntimeError: always fails); trying once more"]


def test_a_study_that_loses_a_worker_process_finishes_with_the_rest(tmp_path):
    with TaskRunner(settings(2), log=lambda *a: None, function=flaky) as runner:
        outcome = runner.run(flaky_tasks(tmp_path, (1, 4)))
        assert outcome.results == {"t1": {"seed": 1}}
        assert outcome.failures["t4"].startswith("failed twice: TaskLost: its worker process "
                                                 "died")
        again = runner.run(flaky_tasks(tmp_path, (5,)))   # a new pool takes the next batch
    assert again.results == {"t5": {"seed": 5}}


# ---- cache ----------------------------------------------------------------------------------------

def test_a_rerun_takes_every_result_from_the_cache(tmp_path, monkeypatch):
    import porous_eos.simulate as simulate

    calls = []
    original = simulate.run_protocol

    def counted(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(simulate, "run_protocol", counted)
    cfg = tiny_config()
    cases = [Case("a", 2.0e4, {}), Case("b", 1.5e4, {"simulation": {"strain_rate": 1.5e4}})]
    runs = []
    for out in ("first.h5", "again.h5"):
        with TaskRunner(settings(1, cache_dir=tmp_path / "cache"), log=lambda *a: None) as r:
            runs.append(run_comparison(RATE, cfg, cases, r, tmp_path / out, log=lambda *a: None))
    assert len(calls) == 2                      # the rerun simulated nothing
    assert (runs[0].outcome.computed, runs[1].outcome.computed) == (2, 0)
    assert runs[1].outcome.cached == 2
    with h5py.File(tmp_path / "first.h5") as a, h5py.File(tmp_path / "again.h5") as b:
        np.testing.assert_array_equal(a["cases/1/pressure"][()], b["cases/1/pressure"][()])
    # a key that only says how a task runs does not invalidate the cache
    assert Task("x", cfg.to_dict(), "loading").key == Task(
        "x", cfg.replace({"mesh": {"processes": 7}}).to_dict(), "loading").key
    assert Task("x", cfg.to_dict(), "loading").key != Task(
        "x", cfg.replace({"material": {"yield_stress": 41e6}}).to_dict(), "loading").key


def test_a_cached_result_gives_back_the_models_it_holds(tmp_path):
    from porous_eos.studies.cache import ResultCache

    branches = synthetic_branches(points=200)
    tables = fit_branches(branches, load_config("draft").fit)
    packing = Packing(centers=[[0.1, 0.1, 0.1]], radii=[0.1], box_length=1.0, seed=3)
    cache = ResultCache(tmp_path)
    cache.put("k" * 64, "t", "build", {"branches": branches, "tables": tables, "packing": packing,
                                       "loading": branches.loading, "summary": {"seed": 3}})
    back = cache.get("k" * 64)
    assert back["summary"] == {"seed": 3} and back["packing"].seed == 3
    np.testing.assert_array_equal(back["packing"].centers, packing.centers)
    np.testing.assert_array_equal(back["loading"].pressure, branches.loading.pressure)
    for a, b in zip(back["branches"].unloading, branches.unloading):
        np.testing.assert_array_equal(a.density, b.density)
    for name in ("loading_pressure", "c_knot_c", "surface_pressure", "shape_f"):
        np.testing.assert_array_equal(getattr(back["tables"], name), getattr(tables, name))
    assert back["tables"].quality["loading_knot_max_error"] == \
        tables.quality["loading_knot_max_error"]


# ---- calibration ------------------------------------------------------------------------------

def test_calibration_recovers_the_parameters_the_model_was_run_with():
    """A synthetic target from the model itself at the same tiny resolution (its monotone
    loading curve at 6 densities); the search starts from other values, on a grid that does not
    hold the true point. Both parameters are identifiable on this curve: near the initial density
    the pressure follows sigma_y (d ln P / d ln sigma_y ~ 0.4, d ln P / d ln beta ~ 0.16 at
    1760 kg/m^3), near 2000 kg/m^3 beta (0.36 against 0.48).

    The FEM settings are pinned like the material: selective mass scaling (fem.mass_scaling) adds
    a scatter of about 1 % between the curves of nearby parameters at this resolution, which
    leaves beta recoverable only to about 10 % (measured with 0.5: sigma_y +2.6 %, beta -9.3 %;
    see the notes of issue 8); without it both come back within 3 %."""
    cfg = tiny_config(simulation={"unloadings": 0}, fem={"mass_scaling": 0.0})
    densities = np.linspace(1700.0, 1980.0, 6)
    top = densities.max() * (1.0 + TOP_MARGIN)
    truth = run_task("loading", stage_config(cfg, 12, 8, top).to_dict())["loading"]
    rho, p = monotone_curve(truth.density, truth.pressure, cfg.fit.loading_bins)
    target = MeasuredCurve(densities, np.interp(densities, rho, p), "synthetic", "the model")
    start = cfg.replace({"material": {"yield_stress": 100e6, "hardening": 2e9}})
    with TaskRunner(settings(2), log=lambda *a: None) as runner:
        result = Calibration(start, target, ["yield_stress", "hardening"],
                             {"yield_stress": (15e6, 150e6), "hardening": (150e6, 1.5e9)},
                             runner, grid=3, coarse_grains=12, coarse_elements=8,
                             log=lambda *a: None).run()
    best = result.best.params
    assert best["yield_stress"] == pytest.approx(TRUE_YIELD_STRESS, rel=0.05)
    assert best["hardening"] == pytest.approx(TRUE_HARDENING, rel=0.05)
    assert result.best.objective < 0.01 < result.start.objective
    assert len(result.evaluations) <= 40


_History = dataclasses.make_dataclass("History", ["density", "pressure"])


class _AnalyticRunner:
    """A task runner whose "simulation" is a closed-form loading curve of sigma_y and beta:
    a calibration's search, without the FEM."""

    parallel_slots = 2
    description = "analytic"

    def __init__(self):
        self.simulated = 0

    @staticmethod
    def curve(yield_stress, hardening):
        rho = np.linspace(1690.0, 2400.0, 300)
        strain = np.log(rho / 1690.0)
        return rho, yield_stress * 3.0 * strain ** 0.7 + hardening * strain ** 2

    def run(self, tasks, desc="", announce=False):
        results = {}
        for task in tasks:
            material = task.config["material"]
            rho, p = self.curve(material["yield_stress"], material["hardening"])
            results[task.name] = {"loading": _History(rho, p)}
        self.simulated += len(tasks)
        return execute.Outcome(results=results, computed=len(tasks))


def test_calibration_skips_the_jacobian_the_fit_ends_without(monkeypatch, tmp_path):
    """least_squares asks for a Jacobian at the point whose step ends the fit and never uses
    it: the calibration answers with the last one, saving a round of d simulations, and finds
    the very same point (bit for bit) as when it computes it."""
    from porous_eos.studies import calibrate

    cfg = load_config("draft")
    densities = np.array([1740.0, 1870.0, 2000.0, 2140.0, 2250.0])
    rho, p = _AnalyticRunner.curve(25e6, 500e6)
    target = MeasuredCurve(densities, np.interp(densities, rho, p), "synthetic", "analytic")
    runs = {}
    for skip in (True, False):
        if not skip:
            monkeypatch.setattr(calibrate, "step_ends_fit", lambda *a: False)
        runner = _AnalyticRunner()
        result = Calibration(cfg, target, ["yield_stress", "hardening"],
                             {"yield_stress": (1e7, 1.6e8), "hardening": (4e7, 4e9)}, runner,
                             grid=3, coarse_grains=cfg.packing.grains,
                             coarse_elements=cfg.mesh.elements_per_box,
                             log=lambda *a: None).run()
        runs[skip] = result, runner.simulated
    (skipped, n_skipped), (full, n_full) = runs[True], runs[False]
    assert skipped.best.params == full.best.params
    assert skipped.best.params["yield_stress"] == pytest.approx(25e6, rel=1e-3)
    assert skipped.best.params["hardening"] == pytest.approx(500e6, rel=1e-3)
    assert n_skipped == n_full - 2
    # the provenance file: the command, the code, every evaluation; build --config takes it
    from porous_eos.studies.calibrate import write_material_file
    path = write_material_file(tmp_path / "calib.yaml", cfg, skipped,
                               command="porous-eos calibrate --preset draft")
    header = [line[2:] for line in path.read_text().splitlines() if line.startswith("# ")]
    assert "command: porous-eos calibrate --preset draft" in header
    assert any(line.startswith("source: commit ") and "source fingerprint" in line
               for line in header)
    rows = [line for line in header if line.startswith("  fine ")]
    assert len(rows) == len(skipped.evaluations) == n_skipped
    material = load_config("draft", path).material
    assert material.yield_stress == float(f"{skipped.best.params['yield_stress']:.6g}")


def test_a_measured_curve_csv_states_its_units_and_solid_density(tmp_path):
    path = tmp_path / "sand.csv"
    path.write_text("# rhos_kg_m3 = 2600\ndensity_kg_m3,pressure_MPa,kind\n1600,0,reference\n"
                    "1700,5,measured\n1800,12.5,measured\n2900,900,extrapolated\n")
    curve = read_curve_csv(path, 2650.0)
    np.testing.assert_allclose(curve.density, np.array([1700.0, 1800.0]) * 2650 / 2600)
    np.testing.assert_allclose(curve.pressure, [5e6, 12.5e6])
    path.write_text("density [kg/m^3],pressure [Pa]\n1700,5e6\n1800,1.25e7\n")
    curve = read_curve_csv(path, 2650.0)
    np.testing.assert_allclose(curve.density, [1700.0, 1800.0])
    assert "absolute density" in curve.convention
    path.write_text("density,pressure\n1700,5\n")
    with pytest.raises(execute.UserError, match="must have a density column"):
        read_curve_csv(path, 2650.0)


# ---- the spread in the tables and the exporters ------------------------------------------------

def test_the_spread_round_trips_and_every_text_exporter_prints_it(tmp_path):
    cfg = load_config("draft")
    fitted = fit_branches(synthetic_branches(points=400), cfg.fit)
    tables = dataclasses.replace(
        fitted, spread={"loading": 0.02 * fitted.loading_pressure,
                        "sound_speed": 0.01 * fitted.c_curve_c,
                        "unloading": 0.03 * fitted.surface_pressure},
        quality={**fitted.quality, "realizations": Quantity(9, "1")})
    packing = Packing(centers=[[0.1, 0.1, 0.1]], radii=[0.1], box_length=1.0, seed=1)
    path = write_eos_file(tmp_path / "s.h5", config=cfg, packing=packing,
                          mesh_summary={"n_tets": 1}, branches=synthetic_branches(points=400),
                          tables=tables)
    again = read_tables(path)
    for key, values in tables.spread.items():
        np.testing.assert_array_equal(again.spread[key], values)
    with h5py.File(path) as f:
        assert f.attrs["format_version"] == "1.1"
        assert f["table/unloading/spread"].attrs["of"] == "pressure"
        assert f["table/unloading/spread"].attrs["realizations"] == 9
    for fmt, comment in (("autodyn", "!"), ("lsdyna", "$"), ("csv", "#")):
        text = exporters.export(again, fmt, tmp_path / f"x.{fmt}").read_text()
        (line,) = [t for t in text.splitlines() if "realization spread" in t]
        assert line.startswith(f"{comment} realization spread (1 sigma, 9 realizations): "
                               "compaction pressure")
        assert "(at most 2 % of P)" in line and "(at most 1 % of c)" in line
    assert exporters.spread_lines(fit_branches(synthetic_branches(points=400), cfg.fit),
                                  SYSTEMS["SI"]) == []
    out = exporters.export(again, "hdf5", tmp_path / "t.h5")
    np.testing.assert_array_equal(read_tables(out).spread["loading"], tables.spread["loading"])


def _synthetic_eos_file(path, cfg, rho0, *, spread=None, error=None, study_seeds=None):
    """An EOS file of synthetic branches from rho0, with the given bands (fractions of the
    values); a realization study's file when ``study_seeds``."""
    fitted = fit_branches(synthetic_branches(rho0=rho0, points=400), cfg.fit)
    bands = {name: {"loading": f * fitted.loading_pressure, "sound_speed": f * fitted.c_curve_c,
                    "unloading": f * fitted.surface_pressure}
             for name, f in (("spread", spread), ("discretization_error", error)) if f}
    tables = dataclasses.replace(fitted, **bands)
    packing = Packing(centers=[[0.1, 0.1, 0.1]], radii=[0.1], box_length=1.0, seed=1)
    write_eos_file(path, config=cfg, packing=packing, mesh_summary={"n_tets": 1},
                   branches=synthetic_branches(rho0=rho0, points=400), tables=tables)
    if study_seeds:
        with h5py.File(path, "r+") as f:
            f.create_group("study").attrs.update(study="realizations",
                                                 seeds=str(list(study_seeds)))
    return tables


def test_add_spread_moves_a_studys_spread_into_a_build_of_the_same_model(tmp_path):
    """Inside the study's densities the build gets the study's spread in Pa at equal density;
    below them, the study's relative spread at its end; nothing else in the file changes;
    validate then combines it with the discretization error in quadrature."""
    from porous_eos.validation.sjobo import compare, model_from_eos_file

    cfg = load_config("draft")
    study_cfg = load_config("draft", overrides={"packing": {"seed": 5},
                                                "simulation": {"rho_max": [1900.0, 2100.0]}})
    study = _synthetic_eos_file(tmp_path / "study.h5", study_cfg, 1660.0, spread=0.04,
                                study_seeds=range(1, 10))
    build = _synthetic_eos_file(tmp_path / "build.h5", cfg, 1640.0, error=0.03)
    done = CliRunner().invoke(cli, ["add-spread", str(tmp_path / "build.h5"), "--realizations",
                                    str(tmp_path / "study.h5"), "--out",
                                    str(tmp_path / "both.h5")])
    assert done.exit_code == 0, done.output
    assert "9 realizations' 1-sigma spread" in done.output
    both = read_eos_file(tmp_path / "both.h5")
    rho, got = build.loading_density, both.tables.spread["loading"]
    inside = rho >= study.loading_density[0]
    np.testing.assert_allclose(got[inside], np.interp(rho[inside], study.loading_density,
                                                      study.spread["loading"]), rtol=1e-12)
    assert np.any(~inside)
    np.testing.assert_allclose(got[~inside], 0.04 * np.abs(build.loading_pressure[~inside]),
                               rtol=1e-9, atol=1e-9 * build.loading_pressure.max())
    assert both.quality["realizations"] == Quantity(9.0, "1")
    before, after = _contents_of(tmp_path / "build.h5"), _contents_of(tmp_path / "both.h5")
    changed = {k for k in after if k not in before or not np.array_equal(before[k], after[k])}
    assert changed == {f"table/{t}/spread" for t in ("loading", "sound_speed", "unloading")} \
        | {"quality/realizations"}
    model = model_from_eos_file(tmp_path / "both.h5")
    assert model.uncertainty_sources == ("discretization", "realizations")
    at = np.searchsorted(model.loading_density, 2200.0)
    np.testing.assert_allclose(model.loading_uncertainty[at], np.hypot(
        0.03 * model.loading_pressure[at], np.interp(model.loading_density[at],
                                                     study.loading_density,
                                                     study.spread["loading"])), rtol=1e-9)
    metrics = compare(model)
    by_source = metrics["loading_model_uncertainty_by_source"]
    assert set(by_source) == {"discretization", "realizations"}
    for rho, error in by_source["discretization"].items():
        assert error == pytest.approx(0.03, rel=1e-6), rho
    for rho in by_source["discretization"]:
        # (the combined band is interpolated after the quadrature sum, the parts before it)
        assert metrics["loading_model_uncertainty"][rho] == pytest.approx(
            np.hypot(by_source["discretization"][rho], by_source["realizations"][rho]),
            rel=1e-4)


def test_add_spread_relative_moves_the_spread_as_a_fraction_of_the_values(tmp_path):
    """A study whose spread is 4 % of its values gives, with --relative, 4 % of the build's own
    values at every density (a build of another material: its pressures are not the study's),
    where the absolute transfer gives 4 % of the study's pressure at equal density."""
    cfg = load_config("draft")
    study = _synthetic_eos_file(tmp_path / "study.h5", cfg, 1660.0, spread=0.04,
                                study_seeds=range(1, 10))
    build = _synthetic_eos_file(tmp_path / "build.h5", cfg, 1640.0)
    done = CliRunner().invoke(cli, ["add-spread", str(tmp_path / "build.h5"), "--realizations",
                                    str(tmp_path / "study.h5"), "--relative", "--out",
                                    str(tmp_path / "rel.h5")])
    assert done.exit_code == 0, done.output
    got = read_eos_file(tmp_path / "rel.h5").tables.spread
    np.testing.assert_allclose(got["loading"], 0.04 * np.abs(build.loading_pressure),
                               rtol=1e-9, atol=1e-12 * build.loading_pressure.max())
    np.testing.assert_allclose(got["sound_speed"], 0.04 * np.abs(build.c_curve_c), rtol=1e-9)
    surface = np.abs(build.surface_pressure)
    positive = got["unloading"] > 0
    assert positive.mean() > 0.5
    np.testing.assert_allclose(got["unloading"][positive], 0.04 * surface[positive], rtol=1e-9)
    # the two transfers differ where the build's curve is not the study's
    inside = build.loading_density > study.loading_density[0] + 50.0
    absolute = np.interp(build.loading_density[inside], study.loading_density,
                         study.spread["loading"])
    assert not np.allclose(got["loading"][inside], absolute, rtol=1e-3)
    with h5py.File(tmp_path / "rel.h5", "r") as f:
        assert "as a fraction of the values" in f["table/loading/spread"].attrs["source"]


def test_add_spread_refuses_a_study_of_another_model_in_one_line(tmp_path):
    cfg = load_config("draft")
    _synthetic_eos_file(tmp_path / "study.h5", load_config("standard"), 1660.0, spread=0.04,
                        study_seeds=range(1, 10))
    _synthetic_eos_file(tmp_path / "build.h5", cfg, 1640.0)
    for study, message in ((tmp_path / "study.h5", "add-spread: mesh.elements_per_box is 12 in "
                            "build.h5 but 24 in study.h5"),
                           (tmp_path / "build.h5", "not a realization study's file")):
        done = CliRunner().invoke(cli, ["add-spread", str(tmp_path / "build.h5"),
                                        "--realizations", str(study)])
        assert done.exit_code == 2, done.output
        (line,) = done.output.strip().splitlines()
        assert message in line, line
    assert "spread" not in h5py.File(tmp_path / "build.h5", "r")["table/loading"]
    # keys the caller names as not changing the spread pass, and the file says which
    from porous_eos.studies.spread_transfer import config_difference
    differ = config_difference(read_eos_file(tmp_path / "build.h5").config_text,
                               read_eos_file(tmp_path / "study.h5").config_text)
    ignore = [arg for key, _, _ in differ for arg in ("--ignore", key)]
    done = CliRunner().invoke(cli, ["add-spread", str(tmp_path / "build.h5"), "--realizations",
                                    str(tmp_path / "study.h5"), *ignore])
    assert done.exit_code == 0, done.output
    assert done.output.count("add-spread: ignoring ") == len(differ) == 3
    with h5py.File(tmp_path / "build.h5", "r") as f:
        source = f["table/loading/spread"].attrs["source"]
    assert "config differences ignored: mesh.elements_per_box 12 here, 24 there" in source


def _contents_of(path) -> dict:
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()])
                     if isinstance(obj, h5py.Dataset) else None)
    return out


# ---- command line -----------------------------------------------------------------------------------

@pytest.mark.parametrize("args, message", [
    (["study", "rate", "--rates", "1e4,fast"],
     "--rates: 'fast' is not a number; expected comma-separated strain rates in 1/s > 0"),
    (["study", "size", "--grains", "80,1"],
     "--grains: 1 is out of range; expected comma-separated grain numbers > 1"),
    (["study", "realizations", "--n", "1"], "--n: 1 must be an integer >= 2"),
    (["study", "porosity", "--phi0", "0.3", "--workers", "0"],
     "--workers: 0 must be an integer >= 1"),
    (["study", "rate", "--scheduler", "not an address"],
     "--scheduler: 'not an address' is not a Dask scheduler address"),
    (["calibrate", "--params", "yield_stress,colour"],
     "--params: 'colour' is not a parameter calibrate fits; allowed: yield_stress, hardening"),
    (["calibrate", "--against", "nowhere.csv"],
     "--against: 'nowhere.csv' is neither 'sjobo' nor a CSV file that exists"),
    (["calibrate", "--bounds", "yield_stress=5:1"], "--bounds: 'yield_stress=5:1' must be"),
    (["study", "mesh", "--converged", "limit.txt"],
     "--converged: 'limit.txt' must end in .h5 or .hdf5 (an HDF5 EOS file)"),
    (["study", "mesh", "--out", "m.h5", "--converged", "m.h5"],
     "--converged: m.h5 is the --out file; give it another name"),
])
def test_a_bad_option_value_is_one_line_and_exit_code_2(args, message, tmp_path):
    result = CliRunner().invoke(cli, args + ["--cache", str(tmp_path)])
    assert result.exit_code == 2, result.output
    assert result.output.strip().count("\n") == 0
    assert result.output.startswith(f"Error: {message}")


def test_a_study_that_misses_simulations_says_so_and_exits_incomplete(tmp_path):
    config = tmp_path / "bad.yaml"
    config.write_text("packing: {grains: 12}\nmesh: {elements_per_box: 8, cache: false}\n"
                      "simulation: {target_density: 1000.0}\nstudies: {workers: 1}\n")
    result = CliRunner().invoke(cli, ["study", "rate", "--config", str(config), "--rates",
                                      "2e4", "--no-cache", "--no-progress", "--out",
                                      str(tmp_path / "r.h5")])
    assert result.exit_code == EXIT_INCOMPLETE, result.output
    assert "missing: rate/strain rate 20000 1/s: simulation.target_density: 1000" in \
        result.output
    assert not (tmp_path / "r.h5").exists()


def test_rate_convergence_finds_where_a_rate_meets_half_its_rate():
    """Curves with a known difference: the faster one 20 % exp(-(rho - 1600)/100) above the
    slower (10 MPa and up, so the relative 3 % is the criterion): within 3 % from
    1600 + 100 ln(0.2/0.03) = 1789.7 kg/m^3 up; a pair that differs by 9 % everywhere never
    converges."""
    from porous_eos.studies.comparisons import convergence_lines, rate_convergence

    d = np.linspace(1600.0, 2600.0, 2001)
    slow = 10e6 * np.exp((d - 1600.0) / 150.0)
    fast = slow * (1.0 + 0.2 * np.exp(-(d - 1600.0) / 100.0))
    rows = rate_convergence([(2.5e3, d, 1.1 * slow), (1e4, d, fast), (5e3, d, slow)])
    assert [(r["rate"], r["half_rate"]) for r in rows] == [(1e4, 5e3), (5e3, 2.5e3)]
    first, second = rows
    assert first["from_density"] == pytest.approx(1648.0)
    assert first["converged_from"] == pytest.approx(1600.0 + 100.0 * np.log(0.2 / 0.03),
                                                    abs=2.5)
    assert first["worst_below"]["density"] == pytest.approx(1648.0)
    assert first["worst_below"]["relative_difference"] == pytest.approx(0.2 * np.exp(-0.48))
    assert second["converged_from"] is None     # 5e3 is 10 % below 2.5e3 everywhere
    lines = convergence_lines(rows)
    assert lines[0].startswith("strain rate 10000 1/s against 5000 1/s: within 3% or 0.1 MPa "
                               "from 179")
    assert lines[1].endswith("nowhere up to 2600 kg/m^3")


def test_pool_workers_end_with_a_killed_study(tmp_path):
    """SIGKILL the study's process: its local pool's workers go too, within seconds, instead of
    running their simulations on as orphans."""
    import signal
    import subprocess
    import sys
    import time

    script = tmp_path / "study.py"
    script.write_text(
        "import os, time\n"
        "from porous_eos.studies.execute import _LocalPool\n"
        "if __name__ == '__main__':\n"
        "    pool = _LocalPool(1)._executor()\n"
        "    print(pool.submit(os.getpid).result(), flush=True)\n"
        "    pool.submit(time.sleep, 120)\n"
        "    time.sleep(120)\n")
    study = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    worker = int(study.stdout.readline())
    os.kill(study.pid, signal.SIGKILL)
    study.wait()
    deadline = time.monotonic() + 15.0
    while time.monotonic() < deadline:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        time.sleep(0.2)
    else:
        os.kill(worker, signal.SIGKILL)
        pytest.fail("the pool worker outlived its study by 15 s")


def test_a_key_added_since_compares_as_what_its_absence_meant():
    """A study written before fit.sound_speed_source existed fitted the stairs: 'stairs' matches
    its missing key, 'tangent' does not; simulation.unloading.tangent (a table beside the
    stairs', no stepped state changed) may differ."""
    from porous_eos.studies.spread_transfer import config_difference

    old = "fit:\n  knots: 10\nsimulation:\n  unloading:\n    hold_tolerance: 0.05\n"
    new = ("fit:\n  knots: 10\n  sound_speed_source: {}\nsimulation:\n  unloading:\n"
           "    hold_tolerance: 0.05\n    tangent: true\n")
    assert config_difference(new.format("stairs"), old) == []
    assert config_difference(new.format("tangent"), old) == \
        [("fit.sound_speed_source", "tangent", "stairs")]
