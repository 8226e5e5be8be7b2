"""Jamming and insertion against the known physics of random packings.

Monodisperse hard spheres grown by Lubachevsky–Stillinger jam at phi_J = 0.634-0.65 depending on
the growth rate (Skoge et al. 2006; Baranau & Tallarek 2014), with an isostatic contact network
(mean coordination 6 without rattlers). The insertion of paper section 3.4 must pass 0.70.
"""

import dataclasses

import numpy as np
import pytest

from porous_eos.config import load_config
from porous_eos.packing import pack
from porous_eos.packing.grading import mass_median_diameter


def packing_config(**over):
    cfg = load_config("paper").packing
    grading = over.pop("grading", None)
    if grading:
        cfg = dataclasses.replace(cfg, grading=dataclasses.replace(cfg.grading, **grading))
    return dataclasses.replace(cfg, **over)


def assert_jammed(p):
    p.check_overlaps(rel_tol=0.0)
    assert p.stats["stop_reason"] == "jammed"
    assert p.stats["reduced_pressure"] > 1e6
    assert 0.63 <= p.packing_fraction <= 0.66
    s = p.summary()
    # isostatic backbone: 2 x 3 degrees of freedom per grain -> z = 6 (a finite-pressure
    # packing has a few contacts more or less at the contact tolerance)
    assert 5.6 < s["coordination_without_rattlers"] < 6.4
    assert s["rattlers"] < 0.08 * p.n


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_80_equal_spheres_jam_in_the_random_close_packing_range(seed):
    p = pack(packing_config(grains=80, seed=seed))
    assert_jammed(p)
    # the physical size: diameter d50 = 0.5 mm
    np.testing.assert_allclose(2 * p.radii, 0.5e-3, rtol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_640_equal_spheres_jam_in_the_random_close_packing_range(seed):
    assert_jammed(pack(packing_config(grains=640, seed=seed)))


@pytest.mark.slow
def test_insertion_reaches_0_70_as_in_fig_9():
    cfg = packing_config(grains=80, seed=1, target_fraction=0.70)
    p = pack(cfg)
    p.check_overlaps(rel_tol=0.0)
    assert p.packing_fraction >= 0.70
    h = p.history
    assert h[0, 0] == 80 and 0.63 <= h[0, 1] <= 0.66
    # Fig. 9: fraction rises with every grain added, ever more slowly (smaller holes left)
    assert np.all(np.diff(h[:, 0]) == 1) and np.all(np.diff(h[:, 1]) > 0)
    steps = np.diff(h[:, 1])
    assert steps[: len(steps) // 4].mean() > steps[-len(steps) // 4:].mean()
    assert h[-1, 0] == p.n and h[-1, 1] == pytest.approx(p.packing_fraction, rel=1e-9)
    # the original grains keep their size; every inserted one meets the size criterion
    d = 2 * p.radii
    np.testing.assert_allclose(d[:80], 0.5e-3, rtol=1e-12)
    assert d[80:].min() >= cfg.insertion.min_diameter_ratio * 0.5e-3 * (1 - 1e-12)
    assert d[80:].max() < 0.5e-3


@pytest.mark.slow
def test_lognormal_packing_has_the_requested_d50():
    p = pack(packing_config(grains=300, seed=5,
                            grading=dict(kind="lognormal", d50=0.5e-3, sigma_g=1.3)))
    p.check_overlaps(rel_tol=0.0)
    assert p.stats["stop_reason"] == "jammed"
    # D50 by mass (geotechnical convention) of the packed grains
    assert mass_median_diameter(2 * p.radii) == pytest.approx(0.5e-3, rel=0.05)
    # polydisperse spheres pack a little denser than equal ones
    assert 0.635 < p.packing_fraction < 0.68
