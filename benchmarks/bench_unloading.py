"""Unloading: quasi-static stairs against the paper's continuous wall reversal, from the same
checkpoint of a draft-sized RVE. Prints, for each method, the solver steps and wall time of the
branch and its sound speed c = sqrt(dP/drho) at the top, beside SJOBO's at the same density
relative to the solid (validation/data). The quasi-static branch also gives the pressure the
RVE settles to at rho_max against the loading run's.

    python benchmarks/bench_unloading.py [--preset draft] [--rho-max 2250] [--grains 20]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def main():
    from porous_eos import simulate as sm
    from porous_eos.config import load_config
    from porous_eos.fem.material import Material
    from porous_eos.fit import branch_sound_speed
    from porous_eos.meshing import mesh_packing
    from porous_eos.packing import pack
    from validation.sjobo import load_sjobo

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="draft")
    ap.add_argument("--grains", type=int, default=None)
    ap.add_argument("--rho-max", type=float, default=2250.0)
    args = ap.parse_args()
    over = {"simulation": {"rho_max": [args.rho_max], "target_density": args.rho_max}}
    if args.grains:
        over["packing"] = {"grains": args.grains}
    cfg = load_config(args.preset, overrides=over)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    packing = pack(cfg.packing)
    mesh = mesh_packing(packing, cfg.mesh)
    material = Material.from_config(cfg.material)
    sjobo = load_sjobo()
    with tempfile.TemporaryDirectory() as work:
        t0 = time.perf_counter()
        branches = sm.run_protocol(mesh, cfg, work, log=lambda *_: None)
        loading_s = time.perf_counter() - t0
        steps_loading = branches.loading.attrs["steps"]
        print(f"{args.preset}: {packing.n} grains, {mesh.n_tets} tets; loading to "
              f"{args.rho_max:g} kg/m^3: {steps_loading} steps, {loading_s:.1f} s "
              f"(with the quasi-static unloading)")
        checkpoint = Path(work) / "rho_max_0.h5"
        initial = branches.loading.density[0]
        lo, hi = sm._solid_wall_box(mesh)
        for method in ("quasi_static", "continuous"):
            c_cfg = cfg.replace({"simulation": {"unloading_method": method}})
            t0 = time.perf_counter()
            branch = sm._unload(mesh, c_cfg, material, checkpoint, args.rho_max, initial, lo,
                                hi)
            seconds = time.perf_counter() - t0
            steps = branch.attrs["steps"] - steps_loading
            try:
                c = branch_sound_speed(branch, cfg.fit.sound_speed_drop_fraction,
                                       cfg.fit.sound_speed_min_points).c
            except Exception as exc:          # the continuous branch may have no slope
                c, why = float("nan"), f" ({exc})"
            else:
                why = ""
            rel = branch.rho_max * sjobo.solid_density / material.density
            c_sjobo = float(np.interp(rel, sjobo.sound_speed.density, sjobo.sound_speed.value))
            extra = ""
            if method == "quasi_static":
                a = branch.attrs
                extra = (f"; settled P {a['settled_pressure'] / 1e6:.2f} MPa against the "
                         f"loading's {a['loading_pressure'] / 1e6:.2f} MPa, {a['stairs']} "
                         f"stairs, {a['unsettled_holds']} unsettled holds")
            print(f"  {method:12s}: rho_max {branch.rho_max:.1f} kg/m^3, {steps} steps, "
                  f"{seconds:.1f} s, c {c:.0f} m/s (SJOBO {c_sjobo:.0f} m/s, "
                  f"{c / c_sjobo - 1:+.1%}){why}{extra}")


if __name__ == "__main__":
    main()
