"""``lapsim sweep [CAR] --event E --vary KEY=SPEC ...``: many variants × events, one long table."""

from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path

import click

from lapsim.cli.common import json_option, output_options, plot_option, set_option


@click.command("sweep")
@click.argument("car", metavar="[CAR]", required=False)
@click.option("--event", "events", multiple=True, metavar="EVENT", help="Event to solve (repeatable).")
@click.option("--vary", "varies", multiple=True, metavar="KEY=SPEC",
              help="Grid axis: start:stop:step (stop included), a comma list, linspace(a,b,n), or choices "
                   "(open,locked); repeatable, full factorial.")
@click.option("--study", "study_file", type=click.Path(dir_okay=False), default=None,
              help="TOML study file (car, events, axes, zipped axes, sampling); see docs/sweeps.md.")
@set_option
@click.option("--line", type=click.Choice(["centreline", "min-curvature", "min-time"]), default=None,
              help="Racing line of every event (lap, autocross, endurance; as lapsim run --line); replaces a study "
                   "event's line.")
@click.option("--line-from", "line_from", type=click.Choice(["variant", "base"]), default=None,
              help="Whose racing line the variants drive: variant (each solves its own; default) or base (the "
                   "base car's, solved once, every variant timed on it); replaces the study file's line_from.")
@click.option("--jobs", "-j", type=int, default=None, help="Worker processes (default: all cores).")
@click.option("--chunk-size", type=int, default=None, help="Variants per task (default: automatic).")
@click.option("--executor", type=click.Choice(["local", "dask"]), default="local", show_default=True,
              help="Run chunks on local processes or on a Dask distributed cluster.")
@click.option("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786.")
@click.option("--points-ref", "points_ref", type=click.Path(dir_okay=False), default=None,
              help="TOML file with the competition's best times ([best] event = s): adds a points column.")
@click.option("--scoring", default=None, help="Scoring file or bundled name for --points-ref (default fsae2024).")
@click.option("--resume", is_flag=True,
              help="Continue an interrupted sweep: solve only the variants not kept in OUT.parts/ (re-running the "
                   "same command does this too; --resume also refuses to start afresh when nothing is kept).")
@click.option("--progress-file", "progress_file", type=click.Path(dir_okay=False), default=None,
              help="Keep a JSON file with done/total, variants per second, failures and the ETA up to date (about "
                   "once a second; format in docs/sweeps.md).")
@click.option("--quiet", "-q", is_flag=True,
              help="No progress (stderr: a line per ~10 % with an ETA; on a terminal a bar in place with variants/s "
                   "and failures), no summary line.")
@json_option
@output_options
@plot_option
def sweep(car, events, varies, study_file, overrides, line, line_from, jobs, chunk_size, executor, scheduler,
          points_ref, scoring, resume, progress_file, quiet, as_json, out, fmt, no_write, plot):
    """Solve every variant of CAR for each --event and write one row per variant × event.

    \b
    Finished chunks are kept in OUT.parts/ as they are solved; an interrupted sweep (Ctrl-C, a lost Dask
    scheduler) is resumed by running the same command again (or with --resume).
    Exit code 0: every variant solved; 1: some failed (their rows are written with status and error);
    2: bad input (also: OUT.parts/ keeps another study's results); 75: the executor was lost (what was done is
    kept; run the printed command to resume); 130: interrupted (the same).
    Examples:
      lapsim sweep fst05e --event skidpad --event acceleration \\
          --vary aero.cl_a=2.5:4.0:0.25 --vary mass.front_fraction=0.40,0.45,0.50 --out sweep.parquet
      lapsim sweep --study study.toml --jobs 8 --format csv --out sweep.csv
      lapsim sweep fst05e --event autocross --line min-time --line-from base \\
          --vary aero.cl_a=2.5:4.0:0.5 --out aero-on-the-optimal-line.parquet
      lapsim sweep fst05e --event acceleration --vary powertrain.final_drive=linspace(15,25,11) \\
          --executor dask --scheduler tcp://head:8786
    """
    import json

    from lapsim.cli.common import default_stem, write_output
    from lapsim.errors import InputError
    from lapsim.sweep.execute import SweepInterrupted, SweepStopped, finish, run_sweep
    from lapsim.sweep.store import parts_dir
    from lapsim.sweep.study import study_from_cli

    study = study_from_cli(car, events, varies, overrides, study_file, line=line, line_from=line_from)
    if resume and no_write:
        raise InputError("--resume needs the output file (its kept parts are in OUT.parts/): drop --no-write")
    if progress_file:
        from lapsim.results.io import check_output_path

        check_output_path(progress_file)
    best = sc = efficiency = None
    if points_ref:
        from lapsim.scoring import load_best, load_scoring

        ref = load_best(points_ref)
        sc = load_scoring(scoring or ref.get("scoring", "fsae2024"))
        best = ref["times"]
        efficiency = ref.get("efficiency")
    n_variants = study.n_variants()
    path = out   # the output file; without --out, known once the car's name is (the default name)

    def parts_for(car_name):
        nonlocal path
        path = path or f"./{default_stem(car_name, 'sweep', overrides)}.{fmt}"
        return parts_dir(path)

    def again() -> str:
        """The command that resumes this sweep."""
        return resume_command(car=car, study_file=study_file, events=events, varies=varies, overrides=overrides,
                              line=line, line_from=line_from, jobs=jobs, chunk_size=chunk_size, executor=executor,
                              scheduler=scheduler, points_ref=points_ref, scoring=scoring,
                              progress_file=progress_file, quiet=quiet, as_json=as_json, out=path, fmt=fmt, plot=plot)

    shown = None if quiet else _Progress(n_variants)
    recorder = _ProgressFile(progress_file, n_variants) if progress_file else None
    progress = _fan_out(shown, recorder)
    try:
        res = run_sweep(study, jobs=jobs, chunk_size=chunk_size, executor=executor, scheduler=scheduler,
                        progress=progress, best=best, scoring=sc, efficiency=efficiency,
                        parts=None if no_write else parts_for,
                        resume=resume)
    except SweepInterrupted as err:
        _stopped(shown, recorder, "interrupted", err, again)
        raise
    except SweepStopped as err:
        _stopped(shown, recorder, "stopped", err, again)
        raise
    except BaseException:
        if shown:
            shown.close()
        if recorder:
            recorder.close("failed")
        raise
    if shown:
        shown.close()
    stem = default_stem(res.metadata["car"], "sweep", overrides)
    try:
        write_output(res.table, res.metadata, out, fmt, no_write, stem)
    except BaseException:
        if recorder:
            recorder.close("failed", failed=res.n_failed_rows)
        raise   # the kept parts stay: the same command assembles the table again without solving
    finish(res)   # the table is written: its kept parts go
    if recorder:
        recorder.close("finished", failed=res.n_failed_rows)
    if plot:
        from lapsim.plots import plot_result

        plot_result(res.table, res.metadata, plot)  # time (or points) vs the varied keys, one line per event
        click.echo(f"wrote {plot}", err=True)
    summary = {"variants": res.n_variants, "events": len(study.events), "rows": len(res.table),
               "failed_rows": res.n_failed_rows}
    if as_json:
        click.echo(json.dumps(summary))
    elif not quiet:
        kept = f" ({res.n_kept} kept from an earlier run)" if res.n_kept else ""
        click.echo(f"sweep: {res.n_variants} variants × {len(study.events)} events = {len(res.table)} rows, "
                   f"{res.n_failed_rows} failed{kept}")
        if res.n_failed_rows:
            first = res.table[res.table["status"] != "ok"].iloc[0]
            click.echo(f"first failure: variant {first['variant']} {first['event']}: {first['error']}", err=True)
    if res.n_failed_rows:
        sys.exit(1)  # click (standalone_mode=False) would swallow click.exceptions.Exit


def _stopped(shown, recorder, state, err, again) -> None:
    """Ctrl-C or a lost executor: say how many variants are kept and how to resume."""
    if shown:
        shown.close()
    if recorder:
        recorder.close(state, done=err.kept)
    if err.parts is not None:
        click.echo(f"sweep {state}: {err.kept} of {err.total} variants kept in {err.parts}; resume with:\n"
                   f"  {again()}", err=True)
    else:
        click.echo(f"sweep {state}: nothing kept (--no-write)", err=True)


def resume_command(*, car, study_file, events, varies, overrides, jobs, chunk_size, executor, scheduler, points_ref,
                   scoring, progress_file, quiet, as_json, out, fmt, plot, line=None, line_from=None) -> str:
    """The ``lapsim sweep`` command line that resumes a sweep (the same study and output, plus ``--resume``)."""
    import shlex

    args = ["lapsim", "sweep"] + ([car] if car else [])
    args += ["--study", study_file] if study_file else []
    for flag, items in (("--event", events), ("--vary", varies), ("--set", overrides)):
        for item in items:
            args += [flag, item]
    for flag, value in (("--line", line), ("--line-from", line_from), ("--jobs", jobs), ("--chunk-size", chunk_size),
                        ("--scheduler", scheduler), ("--points-ref", points_ref), ("--scoring", scoring), ("--progress-file", progress_file),
                        ("--plot", plot)):
        if value is not None:
            args += [flag, str(value)]
    if executor != "local":
        args += ["--executor", executor]
    args += ["--out", str(out)]
    if Path(str(out)).suffix.lower() != f".{fmt}":
        args += ["--format", fmt]
    args += (["--quiet"] if quiet else []) + (["--json"] if as_json else []) + ["--resume"]
    return shlex.join(args)


def _fan_out(*sinks):
    sinks = [s for s in sinks if s is not None]
    if not sinks:
        return None

    def progress(done, failed):
        for s in sinks:
            s(done, failed)

    return progress


class _ProgressFile:
    """``--progress-file``: a JSON object other tools can read, rewritten atomically at most once a second and at
    the end (format in docs/sweeps.md)."""

    EVERY = 1.0

    def __init__(self, path, total: int, clock=time.monotonic, wall=time.time):
        self.path, self.total, self.clock, self.wall = path, int(total), clock, wall
        self.start = clock()
        self.base = None
        self.done = self.failed = 0
        self.last = None

    def __call__(self, done: int, failed: int) -> None:
        self.done, self.failed = int(done), int(failed)
        if self.base is None:
            self.base = self.done
        now = self.clock()
        if self.last is None or now - self.last >= self.EVERY or self.done >= self.total:
            self.write("running", now)

    def write(self, state: str, now: float) -> None:
        from lapsim.results.io import atomic_write

        elapsed = now - self.start
        solved = self.done - (self.base or 0)
        rate = solved / elapsed if solved > 0 and elapsed > 0 else None
        eta = (self.total - self.done) / rate if rate else (0.0 if self.done >= self.total else None)
        doc = {"state": state, "done": self.done, "total": self.total, "kept_at_start": self.base or 0,
               "failed_rows": self.failed, "elapsed_s": round(elapsed, 3),
               "variants_per_s": None if rate is None else round(rate, 3),
               "eta_s": None if eta is None else round(eta, 1), "updated_unix": round(self.wall(), 3)}
        text = json.dumps(doc) + "\n"
        atomic_write(Path(self.path), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
        self.last = now

    def close(self, state: str, done: int | None = None, failed: int | None = None) -> None:
        if done is not None:
            self.done = done
        if failed is not None:
            self.failed = failed
        if self.base is None:
            self.base = self.done
        self.write(state, self.clock())


def _clock(seconds: float) -> str:
    """42 s, 3:05, 1:02:03."""
    seconds = max(0, int(round(seconds)))
    if seconds < 60:
        return f"{seconds} s"
    h, rest = divmod(seconds, 3600)
    m, sec = divmod(rest, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


class _Progress:
    """Sweep progress on stderr, from the first second on (a sweep done within ``delay`` prints nothing).

    Called as ``progress(done, failed_rows)``; the first call (before any solve) gives the variants kept from an
    earlier run, which do not count towards the rate.  Off a terminal (a log file, CI): one line each time another
    ~10 % of the variants is done, with the rate, the failures, the elapsed time and the ETA.  On a terminal: a bar
    redrawn in place; a daemon thread redraws it once a second, so the ETA counts down between the (per-chunk)
    updates.  ETA = (total - done) / rate at the last update, minus the time since it, with rate = variants solved
    by this run / its elapsed time.
    """

    STEP = 0.1     # off a terminal: a line per this fraction of the variants
    BAR = 20       # characters of the terminal bar

    def __init__(self, total: int, delay: float = 1.0, stream=None, tty: bool | None = None, clock=time.monotonic):
        import threading

        self.total, self.delay, self.clock = max(int(total), 1), delay, clock
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)()) if tty is None else tty
        self.start = clock()
        self.done, self.failed, self.base, self.t_done, self.step = 0, 0, None, self.start, 0
        self.width = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None
        if self.tty:
            self._thread = threading.Thread(target=self._tick, name="lapsim-sweep-progress", daemon=True)
            self._thread.start()

    def rate(self) -> float | None:
        """Variants per second solved by this run (kept ones not counted), at the last update."""
        solved, elapsed = self.done - (self.base or 0), self.t_done - self.start
        return solved / elapsed if solved > 0 and elapsed > 0 else None

    def eta(self, now: float) -> float | None:
        rate = self.rate()
        if rate is None:
            return None
        return max((self.total - self.done) / rate - (now - self.t_done), 0.0)

    def line(self, now: float) -> str:
        eta, rate = self.eta(now), self.rate()
        pct = 100.0 * self.done / self.total
        speed = "?" if rate is None else f"{rate:.3g}" if rate < 100 else f"{rate:.0f}"
        text = (f"{pct:3.0f} % ({self.done}/{self.total} variants), {speed} variants/s, {self.failed} failed, "
                f"{_clock(now - self.start)} elapsed, ETA {'?' if eta is None else _clock(eta)}")
        if not self.tty:
            return "sweep: " + text
        filled = int(self.BAR * self.done / self.total)
        return f"sweep [{'#' * filled}{'.' * (self.BAR - filled)}] {text}"

    def __call__(self, done: int, failed: int = 0):
        now = self.clock()
        with self._lock:
            self.done, self.failed, self.t_done = int(done), int(failed), now
            if self.base is None:
                self.base, self.step = self.done, int(self.done / self.total / self.STEP + 1e-9)
                return
            if now - self.start <= self.delay:
                return
            if self.tty:
                self._draw(now)
                return
            step = int(self.done / self.total / self.STEP + 1e-9)
            if step > self.step:
                self.step = step
                self.stream.write(self.line(now) + "\n")
                self.stream.flush()

    def _draw(self, now: float) -> None:
        text = self.line(now)[:max(shutil.get_terminal_size((100, 24)).columns - 1, 20)]  # one line, never wrapped
        pad = max(self.width - len(text), 0)
        self.width = len(text)
        self.stream.write("\r" + text + " " * pad)
        self.stream.flush()

    def refresh(self):
        """Redraw the terminal line (the ETA moves on); the timer thread calls it once a second."""
        with self._lock:
            now = self.clock()
            if self.tty and now - self.start > self.delay and self.done < self.total:
                self._draw(now)

    def _tick(self):
        while not self._stop.wait(1.0):
            self.refresh()

    def close(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        with self._lock:
            if self.tty and self.width:
                self.stream.write("\n")
                self.stream.flush()
                self.width = 0
