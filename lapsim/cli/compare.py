"""``lapsim compare BASELINE NEW``: old vs new per event (and variant); exit 1 when anything got worse."""

from __future__ import annotations

import sys

import click

from lapsim.cli.common import json_option


@click.command("compare")
@click.argument("baseline", type=click.Path(dir_okay=False))
@click.argument("new", type=click.Path(dir_okay=False))
@click.option("--tolerance", default="1e-9", show_default=True,
              help="Allowed worsening: relative (1e-9, 0.5%) or absolute with the metric's unit (0.01s).")
@click.option("--event", "events", multiple=True, help="Compare only this event (repeatable).")
@click.option("--metric", default="time_s", show_default=True, help="Summary key to compare.")
@click.option("--higher-is-better", is_flag=True, help="For metrics like ay_g: a lower new value is worse.")
@click.option("--all", "show_all", is_flag=True, help="List every row, not only the changed ones.")
@click.option("--allow-different-car", is_flag=True,
              help="Compare results of different cars (car name) instead of refusing; the report still says so.")
@json_option
def compare(baseline, new, tolerance, events, metric, higher_is_better, show_all, allow_different_car, as_json):
    """Compare result or sweep files BASELINE and NEW (Parquet, or CSV with its .json sidecar).

    \b
    A text or boolean metric (--metric limit) is the same or "changed"; changed counts as worse.
    The report names what differs between the runs: the resolved car keys whose values differ, the track
    and the lapsim version.  Results of different events are refused, of different cars too unless
    --allow-different-car.
    Exit code 0: nothing worse than the tolerance; 1: something is worse, changed (text metric) or newly
    fails; 2: bad input, an event/variant on one side only, different events, or different cars.
    Examples:
      lapsim compare baseline/fst05e-skidpad.parquet out/fst05e-skidpad.parquet
      lapsim compare old-sweep.parquet new-sweep.parquet --tolerance 0.5%
      lapsim compare old.parquet new.parquet --metric ay_g --higher-is-better --tolerance 0.001g
    """
    import json

    from lapsim.cli.common import format_value
    from lapsim.sweep.compare import compare_files

    report = compare_files(baseline, new, metric=metric, tolerance=tolerance, events=events,
                           higher_is_better=higher_is_better, allow_different_car=allow_different_car)
    if as_json:
        click.echo(json.dumps(report, allow_nan=False, default=str))
    else:
        for line in change_lines(report):
            click.echo(line)
        rows = [r for r in report["rows"] if show_all or r["verdict"] != "same"]
        keys = report["keys"]
        header = [*keys, f"old {metric}", f"new {metric}", "delta", "delta %", "verdict"]
        table = [[format_value(r[k]) for k in keys]
                 + [_value(r["old"]), _value(r["new"]),
                    "-" if r["delta"] is None else f"{r['delta']:+.4g}",
                    "-" if r["delta_rel"] is None else f"{100 * r['delta_rel']:+.3g}%", r["verdict"]]
                 for r in rows]
        if table:
            widths = [max(len(h), *(len(row[i]) for row in table)) for i, h in enumerate(header)]
            click.echo("  ".join(h.ljust(w) for h, w in zip(header, widths)))
            for row in table:
                click.echo("  ".join(c.ljust(w) for c, w in zip(row, widths)))
        n = len(report["rows"])
        n_changed = sum(r["verdict"] == "changed" for r in report["rows"])
        click.echo(f"{n} rows compared on {metric} (tolerance {tolerance}): {report['worse']} worse"
                   + (f" ({n_changed} changed)" if n_changed else "") + ", "
                   f"{sum(r['verdict'] == 'better' for r in report['rows'])} better, "
                   f"{sum(r['verdict'] == 'same' for r in report['rows'])} same")
    if report["worse"]:
        sys.exit(1)  # click (standalone_mode=False) would swallow click.exceptions.Exit


def _value(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def change_lines(report: dict, limit: int = 20) -> list[str]:
    """What differs between the two runs, as report lines (car, car keys, track, lapsim version)."""
    lines = []
    if report.get("different_car"):
        car = report["car"]
        lines.append(f"different cars: {car['old']} (baseline) vs {car['new']} (new)")
    params = report.get("changed_parameters")
    if params is None:
        lines.append("car keys: not recorded in both files (no parameters metadata)")
    elif params:
        lines.append(f"car keys changed ({len(params)}):")
        for p in params[:limit]:
            lines.append(f"  {p['key']}: {_value(p['old'])} -> {_value(p['new'])}")
        if len(params) > limit:
            lines.append(f"  ... and {len(params) - limit} more (--json lists them all)")
    track = report.get("changed_track")
    if track:
        if isinstance(track["old"], dict):
            for e in sorted(set(track["old"]) | set(track["new"])):
                lines.append(f"track changed ({e}): {track['old'].get(e, '-')} -> {track['new'].get(e, '-')}")
        else:
            keys = f" ({', '.join(track['keys'])} differ)" if track.get("keys") else ""
            lines.append(f"track changed: {track['old']} -> {track['new']}{keys}")
    version = report.get("changed_version")
    if version:
        lines.append(f"lapsim version changed: {version['old'] or '-'} -> {version['new'] or '-'}")
    if not lines:
        lines = ["inputs identical: same car keys, track and lapsim version"]
    return lines
