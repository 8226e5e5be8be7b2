"""The discretization error: Richardson extrapolation against curves whose limit and order are
known, the EOS file's /table/*/discretization_error and the exporters' comment line, and the
mesh study and ``build --estimate-error`` on a TINY model (12 grains; see test_studies.py)."""

from __future__ import annotations

import dataclasses

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from porous_eos import exporters
from porous_eos.branches import synthetic_branches
from porous_eos.cli import cli
from porous_eos.config import load_config
from porous_eos.discretization import (ASSUMED_ORDER, SAFETY_ASSUMED, SAFETY_OBSERVED,
                                       discretization, extrapolate, fit_order,
                                       richardson_weights,
                                       with_discretization_error)
from porous_eos.errors import FileFormatError, UserError
from porous_eos.exporters.units import SYSTEMS
from porous_eos.fit import fit_branches
from porous_eos.packing.model import Packing
from porous_eos.table import read_eos_file, read_tables, write_eos_file

#: the study's kind of sizes: L/12, L/16, L/24 (ratios 4/3 and 3/2, not constant)
H = 1.0 / np.array([24.0, 16.0, 12.0])


def known_curves(order, h=H, limit=None, slope=None):
    """f(h) = limit + slope h^order at 50 points: the limit and the order are the truths."""
    x = np.linspace(0.0, 1.0, 50)
    limit = 3.0 + np.sin(3 * x) if limit is None else limit
    slope = 20.0 * (x - 0.4) if slope is None else slope   # changes sign: the curves cross
    return limit, np.array([limit + slope * hh ** order for hh in h])


@pytest.mark.parametrize("order", [0.8, 1.0, 1.7, 2.0, 3.2])
def test_extrapolation_recovers_the_limit_and_the_order_of_known_curves(order):
    limit, f = known_curves(order)
    e = extrapolate(H[::-1], f[::-1])            # any order of sizes
    assert e["asymptotic"] and e["safety"] == SAFETY_OBSERVED
    assert e["observed_order"] == pytest.approx(order, rel=1e-9)
    np.testing.assert_allclose(e["extrapolated"], limit, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(e["fine"], f[0])
    # The band is 1.25 times the true error of the finest curve, even where the two finest
    # curves cross (slope 0 at x = 0.4 is the one point where every curve is exact).
    true_error = np.abs(f[0] - limit)
    np.testing.assert_allclose(e["error"], SAFETY_OBSERVED * true_error, rtol=1e-7,
                               atol=1e-12)


def test_the_band_stays_open_where_only_the_two_finest_curves_cross():
    limit, f = known_curves(1.5)
    f[1, 10] = f[0, 10]                 # the finest two agree by chance at one point
    e = extrapolate(H, f)
    assert e["asymptotic"]
    p = e["order"]
    r21, r32 = H[1] / H[0], H[2] / H[1]
    # the fine difference estimated from the coarser pair: |f2 - f3| / r21^p (r21^p - 1) /
    # (r32^p - 1), over (r21^p - 1)
    expected = SAFETY_OBSERVED * abs(f[1, 10] - f[2, 10]) / ((r32 ** p - 1) * r21 ** p)
    assert e["error"][10] == pytest.approx(expected, rel=1e-12) and expected > 0
    assert not e["monotone"][10] and e["monotone"][:5].all()


def test_two_sizes_assume_order_one_with_safety_three():
    limit, f = known_curves(1.0, h=H[:2])
    e = extrapolate(H[:2], f)
    assert not e["asymptotic"] and np.isnan(e["observed_order"])
    assert (e["order"], e["safety"]) == (ASSUMED_ORDER, SAFETY_ASSUMED)
    r = H[1] / H[0]
    np.testing.assert_allclose(e["error"], 3.0 * np.abs(f[0] - f[1]) / (r - 1.0), rtol=1e-12)
    # the true order is 1 here, so the extrapolation is exact and the band 3x the error
    np.testing.assert_allclose(e["extrapolated"], limit, atol=1e-9)


def test_differences_that_grow_as_h_shrinks_are_not_in_the_asymptotic_range():
    x = np.linspace(0, 1, 20)
    f = np.array([1.0 + x * 8.0, 1.0 + x * 2.0, 1.0 + x * 1.0])   # finest differs most
    e = extrapolate(H, f)
    assert not e["asymptotic"] and np.isnan(e["observed_order"])
    assert e["order"] == ASSUMED_ORDER and e["safety"] == SAFETY_ASSUMED


def test_extrapolate_refuses_one_size_and_repeated_sizes():
    with pytest.raises(ValueError):
        extrapolate([0.1], [[1.0]])
    with pytest.raises(ValueError):
        extrapolate([0.1, 0.1], [[1.0], [2.0]])


#: the loading mesh study's kind of sizes: L/24 to L/48, ratios 1.33 down to 1.2
H5 = 1.0 / np.array([48.0, 40.0, 32.0, 24.0, 16.0])


@pytest.mark.parametrize("order", [0.7, 1.0, 1.6])
def test_the_least_squares_order_recovers_known_curves(order):
    limit, f = known_curves(order, h=H5)
    e = fit_order(H5[::-1], f[::-1])                # any order of sizes
    assert e["order"] == pytest.approx(order, rel=1e-6) and e["determined"]
    np.testing.assert_allclose(e["extrapolated"], limit, rtol=0, atol=1e-6)
    assert e["scatter"] < 1e-8
    assert np.all(e["extrapolated_range"][0] <= e["extrapolated"] + 1e-9)


def test_the_least_squares_order_error_covers_the_true_order_under_scatter():
    """Curves at order 1 whose steps are a few per cent, each size with its own 0.5 %
    scatter (the meshes' own): p +/- 2 order_error holds the true order about 95 % of the time
    (a Gaussian interval; at least 85 % here), and the true limit lies within the range it
    gives as often."""
    h = H5[:4]
    rng = np.random.default_rng(7)
    limit = np.array([8.0, 15.0, 28.0, 42.0])
    slope = 0.7 * limit                           # ~3 % a step at L/40 -> L/48
    covered = limit_covered = 0
    trials = 200
    for _ in range(trials):
        f = limit + slope * (h[:, None] / h[0]) ** 1.0 * h[0] * 40.0 / 3.0
        f = f * (1.0 + 0.005 * rng.standard_normal(f.shape))
        e = fit_order(h, f, scale=f[0])
        covered += abs(e["order"] - 1.0) <= 2.0 * e["order_error"]
        lo, hi = e["extrapolated_range"]
        limit_covered += np.mean((lo <= limit) & (limit <= hi)) >= 0.5
    assert covered >= 0.85 * trials
    assert limit_covered >= 0.75 * trials


def test_scatter_without_a_trend_leaves_the_order_undetermined():
    rng = np.random.default_rng(3)
    f = 10.0 * (1.0 + 0.01 * rng.standard_normal((5, 4)))
    e = fit_order(H5, f, scale=f[0])
    assert not e["determined"]


def test_fit_order_needs_four_sizes():
    limit, f = known_curves(1.0)
    with pytest.raises(ValueError):
        fit_order(H, f)


# ---- tables of several sizes, the EOS file, the exporters ----------------------------------

def synthetic_tables(scale_pressure=1.0, scale_c=1.0):
    cfg = load_config("draft")
    t = fit_branches(synthetic_branches(points=400), cfg.fit)
    return dataclasses.replace(
        t, loading_pressure=t.loading_pressure * scale_pressure,
        loading_knot_pressure=t.loading_knot_pressure * scale_pressure,
        c_curve_c=t.c_curve_c * scale_c, c_knot_c=t.c_knot_c * scale_c,
        sound_speed_c=t.sound_speed_c * scale_c, surface_pressure=t.surface_pressure)


def test_tables_of_three_sizes_give_the_finest_with_its_error(tmp_path):
    """Tables scaled as 1 + 0.5 (h/L)^2 per size: the loading error of the finest is known."""
    box = 1.0e-3
    sizes = (12, 16, 24)
    by_size = {n: synthetic_tables(1.0 + 0.5 * (1.0 / n) ** 2 * 100, 1.0 - 0.2 / n)
               for n in sizes}
    result = discretization(by_size, box)
    fine = by_size[24]
    assert result["loading"]["observed_order"] == pytest.approx(2.0, rel=1e-6)
    assert result["peaks"]["observed_order"] == pytest.approx(1.0, rel=1e-6)
    tables = with_discretization_error(fine, result)
    exact = fine.loading_pressure * (1 - 1 / (1.0 + 0.5 * 100 / 24 ** 2))
    np.testing.assert_allclose(tables.discretization_error["loading"], 1.25 * exact,
                               rtol=1e-6)
    q = tables.quality
    assert q["discretization_finest_element_size"].value == pytest.approx(box / 24)
    assert q["discretization_loading_asymptotic"].value == 1
    assert q["discretization_loading_largest_relative_error"].value == pytest.approx(
        1.25 * (0.5 * 100 / 24 ** 2) / (1.0 + 0.5 * 100 / 24 ** 2), rel=1e-6)

    packing = Packing(centers=[[0.1, 0.1, 0.1]], radii=[0.1], box_length=1.0, seed=1)
    path = write_eos_file(tmp_path / "d.h5", config=load_config("draft"), packing=packing,
                          mesh_summary={"n_tets": 1}, branches=synthetic_branches(points=400),
                          tables=tables)
    again = read_tables(path)
    for key, values in tables.discretization_error.items():
        np.testing.assert_array_equal(again.discretization_error[key], values)
    with h5py.File(path) as f:
        d = f["table/loading/discretization_error"]
        assert d.attrs["units"] == "Pa" and d.attrs["of"] == "pressure"
        assert "Richardson" in d.attrs["method"]
        assert f["table/sound_speed/discretization_error"].attrs["units"] == "m/s"
    for fmt, comment in (("autodyn", "!"), ("lsdyna", "$"), ("csv", "#"),
                         ("openradioss", "#")):
        text = exporters.export(again, fmt, tmp_path / f"x.{fmt}").read_text()
        text = text.replace("\n#     ", " ")     # OpenRadioss wraps comments at 100 columns
        (line,) = [t for t in text.splitlines() if "discretization error" in t]
        assert line.startswith(f"{comment} discretization error (grid convergence index; 3 "
                               "mesh sizes")
        assert "observed order 2" in line and "compaction pressure" in line
    assert exporters.discretization_lines(fine, SYSTEMS["SI"]) == []
    # validation shows it as the model's own uncertainty
    from porous_eos.validation.sjobo import model_from_eos_file
    model = model_from_eos_file(path)
    keep = tables.loading_density <= tables.last_simulated_density * (1 + 1e-12)
    np.testing.assert_allclose(model.loading_uncertainty,
                               tables.discretization_error["loading"][keep])
    assert model.uncertainty_sources == ("discretization",)
    out = exporters.export(again, "hdf5", tmp_path / "t.h5")
    np.testing.assert_array_equal(read_tables(out).discretization_error["loading"],
                                  tables.discretization_error["loading"])


def test_a_negative_or_nan_error_in_a_file_is_one_line(tmp_path):
    tables = synthetic_tables()
    packing = Packing(centers=[[0.1, 0.1, 0.1]], radii=[0.1], box_length=1.0, seed=1)
    bad = dataclasses.replace(tables, discretization_error={
        "loading": np.where(np.arange(len(tables.loading_pressure)) == 3, np.nan,
                            0.01 * tables.loading_pressure)})
    path = write_eos_file(tmp_path / "bad.h5", config=load_config("draft"), packing=packing,
                          mesh_summary={"n_tets": 1}, branches=synthetic_branches(points=400),
                          tables=bad)
    with pytest.raises(FileFormatError, match="discretization_error holds a negative or "
                                              "non-finite value"):
        read_eos_file(path)


# ---- the mesh study and build --estimate-error on a TINY model ---------------------------------

TINY_YAML = """\
packing: {grains: 12, seed: 1}
mesh: {elements_per_box: 9, cache: false}
simulation: {unloadings: 1, target_density: 2000.0, strain_rate: 2.0e+4}
studies: {workers: 2}
"""


def test_the_mesh_study_writes_the_finest_tables_with_their_error(tmp_path):
    config = tmp_path / "tiny.yaml"
    config.write_text(TINY_YAML)
    out = tmp_path / "mesh.h5"
    converged = tmp_path / "converged.h5"
    result = CliRunner().invoke(cli, ["study", "mesh", "--config", str(config),
                                      "--elements-per-box", "7,8,9", "--no-cache",
                                      "--no-progress", "--out", str(out),
                                      "--converged", str(converged)])
    assert result.exit_code == 0, result.output
    # the tiny sizes' loading is in the asymptotic range (observed order 2.6)
    assert f"--converged {converged}: the loading extrapolated to h -> 0" in result.output
    assert "c(rho_max) and the unloading shapes the finest mesh's (L/9)" in result.output
    limit = read_eos_file(converged)
    assert limit.tables.quality["discretization_extrapolated"].value == 1
    assert "observed order" in result.output and "finest mesh L/9" in result.output
    eos = read_eos_file(out)
    assert set(eos.tables.discretization_error) == {"loading", "sound_speed", "unloading"}
    with h5py.File(out) as f:
        assert f["study"].attrs["study"] == "mesh"
        cases = f["study/cases"]
        assert [int(cases[k].attrs["elements_per_box"]) for k in sorted(cases)] == [9, 8, 7]
        # preserve_volume: every size starts at the packing's density
        densities = [cases[k].attrs["initial_density"] for k in cases]
        np.testing.assert_allclose(densities, cases["0"].attrs["packing_initial_density"],
                                   rtol=1e-9)
        assert f["study/loading/pressure"].shape[0] == 3
    assert (tmp_path / "mesh.png").stat().st_size > 0
    # the finest case is an ordinary build at L/9: its tables are the file's
    assert "elements_per_box: 9" in eos.config_text and eos.mesh["elements_per_box"] == 9


def test_build_estimate_error_adds_the_two_size_band(tmp_path):
    config = tmp_path / "tiny.yaml"
    config.write_text(TINY_YAML.replace("elements_per_box: 9", "elements_per_box: 10"))
    out = tmp_path / "e.h5"
    result = CliRunner().invoke(cli, ["build", "--config", str(config), "--estimate-error",
                                      "--no-progress", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "estimate-error: building the same packing at h = L/7 first" in result.output
    assert "estimate-error: L/10 against L/7 (order 1 assumed, Fs 3)" in result.output
    tables = read_tables(out)
    q = tables.quality
    assert q["discretization_sizes"].value == 2
    assert q["discretization_next_element_size"].value == pytest.approx(
        10 / 7 * q["discretization_finest_element_size"].value)
    assert np.all(tables.discretization_error["loading"] >= 0)
    assert not (tmp_path / "e.h5.work").exists()


def test_a_mesh_study_with_one_size_is_one_line(tmp_path):
    result = CliRunner().invoke(cli, ["study", "mesh", "--elements-per-box", "12",
                                      "--cache", str(tmp_path)])
    assert result.exit_code == 2, result.output
    assert result.output.strip().count("\n") == 0
    assert result.output.startswith("Error: --elements-per-box: 12 gives 1 size")


def test_a_fourth_size_confirms_the_order_or_takes_the_asymptotic_range_away():
    h4 = 1.0 / np.array([32.0, 24.0, 16.0, 12.0])
    limit, f = known_curves(1.5, h=h4)
    e = extrapolate(h4, f)
    assert e["asymptotic"] and e["next_order"] == pytest.approx(1.5, rel=1e-9)
    np.testing.assert_allclose(e["extrapolated"], limit, atol=1e-9)
    # the coarsest size off the power law (pre-asymptotic): the finest three alone would
    # pass, the four do not; the order used is the lower of the observed one and 1
    _, f = known_curves(0.7, h=h4)
    f[3] = f[2] - 0.5 * (f[3] - f[2])
    e = extrapolate(h4, f)
    assert e["observed_order"] == pytest.approx(0.7, rel=1e-9) and not e["asymptotic"]
    assert e["order"] == pytest.approx(0.7) and e["safety"] == SAFETY_ASSUMED


def test_the_report_of_two_sizes_names_the_assumed_order():
    from porous_eos.studies.mesh_convergence import report_lines

    by_size = {n: synthetic_tables(1.0 + 0.5 * 100 / n ** 2, 1.0 - 0.2 / n) for n in (12, 16)}
    result = discretization(by_size, 1.0e-3)
    tables = with_discretization_error(by_size[16], result)
    done = {n: {"summary": {"n_tets": 1000 * n, "mesh_initial_density": 1700.0,
                            "initial_density": 1700.0}, "wall_time_s": 1.0} for n in by_size}
    lines = report_lines(done, result, tables)
    assert lines[0].startswith("L/16: 16000 tets")
    assert any("not in the asymptotic range; order 1 used, Fs 3" in line for line in lines)
    assert lines[-1].startswith("finest mesh L/16: discretization error band up to")
    assert "three finest" not in lines[-1]


# ---- study mesh --converged: the tables extrapolated to h -> 0 -----------------------------

def test_richardson_weights_give_the_extrapolated_value():
    limit, f = known_curves(1.4)
    w = richardson_weights(H, 1.4)
    assert w.sum() == pytest.approx(1.0) and w[2] == 0.0
    np.testing.assert_allclose(w @ f, extrapolate(H, f)["extrapolated"], rtol=1e-12)
    np.testing.assert_allclose(w @ f, limit, atol=1e-9)
    with pytest.raises(ValueError, match="order"):
        richardson_weights(H, float("nan"))


#: the synthetic sand's limit (h -> 0): P = a (rho - rho0)^b, c = 300 + 1.2 (rho_max - rho0)
LIMIT_A, LIMIT_RHO0 = 0.1, 1650.0


def _limit_c(rho_max):
    return 300.0 + 1.2 * (rho_max - LIMIT_RHO0)


def _study_of_known_branches(sizes, loading_order=1.3, c_order=2.0):
    """Branches and fitted tables at each size whose loading pressure is the limit times
    1 + 0.3 (12 h/L)^p and whose c is the limit's times 1 - 0.03 (12 h/L)^q: the h -> 0
    tables are the limit's. Returns (branches by size, discretization result, finest with error,
    fit config)."""
    cfg = load_config("draft")
    box = 1.0e-3
    branches = {}
    for n in sizes:
        x = 12.0 / n
        branches[n] = synthetic_branches(
            points=400, a=LIMIT_A * (1.0 + 0.3 * x ** loading_order),
            sound_speed=lambda rm, x=x: _limit_c(rm) * (1.0 - 0.03 * x ** c_order))
    tables = {n: fit_branches(b, cfg.fit) for n, b in branches.items()}
    result = discretization(tables, box)
    return branches, result, with_discretization_error(tables[max(sizes)], result), cfg.fit


def test_the_converged_tables_are_the_limit_of_known_branches(tmp_path):
    from porous_eos.studies.mesh_convergence import converged_tables

    branches, result, fine, fit_cfg = _study_of_known_branches((12, 16, 24))
    assert result["loading"]["asymptotic"] and result["peaks"]["asymptotic"]
    tables, combined, reason = converged_tables(branches, result, fine, fit_cfg)
    assert reason is None
    limit = fit_branches(synthetic_branches(points=400, a=LIMIT_A, sound_speed=_limit_c),
                         fit_cfg)
    keep = (limit.loading_density <= limit.last_simulated_density) & \
        (limit.loading_pressure > 0.05 * limit.loading_pressure.max())
    rho = limit.loading_density[keep]
    exact = limit.loading_pressure[keep]
    # the finest mesh is 12 % above the limit, the converged tables on it
    assert np.min(fine.loading_pressure_at(rho) / exact) > 1.1
    np.testing.assert_allclose(tables.loading_pressure_at(rho), exact, rtol=1e-6)
    # the band is the study's: it holds the finest mesh's loading about the extrapolated one
    band = tables.discretization_error["loading"][keep]
    assert np.all(np.abs(fine.loading_pressure_at(rho) - tables.loading_pressure_at(rho))
                  <= band)
    # c(rho_max) is the finest mesh's (0.75 % below the limit), its band holds the limit's
    np.testing.assert_array_equal(tables.sound_speed_c, fine.sound_speed_c)
    assert np.max(fine.sound_speed_c / _limit_c(fine.sound_speed_rho_max) - 1) < -0.007
    inside = (tables.c_curve_density >= tables.sound_speed_rho_max[0]) & \
        (tables.c_curve_density <= tables.sound_speed_rho_max[-1])
    assert np.all(np.abs(tables.c_curve_c - _limit_c(tables.c_curve_density))[inside]
                  <= tables.discretization_error["sound_speed"][inside])
    assert tables.quality["discretization_extrapolated"].value == 1
    # an EOS file like any other, whose exports say what the table is
    packing = Packing(centers=[[0.1, 0.1, 0.1]], radii=[0.1], box_length=1.0, seed=1)
    path = write_eos_file(tmp_path / "converged.h5", config=load_config("draft"),
                          packing=packing, mesh_summary={"n_tets": 1}, branches=combined,
                          tables=tables)
    text = exporters.export(read_tables(path), "autodyn", tmp_path / "c.txt").read_text()
    assert "! compaction pressure extrapolated to h -> 0 (Richardson; 3 mesh sizes" in text


def test_no_converged_tables_outside_the_asymptotic_range():
    from porous_eos.studies.mesh_convergence import converged_tables

    branches, result, fine, fit_cfg = _study_of_known_branches((16, 24))
    tables, combined, reason = converged_tables(branches, result, fine, fit_cfg)
    assert tables is None and combined is None
    assert reason.startswith("no converged tables: the loading's sizes are not in the "
                             "asymptotic range")


def test_combined_branches_are_the_weighted_sum_of_the_runs():
    """Loading P = a (rho - rho0)^3 is linear in a, each unloading branch's slope c^2 in c^2:
    weights (2, -1) on a = 0.3 and 0.2 give a = 0.4, the mean a = 0.25."""
    from porous_eos.branches import combine_branches

    runs = [synthetic_branches(points=400, a=a, sound_speed=lambda rm, c=c: c)
            for a, c in ((0.3, 900.0), (0.2, 700.0))]
    for weights, a, c2 in (([2.0, -1.0], 0.4, 2 * 900.0 ** 2 - 700.0 ** 2),
                           ([0.5, 0.5], 0.25, 0.5 * (900.0 ** 2 + 700.0 ** 2))):
        combined = combine_branches(runs, weights, weights, attrs={"kind": "test"},
                                    who="test")
        load = combined.loading
        np.testing.assert_allclose(load.pressure, a * (load.density - 1650.0) ** 3.0,
                                   rtol=1e-3, atol=1.0)
        assert load.energy_balance_error() < 1e-3     # the balance is linear too
        for branch in combined.unloading:
            top = branch.pressure > 0.2 * branch.pressure[0]
            slope = np.polyfit(branch.density[top], branch.pressure[top], 1)[0]
            assert slope == pytest.approx(c2, rel=2e-3)
    with pytest.raises(UserError, match="test: the runs have \\[4, 5\\] unloading branches"):
        combine_branches([runs[0], synthetic_branches(rho_max=(1900.0, 2100.0, 2300.0,
                                                                2500.0))],
                         [0.5, 0.5], [0.5, 0.5], attrs={"kind": "test"}, who="test")



def test_unloading_branches_are_matched_by_their_peak_across_runs():
    """A peak lands a little past the requested rho_max, differently in each run, and a build
    drops a branch whose RVE at rest keeps too little pressure: the branches every run has
    are kept, matched by peak."""
    from porous_eos.branches import matched_unloading

    first = synthetic_branches(rho_max=(1900.0, 2100.0, 2300.0, 2500.0))
    other = synthetic_branches(rho_max=(2104.0, 2297.0, 2505.0))
    (a, b), left_out = matched_unloading([first, other])
    assert left_out == [1900.0]
    assert [u.rho_max for u in a.unloading] == [2100.0, 2300.0, 2500.0]
    assert [u.rho_max for u in b.unloading] == [2104.0, 2297.0, 2505.0]
    assert a.loading is first.loading and b.loading is other.loading
    # a peak half a spacing away matches nothing
    far = synthetic_branches(rho_max=(2000.0, 2300.0, 2500.0))
    (_, c), left_out = matched_unloading([first, far])
    assert left_out == [1900.0, 2100.0] and [u.rho_max for u in c.unloading] == [2300.0, 2500.0]


def test_the_realizations_mean_leaves_out_a_branch_one_realization_lacks():
    from porous_eos.studies.realizations import mean_branches

    runs = [synthetic_branches(a=0.1), synthetic_branches(a=0.3, rho_max=(2100.0, 2300.0,
                                                                          2500.0, 2700.0))]
    mean, left_out = mean_branches(runs, [1, 2])
    assert left_out == [1900.0] and len(mean.unloading) == 4
    np.testing.assert_allclose(mean.loading.pressure, 0.2 * (mean.loading.density - 1650.0) ** 3,
                               rtol=1e-3, atol=1.0)
    with pytest.raises(UserError, match="no unloading branch is in every realization"):
        mean_branches([synthetic_branches(rho_max=(1900.0,)),
                       synthetic_branches(rho_max=(2500.0,))], [1, 2])
