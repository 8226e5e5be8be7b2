"""OpenRadioss deck: ``/MAT/LAW133`` (GRANULAR) with ``/EOS/COMPACTION_TAB``, one brick of sand
compressed, unloaded and reloaded by a piston. Two files: the starter ``<run>_0000.rad`` (the
path given, e.g. ``--out sand_0000.rad``; any other name ``x.rad`` gives the run ``x``) and the
engine ``<run>_0001.rad`` beside it, each written atomically. ``#`` starts a comment.

What the functions are (SI inside, converted at the end; see openradioss_tables.py): Pc(rho) the
loading curve (its first pressure set to 0: the starter's initial pressure); c(lambda) and
gamma(lambda) from each simulated branch below where Pc meets the solid line (lambda = its
zero-pressure density, raised where the engine's Newton for lambda would not have a single root,
c(lambda) the secant speed Pc / (rho_max - lambda), gamma the fitted exponential shape, the fit
error per branch in the deck's comments), with knots between the branches that carry lambda and
gamma linearly in rho_max; G(rho) and Y(P) the RVE's triaxial tests' (``build --strength``),
else the assumed strength of porous_eos/exporters/_strength.py. The starter's checks, and one
of the engine's (openradioss_checks.py), run before anything is written.

What this relies on, from the OpenRadioss repository (OpenRadioss/OpenRadioss) as stored by the
search tool:

* ``hm_cfg_files/config/CFG/radioss2026/MAT/mat_EOS.cfg`` (commit 5ea3e5fb), FORMAT(radioss2026),
  EOS_Options 22: ``/EOS/COMPACTION_TAB/<mat_ID>``, a title line, then
  ``"%20lg%20lg%40s%10s%10d"`` RHO_TMD C_SOLID (blank) I_PLAS; ``"%10d%10s%20lg"`` P_FUNC PSCALE;
  the same for c_FUNC cSCALE and G_FUNC GSCALE. The card exists only in the 2026 format: /BEGIN
  Invers = 2026.
* ``starter/source/materials/eos/hm_read_eos_compaction_tab.F90`` (commit 02e64cbf): reads
  RHO_TMD, IPLAS, P_FUNC, PSCALE, c_FUNC, cSCALE, G_FUNC, GSCALE (not C_SOLID: c_solid =
  c(RHO_TMD), written here in C_SOLID as well); scales 0 -> 1; gamma given and GSCALE > 1e-10 ->
  the non-linear unloading (iform 2); the function abscissae are densities; its checks: see
  openradioss_checks.py; P0 = Pc(initial density) becomes the initial pressure.
* ``common_source/eos/compaction_tab.F90`` (commit 2f8e0bed): loading (rho above the last plastic
  density and below RHOMAX_PLASTIC) on Pc(rho); lambda by Newton on Pc(rho) = c(lambda)^2 (rho -
  lambda) from the previous lambda (20 iterations, |residual| / RHO_TMD <= 1e-6), stored as
  min(lambda, RHO_TMD); gamma(lambda) clamped to [1e-10, 1e3]; unloading P = Pmin + (Pc - Pmin)
  (exp(gamma (rho - lambda + rhol_) / (rhol + rhol_)) - 1) / (exp(gamma) - 1), rhol = Pc /
  c^2, rhol_ = |Pmin / c^2|, P >= Pmin; linear P = c^2 (rho - lambda) where gamma < 1e-10;
  above RHOMAX_PLASTIC the solid line (lambda = RHO_TMD, c = c_solid, gamma(RHO_TMD)).
  Functions are read by ``engine/source/materials/tools/table_mat_vinterp.F`` (commit
  01ab1931): piecewise linear, extrapolated beyond the ends unless the caller says not (the EOS
  extrapolates, LAW133 does not).
* ``hm_cfg_files/config/CFG/radioss2026/MAT/matl133.cfg`` (commit 3fb66e10), FORMAT(radioss2026):
  ``/MAT/LAW133/<id>``, title, ``"%20lg"`` MAT_RHO, ``"%20lg%20lg"`` MAT_NU MAT_PMIN,
  ``"%10d%10s%20lg"`` FCT_ID_G FSCALE_G and FCT_ID_Y FSCALE_Y;
  ``starter/source/materials/mat/mat133/hm_read_mat133.F90`` (commit 3678fd5c): 0 < NU < 0.5,
  PMIN = 0 -> 1e-20, G(rho) abscissa a density, Y(P) abscissa a pressure;
  ``engine/source/materials/mat/mat133/sigeps133.F90`` (commit 2f8e0bed): G from G(rho), the
  deviator scaled back to the von Mises stress sqrt(3 J2) = Y(P) (Y = 0 at P <= PMIN), neither
  function extrapolated.
* ``hm_cfg_files/config/CFG/radioss2025/PROP/prop_p14_solid.cfg`` (commit 008ae51b),
  FORMAT(radioss2025): the three /PROP/SOLID lines (all 0: defaults);
  ``.../OUTPUTBLOCK/th_bric.cfg`` (commit 3fb66e10): /TH/BRIC variables ``%-10s`` (DEF, DENS,
  ...), then ``"%10d          %-80s"`` per element.

Not found in the stored sources, from the Altair Radioss 2021 reference guide pages
(help.altair.com, rad/topics/solvers/rad/*_starter_r.htm) and unconfirmed by a run: /BEGIN
(Runname; Invers Irun; input and work mass, length, time units as reals: the unit in kg, m, s),
/NODE, /BRICK, /PART, /FUNCT, /GRNOD/NODE, /BCS (``Tra rot`` as ``   111 000``), /IMPVEL
(fct_IDT, Dir right-justified, Skew_ID, sens_ID, grnd_ID, frame_ID, icoor; Ascalex FscaleY
Tstart Tstop), /TH/NODE, and the engine's /RUN, /TFILE, /ANIM/DT, /ANIM/ELEM, /PRINT.

Unit systems: SI (kg, m, s), kg-mm-ms (GPa), g-cm-us (Mbar), t-mm-s (MPa).
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

import numpy as np

from ..io import atomic_path
from ._fields import int_field as i10
from ._fields import real_field
from ._header import comment_lines
from ._registry import ExportError, Exporter, register
from .openradioss_checks import check_functions
from .openradioss_tables import LAMBDA_MARGIN, extension_slope, law133_functions

INVERS = 2026
#: /FUNCT identifiers: Pc(rho), c(lambda), gamma(lambda), G(rho), Y(P), the piston's velocity
FN_P, FN_C, FN_GAMMA, FN_G, FN_Y, FN_PISTON = 101, 102, 103, 201, 202, 301
#: The brick's edge (m) and the duration of each piston phase (s): 1 ms is some hundred wave
#: crossings of 10 mm, a quasi-static compression.
EDGE, PHASE = 0.01, 1e-3
#: Fraction of each phase over which the piston speeds up and slows down.
RAMP = 0.1


def f20(x: float) -> str:
    return real_field(x, 20, 12, "openradioss")


def run_name(path: Path) -> str:
    stem = path.name[:-len(".rad")] if path.name.endswith(".rad") else path.stem
    run = stem[:-len("_0000")] if stem.endswith("_0000") else stem
    if not run or len(run) > 80 or not re.fullmatch(r"[A-Za-z0-9_.+-]+", run):
        raise ExportError(f"openradioss: --out {path.name}: the run name {run!r} must be 1 to 80 "
                          "letters, digits or _.+- (the engine file is <run>_0001.rad)")
    return run


def piston_history(fn, system):
    """(t, v) of the piston in ``system`` units and the densities it takes the brick through:
    to the highest branch's rho_max, back to its lambda (zero pressure), and again to rho_max,
    a trapezoid of velocity per phase (uniaxial strain: rho = rho0 L / (L - d))."""
    top = fn.branches[-1]
    disp = lambda rho: EDGE * (1.0 - fn.rho0 / rho)          # noqa: E731 - m, piston travel
    moves = [disp(top.rho_max), disp(top.rho_max) - disp(top.lam),
             disp(top.rho_max) - disp(top.lam)]
    signs = [-1.0, 1.0, -1.0]                                  # -z compresses
    t, v = [0.0], [0.0]
    for k, (d, sign) in enumerate(zip(moves, signs)):
        speed = sign * d / ((1.0 - RAMP) * PHASE)              # the trapezoid's area is d
        t0 = k * PHASE
        t += [t0 + RAMP * PHASE, t0 + (1.0 - RAMP) * PHASE, t0 + PHASE]
        v += [speed, speed, 0.0]
    return (np.array(t) / system.s, np.array(v) / system.speed_factor,
            (top.rho_max, top.lam, top.rho_max))


def _funct(fid, title, x, y, x_name, y_name) -> list[str]:
    lines = [f"/FUNCT/{fid}", title[:100], "#" + f"{x_name:>19s}" + f"{y_name:>20s}"]
    return lines + [f20(a) + f20(b) for a, b in zip(x, y)]


def _branch_lines(fn, system) -> list[str]:
    d, p, v = system.density, system.pressure, system.speed
    pu, du, vu = system.pressure_name, system.density_unit, system.speed_unit
    out = [f"# Unloading branches (density {du}, pressure {pu}, speed {vu}). The engine unloads",
           "#   P = Pc (exp(gamma s) - 1) / (exp(gamma) - 1), s = (rho - lambda) / (rho_max - "
           "lambda),",
           "#   0 below lambda; c = c(lambda) = sqrt(Pc / (rho_max - lambda)). lambda is the "
           "branch's",
           "#   zero-pressure density rho_zero, raised where c^2 would be below "
           f"{1 + LAMBDA_MARGIN:g} dPc/drho",
           "#   at rho_max (the engine's Newton for lambda needs the unloading line stiffer than "
           "the",
           "#   loading), or c below the previous branch's (c(lambda) must not decrease).",
           f"#   c(lambda) has {len(fn.c_lam)} knots: between branches, and up to "
           "RHOMAX_PLASTIC, they carry",
           "#   lambda and gamma linearly in rho_max, with one at each knot of Pc(rho) and more "
           "where",
           "#   the engine's root would not be single; "
           f"{fn.between_raised[0]} have lambda raised, by {d(fn.between_raised[1]):.3E} "
           "at most,",
           "#   for the same two reasons.",
           "#   fit error: largest and RMS |engine - branch| over the branch, and % of Pc;",
           "#   c_top: the engine's initial unloading speed c sqrt(gamma / (1 - exp(-gamma))), "
           "c_file:",
           "#   the EOS file's c(rho_max)."]
    for b in fn.branches:
        out += [f"#   rho_max {d(b.rho_max):.6E}  Pc {p(b.pressure):.6E}  rho_zero "
                f"{d(b.rho_zero):.6E}  lambda {d(b.lam):.6E}",
                f"#     c {v(b.c_secant):.6E}  gamma {b.gamma:.6f}  c_top {v(b.c_top):.4E}  "
                f"c_file {v(b.c_file):.4E}",
                f"#     fit error max {p(b.error_max):.3E} {pu} "
                f"({100 * b.error_max / b.pressure:.2f} %), rms {p(b.error_rms):.3E} {pu} "
                f"({100 * b.error_rms / b.pressure:.2f} %)"]
    for rm, why in fn.left_out:
        out.append(f"#   rho_max {d(rm):.6E} not represented: {why}")
    return out


def starter_lines(tables, fn, system, meta, run) -> list[str]:
    d, p, v = system.density, system.pressure, system.speed
    pu, du, vu = system.pressure_name, system.density_unit, system.speed_unit
    t, vel, (rho_a, rho_b, _) = piston_history(fn, system)
    edge = EDGE / system.m
    lines = ["#RADIOSS STARTER"] + comment_lines("#", EXPORTER, system, meta, tables)
    lines += [
        f"# density {du}, pressure and moduli {pu}, speed {vu}, length {system.length}, time "
        f"{system.time}",
        f"# Pc(rho): {len(fn.p_rho)} points of /table/loading (largest error "
        f"{p(fn.p_error):.3E} {pu}); its first",
        f"#   pressure, {p(fn.foot):.3E} {pu} (the loading run's start), is set to 0 so that "
        "the sand",
        "#   starts at rest (the starter takes Pc(rho0) as the initial pressure)",
        f"# Solid line beyond the compaction curve: RHO_TMD {d(fn.rho_tmd):.6E} (the solid "
        "density),",
        f"#   c_solid {v(fn.c_solid):.6E} (sqrt(K / rho_s)); they meet at RHOMAX_PLASTIC "
        f"{d(fn.rhomax_plastic):.6E}",
    ]
    if fn.extended_to is not None:
        rho_last = tables.last_simulated_density
        # the knots below rho_last are the table's, so this is the slope meet_extension took
        slope, why = extension_slope(fn.p_rho, fn.p_value, rho_last, tables.bulk_modulus)
        lines += [
            f"# Pc(rho) above the last simulated density {d(rho_last):.6E} (pores left there): "
            "straight on,",
            f"#   slope dPc/drho = ({v(np.sqrt(slope)):.4E} {vu})^2, {why},",
            f"#   to where it meets the solid line at {d(fn.extended_to):.6E}; not the EOS "
            "file's extension",
            "#   (slope c_solid^2, which never meets it)"]
    lines += _branch_lines(fn, system)
    lines += [f"# {line}" for line in fn.strength_lines]
    lines += [
        "#   PMIN = 0: no tension.",
        f"# Test: one brick of edge {edge:g} {system.length}, lateral faces fixed (uniaxial "
        "strain), the top",
        f"#   pushed by a piston to rho {d(rho_a):.6E}, pulled back to rho {d(rho_b):.6E}",
        f"#   (zero pressure) and pushed again, {PHASE / system.s:g} {system.time} each.",
        "/BEGIN", run, i10(INVERS) + i10(0),
        f20(system.kg) + f20(system.m) + f20(system.s),
        f20(system.kg) + f20(system.m) + f20(system.s),
        "/NODE",
    ]
    corners = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1),
               (0, 1, 1)]
    lines += [i10(n) + "".join(f20(c * edge) for c in xyz) for n, xyz in enumerate(corners, 1)]
    lines += ["/PART/1", "sand", "#  prop_ID    mat_ID", i10(1) + i10(1),
              "/PROP/SOLID/1", "sand brick (defaults)",
              "#   Isolid    Ismstr      Iale     Icpre  Itetra10     Inpts   Itetra4    Iframe"
              "                  Dn",
              i10(0) * 8 + f20(0.0),
              "#                 qa                  qb                   h              Lambda"
              "                  Mu",
              f20(0.0) * 5,
              "#         deltaT_min            vdef_min            vdef_max             ASP_max"
              "             COL_min",
              f20(0.0) * 5,
              "/MAT/LAW133/1", "porous-eos sand (GRANULAR)",
              "#                RHO", f20(d(fn.rho0)),
              "#                 NU                PMIN", f20(fn.nu) + f20(0.0),
              "#  fct_IDG             G-scale", i10(FN_G) + " " * 10 + f20(1.0),
              "#  fct_IDY             Y-scale", i10(FN_Y) + " " * 10 + f20(1.0),
              "/EOS/COMPACTION_TAB/1", "porous-eos compaction curve, unloading c and gamma",
              "#            RHO_TMD             C_SOLID" + " " * 54 + "I_PLAS",
              f20(d(fn.rho_tmd)) + f20(v(fn.c_solid)) + " " * 50 + i10(0),
              "#  fct_IDp             P-scale", i10(FN_P) + " " * 10 + f20(1.0),
              "#  fct_IDc             c-scale", i10(FN_C) + " " * 10 + f20(1.0),
              "#  fct_IDG             g-scale", i10(FN_GAMMA) + " " * 10 + f20(1.0)]
    lines += _funct(FN_P, f"porous-eos Pc: compaction pressure [{pu}] against density [{du}]",
                    d(fn.p_rho), p(fn.p_value), "rho", "Pc")
    lines += _funct(FN_C, f"porous-eos c: unloading speed [{vu}] against lambda [{du}]",
                    d(fn.c_lam), v(fn.c_value), "lambda", "c")
    lines += _funct(FN_GAMMA, f"porous-eos gamma: unloading shape [1] against lambda [{du}]",
                    d(fn.g_lam), fn.g_value, "lambda", "gamma")
    lines += _funct(FN_G, f"porous-eos G: ASSUMED shear modulus [{pu}] against density [{du}]",
                    d(fn.shear_rho), p(fn.shear_value), "rho", "G")
    lines += _funct(FN_Y, f"porous-eos Y: ASSUMED yield stress [{pu}] against pressure [{pu}]",
                    p(fn.yield_p), p(fn.yield_value), "P", "Y")
    lines += _funct(FN_PISTON, f"piston velocity [{system.speed_unit}] against time "
                    f"[{system.time}]", t, vel, "t", "v")
    lines += ["/BRICK/1", "#  brick_ID" + "".join(f"{'node' + str(i):>10s}" for i in range(1, 9)),
              i10(1) + "".join(i10(n) for n in range(1, 9)),
              "/GRNOD/NODE/1", "bottom", "".join(i10(n) for n in (1, 2, 3, 4)),
              "/GRNOD/NODE/2", "top (piston)", "".join(i10(n) for n in (5, 6, 7, 8)),
              "/BCS/1", "bottom: fixed", "#  Tra rot   skew_ID  grnod_ID",
              "   111 000" + i10(0) + i10(1),
              "/BCS/2", "top: lateral fixed (uniaxial strain)", "#  Tra rot   skew_ID  grnod_ID",
              "   110 000" + i10(0) + i10(2),
              "/IMPVEL/1", "piston",
              "#  fct_IDT       Dir   skew_ID   sens_ID   grnd_ID  frame_ID     icoor",
              i10(FN_PISTON) + f"{'Z':>10s}" + i10(0) + i10(0) + i10(2) + i10(0) + i10(0),
              "#            Ascalex             FscaleY              Tstart               Tstop",
              f20(1.0) + f20(1.0) + f20(0.0) + f20(0.0),
              "/TH/BRIC/1", "sand brick",
              "#      var       var       var       var",
              "".join(f"{name:<10s}" for name in ("DEF", "DENS", "VOL", "PLAS")),
              "#  elem_ID          elem_name", i10(1) + " " * 10 + "sand",
              "/TH/NODE/2", "piston node", "#      var", f"{'DEF':<10s}",
              "#  node_ID   skew_ID", i10(5) + i10(0),
              "/END"]
    return lines


def engine_lines(run, system) -> list[str]:
    tstop = 3 * PHASE / system.s
    return ["#RADIOSS ENGINE",
            f"# porous-eos OpenRadioss engine input of {run}_0000.rad; time in {system.time}",
            f"/RUN/{run}/1", "#              Tstop", f20(tstop),
            "/TFILE/0", "#             dt_his", f20(tstop / 300),
            "/ANIM/DT", "#             Tstart             Tfreq", f20(0.0) + f20(tstop / 30),
            "/ANIM/ELEM/DENS", "/ANIM/ELEM/P", "/ANIM/ELEM/EPSP", "/ANIM/VECT/VEL",
            "/PRINT/-100"]


def deck_text(lines) -> str:
    """Lines joined, comments wrapped to the 100 columns of a Radioss line."""
    out = []
    for line in lines:
        if line.startswith("#") and len(line) > 100:
            out += textwrap.wrap(line, 100, subsequent_indent="#     ", break_long_words=False)
        else:
            out.append(line.rstrip())
    return "\n".join(out) + "\n"


def write(tables, path, system, meta) -> None:
    fn = law133_functions(tables)
    check_functions(fn)
    target = Path(meta.get("out", path))
    run = run_name(target)
    path.write_text(deck_text(starter_lines(tables, fn, system, meta, run)), encoding="utf-8")
    # the engine file last, so that a refused table leaves neither
    with atomic_path(target.with_name(f"{run}_0001.rad")) as tmp:
        tmp.write_text(deck_text(engine_lines(run, system)), encoding="utf-8")


def summary(tables) -> str:
    fn = law133_functions(tables)
    return (f"{len(fn.branches)} unloading branches represented by c(lambda) and gamma(lambda)"
            f", {len(fn.left_out)} left out (see the deck's comments); engine file "
            "<run>_0001.rad beside it")


EXPORTER = register(Exporter(
    name="openradioss",
    description="OpenRadioss /MAT/LAW133 + /EOS/COMPACTION_TAB deck: <run>_0000.rad (starter, "
                "--out) and <run>_0001.rad (engine)",
    suffix="_0000.rad", unit_systems=("SI", "kg-mm-ms", "g-cm-us", "t-mm-s"), write=write,
    summary=summary))
