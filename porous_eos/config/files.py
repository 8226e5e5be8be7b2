"""Where a configuration comes from: the defaults and presets (YAML package data) and a user
file, merged in that order with the command-line overrides::

    defaults  <-  preset  <-  user file  <-  command-line options
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from importlib import resources
from pathlib import Path

import yaml

from ..errors import ConfigError
from ..io import read_user_text
from .build import merge
from .schema import Config, build_config

PRESETS = ("draft", "standard", "paper", "sjobo", "sjobo_converged")
DEFAULT_PRESET = "draft"

#: the largest config file read (the whole config is a few kB)
MAX_CONFIG_BYTES = 1 << 20


class _AliasRefused(Exception):
    def __init__(self, event):
        super().__init__(event.anchor)
        self.event = event


class _NoAliasLoader(yaml.SafeLoader):
    """The safe loader, refusing aliases (``*name``): a config has no use for them, and nested
    aliases (the "billion laughs") make a few hundred bytes into an exponentially large value."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            raise _AliasRefused(self.peek_event())
        return super().compose_node(parent, index)


def read_yaml(text: str, origin: str, *, aliases: bool = True) -> dict:
    """The mapping of sections in YAML ``text``; ``aliases=False`` (a user's file) refuses
    YAML aliases. Any problem is one :class:`ConfigError` line naming ``origin``."""
    try:
        data = yaml.load(text, Loader=yaml.SafeLoader if aliases else _NoAliasLoader)
    except _AliasRefused as exc:
        raise ConfigError(f"{origin}: line {exc.event.start_mark.line + 1}: YAML alias "
                          f"*{exc.event.anchor} is not allowed in a config (write the value "
                          "out)") from None
    except RecursionError:
        raise ConfigError(f"{origin}: is nested too deeply to be a config (sections of keys "
                          "and values)") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        problem = " ".join(str(problem).split())[:200]
        raise ConfigError(f"{origin}:{where} is not valid YAML ({problem})") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{origin}: must be a mapping of sections, got {type(data).__name__}")
    return data


def _package_yaml(*parts: str) -> dict:
    return copy.deepcopy(_parsed_package_yaml(parts))


@functools.lru_cache(maxsize=None)
def _parsed_package_yaml(parts: tuple) -> dict:
    """A defaults or preset file, parsed once per process (package data does not change)."""
    node = resources.files("porous_eos").joinpath("presets", *parts)
    return read_yaml(node.read_text(encoding="utf-8"), "/".join(parts))


def default_dict() -> dict:
    """The defaults of every section, from ``presets/defaults/<section>.yaml``."""
    out = {}
    for f in dataclasses.fields(Config):
        out[f.name] = _package_yaml("defaults", f"{f.name}.yaml").get(f.name, {})
    return out


def preset_dict(name: str, _seen: tuple = ()) -> dict:
    """A preset's sections. A preset may name another as its ``base:`` (what it changes is
    then all it says): the base's sections, then its own over them."""
    if name not in PRESETS:
        raise ConfigError(f"preset: {name!r} is not a preset; allowed: {', '.join(PRESETS)}")
    if name in _seen:
        raise ConfigError(f"preset: {name!r} is its own base ({' -> '.join(_seen + (name,))})")
    data = _package_yaml(f"{name}.yaml")
    base = data.pop("base", None)
    return merge(preset_dict(base, _seen + (name,)), data) if base is not None else data


def read_config_file(path: str | Path) -> dict:
    """The mapping in a user's YAML config file; one :class:`ConfigError` line when it is
    missing, a folder, binary, not UTF-8, over 1 MiB, not YAML, uses aliases or is no mapping."""
    path = Path(path)
    text = read_user_text(path, "config file", error=ConfigError, max_bytes=MAX_CONFIG_BYTES)
    return read_yaml(text, str(path), aliases=False)


def load_config(preset: str = DEFAULT_PRESET, user_file: str | Path | None = None,
                overrides: dict | None = None) -> Config:
    """Resolve defaults <- preset <- user file <- overrides into a validated :class:`Config`."""
    data = merge(default_dict(), preset_dict(preset))
    if user_file is not None:
        data = merge(data, read_config_file(user_file))
    data = merge(data, overrides)
    return build_config(data)


def config_from_yaml_text(text: str) -> Config:
    """A config stored as YAML text (e.g. in an output file), validated again."""
    return build_config(read_yaml(text, "stored config"))
