"""Cost of a whole RVE loading run with grain-grain contact (issue 18, item 2: the RVE step).

Part 1, the paper's RVE: 80 grains at h = L/40, triaxial loading at the default strain rate up
to 2820 kg/m^3. Prints the wall time, the steps, the tets and the cost per element-step, in all
and split into its phases: the element pass, the nodal update, the contact's narrow phase
(surface travel, records, scatter) and broad phase (grid and candidate-list rebuilds), and the
rest (the solver's Python per step, histories, stop checks). Then the same element pass and
nodal update timed alone on the loaded RVE's own arrays (the isolated kernels, in the same
run), and the issue's bars: element + nodal update within 1.2x of the isolated kernels,
contact <= 25 % of the element cost, all <= 30 ns per element-step.

Part 2, the peer run: the same loading on 8x the grains at the same h per grain size (twice the
box, twice the elements per box) against the small one, to a shorter target density. Steps are
the same (same h, same strain history), so the cost ratio is the ratio of the element counts
if the run is linear in the elements: the bar is <= 8x for 8x the grains (7.7x the tets).

    python benchmarks/bench_rve.py                     # the issue's sizes (long: ~1 h on 2 cores)
    python benchmarks/bench_rve.py --skip part2 --elements-per-box 24 --target 2300   # minutes
    python benchmarks/bench_rve.py --grains 20 --elements-per-box 16 --peer-target 1800

The machine is shared: read the load average printed first.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench_fem import kernels_alone  # the benchmarks' folder is the script's, on sys.path
from stamp import stamp


def time_calls(module, name: str, spent: dict, key: str):
    """Replace ``module.name`` (a module's function or an object's method) by a wrapper that
    adds the seconds of each call to spent[key] (the solver and the contact look their
    kernels up on the module at every call); returns the original."""
    original = getattr(module, name)

    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            spent[key] = spent.get(key, 0.0) + time.perf_counter() - t0

    setattr(module, name, wrapper)
    return original


def time_contact(contact) -> dict:
    """Wrap the contact's add_forces and rebuild so that they add their seconds to the returned
    dict ('contact': all of add_forces, rebuilds included; 'rebuild')."""
    spent = {"contact": 0.0, "rebuild": 0.0}
    time_calls(contact, "add_forces", spent, "contact")
    time_calls(contact, "rebuild", spent, "rebuild")
    return spent


def isolated_kernels(solver, rounds: int = 5, steps: int = 10) -> tuple[float, float, int]:
    """The element pass and the nodal update alone on the solver's arrays (bench_fem's
    kernels_alone), ``rounds`` x ``steps`` calls each, on the thread count the run ended on:
    (best element s, best nodal s) per call, threads."""
    import numba

    choice = solver.thread_choice
    threads = choice.current if choice is not None else solver.n_threads
    previous = numba.get_num_threads()
    numba.set_num_threads(min(threads, previous))
    best_el = best_nodal = np.inf
    try:
        for _ in range(rounds):
            t_el, t_nodal = kernels_alone(solver, steps, solver.programme.active,
                                          use_extra=True)
            best_el = min(best_el, t_el / steps)
            best_nodal = min(best_nodal, t_nodal / steps)
    finally:
        numba.set_num_threads(previous)
    return best_el, best_nodal, threads


def timed_loading(grains: int, elements_per_box: int, target: float, seed: int, rate: float,
                  isolated: bool = False):
    """Pack, mesh and load one RVE to ``target``; returns the figures of the loading run (and,
    with ``isolated``, of its kernels alone at the end)."""
    from porous_eos import simulate as sm
    from porous_eos.config import load_config
    from porous_eos.fem import element as el
    from porous_eos.fem import walls as wl
    from porous_eos.fem.contact import grain_contact as gc
    from porous_eos.fem.material import Material
    from porous_eos.fem.solver import StopWhen
    from porous_eos.meshing import mesh_packing
    from porous_eos.packing import pack

    cfg = load_config("draft", overrides={
        "packing": {"grains": grains, "seed": seed},
        "mesh": {"elements_per_box": elements_per_box},
        "simulation": {"unloadings": 0, "target_density": target, "strain_rate": rate}})
    mesh = mesh_packing(pack(cfg.packing), cfg.mesh)
    material = Material.from_config(cfg.material)
    lo, hi = sm.solid_wall_box(mesh)
    solver = sm.new_solver(mesh, cfg, material,
                            sm.loading_programme(cfg.simulation, mesh.box_length), lo, hi)
    contact = solver.force_terms[0]
    spent = time_contact(contact)
    phases = {}
    originals = [(el, "element_pass", time_calls(el, "element_pass", phases, "element")),
                 (wl, "nodal_update", time_calls(wl, "nodal_update", phases, "nodal"))]
    for name in ("surface_travel", "triangle_moves", "narrow_phase", "scatter_forces"):
        if hasattr(gc, name):
            originals.append((gc, name, time_calls(gc, name, phases, "narrow")))
    try:
        # compile outside the timing
        solver.run(StopWhen(steps=2))
        spent.update(contact=0.0, rebuild=0.0)
        phases.clear()
        steps0 = solver.state.step
        t0 = time.perf_counter()
        solver.run(StopWhen(density_at_least=target))
        wall = time.perf_counter() - t0
    finally:
        for module, name, original in originals:
            setattr(module, name, original)
    steps = solver.state.step - steps0
    per = 1e9 / (steps * mesh.n_tets)        # seconds -> ns per element-step
    narrow = spent["contact"] - spent["rebuild"]
    r = {
        "grains": grains, "elements_per_box": elements_per_box, "tets": mesh.n_tets,
        "surface_nodes": len(contact.surface.snodes), "steps": steps, "wall_s": wall,
        "density": solver.density(), "pressure_MPa": solver.pressure() / 1e6,
        "ns_per_element_step": wall * per,
        "element_ns": (wall - spent["contact"]) * per,
        "narrow_ns": narrow * per,
        "broad_ns": spent["rebuild"] * per,
        "pass_ns": phases.get("element", 0.0) * per, "nodal_ns": phases.get("nodal", 0.0) * per,
        "contact_kernels_ns": phases.get("narrow", 0.0) * per,
        "rebuilds": contact.rebuilds, "records": contact.records,
        "thread_steps": dict(solver.thread_choice.steps_on) if solver.thread_choice else
        {solver.n_threads: steps},
    }
    r["rest_ns"] = r["ns_per_element_step"] - r["pass_ns"] - r["nodal_ns"] - r["narrow_ns"] \
        - r["broad_ns"]
    if isolated:
        t_el, t_nodal, r["isolated_threads"] = isolated_kernels(solver)
        r["isolated_pass_ns"] = t_el * 1e9 / mesh.n_tets
        r["isolated_nodal_ns"] = t_nodal * 1e9 / mesh.n_tets
    return r


def report(label: str, r: dict):
    element = r["pass_ns"] + r["nodal_ns"]
    contact = r["narrow_ns"] + r["broad_ns"]
    print(f"{label}: {r['grains']} grains, h = L/{r['elements_per_box']}, {r['tets']} tets, "
          f"{r['surface_nodes']} surface nodes")
    print(f"  to {r['density']:.0f} kg/m^3 (P {r['pressure_MPa']:.1f} MPa): {r['steps']} steps, "
          f"{r['wall_s']:.1f} s, {r['ns_per_element_step']:.1f} ns per element-step "
          f"(bar <= 30)")
    print(f"  element pass {r['pass_ns']:.1f} ns, nodal update {r['nodal_ns']:.2f} ns, contact "
          f"narrow phase {r['narrow_ns']:.1f} ns (its kernels {r['contact_kernels_ns']:.1f}), "
          f"broad phase {r['broad_ns']:.2f} ns ({r['rebuilds']} rebuilds), the rest (Python per "
          f"step, histories, stop checks) {r['rest_ns']:.2f} ns; steps per thread count "
          f"{r['thread_steps']}")
    print(f"  contact adds {100 * contact / element:.0f} % to the element pass + nodal update "
          f"(bar <= 25 %)")
    if "isolated_pass_ns" in r:
        alone = r["isolated_pass_ns"] + r["isolated_nodal_ns"]
        print(f"  the kernels alone on this RVE's arrays ({r['isolated_threads']} threads): "
              f"element pass {r['isolated_pass_ns']:.1f}"
              f" ns, nodal update {r['isolated_nodal_ns']:.2f} ns; in the run "
              f"{element / alone:.2f}x that (bar <= 1.2x)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--grains", type=int, default=80)
    ap.add_argument("--elements-per-box", type=int, default=40)
    ap.add_argument("--target", type=float, default=2820.0, help="kg/m^3, part 1")
    ap.add_argument("--peer-target", type=float, default=1800.0, help="kg/m^3, part 2")
    ap.add_argument("--peer-factor", type=int, default=8, help="grains of the peer / grains")
    ap.add_argument("--rate", type=float, default=1.0e4, help="strain rate, 1/s")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--skip", choices=["part1", "part2"], default=None)
    args = ap.parse_args()
    print(stamp())

    if args.skip != "part1":
        report("part 1", timed_loading(args.grains, args.elements_per_box, args.target,
                                       args.seed, args.rate, isolated=True))
    if args.skip != "part2":
        scale = round(args.peer_factor ** (1 / 3))
        small = timed_loading(args.grains, args.elements_per_box, args.peer_target, args.seed,
                              args.rate)
        big = timed_loading(args.grains * args.peer_factor, args.elements_per_box * scale,
                            args.peer_target, args.seed, args.rate)
        report("part 2, small", small)
        report("part 2, peer", big)
        print(f"  cost ratio peer/small {big['wall_s'] / small['wall_s']:.2f}x for "
              f"{big['tets'] / small['tets']:.2f}x the tets and {big['steps'] / small['steps']:.2f}x "
              f"the steps (bar <= 8x for {args.peer_factor}x the grains); per element-step "
              f"{big['ns_per_element_step'] / small['ns_per_element_step']:.2f}x")


if __name__ == "__main__":
    main()
