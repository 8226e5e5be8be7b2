"""The EOS tables: what the fit (:func:`porous_eos.fit.fit_branches`) gives, the EOS file's
``/table`` and ``/quality`` groups hold, and the exporters, the studies and validation read.

:class:`EosCurves` are the fitted curves that define the EOS, with the functions that evaluate it
from those arrays alone (so tables read back from a file behave identically);
:class:`EosTables` adds what is sampled from them (the hydrocode knots, the unloading grid), the
sound speed per branch, the quality figures and, for a study's mean, the spread. Arrays are SI
(see ``docs/eos_file.md`` for the datasets and their units).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import FileFormatError, UserError
from .io import require_group, write_dataset
from .quantity import Quantity, read_quantities, write_quantities
from .strength import StrengthTable


class FitError(UserError):
    """Branches that cannot be turned into tables (too few points, no unloading, c^2 <= 0), or
    tables an exporter cannot take (not monotone)."""


# (group, dataset, EosTables attribute, units)
TABLE_DATASETS = (
    ("table/loading", "density", "loading_density", "kg/m^3"),
    ("table/loading", "pressure", "loading_pressure", "Pa"),
    ("table/loading", "knot_density", "loading_knot_density", "kg/m^3"),
    ("table/loading", "knot_pressure", "loading_knot_pressure", "Pa"),
    ("table/sound_speed", "rho_max", "sound_speed_rho_max", "kg/m^3"),
    ("table/sound_speed", "c", "sound_speed_c", "m/s"),
    ("table/sound_speed", "c_error", "sound_speed_c_error", "m/s"),
    ("table/sound_speed", "c_raw", "sound_speed_c_raw", "m/s"),
    ("table/sound_speed", "curve_density", "c_curve_density", "kg/m^3"),
    ("table/sound_speed", "curve_c", "c_curve_c", "m/s"),
    ("table/sound_speed", "knot_density", "c_knot_density", "kg/m^3"),
    ("table/sound_speed", "knot_c", "c_knot_c", "m/s"),
    ("table/unloading", "density", "surface_density", "kg/m^3"),
    ("table/unloading", "rho_max", "surface_rho_max", "kg/m^3"),
    ("table/unloading", "pressure", "surface_pressure", "Pa"),
    ("table/unloading", "shape_s", "shape_s", "1"),
    ("table/unloading", "shape_f", "shape_f", "1"),
    ("table/unloading", "branch_rho_max", "branch_rho_max", "kg/m^3"),
    ("table/unloading", "branch_rho_zero", "branch_rho_zero", "kg/m^3"),
)

# optional companions of a table, same shape and units as the dataset they go with:
# (EosTables dict key, group, that dataset). Two kinds: the 1-sigma spread over realizations
# (``spread``) and the discretization error (``discretization_error``).
COMPANION_DATASETS = (
    ("loading", "table/loading", "pressure", "Pa"),
    ("sound_speed", "table/sound_speed", "curve_c", "m/s"),
    ("unloading", "table/unloading", "pressure", "Pa"),
)
SPREAD_STATISTIC = "sample standard deviation (ddof = 1) over the realizations"
DISCRETIZATION_METHOD = ("grid convergence index of the finest mesh: Richardson extrapolation "
                         "with the observed order, Fs 1.25, or the assumed order 1 and Fs 3 "
                         "where the sizes are not in the asymptotic range "
                         "(porous_eos.studies.richardson)")

# scalar attributes of /table/loading: (EosTables attribute, units)
TABLE_SCALARS = (("initial_density", "kg/m^3"), ("solid_density", "kg/m^3"),
                 ("bulk_modulus", "Pa"), ("last_simulated_density", "kg/m^3"))


@dataclass
class EosCurves:
    """The fitted curves that define the EOS (SI), and its evaluation from them.

    loading_*          fitted compaction curve, piecewise linear (kg/m^3, Pa)
    c_curve_*          piecewise-linear c(rho) over the whole density range (kg/m^3, m/s)
    shape_*            normalised unloading shapes f(s) on a common s grid, one row per branch;
                       branch_rho_* the rho_max and zero-pressure density of each branch
    """

    initial_density: float
    loading_density: np.ndarray
    loading_pressure: np.ndarray
    c_curve_density: np.ndarray
    c_curve_c: np.ndarray
    shape_s: np.ndarray
    shape_f: np.ndarray
    branch_rho_max: np.ndarray
    branch_rho_zero: np.ndarray

    @property
    def max_density(self) -> float:
        return float(self.loading_density[-1])

    def loading_pressure_at(self, rho):
        return np.interp(rho, self.loading_density, self.loading_pressure)

    def sound_speed_at(self, rho):
        return np.interp(rho, self.c_curve_density, self.c_curve_c)

    def _shape_at(self, k_weights, s):
        """Interpolated shape value; k_weights = (k0, k1, w) arrays, branch -1 = vanishing."""
        k0, k1, w = k_weights
        linear = s  # the vanishing branch at the initial density unloads linearly (no data)
        f0 = np.where(k0 < 0, linear, self._shape_rows(np.maximum(k0, 0), s))
        f1 = self._shape_rows(k1, s)
        return (1.0 - w) * f0 + w * f1

    def _shape_rows(self, k, s):
        # f_k(s) by linear interpolation on the common s grid, vectorised over k and s
        si = np.clip(s, 0.0, 1.0) * (len(self.shape_s) - 1)
        i = np.minimum(si.astype(int), len(self.shape_s) - 2)
        t = si - i
        return (1.0 - t) * self.shape_f[k, i] + t * self.shape_f[k, i + 1]

    def unloading_pressure(self, rho, rho_max):
        """P(rho, rho_max): the unloading branch from rho_max; the loading curve where
        rho >= rho_max (the reload rule). Broadcasts over its arguments."""
        rho, rho_max = np.broadcast_arrays(np.asarray(rho, float), np.asarray(rho_max, float))
        rm = np.maximum(rho_max, self.initial_density)
        top = self.loading_pressure_at(rm)
        bx = np.concatenate([[self.initial_density], self.branch_rho_max])
        bz = np.concatenate([[self.initial_density], self.branch_rho_zero])
        last = len(self.branch_rho_max) - 1
        # bracketing branches (index into bx: 0 = vanishing branch, k+1 = branch k)
        hi = np.clip(np.searchsorted(bx, rm, side="left"), 1, len(bx) - 1)
        lo = hi - 1
        w = np.clip((rm - bx[lo]) / (bx[hi] - bx[lo]), 0.0, 1.0)
        rho_zero = (1.0 - w) * bz[lo] + w * bz[hi]
        span = rm - rho_zero
        s = np.where(span > 0, (rho - rho_zero) / np.where(span > 0, span, 1.0), 1.0)
        inside = self._shape_at((lo - 1, hi - 1, w), np.clip(s, 0.0, 1.0)) * top
        # above the last branch: a straight line of slope c(rho_max)^2 back to that branch's
        # rho_max, then its shape (c rises to the solid's c_s, see c_curve_*)
        cs2 = self.sound_speed_at(rm) ** 2
        bk = self.branch_rho_max[last]
        line = np.maximum(top - cs2 * (rm - rho), 0.0)
        p_star = np.maximum(top - cs2 * (rm - bk), 0.0)
        sk = np.clip((rho - self.branch_rho_zero[last]) / (bk - self.branch_rho_zero[last]),
                     0.0, 1.0)
        tail = np.where(rho >= bk, line, p_star * self._shape_rows(np.full_like(sk, last,
                                                                                dtype=int), sk))
        p = np.where(rm > bk, tail, inside)
        return np.where(rho >= rm, self.loading_pressure_at(rho), p)

    def pressure_along_path(self, rho_path):
        """Pressure along a density history, with rho_max the running peak (reload rule)."""
        rho_path = np.asarray(rho_path, dtype=float)
        peak = np.maximum.accumulate(np.maximum(rho_path, self.initial_density))
        return self.unloading_pressure(rho_path, peak)


@dataclass
class EosTables(EosCurves):
    """Everything the EOS file's ``/table`` and ``/quality`` groups hold (SI): the curves, and

    loading_knot_*     the hydrocode table chosen from the loading curve
    sound_speed_*      c at each branch's rho_max: raw fit, monotone, error (m/s)
    c_knot_*           the hydrocode table chosen from c(rho)
    surface_*          P(rho, rho_max) on a grid (rows rho_max, columns rho), Pa
    quality            {name: Quantity}, the fit's figures (and what a build adds)
    """

    solid_density: float
    bulk_modulus: float
    last_simulated_density: float
    loading_knot_density: np.ndarray
    loading_knot_pressure: np.ndarray
    sound_speed_rho_max: np.ndarray
    sound_speed_c: np.ndarray
    sound_speed_c_raw: np.ndarray
    sound_speed_c_error: np.ndarray
    c_knot_density: np.ndarray
    c_knot_c: np.ndarray
    surface_density: np.ndarray
    surface_rho_max: np.ndarray
    surface_pressure: np.ndarray
    quality: dict = field(default_factory=dict)
    #: 1-sigma spread over realizations (``porous-eos study realizations``), empty for a single
    #: build: {"loading": like loading_pressure, "sound_speed": like c_curve_c,
    #: "unloading": like surface_pressure}; see docs/eos_file.md
    spread: dict = field(default_factory=dict)
    #: the finest mesh's discretization error band (``porous-eos study mesh``, ``build
    #: --estimate-error``), empty without one: same keys, shapes and units as ``spread``; the
    #: element sizes behind it are in quality["discretization_element_sizes"]
    discretization_error: dict = field(default_factory=dict)
    #: c(rho_max) from the RVE's static tangent at rest (fem/tangent.py), beside
    #: sound_speed_c_raw (m/s; NaN where a branch has none); empty: not computed (older files)
    sound_speed_c_tangent: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: (rho_max kg/m^3, reason) of each unloading branch that gave no sound speed (not stored)
    sound_speed_skipped: list = field(default_factory=list)
    #: the granular strength Y(P) and G(rho) from the RVE's triaxial tests
    #: (porous_eos.strength.StrengthTable), None without them (build --strength)
    strength: object = None

    @property
    def solid_sound_speed(self) -> float:
        return float(np.sqrt(self.bulk_modulus / self.solid_density))

    @property
    def simulated(self) -> np.ndarray:
        """Which points of the loading curve (``loading_density``) lie in the simulated range,
        not in the extension beyond it (with a relative margin for the last point's rounding)."""
        return self.loading_density <= self.last_simulated_density * (1 + 1e-12)

    # ---- checks the exporters rely on ---------------------------------------------------
    def check_monotone(self) -> None:
        """Raise :class:`FitError` naming the first table that is not monotone."""
        for name, x, y in (("table/loading", self.loading_knot_density, self.loading_knot_pressure),
                           ("table/sound_speed", self.c_knot_density, self.c_knot_c)):
            dx, dy = np.diff(x), np.diff(y)
            if np.any(dx <= 0):
                i = int(np.argmax(dx <= 0))
                raise FitError(f"{name}: density {x[i + 1]:g} kg/m^3 at point {i + 2} does not "
                               f"increase (previous {x[i]:g}); a table must be monotone")
            if np.any(dy < 0):
                i = int(np.argmax(dy < 0))
                raise FitError(f"{name}: value {y[i + 1]:g} at point {i + 2} decreases (previous "
                               f"{y[i]:g}); a table must be monotone")

    # ---- HDF5 ---------------------------------------------------------------------------
    def write_groups(self, root) -> None:
        """``/table/loading``, ``/table/sound_speed``, ``/table/unloading`` (with their spread
        and discretization error, if any) and ``/quality`` into an open HDF5 file or group."""
        for group, name, attr, units in TABLE_DATASETS:
            write_dataset(root.require_group(group), name, getattr(self, attr), units)
        lg = root["table/loading"]
        for attr, units in TABLE_SCALARS:
            lg.attrs[attr] = float(getattr(self, attr))
            lg.attrs[f"{attr}_units"] = units
        lg.attrs["solid_sound_speed"] = self.solid_sound_speed
        lg.attrs["solid_sound_speed_units"] = "m/s"
        if len(self.sound_speed_c_tangent):
            write_dataset(root["table/sound_speed"], "c_tangent", self.sound_speed_c_tangent,
                          "m/s")
        self._write_companion_tables(root)
        if self.strength is not None:
            self.strength.write_groups(root)
        write_quantities(root.create_group("quality"), self.quality)

    def _write_companion_tables(self, root) -> None:
        realizations = self.quality.get("realizations", Quantity(0)).value
        _write_companions(root, "spread", self.spread, statistic=SPREAD_STATISTIC,
                          realizations=int(realizations))
        _write_companions(root, "discretization_error", self.discretization_error,
                          method=DISCRETIZATION_METHOD)

    @classmethod
    def read_groups(cls, root, origin: str = "file") -> "EosTables":
        """What :meth:`write_groups` wrote; ``/quality`` is optional (empty quality without it).
        A missing group, dataset or attribute is one :class:`FileFormatError` line."""
        values = {}
        for group, name, attr, units in TABLE_DATASETS:
            g = require_group(root, group, origin)
            if name not in g:
                raise FileFormatError(f"{origin}: /{group} has no {name!r} dataset")
            values[attr] = np.asarray(g[name][()], dtype=np.float64)
        lg = root["table/loading"]
        for attr, _ in TABLE_SCALARS:
            if attr not in lg.attrs:
                raise FileFormatError(f"{origin}: /table/loading has no {attr!r} attribute")
            values[attr] = float(lg.attrs[attr])
        quality = read_quantities(root["quality"]) if "quality" in root else {}
        speeds = root["table/sound_speed"]
        if "c_tangent" in speeds:
            values["sound_speed_c_tangent"] = np.asarray(speeds["c_tangent"][()], np.float64)
        return cls(**values, quality=quality,
                   spread=_read_companions(root, "spread", origin),
                   discretization_error=_read_companions(root, "discretization_error", origin),
                   strength=StrengthTable.read_groups(root, origin))


def _write_companions(root, name: str, values_by_key: dict, **attrs) -> None:
    unknown = sorted(set(values_by_key) - {key for key, *_ in COMPANION_DATASETS})
    if unknown:
        raise ValueError(f"EosTables.{name}: unknown table {unknown[0]!r}")  # programming error
    for key, group, companion, units in COMPANION_DATASETS:
        if key not in values_by_key:
            continue
        values = np.asarray(values_by_key[key], dtype=np.float64)
        g = root[group]
        if values.shape != g[companion].shape:
            raise ValueError(f"EosTables.{name}[{key!r}]: shape {values.shape} is not that of "
                             f"/{group}/{companion} {g[companion].shape}")  # programming error
        write_dataset(g, name, values, units, of=companion, **attrs)


def _read_companions(root, name: str, origin) -> dict:
    found = {}
    for key, group, companion, _ in COMPANION_DATASETS:
        g = root[group]
        if name not in g:
            continue
        values = np.asarray(g[name][()], dtype=np.float64)
        if values.shape != g[companion].shape:
            raise FileFormatError(f"{origin}: /{group}/{name} has shape {values.shape}; it must "
                                  f"be that of /{group}/{companion}, {g[companion].shape}")
        if name == "discretization_error" and not np.all(values >= 0):  # NaN fails too
            raise FileFormatError(f"{origin}: /{group}/{name} holds a negative or non-finite "
                                  "value; it must be a band width >= 0")
        found[key] = values
    return found
