"""The RVE's static tangent at rest against the stairs: c(rho_max) both ways on the same settled
states, the tangent's cost, and what a branch costs when c comes from the tangent and the fine
stairs are left out (fit.sound_speed_source tangent, stair_drops [0.35], no top hold).

The draft RVE is loaded once (default protocol) and each branch unloaded from the same
checkpoint both ways, alternated; then the loose peaks (where the stairs' c is undetermined)
with the default protocol.

    python benchmarks/bench_tangent.py [--preset draft] [--loose 1780,1830,1880]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from stamp import stamp  # the benchmarks' folder is the script's, on sys.path

#: seconds of each static-tangent solve, in order (recorded around quasi_static's call: a
#: branch keeps no timing, so that a resumed build's file is the uninterrupted one's)
SOLVES: list = []


def _timed_tangents():
    from porous_eos.simulate.unloading import quasi_static

    untimed = quasi_static.wall_tangent

    def timed(solver, strains=None):
        tangent = untimed(solver, strains)
        SOLVES.append(tangent.seconds)
        return tangent
    quasi_static.wall_tangent = timed


TANGENT_MODE = {"simulation": {"unloading": {"stair_drops": [0.35], "top_drift_tolerance": 0.0}},
                "fit": {"sound_speed_source": "tangent"}}


def branches_from_checkpoints(mesh, work, peaks, modes):
    """For each checkpoint, each (name, config) of ``modes`` in turn: (name, branch, seconds,
    steps, seconds of its tangent solve)."""
    from porous_eos.simulate.rve import RunContext
    from porous_eos.simulate.unloading.base import UnloadingJob
    from porous_eos.simulate.unloading.quasi_static import unload_quasi_static
    from porous_eos.simulate.workfolder import load_state

    out = []
    for k, checkpoint in enumerate(sorted(Path(work).glob("rho_max_*.h5"))):
        start = load_state(checkpoint)[0].step
        for name, run_cfg in modes:
            t0 = time.perf_counter()
            branch = unload_quasi_static(RunContext.of(mesh, run_cfg),
                                         UnloadingJob(peaks[k], checkpoint))
            out.append((name, branch, time.perf_counter() - t0, branch.attrs["steps"] - start,
                        SOLVES[-1]))
    return out


def report(rows, cfg):
    from porous_eos.errors import UserError
    from porous_eos.fit import branch_sound_speed, tangent_sound_speed

    print(" protocol  rho_max  at rest  stairs c +- error   tangent c (+- left out)  "
          "tangent-stairs  solve   CG it  springs   steps   branch s")
    for name, branch, seconds, steps, solve in rows:
        a = branch.attrs
        try:
            s = branch_sound_speed(branch, cfg.fit.sound_speed_drop_fraction,
                                   cfg.fit.sound_speed_min_points)
            stairs = f"{s.c:6.0f} +- {s.error:5.0f}"
        except UserError:
            s, stairs = None, "     (none)     "
        c_t = a["top_tangent_sound_speed_m_s"]
        try:
            t = tangent_sound_speed(branch)
            tangent = f"{t.c:6.0f} +- {t.error:4.0f}     "
        except UserError as exc:
            why = "mechanism" if "elastic stiffness" in str(exc) else "unconverged"
            tangent = f"{c_t:6.0f} ({why})"
        deviation = f"{(c_t - s.c) / s.error:+5.1f} sigma" if s is not None and name == \
            "stairs" else "           "
        print(f" {name:8s} {branch.rho_max:7.1f}  {a['settled_pressure'] / a['loading_pressure']:6.0%}"
              f"  {stairs}   {tangent}  {deviation}  {solve:5.1f} s "
              f"{max(a['top_tangent_iterations']):5d} {a['top_tangent_springs']:7d} "
              f"{steps:7d} {seconds:8.1f}")


def main():
    from porous_eos import simulate as sm
    from porous_eos.config import load_config
    from porous_eos.meshing import mesh_packing
    from porous_eos.packing import pack

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="draft")
    ap.add_argument("--loose", default="1780,1830,1880")
    args = ap.parse_args()
    _timed_tangents()
    cfg = load_config(args.preset)
    mesh = mesh_packing(pack(cfg.packing), cfg.mesh)
    print(f"{args.preset}: {cfg.packing.grains} grains, {mesh.n_tets} tets; {stamp()}")
    with tempfile.TemporaryDirectory() as work:
        t0 = time.perf_counter()
        sm.run_protocol(mesh, cfg, work, log=lambda *_: None)
        print(f"default build's simulation: {time.perf_counter() - t0:.1f} s")
        peaks = sm.peak_densities(cfg.simulation, sm.RunContext.of(mesh, cfg).initial_density)
        rows = branches_from_checkpoints(mesh, work, peaks,
                                         [("stairs", cfg), ("tangent", cfg.replace(TANGENT_MODE))])
    report(rows, cfg)
    for name in ("stairs", "tangent"):
        mine = [r for r in rows if r[0] == name]
        print(f"{name}: unloading steps {sum(r[3] for r in mine)}, "
              f"{sum(r[2] for r in mine):.1f} s (tangent solves "
              f"{sum(r[4] for r in mine):.1f} s)")
    loose = [float(r) for r in args.loose.split(",")]
    loose_cfg = cfg.replace({"simulation": {"rho_max": loose,
                                            "target_density": max(loose) + 20.0}})
    print(f"\nloose peaks {args.loose} kg/m^3 (default protocol); {stamp()}")
    with tempfile.TemporaryDirectory() as work:
        sm.run_protocol(mesh, loose_cfg, work, log=lambda *_: None)
        rows = branches_from_checkpoints(mesh, work, loose, [("stairs", loose_cfg)])
    report(rows, loose_cfg)
    print(f"done; {stamp()}")


if __name__ == "__main__":
    main()
