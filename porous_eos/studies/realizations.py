"""Realizations (paper Fig. 6): the same sand built from ``n`` packings (seeds seed .. seed+n-1);
the mean EOS, its band, and the spread carried into the tables.

Common peak densities
    Averaging unloading branches needs the same rho_max in every realization, but each packing
    has its own initial density. Unless ``simulation.rho_max`` is given, the study packs every
    seed first (cheap ``pack`` tasks, cached) and spreads the ``simulation.unloadings`` peak
    densities evenly from the highest initial density to the target; every realization then
    unloads from those (they are in the stored config).

The mean EOS
    The realizations' raw branches are averaged on a common density grid and fitted by the same
    fitter as one build (:func:`porous_eos.fit.fit_branches`), so the mean tables are tables
    like any other. Loading: from the lowest initial density to the lowest last density, each
    realization's pressure taken as zero below its own initial density (the packing is loose
    there). Unloading branch k: over the densities every realization's branch k covers, from the
    lowest of their peaks down. Only the branches every realization has are averaged, matched
    by their peak (a build drops a branch whose RVE at rest keeps too little pressure); the
    report names each one left out, and /quality/realization_branches_left_out counts them.

Spread and band
    The spread is the sample standard deviation (ddof = 1) over the realizations of each one's
    *fitted* tables, evaluated where the mean table is: the loading pressure at
    /table/loading/density, c(rho) at /table/sound_speed/curve_density, the unloading surface on
    the /table/unloading grid. The band (in /study) holds, over the simulated loading range, the
    mean, standard deviation, minimum and maximum of the realizations' fitted loading curves and
    the largest deviation of any realization from their mean: absolute over the whole range, and
    relative (with the largest relative 1-sigma) where the mean is above 5 % of its largest value
    (at the foot the realizations start at different initial densities; a relative deviation of
    a near-zero mean says nothing).

The output is an EOS file (format 1.1) of the mean tables, which ``export``, ``plot`` and
``validate`` read, plus::

    /study                    attrs: study = "realizations", realizations, seeds (JSON),
                              complete, missing (JSON), rho_max (JSON), package_version
    /study/band               density (kg/m^3), mean, std, min, max (Pa); attrs
                              largest_deviation (Pa) and its density (kg/m^3),
                              largest_relative_deviation (1), its density and seed,
                              relative_spread_max (1)
    /study/band_sound_speed   rho_max (kg/m^3), mean, std, min, max (m/s)
    /study/realizations/<k>   attrs seed, porosity, initial_density, wall_time_s, worker;
                              loading_density (kg/m^3), loading_pressure (Pa) (fitted, simulated
                              range), raw_density, raw_pressure, sound_speed_rho_max (kg/m^3),
                              sound_speed_c (m/s)
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import h5py
import numpy as np

from ..branches import Branches, combine_branches, matched_unloading
from ..errors import ConfigError, UserError
from ..fit import fit_branches
from ..io import atomic_path, write_dataset
from ..knots import KNOT_ERROR_FLOOR
from ..plots import MPA
from ..quantity import Quantity
from .execute import Outcome, Task
from .inputs import StudyReport


# ---- the tasks ---------------------------------------------------------------------------------

def seeds_of(cfg, n: int) -> list[int]:
    return [cfg.packing.seed + i for i in range(n)]


def check_realizations(cfg, n: int) -> None:
    if n < 2:
        raise ConfigError(f"--n: {n} must be an integer >= 2 (a spread needs two realizations)")
    if not cfg.simulation.rho_max and cfg.simulation.unloadings < 1:
        raise ConfigError("simulation.unloadings: 0; the realizations study builds EOS tables, "
                          "which need at least one unloading branch")


def common_peaks(cfg, seeds, runner, study: str = "realizations") -> tuple[list[float],
                                                                         Outcome]:
    """Peak densities every realization can unload from (see the module docstring)."""
    if cfg.simulation.rho_max:
        return sorted(float(r) for r in cfg.simulation.rho_max), Outcome()
    tasks = [Task(f"pack/seed={s}", cfg.replace({"packing": {"seed": s}}).to_dict(), "pack")
             for s in seeds]
    packed = runner.run(tasks, desc=f"study {study}: packings")
    densities = [r["summary"]["initial_density"] for r in packed.results.values()]
    if not densities:
        return [], packed
    top = cfg.simulation.target_density
    low = max(densities)
    if not low < top:
        raise UserError(f"simulation.target_density: {top:g} kg/m^3 must exceed the highest "
                        f"initial density of the realizations, {low:.1f} kg/m^3")
    k = cfg.simulation.unloadings
    return [float(r) for r in np.linspace(low, top, k + 1)[1:]], packed


def realization_tasks(cfg, seeds, peaks) -> list[Task]:
    return [Task(f"realization/seed={s}",
                 cfg.replace({"packing": {"seed": s}, "simulation": {"rho_max": peaks}}).to_dict(),
                 "build") for s in seeds]


# ---- averaging -----------------------------------------------------------------------------------

def mean_branches(branches: list[Branches], seeds) -> tuple[Branches, list[float]]:
    """The realizations' mean protocol (see the module docstring), over the unloading
    branches every realization has (:func:`~porous_eos.branches.matched_unloading`); returns
    it and the rho_max of each branch left out."""
    matched, left_out = matched_unloading(branches)
    if not matched[0].unloading:
        raise UserError("realizations: no unloading branch is in every realization; there is "
                        "no mean to fit")
    equal = np.full(len(branches), 1.0 / len(branches))
    return combine_branches(matched, equal, equal, who="realizations", attrs={
        "kind": "mean of realizations", "realizations": len(branches),
        "seeds": json.dumps(list(seeds))}), left_out


def spread_of(tables_list, mean) -> dict:
    """1-sigma (ddof = 1) of the realizations' tables where the mean table is."""
    loading = [t.loading_pressure_at(mean.loading_density) for t in tables_list]
    speed = [t.sound_speed_at(mean.c_curve_density) for t in tables_list]
    rho, rho_max = mean.surface_density[None, :], mean.surface_rho_max[:, None]
    surface = [t.unloading_pressure(rho, rho_max) for t in tables_list]
    return {"loading": np.std(loading, axis=0, ddof=1),
            "sound_speed": np.std(speed, axis=0, ddof=1),
            "unloading": np.std(surface, axis=0, ddof=1)}


def loading_band(tables_list, mean, seeds) -> dict:
    keep = mean.simulated
    rho = mean.loading_density[keep]
    curves = np.array([t.loading_pressure_at(rho) for t in tables_list])
    average = curves.mean(axis=0)
    std = curves.std(axis=0, ddof=1)
    deviation = np.abs(curves - average)
    # relative figures only where the mean is above 5 % of its largest value: at the foot of
    # the curve the realizations start at different initial densities, and a relative
    # deviation of a near-zero mean says nothing (the absolute one is reported over all)
    compacted = average >= KNOT_ERROR_FLOOR * float(average.max())
    relative = np.where(compacted[None, :], deviation / np.where(average > 0, average, 1.0), 0.0)
    i, j = np.unravel_index(int(np.argmax(relative)), relative.shape)
    ia, ja = np.unravel_index(int(np.argmax(deviation)), deviation.shape)
    return {"density": rho, "mean": average, "std": std,
            "min": curves.min(axis=0), "max": curves.max(axis=0), "curves": curves,
            "compacted": compacted,
            "largest_deviation": float(deviation[ia, ja]),
            "largest_deviation_density": float(rho[ja]),
            "largest_relative_deviation": float(relative[i, j]),
            "largest_relative_deviation_density": float(rho[j]),
            "largest_relative_deviation_seed": int(seeds[i]),
            "relative_spread_max": float(np.max(std[compacted] / average[compacted]))}


def sound_speed_band(tables_list, mean) -> dict:
    rho = mean.sound_speed_rho_max
    c = np.array([t.sound_speed_at(rho) for t in tables_list])
    return {"rho_max": rho, "mean": c.mean(axis=0), "std": c.std(axis=0, ddof=1),
            "min": c.min(axis=0), "max": c.max(axis=0)}


# ---- the study ---------------------------------------------------------------------------------

def run_realizations(cfg, n: int, runner, out, log=print, figure=None) -> StudyReport:
    """Build ``n`` realizations (in parallel), write the mean EOS file ``out`` and its figure."""
    check_realizations(cfg, n)
    out = Path(out)
    figure = Path(figure) if figure else out.with_suffix(".png")
    seeds = seeds_of(cfg, n)
    peaks, packed = common_peaks(cfg, seeds, runner)
    packed_seeds = [s for s in seeds if f"pack/seed={s}" not in packed.failures]
    tasks = realization_tasks(cfg, packed_seeds, peaks) if peaks else []
    outcome = runner.run(tasks, desc="study realizations") if tasks else Outcome()
    outcome.failures = {**packed.failures, **outcome.failures}
    outcome.computed += packed.computed
    outcome.cached += packed.cached
    done = [(s, outcome.results[t.name]) for s, t in zip(packed_seeds, tasks)
            if t.name in outcome.results]
    lines = outcome.missing_lines()
    if len(done) < 2:
        return StudyReport(None, None, outcome, lines + [
            f"study realizations: {len(done)} realization(s) finished; a mean with a spread "
            "needs two; nothing written"])
    mean_cfg = cfg.replace({"simulation": {"rho_max": peaks}})
    summary = write_realizations_file(out, mean_cfg, done, outcome)
    plot_realizations(out, figure, summary)
    band = summary["band"]
    lines = [
        f"{len(done)} realizations (seeds {done[0][0]}..{done[-1][0]}), unloading from "
        f"{', '.join(f'{p:.0f}' for p in peaks)} kg/m^3",
        f"loading: largest deviation from the mean {band['largest_relative_deviation']:.1%} "
        f"(seed {band['largest_relative_deviation_seed']} at "
        f"{band['largest_relative_deviation_density']:.0f} kg/m^3), largest 1-sigma spread "
        f"{band['relative_spread_max']:.1%} (where the mean is above 5 % of its largest "
        f"value); largest absolute deviation {band['largest_deviation'] / MPA:.3g} MPa at "
        f"{band['largest_deviation_density']:.0f} kg/m^3",
    ] + [f"the mean leaves out the branch from {rho:.0f} kg/m^3: not every realization has "
         "one (its RVE at rest kept too little pressure)" for rho in summary["left_out"]] + lines
    return StudyReport(out, figure, outcome, lines)


def write_realizations_file(out: Path, cfg, done, outcome) -> dict:
    """The mean EOS file with its /study group, written atomically; returns the band figures."""
    from ..table import write_eos_file

    seeds = [s for s, _ in done]
    tables_list = [r["tables"] for _, r in done]
    averaged, left_out = mean_branches([r["branches"] for _, r in done], seeds)
    fitted = fit_branches(averaged, cfg.fit)
    band = loading_band(tables_list, fitted, seeds)
    c_band = sound_speed_band(tables_list, fitted)
    mean = dataclasses.replace(fitted, spread=spread_of(tables_list, fitted), quality={
        **fitted.quality,
        "realizations": Quantity(len(done), "1"),
        "realization_largest_deviation": Quantity(band["largest_deviation"], "Pa"),
        "realization_largest_relative_deviation": Quantity(band["largest_relative_deviation"],
                                                           "1"),
        "realization_relative_spread_max": Quantity(band["relative_spread_max"], "1"),
        "realization_branches_left_out": Quantity(len(left_out), "1"),
    })
    # NaN, as it has always been: the realizations' meshes do not come back from the workers
    # (before, n_tets was looked up among /mesh attributes, which do not hold it)
    mesh_summary = {"note": f"mean of {len(done)} realizations; the mesh of each is its own",
                    "realizations": len(done), "n_tets_mean": float("nan")}
    with atomic_path(out) as tmp:
        write_eos_file(tmp, config=cfg, packing=done[0][1]["packing"],
                       mesh_summary=mesh_summary, branches=averaged, tables=mean)
        with h5py.File(tmp, "r+") as f:
            _write_study_group(f.create_group("study"), cfg, done, tables_list, band, c_band,
                               outcome)
    return {"band": band, "sound_speed_band": c_band, "mean": mean, "seeds": seeds,
            "tables": tables_list, "left_out": left_out}


def _write_study_group(g, cfg, done, tables_list, band, c_band, outcome) -> None:
    from .. import __version__
    g.attrs["study"] = "realizations"
    g.attrs["realizations"] = len(done)
    g.attrs["seeds"] = json.dumps([s for s, _ in done])
    g.attrs["rho_max"] = json.dumps(list(cfg.simulation.rho_max))
    g.attrs["complete"] = int(outcome.complete)
    g.attrs["missing"] = json.dumps(outcome.missing_lines())
    g.attrs["package_version"] = __version__
    b = g.create_group("band")
    write_dataset(b, "density", band["density"], "kg/m^3")
    for name in ("mean", "std", "min", "max"):
        write_dataset(b, name, band[name], "Pa")
    for name, units in (("largest_deviation", "Pa"), ("largest_deviation_density", "kg/m^3"),
                        ("largest_relative_deviation", "1"),
                        ("largest_relative_deviation_density", "kg/m^3"),
                        ("relative_spread_max", "1")):
        b.attrs[name] = band[name]
        b.attrs[f"{name}_units"] = units
    b.attrs["largest_relative_deviation_seed"] = band["largest_relative_deviation_seed"]
    b.attrs["relative_figures_above"] = (f"mean pressure >= {KNOT_ERROR_FLOOR:g} x its largest "
                                         "value")
    c = g.create_group("band_sound_speed")
    write_dataset(c, "rho_max", c_band["rho_max"], "kg/m^3")
    for name in ("mean", "std", "min", "max"):
        write_dataset(c, name, c_band[name], "m/s")
    runs = g.create_group("realizations")
    for k, ((seed, result), tables) in enumerate(zip(done, tables_list)):
        r = runs.create_group(str(k))
        s = result["summary"]
        r.attrs["seed"] = seed
        r.attrs["porosity"] = float(s["porosity"])
        r.attrs["porosity_units"] = "1"
        r.attrs["initial_density"] = float(tables.initial_density)
        r.attrs["initial_density_units"] = "kg/m^3"
        r.attrs["wall_time_s"] = float(result["wall_time_s"])
        r.attrs["wall_time_s_units"] = "s"
        r.attrs["worker"] = str(result["worker"])
        keep = tables.simulated
        write_dataset(r, "loading_density", tables.loading_density[keep], "kg/m^3")
        write_dataset(r, "loading_pressure", tables.loading_pressure[keep], "Pa")
        raw = result["branches"].loading
        write_dataset(r, "raw_density", raw.density, "kg/m^3")
        write_dataset(r, "raw_pressure", raw.pressure, "Pa")
        write_dataset(r, "sound_speed_rho_max", tables.sound_speed_rho_max, "kg/m^3")
        write_dataset(r, "sound_speed_c", tables.sound_speed_c, "m/s")


def plot_realizations(out: Path, path: Path, summary: dict) -> Path:
    """Each realization's loading curve, the mean table with its 1-sigma band, and each
    realization's deviation from the mean (paper Fig. 6)."""
    from ..plots import finish_figure  # selects the Agg backend first
    import matplotlib.pyplot as plt

    band, mean = summary["band"], summary["mean"]
    rho = band["density"]
    fig, (ax, dev) = plt.subplots(2, 1, figsize=(7, 7.5), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})
    for k, (seed, curve) in enumerate(zip(summary["seeds"], band["curves"])):
        ax.plot(rho, curve / MPA, "-", color="0.6", lw=0.8,
                label="realizations" if k == 0 else None)
        c = band["compacted"]
        dev.plot(rho[c], 100 * (curve[c] - band["mean"][c]) / band["mean"][c], "-", lw=0.8,
                 label=f"seed {seed}")
    ax.fill_between(rho, (band["mean"] - band["std"]) / MPA, (band["mean"] + band["std"]) / MPA,
                    color="C0", alpha=0.25, label="mean ± 1σ")
    keep = mean.simulated
    ax.plot(mean.loading_density[keep], mean.loading_pressure[keep] / MPA, "-", color="k",
            lw=1.5, label="mean EOS (fitted)")
    dev.axhline(0.0, color="k", lw=0.8)
    dev.set_ylabel("deviation from the mean (%)\nwhere the mean > 5 % of its top", fontsize=8)
    dev.set_xlabel("density ρ (kg/m$^3$)")
    dev.grid(alpha=0.3)
    if len(summary["seeds"]) <= 12:
        dev.legend(fontsize=6, ncol=3)
    return finish_figure(fig, ax, "", "pressure P (MPa)",
                         f"{len(summary['seeds'])} realizations: pressure-density and deviation "
                         "from the mean (cf. paper Fig. 6)", path, legend_loc="upper left")
