"""What every study takes: the resolved config (with the study's own default overrides), the
execution settings, and the comma-separated lists of its options; and what every study file
records (format, seed, the resolved config).

Precedence, lowest first::

    defaults  <-  preset  <-  the study's defaults  <-  --config file  <-  command-line options

The study's defaults (e.g. the size study's uniaxial loading at sigma_y = 200 MPa) sit above the
preset and below the user's file, so a user's file or option overrides them. A --config file may
carry a ``studies:`` section (``workers``, ``scheduler``, ``cache``) that only the study and
calibrate commands read; ``build`` never sees it.
"""

from __future__ import annotations

import datetime as _dt
import math
from dataclasses import dataclass
from pathlib import Path

from ..config import Config, load_config, merge
from ..config.files import read_config_file
from ..errors import ConfigError, UserError

STUDY_FORMAT = "porous-eos-study"
STUDY_FORMAT_VERSION = "1.0"


def resolve_study_config(preset: str, config_file: str | Path | None, overrides: dict,
                         study_defaults: dict | None = None) -> tuple[Config, dict]:
    """(config, the file's ``studies:`` section). ``overrides``: the command-line values that
    were given (nested dict, no None values)."""
    user: dict = {}
    if config_file is not None:
        user = read_config_file(config_file)
    section = user.pop("studies", None) or {}
    if not isinstance(section, dict):
        raise ConfigError(f"studies: {section!r} must be a mapping (workers, scheduler, cache)")
    data = merge(merge(study_defaults or {}, user), overrides)
    return load_config(preset, None, data), section


def parse_list(text: str, option: str, what: str, *, integer: bool = False,
               low: float | None = None, high: float | None = None) -> list:
    """'80, 640' -> [80, 640]; one clear line naming the option for anything else."""
    allowed = f"comma-separated {what}"
    if low is not None or high is not None:
        bounds = []
        if low is not None:
            bounds.append(f"> {low:g}")
        if high is not None:
            bounds.append(f"< {high:g}")
        allowed += " " + " and ".join(bounds)
    items = [part.strip() for part in str(text).split(",") if part.strip()]
    if not items:
        raise ConfigError(f"{option}: {text!r} is empty; expected {allowed}")
    values = []
    for item in items:
        try:
            value = float(item)
        except ValueError:
            raise ConfigError(f"{option}: {item!r} is not a number; expected {allowed}") \
                from None
        if integer:
            if not value.is_integer():
                raise ConfigError(f"{option}: {item!r} is not an integer; expected {allowed}")
            value = int(value)
        if not math.isfinite(value) or (low is not None and value <= low) or \
                (high is not None and value >= high):
            raise ConfigError(f"{option}: {item} is out of range; expected {allowed}")
        values.append(value)
    if len(set(values)) != len(values):
        raise ConfigError(f"{option}: {text!r} repeats a value; expected {allowed}, each once")
    return values


def check_out(out: str | Path, what: str = "study file", option: str = "--out") -> Path:
    out = Path(out)
    if out.suffix not in (".h5", ".hdf5"):
        raise UserError(f"{option}: {str(out)!r} must end in .h5 or .hdf5 (an HDF5 {what})")
    return out


def write_study_attrs(f, study: str, cfg: Config, *, study_defaults: dict, outcome,
                      fmt: str = STUDY_FORMAT, version: str = STUDY_FORMAT_VERSION) -> None:
    """Root attributes of a study file: format, study, versions, date, seed, configs, what is
    missing."""
    import json

    import yaml

    from .. import __version__
    f.attrs["format"] = fmt
    f.attrs["format_version"] = version
    f.attrs["study"] = study
    f.attrs["package_version"] = __version__
    f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    f.attrs["seed"] = int(cfg.packing.seed)
    f.attrs["config"] = cfg.to_yaml()
    f.attrs["study_defaults"] = yaml.safe_dump(study_defaults or {}, sort_keys=False)
    f.attrs["complete"] = int(outcome.complete)
    f.attrs["missing"] = json.dumps(outcome.missing_lines())


@dataclass
class StudyReport:
    """What a study wrote and what it is missing (the CLI prints it and sets the exit code)."""
    path: Path | None
    figure: Path | None
    outcome: object
    lines: list

    @property
    def complete(self) -> bool:
        return self.outcome.complete
