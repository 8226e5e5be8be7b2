"""Figures of an EOS file (PNG, matplotlib Agg). Values are SI inside; the axes show MPa, kg/m^3,
m/s, µs and kJ (conversions happen only here, at the edge).

- ``loading_unloading.png``: the loading curve with the family of unloading curves (paper Fig. 7)
- ``sound_speed.png``: c against rho_max (paper Fig. 8)
- ``energy_balance.png``: the energies of the loading run against time, and the balance error
- ``strength.png`` (a file built with ``--strength``): the triaxial tests' stress paths and the
  envelope Y(P); the shear modulus G(ρ) by both methods, beside the exporters' assumptions
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .branches import EXTERNAL_WORK  # noqa: E402
from .io import atomic_path  # noqa: E402

MPA = 1e6


def save_png(fig, path, dpi: int = 130) -> Path:
    """Write the figure as PNG atomically (never a half-written file) and close it."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return path


def finish_figure(fig, ax, xlabel: str, ylabel: str, title: str, path, *,
                  legend_size: int = 8, legend_loc: str = "best", dpi: int = 130) -> Path:
    """Labels (with units), title, legend and grid of a one-axes figure; then save_png."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=legend_size, loc=legend_loc)
    ax.grid(alpha=0.3)
    return save_png(fig, path, dpi)


def plot_loading_unloading(eos, path) -> Path:
    """Loading data and fit, every simulated unloading branch and the fitted surface's curve
    from the same rho_max, and the 10-point table (paper Fig. 7)."""
    t, br = eos.tables, eos.branches
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot(br.loading.density, br.loading.pressure / MPA, ".", ms=2, color="0.6",
            label="loading (simulated)")
    ax.plot(t.loading_density, t.loading_pressure / MPA, "-", color="k", lw=1.5,
            label="loading fit (monotone)")
    colors = plt.cm.viridis(np.linspace(0.1, 0.9, max(len(br.unloading), 1)))
    for h, col in zip(br.unloading, colors):
        ax.plot(h.density, h.pressure / MPA, ".", ms=2, color=col)
        rho = np.linspace(t.initial_density, h.rho_max, 200)
        ax.plot(rho, t.unloading_pressure(rho, h.rho_max) / MPA, "-", color=col, lw=1,
                label=f"unloading from {h.rho_max:.0f} kg/m$^3$")
    ax.plot(t.loading_knot_density, t.loading_knot_pressure / MPA, "s", mfc="none", color="r",
            label=f"{len(t.loading_knot_density)}-point table")
    ax.axvline(t.solid_density, color="0.5", ls=":", lw=1)
    top = max(float(np.max(br.loading.pressure)), float(t.loading_pressure_at(
        t.last_simulated_density))) / MPA
    ax.set_ylim(0, 1.1 * top)
    ax.set_xlim(t.initial_density - 20, t.last_simulated_density + 40)
    return finish_figure(fig, ax, "density ρ (kg/m$^3$)", "pressure P (MPa)",
                         "Loading and unloading branches (cf. paper Fig. 7)", path,
                         legend_size=7, legend_loc="upper left")


def plot_sound_speed(eos, path) -> Path:
    """c(rho_max): per-branch fits with error bars, the monotone c and the table (Fig. 8)."""
    t = eos.tables
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.errorbar(t.sound_speed_rho_max, t.sound_speed_c_raw, yerr=t.sound_speed_c_error, fmt="o",
                ms=4, capsize=3, color="C0", label="c = √(dP/dρ) at unloading start")
    ax.plot(t.c_curve_density, t.c_curve_c, "-", color="k", lw=1.2,
            label="monotone c(ρ), extended to the solid")
    ax.plot(t.c_knot_density, t.c_knot_c, "s", mfc="none", color="r",
            label=f"{len(t.c_knot_density)}-point table")
    ax.axhline(t.solid_sound_speed, color="0.5", ls=":", lw=1,
               label=f"solid c$_s$ = √(K/ρ$_s$) = {t.solid_sound_speed:.0f} m/s")
    return finish_figure(fig, ax, "peak density ρ$_{max}$ (kg/m$^3$)",
                         "bulk sound speed c (m/s)",
                         "Sound speed at the start of unloading (cf. paper Fig. 8)", path,
                         legend_loc="upper left")


def plot_energy_balance(eos, path) -> Path:
    """Energies of the loading run against time; the wall work against the sum of the rest."""
    h = eos.branches.loading
    fig, ax = plt.subplots(figsize=(7, 5))
    time_us = h.time * 1e6
    if h.energies:
        for name, e in h.energies.items():
            ax.plot(time_us, e / 1e3, lw=1.5 if name == EXTERNAL_WORK else 1,
                    ls="-" if name == EXTERNAL_WORK else "--", label=name)
        inside = [v for k, v in h.energies.items() if k != EXTERNAL_WORK]
        if inside and EXTERNAL_WORK in h.energies:
            ax.plot(time_us, sum(inside) / 1e3, ":", color="k", lw=1.5,
                    label="sum of all but external work")
        err = h.energy_balance_error()
        ax.set_title(f"Energy balance of the loading run (largest error {err:.2%})"
                     if np.isfinite(err) else "Energies of the loading run")
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no energies recorded", ha="center", va="center",
                transform=ax.transAxes)
        ax.set_title("Energy balance of the loading run")
    ax.set_xlabel("time t (µs)")
    ax.set_ylabel("energy (kJ)")
    ax.grid(alpha=0.3)
    return save_png(fig, path)


def plot_strength(eos, path) -> Path:
    """Y(P): each triaxial test's stress path (p, q), its failure state and the envelope, with
    the cone the exporters assume without tests; G(ρ): (M − λ)/2 with its error, 3 (M − K)/4,
    and the assumed G (Poisson's ratio on ρ c²)."""
    from .exporters._strength import (FRICTION_ANGLE_DEG, POISSON_RATIO,
                                      assumed_shear_modulus, von_mises_yield_slope)
    t, tests = eos.tables, eos.branches.triaxial
    st = t.strength
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5))
    colors = plt.cm.viridis(np.linspace(0.1, 0.9, max(len(tests), 1)))
    for test, col in zip(tests, colors):
        ax.plot(test.mean_stress / MPA, test.deviator / MPA, "-", color=col, lw=1,
                label=f"test at {test.density:.0f} kg/m$^3$, σ$_3$ {test.confinement / MPA:.3g} "
                      "MPa")
        ax.plot(test.failure_pressure / MPA, test.failure_deviator / MPA,
                "o" if test.peaked else "s", color=col, mfc="none" if not test.peaked else col)
    secant = ", ".join(f"{a:.0f}°" for a in st.test_friction_angle)
    ax.plot(st.pressure / MPA, st.yield_stress / MPA, "-", color="k", lw=1.5,
            label=f"Y(P) envelope; secant friction angles {secant}, one cone "
                  f"{st.friction_angle_deg:.1f}°")
    p_top = float(st.pressure.max()) * 1.1
    ax.plot([0, p_top / MPA], [0, von_mises_yield_slope() * p_top / MPA], ":", color="0.5",
            label=f"assumed without tests: {FRICTION_ANGLE_DEG:g}° cone")
    ax.set_xlim(0, p_top / MPA)
    ax.set_ylim(0, 1.15 * max(float(st.yield_stress.max()),
                              max(float(np.max(x.deviator)) for x in tests)) / MPA)
    ax.set_xlabel("mean stress p (MPa)")
    ax.set_ylabel("deviator q = σ$_1$ − σ$_3$ (MPa)")
    ax.set_title("Triaxial tests: ● peak, □ at the axial strain limit")
    # below the axes: inside, the tests' legend would hide the envelope
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    ax.grid(alpha=0.3)
    bx.errorbar(st.shear_density, st.shear_modulus / 1e9, yerr=st.shear_modulus_error / 1e9,
                fmt="o", capsize=3, color="C0", label="G = (M − λ)/2, elastic cycles")
    bx.plot(st.shear_density, st.shear_modulus_from_m_k / 1e9, "s", mfc="none", color="C1",
            label="G = 3 (M − K)/4, K of the isotropic unloading")
    rho = np.asarray(t.c_curve_density)
    bx.plot(rho, assumed_shear_modulus(rho * np.asarray(t.c_curve_c) ** 2) / 1e9, ":",
            color="0.5", label=f"assumed without tests: ν = {POISSON_RATIO:g} on ρc²")
    bx.set_xlim(t.initial_density - 20, t.last_simulated_density + 40)
    bx.set_ylim(0, 1.2 * max(float(np.max(st.shear_modulus + st.shear_modulus_error)),
                             float(np.max(st.shear_modulus_from_m_k))) / 1e9)
    bx.set_xlabel("density ρ (kg/m$^3$)")
    bx.set_ylabel("shear modulus G (GPa)")
    bx.set_title("Shear modulus at rest")
    bx.legend(fontsize=7, loc="upper left")
    bx.grid(alpha=0.3)
    return save_png(fig, path)


def plot_eos_file(eos, out_dir) -> list[Path]:
    """The figures of an EOS file (path or :class:`~porous_eos.table.EosFile`): three, and
    strength.png when it holds triaxial tests."""
    from .table import EosFile, read_eos_file
    if not isinstance(eos, EosFile):
        eos = read_eos_file(eos)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [plot_loading_unloading(eos, out / "loading_unloading.png"),
             plot_sound_speed(eos, out / "sound_speed.png"),
             plot_energy_balance(eos, out / "energy_balance.png")]
    if eos.tables.strength is not None and eos.branches.triaxial:
        paths.append(plot_strength(eos, out / "strength.png"))
    return paths
