"""Input limits: a run far beyond the machine is refused before any work starts, with the
estimate and the override in one line; the override runs it."""

import time

import pytest
from click.testing import CliRunner

import porous_eos.limits as limits
from porous_eos.cli import cli
from porous_eos.config import load_config
from porous_eos.errors import UserError
from porous_eos.packing.model import Packing

GIB = 2 ** 30


def run(args):
    result = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=True)
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def one_line_error(result):
    lines = result.output.strip().splitlines()
    assert result.exit_code == 2, result.output
    assert len(lines) == 1 and lines[0].startswith("Error: "), result.output
    return lines[0]


@pytest.mark.parametrize("grains, n, tets", [(20, 12, 14739), (80, 24, 99534),
                                             (80, 40, 406113), (12, 10, 8482)])
def test_the_element_estimate_is_within_ten_percent_of_real_meshes(grains, n, tets):
    assert abs(limits.estimate_tets(grains, n) / tets - 1) < 0.10


def test_the_presets_fit_in_a_few_gigabytes():
    # the paper preset's budget is 4 GiB (the speed issue's bar); its estimate rose from 0.6 to
    # 2.7 GB with the static tangent's matrices (limits.py), and must fit a 4 GiB machine
    for preset in ("draft", "standard", "paper"):
        est = limits.estimate(load_config(preset))
        assert est.bytes < 3 * GIB, (preset, est)
        limits.check_run_size(load_config(preset), memory=4 * GIB)


def test_many_grains_raise_the_mesh_to_what_the_smallest_grain_needs():
    est = limits.estimate(load_config(overrides={"packing": {"grains": 20000}}))
    # 20 000 grains in the densest box: L/d = 25.4; three elements across: n >= 77
    assert est.elements_per_box >= 76 and est.tets > 2_000_000


def test_a_packing_gives_the_estimate_its_own_grain_sizes():
    cfg = load_config()
    small = Packing(centers=[[0.1, 0.1, 0.1], [0.5, 0.5, 0.5]], radii=[0.01, 0.1],
                    box_length=1.0)
    est = limits.estimate(cfg, small)
    assert est.grains == 2 and est.elements_per_box == 150   # 3 elements across 0.02 m


def test_the_refusal_names_the_estimate_the_memory_and_the_override():
    cfg = load_config(overrides={"mesh": {"elements_per_box": 400}})
    with pytest.raises(UserError) as err:
        limits.check_run_size(cfg, what="build", memory=16 * GIB)
    msg = str(err.value)
    assert "\n" not in msg
    for part in ("build:", "400", "tets", "GiB", "16.0 GiB", "--no-size-check",
                 "mesh.elements_per_box"):
        assert part in msg, (part, msg)


def test_unloading_workers_multiply_the_memory():
    one = limits.estimate(load_config("standard"))
    four = limits.estimate(load_config("standard", overrides={
        "simulation": {"unloading": {"workers": 4}}}))
    assert four.bytes == 5 * one.bytes


@pytest.mark.parametrize("option, value, key", [
    ("--grains", "1000000000", "packing.grains"),
    ("--elements-per-box", "2000", "mesh.elements_per_box")])
def test_absurd_sizes_are_refused_at_once_by_the_schema(tmp_path, option, value, key):
    t0 = time.perf_counter()
    line = one_line_error(run(["build", option, value, "--out", tmp_path / "o.h5",
                               "--no-progress"]))
    assert time.perf_counter() - t0 < 5
    assert key in line and "<=" in line
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def small_machine(monkeypatch):
    """A machine of 16 GiB, whatever this one has."""
    monkeypatch.setattr(limits, "machine_memory", lambda: 16 * GIB)


def test_a_build_too_large_for_the_memory_is_refused_before_any_work(tmp_path, small_machine,
                                                                     monkeypatch):
    import porous_eos.packing as packing_pkg

    def no_packing(*a, **k):
        raise AssertionError("the packing started")

    monkeypatch.setattr(packing_pkg, "pack", no_packing)
    t0 = time.perf_counter()
    line = one_line_error(run(["build", "--elements-per-box", "300", "--out",
                               tmp_path / "o.h5", "--no-progress"]))
    assert time.perf_counter() - t0 < 5
    assert "GiB" in line and "--no-size-check" in line and "16.0 GiB" in line
    assert list(tmp_path.iterdir()) == []


class Reached(UserError):
    pass


def test_no_size_check_lets_the_build_start(tmp_path, small_machine, monkeypatch):
    import porous_eos.packing as packing_pkg

    def reached(*a, **k):
        raise Reached("the packing started")

    monkeypatch.setattr(packing_pkg, "pack", reached)
    line = one_line_error(run(["build", "--elements-per-box", "300", "--no-size-check",
                               "--out", tmp_path / "o.h5", "--no-progress"]))
    assert "the packing started" in line


def test_mesh_and_simulate_check_the_packing_they_read(tmp_path, small_machine, monkeypatch):
    import porous_eos.meshing as meshing_pkg
    packing = Packing(centers=[[0.1, 0.1, 0.1], [0.5, 0.5, 0.5]], radii=[0.001, 0.1],
                      box_length=1.0)
    packing.save(tmp_path / "p.h5")

    def reached(*a, **k):
        raise Reached("the meshing started")

    monkeypatch.setattr(meshing_pkg, "mesh_packing", reached)
    for cmd, out in (("mesh", "m.vtu"), ("simulate", "s.h5")):
        line = one_line_error(run([cmd, tmp_path / "p.h5", "--out", tmp_path / out,
                                   "--no-progress"]))
        assert f"{cmd}:" in line and "1500" in line and "--no-size-check" in line, line
        line = one_line_error(run([cmd, tmp_path / "p.h5", "--out", tmp_path / out,
                                   "--no-size-check", "--no-progress"]))
        assert "the meshing started" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.h5"]


def test_pack_checks_the_run_its_packing_leads_to_and_the_override_packs(tmp_path,
                                                                         monkeypatch):
    monkeypatch.setattr(limits, "machine_memory", lambda: 2 ** 20)   # 1 MiB
    line = one_line_error(run(["pack", "--grains", "12", "--out", tmp_path / "p.h5",
                               "--no-progress"]))
    assert "pack:" in line and "--no-size-check" in line
    assert not (tmp_path / "p.h5").exists()
    result = run(["pack", "--grains", "12", "--no-size-check", "--out", tmp_path / "p.h5",
                  "--no-progress"])
    assert result.exit_code == 0, result.output
    assert Packing.load(tmp_path / "p.h5").n == 12


def test_the_machine_memory_is_known_here():
    memory = limits.machine_memory()
    assert memory is None or memory > 2 ** 28
