"""``lapsim setup CAR``: the K&C-style setup report."""

from __future__ import annotations

import click

from lapsim.cli.common import car_argument, json_option, print_summary, resolve_speed, set_option, speed_options


@click.command("setup")
@car_argument
@set_option
@speed_options
@click.option("--ax", type=float, default=0.0, show_default=True, help="Longitudinal acceleration, m/s² (ISO).")
@click.option("--ay", type=float, default=None, help="Lateral acceleration, m/s² (ISO: > 0 = left turn).")
@click.option("--ay-g", type=float, default=None, help="Lateral acceleration in g (alternative to --ay).")
@json_option
def setup(car, overrides, speed, speed_kph, ax, ay, ay_g, as_json):
    """Static corner loads, axle and cross weights, wheel rates, ride frequencies, roll stiffness, LLTD,
    roll gradient, and the four tire loads at a given state.  A state at which a wheel load would be negative
    (the wheel has lifted: the linear load transfer no longer holds) is refused, naming the ay at which the
    inner wheels lift.

    \b
    Examples:
      lapsim setup fst05e
      lapsim setup fst05e --speed-kph 60 --ay-g 1.5 --json
    """
    from lapsim.config.loader import load_car
    from lapsim.constants import G
    from lapsim.errors import InputError
    from lapsim.vehicle.setup_report import setup_report

    if ay is not None and ay_g is not None:
        raise InputError("give --ay (m/s²) or --ay-g, not both")
    ay = ay_g * G if ay_g is not None else (ay or 0.0)
    v = resolve_speed(speed, speed_kph) or 0.0
    c = load_car(car, overrides)
    print_summary(setup_report(c, v, ax, ay), as_json, title=f"setup — {c.name}")
