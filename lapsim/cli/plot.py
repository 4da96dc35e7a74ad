"""``lapsim plot RESULT [RESULT2] --out PATH``: the figure of a result or sweep file, or two results compared."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("plot")
@click.argument("results", nargs=-1, required=True, type=click.Path(dir_okay=False), metavar="RESULT [RESULT2]")
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="Figure file, .png or .svg (default ./<result>.png, or ./<A>-vs-<B>.png for two results).")
@click.option("--metric", default=None, metavar="COLUMN",
              help="Sweep files: the column to plot (default time_s; e.g. points, ay_g).")
def plot(results, out, metric):
    """Draw the figure of RESULT (a result or sweep file from run/sweep), or compare two results.

    \b
    One result: the event's figure (lap: speed vs distance with limit shading, track map, g-g, gear/rpm;
    acceleration/braking: v, ax, gear, traction vs power limit against time and distance; skid pad: wheel loads
    and slip angles per direction; sweep: time vs the varied key, a heat map for two keys).
    Two results of the same event: overlaid traces and Δt = t_B − t_A vs distance (positive: B behind);
    results of different events are refused (exit 2).
    Examples:
      lapsim plot fst05e-acceleration.parquet --out accel.png
      lapsim plot base.parquet new.parquet --out cmp.svg
      lapsim plot sweep.parquet --metric points --out sweep.png
    """
    from lapsim.errors import InputError
    from lapsim.plots import plot_files

    if len(results) > 2:
        raise InputError(f"lapsim plot takes one or two result files, got {len(results)}")
    if out is None:
        stems = [Path(r).stem for r in results]
        out = f"./{'-vs-'.join(stems)}.png"
    options = {"metric": metric} if metric else {}
    if metric and len(results) == 2:
        raise InputError("--metric applies to a sweep file, not to a comparison")
    plot_files(results, out, **options)
    click.echo(f"wrote {out}", err=True)
