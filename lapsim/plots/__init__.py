"""Figures (matplotlib, Agg backend, imported lazily by the commands that draw them).

This package module stays import-light: no matplotlib, numpy or pandas at import time.  The entry points:

* :func:`plot_result` ``(trace, metadata, path=None)`` -- the figure for one result or sweep file, chosen by
  ``metadata["event"]`` (or ``metadata["kind"] == "sweep"``); written to ``path`` (.png/.svg) when given;
* :func:`plot_comparison` ``(trace_a, meta_a, trace_b, meta_b, path=None)`` -- two results overlaid, Δt vs s;
* :func:`plot_files` ``(paths, out)`` -- the ``lapsim plot`` command's work;
* :func:`save` ``(fig, path)`` -- atomic write (temporary file + rename).

Every plot function returns the matplotlib Figure so tests can inspect its artists.
"""

from __future__ import annotations

#: event name -> (module, function) of its figure.
EVENT_PLOTS = {
    "lap": ("lapsim.plots.lap", "plot_lap"),
    "autocross": ("lapsim.plots.lap", "plot_lap"),
    "endurance": ("lapsim.plots.lap", "plot_lap"),
    "acceleration": ("lapsim.plots.longitudinal", "plot_longitudinal"),
    "braking": ("lapsim.plots.longitudinal", "plot_longitudinal"),
    "launch": ("lapsim.plots.longitudinal", "plot_longitudinal"),
    "skidpad": ("lapsim.plots.skidpad", "plot_skidpad"),
    "step-steer": ("lapsim.plots.longitudinal", "plot_time_history"),
    "ramp-steer": ("lapsim.plots.longitudinal", "plot_time_history"),
    "manoeuvre": ("lapsim.plots.longitudinal", "plot_time_history"),
    "transient-skidpad": ("lapsim.plots.longitudinal", "plot_time_history"),
}


def save(fig, path):
    """Write ``fig`` to ``path`` (.png or .svg by extension) atomically; returns the Path."""
    from lapsim.plots.style import save as _save

    return _save(fig, path)


def figure_for(trace, metadata, **options):
    """The Figure for one result (or sweep) table, dispatching on the metadata."""
    import importlib

    metadata = metadata or {}
    if metadata.get("kind") == "sweep":
        from lapsim.plots.sweep import plot_sweep

        return plot_sweep(trace, metadata, metric=options.get("metric"))
    event = metadata.get("event")
    if event in EVENT_PLOTS:
        module, attr = EVENT_PLOTS[event]
        return getattr(importlib.import_module(module), attr)(trace, metadata)
    if trace is not None and ("t_s" in trace.columns or "s_m" in trace.columns):
        from lapsim.plots.longitudinal import plot_time_history

        return plot_time_history(trace, metadata)
    from lapsim.errors import InputError

    what = event or metadata.get("kind") or "unknown"
    raise InputError(f"no figure for a {what!r} result (events: {', '.join(sorted(EVENT_PLOTS))}, or a sweep file)")


def plot_result(trace, metadata, path=None, **options):
    """The figure for a result; saved to ``path`` when given.  Returns the Figure."""
    fig = figure_for(trace, metadata, **options)
    if path is not None:
        save(fig, path)
    return fig


def plot_comparison(trace_a, meta_a, trace_b, meta_b, path=None, labels=("A", "B")):
    """Two results overlaid with Δt = t_B − t_A vs distance; saved to ``path`` when given.  Returns the Figure."""
    from lapsim.plots.compare import plot_compare

    fig = plot_compare(trace_a, meta_a, trace_b, meta_b, labels=labels)
    if path is not None:
        save(fig, path)
    return fig


def plot_files(paths, out, **options):
    """Read one result/sweep file (its own figure) or two (the comparison) and write the figure to ``out``."""
    from lapsim.errors import InputError
    from lapsim.results.io import read_result

    from pathlib import Path

    from lapsim.plots.style import FORMATS

    if Path(out).suffix.lower() not in FORMATS:
        raise InputError(f"{out}: unknown figure format {Path(out).suffix or '(none)'!r}; allowed: .png, .svg")
    paths = list(paths)
    if not 1 <= len(paths) <= 2:
        raise InputError(f"lapsim plot takes one or two result files, got {len(paths)}")
    loaded = []
    for p in paths:
        try:
            loaded.append(read_result(p))
        except FileNotFoundError:
            raise InputError(f"{p}: no such file") from None
        except Exception as err:
            raise InputError(f"{p}: not a lapsim result file ({type(err).__name__}: {err})") from None
    if len(loaded) == 1:
        return plot_result(*loaded[0], out, **options)
    (ta, ma), (tb, mb) = loaded
    if ma.get("kind") == "sweep" or mb.get("kind") == "sweep":
        raise InputError("comparison plots take two result files, not sweep files (use lapsim compare for sweeps)")
    ea, eb = (m.get("event") or m.get("product") or m.get("kind") for m in (ma, mb))
    if ea != eb:
        raise InputError(f"{paths[0]} is a {ea or 'unknown'} result and {paths[1]} a {eb or 'unknown'} result: a "
                         "comparison plot overlays two results of the same event")
    return plot_comparison(ta, ma, tb, mb, out)
