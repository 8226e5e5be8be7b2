"""Faults in the middle of a build (issue 20, item 2): SIGINT / SIGTERM / SIGKILL at random
points of the loading and of the unloadings, then --resume, give the uninterrupted EOS file bit
for bit; a full disk at the final write keeps the work folder; a numerical blow-up or an energy
balance past fem.max_energy_error stops with step, density and element, keeps the finished
branches and writes no table; a second build with the same --out is refused while the first
runs.

One tiny build (12 grains, 7 elements per box, 2 unloadings, ~7 s on 2 cores) is the model of
every test; the uninterrupted reference is built once per module, in a subprocess like the
others (the real entry point, the real signals), and keeps its work folder for the tests that
start from a finished simulation."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from porous_eos.cli import cli

pytestmark = pytest.mark.slow

TINY = """\
packing:
  grains: 12
mesh:
  elements_per_box: 7
  cache: false
  processes: 1
simulation:
  strain_rate: 4.0e+4
  unloadings: 2
  checkpoint_seconds: {checkpoint_seconds}
  unloading:
    workers: {workers}
"""

#: attributes and datasets that hold wall-clock times (or the date) or the memory a process
#: took: never bit for bit
TIMING = ("wall_time", "created", "stats", "peak_memory")


def _config(folder: Path, workers: int = 1, checkpoint_seconds: int = 1) -> Path:
    path = folder / f"tiny_{workers}_{checkpoint_seconds}.yaml"
    path.write_text(TINY.format(workers=workers, checkpoint_seconds=checkpoint_seconds))
    return path


def _command(config: Path, out: Path, *extra) -> list:
    return [sys.executable, "-m", "porous_eos.cli", "build", "--config", str(config),
            "--out", str(out), *extra]


def _contents(path: Path) -> dict:
    """Every dataset and attribute of an HDF5 file but the timing ones, by name."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if any(t in name for t in TIMING):
                return
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
            for key, value in obj.attrs.items():
                if key == "config":   # how often to checkpoint changes no curve
                    value = re.sub(r"checkpoint_seconds: \S+", "", value)
                if not any(t in key for t in TIMING):
                    out[f"{name}@{key}"] = value
        visit("", f)
        f.visititems(visit)
    return out


def assert_same_eos_file(a: Path, b: Path):
    x, y = _contents(a), _contents(b)
    assert sorted(x) == sorted(y)
    assert len([k for k in x if k.startswith(("table/", "unloading/", "loading/"))]) > 20
    differ = [k for k in x if not np.array_equal(np.asarray(x[k]), np.asarray(y[k]))]
    assert not differ, differ


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reference")
    out = folder / "ref.h5"
    done = subprocess.run(_command(_config(folder), out, "--keep-work"), capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return out


def _work_of_reference(reference: Path, folder: Path, drop=()) -> Path:
    """The reference's work folder copied as that of ``folder / "o.h5"``, without ``drop``."""
    work = folder / "o.h5.work"
    shutil.copytree(reference.with_name(reference.name + ".work"), work,
                    ignore=shutil.ignore_patterns(".lock"))
    for name in drop:
        (work / "simulation" / name).unlink()
    return work


def _wait_for(path: Path, process, timeout=120.0):
    end = time.monotonic() + timeout
    while not path.exists():
        assert process.poll() is None, "the build ended before the kill point"
        assert time.monotonic() < end, f"{path} never appeared"
        time.sleep(0.02)


#: (signal, the work-folder file whose appearance starts the random delay, the delay in s,
#: where the run is then): two in the loading, two in the unloadings. SIGINT and SIGTERM under
#: simulation.checkpoint_seconds 600 (no periodic checkpoint: what resumes is the one the
#: signal saved), SIGKILL under 1 (the periodic ones)
rng = random.Random(20)
KILL_POINTS = [
    (signal.SIGINT, "run.json", rng.uniform(0.3, 0.9), "in the loading run"),
    (signal.SIGKILL, "rho_max_0.h5", rng.uniform(0.0, 0.5), None),
    (signal.SIGTERM, "rho_max_1.h5", rng.uniform(0.2, 1.0), "in unloading"),
    (signal.SIGINT, "unloading_0.h5", rng.uniform(0.0, 0.3), "in unloading 2/2"),
]


@pytest.mark.parametrize("signum, after, delay, where", KILL_POINTS,
                         ids=[f"{s.name}-after-{f}" for s, f, _, _ in KILL_POINTS])
def test_a_build_killed_at_a_random_point_resumes_to_the_same_eos_file(
        reference, tmp_path, signum, after, delay, where):
    """SIGINT/SIGTERM: one line saying where the run stopped and the --resume command, exit
    128 + the signal; SIGKILL: nothing said. Either way --resume finishes the uninterrupted
    file bit for bit."""
    config = _config(tmp_path, checkpoint_seconds=1 if signum == signal.SIGKILL else 600)
    out = tmp_path / "o.h5"
    with open(tmp_path / "stderr.txt", "w") as err:
        process = subprocess.Popen(_command(config, out), stdout=subprocess.DEVNULL, stderr=err)
        try:
            _wait_for(tmp_path / "o.h5.work" / "simulation" / after, process)
            time.sleep(delay)
            assert process.poll() is None, "the build ended before the kill point"
            process.send_signal(signum)
            code = process.wait(timeout=120)
        finally:
            if process.poll() is None:
                process.kill()
    said = [line for line in (tmp_path / "stderr.txt").read_text().replace("\r", "\n")
            .splitlines() if line.startswith("interrupted")]
    assert not out.exists()
    if signum == signal.SIGKILL:
        assert code == -signal.SIGKILL and said == []
    else:
        assert code == 128 + signum
        assert len(said) == 1, said
        line = said[0]
        assert line.startswith(f"interrupted by {signum.name} {where}"), line
        # a stair's checkpoint, or the stop between two branches when the delay outlasts a
        # branch (a fast machine: seen once in CI, "in unloading 2/2 ... before it started")
        assert "kg/m^3" in line and ("checkpointed" in line or "before it started" in line), \
            line
        assert line.endswith(f"resume with: porous-eos build --config {config} --out {out} "
                             "--resume"), line
        _assert_checkpointed_where_it_says(line, tmp_path / "o.h5.work" / "simulation")
    resumed = subprocess.run(_command(config, out, "--resume"), capture_output=True, text=True,
                             timeout=300)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    step = re.search(r"in the loading run at step (\d+),", said[0] if said else "")
    if step:   # the loading resumes from the checkpoint saved where the signal stopped it
        assert f"resuming the loading run at step {step.group(1)}," in resumed.stdout
    assert_same_eos_file(out, reference)


def _assert_checkpointed_where_it_says(line: str, work: Path):
    """Each unloading the line says was stopped after n stairs has its partial file of n."""
    for k, n in re.findall(r"unloading (\d)/2 from ρmax [\d.]+ kg/m\^3 at ρ [\d.]+ kg/m\^3 "
                           r"after (\d+) stairs?, checkpointed", line):
        with h5py.File(work / f"unloading_{int(k) - 1}_partial.h5", "r") as f:
            assert len(json.loads(f.attrs["stairs"])["rows"]) - 1 == int(n), line
    if "in unloading" in line:
        assert "checkpointed" in line or "before it started" in line, line


def test_unloading_workers_stop_at_their_next_stair_on_sigterm(tmp_path):
    """With simulation.unloading.workers 2 a SIGTERM to the build stops both worker processes
    at a checkpoint (each branch's *_partial.h5, or not started) and leaves none running."""
    config, out = _config(tmp_path, workers=2, checkpoint_seconds=600), tmp_path / "o.h5"
    work = tmp_path / "o.h5.work" / "simulation"
    process = subprocess.Popen(_command(config, out), stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(work / "rho_max_1.h5", process)
        time.sleep(2.0)   # the workers start (spawn) and take their first stairs
        children = subprocess.run(["pgrep", "-P", str(process.pid)], capture_output=True,
                                  text=True).stdout.split()
        assert len(children) >= 2     # the two workers (and multiprocessing's tracker)
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 143, stderr[-2000:]
    line = [x for x in stderr.replace("\r", "\n").splitlines() if x.startswith("interrupted")]
    # both branches run at once: each is listed, checkpointed or not yet started (unless it
    # finished: then the count says so)
    assert len(line) == 1 and re.search(r"in unloading [12]/2", line[0]), line
    listed = len(re.findall(r"unloading [12]/2 from", line[0]))
    assert f"({2 - listed} of 2 unloadings done)" in line[0], line
    _assert_checkpointed_where_it_says(line[0], work)
    end = time.monotonic() + 10
    while any(_alive(int(pid)) for pid in children) and time.monotonic() < end:
        time.sleep(0.05)
    assert not [pid for pid in children if _alive(int(pid))]
    assert not out.exists()


def test_unloading_workers_end_with_a_killed_build(tmp_path):
    """SIGKILL the build's process (no handler runs): the unloading pool's workers go too,
    within seconds, instead of running their branches on as orphans."""
    script = tmp_path / "build.py"
    script.write_text(
        "import os, time\n"
        "from porous_eos.simulate import interrupt\n"
        "def done(label, get):\n"
        "    print(get(), flush=True)\n"
        "if __name__ == '__main__':\n"
        "    interrupt.in_worker_processes(1, [('pid', os.getpid, ()), "
        "('branch', time.sleep, (120,))], done)\n")
    build = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        worker = int(build.stdout.readline())
        os.kill(build.pid, signal.SIGKILL)
        build.wait()
        end = time.monotonic() + 15
        while _alive(worker) and time.monotonic() < end:
            time.sleep(0.2)
        orphaned = _alive(worker)
        if orphaned:
            os.kill(worker, signal.SIGKILL)
        assert not orphaned, "the unloading worker outlived its build by 15 s"
    finally:
        if build.poll() is None:
            build.kill()


def _alive(pid: int) -> bool:
    """A process that runs (not gone, not a zombie)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):
        return False


def test_a_full_disk_at_the_eos_write_keeps_the_work_folder_and_resume_writes_it(
        reference, tmp_path, monkeypatch):
    """ENOSPC while the EOS file is written (at the end of a build resumed with every branch
    done): exit 2, one line saying the previous file and the checkpoints are intact; the
    previous file is unchanged, the work folder kept, and --resume (disk freed) writes the
    file without simulating again.

    Nothing is simulated in this (pytest's) process: numba's kernels compiled in a process
    and the same kernels loaded from its cache by another differ in the last bit of the
    energy sums (measured: 1e-16 relative, positions and pressures equal), so a branch run
    here could not equal the reference's from a subprocess bit for bit."""
    from porous_eos import table

    config, out = _config(tmp_path), tmp_path / "o.h5"
    _work_of_reference(reference, tmp_path)
    out.write_bytes(b"the previous EOS file")
    real = table.atomic_h5

    @contextlib.contextmanager
    def full_disk(path, mode="w"):
        with real(path, mode) as f:
            yield f
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(table, "atomic_h5", full_disk)
    result = CliRunner().invoke(cli, ["build", "--config", str(config), "--out", str(out),
                                      "--resume"])
    assert result.exit_code == 2, result.output
    assert "unloading" not in result.output   # every branch came from the work folder
    errors = [line for line in result.output.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1 and "disk is full" in errors[0], result.output
    assert "previous file is unchanged" in errors[0] and "checkpoints are intact" in errors[0]
    assert out.read_bytes() == b"the previous EOS file"
    work = tmp_path / "o.h5.work" / "simulation"
    assert {p.name for p in work.glob("*.h5")} >= {"loading_latest.h5", "rho_max_0.h5",
                                                   "rho_max_1.h5", "unloading_0.h5",
                                                   "unloading_1.h5"}
    assert not list(tmp_path.glob(".o.h5.*"))   # no temporary file left
    monkeypatch.setattr(table, "atomic_h5", real)
    result = CliRunner().invoke(cli, ["build", "--config", str(config), "--out", str(out),
                                      "--resume"])
    assert result.exit_code == 0, result.output
    assert "unloading 1/2 from" not in result.output   # the branches are not run again
    assert_same_eos_file(out, reference)


def _poison_the_second_branch(monkeypatch):
    """A NaN velocity in the first hold of the unloading from the higher ρmax (2820 kg/m^3)."""
    from porous_eos.simulate.unloading.equilibrium import DampedHold

    real = DampedHold.settle

    def poisoned(self, solver, *args):
        if solver.density() > 2500.0:
            solver.state.v[7, 0] = np.nan
        return real(self, solver, *args)

    monkeypatch.setattr(DampedHold, "settle", poisoned)


def test_a_blow_up_in_an_unloading_names_step_density_element_and_writes_no_table(
        reference, tmp_path, monkeypatch):
    """A NaN in the second unloading (the run resumed after the loading): one line naming the
    branch, the step, the density and the element; the first branch is kept, no EOS file."""
    config, out = _config(tmp_path), tmp_path / "o.h5"
    _work_of_reference(reference, tmp_path, drop=["unloading_0.h5", "unloading_1.h5"])
    _poison_the_second_branch(monkeypatch)
    result = CliRunner().invoke(cli, ["build", "--config", str(config), "--out", str(out),
                                      "--resume"])
    assert result.exit_code == 2, result.output
    errors = [line for line in result.output.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1, result.output
    line = errors[0]
    assert line.startswith("Error: unloading 2/2 from ρmax 2820.0 kg/m^3: simulation stopped "
                           "at step "), line
    assert " kg/m^3: element " in line and "NaN" in line, line
    assert not out.exists() and not list(tmp_path.glob(".o.h5.*"))
    work = tmp_path / "o.h5.work" / "simulation"
    assert (work / "unloading_0.h5").exists()       # the finished branch is kept
    assert not (work / "unloading_1.h5").exists()
    assert (work / "rho_max_1.h5").exists()         # and the checkpoint the broken one began at


def test_an_energy_balance_past_its_bound_stops_the_run_and_writes_no_table(tmp_path):
    """fem.max_energy_error (default 0.1, well above the < 0.6 % of the draft, CI and tiny
    builds, which pass with it): past it the run stops with the step, the density and the
    element, checked between the loading's chunks of steps."""
    config, out = _config(tmp_path), tmp_path / "o.h5"
    config.write_text(config.read_text() + "fem:\n  max_energy_error: 1.0e-4\n")
    result = CliRunner().invoke(cli, ["build", "--config", str(config), "--out", str(out)])
    assert result.exit_code == 2, result.output
    errors = [line for line in result.output.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1, result.output
    line = errors[0]
    assert line.startswith("Error: the loading run: simulation stopped at step "), line
    assert "energy balance error" in line and "fem.max_energy_error = 0.0001" in line
    assert " kg/m^3: element " in line
    assert not out.exists()
    # the failed state is kept to look at; the last good checkpoint is not overwritten by it,
    # so the run resumes with the bound raised (it is no run key)
    from porous_eos.simulate.workfolder import load_state
    work = tmp_path / "o.h5.work" / "simulation"
    failed_step = int(re.search(r"at step (\d+)", line).group(1))
    assert load_state(work / "loading_failed.h5")[0].step == failed_step
    latest = work / "loading_latest.h5"
    assert not latest.exists() or load_state(latest)[0].step < failed_step
    config.write_text(config.read_text().replace("max_energy_error: 1.0e-4",
                                                 "max_energy_error: 0.1"))
    result = CliRunner().invoke(cli, ["build", "--config", str(config), "--out", str(out),
                                      "--resume"])
    assert result.exit_code == 0, result.output
    assert out.exists()


def test_a_second_build_with_the_same_out_is_refused_while_the_first_runs(tmp_path):
    config, out = _config(tmp_path), tmp_path / "o.h5"
    lock = tmp_path / "o.h5.work" / ".lock"
    first = subprocess.Popen(_command(config, out), stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    try:
        end = time.monotonic() + 60
        while not (lock.exists() and lock.read_text().startswith("PID")):
            assert first.poll() is None and time.monotonic() < end
            time.sleep(0.02)
        for resume in ([], ["--resume"]):
            second = CliRunner().invoke(cli, ["build", "--config", str(config), "--out",
                                              str(out), *resume])
            assert second.exit_code == 2, second.output
            assert second.output.count("Error:") == 1
            assert f"another run with this --out is running (PID {first.pid} " in \
                second.output, second.output
        assert first.poll() is None     # the first one goes on, untouched
    finally:
        first.kill()
        first.wait()
    # the killed build's lock file is left, but locks nothing: --resume takes the folder over
    assert lock.exists()
    from porous_eos.simulate.workfolder import locked

    with locked(lock.parent, out):
        assert lock.read_text().startswith(f"PID {os.getpid()} ")


def test_simulate_holds_the_same_lock(tmp_path):
    """porous-eos simulate keeps a work folder too: a second run with its --out is refused."""
    from porous_eos.simulate.workfolder import locked

    out = tmp_path / "run.h5"
    packing = tmp_path / "p.h5"
    assert CliRunner().invoke(cli, ["pack", "--grains", "12", "--out", str(packing)]).exit_code == 0
    with locked(tmp_path / "run.h5.work", out):
        result = CliRunner().invoke(cli, ["simulate", str(packing), "--out", str(out)])
    assert result.exit_code == 2, result.output
    errors = [line for line in result.output.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1 and "another run with this --out is running" in errors[0]
    assert not out.exists()


def test_meshing_in_this_process_keeps_the_signal_handlers():
    """gmsh's C library puts SIGTERM and SIGPIPE back to their C defaults when it meshes in the
    calling process (mesh.processes: 1); the mesher restores Python's handlers, so a SIGTERM
    after meshing reaches the build's handler instead of killing the process."""
    script = """
import os, signal, sys
from porous_eos.config import load_config
from porous_eos.meshing import mesh_packing
from porous_eos.packing import pack
got = []
signal.signal(signal.SIGTERM, lambda signum, frame: got.append(signum))
cfg = load_config(overrides={"packing": {"grains": 12}, "mesh": {
    "elements_per_box": 7, "processes": 1, "cache": False}})
mesh_packing(pack(cfg.packing), cfg.mesh)
os.kill(os.getpid(), signal.SIGTERM)
sys.exit(0 if got == [signal.SIGTERM] else 1)
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, (done.returncode, done.stderr[-2000:])
