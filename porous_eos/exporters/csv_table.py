"""CSV: every table of the EOS file in one text file, units in the header.

The file is a sequence of blocks. Each block starts with a line ``# table: <name>``, then one
header row whose column names carry their unit in brackets (``density [kg/m^3]``), then the rows.
Lines starting with ``#`` are comments. Blocks: ``loading`` (fitted curve), ``loading_knots``,
``sound_speed`` (per rho_max: c, monotone; c_raw; c_error), ``sound_speed_knots``, and
``unloading`` (the P(rho, rho_max) surface in long form: rho_max, density, pressure); from an EOS
file built with ``--strength`` also ``strength`` (Y(P), von Mises) and ``shear_modulus`` (G(rho)).
"""

from __future__ import annotations

import csv

from ._header import comment_lines
from ._registry import Exporter, register


def _block(writer, fh, name, columns, rows):
    fh.write(f"# table: {name}\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([f"{v:.9g}" for v in row])


def write(tables, path, system, meta) -> None:
    du, pu, su = system.density_unit, system.pressure_name, system.speed_unit
    d, p, s = system.density, system.pressure, system.speed
    with open(path, "w", newline="", encoding="utf-8") as fh:
        for line in comment_lines("#", EXPORTER, system, meta, tables):
            fh.write(f"{line}\n")
        fh.write(f"# solid_density [{du}] = {d(tables.solid_density):.9g}\n")
        fh.write(f"# initial_density [{du}] = {d(tables.initial_density):.9g}\n")
        w = csv.writer(fh, lineterminator="\n")
        _block(w, fh, "loading", [f"density [{du}]", f"pressure [{pu}]"],
               zip(d(tables.loading_density), p(tables.loading_pressure)))
        _block(w, fh, "loading_knots", [f"density [{du}]", f"pressure [{pu}]"],
               zip(d(tables.loading_knot_density), p(tables.loading_knot_pressure)))
        _block(w, fh, "sound_speed",
               [f"rho_max [{du}]", f"c [{su}]", f"c_raw [{su}]", f"c_error [{su}]"],
               zip(d(tables.sound_speed_rho_max), s(tables.sound_speed_c),
                   s(tables.sound_speed_c_raw), s(tables.sound_speed_c_error)))
        _block(w, fh, "sound_speed_knots", [f"density [{du}]", f"c [{su}]"],
               zip(d(tables.c_knot_density), s(tables.c_knot_c)))
        rows = ((d(rm), d(r), p(tables.surface_pressure[i, j]))
                for i, rm in enumerate(tables.surface_rho_max)
                for j, r in enumerate(tables.surface_density))
        _block(w, fh, "unloading", [f"rho_max [{du}]", f"density [{du}]", f"pressure [{pu}]"],
               rows)
        strength = getattr(tables, "strength", None)
        if strength is not None:
            _block(w, fh, "strength", [f"pressure [{pu}]", f"yield [{pu}]"],
                   zip(p(strength.pressure), p(strength.yield_stress)))
            _block(w, fh, "shear_modulus",
                   [f"density [{du}]", f"G [{pu}]", f"G_error [{pu}]", f"G_from_M_K [{pu}]"],
                   zip(d(strength.shear_density), p(strength.shear_modulus),
                       p(strength.shear_modulus_error), p(strength.shear_modulus_from_m_k)))


EXPORTER = register(Exporter(
    name="csv", description="all tables as CSV blocks, units in the column names",
    suffix=".csv", unit_systems=("SI", "mm-mg-ms", "cm-g-us", "kg-mm-ms", "t-mm-s"),
    write=write, max_points=None))
