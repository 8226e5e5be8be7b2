"""Command line: a thin click layer over the Python API. No logic of its own lives here.

A user's mistake (a :class:`~porous_eos.errors.UserError`) prints one line and exits with 2.
"""

from __future__ import annotations

import sys
import time

import click

from . import __version__
from .config import DEFAULT_PRESET, PRESETS, load_config
from .errors import UserError


class _Group(click.Group):
    """Turns a UserError raised anywhere below into one ``Error: ...`` line, exit code 2."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except UserError as exc:
            err = click.ClickException(str(exc))
            err.exit_code = 2
            raise err from None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="porous-eos")
def cli():
    """Compaction equations of state of granular soils, computed from the grain scale.

    pack -> mesh -> simulate -> fit -> export; `porous-eos build` runs the whole pipeline.
    """


def config_options(f):
    """--preset / --config / --seed, shared by every command that resolves a config."""
    f = click.option("--seed", type=int, default=None,
                     help="Random seed (overrides packing.seed).")(f)
    f = click.option("--config", "config_file", type=click.Path(dir_okay=False), default=None,
                     help="YAML file overriding the preset.")(f)
    f = click.option("--preset", type=click.Choice(PRESETS), default=DEFAULT_PRESET,
                     show_default=True, help="Preset the config starts from.")(f)
    return f


def resolve(preset, config_file, overrides):
    """Config from preset <- file <- the CLI options that were given (None = not given)."""
    return load_config(preset, config_file, _prune(overrides))


def _prune(d: dict) -> dict:
    out = {}
    for key, value in d.items():
        if isinstance(value, dict):
            value = _prune(value)
            if value:
                out[key] = value
        elif value is not None:
            out[key] = value
    return out


@cli.command("config")
@config_options
def config_cmd(preset, config_file, seed):
    """Print the resolved configuration as YAML (SI units)."""
    cfg = resolve(preset, config_file, {"packing": {"seed": seed}})
    click.echo(cfg.to_yaml(), nl=False)


@cli.command("pack")
@config_options
@click.option("--grains", type=int, default=None, help="Number of spheres (packing.grains).")
@click.option("--grading", type=click.Choice(["equal", "lognormal", "sieve"]), default=None,
              help="Grain grading (packing.grading.kind).")
@click.option("--d50", type=float, default=None, help="Median grain diameter in m.")
@click.option("--target-fraction", type=float, default=None,
              help="Packing fraction to reach; above jamming, grains are inserted.")
@click.option("--from", "from_csv", type=click.Path(dir_okay=False), default=None,
              help="Read spheres from a CSV (x_m,y_m,z_m,radius_m) instead of packing.")
@click.option("--box-length", type=float, default=None,
              help="Periodic box length in m for --from (else read from the CSV).")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="Output .h5 file.")
@click.option("--progress/--no-progress", default=True, show_default=True)
def pack_cmd(preset, config_file, seed, grains, grading, d50, target_fraction, from_csv,
             box_length, out, progress):
    """Stage 1: random periodic sphere packing -> OUT (HDF5 /packing group)."""
    from .packing import pack
    from .packing.model import Packing

    cfg = resolve(preset, config_file, {"packing": {
        "seed": seed, "grains": grains, "target_fraction": target_fraction,
        "grading": {"kind": grading, "d50": d50}}})
    t0 = time.perf_counter()
    if from_csv:
        packing = Packing.from_csv(from_csv, box_length)
    else:
        packing = pack(cfg.packing, progress=progress)
    packing.save(out)
    s = packing.summary(cfg.material.density)
    click.echo(
        f"{s['grains']} grains in a {s['box_length_m'] * 1e3:.4g} mm box: "
        f"packing fraction {s['packing_fraction']:.4f}, porosity {s['porosity']:.4f}, "
        f"initial density {s['initial_density_kg_m3']:.1f} kg/m^3 ({cfg.material.name} "
        f"{cfg.material.density:g} kg/m^3), coordination {s['mean_coordination']:.2f} "
        f"({s['rattlers']} rattlers), {time.perf_counter() - t0:.2f} s -> {out}")


# --- mesh command ---------------------------------------------------------------------------

# --- simulate command -----------------------------------------------------------------------

# --- build / export / plot commands ---------------------------------------------------------


def main(argv=None):
    try:
        cli.main(args=argv, prog_name="porous-eos", standalone_mode=True)
    except KeyboardInterrupt:  # pragma: no cover - interactive only
        click.echo("interrupted", err=True)
        sys.exit(130)


if __name__ == "__main__":  # pragma: no cover
    main()
