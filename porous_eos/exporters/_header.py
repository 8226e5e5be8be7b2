"""Comment text the text formats share: the header, the realization spread and the
discretization error."""

from __future__ import annotations

from ..quantity import Quantity
from ._registry import Exporter
from .units import UnitSystem


def header_lines(exporter: Exporter, system: UnitSystem, meta: dict) -> list[str]:
    """Comment text every text exporter starts with (without the comment character)."""
    from .. import __version__
    lines = [f"porous-eos {__version__} {exporter.name} export: {exporter.description}"]
    if meta.get("source"):
        lines.append(f"source: {meta['source']}" +
                     (f" (created {meta['created']})" if meta.get("created") else ""))
    lines.append(system.header())
    return lines


def comment_lines(mark: str, exporter: Exporter, system: UnitSystem, meta: dict,
                  tables=None) -> list[str]:
    """The header and, given ``tables``, the spread and discretization-error lines, each behind
    the format's comment mark (``"$"``, ``"!"``, ``"#"``) and a space."""
    texts = header_lines(exporter, system, meta)
    if tables is not None:
        texts += spread_lines(tables, system) + discretization_lines(tables, system)
    return [f"{mark} {text}" for text in texts]


def spread_lines(tables, system: UnitSystem) -> list[str]:
    """Comment text on the realization spread (``porous-eos study realizations``) at the table's
    knots, in the system's units: one line, or none for tables without a spread."""
    parts = _band_parts(tables, getattr(tables, "spread", None) or {}, system)
    if not parts:
        return []
    n = int(tables.quality.get("realizations", Quantity(0)).value)
    count = f", {n} realizations" if n else ""
    return [f"realization spread (1 sigma{count}): " + "; ".join(parts)]


def discretization_lines(tables, system: UnitSystem) -> list[str]:
    """Comment text on the discretization error (``porous-eos study mesh``, ``build
    --estimate-error``) at the table's knots: one line, or none for tables without one."""
    parts = _band_parts(tables, getattr(tables, "discretization_error", None) or {}, system)
    if not parts:
        return []
    q = tables.quality

    def value(name, default=float("nan")):
        return q[name].value if name in q else default

    finest = value("discretization_finest_element_size")
    n = int(value("discretization_sizes", 0))
    order = value("discretization_loading_order")
    how = ("observed order" if value("discretization_loading_asymptotic", 0) else
           "assumed order")
    sizes = (f"{n} mesh sizes, finest h = {finest / system.m:.3g} {system.length}, "
             f"loading {how} {order:.2g}")
    if value("discretization_extrapolated", 0):
        # study mesh --converged: the loading is the h -> 0 limit, c the finest mesh's
        return [f"compaction pressure extrapolated to h -> 0 (Richardson; {sizes}), sound "
                "speed and unloading of the finest mesh; discretization error (grid "
                "convergence index): " + "; ".join(parts)]
    return [f"discretization error (grid convergence index; {sizes}): " + "; ".join(parts)]


def _band_parts(tables, band: dict, system: UnitSystem) -> list[str]:
    """'compaction pressure a to b unit at the knots (at most x % of P)', and the same for the
    sound speed, for a band (spread or error) like the tables' fine curves."""
    import numpy as np

    from ..knots import KNOT_ERROR_FLOOR

    parts = []
    for key, what, x_fine, knot_x, knot_y, convert, unit, symbol in (
            ("loading", "compaction pressure", tables.loading_density,
             tables.loading_knot_density, tables.loading_knot_pressure, system.pressure,
             system.pressure_name, "P"),
            ("sound_speed", "sound speed", tables.c_curve_density, tables.c_knot_density,
             tables.c_knot_c, system.speed, system.speed_unit, "c")):
        if key not in band or len(knot_x) == 0:
            continue
        sigma = np.interp(knot_x, x_fine, band[key])
        # relative to the value, or to 5 % of the largest value near zero (as the knot errors)
        scale = np.maximum(np.abs(knot_y), KNOT_ERROR_FLOOR * float(np.max(np.abs(knot_y))))
        relative = float(np.max(sigma / np.where(scale > 0, scale, 1.0)))
        parts.append(f"{what} {convert(float(sigma.min())):.3g} to "
                     f"{convert(float(sigma.max())):.3g} {unit} at the knots (at most "
                     f"{100 * relative:.3g} % of {symbol})")
    return parts
