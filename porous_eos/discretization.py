"""The discretization error of EOS tables: Richardson extrapolation with the observed order,
Roache's grid convergence index, and the tables of several mesh sizes turned into the finest
one's tables with ``discretization_error`` (``porous-eos study mesh``, ``build --estimate-error``).

Given a quantity f (a curve: many points) computed on meshes of element sizes h1 < h2 < h3 (any
ratios), the observed order p solves (Celik et al. 2008, J. Fluids Eng. 130, 078001, eqs. 3-4,
solved here as a root rather than by their fixed-point iteration, which does not converge for
p below about 1 at the ratios 4/3 and 3/2)::

    N32 / N21 = r21^p (r32^p - 1) / (r21^p - 1),

with r21 = h2/h1, r32 = h3/h2 and N21, N32 the root-mean-square of the differences f2 - f1 and
f3 - f2 over the curve, each point divided by its ``scale`` (the whole curve has one order:
point by point, p is undefined wherever two curves cross, and erratic near it; Roy 2005, J.
Comput. Phys. 205, recommends norms). Then, at each point::

    f_ext = f1 + (f1 - f2) / (r21^p - 1),
    error = Fs max(|f1 - f2|, |f2 - f3| (r21^p - 1) / ((r32^p - 1) r21^p)) / (r21^p - 1),

the grid convergence index of the finest mesh (Roache 1998, "Verification and Validation in
Computational Science and Engineering"), with the fine difference also estimated from the
coarser pair, so that the band does not close where the two finest curves happen to cross.

The sizes are *in the asymptotic range* where p lies in [MIN_ORDER, MAX_ORDER], the
differences shrink (N32 > N21) and, with a fourth size, the next three sizes give the same
order within ORDER_AGREEMENT; there Fs = 1.25. Otherwise, and with only two sizes, the order is
not known from the data: p is taken as ASSUMED_ORDER, or the observed order where that is lower
(a higher one would narrow the band), and Fs = 3 (Roache, for two grids); the result says so
(``asymptotic`` False). Point by point, ``monotone`` says where f1, f2, f3 are in order (where
they are not, the point is not converging monotonically at these sizes).

With four sizes or more, :func:`fit_order` fits f = f0 + C h^p to all of them by least squares
(one p for every point): where each mesh scatters about the power law by a sizeable part of
one refinement's change, the order of three sizes is mostly that scatter, and a fit of more
sizes is not. ``validation/loading_mesh_correction.py`` uses it for the calibration target.

ASSUMED_ORDER is 1: the stress of a linear tetrahedron converges as h, and the faceting of the
spheres and the node-to-surface contact give at least that; for the same differences a lower
order gives a wider band, never a narrower one.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .quantity import Quantity

MIN_ORDER, MAX_ORDER = 0.5, 4.0
ASSUMED_ORDER = 1.0
SAFETY_OBSERVED, SAFETY_ASSUMED = 1.25, 3.0
ORDER_SEARCH = 20.0
#: with four sizes or more, the next three must give the same order within this fraction
ORDER_AGREEMENT = 0.25


def observed_order(h, norm21: float, norm32: float) -> float:
    """The observed order from the difference norms of three sizes h (3,) ascending: the root
    p of N32 / N21 = r21^p (r32^p - 1) / (r21^p - 1), what f = f0 + C h^p gives (NaN where
    there is none in (0, ORDER_SEARCH]: a zero difference, or differences that do not shrink
    fast enough for any order)."""
    from scipy.optimize import brentq

    r21, r32 = h[1] / h[0], h[2] / h[1]
    if not (norm21 > 0 and norm32 > 0 and np.isfinite(norm21) and np.isfinite(norm32)):
        return float("nan")
    target = np.log(norm32 / norm21)

    def mismatch(p):
        return p * np.log(r21) + np.log(np.expm1(p * np.log(r32))) - \
            np.log(np.expm1(p * np.log(r21))) - target

    low, high = 1e-6, ORDER_SEARCH
    if mismatch(low) * mismatch(high) > 0:
        return float("nan")
    return float(brentq(mismatch, low, high, xtol=1e-14, rtol=1e-13))


def _sizes_and_values(h, f, who: str, at_least: int, needs: str, ndim=None):
    """h (n_sizes,) and f (n_sizes, ...) as float arrays, refused (a programming error) unless
    there are ``at_least`` sizes, distinct and positive, with f of ``ndim`` dimensions where
    given; ``who`` and ``needs`` word the error."""
    h = np.asarray(h, dtype=np.float64)
    f = np.asarray(f, dtype=np.float64)
    if h.ndim != 1 or len(h) < at_least or len(h) != len(f) or \
            (ndim is not None and f.ndim != ndim):
        raise ValueError(f"{who}: needs {needs}")
    if len(np.unique(h)) != len(h) or np.any(h <= 0):
        raise ValueError(f"{who}: element sizes must be positive and distinct")
    return h, f


def extrapolate(h, f, scale=None):
    """Richardson extrapolation of f (n_sizes, ...) on element sizes h (n_sizes,), any order of
    sizes, n_sizes >= 2, from the finest three (or two; a fourth checks the order); ``scale`` (like one f[i], default 1)
    divides the differences in the norms (e.g. the value itself, for a curve over decades;
    an infinite scale leaves the point out of them).

    Returns a dict: per point (shaped like one f[i]) ``fine`` (the finest mesh's value),
    ``extrapolated``, ``error`` (the band around the finest value, units of f) and ``monotone``
    (bool); scalars ``order`` (the order used), ``observed_order`` (of the finest three; NaN
    where undefined or with two sizes), ``next_order`` (of the next three, with four sizes or
    more), ``asymptotic`` (bool), ``safety`` (Fs); ``sizes`` (finest first).
    """
    h, f = _sizes_and_values(h, f, "extrapolate", 2, "f on at least two element sizes")
    order = np.argsort(h)
    h, f = h[order], f[order]
    scale = np.ones(f.shape[1:]) if scale is None else np.asarray(scale, dtype=np.float64)
    counted = np.isfinite(scale)    # an infinite scale leaves a point out of the norms

    def rms(d):
        return float(np.sqrt(np.mean(np.square(d[counted] / scale[counted])))) \
            if counted.any() else float("nan")

    def triple_order(k):
        return observed_order(h[k:k + 3], rms(f[k] - f[k + 1]), rms(f[k + 1] - f[k + 2]))

    d21 = f[0] - f[1]
    r21 = h[1] / h[0]
    d32 = f[1] - f[2] if len(h) >= 3 else None
    p_obs = triple_order(0) if len(h) >= 3 else float("nan")
    p_next = triple_order(1) if len(h) >= 4 else float("nan")
    monotone = d21 * d32 > 0 if d32 is not None else np.zeros(f.shape[1:], dtype=bool)
    asymptotic = bool(MIN_ORDER <= p_obs <= MAX_ORDER) and (
        len(h) < 4 or abs(p_next - p_obs) <= ORDER_AGREEMENT * p_obs)
    if asymptotic:
        p, safety = p_obs, SAFETY_OBSERVED
    else:   # never a higher order than the data show: that would narrow the band
        p = min(ASSUMED_ORDER, p_obs) if np.isfinite(p_obs) and p_obs > 0 else ASSUMED_ORDER
        safety = SAFETY_ASSUMED
    grow = r21 ** p - 1.0
    fine_difference = np.abs(d21)
    if d32 is not None:
        r32 = h[2] / h[1]
        fine_difference = np.maximum(fine_difference,
                                     np.abs(d32) * grow / ((r32 ** p - 1.0) * r21 ** p))
    return {"fine": f[0], "extrapolated": f[0] + d21 / grow,
            "error": safety * fine_difference / grow, "monotone": monotone,
            "order": float(p), "observed_order": p_obs, "next_order": p_next,
            "asymptotic": asymptotic, "safety": safety, "sizes": h}


def richardson_weights(h, order: float) -> np.ndarray:
    """Weights w over the sizes h (any order) with sum_i w_i f_i = f1 + (f1 - f2) / (r21^p - 1),
    the extrapolated value of :func:`extrapolate` at order p: a linear combination of the two
    finest sizes (zero for the others), so that it applies to anything recorded on every mesh
    alike (a mesh study's raw branches, ``study mesh --converged``). The weights sum to one;
    the finest one is r21^p / (r21^p - 1), which amplifies each mesh's own noise as much."""
    h = np.asarray(h, dtype=np.float64)
    if h.ndim != 1 or len(h) < 2 or len(np.unique(h)) != len(h) or np.any(h <= 0):
        raise ValueError("richardson_weights: needs two or more distinct positive sizes")
    if not (np.isfinite(order) and order > 0):
        raise ValueError(f"richardson_weights: order {order!r} must be positive")
    fine, second = np.argsort(h)[:2]
    grow = (h[second] / h[fine]) ** order - 1.0
    w = np.zeros(len(h))
    w[fine], w[second] = 1.0 + 1.0 / grow, -1.0 / grow
    return w


def fit_order(h, f, scale=None) -> dict:
    """The order and limit of f (n_sizes, n_points) on four or more element sizes h by least
    squares, f_i = f0 + C h_i^p with one p for every point (each point's f0 and C are linear
    given p, so p is found by a one-dimensional search of the residual; Eca & Hoekstra 2014,
    J. Comput. Phys. 262, fit more than three sizes for the same reason: where the meshes'
    own scatter is a sizeable part of one refinement's change, an order from three sizes is
    mostly that scatter). Residuals are divided by ``scale`` (like one f[i], default 1).

    Returns a dict: ``order`` p and its standard error ``order_error`` (from the residual's
    curvature in p and its variance over the degrees of freedom), ``extrapolated`` f0 per point,
    ``extrapolated_range`` (2, n_points): f0 at p -/+ 2 order_error (the limit's uncertainty
    from the order, the part that dominates here), ``scatter`` the residual's RMS (relative to
    scale), ``determined`` (bool): p in [MIN_ORDER, MAX_ORDER] with order_error <=
    ORDER_AGREEMENT p (the same agreement the triples are held to)."""
    from scipy.optimize import minimize_scalar

    h, f = _sizes_and_values(h, f, "fit_order", 4, "f (n_points wide) on at least four sizes",
                             ndim=2)
    scale = np.ones(f.shape[1]) if scale is None else np.asarray(scale, dtype=np.float64)
    x = h / h.min()                     # well scaled: x^p of order one for every p

    def solve(p):
        """f0, C per point and the scaled residual sum of squares at order p."""
        basis = np.column_stack([np.ones_like(x), x ** p])
        coef, *_ = np.linalg.lstsq(basis, f, rcond=None)
        resid = (basis @ coef - f) / scale
        return coef[0], coef[1], float(np.sum(resid ** 2))

    best = minimize_scalar(lambda p: solve(p)[2], bounds=(1e-3, ORDER_SEARCH),
                           method="bounded", options={"xatol": 1e-10})
    p = float(best.x)
    f0, _, ssr = solve(p)
    dof = f.size - 2 * f.shape[1] - 1
    variance = ssr / dof if dof > 0 else float("nan")
    step = 1e-3 * max(p, 1e-2)
    curvature = (solve(p + step)[2] - 2.0 * ssr + solve(max(p - step, 1e-6))[2]) / step ** 2
    order_error = float(np.sqrt(2.0 * variance / curvature)) if curvature > 0 else float("inf")
    if np.isfinite(order_error):
        spread = np.sort([solve(max(p + k * 2.0 * order_error, 1e-6))[0] for k in (-1.0, 1.0)],
                         axis=0)
    else:
        spread = np.full((2, f.shape[1]), np.nan)
    determined = bool(MIN_ORDER <= p <= MAX_ORDER and order_error <= ORDER_AGREEMENT * p)
    return {"order": p, "order_error": order_error, "extrapolated": f0,
            "extrapolated_range": spread, "scatter": float(np.sqrt(
                ssr / f.size)), "determined": determined, "sizes": np.sort(h)}


# ---- EOS tables of several mesh sizes ---------------------------------------------------

def discretization(tables_by_size: dict, box_length: float) -> dict:
    """Richardson extrapolation of every table where the finest case's tables are.

    ``tables_by_size``: {elements_per_box: EosTables}. Returns {"fine": the finest tables,
    "h": element sizes (finest first), "loading"/"sound_speed"/"unloading"/"peaks": the
    :func:`extrapolate` dicts (with "values", one row per size, finest first)}.
    """
    sizes = sorted(tables_by_size, reverse=True)
    fine = tables_by_size[sizes[0]]
    h = np.array([box_length / n for n in sizes])
    tables = [tables_by_size[n] for n in sizes]
    rho, rho_max = fine.surface_density[None, :], fine.surface_rho_max[:, None]
    values = {
        "loading": np.array([t.loading_pressure_at(fine.loading_density) for t in tables]),
        "sound_speed": np.array([t.sound_speed_at(fine.c_curve_density) for t in tables]),
        "unloading": np.array([t.unloading_pressure(rho, rho_max) for t in tables]),
        "peaks": np.array([t.sound_speed_at(fine.sound_speed_rho_max) for t in tables]),
    }
    out = {"fine": fine, "h": h, "sizes": sizes}
    for key, v in values.items():
        out[key] = dict(extrapolate(h, v, _norm_scale(key, fine)), values=v)
    return out


def _norm_scale(key: str, fine):
    """What divides each point's differences in the order's norms: the finest value (floored at
    5 % of its largest, as the knot errors), over the simulated densities only."""
    from .knots import KNOT_ERROR_FLOOR

    def floored(values):
        values = np.abs(values)
        return np.maximum(values, KNOT_ERROR_FLOOR * float(values.max()))

    if key == "loading":
        return np.where(fine.simulated, floored(fine.loading_pressure), np.inf)
    if key == "sound_speed":
        inside = (fine.c_curve_density >= fine.sound_speed_rho_max.min()) & \
                 (fine.c_curve_density <= fine.sound_speed_rho_max.max())
        return np.where(inside, floored(fine.c_curve_c), np.inf)
    if key == "unloading":
        return np.broadcast_to(floored(fine.surface_pressure), fine.surface_pressure.shape)
    return floored(fine.sound_speed_c)


def with_discretization_error(fine, result: dict):
    """The finest tables with their discretization error and its summary in /quality."""
    loading, peaks = result["loading"], result["peaks"]
    keep = fine.simulated
    from .knots import KNOT_ERROR_FLOOR

    # floored at 5 % of the simulated top, not of the extension beyond it (gigapascals of
    # compressed solid, whose 5 % would hide every error at the measured pressures)
    scale = np.maximum(fine.loading_pressure,
                       KNOT_ERROR_FLOOR * float(fine.loading_pressure[keep].max()))
    quality = {
        "discretization_sizes": Quantity(len(result["h"]), "1"),
        "discretization_finest_element_size": Quantity(float(result["h"][0]), "m"),
        "discretization_next_element_size": Quantity(float(result["h"][1]), "m"),
        "discretization_loading_largest_relative_error": Quantity(
            float(np.max((loading["error"] / scale)[keep])), "1"),
        "discretization_loading_order": Quantity(loading["order"], "1"),
        "discretization_loading_asymptotic": Quantity(int(loading["asymptotic"]), "1"),
        "discretization_sound_speed_order": Quantity(peaks["order"], "1"),
        "discretization_sound_speed_asymptotic": Quantity(int(peaks["asymptotic"]), "1"),
        "discretization_sound_speed_largest_relative_error": Quantity(
            float(np.max(peaks["error"] / fine.sound_speed_c)) if len(peaks["error"]) else
            float("nan"), "1"),
    }
    if len(result["h"]) >= 3:
        quality["discretization_loading_monotone_fraction"] = Quantity(
            float(np.mean(loading["monotone"][keep])), "1")
    return dataclasses.replace(fine, discretization_error={
        key: result[key]["error"] for key in ("loading", "sound_speed", "unloading")},
        quality={**fine.quality, **quality})


