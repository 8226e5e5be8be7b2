"""Benchmark of stage 2: the paper's 80 grains meshed at n = 40, cold and with the cache warm.

    python benchmarks/bench_mesh.py [--grains 80] [--elements-per-box 40] [--processes 2]
                                    [--surface-size-factor F]

Prints wall time (cold, and with the cache warm), bodies, elements, nodes, smallest element
height, volume error and the quality report. The packing is porous_eos.packing.pack with the
``paper`` preset's packing section (80 equal grains, jammed); a random sequential addition at
phi = 0.35 stands in when the packing stage is unavailable (said in the output). The cache goes
to a temporary folder, so "cold" is really cold. Aim (issue 3): under 2 minutes cold on the
2-core machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import sys
import tempfile
import time

import numpy as np

from porous_eos.config import load_config
from porous_eos.meshing import mesh_packing, quality_summary
from porous_eos.packing.model import Packing


def random_sequential_packing(n: int, fraction: float, seed: int, box: float) -> Packing:
    rng = np.random.default_rng(seed)
    radius = (fraction * box ** 3 / (n * 4.0 / 3.0 * np.pi)) ** (1.0 / 3.0)
    centers = np.zeros((0, 3))
    while len(centers) < n:
        p = rng.uniform(0.0, box, 3)
        d = centers - p
        d -= box * np.round(d / box)
        if np.all(np.einsum("ij,ij->i", d, d) >= (2 * radius) ** 2):
            centers = np.vstack([centers, p])
    return Packing(centers, np.full(n, radius), box, seed=seed,
                   settings={"source": "random sequential addition (benchmark stand-in)"})


def make_packing(grains: int):
    cfg = load_config("paper", overrides={"packing": {"grains": grains}})
    try:
        from porous_eos.packing import pack
        t0 = time.perf_counter()
        packing = pack(cfg.packing)
        return packing, f"porous_eos.packing.pack (paper preset), {time.perf_counter() - t0:.1f} s"
    except (ImportError, NotImplementedError) as exc:
        box = 5.0 * cfg.packing.grading.d50 * (grains / 80) ** (1 / 3)
        return (random_sequential_packing(grains, 0.35, 1, box),
                f"random sequential addition at phi 0.35 (pack unavailable: {exc})")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grains", type=int, default=80)
    ap.add_argument("--elements-per-box", type=int, default=40)
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--surface-size-factor", type=float, default=None)
    args = ap.parse_args(argv)

    packing, source = make_packing(args.grains)
    mesh_cfg = load_config("paper").mesh
    changes = {"elements_per_box": args.elements_per_box, "processes": args.processes,
               "cache": True}
    if args.surface_size_factor is not None:
        changes["surface_size_factor"] = args.surface_size_factor
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{sys.version.split()[0]} (timings are noisy on a shared machine)")
    print(f"packing: {packing.n} grains, phi {packing.packing_fraction:.4f}, box "
          f"{packing.box_length * 1e3:.4g} mm, r/L {packing.radii.min() / packing.box_length:.4f}"
          f" ({source})")
    with tempfile.TemporaryDirectory() as cache_dir:
        cfg = dataclasses.replace(mesh_cfg, cache_dir=cache_dir, **changes)
        print(f"mesh settings: n = {cfg.elements_per_box}, surface_size_factor "
              f"{cfg.surface_size_factor}, sliver_fraction {cfg.sliver_fraction}, "
              f"{cfg.processes} processes")
        t0 = time.perf_counter()
        mesh = mesh_packing(packing, cfg)
        cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        warm_mesh = mesh_packing(packing, cfg)
        warm = time.perf_counter() - t0
    assert warm_mesh.n_tets == mesh.n_tets
    q = mesh.quality
    print(f"wall time cold:        {cold:8.2f} s   (aim < 120 s)")
    print(f"wall time cache warm:  {warm:8.2f} s")
    print(f"bodies:                {q['bodies']:8d}   ({q['spheres']} grains)")
    print(f"elements:              {q['elements']:8d}")
    print(f"nodes:                 {q['nodes']:8d}")
    print(f"surface triangles:     {q['surface_triangles']:8d}")
    print(f"smallest elem. height: {q['smallest_element_height']:.4g} m "
          f"({q['smallest_element_height'] / q['element_size']:.3f} h, h = "
          f"{q['element_size']:.4g} m)")
    print(f"volume error:          {q['solid_volume_error']:+.3%} of the packing's solid volume"
          f" ({q['total_volume_error']:+.3%} of the kept pieces)")
    print(f"quality: {quality_summary(q)}")


if __name__ == "__main__":
    main()
