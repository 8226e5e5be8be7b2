"""Configuration: presets resolve, overrides win, bad input is one clear line."""

import subprocess
import sys

import numpy as np
import pytest
import yaml

from porous_eos.config import PRESETS, build_config, describe, load_config, merge
from porous_eos.errors import ConfigError


@pytest.mark.parametrize("preset", PRESETS)
def test_every_preset_resolves(preset):
    cfg = load_config(preset)
    assert cfg.packing.grains >= 2
    assert cfg.material.density == 2650.0


def test_paper_preset_is_the_papers_setup():
    cfg = load_config("paper")
    assert cfg.packing.grains == 80
    assert cfg.mesh.elements_per_box == 40
    assert cfg.material.bulk_modulus == 37.7e9
    assert cfg.material.shear_modulus == 46.9e9
    assert cfg.material.yield_stress == 40e6
    assert cfg.material.hardening == 400e6


def test_sjobo_preset_is_the_committed_calibration_on_its_mesh():
    """The sjobo preset's sigma_y and beta are the committed calibration's (its provenance file),
    fitted with the preset's own mesh, grains and friction; its peaks include SJOBO's measured
    sound-speed densities, relative to the solid."""
    from pathlib import Path

    from porous_eos.validation.sjobo import load_sjobo
    root = Path(__file__).resolve().parents[1]
    provenance = root / "validation" / "results" / "calibration_paper" / "calib_mu0.2_paper.yaml"
    text = provenance.read_text()
    calibrated = yaml.safe_load(text)["material"]
    cfg, paper = load_config("sjobo"), load_config("paper")
    assert cfg.material.yield_stress == pytest.approx(calibrated["yield_stress"], rel=1e-6)
    assert cfg.material.hardening == pytest.approx(calibrated["hardening"], rel=1e-6)
    assert "(80 grains, h = L/40)" in text and cfg.mesh.elements_per_box == 40
    assert cfg.packing == paper.packing and cfg.contact.friction == 0.2
    assert cfg.simulation.unloading == paper.simulation.unloading
    sjobo = load_sjobo()
    speed = sjobo.sound_speed
    measured = sorted(d for d, k in zip(speed.density, speed.kind) if k == "measured")
    # the lowest is SJOBO's initial state, below the packing's initial density: no peak there
    assert measured[0] == sjobo.initial_density
    for density in measured[1:]:
        relative = density * cfg.material.density / sjobo.solid_density
        assert min(abs(np.asarray(cfg.simulation.rho_max) - relative)) < 0.1, density


def test_sjobo_converged_preset_is_the_committed_converged_calibration():
    """sjobo_converged's sigma_y and beta are the converged calibration's (its provenance file),
    on the model that calibration ran: the standard preset with the calibration's config
    (element, stabilization, edge pass, friction); its peaks are sjobo's measured ones."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "validation" / "results" / \
        "calibration_converged"
    provenance = (root / "calib_np05_edges_mu0.2.yaml").read_text()
    assert "--preset standard --config np05_edges_mu0.2.yaml" in provenance
    calibrated = yaml.safe_load(provenance)["material"]
    ran = load_config("standard", user_file=root / "np05_edges_mu0.2.yaml")
    cfg = load_config("sjobo_converged")
    assert cfg.material.yield_stress == pytest.approx(calibrated["yield_stress"], rel=1e-6)
    assert cfg.material.hardening == pytest.approx(calibrated["hardening"], rel=1e-6)
    assert (cfg.fem, cfg.contact, cfg.packing, cfg.mesh) == \
        (ran.fem, ran.contact, ran.packing, ran.mesh)
    assert cfg.fem.element == "tet4_nodal_pressure" and cfg.contact.edge_to_edge
    from porous_eos.validation.sjobo import load_sjobo
    speed = load_sjobo().sound_speed
    measured = sorted(d for d, k in zip(speed.density, speed.kind) if k == "measured")
    for density in measured[1:]:      # the lowest is SJOBO's initial state: no peak there
        relative = density * cfg.material.density / load_sjobo().solid_density
        assert min(abs(np.asarray(cfg.simulation.rho_max) - relative)) < 0.1, density


def test_a_preset_on_a_base_is_the_base_with_its_own_keys_over_it(monkeypatch):
    """sjobo says only what it changes of paper; a preset naming itself through its bases is
    one error line."""
    from porous_eos.config import files
    sjobo, paper = load_config("sjobo"), load_config("paper")
    assert "packing" not in files._package_yaml("sjobo.yaml")
    assert sjobo.packing == paper.packing and sjobo.mesh == paper.mesh
    assert sjobo.simulation.unloading == paper.simulation.unloading
    assert sjobo.simulation.rho_max != paper.simulation.rho_max
    assert sjobo.material.yield_stress != paper.material.yield_stress
    cyclic = {"paper.yaml": {"base": "sjobo"}, "sjobo.yaml": {"base": "paper"}}
    monkeypatch.setattr(files, "_package_yaml", lambda name: dict(cyclic[name]))
    with pytest.raises(ConfigError, match=r"'sjobo' is its own base \(sjobo -> paper -> sjobo\)"):
        files.preset_dict("sjobo")


def test_precedence_defaults_preset_file_overrides(tmp_path):
    user = tmp_path / "u.yaml"
    user.write_text("packing:\n  grains: 33\n  seed: 7\n")
    cfg = load_config("paper", user, {"packing": {"seed": 9}})
    assert cfg.packing.grains == 33          # file beats preset
    assert cfg.packing.seed == 9             # CLI beats file
    assert cfg.mesh.elements_per_box == 40   # preset beats defaults


def test_yaml_round_trip():
    cfg = load_config("standard")
    assert build_config(yaml.safe_load(cfg.to_yaml())) == cfg


def test_config_is_frozen():
    cfg = load_config()
    with pytest.raises(Exception):
        cfg.packing.grains = 3


@pytest.mark.parametrize("override, message", [
    ({"packing": {"grains": -3}}, "packing.grains: -3 must be an integer >= 2"),
    ({"packing": {"grains": 2.5}}, "packing.grains: 2.5 must be an integer"),
    ({"packing": {"grainz": 3}}, "packing.grainz: unknown key"),
    ({"packing": {"grading": {"kind": "bimodal"}}}, "packing.grading.kind: 'bimodal' is not allowed"),
    ({"packing": {"grading": {"d50": 0}}}, "packing.grading.d50: 0 must be a number > 0"),
    ({"material": {"density": "heavy"}}, "material.density: 'heavy' must be a number"),
    ({"mesh": {"cache": "yes"}}, "mesh.cache: 'yes' must be true or false"),
    ({"packing": {"target_fraction": 0.99}}, "packing.target_fraction: 0.99 must be a number"),
])
def test_bad_values_name_key_value_and_rule(override, message):
    with pytest.raises(ConfigError) as err:
        load_config("draft", overrides=override)
    text = str(err.value)
    assert text.startswith(message), text
    assert "\n" not in text


@pytest.mark.parametrize("old, new", [("unloading_method", "method"),
                                      ("unloading_workers", "workers"),
                                      ("unloading_stair_drops", "stair_drops")])
def test_an_old_flat_unloading_key_is_refused_naming_its_new_key(old, new):
    with pytest.raises(ConfigError) as err:
        load_config("draft", overrides={"simulation": {old: 1}})
    assert str(err.value) == f"simulation.{old}: this key is now simulation.unloading.{new}"


def test_unloading_settings_are_one_section():
    unloading = load_config("paper").simulation.unloading
    assert unloading.method == "quasi_static"
    assert unloading.stair_drops == [0.05, 0.05, 0.05, 0.05, 0.2]   # paper preset
    assert unloading.workers == 1                                     # default
    assert not [key for key, _, _ in describe() if key.startswith("simulation.unloading_")]


def test_yaml_number_without_dot_is_a_number():
    cfg = load_config(overrides={"packing": {"grading": {"d50": "5e-4"}}})
    assert cfg.packing.grading.d50 == 5e-4


def test_bad_yaml_file_is_one_line(tmp_path):
    user = tmp_path / "bad.yaml"
    user.write_text("packing: [grains: 3\n")
    with pytest.raises(ConfigError) as err:
        load_config("draft", user)
    assert "not valid YAML" in str(err.value)


def test_every_key_is_documented():
    for key, unit, doc in describe():
        assert doc, key


def test_merge_does_not_modify_inputs():
    a = {"x": {"y": 1}}
    merge(a, {"x": {"y": 2}})
    assert a == {"x": {"y": 1}}


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "porous_eos.cli", *args],
                          capture_output=True, text=True)


def test_cli_config_prints_resolved_yaml():
    res = _cli("config", "--preset", "paper")
    assert res.returncode == 0, res.stderr
    assert yaml.safe_load(res.stdout)["mesh"]["elements_per_box"] == 40


def test_cli_bad_value_is_one_line_exit_2(tmp_path):
    user = tmp_path / "u.yaml"
    user.write_text("packing: {grains: -3}\n")
    res = _cli("config", "--config", str(user))
    assert res.returncode == 2
    assert res.stderr.strip() == "Error: packing.grains: -3 must be an integer >= 2 and <= 20000"
    assert "Traceback" not in res.stderr
