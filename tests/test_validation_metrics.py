"""SJOBO data and the validation metrics: the arithmetic checked on models with known errors."""

import json

import numpy as np
import pytest

from porous_eos.validation.sjobo import ModelEos, compare, load_sjobo, write_report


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


@pytest.mark.parametrize("solid", [2641.0, 2650.0])
def test_model_equal_to_data_has_zero_error_on_the_relative_convention(solid):
    m = compare(_model_from_data(solid=solid))
    assert m["loading_rms_rel_error"] == pytest.approx(0.0, abs=1e-12)
    assert all(abs(v) < 1e-12 for v in m["sound_speed_rel_error"].values())
    assert set(m["loading_rel_error"]) == {"1739.5", "1873.8", "1997.0", "2143.8", "2250.0"}


def test_known_pressure_and_speed_offsets_are_recovered():
    m = compare(_model_from_data(scale_p=1.1, scale_c=0.8))
    assert m["loading_rms_rel_error"] == pytest.approx(0.1)
    for v in m["loading_rel_error"].values():
        assert v == pytest.approx(0.1)
    for v in m["sound_speed_rel_error"].values():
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
    assert tangent["1674.0"] is None                 # its only neighbour below is NaN
    for key, value in tangent.items():
        if value is not None:
            assert value == pytest.approx(0.8 * 1.05 - 1.0)
    assert m["sound_speed_rel_error"]["2300.0"] == pytest.approx(-0.2)


def test_absolute_convention_differs_when_solid_densities_differ():
    m = compare(_model_from_data(solid=2650.0))
    # at equal absolute density the model (shifted right by 0.34 %) is softer
    assert all(v < 0 for v in m["loading_rel_error_absolute"].values())


def test_outside_model_range_is_null_never_extrapolated():
    model = _model_from_data()
    model.rho_max = model.rho_max[3:]
    model.sound_speed = model.sound_speed[3:]
    m = compare(model)
    assert m["sound_speed_rel_error"]["1674.0"] is None
    assert m["sound_speed_rel_error"]["2300.0"] == pytest.approx(0.0, abs=1e-12)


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
        assert v == pytest.approx(40.0 / c)
    assert compare(_model_from_data())["loading_model_uncertainty"] is None
    write_report(model, tmp_path)
    assert (tmp_path / "loading.png").stat().st_size > 0


def test_the_readme_tables_are_the_committed_metrics():
    """README's "How close the model is today" tables are generated from the result folders'
    metrics.json (validation/readme_tables.py --write): a rebuilt result without a rewritten
    README fails here."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("readme_tables",
                                                  root / "validation" / "readme_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    readme = (root / "README.md").read_text(encoding="utf-8")
    block = readme.split(module.START)[1].split(module.END)[0].strip()
    assert block == module.tables(root).strip()
