"""Write a mesh study's file, figure and report again from the result cache, without running
anything: for a study whose builds were run by a checkout whose source differs from this one
only outside the simulation (the cache key holds the source fingerprint of the checkout that
ran them). Every build must be in the cache; the report says which is not.

    python validation/mesh_study_from_cache.py --source OLD_CHECKOUT/ --preset draft \\
        --elements-per-box 12,16,24,32 --out draft_mesh.h5 [--config faceted.yaml]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", required=True,
                        help="the folder holding the porous_eos package that ran the builds")
    parser.add_argument("--preset", default="draft")
    parser.add_argument("--config", default=None)
    parser.add_argument("--elements-per-box", required=True)
    parser.add_argument("--cache", default=None, help="the result cache (default: the study's)")
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)

    fingerprint = subprocess.check_output(
        [sys.executable, "-c", "from porous_eos.studies.cache import source_fingerprint; "
                               "print(source_fingerprint())"],
        env={**os.environ, "PYTHONPATH": str(Path(args.source).resolve())}, text=True).strip()
    from porous_eos.studies import cache as cache_module
    cache_module.source_fingerprint = lambda: fingerprint   # the runs' source, not this one

    from porous_eos.studies.execute import DEFAULT_CACHE, Outcome
    from porous_eos.studies.inputs import resolve_study_config
    from porous_eos.studies.mesh_convergence import finish_mesh_study, mesh_tasks
    from porous_eos.studies.realizations import common_peaks

    sizes = [int(n) for n in args.elements_per_box.split(",")]
    cfg, _ = resolve_study_config(args.preset, args.config, {})
    store = cache_module.ResultCache(args.cache or DEFAULT_CACHE)

    class FromCache:   # the runner's interface, answering from the cache only
        def run(self, tasks, desc=""):
            outcome = Outcome()
            for task in tasks:
                result = store.get(task.key)
                if result is None:
                    outcome.failures[task.name] = "not in the cache"
                else:
                    outcome.results[task.name] = result
                    outcome.cached += 1
            return outcome

    runner = FromCache()
    peaks, packed = common_peaks(cfg, [cfg.packing.seed], runner, "mesh")
    tasks = mesh_tasks(cfg, sizes, peaks)
    outcome = runner.run(tasks)
    done = {n: outcome.results[t.name] for n, t in zip(sizes, tasks)
            if t.name in outcome.results}
    out = Path(args.out)
    report = finish_mesh_study(cfg, peaks, done, outcome, out, out.with_suffix(".png"))
    for line in report.lines:
        print(line)
    return 0 if report.complete else 3


if __name__ == "__main__":
    sys.exit(main())
