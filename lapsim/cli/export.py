"""``lapsim export RESULT --format motec-csv|csv|json [--rate HZ] --out PATH``."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("export")
@click.argument("result", type=click.Path(dir_okay=False), metavar="RESULT")
@click.option("--format", "fmt", type=click.Choice(["motec-csv", "csv", "json"]), default=None,
              help="motec-csv: MoTeC i2 / Pi Toolbox CSV import (header, names, units, data); "
                   "csv: the trace table; json: metadata + records.  Default: json for --out *.json, else motec-csv.")
@click.option("--rate", type=float, default=None, metavar="HZ",
              help="Resample on a uniform time base at HZ (default 50 for motec-csv; csv/json keep the solver's "
                   "own samples unless given); at most 1000 Hz and 1000000 samples. Numeric channels interpolated "
                   "linearly, gear held; the last sample (the finish) is kept.")
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="Output file (default ./<result>.<csv|json>; motec-csv: ./<result>-motec.csv).")
@click.option("--no-write", is_flag=True, help="Do not write the file (check only).")
def export(result, fmt, rate, out, no_write):
    """Export RESULT (a result file from lapsim run) for data-analysis tools.

    \b
    Examples:
      lapsim export fst05e-acceleration.parquet --format motec-csv --rate 50 --out accel.csv
      lapsim export fst05e-braking.parquet --format json --out braking.json
    """
    from lapsim.cli.common import output_format, safe_slug
    from lapsim.errors import InputError
    from lapsim.export import SUFFIXES, export_result, export_text
    from lapsim.results.io import check_output_path, read_result

    fmt = output_format(out, fmt, SUFFIXES, default="motec-csv")
    if out is not None and not no_write:
        check_output_path(out)

    try:
        trace, metadata = read_result(result)
    except FileNotFoundError:
        raise InputError(f"{result}: no such file") from None
    except Exception as err:
        raise InputError(f"{result}: not a lapsim result file ({type(err).__name__}: {err})") from None
    if metadata.get("kind") == "sweep":
        raise InputError(f"{result}: a sweep file is a table already; use lapsim sweep --format csv")
    if no_write:
        export_text(trace, metadata, fmt, rate)
        return
    if out is None:
        stem = safe_slug(Path(result).stem, fallback="result")
        out = f"./{stem}-motec.csv" if fmt == "motec-csv" else f"./{stem}.{'json' if fmt == 'json' else 'csv'}"
    if Path(out).resolve() == Path(result).resolve():
        raise InputError(f"--out {out} would overwrite the result file")
    export_result(trace, metadata, out, fmt, rate)
    click.echo(f"wrote {out}", err=True)
