"""Mesh convergence (``porous-eos study mesh``): one packing meshed at several element sizes,
a whole build at each, and the finest build's tables with their discretization error.

Cases
    The same packing (the config's seed) at ``mesh.elements_per_box`` = each of the sizes, every
    case unloading from the same peak densities (given by ``simulation.rho_max``, or spread
    evenly from the packing's initial density to the target, as one build spreads them). With
    ``mesh.preserve_volume`` (the default) every size starts from the packing's density; the
    study reports the initial density of each, so a faceted run shows what faceting adds.

Error
    Each case's *fitted tables* are evaluated where the finest case's tables are (the loading
    pressure on its density grid, c(rho) on its curve grid, the unloading surface on its grid)
    and extrapolated point by point with one order per table (:mod:`porous_eos.discretization`: the observed
    order from the finest three sizes where they are in the asymptotic range, else the assumed
    order 1 with a safety factor 3). The output is an EOS file of the finest case's tables with
    ``/table/*/discretization_error`` (the band around each value), which ``export`` prints, and
    a ``/study`` group::

        /study                attrs study = "mesh", elements_per_box (JSON), rho_max (JSON),
                              complete, missing (JSON), package_version
        /study/cases/<k>      attrs elements_per_box, element_size (m), n_tets,
                              initial_density (kg/m^3), faceted_initial_density (kg/m^3),
                              wall_time_s; loading_density (kg/m^3), loading_pressure (Pa)
                              (fitted, simulated range), sound_speed_rho_max (kg/m^3),
                              sound_speed_c (m/s), sound_speed_c_error (m/s)
        /study/loading        density (kg/m^3); pressure (n_sizes, n) Pa, element_size (m),
                              extrapolated (Pa), error (Pa), monotone (0/1); attrs order,
                              observed_order, next_order, safety (1), asymptotic (0/1)
        /study/sound_speed    rho_max (kg/m^3); c (n_sizes, n) m/s, and the same

The converged tables (``--converged PATH``)
    Where the loading's sizes are in the asymptotic range, a second EOS file holds the
    loading extrapolated to h -> 0: the two finest sizes' *raw* loading histories combined
    with the Richardson weights of the observed order
    (:func:`porous_eos.discretization.richardson_weights`) and fitted, with the finest mesh's
    unloading branches, by the same fitter as one build, so they are tables like any other
    and every exporter takes them. c(rho_max) and the unloading shapes stay the finest
    mesh's: a quasi-static branch is a handful of stairs, and stairs combined across meshes
    on a density grid do not give the combination of their slopes. The file's
    ``discretization_error`` is the study's band (the grid convergence index), which holds
    the finest mesh's loading about the extrapolated one and the extrapolated c about the
    finest c; ``/quality/discretization_extrapolated`` is 1. Outside the asymptotic range
    there is no converged answer and no file: the report says so, and the finest tables
    with their band are the answer. Three sizes in the range are weak evidence at close
    ratios (a coarse size off the power law can still give an order in [0.5, 4]): give a
    fourth, which must confirm the order.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import h5py
import numpy as np

from ..branches import combine_histories
from ..discretization import discretization, richardson_weights, with_discretization_error
from ..errors import ConfigError
from ..io import atomic_path, write_dataset
from ..plots import MPA
from .execute import Outcome, Task
from .inputs import StudyReport
from .realizations import common_peaks

#: the figure's relative-difference panel starts where the extrapolated pressure passes this (Pa)
RELATIVE_PANEL_FLOOR = 1.0e6

#: the loading figures of the report: this many densities from 3 % above the initial density
REPORT_DENSITIES = 6


def check_sizes(sizes: list[int]) -> None:
    if len(sizes) < 2:
        raise ConfigError(f"--elements-per-box: {','.join(map(str, sizes))} gives "
                          f"{len(sizes)} size; a mesh study needs at least two (three for the "
                          "observed order)")


def mesh_tasks(cfg, sizes, peaks) -> list[Task]:
    return [Task(f"mesh/elements_per_box={n}", cfg.replace({
        "mesh": {"elements_per_box": int(n)},
        "simulation": {"rho_max": peaks}}).to_dict(), "build") for n in sizes]


def run_mesh_study(cfg, sizes: list[int], runner, out, log=print, figure=None,
                   converged=None) -> StudyReport:
    """Build at each mesh size (in parallel), write the EOS file ``out`` and its figure (and
    the converged tables to ``converged``, where the sizes allow; module docstring)."""
    check_sizes(sizes)
    out = Path(out)
    figure = Path(figure) if figure else out.with_suffix(".png")
    peaks, packed = common_peaks(cfg, [cfg.packing.seed], runner, "mesh")
    tasks = mesh_tasks(cfg, sizes, peaks) if peaks else []
    outcome = runner.run(tasks, desc="study mesh") if tasks else Outcome()
    outcome.failures = {**packed.failures, **outcome.failures}
    outcome.computed += packed.computed
    outcome.cached += packed.cached
    done = {n: outcome.results[t.name] for n, t in zip(sizes, tasks)
            if t.name in outcome.results}
    return finish_mesh_study(cfg, peaks, done, outcome, out, figure, converged=converged)


def finish_mesh_study(cfg, peaks, done: dict, outcome, out: Path, figure: Path,
                      converged=None) -> StudyReport:
    """The study's file, figure and report from the finished builds ``done`` ({elements_per_box:
    a ``build`` task's result}), e.g. taken from the result cache; with ``converged`` (a path)
    the converged tables too, where the sizes are in the asymptotic range."""
    lines = outcome.missing_lines()
    if len(done) < 2:
        return StudyReport(None, None, outcome, lines + [
            f"study mesh: {len(done)} size(s) finished; an error estimate needs two; nothing "
            "written"])
    box_length = next(iter(done.values()))["packing"].box_length
    result = discretization({n: r["tables"] for n, r in done.items()}, box_length)
    fine_cfg = cfg.replace({"mesh": {"elements_per_box": int(result["sizes"][0])},
                            "simulation": {"rho_max": peaks}})
    tables = with_discretization_error(result["fine"], result)
    write_mesh_study_file(out, fine_cfg, done, result, tables, outcome)
    plot_mesh_study(figure, done, result, cfg)
    lines = report_lines(done, result, tables) + lines
    if converged is not None:
        lines += write_converged_file(Path(converged), fine_cfg, done, result, tables)
    return StudyReport(out, figure, outcome, lines)


# ---- the converged tables -----------------------------------------------------------------

def converged_tables(branches_by_size: dict, result: dict, fine_with_error, fit_cfg):
    """(tables, their branches, None): the tables extrapolated to h -> 0 and the combined
    branches they are fitted from (module docstring), or (None, None, the reason there are
    none). ``branches_by_size``: {elements_per_box: Branches}; ``result``:
    :func:`porous_eos.discretization.discretization` of the same sizes; ``fine_with_error``:
    the finest tables with their band (:func:`with_discretization_error`)."""
    from ..fit import fit_branches
    from ..quantity import Quantity

    load = result["loading"]
    if not load["asymptotic"]:
        return None, None, ("no converged tables: the loading's sizes are not in the "
                            f"asymptotic range ({_order_text(load)}); the finest mesh's tables "
                            "with their band are the answer")
    sizes, h = result["sizes"], result["h"]
    fine, second = (branches_by_size[n] for n in sizes[:2])
    # Only the loading is combined. A stair branch has a handful of points: combined across
    # meshes on a density grid they no longer give the combination of their slopes (README,
    # "Mesh convergence"), so the unloading branches are the finest mesh's and the band holds
    # the extrapolated c.
    loading = combine_histories(
        [fine.loading, second.loading], richardson_weights(h, load["order"])[:2],
        loading=True, who="study mesh --converged",
        attrs={"kind": f"loading extrapolated to h -> 0 from L/{sizes[0]} and L/{sizes[1]}",
               "elements_per_box": json.dumps([int(n) for n in sizes]),
               "loading_order": float(load["order"])})
    combined = dataclasses.replace(fine, loading=loading)
    fitted = fit_branches(combined, fit_cfg)
    quality = {k: v for k, v in fine_with_error.quality.items()
               if k.startswith("discretization_")}
    quality["discretization_extrapolated"] = Quantity(1, "1")
    return dataclasses.replace(fitted, discretization_error=_band_on(fitted, result),
                               quality={**fitted.quality, **quality}), combined, None


def _band_on(tables, result: dict) -> dict:
    """The study's band (on the finest tables' grids) where ``tables`` are."""
    from scipy.interpolate import RegularGridInterpolator

    fine = result["fine"]
    surface = RegularGridInterpolator(
        (fine.surface_rho_max, fine.surface_density), result["unloading"]["error"],
        bounds_error=False, fill_value=None)
    rho_max, rho = np.meshgrid(tables.surface_rho_max, tables.surface_density, indexing="ij")
    return {"loading": np.interp(tables.loading_density, fine.loading_density,
                                 result["loading"]["error"]),
            "sound_speed": np.interp(tables.c_curve_density, fine.c_curve_density,
                                     result["sound_speed"]["error"]),
            "unloading": np.maximum(surface(np.stack([rho_max, rho], axis=-1)), 0.0)}


def write_converged_file(path: Path, fine_cfg, done: dict, result: dict, fine_with_error) -> list:
    """The converged EOS file where the sizes allow; the report's lines either way."""
    from ..table import write_eos_file

    tables, branches, reason = converged_tables(
        {n: r["branches"] for n, r in done.items()}, result, fine_with_error, fine_cfg.fit)
    if tables is None:
        return [f"--converged {path}: not written, {reason}"]
    fine = done[result["sizes"][0]]
    with atomic_path(path) as tmp:
        write_eos_file(tmp, config=fine_cfg, packing=fine["packing"], mesh_summary={
            "note": "extrapolated to h -> 0 from a mesh study of L/" +
                    ", L/".join(str(int(n)) for n in result["sizes"]),
            "elements_per_box": int(result["sizes"][0]),
            "n_tets": int(fine["summary"].get("n_tets", 0))},
            branches=branches, tables=tables)
    keep = tables.simulated
    ext = result["loading"]["extrapolated"]
    fine_keep = result["fine"].simulated
    return [f"--converged {path}: the loading extrapolated to h -> 0 (order "
            f"{result['loading']['order']:.2f}; largest pressure "
            f"{tables.loading_pressure[keep].max() / MPA:.4g} MPa, the study's extrapolated "
            f"curve {ext[fine_keep].max() / MPA:.4g} MPa); c(rho_max) and the unloading "
            f"shapes the finest mesh's (L/{result['sizes'][0]}), with the band that holds "
            "the extrapolated c"]


def report_lines(done: dict, result: dict, tables) -> list[str]:
    lines = []
    for n in result["sizes"]:
        s = done[n]["summary"]
        lines.append(f"L/{n}: {int(s.get('n_tets', 0))} tets, initial density "
                     f"{s['mesh_initial_density']:.1f} kg/m^3 (packing "
                     f"{s['initial_density']:.1f}), {done[n]['wall_time_s']:.0f} s")
    fine = result["fine"]
    rho0 = fine.initial_density
    top = fine.last_simulated_density
    rho = np.linspace(rho0 * 1.03, top, REPORT_DENSITIES)
    idx = [int(np.argmin(np.abs(fine.loading_density - r))) for r in rho]
    load = result["loading"]
    lines.append("loading P (MPa) at " + ", ".join(
        f"{fine.loading_density[i]:.0f}" for i in idx) + " kg/m^3:")
    for k, n in enumerate(result["sizes"]):
        lines.append(f"  L/{n}: " + ", ".join(f"{load['values'][k][i] / MPA:.4g}" for i in idx))
    lines.append("  extrapolated: " + ", ".join(
        f"{load['extrapolated'][i] / MPA:.4g}" for i in idx))
    lines.append("  error of the finest: " + ", ".join(
        f"±{load['error'][i] / MPA:.2g} ({load['error'][i] / load['fine'][i]:.0%})"
        if load["fine"][i] > 0 else f"±{load['error'][i] / MPA:.2g}" for i in idx))
    lines.append("  " + _order_text(load))
    peaks = result["peaks"]
    if len(fine.sound_speed_rho_max):
        lines.append("c(rho_max) (m/s) at " + ", ".join(
            f"{r:.0f}" for r in fine.sound_speed_rho_max) + " kg/m^3:")
        for k, n in enumerate(result["sizes"]):
            lines.append(f"  L/{n}: " + ", ".join(f"{c:.0f}" for c in peaks["values"][k]))
        lines.append("  extrapolated: " + ", ".join(
            f"{c:.0f} ± {e:.0f}" for c, e in zip(peaks["extrapolated"], peaks["error"])) +
            "; fit error of the finest: " + ", ".join(
                f"{e:.0f}" for e in fine.sound_speed_c_error))
        lines.append("  " + _order_text(peaks))
    q = tables.quality
    monotone = q.get("discretization_loading_monotone_fraction")
    in_order = "" if monotone is None else (
        f"; the three finest sizes are in order over {monotone.value:.0%} of the simulated "
        "range")
    lines.append(
        f"finest mesh L/{result['sizes'][0]}: discretization error band up to "
        f"{q['discretization_loading_largest_relative_error'].value:.0%} of the loading "
        f"pressure (where P > 5 % of its top{in_order}) and up to "
        f"{q['discretization_sound_speed_largest_relative_error'].value:.0%} of c(rho_max)")
    return lines


def _order_text(e: dict) -> str:
    def shown(p):
        return "undefined" if not np.isfinite(p) else f"{p:.2f}"

    seen = f"observed order {shown(e['observed_order'])}" + (
        f" (the next three sizes: {shown(e['next_order'])})" if len(e["sizes"]) >= 4 else "")
    if e["asymptotic"]:
        return f"{seen}: in the asymptotic range (Fs {e['safety']:g})"
    return (f"{seen}: not in the asymptotic range; order {e['order']:.2g} used, "
            f"Fs {e['safety']:g}")


def write_mesh_study_file(out: Path, cfg, done: dict, result: dict, tables, outcome) -> None:
    from .. import __version__
    from ..table import write_eos_file

    fine = done[result["sizes"][0]]
    with atomic_path(out) as tmp:
        write_eos_file(tmp, config=cfg, packing=fine["packing"],
                       mesh_summary={"note": f"the finest of a mesh study, L/"
                                     f"{result['sizes'][0]}",
                                     "elements_per_box": int(result["sizes"][0]),
                                     "n_tets": int(fine["summary"].get("n_tets", 0))},
                       branches=fine["branches"], tables=tables)
        with h5py.File(tmp, "r+") as f:
            g = f.create_group("study")
            g.attrs["study"] = "mesh"
            g.attrs["elements_per_box"] = json.dumps([int(n) for n in result["sizes"]])
            g.attrs["rho_max"] = json.dumps(list(cfg.simulation.rho_max))
            g.attrs["complete"] = int(outcome.complete)
            g.attrs["missing"] = json.dumps(outcome.missing_lines())
            g.attrs["package_version"] = __version__
            cases = g.create_group("cases")
            for k, n in enumerate(result["sizes"]):
                r, t = done[n], done[n]["tables"]
                c = cases.create_group(str(k))
                s = r["summary"]
                for name, value, units in (
                        ("elements_per_box", int(n), "1"),
                        ("element_size", float(result["h"][k]), "m"),
                        ("n_tets", int(s.get("n_tets", 0)), "1"),
                        ("initial_density", float(s["mesh_initial_density"]), "kg/m^3"),
                        ("packing_initial_density", float(s["initial_density"]), "kg/m^3"),
                        ("wall_time_s", float(r["wall_time_s"]), "s")):
                    c.attrs[name] = value
                    c.attrs[f"{name}_units"] = units
                keep = t.simulated
                write_dataset(c, "loading_density", t.loading_density[keep], "kg/m^3")
                write_dataset(c, "loading_pressure", t.loading_pressure[keep], "Pa")
                write_dataset(c, "sound_speed_rho_max", t.sound_speed_rho_max, "kg/m^3")
                write_dataset(c, "sound_speed_c", t.sound_speed_c, "m/s")
                write_dataset(c, "sound_speed_c_error", t.sound_speed_c_error, "m/s")
            f_fine = result["fine"]
            for name, x_name, x, units, key in (
                    ("loading", "density", f_fine.loading_density, "Pa", "loading"),
                    ("sound_speed", "rho_max", f_fine.sound_speed_rho_max, "m/s", "peaks")):
                e = result[key]
                s = g.create_group(name)
                write_dataset(s, x_name, x, "kg/m^3")
                write_dataset(s, "pressure" if name == "loading" else "c", e["values"], units)
                write_dataset(s, "element_size", result["h"], "m")
                write_dataset(s, "extrapolated", e["extrapolated"], units)
                write_dataset(s, "error", e["error"], units)
                write_dataset(s, "monotone", e["monotone"].astype(np.int8), "1")
                for attr in ("order", "observed_order", "next_order", "safety"):
                    s.attrs[attr] = float(e[attr])
                    s.attrs[f"{attr}_units"] = "1"
                s.attrs["asymptotic"] = int(e["asymptotic"])


def plot_mesh_study(path: Path, done: dict, result: dict, cfg) -> Path:
    """Loading curves and c(rho_max) per mesh size, the extrapolated values with the finest
    mesh's error band, and each size's difference from the extrapolated curve."""
    from ..plots import finish_figure  # selects the Agg backend first
    import matplotlib.pyplot as plt

    fine = result["fine"]
    keep = fine.simulated
    rho = fine.loading_density[keep]
    load = result["loading"]
    fig, (ax, dev, cax) = plt.subplots(3, 1, figsize=(7, 10), sharex=True,
                                       gridspec_kw={"height_ratios": [2, 1, 1.4]})
    ext = load["extrapolated"][keep]
    for k, n in enumerate(result["sizes"]):
        t = done[n]["tables"]
        tk = t.simulated
        ax.plot(t.loading_density[tk], t.loading_pressure[tk] / MPA, "-", color=f"C{k}",
                lw=1.0, label=f"L/{n}")
        big = ext > RELATIVE_PANEL_FLOOR
        dev.plot(rho[big], 100 * (load["values"][k][keep][big] - ext[big]) / ext[big], "-",
                 color=f"C{k}", lw=1.0, label=f"L/{n}")
        cax.errorbar(t.sound_speed_rho_max, t.sound_speed_c, yerr=t.sound_speed_c_error,
                     fmt="o-", ms=3, color=f"C{k}", lw=0.8, capsize=2, label=f"L/{n}")
    err = load["error"][keep]
    ax.fill_between(rho, (ext - err) / MPA, (ext + err) / MPA, color="k", alpha=0.15,
                    label="extrapolated ± finest's error band")
    ax.plot(rho, ext / MPA, "--", color="k", lw=1.2, label="extrapolated (h → 0)")
    ax.set_yscale("log")
    ax.set_ylim(bottom=max(1e-3, 0.5 * float(ext[ext > 0].min()) / MPA))
    dev.axhline(0.0, color="k", lw=0.8)
    dev.set_ylabel(f"against extrapolated (%)\nwhere P > {RELATIVE_PANEL_FLOOR / MPA:g} MPa",
                   fontsize=8)
    dev.grid(alpha=0.3)
    peaks = result["peaks"]
    cax.errorbar(fine.sound_speed_rho_max, peaks["extrapolated"], yerr=peaks["error"], fmt="s",
                 color="k", ms=4, capsize=3, label="extrapolated ± finest's error band")
    cax.set_xlabel("density ρ, ρmax (kg/m$^3$)")
    cax.set_ylabel("c(ρmax) (m/s)")
    cax.grid(alpha=0.3)
    cax.legend(fontsize=7)
    return finish_figure(fig, ax, "", "pressure P (MPa)",
                         f"Mesh convergence, {len(result['sizes'])} sizes, seed "
                         f"{cfg.packing.seed}", path, legend_loc="upper left")
