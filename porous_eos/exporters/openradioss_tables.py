"""The functions of OpenRadioss ``/EOS/COMPACTION_TAB`` and ``/MAT/LAW133`` from the EOS tables
(SI): the compaction curve Pc(rho), the unloading speed c(lambda) and shape gamma(lambda) indexed
by the zero-pressure density lambda, and G(rho), Y(P): measured by the RVE's triaxial tests when
the EOS file has them, else assumed (exporters/_strength.py).

The engine's unloading from rho_max (common_source/eos/compaction_tab.F90, see openradioss.py)
is P(rho) = Pc(rho_max) (exp(gamma s) - 1) / (exp(gamma) - 1), s = (rho - lambda) / (rho_max -
lambda), with lambda solving c(lambda)^2 (rho_max - lambda) = Pc(rho_max): the curve reaches zero
pressure at lambda and c(lambda) is its secant speed. porous-eos stores each simulated branch as
Pc(rho_max) f(s) with the same s on its zero-pressure density rho_zero (porous_eos/fit.py
branch_shape), so lambda = rho_zero, c(lambda)^2 = Pc(rho_max) / (rho_max - rho_zero) and gamma
is the least-squares fit of (exp(gamma s) - 1) / (exp(gamma) - 1) to f(s). The initial unloading
slope is then c(lambda)^2 gamma / (1 - exp(-gamma)), compared with the file's c(rho_max)^2.
(The linear form, gamma = 0, would need the tangent remap lambda = rho_max - Pc / c(rho_max)^2;
with the curved branches the exponential lies below that tangent, so gamma would fit 0.)

Three departures, all stated in the deck: lambda is raised above rho_zero where c(lambda)^2
would not exceed the compaction curve's slope by LAMBDA_MARGIN (the engine's Newton for lambda
needs a single root), or where c(lambda) would fall below the previous branch's (the starter
wants c non-decreasing; a looser branch whose secant is steeper happens where the branches'
curvature changes); gamma is then fitted with the engine's branch 0 below lambda. c(lambda),
gamma(lambda) get knots from one branch to the next (BETWEEN_POINTS, one at each knot of
Pc(rho), and more where a segment is too coarse) that carry lambda and gamma linearly in
rho_max, raised by the same two rules, so that the engine's lambda(rho) between branches is
known and single (knots_between). And where the compaction curve is still above the solid line
at the last simulated density (the RVE there still holds pores, so its grains are denser than
the solid line's), Pc beyond it goes on straight, with its own last slope (at most the grains'
bulk response K / rho_last), up to where it meets the solid line, instead of the table's
extension of slope c_solid^2, which never meets it (meet_extension).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np
from scipy.optimize import minimize_scalar

from ..knots import knot_table
from ._registry import ExportError
from ._strength import granular_strength

#: Points of Pc(rho) chosen by the minimax knots (plus every branch's rho_max, exactly).
COMPACTION_POINTS = 40
COMPACTION_CANDIDATES = 400
#: Range searched for gamma; the engine clamps gamma to [1e-10, 1e3] (compaction_tab.F90).
GAMMA_BOUNDS = (-50.0, 700.0)
#: c(lambda)^2 at each branch at least (1 + LAMBDA_MARGIN) times the compaction curve's slope
LAMBDA_MARGIN = 0.1
#: Knots of c(lambda), gamma(lambda) from one branch to the next (the branch's included)
BETWEEN_POINTS = 8
#: How often a segment of c(lambda) on which the engine's root would not be single is halved
REFINE_PASSES = 12
#: How far beyond the table's last density (a fraction of it) the compaction curve may be
#: extended to meet the solid line (module doc)
MAX_EXTENSION = 0.05
#: The span (a fraction of the last simulated density) below it over which the compaction
#: curve's own last slope is taken for that extension
OWN_SLOPE_SPAN = 0.005


def unloading_shape(s, gamma: float):
    """(exp(gamma s) - 1) / (exp(gamma) - 1), written without overflow; s itself at gamma = 0."""
    s = np.asarray(s, dtype=float)
    if abs(gamma) < 1e-9:
        return s.copy()
    if gamma > 0:   # over exp(gamma): exp(gamma (s - 1)) (1 - exp(-gamma s)) / (1 - exp(-gamma))
        return np.exp(gamma * (s - 1.0)) * (-np.expm1(-gamma * s)) / (-np.expm1(-gamma))
    return np.expm1(gamma * s) / np.expm1(gamma)


@dataclass
class BranchFit:
    """One simulated branch as the engine's exponential unloading."""
    rho_max: float            # kg/m^3
    pressure: float           # Pc(rho_max), Pa
    lam: float                # lambda: rho_zero or above (see the module doc), kg/m^3
    c_secant: float           # c(lambda), m/s
    gamma: float
    c_file: float             # the EOS file's c(rho_max), m/s
    error_max: float          # Pa, largest |engine - branch| on the branch's s grid
    error_rms: float          # Pa
    rho_zero: float           # the simulated branch's zero-pressure density, kg/m^3
    gamma_best: float         # the least-squares gamma before the engine's clamp at 0
    error_best: float         # Pa, largest error at gamma_best

    @property
    def c_top(self) -> float:
        """sqrt of the engine branch's slope at rho_max: c(lambda) sqrt(gamma / (1 - e^-gamma))."""
        g = self.gamma
        factor = 1.0 if abs(g) < 1e-9 else g / (-np.expm1(-g))
        return float(self.c_secant * np.sqrt(factor))


def fit_branch(s, f, rho_max, rho_zero, lam, pressure, c_file) -> BranchFit:
    """gamma of the engine's branch from ``lam`` fitted (least squares) to the simulated one,
    Pc f(s) on s = (rho - rho_zero) / (rho_max - rho_zero); the engine is 0 below lambda."""
    s, f = np.asarray(s, float), np.asarray(f, float)
    rho = rho_zero + s * (rho_max - rho_zero)
    s_engine = np.clip((rho - lam) / (rho_max - lam), 0.0, 1.0)
    res = minimize_scalar(lambda g: float(np.sum((unloading_shape(s_engine, g) - f) ** 2)),
                          bounds=GAMMA_BOUNDS, method="bounded", options={"xatol": 1e-10})
    best = float(res.x)
    best_error = float(np.max(np.abs(pressure * (unloading_shape(s_engine, best) - f))))
    # the engine takes gamma < 1e-10 as a straight line: a branch that is straight within its
    # noise fits a slightly negative gamma, and is that line (openradioss_checks refuses a
    # branch a line fits much worse: a concave one)
    gamma = max(best, 0.0)
    err = pressure * (unloading_shape(s_engine, gamma) - f)
    return BranchFit(float(rho_max), float(pressure), float(lam),
                     float(np.sqrt(pressure / (rho_max - lam))), gamma, float(c_file),
                     float(np.max(np.abs(err))), float(np.sqrt(np.mean(err ** 2))),
                     float(rho_zero), best, best_error)


@dataclass
class Law133Functions:
    """Everything the deck's functions hold, SI (kg/m^3, Pa, m/s)."""
    rho0: float
    rho_tmd: float
    c_solid: float
    p_rho: np.ndarray         # Pc(rho): density
    p_value: np.ndarray       # Pc(rho): pressure
    foot: float               # the table's pressure at rho0, replaced by 0 (Pa)
    p_error: float            # largest error of Pc(rho) against /table/loading up to rho_last
    c_lam: np.ndarray         # c(lambda): lambda
    c_value: np.ndarray       # c(lambda): m/s
    g_lam: np.ndarray         # gamma(lambda): lambda
    g_value: np.ndarray       # gamma(lambda): 1
    shear_rho: np.ndarray     # G(rho): density
    shear_value: np.ndarray   # G(rho): Pa
    yield_p: np.ndarray       # Y(P): pressure
    yield_value: np.ndarray   # Y(P): von Mises stress, Pa
    nu: float
    rhomax_plastic: float     # where Pc(rho) meets the solid line, kg/m^3
    branches: list = field(default_factory=list)      # BranchFit, represented in the deck
    left_out: list = field(default_factory=list)      # (rho_max, reason) not represented
    strength_lines: tuple = ()  # where G(rho) and Y(P) come from (_strength.granular_strength)
    extended_to: float | None = None  # Pc(rho)'s point added beyond the table (meet_extension)
    between_raised: tuple = (0, 0.0)  # knots between branches whose lambda was raised, and
    #                                   the largest raise (kg/m^3), knots_between


def compaction_function(tables) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Pc(rho) over the whole loading curve: minimax knots plus each branch's rho_max (so that
    Pc(rho_max) is the file's), the first pressure set to 0 (returned as ``foot``: the
    starter takes Pc(rho0) as the initial pressure, and the loading run's start leaves a
    foot of a few MPa that a brick at rest must not have). Also the knots' largest error."""
    rho = np.asarray(tables.loading_density, float)
    p = np.asarray(tables.loading_pressure, float)
    inside = [x for x in [tables.last_simulated_density, *tables.branch_rho_max]
              if rho[0] < x < rho[-1]]
    kt = knot_table(rho, p, COMPACTION_POINTS, COMPACTION_CANDIDATES, breakpoints=inside)
    x = np.union1d(kt.x, np.asarray(inside, float))
    y = np.interp(x, rho, p)
    dense = np.union1d(np.linspace(rho[0], rho[-1], 20 * COMPACTION_CANDIDATES), rho)
    error = float(np.max(np.abs(np.interp(dense, x, y) - np.interp(dense, rho, p))))
    foot = float(y[0])
    y[0] = 0.0
    return x, y, foot, error


def meet_extension(p_rho, p_value, rho_last, rho_tmd, bulk_modulus):
    """(p_rho, p_value, the meeting density or None): where Pc(rho) is still above the solid
    line at the last simulated density ``rho_last`` (pores left: the grains are denser than the
    solid line's), Pc beyond rho_last goes on straight to where it meets the solid line,
    instead of the table's extension, whose slope c_solid^2 never meets it (and on which the
    starter's Newton for RHOMAX_PLASTIC diverges). Its slope is the simulated curve's own last
    slope, capped by the grains' bulk response at that porosity, K / rho_last (< c_solid^2):
    without a kink in Pc, the engine's lambda needs none (a steeper Pc needs a lambda jump
    there, on which its Newton has no single root). Knots between (a branch's rho_max) are
    put on that line. One line where the meeting point lies more than MAX_EXTENSION beyond
    rho_last."""
    c2 = bulk_modulus / rho_tmd
    p_last = float(np.interp(rho_last, p_rho, p_value))
    gap = p_last - c2 * (rho_last - rho_tmd)
    if not gap > 0:
        return p_rho, p_value, None
    x = np.asarray(p_rho, float)
    slope, _ = extension_slope(p_rho, p_value, rho_last, bulk_modulus)
    meet = rho_last + gap / (c2 - slope)
    if meet > (1.0 + MAX_EXTENSION) * rho_last:
        raise ExportError(
            f"openradioss: the compaction curve ends its simulated range at {rho_last:g} kg/m^3 "
            f"{gap:.4g} Pa above the solid line P = c_solid^2 (rho - RHO_TMD), RHO_TMD = "
            f"{rho_tmd:g} kg/m^3, and would meet it only at {meet:g} kg/m^3, more than "
            f"{MAX_EXTENSION:.0%} beyond; the starter needs them to meet (simulate further: "
            "simulation.target_density)")
    x = np.concatenate([x[x < rho_last], [rho_last], x[(x > rho_last) & (x < meet)], [meet]])
    y = np.where(x <= rho_last, np.interp(x, p_rho, p_value), p_last + slope * (x - rho_last))
    return x, y, float(meet)


def extension_slope(p_rho, p_value, rho_last, bulk_modulus) -> tuple[float, str]:
    """The slope of Pc(rho) beyond the last simulated density (meet_extension), and what it
    is: the curve's own last slope, the secant over at least OWN_SLOPE_SPAN below rho_last (a
    knot just below it, a branch's rho_max, leaves a last segment too short to give it),
    capped at the grains' bulk response K / rho_last."""
    x = np.asarray(p_rho, float)
    before = x[x <= (1.0 - OWN_SLOPE_SPAN) * rho_last]
    bulk = bulk_modulus / rho_last
    if before.size:
        own = ((float(np.interp(rho_last, p_rho, p_value))
                - float(np.interp(before[-1], p_rho, p_value))) / (rho_last - before[-1]))
        if 0 < own <= bulk:
            return own, "the curve's own last slope"
        if own > bulk:
            return bulk, "the grains' bulk response K / rho there (the curve's own is steeper)"
    return bulk, "the grains' bulk response K / rho there (the curve has no rising slope there)"


def slope_envelope(x, y):
    """(x, S): a continuous piecewise-linear S(rho) >= the slope of the piecewise-linear (x, y)
    everywhere, through the larger of the two slopes at each knot. lambda's floor follows it
    (_lambda_floor): on the slope itself, which jumps at each knot, lambda would jump too, and
    no knots of c(lambda) close enough could keep the engine's root single across the jump."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    slopes = np.diff(y) / np.diff(x)
    return x, np.concatenate([[slopes[0]], np.maximum(slopes[:-1], slopes[1:]), [slopes[-1]]])


def _lambda_floor(r, pc, slope, c_previous, lam_previous, margin=LAMBDA_MARGIN) -> float:
    """The least lambda a knot at rho_max = r (Pc = pc, compaction slope ``slope``) may have:
    c(lambda)^2 = pc / (r - lambda) at least (1 + margin) slope (the engine's Newton
    keeps a single root where the unloading line is stiffer than the loading), at least the
    previous knot's c (the starter wants c non-decreasing; a hair above it against rounding),
    and above the previous knot's lambda (c(lambda) is a function)."""
    floor = r - pc / ((1.0 + margin) * slope) if slope > 0 else -np.inf
    if c_previous > 0:
        floor = max(floor, r - pc / (c_previous ** 2 * (1.0 + 1e-9)))
    return max(floor, np.nextafter(lam_previous, np.inf))


def knots_between(anchor_a, anchor_b, p_rho, p_value, envelope, c_start, lam_start,
                  fixed_end=False):
    """Knots (lambda, c, gamma) after the anchor (rho_max, lambda, gamma) ``anchor_a`` (a branch,
    already a knot with c = c_start, lambda = lam_start) up to and with ``anchor_b`` (the next
    branch, or (RHOMAX_PLASTIC, RHO_TMD) with its c fixed: ``fixed_end``), and how much each
    knot between that had its lambda raised was raised (kg/m^3).

    lambda and gamma go linearly in rho_max on BETWEEN_POINTS knots plus one at every knot of
    Pc(rho), each with c(lambda)^2 = Pc / (rho_max - lambda), so that the engine loaded to that
    rho_max reaches that lambda. Pc is then one straight segment from knot to knot, and each
    lambda is raised to _lambda_floor after the previous knot: the engine's root for a rho_max
    between two knots lies between their lambdas. It is single there where c^2 (rho - lambda)
    falls in lambda all along the segment, 2 c' (rho - lambda) < c; the continuous curve has it
    wherever c^2 exceeds dPc/drho, and the knots' chords come close to it where they are dense,
    so a segment without it is halved (up to REFINE_PASSES times; the engine check,
    openradioss_checks.check_lambda_newton, refuses what is left)."""
    (ra, la, _), (rb, lb, _) = anchor_a, anchor_b
    margin_end = LAMBDA_MARGIN
    if fixed_end:   # towards RHOMAX_PLASTIC the margin shrinks to half of what c_solid^2
        # exceeds Pc's slope by there (the starter's check wants it > 0), so that lambda can
        # end at RHO_TMD
        excess = np.interp(rb, p_rho, p_value) / ((rb - lb) * np.interp(rb, *envelope)) - 1.0
        margin_end = min(LAMBDA_MARGIN, 0.5 * excess)
    r_knots = np.union1d(ra + (rb - ra) * np.arange(1, BETWEEN_POINTS) / BETWEEN_POINTS,
                         p_rho[(p_rho > ra) & (p_rho < rb)])
    r_knots = np.append(r_knots[r_knots < rb], rb)
    for _ in range(REFINE_PASSES):
        knots = _knots_at(r_knots, anchor_a, anchor_b, p_rho, p_value, envelope, c_start,
                          lam_start, fixed_end, margin_end)
        r_all, lam_all, c_all = ([ra] + [k[0] for k in knots], [la] + [k[1] for k in knots],
                                 [c_start] + [k[2] for k in knots])
        bad = [0.5 * (r_all[j] + r_all[j + 1]) for j in range(len(knots))
               if 2.0 * (c_all[j + 1] - c_all[j]) * (r_all[j + 1] - lam_all[j])
               >= c_all[j] * (lam_all[j + 1] - lam_all[j])]
        if not bad:
            break
        r_knots = np.union1d(r_knots, bad)   # rb stays the last
    raises = [k[1] - k[4] for k in knots[:-1] if k[1] > k[4]]
    return [k[1:4] for k in knots], raises


def _knots_at(r_knots, anchor_a, anchor_b, p_rho, p_value, envelope, c_start, lam_start,
              fixed_end, margin_end):
    """(rho_max, lambda, c, gamma, the linear lambda) at each of r_knots (the last is anchor_b's
    rho_max); knots_between."""
    (ra, la, ga), (rb, lb, gb) = anchor_a, anchor_b
    knots = []
    c_previous, lam_previous = c_start, lam_start
    for r in r_knots:
        w = (r - ra) / (rb - ra)
        pc = float(np.interp(r, p_rho, p_value))
        linear = lb if r == rb else la + w * (lb - la)
        if r == rb and fixed_end:
            lw, cw = lb, float(np.sqrt(pc / (rb - lb))) if rb > lb else np.inf
        else:
            lw = max(linear, _lambda_floor(r, pc, float(np.interp(r, *envelope)), c_previous,
                                           lam_previous,
                                           LAMBDA_MARGIN + w * (margin_end - LAMBDA_MARGIN)))
            cw = float(np.sqrt(pc / (r - lw))) if lw < r else np.inf
        if r < rb and (lw >= lb or not np.isfinite(cw)):
            continue   # no room left below the next anchor's lambda: the knot is left out
        knots.append((float(r), float(lw), cw, ga + w * (gb - ga), float(linear)))
        c_previous, lam_previous = cw, lw
    return knots


def law133_functions(tables) -> Law133Functions:
    """The deck's functions (module doc). Per branch below where Pc(rho) meets the solid line
    (above it the engine is on the solid line): lambda = its zero-pressure density, raised where
    needed so that c(lambda)^2 exceeds the compaction curve's slope by LAMBDA_MARGIN (the
    engine's Newton for lambda has a single root only where the loading is softer than that
    line, openradioss_checks.check_lambda_newton), and gamma fitted. Between branches, and
    from the last to (RHOMAX_PLASTIC, RHO_TMD), lambda and gamma go linearly in rho_max (as
    porous-eos interpolates rho_zero and the shapes) on BETWEEN_POINTS knots with c(lambda)^2 =
    Pc / (rho_max - lambda); below the first branch c is the first branch's and gamma goes to 0
    at rho0 (porous-eos's vanishing branch unloads linearly). The starter's checks are in
    openradioss_checks.py."""
    from .openradioss_checks import check_solid, compaction_meets_solid_line

    rho0 = float(tables.initial_density)
    # RHO_TMD: the solid, c_solid: its bulk sound speed; the engine's solid line
    # P = c_solid^2 (rho - RHO_TMD) beyond the compaction curve.
    rho_tmd = float(tables.solid_density)
    check_solid(rho0, rho_tmd, tables.bulk_modulus)
    c_solid = float(np.sqrt(tables.bulk_modulus / rho_tmd))
    p_rho, p_value, foot, p_error = compaction_function(tables)
    p_rho, p_value, extended_to = meet_extension(p_rho, p_value, tables.last_simulated_density,
                                                 rho_tmd, tables.bulk_modulus)
    meet = compaction_meets_solid_line(p_rho, p_value, rho_tmd, c_solid)
    envelope = slope_envelope(p_rho, p_value)
    fits, left_out = [], []
    knots, raises = [], []             # c(lambda), gamma(lambda): (lambda, c, gamma)
    for k, (rm, rz) in enumerate(zip(tables.branch_rho_max, tables.branch_rho_zero)):
        if rm >= meet:
            left_out.append((float(rm), f"at or above {meet:.6g} kg/m^3, where the compaction "
                             "curve meets the solid line (the engine is on the solid line)"))
            continue
        pc = float(np.interp(rm, p_rho, p_value))
        if not (pc > 0 and rz < rm):
            raise ExportError(f"openradioss: unloading branch rho_max = {rm:g} kg/m^3: Pc = "
                              f"{pc:g} Pa, zero-pressure density {rz:g} kg/m^3; a branch needs "
                              "Pc > 0 and a zero-pressure density below rho_max")
        fit = partial(fit_branch, tables.shape_s, tables.shape_f[k], rm, rz, pressure=pc,
                      c_file=float(tables.sound_speed_at(rm)))
        lam_b = max(float(rz), _lambda_floor(rm, pc, float(np.interp(rm, *envelope)), 0.0,
                                             -np.inf))
        branch, between, found_raises = fit(lam=lam_b), [], []
        if fits:   # the knots from the previous branch; the last is this branch, raised
            b = fits[-1]
            found, found_raises = knots_between(
                (b.rho_max, b.lam, b.gamma), (rm, lam_b, branch.gamma), p_rho, p_value,
                envelope, knots[-1][1], knots[-1][0])
            *between, (lam_b, _, _) = found
        if lam_b >= rho_tmd:   # c(lambda) ends at (RHO_TMD, c_solid): lambda must stay below
            left_out.append((float(rm), f"its lambda {lam_b:.6g} kg/m^3 is at or above RHO_TMD "
                             f"{rho_tmd:.6g} kg/m^3 (the engine takes min(lambda, RHO_TMD): "
                             "the solid line)"))
            continue
        fits.append(branch if lam_b == branch.lam else fit(lam=lam_b))
        knots += between + [(fits[-1].lam, fits[-1].c_secant, fits[-1].gamma)]
        raises += found_raises
    if not fits:
        raise ExportError("openradioss: no unloading branch below where the compaction curve "
                          f"meets the solid line ({meet:.6g} kg/m^3); c(lambda) needs one")
    b = fits[-1]
    found, found_raises = knots_between((b.rho_max, b.lam, b.gamma), (meet, rho_tmd, 0.0),
                                        p_rho, p_value, envelope, knots[-1][1], knots[-1][0],
                                        fixed_end=True)
    knots += found
    raises += found_raises
    if fits[0].lam > rho0:   # below the first branch: its c, gamma going to 0 at rho0
        knots.insert(0, (rho0, fits[0].c_secant, 0.0))
    c_lam, c_value, g_value = (np.array(v, dtype=float) for v in zip(*knots))

    strength = granular_strength(tables)
    return Law133Functions(
        rho0=rho0, rho_tmd=rho_tmd, c_solid=c_solid, p_rho=p_rho, p_value=p_value,
        foot=foot, p_error=p_error, c_lam=c_lam, c_value=c_value, g_lam=c_lam.copy(),
        g_value=g_value, shear_rho=strength.shear_density,
        shear_value=strength.shear_modulus, yield_p=strength.yield_pressure,
        yield_value=strength.yield_stress, nu=strength.poisson_ratio, branches=fits,
        left_out=left_out, rhomax_plastic=meet, strength_lines=strength.lines,
        extended_to=extended_to, between_raised=(len(raises), max(raises, default=0.0)))
