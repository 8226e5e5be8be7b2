"""The unloading branches (and the triaxial tests) of one build as tasks of a Dask cluster
(``build --scheduler``).

After the loading, each ρmax's checkpoint goes to a worker with the RVE (no shared disk); the
worker runs the branch on one thread in a temporary folder of its own and sends the branch
back, which is written to the work folder here as a local run writes it. The densest branches
(the costliest) have the highest priority. The kernel chunks are fixed to the ones this
machine's run would use, so a worker with another core count gives the same branches (the
chunks, not the threads, fix the sums). A branch running when the build is interrupted starts
again on ``--resume``: its partial checkpoints stay on the worker.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from ..errors import UserError
from ..fem.solver import kernel_chunks, limit_to_one_thread
from . import interrupt
from . import unloading as unloading_methods
from .rve import RunContext
from .unloading import NoBranch, UnloadingJob


def connect(address: str, option: str = "--scheduler"):
    """A ``dask.distributed.Client`` of the scheduler at ``address``, or one clear line."""
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover - dask is a dependency
        raise UserError(f"{option}: needs dask.distributed (pip install "
                        "'dask[distributed]')") from None
    try:
        return Client(address, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(f"{option}: cannot connect to the Dask scheduler at {address} "
                        f"({type(exc).__name__}: {str(exc).splitlines()[0][:160]})") from None


def unload_task(ctx: RunContext, rho_max: float, checkpoint: bytes):
    """On a worker: the branch from the ρmax state ``checkpoint`` (the file's bytes), as
    ``("branch", Branch)`` or ``("none", reason)``."""
    limit_to_one_thread()
    with tempfile.TemporaryDirectory(prefix="porous-eos-unloading-") as tmp:
        path = Path(tmp) / "rho_max.h5"
        path.write_bytes(checkpoint)
        try:
            return "branch", unloading_methods.unload(ctx, UnloadingJob(rho_max, path))
        except NoBranch as exc:
            return "none", str(exc)


def unload_on_cluster(address: str, ctx: RunContext, jobs: list, todo: list):
    """Yield ``((k, rho_max), result)`` as the cluster finishes the branches of ``jobs``
    (UnloadingJob, done file) at the peaks ``todo`` ((k, rho_max)); a worker's exception is
    raised here. A signal to this process cancels what is left (interrupt.check)."""
    checkpoints = [Path(job.checkpoint) for job, _ in jobs]
    yield from run_on_cluster(address, ctx, unload_task, checkpoints, todo,
                              ("branch", "branches"))


def triaxial_task(ctx: RunContext, rho_max: float, checkpoint: bytes):
    """On a worker: the triaxial test from the ρmax state ``checkpoint`` (the file's bytes),
    as a TriaxialTest, or the reason there is none (triaxial.py)."""
    from .triaxial import NoTest, triaxial_test

    limit_to_one_thread()
    with tempfile.TemporaryDirectory(prefix="porous-eos-triaxial-") as tmp:
        path = Path(tmp) / "rho_max.h5"
        path.write_bytes(checkpoint)
        t0 = time.perf_counter()
        try:
            test = triaxial_test(ctx, rho_max, path)
        except NoTest as exc:
            return str(exc)
        test.attrs["wall_time_s"] = time.perf_counter() - t0
        return test


def run_on_cluster(address: str, ctx: RunContext, task, checkpoints: list, todo: list,
                   what: str):
    """Yield ``((k, rho_max), result)`` as the cluster finishes ``task(ctx, rho_max,
    checkpoint bytes)`` for each of ``checkpoints`` at the peaks ``todo`` ((k, rho_max)),
    densest first; a worker's exception is raised here. A signal to this process cancels
    what is left (interrupt.check). ``what``: (one, several) tasks' name in the messages."""
    from dask.distributed import as_completed

    fem = ctx.cfg.fem
    pinned = RunContext(ctx.mesh, ctx.cfg.replace(
        {"fem": {"threads": kernel_chunks(len(ctx.mesh.tets), fem)}}), ctx.material,
        ctx.initial_density)
    client = connect(address)
    try:
        shared = client.scatter(pinned, broadcast=True)
        futures = {}
        for rank, i in enumerate(sorted(range(len(todo)), key=lambda i: -todo[i][1])):
            future = client.submit(task, shared, todo[i][1], checkpoints[i].read_bytes(),
                                   pure=False, priority=len(todo) - rank)
            futures[future] = todo[i]
        finished = as_completed(list(futures))
        left = len(futures)
        try:
            while not finished.is_empty():
                if not finished.has_ready():
                    time.sleep(0.2)   # polled, so that a signal here is seen
                for future in finished.next_batch(block=False):
                    left -= 1
                    yield futures[future], future.result()
                interrupt.check(lambda: f"while the cluster at {address} ran {left} more "
                                        f"{what[0] if left == 1 else what[1]}")
        finally:
            for future in futures:
                future.cancel()
    finally:
        client.close()
