"""Exporters: EOS tables -> hydrocode input. One module per format, each registering itself.

Built-in formats register here on import (``autodyn``, ``lsdyna``, ``csv``, ``hdf5``). A third
party adds a format through the entry-point group ``porous_eos.exporters``: the entry point
names an :class:`Exporter` object (or a callable returning one), e.g. in its pyproject::

    [project.entry-points."porous_eos.exporters"]
    mycode = "mypackage.mycode:EXPORTER"

Exporters read tables only (:class:`porous_eos.fit.EosTables`); they refuse a table that is not
monotone or has more points than the format allows, with one line, and write atomically.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Callable

from porous_eos.errors import UserError
from porous_eos.io import atomic_path

from .units import SYSTEMS, UnitSystem

ENTRY_POINT_GROUP = "porous_eos.exporters"


class ExportError(UserError):
    """A table a format cannot take, an unknown format or unit system."""


@dataclass(frozen=True)
class Exporter:
    """One output format.

    name          what ``--format`` takes
    description   one line for ``porous-eos export --list``
    suffix        default file suffix
    unit_systems  the ``--units`` it accepts (keys of exporters.units.SYSTEMS); first = default
    write         write(tables, path, system, meta) writes the file at ``path`` (a temporary
                  path; export() renames it into place). ``meta``: source file, creation time.
    max_points    most points a table may have (None: no limit)
    """
    name: str
    description: str
    suffix: str
    unit_systems: tuple
    write: Callable = field(repr=False)
    max_points: int | None = None


_BUILTIN: dict[str, Exporter] = {}


def register(exporter: Exporter) -> Exporter:
    """Add a format (built-in modules call this at import)."""
    _BUILTIN[exporter.name] = exporter
    return exporter


def _plugins() -> tuple[dict[str, Exporter], dict[str, str]]:
    """Formats installed through the entry-point group, and why any of them failed to load."""
    loaded, broken = {}, {}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in _BUILTIN:
            continue
        try:
            obj = ep.load()
            obj = obj() if callable(obj) and not isinstance(obj, Exporter) else obj
        except Exception as exc:  # a broken plug-in must not break the other formats
            broken[ep.name] = (f"exporter {ep.name!r} (entry point {ep.value}): cannot be "
                               f"loaded ({type(exc).__name__}: {exc})")
            continue
        if not isinstance(obj, Exporter):
            broken[ep.name] = (f"exporter {ep.name!r} (entry point {ep.value}): is a "
                               f"{type(obj).__name__}, not an exporters.Exporter")
            continue
        loaded[ep.name] = obj
    return loaded, broken


def available() -> dict[str, Exporter]:
    """All formats that load: the built-in ones and those of the entry-point group."""
    return {**_BUILTIN, **_plugins()[0]}


def broken() -> dict[str, str]:
    """Entry-point formats that failed to load: name -> one-line reason."""
    return _plugins()[1]


def get_exporter(name: str) -> Exporter:
    loaded, failed = _plugins()
    formats = {**_BUILTIN, **loaded}
    if name in failed:
        raise ExportError(failed[name])
    if name not in formats:
        raise ExportError(f"--format: {name!r} is not a format; allowed: "
                          f"{', '.join(sorted(formats))}")
    return formats[name]


def check_tables(tables, exporter: Exporter) -> None:
    """One line if a table is not monotone or has more points than the format allows."""
    from porous_eos.fit import FitError
    try:
        tables.check_monotone()
    except FitError as exc:
        raise ExportError(f"{exporter.name}: {exc}") from None
    if exporter.max_points is not None:
        for what, x in (("table/loading", tables.loading_knot_density),
                        ("table/sound_speed", tables.c_knot_density)):
            if len(x) > exporter.max_points:
                raise ExportError(
                    f"{exporter.name}: {what} has {len(x)} points; the format takes at most "
                    f"{exporter.max_points} (set fit.knots: {exporter.max_points} and rebuild)")
            if len(x) < 2:
                raise ExportError(f"{exporter.name}: {what} has {len(x)} points; at least 2 "
                                  "are needed")


def unit_system(exporter: Exporter, units: str | None) -> UnitSystem:
    units = units or exporter.unit_systems[0]
    if units not in exporter.unit_systems:
        raise ExportError(f"--units: {units!r} is not a unit system of {exporter.name}; "
                          f"allowed: {', '.join(exporter.unit_systems)}")
    return SYSTEMS[units]


def export(tables, fmt: str, out: str | Path, units: str | None = None,
           meta: dict | None = None) -> Path:
    """Write ``tables`` in format ``fmt`` to ``out`` (atomic) and return the path."""
    exporter = get_exporter(fmt)
    system = unit_system(exporter, units)
    check_tables(tables, exporter)
    out = Path(out)
    with atomic_path(out) as tmp:
        exporter.write(tables, tmp, system, dict(meta or {}))
    return out


def header_lines(exporter: Exporter, system: UnitSystem, meta: dict) -> list[str]:
    """Comment text every text exporter starts with (without the comment character)."""
    from porous_eos import __version__
    lines = [f"porous-eos {__version__} {exporter.name} export: {exporter.description}"]
    if meta.get("source"):
        lines.append(f"source: {meta['source']}" +
                     (f" (created {meta['created']})" if meta.get("created") else ""))
    lines.append(system.header())
    return lines


def spread_lines(tables, system: UnitSystem) -> list[str]:
    """Comment text on the realization spread (``porous-eos study realizations``) at the table's
    knots, in the system's units: one line, or none for tables without a spread."""
    import numpy as np

    from porous_eos.fit import KNOT_ERROR_FLOOR

    spread = getattr(tables, "spread", None) or {}
    parts = []
    for key, what, x_fine, knot_x, knot_y, convert, unit, symbol in (
            ("loading", "compaction pressure", tables.loading_density,
             tables.loading_knot_density, tables.loading_knot_pressure, system.pressure,
             system.pressure_name, "P"),
            ("sound_speed", "sound speed", tables.c_curve_density, tables.c_knot_density,
             tables.c_knot_c, system.speed, system.speed_unit, "c")):
        if key not in spread or len(knot_x) == 0:
            continue
        sigma = np.interp(knot_x, x_fine, spread[key])
        # relative to the value, or to 5 % of the largest value near zero (as the knot errors)
        scale = np.maximum(np.abs(knot_y), KNOT_ERROR_FLOOR * float(np.max(np.abs(knot_y))))
        relative = float(np.max(sigma / np.where(scale > 0, scale, 1.0)))
        parts.append(f"{what} {convert(float(sigma.min())):.3g} to "
                     f"{convert(float(sigma.max())):.3g} {unit} at the knots (at most "
                     f"{100 * relative:.3g} % of {symbol})")
    if not parts:
        return []
    n = int(tables.quality.get("realizations", (0, "1"))[0])
    count = f", {n} realizations" if n else ""
    return [f"realization spread (1 sigma{count}): " + "; ".join(parts)]


# The built-in formats register themselves on import.
from . import autodyn, csv_table, hdf5, lsdyna  # noqa: E402,F401
