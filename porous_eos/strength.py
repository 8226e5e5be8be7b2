"""The granular strength tables, from the RVE's triaxial tests (porous_eos/simulate/triaxial.py):
the failure envelope Y(P) and the shear modulus G(ρ), as the EOS file's ``/table/strength``
and ``/table/shear_modulus`` (docs/eos_file.md) and the exporters' strength input.

Y is the von Mises stress sqrt(3 J2), which for the axisymmetric stress of a triaxial test is
the deviator q = σ1 − σ3; P the mean stress. The envelope passes through the failure states
(P_f, q_f) of the tests, from (0, 0) (a dry cohesionless sand has no strength without
pressure); it never decreases (a hydrocode's Y(P) must not) and is constant beyond the last
test. The friction angle is that of the cohesionless Mohr-Coulomb compression meridian
q = M P fitted by least squares through every failure state, sin φ = 3 M / (6 + M); the
envelope of a compacting packing of plastic grains bends over towards the grains' flow stress,
so this one angle is dominated by the densest tests, and each test's secant angle (through its
own failure state) is kept beside it.

G is measured twice at each test's density, and both are kept:

* ``G`` from the probe's elastic cycle in uniaxial strain, G = (M − λ)/2: the direct one, which
  the exporters use;
* ``G_from_M_K`` = 3 (M − K)/4 with the probe's M and the K of the isotropic unloading
  (ρ c(ρ)² of the EOS table), the estimate the issue asked to compare.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import FileFormatError, UserError
from .io import write_dataset

class FitError(UserError):
    """Triaxial tests that give no strength table."""


#: (dataset, attribute, units) of /table/strength
STRENGTH_DATASETS = (
    ("pressure", "pressure", "Pa"),
    ("yield", "yield_stress", "Pa"),
    ("test_density", "test_density", "kg/m^3"),
    ("test_confinement", "test_confinement", "Pa"),
    ("test_failure_pressure", "test_failure_pressure", "Pa"),
    ("test_failure_deviator", "test_failure_deviator", "Pa"),
    ("test_failure_axial_strain", "test_failure_axial_strain", "1"),
    ("test_peaked", "test_peaked", "1"),
    ("test_friction_angle", "test_friction_angle", "deg"),
)
#: (dataset, attribute, units) of /table/shear_modulus
SHEAR_DATASETS = (
    ("density", "shear_density", "kg/m^3"),
    ("G", "shear_modulus", "Pa"),
    ("G_error", "shear_modulus_error", "Pa"),
    ("G_from_M_K", "shear_modulus_from_m_k", "Pa"),
    ("constrained_modulus", "constrained_modulus", "Pa"),
    ("bulk_modulus_probe", "bulk_modulus_probe", "Pa"),
    ("bulk_modulus_isotropic", "bulk_modulus_isotropic", "Pa"),
    ("poisson_ratio", "poisson_ratio", "1"),
)
FAILURE_CRITERION = ("the largest deviator stress q = σ1 − σ3 of a drained triaxial "
                     "compression at constant σ3, up to the axial strain limit "
                     "(ASTM D7181: the peak, or q at 15 % axial strain)")


@dataclass
class StrengthTable:
    """Y(P) and G(ρ) (module doc), SI. ``pressure``/``yield_stress`` the envelope's knots;
    ``test_*`` one entry per test (density before the probe, confinement σ3, failure state,
    axial strain at failure, 1 where q peaked, secant friction angle); the shear-modulus
    arrays one entry per test whose probe is valid (:func:`fit_strength`)."""

    pressure: np.ndarray
    yield_stress: np.ndarray
    friction_angle_deg: float
    test_density: np.ndarray
    test_confinement: np.ndarray
    test_failure_pressure: np.ndarray
    test_failure_deviator: np.ndarray
    test_failure_axial_strain: np.ndarray
    test_peaked: np.ndarray
    test_friction_angle: np.ndarray
    shear_density: np.ndarray
    shear_modulus: np.ndarray
    shear_modulus_error: np.ndarray
    shear_modulus_from_m_k: np.ndarray
    constrained_modulus: np.ndarray
    bulk_modulus_probe: np.ndarray
    bulk_modulus_isotropic: np.ndarray
    poisson_ratio: np.ndarray
    max_axial_strain: float

    def yield_at(self, p):
        """Y(P) (Pa): piecewise linear through the knots, constant beyond the last."""
        return np.interp(p, self.pressure, self.yield_stress)

    def shear_modulus_at(self, rho):
        """G(ρ) (Pa): piecewise linear through the tests, constant beyond the first and last."""
        return np.interp(rho, self.shear_density, self.shear_modulus)

    # ---- HDF5 -----------------------------------------------------------------------------
    def write_groups(self, root) -> None:
        sg = root.require_group("table/strength")
        for name, attr, units in STRENGTH_DATASETS:
            write_dataset(sg, name, getattr(self, attr), units)
        sg.attrs["friction_angle"] = float(self.friction_angle_deg)
        sg.attrs["friction_angle_units"] = "deg"
        sg.attrs["friction_angle_method"] = ("cohesionless cone q = M P, least squares "
                                             "through every failure state; "
                                             "test_friction_angle: each test's secant angle")
        sg.attrs["max_axial_strain"] = float(self.max_axial_strain)
        sg.attrs["max_axial_strain_units"] = "1"
        sg.attrs["yield_measure"] = "von Mises stress sqrt(3 J2) against the mean stress"
        sg.attrs["failure_criterion"] = FAILURE_CRITERION
        gg = root.require_group("table/shear_modulus")
        for name, attr, units in SHEAR_DATASETS:
            write_dataset(gg, name, getattr(self, attr), units)
        gg.attrs["method"] = ("G = (M - lambda)/2 from an elastic cycle in uniaxial strain at "
                              "rest; G_from_M_K = 3 (M - K)/4 with K = rho c^2 of the "
                              "isotropic unloading")

    @classmethod
    def read_groups(cls, root, origin: str = "file") -> "StrengthTable | None":
        """The tables, or None when the file has none (built without strength tests)."""
        if "table/strength" not in root:
            return None
        if "table/shear_modulus" not in root:
            raise FileFormatError(f"{origin}: /table/strength without /table/shear_modulus")
        sg, gg = root["table/strength"], root["table/shear_modulus"]
        values = {}
        for g, specs, where in ((sg, STRENGTH_DATASETS, "strength"),
                                (gg, SHEAR_DATASETS, "shear_modulus")):
            for name, attr, _ in specs:
                if name not in g:
                    raise FileFormatError(f"{origin}: /table/{where} has no {name!r} dataset")
                values[attr] = np.asarray(g[name][()], dtype=np.float64)
        for key in ("friction_angle", "max_axial_strain"):
            if key not in sg.attrs:
                raise FileFormatError(f"{origin}: /table/strength has no {key!r} attribute")
        table = cls(**values, friction_angle_deg=float(sg.attrs["friction_angle"]),
                    max_axial_strain=float(sg.attrs["max_axial_strain"]))
        table.check(origin)
        return table

    def check(self, origin: str = "file") -> None:
        """One FileFormatError line for what no hydrocode can take: a value that is not
        finite, an envelope whose pressures do not increase from 0 or whose yield decreases,
        a G(ρ) whose densities do not increase or whose G is not positive."""
        for name, attr, _ in STRENGTH_DATASETS + SHEAR_DATASETS:
            values = getattr(self, attr)
            if not np.all(np.isfinite(values)):
                where = "strength" if (name, attr, _) in STRENGTH_DATASETS else "shear_modulus"
                raise FileFormatError(f"{origin}: /table/{where}/{name} holds a value that is "
                                      "not finite")
        p, y = self.pressure, self.yield_stress
        if len(p) < 2 or p[0] != 0.0 or np.any(np.diff(p) <= 0):
            raise FileFormatError(f"{origin}: /table/strength/pressure must start at 0 and "
                                  "increase")
        if np.any(y < 0) or np.any(np.diff(y) < 0):
            raise FileFormatError(f"{origin}: /table/strength/yield must be >= 0 and never "
                                  "decrease")
        if len(self.shear_density) < 1 or np.any(np.diff(self.shear_density) <= 0):
            raise FileFormatError(f"{origin}: /table/shear_modulus/density must increase")
        if np.any(self.shear_modulus <= 0):
            raise FileFormatError(f"{origin}: /table/shear_modulus/G must be > 0")


def friction_angle_deg(pressure, deviator) -> float:
    """φ (degrees) of the cohesionless compression meridian q = M P through the points by least
    squares: sin φ = 3 M / (6 + M) (M < 3; a steeper envelope gives 90)."""
    p, q = np.asarray(pressure, float), np.asarray(deviator, float)
    slope = float(np.dot(p, q) / np.dot(p, p))
    sin_phi = min(3.0 * slope / (6.0 + slope), 1.0)
    return float(np.degrees(np.arcsin(max(sin_phi, 0.0))))


def fit_strength(tests, curves, max_axial_strain: float) -> StrengthTable:
    """The tables from the ``tests`` (TriaxialTest, any order) and the EOS ``curves``, whose
    sound speed gives the isotropic K = ρ c² at each test's density. G(ρ) keeps the tests whose
    probe gave M, G and K > 0 and G above its standard error (an anisotropic loose packing can
    give λ > M, or axes that disagree by more than G)."""
    tests = sorted(tests, key=lambda t: t.density)
    density = np.array([t.density for t in tests])
    p_f = np.array([t.failure_pressure for t in tests])
    q_f = np.array([t.failure_deviator for t in tests])
    order = np.argsort(p_f)
    knots_p = np.concatenate([[0.0], p_f[order]])
    knots_y = np.maximum.accumulate(np.concatenate([[0.0], np.maximum(q_f[order], 0.0)]))
    # G(ρ) from the tests whose probe is an isotropic elasticity (M, G, K > 0) with G above
    # its own standard error (a loose packing's axes can disagree more than that)
    valid = [t for t in tests if t.probe["M"] > 0 and t.probe["G"] > 0 and t.probe["K"] > 0
             and t.probe["G"] > t.probe.get("G_error", 0.0)]
    if not valid:
        raise FitError("strength: no triaxial test gave a shear modulus from its elastic "
                       "probe (M, G, K > 0 and G above its standard error); no G(rho) table")
    rho_g = np.array([t.density for t in valid])
    m = np.array([t.probe["M"] for t in valid])
    lam = np.array([t.probe["lam"] for t in valid])
    g = 0.5 * (m - lam)
    k_probe = (m + 2.0 * lam) / 3.0
    k_iso = rho_g * np.asarray(curves.sound_speed_at(rho_g), float) ** 2
    nu = (3.0 * k_probe - 2.0 * g) / (2.0 * (3.0 * k_probe + g))
    return StrengthTable(
        pressure=knots_p, yield_stress=knots_y, friction_angle_deg=friction_angle_deg(p_f, q_f),
        test_density=density, test_confinement=np.array([t.confinement for t in tests]),
        test_failure_pressure=p_f, test_failure_deviator=q_f,
        test_failure_axial_strain=np.array([t.path["axial_strain"][t.failure] for t in tests]),
        test_peaked=np.array([float(t.peaked) for t in tests]),
        test_friction_angle=np.array([friction_angle_deg([p], [q]) for p, q in zip(p_f, q_f)]),
        shear_density=rho_g, shear_modulus=g,
        shear_modulus_error=np.array([t.probe.get("G_error", np.nan) for t in valid]),
        shear_modulus_from_m_k=0.75 * (m - k_iso),
        constrained_modulus=m, bulk_modulus_probe=k_probe, bulk_modulus_isotropic=k_iso,
        poisson_ratio=nu, max_axial_strain=float(max_axial_strain))
