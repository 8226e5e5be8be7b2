"""The solid's slope beyond pore closure against the contact's penalty (issue 21, item 2).

Each case loads an RVE to rho_max = 2850 kg/m^3 (above the solid's 2650), unloads it by the
default quasi-static stairs and prints c(rho_max) of that branch against the compressed solid's
sqrt(K/rho_max), with the steps and wall time the case took. A second table follows one loading
of the cubic packing beyond closure: the box's volume change split into the grains' own
compression, the pores and the grains' overlap (point sampling), and the contact gaps.

    python validation/contact_closure.py                      # cubic and draft at L/12, ~5 min
    python validation/contact_closure.py --draft-sizes 12,24  # + the draft at L/24, ~25 min
    python validation/contact_closure.py --edges              # edge-to-edge pass on and off
    python validation/contact_closure.py --hollow-sphere      # the last pores, ~10 min

``--edges`` compares, for tet4 and the nodal-pressure tet, node-to-surface contact alone with
the edge-to-edge pass added (porous_eos/fem/contact/edges.py): one loading of the cubic
packing at L/12 to 2900 kg/m^3 (pores, overlap, the flattest tet, the loading's slope against
the solid's) and c(rho_max = 2850) of each on the cubic and the draft RVE (``--draft-sizes``;
beyond L/12 with the edge pass only). A run that fails says so in its row.

``--hollow-sphere`` loads the cubic packing to 2900 kg/m^3 with hardening grains (beta =
400 MPa) and with perfectly plastic ones, for tet4 and the nodal-pressure tet (stabilization
0.05) at L/12 and L/24, and prints the pressure and the loading's slope beside the analytic
hollow sphere's (porous_eos/porous_models/hollow_sphere.py), with the sphere's dependence on
the porosity its flow starts from.

Cases are (penalty_scale, max_omega_dt); fem.time_step_safety is the largest the cap allows,
at most 0.9 (porous_eos.fem.contact.time_step_factor).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time

import numpy as np
from scipy.spatial import cKDTree

from porous_eos import simulate as sm
from porous_eos.config import load_config
from porous_eos.errors import SimulationError
from porous_eos.fem.contact import time_step_factor
from porous_eos.fem.element.tets import tet_volumes
from porous_eos.fem.state import StopWhen
from porous_eos.fit import branch_sound_speed
from porous_eos.meshing import mesh_packing
from porous_eos.packing import pack
from porous_eos.packing.model import Packing
from porous_eos.porous_models.hollow_sphere import HollowSphere

CASES = ((1.0, 0.8), (4.0, 0.8), (4.0, 1.4), (10.0, 2.0))
RHO_MAX = 2850.0      # kg/m^3


def cubic_packing(gap=1e-3) -> Packing:
    """8 spheres on a 2 x 2 x 2 simple cubic lattice, a hair smaller than touching (the
    packing of tests/test_simulate.py)."""
    length = 1e-3
    a = length / 2
    centres = np.array([[i, j, k] for i in range(2) for j in range(2) for k in range(2)],
                       float) * a + a / 2
    return Packing(centres, np.full(8, a / 2 * (1 - gap)), length, seed=0)


def case_config(model: str, size: int, scale: float, beta: float, **extra):
    safety = min(0.9, math.floor(1000 * time_step_factor(beta)) / 1000)
    over = {"mesh": {"elements_per_box": size, "processes": 1},
            "fem": {"time_step_safety": safety},
            "contact": {"penalty_scale": scale, "max_omega_dt": beta},
            "simulation": {"target_density": RHO_MAX, "rho_max": [RHO_MAX]}}
    if model == "cubic":    # as the test: no mass scaling, a faster loading
        over["fem"]["mass_scaling"] = 0.0
        over["simulation"]["strain_rate"] = 2.0e4
    for section, values in extra.items():
        over.setdefault(section, {}).update(values)
    return load_config("draft", overrides=over)


def unloading_speed(model: str, size: int, scale: float, beta: float, label: str = "",
                    **extra) -> str:
    """One table row: c(rho_max) of an RVE against sqrt(K/rho_max). ``label``: the columns
    between h and rho_max (default the penalty's)."""
    cfg = case_config(model, size, scale, beta, **extra)
    packing = cubic_packing() if model == "cubic" else pack(cfg.packing)
    mesh = mesh_packing(packing, cfg.mesh)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as work:
        branches = sm.run_protocol(mesh, cfg, work, log=lambda *_: None)
    branch = branches.unloading[0]
    speed = branch_sound_speed(branch, cfg.fit.sound_speed_drop_fraction,
                               cfg.fit.sound_speed_min_points)
    c_solid = math.sqrt(cfg.material.bulk_modulus / branch.rho_max)
    steps = branches.loading.attrs.get("steps", float("nan"))
    label = label or f"{scale:g} | {beta:g} | {cfg.fem.time_step_safety:g}"
    return (f"| {model} | L/{size} | {label} | "
            f"{branch.rho_max:.0f} | {branch.pressure[0] / 1e6:.0f} | {speed.c:.0f} ± "
            f"{speed.error:.0f} | {c_solid:.0f} | {speed.c / c_solid - 1:+.1%} | {steps} | "
            f"{time.perf_counter() - start:.0f} s |")


def occupancy(x, tets, tet_body, lo, hi, rng, n=60000, k=24):
    """Fractions of the box (lo, hi) inside no grain body and inside two or more."""
    points = lo + rng.random((n, 3)) * (hi - lo)
    _, near = cKDTree(x[tets].mean(axis=1)).query(points, k=k)
    inside = np.zeros((n, k), dtype=bool)
    for j in range(k):
        a, b, c, d = (x[tets[near[:, j], i]] for i in range(4))
        lam = np.linalg.solve(np.stack([b - a, c - a, d - a], axis=2),
                              (points - a)[..., None])[..., 0]
        inside[:, j] = (lam >= 0).all(axis=1) & (lam.sum(axis=1) <= 1)
    bodies = np.where(inside, tet_body[near], -1)
    count = np.array([len(set(row[row >= 0])) for row in bodies])
    return float(np.mean(count == 0)), float(np.mean(count >= 2))


def cubic_loading(cfg):
    """The cubic packing's tets, each tet's body and initial volume (m^3), and a loading
    solver for ``cfg``."""
    mesh = mesh_packing(cubic_packing(), cfg.mesh)
    solver = sm.RunContext.of(mesh, cfg).new_solver(
        sm.loading_programme(cfg.simulation, mesh.box_length))
    return (mesh.tets, mesh.node_body[mesh.tets[:, 0]],
            np.abs(tet_volumes(mesh.nodes, mesh.tets)), solver)


def volume_split(scale: float, beta: float, size: int = 12):
    """One loading of the cubic packing to 2950 kg/m^3, stopped every 50 kg/m^3."""
    cfg = case_config("cubic", size, scale, beta, simulation={"target_density": 2950.0})
    tets, tet_body, volume_0, solver = cubic_loading(cfg)
    contact = sm.rve.contact_term(solver)
    solid_0 = volume_0.sum()
    mass = solid_0 * cfg.material.density
    rng = np.random.default_rng(0)
    print(f"\npenalty_scale {scale:g}, max_omega_dt {beta:g}, cubic L/{size}:\n")
    print("| ρ (kg/m³) | wall P (MPa) | grains' P (MPa) | K ln(V0/V) of the grains (MPa) | "
          "pores | overlap | median gap / h | Σ gap × area / box |")
    print("|---|---|---|---|---|---|---|---|")
    for rho in np.arange(2600.0, 2951.0, 50.0):
        solver.run(StopWhen(density_at_least=rho))
        state = solver.state
        volumes = tet_volumes(state.x, tets)
        solid = volumes.sum()
        box = solver.box_volume()
        grain_p = -(state.stress[0] + state.stress[1] + state.stress[2]).dot(volumes) / 3 / solid
        rec = contact.rec
        on = rec.active.astype(bool) & (rec.k > 0)
        gap = np.sqrt(2 * rec.energy[on] / rec.k[on])
        area = contact.snode_area[contact.cand.run_snode[on]]
        pores, overlap = occupancy(state.x, tets, tet_body, state.wall_lo, state.wall_hi, rng)
        print(f"| {mass / box:.0f} | {solver.history.last_row()['pressure'] / 1e6:.0f} | "
              f"{grain_p / 1e6:.0f} | "
              f"{cfg.material.bulk_modulus * math.log(solid_0 / solid) / 1e6:.0f} | "
              f"{pores:.2%} | {overlap:.2%} | {np.median(gap) / contact.element_size:.3f} | "
              f"{np.sum(gap * area) / box:.2%} |", flush=True)


#: (element, fem.nodal_pressure_stabilization, contact.edge_to_edge)
EDGE_MODELS = (("tet4", 0.0, False), ("tet4", 0.0, True), ("tet4_nodal_pressure", 0.0, False),
               ("tet4_nodal_pressure", 0.0, True), ("tet4_nodal_pressure", 0.05, True))


def _edge_case(element: str, stabilization: float, edges: bool) -> dict:
    return {"fem": {"element": element, "nodal_pressure_stabilization": stabilization},
            "contact": {"edge_to_edge": edges}}


def _edge_label(element: str, stabilization: float, edges: bool) -> str:
    name = element if element == "tet4" else f"nodal pressure {stabilization:g}"
    return f"{name} | {'on' if edges else 'off'}"


def edge_loading(element: str, stabilization: float, edges: bool, size: int = 12):
    """One loading of the cubic packing to 2900 kg/m^3 with the edge pass on or off."""
    extra = _edge_case(element, stabilization, edges)
    extra["simulation"] = {"target_density": 2900.0}
    cfg = case_config("cubic", size, 4.0, 1.4, **extra)
    tets, tet_body, volume_0, solver = cubic_loading(cfg)
    mass = volume_0.sum() * cfg.material.density
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    rows = []
    for rho in (2700.0, 2750.0, 2800.0, 2850.0, 2900.0):
        solver.run(StopWhen(density_at_least=rho))
        state = solver.state
        pores, overlap = occupancy(state.x, tets, tet_body, state.wall_lo, state.wall_hi, rng)
        rows.append((mass / solver.box_volume(), solver.history.last_row()["pressure"], pores,
                     overlap, float(np.min(tet_volumes(state.x, tets) / volume_0))))
    (rho_a, p_a, *_), (rho_b, p_b, *_) = rows[-2], rows[-1]
    slope_c = math.sqrt((p_b - p_a) / (rho_b - rho_a))
    c_solid = math.sqrt(cfg.material.bulk_modulus / (0.5 * (rho_a + rho_b)))
    label = _edge_label(element, stabilization, edges)
    error = solver.history.last_row()["balance_error"]
    for rho, p, pores, overlap, flattest in rows:
        print(f"| {label} | {rho:.0f} | {p / 1e6:.0f} | {pores:.2%} | {overlap:.2%} | "
              f"{flattest:.2f} |", flush=True)
    print(f"| {label} | slope 2850-2900: c {slope_c:.0f} m/s, {slope_c / c_solid - 1:+.1%} "
          f"against √(K/ρ); energy balance {error:.1e}; {solver.state.step} steps, "
          f"{time.perf_counter() - start:.0f} s | | | | |", flush=True)


def edge_study(draft_sizes):
    print("\nOne loading of the cubic packing, L/12 (pores and overlap by point sampling; "
          "the flattest tet's V/V0):\n")
    print("| element | edge pass | ρ (kg/m³) | P (MPa) | pores | overlap | min V/V0 |")
    print("|---|---|---|---|---|---|---|")
    for model in EDGE_MODELS:
        edge_loading(*model)
    print("\nc(ρmax = 2850 kg/m³) by the quasi-static stairs:\n")
    print("| RVE | h | element | edge pass | ρmax (kg/m³) | P(ρmax) (MPa) | c (m/s) | "
          "√(K/ρmax) (m/s) | error | loading steps | wall |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for model, size in [("cubic", 12)] + [("draft", n) for n in draft_sizes]:
        for case in EDGE_MODELS:
            if size > 12 and not case[2]:
                continue
            label = _edge_label(*case)
            try:
                print(unloading_speed(model, size, 4.0, 1.4, label=label, **_edge_case(*case)),
                      flush=True)
            except SimulationError as error:   # the unguarded nodal-pressure tet may collapse
                print(f"| {model} | L/{size} | {label} | failed: {error} | | | | | | |",
                      flush=True)


#: (element, fem.nodal_pressure_stabilization, contact.edge_to_edge, elements per box)
CLOSURE_MODELS = (("tet4", 0.0, False, 12), ("tet4", 0.0, True, 12),
                  ("tet4_nodal_pressure", 0.05, True, 12), ("tet4", 0.0, True, 24),
                  ("tet4_nodal_pressure", 0.05, True, 24))
CLOSURE_DENSITIES = (2700.0, 2750.0, 2800.0, 2850.0, 2900.0)     # kg/m^3
SLOPE_WINDOWS = ((2680.0, 2750.0), (2750.0, 2800.0), (2800.0, 2850.0), (2850.0, 2900.0))


def hollow_sphere(cfg, porosity_0: float) -> HollowSphere:
    mat = cfg.material
    return HollowSphere(mat.yield_stress, mat.hardening, mat.bulk_modulus, mat.density,
                        porosity_0)


def closure_config(element: str, stabilization: float, edges: bool, size: int,
                   hardening: float):
    """The loading of tests/test_simulate.py's closure tests: no mass scaling, 2e4 1/s."""
    return load_config("draft", overrides={
        "mesh": {"elements_per_box": size, "cache": False, "processes": 1},
        "fem": {"output_steps": 20, "mass_scaling": 0.0, "element": element,
                "nodal_pressure_stabilization": stabilization},
        "contact": {"edge_to_edge": edges},
        "material": {"hardening": hardening},
        "simulation": {"target_density": 2900.0, "rho_max": [2900.0], "strain_rate": 2.0e4}})


def _window_speed(rho, p, lo, hi):
    """sqrt of the least-squares slope dP/drho over lo < rho <= hi (nan if too few points)."""
    inside = (rho > lo) & (rho <= hi)
    if inside.sum() < 4:
        return float("nan")
    return math.sqrt(max(np.polyfit(rho[inside], p[inside], 1)[0], 0.0))


def closure_row(label, rho, p, sphere, bulk_modulus, note=""):
    """One row: P at CLOSURE_DENSITIES (and its error against the sphere), c/c_solid per
    window."""
    cells = []
    for target in CLOSURE_DENSITIES:
        if rho[-1] < target - 1.0:
            cells.append("—")
            continue
        i = min(int(np.searchsorted(rho, target)), len(rho) - 1)
        cells.append(f"{p[i] / 1e6:.0f} ({p[i] / float(sphere.pressure(rho[i])) - 1:+.1%})")
    for lo, hi in SLOPE_WINDOWS:
        c = _window_speed(rho, p, lo, hi)
        cells.append("—" if math.isnan(c) else
                     f"{c / math.sqrt(bulk_modulus / (0.5 * (lo + hi))):.3f}")
    return f"| {label} | " + " | ".join(cells) + f" | {note} |"


def hollow_sphere_study():
    cubic_f0 = cubic_packing().porosity
    header = ("| case | " + " | ".join(f"P({r:.0f}) MPa" for r in CLOSURE_DENSITIES) + " | "
              + " | ".join(f"c/c_s {lo:.0f}-{hi:.0f}" for lo, hi in SLOPE_WINDOWS)
              + " | note |")
    for hardening in (400.0e6, 0.0):
        print(f"\nThe cubic packing loaded to 2900 kg/m³, σy 40 MPa, β {hardening / 1e6:g} MPa "
              "(P against the hollow sphere from the packing's porosity f0 = "
              f"{cubic_f0:.3f}; c/c_s: sqrt of the loading's slope over sqrt(K/ρ)):\n")
        print(header)
        print("|---" * (2 + len(CLOSURE_DENSITIES) + len(SLOPE_WINDOWS)) + "|")
        base = closure_config("tet4", 0.0, False, 12, hardening)
        reference = hollow_sphere(base, cubic_f0)
        densities = np.linspace(2650.0, 2950.0, 301)
        for f0 in (0.3, cubic_f0, 0.6):
            sphere = hollow_sphere(base, f0)
            print(closure_row(f"hollow sphere, f0 {f0:.3f}", densities,
                              sphere.pressure(densities), reference,
                              base.material.bulk_modulus,
                              f"porosity at 2700 / 2900: {float(sphere.porosity(2700.0)):.2%} / "
                              f"{float(sphere.porosity(2900.0)):.2%}"), flush=True)
        for element, stabilization, edges, size in CLOSURE_MODELS:
            cfg = closure_config(element, stabilization, edges, size, hardening)
            name = element if element == "tet4" else f"nodal pressure {stabilization:g}"
            label = f"{name}, edge pass {'on' if edges else 'off'}, L/{size}"
            *_, solver = cubic_loading(cfg)
            start = time.perf_counter()
            note = ""
            try:
                solver.run(StopWhen(density_at_least=2900.0))
            except SimulationError as error:   # the nodal-pressure tet may collapse
                note = f"stopped at {solver.density():.0f} kg/m³: {str(error).split(':')[-1]}"
            rho = np.asarray(solver.history["density"])
            p = np.asarray(solver.history["pressure"])
            note = (note or f"{solver.state.step} steps") + \
                f", {time.perf_counter() - start:.0f} s"
            print(closure_row(label, rho, p, reference, cfg.material.bulk_modulus, note),
                  flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draft-sizes", default="12",
                        help="elements per box of the 20-grain draft cases (comma list)")
    parser.add_argument("--edges", action="store_true",
                        help="the edge-to-edge pass on and off (module docstring)")
    parser.add_argument("--hollow-sphere", action="store_true",
                        help="the last pores against the analytic hollow sphere (docstring)")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f}; {time.strftime('%Y-%m-%d %H:%M')}")
    if args.hollow_sphere:
        hollow_sphere_study()
        return
    if args.edges:
        edge_study([int(s) for s in args.draft_sizes.split(",")])
        return
    print("\n| RVE | h | penalty_scale | max_omega_dt | time_step_safety | ρmax (kg/m³) | "
          "P(ρmax) (MPa) | c (m/s) | √(K/ρmax) (m/s) | error | loading steps | wall |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for scale, beta in CASES:
        print(unloading_speed("cubic", 12, scale, beta), flush=True)
    for size in (int(s) for s in args.draft_sizes.split(",")):
        for scale, beta in CASES[:3] if size <= 16 else (CASES[0], CASES[2]):
            print(unloading_speed("draft", size, scale, beta), flush=True)
    for scale, beta in (CASES[0], CASES[3]):
        volume_split(scale, beta)


if __name__ == "__main__":
    main()
