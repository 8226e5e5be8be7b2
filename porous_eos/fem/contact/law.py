"""The normal force of one contact spring: the penalty's own gap in series with an optional
rough surface layer (``contact.interface_stiffness``, ``contact.interface_closure``).

A spring closed by a gap g (m) carries its force F (N) through two compliances in series: the
penalty k_p (N/m) and the node's share of the grains' asperity layer, k_l = k_n A_node / 2
(setup.py). The layer is linear (it closes by F / k_l) or, given its largest closure U (m),
hyperbolic (Goodman 1976; Bandis, Lumsden & Barton 1983): F = k_l u / (1 - u/U), as stiff as
k_l at first and closing by at most U, so that beyond pore closure the grains meet as solids.
In series g = F / k_p + U F / (k_l U + F), a quadratic in F,

    F^2 + (k_l U + k_p U - k_p g) F - k_p k_l U g = 0,

with one positive root. The energy is the integral of F over g,

    E = F^2 / (2 k_p) + k_l U^2 [ln(1 + x) - x / (1 + x)],  x = F / (k_l U),

and the tangent dF/dg = 1 / (1/k_p + k_l U^2 / (k_l U + F)^2) rises from the series value at
F = 0 towards k_p as the layer closes. It never exceeds k_p, so the stable step's cap acts on
k_p; for a linear layer (tangent = the series value) on the series value, as for a smooth one.
:func:`.reference.normal_force` computes the same by root finding and quadrature.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def spring_force(gap, k_penalty, k_layer, closure, cap):
    """(F N, E J, secant F/g N/m, tangent dF/dg N/m) of a spring closed by ``gap`` (m):
    penalty ``k_penalty`` (N/m) in series with a layer of initial stiffness ``k_layer`` (N/m;
    0 = none, a smooth grain) and largest closure ``closure`` (m; 0 = a linear layer). ``cap``
    (N/m; inf = none) bounds the tangent (module docstring)."""
    if k_layer <= 0.0:
        k = min(k_penalty, cap)
        return k * gap, 0.5 * k * gap * gap, k, k
    if closure <= 0.0:
        k = min(k_penalty * k_layer / (k_penalty + k_layer), cap)
        return k * gap, 0.5 * k * gap * gap, k, k
    kp = min(k_penalty, cap)
    ku = k_layer * closure
    b = ku + kp * closure - kp * gap
    c = kp * ku * gap
    root = math.sqrt(b * b + 4.0 * c)
    # the positive root, each way free of cancellation
    force = 2.0 * c / (b + root) if b > 0.0 else 0.5 * (root - b)
    x = force / ku
    if x < 1e-3:
        # ln(1 + x) - x/(1 + x) = x^2/2 - 2x^3/3 + 3x^4/4 - ...: the difference cancels below
        layer = x * x * (0.5 - x * (2.0 / 3.0 - x * (0.75 - x * (0.8 - x * (5.0 / 6.0)))))
    else:
        layer = math.log1p(x) - x / (1.0 + x)
    energy = 0.5 * force * force / kp + ku * closure * layer
    tangent = 1.0 / (1.0 / kp + ku * closure / ((ku + force) * (ku + force)))
    secant = force / gap if gap > 0.0 else kp * k_layer / (kp + k_layer)
    return force, energy, secant, tangent


def initial_stiffness(k_penalty, k_layer):
    """Each spring's stiffness at no load (N/m): the penalty in series with its layer (the
    penalty alone where k_layer is 0). NumPy, over arrays."""
    k_penalty = np.asarray(k_penalty, dtype=np.float64)
    k_layer = np.asarray(k_layer, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(k_layer > 0, k_penalty * k_layer / (k_penalty + k_layer), k_penalty)
