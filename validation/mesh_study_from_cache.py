"""Write a mesh study's file, figure and report again from the result cache, without running
anything: for a study whose builds were run by a checkout whose source differs from this one
only outside the simulation (the cache key holds the source fingerprint and the resolved config
of the checkout that ran them, so that checkout's code computes the keys). Every build must be
in the cache; the report says which is not.

    python validation/mesh_study_from_cache.py --source OLD_CHECKOUT/ --preset draft \\
        --elements-per-box 12,16,24,32 --out draft_mesh.h5 [--config faceted.yaml] \
        [--converged limit.h5]

``--converged``: also the tables extrapolated to h -> 0, as ``study mesh --converged`` writes
them, where the sizes are in the asymptotic range.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path


_KEYS_SCRIPT = """
import json, sys
from porous_eos.studies.cache import ResultCache
from porous_eos.studies.execute import DEFAULT_CACHE, Outcome
from porous_eos.studies.inputs import resolve_study_config
from porous_eos.studies.mesh_convergence import mesh_tasks
from porous_eos.studies.realizations import common_peaks
preset, config, sizes, cache = sys.argv[1:5]
cfg, _ = resolve_study_config(preset, config or None, {})
store = ResultCache(cache or DEFAULT_CACHE)

class FromCache:
    def run(self, tasks, desc=""):
        outcome = Outcome()
        for task in tasks:
            result = store.get(task.key)
            if result is not None:
                outcome.results[task.name] = result
        return outcome

peaks, _ = common_peaks(cfg, [cfg.packing.seed], FromCache(), "mesh")
sizes = [int(n) for n in sizes.split(",")]
builds = {n: t.key for n, t in zip(sizes, mesh_tasks(cfg, sizes, peaks))} if peaks else {}
print(json.dumps({"peaks": peaks, "builds": builds}))
"""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", required=True,
                        help="the folder holding the porous_eos package that ran the builds")
    parser.add_argument("--preset", default="draft")
    parser.add_argument("--config", default=None)
    parser.add_argument("--elements-per-box", required=True)
    parser.add_argument("--cache", default=None, help="the result cache (default: the study's)")
    parser.add_argument("--out", required=True)
    parser.add_argument("--converged", default=None,
                        help="also write the tables extrapolated to h -> 0 (an EOS file)")
    args = parser.parse_args(argv)

    # The task keys as the source that ran the builds made them: its config schema and its
    # source fingerprint (this checkout's may have keys that one did not know).
    keys = json.loads(subprocess.check_output(
        [sys.executable, "-c", _KEYS_SCRIPT, args.preset, args.config or "",
         args.elements_per_box, args.cache or ""],
        env={**os.environ, "PYTHONPATH": str(Path(args.source).resolve())}, text=True))

    from porous_eos.studies.cache import ResultCache
    from porous_eos.studies.execute import DEFAULT_CACHE, Outcome
    from porous_eos.studies.inputs import resolve_study_config
    from porous_eos.studies.mesh_convergence import finish_mesh_study

    cfg, _ = resolve_study_config(args.preset, args.config, {})
    store = ResultCache(args.cache or DEFAULT_CACHE)
    outcome = Outcome()
    done = {}
    for n, key in keys["builds"].items():
        result = store.get(key)
        if result is None:
            outcome.failures[f"mesh/elements_per_box={n}"] = "not in the cache"
        else:
            done[int(n)] = result
            outcome.cached += 1
    peaks = keys["peaks"]
    out = Path(args.out)
    report = finish_mesh_study(cfg, peaks, done, outcome, out, out.with_suffix(".png"),
                               converged=args.converged)
    for line in report.lines:
        print(line)
    return 0 if report.complete else 3


if __name__ == "__main__":
    sys.exit(main())
