"""The ``porous-eos`` group: every command module's commands under one name, and main()."""

from __future__ import annotations

import sys

import click

from .. import __version__
from .common import UserErrorGroup
from .config import config_cmd
from .eos_file import add_spread_cmd, export_cmd, hugoniot_cmd, plot_cmd, validate_cmd
from .stages import build_cmd, mesh_cmd, pack_cmd, simulate_cmd
from .studies import calibrate_cmd, study_group


@click.group(cls=UserErrorGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="porous-eos")
def cli():
    """Compaction equations of state of granular soils, computed from the grain scale.

    pack -> mesh -> simulate -> fit -> export; `porous-eos build` runs the whole pipeline.
    """


for command in (config_cmd, pack_cmd, mesh_cmd, simulate_cmd, build_cmd, export_cmd, plot_cmd,
                validate_cmd, add_spread_cmd, hugoniot_cmd, study_group, calibrate_cmd):
    cli.add_command(command)


def main(argv=None):
    try:
        cli.main(args=argv, prog_name="porous-eos", standalone_mode=True)
    except KeyboardInterrupt:  # pragma: no cover - interactive only
        # (a build or simulate run handles SIGINT itself: porous_eos.simulate.interrupt)
        click.echo("interrupted", err=True)
        sys.exit(130)
