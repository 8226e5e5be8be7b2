"""AUTODYN Compaction EOS (the porous model of Laine & Sandvik used for SJOBO sand).

AUTODYN's compaction EOS takes up to 10 (density, pressure) pairs of the plastic compaction curve
and up to 10 (density, bulk sound speed) pairs for elastic unloading and reloading, plus the solid
(reference) density. This writes them as a readable text block to type or paste into the
material dialogue; ``!`` starts a comment. Layout::

    ! <header: package, source, units>
    EOS = COMPACTION
    UNITS = <system>
    DENSITY_UNIT = ...      PRESSURE_UNIT = ...      SOUND_SPEED_UNIT = ...
    SOLID_DENSITY = <rho_s>
    INITIAL_DENSITY = <rho_0>
    BEGIN PLASTIC_COMPACTION  (i, density, pressure)
      1  1.650000E+00  0.000000E+00
    END PLASTIC_COMPACTION
    BEGIN ELASTIC_UNLOADING   (i, density, bulk sound speed)
    END ELASTIC_UNLOADING
    STRENGTH = GRANULAR                 (only from an EOS file built with --strength)
    BEGIN YIELD_PRESSURE  (i, pressure, von Mises yield stress)
    END YIELD_PRESSURE
    BEGIN SHEAR_MODULUS_DENSITY  (i, density, shear modulus)
    END SHEAR_MODULUS_DENSITY

Unit systems: SI (kg, m, s), mm-mg-ms (AUTODYN's default: mg/mm^3, kPa, mm/ms) and cm-g-us
(g/cm^3, Mbar, cm/us).
"""

from __future__ import annotations

from ..quantity import Quantity
from ._header import comment_lines
from ._registry import Exporter, ExportError, register
from ._strength import granular_strength

#: AUTODYN's piecewise tables take at most this many pairs
MAX_PAIRS = 10


def write(tables, path, system, meta) -> None:
    lines = comment_lines("!", EXPORTER, system, meta, tables)
    knot_error = tables.quality.get("loading_knot_max_error", Quantity(float("nan"), "Pa")).value
    lines += [
        "! compaction curve: the fitted loading P(rho); knots chosen to minimise the largest",
        f"!   error of the table against it ({system.pressure(knot_error):.3E} "
        f"{system.pressure_name})",
        "! sound speed: c = sqrt(dP/drho) at the start of unloading from each peak density",
        "EOS = COMPACTION",
        f"UNITS = {system.name}",
        f"DENSITY_UNIT = {system.density_unit}",
        f"PRESSURE_UNIT = {system.pressure_name}",
        f"SOUND_SPEED_UNIT = {system.speed_unit}",
        f"SOLID_DENSITY = {system.density(tables.solid_density):.6E}",
        f"INITIAL_DENSITY = {system.density(tables.initial_density):.6E}",
        f"BEGIN PLASTIC_COMPACTION  ! i, density [{system.density_unit}], pressure "
        f"[{system.pressure_name}]",
    ]
    for i, (r, p) in enumerate(zip(tables.loading_knot_density, tables.loading_knot_pressure), 1):
        lines.append(f"{i:3d}  {system.density(r):.6E}  {system.pressure(p):.6E}")
    lines.append("END PLASTIC_COMPACTION")
    lines.append(f"BEGIN ELASTIC_UNLOADING  ! i, density [{system.density_unit}], bulk sound "
                 f"speed [{system.speed_unit}]")
    for i, (r, c) in enumerate(zip(tables.c_knot_density, tables.c_knot_c), 1):
        lines.append(f"{i:3d}  {system.density(r):.6E}  {system.speed(c):.6E}")
    lines.append("END ELASTIC_UNLOADING")
    lines += strength_lines(tables, system)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def strength_lines(tables, system) -> list[str]:
    """AUTODYN's granular strength tables (up to 10 pairs each) from the RVE's triaxial tests:
    yield stress against pressure and shear modulus against density. None for a file built
    without them (AUTODYN's own strength input stays the user's)."""
    strength = granular_strength(tables)
    if not strength.measured:
        return []
    for name, n in (("Y(P)", len(strength.yield_pressure)),
                    ("G(rho)", len(strength.shear_density))):
        if n > MAX_PAIRS:
            raise ExportError(f"autodyn: the strength table {name} has {n} points; AUTODYN's "
                              f"granular strength takes at most {MAX_PAIRS}: build with at most "
                              f"{MAX_PAIRS - 1} rho_max")
    pu, du = system.pressure_name, system.density_unit
    lines = [f"! {line}" for line in strength.lines] + [
        "STRENGTH = GRANULAR",
        f"BEGIN YIELD_PRESSURE  ! i, pressure [{pu}], yield stress (von Mises) [{pu}]"]
    lines += [f"{i:3d}  {system.pressure(p):.6E}  {system.pressure(y):.6E}"
              for i, (p, y) in enumerate(zip(strength.yield_pressure, strength.yield_stress), 1)]
    lines += ["END YIELD_PRESSURE",
              f"BEGIN SHEAR_MODULUS_DENSITY  ! i, density [{du}], shear modulus [{pu}]"]
    lines += [f"{i:3d}  {system.density(r):.6E}  {system.pressure(g):.6E}"
              for i, (r, g) in enumerate(zip(strength.shear_density, strength.shear_modulus),
                                         1)]
    lines.append("END SHEAR_MODULUS_DENSITY")
    return lines


EXPORTER = register(Exporter(
    name="autodyn", description="AUTODYN Compaction EOS: 10 (rho, P) and 10 (rho, c) pairs",
    suffix=".autodyn.txt", unit_systems=("mm-mg-ms", "SI", "cm-g-us"), write=write,
    max_points=10))
