"""Figures of an EOS file: three PNGs with their axes in units, from the API and the CLI."""

import matplotlib.image as mpimg
import numpy as np
import pytest
from click.testing import CliRunner

from porous_eos.branches import synthetic_branches
from porous_eos.cli import cli
from porous_eos.config import load_config
from porous_eos.fit import fit_branches
from porous_eos.packing.model import Packing
from porous_eos.plots import plot_eos_file
from porous_eos.table import read_eos_file, write_eos_file

NAMES = ["loading_unloading.png", "sound_speed.png", "energy_balance.png"]


@pytest.fixture(scope="module")
def eos_path(tmp_path_factory):
    cfg = load_config("draft")
    branches = synthetic_branches(points=300, noise=0.01)
    tables = fit_branches(branches, cfg.fit)
    packing = Packing(centers=[[0.1, 0.1, 0.1]], radii=[0.1], box_length=1.0, seed=0)
    path = tmp_path_factory.mktemp("plots") / "sand.h5"
    write_eos_file(path, config=cfg, packing=packing, mesh_summary={}, branches=branches,
                   tables=tables)
    return path


def test_plot_writes_three_pngs(eos_path, tmp_path):
    paths = plot_eos_file(eos_path, tmp_path / "figs")
    assert [p.name for p in paths] == NAMES
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        img = mpimg.imread(p)
        assert img.shape[0] > 300 and img.shape[1] > 400
        assert np.std(img[..., :3]) > 0.05          # something is drawn, not a blank canvas


def test_axes_carry_units(eos_path, tmp_path, monkeypatch):
    import matplotlib.pyplot as plt
    labels = []
    real_close = plt.close

    def record(fig=None):
        if fig is not None and hasattr(fig, "axes"):
            labels.extend((ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes)
        real_close(fig)

    monkeypatch.setattr(plt, "close", record)
    plot_eos_file(read_eos_file(eos_path), tmp_path)
    assert labels == [("density ρ (kg/m$^3$)", "pressure P (MPa)"),
                      ("peak density ρ$_{max}$ (kg/m$^3$)", "bulk sound speed c (m/s)"),
                      ("time t (µs)", "energy (kJ)")]


def test_plot_command(eos_path, tmp_path):
    res = CliRunner().invoke(cli, ["plot", str(eos_path), "--out", str(tmp_path / "f")])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in (tmp_path / "f").iterdir()) == sorted(NAMES)
    res = CliRunner().invoke(cli, ["plot", str(tmp_path / "nothing.h5")])
    assert res.exit_code == 2 and "no such file" in res.output
