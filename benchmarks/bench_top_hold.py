"""The creep at rest and the top hold: the loose branches of a draft-sized RVE unloaded from the
same checkpoints with the top hold off (simulation.unloading.top_drift_tolerance 0, as before
it) and on (the default), side by side: c(rho_max) and its error (the creep's share of it),
the top hold's crossings and trend, and the unloading steps of each branch.

Then, from the middle checkpoint, the pressure at rest over many crossings after the settle:
how far the RVE creeps, and how the creep slows.

    python benchmarks/bench_top_hold.py [--preset draft] [--rho-max 1780,1830,1880]
                                        [--crossings 60]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from stamp import stamp  # the benchmarks' folder is the script's, on sys.path


def main():
    from porous_eos import simulate as sm
    from porous_eos.config import load_config
    from porous_eos.fem.state import StopWhen
    from porous_eos.fit import branch_sound_speed
    from porous_eos.meshing import mesh_packing
    from porous_eos.packing import pack
    from porous_eos.simulate.protocol import crossing_time
    from porous_eos.simulate.rve import RunContext
    from porous_eos.simulate.unloading.base import UnloadingJob
    from porous_eos.simulate.unloading.equilibrium import EQUILIBRIA
    from porous_eos.simulate.unloading.quasi_static import stop_and_settle, unload_quasi_static
    from porous_eos.simulate.workfolder import load_state

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="draft")
    ap.add_argument("--rho-max", default="1780,1830,1880")
    ap.add_argument("--crossings", type=float, default=60.0)
    args = ap.parse_args()
    peaks = [float(r) for r in args.rho_max.split(",")]
    cfg = load_config(args.preset, overrides={"simulation": {
        "rho_max": peaks, "target_density": max(peaks) + 20.0}})
    mesh = mesh_packing(pack(cfg.packing), cfg.mesh)
    print(f"{args.preset}: {cfg.packing.grains} grains, {mesh.n_tets} tets, loaded to "
          f"{max(peaks) + 20:.0f} kg/m^3; {stamp()}")
    with tempfile.TemporaryDirectory() as work:
        sm.run_protocol(mesh, cfg.replace({"simulation": {"unloading": {
            "top_drift_tolerance": 0.0}}}), work, log=lambda *_: None)
        checkpoints = sorted(Path(work).glob("rho_max_*.h5"))
        print("rho_max   settled  top hold  c +- error (creep) m/s             steps   "
              "top: crossings, trend MPa/crossing, scatter MPa")
        for k, checkpoint in enumerate(checkpoints):
            start = load_state(checkpoint)[0].step
            for tolerance in (0.0, cfg.simulation.unloading.top_drift_tolerance):
                run_cfg = cfg.replace({"simulation": {"unloading": {
                    "top_drift_tolerance": tolerance}}})
                ctx = RunContext.of(mesh, run_cfg)
                crossing = crossing_time(mesh.box_length, ctx.material)
                t0 = time.perf_counter()
                branch = unload_quasi_static(ctx, UnloadingJob(peaks[k], checkpoint))
                seconds = time.perf_counter() - t0
                s = branch_sound_speed(branch, cfg.fit.sound_speed_drop_fraction,
                                       cfg.fit.sound_speed_min_points)
                a = branch.attrs
                top = (f"{a['top_crossings']:5.1f}, "
                       f"{a['top_drift_rate_Pa_s'] * crossing / 1e6:+.4f}, "
                       f"{a['top_scatter_Pa'] / 1e6:.4f}" if tolerance > 0 else "")
                print(f"{branch.rho_max:7.1f} {a['settled_pressure'] / a['loading_pressure']:7.0%}"
                      f"  {'on ' if tolerance > 0 else 'off'}     {s.c:6.0f} +- {s.error:6.0f} "
                      f"({s.creep:5.0f})  {a['steps'] - start:7d} {seconds:5.1f} s  {top}")
        # the creep itself, from the middle peak
        k = len(checkpoints) // 2
        ctx = RunContext.of(mesh, cfg)
        unloading = cfg.simulation.unloading
        crossing = crossing_time(mesh.box_length, ctx.material)
        settle = EQUILIBRIA[unloading.equilibrium](unloading, cfg.fem)
        solver, p_loading, _, held = stop_and_settle(ctx, checkpoints[k], settle, crossing,
                                                     peaks[k])
        p0 = solver.pressure()
        print(f"\nat rest at {solver.density():.1f} kg/m^3 (loading P {p_loading / 1e6:.3f} MPa),"
              f" settled after {held:g} crossings to {p0 / 1e6:.4f} MPa; then, walls at rest:")
        done = 0.0
        while done < args.crossings:
            solver.run(StopWhen(end_time=solver.state.time + 5 * crossing))
            done += 5
            p = solver.pressure()
            print(f"  +{done:4.0f} crossings  P {p / 1e6:.4f} MPa  ({(p - p0) / p0:+.1%})")


if __name__ == "__main__":
    main()
