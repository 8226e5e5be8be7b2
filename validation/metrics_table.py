#!/usr/bin/env python3
"""One markdown table of several validations against SJOBO (`porous-eos validate` folders'
metrics.json): the loading's relative error at SJOBO's five measured points and its RMS, and
c(ρmax)'s at the five measured sound-speed points, one row per folder.

    python validation/metrics_table.py smooth_L24/ "smooth, L/24" rough_L24/ "rough, L/24"
    python validation/metrics_table.py --c-points 2086.3,2146.8,2300.0 ...

``--c-points``: only these sound-speed columns (a run without a branch near a point has there
only the interpolation between its neighbours).
"""

import json
import sys
from pathlib import Path


def _cell(value) -> str:
    return "—" if value is None else f"{100 * value:+.1f} %".replace("-", "−")


def table(folders_and_labels, c_points=None) -> str:
    rows = []
    header = None
    for folder, label in folders_and_labels:
        metrics = json.loads((Path(folder) / "metrics.json").read_text())
        loading, sound = metrics["loading_rel_error"], metrics["sound_speed_rel_error"]
        if header is None:
            header = list(loading), [k for k in sound
                                     if c_points is None or float(k) in c_points]
        rows.append([label] + [_cell(loading.get(k)) for k in header[0]]
                    + [_cell(metrics["loading_rms_rel_error"]).lstrip("+")]
                    + [_cell(sound.get(k)) for k in header[1]])
    names = (["case"] + [f"P at {float(k):.0f}" for k in header[0]] + ["P RMS"]
             + [f"c at {float(k):.0f}" for k in header[1]])
    lines = ["| " + " | ".join(names) + " |", "|" + "---|" * len(names)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    c_points = None
    if args[:1] == ["--c-points"]:
        try:
            c_points = {float(v) for v in args[1].split(",")}
        except (IndexError, ValueError):
            print("metrics_table: --c-points takes comma-separated densities (kg/m^3)",
                  file=sys.stderr)
            return 2
        args = args[2:]
    if not args or len(args) % 2:
        print("usage: metrics_table.py FOLDER LABEL [FOLDER LABEL ...]", file=sys.stderr)
        return 2
    try:
        print(table(zip(args[::2], args[1::2]), c_points))
    except (OSError, KeyError, json.JSONDecodeError) as exc:
        print(f"metrics_table: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
