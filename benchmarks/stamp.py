"""The context every printed figure needs: date, commit and the machine's load.

The benchmarks import it as ``from stamp import stamp`` (a script's folder is on sys.path)."""

from __future__ import annotations

import os
from datetime import datetime, timezone

from porous_eos.studies.cache import source_commit


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f} on {os.cpu_count()} cores"


def stamp() -> str:
    """Date (UTC), commit and load average of this run."""
    return f"{datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, commit {source_commit()}, {load()}"
