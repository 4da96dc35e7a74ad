"""``lapsim log show|track|overlay|fit ...``: logged data (the work is in :mod:`lapsim.logs`; docs/logs.md)."""

from __future__ import annotations

import click

from lapsim.cli.common import json_option, plot_option, set_option

LAPS_HELP = ("Lap split: beacon (the header's Beacon Markers, else a lap channel), gps (a start/finish line, "
             "--start-line), none; auto: beacon when the log has markers or a lap channel, gps with --start-line, "
             "else none.")


def log_argument(f):
    return click.argument("log", type=click.Path(dir_okay=False), metavar="LOG")(f)


def reading_options(f):
    f = click.option("--max-gap", "max_gap", type=float, default=0.5, show_default=True,
                     help="Longest dropout (gap in time or empty cells), s, bridged by linear interpolation; a "
                          "longer one is an error.")(f)
    f = click.option("--start-line", "start_line", default=None, metavar="LAT,LON",
                     help="GPS start/finish line through this point (deg), normal to the direction of travel "
                          "(--laps gps; default: the first fix).")(f)
    f = click.option("--laps", "laps", type=click.Choice(["auto", "beacon", "gps", "none"]), default="auto",
                     show_default=True, help=LAPS_HELP)(f)
    f = click.option("--channels", "channel_map", type=click.Path(dir_okay=False), default=None, metavar="MAP",
                     help="TOML channel map: the log's own channel names (and units, scale) for lapsim's "
                          "(docs/logs.md).")(f)
    return f


def _read(log, channel_map, max_gap, laps, start_line):
    from lapsim.logs.chmap import load_channel_map
    from lapsim.logs.laps import parse_start_line, split_laps
    from lapsim.logs.read import read_log

    cmap = load_channel_map(channel_map) if channel_map else None
    data = read_log(log, cmap, max_gap=max_gap)
    lap_list, method = split_laps(data, laps, parse_start_line(start_line))
    return data, lap_list, method


@click.group("log")
def log():
    """Logged data: read a log (MoTeC i2 / AiM Race Studio CSV export, plain CSV, lapsim export), build a track
    from it, lay a simulated lap over it, fit car parameters to it.  See docs/logs.md."""


@log.command("show")
@log_argument
@reading_options
@json_option
def show(log, channel_map, laps, start_line, max_gap, as_json):
    """Read LOG and print what it holds: format, channels recognised (lapsim name <- the log's name [unit]),
    channels not used, repairs made, and the laps.

    \b
    Examples:
      lapsim log show session.csv
      lapsim log show team.csv --channels team-map.toml --json
      lapsim log show gps.csv --laps gps --start-line 47.22310,8.81630
    """
    import json

    from lapsim.logs.channels import CHANNELS
    from lapsim.logs.read import FORMAT_NAMES, log_summary

    data, lap_list, method = _read(log, channel_map, max_gap, laps, start_line)
    summary = log_summary(data, lap_list, method)
    if as_json:
        click.echo(json.dumps(summary, separators=(", ", ": "), allow_nan=False))
        return
    by_col = {c.column: c for c in CHANNELS.values()}
    prod = ", written by lapsim" if data.producer == "lapsim" else ""
    click.echo(f"{log}: {FORMAT_NAMES[data.format]}{prod}")
    click.echo(f"  {data.t.size} samples, {data.duration:.3f} s at {data.rate_hz:.4g} Hz")
    click.echo("  channels:")
    for col, (name, unit, scale) in data.sources.items():
        flip = f" × {scale:g}" if scale != 1.0 else ""
        click.echo(f"    {by_col[col].key:<16} {col:<20} <- {name}{f' [{unit}]' if unit else ''}{flip}")
    if data.unused:
        click.echo("  not used: " + ", ".join(f"{n} [{u}]" if u else n for n, u in data.unused))
    for r in data.repairs:
        click.echo(f"  repaired: {r}")
    if lap_list:
        click.echo(f"  laps ({method}):")
        for lap in lap_list:
            extra = "" if lap.complete else "  (incomplete)"
            dist = f"  {lap.distance:8.1f} m" if lap.distance == lap.distance else ""
            click.echo(f"    {lap.number:3d}  {lap.start:9.3f} - {lap.end:9.3f} s  {lap.time:8.3f} s{dist}{extra}")
    else:
        click.echo("  laps: none (no beacon markers or lap channel; --laps gps splits by a GPS line)")


@log.command("track")
@log_argument
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="Track file to write (.toml; its centreline CSV is written beside it with .csv).  Default: "
                   "./<log>-track.toml.")
@click.option("--lap", "lap", type=click.IntRange(1), default=None,
              help="Lap to build the track from (lapsim log show lists them; default: the fastest complete lap, "
                   "or the whole log when it has no laps).")
@click.option("--curvature", "source", type=click.Choice(["auto", "yaw", "ay", "gps"]), default="auto",
              show_default=True,
              help="Curvature from speed and yaw rate (yaw), speed and lateral acceleration (ay), or the GPS / x-y "
                   "path (gps); auto: the first of these the log has.")
@click.option("--cutoff", "cutoff", type=float, default=2.0, show_default=True,
              help="Curvature filter: the wavelength, m, at which the Gaussian (zero-phase, distance-domain) filter "
                   "halves the amplitude.")
@click.option("--kind", "kind", type=click.Choice(["auto", "closed", "open"]), default="auto", show_default=True,
              help="closed/open track; auto: closed when the path ends near where it started (5 % of its length, "
                   "at least 10 m, and 30 deg).")
@click.option("--mesh", "mesh", type=float, default=0.5, show_default=True,
              help="Spacing of the written centreline points and the track file's mesh, m.")
@click.option("--name", "name", default=None, help="Track name (default: the --out file's stem).")
@reading_options
@json_option
@click.option("--no-write", is_flag=True, help="Do not write the files.")
@plot_option
def track(log, out, lap, source, cutoff, kind, mesh, name, channel_map, laps, start_line, max_gap, as_json,
          no_write, plot):
    """Build an ordinary lapsim track (track TOML + centreline CSV) from LOG: curvature from speed and yaw rate,
    speed and lateral acceleration, or the GPS path; filtered; closed when the lap ends where it started.

    \b
    Examples:
      lapsim log track session.csv --out fsg.toml
      lapsim log track session.csv --lap 3 --curvature ay --cutoff 4 --out fsg.toml
      lapsim log track autocross.csv --laps none --kind open --out ax.toml --json --plot ax.png
    """
    from pathlib import Path

    from lapsim.cli.common import print_summary, safe_slug
    from lapsim.logs.track import pick_lap, track_from_log, write_track
    from lapsim.results.io import check_output_path

    if out is None:
        out = f"./{safe_slug(Path(log).stem, fallback='log')}-track.toml"
    if Path(out).suffix.lower() != ".toml":
        from lapsim.errors import InputError

        raise InputError(f"--out {out}: a track file ends in .toml (its CSV is written beside it)")
    if not no_write:
        check_output_path(out)
    data, lap_list, _ = _read(log, channel_map, max_gap, laps, start_line)
    chosen = pick_lap(lap_list, lap)
    lt = track_from_log(data, chosen, source=source, cutoff=cutoff, kind=kind, mesh=mesh)
    import os

    summary = {"track": str(out), "csv": os.path.splitext(str(out))[0] + ".csv", **lt.summary()}
    if not no_write:
        origin = Path(log).name + (f" lap {chosen.number}" if chosen is not None else "")
        write_track(lt, out, name=name, mesh=mesh, origin=origin)
        click.echo(f"wrote {out} and {summary['csv']}", err=True)
    if plot:
        from lapsim.logs.track import plot_track

        plot_track(lt, plot, title=f"track from {Path(log).name}" + (f" lap {chosen.number}" if chosen else ""))
        click.echo(f"wrote {plot}", err=True)
    for note in lt.notes:
        click.echo(f"note: {note}", err=True)
    print_summary(summary, as_json, title=f"track from {log}")


@log.command("overlay")
@click.argument("result", type=click.Path(dir_okay=False), metavar="RESULT")
@log_argument
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="Figure file (.png or .svg; default ./<log>-overlay.png).")
@click.option("--lap", "lap", type=click.IntRange(1), default=None,
              help="Logged lap to compare (default: the fastest complete lap, or the whole log without laps).")
@click.option("--car", "car", default=None,
              help="The car of the run, for its GGV (default: the result's car file; it must give the result's "
                   "car_sha256, so give --set as the run had them).")
@set_option
@reading_options
@json_option
@click.option("--no-write", is_flag=True, help="Do not draw the figure.")
def overlay(result, log, out, lap, car, overrides, channel_map, laps, start_line, max_gap, as_json, no_write):
    """Lay the simulation RESULT (lapsim run lap|autocross) over LOG: speed, ax, ay and Δt over distance, the
    logged g-g over the car's GGV (envelope use), and the time differences per sector and per corner; steering,
    body slip and wheel loads too when the log has them.

    \b
    Examples:
      lapsim log overlay fst05e-lap.parquet session.csv --out overlay.png
      lapsim log overlay fst05e-lap.parquet session.csv --lap 3 --json --no-write
    """
    import json
    from pathlib import Path

    from lapsim.cli.common import check_plot_path, safe_slug
    from lapsim.errors import InputError
    from lapsim.logs.overlay import overlay as compute, plot_overlay
    from lapsim.logs.track import pick_lap
    from lapsim.results.io import read_result

    if out is None:
        out = f"./{safe_slug(Path(log).stem, fallback='log')}-overlay.png"
    if not no_write:
        check_plot_path(None, None, out)
    try:
        trace, metadata = read_result(result)
    except FileNotFoundError:
        raise InputError(f"{result}: no such file") from None
    except Exception as err:  # noqa: BLE001 - any unreadable file is bad input
        raise InputError(f"{result}: not a lapsim result file ({type(err).__name__}: {err})") from None
    if metadata.get("event") not in ("lap", "autocross"):
        raise InputError(f"{result}: a {metadata.get('event') or metadata.get('kind') or 'non-lap'} result; overlay "
                         "needs a lap or autocross result (lapsim run lap|autocross)")
    car_obj = _result_car(result, metadata, car, overrides)
    from lapsim.solvers.ggv import car_ggv

    ggv = car_ggv(car_obj)
    data, lap_list, _ = _read(log, channel_map, max_gap, laps, start_line)
    chosen = pick_lap(lap_list, lap)
    res = compute(trace, metadata, data, chosen, ggv)
    if not no_write:
        plot_overlay(res, ggv, out, title=f"{metadata.get('car', '')} {metadata.get('event', '')} vs {Path(log).name}")
        click.echo(f"wrote {out}", err=True)
    su = res["summary"]
    if as_json:
        click.echo(json.dumps(su, separators=(", ", ": "), allow_nan=False))
        return
    click.echo(f"{result} vs {log}" + (f" lap {su['lap']}" if su["lap"] else ""))
    click.echo(f"  lap time: log {su['time_log_s']:.3f} s, simulation {su['time_sim_s']:.3f} s, "
               f"Δ {su['delta_s']:+.3f} s; distance scale {su['distance_scale']:.4f}; speed RMS difference "
               f"{su['speed_rms_diff_mps']:.3f} m/s")
    if "envelope_use_mean" in su:
        click.echo(f"  envelope use: mean {su['envelope_use_mean']:.3f}, p90 {su['envelope_use_p90']:.3f}")
    wheel = [(k, v) for k, v in su.items() if "_rms_diff_" in k and k != "speed_rms_diff_mps"]
    if wheel:
        click.echo("  RMS difference (log − sim): " + ", ".join(
            f"{k.replace('_rms_diff', '')} {v:.3g}" for k, v in wheel))
    click.echo(f"  sectors ({su['sectors_from']}):")
    for sec in su["sectors"]:
        click.echo(f"    S{sec['sector']}  {sec['start_m']:7.1f}-{sec['end_m']:7.1f} m  "
                   f"log {sec['time_log_s']:7.3f} s  sim {sec['time_sim_s']:7.3f} s  Δ {sec['delta_s']:+.3f} s")
    click.echo("  corners:")
    for c in su["corners"]:
        use = f"  use p90 {c['envelope_use_p90']:.2f}" if "envelope_use_p90" in c else ""
        if "steering_wheel_excess_deg" in c:
            use += f"  steer {c['steering_wheel_excess_deg']:+.1f}°"
        click.echo(f"    C{c['corner']:<3} {c['start_m']:7.1f}-{c['end_m']:7.1f} m {c['direction']:<5} "
                   f"R {c['radius_min_m']:5.1f} m  v_min log {c['v_min_log_mps'] * 3.6:5.1f} sim {c['v_min_sim_mps'] * 3.6:5.1f} km/h  "
                   f"Δ {c['delta_s']:+.3f} s{use}")


def _result_car(result, metadata, car, overrides):
    """The car of a result: --car/--set, else the result's car file; it must match the result's car_sha256."""
    from lapsim.config.loader import load_car
    from lapsim.errors import InputError

    ref = car or metadata.get("car_file")
    if not ref:
        raise InputError(f"{result}: the result names no car file; give --car (and --set as the run had them)")
    car_obj = load_car(ref, overrides)
    if metadata.get("car_sha256") and car_obj.sha256() != metadata["car_sha256"]:
        raise InputError(f"{result}: the car {ref}{' with --set' if overrides else ''} is not the car of this run "
                         "(its parameters differ from the result's car_sha256); give --car and the --set the run "
                         "used")
    return car_obj


@log.command("fit")
@click.argument("car", metavar="CAR")
@log_argument
@click.option("--vary", "vary", multiple=True, metavar="KEY[=LO:HI]", required=True,
              help="A car key to fit (repeatable), or a driver factor: driver.factor (the fraction of the GGV the "
                   "driver uses), driver.factor_slow_corners (R <= 15 m), driver.factor_fast_corners (15-60 m); "
                   "bounds LO:HI (default: 0.5-1.5 × the car's value).")
@click.option("--track", "track", default=None,
              help="Track of the log (file or bundled name; default: built from the log like lapsim log track).")
@click.option("--target", "target", type=click.Choice(["speed", "time"]), default="speed", show_default=True,
              help="Residuals: the speed trace every 1 m (speed) or the lap time (time: one parameter).")
@click.option("--lap", "lap", type=click.IntRange(1), default=None,
              help="Logged lap to fit (default: the fastest complete lap, or the whole log without laps).")
@click.option("--out", "out", type=click.Path(dir_okay=False), default=None,
              help="Write the fitted car file (TOML; the car file with --set and the fitted keys applied).")
@set_option
@reading_options
@json_option
def fit(car, log, vary, track, target, lap, out, overrides, channel_map, laps, start_line, max_gap, as_json):
    """Fit car parameters to LOG: bounded least squares (scipy.optimize) of the simulated lap's speed trace (or
    lap time) against the logged one; prints the fitted values, their standard errors and the residuals.

    \b
    Examples:
      lapsim log fit fst05e session.csv --vary tires.lambda_mu_y --vary aero.cl_a --track fsg.toml
      lapsim log fit fst05e session.csv --vary driver.factor=0.7:1.1 --json
      lapsim log fit cars/my.toml session.csv --vary aero.cl_a=2:5 --out my-fitted.toml
    """
    import json
    import tempfile
    from pathlib import Path

    from lapsim.errors import InputError
    from lapsim.logs.fit import car_text, fit as run_fit
    from lapsim.logs.track import pick_lap, track_from_log, write_track
    from lapsim.results.io import atomic_write, check_output_path
    from lapsim.track import load_track
    from lapsim.track.types import Circuit

    if out is not None:
        if Path(out).suffix.lower() != ".toml":
            raise InputError(f"--out {out}: a car file ends in .toml")
        check_output_path(out)
    data, lap_list, _ = _read(log, channel_map, max_gap, laps, start_line)
    chosen = pick_lap(lap_list, lap)
    if track is None:
        with tempfile.TemporaryDirectory(prefix="lapsim-fit-") as tmp:
            toml, _ = write_track(track_from_log(data, chosen), Path(tmp) / "log-track.toml")
            circuit = load_track(toml)
    else:
        circuit = load_track(track)
        if not isinstance(circuit, Circuit):
            raise InputError(f"--track {track}: a fit needs an open or closed track")
    standing = None if circuit.closed else True
    res = run_fit(car, overrides, data, chosen, circuit, list(vary), target=target, standing_start=standing)
    summary = res.summary()
    summary["track"] = track or "built from the log"
    if out is not None:
        text = car_text(car, overrides, res.overrides)
        atomic_write(Path(out), lambda tmp: Path(tmp).write_text(text, encoding="utf-8", newline="\n"))
        summary["car_out"] = str(out)
        click.echo(f"wrote {out}", err=True)
    if as_json:
        click.echo(json.dumps(summary, separators=(", ", ": "), allow_nan=False))
        return
    click.echo(f"fit of {car} to {log} ({target} residuals, {summary['points']} points, "
               f"{summary['evaluations']} lap solutions; track: {summary['track']})")
    for p in summary["parameters"]:
        err = f" ± {p['stderr']:.4g}" if "stderr" in p else ""
        bound = "  (at a bound)" if p["at_bound"] else ""
        click.echo(f"  {p['key']:<24} {p['start']:.6g} -> {p['value']:.6g}{err}   [{p['lo']:g}, {p['hi']:g}]{bound}")
    unit = "m/s" if target == "speed" else "s"
    click.echo(f"  residual RMS {summary['residual_rms']:.4g} {unit} (lag-1 correlation "
               f"{summary['residual_lag1_correlation']:.2f}); lap time: log {summary['lap_time_log_s']:.3f} s, "
               f"fitted car {summary['lap_time_fit_s']:.3f} s")
    if "correlation" in summary:
        click.echo("  correlation: " + "; ".join(" ".join(f"{c:+.2f}" for c in row) for row in summary["correlation"]))
