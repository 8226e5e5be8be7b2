"""Commands that read an EOS file: export (stage 5), plot, validate (stage 6)."""

from __future__ import annotations

import click

from ..errors import UserError


@click.command("export")
@click.argument("eos_file", required=False, type=click.Path(dir_okay=False))
@click.option("--format", "fmt", default=None, help="Output format (see --list).")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Output file (default: EOS_FILE with the format's suffix).")
@click.option("--units", default=None, help="Unit system (default: the format's first).")
@click.option("--points", type=int, default=None,
              help="Points of each table, for formats that take it (see --list); lsdyna: 10 "
              "(default) the 10-point cards, more the *DEFINE_CURVE form.")
@click.option("--list", "list_formats", is_flag=True, help="List the formats and exit.")
def export_cmd(eos_file, fmt, out, units, points, list_formats):
    """Stage 5: EOS file -> hydrocode input (AUTODYN, LS-DYNA, OpenRadioss, CSV, HDF5, porous
    model parameters)."""
    from pathlib import Path

    from .. import exporters
    from ..table import read_eos_file

    if list_formats:
        formats, failed = exporters.available(), exporters.broken()
        width = max(len(name) for name in [*formats, *failed])
        for name, exp in sorted(formats.items()):
            takes = (f"; --points {exp.points[0]}..{exp.points[1]}"
                     if getattr(exp, "points", None) else "")
            click.echo(f"{name:{width}s} {exp.description}; units: "
                       f"{', '.join(exp.unit_systems)}" + takes)
        for name, why in sorted(failed.items()):
            click.echo(f"{name:{width}s} (not usable) {why}")
        return
    if eos_file is None or fmt is None:
        raise UserError("export: give EOS_FILE and --format NAME (or --list)")
    exporter = exporters.get_exporter(fmt)
    exporters.check_points(exporter, points)
    eos = read_eos_file(eos_file)
    target = Path(out) if out else Path(eos_file).with_name(Path(eos_file).stem +
                                                             exporter.suffix)
    path = exporters.export(eos.tables, fmt, target, units,
                            {"source": Path(eos_file).name, "created": eos.created}, points)
    used = units or exporter.unit_systems[0]
    if points is not None and exporter.max_points is not None and points > exporter.max_points:
        click.echo(f"{fmt} ({used}): curves of {points} points from the fitted curves -> {path}")
        return
    what = (exporter.summary(eos.tables) if getattr(exporter, "summary", None) else
            f"{len(eos.tables.loading_knot_density)} compaction points, "
            f"{len(eos.tables.c_knot_density)} sound-speed points")
    click.echo(f"{fmt} ({used}): {what} -> {path}")


@click.command("plot")
@click.argument("eos_file", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(), default="figs",
              show_default=True, help="Folder for the PNG files (created if missing).")
def plot_cmd(eos_file, out_dir):
    """Figures of an EOS file: loading/unloading (Fig. 7), c(rho_max) (Fig. 8), energies."""
    from ..io import check_output_folder
    from ..plots import plot_eos_file

    check_output_folder(out_dir)
    for path in plot_eos_file(eos_file, out_dir):
        click.echo(str(path))


@click.command("validate")
@click.argument("eos_file", type=click.Path(dir_okay=False))
@click.option("--against", type=click.Choice(["sjobo"]), default="sjobo", show_default=True,
              help="Measured soil data to compare with.")
@click.option("--out", "out_dir", type=click.Path(), default="report",
              show_default=True, help="Folder for the PNGs and metrics.json (created if "
              "missing).")
def validate_cmd(eos_file, against, out_dir):
    """Compare an EOS file with SJOBO sand: loading (Fig. 5), c (Fig. 8), unloading (Fig. 7)."""
    from pathlib import Path

    from ..io import check_output_folder
    from ..validation.sjobo import model_from_eos_file, write_report

    check_output_folder(out_dir)
    metrics = write_report(model_from_eos_file(eos_file), Path(out_dir))
    rms = metrics["loading_rms_rel_error"]
    c_err = [f"{_pct(v)} at {float(d):.0f}" for d, v in metrics["sound_speed_rel_error"].items()
             if v is not None]
    click.echo(f"{against}: loading RMS relative error {_pct(rms)} over "
               f"{metrics['loading_rms_range_kg_m3'][0]:g}-{metrics['loading_rms_range_kg_m3'][1]:g}"
               f" kg/m^3 (density relative to solid); sound speed relative errors "
               f"{', '.join(c_err) or 'none in the model range'} kg/m^3 -> {out_dir}")


def _pct(value):
    return "n/a (outside the model range)" if value is None else f"{value:+.1%}"


@click.command("hugoniot")
@click.argument("eos_file", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(), default="hugoniot", show_default=True,
              help="Folder for hugoniot.csv and hugoniot.png (created if missing).")
@click.option("--points", type=click.IntRange(min=2, max=100000), default=200,
              show_default=True, help="End states sampled from the initial density up.")
def hugoniot_cmd(eos_file, out_dir, points):
    """The shock Hugoniot the loading curve implies (Us-up, P-up, P-rho), for plate impacts."""
    from pathlib import Path

    from ..hugoniot import hugoniot, plot, write_csv
    from ..io import check_output_folder
    from ..table import read_tables

    check_output_folder(out_dir)
    h = hugoniot(read_tables(eos_file), points)
    out = Path(out_dir)
    write_csv(out / "hugoniot.csv", h)
    plot(out / "hugoniot.png", h)
    split = int((~h.single_shock).sum())
    click.echo(f"hugoniot: {len(h.density)} states from rest at {h.initial_density:.1f} kg/m^3, "
               f"Us {h.shock_velocity.min():.0f}-{h.shock_velocity.max():.0f} m/s, up up to "
               f"{h.particle_velocity.max():.0f} m/s"
               + (f"; {split} states need more than one wave" if split else "")
               + f" -> {out / 'hugoniot.csv'}, {out / 'hugoniot.png'}")


@click.command("add-spread")
@click.argument("eos_file", type=click.Path(dir_okay=False))
@click.option("--realizations", "study_file", required=True, type=click.Path(dir_okay=False),
              help="A `porous-eos study realizations` file of the same model (.h5).")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the result here (default: EOS_FILE, replaced atomically).")
@click.option("--ignore", "ignore", multiple=True, metavar="KEY",
              help="A config key (dotted, e.g. simulation.unloading.top_drift_tolerance) in "
              "which the two may differ because it does not change the spread; recorded in "
              "the spread's source attribute. Repeatable.")
@click.option("--relative", is_flag=True,
              help="Move the spread as a fraction of the values (spread / mean at equal "
              "density, times this file's values) instead of in Pa and m/s: for a build of "
              "another material than the study's.")
def add_spread_cmd(eos_file, study_file, out, ignore, relative):
    """Give EOS_FILE the realization spread of a study of the same model (/table/*/spread):
    validate and export then state both the discretization error and the spread."""
    from ..studies.spread_transfer import add_realization_spread

    done = add_realization_spread(eos_file, study_file, out, ignore=tuple(ignore),
                                  relative=relative)
    for key, mine, theirs in done["ignored"]:
        click.echo(f"add-spread: ignoring {key}: {mine!r} in {eos_file}, {theirs!r} in "
                   f"{study_file} (--ignore)")
    click.echo(f"add-spread: {done['realizations']} realizations' 1-sigma spread -> "
               f"{done['out']} (/table/*/spread): up to {done['loading_relative_max']:.1%} of "
               f"the loading pressure and {done['sound_speed_relative_max']:.1%} of c, where "
               "each is above 5 % of its largest value")
