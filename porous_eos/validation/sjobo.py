"""Validation against SJOBO dry sand (Laine 2001, Table 2): metrics and plots.

The paper calibrates on SJOBO's loading curve (its Fig. 5) and validates on SJOBO's sound speed
(Fig. 8). This module compares a model EOS with the same data:

* ``loading_rel_error``: (P_model - P_sjobo) / P_sjobo at each *measured* SJOBO loading point;
* ``loading_rms_rel_error``: the RMS of those over the measured range, 1739.5-2250 kg/m^3;
* ``sound_speed_rel_error``: (c_model - c_sjobo) / c_sjobo at each *measured* sound-speed point.

The sound speed at the initial density (SJOBO: 265 m/s at 1674 kg/m^3) is the virgin material's:
no compaction has happened, so its unloading is its loading. SJOBO's value is the slope of its
own first loading segment, c0^2 = P(1739.5) / (1739.5 - 1674), to 0.3 %, and that is what a
hydrocode's compaction EOS uses until the first compaction. The model's value is the same slope
of its own loading curve, from its initial density (P = 0) to the first measured loading
density (``sound_speed_initial``). An unloading branch from just above the initial density
measures something else: the RVE at rest with almost no contact force, whose Hertzian contact
stiffness (and so c) goes to zero with the force. The model's c(rho_max) curve therefore starts
at (rho0, c0): a measured point between rho0 and the lowest branch is interpolated between them,
as between two branches (never extrapolated beyond the densest branch).

Extrapolated points (the AUTODYN polynomial above 100 MPa, the linear sound-speed extrapolation,
the granite values) carry weight 0: they are reported in ``*_extrapolated`` entries, never mixed
into the headline numbers.

Density convention. The model's solid density (quartz, 2650 kg/m^3) and initial density (from its
packing) differ from SJOBO's (2641; 1674). The metrics compare at equal *density relative to the
solid*, ρ/ρs: a model density ρ_m corresponds to SJOBO density ρ_m · ρs,SJOBO / ρs,model. Both
curves then reach full pore closure at the same abscissa, which is what the high-pressure branch
is governed by (paper section 3), and the comparison does not reward or penalise the 0.3% solid
density mismatch. The same errors at equal *absolute* density are reported as well
(``*_absolute``) so that the choice can be judged.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

DATA_DIR = Path(__file__).resolve().parent / "data"
MPA = 1e6


@dataclass(frozen=True)
class Points:
    """Published points: density (kg/m^3), value (SI: Pa or m/s), provenance kind per point."""

    density: np.ndarray
    value: np.ndarray
    kind: tuple[str, ...]

    def where(self, kind: str) -> np.ndarray:
        return np.array([k == kind for k in self.kind])


@dataclass(frozen=True)
class Sjobo:
    loading: Points          # pressure, Pa
    sound_speed: Points      # m/s
    initial_density: float   # kg/m^3
    solid_density: float     # kg/m^3


def _read_points(path: Path, value_column: str, scale: float) -> tuple[Points, dict]:
    meta = {}
    rows = []
    with open(path, encoding="utf-8") as fh:
        lines = []
        for line in fh:
            if line.startswith("#"):
                key, sep, value = line[1:].partition("=")
                if sep and key.strip().endswith(("_kg_m3",)):  # machine-readable header lines
                    meta[key.strip()] = float(value)
            elif line.strip():
                lines.append(line)
    for row in csv.DictReader(lines):
        rows.append((float(row["density_kg_m3"]), float(row[value_column]) * scale, row["kind"]))
    density, value, kind = zip(*rows)
    return Points(np.array(density), np.array(value), tuple(kind)), meta


def load_sjobo(data_dir: Path = DATA_DIR) -> Sjobo:
    loading, meta = _read_points(data_dir / "sjobo_compaction.csv", "pressure_MPa", MPA)
    sound, _ = _read_points(data_dir / "sjobo_sound_speed.csv", "sound_speed_m_s", 1.0)
    return Sjobo(loading, sound, meta["rho0_kg_m3"], meta["rhos_kg_m3"])


@dataclass
class ModelEos:
    """What validation needs of a model EOS (SI units)."""

    loading_density: np.ndarray
    loading_pressure: np.ndarray
    rho_max: np.ndarray
    sound_speed: np.ndarray
    solid_density: float
    initial_density: float
    porosity: float
    unloading: list[tuple[float, np.ndarray, np.ndarray]] = field(default_factory=list)
    label: str = "porous-eos"
    sound_speed_error: np.ndarray | None = None   # m/s, the fit's error estimate of c
    #: the model's own uncertainty, its bands combined in quadrature (Pa along
    #: loading_density, m/s at rho_max): the discretization error (``study mesh``, ``build
    #: --estimate-error``) and the realization spread (``study realizations``), where the file
    #: has them; None: not estimated
    loading_uncertainty: np.ndarray | None = None
    sound_speed_uncertainty: np.ndarray | None = None
    uncertainty_sources: tuple[str, ...] = ()
    #: each source's own bands: {source: {"loading": band, "sound_speed": band}}, same units
    uncertainty_parts: dict = field(default_factory=dict)
    #: m/s at rho_max: c from the RVE's static tangent at rest (NaN where a branch has none);
    #: None: the file has no tangent
    sound_speed_tangent: np.ndarray | None = None

#: the zoomed loading panel: the measured range, on a log pressure axis
ZOOM_DENSITY = (1650.0, 2350.0)


def _interp_or_nan(x, xp, fp):
    """Linear interpolation; NaN outside the model's range (never extrapolate a model)."""
    xp = np.asarray(xp, float)
    fp = np.asarray(fp, float)
    order = np.argsort(xp)
    xp, fp = xp[order], fp[order]
    out = np.interp(x, xp, fp)
    out = np.where((np.asarray(x) < xp[0]) | (np.asarray(x) > xp[-1]), np.nan, out)
    return out


def _rel_errors(model_value_at, points: Points, rho_model):
    model = model_value_at(rho_model)
    with np.errstate(divide="ignore", invalid="ignore"):  # the reference point has P = 0
        return np.where(points.value != 0, (model - points.value) / np.where(
            points.value != 0, points.value, 1.0), np.nan)


def initial_sound_speed(model: ModelEos, through_density: float) -> float:
    """m/s: the slope of the model's loading from its initial density (P = 0) to
    ``through_density``, c0^2 = P / (rho - rho0); NaN where the loading does not reach it."""
    pressure = float(_interp_or_nan(through_density, model.loading_density,
                                    model.loading_pressure))
    if not through_density > model.initial_density or not pressure >= 0:
        return float("nan")
    return float(np.sqrt(pressure / (through_density - model.initial_density)))


def _from_rho0(rho0: float, rho_max, values, at_rho0: float):
    """(rho_max, values) of a c(rho_max) curve that starts at the initial density with
    ``at_rho0`` (the virgin c, or its band): the curve between rho0 and the first branch is
    then an interpolation, as between two branches. Unchanged where ``at_rho0`` is not finite
    or a branch starts at rho0."""
    rho_max, values = np.asarray(rho_max, float), np.asarray(values, float)
    if not np.isfinite(at_rho0) or len(rho_max) == 0 or rho_max[0] <= rho0:
        return rho_max, values
    return np.concatenate([[rho0], rho_max]), np.concatenate([[at_rho0], values])


def _virgin_point(data: Sjobo) -> tuple[np.ndarray, float]:
    """The measured sound-speed point at SJOBO's initial density (a mask), and the first
    measured loading density, through which its slope is taken."""
    sp, lp = data.sound_speed, data.loading
    virgin = sp.where("measured") & (sp.density == data.initial_density)
    return virgin, float(lp.density[lp.where("measured")].min())


def _keyed(density, values):
    return {f"{d:.1f}": (None if not np.isfinite(v) else float(v)) for d, v in zip(density, values)}


def compare(model: ModelEos, data: Sjobo | None = None) -> dict:
    """The metrics dictionary written to metrics.json (errors are fractions, not percent)."""
    data = data or load_sjobo()
    to_model = model.solid_density / data.solid_density  # relative-to-solid convention

    def pressure_at(rho):
        return _interp_or_nan(rho, model.loading_density, model.loading_pressure)

    out: dict = {
        "density_convention": (
            "relative to solid: model density = SJOBO density x rho_s,model / rho_s,SJOBO "
            f"= x {to_model:.5f}; *_absolute entries compare at equal absolute density"),
        "model_label": model.label,
        "model_initial_density_kg_m3": float(model.initial_density),
        "model_porosity": float(model.porosity),
        "model_solid_density_kg_m3": float(model.solid_density),
        "sjobo_initial_density_kg_m3": data.initial_density,
        "sjobo_solid_density_kg_m3": data.solid_density,
    }
    for convention, factor in (("", to_model), ("_absolute", 1.0)):
        lp = data.loading
        meas = lp.where("measured")
        extra = lp.where("extrapolated")
        errors = _rel_errors(pressure_at, lp, lp.density * factor)
        out[f"loading_rel_error{convention}"] = _keyed(lp.density[meas], errors[meas])
        out[f"loading_rel_error_extrapolated{convention}"] = _keyed(lp.density[extra],
                                                                    errors[extra])
        finite = errors[meas][np.isfinite(errors[meas])]
        out[f"loading_rms_rel_error{convention}"] = (
            float(np.sqrt(np.mean(finite ** 2))) if len(finite) == meas.sum() else None)
        sp = data.sound_speed
        meas = sp.where("measured")
        virgin, through = _virgin_point(data)
        c0 = initial_sound_speed(model, through * factor)
        speed = _from_rho0(model.initial_density, model.rho_max, model.sound_speed, c0)
        errors = _rel_errors(lambda rho: _interp_or_nan(rho, *speed), sp, sp.density * factor)
        errors = np.where(virgin, c0 / sp.value - 1.0, errors)
        out[f"sound_speed_initial{convention}"] = {
            "density_kg_m3": float(model.initial_density),
            "through_density_kg_m3": through * factor,
            "model_m_s": c0 if np.isfinite(c0) else None,
            "method": "slope of the loading from the initial density (P = 0) through the "
                      "first measured loading density, c0^2 = P / (rho - rho0), as SJOBO's "
                      "own value is (to 0.3 %)"}
        out[f"sound_speed_rel_error{convention}"] = _keyed(sp.density[meas], errors[meas])
        out[f"sound_speed_rel_error_extrapolated{convention}"] = _keyed(sp.density[~meas],
                                                                        errors[~meas])
        if model.sound_speed_tangent is not None:
            ok = np.isfinite(model.sound_speed_tangent)
            tangent = _from_rho0(model.initial_density, model.rho_max[ok],
                                 model.sound_speed_tangent[ok], c0)
            errors = _rel_errors(lambda rho: _interp_or_nan(rho, *tangent), sp,
                                 sp.density * factor)
            errors = np.where(virgin, np.nan, errors)   # the tangent says nothing at rho0
            out[f"sound_speed_tangent_rel_error{convention}"] = _keyed(sp.density[meas],
                                                                       errors[meas])
    _add_uncertainty(out, model, data, to_model)
    measured = data.loading.density[data.loading.where("measured")]
    out["loading_rms_range_kg_m3"] = [float(measured.min()), float(measured.max())]
    out["notes"] = ("errors are fractions; null = the SJOBO density lies outside the model's "
                    "simulated range (a model is never extrapolated)")
    return out


def _add_uncertainty(out: dict, model: ModelEos, data: Sjobo, to_model: float) -> None:
    """The model's own relative uncertainty at each measured point, beside its error: the
    sources combined (``*_model_uncertainty``) and each one alone (``*_model_uncertainty_by_
    source``)."""
    out["model_uncertainty_sources"] = list(model.uncertainty_sources)
    virgin, through = _virgin_point(data)
    through *= to_model
    c0 = initial_sound_speed(model, through)
    speed_x, speed_y = _from_rho0(model.initial_density, model.rho_max, model.sound_speed, c0)

    def relative(points, x, y, band):
        meas = points.where("measured")
        rho = points.density[meas] * to_model
        with np.errstate(divide="ignore", invalid="ignore"):
            return meas, _interp_or_nan(rho, x, band) / _interp_or_nan(rho, x, y)

    def loading(band):
        meas, values = relative(data.loading, model.loading_density, model.loading_pressure,
                                band)
        return _keyed(data.loading.density[meas], values)

    def speed(band, loading_band):
        # c0 ~ sqrt(P): its band is half the loading's relative band where it is taken through
        c0_band = np.nan if loading_band is None else 0.5 * c0 * float(
            _interp_or_nan(through, model.loading_density, loading_band)
            / _interp_or_nan(through, model.loading_density, model.loading_pressure))
        band = _from_rho0(model.initial_density, model.rho_max, band, c0_band)[1]
        meas, values = relative(data.sound_speed, speed_x, speed_y, band)
        values = np.where(virgin[meas], c0_band / c0, values)   # the virgin point: c0's own
        return _keyed(data.sound_speed.density[meas], values)

    parts = model.uncertainty_parts
    out["loading_model_uncertainty"] = (None if model.loading_uncertainty is None else
                                        loading(model.loading_uncertainty))
    out["loading_model_uncertainty_by_source"] = {
        source: loading(bands["loading"]) for source, bands in parts.items()
        if "loading" in bands}
    out["sound_speed_model_uncertainty"] = (
        None if model.sound_speed_uncertainty is None else
        speed(model.sound_speed_uncertainty, model.loading_uncertainty))
    out["sound_speed_model_uncertainty_by_source"] = {
        source: speed(bands["sound_speed"], bands.get("loading"))
        for source, bands in parts.items() if "sound_speed" in bands}


def plot_all(model: ModelEos, out_dir: Path, data: Sjobo | None = None) -> list[Path]:
    """loading.png (Fig. 5), sound_speed.png (Fig. 8), unloading.png (Fig. 7)."""
    from ..plots import finish_figure  # first: it selects the Agg backend

    import matplotlib.pyplot as plt

    data = data or load_sjobo()
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    to_model = model.solid_density / data.solid_density

    # the whole curve on a linear axis, and the measured range on a log axis (on the linear
    # one, SJOBO's five measured points sit flat along the bottom)
    fig, (ax, zoom) = plt.subplots(1, 2, figsize=(11.5, 4.8))
    lp = data.loading
    for axis in (ax, zoom):
        axis.plot(model.loading_density, model.loading_pressure / MPA, "-", color="C0",
                  label=f"{model.label} loading")
        if model.loading_uncertainty is not None:
            band = model.loading_uncertainty
            axis.fill_between(model.loading_density,
                              np.maximum(model.loading_pressure - band, 0.0) / MPA,
                              (model.loading_pressure + band) / MPA, color="C0", alpha=0.25,
                              label="model uncertainty (" +
                                    " + ".join(model.uncertainty_sources) + ")")
        for kind, style in (("measured", dict(marker="s", color="k", ls="none")),
                            ("reference", dict(marker="s", color="k", ls="none", mfc="none"))):
            sel = lp.where(kind)
            axis.plot(lp.density[sel] * to_model, lp.value[sel] / MPA, label=f"SJOBO {kind}",
                      **style)
        sel = lp.where("extrapolated") | lp.where("measured")
        axis.plot(lp.density[sel] * to_model, lp.value[sel] / MPA, "k:",
                  label="AUTODYN extrapolation")
    lo, hi = ZOOM_DENSITY
    inside = (model.loading_density >= lo) & (model.loading_density <= hi)
    zoom.set_xlim(lo, hi)
    zoom.set_yscale("log")
    measured = lp.value[lp.where("measured")] / MPA
    top = max(float(np.max(measured)), float(np.max(model.loading_pressure[inside],
                                                     initial=0.0)) / MPA)
    zoom.set_ylim(0.3 * float(np.min(measured)), 2.0 * top)
    zoom.set_title(f"the measured range, {lo:.0f}-{hi:.0f} kg/m³ (log scale)", fontsize=9)
    zoom.set_xlabel("density ρ (kg/m³)")
    zoom.grid(alpha=0.3, which="both")
    written.append(finish_figure(
        fig, ax, "density ρ (kg/m³; SJOBO scaled to the model's solid density)",
        "pressure P (MPa)", "Loading: model against SJOBO sand (paper Fig. 5)",
        out_dir / "loading.png", legend_size=8, dpi=120))

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.errorbar(model.rho_max, model.sound_speed, yerr=model.sound_speed_error, fmt="o-",
                color="C0", capsize=3, label=f"{model.label} c(ρmax) ± fit error")
    if model.sound_speed_uncertainty is not None:
        ax.fill_between(model.rho_max, model.sound_speed - model.sound_speed_uncertainty,
                        model.sound_speed + model.sound_speed_uncertainty, color="C0",
                        alpha=0.2, label="model uncertainty (" +
                                         " + ".join(model.uncertainty_sources) + ")")
    c0 = initial_sound_speed(model, _virgin_point(data)[1] * to_model)
    if np.isfinite(c0):
        ax.plot([model.initial_density], [c0], "D", color="C0", mfc="none", ms=7,
                label="c at ρ0: the loading's first slope")
    if model.sound_speed_tangent is not None:
        ax.plot(model.rho_max, model.sound_speed_tangent, "x", color="C3", ms=8,
                label="c from the RVE's static tangent at rest")
    sp = data.sound_speed
    for kind, style in (("measured", dict(marker="s", color="k")),
                        ("extrapolated", dict(marker="^", color="0.4")),
                        ("granite", dict(marker="v", color="0.6"))):
        sel = sp.where(kind)
        ax.plot(sp.density[sel] * to_model, sp.value[sel], ls="none",
                label=f"SJOBO {kind}", **style)
    # an undetermined c (error larger than c itself) would otherwise set the axis range
    ax.set_ylim(0.0, 1.1 * max(np.max(model.sound_speed, initial=0.0), np.max(sp.value)))
    written.append(finish_figure(
        fig, ax, "peak previous density ρmax (kg/m³)",
        "bulk sound speed c (m/s)", "Unloading sound speed (paper Fig. 8)",
        out_dir / "sound_speed.png", legend_size=8, dpi=120))

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.plot(model.loading_density, model.loading_pressure / MPA, "k-", label="loading")
    for k, (rho_max, density, pressure) in enumerate(model.unloading):
        ax.plot(density, pressure / MPA, "-", color=f"C{k % 10}",
                label=f"unloading from {rho_max:.0f} kg/m³")
    written.append(finish_figure(
        fig, ax, "density ρ (kg/m³)",
        "pressure P (MPa)", "Unloading from several peak densities (paper Fig. 7)",
        out_dir / "unloading.png", legend_size=7, dpi=120))
    return written


def write_report(model: ModelEos, out_dir: Path) -> dict:
    out_dir = Path(out_dir)
    metrics = compare(model)
    plot_all(model, out_dir)
    from ..io import atomic_path
    with atomic_path(out_dir / "metrics.json") as tmp:
        tmp.write_text(json.dumps(metrics, indent=2) + "\n")
    return metrics


def model_from_eos_file(path) -> ModelEos:
    """The model curves of a porous-eos EOS file (``porous-eos build`` output).

    The loading curve is the *simulated* one only (the fitted table's extension beyond the last
    simulated density is the solid's bulk response, not a prediction to validate); c(ρmax) is the
    fitted value at each simulated branch.
    """
    from ..table import read_eos_file

    eos = read_eos_file(path)
    t = eos.tables
    keep = t.simulated
    bands = [(name, source) for name, source in
             (("discretization", t.discretization_error), ("realizations", t.spread)) if source]
    # each source on the curves validated: the simulated loading, c at the branches
    on_curves = {"loading": lambda b: b[keep],
                 "sound_speed": lambda b: np.interp(t.sound_speed_rho_max, t.c_curve_density, b)}
    parts = {name: {key: on(b[key]) for key, on in on_curves.items() if key in b}
             for name, b in bands}
    loading_band = speed_band = None
    if bands:
        loading_band = np.sqrt(sum(np.square(p["loading"]) for p in parts.values()
                                   if "loading" in p))
        speed_band = np.sqrt(sum(np.square(p["sound_speed"]) for p in parts.values()
                                 if "sound_speed" in p))
    return ModelEos(
        loading_uncertainty=loading_band, sound_speed_uncertainty=speed_band,
        uncertainty_sources=tuple(name for name, _ in bands), uncertainty_parts=parts,
        loading_density=t.loading_density[keep], loading_pressure=t.loading_pressure[keep],
        rho_max=np.asarray(t.sound_speed_rho_max), sound_speed=np.asarray(t.sound_speed_c),
        sound_speed_error=np.asarray(t.sound_speed_c_error),
        sound_speed_tangent=np.asarray(t.sound_speed_c_tangent)
        if len(t.sound_speed_c_tangent) else None,
        solid_density=float(t.solid_density), initial_density=float(t.initial_density),
        porosity=float(eos.packing.porosity),
        unloading=[(float(b.rho_max), b.density, b.pressure) for b in eos.branches.unloading],
        label=f"porous-eos {eos.package_version} ({eos.packing.n} grains)")
