"""The worker: solve one chunk of variants for every event of a study.

:func:`run_chunk` is a plain module-level function of a picklable :class:`Chunk`, so it runs the same under
``fork``, ``spawn``/``forkserver`` and on Dask workers.  What is shared is built once per process and reused
by every chunk: tracks (``_TRACKS``, :func:`event_track`) and event modules; Magic Formula tires are cached by the
tire factory.  A base car's racing line (``--line-from base``) comes solved inside the chunk's event options.  Per
chunk, the base car's tables that no variant changes are validated once (:func:`lapsim.config.loader.variant_builder`).

Per event, a module with ``solve_batch(cars, track, options) -> list[Result | Exception]`` gets the chunk's
cars at once; otherwise (or if the batch call itself raises) ``solve`` runs per car.  Any exception of a
variant becomes a failed row -- the sweep goes on.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

#: (module name, track reference) -> track object, per process
_TRACKS: dict = {}


@dataclass
class Chunk:
    """A picklable unit of work."""

    base: dict          #: the raw car dict (fixed overrides applied)
    source: str | None  #: the car file (locates the .tir)
    events: list        #: of (event name, module name, track ref or None, options dict)
    variants: list      #: of (variant number, {key: value})
    changed: frozenset = frozenset()  #: the keys the fixed overrides set over the car file (loader.override_keys)
    line_from: str = "variant"  #: the study's ``line_from``, stated in each row that has a racing line


def error_text(err: BaseException) -> str:
    """One line describing an exception (lapsim errors are already one line)."""
    from lapsim.errors import LapsimError

    text = str(err) if isinstance(err, LapsimError) else f"{type(err).__name__}: {err}"
    return " ".join(text.split()) or type(err).__name__


def event_track(module, module_name: str, ref):
    """The track of an event of a chunk (``ref``: a file or bundled name, a track object, or None for the module's
    ``DEFAULT_TRACK``), loaded once per process."""
    key = (module_name, ref)
    if key not in _TRACKS:
        from lapsim.track import load_track

        t = module.DEFAULT_TRACK if ref is None else ref
        _TRACKS[key] = load_track(t) if isinstance(t, str) or hasattr(t, "__fspath__") else t
    return _TRACKS[key]


def solve_event(module, cars: list, track, options: dict) -> list:
    """Results (or exceptions) for ``cars``, batched when the module offers ``solve_batch``."""
    batch = getattr(module, "solve_batch", None)
    if batch is not None and len(cars) > 1:
        try:
            out = list(batch(cars, track, dict(options)))
            if len(out) == len(cars):
                return out
        except Exception:  # noqa: BLE001 - fall back to per-car solves to isolate the failing variant
            pass
    out = []
    for car in cars:
        try:
            out.append(module.solve(car, track, dict(options)))
        except Exception as err:  # noqa: BLE001 - a failed variant is a row, not a crash
            out.append(err)
    return out


def run_chunk(chunk: Chunk) -> list[dict]:
    """Rows ``{variant, event, summary..., status, error}`` for every variant × event of ``chunk``."""
    from pathlib import Path

    from lapsim.config.loader import variant_builder

    build_car = variant_builder(chunk.base, Path(chunk.source) if chunk.source else None, chunk.changed)
    cars, errors = [], []
    for number, assignments in chunk.variants:
        try:
            cars.append(build_car(assignments))
            errors.append(None)
        except Exception as err:  # noqa: BLE001
            cars.append(None)
            errors.append(error_text(err))
    ok = [i for i, c in enumerate(cars) if c is not None]
    rows: list[dict] = []
    per_event = []
    for name, module_name, track_ref, options in chunk.events:
        results = [None] * len(cars)
        try:
            module = importlib.import_module(module_name)
            track = event_track(module, module_name, track_ref)
            solved = solve_event(module, [cars[i] for i in ok], track, options)
        except Exception as err:  # noqa: BLE001 - e.g. a track that fails to build: every variant fails
            solved = [err] * len(ok)
        for i, r in zip(ok, solved):
            results[i] = r
        per_event.append((name, results))
    for i, (number, _assign) in enumerate(chunk.variants):
        for name, results in per_event:
            row = {"variant": number, "event": name}
            if errors[i] is not None:
                row.update(status="failed", error="car: " + errors[i])
            else:
                r = results[i]
                if isinstance(r, BaseException) or r is None:
                    row.update(status="failed", error=error_text(r) if r is not None else "no result")
                else:
                    try:
                        summary = {k: v for k, v in r.summary.items() if k != "event"}
                    except Exception as err:  # noqa: BLE001
                        row.update(status="failed", error=error_text(err))
                    else:
                        if summary.get("line", "centreline") != "centreline":
                            summary["line_from"] = chunk.line_from
                        row["summary"] = summary
                        row.update(status="ok", error="")
            rows.append(row)
    return rows
