"""Exporters: EOS tables -> hydrocode input. One module per format, each registering itself.

Built-in formats: ``autodyn``, ``lsdyna``, ``openradioss``, ``openradioss-law75``,
``porous-params``, ``csv``, ``hdf5``. A third party adds a format through
the entry-point group ``porous_eos.exporters``: the entry point names an :class:`Exporter` object
(or a callable returning one), e.g. in its pyproject::

    [project.entry-points."porous_eos.exporters"]
    mycode = "mypackage.mycode:EXPORTER"

Exporters read tables only (:class:`porous_eos.eos_tables.EosTables`); they refuse a table that
is not monotone or has more points than the format allows, with one line, and write atomically.
"""

from . import autodyn, csv_table, hdf5, lsdyna  # noqa: F401  (built-ins register on import)
from . import openradioss  # noqa: F401  (OpenRadioss LAW133 + COMPACTION_TAB deck)
from . import openradioss_law75, porous_params  # noqa: F401  (the porous-model fits)
from ._header import discretization_lines, header_lines, spread_lines
from ._registry import (ENTRY_POINT_GROUP, Exporter, ExportError, available, broken,
                        check_points, check_tables, export, get_exporter, register,
                        unit_system)

__all__ = ["ENTRY_POINT_GROUP", "Exporter", "ExportError", "available", "broken",
           "check_points", "check_tables", "export", "get_exporter", "header_lines", "register",
           "spread_lines", "discretization_lines", "unit_system"]
