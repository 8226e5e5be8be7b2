"""The hollow sphere's pore closure (porous_models/hollow_sphere.py) against truths: Carroll &
Holt's perfectly plastic collapse pressure, a quadrature over the shell's strain field made here
from the kinematics alone, the work balance (pressure times closed pore volume = plastic
dissipation in the shell), and the solid's sqrt(K/rho) once the pores are closed."""

import numpy as np
import pytest
from scipy.integrate import quad

from porous_eos.porous_models.hollow_sphere import HollowSphere

SIGMA_Y, BETA, K_S, RHO_S = 40.0e6, 400.0e6, 37.7e9, 2650.0
F0 = 0.4776


def _sphere(hardening=BETA, porosity_0=F0):
    return HollowSphere(SIGMA_Y, hardening, K_S, RHO_S, porosity_0)


def _radii(f):
    """(a^3, b^3) at porosity f, the solid's volume 1 - f0 (units 4 pi / 3, b0 = 1)."""
    b3 = (1.0 - F0) / (1.0 - f)
    return f * b3, b3


def _shell_strain(v, f):
    """e_p of the shell whose current inner volume is v = r^3 at porosity f: the shell started
    at r0^3 = v + a0^3 - a^3, and e_p = 2 |ln(r / r0)|."""
    a3, _ = _radii(f)
    return (2.0 / 3.0) * np.log((v + F0 - a3) / v)


@pytest.mark.parametrize("f", [0.3, 0.05, 1e-3])
def test_perfect_plasticity_is_carroll_and_holt(f):
    # P = (2/3) Y ln(alpha / (alpha - 1)), alpha = 1 / (1 - f) (Carroll & Holt 1972)
    alpha = 1.0 / (1.0 - f)
    expected = 2.0 / 3.0 * SIGMA_Y * np.log(alpha / (alpha - 1.0))
    assert float(_sphere(hardening=0.0).pressure_at_porosity(f)) == pytest.approx(expected,
                                                                                 rel=1e-12)


@pytest.mark.parametrize("f", [0.3, 0.05, 1e-3])
def test_the_hardening_term_is_the_integral_over_the_strain_field(f):
    # P = 2 int_a^b sigma_flow dr / r = (2/3) int sigma_flow dv / v with v = r^3
    a3, b3 = _radii(f)
    integrand = lambda v: (SIGMA_Y + BETA * _shell_strain(v, f)) / v  # noqa: E731
    expected = 2.0 / 3.0 * quad(integrand, a3, b3, limit=200, epsabs=0, epsrel=1e-11)[0]
    assert float(_sphere().pressure_at_porosity(f)) == pytest.approx(expected, rel=1e-8)


def test_the_work_of_the_pressure_is_the_shells_plastic_dissipation():
    """From f0 to f the outer pressure does P d(b^3) of work on the shell (units 4 pi / 3),
    all of it dissipated by the plastic flow: int (sigma_y e + beta e^2 / 2) d(r^3) over the
    shell."""
    sphere, f = _sphere(), 0.01
    b3 = lambda g: (1.0 - F0) / (1.0 - g)  # noqa: E731
    db3 = lambda g: (1.0 - F0) / (1.0 - g) ** 2  # noqa: E731
    work = quad(lambda g: float(sphere.pressure_at_porosity(g)) * db3(g), f, F0,
                limit=200, epsrel=1e-10)[0]
    a3, b3_now = _radii(f)

    def dissipated(v):
        e = _shell_strain(v, f)
        return SIGMA_Y * e + 0.5 * BETA * e * e

    dissipation = quad(dissipated, a3, b3_now, limit=200, epsrel=1e-10)[0]
    assert work == pytest.approx(dissipation, rel=1e-7)
    assert b3(f) == pytest.approx(b3_now)


def test_density_and_porosity_invert_each_other():
    sphere = _sphere()
    f = np.array([0.2, 0.02, 2e-3, 2e-5])
    rho = sphere.density_at_porosity(f)
    assert np.all(np.diff(rho) > 0)                      # denser as the pores close
    assert sphere.porosity(rho) == pytest.approx(f, rel=1e-9)
    assert sphere.pressure(rho) == pytest.approx(sphere.pressure_at_porosity(f), rel=1e-8)


def test_closed_pores_give_the_solids_slope():
    # perfectly plastic grains: the pores are closed long before 2750 kg/m^3, and the loading
    # slope is the solid's K / rho
    sphere = _sphere(hardening=0.0)
    assert float(sphere.porosity(2750.0)) < 1e-9
    assert float(sphere.sound_speed(2750.0)) == pytest.approx(np.sqrt(K_S / 2750.0), rel=1e-3)


def test_hardening_keeps_pores_open_and_the_slope_below_the_solids():
    # with beta = 400 MPa, e_p of a few next to a pore: a per cent open at GPa pressures
    sphere = _sphere()
    assert 0.01 < float(sphere.porosity(2700.0)) < 0.03
    assert float(sphere.sound_speed(2715.0)) < 0.8 * np.sqrt(K_S / 2715.0)


def test_a_porosity_outside_zero_to_one_is_refused():
    with pytest.raises(ValueError, match="porosity_0"):
        _sphere(porosity_0=1.2)
