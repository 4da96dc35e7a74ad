"""Options shared by the commands, and the output conventions.

* ``--set KEY=VALUE`` (repeatable) overrides car keys after loading.
* ``--out PATH`` / ``--format parquet|csv`` / ``--no-write`` for every command whose product is data.
* ``--json`` prints the summary as one JSON line instead of the human summary.
* Speeds: ``--speed`` (m/s) or ``--speed-kph``.
* ``--speeds`` / ``--levels`` / ``--v-min``: the GGV grid (``lapsim ggv``, and ``lapsim run`` for the events on
  the GGV); ``--mesh``: a track's mesh spacing (``lapsim run``).
"""

from __future__ import annotations

import json
import math

import click

_UNITS = (("_mps2", "m/s²"), ("_mps", "m/s"), ("_kph", "km/h"), ("_deg", "deg"), ("_kWh", "kWh"),
          ("_Nm", "N·m"), ("_N", "N"), ("_kg", "kg"), ("_s", "s"), ("_m", "m"), ("_g", "g"), ("_W", "W"),
          ("_pct", "%"), ("_rad", "rad"), ("_Hz", "Hz"), ("_1pm", "1/m"), ("_radps", "rad/s"), ("_degps", "deg/s"))
_TOKENS = {"mps2": "m/s²", "mps": "m/s", "kph": "km/h", "deg": "deg", "kWh": "kWh", "Nm": "N·m", "N": "N",
           "kg": "kg", "s": "s", "m": "m", "g": "g", "W": "W", "rad": "rad", "Hz": "Hz", "kN": "kN"}


def car_argument(f):
    return click.argument("car", metavar="CAR")(f)


def set_option(f):
    return click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
                        help="Override a car key after loading (dotted key, TOML value), e.g. --set aero.cl_a=3.2; "
                             "repeatable.")(f)


def output_options(f):
    f = click.option("--no-write", is_flag=True, help="Do not write the output file.")(f)
    f = click.option("--format", "fmt", type=click.Choice(["parquet", "csv"]), default="parquet",
                     show_default=True, help="Output file format (csv writes the metadata to OUT.json).")(f)
    f = click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
                     help="Output file (default ./<car>-<product>.<format>).")(f)
    return f


def json_option(f):
    return click.option("--json", "as_json", is_flag=True, help="Print the summary as one JSON line.")(f)


def plot_option(f):
    return click.option("--plot", "plot", type=click.Path(dir_okay=False), default=None,
                        help="Also draw a figure to PATH (.png or .svg).")(f)


def ggv_grid_options(f):
    """--speeds, --levels, --v-min: the GGV grid (lapsim.solvers.ggv.grid_options turns them into car_ggv's
    keywords)."""
    f = click.option("--v-min", "v_min", type=float, default=None,
                     help="GGV: lowest grid speed, m/s (default 3).")(f)
    f = click.option("--levels", "n_levels", type=click.IntRange(2, 201), default=None,
                     help="GGV: number of |ay|/ay_max levels from 0 to 1 (default 21).")(f)
    f = click.option("--speeds", "n_speeds", type=click.IntRange(2, 400), default=None,
                     help="GGV: number of base grid speeds from --v-min to the top speed (default 20; the grid "
                          "adds nodes where ay_max needs them).")(f)
    return f


def mesh_option(f):
    return click.option("--mesh", "mesh", type=float, default=None,
                        help="Track mesh spacing, m (overrides the track file's mesh; open/closed tracks).")(f)


def speed_options(f):
    f = click.option("--speed-kph", type=float, default=None, help="Speed in km/h (alternative to --speed).")(f)
    f = click.option("--speed", type=float, default=None, help="Speed in m/s.")(f)
    return f


def resolve_speed(speed, speed_kph, required=False, name="speed"):
    """m/s from --speed / --speed-kph (both given is an error)."""
    from lapsim.errors import InputError

    if speed is not None and speed_kph is not None:
        raise InputError(f"give --{name} (m/s) or --{name}-kph, not both")
    if speed_kph is not None:
        speed = speed_kph / 3.6
    if speed is None and required:
        raise InputError(f"--{name} (m/s) or --{name}-kph is required")
    if speed is not None and (not math.isfinite(speed) or speed < 0):
        raise InputError(f"--{name}: {speed:g} m/s is not allowed; allowed: a finite speed ≥ 0")
    return speed


def write_output(df, metadata, out, fmt, no_write, default_stem):
    """Write a data product per the output conventions; prints the path on stderr."""
    if no_write:
        return None
    from lapsim.results.io import write_table

    path = out or f"./{default_stem}.{fmt}"
    write_table(df, metadata, path, fmt)
    click.echo(f"wrote {path}", err=True)
    return path


def unit_of(key: str) -> str:
    """Unit from a key's suffix: ``time_s`` -> s, ``roll_stiffness_front_Nm_per_deg`` -> N·m/deg."""
    if "_per_" in key:
        head, _, tail = key.rpartition("_per_")
        num, den = unit_of(head), _TOKENS.get(tail)
        if num and den:
            return f"{num}/{den}"
    for suffix, unit in _UNITS:
        if key.endswith(suffix):
            return unit
    return ""


def format_value(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}" if abs(value) < 1e5 else f"{value:.6g}"
    return str(value)


def print_summary(summary: dict, as_json: bool, title: str | None = None) -> None:
    """The summary as one JSON line (``--json``) or as aligned ``key  value unit`` lines."""
    if as_json:
        click.echo(json.dumps(summary, separators=(", ", ": "), allow_nan=False))
        return
    if title:
        click.echo(title)
    width = max((len(k) for k in summary), default=0)
    for key, value in summary.items():
        unit = unit_of(key)
        click.echo(f"  {key:<{width}}  {format_value(value)}{' ' + unit if unit else ''}")
