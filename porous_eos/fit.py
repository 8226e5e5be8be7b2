"""Stage 4: simulated branches -> EOS tables (paper sections 3.2, 3.3).

:func:`fit_branches` turns :class:`~porous_eos.branches.Branches` into
:class:`~porous_eos.eos_tables.EosTables`:

Loading curve P(rho)
    The loading history is averaged into ``fit.loading_bins`` equal density bins, made
    non-decreasing by weighted isotonic regression (pool-adjacent-violators), and interpolated by
    a shape-preserving PCHIP through the bin means, so the curve is monotone and never overshoots
    the data. The two end values come from a least-squares line through the end bins' samples.
    Residual (samples minus curve) is reported. Above the last simulated density the curve is
    extended with the solid's bulk response, dP/drho = c_s^2 = K / rho_s, up to
    ``fit.extension_density_factor * rho_s``.

Sound speed c(rho_max) (paper eq. 5, c^2 = dP/drho at the start of each unloading branch)
    Least-squares line P = a + s rho through the branch's first samples, those within the first
    X = ``fit.sound_speed_drop_fraction`` of its pressure drop (at least
    ``fit.sound_speed_min_points`` samples); c = sqrt(s). Error estimate: twice the difference
    between the c fitted over X and over X/2 (when the slope changes linearly along the branch,
    the fit over X misses the initial slope by about that much: the curvature term) plus the
    regression standard error of c (sigma_s / 2c) plus the creep term: a loose RVE at rest
    still creeps, so the pressure drop of those samples holds the creep of their time span
    and the scatter of a state at rest; with the trend r (Pa/s) and scatter s (Pa) measured at
    rho_max (the quasi-static unloading's top hold) and the samples' drop dP over their span
    dt, a share x = (|r| dt + sqrt(2) s) / dP of the drop may be creep, and c is off by up to
    c (1 - sqrt(1 - x)) (all of c once x >= 1). c(rho_max) is then made non-decreasing by
    isotonic regression weighted by 1/error^2.

Unloading surface P(rho, rho_max) and the reload rule
    Each branch is fitted monotonically like the loading curve, from its zero-pressure density
    rho_zero up to rho_max (rho_zero: the branch's last samples above
    ``fit.zero_pressure_fraction`` of its peak, continued linearly to P = 0), and stored as a
    normalised shape f(s), s = (rho - rho_zero) / (rho_max - rho_zero), f(1) = 1. Between
    simulated rho_max values the shapes and rho_zero are interpolated linearly in rho_max (below
    the first branch, towards a vanishing branch at the initial density), and the surface is
    P_load(rho_max) * f(s), so it meets the loading curve at rho = rho_max. Above the last branch
    the unloading first follows a straight line of slope c(rho_max)^2 (c rising from the last
    branch's value to the solid's c_s) back to the last branch's rho_max, then the last branch's
    shape. For rho >= rho_max the material is on the loading curve: a reload follows the
    unloading branch up to rho_max and then the loading curve
    (:meth:`~porous_eos.eos_tables.EosCurves.pressure_along_path`).

Knots (hydrocodes allow 10 points): the minimax table of :mod:`porous_eos.knots`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from .branches import Branches, Branch
from .eos_tables import EosCurves, EosTables, FitError
from .knots import knot_table
from .quantity import Quantity

#: Points of the fine piecewise-linear tables that represent the fitted curves in the EOS file.
FINE_POINTS = 1001

#: Points of the normalised unloading shapes f(s).
SHAPE_POINTS = 201


# ---------------------------------------------------------------------------------------------
# Monotone building blocks
# ---------------------------------------------------------------------------------------------

def isotonic_increasing(y, w=None) -> np.ndarray:
    """Weighted least-squares non-decreasing fit of ``y`` (pool-adjacent-violators)."""
    y = np.asarray(y, dtype=np.float64)
    w = np.ones_like(y) if w is None else np.asarray(w, dtype=np.float64)
    means, weights, sizes = [], [], []
    for yi, wi in zip(y, w):
        means.append(yi)
        weights.append(wi)
        sizes.append(1)
        while len(means) > 1 and means[-2] > means[-1]:
            m2, w2, n2 = means.pop(), weights.pop(), sizes.pop()
            m1, w1, n1 = means.pop(), weights.pop(), sizes.pop()
            wt = w1 + w2
            means.append((m1 * w1 + m2 * w2) / wt)
            weights.append(wt)
            sizes.append(n1 + n2)
    return np.repeat(means, sizes)


def _line_at(x, y, x0) -> float:
    """Least-squares line through (x, y) evaluated at x0 (the mean if x has no spread)."""
    if len(x) < 2 or np.ptp(x) == 0:
        return float(np.mean(y))
    slope, intercept = np.polyfit(x, y, 1)
    return float(slope * x0 + intercept)


def monotone_nodes(x, y, bins: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (strictly increasing x, non-decreasing y) of a monotone fit of scattered (x, y).

    Samples are averaged into ``bins`` equal-width bins in x (fewer when there are fewer than
    five samples per bin), the bin means made non-decreasing by
    weighted isotonic regression, and the two ends pinned at min(x) and max(x) with values from a
    least-squares line through the end bins (clipped so the nodes stay monotone).
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    order = np.argsort(x, kind="stable")
    x, y = x[order], y[order]
    lo, hi = x[0], x[-1]
    if hi <= lo:
        raise FitError(f"fit: the density range of a branch is empty ({lo:g} kg/m^3)")
    bins = int(max(2, min(bins, len(x) // 5)))   # at least ~5 samples per bin
    idx = np.minimum(((x - lo) / (hi - lo) * bins).astype(int), bins - 1)
    counts = np.bincount(idx, minlength=bins)
    filled = counts > 0
    xm = np.bincount(idx, x, minlength=bins)[filled] / counts[filled]
    ym = np.bincount(idx, y, minlength=bins)[filled] / counts[filled]
    wm = counts[filled].astype(np.float64)
    yi = isotonic_increasing(ym, wm)
    first, last = idx == idx[0], idx == idx[-1]
    y_lo = min(_line_at(x[first], y[first], lo), yi[0])
    y_hi = max(_line_at(x[last], y[last], hi), yi[-1])
    xs = np.concatenate([[lo], xm, [hi]])
    ys = np.concatenate([[y_lo], yi, [y_hi]])
    keep = np.concatenate([[True], np.diff(xs) > 1e-12 * max(1.0, abs(hi))])
    return xs[keep], np.maximum.accumulate(ys[keep])


def pchip(xs, ys):
    """Shape-preserving cubic through monotone nodes (constant extrapolation outside)."""
    if len(xs) < 2:
        return lambda x: np.full_like(np.asarray(x, dtype=float), ys[0])
    f = PchipInterpolator(xs, ys, extrapolate=False)
    return lambda x: f(np.clip(np.asarray(x, dtype=float), xs[0], xs[-1]))


# ---------------------------------------------------------------------------------------------
# Sound speed at the start of an unloading branch
# ---------------------------------------------------------------------------------------------

@dataclass
class SoundSpeed:
    rho_max: float
    c: float          # m/s, over the first X of the pressure drop
    c_half: float     # m/s, over the first X/2
    stderr: float     # m/s, regression standard error of c
    error: float      # m/s, 2 |c - c_half| + stderr + creep
    points: int
    creep: float = 0.0  # m/s, what the RVE's creep at rest can have added to c (module doc)


def _slope_fit(rho, p):
    """Least-squares slope of p(rho) and its standard error."""
    a = np.vstack([rho - rho.mean(), np.ones_like(rho)]).T
    coef, res, *_ = np.linalg.lstsq(a, p, rcond=None)
    n = len(rho)
    sxx = float(np.sum((rho - rho.mean()) ** 2))
    resid = p - a @ coef
    s2 = float(resid @ resid) / max(n - 2, 1)
    return float(coef[0]), float(np.sqrt(s2 / sxx)) if sxx > 0 else np.inf


def branch_sound_speed(branch: Branch, fraction: float, min_points: int) -> SoundSpeed:
    """c = sqrt(dP/drho) at the start of an unloading branch (paper eq. 5); see module doc."""
    rho, p = branch.density, branch.pressure
    drop = p[0] - p.min()
    where = f"unloading branch rho_max = {branch.rho_max:g} kg/m^3"
    if not drop > 0:
        raise FitError(f"fit: {where}: pressure never drops below its start ({p[0]:g} Pa); "
                       "an unloading branch must unload")

    def c_over(x):
        beyond = np.nonzero(p[0] - p > x * drop)[0]
        n = int(beyond[0]) if len(beyond) else len(p)
        n = max(n, min_points)
        if n > len(p):
            raise FitError(f"fit: {where}: {len(p)} recorded points; fit.sound_speed_min_points "
                           f"= {min_points} are needed")
        slope, se = _slope_fit(rho[:n], p[:n])
        if not slope > 0:
            raise FitError(f"fit: {where}: dP/drho = {slope:g} m^2/s^2 over the first {n} "
                           "points is not positive; no sound speed")
        c = float(np.sqrt(slope))
        return c, se / (2.0 * c), n

    c, se, n = c_over(fraction)
    c_half, _, _ = c_over(fraction / 2.0)
    creep = creep_error(branch, c, n)
    return SoundSpeed(branch.rho_max, c, c_half, se, 2.0 * abs(c - c_half) + se + creep, n,
                      creep)


def kept_tangent_c(branch: Branch) -> float | None:
    """The static tangent's c(ρmax) (m/s) the branch kept, or None: none computed (tangent
    off, continuous method) or a solve that did not converge."""
    if not branch.attrs.get("top_tangent_converged", True):
        return None
    return branch.attrs.get("top_tangent_sound_speed_m_s")


def tangent_sound_speed(branch: Branch) -> SoundSpeed:
    """c(ρmax) from the RVE's static tangent at rest, as the branch kept it
    (fit.sound_speed_source 'tangent'). Its error is the order of what the tangent leaves out
    (fem/tangent.py: the initial-stress terms, P against the tangent bulk modulus ρ c^2):
    c P / (2 ρ c^2). :class:`FitError` where the branch has no tangent, or where ρ c^2 is below
    P (that error would pass c / 2): no elastic stiffness holds that pressure, the state is a
    mechanism that creeps (the draft RVE at 1784 kg/m^3: 15 m/s)."""
    where = f"unloading branch rho_max = {branch.rho_max:g} kg/m^3"
    c = branch.attrs.get("top_tangent_sound_speed_m_s")
    if c is None:
        raise FitError(f"{where}: no static tangent at rest (fit.sound_speed_source 'tangent' "
                       "needs simulation.unloading.tangent and the quasi_static method)")
    if not branch.attrs.get("top_tangent_converged", True):
        raise FitError(f"{where}: the static tangent's solve did not converge (iterations "
                       f"{branch.attrs.get('top_tangent_iterations')}): the RVE at rest is "
                       "close to a mechanism")
    p_rest = float(branch.pressure[0])
    bulk = branch.rho_max * c * c
    if bulk < p_rest:
        raise FitError(f"{where}: the RVE at rest has no elastic stiffness: its static "
                       f"tangent's bulk modulus rho c^2 = {bulk / 1e6:.3g} MPa is below its "
                       f"pressure {p_rest / 1e6:.3g} MPa (a mechanism: it creeps)")
    return SoundSpeed(branch.rho_max, c, c, 0.0, c * p_rest / (2.0 * bulk), 1)


def creep_error(branch: Branch, c: float, n: int) -> float:
    """The error of c that the RVE's creep at rest leaves (module doc): the pressure's trend
    and scatter at ρmax (the branch's ``top_drift_rate_Pa_s``, ``top_scatter_Pa``, from the
    quasi-static unloading's top hold) against the drop of the n points c is fitted on; 0
    for a branch without them."""
    rate = branch.attrs.get("top_drift_rate_Pa_s")
    scatter = branch.attrs.get("top_scatter_Pa")
    if rate is None or scatter is None:
        return 0.0
    drop = float(branch.pressure[0] - branch.pressure[n - 1])
    span = float(branch.time[n - 1] - branch.time[0])
    if not drop > 0:
        return float("inf")
    # the share of the drop that creep and scatter can be: c^2 is off by that share of it
    share = (abs(rate) * span + np.sqrt(2.0) * scatter) / drop
    return c * (1.0 - np.sqrt(max(0.0, 1.0 - share)))


# ---------------------------------------------------------------------------------------------
# Unloading branches -> normalised shapes
# ---------------------------------------------------------------------------------------------

@dataclass
class BranchShape:
    rho_max: float
    rho_zero: float           # density at which the branch reaches zero pressure
    f: np.ndarray             # P / P_top on SHAPE_POINTS values of s in [0, 1]
    residual_rms: float       # Pa, samples minus the monotone fit
    extrapolated: bool        # the branch ended above the zero threshold


def branch_shape(branch: Branch, bins: int, zero_fraction: float) -> BranchShape:
    rho, p = branch.density, branch.pressure
    top = float(p[0])
    where = f"unloading branch rho_max = {branch.rho_max:g} kg/m^3"
    if not top > 0:
        raise FitError(f"fit: {where}: starts at pressure {top:g} Pa; must start compressed")
    below = np.nonzero(p < zero_fraction * top)[0]
    extrapolated = len(below) == 0
    if extrapolated:
        # Ended under load: continue the last tenth of the branch linearly down to zero.
        k = max(3, len(p) // 10)
        slope, _ = _slope_fit(rho[-k:], p[-k:])
        if not slope > 0 and rho[0] > rho[-1]:
            # the tail is flat within the grains' rattling: continue with the branch's secant
            slope = float((p[0] - p[-1]) / (rho[0] - rho[-1]))
        if not slope > 0:
            raise FitError(f"fit: {where}: ends at {p[-1]:g} Pa and its tail does not unload; "
                           "it cannot be extended to zero pressure")
        rho_zero = float(rho[-1] - p[-1] / slope)
        use = slice(0, len(p))
    else:
        # Below the threshold the signal is lost in noise and wall separation; continue the
        # branch from its last samples above it linearly down to zero pressure.
        j = max(int(below[0]), 2)
        k = max(3, min(j, len(p) // 10))
        slope, _ = _slope_fit(rho[j - k:j], p[j - k:j])
        rho_zero = float(rho[j - 1] - p[j - 1] / slope) if slope > 0 else float(rho[j])
        # never beyond the recorded data (a noisy, flat tail would extrapolate far)
        rho_zero = min(max(rho_zero, float(rho.min())), float(rho[j - 1]))
        use = slice(0, j)
    r, q = rho[use], p[use]
    rho_max = float(branch.rho_max)
    rho_zero = min(rho_zero, float(r.min()))
    if not rho_zero < rho_max:
        raise FitError(f"fit: {where}: zero-pressure density {rho_zero:g} kg/m^3 is not below "
                       "rho_max")
    xs, ys = monotone_nodes(np.concatenate([r, [rho_zero]]), np.concatenate([q, [0.0]]), bins)
    ys = np.maximum(ys, 0.0)
    curve = pchip(xs, ys)
    resid = q - curve(r)
    s = np.linspace(0.0, 1.0, SHAPE_POINTS)
    values = curve(rho_zero + s * (rho_max - rho_zero))
    f = np.maximum.accumulate(np.clip(values / values[-1], 0.0, 1.0)) if values[-1] > 0 else s
    f[0], f[-1] = 0.0, 1.0
    return BranchShape(rho_max, rho_zero, f, float(np.sqrt(np.mean(resid ** 2))), extrapolated)


# ---------------------------------------------------------------------------------------------
# The tables
# ---------------------------------------------------------------------------------------------

def fit_branches(branches: Branches, cfg) -> EosTables:
    """Branches -> :class:`~porous_eos.eos_tables.EosTables` (see the module docstring for
    every method).

    ``cfg`` is the :class:`~porous_eos.config.FitConfig` section (``config.fit``).
    """
    if not branches.unloading:
        raise FitError("branches: no unloading branch; at least one is needed for the sound "
                       "speed and the unloading surface")
    load = branches.loading
    rho_s, k_s = branches.solid_density, branches.bulk_modulus
    loading = _loading_curve(load, rho_s, k_s, cfg)
    rho0, rho_last, rho_top = loading.rho0, loading.rho_last, loading.rho_top
    speeds, skipped, c_mono, c_curve_density, c_curve_c = _sound_speed_curve(
        branches, rho0, rho_top, rho_s, k_s, cfg)
    shapes = [branch_shape(h, cfg.loading_bins, cfg.zero_pressure_fraction)
              for h in branches.unloading]
    curves = EosCurves(
        initial_density=rho0,
        loading_density=loading.density, loading_pressure=loading.pressure,
        c_curve_density=c_curve_density, c_curve_c=c_curve_c,
        shape_s=np.linspace(0.0, 1.0, SHAPE_POINTS),
        shape_f=np.array([s.f for s in shapes]),
        branch_rho_max=np.array([s.rho_max for s in shapes]),
        branch_rho_zero=np.array([s.rho_zero for s in shapes]))
    surface_density = np.linspace(rho0, rho_top, cfg.surface_density_points)
    surface_rho_max = np.linspace(rho0, rho_top, cfg.surface_rho_max_points)
    surface_pressure = curves.unloading_pressure(surface_density[None, :],
                                                 surface_rho_max[:, None])
    lk = knot_table(loading.density, loading.pressure, cfg.knots, cfg.knot_candidates,
                    breakpoints=[rho_last])
    ck = knot_table(c_curve_density, c_curve_c, cfg.knots, cfg.knot_candidates,
                    breakpoints=c_curve_density)
    c_raw = np.array([s.c for s in speeds])
    c_err = np.array([s.error for s in speeds])
    c_tangent = tangent_sound_speeds(branches, speeds)
    quality = _quality(load, loading.residual, shapes, c_raw, c_err, c_mono, skipped, lk, ck,
                       rho_last, rho_s)
    if cfg.sound_speed_source == "stairs" and np.any(np.isfinite(c_tangent)):
        quality["sound_speed_tangent_rel_deviation_max"] = Quantity(
            float(np.nanmax(np.abs(c_tangent - c_raw) / c_raw)), "1")
    return EosTables(
        **vars(curves), solid_density=rho_s, bulk_modulus=k_s, last_simulated_density=rho_last,
        loading_knot_density=lk.x, loading_knot_pressure=lk.y,
        sound_speed_rho_max=np.array([s.rho_max for s in speeds]), sound_speed_c=c_mono,
        sound_speed_c_raw=c_raw, sound_speed_c_error=c_err,
        c_knot_density=ck.x, c_knot_c=ck.y,
        surface_density=surface_density, surface_rho_max=surface_rho_max,
        surface_pressure=surface_pressure, quality=quality,
        sound_speed_c_tangent=c_tangent if np.any(np.isfinite(c_tangent)) else np.zeros(0),
        sound_speed_skipped=skipped)


def tangent_sound_speeds(branches, speeds) -> np.ndarray:
    """c(ρmax) of each fitted branch (``speeds``) from the RVE's static tangent at rest, as
    the branch kept it (m/s; NaN where it has none: tangent off, continuous method, a solve
    that did not converge)."""
    by_rho_max = {b.rho_max: kept_tangent_c(b) for b in branches.unloading}
    return np.array([np.nan if by_rho_max.get(s.rho_max) is None else by_rho_max[s.rho_max]
                     for s in speeds], dtype=np.float64)


@dataclass
class _LoadingCurve:
    rho0: float               # initial density (the curve's first point)
    rho_last: float           # last simulated density (the extension starts here)
    rho_top: float            # end of the extension
    density: np.ndarray       # FINE_POINTS, kg/m^3
    pressure: np.ndarray      # Pa
    residual: np.ndarray      # Pa, samples minus the monotone fit


def _loading_curve(load: Branch, rho_s: float, k_s: float, cfg) -> _LoadingCurve:
    """The monotone fit of the loading history, extended with the solid's bulk response."""
    rho0 = float(load.density[0])
    cs2 = k_s / rho_s
    xs, ys = monotone_nodes(load.density, load.pressure, cfg.loading_bins)
    if xs[0] > rho0:
        xs, ys = np.concatenate([[rho0], xs]), np.concatenate([[min(ys[0], 0.0)], ys])
    ys = np.maximum(ys, 0.0)   # a dry granular material takes no tension: P >= 0
    rho0 = float(xs[0])
    rho_last = float(xs[-1])
    curve = pchip(xs, ys)
    resid = load.pressure - curve(load.density)
    rho_top = max(rho_last, cfg.extension_density_factor * rho_s)
    n_ext = max(2, int(round(FINE_POINTS * (rho_top - rho_last) / (rho_top - rho0)))) \
        if rho_top > rho_last else 0
    fine_sim = np.linspace(rho0, rho_last, FINE_POINTS - max(n_ext - 1, 0))
    fine_ext = np.linspace(rho_last, rho_top, n_ext)[1:] if n_ext else np.zeros(0)
    loading_density = np.concatenate([fine_sim, fine_ext])
    p_last = float(curve(rho_last))
    loading_pressure = np.concatenate([curve(fine_sim), p_last + cs2 * (fine_ext - rho_last)])
    loading_pressure = np.maximum.accumulate(loading_pressure)
    return _LoadingCurve(rho0, rho_last, rho_top, loading_density, loading_pressure, resid)


def _sound_speed_curve(branches: Branches, rho0: float, rho_top: float, rho_s: float,
                       k_s: float, cfg):
    """(speeds, skipped, monotone c at each branch, c_curve density, c_curve c)."""
    # a branch whose start is lost in noise (a low rho_max: a few MPa against the grains'
    # dynamics) gives no slope; it is left out of c(rho_max), said in /quality, and the others
    # carry the table. It still shapes the unloading surface.
    speeds, skipped = [], []
    for h in branches.unloading:
        try:
            speeds.append(tangent_sound_speed(h) if cfg.sound_speed_source == "tangent" else
                          branch_sound_speed(h, cfg.sound_speed_drop_fraction,
                                             cfg.sound_speed_min_points))
        except FitError as exc:
            skipped.append((float(h.rho_max), str(exc)))
    if not speeds:
        raise FitError(f"fit: no unloading branch gives a sound speed; the first: {skipped[0][1]}")
    rho_max = np.array([s.rho_max for s in speeds])
    c_raw = np.array([s.c for s in speeds])
    c_err = np.array([s.error for s in speeds])
    weights = 1.0 / np.maximum(c_err, 1e-6 * c_raw) ** 2
    c_mono = isotonic_increasing(c_raw, weights)
    c_s = float(np.sqrt(k_s / rho_s))
    c_end = max(c_s, float(c_mono[-1]))
    cx = [rho0] if rho_max[0] > rho0 else []
    cy = [float(c_mono[0])] if cx else []
    cx += list(rho_max)
    cy += list(c_mono)
    if rho_max[-1] < rho_s < rho_top:   # not simulated to closure: c reaches c_s at rho_s
        cx.append(rho_s)
        cy.append(c_end)
    if rho_top > cx[-1]:
        cx.append(rho_top)
        cy.append(c_end)
    return speeds, skipped, c_mono, np.array(cx), np.maximum.accumulate(np.array(cy))


def _quality(load, resid, shapes, c_raw, c_err, c_mono, skipped, lk, ck, rho_last,
             rho_s) -> dict:
    """The fit's figures for ``/quality`` (docs/eos_file.md)."""
    p_scale = float(np.max(np.abs(load.pressure))) or 1.0
    return {
        "energy_balance_error": Quantity(load.energy_balance_error(), "1"),
        "loading_residual_rms": Quantity(float(np.sqrt(np.mean(resid ** 2))), "Pa"),
        "loading_residual_max": Quantity(float(np.max(np.abs(resid))), "Pa"),
        "loading_residual_rel_rms": Quantity(float(np.sqrt(np.mean(resid ** 2))) / p_scale,
                                             "1"),
        "unloading_residual_rms_max": Quantity(max(s.residual_rms for s in shapes), "Pa"),
        "unloading_branches_extrapolated": Quantity(int(sum(s.extrapolated for s in shapes)),
                                                    "1"),
        "sound_speed_rel_error_max": Quantity(float(np.max(c_err / c_raw)), "1"),
        "sound_speed_branches_skipped": Quantity(len(skipped), "1"),
        "sound_speed_monotone_adjustment_max": Quantity(float(np.max(np.abs(c_mono - c_raw))),
                                                        "m/s"),
        "loading_knot_max_error": Quantity(lk.max_error, "Pa"),
        "loading_knot_max_weighted_error": Quantity(lk.max_weighted_error, "1"),
        "loading_equal_spacing_max_error": Quantity(lk.equal_spacing_max_error, "Pa"),
        "loading_equal_spacing_max_weighted_error": Quantity(lk.equal_spacing_max_weighted_error,
                                                             "1"),
        "sound_speed_knot_max_error": Quantity(ck.max_error, "m/s"),
        "sound_speed_equal_spacing_max_error": Quantity(ck.equal_spacing_max_error, "m/s"),
        "extension_start_density": Quantity(rho_last, "kg/m^3"),
        "extension_below_closure": Quantity(int(rho_last < rho_s), "1"),
    }
