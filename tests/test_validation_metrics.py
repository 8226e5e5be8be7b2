"""SJOBO data and the validation metrics: the arithmetic checked on models with known errors."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from porous_eos.validation.sjobo import ModelEos, compare, load_sjobo, write_report

ROOT = Path(__file__).resolve().parents[1]


def test_data_as_published():
    d = load_sjobo()
    assert d.initial_density == 1674.0 and d.solid_density == 2641.0
    assert len(d.loading.density) == 10 and len(d.sound_speed.density) == 10
    # the tri-axial tests reached about 100 MPa: nothing above 2250 kg/m^3 is measured
    meas = d.loading.where("measured")
    assert d.loading.density[meas].max() == 2250.0
    assert d.loading.value[meas].max() == pytest.approx(98.098e6)
    assert d.sound_speed.where("measured").sum() == 5
    assert np.all(np.diff(d.loading.density) > 0)


def _model_from_data(scale_p=1.0, scale_c=1.0, solid=2641.0):
    d = load_sjobo()
    f = solid / d.solid_density
    return ModelEos(loading_density=d.loading.density * f, loading_pressure=d.loading.value * scale_p,
                    rho_max=d.sound_speed.density * f, sound_speed=d.sound_speed.value * scale_c,
                    solid_density=solid, initial_density=1674.0 * f, porosity=0.366)


#: SJOBO's own first loading slope against its c at rho0: sqrt(4.577 MPa / 65.5 kg/m^3) / 265.2
VIRGIN_MISMATCH = np.sqrt(4.577e6 / (1739.5 - 1674.0)) / 265.2 - 1.0


@pytest.mark.parametrize("solid", [2641.0, 2650.0])
def test_model_equal_to_data_has_zero_error_on_the_relative_convention(solid):
    m = compare(_model_from_data(solid=solid))
    assert m["loading_rms_rel_error"] == pytest.approx(0.0, abs=1e-12)
    speed = dict(m["sound_speed_rel_error"])
    # at rho0 the model's c is its loading's first slope, which SJOBO's value is to 0.3 %; the
    # model's densities are SJOBO's x f, so its slope dP/drho is SJOBO's / f
    f = solid / 2641.0
    assert speed.pop("1674.0") == pytest.approx((1 + VIRGIN_MISMATCH) / np.sqrt(f) - 1,
                                                abs=1e-12)
    assert abs(VIRGIN_MISMATCH) < 0.004
    assert all(abs(v) < 1e-12 for v in speed.values())
    assert set(m["loading_rel_error"]) == {"1739.5", "1873.8", "1997.0", "2143.8", "2250.0"}


def test_known_pressure_and_speed_offsets_are_recovered():
    m = compare(_model_from_data(scale_p=1.1, scale_c=0.8))
    assert m["loading_rms_rel_error"] == pytest.approx(0.1)
    for v in m["loading_rel_error"].values():
        assert v == pytest.approx(0.1)
    speed = dict(m["sound_speed_rel_error"])
    # the virgin c is the loading's slope: it follows P (as its square root), not the branches
    assert speed.pop("1674.0") == pytest.approx(np.sqrt(1.1) * (1 + VIRGIN_MISMATCH) - 1)
    for v in speed.values():
        assert v == pytest.approx(-0.2)


def test_the_tangent_s_sound_speed_is_compared_beside_the_stairs():
    """A model whose static tangent reads 5 % above its stairs' c (and has none at one branch,
    NaN) gets its own error entries, +5 % where the tangent has neighbours; without a tangent
    there are none."""
    model = _model_from_data(scale_c=0.8)
    assert "sound_speed_tangent_rel_error" not in compare(model)
    model.sound_speed_tangent = 1.05 * model.sound_speed
    model.sound_speed_tangent[0] = np.nan
    m = compare(model)
    tangent = m["sound_speed_tangent_rel_error"]
    assert tangent["1674.0"] is None                 # the tangent says nothing at rho0
    for key, value in tangent.items():
        if value is not None:
            assert value == pytest.approx(0.8 * 1.05 - 1.0)
    assert m["sound_speed_rel_error"]["2300.0"] == pytest.approx(-0.2)


def test_absolute_convention_differs_when_solid_densities_differ():
    m = compare(_model_from_data(solid=2650.0))
    # at equal absolute density the model (shifted right by 0.34 %) is softer
    assert all(v < 0 for v in m["loading_rel_error_absolute"].values())


def test_outside_model_range_is_null_never_extrapolated():
    """Above the densest branch there is no model c; between the initial density (the virgin c)
    and the first branch it is interpolated, as between two branches; without a loading that
    reaches the first measured density there is no virgin c, and nothing below the first
    branch."""
    model = _model_from_data()
    model.rho_max = model.rho_max[3:5]             # branches at 2146.8 and 2300 only
    model.sound_speed = model.sound_speed[3:5]
    m = compare(model)
    assert m["sound_speed_rel_error_extrapolated"]["2572.0"] is None
    c0 = np.sqrt(4.577e6 / 65.5)
    for rho, measured in ((1745.6, 852.1), (2086.3, 1721.7)):
        w = (rho - 1674.0) / (2146.8 - 1674.0)
        expected = (1 - w) * c0 + w * 1875.5
        assert m["sound_speed_rel_error"][f"{rho:.1f}"] == pytest.approx(expected / measured - 1,
                                                                      rel=1e-9)
    assert m["sound_speed_rel_error"]["2300.0"] == pytest.approx(0.0, abs=1e-12)
    # a loading that starts above the first measured loading density has no slope from rho0
    model.loading_density = model.loading_density[2:]
    model.loading_pressure = model.loading_pressure[2:]
    m = compare(model)
    for rho in ("1674.0", "1745.6", "2086.3"):
        assert m["sound_speed_rel_error"][rho] is None


def test_the_virgin_sound_speed_is_the_loading_s_first_slope():
    """A model loading P = k (rho - rho0)^2 from its own rho0 = 1689: c0 = sqrt(P(rho1) /
    (rho1 - rho0)) through the first measured loading density (1739.5 x 2650/2641), whatever
    its branches say."""
    rho0, k = 1689.0, 2000.0
    density = np.linspace(rho0, 2300.0, 400)
    model = ModelEos(loading_density=density, loading_pressure=k * (density - rho0) ** 2,
                     rho_max=np.array([1800.0, 2300.0]), sound_speed=np.array([900.0, 2300.0]),
                     solid_density=2650.0, initial_density=rho0, porosity=0.36)
    m = compare(model)
    rho1 = 1739.5 * 2650.0 / 2641.0
    c0 = np.sqrt(k * (rho1 - rho0))
    assert m["sound_speed_initial"]["model_m_s"] == pytest.approx(c0, rel=1e-4)
    assert m["sound_speed_initial"]["through_density_kg_m3"] == pytest.approx(rho1)
    assert m["sound_speed_rel_error"]["1674.0"] == pytest.approx(c0 / 265.2 - 1, rel=1e-3)


def test_report_files(tmp_path):
    model = _model_from_data()
    model.unloading = [(2000.0, np.array([1950.0, 2000.0]), np.array([0.0, 30e6]))]
    write_report(model, tmp_path)
    for name in ("loading.png", "sound_speed.png", "unloading.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert "density_convention" in metrics


def test_the_model_uncertainty_stands_beside_each_error(tmp_path):
    """A band of 5 % of P and 40 m/s: metrics give 0.05 and 40 / c at each measured point, and
    the loading figure gets its log-scale zoom on the measured range."""
    model = _model_from_data()
    model.loading_uncertainty = 0.05 * model.loading_pressure
    model.sound_speed_uncertainty = np.full(len(model.rho_max), 40.0)
    model.uncertainty_sources = ("discretization",)
    m = compare(model)
    assert m["model_uncertainty_sources"] == ["discretization"]
    assert set(m["loading_model_uncertainty"]) == set(m["loading_rel_error"])
    for v in m["loading_model_uncertainty"].values():
        assert v == pytest.approx(0.05)
    d = load_sjobo()
    meas = d.sound_speed.where("measured")
    for (key, v), c in zip(m["sound_speed_model_uncertainty"].items(),
                           d.sound_speed.value[meas]):
        # the virgin c is sqrt(P): half the loading's 5 %
        assert v == pytest.approx(0.025 if key == "1674.0" else 40.0 / c)
    assert compare(_model_from_data())["loading_model_uncertainty"] is None
    write_report(model, tmp_path)
    assert (tmp_path / "loading.png").stat().st_size > 0


def _validation_script(name: str):
    """validation/NAME.py as a module (a script folder, not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "validation" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_readme_tables_are_the_committed_metrics():
    """README's "How close the model is today" tables are generated from the result folders'
    metrics.json (validation/readme_tables.py --write): a rebuilt result without a rewritten
    README fails here."""
    module = _validation_script("readme_tables")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme.split(module.START)[1].split(module.END)[0].strip()
    assert block == module.tables(ROOT).strip()


def test_the_rough_contact_tables_are_its_committed_metrics():
    """validation/results/rough_contact/README.md's four tables are what
    validation/metrics_table.py makes of the folder's metrics.json files (its commands): a
    rebuilt result without a rewritten README fails here."""
    module = _validation_script("metrics_table")
    folder = ROOT / "validation" / "results" / "rough_contact"
    readme = (folder / "README.md").read_text(encoding="utf-8")
    full = module.table([(folder / "runs" / "smooth_L24", "smooth, L/24"),
                         (folder, "rough 2e14, L/24"),
                         (folder / "runs" / "rough_4e14_L24", "rough 4e14, L/24"),
                         (folder / "runs" / "smooth_L32", "smooth, L/32")])
    partial = module.table([(folder / "runs" / "penalty0.4_L24", "penalty 0.4, L/24"),
                            (folder / "runs" / "penalty0.1_L24", "penalty 0.1, L/24"),
                            (folder / "runs" / "rough_L32", "rough 2e14, L/32")],
                           c_points={2146.8, 2300.0})
    closing_partial = module.table(
        [(folder / "runs" / "closing_2e14_u1um_L24", "closing 2e14 / 1 µm, L/24"),
         (folder / "runs" / "closing_2e14_u2um_L24", "closing 2e14 / 2 µm, L/24"),
         (folder / "runs" / "closing_1e14_u2um_L32", "closing 1e14 / 2 µm, L/32")],
        c_points={2146.8, 2300.0})
    closing_full = module.table(
        [(folder / "runs" / "closing_5e13_u2.5um_L24", "closing 5e13 / 2.5 µm, L/24"),
         (folder / "runs" / "closing_1e14_u2um_L24", "closing 1e14 / 2 µm, L/24"),
         (folder / "runs" / "closing_2e14_u4um_L24", "closing 2e14 / 4 µm, L/24")])
    for table in (full, partial, closing_partial, closing_full):
        assert table in readme
