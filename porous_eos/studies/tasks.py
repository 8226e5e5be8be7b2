"""What a study's worker runs: one simulation per task, its result returned as plain values.

Task kinds (:data:`KINDS`):

``pack``
    the packing alone (initial density, porosity, the spheres): the realizations study packs
    first to choose peak densities common to every realization.
``loading``
    pack -> mesh -> the loading run only (no unloading) -> the loading history. The size, rate
    and porosity studies and every calibration evaluation are loading runs.
``build``
    the whole pipeline (:func:`porous_eos.pipeline.build`) -> branches, tables, packing.

A task builds in a temporary folder of its own (removed afterwards) on whatever machine runs it
and returns a dict of the project's models (:class:`~porous_eos.packing.model.Packing`,
:class:`~porous_eos.branches.Branch`, :class:`~porous_eos.branches.Branches`,
:class:`~porous_eos.eos_tables.EosTables`) and plain numbers, never a path: a Dask worker needs no
disk shared with the client, and the models pickle to any worker and back. When several tasks
run side by side (``parallel=True``), each uses one core: numba one thread, the mesher one
process (the pool already fills the cores; more would only oversubscribe them).
"""

from __future__ import annotations

import collections
import json
import os
import socket
import tempfile
import threading
import time
from pathlib import Path

from ..config import build_config

#: gmsh keeps global state and is not thread-safe: one meshing at a time per process (a Dask
#: worker started with several threads would otherwise run two at once)
_MESH_LOCK = threading.Lock()

#: the last few (packing, mesh) pairs of this worker process, by a hash of their settings: the
#: evaluations of a calibration differ only in the material, and the packing and the mesh are
#: deterministic functions of those settings, so a worker packs and meshes each model once
_MESH_MEMO: collections.OrderedDict = collections.OrderedDict()
_MESH_MEMO_SIZE = 2


def _quiet(*_args, **_kwargs) -> None:
    """Workers do not print: the study reports progress and results."""


def _packed_mesh(cfg):
    """(packing, mesh) of ``cfg``: packed and meshed here, or taken from this worker's memo."""
    from ..meshing import mesh_packing
    from ..packing import pack

    settings = cfg.to_dict()
    mesh_settings = {k: v for k, v in settings["mesh"].items()
                     if k not in ("processes", "cache", "cache_dir")}
    key = json.dumps([settings["packing"], mesh_settings], sort_keys=True, default=float)
    if key in _MESH_MEMO:
        _MESH_MEMO.move_to_end(key)
        return _MESH_MEMO[key]
    packing = pack(cfg.packing)
    with _MESH_LOCK:
        mesh = mesh_packing(packing, cfg.mesh)
    _MESH_MEMO[key] = (packing, mesh)
    while len(_MESH_MEMO) > _MESH_MEMO_SIZE:
        _MESH_MEMO.popitem(last=False)
    return packing, mesh


def _packing_summary(packing, solid_density: float) -> dict:
    return {"grains": int(packing.n), "porosity": float(packing.porosity),
            "packing_fraction": float(packing.packing_fraction),
            "initial_density": float(packing.initial_density(solid_density)),
            "box_length": float(packing.box_length),
            "seed": -1 if packing.seed is None else int(packing.seed)}


def run_pack(cfg, workdir: Path) -> dict:
    from ..packing import pack
    packing = pack(cfg.packing)
    return {"packing": packing, "summary": _packing_summary(packing, cfg.material.density)}


def run_loading(cfg, workdir: Path) -> dict:
    from ..simulate import run_protocol

    cfg = cfg.replace({"simulation": {"unloadings": 0, "rho_max": []}})
    packing, mesh = _packed_mesh(cfg)
    branches = run_protocol(mesh, cfg, workdir / "simulation", log=_quiet)
    return {"loading": branches.loading,
            "summary": dict(_packing_summary(packing, cfg.material.density),
                            n_tets=int(mesh.n_tets), n_nodes=int(mesh.n_nodes),
                            mesh_initial_density=float(branches.loading.density[0]))}


def run_build(cfg, workdir: Path) -> dict:
    from ..pipeline import build

    with _MESH_LOCK:  # build meshes inside; one at a time per process (gmsh)
        result = build(cfg, workdir / "build.h5", log=_quiet)
    summary = {k: float(v) for k, v in result.summary.items() if isinstance(v, (int, float))}
    summary.update(_packing_summary(result.packing, cfg.material.density))
    summary.update(n_tets=int(result.mesh.n_tets),
                   mesh_initial_density=float(result.branches.loading.density[0]))
    return {"branches": result.branches, "tables": result.tables, "packing": result.packing,
            "summary": summary}


KINDS = {"pack": run_pack, "loading": run_loading, "build": run_build}


def run_task(kind: str, config: dict, parallel: bool = False) -> dict:
    """Run one task in this process: ``config`` a resolved config dict (Config.to_dict())."""
    if kind not in KINDS:
        raise ValueError(f"task kind {kind!r} is not one of {', '.join(KINDS)}")
    if parallel:
        from ..fem.solver import limit_to_one_thread
        limit_to_one_thread()
    cfg = build_config(config)
    if parallel:
        cfg = cfg.replace({"mesh": {"processes": 1}})
    t0, cpu0 = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory(prefix=f"porous-eos-{kind}-") as tmp:
        result = KINDS[kind](cfg, Path(tmp))
    result["wall_time_s"] = time.perf_counter() - t0
    # CPU seconds of this process (all its threads): against the wall time, the share of the
    # machine the task had (below 1 per thread on a machine shared with other jobs)
    result["cpu_time_s"] = time.process_time() - cpu0
    result["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return result
