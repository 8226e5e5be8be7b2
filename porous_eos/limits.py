"""Input limits: the size of a run, estimated before any work starts, against this machine.

``build``, ``pack``, ``mesh`` and ``simulate`` call :func:`check_run_size` first, so that a
request far beyond the machine (``--grains 20000`` with a fine mesh, ``--elements-per-box 400``)
is one line at once, not a run that dies of memory an hour later. The grain count itself is
capped by the schema (``packing.grains`` <= 20 000, ``mesh.elements_per_box`` <= 400); within
those, the memory is what limits a run.

The element count. The mesher sizes elements h = L / n (n = ``mesh.elements_per_box``); the tets
fill the grains' volume (a fixed fraction of the box) and crowd at the grain surfaces (0.8 h
there), so::

    tets ~ A n^3 + B N^(1/3) n^2        (N grains; the surface term is N r^2 / h^2)

with A, B fitted to the meshes of the presets (draft 20 grains n = 12: 14 739 tets, standard 80
n = 24: 99 534, paper 80 n = 40: 406 113; the CI model, 12 grains n = 10, 8 482: all within 4 %).
Before the packing exists (``build``, ``pack``) the smallest grain is taken as the equal grains'
D50 in the densest random box (fraction 0.64): the mesher needs n >= min_elements_across L / d,
and n is raised to that. Polydisperse gradings have smaller grains: the estimate is a lower bound,
so it never refuses a run that would fit.

The memory. The peak resident memory of a run grows by about 480 bytes per tet (nodes are
~ tets / 3): the CI build (8 482 tets) peaks at 232 MB, the draft build (14 739) at 240 MB, the
standard RVE's loading (99 534 tets, 2 threads) at 275 MB, its meshing at 223 MB (measured with
``/usr/bin/time -v``, 2026-12-18). The static tangent at rest (``simulation.unloading.tangent``,
fem/tangent.py) then adds its sparse matrices and the grains' factors: the whole standard build
(``--estimate-error``, one thread) peaked at 738 MB with it, 494 MB before it (2026-12-23), about
5.1 kB per tet above the base. ``BYTES_PER_TET`` plans a little more than that: the solver's force
buffers grow with the kernels' threads (one node array per work chunk), and checkpoints and
unloading states add copies. Each unloading worker process holds its own RVE. ``BASE_BYTES`` is
Python, numba, h5py and gmsh loaded.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from .errors import UserError

#: tets ~ TETS_VOLUME n^3 + TETS_SURFACE N^(1/3) n^2 (fitted to the presets' meshes)
TETS_VOLUME = 4.41
TETS_SURFACE = 17.1
#: peak resident memory of a run: BASE_BYTES + BYTES_PER_TET per tet (and per worker process)
BASE_BYTES = 230 * 2**20
BYTES_PER_TET = 6000
#: a run may plan on at most this fraction of the machine's memory
MEMORY_FRACTION = 0.9
#: the densest random packing fraction: the smallest box, the fewest elements across a grain
DENSEST_FRACTION = 0.64

OVERRIDE = "--no-size-check"


class SizeError(UserError):
    """A run that would need more memory than this machine has."""


@dataclass(frozen=True)
class SizeEstimate:
    grains: int
    elements_per_box: int     # the effective n = L/h (raised to what the smallest grain needs)
    tets: int
    bytes: int

    def describe(self) -> str:
        return (f"{self.grains} grains at h = L/{self.elements_per_box}: about {self.tets:,} "
                f"tets, {_gib(self.bytes)} of memory")


def _gib(n: float) -> str:
    return f"{n / 2**30:.1f} GiB"


def machine_memory() -> int | None:
    """This machine's physical memory in bytes (None where it cannot be told)."""
    try:
        import psutil
        return int(psutil.virtual_memory().total)
    except Exception:  # psutil missing or unusable: the POSIX page count
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def estimate_tets(grains: int, elements_per_box: float) -> int:
    n = float(elements_per_box)
    return int(TETS_VOLUME * n ** 3 + TETS_SURFACE * grains ** (1 / 3) * n ** 2)


def _processes(cfg) -> int:
    """Processes that each hold an RVE: this one, and the unloading workers when there are."""
    workers = cfg.simulation.unloading.workers
    if workers == 0:
        workers = os.cpu_count() or 1
    return 1 if workers == 1 else 1 + workers


def estimate(cfg, packing=None) -> SizeEstimate:
    """The run's size for ``cfg``: from ``packing`` when it exists (mesh, simulate), else from
    the config's grain count (build, pack; a lower bound for polydisperse gradings)."""
    n = cfg.mesh.elements_per_box
    if packing is not None:
        grains = packing.n
        box_over_d = packing.box_length / (2.0 * float(packing.radii.min()))
    else:
        grains = cfg.packing.grains
        box_over_d = (grains * math.pi / 6.0 / DENSEST_FRACTION) ** (1 / 3)
    needed = math.ceil(cfg.mesh.min_elements_across * box_over_d)
    n_eff = max(n, needed) if math.isfinite(needed) else n
    tets = estimate_tets(grains, n_eff)
    return SizeEstimate(grains=grains, elements_per_box=int(n_eff), tets=tets,
                        bytes=int(_processes(cfg) * (BASE_BYTES + BYTES_PER_TET * tets)))


def check_run_size(cfg, packing=None, *, what: str = "run", memory: int | None = None
                   ) -> SizeEstimate:
    """The :func:`estimate`, or one :class:`SizeError` line when it needs more than
    ``MEMORY_FRACTION`` of the machine's memory (``memory``, default :func:`machine_memory`),
    giving the estimate and how to override it."""
    est = estimate(cfg, packing)
    memory = machine_memory() if memory is None else memory
    if memory is None:
        return est
    allowed = MEMORY_FRACTION * memory
    if est.bytes > allowed:
        fit = max(0, int((allowed / _processes(cfg) - BASE_BYTES) / BYTES_PER_TET))
        raise SizeError(
            f"{what}: {est.describe()} (estimated), more than {MEMORY_FRACTION:.0%} of this "
            f"machine's {_gib(memory)}; about {fit:,} tets fit: lower mesh.elements_per_box or "
            f"packing.grains (or simulation.unloading.workers), or pass {OVERRIDE} to run "
            "anyway")
    return est
