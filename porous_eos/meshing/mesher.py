"""Stage 2: a periodic ``Packing`` -> the tetrahedral ``GrainMesh`` of the cube [0, L]^3.

Every sphere image meeting the cube becomes one body (sphere image ∩ cube, see ``geometry``),
meshed on its own by gmsh in a pool of worker processes (``gmsh_grain``), then the bodies are
stacked, renumbered along a Morton curve, and their surfaces extracted from the tets. The result
is cached under ``mesh.cache_dir`` by a hash of everything that determines it.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import json
import math
import multiprocessing
from pathlib import Path

import numpy as np

from ..config import MeshConfig
from ..errors import MeshError, PackingError
from ..fem.element import nodal_volumes, tet_volumes
from ..io import atomic_h5
from .geometry import Piece, cut_pieces
from .gmsh_grain import (ACCEPTABLE_HEIGHT, FALLBACK_ALGORITHMS, GMSH_OPTIONS, PieceTask,
                         mesh_piece)
from .model import GrainMesh
from .quality import tet_measures
from .topology import boundary_faces, morton_order, renumber_morton
from .volume import restore_volumes

#: Bump when a change of this code changes the meshes it makes (invalidates the cache).
MESHER_VERSION = "2"

#: A packing fraction below this means the box length and the radii disagree (e.g. mm vs m).
MIN_PACKING_FRACTION = 1e-6


def mesh_packing(packing, cfg: MeshConfig, progress: bool = False) -> GrainMesh:
    """Mesh every grain piece of ``packing`` in the cube [0, L]^3 (see module docstring).

    Raises :class:`MeshError` (one line) for an overlapping packing, a box length that does not
    fit the spheres, a mesh too coarse for the smallest grain, or a grain gmsh cannot mesh.
    """
    check_packing(packing, cfg)
    L = packing.box_length
    h = L / cfg.elements_per_box
    key = cache_key(packing, cfg)
    cache_file = _cache_file(cfg, key)
    if cfg.cache and cache_file.exists():
        cached = _read_cache(cache_file, key, packing)
        if cached is not None:
            return cached

    kept, dropped = cut_pieces(packing.centers, packing.radii, L, cfg.sliver_fraction * h)
    if not kept:
        raise MeshError(f"mesh.sliver_fraction: {cfg.sliver_fraction:g} drops every grain "
                        "piece; lower it")
    tasks = [PieceTask(body=b, center=p.center, radius=p.radius, lo=p.lo, hi=p.hi, h=h,
                       thickness=p.thickness, surface_size_factor=cfg.surface_size_factor)
             for b, p in enumerate(kept)]
    results = _run_tasks(tasks, kept, cfg.processes, progress)
    mesh = _assemble(results, kept, dropped, packing, cfg)
    if cfg.cache:
        _write_cache(cache_file, key, mesh)
    return mesh


# ---- input checks --------------------------------------------------------------------------

def check_packing(packing, cfg: MeshConfig) -> None:
    """The packing must be meshable with these settings; else one MeshError line."""
    L = packing.box_length
    d_max = 2.0 * float(packing.radii.max())
    if d_max >= L / 2:
        i = int(np.argmax(packing.radii))
        raise MeshError(f"packing.box_length: {L:.6g} m does not fit the packing: grain {i} has "
                        f"diameter {d_max:.6g} m, which must be below half the box length")
    if packing.packing_fraction < MIN_PACKING_FRACTION:
        raise MeshError(f"packing.box_length: {L:.6g} m does not fit the packing: its "
                        f"{packing.n} grains fill only {packing.packing_fraction:.2e} of the box; "
                        "are the box length and the radii both in metres?")
    try:
        packing.check_overlaps()
    except PackingError as exc:
        raise MeshError(f"mesh: {exc}; mesh a packing without overlaps") from None
    h = L / cfg.elements_per_box
    i = int(np.argmin(packing.radii))
    across = 2.0 * packing.radii[i] / h
    if across < cfg.min_elements_across:
        needed = math.ceil(cfg.min_elements_across * L / (2.0 * packing.radii[i]))
        raise MeshError(
            f"mesh.elements_per_box: {cfg.elements_per_box} is too coarse: the smallest grain "
            f"(sphere {i}, diameter {2 * packing.radii[i]:.4g} m) is {across:.2f} elements across, "
            f"fewer than mesh.min_elements_across = {cfg.min_elements_across:g}; use "
            f"mesh.elements_per_box >= {needed}")


def check_matches(mesh: GrainMesh, packing) -> None:
    """A mesh belongs to a packing: same box length and every body's sphere exists."""
    if not np.isclose(mesh.box_length, packing.box_length, rtol=1e-12, atol=0.0):
        raise MeshError(f"mesh: box length {mesh.box_length:.9g} m does not match the packing's "
                        f"{packing.box_length:.9g} m; mesh this packing again")
    if mesh.n_bodies and int(mesh.body_sphere.max()) >= packing.n:
        raise MeshError(f"mesh: body of sphere {int(mesh.body_sphere.max())} but the packing has "
                        f"{packing.n} spheres; mesh this packing again")


# ---- cache ---------------------------------------------------------------------------------

def cache_key(packing, cfg: MeshConfig) -> str:
    """SHA-256 of everything that determines the mesh (not processes: output is the same)."""
    import gmsh

    digest = hashlib.sha256()
    settings = {
        "mesher": MESHER_VERSION, "gmsh": gmsh.__version__, "options": GMSH_OPTIONS,
        "algorithms": FALLBACK_ALGORITHMS, "acceptable_height": ACCEPTABLE_HEIGHT,
        "elements_per_box": cfg.elements_per_box, "sliver_fraction": cfg.sliver_fraction,
        "surface_size_factor": cfg.surface_size_factor, "box_length": repr(packing.box_length),
        "preserve_volume": cfg.preserve_volume,
    }
    digest.update(json.dumps(settings, sort_keys=True).encode())
    digest.update(np.ascontiguousarray(packing.centers, dtype="<f8").tobytes())
    digest.update(np.ascontiguousarray(packing.radii, dtype="<f8").tobytes())
    return digest.hexdigest()


def cache_folder(cfg: MeshConfig) -> Path:
    base = Path(cfg.cache_dir).expanduser() if cfg.cache_dir else (
        Path.home() / ".cache" / "porous-eos")
    return base / "meshes"


def _cache_file(cfg: MeshConfig, key: str) -> Path:
    return cache_folder(cfg) / f"mesh-{key[:32]}.h5"


def _read_cache(path: Path, key: str, packing) -> GrainMesh | None:
    """The cached mesh, or None when the file is unreadable or belongs to another key."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("cache_key") != key:
                return None
            mesh = GrainMesh.read_group(f["mesh"], str(path))
    except (OSError, KeyError, ValueError):
        return None
    check_matches(mesh, packing)
    return mesh


def _write_cache(path: Path, key: str, mesh: GrainMesh) -> None:
    try:
        with atomic_h5(path) as f:
            f.attrs["format"] = "porous-eos-mesh-cache"
            f.attrs["cache_key"] = key
            mesh.write_group(f.create_group("mesh"))
    except OSError:
        pass  # a cache that cannot be written only costs time on the next run


# ---- meshing in worker processes ------------------------------------------------------------

def _is_whole(piece: Piece) -> bool:
    c = np.asarray(piece.center)
    return bool(np.all(c - piece.radius >= piece.lo) and np.all(c + piece.radius <= piece.hi))


def _run_tasks(tasks: list[PieceTask], pieces: list[Piece], processes: int, progress: bool):
    """Mesh all pieces; results (nodes m, tets, attempt) in body order.

    Uncut spheres of one radius get one mesh, made at the origin and translated to each centre
    (a monodisperse packing has dozens of them: same mesh, a fraction of the time). Jobs run
    largest first for load balance.
    """
    from tqdm import tqdm

    jobs: list[PieceTask] = []          # what the workers mesh
    served: list[list[int]] = []        # bodies each job gives
    template_of: dict[float, int] = {}  # radius -> job of the uncut sphere of that radius
    for b, (task, piece) in enumerate(zip(tasks, pieces)):
        if _is_whole(piece):
            if piece.radius not in template_of:
                template_of[piece.radius] = len(jobs)
                r = piece.radius
                jobs.append(dataclasses.replace(task, body=len(jobs), center=(0.0, 0.0, 0.0),
                                                lo=(-2 * r,) * 3, hi=(2 * r,) * 3))
                served.append([])
            served[template_of[piece.radius]].append(b)
        else:
            jobs.append(dataclasses.replace(task, body=len(jobs)))
            served.append([b])
    is_template = [j in template_of.values() for j in range(len(jobs))]
    order = sorted(range(len(jobs)), key=lambda j: -pieces[served[j][0]].volume)
    results: list = [None] * len(tasks)

    def place(result, bar):
        j, nodes, tets, attempt, error = result
        _raise_if_failed(error, j, served[j][0], pieces)
        for b in served[j]:
            centre = np.asarray(pieces[b].center) if is_template[j] else 0.0
            results[b] = (centre + nodes, tets, attempt)
        bar.update(len(served[j]))

    workers = min(processes, len(jobs))
    if multiprocessing.current_process().daemon:
        workers = 1   # a daemonic process (e.g. a multiprocessing.Pool worker) has no children
    if workers <= 1:
        with tqdm(total=len(tasks), desc="mesh", unit="grain", disable=not progress) as bar:
            for j in order:
                place(mesh_piece(jobs[j]), bar)
        return results
    # gmsh is not thread-safe and holds global state: one process per worker, each with its
    # own gmsh session per piece. Workers are forked where the platform allows it: unlike
    # "spawn", fork does not re-import the caller's __main__ (a script without a main guard
    # still works) and starts in milliseconds; the parent never holds a gmsh session to leak.
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    context = multiprocessing.get_context(method)
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = [pool.submit(mesh_piece, jobs[j]) for j in order]
        # The progress bar (and its monitor thread) only after the workers exist.
        with tqdm(total=len(tasks), desc="mesh", unit="grain", disable=not progress) as bar:
            try:
                for future in cf.as_completed(futures):
                    place(future.result(), bar)
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    return results


def _raise_if_failed(error, job: int, body: int, pieces: list[Piece]) -> None:
    if error is None:
        return
    p = pieces[body]
    raise MeshError(
        f"mesh: gmsh failed on grain {p.sphere} (body {body}, image shift {p.shift}, "
        f"radius {p.radius:.4g} m, piece {p.thickness:.3g} m thick): {error}; try another "
        f"mesh.elements_per_box or a larger mesh.sliver_fraction")


# ---- assembly ------------------------------------------------------------------------------

def _assemble(results, kept: list[Piece], dropped: list[Piece], packing,
              cfg: MeshConfig) -> GrainMesh:
    L = packing.box_length
    faceted_volume = float(sum(tet_volumes(n, t).sum() for n, t, _ in results))
    if cfg.preserve_volume:
        moved, restored = restore_volumes([(n, t) for n, t, _ in results], kept, dropped,
                                          packing.centers, packing.radii, L)
        results = [(x, t, a) for x, (_, t, a) in zip(moved, results)]
    counts = np.array([len(n) for n, _, _ in results])
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]])
    nodes = np.concatenate([n for n, _, _ in results])
    tets = np.concatenate([t + o for (_, t, _), o in zip(results, offsets)])
    fallbacks = sum(1 for _, _, attempt in results if attempt)
    node_body = np.repeat(np.arange(len(results), dtype=np.int32), counts)
    tet_body = node_body[tets[:, 0]]

    tet_order, old_to_new, node_order = renumber_morton(nodes, tets, L)
    nodes = nodes[node_order]
    node_body = node_body[node_order]
    tets = old_to_new[tets[tet_order]]
    tet_body = tet_body[tet_order]

    measures = tet_measures(nodes, tets)
    volumes = measures["volume"]
    surface, owner = boundary_faces(tets)
    surface_order = morton_order(nodes[surface].mean(axis=1), L)
    surface = surface[surface_order]
    owner = owner[surface_order]
    surface_body = tet_body[owner]

    body_exact = np.array([p.volume for p in kept])
    body_mesh = np.bincount(tet_body, weights=volumes, minlength=len(kept))
    # Against what the body should hold: its target when the volume is preserved (its exact
    # piece, times the factor that puts back the slivers and deepened cuts), else its piece.
    body_error = body_mesh / (restored["target_volume"] if cfg.preserve_volume
                              else body_exact) - 1.0
    exact_total = float(body_exact.sum())
    mesh_total = float(volumes.sum())
    dropped_volume = float(sum(p.cube_volume for p in dropped))
    trimmed_volume = float(sum(p.cube_volume - p.volume for p in kept))
    h = L / cfg.elements_per_box
    quality = {
        "elements": len(tets), "nodes": len(nodes), "bodies": len(kept),
        "spheres": packing.n, "surface_triangles": len(surface),
        "elements_per_box": cfg.elements_per_box, "element_size": h,
        "exact_volume": exact_total, "mesh_volume": mesh_total,
        "total_volume_error": mesh_total / exact_total - 1.0,
        "packing_solid_volume": packing.solid_volume,
        "solid_volume_error": mesh_total / packing.solid_volume - 1.0,
        "body_volume_error": body_error,
        "worst_body_volume_error": float(body_error[np.argmax(np.abs(body_error))]),
        "worst_radius_ratio": float(measures["radius_ratio"].min()),
        "min_dihedral_angle": float(measures["min_dihedral"].min()),
        "max_dihedral_angle": float(measures["max_dihedral"].max()),
        "smallest_element_height": float(measures["height"].min()),
        "elements_across_smallest_grain": float(2.0 * packing.radii.min() / h),
        "fallback_bodies": fallbacks,
        "dropped_slivers": len(dropped), "dropped_sliver_volume": dropped_volume,
        "dropped_sliver_fraction": dropped_volume / packing.solid_volume,
        "trimmed_pieces": sum(1 for p in kept if p.trimmed),
        "trimmed_volume": trimmed_volume,
        "trimmed_fraction": trimmed_volume / packing.solid_volume,
        "faceted_volume": faceted_volume,
        "restored_volume": mesh_total - faceted_volume,
        "largest_surface_move": float(restored["surface_move"].max()) if cfg.preserve_volume
        else 0.0,
        "settings": {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)
                     if f.name not in ("processes", "cache", "cache_dir")},
    }
    return GrainMesh(
        nodes=nodes, tets=tets, tet_body=tet_body.astype(np.int32),
        node_body=node_body.astype(np.int32), surface=surface,
        surface_body=surface_body.astype(np.int32),
        nodal_volume=nodal_volumes(nodes, tets, len(nodes)),
        body_sphere=np.array([p.sphere for p in kept], dtype=np.int32),
        box_length=L, quality=quality,
        body_shift=np.array([p.shift for p in kept], dtype=np.int8).reshape(-1, 3),
        body_exact_volume=body_exact, surface_owner=owner)


def quality_summary(q: dict) -> str:
    """One line of the quality report for the CLI and logs."""
    height = q["smallest_element_height"]
    return (f"{q['bodies']} bodies ({q['spheres']} grains), {q['elements']} tets, "
            f"{q['nodes']} nodes; solid volume {q['solid_volume_error']:+.2%} against the "
            f"packing's{_restored(q)} (worst body {q['worst_body_volume_error']:+.2%}); "
            f"radius ratio >= "
            f"{q['worst_radius_ratio']:.3f}; dihedral {q['min_dihedral_angle']:.1f}-"
            f"{q['max_dihedral_angle']:.1f} deg; smallest height "
            f"{height:.3g} m ({height / q['element_size']:.2f} h); "
            f"{q['elements_across_smallest_grain']:.1f} elements across the smallest grain; "
            f"{q['fallback_bodies']} bodies meshed by a fallback algorithm; "
            f"{q['dropped_slivers']} slivers dropped ({q['dropped_sliver_fraction']:.2e} of the "
            f"solid volume), {q['trimmed_pieces']} near-tangent cuts deepened "
            f"({q['trimmed_fraction']:.2e})")


def _restored(q: dict) -> str:
    if not q.get("restored_volume"):
        return ""
    faceted = q["faceted_volume"] / q["packing_solid_volume"] - 1.0
    return (f", {faceted:+.2%} as meshed, restored by surface moves up to "
            f"{q['largest_surface_move'] / q['element_size']:.3f} h")
