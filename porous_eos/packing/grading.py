"""Grain grading -> grain diameters (metres), drawn with the packing's seed.

Geotechnical convention used throughout: a grading curve is the **mass** fraction passing a sieve
(for grains of one density, the volume fraction), and D50 is the sieve size that half the mass
passes — the mass median, not the number median. A packing holds a *number* of grains, so every
grading is turned into a number distribution first:

* ``equal``: every diameter is ``d50``.
* ``lognormal``: the mass distribution of diameters is log-normal with median ``d50`` and geometric
  standard deviation ``sigma_g``. Its number distribution is log-normal with the same sigma_g and
  median d50 * exp(-3 ln^2 sigma_g) (Hatch–Choate: weighting by d^3 shifts ln d by 3 ln^2 sigma_g).
* ``sieve``: diameters D_k (ascending) and mass fraction passing F_k. Between two sieves the mass
  is spread uniformly in ln D (a straight line on the usual semi-log grading plot); the number
  density is that mass density divided by D^3. The mass passing the finest sieve is given the
  finest sieve's diameter, the mass above the coarsest sieve (1 - F_last) the coarsest one's.
  D50 is then a property of the curve, not of ``d50`` (which a sieve grading ignores).
"""

from __future__ import annotations

import numpy as np

from ..errors import PackingError

#: Largest diameter ratio d_max / d_min a packing accepts. The cell list is sized by the largest
#: grain, so the cost of one collision grows as (d_max / d_min)^3 for the smallest grains;
#: beyond this the run would take hours, so it is refused up front.
MAX_SIZE_RATIO = 30.0


def validate(grading) -> None:
    """One-line errors for a grading that cannot be drawn."""
    if grading.kind != "sieve":
        return
    d = np.asarray(grading.sieve_diameters, float)
    f = np.asarray(grading.sieve_passing, float)
    if len(d) < 2:
        raise PackingError(f"packing.grading.sieve_diameters: {list(d)} must list at least 2 "
                           "sieve sizes (m) for a sieve grading")
    if len(f) != len(d):
        raise PackingError(f"packing.grading.sieve_passing: {len(f)} values for {len(d)} sieve "
                           "diameters; give one fraction passing per sieve")
    if np.any(d <= 0) or np.any(np.diff(d) <= 0):
        raise PackingError(f"packing.grading.sieve_diameters: {list(d)} must be > 0 m and "
                           "strictly ascending")
    if np.any(f < 0) or np.any(f > 1) or np.any(np.diff(f) < 0):
        raise PackingError(f"packing.grading.sieve_passing: {list(f)} must be fractions 0..1, "
                           "non-decreasing")
    if f[-1] <= f[0]:
        raise PackingError(f"packing.grading.sieve_passing: {list(f)} has no mass between the "
                           "finest and the coarsest sieve")


def number_median_lognormal(d50_mass: float, sigma_g: float) -> float:
    """Number median of a log-normal grading whose mass median is ``d50_mass`` (Hatch–Choate)."""
    return d50_mass * np.exp(-3.0 * np.log(sigma_g) ** 2)


def sieve_number_bins(diameters, passing):
    """Per sieve interval: (lower D, upper D, number probability), mass uniform in ln D, plus the
    two lumps at the end sieves (as intervals of zero width)."""
    d = np.asarray(diameters, float)
    f = np.asarray(passing, float)
    lo, hi, mass = [d[0]], [d[0]], [f[0]]           # fines lumped at the finest sieve
    lo += list(d[:-1])
    hi += list(d[1:])
    mass += list(np.diff(f))
    lo.append(d[-1])
    hi.append(d[-1])
    mass.append(1.0 - f[-1])                         # oversize lumped at the coarsest sieve
    lo, hi, mass = map(np.asarray, (lo, hi, mass))
    # number of grains per unit mass in a bin: mean of D^-3 under a mass density uniform in lnD
    with np.errstate(divide="ignore", invalid="ignore"):
        mean_inv_d3 = np.where(
            hi > lo, (lo ** -3 - hi ** -3) / (3.0 * np.log(hi / lo)), lo ** -3)
    number = mass * mean_inv_d3
    return lo, hi, number / number.sum()


def draw_diameters(grading, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` grain diameters (m) of ``grading`` (a :class:`~porous_eos.config.GradingConfig`)."""
    validate(grading)
    if grading.kind == "equal":
        return np.full(n, float(grading.d50))
    if grading.kind == "lognormal":
        median = number_median_lognormal(grading.d50, grading.sigma_g)
        d = median * np.exp(np.log(grading.sigma_g) * rng.standard_normal(n))
    else:
        lo, hi, prob = sieve_number_bins(grading.sieve_diameters, grading.sieve_passing)
        k = rng.choice(len(prob), size=n, p=prob)
        u = rng.random(n)
        # inverse CDF of a density proportional to D^-3 d(ln D) on [lo, hi]
        inv3 = lo[k] ** -3 - u * (lo[k] ** -3 - hi[k] ** -3)
        d = inv3 ** (-1.0 / 3.0)
    ratio = d.max() / d.min()
    if ratio > MAX_SIZE_RATIO:
        raise PackingError(
            f"packing.grading: {n} drawn grains span a diameter ratio of {ratio:.0f}, above the "
            f"{MAX_SIZE_RATIO:g} an event-driven packing can finish; narrow the grading "
            "(sigma_g or the sieve range)")
    return d


def mass_passing(diameters, sieve) -> np.ndarray:
    """Mass (volume) fraction of grains with diameter below each ``sieve`` size."""
    d = np.sort(np.asarray(diameters, float))
    cum = np.concatenate([[0.0], np.cumsum(d ** 3)]) / np.sum(d ** 3)
    return cum[np.searchsorted(d, np.asarray(sieve, float), side="left")]


def mass_median_diameter(diameters) -> float:
    """D50 by mass of a sample: the diameter below which half the grain volume lies
    (interpolated in ln D between the sorted grains' cumulative volume fractions, each grain
    counted at its mid-step)."""
    d = np.sort(np.asarray(diameters, float))
    w = d ** 3
    cum = (np.cumsum(w) - 0.5 * w) / w.sum()
    return float(np.exp(np.interp(0.5, cum, np.log(d))))


def curve_d50(diameters, passing) -> float:
    """D50 of a sieve curve: where the mass passing reaches 0.5 (interpolated in ln D)."""
    d = np.asarray(diameters, float)
    f = np.asarray(passing, float)
    if f[0] >= 0.5:
        return float(d[0])
    if f[-1] < 0.5:
        return float(d[-1])
    return float(np.exp(np.interp(0.5, f, np.log(d))))
