"""LS-DYNA keyword deck: ``*EOS_TABULATED_COMPACTION`` (EOS 8) and ``*MAT_SOIL_AND_FOAM`` (MAT 5).

The deck is an include file: ``*KEYWORD`` ... ``*END``, fixed-width fields, ``$`` comments.

``*EOS_TABULATED_COMPACTION`` (EOSID 1)
    card 1   EOSID GAMA E0 V0 LCC LCT LCK LCID     8 fields of 10 (I10, E10 x3, I10 x4)
    cards 2-3  EV1..EV10    volumetric strain ln(V/V0) = ln(rho0/rho): 0 first, negative in
                            compression, decreasing
    cards 4-5  C1..C10      pressure on the compaction curve
    cards 6-7  T1..T10      the coefficient of the energy term, p = C(EV) + GAMA T(EV) E;
                            porous-eos has no thermal term: T = 0 and GAMA = 0
    cards 8-9  K1..K10      unloading bulk modulus K = rho c^2 at each point
    (cards 2-9: 5 fields of 16, E16). LCC = LCT = LCK = LCID = 0: the tables are in the cards.
    V0 = 1 (the material starts at the initial density rho0, the table's first point).
    Pair it with a material that takes an EOS (e.g. *MAT_PSEUDO_TENSOR, *MAT_NULL).

``*MAT_SOIL_AND_FOAM`` (MID 1), 8 fields of 10
    card 1   MID RO G KUN A0 A1 A2 PC
    card 2   VCR REF
    cards 3-4  EPS1..EPS10  ln(V/V0), as EV above (8 + 2 fields)
    cards 5-6  P1..P10      pressure (8 + 2 fields)
    RO = rho0; KUN = the largest K of the table (LS-DYNA unloads linearly with one modulus, and
    the stiffest keeps its time step safe); G from KUN with Poisson's ratio
    :data:`POISSON_RATIO`; yield surface J2 = A0 + A1 p + A2 p^2 of a cohesionless
    Drucker-Prager cone fitted to Mohr-Coulomb in compression with friction angle
    :data:`FRICTION_ANGLE_DEG` (A0 = A1 = 0, A2 = (6 sin phi / (sqrt 3 (3 - sin phi)))^2);
    PC = 0 (no tension); VCR = 0 (volumetric crushing), REF = 0. That G and A0..A2 are
    assumptions; an EOS file built with ``--strength`` gives them from the RVE's triaxial tests
    instead: G the largest measured, A0 = 0 and A1, A2 fitted to Y(P)^2 / 3.

Curve form (``--points N``, N > 10; N = 10 or no ``--points`` writes the cards above)
    The same two keywords with their tables as ``*DEFINE_CURVE`` load curves of N points each,
    chosen from the fitted curves (``/table/loading``) by the minimax knots of
    :func:`porous_eos.knots.knot_table` (first and last density and the last simulated density
    included), K = rho c(rho)^2 from ``/table/sound_speed`` at the same densities.
    ``*EOS_TABULATED_COMPACTION`` card 1 names LCC = :data:`LC_C`, LCT = :data:`LC_T`,
    LCK = :data:`LC_K` (cards 2-9 are written as zeros: unused when the curves are given); the
    three curves share the abscissa x = -EV = -ln(V/V0) = ln(rho/rho0), 0 at the initial density,
    increasing. ``*MAT_SOIL_AND_FOAM`` card 2 names LCID = :data:`LC_MAT` (cards 3-6 zeros:
    unused when LCID is given), the pressure against EV = ln(V/V0) itself, increasing, i.e. from
    the most compressed point to EV = 0. ``*DEFINE_CURVE``: card 1 LCID SIDR SFA SFO OFFA OFFO
    DATTYP LCINT (8 fields of 10), then one (A, O) pair a line (2 fields of 20, E20.12);
    SFA = SFO = 1, offsets 0, DATTYP = 0, LCINT (the intervals LS-DYNA resamples a curve on) so
    that an interval is no wider than the narrowest gap between points, at least 100.

    What this relies on, from the field descriptions of the LS-DYNA keyword manual as shipped in
    ``ansys-dyna-core`` 0.12.1 (``ansys/dyna/core/keywords/keyword_classes/auto/eos/
    eos_tabulated_compaction.py``, ``.../mat/mat_soil_and_foam.py``, ``.../define/
    define_curve.py``): card 1 of EOS 8 is EOSID GAMA E0 VO LCC LCT LCK LCID; "the abscissa
    values of LCC, LCT and LCK must be negative of the volumetric strain in monotonically
    increasing order, in contrast to the convention in EOS_9", and the definition may extend into
    tension (porous-eos starts at x = 0: no tensile branch). MAT_005 card 2 is VCR REF LCID,
    LCID "load curve ID for pressure as a function of volumetric strain", used instead of
    EPS1.., P1..; PC is the "pressure cutoff for tensile fracture"; KUN the "bulk modulus for
    unloading used for VCR = 0". The sign of MAT_005's LCID abscissa is not stated there: it is
    written as EPS1..EPS10 are (ln(V/V0), negative in compression), the reading of the k2rad
    LS-DYNA-to-OpenRadioss converter too. A user thread ("EOS_TABULATED_COMPACTION",
    LS-DYNA2 Google group, Jan 2021) dates the curve form to R10 and reports EOS 8 curves
    given with negative abscissae (ln(V/V0)) not working, which the "negative of the
    volumetric strain" rule explains. The unloading rule the deck's comments state (straight
    lines of slope K(x_max) from the largest compaction reached down to the cutoff, reloading
    on the same line) is LCK's "tabulated bulk modulus" read as this module's card form always
    has; the search found no page of the manual's EOS 8 remarks to quote: check the first run
    of a deck.

Unit systems: SI (kg, m, s), kg-mm-ms (GPa), g-cm-us (Mbar), t-mm-s (MPa).
"""

from __future__ import annotations

import math

import numpy as np

from ..knots import knot_table
from ._header import comment_lines
from ._fields import int_field as i10
from ._fields import real_field
from ._registry import ExportError, Exporter, register
# the strength (MAT_005's G and yield surface), measured or assumed, shared with the others
from ._strength import (FRICTION_ANGLE_DEG, POISSON_RATIO, assumed_shear_modulus,
                        drucker_prager_beta, granular_strength)

#: Points of the card form (EV1..EV10, EPS1..EPS10); more select the *DEFINE_CURVE form.
CARD_POINTS = 10
#: Most points of the curve form (the knots are chosen from CURVE_CANDIDATES candidates).
MAX_CURVE_POINTS = 200
CURVE_CANDIDATES = 400
#: Load curve IDs of the curve form: EOS 8's C, T, K and MAT_005's pressure curve.
LC_C, LC_T, LC_K, LC_MAT = 101, 102, 103, 104


def e10(x: float) -> str:
    return real_field(x, 10, 3, "lsdyna")


def e16(x: float) -> str:
    return real_field(x, 16, 8, "lsdyna")


def e20(x: float) -> str:
    return real_field(x, 20, 12, "lsdyna")


def _cards16(values, names) -> list[str]:
    out = []
    for start in range(0, len(values), 5):
        chunk = values[start:start + 5]
        out.append("$#" + "".join(f"{n:>16s}" for n in names[start:start + 5])[2:])
        out.append("".join(e16(v) for v in chunk))
    return out


def _cards10(values, names, per_card=8) -> list[str]:
    out = []
    for start in range(0, len(values), per_card):
        out.append("$#" + "".join(f"{n:>10s}" for n in names[start:start + per_card])[2:])
        out.append("".join(e10(v) for v in values[start:start + per_card]))
    return out


def tables_for_deck(tables):
    """(EV, C, K) at the loading knots, SI: EV = ln(rho0/rho), C = P, K = rho c(rho)^2."""
    rho = np.asarray(tables.loading_knot_density, dtype=float)
    ev = np.log(tables.initial_density / rho)
    ev[0] = 0.0 if abs(ev[0]) < 1e-12 else ev[0]
    c = tables.sound_speed_at(rho)
    return ev, np.asarray(tables.loading_knot_pressure, dtype=float), rho * c ** 2


def write(tables, path, system, meta, points: int | None = None) -> None:
    if points is not None and points != CARD_POINTS:
        if not CARD_POINTS < points <= MAX_CURVE_POINTS:
            raise ExportError(f"lsdyna: --points {points}: the cards take exactly "
                              f"{CARD_POINTS}, the *DEFINE_CURVE form {CARD_POINTS + 1} to "
                              f"{MAX_CURVE_POINTS}")
        return _write_curves(tables, path, system, meta, points)
    if len(tables.loading_knot_density) != 10:
        raise ExportError(f"lsdyna: table/loading has {len(tables.loading_knot_density)} points; "
                          "EOS 8 and MAT 5 take exactly 10 (set fit.knots: 10 and rebuild)")
    ev, c_si, k_si = tables_for_deck(tables)
    if ev[0] != 0.0:
        raise ExportError(f"lsdyna: first table density {tables.loading_knot_density[0]:g} "
                          f"kg/m^3 is not the initial density {tables.initial_density:g}; EV1 "
                          "must be 0")
    p = system.pressure
    kun, mat_card, notes = _soil_and_foam_card1(tables, system, k_si)

    lines = ["*KEYWORD"] + comment_lines("$", EXPORTER, system, meta, tables)
    lines += [
        f"$ pressure and bulk modulus in {system.pressure_name}, density in "
        f"{system.density_unit}, EV = ln(V/V0) = ln(rho0/rho), rho0 = "
        f"{system.density(tables.initial_density):.6E} {system.density_unit}",
        "$",
        "$ Tabulated compaction EOS (EOS 8); T = 0 and GAMA = 0: no energy term.",
        "*EOS_TABULATED_COMPACTION",
        "$#   eosid      gama        e0        v0       lcc       lct       lck      lcid",
        i10(1) + e10(0.0) + e10(0.0) + e10(1.0) + i10(0) + i10(0) + i10(0) + i10(0),
    ]
    lines += _cards16(list(ev), [f"ev{i}" for i in range(1, 11)])
    lines += _cards16(list(p(c_si)), [f"c{i}" for i in range(1, 11)])
    lines += _cards16([0.0] * 10, [f"t{i}" for i in range(1, 11)])
    lines += _cards16(list(p(k_si)), [f"k{i}" for i in range(1, 11)])
    lines += ["$"] + (notes or [
        "$ Soil and foam (MAT 5) with the same compaction curve. G (Poisson's ratio "
        f"{POISSON_RATIO:g} on KUN) and",
        f"$ A0..A2 (cohesionless cone, friction angle {FRICTION_ANGLE_DEG:g} deg) are "
        "assumptions, not computed:",
        "$ replace them with measured shear properties. KUN = the largest K of the EOS table."])
    lines += [
        "*MAT_SOIL_AND_FOAM",
        "$#     mid        ro         g       kun        a0        a1        a2        pc",
        mat_card,
        "$#     vcr       ref",
        e10(0.0) + e10(0.0),
    ]
    lines += _cards10(list(ev), [f"eps{i}" for i in range(1, 11)])
    lines += _cards10(list(p(c_si)), [f"p{i}" for i in range(1, 11)])
    lines.append("*END")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _soil_and_foam_card1(tables, system, k_si) -> tuple[float, str, list]:
    """KUN (Pa: the largest K of the table), card 1 of *MAT_SOIL_AND_FOAM in ``system`` and the
    comment lines on its strength. Measured (the EOS file's triaxial tests): G the largest
    measured G (MAT 5 takes one; the stiffest keeps the step safe, as KUN), A0..A2 fitted to
    Y(P). Else G from POISSON_RATIO on KUN and the cone of a cohesionless sand of
    FRICTION_ANGLE_DEG (both assumed, module doc). PC = 0."""
    p = system.pressure
    kun = float(np.max(k_si))
    strength = granular_strength(tables)
    if strength.measured:
        g = float(np.max(strength.shear_modulus))
        a0, a1, a2, error = strength.j2_coefficients()
        notes = [f"$ {line}" for line in strength.lines] + [
            f"$ MAT 5 takes one G: the largest measured, {p(g):.6E} {system.pressure_name}; "
            "J2 = A0 + A1 p + A2 p^2",
            f"$   fitted to Y^2/3 at the Y(P) knots (A0 = 0), largest error of sqrt(3 J2) "
            f"{p(error):.3E} {system.pressure_name}."]
    else:
        g = assumed_shear_modulus(kun, POISSON_RATIO)
        beta = drucker_prager_beta(FRICTION_ANGLE_DEG)
        # A2 multiplies p^2 in J2 = A0 + A1 p + A2 p^2: dimensionless; A1 (pressure) and A0
        # (pressure^2) are zero for a cohesionless sand.
        a0, a1, a2 = 0.0, 0.0, beta ** 2
        notes = None
    card = (i10(1) + e10(system.density(tables.initial_density)) + e10(p(g)) +
            e10(p(kun)) + e10(a0 / system.pressure_factor ** 2) + e10(p(a1)) + e10(a2) +
            e10(0.0))
    return kun, card, notes


def curves_for_deck(tables, points: int):
    """(rho, x, C, K) at ``points`` densities of the fitted curves, SI: x = ln(rho/rho0) =
    -ln(V/V0), C = P on the loading curve, K = rho c(rho)^2. One line if they cannot be
    load curves (x must start at 0 and increase, C must not decrease, K must be positive)."""
    rho_fit = np.asarray(tables.loading_density, dtype=float)
    p_fit = np.asarray(tables.loading_pressure, dtype=float)
    if not (np.all(np.isfinite(rho_fit)) and np.all(np.isfinite(p_fit))):
        raise ExportError("lsdyna: /table/loading holds a value that is not finite")
    if abs(rho_fit[0] - tables.initial_density) > 1e-9 * tables.initial_density:
        raise ExportError(f"lsdyna: the loading curve starts at {rho_fit[0]:g} kg/m^3, not at "
                          f"the initial density {tables.initial_density:g}; x = ln(rho/rho0) "
                          "must start at 0")
    inside = [tables.last_simulated_density] if (
        rho_fit[0] < tables.last_simulated_density < rho_fit[-1]) else []
    kt = knot_table(rho_fit, p_fit, points, max(CURVE_CANDIDATES, 2 * points),
                    breakpoints=inside)
    rho, c_si = np.asarray(kt.x, dtype=float), np.asarray(kt.y, dtype=float)
    if len(rho) != points:
        raise ExportError(f"lsdyna: --points {points}: the loading curve gives only {len(rho)} "
                          "distinct densities")
    x = np.log(rho / tables.initial_density)
    x[0] = 0.0
    if np.any(np.diff(x) <= 0):
        i = int(np.argmax(np.diff(x) <= 0))
        raise ExportError(f"lsdyna: density {rho[i + 1]:g} kg/m^3 does not increase (previous "
                          f"{rho[i]:g}); a load curve's abscissa must increase")
    if np.any(np.diff(c_si) < 0):
        i = int(np.argmax(np.diff(c_si) < 0))
        raise ExportError(f"lsdyna: compaction pressure {c_si[i + 1]:g} Pa at {rho[i + 1]:g} "
                          f"kg/m^3 is below the previous {c_si[i]:g} Pa; the compaction curve "
                          "must not decrease")
    k_si = rho * tables.sound_speed_at(rho) ** 2
    if not np.all(np.isfinite(k_si)) or np.any(k_si <= 0):
        i = int(np.argmax(~(np.isfinite(k_si) & (k_si > 0))))
        raise ExportError(f"lsdyna: unloading bulk modulus rho c^2 = {k_si[i]:g} Pa at "
                          f"{rho[i]:g} kg/m^3; LCK needs a positive modulus")
    return rho, x, c_si, k_si


def _lcint(x) -> int:
    """LCINT of a curve: resampling intervals no wider than its narrowest gap (100 at least)."""
    gap = float(np.min(np.diff(x)))
    return int(min(100000, max(100, math.ceil((x[-1] - x[0]) / gap))))


def _define_curve(lcid, title, abscissa, ordinate, a_name, o_name) -> list[str]:
    lines = [
        "*DEFINE_CURVE_TITLE",
        title,
        "$#    lcid      sidr       sfa       sfo      offa      offo    dattyp     lcint",
        i10(lcid) + i10(0) + e10(1.0) + e10(1.0) + e10(0.0) + e10(0.0) + i10(0) +
        i10(_lcint(abscissa)),
        "$#" + f"{a_name:>20s}"[2:] + f"{o_name:>20s}",
    ]
    lines += [e20(a) + e20(o) for a, o in zip(abscissa, ordinate)]
    return lines


def _write_curves(tables, path, system, meta, points: int) -> None:
    rho, x, c_si, k_si = curves_for_deck(tables, points)
    p = system.pressure
    kun, mat_card, notes = _soil_and_foam_card1(tables, system, k_si)
    pu = system.pressure_name
    c_sys, k_sys = p(c_si), p(k_si)

    lines = ["*KEYWORD"] + comment_lines("$", EXPORTER, system, meta, tables)
    lines += [
        f"$ pressure and bulk modulus in {pu}, density in {system.density_unit}, "
        f"rho0 = {system.density(tables.initial_density):.6E} {system.density_unit}",
        f"$ curve form: {points} points of the fitted curves, rho0 to "
        f"{system.density(rho[-1]):.6E} {system.density_unit}",
        "$ EOS 8 curves: x = -ln(V/V0) = ln(rho/rho0), dimensionless, 0 at rho0, increasing",
        "$ MAT 5 curve: EV = ln(V/V0) = -x, dimensionless, negative in compression, increasing",
        "$",
        f"$ Tension cutoff: PC = 0 {pu} in *MAT_SOIL_AND_FOAM (no tension: the pressure",
        f"$ is not allowed below 0 {pu}). The curves start at rho0 (x = 0): no tensile",
        "$ branch. A material other than MAT 5 that takes this EOS sets its own cutoff.",
        "$ Unloading rule: straight lines, no hysteresis. EOS 8 unloads from the largest",
        f"$ compaction reached, x_max, with the bulk modulus K(x_max) of LCK ({pu})",
        "$ down to the cutoff and reloads on the same line up to the loading curve C (LCC).",
        f"$ MAT 5 (VCR = 0) unloads with its one KUN = {p(kun):.6E} {pu}, the largest K.",
        "$ K = rho c^2 is the slope of porous-eos's curved branches at their top",
        "$ (rho_max): the straight line is right near rho_max, too stiff lower down.",
        "$",
        "$ Tabulated compaction EOS (EOS 8) with load curves LCC, LCT, LCK; T = 0 and",
        "$ GAMA = 0: no energy term. Cards 2-9 are unused with the curves (zeros).",
        "*EOS_TABULATED_COMPACTION",
        "$#   eosid      gama        e0        v0       lcc       lct       lck      lcid",
        i10(1) + e10(0.0) + e10(0.0) + e10(1.0) + i10(LC_C) + i10(LC_T) + i10(LC_K) + i10(0),
    ]
    for name in ("ev", "c", "t", "k"):
        lines += _cards16([0.0] * 10, [f"{name}{i}" for i in range(1, 11)])
    lines += ["$", f"$ C(x): pressure on the compaction curve, {pu}; x dimensionless"]
    lines += _define_curve(LC_C, "porous-eos EOS 8 C: compaction pressure against -ln(V/V0)",
                           x, c_sys, "x", f"c [{pu}]")
    lines += ["$", "$ T(x): coefficient of the energy term, 0 (dimensionless); x "
              "dimensionless"]
    lines += _define_curve(LC_T, "porous-eos EOS 8 T: energy coefficient against -ln(V/V0)",
                           x, np.zeros_like(x), "x", "t")
    lines += ["$", f"$ K(x): unloading bulk modulus rho c^2, {pu}; x dimensionless"]
    lines += _define_curve(LC_K, "porous-eos EOS 8 K: unloading bulk modulus against "
                           "-ln(V/V0)", x, k_sys, "x", f"k [{pu}]")
    lines += ["$"] + (notes or [
        "$ Soil and foam (MAT 5) with the same compaction curve (LCID). G (Poisson's ratio "
        f"{POISSON_RATIO:g} on KUN) and",
        f"$ A0..A2 (cohesionless cone, friction angle {FRICTION_ANGLE_DEG:g} deg) are "
        "assumptions, not computed:",
        "$ replace them with measured shear properties. KUN = the largest K of the curve."])
    lines += [
        "$ Cards 3-6 are unused with LCID (zeros).",
        "*MAT_SOIL_AND_FOAM",
        "$#     mid        ro         g       kun        a0        a1        a2        pc",
        mat_card,
        "$#     vcr       ref      lcid",
        e10(0.0) + e10(0.0) + i10(LC_MAT),
    ]
    lines += _cards10([0.0] * 10, [f"eps{i}" for i in range(1, 11)])
    lines += _cards10([0.0] * 10, [f"p{i}" for i in range(1, 11)])
    ev = -x[::-1]
    ev[-1] = 0.0                                  # not -0.0
    lines += ["$", f"$ P(EV): pressure on the compaction curve, {pu}; EV = ln(V/V0),",
              "$ dimensionless, negative in compression"]
    lines += _define_curve(LC_MAT, "porous-eos MAT 5 pressure against ln(V/V0)",
                           ev, c_sys[::-1], "ev", f"p [{pu}]")
    lines.append("*END")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


EXPORTER = register(Exporter(
    name="lsdyna",
    description="LS-DYNA *EOS_TABULATED_COMPACTION (EOS 8) and *MAT_SOIL_AND_FOAM (MAT 5)",
    suffix=".k", unit_systems=("SI", "kg-mm-ms", "g-cm-us", "t-mm-s"), write=write,
    max_points=CARD_POINTS, points=(CARD_POINTS, MAX_CURVE_POINTS)))
