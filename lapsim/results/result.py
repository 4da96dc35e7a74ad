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
    notes: list = field(default_factory=list)   #: warnings (clipped tire inputs, wheel lift, ...)

    def __post_init__(self):
        self.summary = clean_summary({"event": self.event, "car": self.car.name, **self.summary})
        if "time_s" not in self.summary:
            raise SolverError(f"{self.event}: solver produced no time_s")

    def metadata(self) -> dict:
        """Metadata stored with the file under the schema-metadata key ``lapsim``."""
        from lapsim import __version__

        return {"lapsim_version": __version__, "event": self.event, "car": self.car.name,
                "car_sha256": self.car.sha256(), "car_file": str(self.car.source) if self.car.source else None,
                "parameters": self.car.params, "track": self.track, "summary": self.summary,
                "notes": list(self.notes)}


def _get_trace(self):
    tr = self.__dict__.get("_trace")
    if callable(tr):    # built on first read: a sweep reads only the summary, and the table costs ~0.5 ms
        tr = self.__dict__["_trace"] = tr()
    return tr


def _set_trace(self, value):
    self.__dict__["_trace"] = value


def _getstate(self):
    _get_trace(self)    # a pickled result carries its DataFrame, not the closure
    return dict(self.__dict__)


def _setstate(self, state):
    self.__dict__.update(state)


#: ``Result.trace`` may be given as a function of no arguments returning the DataFrame; it is called once, when
#: the trace is first read (events pass one, so sweeps that only read the summary never build the table).
Result.trace = property(_get_trace, _set_trace, doc="pandas.DataFrame of per-point channels (built lazily)")
Result.__getstate__ = _getstate
Result.__setstate__ = _setstate


def clean_summary(summary: dict) -> dict:
    """Check the summary is scalars only and finite; convert numpy scalars to Python ones."""
    out = {}
    for key, value in summary.items():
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
