"""Is the triaxial test quasi-static? The same tests at two axial strain rates (issue 19, item 2).

Builds the preset's loading once (the work folder of ``porous-eos build --keep-work``, or one
given with --work), then runs the triaxial test (porous_eos/simulate/triaxial.py) from each
peak state at each rate and prints the failure state, G and the servo error, with each rate
against the next lower one. The build's own tests run at ``simulation.strength.
axial_strain_rate``; this shows what halving it changes.

    python validation/strength_rate_check.py [--preset draft] [--rates 2000,1000]
        [--work OUT.h5.work] [--max-axial-strain 0.15]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
from stamp import stamp  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="draft")
    ap.add_argument("--rates", default="2000,1000", help="axial strain rates, 1/s")
    ap.add_argument("--work", default=None, help="a build's work folder (OUT.h5.work)")
    ap.add_argument("--max-axial-strain", type=float, default=None)
    args = ap.parse_args()

    from porous_eos.config import load_config
    from porous_eos.meshing import mesh_packing
    from porous_eos.packing.model import Packing
    from porous_eos.pipeline import build
    from porous_eos.simulate.protocol import peak_densities
    from porous_eos.simulate.rve import RunContext
    from porous_eos.simulate.triaxial import triaxial_test

    print(f"# strength_rate_check, preset {args.preset}, {stamp()}")
    cfg = load_config(args.preset)
    work = Path(args.work) if args.work else None
    if work is None:
        out = Path(tempfile.mkdtemp(prefix="strength-rate-")) / "eos.h5"
        build(cfg, out, keep_work=True, log=lambda *_: None)
        work = out.with_name(out.name + ".work")
    packing = Packing.load(work / "packing.h5")
    mesh = mesh_packing(packing, cfg.mesh)
    ctx0 = RunContext.of(mesh, cfg)
    peaks = peak_densities(cfg.simulation, ctx0.initial_density)
    rates = [float(r) for r in args.rates.split(",")]
    results = {}
    for rate in rates:
        overrides = {"axial_strain_rate": rate}
        if args.max_axial_strain:
            overrides["max_axial_strain"] = args.max_axial_strain
        ctx = RunContext.of(mesh, cfg.replace({"simulation": {"strength": overrides}}))
        for k, rho_max in enumerate(peaks):
            t0 = time.perf_counter()
            test = triaxial_test(ctx, rho_max, work / "simulation" / f"rho_max_{k}.h5")
            results[rate, k] = test
            print(f"rate {rate:g} 1/s, ρ {test.density:.1f} kg/m^3: q_f "
                  f"{test.failure_deviator / 1e6:.3f} MPa at p {test.failure_pressure / 1e6:.3f} "
                  f"MPa ({'peak' if test.peaked else 'axial strain limit'}), G "
                  f"{test.shear_modulus / 1e9:.3f} ± {test.probe['G_error'] / 1e9:.3f} GPa, "
                  f"servo error at failure {100 * test.attrs['servo_error_at_failure']:.2f} %, "
                  f"{test.attrs['steps']} steps, {time.perf_counter() - t0:.0f} s")
    for fast, slow in zip(rates, rates[1:]):
        for k in range(len(peaks)):
            a, b = results[fast, k], results[slow, k]
            print(f"{fast:g} against {slow:g} 1/s at ρ {a.density:.1f} kg/m^3: q_f "
                  f"{100 * (a.failure_deviator / b.failure_deviator - 1):+.2f} %, p_f "
                  f"{100 * (a.failure_pressure / b.failure_pressure - 1):+.2f} %")
    print(f"# {os.getloadavg()[0]:.2f} load at the end")


if __name__ == "__main__":
    main()
