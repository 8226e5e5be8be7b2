"""Calibration of grain material parameters against a measured loading curve (paper Fig. 5).

Each evaluation is a simulation: a loading run (no unloading) up to just past the highest
measured density, its history fitted by the same monotone fit as the EOS tables, compared with
the measured points.

Measured curve: :mod:`porous_eos.studies.measured` (SJOBO or a CSV file).

Objective
    r_j = (P_model(rho_j) - P_j) / P_j at each measured point, the relative error validation
    reports; the objective is the RMS of r over the points above the model's initial density
    (below it the model has no pressure to compare; such points are reported and left out).

Search, coarse to fine, in log space of the parameters (they span decades)
    1. coarse model (``--coarse-grains``, ``--coarse-elements``): a log-spaced grid of ``grid``
       points per parameter within the bounds, all evaluated in parallel; the best point starts
    2. a local least-squares fit, ``scipy.optimize.least_squares`` (dogbox: rectangular trust
       regions within the bounds, which keep their full size on a bound, where the best grid
       point often lies; trust-region-reflective steps shrink there), on the coarse model. Its
       Jacobian is a forward difference of step :data:`FD_STEP` in ln p whose ``d`` trial points
       are evaluated in parallel (and, when the pool has at least d + 1 slots, speculatively
       together with each new trial point, so an iteration costs one round of simulations;
       the Jacobian least_squares asks for at the point whose step ends the fit, and never
       uses, is not simulated);
    3. the same local fit on the configured (fine) model, from the coarse optimum.
    The model at the starting parameters (the config's material) is evaluated on the fine model
    alongside the coarse grid, for the figure and the report.

Output: the calibrated material as a config file (the whole ``material`` section, so that the
fitted values stay with the K, G and density they were fitted for; ``porous-eos build --config``
accepts it) with a comment header (objective, evaluations, date), and a PNG of the fit.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import itertools
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, UserError
from ..plots import MPA
from .execute import Task
from .measured import MeasuredCurve

#: the parameters a calibration may fit, with default bounds (Pa); log space needs them > 0
PARAMETER_BOUNDS = {
    "yield_stress": (1.0e6, 1.0e9),
    "hardening": (1.0e7, 1.0e12),
    "shear_modulus": (1.0e9, 1.0e12),
    "bulk_modulus": (1.0e9, 1.0e12),
}

#: forward-difference step of the Jacobian in ln p (5 %: well above the scatter of a rattling
#: RVE's fitted curve between nearby parameters, well below the distances the fit moves)
FD_STEP = 0.05

#: loading runs stop this fraction past the highest measured density
TOP_MARGIN = 0.01

#: the residual of every point when an evaluation fails (a simulation that stops)
FAILED_RESIDUAL = 10.0

#: least-squares settings: steps and cost changes below these end a stage; a budget of trial
#: points per stage
LSQ_XTOL = 3.0e-4
LSQ_FTOL = 1.0e-4
LSQ_MAX_TRIALS = 15
LSQ_METHOD = "dogbox"


def step_ends_fit(x_old, x_new, lower, upper) -> bool:
    """Whether least_squares' step test ends its fit at x_new, reached from x_old:
    |dx| < xtol (xtol + |x_old|) (scipy's check_termination), with a margin for rounding.
    A point on a bound is not judged: the solver moves it onto the bound exactly."""
    x_old, x_new = np.asarray(x_old, float), np.asarray(x_new, float)
    inside = bool(np.all((x_new > lower) & (x_new < upper)))
    return inside and float(np.linalg.norm(x_new - x_old)) < \
        0.999 * LSQ_XTOL * (LSQ_XTOL + float(np.linalg.norm(x_old)))


# ---- parameters and stages -----------------------------------------------------------------------

def parse_params(text: str) -> list[str]:
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    for name in names:
        if name not in PARAMETER_BOUNDS:
            raise ConfigError(f"--params: {name!r} is not a parameter calibrate fits; allowed: "
                              f"{', '.join(PARAMETER_BOUNDS)}")
    if not names or len(set(names)) != len(names):
        raise ConfigError(f"--params: {text!r} must name each parameter once, e.g. "
                          "yield_stress,hardening")
    return names


def parse_bounds(text: str | None, names: list[str]) -> dict:
    """'yield_stress=1e6:1e9,hardening=1e7:1e12' over the defaults, in Pa."""
    bounds = {n: PARAMETER_BOUNDS[n] for n in names}
    for part in [p.strip() for p in (text or "").split(",") if p.strip()]:
        name, sep, span = part.partition("=")
        lo, sep2, hi = span.partition(":")
        try:
            lo_v, hi_v = float(lo), float(hi)
        except ValueError:
            lo_v = hi_v = float("nan")
        if not (sep and sep2) or name.strip() not in bounds or not 0 < lo_v < hi_v < math.inf:
            raise ConfigError(f"--bounds: {part!r} must be NAME=LOW:HIGH in Pa, 0 < LOW < HIGH, "
                              f"NAME one of --params ({', '.join(names)})")
        bounds[name.strip()] = (lo_v, hi_v)
    return bounds


@dataclass(frozen=True)
class Stage:
    name: str                # "coarse" or "fine"
    cfg: object              # the model: resolution, loading only, target density

    def describe(self) -> str:
        return (f"{self.cfg.packing.grains} grains, h = L/{self.cfg.mesh.elements_per_box}")


def stage_config(cfg, grains: int, elements: int, top: float):
    return cfg.replace({"packing": {"grains": int(grains)},
                        "mesh": {"elements_per_box": int(elements)},
                        "simulation": {"target_density": float(top), "unloadings": 0,
                                       "rho_max": []}})


@dataclass
class Evaluation:
    stage: str
    params: dict                 # name -> Pa
    objective: float             # RMS relative error over the used points (inf: failed)
    residuals: np.ndarray        # per measured point (0 where the point is not used)
    used: np.ndarray             # bool per measured point
    curve_density: np.ndarray = field(default_factory=lambda: np.zeros(0))
    curve_pressure: np.ndarray = field(default_factory=lambda: np.zeros(0))
    failed: str | None = None


@dataclass
class CalibrationResult:
    names: list
    bounds: dict
    target: MeasuredCurve
    stages: list
    start: Evaluation            # the config's material on the fine model
    coarse_best: Evaluation      # the optimum of the coarse model
    best: Evaluation             # the optimum of the fine model
    evaluations: list            # every Evaluation, in the order they were asked for
    wall_time_s: float
    where: str                   # where the simulations ran

    def count(self, stage: str) -> int:
        return sum(1 for e in self.evaluations if e.stage == stage)


class Calibration:
    """One calibration: builds the tasks of each trial point, runs them in batches through the
    runner, and keeps every evaluation (a trial point asked twice is simulated once)."""

    def __init__(self, cfg, target: MeasuredCurve, names, bounds, runner, *, grid: int,
                 coarse_grains: int, coarse_elements: int, log=print):
        if grid < 2:
            raise ConfigError(f"--grid: {grid} must be an integer >= 2 (points per parameter)")
        self.cfg, self.target, self.names, self.bounds = cfg, target, list(names), dict(bounds)
        self.runner, self.grid, self.log = runner, int(grid), log
        top = float(target.density.max()) * (1.0 + TOP_MARGIN)
        fine = Stage("fine", stage_config(cfg, cfg.packing.grains, cfg.mesh.elements_per_box,
                                          top))
        coarse = Stage("coarse", stage_config(cfg, min(coarse_grains, cfg.packing.grains),
                                              min(coarse_elements, cfg.mesh.elements_per_box),
                                              top))
        same = coarse.describe() == fine.describe()
        self.stages = {"coarse": fine if same else coarse, "fine": fine}
        self.fine_differs = not same
        self.lower = np.log([self.bounds[n][0] for n in self.names])
        self.upper = np.log([self.bounds[n][1] for n in self.names])
        self.memo: dict = {}
        self.order: list = []

    # ---- evaluations ---------------------------------------------------------------------------
    def _params(self, x) -> dict:
        return {n: float(np.exp(v)) for n, v in zip(self.names, x)}

    def _memo_key(self, stage: str, x):
        stage = "fine" if not self.fine_differs else stage
        return stage, tuple(np.round(np.asarray(x, float), 10))

    def _task(self, stage: str, x) -> Task:
        params = self._params(x)
        cfg = self.stages[stage].cfg.replace({"material": params})
        label = ",".join(f"{n}={v:.12g}" for n, v in params.items())
        return Task(f"calibrate/{stage}/{label}", cfg.to_dict(), "loading")

    def evaluate(self, points) -> list[Evaluation]:
        """Evaluations of [(stage, x), ...]; the ones not yet known run as one parallel batch."""
        todo = {}
        for stage, x in points:
            key = self._memo_key(stage, x)
            if key not in self.memo and key not in todo:
                todo[key] = self._task(key[0], x)
        if todo:
            outcome = self.runner.run(list(todo.values()), desc="calibrate",
                                      announce=len(todo) > len(self.names) + 1)
            for key, task in todo.items():
                if task.name in outcome.results:
                    ev = self._compare(key[0], key[1], outcome.results[task.name])
                else:
                    ev = self._failed(key[0], key[1], outcome.failures[task.name])
                self.memo[key] = ev
                self.order.append(ev)
        return [self.memo[self._memo_key(stage, x)] for stage, x in points]

    def _compare(self, stage, x, result) -> Evaluation:
        from .comparisons import monotone_curve
        h = result["loading"]
        rho, p = monotone_curve(h.density, h.pressure, self.cfg.fit.loading_bins)
        target = self.target
        used = (target.density >= rho[0]) & (target.density <= rho[-1])
        model = np.interp(target.density, rho, p)
        residuals = np.where(used, (model - target.pressure) / target.pressure, 0.0)
        objective = float(np.sqrt(np.sum(residuals ** 2) / max(int(used.sum()), 1)))
        return Evaluation(stage, self._params(x), objective if used.any() else math.inf,
                          residuals, used, rho, p)

    def _failed(self, stage, x, reason: str) -> Evaluation:
        n = len(self.target.density)
        return Evaluation(stage, self._params(x), math.inf, np.full(n, FAILED_RESIDUAL),
                          np.ones(n, bool), failed=reason)

    # ---- the search ----------------------------------------------------------------------------
    def grid_points(self) -> list[np.ndarray]:
        axes = [np.linspace(lo, hi, self.grid) for lo, hi in zip(self.lower, self.upper)]
        return [np.array(p) for p in itertools.product(*axes)]

    def local_fit(self, stage: str, x0) -> Evaluation:
        """scipy.optimize.least_squares from x0 on one stage's model (see the module doc)."""
        from scipy.optimize import least_squares

        d = len(self.names)
        speculate = self.runner.parallel_slots >= d + 1

        def steps(x):
            out = []
            for i in range(d):
                step = np.zeros(d)
                # forward, or backward where forward would leave the bounds
                step[i] = FD_STEP if x[i] + FD_STEP <= self.upper[i] else -FD_STEP
                out.append(step)
            return out

        def residuals(x):
            points = [(stage, x)] + ([(stage, x + s) for s in steps(x)] if speculate else [])
            return self.evaluate(points)[0].residuals

        last = {}

        def jacobian(x):
            # least_squares asks for the Jacobian at each accepted point, also at the one whose
            # step ends the fit, and never uses that one: a round of simulations for nothing
            if last and step_ends_fit(last["x"], x, self.lower, self.upper):
                return last["jacobian"]
            base = self.evaluate([(stage, x)])[0].residuals
            moved = self.evaluate([(stage, x + s) for s in steps(x)])
            last["x"], last["jacobian"] = np.array(x, float), np.column_stack(
                [(ev.residuals - base) / s[i] for i, (ev, s) in enumerate(zip(moved, steps(x)))])
            return last["jacobian"]

        x0 = np.clip(np.asarray(x0, float), self.lower, self.upper)
        fit = least_squares(residuals, x0, jac=jacobian, bounds=(self.lower, self.upper),
                            method=LSQ_METHOD, xtol=LSQ_XTOL, ftol=LSQ_FTOL, gtol=1e-10,
                            max_nfev=LSQ_MAX_TRIALS)
        known = [ev for key, ev in self.memo.items() if key[0] == self._memo_key(stage, x0)[0]]
        best_seen = min(known, key=lambda e: e.objective)
        at_fit = self.evaluate([(stage, fit.x)])[0]
        # least_squares returns its last accepted point; a better point seen on the way
        # (a difference point) is kept instead
        return at_fit if at_fit.objective <= best_seen.objective else best_seen

    def x_of(self, ev: Evaluation) -> np.ndarray:
        return np.log([ev.params[n] for n in self.names])

    def run(self) -> CalibrationResult:
        t0 = time.perf_counter()
        start_x = np.log([getattr(self.cfg.material, n) for n in self.names])
        coarse = "coarse" if self.fine_differs else "fine"
        self.log(f"calibrate {', '.join(self.names)} against {self.target.source}; "
                 f"{self.target.convention}")
        self.log(f"coarse grid: {self.grid ** len(self.names)} points on "
                 f"{self.stages[coarse].describe()}")
        grid = self.grid_points()
        evaluated = self.evaluate([(coarse, x) for x in grid] + [("fine", start_x)])
        grid_evs = evaluated[:-1]
        best_grid = min(grid_evs, key=lambda e: e.objective)
        if not math.isfinite(best_grid.objective):
            raise UserError(f"calibrate: every coarse grid evaluation failed (first: "
                            f"{grid_evs[0].failed})")
        self.log(f"coarse grid best: {_fmt_params(best_grid.params)}, objective "
                 f"{best_grid.objective:.4g}")
        coarse_best = self.local_fit(coarse, self.x_of(best_grid))
        self.log(f"coarse local fit: {_fmt_params(coarse_best.params)}, objective "
                 f"{coarse_best.objective:.4g}")
        best = coarse_best
        if self.fine_differs:
            best = self.local_fit("fine", self.x_of(coarse_best))
            self.log(f"fine local fit ({self.stages['fine'].describe()}): "
                     f"{_fmt_params(best.params)}, objective {best.objective:.4g}")
        start = self.evaluate([("fine", start_x)])[0]
        return CalibrationResult(self.names, self.bounds, self.target, list(self.stages.values()),
                                 start, coarse_best, best, list(self.order),
                                 time.perf_counter() - t0, self.runner.description)


def _fmt_params(params: dict) -> str:
    return ", ".join(f"{n} {v / MPA:.4g} MPa" for n, v in params.items())


# ---- output --------------------------------------------------------------------------------------

def _source_line() -> str:
    """The code that calibrated: the git commit where there is one, and always the source
    fingerprint the study cache keys on."""
    from .cache import source_commit, source_fingerprint
    return f"source: commit {source_commit()}, source fingerprint {source_fingerprint()[:16]}"


def write_material_file(path, cfg, result: CalibrationResult, command: str | None = None) -> Path:
    """The calibrated material section as YAML (``build --config`` takes it), with a comment
    header: the command, the code, objective, every evaluation, date."""
    import yaml

    from .. import __version__
    from ..io import atomic_path

    material = dataclasses.asdict(cfg.material)
    # six significant digits: far below what a calibration resolves, and readable
    material.update({n: float(f"{v:.6g}") for n, v in result.best.params.items()})
    stages = {s.name: s for s in result.stages}
    counts = [f"{result.count('coarse')} on the coarse model ({stages['coarse'].describe()})"
              if "coarse" in stages and stages["coarse"] is not stages["fine"] else None,
              f"{result.count('fine')} on the fine model ({stages['fine'].describe()})"]
    best, start = result.best, result.start
    header = [
        f"porous-eos {__version__} calibrate, "
        f"{_dt.datetime.now(_dt.timezone.utc).isoformat(timespec='seconds')}",
        *([f"command: {command}"] if command else []),
        _source_line(),
        f"against: {result.target.source}",
        f"  compared at {result.target.convention}",
        f"fitted: {', '.join(result.names)} (log space; bounds "
        + ", ".join(f"{n} {lo:.3g}-{hi:.3g} Pa" for n, (lo, hi) in result.bounds.items()) + ")",
        f"objective (RMS relative pressure error at the {int(best.used.sum())} points used): "
        f"{best.objective:.4g} (the config's material: {start.objective:.4g})",
        f"evaluations: {len(result.evaluations)} simulations: "
        + ", ".join(c for c in counts if c),
        f"wall time {result.wall_time_s:.1f} s on {result.where}",
        "evaluations (stage, " + ", ".join(f"{n} [Pa]" for n in result.names)
        + ", objective):",
    ]
    for ev in result.evaluations:
        values = "  ".join(f"{ev.params[n]:.6g}" for n in result.names)
        header.append(f"  {ev.stage:6s}  {values}  "
                      + (f"{ev.objective:.4g}" if ev.failed is None else f"failed: {ev.failed}"))
    header.append(f"use: porous-eos build --config {Path(path).name}")
    text = "".join(f"# {line}\n" for line in header)
    text += yaml.safe_dump({"material": material}, sort_keys=False)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def plot_fit(path, result: CalibrationResult) -> Path:
    """Measured points against the model at the start and at the optimum (cf. paper Fig. 5)."""
    from ..plots import finish_figure  # selects the Agg backend first
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    t = result.target
    ax.plot(t.density, t.pressure / MPA, "s", color="k", label="measured")
    curves = [(result.start, "--", "0.5", "start"), (result.best, "-", "C0", "optimum")]
    if result.coarse_best is not result.best:
        curves.insert(1, (result.coarse_best, ":", "C1", "coarse optimum"))
    for ev, style, color, what in curves:
        if ev.failed is None and len(ev.curve_density):
            keep = ev.curve_pressure > 0
            ax.plot(ev.curve_density[keep], ev.curve_pressure[keep] / MPA, style, color=color,
                    label=f"{what}: {_fmt_params(ev.params)} (RMS {ev.objective:.3g})")
    ax.set_yscale("log")
    return finish_figure(fig, ax, "density ρ (kg/m$^3$; " + t.convention.split(":")[0] + ")",
                         "pressure P (MPa)", "Calibration of the grain material (cf. paper Fig. 5)",
                         path, legend_size=7, legend_loc="upper left")
