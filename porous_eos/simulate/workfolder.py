"""The work folder beside the output (``<out>.work/``): everything a long run must not lose, and
the only place that knows its file names::

    run.json                 what the folder belongs to (hashes of mesh + physics settings)
    loading_latest.h5        the loading run's last periodic checkpoint (state + history so far)
    loading_failed.h5        the state a failed loading run stopped in, to look at (never resumed)
    rho_max_<k>.h5           the state at the k-th peak density (start of unloading k)
    unloading_<k>.h5         the finished unloading branch k (or why there is none)
    unloading_<k>_partial.h5 a quasi-static branch checkpointed between its stairs
    triaxial_<k>.h5          the finished triaxial test at the k-th peak (or why there is none;
                             simulation.strength, triaxial.py), keyed by its settings

A killed run started again with ``resume=True`` continues the loading run from its last
checkpoint and skips the unloadings already done; the solver restarts bit for bit, and loading
runs in fixed chunks of steps, so a resumed run gives the same curves as an uninterrupted one.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import socket
import time
from pathlib import Path

import h5py
import numpy as np

from ..branches import Branch
from ..errors import UserError
from ..fem.state import FemState, StepRows
from ..io import atomic_h5, atomic_path, creating_in

#: the clock that times the periodic checkpoints (a module attribute so tests can drive it)
_clock = time.monotonic

#: settings that change no curve (how often to checkpoint, what to write besides)
_NOT_IN_KEYS = ("checkpoint_seconds", "snapshots")
#: unloading settings that change no curve (how many processes share the unloadings)
_UNLOADING_NOT_IN_KEYS = ("workers",)
#: fem settings that change no curve (the bound that stops a run whose energy goes wrong)
_FEM_NOT_IN_KEYS = ("max_energy_error",)


def run_keys(mesh, cfg) -> tuple[str, str]:
    """Hashes of everything that changes the simulated curves: (loading key: the mesh and the
    physics settings but the ``simulation.unloading`` section; unloading key: that too)."""
    h = hashlib.sha256()
    for a in (mesh.nodes, mesh.tets, mesh.tet_body):
        h.update(np.ascontiguousarray(a).tobytes())
    physics = {k: cfg.to_dict()[k] for k in ("material", "fem", "contact", "simulation")}
    sim = {k: v for k, v in physics.pop("simulation").items() if k not in _NOT_IN_KEYS}
    unloading = {k: v for k, v in sim.pop("unloading").items()
                 if k not in _UNLOADING_NOT_IN_KEYS}
    # the triaxial tests start from the loading's states: they key their own files
    sim.pop("strength", None)
    physics["simulation"] = sim
    physics["fem"] = {k: v for k, v in physics["fem"].items() if k not in _FEM_NOT_IN_KEYS}
    h.update(json.dumps(physics, sort_keys=True).encode())
    loading = h.hexdigest()[:20]
    h.update(json.dumps(unloading, sort_keys=True).encode())
    return loading, h.hexdigest()[:20]


#: the lock file in a build's work folder (held while a build runs; see :func:`locked`)
LOCK_NAME = ".lock"


@contextlib.contextmanager
def locked(folder: Path, out: Path):
    """Hold the lock of the work folder ``folder`` (created if missing) of the build writing
    ``out``: a second build with the same --out is refused with one line naming the process
    that holds it. fcntl.flock: the kernel drops the lock when its process ends, however it
    ends (a stale lock file from a killed run locks nothing)."""
    import fcntl

    folder = Path(folder)
    with creating_in(folder, f"the work folder of {out}"):
        folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(folder / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "another process"
        os.close(fd)
        if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
            raise
        raise UserError(f"{out}: another run with this --out is running ({holder} holds "
                        f"{folder / LOCK_NAME}); wait for it to end or choose another "
                        "--out") from None
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"PID {os.getpid()} on {socket.gethostname()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)


def holds_work(folder: Path) -> bool:
    """Whether the work folder holds anything of a run (its lock file aside)."""
    return Path(folder).is_dir() and any(p.name != LOCK_NAME for p in Path(folder).iterdir())


class CheckpointClock:
    """When the next periodic checkpoint is due: ``seconds`` of wall clock after the last."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        self.last = _clock()

    def due(self) -> bool:
        return _clock() - self.last > self.seconds

    def saved(self) -> None:
        self.last = _clock()


class WorkFolder:
    """The simulation's work folder, marked with the run's keys (run.json). Other physics or
    mesh: refused. Only other unloading settings (``simulation.unloading``) with --resume: the
    loading and its checkpoints are kept and the unloadings run again."""

    def __init__(self, path: Path, keys: tuple[str, str], resume: bool, log=print):
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        marker = self.path / "run.json"
        loading_key, unloading_key = self.keys = keys
        if marker.exists():
            stored = json.loads(marker.read_text())
            if stored.get("loading_key") != loading_key:
                raise UserError(f"{self.path}: holds a run of other settings (key "
                                f"{stored.get('loading_key', stored.get('key'))}, this run "
                                f"{loading_key}); delete the folder or choose another --out")
            if not resume:
                for f in self.path.glob("*.h5"):
                    f.unlink()
            elif stored.get("unloading_key") != unloading_key:
                old = sorted(self.path.glob("unloading_*.h5"))
                log(f"{self.path}: other unloading settings (simulation.unloading): the "
                    f"loading run is kept, {len(old)} unloading file(s) of the old settings "
                    "are removed and the unloadings run again")
                for f in old:
                    f.unlink()
        with atomic_path(marker) as tmp:
            tmp.write_text(json.dumps({"loading_key": loading_key,
                                       "unloading_key": unloading_key}) + "\n")

    @property
    def loading_latest(self) -> Path:
        return self.path / "loading_latest.h5"

    @property
    def loading_failed(self) -> Path:
        """Where a loading run that had to stop leaves its last state: loading_latest keeps
        the last good checkpoint, which a resume with other settings continues from."""
        return self.path / "loading_failed.h5"

    def peak_state(self, k: int) -> Path:
        """The state at the k-th peak density."""
        return self.path / f"rho_max_{k}.h5"

    def branch(self, k: int) -> Path:
        """The finished unloading branch k."""
        return self.path / f"unloading_{k}.h5"

    def partial_branch(self, k: int) -> Path:
        """Unloading branch k checkpointed between its stairs."""
        return self.path / f"unloading_{k}_partial.h5"

    def triaxial_test(self, k: int) -> Path:
        """The finished triaxial test at the k-th peak density (simulate/triaxial.py)."""
        return self.path / f"triaxial_{k}.h5"


# ---- solver states ------------------------------------------------------------------------

def save_state(path: Path, solver, extra: dict, history: bool = True) -> None:
    """The solver's state (and its history rows unless ``history`` is False) with the
    attributes ``extra``."""
    with atomic_h5(path) as f:
        g = f.create_group("state")
        for name, a in solver.checkpoint().items():
            g.create_dataset(name, data=a)
        h = f.create_group("history")
        for name, a in (solver.history.arrays().items() if history else ()):
            h.create_dataset(name, data=a)
        f.create_dataset("density_scale", data=solver.density_scale)
        for key, value in extra.items():
            f.attrs[key] = value


def load_state(path: Path) -> tuple[FemState, StepRows, dict]:
    """(state, history rows, attributes with the tets' ``density_scale``) of :func:`save_state`."""
    with h5py.File(path, "r") as f:
        arrays = {}
        f["state"].visititems(lambda n, d: arrays.__setitem__(n, d[()])
                              if isinstance(d, h5py.Dataset) else None)
        rows = {n: list(d[()]) for n, d in f["history"].items()}
        extra = dict(f.attrs)
        if "density_scale" in f:
            extra["density_scale"] = f["density_scale"][()]
    # a checkpoint from before local damping existed: none was done
    if rows and "damping" not in rows:
        rows["damping"] = [0.0] * len(rows["time"])
    return FemState.from_arrays(arrays), StepRows(rows), extra


# ---- finished branches --------------------------------------------------------------------

def write_branch(path: Path, branch: Branch) -> None:
    with atomic_h5(path) as f:
        branch.write_group(f.create_group("unloading"))


def write_no_branch(path: Path, reason: str) -> None:
    """A finished unloading without a branch: the reason is kept, so that a resumed run does
    not redo it."""
    with atomic_h5(path) as f:
        f.attrs["no_branch"] = reason


def no_branch_reason(path: Path) -> str:
    """Why a finished unloading file holds no branch ('' when it holds one)."""
    with h5py.File(path, "r") as f:
        return str(f.attrs.get("no_branch", ""))


def read_branch(path: Path) -> Branch:
    with h5py.File(path, "r") as f:
        return Branch.read_group(f["unloading"], str(path))
