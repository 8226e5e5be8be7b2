"""Cost of the edge-to-edge contact pass (porous_eos/fem/contact/edges.py) on an RVE loading.

The standard packing (80 grains) with the unstabilized nodal-pressure tet and mu = 0.2
(validation/results/loading_mesh/np0_mu0.2.yaml), loaded to 2250 kg/m^3 at h = L/16, with the
edge pass off and on in the same run: wall time, steps, the time in the contact (all of it, and
its edge-pair builds and evaluations), the edge pairs and the crossed ones, the pressure reached
and the energy balance. The ratio is the figure to read (the machine is shared).

    python benchmarks/bench_edge_contact.py                      # ~1 min on 2 cores
    python benchmarks/bench_edge_contact.py --elements-per-box 24 --target 2300
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from bench_rve import time_calls
from stamp import stamp
from porous_eos import simulate as sm
from porous_eos.config import load_config
from porous_eos.fem.contact import grain_contact
from porous_eos.fem.state import StopWhen
from porous_eos.meshing import mesh_packing
from porous_eos.packing import pack

CONFIG = Path(__file__).resolve().parents[1] / "validation/results/loading_mesh/np0_mu0.2.yaml"


def loading(elements_per_box: int, target: float, edges: bool) -> dict:
    cfg = load_config("standard", user_file=CONFIG, overrides={
        "mesh": {"elements_per_box": elements_per_box, "processes": 1},
        "contact": {"edge_to_edge": edges}})
    mesh = mesh_packing(pack(cfg.packing), cfg.mesh)
    solver = sm.RunContext.of(mesh, cfg).new_solver(
        sm.loading_programme(cfg.simulation, mesh.box_length),
        damping=cfg.simulation.loading_damping)
    contact = sm.rve.contact_term(solver)
    spent = {}
    time_calls(contact, "add_forces", spent, "contact")
    for name in ("build_edge_pairs", "evaluate_edge_pairs"):
        time_calls(grain_contact, name, spent, name)
    start = time.perf_counter()
    solver.run(StopWhen(density_at_least=target))
    wall = time.perf_counter() - start
    pairs = len(contact.edge_pairs.pairs) if edges else 0
    return dict(wall=wall, steps=solver.state.step, tets=len(mesh.tets),
                pressure=solver.pressure(), density=solver.density(),
                balance=solver.history.last_row()["balance_error"], pairs=pairs,
                crossed=contact.edge_records, records=contact.records,
                rebuilds=contact.rebuilds, **spent)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements-per-box", type=int, default=16)
    ap.add_argument("--target", type=float, default=2250.0, help="kg/m^3")
    args = ap.parse_args()
    print(stamp())
    # numba compiles each kernel on its first call: a short run first, so that neither timed
    # run pays for it
    loading(13, 1700.0, True)
    runs = {edges: loading(args.elements_per_box, args.target, edges) for edges in (False, True)}
    print(f"\nstandard packing, nodal-pressure tet, L/{args.elements_per_box}, loaded to "
          f"{args.target:.0f} kg/m^3 ({runs[False]['tets']} tets)\n")
    print("| edge pass | wall (s) | steps | contact (s) | edge builds (s) | edge evaluations (s) "
          "| rebuilds | edge pairs | crossed | node records | P (MPa) | energy balance |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for edges, r in runs.items():
        print(f"| {'on' if edges else 'off'} | {r['wall']:.1f} | {r['steps']} | "
              f"{r['contact']:.1f} | {r.get('build_edge_pairs', 0.0):.1f} | "
              f"{r.get('evaluate_edge_pairs', 0.0):.1f} | {r['rebuilds']} | {r['pairs']} | "
              f"{r['crossed']} | {r['records']} | {r['pressure'] / 1e6:.2f} | "
              f"{r['balance']:.1e} |")
    off, on = runs[False], runs[True]
    print(f"\nwall time with the edge pass / without: {on['wall'] / off['wall']:.2f}; "
          f"pressure {on['pressure'] / off['pressure'] - 1:+.1%}")
    print(stamp())


if __name__ == "__main__":
    main()
