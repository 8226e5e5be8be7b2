"""The contact spring's force law (porous_eos/fem/contact/law.py) against truths: the hyperbolic
joint-closure law of a layer alone, springs in series, the energy as the integral of the force,
the tangent as its derivative, the cap on the tangent; and the numba law against the NumPy
reference's root finding and quadrature."""

import numpy as np
import pytest

from porous_eos.fem.contact.law import initial_stiffness, spring_force
from porous_eos.fem.contact.reference import normal_force

K_PENALTY, K_LAYER, CLOSURE = 2e6, 5e5, 1e-7      # N/m, N/m, m
GAPS = CLOSURE * np.geomspace(1e-6, 1e3, 37)


@pytest.mark.parametrize("closure", [0.0, CLOSURE])
@pytest.mark.parametrize("k_layer", [0.0, K_LAYER, 50 * K_PENALTY])
def test_the_numba_law_is_the_reference_s(k_layer, closure):
    for gap in GAPS:
        fast = spring_force(gap, K_PENALTY, k_layer, closure, np.inf)
        slow = normal_force(gap, K_PENALTY, k_layer, closure)
        np.testing.assert_allclose(fast, slow, rtol=1e-10, err_msg=f"gap {gap:g}")


def test_a_layer_behind_a_rigid_penalty_is_the_hyperbola():
    """With the penalty 1e15 times stiffer the gap is the layer's closure u: F = k u / (1 - u/U),
    closing by at most U whatever the force."""
    for u in CLOSURE * np.array([1e-4, 0.1, 0.5, 0.9, 0.99]):
        force = spring_force(u, 1e15 * K_LAYER, K_LAYER, CLOSURE, np.inf)[0]
        assert force == pytest.approx(K_LAYER * u / (1 - u / CLOSURE), rel=1e-9)


def test_in_series_the_compliances_add():
    """g = F / k_p + u(F), u(F) = F U / (k_l U + F) the hyperbola's inverse; with U -> inf the
    linear series spring k_p k_l / (k_p + k_l)."""
    for gap in GAPS:
        force = spring_force(gap, K_PENALTY, K_LAYER, CLOSURE, np.inf)[0]
        assert force / K_PENALTY + force * CLOSURE / (K_LAYER * CLOSURE + force) \
            == pytest.approx(gap, rel=1e-12)
    series = K_PENALTY * K_LAYER / (K_PENALTY + K_LAYER)
    assert initial_stiffness(K_PENALTY, K_LAYER) == pytest.approx(series, rel=1e-15)
    assert spring_force(1e-9, K_PENALTY, K_LAYER, 1e3, np.inf)[2] == pytest.approx(series,
                                                                                  rel=1e-9)
    linear = spring_force(1e-9, K_PENALTY, K_LAYER, 0.0, np.inf)
    assert linear == pytest.approx((series * 1e-9, 0.5 * series * 1e-18, series, series),
                                   rel=1e-15)


def test_the_energy_integrates_the_force_and_the_tangent_differentiates_it():
    for gap in GAPS[GAPS < 100 * CLOSURE]:
        step = 1e-5 * gap
        above = spring_force(gap + step, K_PENALTY, K_LAYER, CLOSURE, np.inf)
        below = spring_force(gap - step, K_PENALTY, K_LAYER, CLOSURE, np.inf)
        force, _, secant, tangent = spring_force(gap, K_PENALTY, K_LAYER, CLOSURE, np.inf)
        assert (above[1] - below[1]) / (2 * step) == pytest.approx(force, rel=1e-8)
        assert (above[0] - below[0]) / (2 * step) == pytest.approx(tangent, rel=1e-8)
        assert secant == pytest.approx(force / gap, rel=1e-14)


def test_the_tangent_stiffens_towards_the_penalty_and_the_cap_bounds_it():
    """The layer stiffens as it closes: the tangent rises from the series value to k_p, never
    past it, so a cap on k_p (the stable step's) bounds it; a linear layer's is capped whole."""
    tangents = [spring_force(g, K_PENALTY, K_LAYER, CLOSURE, np.inf)[3] for g in GAPS]
    assert np.all(np.diff(tangents) > 0)
    assert tangents[0] == pytest.approx(initial_stiffness(K_PENALTY, K_LAYER), rel=1e-4)
    assert tangents[-1] < K_PENALTY and tangents[-1] == pytest.approx(K_PENALTY, rel=1e-5)
    cap = 0.5 * K_PENALTY
    capped = [spring_force(g, K_PENALTY, K_LAYER, CLOSURE, cap)[3] for g in GAPS]
    assert max(capped) <= cap
    assert spring_force(1e-9, K_PENALTY, K_LAYER, 0.0, 0.1 * K_LAYER)[3] == 0.1 * K_LAYER
