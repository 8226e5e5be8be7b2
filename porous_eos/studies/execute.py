"""Running a study's independent simulations: in this process, on a local process pool, or on a
Dask distributed cluster; with a result cache, a retry, and a report of what is missing.

A :class:`Task` is (name, resolved config dict, kind): the worker function
(:func:`porous_eos.studies.tasks.run_task`) rebuilds the config, builds in a temporary folder of
its own and returns the result as the project's models and plain numbers. :class:`TaskRunner`
runs a list of tasks and returns an :class:`Outcome`: the results by name, and one line per task
that did not finish.

Where the tasks run (:class:`ExecutionSettings`)
    ``workers == 1`` and no scheduler: one after the other in this process. ``workers > 1``: a
    ``concurrent.futures.ProcessPoolExecutor`` of that many ``spawn``-started processes (safe on
    every platform, no state inherited from the caller), kept for the runner's lifetime so that
    a calibration's successive batches reuse warm workers; each worker runs numba on one thread.
    ``scheduler``: the same tasks through ``dask.distributed.Client(address)``; results come
    back through the scheduler (no shared disk), one task per Dask worker thread.

Failures
    A task that raises is retried once, then reported by name with its error (the study goes
    on with the rest). A lost worker process counts as a failure of the tasks it held (the pool
    is started again for the retry; Dask reschedules on the remaining workers by itself). A
    :class:`~porous_eos.errors.UserError` (inputs that cannot be run: a target density below the
    initial density, an unreachable packing fraction, a simulation that stops) is deterministic
    and reported at once, without a retry that would only repeat it.

Cache
    Every finished result is stored under the cache folder by :func:`cache.task_key` (kind,
    package version and source fingerprint, resolved config); a rerun takes it from there and
    runs nothing again.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import re
import uuid
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

from ..errors import ConfigError, UserError
from .cache import ResultCache, task_key
from .tasks import KINDS, run_task

#: where results are cached when neither --cache nor studies.cache says otherwise
DEFAULT_CACHE = Path("~/.cache/porous-eos/studies")

#: keys of the optional ``studies:`` section of a --config file
STUDY_FILE_KEYS = ("workers", "scheduler", "cache")


def machine_cores() -> int:
    """Cores this process may use (the affinity mask where the platform has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


# ---- what to run -----------------------------------------------------------------------------

@dataclass(frozen=True)
class Task:
    """One simulation of a study: ``name`` (unique in the study, used in every report),
    ``config`` (a resolved config as a dict, Config.to_dict()), ``kind`` (a key of tasks.KINDS).
    """
    name: str
    config: dict = field(repr=False)
    kind: str

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"task {self.name!r}: kind {self.kind!r} is not one of "
                             f"{', '.join(KINDS)}")  # programming error

    @property
    def key(self) -> str:
        return task_key(self.kind, self.config)


@dataclass
class Outcome:
    """What a run of tasks gave: results and failures by task name, and where they came from."""
    results: dict = field(default_factory=dict)
    failures: dict = field(default_factory=dict)
    computed: int = 0     # tasks run now
    cached: int = 0       # tasks taken from the cache

    @property
    def complete(self) -> bool:
        return not self.failures

    def missing_lines(self) -> list[str]:
        return [f"missing: {name}: {reason}" for name, reason in self.failures.items()]


# ---- where to run it -------------------------------------------------------------------------

@dataclass(frozen=True)
class ExecutionSettings:
    workers: int
    scheduler: str | None = None
    cache_dir: Path | None = None
    progress: bool = True

    @classmethod
    def resolve(cls, workers=None, scheduler=None, cache=None, no_cache: bool = False,
                progress: bool = True, file_section: dict | None = None) -> "ExecutionSettings":
        """Command-line values (None = not given) over the ``studies:`` section of the config
        file over the defaults (all cores, local pool, ~/.cache/porous-eos/studies)."""
        section = dict(file_section or {})
        unknown = sorted(set(section) - set(STUDY_FILE_KEYS))
        if unknown:
            raise ConfigError(f"studies.{unknown[0]}: unknown key; allowed here: "
                              f"{', '.join(STUDY_FILE_KEYS)}")
        if workers is not None:
            workers = _positive_int(workers, "--workers")
        elif section.get("workers") is not None:
            workers = _positive_int(section["workers"], "studies.workers")
        else:
            workers = machine_cores()
        if scheduler is not None:
            scheduler = check_scheduler_address(scheduler, "--scheduler")
        elif section.get("scheduler"):
            scheduler = check_scheduler_address(section["scheduler"], "studies.scheduler")
        cache_dir = None if no_cache else Path(
            cache if cache is not None else section.get("cache") or DEFAULT_CACHE).expanduser()
        return cls(workers=workers, scheduler=scheduler, cache_dir=cache_dir, progress=progress)


def _positive_int(value, option: str) -> int:
    if isinstance(value, bool):
        raise ConfigError(f"{option}: {value} must be an integer >= 1")
    try:
        number = int(str(value).strip())
    except ValueError:
        raise ConfigError(f"{option}: {value!r} must be an integer >= 1") from None
    if number < 1:
        raise ConfigError(f"{option}: {number} must be an integer >= 1")
    return number


_ADDRESS = re.compile(r"^([a-z][a-z0-9+]*://)?[^\s:/]+(:\d+)?$|^inproc://\S+$")


def check_scheduler_address(address, option: str = "--scheduler") -> str:
    """A Dask scheduler address as the client takes it (tcp://host:8786, tls://..., host:port)."""
    text = str(address).strip()
    if not _ADDRESS.match(text):
        raise ConfigError(f"{option}: {text!r} is not a Dask scheduler address; expected "
                          "e.g. tcp://host:8786")
    return text


# ---- backends: each yields (task, result, exception) as tasks finish -----------------------------

class TaskLost(Exception):
    """The worker process running a task died (killed, out of memory, crashed)."""


class _InProcess:
    description = "this process (1 worker)"

    def run(self, tasks, function) -> Iterator:
        for task in tasks:
            try:
                yield task, function(task.kind, task.config, False), None
            except Exception as exc:  # reported with the task's name, never a traceback
                yield task, None, exc

    def close(self, wait: bool = True):
        pass


def start_worker(parent: int) -> None:
    """A local pool's worker: numba on one thread, and gone once the study's process ``parent``
    is (a killed study never shuts its pool down)."""
    from ..fem.solver import limit_to_one_thread
    from ..simulate.interrupt import exit_with_parent

    limit_to_one_thread()
    exit_with_parent(parent)


class _LocalPool:
    def __init__(self, workers: int):
        self.workers = workers
        self.description = f"a local pool of {workers} worker processes"
        self._pool = None

    def _executor(self):
        if self._pool is None:
            self._pool = cf.ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                initializer=start_worker, initargs=(os.getpid(),))
        return self._pool

    def run(self, tasks, function) -> Iterator:
        pool = self._executor()
        futures = {pool.submit(function, t.kind, t.config, True): t for t in tasks}
        broken = False
        try:
            for future in cf.as_completed(futures):
                task = futures[future]
                try:
                    yield task, future.result(), None
                except BrokenProcessPool:
                    broken = True
                    yield task, None, TaskLost("its worker process died (killed, out of "
                                               "memory or crashed)")
                except Exception as exc:
                    yield task, None, exc
        finally:
            if broken:  # a pool that lost a process takes no more work: start a new one
                pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None

    def close(self, wait: bool = True):
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)
            self._pool = None


class _Dask:
    def __init__(self, address: str):
        from ..simulate.cluster import connect

        self.client = connect(address)
        self.address = address

    @property
    def description(self) -> str:
        workers = self.client.scheduler_info().get("workers", {})
        threads = sum(w.get("nthreads", 1) for w in workers.values())
        return f"the Dask cluster at {self.address} ({len(workers)} workers, {threads} threads)"

    def run(self, tasks, function) -> Iterator:
        from dask.distributed import as_completed

        # a fresh key per submission: a retry must not find the failed attempt under its key
        futures = {}
        for task in tasks:
            key = f"{re.sub(r'[^A-Za-z0-9_.=-]+', '_', task.name)}-{uuid.uuid4().hex[:12]}"
            futures[self.client.submit(function, task.kind, task.config, True, key=key,
                                       pure=False)] = task
        try:
            for future in as_completed(list(futures)):
                task = futures[future]
                if future.status == "finished":
                    try:
                        yield task, future.result(), None
                    except Exception as exc:  # lost while gathering
                        yield task, None, exc
                elif future.status == "error":
                    yield task, None, future.exception()
                else:  # cancelled: the scheduler gave it up (e.g. every worker left)
                    yield task, None, TaskLost(f"the cluster gave it up ({future.status})")
        finally:
            for future in futures:
                future.release()

    def close(self, wait: bool = True):
        self.client.close()


# ---- the runner --------------------------------------------------------------------------------

def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    first = text[0] if text else ""
    if isinstance(exc, UserError):
        return first or type(exc).__name__
    return f"{type(exc).__name__}: {first}" if first else type(exc).__name__


class TaskRunner:
    """Runs lists of tasks with the given settings; a context manager (closes its workers).

    ``function`` is what a worker calls, ``function(kind, config, parallel) -> dict``; it must be
    importable by name in a worker process (the default, :func:`tasks.run_task`, is).
    """

    def __init__(self, settings: ExecutionSettings, log: Callable = print,
                 function: Callable = run_task):
        self.settings = settings
        self.log = log
        self.function = function
        self.cache = ResultCache(settings.cache_dir)
        if settings.scheduler:
            self._backend = _Dask(settings.scheduler)
        elif settings.workers > 1:
            self._backend = _LocalPool(settings.workers)
        else:
            self._backend = _InProcess()

    @property
    def description(self) -> str:
        return self._backend.description

    @property
    def parallel_slots(self) -> int:
        """How many tasks run at the same time (for sizing batches)."""
        if isinstance(self._backend, _Dask):
            workers = self._backend.client.scheduler_info().get("workers", {})
            return max(1, sum(w.get("nthreads", 1) for w in workers.values()))
        return self.settings.workers if isinstance(self._backend, _LocalPool) else 1

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *_):
        # after an error or Ctrl-C, do not wait for the simulations still running
        self.close(wait=exc_type is None)

    def close(self, wait: bool = True):
        self._backend.close(wait)

    def run(self, tasks: list[Task], desc: str = "tasks", announce: bool = True) -> Outcome:
        """Run ``tasks`` (names unique); results in the order of ``tasks``. ``announce``: log
        one line on what runs where (a calibration's many small batches do not)."""
        from tqdm import tqdm

        names = [t.name for t in tasks]
        if len(set(names)) != len(names):
            raise ValueError(f"task names must be unique: {names}")  # programming error
        outcome = Outcome()
        found, pending = {}, []
        for task in tasks:
            hit = self.cache.get(task.key)
            if hit is not None:
                found[task.name] = hit
            else:
                pending.append(task)
        outcome.cached = len(found)
        if pending and announce:
            self.log(f"{desc}: {len(tasks)} tasks, {len(found)} from the cache, "
                     f"{len(pending)} to run on {self.description}")
        done = dict(found)
        with tqdm(total=len(tasks), initial=len(found), desc=desc, unit="task",
                  disable=not self.settings.progress, leave=False) as bar:
            retry = []
            for attempt in (1, 2):
                batch, retry = (pending if attempt == 1 else retry), []
                for task, result, error in self._backend.run(batch, self.function):
                    if error is None:
                        done[task.name] = result
                        outcome.computed += 1
                        self.cache.put(task.key, task.name, task.kind, result)
                    elif attempt == 1 and not isinstance(error, UserError):
                        self.log(f"{task.name}: failed ({_reason(error)}); trying once more")
                        retry.append(task)
                        continue
                    else:
                        outcome.failures[task.name] = (
                            _reason(error) if attempt == 1 else f"failed twice: {_reason(error)}")
                    bar.update(1)
                if not retry:
                    break
        outcome.results = {name: done[name] for name in names if name in done}
        outcome.failures = {name: outcome.failures[name] for name in names
                            if name in outcome.failures}
        return outcome
