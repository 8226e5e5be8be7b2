"""Stopping a long run cleanly on SIGINT (Ctrl-C) or SIGTERM (a batch system's kill).

The signal handler does no I/O: inside the simulation (:func:`deferred`) it only notes the
signal; the loading run looks at the note between its chunks of steps and an unloading between
its stairs, saves a checkpoint there (the same one a periodic checkpoint would be, so that
``--resume`` continues bit for bit) and raises :class:`~porous_eos.errors.Interrupted` with
where it stopped. Elsewhere (packing, meshing, fitting: nothing to checkpoint, and every output
is written atomically) and on a second signal the handler raises at once. The unloading worker
processes see the main process's signal through a shared integer (:func:`shared_flag`), and
their own SIGINT (a terminal's Ctrl-C reaches the whole process group) like the main process.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time

from ..errors import Interrupted

SIGNALS = (signal.SIGINT, signal.SIGTERM)

#: the signal received (its number), 0 while none
_received = 0
#: > 0 while the run stops itself at its next checkpoint
_deferred = 0
#: what the run is doing (for a signal outside the deferred sections)
_stage = ""
#: a multiprocessing integer shared with the unloading workers (signal number, 0 while none)
_shared = None
_installed = False


def requested() -> int:
    """The signal that asks the run to stop (0: none)."""
    if _received:
        return _received
    return int(_shared.value) if _shared is not None else 0


def _handler(signum, frame):
    global _received
    first = not _received
    _received = _received or signum
    if _shared is not None:
        _shared.value = _received
    if first and _deferred:
        return
    where = "again: stopped at once" if not first else (f"while {_stage}" if _stage else "")
    raise Interrupted(signum, where)


@contextlib.contextmanager
def catch_signals():
    """SIGINT and SIGTERM handled as the module says, for the duration (the previous handlers
    back afterwards); a nested use installs the handlers again (gmsh, when it meshes in this
    process, puts SIGTERM back to its default), threads other than the main one change
    nothing."""
    global _installed, _received, _stage
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _installed:
        for s in SIGNALS:
            signal.signal(s, _handler)
        yield
        return
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    _received, _stage, _installed = 0, "", True
    for s in SIGNALS:
        signal.signal(s, _handler)
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        _installed, _stage, _received = False, "", 0


def stage(name: str) -> None:
    """Name what the run is doing now (said when a signal stops it there)."""
    global _stage
    _stage = name


@contextlib.contextmanager
def deferred():
    """A signal only asks the run to stop at its next checkpoint (see :func:`check`)."""
    global _deferred
    _deferred += 1
    try:
        yield
    finally:
        _deferred -= 1


def check(where) -> None:
    """Raise Interrupted (``where()`` says where) when a signal asked the run to stop."""
    signum = requested()
    if signum:
        raise Interrupted(signum, where())


def shared_flag(mp_context):
    """The integer the unloading workers read the main process's signal from (raw shared
    memory: the handler writes it without a lock)."""
    global _shared
    _shared = mp_context.RawValue("i", int(_received))
    return _shared


def release_shared_flag() -> None:
    global _shared
    _shared = None


#: how often a pool worker checks that the process that started it is still there (s)
ORPHAN_POLL_SECONDS = 1.0


def exit_with_parent(parent: int) -> None:
    """Make this pool worker exit once the process ``parent`` that started it is gone. A
    process killed by SIGKILL never shuts its pool down: without this its workers would run
    their simulations on, orphaned, holding the cores."""
    threading.Thread(target=_exit_when_orphaned, args=(parent,), daemon=True,
                     name="exit-with-parent").start()


def _exit_when_orphaned(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(ORPHAN_POLL_SECONDS)
    os._exit(1)


def worker_init(flag, parent: int) -> None:
    """Initializer of an unloading worker process: one kernel thread, the main process's
    signal read from ``flag``, the worker's own SIGINT/SIGTERM noted (never raised at once: a
    worker stops at its next stair), and gone once the build's process ``parent`` is."""
    from ..fem.solver import limit_to_one_thread

    global _shared, _deferred, _installed
    limit_to_one_thread()
    exit_with_parent(parent)
    _shared, _deferred, _installed = flag, 1, True
    for s in SIGNALS:
        signal.signal(s, _handler)


def in_worker_processes(workers: int, tasks, on_done) -> None:
    """Run ``tasks`` ([(label, function, args)], started in this order) in ``workers``
    spawned processes of one kernel thread each that see this process's stop signal
    (worker_init); ``on_done(label, get)`` as each ends, ``get()`` giving its result or
    raising its exception. Spawn, not fork: the loading run has started numba's thread pool in
    this process. When ``on_done`` raises (a blow-up, a second signal), the tasks not started
    are not started."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    mp = multiprocessing.get_context("spawn")
    try:
        with ProcessPoolExecutor(workers, mp_context=mp, initializer=worker_init,
                                 initargs=(shared_flag(mp), os.getpid())) as ex:
            futures = {ex.submit(function, *args): label for label, function, args in tasks}
            try:
                for future in as_completed(futures):
                    on_done(futures[future], future.result)
            except BaseException:
                for future in futures:
                    future.cancel()
                raise
    finally:
        release_shared_flag()
