"""The data passed from ``simulate`` to ``fit``: the loading history and the unloading branches.

Everything is SI: time s, density kg/m^3, pressure Pa (positive in compression), forces N,
energies J. A :class:`Branch` is one run (the loading run, or one unloading run from a
checkpoint); :class:`Branches` is the whole protocol's result (paper section 3.3)::

    Branches
      loading     Branch            (one run, from the initial density to the largest)
      unloading   list[Branch]      (one per rho_max, each starting at its checkpoint)
      solid_density, bulk_modulus    (the grain material, for the extension beyond closure)

In HDF5 (the simulate output and the EOS file alike) this is the ``/loading`` group and one
``/unloading/<k>`` group per branch, ``k = 0, 1, ...`` in ascending ``rho_max``. Every dataset has
a ``units`` attribute; energies live in a ``energies`` sub-group, one dataset per name.

Energy names: ``external_work`` is the work done by the walls; every other entry is energy
stored or dissipated inside the RVE (``kinetic``, ``elastic``, ``plastic``, ``contact``,
``damping`` ...). The energy-balance error is then
``max_t |external_work - sum(others)| / max_t |external_work|``
(:meth:`Branch.energy_balance_error`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import h5py
import numpy as np

from .errors import FileFormatError, SimulationError, UserError
from .io import atomic_h5, open_h5, reading, require_group, write_dataset

#: two runs' branches are from the same peak within this fraction of its density (the walls
#: overshoot the requested rho_max by about a per cent, differently on each mesh and packing)
PEAK_MATCH_FRACTION = 0.02

#: Name of the energy entry holding the work done by the walls on the RVE.
EXTERNAL_WORK = "external_work"


@dataclass
class Branch:
    """One run's time series. Arrays share their first dimension ``n`` (the recorded steps).

    time         (n,) s
    density      (n,) kg/m^3, bulk density of the RVE (grain mass over box volume)
    pressure     (n,) Pa, mean wall pressure, positive in compression
    wall_forces  (n, 3) or (n, 6) N, force on each wall (three moving walls, or all six)
    energies     {name: (n,) J}, see the module docstring for the names
    contacts     (n,) number of grain-grain contacts
    rho_max      kg/m^3, the peak density this unloading run starts from (None for loading)
    attrs        free-form run information (strain rate, mode, steps, wall time ...)
    """

    time: np.ndarray
    density: np.ndarray
    pressure: np.ndarray
    wall_forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    energies: dict = field(default_factory=dict)
    contacts: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rho_max: float | None = None
    attrs: dict = field(default_factory=dict)

    def __post_init__(self):
        self.time = np.asarray(self.time, dtype=np.float64).reshape(-1)
        self.density = np.asarray(self.density, dtype=np.float64).reshape(-1)
        self.pressure = np.asarray(self.pressure, dtype=np.float64).reshape(-1)
        n = len(self.time)
        what = "unloading branch" if self.rho_max is not None else "loading history"
        for name in ("density", "pressure"):
            if len(getattr(self, name)) != n:
                raise SimulationError(f"{what}: {name} has {len(getattr(self, name))} values "
                                      f"but time has {n}; they must be equal")
        wf = np.asarray(self.wall_forces, dtype=np.float64)
        if wf.size == 0:
            wf = np.zeros((0, 3))
        if wf.ndim != 2 or wf.shape[1] not in (3, 6) or (len(wf) not in (0, n)):
            raise SimulationError(f"{what}: wall_forces has shape {wf.shape}; allowed (n, 3) or "
                                  f"(n, 6) with n = {n}")
        self.wall_forces = wf
        energies = {}
        for key, value in dict(self.energies).items():
            arr = np.asarray(value, dtype=np.float64).reshape(-1)
            if len(arr) != n:
                raise SimulationError(f"{what}: energy {key!r} has {len(arr)} values, time {n}")
            energies[str(key)] = arr
        self.energies = energies
        contacts = np.asarray(self.contacts).reshape(-1)
        if len(contacts) not in (0, n):
            raise SimulationError(f"{what}: contacts has {len(contacts)} values, time {n}")
        self.contacts = contacts
        if self.rho_max is not None:
            self.rho_max = float(self.rho_max)
        if n < 2:
            raise SimulationError(f"{what}: {n} recorded steps; at least 2 are needed")
        if not (np.all(np.isfinite(self.density)) and np.all(np.isfinite(self.pressure))):
            raise SimulationError(f"{what}: density and pressure must be finite numbers")

    def __len__(self) -> int:
        return len(self.time)

    def energy_balance_error(self) -> float:
        """``max |W_ext - sum(stored + dissipated)| / max |W_ext|``; NaN without the terms."""
        if EXTERNAL_WORK not in self.energies or len(self.energies) < 2:
            return float("nan")
        work = self.energies[EXTERNAL_WORK]
        scale = float(np.max(np.abs(work)))
        if scale == 0.0:
            return float("nan")
        inside = sum(v for k, v in self.energies.items() if k != EXTERNAL_WORK)
        return float(np.max(np.abs(work - inside)) / scale)

    # ---- HDF5 ---------------------------------------------------------------------------
    def write_group(self, group) -> None:
        write_dataset(group, "time", self.time, "s")
        write_dataset(group, "density", self.density, "kg/m^3")
        write_dataset(group, "pressure", self.pressure, "Pa")
        write_dataset(group, "wall_forces", self.wall_forces, "N")
        write_dataset(group, "contacts", self.contacts, "1")
        eg = group.require_group("energies")
        for key, value in self.energies.items():
            write_dataset(eg, key, value, "J")
        if self.rho_max is not None:
            group.attrs["rho_max"] = self.rho_max
            group.attrs["rho_max_units"] = "kg/m^3"
        group.attrs["attrs"] = json.dumps(self.attrs, default=float)

    @classmethod
    def read_group(cls, group, origin: str = "file") -> "Branch":
        for name in ("time", "density", "pressure"):
            if name not in group:
                raise FileFormatError(f"{origin}: {group.name} has no {name!r} dataset")
        energies = {k: v[()] for k, v in group["energies"].items()} if "energies" in group \
            else {}
        rho_max = group.attrs.get("rho_max")
        try:
            return cls(
                time=group["time"][()], density=group["density"][()],
                pressure=group["pressure"][()],
                wall_forces=group["wall_forces"][()] if "wall_forces" in group else None,
                energies=energies,
                contacts=group["contacts"][()] if "contacts" in group else np.zeros(0),
                rho_max=None if rho_max is None else float(rho_max),
                attrs=json.loads(group.attrs.get("attrs", "{}")),
            )
        except SimulationError as exc:
            raise FileFormatError(f"{origin}: {group.name}: {exc}") from None


@dataclass
class Branches:
    """The compression protocol's result: one loading history, one unloading branch per rho_max.

    solid_density  kg/m^3, density of the grain material (rho_s)
    bulk_modulus   Pa, bulk modulus K of the grain material; c_s = sqrt(K / rho_s)
    """

    loading: Branch
    unloading: list
    solid_density: float
    bulk_modulus: float
    attrs: dict = field(default_factory=dict)
    #: TriaxialTest per tested rho_max (simulation.strength), ascending; empty without them
    triaxial: list = field(default_factory=list)

    def __post_init__(self):
        self.solid_density = float(self.solid_density)
        self.bulk_modulus = float(self.bulk_modulus)
        if not self.solid_density > 0:
            raise SimulationError(f"branches.solid_density: {self.solid_density} must be > 0 "
                                  "kg/m^3")
        if not self.bulk_modulus > 0:
            raise SimulationError(f"branches.bulk_modulus: {self.bulk_modulus} must be > 0 Pa")
        for k, h in enumerate(self.unloading):
            if h.rho_max is None:
                raise SimulationError(f"branches.unloading[{k}]: has no rho_max")
        self.unloading = sorted(self.unloading, key=lambda h: h.rho_max)
        self.triaxial = sorted(self.triaxial, key=lambda t: t.density)

    @property
    def rho_max(self) -> np.ndarray:
        return np.array([h.rho_max for h in self.unloading])

    @property
    def solid_sound_speed(self) -> float:
        """Bulk sound speed of the grain material, sqrt(K / rho_s), m/s."""
        return float(np.sqrt(self.bulk_modulus / self.solid_density))

    def write_groups(self, root) -> None:
        """Write ``/loading`` and ``/unloading/<k>`` into an open HDF5 file or group."""
        lg = root.require_group("loading")
        self.loading.write_group(lg)
        lg.attrs["solid_density"] = self.solid_density
        lg.attrs["solid_density_units"] = "kg/m^3"
        lg.attrs["bulk_modulus"] = self.bulk_modulus
        lg.attrs["bulk_modulus_units"] = "Pa"
        lg.attrs["branches_attrs"] = json.dumps(self.attrs, default=float)
        ug = root.require_group("unloading")
        ug.attrs["count"] = len(self.unloading)
        for k, h in enumerate(self.unloading):
            h.write_group(ug.require_group(str(k)))
        if self.triaxial:
            tg = root.require_group("triaxial")
            tg.attrs["count"] = len(self.triaxial)
            for k, test in enumerate(self.triaxial):
                test.write_group(tg.require_group(str(k)))

    @classmethod
    def read_groups(cls, root, origin: str = "file") -> "Branches":
        lg = require_group(root, "loading", origin)
        ug = require_group(root, "unloading", origin)
        for name in ("solid_density", "bulk_modulus"):
            if name not in lg.attrs:
                raise FileFormatError(f"{origin}: /loading has no {name!r} attribute")
        count = int(ug.attrs.get("count", len(ug)))
        if count < 0:
            raise FileFormatError(f"{origin}: /unloading has count {count}; it must be >= 0")
        # with more than len(ug) branches, one of 0 .. len(ug) is missing: look no further
        missing = [str(k) for k in range(min(count, len(ug) + 1)) if str(k) not in ug]
        if missing:
            raise FileFormatError(f"{origin}: /unloading has no group {missing[0]!r} "
                                  f"(expected {count} branches)")
        try:
            return cls(
                loading=Branch.read_group(lg, origin),
                unloading=[Branch.read_group(ug[str(k)], origin) for k in range(count)],
                solid_density=float(lg.attrs["solid_density"]),
                bulk_modulus=float(lg.attrs["bulk_modulus"]),
                attrs=json.loads(lg.attrs.get("branches_attrs", "{}")),
                triaxial=_read_triaxial(root, origin),
            )
        except SimulationError as exc:
            raise FileFormatError(f"{origin}: {exc}") from None

    def save(self, path: str | Path) -> None:
        """A stand-alone branches file (atomic): root ``format = "porous-eos-branches"``."""
        from . import __version__
        with atomic_h5(path) as f:
            f.attrs["format"] = "porous-eos-branches"
            f.attrs["format_version"] = "1.0"
            f.attrs["package_version"] = __version__
            self.write_groups(f)

    @classmethod
    def load(cls, path: str | Path) -> "Branches":
        with open_h5(path) as f, reading(path, "branches file"):
            return cls.read_groups(f, str(path))


#: the stress path of a triaxial test: its datasets and their units
TRIAXIAL_PATH_UNITS = {"time": "s", "axial_strain": "1", "lateral_strain": "1",
                       "stress": "Pa", "density": "kg/m^3"}


@dataclass
class TriaxialTest:
    """One triaxial shear test of the RVE (porous_eos/simulate/triaxial.py), SI units.

    ``path`` the stress path, one row per servo update: ``stress`` (n, 3) σx, σy, σz
    (positive in compression), ``lateral_strain`` (n, 2) εx, εy, ``axial_strain``, ``time``,
    ``density``; ``probe`` the elastic probe (M, lam, G, G_error, K in Pa; axial_strain, closure,
    anisotropy);
    ``failure`` the path row of the failure state, ``peaked`` whether q peaked before the
    axial strain limit."""

    rho_max: float
    density: float                 # settled, before the probe
    settled_stress: np.ndarray     # (3,) Pa
    confinement: float             # σ3, Pa
    probe: dict
    path: dict
    failure: int
    peaked: bool
    attrs: dict = field(default_factory=dict)

    @property
    def mean_stress(self) -> np.ndarray:
        return self.path["stress"].mean(axis=1)

    @property
    def deviator(self) -> np.ndarray:
        """q = σz − (σx + σy)/2 along the path (Pa)."""
        s = self.path["stress"]
        return s[:, 2] - 0.5 * (s[:, 0] + s[:, 1])

    @property
    def failure_pressure(self) -> float:
        return float(self.mean_stress[self.failure])

    @property
    def failure_deviator(self) -> float:
        return float(self.deviator[self.failure])

    @property
    def shear_modulus(self) -> float:
        return float(self.probe["G"])

    def write_group(self, g: h5py.Group) -> None:
        g.attrs.update(rho_max=self.rho_max, density=self.density, confinement=self.confinement,
                       failure=self.failure, peaked=self.peaked,
                       rho_max_units="kg/m^3", density_units="kg/m^3", confinement_units="Pa")
        write_dataset(g, "settled_stress", self.settled_stress, "Pa")
        probe = g.create_group("probe")
        for name, value in self.probe.items():
            write_dataset(probe, name, value, "1" if name in ("axial_strain", "closure",
                                                              "anisotropy") else "Pa")
        path = g.create_group("path")
        for name, value in self.path.items():
            write_dataset(path, name, value, TRIAXIAL_PATH_UNITS[name])
        g.attrs["run"] = json.dumps(self.attrs)

    @classmethod
    def read_group(cls, g: h5py.Group) -> "TriaxialTest":
        return cls(rho_max=float(g.attrs["rho_max"]), density=float(g.attrs["density"]),
                   settled_stress=g["settled_stress"][()], confinement=float(
                       g.attrs["confinement"]),
                   probe={k: float(d[()]) for k, d in g["probe"].items()},
                   path={k: d[()] for k, d in g["path"].items()},
                   failure=int(g.attrs["failure"]), peaked=bool(g.attrs["peaked"]),
                   attrs=json.loads(g.attrs["run"]))



def _read_triaxial(root, origin: str) -> list:
    """The ``/triaxial/<k>`` tests (optional: none in a file built without them)."""
    if "triaxial" not in root:
        return []
    tg = root["triaxial"]
    count = int(tg.attrs.get("count", len(tg)))
    missing = [str(k) for k in range(count) if str(k) not in tg]
    if missing:
        raise FileFormatError(f"{origin}: /triaxial has no group {missing[0]!r} (expected "
                              f"{count} tests)")
    return [TriaxialTest.read_group(tg[str(k)]) for k in range(count)]


# ---- weighted combinations of runs (a study's mean, a mesh study's extrapolation) ----------

def _history_at(h: Branch, grid, left_zero: bool) -> dict:
    """Every recorded quantity of ``h`` at the densities ``grid`` (zero below its range when
    ``left_zero``: a loading run has done nothing before its initial density)."""
    order = np.argsort(h.density, kind="stable")
    rho = h.density[order]
    left = 0.0 if left_zero else None

    def at(values):
        return np.interp(grid, rho, np.asarray(values)[order], left=left)

    rows = {"time": at(h.time), "pressure": at(h.pressure),
            "energies": {name: at(v) for name, v in h.energies.items()},
            "contacts": at(h.contacts) if len(h.contacts) == len(h.time) else None}
    if len(h.wall_forces) == len(h.time):
        rows["wall_forces"] = np.column_stack([at(h.wall_forces[:, j])
                                               for j in range(h.wall_forces.shape[1])])
    return rows


def combine_histories(histories: list[Branch], weights, *, loading: bool, attrs: dict,
                      who: str) -> Branch:
    """sum_i weights[i] * histories[i] on a common density grid: every recorded quantity.

    Loading: from the lowest initial density to the lowest last density, each run's values
    taken as zero below its own initial density. Unloading: over the densities every branch
    covers, from the lowest of their peaks down. ``who`` names the caller in the error of
    branches that share no density range."""
    weights = np.asarray(weights, dtype=np.float64)
    points = max(len(h.density) for h in histories)
    if loading:
        lo = min(float(h.density.min()) for h in histories)
        hi = min(float(h.density.max()) for h in histories)
        grid = np.linspace(lo, hi, points)
    else:
        lo = max(float(h.density.min()) for h in histories)
        hi = min(float(h.density.max()) for h in histories)
        if not lo < hi:
            raise UserError(f"{who}: the unloading branches from about {hi:.1f} kg/m^3 "
                            "share no density range; they cannot be combined")
        grid = np.linspace(hi, lo, points)   # a branch runs from its peak down
    rows = [_history_at(h, grid, left_zero=loading) for h in histories]

    def weighted(values):
        return np.tensordot(weights, np.asarray(values), axes=1)

    names = set.intersection(*(set(r["energies"]) for r in rows))
    combined = {"time": weighted([r["time"] for r in rows]),
                "pressure": weighted([r["pressure"] for r in rows]),
                "energies": {n: weighted([r["energies"][n] for r in rows])
                             for n in sorted(names)}}
    if all(r["contacts"] is not None for r in rows):
        combined["contacts"] = weighted([r["contacts"] for r in rows])
    shapes = {r["wall_forces"].shape for r in rows if "wall_forces" in r}
    if len(shapes) == 1 and all("wall_forces" in r for r in rows):
        combined["wall_forces"] = weighted([r["wall_forces"] for r in rows])
    return Branch(density=grid, rho_max=None if loading else float(grid[0]),
                  attrs=dict(attrs), **combined)


def matched_unloading(runs: list[Branches]) -> tuple[list[Branches], list[float]]:
    """The runs with only the unloading branches every one of them has, matched by their peak
    density to the first run's within half its smallest spacing of peaks and within
    PEAK_MATCH_FRACTION of the peak: a peak lands a little past the requested rho_max,
    differently in each run, and a build drops a branch whose RVE at rest keeps too little
    pressure. Returns (the runs, the first run's rho_max of each branch left out)."""
    peaks = np.array([b.rho_max for b in runs[0].unloading])
    spacing = 0.5 * float(np.min(np.diff(np.sort(peaks)))) if len(peaks) > 1 else np.inf
    keep, left_out = [], []
    for k, rho_max in enumerate(peaks):
        reach = min(spacing, PEAK_MATCH_FRACTION * rho_max)
        row = [k]
        for run in runs[1:]:
            others = np.array([b.rho_max for b in run.unloading])
            j = int(np.argmin(np.abs(others - rho_max))) if len(others) else -1
            row.append(j if j >= 0 and abs(others[j] - rho_max) < reach else None)
        if None in row:
            left_out.append(float(rho_max))
        else:
            keep.append(row)
    return [replace(run, unloading=[run.unloading[row[i]] for row in keep])
            for i, run in enumerate(runs)], left_out


def combine_branches(runs: list[Branches], loading_weights, unloading_weights, *,
                     attrs: dict, who: str) -> Branches:
    """The weighted combination of whole protocols, history by history (:func:`combine_histories`):
    the loading histories with ``loading_weights``, each unloading branch k with
    ``unloading_weights``. Every run must have the same number of unloading branches."""
    counts = {len(b.unloading) for b in runs}
    if len(counts) != 1:
        raise UserError(f"{who}: the runs have {sorted(counts)} unloading branches; they must "
                        "have the same number")
    loading = combine_histories([b.loading for b in runs], loading_weights, loading=True,
                                attrs=dict(attrs, kind=f"loading, {attrs['kind']}"), who=who)
    unloading = [combine_histories([b.unloading[k] for b in runs], unloading_weights,
                                   loading=False,
                                   attrs=dict(attrs, kind=f"unloading, {attrs['kind']}"),
                                   who=who)
                 for k in range(counts.pop())]
    first = runs[0]
    return Branches(loading=loading, unloading=unloading, solid_density=first.solid_density,
                    bulk_modulus=first.bulk_modulus)


def synthetic_branches(*, rho0: float = 1650.0, rho_end: float = 2800.0, a: float = 0.1,
                       b: float = 3.0, rho_max=(1900.0, 2100.0, 2300.0, 2500.0, 2700.0),
                       sound_speed=None, solid_density: float = 2650.0,
                       bulk_modulus: float = 37.7e9, points: int = 400,
                       noise: float = 0.0, seed: int = 0) -> Branches:
    """Branches with a known answer, for tests and demonstrations of the fit and the exporters.

    Loading: P = a (rho - rho0)^b (Pa, rho in kg/m^3; the defaults give 152 MPa at 2800).
    Unloading from each rho_max: a straight line of slope c^2 (``sound_speed``: a callable of
    rho_max or a sequence, m/s; default c = 300 + 1.2 (rho_max - rho0)) down to zero pressure,
    then a few zero-pressure samples.
    ``noise`` adds Gaussian noise of that fraction of each branch's peak pressure (seeded).
    Energies (of an RVE holding 1 kg of grains): the walls' work W = integral P d(1/rho), split
    80/20 into plastic and elastic parts, so the energy balance closes exactly.
    """
    rng = np.random.default_rng(seed)
    volume_per_mass = lambda r: 1.0 / r                         # noqa: E731 - m^3/kg
    if sound_speed is None:
        sound_speed = lambda rm: 300.0 + 1.2 * (rm - rho0)      # noqa: E731
    if callable(sound_speed):
        speeds = [float(sound_speed(rm)) for rm in rho_max]
    else:
        speeds = [float(c) for c in sound_speed]
        if len(speeds) != len(rho_max):
            raise ValueError(f"sound_speed has {len(speeds)} values for {len(rho_max)} rho_max")

    rho = np.linspace(rho0, rho_end, points)
    p = a * (rho - rho0) ** b
    t = np.linspace(0.0, 1e-4, points)
    dv = -np.diff(volume_per_mass(rho), prepend=volume_per_mass(rho[0]))   # > 0 in compression
    work = np.cumsum(p * dv)                                    # J per kg of grains
    scale_p = p.max()
    p_noisy = p + noise * scale_p * rng.standard_normal(points)
    loading = Branch(time=t, density=rho, pressure=p_noisy,
                      wall_forces=np.tile(p_noisy[:, None], (1, 3)),
                      energies={EXTERNAL_WORK: work, "plastic": 0.8 * work,
                                "elastic": 0.2 * work},
                      contacts=np.linspace(100, 600, points).astype(int),
                      attrs={"synthetic": True, "a_Pa": a, "b": b})
    unloading = []
    for rm, c in zip(rho_max, speeds):
        top = a * (rm - rho0) ** b
        rz = rm - top / c ** 2
        r = np.concatenate([np.linspace(rm, rz, points // 2), rz - np.linspace(1, 5, 5)])
        q = np.maximum(top - c ** 2 * (rm - r), 0.0)
        q = q + noise * top * rng.standard_normal(len(r)) * (q > 0)
        unloading.append(Branch(time=np.linspace(0.0, 1e-5, len(r)), density=r, pressure=q,
                                 rho_max=rm, attrs={"synthetic": True, "c_m_s": c}))
    return Branches(loading=loading, unloading=unloading, solid_density=solid_density,
                    bulk_modulus=bulk_modulus, attrs={"synthetic": True})
