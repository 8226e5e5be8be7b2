"""The result cache of a study: one HDF5 file per finished task, keyed by a hash of what it ran.

A task's result is a tree of plain values (dicts, lists, arrays, numbers, strings, None) and
the project's models (Packing, Branch, Branches, EosTables); it is stored as nested HDF5 groups
(one dataset per leaf; each model in its own group, written and read by the model's HDF5 pair)
so that a cache file can be inspected with any HDF5 tool and loading it never runs code (unlike
a pickle from a shared folder).

The key is SHA-256 of (task kind, package version, a fingerprint of the package's source,
resolved config). The fingerprint (:func:`source_fingerprint`) makes an edited checkout (an
editable install keeps its version number while its physics changes) recompute instead of
reusing results of other code. Keys of the config that only say *how* a task runs, not *what*
it computes, are left out so that changing them keeps the cache: :data:`EXECUTION_ONLY_KEYS`.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
from pathlib import Path

import h5py
import numpy as np

from ..errors import FileFormatError
from ..io import atomic_h5

#: Config keys that do not change a task's result: the mesher's worker count and mesh cache, the
#: loading run's checkpoint interval (a resumed run is bit for bit the same).
EXECUTION_ONLY_KEYS = (("mesh", "processes"), ("mesh", "cache"), ("mesh", "cache_dir"),
                       ("simulation", "checkpoint_seconds"))

CACHE_FORMAT = "porous-eos-study-cache"


@functools.lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """SHA-256 of every Python source file of the package (names and contents)."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def source_commit() -> str:
    """The git commit of the package's checkout (``git describe``; a dirty tree says so), or
    "not a git checkout" for an installed package: what a result names as its code, beside the
    fingerprint."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    try:
        return subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty",
                               "--abbrev=12"], capture_output=True, text=True, timeout=10,
                              check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "not a git checkout"


def task_key(kind: str, config: dict) -> str:
    """Hash of the task kind, the package version and source, and the result-relevant config."""
    from .. import __version__
    relevant = copy.deepcopy(config)
    for section, key in EXECUTION_ONLY_KEYS:
        relevant.get(section, {}).pop(key, None)
    text = json.dumps({"kind": kind, "version": __version__, "source": source_fingerprint(),
                       "config": relevant}, sort_keys=True, default=float)
    return hashlib.sha256(text.encode()).hexdigest()


# ---- nested values <-> HDF5 -------------------------------------------------------------------

def _models() -> dict:
    """{name: (class, write(model, group), read(group) -> model)} of the models a result holds."""
    from ..branches import Branch, Branches
    from ..eos_tables import EosTables
    from ..packing.model import Packing
    return {"branch": (Branch, Branch.write_group, Branch.read_group),
            "branches": (Branches, Branches.write_groups, Branches.read_groups),
            "eos_tables": (EosTables, EosTables.write_groups, EosTables.read_groups),
            "packing": (Packing, Packing.write_group, Packing.read_group)}


def write_tree(parent: h5py.Group, name: str, value) -> None:
    """Store ``value`` (dict / list / tuple / array / number / str / None / a model) under
    ``name``."""
    model = next((key for key, (cls, _, _) in _models().items() if type(value) is cls), None)
    if model is not None:
        group = parent.create_group(name)
        group.attrs["node"] = "model"
        group.attrs["model"] = model
        _models()[model][1](value, group)
    elif isinstance(value, dict):
        group = parent.create_group(name, track_order=True)
        group.attrs["node"] = "dict"
        for key, item in value.items():
            write_tree(group, str(key), item)
    elif isinstance(value, (list, tuple)):
        group = parent.create_group(name)
        group.attrs["node"] = "tuple" if isinstance(value, tuple) else "list"
        for i, item in enumerate(value):
            write_tree(group, str(i), item)
    elif value is None:
        parent.create_dataset(name, data=h5py.Empty("f8")).attrs["node"] = "none"
    elif isinstance(value, str):
        parent.create_dataset(name, data=value).attrs["node"] = "str"
    elif isinstance(value, (bool, np.bool_)):
        parent.create_dataset(name, data=bool(value)).attrs["node"] = "bool"
    elif isinstance(value, (int, np.integer)):
        parent.create_dataset(name, data=int(value)).attrs["node"] = "int"
    elif isinstance(value, (float, np.floating)):
        parent.create_dataset(name, data=float(value)).attrs["node"] = "float"
    else:
        parent.create_dataset(name, data=np.asarray(value)).attrs["node"] = "array"


def read_tree(node):
    kind = node.attrs.get("node", "array")
    if kind == "model":
        return _models()[node.attrs["model"]][2](node, node.file.filename)
    if kind == "dict":
        return {key: read_tree(node[key]) for key in node}
    if kind in ("list", "tuple"):
        items = [read_tree(node[str(i)]) for i in range(len(node))]
        return tuple(items) if kind == "tuple" else items
    if kind == "none":
        return None
    value = node[()]
    if kind == "str":
        return value.decode() if isinstance(value, bytes) else str(value)
    if kind == "bool":
        return bool(value)
    if kind == "int":
        return int(value)
    if kind == "float":
        return float(value)
    return np.asarray(value)


class ResultCache:
    """Finished task results under ``folder`` (None: no cache, every lookup misses)."""

    def __init__(self, folder: str | Path | None):
        self.folder = Path(folder).expanduser() if folder else None

    def _file(self, key: str) -> Path:
        return self.folder / f"task-{key[:40]}.h5"

    def get(self, key: str):
        """The stored result, or None (no cache, not there, unreadable, another key)."""
        if self.folder is None:
            return None
        path = self._file(key)
        if not path.exists():
            return None
        try:
            with h5py.File(path, "r") as f:
                if f.attrs.get("key") != key:
                    return None
                return read_tree(f["result"])
        except (OSError, KeyError, ValueError, FileFormatError):
            return None   # a damaged entry only costs its recomputation

    def put(self, key: str, name: str, kind: str, result) -> None:
        if self.folder is None:
            return
        from .. import __version__
        try:
            with atomic_h5(self._file(key)) as f:
                f.attrs["format"] = CACHE_FORMAT
                f.attrs["key"] = key
                f.attrs["task"] = name
                f.attrs["kind"] = kind
                f.attrs["package_version"] = __version__
                write_tree(f, "result", result)
        except OSError:
            pass   # a cache that cannot be written only costs time on the next run
