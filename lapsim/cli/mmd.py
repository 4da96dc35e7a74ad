"""``lapsim mmd CAR --radius R | --speed V``: Milliken moment diagram."""

from __future__ import annotations

import click

from lapsim.cli.common import (car_argument, default_stem, json_option, output_options, plot_option, print_summary,
                               resolve_speed, set_option, speed_options, write_output)


@click.command("mmd")
@car_argument
@set_option
@click.option("--radius", type=float, default=None, help="Constant path radius, m.")
@speed_options
@click.option("--beta-deg", "beta_range", default="-6:6:1", show_default=True,
              help="Body-slip grid, deg (start:stop:step or a comma list).")
@click.option("--steer-deg", "steer_range", default="-4:20:2", show_default=True,
              help="Road-wheel steer grid, deg (start:stop:step or a comma list; |steer| ≤ 45).")
@click.option("--free-rolling", is_flag=True, default=False,
              help="Classic Milliken MMD: all wheels at slip ratio 0, no drive; the along-path force imbalance is "
                   "reported as ax_g (deceleration < 0), not balanced.")
@json_option
@output_options
@plot_option
def mmd(car, overrides, radius, speed, speed_kph, beta_range, steer_range, free_rolling, as_json, out, fmt,
        no_write, plot):
    """Milliken moment diagram of CAR at constant radius (--radius) or constant speed (--speed / --speed-kph).

    \b
    Examples:
      lapsim mmd fsae-combustion --radius 10 --plot mmd.png
      lapsim mmd fsae-combustion --radius 10 --free-rolling
      lapsim mmd fst05e --speed-kph 50 --json
    """
    import numpy as np

    from lapsim.config.loader import load_car
    from lapsim.errors import InputError
    from lapsim.rangespec import parse_range
    from lapsim.solvers.mmd import mmd as run_mmd

    v = resolve_speed(speed, speed_kph)
    if (radius is None) == (v is None):
        which = "both given" if radius is not None else "neither given"
        raise InputError(f"lapsim mmd: give exactly one of --radius (m) or --speed/--speed-kph ({which})")
    c = load_car(car, overrides)
    delta_deg = np.asarray(parse_range(steer_range, key="--steer-deg"), float)
    from lapsim.transient.manoeuvres import check_road_wheel

    check_road_wheel(float(delta_deg[np.argmax(np.abs(delta_deg))]), True, c.steering.ratio, "--steer-deg")
    res = run_mmd(c, radius=radius, speed=v, beta_deg=np.asarray(parse_range(beta_range), float),
                  delta_deg=delta_deg, free_rolling=free_rolling)
    summary = {"event": "mmd", "car": c.name, **res.summary}
    meta = {"product": "mmd", "car": c.name, "car_sha256": c.sha256(), "parameters": c.params, "summary": summary,
            "notes": list(res.notes)}
    write_output(res.table, meta, out, fmt, no_write, default_stem(c.name, "mmd", overrides))
    if plot:
        from lapsim.plots.mmd import plot_mmd

        plot_mmd(res, plot)  # atomic: lapsim.plots.style.save
        click.echo(f"wrote {plot}", err=True)
    for note in res.notes:
        click.echo(f"note: {note}", err=True)
    print_summary(summary, as_json, title=f"mmd — {c.name}")
