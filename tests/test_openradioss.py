"""The OpenRadioss deck (/MAT/LAW133 + /EOS/COMPACTION_TAB) read back by a small independent
reader of its fixed-format blocks, number by number in every unit system (factors by hand);
the engine's unloading rule, re-implemented in tests/openradioss_engine.py from
compaction_tab.F90 and driven by the numbers read from the deck, against the simulated
branches of a real EOS file; and the starter's checks, each refusing a table built to fail it."""

import copy
import math
import re
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from openradioss_engine import CompactionTab, Function
from porous_eos import exporters
from porous_eos.branches import synthetic_branches
from porous_eos.cli import cli
from porous_eos.config import load_config
from porous_eos.exporters import ExportError
from porous_eos.exporters.openradioss_checks import check_functions, compaction_meets_solid_line
from porous_eos.exporters.openradioss_tables import law133_functions
from porous_eos.fit import fit_branches
from porous_eos.table import read_tables

#: a real EOS file: the 80-grain standard build (8 quasi-static unloadings) kept in the repository
STANDARD = Path(__file__).resolve().parent / "data" / "standard_tables.h5"
#: the coarse (L/27) half of the `sjobo` build, whose deck the exporter once refused
SJOBO_COARSE = STANDARD.with_name("sjobo_coarse_tables.h5")

# SI per unit of each system, by hand: (mass kg, length m, time s) and (density, pressure, speed)
#   kg/mm^3 = 1e9 kg/m^3; kg/(mm ms^2) = 1/(1e-3 * 1e-6) Pa = 1e9 Pa; mm/ms = 1 m/s
#   g/cm^3 = 1e3 kg/m^3;  g/(cm us^2) = 1e-3/(1e-2 * 1e-12) Pa = 1e11 Pa;  cm/us = 1e4 m/s
#   t/mm^3 = 1e12 kg/m^3; t/(mm s^2) = 1e3/1e-3 Pa = 1e6 Pa;  mm/s = 1e-3 m/s
BASE = {"SI": (1.0, 1.0, 1.0), "kg-mm-ms": (1.0, 1e-3, 1e-3), "g-cm-us": (1e-3, 1e-2, 1e-6),
        "t-mm-s": (1e3, 1e-3, 1.0)}
FACTORS = {"SI": (1.0, 1.0, 1.0), "kg-mm-ms": (1e9, 1e9, 1.0), "g-cm-us": (1e3, 1e11, 1e4),
           "t-mm-s": (1e12, 1e6, 1e-3)}
PRESSURE_NAMES = {"SI": "Pa", "kg-mm-ms": "GPa", "g-cm-us": "Mbar", "t-mm-s": "MPa"}


@pytest.fixture(scope="module")
def tables():
    return read_tables(STANDARD)


# ---- an independent reader of the deck -------------------------------------------------------

def read_deck(text):
    """{keyword line: [data lines]} (comments dropped); a keyword is a line starting with '/'."""
    blocks, current = {}, None
    for line in text.splitlines():
        if line.startswith("#"):
            continue
        if line.startswith("/"):
            current = line.strip()
            assert current not in blocks, f"{current} twice"
            blocks[current] = []
        else:
            assert current is not None, f"data before any keyword: {line!r}"
            blocks[current].append(line)
    return blocks


def cols(line, *widths):
    """The fixed-width fields of a line, as stripped strings."""
    out, at = [], 0
    for w in widths:
        out.append(line[at:at + w].strip())
        at += w
    return out


def function(blocks, fid):
    """(title, x, y) of /FUNCT/fid: pairs of 20-character reals."""
    lines = blocks[f"/FUNCT/{fid}"]
    xy = np.array([[float(v) for v in cols(line, 20, 20)] for line in lines[1:]])
    return lines[0], xy[:, 0], xy[:, 1]


@pytest.fixture(scope="module")
def decks(tables, tmp_path_factory):
    """(starter text, engine text) of the standard file's deck in a unit system, written once."""
    cache = {}

    def deck(units):
        if units not in cache:
            folder = tmp_path_factory.mktemp(units)
            out = exporters.export(tables, "openradioss", folder / "sand_0000.rad", units)
            engine = folder / "sand_0001.rad"
            assert sorted(p.name for p in folder.iterdir()) == ["sand_0000.rad",
                                                                "sand_0001.rad"]
            cache[units] = out.read_text(), engine.read_text()
        return cache[units]
    return deck


def stated_fit_errors(text):
    """Each branch's largest fit error, in the deck's pressure unit, from its comments."""
    return [float(v) for v in re.findall(r"fit error max ([-+.E0-9]+) ", text)]


# ---- parse-back ------------------------------------------------------------------------------

@pytest.mark.parametrize("units", list(FACTORS))
def test_deck_numbers_equal_the_tables(tables, decks, units):
    kg, m, s = BASE[units]
    fd, fp, fv = FACTORS[units]
    starter, engine = decks(units)
    b = read_deck(starter)
    assert starter.startswith("#RADIOSS STARTER") and all(len(x) <= 100 for x in
                                                          starter.splitlines())
    assert list(b)[0] == "/BEGIN" and list(b)[-1] == "/END"
    run, versions, units_in, units_work = b["/BEGIN"]
    assert run == "sand" and cols(versions, 10, 10) == ["2026", "0"]
    for line in (units_in, units_work):
        np.testing.assert_allclose([float(v) for v in cols(line, 20, 20, 20)], [kg, m, s],
                                   rtol=1e-12)

    rho0, rho_s = tables.initial_density, tables.solid_density
    title, rho_line, nu_line, g_line, y_line = b["/MAT/LAW133/1"]
    assert float(rho_line[:20]) * fd == pytest.approx(rho0, rel=1e-11)
    assert [float(v) for v in cols(nu_line, 20, 20)] == [0.3, 0.0]
    assert cols(g_line, 10, 10, 20) == ["201", "", "1.000000000000E+00"]
    assert cols(y_line, 10, 10, 20) == ["202", "", "1.000000000000E+00"]
    title, tmd_line, p_line, c_line, gam_line = b["/EOS/COMPACTION_TAB/1"]
    rho_tmd, c_solid, blank, blank2, iplas = cols(tmd_line, 20, 20, 40, 10, 10)
    assert float(rho_tmd) * fd == pytest.approx(rho_s, rel=1e-11)
    assert float(c_solid) * fv == pytest.approx(math.sqrt(tables.bulk_modulus / rho_s),
                                                rel=1e-11)
    assert (blank, blank2, iplas) == ("", "", "0")
    for line, fid in ((p_line, "101"), (c_line, "102"), (gam_line, "103")):
        assert cols(line, 10, 10, 20) == [fid, "", "1.000000000000E+00"]

    # Pc(rho): the loading curve at each point (the first pressure 0), every branch's rho_max
    title, x, y = function(b, 101)
    assert f"pressure [{PRESSURE_NAMES[units]}]" in title
    rho, pc = x * fd, y * fp
    assert rho[0] == pytest.approx(rho0, rel=1e-11) and y[0] == 0.0
    np.testing.assert_allclose(pc[1:], tables.loading_pressure_at(rho[1:]), rtol=1e-11)
    for rm in tables.branch_rho_max:
        assert np.min(np.abs(rho - rm)) < 1e-9 * rm
    # c(lambda): lambda is each represented branch's zero-pressure density, or where
    # c^2 = 1.1 dPc/drho (the steeper Pc segment at rho_max), whichever is higher; and there
    # c^2 (rho_max - lambda) = Pc
    _, lam, c = function(b, 102)
    lam, c = lam * fd, c * fv
    n_rep = len(stated_fit_errors(starter))
    raised = 0
    for k in range(n_rep):
        rm, rz = tables.branch_rho_max[k], tables.branch_rho_zero[k]
        j = int(np.argmin(np.abs(rho - rm)))
        slope = max((pc[j] - pc[j - 1]) / (rho[j] - rho[j - 1]),
                    (pc[j + 1] - pc[j]) / (rho[j + 1] - rho[j]))
        pc_top = tables.loading_pressure_at(rm)
        expected = max(rz, rm - pc_top / (1.1 * slope))
        raised += expected > rz
        i = int(np.argmin(np.abs(lam - expected)))
        assert lam[i] == pytest.approx(expected, rel=1e-11)
        assert c[i] ** 2 * (rm - lam[i]) == pytest.approx(pc_top, rel=1e-10)
    assert raised == 1                            # the 2704 kg/m^3 branch
    assert lam[-1] == pytest.approx(rho_s, rel=1e-11)
    assert c[-1] == pytest.approx(math.sqrt(tables.bulk_modulus / rho_s), rel=1e-11)
    # gamma(lambda): same abscissae, 0 at both ends, >= 0
    _, lam_g, gam = function(b, 103)
    np.testing.assert_allclose(lam_g * fd, lam, rtol=1e-12)
    assert gam[0] == 0.0 and gam[-1] == 0.0 and np.all(gam >= 0)
    # G(rho) = 3 K (1 - 2 nu) / (2 (1 + nu)) with nu = 0.3: 1.2 K / 2.6; K = rho c^2
    _, rg, g = function(b, 201)
    rg = rg * fd
    np.testing.assert_allclose(g * fp, 1.2 / 2.6 * rg * tables.sound_speed_at(rg) ** 2,
                               rtol=1e-10)
    assert rg[0] == pytest.approx(rho0, rel=1e-11)
    # Y(P) = 6 sin 30 / (3 - sin 30) P = 1.2 P, up to the top of the loading curve
    _, py, yy = function(b, 202)
    np.testing.assert_allclose(yy, 1.2 * py, rtol=1e-11)
    assert py[-1] * fp == pytest.approx(np.max(tables.loading_pressure), rel=1e-11)

    # one brick: a cube of 10 mm, the top four nodes driven, the bottom four fixed
    nodes = {int(line[:10]): [float(v) * m for v in cols(line[10:], 20, 20, 20)]
             for line in b["/NODE"]}
    xyz = np.array([nodes[n] for n in range(1, 9)])
    assert sorted(map(tuple, np.round(xyz / 0.01, 12))) == sorted(
        (i, j, k) for i in (0, 1) for j in (0, 1) for k in (0, 1))
    assert [int(v) for v in cols(b["/BRICK/1"][0], *[10] * 9)] == [1, 1, 2, 3, 4, 5, 6, 7, 8]
    top = [int(v) for v in cols(b["/GRNOD/NODE/2"][1], 10, 10, 10, 10)]
    assert all(nodes[n][2] == pytest.approx(0.01) for n in top)
    assert cols(b["/IMPVEL/1"][1], 10, 10, 10, 10, 10) == ["301", "Z", "0", "0", "2"]
    assert b["/BCS/2"][1].startswith("   110 000")
    # the engine file
    e = read_deck(engine)
    assert "/RUN/sand/1" in e and float(e["/RUN/sand/1"][0]) * s == pytest.approx(3e-3)


def test_the_piston_takes_the_brick_where_the_comments_say(tables, decks):
    starter, _ = decks("kg-mm-ms")
    b = read_deck(starter)
    _, t, v = function(b, 301)
    disp = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])   # mm
    at = [disp[np.argmin(np.abs(t - tk))] for tk in (1.0, 2.0, 3.0)]
    rho = tables.initial_density * 10.0 / (10.0 + np.array(at))
    m = re.search(r"to rho ([-+.E0-9]+), pulled back to rho ([-+.E0-9]+)", starter)
    top = float(m.group(1)) * 1e9
    np.testing.assert_allclose(rho, [top, float(m.group(2)) * 1e9, top], rtol=1e-6)
    # the densest branch below where the compaction curve meets the solid line
    meet = float(re.search(r"RHOMAX_PLASTIC ([-+.E0-9]+)", starter).group(1)) * 1e9
    assert top == pytest.approx(max(r for r in tables.branch_rho_max if r < meet), rel=1e-6)


# ---- the engine's unloading rule against the simulated branches ------------------------------

def engine_from_deck(text):
    b = read_deck(text)
    tmd = float(cols(b["/EOS/COMPACTION_TAB/1"][1], 20)[0])
    scale = [float(cols(line, 10, 10, 20)[2]) for line in b["/EOS/COMPACTION_TAB/1"][2:5]]
    pmin = float(cols(b["/MAT/LAW133/1"][2], 20, 20)[1])
    p_fn = Function(*function(b, 101)[1:], scale=scale[0])
    c_fn = Function(*function(b, 102)[1:], scale=scale[1])
    g_fn = Function(*function(b, 103)[1:], scale=scale[2])
    return CompactionTab(tmd, p_fn, c_fn, g_fn, gscale=scale[2], pmin=pmin)


def engine_reproduces_branches(tables, starter, units, count):
    """Loaded in small steps to each of the first ``count`` branches' rho_max and unloaded, the
    engine (tests/openradioss_engine.py, from the deck's numbers) is each simulated branch
    within the fit error the deck states, and does better than gamma = 0."""
    fd, fp, _ = FACTORS[units]
    eos = engine_from_deck(starter)
    errors = stated_fit_errors(starter)
    assert len(errors) == count
    rho0 = tables.initial_density / fd
    s = np.asarray(tables.shape_s)
    for k, stated in enumerate(errors):
        # the simulated branch: Pc f(s) on s = (rho - rho_zero) / (rho_max - rho_zero)
        rm, rz = tables.branch_rho_max[k] / fd, tables.branch_rho_zero[k] / fd
        state = eos.initial_state(rho0)
        # loading in small steps (an explicit run's), so that lambda follows from step to step
        for rho in np.linspace(rho0, rm, 2001)[1:]:
            p_top = eos.pressure(state, rho)
        pc_file = tables.loading_pressure_at(tables.branch_rho_max[k])
        assert p_top * fp == pytest.approx(pc_file, rel=1e-9)
        truth = pc_file * np.asarray(tables.shape_f[k])              # the simulated branch, Pa
        engine = np.array([eos.pressure(state, rz + si * (rm - rz)) for si in s[::-1]])[::-1]
        worst = float(np.max(np.abs(engine * fp - truth))) / fp
        # the deck states the error with 4 digits; the engine's lambda Newton stops at
        # |residual| <= 1e-6 RHO_TMD (in deck units) and may leave up to that much more
        slack = 5e-4 * stated + 1e-6 * eos.rho_tmd
        assert 0.99 * stated <= worst <= stated + slack, (k, worst, stated)
        # gamma is a least-squares fit, so it does better than gamma = 0, the straight line
        # from (lambda, 0), on these curved branches
        lam = state["lambda"]
        line = np.clip((rz + s * (rm - rz) - lam) / (rm - lam), 0.0, 1.0) * pc_file
        rms = lambda e: float(np.sqrt(np.mean(e ** 2)))          # noqa: E731
        assert rms(engine * fp - truth) < 0.9 * rms(line - truth)
    return eos


@pytest.mark.parametrize("units", ["SI", "g-cm-us"])
def test_engine_rule_reproduces_the_simulated_branches_within_their_fit_error(tables, decks,
                                                                              units):
    starter, _ = decks(units)
    # the seventh branch (2854 kg/m^3) is beyond the solid line
    eos = engine_reproduces_branches(tables, starter, units, 6)
    assert eos.iform == 2 and eos.rhomax_plastic * FACTORS[units][0] < tables.branch_rho_max[6]
    assert "rho_max 2.853512E" in starter and "not represented" in starter


def test_a_curve_whose_slope_jumps_gets_knots_on_which_the_engine_root_stays_single(tmp_path):
    """The coarse (L/27) `sjobo` build: its compaction curve ends at 2820 kg/m^3 above the
    solid line and its secant c(lambda) has steps. Every knot of c(lambda) keeps c^2 above the
    compaction slope (the engine's lambda rises with rho), the knots are close enough that
    c^2 (rho - lambda) falls in lambda on every segment, the engine follows lambda from rho0 to
    RHOMAX_PLASTIC without a jump, and unloads each branch within the stated fit error."""
    from porous_eos.exporters.openradioss_checks import interpolate
    tables = read_tables(SJOBO_COARSE)
    fn = law133_functions(tables)
    assert fn.rhomax_plastic > tables.last_simulated_density    # Pc goes on past the data
    lam = fn.c_lam
    assert np.all(np.diff(lam) > 0) and np.all(np.diff(fn.c_value) >= 0)
    assert fn.between_raised[0] > 0                   # the case the raised knots are for
    out = exporters.export(tables, "openradioss", tmp_path / "sjobo_0000.rad", "SI")
    starter = out.read_text()
    eos = engine_reproduces_branches(tables, starter, "SI", len(fn.branches))
    # lambda followed along Pc by the engine (its Newton, from the previous lambda) rises
    # with rho and sits where c^2 (rho - lambda) falls, all the way to RHOMAX_PLASTIC
    state = eos.initial_state(tables.initial_density)
    previous = -np.inf
    for rho in np.linspace(tables.initial_density, fn.rhomax_plastic, 4001)[1:-1]:
        eos.pressure(state, rho)
        root = state["lambda"]
        c, c_prime = interpolate(fn.c_lam, fn.c_value, root)
        pc, slope = interpolate(fn.p_rho, fn.p_value, rho)
        assert root >= previous and c * c > slope, rho
        assert 2.0 * c * c_prime * (rho - root) < c * c, rho
        assert c * c * (rho - root) == pytest.approx(pc, rel=1e-6), rho
        previous = root


@pytest.mark.parametrize("noise", [0.0, 0.005])
def test_straight_branches_give_gamma_zero_and_the_tangent_speed(tmp_path, noise):
    # synthetic straight unloading lines (branches.synthetic_branches): f(s) = s, so gamma = 0
    # and the secant speed is the line's slope c(rho_max), known in closed form; with noise the
    # best gamma may be slightly negative, and the branch is still the engine's straight line
    cfg = load_config("draft")
    branches = synthetic_branches(points=800, noise=noise, seed=5,
                                  rho_max=(1900.0, 2100.0, 2300.0, 2500.0))
    t = fit_branches(branches, cfg.fit)
    fn = law133_functions(t)
    assert len(fn.branches) == 4
    for b in fn.branches:
        # the exponential departs from its chord by gamma / 8 of Pc at most (small gamma): the
        # fitted shapes (monotone bins, a tail continued to zero) are straight to 1 %
        assert 0.0 <= b.gamma < 0.08 and abs(b.gamma_best) < 0.08
        assert b.c_secant == pytest.approx(300.0 + 1.2 * (b.rho_max - 1650.0), rel=0.02)
    out = exporters.export(t, "openradioss", tmp_path / "s_0000.rad")
    assert read_deck(out.read_text())["/END"] == []


# ---- the starter's checks --------------------------------------------------------------------

def _bad_copy(tmp_path, edit):
    path = tmp_path / "bad.h5"
    shutil.copyfile(STANDARD, path)
    with h5py.File(path, "r+") as f:
        edit(f)
    return path


def _concave(f):
    s = f["table/unloading/shape_s"][()]
    shape = f["table/unloading/shape_f"][()]
    shape[2] = np.sqrt(s)
    f["table/unloading/shape_f"][...] = shape


def _rho_zero(values):
    def edit(f):
        z = f["table/unloading/branch_rho_zero"][()]
        for i, value in values.items():
            z[i] = value
        f["table/unloading/branch_rho_zero"][...] = z
    return edit


def _attr(name, value):
    def edit(f):
        f["table/loading"].attrs[name] = value
    return edit


@pytest.mark.parametrize("edit, expected", [
    (_attr("solid_density", 1600.0), "'RHO_TMD MUST BE GREATER THAN INITIAL DENSITY': RHO_TMD "
                                     "= 1600 kg/m^3"),
    # a solid this soft leaves the curve far above its line: no meeting near the table
    (_attr("bulk_modulus", 2650.0 * 2000.0 ** 2), "the compaction curve ends its simulated "
                                                  "range at 2820.03 kg/m^3 1.18e+09 Pa above "
                                                  "the solid line"),
    (_concave, "'GAMMA(RHO) MUST BE POSITIVE': the branch rho_max = 2257.38 kg/m^3 fits "
               "gamma = -"),
])
def test_a_table_failing_a_starter_check_is_refused_in_one_line(tmp_path, edit, expected):
    bad = _bad_copy(tmp_path, edit)
    out = tmp_path / "deck" / "x_0000.rad"
    res = CliRunner().invoke(cli, ["export", str(bad), "--format", "openradioss", "--out",
                                   str(out)])
    assert res.exit_code == 2, res.output
    assert res.output.strip().count("\n") == 0 and expected in res.output, res.output
    assert not (tmp_path / "deck").exists() or list((tmp_path / "deck").iterdir()) == []


@pytest.mark.parametrize("rho_zero", [2140.0, 2050.0])
def test_a_branch_whose_secant_c_would_fall_gets_its_lambda_raised(tmp_path, tables, rho_zero):
    """Branch 2's zero-pressure density moved up (a steeper secant than branch 3's) or down
    (below branch 1's lambda): the starter needs c(lambda) non-decreasing with increasing
    lambda, so the next branch's lambda is raised until its c is the previous one's; the deck is
    written, c(lambda) and lambda increase, and the raised branch says its lambda."""
    fn = law133_functions(read_tables(_bad_copy(tmp_path, _rho_zero({2: rho_zero}))))
    check_functions(fn)
    assert np.all(np.diff(fn.c_lam) > 0) and np.all(np.diff(fn.c_value) >= 0)
    secants = [b.c_secant for b in fn.branches]
    assert np.all(np.diff(secants) >= 0)
    raised = [b for b in fn.branches if b.lam > b.rho_zero]
    assert raised, "no lambda was raised"
    for b in raised:
        # raised to exactly the previous branch's c (or by LAMBDA_MARGIN, as before)
        k = fn.branches.index(b)
        assert k > 0 and (b.c_secant == pytest.approx(fn.branches[k - 1].c_secant, rel=1e-8)
                          or b.rho_max > 2600.0)


def test_a_branch_whose_lambda_reaches_rho_tmd_is_left_out_and_said(tmp_path):
    """The 2704 kg/m^3 branch's zero-pressure density moved to 2660 kg/m^3, above RHO_TMD: the
    engine takes min(lambda, RHO_TMD), so the branch cannot be represented; the deck leaves it
    out with the reason, and the rest passes every check."""
    fn = law133_functions(read_tables(_bad_copy(tmp_path, _rho_zero({5: 2660.0}))))
    check_functions(fn)
    assert len(fn.branches) == 5 and all(b.lam < fn.rho_tmd for b in fn.branches)
    (reason,) = [why for rho, why in fn.left_out if rho == pytest.approx(2704.4455, abs=1e-3)]
    assert "its lambda 2660 kg/m^3 is at or above RHO_TMD 2650 kg/m^3" in reason


def test_the_committed_standard_build_exports_an_openradioss_deck(tmp_path):
    """validation/results/standard/standard.h5: its branches' secant c falls from 2279 to 2423
    kg/m^3 (1539 to 1482 m/s), which the starter refused until the later branch's lambda was
    raised; the deck now passes every check."""
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    built = read_tables(root / "validation" / "results" / "standard" / "standard.h5")
    fn = law133_functions(built)
    check_functions(fn)
    assert len(fn.branches) == 7
    out = exporters.export(built, "openradioss", tmp_path / "std_0000.rad", "kg-mm-ms")
    assert "c below the previous branch's" in out.read_text()


@pytest.mark.parametrize("p_before, capped", [(1.2e9, False), (0.8e9, True)])
def test_a_curve_left_above_the_solid_line_goes_on_straight_to_meet_it(p_before, capped):
    """Pc still above the solid line at the last simulated density (pores left), with the
    table's extension parallel to the line: beyond it Pc goes on with its own last slope (no
    kink), or with the grains' bulk response K / rho_last where its own is steeper, to the
    line, where the starter's Newton then finds RHOMAX_PLASTIC with a slope below c_solid^2."""
    from porous_eos.exporters.openradioss_tables import meet_extension
    k, rho_tmd, rho_last = 37.7e9, 2650.0, 2820.0
    c2 = k / rho_tmd
    p_last = c2 * (rho_last - rho_tmd) + 3.6e7            # 36 MPa above the line
    x = np.array([1700.0, 2400.0, 2700.0, rho_last, 2823.0, 2915.0])
    y = np.array([0.0, 2e8, p_before, p_last, p_last + c2 * 3.0, p_last + c2 * 95.0])
    own = (p_last - p_before) / (rho_last - 2700.0)
    slope = k / rho_last if capped else own
    assert (own > k / rho_last) == capped
    ex, ey, meet = meet_extension(x, y, rho_last, rho_tmd, k)
    assert meet == pytest.approx(rho_last + 3.6e7 / (c2 - slope)) and ex[-1] == meet
    assert ey[-1] == pytest.approx(c2 * (meet - rho_tmd))              # on the solid line
    np.testing.assert_array_equal(ex[:4], x[:4])
    np.testing.assert_array_equal(ey[:4], y[:4])
    assert ex[4] == 2823.0 and ey[4] == pytest.approx(p_last + slope * 3.0)  # moved onto it
    assert compaction_meets_solid_line(ex, ey, rho_tmd, np.sqrt(c2)) == pytest.approx(meet)
    # a curve that already crossed the line is left alone
    below = y.copy()
    below[3:] -= 2e8
    assert meet_extension(x, below, rho_last, rho_tmd, k)[2] is None


@pytest.mark.parametrize("attr, value, expected", [
    ("bulk_modulus", 0.0, "'Cunload(RHO_TMD) MUST BE POSITIVE': c_solid = sqrt(K / RHO_TMD)"),
    ("solid_density", 0.0, "'RHO_TMD MUST BE POSITIVE': RHO_TMD = 0 kg/m^3"),
])
def test_tables_the_eos_file_reader_would_refuse_are_refused_by_the_exporter_too(
        tables, tmp_path, attr, value, expected):
    bad = copy.copy(tables)
    setattr(bad, attr, value)
    with pytest.raises(ExportError) as exc:
        exporters.export(bad, "openradioss", tmp_path / "x_0000.rad")
    assert "\n" not in str(exc.value) and expected in str(exc.value)
    assert list(tmp_path.iterdir()) == []


def test_checks_no_table_here_can_fail_refuse_functions_built_to_fail_them(tables):
    fn = law133_functions(tables)
    check_functions(fn)                                           # the real one passes
    # the compaction curve crossing the solid line more steeply than c_solid^2
    with pytest.raises(ExportError, match="UNLOAD MODULUS C_SOLID.*TOO LOW.*dPc/drho = 2e"):
        compaction_meets_solid_line(np.array([1000.0, 3000.0]), np.array([0.0, 4e9]), 2650.0,
                                    1000.0)
    # c(lambda) falling, and its abscissa not increasing
    c = fn.c_value.copy()
    c[3] = 0.5 * c[2]
    with pytest.raises(ExportError, match="'Cunload FUNCTION SHOULD BE MONOTONIC'"):
        check_functions(type(fn)(**{**vars(fn), "c_value": c}))
    lam = fn.c_lam.copy()
    lam[3] = lam[2] - 1.0
    with pytest.raises(ExportError, match="/FUNCT abscissa: c\\(lambda\\) has abscissa"):
        check_functions(type(fn)(**{**vars(fn), "c_lam": lam, "g_lam": lam}))
    # a compaction curve above the solid line and parallel to it never meets it
    with pytest.raises(ExportError, match="starter check RHOMAX_PLASTIC: the compaction curve"):
        compaction_meets_solid_line(np.array([2000.0, 3000.0]), np.array([1e9, 1e9 + 4e9]),
                                    2650.0, 2000.0)
    g = fn.g_value.copy()
    g[-1] = 0.5
    with pytest.raises(ExportError, match="SHOULD DECAY TO 0.0 .*gamma = 0.59"):
        check_functions(type(fn)(**{**vars(fn), "g_value": g}))
    with pytest.raises(ExportError, match="NU: Poisson's ratio 0.5"):
        check_functions(type(fn)(**{**vars(fn), "nu": 0.5}))


def test_export_command_writes_starter_and_engine(tmp_path):
    copy = tmp_path / "sand.h5"
    shutil.copyfile(STANDARD, copy)
    runner = CliRunner()
    res = runner.invoke(cli, ["export", "--list"])
    assert res.exit_code == 0 and re.search(r"openradioss .*units: SI, kg-mm-ms, g-cm-us, "
                                            r"t-mm-s", res.output)
    res = runner.invoke(cli, ["export", str(copy), "--format", "openradioss"])
    assert res.exit_code == 0, res.output
    assert "unloading branches represented" in res.output      # its own summary line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sand.h5", "sand_0000.rad",
                                                           "sand_0001.rad"]
    assert "/RUN/sand/1" in (tmp_path / "sand_0001.rad").read_text()
    res = runner.invoke(cli, ["export", str(copy), "--format", "openradioss", "--units",
                              "t-mm-s", "--out", str(tmp_path / "run" / "x_0000.rad")])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["x_0000.rad", "x_0001.rad"]
    assert read_deck((tmp_path / "run" / "x_0000.rad").read_text())["/BEGIN"][0] == "x"
    res = runner.invoke(cli, ["export", str(copy), "--format", "openradioss", "--units",
                              "mm-mg-ms"])
    assert res.exit_code == 2 and "allowed: SI, kg-mm-ms, g-cm-us, t-mm-s" in res.output
