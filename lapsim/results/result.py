"""The result of one event: summary scalars, a trace table and metadata.

Contract (docs/cli.md): the summary holds scalars only, always ``event``, ``car`` and ``time_s``; per-wheel
values are separate keys with corner suffixes ``_fl``, ``_fr``, ``_rl``, ``_rr``; keys carry unit suffixes.
Trace columns are unit-suffixed (``t_s``, ``s_m``, ``v_mps``, ``ax_mps2``, ``fz_fl_N`` ...), the same names in
every event.  Non-finite numbers never appear in a summary: a solver that cannot produce one raises
:class:`lapsim.errors.SolverError` instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from lapsim.errors import SolverError


@dataclass
class Result:
    """One solved event."""

    event: str
    car: Any                       #: the :class:`lapsim.vehicle.car.Car`
    summary: dict                  #: scalars (see module docstring)
    trace: Any = None              #: pandas.DataFrame of per-point channels (or a function building it: see below)
    track: dict = field(default_factory=dict)   #: track description (name, kind, parameters)
    notes: list = field(default_factory=list)   #: warnings (clipped tire inputs, wheel lift, ...; or a function)

    def __post_init__(self):
        self.summary = clean_summary({"event": self.event, "car": self.car.name, **self.summary})
        if "time_s" not in self.summary:
            raise SolverError(f"{self.event}: solver produced no time_s")

    def prepend_notes(self, notes) -> None:
        """Put ``notes`` (list of str) before the result's own notes, without repeats; lazy notes stay lazy."""
        notes = list(notes)
        if not notes:
            return
        own = self.__dict__.get("_notes")
        if callable(own):
            self.notes = lambda: list(dict.fromkeys([*notes, *own()]))
        else:
            self.notes = list(dict.fromkeys([*notes, *(own or [])]))

    def metadata(self) -> dict:
        """Metadata stored with the file under the schema-metadata key ``lapsim``."""
        from lapsim import __version__

        return {"lapsim_version": __version__, "event": self.event, "car": self.car.name,
                "car_sha256": self.car.sha256(), "car_file": str(self.car.source) if self.car.source else None,
                "parameters": self.car.params, "track": self.track, "summary": self.summary,
                "notes": list(self.notes)}


def _lazy(name: str, doc: str) -> property:
    """A property whose value may be given as a function of no arguments, called once, when first read."""
    slot = "_" + name

    def get(self):
        value = self.__dict__.get(slot)
        if callable(value):
            value = self.__dict__[slot] = value()
        return value

    def set_(self, value):
        self.__dict__[slot] = value

    return property(get, set_, doc=doc)


def _getstate(self):
    for name in ("trace", "notes"):  # a pickled result carries its DataFrame and notes, not the closures
        getattr(self, name)
    return dict(self.__dict__)


def _setstate(self, state):
    self.__dict__.update(state)


#: ``Result.trace`` and ``Result.notes`` may be given as functions of no arguments returning the DataFrame or the
#: list; each is called once, when first read (events pass them, so sweeps that only read the summary never build
#: the table — ~0.5 ms — nor the notes a batch would have to re-solve each car alone for).
Result.trace = _lazy("trace", "pandas.DataFrame of per-point channels (built lazily)")
Result.notes = _lazy("notes", "warnings: clipped tire inputs, wheel lift, ... (built lazily)")
Result.__getstate__ = _getstate
Result.__setstate__ = _setstate


def clean_summary(summary: dict) -> dict:
    """Check the summary is scalars only and finite; convert numpy scalars to Python ones."""
    out = {}
    for key, value in summary.items():
        if type(value) is float and math.isfinite(value):  # the common case, first
            out[key] = value
            continue
        if hasattr(value, "item") and getattr(value, "shape", None) == ():
            value = value.item()
        if isinstance(value, bool) or value is None or isinstance(value, str):
            out[key] = value
        elif isinstance(value, (int, float)):
            if not math.isfinite(value):
                raise SolverError(f"summary value {key} is not finite ({value}): the solver did not converge")
            out[key] = value
        else:
            raise TypeError(f"summary value {key} must be a scalar, got {type(value).__name__}")
    return out
