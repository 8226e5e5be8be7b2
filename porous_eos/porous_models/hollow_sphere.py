"""The closure of the last pores: a hollow sphere of linear-hardening plastic solid under
external pressure (Carroll & Holt 1972, with the hardening of the grains, sigma_y + beta e_p).

Near full compaction the pores are isolated voids, each in a shell of solid that flows
plastically as it closes. The shell of inner radius a and outer radius b (porosity
f = (a/b)^3), incompressible in its plastic flow, is fully plastic with the equilibrium
d sigma_r / dr = 2 (sigma_theta - sigma_r) / r and the yield condition
|sigma_theta - sigma_r| = sigma_flow, so that the pressure that holds it at porosity f is

    P(f) = 2 int_a^b sigma_flow(e_p(r)) dr / r.

A material shell that started at radius r0 (porosity f0) is now at r with
r^3 - a^3 = r0^3 - a0^3; its equivalent plastic strain is e_p = 2 |ln(r / r0)|
(e_r = -2 e_theta). With sigma_flow = sigma_y + beta e_p the integral has a closed form,

    P(f) = (2/3) sigma_y ln(1/f) + (4 beta / 9) [Li2(-u_b) - Li2(-u_a)],
    u = (a0^3 - a^3) / r^3 at r = a, b  (b0 = 1),

the first term Carroll & Holt's perfectly plastic pore collapse, P = (2/3) Y ln(alpha /
(alpha - 1)) with alpha = 1 / (1 - f). The solid matrix carries the mean pressure P / (1 - f)
(the average stress theorem) and is compressed by the grains' own law, P_m = K ln(rho_s /
rho_s0), so the bulk density is rho = rho_s0 exp(P / ((1 - f) K)) (1 - f).

This is what the loading curve beyond rho_s0 must follow while the pores are still closing:
with beta > 0 the solid next to a pore has hardened by beta e_p with e_p of a few, so the last
per cent of porosity needs gigapascals, and the loading slope there stays well below the
solid's sqrt(K / rho_s) (tests/test_simulate.py). The shell is an idealization of the pore's
geometry: f0 (the porosity the flow starts from) sets how much the shell has hardened, and the
pressure at a given f depends on it (``validation/contact_closure.py --hollow-sphere`` prints
that dependence), less so the closer the pores are to closed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import spence

#: Bisection steps of the inversion rho -> f, on ln f in [ln SMALLEST_POROSITY, ln f0].
BISECTION_STEPS = 60
#: Below this porosity the pores count as closed: the curve is the solid's, K ln(rho/rho_s0)
#: (continuous with the shell's to 1e-12 of P).
SMALLEST_POROSITY = 1e-12


def _dilog_of_minus(u):
    """Li2(-u) for u >= 0 (scipy's spence(z) is Li2(1 - z))."""
    return spence(1.0 + np.asarray(u, float))


@dataclass(frozen=True)
class HollowSphere:
    """Pore closure in a linear-hardening plastic solid (module docstring). SI units."""

    yield_stress: float   # Pa, sigma_y
    hardening: float      # Pa, beta in sigma = sigma_y + beta e_p
    bulk_modulus: float   # Pa, K of the solid, P_m = K ln(rho_s / rho_s0)
    rho_s0: float         # kg/m^3, the solid's density at zero pressure
    porosity_0: float     # 1, f0: the porosity the shell's plastic flow starts from

    def __post_init__(self):
        if not 0.0 < self.porosity_0 < 1.0:
            raise ValueError(f"porosity_0 = {self.porosity_0!r}: must lie in (0, 1)")

    def _radii(self, f):
        """(a^3, b^3) at porosity f of the shell whose solid volume is 1 - f0 (b0 = 1)."""
        f = np.asarray(f, float)
        b3 = (1.0 - self.porosity_0) / (1.0 - f)
        return f * b3, b3

    def pressure_at_porosity(self, f):
        """Pa: the external pressure that holds the shell at porosity f (0 < f <= f0)."""
        f = np.asarray(f, float)
        a3, b3 = self._radii(f)
        swept = self.porosity_0 - a3            # a0^3 - a^3
        hardened = _dilog_of_minus(swept / b3) - _dilog_of_minus(swept / a3)
        return (2.0 / 3.0) * self.yield_stress * np.log(1.0 / f) \
            + (4.0 / 9.0) * self.hardening * hardened

    def density_at_porosity(self, f):
        """kg/m^3: the bulk density at porosity f, the matrix compressed by P / (1 - f)."""
        f = np.asarray(f, float)
        matrix_pressure = self.pressure_at_porosity(f) / (1.0 - f)
        return self.rho_s0 * np.exp(matrix_pressure / self.bulk_modulus) * (1.0 - f)

    def porosity(self, rho):
        """The porosity f at bulk density rho (bisection on ln f; density_at_porosity falls
        monotonically with f): f0 below the density at which the shell starts to flow, 0 where
        the pores are closed (f < SMALLEST_POROSITY)."""
        rho = np.asarray(rho, float)
        return np.where(rho >= self.density_at_porosity(SMALLEST_POROSITY), 0.0,
                        self._open_porosity(rho))

    def _open_porosity(self, rho):
        lo = np.full(rho.shape, np.log(SMALLEST_POROSITY))   # dense end
        hi = np.full(rho.shape, np.log(self.porosity_0))
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            too_open = self.density_at_porosity(np.exp(mid)) < rho
            hi = np.where(too_open, mid, hi)
            lo = np.where(too_open, lo, mid)
        return np.exp(0.5 * (lo + hi))

    def pressure(self, rho):
        """Pa: the loading pressure at bulk density rho: the shell's while the pores close
        (its collapse pressure at f0 below the density it starts from), the solid's once they
        are closed."""
        rho = np.asarray(rho, float)
        f = self.porosity(rho)
        closed = f == 0.0
        solid = self.bulk_modulus * np.log(rho / self.rho_s0)
        return np.where(closed, solid, self.pressure_at_porosity(np.where(closed, self.porosity_0, f)))

    def sound_speed(self, rho, step: float = 0.5):
        """m/s: sqrt(dP/drho) of the loading curve at rho (central difference over +-step
        kg/m^3)."""
        rho = np.asarray(rho, float)
        slope = (self.pressure(rho + step) - self.pressure(rho - step)) / (2.0 * step)
        return np.sqrt(slope)
