"""Explicit FEM speed: ns per element-step of the elastic-plastic tet step, serial and parallel.

    python benchmarks/bench_fem.py [--cells 36] [--steps 20] [--rounds 5]

A structured cube cut into Kuhn tets (36^3 cells x 6 = 279,936 tets, 50,653 nodes by default),
interior nodes jittered, numbered at random (as a mesher might) and then renumbered in Morton
order as the mesher numbers its meshes (meshing.box.morton_renumbered). A swirling initial
velocity field and moving walls keep plasticity active in the timed steps (the share of yielding elements is printed). Configurations
run round-robin over the same steps (the machine is shared: timings swing), best and median
quoted, wall-clock and CPU time per thread. Bar (issue 4): <= 35 ns per element-step, 2 threads.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numba
import numpy as np

from porous_eos.config import load_config
from porous_eos.fem import element as el
from porous_eos.fem import walls as wl
from porous_eos.fem.material import Material
from porous_eos.fem.solver import FemSolver
from porous_eos.fem.walls import WallProgramme
from porous_eos.meshing.box import box_tet_mesh, morton_renumbered
from stamp import stamp  # the benchmarks' folder is the script's, on sys.path


def build_mesh(cells: int, seed: int = 0):
    mesh = box_tet_mesh(cells, cells * 1e-5, jitter=0.2, seed=seed)
    rng = np.random.default_rng(seed)
    perm = rng.permutation(mesh.n_nodes)          # a mesher's arbitrary numbering
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    mesh = dataclasses.replace(mesh, nodes=mesh.nodes[perm], tets=inv[mesh.tets][
        rng.permutation(mesh.n_tets)], node_body=mesh.node_body[perm],
        nodal_volume=mesh.nodal_volume[perm], surface=inv[mesh.surface])
    ordered, _, _ = morton_renumbered(mesh)
    return ordered


def make_solver(mesh, threads: int):
    cfg = load_config()
    L = mesh.nodes.max()
    x = mesh.nodes / L
    v0 = 30.0 * np.column_stack([-x[:, 0] + 0.5 * x[:, 1], -x[:, 1] - 0.3 * x[:, 2],
                                 -x[:, 2] + 0.2 * x[:, 0]])
    return FemSolver(mesh, Material.from_config(cfg.material), WallProgramme.triaxial(5.0),
                     cfg.fem, chunks=threads, initial_velocity=v0)


def kernels_alone(solver, steps: int, wall_on=None, use_extra: bool = False):
    """Seconds of ``steps`` element passes and of ``steps`` nodal updates run alone on the
    solver's arrays, on copies of the state they change (the solver's state is left as it was);
    ``wall_on`` (default all six) and ``use_extra`` as the nodal update takes them."""
    s, mat, fem = solver.state, solver.material, solver.fem
    wall_on = np.ones(6) if wall_on is None else np.asarray(wall_on, dtype=np.float64)
    stress, eps_p, x, v = s.stress.copy(), s.eps_p.copy(), s.x.copy(), s.v.copy()
    t_elem = t_nodal = 0.0
    for _ in range(steps):
        t0 = time.perf_counter()
        el.element_pass(s.x, s.v, solver.kernel_tets, solver.vol0, stress, eps_p,
                        solver.p_nodal, solver.nodal_weight, s.dt, mat.bulk_modulus,
                        mat.shear_modulus, mat.density, mat.yield_stress, mat.hardening,
                        fem.bulk_viscosity_linear, fem.bulk_viscosity_quadratic,
                        solver.force_buf, solver.tet_bounds, solver.element_out,
                        solver.density_scale)
        t1 = time.perf_counter()
        wl.nodal_update(x, v, solver.mass, solver.force_buf, solver.f_extra, use_extra, s.dt,
                        s.dt, s.wall_lo, s.wall_hi, wall_on, solver.node_bounds,
                        solver.nodal_out)
        t2 = time.perf_counter()
        t_elem += t1 - t0
        t_nodal += t2 - t1
    return t_elem, t_nodal


def time_steps(solver, steps: int):
    """Wall and CPU seconds of ``steps`` steps, and of their element passes and nodal updates."""
    numba.set_num_threads(solver.n_threads)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        solver.step()
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    t_elem, t_nodal = kernels_alone(solver, steps)
    return wall, cpu, t_elem, t_nodal


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=36)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    mesh = build_mesh(args.cells)
    n = mesh.n_tets
    print(f"mesh: {n} tets, {mesh.n_nodes} nodes (Morton-ordered); "
          f"numba threads available: {numba.config.NUMBA_NUM_THREADS}; {stamp()}")
    configs = {f"{t} thread{'s' if t > 1 else ''}": t
               for t in (1, 2) if t <= numba.config.NUMBA_NUM_THREADS}
    solvers = {name: make_solver(mesh, t) for name, t in configs.items()}
    for solver in solvers.values():           # compile, and let plasticity develop
        for _ in range(40):
            solver.step()
    results = {name: [] for name in solvers}
    for _ in range(args.rounds):              # round-robin over the configurations
        for name, solver in solvers.items():
            eps_before = solver.state.eps_p.copy()
            wall, cpu, t_elem, t_nodal = time_steps(solver, args.steps)
            yielding = float(np.mean(solver.state.eps_p > eps_before))
            results[name].append((wall, cpu, t_elem, t_nodal, yielding))
    print(f"{'configuration':<12} {'ns/elem-step best':>18} {'median':>8} "
          f"{'CPU ns/thread':>14} {'elem pass':>10} {'nodal+walls':>12} {'yielding':>9}")
    for name, rows in results.items():
        a = np.array(rows)
        per = a[:, 0] / (args.steps * n) * 1e9
        cpu = a[:, 1] / (args.steps * n) * 1e9 / configs[name]
        best = int(np.argmin(per))
        elem_share = a[best, 2] / a[best, 0]
        nodal_share = a[best, 3] / a[best, 0]
        print(f"{name:<12} {per.min():>18.1f} {np.median(per):>8.1f} {cpu.min():>14.1f} "
              f"{elem_share:>9.0%} {nodal_share:>11.0%} {a[:, 4].mean():>9.0%}")
    print("shares: of the best full step; the walls are fused into the nodal update "
          "(branch-free clamp of each coordinate), the rest is Python bookkeeping per step")
    print("bar: <= 35 ns per element-step with 2 threads, plasticity active, >= 250k tets")


if __name__ == "__main__":
    main()
