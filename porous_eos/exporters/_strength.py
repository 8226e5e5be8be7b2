"""The granular strength every exporter writes: measured by the RVE's triaxial tests when the
EOS file has them (``build --strength``: ``/table/strength``, ``/table/shear_modulus``, see
porous_eos.strength), else the assumptions below, stated in each deck as assumed.

Assumed (a file built without the tests):

* the shear modulus from the unloading bulk modulus K = ρ c(ρ)² and Poisson's ratio
  :data:`POISSON_RATIO`: G = 3 K (1 - 2 nu) / (2 (1 + nu));
* a cohesionless Drucker-Prager cone fitted to Mohr-Coulomb in triaxial compression with the
  friction angle :data:`FRICTION_ANGLE_DEG`: sqrt(J2) = beta p, beta = 6 sin phi /
  (sqrt 3 (3 - sin phi)); in von Mises form sqrt(3 J2) = sqrt(3) beta p.

:func:`granular_strength` returns either as one :class:`GranularStrength`: G(ρ) and Y(P) knots
(Y the von Mises stress), a Poisson's ratio, the friction angle and the comment lines that say
where they come from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Poisson's ratio giving the shear modulus from the unloading bulk modulus (dry sand).
POISSON_RATIO = 0.3
#: Friction angle of the yield cone (dry sand), degrees.
FRICTION_ANGLE_DEG = 30.0
#: the range a hydrocode takes for Poisson's ratio (LAW133's starter refuses 0 and 0.5)
POISSON_RANGE = (0.01, 0.49)


def assumed_shear_modulus(bulk_modulus, nu: float = POISSON_RATIO):
    """G = 3 K (1 - 2 nu) / (2 (1 + nu)) (Pa, or K's unit); broadcasts over arrays."""
    return 3.0 * bulk_modulus * (1.0 - 2.0 * nu) / (2.0 * (1.0 + nu))


def drucker_prager_beta(friction_angle_deg: float = FRICTION_ANGLE_DEG) -> float:
    """beta of sqrt(J2) = beta p for the cone through Mohr-Coulomb's compression meridian."""
    sin_phi = math.sin(math.radians(friction_angle_deg))
    return 6.0 * sin_phi / (math.sqrt(3.0) * (3.0 - sin_phi))


def von_mises_yield_slope(friction_angle_deg: float = FRICTION_ANGLE_DEG) -> float:
    """dY/dp of the same cone with Y the von Mises stress sqrt(3 J2): 6 sin phi / (3 - sin phi)
    (1.2 at 30 degrees)."""
    return math.sqrt(3.0) * drucker_prager_beta(friction_angle_deg)


@dataclass(frozen=True)
class GranularStrength:
    """G(ρ) and Y(P) for a deck (SI): ``shear_density``/``shear_modulus`` and
    ``yield_pressure``/``yield_stress`` knots (Y the von Mises stress, piecewise linear,
    constant beyond the last knot), ``poisson_ratio``, ``friction_angle_deg``; ``measured``
    whether they come from the RVE's triaxial tests; ``lines`` say so, for a deck's comments."""

    measured: bool
    shear_density: np.ndarray
    shear_modulus: np.ndarray
    yield_pressure: np.ndarray
    yield_stress: np.ndarray
    poisson_ratio: float
    friction_angle_deg: float
    lines: tuple

    def j2_coefficients(self) -> tuple[float, float, float, float]:
        """(A0, A1, A2, largest error of Y) of J2 = A0 + A1 p + A2 p^2 fitted by least squares
        to Y^2 / 3 at the knots, cohesionless (A0 = 0): LS-DYNA MAT_005's yield surface. The
        error (Pa) is of sqrt(3 J2) against Y at the knots."""
        p, y = self.yield_pressure, self.yield_stress
        target = y ** 2 / 3.0
        a = np.column_stack([p, p ** 2])
        (a1, a2), *_ = np.linalg.lstsq(a, target, rcond=None)
        if a1 < 0 or a2 < 0:    # one term only, whichever fits better
            a1_only = max(float(np.dot(p, target) / np.dot(p, p)), 0.0)
            a2_only = max(float(np.dot(p ** 2, target) / np.dot(p ** 2, p ** 2)), 0.0)
            e1 = np.max(np.abs(np.sqrt(3 * a1_only * p) - y))
            e2 = np.max(np.abs(np.sqrt(3 * a2_only) * p - y))
            a1, a2 = (a1_only, 0.0) if e1 <= e2 else (0.0, a2_only)
        fitted = np.sqrt(np.maximum(3.0 * (a1 * p + a2 * p ** 2), 0.0))
        return 0.0, float(a1), float(a2), float(np.max(np.abs(fitted - y)))


def granular_strength(tables) -> GranularStrength:
    """The measured strength of ``tables`` (EosTables) when it has one, else the assumed one
    (module doc) over the table's density and pressure range."""
    strength = getattr(tables, "strength", None)
    if strength is not None:
        nu = float(np.clip(np.median(strength.poisson_ratio), *POISSON_RANGE))
        lines = (
            "strength MEASURED by triaxial tests of the RVE (porous-eos build --strength): "
            f"{len(strength.test_density)} tests at {_span(strength.test_density, 'kg/m^3')}",
            f"  Y(P): the failure states (largest deviator up to "
            f"{100 * strength.max_axial_strain:g} % axial strain at constant sigma3), from "
            f"(0, 0); secant friction angles {_angles(strength.test_friction_angle)} deg",
            "  G(rho) = (M - lambda)/2 from elastic cycles in uniaxial strain; Poisson's ratio "
            f"{nu:.3f} (median of the tests)")
        return GranularStrength(
            measured=True, shear_density=np.asarray(strength.shear_density, float),
            shear_modulus=np.asarray(strength.shear_modulus, float),
            yield_pressure=np.asarray(strength.pressure, float),
            yield_stress=np.asarray(strength.yield_stress, float), poisson_ratio=nu,
            friction_angle_deg=float(strength.friction_angle_deg), lines=lines)
    rho = np.asarray(tables.c_curve_density, float)
    k = rho * np.asarray(tables.c_curve_c, float) ** 2
    p_top = float(np.max(tables.loading_pressure))
    return GranularStrength(
        measured=False, shear_density=rho, shear_modulus=assumed_shear_modulus(k),
        yield_pressure=np.array([0.0, p_top]),
        yield_stress=np.array([0.0, von_mises_yield_slope() * p_top]),
        poisson_ratio=POISSON_RATIO, friction_angle_deg=FRICTION_ANGLE_DEG,
        lines=(f"strength ASSUMED (the EOS file has no triaxial tests; build --strength "
               f"measures them): G from Poisson's ratio {POISSON_RATIO:g} on K = rho c^2, "
               f"Y(P) a cohesionless cone of friction angle {FRICTION_ANGLE_DEG:g} deg",))


def _angles(values) -> str:
    return ", ".join(f"{a:.1f}" for a in values)


def _span(values, unit: str) -> str:
    values = np.asarray(values, float)
    return f"{values.min():.0f}-{values.max():.0f} {unit}" if len(values) > 1 \
        else f"{values[0]:.0f} {unit}"
