"""A realization study's spread given to one build of the same model (``porous-eos add-spread``).

One build is one packing. How much its tables would change with another packing of the same
sand is what ``porous-eos study realizations`` measures: the 1-sigma spread of n builds that
differ only in ``packing.seed``. This module writes that spread into another EOS file of the
same model as its ``/table/*/spread`` (the datasets a study's mean file has), so that the
file's uncertainty holds both sources: ``validate`` combines the spread with
``/table/*/discretization_error`` in quadrature, and the exporters print both.

The spread moves as it is measured: the standard deviation in Pa (m/s) at equal density,
interpolated onto the file's own density grids. Where a grid reaches beyond the study's (the
file's packing starts looser or ends denser), the study's relative spread at its nearest point
with a positive value, times the file's own value: a shift of the initial density moves the
foot of the curve, not a fixed number of Pa. The unloading surface takes the study's spread at
the nearest point of the study's (rho_max, rho) grid.

With ``relative`` (``add-spread --relative``) the spread moves as a fraction of the value
instead, spread / mean at equal density times the file's own value everywhere: for a build
whose material differs from the study's (other sigma_y, beta or friction, named by
``--ignore``), where the packing's scatter scales with the pressure level, not a number of Pa.

Only a study of the same model transfers: the two configs may differ in what a realization
study sets itself (``packing.seed``, the common peaks ``simulation.rho_max``) and in what does
not change a number (threads, processes, caches, checkpoint interval); anything else is one
clear error naming the key, unless the caller names it as not changing the spread
(``--ignore``), which the spread's ``source`` attribute then records.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import numpy as np
import yaml

from ..eos_tables import COMPANION_DATASETS, SPREAD_STATISTIC
from ..errors import UserError
from ..io import atomic_path, open_h5, write_dataset

#: config keys that may differ between the file and the study (dotted paths); the static
#: tangent at rest only adds a table beside the stairs' (it changes no stepped state)
MAY_DIFFER = frozenset({
    "packing.seed", "simulation.rho_max", "simulation.checkpoint_seconds",
    "simulation.snapshots", "simulation.unloading.workers", "fem.threads", "mesh.processes",
    "mesh.cache", "mesh.cache_dir", "simulation.unloading.tangent"})


def _flat(tree, prefix="") -> dict:
    if not isinstance(tree, dict):
        return {prefix: tree}
    out = {}
    for key, value in tree.items():
        out.update(_flat(value, f"{prefix}.{key}" if prefix else str(key)))
    return out


#: keys added since files were first written, with the value that is what a file written before
#: the key existed did (a config that lacks one of these reads as that value)
BEFORE_THE_KEY = {"fit.sound_speed_source": "stairs", "contact.friction_law": "velocity",
                  "contact.friction_stiffness": 1.0}


def config_difference(file_config: str, study_config: str) -> list[tuple[str, object, object]]:
    """(key, file value, study value) of every config key that differs and may not (a key one
    config lacks, from another version of porous-eos, differs, unless BEFORE_THE_KEY says what
    its absence meant)."""
    a, b = (dict(BEFORE_THE_KEY, **_flat(yaml.safe_load(text) or {}))
            for text in (file_config, study_config))
    return [(key, a.get(key), b.get(key)) for key in sorted(set(a) | set(b))
            if key not in MAY_DIFFER and a.get(key) != b.get(key)]


def _on_grid(x, values, x_study, spread_study, mean_study, relative=False) -> np.ndarray:
    """The study's spread at the file's points x (module doc): absolute inside the study's
    range (relative with ``relative``), relative outside it (at the study's nearest point with
    a positive mean)."""
    x, values = np.asarray(x, float), np.asarray(values, float)
    inside = np.interp(x, x_study, spread_study)
    positive = np.flatnonzero(np.asarray(mean_study) > 0)
    if len(positive) == 0:
        return inside
    if relative:
        # spread / mean where the mean is positive, then onto the file's densities
        keep = np.asarray(mean_study) > 0
        ratio = np.asarray(spread_study)[keep] / np.asarray(mean_study)[keep]
        return np.interp(x, np.asarray(x_study)[keep], ratio) * np.abs(values)
    lo, hi = positive[0], positive[-1]
    rel_lo, rel_hi = spread_study[lo] / mean_study[lo], spread_study[hi] / mean_study[hi]
    out = np.where(x < x_study[0], rel_lo * np.abs(values), inside)
    return np.where(x > x_study[-1], rel_hi * np.abs(values), out)


def _nearest_on_surface(study, rho_max, rho, values=None) -> np.ndarray:
    """The study's unloading-surface spread at the file's grid, nearest study grid point; with
    the file's surface ``values``, as that point's fraction of the study's surface times them
    (0 where the study's surface is 0)."""
    i = np.abs(np.asarray(rho_max)[:, None] - study.surface_rho_max[None, :]).argmin(axis=1)
    j = np.abs(np.asarray(rho)[:, None] - study.surface_density[None, :]).argmin(axis=1)
    spread = study.spread["unloading"][np.ix_(i, j)]
    if values is None:
        return spread
    mean = np.abs(np.asarray(study.surface_pressure)[np.ix_(i, j)])
    ratio = np.divide(spread, mean, out=np.zeros_like(spread, dtype=float), where=mean > 0)
    return ratio * np.abs(np.asarray(values, float))


def transferred_spread(tables, study, relative: bool = False) -> dict:
    """The spread of ``study`` (an EosTables with ``spread``) on the grids of ``tables``: in
    Pa (m/s) at equal density, or with ``relative`` as a fraction of the values."""
    return {
        "loading": _on_grid(tables.loading_density, tables.loading_pressure,
                            study.loading_density, study.spread["loading"],
                            study.loading_pressure, relative),
        "sound_speed": _on_grid(tables.c_curve_density, tables.c_curve_c,
                                study.c_curve_density, study.spread["sound_speed"],
                                study.c_curve_c, relative),
        "unloading": _nearest_on_surface(study, tables.surface_rho_max, tables.surface_density,
                                         tables.surface_pressure if relative else None),
    }


def _study_of(path: Path):
    """(tables, realizations, seeds, config text) of a realization study's mean file, or one
    error line saying what the file is not."""
    from ..table import read_eos_file

    with open_h5(path) as f:
        kind = f["study"].attrs.get("study", "") if "study" in f else ""
        seeds = json.loads(f["study"].attrs.get("seeds", "[]")) if "study" in f else []
    if kind != "realizations":
        raise UserError(f"add-spread: {path}: not a realization study's file (no /study group "
                        "with study = 'realizations'); make one with `porous-eos study "
                        "realizations --n N --out FILE`")
    eos = read_eos_file(path)
    missing = sorted({"loading", "sound_speed", "unloading"} - set(eos.tables.spread))
    if missing:
        raise UserError(f"add-spread: {path}: has no /table/{missing[0]}/spread")
    return eos.tables, len(seeds), seeds, eos.config_text


def add_realization_spread(eos_path, study_path, out_path=None, ignore=(),
                           relative: bool = False) -> dict:
    """Write ``study_path``'s spread into a copy of ``eos_path`` at ``out_path`` (default: in
    place), atomically. ``ignore``: config keys the caller knows not to change the spread
    (they are named in the datasets' ``source``); ``relative``: move it as a fraction of the
    values (module doc). Returns the figures of the summary line."""
    from ..table import read_eos_file

    eos_path, study_path = Path(eos_path), Path(study_path)
    out_path = Path(out_path) if out_path else eos_path
    eos = read_eos_file(eos_path)
    study, n, seeds, study_config = _study_of(study_path)
    differences = config_difference(eos.config_text, study_config)
    differ = [d for d in differences if d[0] not in ignore]
    ignored = [d for d in differences if d[0] in ignore]
    if differ:
        key, mine, theirs = differ[0]
        more = f" (and {len(differ) - 1} more)" if len(differ) > 1 else ""
        raise UserError(f"add-spread: {key} is {mine!r} in {eos_path.name} but {theirs!r} in "
                        f"{study_path.name}{more}; a spread transfers only between builds of "
                        f"the same model (they may differ in {', '.join(sorted(MAY_DIFFER))}; "
                        "--ignore KEY for a key you know does not change it)")
    source = (f"{study_path.name}: porous-eos study realizations, {n} realizations (seeds "
              f"{seeds[0]}..{seeds[-1]}), moved to this file's densities "
              + ("as a fraction of the values " if relative else "")
              + "(porous_eos.studies.spread_transfer)")
    if ignored:
        source += "; config differences ignored: " + ", ".join(
            f"{key} {mine!r} here, {theirs!r} there" for key, mine, theirs in ignored)
    spread = transferred_spread(eos.tables, study, relative)
    with atomic_path(out_path) as tmp:
        shutil.copyfile(eos_path, tmp)
        with h5py.File(tmp, "r+") as f:
            for key, group, companion, units in COMPANION_DATASETS:
                write_dataset(f[group], "spread", spread[key], units, of=companion,
                              statistic=SPREAD_STATISTIC, realizations=n, source=source)
            write_dataset(f["quality"], "realizations", np.float64(n), "1")
    loading_rel = _largest_relative(spread["loading"], eos.tables.loading_pressure)
    speed_rel = _largest_relative(spread["sound_speed"], eos.tables.c_curve_c)
    return {"out": out_path, "realizations": n, "loading_relative_max": loading_rel,
            "sound_speed_relative_max": speed_rel, "ignored": ignored}


def _largest_relative(band, values) -> float:
    """The largest band / value where the value is above 5 % of its largest (the foot of the
    loading curve is near zero: a relative band there says nothing)."""
    from ..knots import KNOT_ERROR_FLOOR

    values = np.abs(np.asarray(values, float))
    keep = values >= KNOT_ERROR_FLOOR * values.max()
    return float(np.max(np.asarray(band)[keep] / values[keep]))
