"""``lapsim handling CAR --speed V | --radius R``: handling diagram (quasi-steady ramp steer)."""

from __future__ import annotations

import click

from lapsim.cli.common import (car_argument, default_stem, json_option, output_options, plot_option, print_summary,
                               resolve_speed, set_option, speed_options, write_output)


@click.command("handling")
@car_argument
@set_option
@speed_options
@click.option("--radius", type=float, default=None, help="Constant radius, m (speed increases to the limit).")
@click.option("--points", type=int, default=30, show_default=True, help="Number of points up to the limit.")
@json_option
@output_options
@plot_option
def handling(car, overrides, speed, speed_kph, radius, points, as_json, out, fmt, no_write, plot):
    """Handling diagram of CAR: constant speed with increasing steer (--speed) or constant radius with
    increasing speed (--radius); understeer and roll gradients, characteristic/critical speed.

    \b
    Examples:
      lapsim handling fsae-combustion --speed-kph 54 --plot handling.png
      lapsim handling losi-5t --radius 10 --json
    """
    from lapsim.config.loader import load_car
    from lapsim.errors import InputError
    from lapsim.solvers.handling import handling as run_handling

    v = resolve_speed(speed, speed_kph)
    if (radius is None) == (v is None):
        which = "both given" if radius is not None else "neither given"
        raise InputError(f"lapsim handling: give exactly one of --speed/--speed-kph or --radius ({which})")
    if points < 3:
        raise InputError("lapsim handling: --points must be ≥ 3")
    c = load_car(car, overrides)
    res = run_handling(c, speed=v, radius=radius, n=points)
    summary = {"event": "handling", "car": c.name, **res.summary}
    meta = {"product": "handling", "car": c.name, "car_sha256": c.sha256(), "parameters": c.params,
            "summary": summary, "notes": list(res.notes)}
    write_output(res.table, meta, out, fmt, no_write, default_stem(c.name, "handling", overrides))
    if plot:
        from lapsim.plots.handling import plot_handling

        plot_handling(res, plot)
        click.echo(f"wrote {plot}", err=True)
    for note in res.notes:
        click.echo(f"note: {note}", err=True)
    print_summary(summary, as_json, title=f"handling — {c.name}")
