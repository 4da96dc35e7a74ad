"""``lapsim tire FILE.tir``: evaluate a Magic Formula .tir file on a grid of loads and slips.

Inputs and outputs are in the .tir file's own ISO-W (TYDEX W) axes, so the numbers can be compared directly
with MFeval or a fitting tool: ``--slip-angle-deg`` is the ISO-W slip angle (positive gives negative Fy on a
normal tire), Fx/Fy/Mz are ISO-W.  (Inside lapsim the vehicle convention of ``lapsim.tires.base`` is used.)
"""

from __future__ import annotations

import json
import math

import click

from lapsim.cli.common import check_plot_path

_COLUMNS = ("fz_N", "kappa", "alpha_deg", "gamma_deg", "side", "fx_N", "fy_N", "mz_Nm")


class _BadInput(click.ClickException):
    """An input error shown as one line, exit code 2."""

    exit_code = 2


def _values(text, name):
    from lapsim.rangespec import parse_range

    return parse_range(text, key=name)


@click.command("tire")
@click.argument("file", metavar="FILE")
@click.option("--load", "load", default=None, metavar="N",
              help="Vertical load(s) in N, each > 0: number, comma list or start:stop:step (default: FNOMIN).")
@click.option("--slip-angle-deg", "alpha", default="0", show_default=True, metavar="A",
              help="ISO-W slip angle(s) in deg (number, list or range).")
@click.option("--slip-ratio", "kappa", default="0", show_default=True, metavar="X",
              help="Slip ratio(s) (number, list or range).")
@click.option("--camber-deg", "camber", default="0", show_default=True, metavar="C",
              help="Inclination angle(s) in deg, ISO sign (number, list or range).")
@click.option("--side", type=click.Choice(["left", "right"]), default="left", show_default=True,
              help="Wheel side; the model mirrors itself when it differs from the file's TYRESIDE.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object per grid point (JSON lines).")
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="Also write the table to this file (no file unless given).")
@click.option("--format", "fmt", type=click.Choice(["parquet", "csv"]), default=None,
              help="Output file format (default: the --out suffix, .parquet or .csv). csv writes the metadata to "
                   "OUT.json.")
@click.option("--no-write", is_flag=True, help="Do not write the --out file.")
@click.option("--plot", "plot", type=click.Path(dir_okay=False), default=None, callback=check_plot_path,
              help="Draw Fy(alpha) and Fx(kappa) for several loads to PATH (.png or .svg).")
def tire(file, load, alpha, kappa, camber, side, as_json, out, fmt, no_write, plot):
    """Evaluate the Magic Formula tire FILE (a .tir path or a bundled name) on the full-factorial grid of
    the given loads, slips and cambers; print Fx, Fy, Mz in the file's ISO-W axes.

    \b
    Examples:
      lapsim tire fsae_10in_generic --load 400:1600:400 --slip-angle-deg -12:12:3
      lapsim tire my.tir --load 1000 --slip-ratio 0,0.05,0.1 --slip-angle-deg 4 --json
      lapsim tire fsae_10in_generic --load 500,1000,1500 --plot curves.png
    """
    from lapsim.errors import InputError

    try:
        _run(file, load, alpha, kappa, camber, side, as_json, out, fmt, no_write, plot)
    except InputError as err:
        raise _BadInput(str(err)) from None


def _run(file, load, alpha, kappa, camber, side, as_json, out, fmt, no_write, plot):
    import numpy as np

    from lapsim.bundled import resolve
    from lapsim.cli.common import output_format
    from lapsim.errors import InputError
    from lapsim.results.io import check_output_path
    from lapsim.tires.mf52 import MagicFormula52

    if out and not no_write:
        fmt = output_format(out, fmt)
        check_output_path(out)
    path = resolve(file, "tires")
    model = MagicFormula52.from_tir(path)
    loads = _values(load, "--load") if load is not None else [model.nominal_load]
    if min(loads) <= 0.0:
        raise InputError(f"{min(loads):g} N is not a vertical load a tire can carry; allowed: loads > 0 N",
                         key="--load")
    alphas = _values(alpha, "--slip-angle-deg")
    kappas = _values(kappa, "--slip-ratio")
    cambers = _values(camber, "--camber-deg")
    side_sign = 1 if side == "left" else -1
    fz, kp, al, ga = (g.ravel() for g in np.meshgrid(loads, kappas, alphas, cambers, indexing="ij"))
    from lapsim.tires import clips

    with clips.recording() as log:
        fx, fy, mz = model.forces_iso_w(fz, kp, np.radians(al), np.radians(ga), side_sign)
    rows = {"fz_N": fz, "kappa": kp, "alpha_deg": al, "gamma_deg": ga, "side": [side] * fz.size,
            "fx_N": fx, "fy_N": fy, "mz_Nm": mz}

    if as_json:
        for i in range(fz.size):
            click.echo(json.dumps({c: (rows[c][i] if c == "side" else float(rows[c][i])) for c in _COLUMNS}))
    else:
        click.echo(f"# {path.name}: ISO-W axes (TYDEX W), TYRESIDE={model.tyreside}, wheel side={side}")
        click.echo("".join(f"{c:>12}" for c in _COLUMNS))
        for i in range(fz.size):
            click.echo("".join(f"{rows[c][i]:>12}" if c == "side" else f"{float(rows[c][i]):>12.6g}"
                               for c in _COLUMNS))

    for msg in list(model.load_notes) + log.notes([model]):
        click.echo(f"warning: {msg}", err=True)

    if out and not no_write:
        import pandas as pd

        from lapsim.results.io import write_table

        meta = {"product": "tire", "tir": str(path), "axes": "ISO-W", "tyreside": model.tyreside, "side": side,
                "units": {"fz_N": "N", "kappa": "-", "alpha_deg": "deg", "gamma_deg": "deg", "fx_N": "N",
                          "fy_N": "N", "mz_Nm": "N*m"}}
        write_table(pd.DataFrame(rows, columns=list(_COLUMNS)), meta, out, fmt)
        click.echo(f"wrote {out}", err=True)

    if plot:
        _plot(model, loads, side_sign, plot, path.name)


def _plot(model, loads, side_sign, path, title):
    import numpy as np

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if len(loads) < 2:
        loads = [0.5 * model.nominal_load, model.nominal_load, 1.5 * model.nominal_load]
    alpha_max = min(math.radians(20.0), model.p["ALPMAX"])
    alpha = np.linspace(-alpha_max, alpha_max, 201)
    kappa = np.linspace(max(-0.5, model.p["KPUMIN"]), min(0.5, model.p["KPUMAX"]), 201)
    fig, (ax_y, ax_x) = plt.subplots(1, 2, figsize=(11, 4.5))
    for fz in loads:
        ax_y.plot(np.degrees(alpha), model.forces_iso_w(fz, 0.0, alpha, 0.0, side_sign)[1], label=f"{fz:g} N")
        ax_x.plot(kappa, model.forces_iso_w(fz, kappa, 0.0, 0.0, side_sign)[0], label=f"{fz:g} N")
    ax_y.set(xlabel="slip angle alpha (deg, ISO-W)", ylabel="Fy (N, ISO-W)", title=f"{title}: pure lateral")
    ax_x.set(xlabel="slip ratio kappa", ylabel="Fx (N)", title=f"{title}: pure longitudinal")
    for ax in (ax_y, ax_x):
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.tight_layout()
    from lapsim.results.io import atomic_write

    try:
        atomic_write(path, fig.savefig)  # the temporary file keeps the .png/.svg suffix
    finally:
        plt.close(fig)
