"""Analytic porous compaction models fitted to the computed loading curve (issue 19, item 4).

:mod:`.models`: P-alpha (one and two power laws) and epsilon-alpha, evaluated from their
parameters; :mod:`.fitting`: their least-squares fits to an EOS file's ``/table/loading`` with
the errors against it. The exporters ``openradioss-law75`` and ``porous-params`` write the
fitted parameter sets (docs/porous_models.md). :mod:`.hollow_sphere`: the closure of the last
pores in a hardening solid (Carroll & Holt's hollow sphere), the reference the FE loading near
full density is tested against, not fitted.
"""

from .fitting import (FIT_POINTS, MIN_POINTS, RELATIVE_FLOOR, PorousFit, PorousFitError,
                      fit_all, fit_epsilon_alpha, fit_p_alpha, fit_p_alpha_two_segment,
                      fit_range)
from .hollow_sphere import HollowSphere
from .models import EpsAlpha, PAlpha, PAlphaTwoSegment, solid_pressure

__all__ = ["FIT_POINTS", "MIN_POINTS", "RELATIVE_FLOOR", "EpsAlpha", "HollowSphere", "PAlpha",
           "PAlphaTwoSegment", "PorousFit", "PorousFitError", "fit_all", "fit_epsilon_alpha",
           "fit_p_alpha", "fit_p_alpha_two_segment", "fit_range", "solid_pressure"]
