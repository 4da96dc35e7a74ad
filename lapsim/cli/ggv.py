"""``lapsim ggv CAR``: the car's GGV envelope (docs/physics-lap.md) as a data file, a JSON summary, a figure."""

from __future__ import annotations

import click

from lapsim.cli.common import (car_argument, default_stem, ggv_grid_options, json_option, output_format, plot_option,
                               print_summary, set_option)

FORMATS = ("parquet", "csv", "tum-ggv")
#: --out suffixes of each format (tum-ggv: the ggv file; its ax_max_machines file is written beside it).
SUFFIXES = {"parquet": (".parquet",), "csv": (".csv",), "tum-ggv": (".csv",)}


def ggv_summary(car, grid) -> dict:
    """Scalars describing an envelope (for --json and the file metadata)."""
    import numpy as np

    return {"car": car.name, "v_top_mps": grid.v_top, "speed_min_mps": float(grid.speed[0]),
            "n_speeds": int(grid.speed.size), "n_levels": int(grid.levels.size),
            "ay_max_low_speed_mps2": float(grid.ay_max_table[0]), "ay_max_top_speed_mps2": float(grid.ay_max_table[-1]),
            "ay_max_peak_mps2": float(np.max(grid.ay_max_table)),
            "ax_max_peak_mps2": float(np.max(grid.ax_max_table)), "ax_min_peak_mps2": float(np.min(grid.ax_min_table))}


@click.command("ggv")
@car_argument
@set_option
@ggv_grid_options
@json_option
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="Output file (default ./<car>-ggv.<parquet|csv>, with -<digest> of the --set arguments when "
                   "there are any).")
@click.option("--format", "fmt", type=click.Choice(FORMATS), default=None,
              help="parquet/csv: long format speed_mps, ay_mps2 (>= 0; the envelope is symmetric in ±ay), "
                   "ax_max_mps2, ax_min_mps2; tum-ggv: TUM's ggv.csv (v_mps, ax_max_mps2, ay_max_mps2: tire limits "
                   "without drag) and ax_max_machines.csv beside it (v_mps, ax_max_machines_mps2: the drive "
                   "limit), see docs/cli.md.  Default: the --out suffix (.parquet, .csv), else parquet.")
@click.option("--no-write", is_flag=True, help="Do not write the output file.")
@plot_option
def ggv(car, overrides, n_speeds, n_levels, v_min, as_json, out, fmt, no_write, plot):
    """Build the GGV envelope of CAR on a speed grid and write it.

    \b
    Examples:
      lapsim ggv fst05e
      lapsim ggv fst05e --format tum-ggv --out ggv.csv
      lapsim ggv cars/fst05e.toml --set aero.cl_a=4 --json --no-write --plot ggv.png
    """
    from lapsim import __version__
    from lapsim.config.loader import load_car
    from lapsim.results.io import check_output_path
    from lapsim.solvers.ggv import car_ggv, grid_options

    if not no_write:
        fmt = output_format(out, fmt, SUFFIXES)
        if out:
            check_output_path(out)
    car_obj = load_car(car, overrides)
    grid = car_ggv(car_obj, **grid_options(n_speeds, n_levels, v_min))
    summary = ggv_summary(car_obj, grid)
    meta = {"lapsim_version": __version__, "product": "ggv", "car": car_obj.name, "car_sha256": car_obj.sha256(),
            "car_file": str(car_obj.source) if car_obj.source else None, "parameters": car_obj.params,
            "summary": summary, "notes": list(grid.notes)}
    if not no_write:
        ext = "csv" if fmt == "tum-ggv" else fmt
        path = out or f"./{default_stem(car_obj.name, 'ggv', overrides)}.{ext}"
        if fmt == "tum-ggv":
            from lapsim.export.tum_ggv import machines_path, write_tum_ggv

            write_tum_ggv(grid, car_obj, path, meta)
            click.echo(f"wrote {machines_path(path)}", err=True)
        else:
            import pandas as pd

            from lapsim.results.io import write_table

            write_table(pd.DataFrame(grid.as_long()), meta, path, fmt)
        click.echo(f"wrote {path}", err=True)
    if plot:
        from lapsim.plots.ggv import plot_ggv

        plot_ggv(grid, plot, title=f"GGV — {car_obj.name}")
        click.echo(f"wrote {plot}", err=True)
    for note in grid.notes:
        click.echo(f"note: {note}", err=True)
    print_summary(summary, as_json, title=f"ggv — {car_obj.name}")
