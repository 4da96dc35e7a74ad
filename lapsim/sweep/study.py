"""A study: the car, the events, the fixed overrides and the design (grid axes, zipped axes, sampling).

Built from the command line (:func:`study_from_cli`) or from a TOML study file (:func:`load_study`, format in
``docs/sweeps.md``)::

    car = "fst05e"                        # car file (relative to this file) or bundled car name
    events = ["skidpad", "acceleration"]  # or [[event]] tables (name, track, event options)
    set = ["aero.air_density=1.18"]       # fixed overrides, applied before each variant's values
    line_from = "base"                    # racing lines: "variant" (default, one per variant) or "base"

    [[axis]]                              # one grid dimension
    key = "aero.cl_a"
    values = "2.5:4.0:0.25"               # SPEC text (range, list, linspace(a,b,n)) or a TOML array

    [[axis]]                              # axes sharing a `zip` name are paired element by element
    key = "powertrain.final_drive"
    values = [17.0, 19.0, 21.0]
    zip = "gearing"

    [sampling]                            # random / Latin-hypercube samples, crossed with the grid
    method = "lhs"
    n = 64
    seed = 7
    [[sampling.dim]]
    key = "mass.front_fraction"
    low = 0.40
    high = 0.55
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from lapsim.errors import InputError, did_you_mean
from lapsim.sweep.axes import Axis, coerce, make_axis, parse_vary, schema_key
from lapsim.sweep.design import METHODS, SampleDim, Sampling, grid_size, iter_combine, iter_grid, sample


@dataclass(frozen=True)
class EventSpec:
    """One event of a study: ``name``, optional ``track`` (file or bundled name) and event ``options``."""

    name: str
    track: str | None = None
    options: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"name": self.name, "track": self.track, "options": dict(self.options)}


@dataclass
class Study:
    """Everything that defines a sweep (and goes into the output's metadata)."""

    car: str
    events: list                     #: of EventSpec
    axes: list = field(default_factory=list)        #: grid axes (Axis), each its own dimension
    zips: list = field(default_factory=list)        #: groups (lists) of paired Axis
    sampling: Sampling | None = None
    overrides: list = field(default_factory=list)   #: fixed ``KEY=VALUE`` overrides
    source: str | None = None        #: the study file, if any
    #: whose racing line the line events drive: "variant" (each its own) or "base" (the base car's, solved once)
    line_from: str = "variant"

    @property
    def varied_keys(self) -> list[str]:
        keys = [a.key for a in self.axes] + [a.key for g in self.zips for a in g]
        if self.sampling:
            keys += [d.key for d in self.sampling.dims]
        return keys

    def variants(self) -> list[dict]:
        """All variants, in their deterministic order (variant number = list index)."""
        return list(self.iter_variants())

    def iter_variants(self):
        """The variants one at a time, in the order of :meth:`variants` (bad input raised on the call)."""
        keys = self.varied_keys
        if len(set(keys)) != len(keys):
            raise InputError(f"key varied twice: {', '.join(sorted({k for k in keys if keys.count(k) > 1}))}")
        s = sample(self.sampling) if self.sampling else None
        return iter_combine(iter_grid(self.axes, self.zips), s)

    def n_variants(self) -> int:
        """``len(self.variants())`` without building them (checks the design like :meth:`iter_variants`)."""
        self.iter_variants()  # the design's checks (zip lengths, keys varied twice, on the grid and sampled)
        return grid_size(self.axes, self.zips) * (self.sampling.n if self.sampling else 1)

    def to_metadata(self) -> dict:
        meta = {
            "car": self.car,
            "events": [e.to_dict() for e in self.events],
            "overrides": list(self.overrides),
            "axes": [{"key": a.key, "values": list(a.values)} for a in self.axes],
            "zip": [[{"key": a.key, "values": list(a.values)} for a in g] for g in self.zips],
            "sampling": None,
            "varied_keys": self.varied_keys,
            "study_file": self.source,
            "line_from": self.line_from,
        }
        if self.sampling:
            s = self.sampling
            meta["sampling"] = {"method": s.method, "n": s.n, "seed": s.seed, "digits": s.digits,
                                "dims": [{"key": d.key, "low": d.low, "high": d.high, "values": list(d.values)}
                                         for d in s.dims]}
        return meta


def _event_names():
    from lapsim.events import EVENTS

    return EVENTS


def check_event(name: str, file: str | None = None) -> str:
    events = _event_names()
    if name not in events:
        raise InputError(f"unknown event {name!r}{did_you_mean(name, events)}; events: {', '.join(events)}",
                         file=file)
    return name


#: allowed values of ``--line-from`` / ``line_from``
LINE_FROM = ("variant", "base")


def with_line(events: list, line: str) -> list:
    """``events`` (EventSpec) with the racing line option ``line = line`` on each (``--line``); an event that
    takes no racing line is bad input."""
    from lapsim.events import event_module

    out = []
    for e in events:
        if "line" not in getattr(event_module(e.name), "OPTIONS", ()):
            takes = [n for n in _event_names() if _takes_line(n)]
            raise InputError(f"--line {line}: event {e.name} takes no racing line (--line applies to "
                             f"{', '.join(takes)}); drop --line or that --event")
        out.append(replace(e, options={**e.options, "line": line}))
    return out


def _takes_line(name: str) -> bool:
    from lapsim.events import event_module

    try:
        return "line" in getattr(event_module(name), "OPTIONS", ())
    except InputError:  # not implemented in this version
        return False


def study_from_cli(car: str | None, events=(), varies=(), overrides=(), study_file: str | None = None,
                   line: str | None = None, line_from: str | None = None) -> Study:
    """Combine ``--study`` (if given) with CAR, ``--event``, ``--vary``, ``--set``, ``--line`` and
    ``--line-from`` from the command line.

    CAR and ``--event`` replace the study file's car and events; ``--vary`` adds grid axes; ``--set`` adds
    fixed overrides after the file's; ``--line`` sets the racing line of every event (each must take one);
    ``--line-from`` replaces the file's ``line_from``.
    """
    study = load_study(study_file) if study_file else Study(car=car or "", events=[])
    if car:
        study.car = car
    if events:
        study.events = [EventSpec(check_event(e)) for e in events]
    study.axes = study.axes + [parse_vary(v) for v in varies]
    study.overrides = study.overrides + list(overrides)
    if not study.car:
        raise InputError("no car: give CAR or a study file with car = \"...\"")
    if not study.events:
        raise InputError("no event: give --event NAME (repeatable) or events = [...] in the study file")
    names = [e.name for e in study.events]
    if len(set(names)) != len(names):
        raise InputError(f"event given twice: {', '.join(sorted({n for n in names if names.count(n) > 1}))}")
    if line is not None:
        study.events = with_line(study.events, line)
    if line_from is not None:
        if line_from not in LINE_FROM:
            raise InputError(f"--line-from {line_from!r}: allowed: {', '.join(LINE_FROM)}")
        study.line_from = line_from
    study.n_variants()  # checks duplicate keys / zip lengths now (exit 2 before any solve)
    return study


_TOP = ("car", "events", "event", "set", "axis", "sampling", "description", "line_from")


def load_study(path) -> Study:
    """Read a TOML study file (format: module docstring and ``docs/sweeps.md``)."""
    from lapsim.config.toml import read_toml

    path = Path(path)
    f = str(path)
    data = read_toml(path)
    for k in data:
        if k not in _TOP:
            raise InputError(f"unknown key{did_you_mean(k, _TOP)}; allowed: {', '.join(_TOP)}", file=f, key=k)
    car = data.get("car", "")
    if not isinstance(car, str):
        raise InputError("expected a car file path or bundled car name (text)", file=f, key="car")
    if car and not Path(car).is_absolute() and (path.parent / car).exists():
        car = str((path.parent / car).resolve())
    events = []
    if "events" in data and "event" in data:
        raise InputError("give events = [...] or [[event]] tables, not both", file=f, key="event")
    for i, e in enumerate(data.get("events", [])):
        if not isinstance(e, str):
            raise InputError("expected event names, e.g. events = [\"skidpad\"]", file=f, key=f"events[{i}]")
        events.append(EventSpec(check_event(e, f)))
    for i, t in enumerate(data.get("event", [])):
        if not isinstance(t, dict) or "name" not in t:
            raise InputError("each [[event]] needs name = \"...\"", file=f, key=f"event[{i}]")
        opts = {k: v for k, v in t.items() if k not in ("name", "track")}
        track = t.get("track")
        if track is not None and not Path(track).is_absolute() and (path.parent / track).exists():
            track = str((path.parent / track).resolve())
        events.append(EventSpec(check_event(t["name"], f), track, opts))
    overrides = data.get("set", [])
    if isinstance(overrides, dict):  # [set] table: key = value
        overrides = [f"{k}={_toml_text(v)}" for k, v in _flatten(overrides)]
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise InputError('expected a list of "KEY=VALUE" strings or a [set] table', file=f, key="set")

    axes, zip_groups = [], {}
    for i, t in enumerate(data.get("axis", [])):
        where = f"axis[{i}]"
        if not isinstance(t, dict) or "key" not in t or "values" not in t:
            raise InputError("each [[axis]] needs key and values", file=f, key=where)
        extra = set(t) - {"key", "values", "zip"}
        if extra:
            raise InputError(f"unknown key(s) {', '.join(sorted(extra))}; allowed: key, values, zip", file=f,
                             key=where)
        try:
            ax = make_axis(t["key"], t["values"])
        except InputError as err:
            raise InputError(err.message, file=f, key=f"{where} {err.key or ''}".strip()) from None
        if "zip" in t:
            zip_groups.setdefault(str(t["zip"]), []).append(ax)
        else:
            axes.append(ax)
    sampling = _sampling(data.get("sampling"), f) if "sampling" in data else None
    line_from = data.get("line_from", "variant")
    if line_from not in LINE_FROM:
        raise InputError(f"expected {' or '.join(repr(v) for v in LINE_FROM)}, got {line_from!r}", file=f,
                         key="line_from")
    study = Study(car=car, events=events, axes=axes, zips=list(zip_groups.values()), sampling=sampling,
                  overrides=list(overrides), source=f, line_from=line_from)
    return study


def _sampling(t, f) -> Sampling:
    if not isinstance(t, dict):
        raise InputError("expected a [sampling] table", file=f, key="sampling")
    extra = set(t) - {"method", "n", "seed", "dim", "digits"}
    if extra:
        raise InputError(f"unknown key(s) {', '.join(sorted(extra))}; allowed: method, n, seed, digits, dim",
                         file=f, key="sampling")
    method = t.get("method", "lhs")
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; allowed: {', '.join(METHODS)}", file=f,
                         key="sampling.method")
    n, seed = t.get("n"), t.get("seed")
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise InputError("expected the number of samples, an integer ≥ 1", file=f, key="sampling.n")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise InputError("expected a seed, an integer ≥ 0 (required: samples must be reproducible)", file=f,
                         key="sampling.seed")
    digits = t.get("digits")
    if digits is not None and (not isinstance(digits, int) or isinstance(digits, bool) or not 0 <= digits <= 15):
        raise InputError("expected an integer 0..15", file=f, key="sampling.digits")
    dims = []
    for i, d in enumerate(t.get("dim", [])):
        where = f"sampling.dim[{i}]"
        if not isinstance(d, dict) or "key" not in d:
            raise InputError("each [[sampling.dim]] needs key and low/high or values", file=f, key=where)
        schema_key(d["key"])
        if "values" in d:
            if set(d) - {"key", "values"}:
                raise InputError("give low/high or values, not both", file=f, key=where)
            vals = coerce(d["key"], list(d["values"]))
            dims.append(SampleDim(d["key"], values=vals))
            continue
        lo, hi = d.get("low"), d.get("high")
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in (lo, hi)) or not lo < hi:
            raise InputError("expected numbers low < high", file=f, key=where)
        if set(d) - {"key", "low", "high"}:
            raise InputError(f"unknown key(s) {', '.join(sorted(set(d) - {'key', 'low', 'high'}))}", file=f,
                             key=where)
        dims.append(SampleDim(d["key"], float(lo), float(hi)))
    if not dims:
        raise InputError("[sampling] needs at least one [[sampling.dim]]", file=f, key="sampling")
    return Sampling(method, n, seed, tuple(dims), digits)


def _flatten(d: dict, prefix=""):
    for k, v in d.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            yield from _flatten(v, key)
        else:
            yield key, v


def _toml_text(v) -> str:
    import json

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    return json.dumps(v)
