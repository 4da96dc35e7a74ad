"""``lapsim check CAR``: validate a car file and print the resolved parameters."""

from __future__ import annotations

import json

import click

from lapsim.cli.common import car_argument, set_option


@click.command("check")
@car_argument
@set_option
@click.option("--json", "as_json", is_flag=True, help="Print the resolved parameters as JSON.")
def check(car, overrides, as_json):
    """Validate CAR (file or bundled name) and print every resolved parameter with its default filled in; a value
    derived from [suspension.<axle>.hardpoints] (roll centre, roll camber, motion ratios) is marked "from
    hardpoints" (--json: the file's parameters, the hardpoints tables among them).

    \b
    Example:
      lapsim check cars/fst05e.toml --set mass.total=270
    """
    from lapsim.config.loader import load_car

    c = load_car(car, overrides)
    if as_json:
        click.echo(json.dumps(c.params, sort_keys=False))
        return
    click.echo(f"ok: {c.source or c.name} (sha256 {c.sha256()[:12]})")
    for note in c.tire_notes():
        click.echo(f"note: {note}", err=True)

    from lapsim.vehicle.kinematics import derived_rows

    derived = dict(derived_rows(c))  # the vehicle model uses these in place of the typed keys

    def show(table, prefix=""):
        for key, value in table.items():
            if isinstance(value, dict):
                show(value, f"{prefix}{key}.")
            elif f"{prefix}{key}" in derived:
                click.echo(f"  {prefix}{key} = {derived[prefix + key]:.6g} from hardpoints")
            else:
                click.echo(f"  {prefix}{key} = {json.dumps(value)}")

    show(c.params)
