"""Grain material: hypoelastic-plastic quartz with respect to the true (logarithmic) strain.

Choice and why
--------------
* Pressure, rate form driven by D: ``p' = -K tr D``. J2 plastic flow is isochoric, so this
  integrates to ``p = K ln(V0 / V)``, K times the volumetric true strain, exactly up to the
  O(dt^2) error of the mid-step tr D per step (a total form K ln(V0/V) would need a log per
  element and step, which stops the element loop from vectorising). The nodal-averaged pressure
  tet uses the total form per node, ``p_node = K ln(V0_node / V_node)``, averaged over the 4
  nodes of each tet (Bonet & Burton 1998; LS-DYNA ELFORM 13).
* Deviator, rate form with the Jaumann objective rate (as LS-DYNA's elastic-plastic solids):
  ``s' = s_rot + 2 G dt dev(D)``. The rotation of the old stress uses the Hughes-Winget
  (Cayley) increment ``R = (I - dt/2 W)^-1 (I + dt/2 W)``, exactly orthogonal, so a rigid rotation
  leaves the stress invariants unchanged to round-off; D and W are taken on the mid-step
  geometry, where the velocity gradient of a rigid rotation is exactly skew (D = 0).
  For coaxial (non-rotating) paths this integrates to s = 2G dev(ln V) exactly in the limit of
  small steps: linear isotropic elasticity in the logarithmic strain, the paper's choice.
  Hencky hyperelasticity would do the same with a polar decomposition per element and step,
  several times the cost, for no difference at quartz's elastic strains (< 1 %).
* J2 plasticity, linear isotropic hardening ``sigma_flow = sigma_y + beta eps_p``, radial return
  written branch-free with max(): ``d eps_p = max(q_trial - sigma_flow, 0) / (3G + beta)``, exact
  for linear hardening.

The numba element pass (element.element_pass) carries this update inline, so that the loop over
a block of elements vectorises; the NumPy functions below are the readable reference the tests
compare it with.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Material:
    """Grain material constants, SI: density kg/m^3, moduli and stresses Pa."""

    density: float
    bulk_modulus: float
    shear_modulus: float
    yield_stress: float
    hardening: float

    @classmethod
    def from_config(cls, cfg) -> "Material":
        """From a ``MaterialConfig`` (config section ``material``)."""
        return cls(float(cfg.density), float(cfg.bulk_modulus), float(cfg.shear_modulus),
                   float(cfg.yield_stress), float(cfg.hardening))

    @property
    def constrained_modulus(self) -> float:
        """K + 4G/3 (Pa): the longitudinal (P-wave) modulus."""
        return self.bulk_modulus + 4.0 * self.shear_modulus / 3.0

    @property
    def wave_speed(self) -> float:
        """Longitudinal wave speed sqrt((K + 4G/3)/rho) (m/s)."""
        return float(np.sqrt(self.constrained_modulus / self.density))

    @property
    def young_modulus(self) -> float:
        K, G = self.bulk_modulus, self.shear_modulus
        return 9.0 * K * G / (3.0 * K + G)


VOIGT = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0))


def to_tensor(s6: np.ndarray) -> np.ndarray:
    """(..., 6) xx, yy, zz, xy, yz, zx -> (..., 3, 3) symmetric."""
    s6 = np.asarray(s6)
    t = np.empty(s6.shape[:-1] + (3, 3))
    for k, (i, j) in enumerate(VOIGT):
        t[..., i, j] = s6[..., k]
        t[..., j, i] = s6[..., k]
    return t


def to_voigt(t: np.ndarray) -> np.ndarray:
    return np.stack([t[..., i, j] for i, j in VOIGT], axis=-1)


def cayley_rotation(W: np.ndarray, dt: float) -> np.ndarray:
    """Hughes-Winget rotation (I - dt/2 W)^-1 (I + dt/2 W) for spin tensors W (..., 3, 3)."""
    eye = np.broadcast_to(np.eye(3), W.shape)
    return np.linalg.solve(eye - 0.5 * dt * W, eye + 0.5 * dt * W)


def update_stress(stress: np.ndarray, eps_p: np.ndarray, L: np.ndarray, dt: float,
                  pressure: np.ndarray, mat: Material):
    """Reference stress update of many points: returns (new stress (n,3,3), new eps_p, d eps_p,
    rotated old stress (n,3,3)).

    ``stress`` (n, 3, 3) the old Cauchy stress, ``L`` (n, 3, 3) the velocity gradient, ``pressure``
    (n,) the new pressure (rate form or nodal average, computed by the caller).
    """
    G, beta = mat.shear_modulus, mat.hardening
    D = 0.5 * (L + np.swapaxes(L, -1, -2))
    W = 0.5 * (L - np.swapaxes(L, -1, -2))
    R = cayley_rotation(W, dt)
    rotated = R @ stress @ np.swapaxes(R, -1, -2)
    eye = np.eye(3)
    dev = lambda t: t - np.trace(t, axis1=-2, axis2=-1)[..., None, None] / 3.0 * eye
    s_trial = dev(rotated) + 2.0 * G * dt * dev(D)
    q_trial = np.sqrt(1.5 * np.einsum("nij,nij->n", s_trial, s_trial))
    flow = mat.yield_stress + beta * eps_p
    d_eps_p = np.maximum(q_trial - flow, 0.0) / (3.0 * G + beta)
    scale = 1.0 - 3.0 * G * d_eps_p / np.maximum(q_trial, 1e-300)
    new = scale[:, None, None] * s_trial - pressure[:, None, None] * eye
    return new, eps_p + d_eps_p, d_eps_p, rotated


def von_mises(stress6: np.ndarray) -> np.ndarray:
    """Equivalent (von Mises) stress of (..., 6) Voigt stresses (Pa)."""
    s = to_tensor(stress6)
    dev = s - np.trace(s, axis1=-2, axis2=-1)[..., None, None] / 3.0 * np.eye(3)
    return np.sqrt(1.5 * np.einsum("...ij,...ij->...", dev, dev))
