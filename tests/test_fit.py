"""The fitter against known answers: synthetic branches P = a (rho - rho0)^b with straight
unloading lines of known slope, the reload rule, the solid extension, minimax knots."""

import dataclasses
import itertools

import numpy as np
import pytest

from porous_eos.branches import Branches, Branch, synthetic_branches
from porous_eos.config import build_config, default_dict, load_config, merge
from porous_eos.errors import ConfigError, UserError
from porous_eos.fit import FitError, branch_sound_speed, fit_branches, isotonic_increasing
from porous_eos.knots import knot_table, select_knots

RHO0, A, B = 1650.0, 0.1, 3.0          # P = 0.1 (rho - 1650)^3 Pa: 152 MPa at 2800 kg/m^3
RHO_MAX = (1800.0, 1950.0, 2100.0, 2250.0, 2400.0, 2550.0, 2700.0, 2800.0)


def true_c(rho_max):
    return 300.0 + 1.2 * (np.asarray(rho_max) - RHO0)


def true_p(rho):
    return A * (np.asarray(rho) - RHO0) ** B


@pytest.fixture(scope="module")
def cfg():
    return load_config().fit


@pytest.fixture(scope="module")
def exact(cfg):
    b = synthetic_branches(rho0=RHO0, a=A, b=B, rho_max=RHO_MAX, points=2000)
    return b, fit_branches(b, cfg)


# ---- monotone building blocks ---------------------------------------------------------------

def test_isotonic_regression_pools_violators_into_weighted_means():
    y = np.array([1.0, 3.0, 2.0, 4.0, 0.0])
    w = np.array([1.0, 1.0, 3.0, 1.0, 1.0])
    # hand solution: (3, 2) pool to (3*1 + 2*3)/4 = 2.25; then (4, 0) pool to 2 < 2.25, so all
    # three of 2.25 (w 4), 4, 0 pool: (2.25*4 + 4 + 0) / 6 = 13/6
    expected = np.array([1.0, 13 / 6, 13 / 6, 13 / 6, 13 / 6])
    np.testing.assert_allclose(isotonic_increasing(y, w), expected)
    mono = np.sort(np.random.default_rng(1).normal(size=50))
    np.testing.assert_array_equal(isotonic_increasing(mono), mono)


# ---- loading curve ----------------------------------------------------------------------------

def test_loading_fit_recovers_power_law(exact):
    b, t = exact
    rho = np.linspace(RHO0, 2800.0, 500)
    err = np.abs(t.loading_pressure_at(rho) - true_p(rho))
    assert err.max() < 1e-3 * true_p(2800.0)          # < 0.15 MPa of 152 MPa
    assert np.all(np.diff(t.loading_pressure) >= 0)
    assert t.quality["loading_residual_rel_rms"].value < 1e-4


def test_loading_fit_is_monotone_without_overshoot_on_noisy_data(cfg):
    b = synthetic_branches(rho0=RHO0, a=A, b=B, rho_max=RHO_MAX, points=3000, noise=0.02,
                           seed=4)
    t = fit_branches(b, cfg)
    assert np.all(np.diff(t.loading_pressure) >= 0)
    sim = t.loading_density <= t.last_simulated_density
    assert t.loading_pressure[sim].max() <= b.loading.pressure.max()   # no overshoot
    assert t.loading_pressure.min() >= 0.0
    rho = np.linspace(1900.0, 2800.0, 200)
    # 2% noise of 152 MPa on every sample, averaged over ~15 samples per bin
    assert np.max(np.abs(t.loading_pressure_at(rho) - true_p(rho))) < 0.02 * true_p(2800.0)
    rms = t.quality["loading_residual_rms"].value
    assert rms == pytest.approx(0.02 * true_p(2800.0), rel=0.15)   # the residual is the noise


def test_extension_above_last_density_is_the_solid_bulk_response(exact):
    b, t = exact
    cs2 = b.bulk_modulus / b.solid_density
    assert t.max_density == pytest.approx(1.1 * b.solid_density)
    ext = t.loading_density > t.last_simulated_density
    slope = np.diff(t.loading_pressure[ext]) / np.diff(t.loading_density[ext])
    np.testing.assert_allclose(slope, cs2, rtol=1e-9)
    assert t.sound_speed_at(t.max_density) == pytest.approx(np.sqrt(cs2), rel=1e-12)
    # unloading from above the last branch starts with the tabulated c(rho_max): the solid's at
    # the top of the table, between the last branch's and the solid's below it
    for rm, c2 in ((t.max_density, cs2), (2900.0, t.sound_speed_at(2900.0) ** 2)):
        p = t.unloading_pressure(np.array([rm - 5.0, rm]), rm)
        assert (p[1] - p[0]) / 5.0 == pytest.approx(c2, rel=1e-6)
    assert true_c(2800.0) ** 2 < t.sound_speed_at(2900.0) ** 2 < cs2


# ---- sound speed ------------------------------------------------------------------------------

def test_sound_speed_recovers_known_unloading_slopes(exact):
    b, t = exact
    np.testing.assert_allclose(t.sound_speed_c_raw, true_c(RHO_MAX), rtol=1e-9)
    np.testing.assert_allclose(t.sound_speed_c, true_c(RHO_MAX), rtol=1e-9)
    assert np.all(t.sound_speed_c_error < 1e-6 * t.sound_speed_c)


def test_sound_speed_error_covers_truth_on_noisy_branches(cfg):
    b = synthetic_branches(rho0=RHO0, a=A, b=B, rho_max=RHO_MAX, points=2000, noise=0.005,
                           seed=11)
    t = fit_branches(b, cfg)
    dev = np.abs(t.sound_speed_c_raw - true_c(RHO_MAX))
    assert np.all(dev <= 3.0 * t.sound_speed_c_error)
    assert np.all(t.sound_speed_c_error < 0.1 * t.sound_speed_c_raw)


def test_sound_speed_error_covers_curvature_at_unloading_start(cfg):
    # P = top - s0 d + 5e3 d^2, d = rho_max - rho: the slope falls linearly from s0 = 1e6 m^2/s^2
    # to 0 over the branch, so a straight-line fit underestimates the initial c = 1000 m/s.
    d = np.linspace(0.0, 100.0, 400)
    p = np.maximum(50e6 - 1.0e6 * d + 5.0e3 * d ** 2, 0.0)
    h = Branch(time=np.linspace(0, 1e-5, len(d)), density=2400.0 - d, pressure=p,
                rho_max=2400.0)
    s = branch_sound_speed(h, 0.2, 4)
    c0 = 1000.0
    assert s.c < s.c_half < c0
    assert abs(s.c - c0) <= s.error < 0.1 * c0


@pytest.mark.parametrize("rate_fraction", [0.05, 0.2])
def test_sound_speed_error_covers_the_creep_of_a_state_at_rest(rate_fraction):
    """A loose RVE at rest still creeps: the pressure of each branch point holds its elastic
    drop and the creep since rho_max. With the trend and scatter measured at rho_max in the
    branch (the quasi-static unloading's top hold), the error covers the c that creep gives;
    without them the old error (curvature + regression) claims a c it cannot have."""
    c0, top, span = 1500.0, 5.0e6, 5.0e-6
    d = np.array([0.0, 0.05, 0.1, 0.15, 0.2, 0.8, 1.6]) * top / c0 ** 2   # 20 % in 4 stairs
    t = np.linspace(0.0, span, len(d))
    rate = -rate_fraction * top / span            # Pa/s: the creep over the span, of P
    creeping = Branch(time=t, density=2000.0 - d, pressure=top - c0 ** 2 * d + rate * t,
                      rho_max=2000.0)
    plain = branch_sound_speed(creeping, 0.2, 4)
    assert abs(plain.c - c0) > plain.error     # the creep passes for a stiffer branch
    creeping.attrs.update(top_drift_rate_Pa_s=rate, top_scatter_Pa=0.0)
    measured = branch_sound_speed(creeping, 0.2, 4)
    assert measured.c == plain.c and measured.creep > 0
    assert abs(measured.c - c0) <= measured.error * (1 + 1e-9)   # exactly, for a linear creep
    # a linear creep is all of the error: c^2 less the creep's share of the drop is c0^2
    assert measured.c - measured.creep == pytest.approx(c0, rel=1e-9)
    # a scatter at rest widens it: sqrt(2) s more of the drop may be creep
    creeping.attrs.update(top_scatter_Pa=0.01 * top)
    drop = creeping.pressure[0] - creeping.pressure[measured.points - 1]
    share = (abs(rate) * (t[measured.points - 1] - t[0]) + np.sqrt(2.0) * 0.01 * top) / drop
    assert branch_sound_speed(creeping, 0.2, 4).creep == pytest.approx(
        measured.c * (1 - np.sqrt(1 - share)), rel=1e-12)


def test_sound_speed_made_monotone_when_a_branch_is_softer(cfg):
    speeds = [500.0, 700.0, 650.0, 900.0]                 # third branch softer than second
    b = synthetic_branches(rho0=RHO0, a=A, b=B, rho_max=(1900.0, 2100.0, 2300.0, 2500.0),
                           sound_speed=speeds, points=1000)
    t = fit_branches(b, cfg)
    np.testing.assert_allclose(t.sound_speed_c_raw, speeds, rtol=1e-9)
    assert np.all(np.diff(t.sound_speed_c) >= 0)
    # weighted isotonic regression pools the two violators into their 1/error^2-weighted mean
    w = 1.0 / np.maximum(t.sound_speed_c_error[1:3], 1e-6 * t.sound_speed_c_raw[1:3]) ** 2
    pooled = (w[0] * 700.0 + w[1] * 650.0) / w.sum()
    assert 650.0 < pooled < 700.0
    np.testing.assert_allclose(t.sound_speed_c[1:3], pooled, rtol=1e-9)
    np.testing.assert_allclose(t.sound_speed_c[[0, 3]], [500.0, 900.0], rtol=1e-9)


# ---- unloading surface and the reload rule -----------------------------------------------------

def test_surface_reproduces_each_simulated_branch(exact):
    b, t = exact
    for h in b.unloading:
        rho = h.density[h.pressure > 0]
        err = np.abs(t.unloading_pressure(rho, h.rho_max) - h.pressure[h.pressure > 0])
        assert err.max() < 2e-3 * h.pressure[0]
    assert np.all(np.diff(t.surface_pressure, axis=1) >= -1e-9 * t.surface_pressure.max())


def test_surface_between_branches_lies_between_them(exact):
    b, t = exact
    rho = np.linspace(2200.0, 2250.0, 50)          # below every rho_max compared here
    p_2250 = t.unloading_pressure(rho, 2250.0)
    p_2325 = t.unloading_pressure(rho, 2325.0)     # between the 2250 and 2400 branches
    p_2400 = t.unloading_pressure(rho, 2400.0)
    # a material compacted further holds less pressure at the same density on unloading
    assert np.all(p_2400 <= p_2325 + 1e-6) and np.all(p_2325 <= p_2250 + 1e-6)
    assert np.all(p_2250 <= true_p(rho) * (1 + 1e-3))
    assert t.unloading_pressure(2325.0, 2325.0) == pytest.approx(true_p(2325.0), rel=2e-3)
    assert t.unloading_pressure(2400.0, 2325.0) == pytest.approx(true_p(2400.0), rel=2e-3)


def test_reload_follows_unloading_branch_then_the_loading_curve(exact):
    b, t = exact
    rm = 2400.0
    up = np.linspace(RHO0, rm, 200)
    down = np.linspace(rm, 2300.0, 100)
    reload = np.linspace(2300.0, 2600.0, 300)
    path = np.concatenate([up, down, reload])
    p = t.pressure_along_path(path)
    c = true_c(rm)
    line = np.maximum(true_p(rm) - c ** 2 * (rm - reload), 0.0)
    below = reload <= rm
    p_reload = p[len(up) + len(down):]
    np.testing.assert_allclose(p_reload[below], line[below], atol=2e-3 * true_p(rm))
    np.testing.assert_allclose(p_reload[~below], true_p(reload[~below]),
                               rtol=1e-3, atol=1e-3 * true_p(rm))
    # loading part is the loading curve; unloading part is the branch
    np.testing.assert_allclose(p[:len(up)], true_p(up), atol=1e-3 * true_p(rm))


def test_branch_ending_under_load_is_extended_to_zero(cfg):
    b = synthetic_branches(rho0=RHO0, a=A, b=B, rho_max=(2200.0, 2500.0), points=1000)
    cut = b.unloading[1]
    keep = cut.pressure > 0.4 * cut.pressure[0]
    b.unloading[1] = Branch(time=cut.time[keep], density=cut.density[keep],
                             pressure=cut.pressure[keep], rho_max=cut.rho_max)
    t = fit_branches(b, cfg)
    c = true_c(2500.0)
    assert t.branch_rho_zero[1] == pytest.approx(2500.0 - true_p(2500.0) / c ** 2, abs=0.5)
    assert t.quality["unloading_branches_extrapolated"].value == 1


# ---- knots -------------------------------------------------------------------------------------

def test_minimax_dp_is_optimal_against_brute_force():
    rng = np.random.default_rng(3)
    x = np.sort(rng.uniform(0.0, 1.0, 12))
    x[0], x[-1] = 0.0, 1.0
    y = np.cumsum(rng.uniform(0.0, 1.0, 12))

    def max_err(idx):
        return np.max(np.abs(np.interp(x, x[list(idx)], y[list(idx)]) - y))

    best = min(max_err((0, *mid, 11)) for mid in itertools.combinations(range(1, 11), 3))
    assert max_err(select_knots(x, y, 5)) == pytest.approx(best, rel=1e-12)


def test_knots_beat_equal_spacing_on_a_curved_example():
    # a compaction-like curve: a cubic foot, then a stiff straight solid branch from x = 0.8
    x = np.linspace(0.0, 1.0, 2001)

    def curve(u):
        return np.where(u < 0.8, u ** 3, 0.512 + 10.0 * (u - 0.8))

    k = knot_table(x, curve(x), 10, 300, breakpoints=[0.8])
    assert k.x[0] == 0.0 and k.x[-1] == 1.0 and len(k.x) == 10
    assert k.max_weighted_error < 0.2 * k.equal_spacing_max_weighted_error
    assert k.max_error < 0.2 * k.equal_spacing_max_error
    # the reported error is the real one: check it independently on a much finer grid
    xx = np.linspace(0.0, 1.0, 200001)
    real = np.max(np.abs(np.interp(xx, k.x, k.y) - curve(xx)))
    assert real == pytest.approx(k.max_error, rel=0.01)
    equal = np.linspace(0.0, 1.0, 10)
    real_eq = np.max(np.abs(np.interp(xx, equal, curve(equal)) - curve(xx)))
    assert real_eq == pytest.approx(k.equal_spacing_max_error, rel=0.01)


def test_fit_reports_knot_errors_and_tables_have_ten_points(exact):
    b, t = exact
    assert len(t.loading_knot_density) == 10 and len(t.c_knot_density) == 10
    assert t.loading_knot_density[0] == RHO0
    q = t.quality
    assert q["loading_knot_max_weighted_error"].value < \
        q["loading_equal_spacing_max_weighted_error"].value
    t.check_monotone()


# ---- bad input -------------------------------------------------------------------------------

def test_no_unloading_branch_is_one_line(exact):
    b, _ = exact
    empty = Branches(loading=b.loading, unloading=[], solid_density=2650.0, bulk_modulus=37.7e9)
    with pytest.raises(FitError) as exc:
        fit_branches(empty, load_config().fit)
    assert "\n" not in str(exc.value) and "unloading" in str(exc.value)


def test_branch_that_does_not_unload_is_one_line(exact, cfg):
    b, _ = exact
    flat = Branch(time=[0, 1, 2, 3, 4], density=[2000, 1999, 1998, 1997, 1996],
                   pressure=[5e6] * 5, rho_max=2000.0)
    bad = Branches(loading=b.loading, unloading=[flat], solid_density=2650.0,
                   bulk_modulus=37.7e9)
    with pytest.raises(UserError) as exc:
        fit_branches(bad, cfg)
    assert "\n" not in str(exc.value) and "2000" in str(exc.value)


def test_fit_config_validation_is_one_line():
    data = merge(default_dict(), {"fit": {"knots": 1}})
    with pytest.raises(ConfigError, match=r"fit.knots: 1 must be an integer >= 3"):
        build_config(data)
    data = merge(default_dict(), {"fit": {"sound_speed_drop_fraction": 0.0}})
    with pytest.raises(ConfigError, match="fit.sound_speed_drop_fraction"):
        build_config(data)


def test_branch_without_a_slope_is_left_out_of_the_sound_speed(exact, cfg):
    """An unloading branch whose pressure first rises (noise at a low rho_max) gives no sound
    speed: it is left out and counted in /quality, the others give their exact c."""
    b, truth = exact
    first = b.unloading[0]
    p0, p = first.pressure[0], first.pressure.copy()
    early = p0 - p < 0.4 * (p0 - p.min())       # the first 40 % of the drop rises instead
    p[early] = p0 + 0.3 * (p0 - p[early])
    rising = Branch(time=first.time, density=first.density, pressure=p, rho_max=first.rho_max)
    noisy = Branches(loading=b.loading, unloading=[rising] + b.unloading[1:],
                     solid_density=b.solid_density, bulk_modulus=b.bulk_modulus)
    t = fit_branches(noisy, cfg)
    assert t.quality["sound_speed_branches_skipped"].value == 1
    assert [r for r, _ in t.sound_speed_skipped] == [first.rho_max]
    np.testing.assert_allclose(t.sound_speed_rho_max, [h.rho_max for h in b.unloading[1:]])
    only_rising = Branches(loading=b.loading, unloading=[rising], solid_density=b.solid_density,
                           bulk_modulus=b.bulk_modulus)
    with pytest.raises(FitError, match="no unloading branch gives a sound speed"):
        fit_branches(only_rising, cfg)


def test_branch_ending_under_load_with_a_flat_tail_continues_along_its_secant():
    """An unloading that ends (walls back at the initial box) still under load, its last tenth
    flat within noise: the branch is continued to zero pressure along its secant."""
    from porous_eos.fit import branch_shape
    rho = np.linspace(2000.0, 1900.0, 101)
    p = np.concatenate([np.linspace(10e6, 1e6, 90), np.full(11, 1e6)])
    shape = branch_shape(Branch(time=np.arange(101.0), density=rho, pressure=p, rho_max=2000.0),
                         200, 0.01)
    secant = (10e6 - 1e6) / 100.0
    assert shape.extrapolated
    assert shape.rho_zero == pytest.approx(1900.0 - 1e6 / secant)


def _with_tangent(branch, c):
    """``branch`` with a static tangent at rest of sound speed c (m/s), as
    quasi_static.tangent_at_rest keeps it."""
    attrs = dict(branch.attrs, top_tangent_sound_speed_m_s=float(c))
    return Branch(time=branch.time, density=branch.density, pressure=branch.pressure,
                  rho_max=branch.rho_max, attrs=attrs)


def test_the_tangent_source_takes_each_branch_s_static_tangent(exact, cfg):
    """fit.sound_speed_source 'tangent': c(rho_max) is the branch's tangent c (here 3 % off the
    stairs' slope, so the two sources differ), its error c P / (2 rho c^2); the stairs' fit stays
    the default, with the tangent beside it as c_tangent and its deviation in /quality; a
    branch with no elastic stiffness (rho c^2 below its pressure at rest) gives none, and a
    branch without a tangent is named."""
    b, stairs = exact
    c_t = 1.03 * true_c(RHO_MAX)
    unloading = [_with_tangent(h, c) for h, c in zip(b.unloading, c_t)]
    with_tangent = Branches(loading=b.loading, unloading=unloading,
                            solid_density=b.solid_density, bulk_modulus=b.bulk_modulus)
    tangent_cfg = dataclasses.replace(cfg, sound_speed_source="tangent")
    t = fit_branches(with_tangent, tangent_cfg)
    np.testing.assert_allclose(t.sound_speed_c_raw, c_t, rtol=1e-12)
    p_rest = np.array([h.pressure[0] for h in b.unloading])
    rho_max = np.array([h.rho_max for h in b.unloading])
    np.testing.assert_allclose(t.sound_speed_c_error, p_rest / (2 * rho_max * c_t), rtol=1e-12)
    beside = fit_branches(with_tangent, cfg)
    np.testing.assert_allclose(beside.sound_speed_c_raw, stairs.sound_speed_c_raw, rtol=1e-12)
    np.testing.assert_allclose(beside.sound_speed_c_tangent, c_t, rtol=1e-12)
    assert beside.quality["sound_speed_tangent_rel_deviation_max"].value == \
        pytest.approx(0.03, rel=1e-9)
    # a mechanism: rho c^2 below the pressure at rest
    floppy = np.sqrt(0.5 * p_rest[0] / b.unloading[0].rho_max)
    unloading[0] = _with_tangent(b.unloading[0], floppy)
    t = fit_branches(Branches(loading=b.loading, unloading=unloading,
                              solid_density=b.solid_density, bulk_modulus=b.bulk_modulus),
                     tangent_cfg)
    assert [r for r, _ in t.sound_speed_skipped] == [b.unloading[0].rho_max]
    assert "no elastic stiffness" in t.sound_speed_skipped[0][1]
    with pytest.raises(FitError, match="no static tangent at rest"):
        fit_branches(b, tangent_cfg)
    # a solve that did not converge gives no c either way
    stuck = _with_tangent(b.unloading[1], c_t[1])
    stuck.attrs["top_tangent_converged"] = False
    unloading[1] = stuck
    t = fit_branches(Branches(loading=b.loading, unloading=unloading,
                              solid_density=b.solid_density, bulk_modulus=b.bulk_modulus),
                     cfg)
    assert np.isnan(t.sound_speed_c_tangent[1]) and np.isfinite(t.sound_speed_c_tangent[2])
