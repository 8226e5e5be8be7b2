#!/usr/bin/env python3
"""Compare EOS files of one RVE built with different settings (e.g. the grain friction):
the loading curves, the fraction of the loading pressure each ρmax keeps at rest, and c(ρmax)
with its fit error, beside the static tangent's c where the branch has one. Writes compare.png
and compare.json (every number with its unit) in OUT.

    python validation/compare_builds.py mu0.h5 mu0.2.h5 mu0.5.h5 \\
        --labels "μ = 0,μ = 0.2,μ = 0.5" --out validation/results/friction
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

# the checkout's porous_eos, also when another version is installed
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from porous_eos.errors import UserError  # noqa: E402
from porous_eos.fit import kept_tangent_c  # noqa: E402
from porous_eos.io import atomic_path  # noqa: E402
from porous_eos.table import read_eos_file  # noqa: E402

#: densities the JSON reports the loading pressure at (kg/m^3): SJOBO's measured points
REPORT_DENSITIES = (1739.5, 1873.8, 1997.0, 2143.8, 2250.0, 2500.0)


def summary(path: Path, densities=REPORT_DENSITIES) -> dict:
    """The figures of one EOS file (SI), the loading pressure at ``densities`` (kg/m^3)."""
    eos = read_eos_file(path)
    t = eos.tables
    rows = []
    for branch in eos.branches.unloading:
        rho_max = float(branch.rho_max)
        loading = float(np.interp(rho_max, t.loading_density, t.loading_pressure))
        settled = branch.attrs.get("settled_pressure")
        rows.append({"rho_max": rho_max,
                     "loading_pressure": loading,
                     "settled_pressure": None if settled is None else float(settled),
                     "kept_at_rest": None if settled is None else float(settled) / loading,
                     "c_tangent": kept_tangent_c(branch),
                     # the compressed solid's bulk sound speed, what c tends to beyond closure
                     "c_solid": float(np.sqrt(t.bulk_modulus / rho_max))})
    c = {float(r): (float(v), float(e)) for r, v, e in
         zip(t.sound_speed_rho_max, t.sound_speed_c, t.sound_speed_c_error)}
    for row in rows:
        # c(rho_max) is listed at the density the branch reached (near its rho_max)
        near = min(c, key=lambda r: abs(r - row["rho_max"])) if c else None
        ok = near is not None and abs(near - row["rho_max"]) < 0.02 * row["rho_max"]
        row["c"], row["c_error"] = c[near] if ok else (None, None)
    return {"file": path.name, "initial_density": float(t.initial_density),
            "loading": {f"{r:g}": float(np.interp(r, t.loading_density, t.loading_pressure))
                        for r in densities},
            "branches": rows,
            "curve": (np.asarray(t.loading_density), np.asarray(t.loading_pressure))}


def write_figure(results, labels, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    for res, label in zip(results, labels):
        d, p = res["curve"]
        top = max(b["rho_max"] for b in res["branches"]) if res["branches"] else d[-1]
        keep = d <= top
        axes[0].semilogy(d[keep], p[keep] / 1e6, label=label)
        rho = [b["rho_max"] for b in res["branches"] if b["kept_at_rest"] is not None]
        kept = [100 * b["kept_at_rest"] for b in res["branches"] if b["kept_at_rest"] is not None]
        axes[1].plot(rho, kept, "o-", label=label)
        cs = [b for b in res["branches"] if b["c"] is not None]
        line = axes[2].errorbar([b["rho_max"] for b in cs], [b["c"] for b in cs],
                                yerr=[b["c_error"] for b in cs], fmt="o-", capsize=3,
                                label=label)
        ts = [b for b in res["branches"] if b["c_tangent"] is not None]
        if ts:
            axes[2].plot([b["rho_max"] for b in ts], [b["c_tangent"] for b in ts], "s--",
                         mfc="none", color=line[0].get_color(), label=f"{label}, static tangent")
    axes[0].set(xlabel="density ρ (kg/m³)", ylabel="loading pressure P (MPa)",
                title="loading curve (fitted table)")
    axes[1].set(xlabel="ρmax (kg/m³)", ylabel="pressure kept at rest (%)",
                title="settled pressure / loading pressure at ρmax")
    axes[1].axhline(80, color="grey", lw=0.8, ls=":")
    # an error bar of a branch with no elastic c (thousands of m/s) would hide the rest
    values = [v for res in results for b in res["branches"]
              for v in (b["c"], b["c_tangent"]) if v is not None]
    if values:
        axes[2].set_ylim(0.0, 1.15 * max(values))
    axes[2].set(xlabel="ρmax (kg/m³)", ylabel="c(ρmax) (m/s)",
                title="c(ρmax): stairs' fit (error bars), static tangent (open)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    with atomic_path(out / "compare.png") as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("eos_files", nargs="+")
    parser.add_argument("--labels", help="comma-separated, one per file (default: file names)")
    parser.add_argument("--out", required=True, help="report folder")
    parser.add_argument("--densities", default=",".join(f"{r:g}" for r in REPORT_DENSITIES),
                        help="comma-separated densities (kg/m^3) the loading pressure is "
                             "reported at (default: SJOBO's measured points and 2500)")
    args = parser.parse_args(argv)
    try:
        densities = tuple(float(r) for r in args.densities.split(","))
    except ValueError:
        print(f"Error: --densities: {args.densities!r} must be comma-separated numbers (kg/m^3)",
              file=sys.stderr)
        return 2
    labels = args.labels.split(",") if args.labels else [Path(f).stem for f in args.eos_files]
    if len(labels) != len(args.eos_files):
        print(f"Error: --labels: {len(labels)} labels for {len(args.eos_files)} files",
              file=sys.stderr)
        return 2
    try:
        results = [summary(Path(f), densities) for f in args.eos_files]
    except UserError as exc:
        print(f"Error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_figure(results, labels, out)
    report = {"units": {"density": "kg/m^3", "pressure": "Pa", "c": "m/s", "c_tangent": "m/s",
                        "c_solid": "m/s", "kept_at_rest": "1"},
              "cases": {label: {k: v for k, v in res.items() if k != "curve"}
                        for label, res in zip(labels, results)}}
    with atomic_path(out / "compare.json") as tmp:
        tmp.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    for label, res in zip(labels, results):
        kept = ", ".join(f"{b['rho_max']:.0f}: {100 * b['kept_at_rest']:.0f} %"
                         for b in res["branches"] if b["kept_at_rest"] is not None)
        print(f"{label}: kept at rest {kept}")
    print(f"-> {out / 'compare.png'}, {out / 'compare.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
