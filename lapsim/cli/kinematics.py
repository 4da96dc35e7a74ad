"""``lapsim kinematics CAR``: suspension kinematics from the car file's hardpoints (docs/kinematics.md)."""

from __future__ import annotations

import click

from lapsim.cli.common import car_argument, format_value, json_option, plot_option, print_summary, set_option


@click.command("kinematics")
@car_argument
@set_option
@click.option("--travel-mm", "travel_range", default="-30:30:5", show_default=True,
              help="Wheel travel (bump > 0, both wheels of an axle together), mm: start:stop:step or a comma list.")
@click.option("--rack-mm", "rack_range", default=None,
              help="Also the front road-wheel steer angles against rack travel (mm, > 0 = rack to the left) at "
                   "zero wheel travel: start:stop:step or a comma list.")
@click.option("--roll-deg", "roll_range", default=None,
              help="Also the roll centre in body roll (deg, > 0 rolled to the right as in a left turn; equal and "
                   "opposite wheel travels): its height above the ground and lateral offset, start:stop:step or a "
                   "comma list.")
@json_option
@plot_option
def kinematics(car, overrides, travel_range, rack_range, roll_range, as_json, plot):
    """Camber, toe, roll-centre height, motion ratios, kingpin inclination, caster, scrub radius and anti-dive /
    anti-squat of CAR's double-wishbone corners from [suspension.front.hardpoints] /
    [suspension.rear.hardpoints], over wheel travel (and rack travel).

    \b
    Examples:
      lapsim kinematics my-car.toml --travel-mm -30:30:5 --plot k.png
      lapsim kinematics my-car.toml --rack-mm -20:20:5 --json
      lapsim kinematics my-car.toml --roll-deg -3:3:1
    """
    import numpy as np

    from lapsim.config.loader import load_car
    from lapsim.rangespec import parse_range
    from lapsim.vehicle.kinematics import MM, car_kinematics

    c = load_car(car, overrides)
    travel = np.asarray(parse_range(travel_range, key="--travel-mm"), float) * MM
    rack = None if rack_range is None else np.asarray(parse_range(rack_range, key="--rack-mm"), float) * MM
    roll = None if roll_range is None else np.radians(np.asarray(parse_range(roll_range, key="--roll-deg"), float))
    res = car_kinematics(c, travel, rack, roll)
    if plot:
        from lapsim.plots.kinematics import plot_kinematics

        plot_kinematics(res, plot)  # atomic: lapsim.plots.style.save
        click.echo(f"wrote {plot}", err=True)
    if as_json:
        print_summary(res, True)
        return
    click.echo(f"kinematics — {c.name}")
    for axle in ("front", "rear"):
        if axle not in res:
            continue
        print_summary(res[axle]["static"], False, title=f"{axle} (static)")
        curves = {"travel_mm": res["travel_mm"], **res[axle]["curves"]}
        _table(curves)
        for extra in ("steer", "roll"):
            if extra in res[axle]:
                _table(res[axle][extra])


def _table(columns: dict) -> None:
    """Aligned columns, one row per point."""
    names = list(columns)
    width = {n: max(len(n), 9) for n in names}
    click.echo("  " + "  ".join(f"{n:>{width[n]}}" for n in names))
    for i in range(len(columns[names[0]])):
        click.echo("  " + "  ".join(f"{_cell(columns[n][i]):>{width[n]}}" for n in names))


def _cell(value) -> str:
    return "-" if value is None else format_value(round(value, 6))
