"""Golden results: the cases, how each is computed, and how a computed record is compared with a stored one.

A *record* is what a case produces, as JSON-safe data: the summary (every value exactly, floats by ``repr``),
the notes, and a fingerprint of the trace (per column: the SHA-256 of its float64 bytes and its min/max/sum, so a
failing comparison says which columns moved and by how much).  A sweep case stores its whole table.  A case
that fails stores the one-line error instead: a failure is pinned like a result.

The stored records live in ``tests/golden/data/<case>.json``; ``tests/golden/test_golden.py`` compares them
exactly; ``make golden`` (``python tests/golden/refresh.py``) rewrites them and prints what moved.  A refresh is
its own commit saying which numbers moved and why (docs/developing.md).
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
ROOT = Path(__file__).resolve().parents[2]

CARS = ("fst05e", "fsae-combustion", "losi-5t")
EVENTS = ("skidpad", "acceleration", "braking", "autocross", "endurance", "step-steer", "ramp-steer",
          "transient-skidpad", "launch", "manoeuvre")
#: options per event (the CLI defaults unless a transient event needs an input)
EVENT_OPTIONS = {
    "step-steer": {"speed_mps": 30 / 3.6, "steer_deg": 8.0},
    "ramp-steer": {"speed_mps": 40 / 3.6},
    "manoeuvre": {"inputs": str(ROOT / "tests" / "data" / "inputs_step.toml")},
    "braking": {"speed_mps": 100 / 3.6},
}
#: the 64-variant sweep chunk of each car: two 8-value axes
SWEEP_AXES = {
    "fst05e": ("aero.cl_a=linspace(2.5,4.0,8)", "mass.front_fraction=linspace(0.40,0.50,8)"),
    "fsae-combustion": ("aero.cl_a=linspace(1.5,3.5,8)", "mass.front_fraction=linspace(0.42,0.52,8)"),
    # 16 variants: chosen when the Fiala car ran the numpy paths (~0.5 s a variant; now on the kernels)
    "losi-5t": ("mass.cg_height=linspace(0.07,0.12,4)", "mass.front_fraction=linspace(0.44,0.56,4)"),
}
SWEEP_EVENTS = ("skidpad", "acceleration", "autocross")


@dataclass(frozen=True)
class Case:
    """One golden case.  ``kind``: event, ggv, mmd, handling or sweep; ``car``: a bundled car name, or a
    configuration name of :data:`CONFIGS` (a bundled car with tables replaced)."""

    id: str
    kind: str
    car: str
    event: str | None = None
    options: dict = field(default_factory=dict)
    track: str | None = None


def _fst05e_raw() -> dict:
    from lapsim.config.toml import read_toml

    return read_toml(ROOT / "cars" / "fst05e.toml")


def _combustion_raw() -> dict:
    from lapsim.config.toml import read_toml

    return read_toml(ROOT / "cars" / "fsae-combustion.toml")


def _with(raw: dict, **tables) -> dict:
    """``raw`` with the given tables replaced (``tires=...``), updated (``powertrain__update={...}``) or with keys
    dropped (``powertrain__drop=(...)``: keys the new configuration does not use are refused)."""
    raw = copy.deepcopy(raw)
    for name, value in tables.items():
        if name.endswith("__update"):
            raw[name[:-8]].update(value)
        elif name.endswith("__drop"):
            for key in value:
                raw[name[:-6]].pop(key, None)
        else:
            raw[name] = value
    return raw


_FST_TIRE_COMMON = {"radius": 0.229, "rolling_resistance": 0.015, "wheel_inertia": 0.2}

#: configuration name -> (base car file, function building its raw dict).  One case of each configuration the
#: kernels did not cover when these were taken (issue 16): friction, Fiala and linear tires in the trim and the
#: GGV; ideal AWD per axle and per wheel; torque vectoring; limited-slip and locked differentials.
CONFIGS = {
    "friction": ("fst05e", lambda: _with(_fst05e_raw(), tires={
        "model": "friction", "mu_x": 1.45, "mu_y": 1.55, "load_sensitivity": -1.5e-4, "reference_load": 700.0,
        "peak_slip_angle_deg": 7.0, "peak_slip_ratio": 0.1, **_FST_TIRE_COMMON})),
    "fiala": ("fst05e", lambda: _with(_fst05e_raw(), tires={
        "model": "fiala", "cornering_stiffness": 45000.0, "longitudinal_stiffness": 60000.0, "mu_static": 1.6,
        "mu_sliding": 1.4, **_FST_TIRE_COMMON})),
    "linear": ("fst05e", lambda: _with(_fst05e_raw(), tires={
        "model": "linear", "cornering_stiffness": 45000.0, "longitudinal_stiffness": 60000.0,
        **_FST_TIRE_COMMON})),
    "awd-per-axle": ("fst05e", lambda: _with(_fst05e_raw(), powertrain__update={
        "drive": "all", "layout": "per_axle", "motors": 2})),
    "awd-per-wheel": ("fst05e", lambda: _with(_fst05e_raw(), powertrain__update={
        "drive": "all", "layout": "per_wheel", "motors": 4})),
    "torque-vectoring": ("fst05e", lambda: _with(_fst05e_raw(), powertrain__update={"torque_vectoring": True})),
    "lsd": ("fsae-combustion", lambda: _with(_combustion_raw(), powertrain__update={
        "differential": "limited_slip", "lsd_bias_ratio": 2.5})),
    "locked": ("fsae-combustion", lambda: _with(_combustion_raw(), powertrain__update={"differential": "locked"},
                                                powertrain__drop=("lsd_bias_ratio", "lsd_preload"))),
}
CONFIG_EVENTS = {
    "friction": ("skidpad", "acceleration", "autocross"),
    "fiala": ("skidpad", "acceleration", "autocross"),
    "linear": ("skidpad", "acceleration"),
    "awd-per-axle": ("skidpad", "acceleration", "autocross"),
    "awd-per-wheel": ("skidpad", "acceleration"),
    "torque-vectoring": (),  # the SLSQP allocation costs ~30 s a skid pad: the GGV case below, on a small grid
    "lsd": ("skidpad", "acceleration", "autocross"),
    "locked": ("skidpad", "acceleration"),
}


def all_cases() -> list[Case]:
    """Every golden case, in a fixed order."""
    cases = []
    for car in CARS:
        for event in EVENTS:
            cases.append(Case(f"{car}.{event}", "event", car, event, EVENT_OPTIONS.get(event, {})))
        cases.append(Case(f"{car}.ggv", "ggv", car))
        cases.append(Case(f"{car}.mmd-radius", "mmd", car, options={"radius": 10.0}))
        cases.append(Case(f"{car}.mmd-speed", "mmd", car, options={"speed": 50 / 3.6}))
        cases.append(Case(f"{car}.handling", "handling", car, options={"speed": 54 / 3.6}))
        cases.append(Case(f"{car}.sweep", "sweep", car))
    cases.append(Case("fst05e.lap-endurance-centreline", "event", "fst05e", "lap", track="endurance-centreline"))
    for config, events in CONFIG_EVENTS.items():
        for event in events:
            cases.append(Case(f"config-{config}.{event}", "event", config, event, EVENT_OPTIONS.get(event, {})))
        cases.append(Case(f"config-{config}.ggv", "ggv", config,
                          options={"n_speeds": 8, "n_levels": 5} if config == "torque-vectoring" else {}))
    return cases


def load_case_car(name: str):
    """The Car of a bundled car name or of a configuration."""
    from lapsim.config.loader import car_from_dict, load_car

    if name in CONFIGS:
        base, build = CONFIGS[name]
        return car_from_dict(build(), source=ROOT / "cars" / f"{base}.toml")
    return load_car(str(ROOT / "cars" / f"{name}.toml"))


# ----------------------------------------------------------------------------------------------- recording

def _value(v):
    """A JSON-safe exact value: floats stay floats (``json`` writes their repr), NaN/inf as strings."""
    import numpy as np

    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if math.isfinite(v) else repr(v)
    if isinstance(v, (np.bool_, bool)):
        return bool(v)
    if isinstance(v, (np.integer, int)):
        return int(v)
    if isinstance(v, str):
        return v.replace(str(ROOT), "<root>")  # notes name the .tir file: the checkout's folder is not pinned
    if v is None:
        return v
    if isinstance(v, (list, tuple)):
        return [_value(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _value(x) for k, x in v.items()}
    return repr(v)


def trace_fingerprint(df) -> dict:
    """``{"n_rows", "columns": {name: {"sha256", "min", "max", "sum"}}}`` of a DataFrame (exact)."""
    import numpy as np

    if df is None:
        return {"n_rows": 0, "columns": {}}
    cols = {}
    for name in df.columns:
        s = df[name]
        if s.dtype.kind in "fiub":
            a = np.ascontiguousarray(s.to_numpy(dtype=np.float64))
            digest = hashlib.sha256(a.tobytes()).hexdigest()[:32]
            finite = a[np.isfinite(a)]
            cols[str(name)] = {"sha256": digest,
                               "min": _value(finite.min()) if finite.size else None,
                               "max": _value(finite.max()) if finite.size else None,
                               "sum": _value(finite.sum()) if finite.size else None,
                               "n_nonfinite": int(a.size - finite.size)}
        else:
            text = "\x1f".join(map(repr, s.tolist()))
            cols[str(name)] = {"sha256": hashlib.sha256(text.encode()).hexdigest()[:32]}
    return {"n_rows": int(len(df)), "columns": cols}


def _sweep_record(case: Case) -> dict:
    from lapsim.sweep.execute import run_sweep
    from lapsim.sweep.study import study_from_cli

    study = study_from_cli(str(ROOT / "cars" / f"{case.car}.toml"), SWEEP_EVENTS, SWEEP_AXES[case.car])
    res = run_sweep(study, jobs=1, chunk_size=64)
    table = res.table
    return {"columns": [str(c) for c in table.columns],
            "rows": [[_value(v) for v in row] for row in table.itertuples(index=False, name=None)]}


def compute_summary(case: Case) -> dict:
    """The summary of an event ``case`` alone (its trace and notes are not built: the per-wheel trims of a lap's
    trace are not in it), as :func:`compute` stores it."""
    from lapsim.events import run_event

    return _value(run_event(case.event, load_case_car(case.car), case.track, dict(case.options)).summary)


def compute(case: Case) -> dict:
    """The record of ``case`` (computed now)."""
    from lapsim.errors import LapsimError

    try:
        if case.kind == "sweep":
            return {"case": case.id, **_sweep_record(case)}
        car = load_case_car(case.car)
        if case.kind == "event":
            from lapsim.events import run_event

            result = run_event(case.event, car, case.track, dict(case.options))
            return {"case": case.id, "summary": _value(result.summary), "notes": _value(list(result.notes)),
                    "trace": trace_fingerprint(result.trace)}
        if case.kind == "ggv":
            from lapsim.cli.ggv import ggv_summary
            from lapsim.solvers.ggv import car_ggv

            grid = car_ggv(car, **case.options)
            import pandas as pd

            tables = {"speed": grid.speed, "ay_max": grid.ay_max_table}
            df = pd.DataFrame(tables)
            for j in range(grid.ax_max_table.shape[1]):
                df[f"ax_max_{j}"] = grid.ax_max_table[:, j]
                df[f"ax_min_{j}"] = grid.ax_min_table[:, j]
            return {"case": case.id, "summary": _value(ggv_summary(car, grid)), "trace": trace_fingerprint(df)}
        if case.kind == "mmd":
            import numpy as np

            from lapsim.rangespec import parse_range
            from lapsim.solvers.mmd import mmd

            res = mmd(car, radius=case.options.get("radius"), speed=case.options.get("speed"),
                      beta_deg=np.asarray(parse_range("-6:6:1"), float),
                      delta_deg=np.asarray(parse_range("-4:20:2"), float))
            return {"case": case.id, "summary": _value(res.summary), "trace": trace_fingerprint(res.table())}
        if case.kind == "handling":
            from lapsim.solvers.handling import handling

            res = handling(car, speed=case.options.get("speed"), radius=case.options.get("radius"), n=30)
            return {"case": case.id, "summary": _value(res.summary), "trace": trace_fingerprint(res.table)}
        raise ValueError(f"unknown case kind {case.kind!r}")
    except LapsimError as err:
        return {"case": case.id, "error": _value(f"{type(err).__name__}: {' '.join(str(err).split())}")}


def path_of(case: Case) -> Path:
    return DATA / f"{case.id}.json"


def dumps(record: dict) -> str:
    return json.dumps(record, indent=1, sort_keys=False, allow_nan=False) + "\n"


def stored(case: Case) -> dict | None:
    p = path_of(case)
    return json.loads(p.read_text(encoding="utf-8")) if p.is_file() else None


# ----------------------------------------------------------------------------------------------- comparison

def _rel(a, b) -> str:
    if isinstance(a, float) and isinstance(b, float):
        d = abs(a - b) / max(abs(a), abs(b), 1e-300)
        return f" (rel {d:.2e})"
    return ""


def differences(old: dict, new: dict, limit: int = 12) -> list[str]:
    """Human-readable differences between a stored and a computed record (empty when exactly equal)."""
    out: list[str] = []

    def add(text):
        if len(out) < limit:
            out.append(text)
        elif len(out) == limit:
            out.append("...")

    if "error" in old or "error" in new:
        if old.get("error") != new.get("error"):
            add(f"error: {old.get('error')!r} -> {new.get('error')!r}")
        return out
    for key in sorted(set(old.get("summary", {})) | set(new.get("summary", {}))):
        a, b = old.get("summary", {}).get(key, "<absent>"), new.get("summary", {}).get(key, "<absent>")
        if a != b or type(a) is not type(b):
            add(f"summary.{key}: {a!r} -> {b!r}{_rel(a, b)}")
    if old.get("notes") != new.get("notes"):
        add(f"notes: {old.get('notes')!r} -> {new.get('notes')!r}")
    to, tn = old.get("trace"), new.get("trace")
    if to != tn and (to or tn):
        to, tn = to or {"columns": {}}, tn or {"columns": {}}
        if to.get("n_rows") != tn.get("n_rows"):
            add(f"trace rows: {to.get('n_rows')} -> {tn.get('n_rows')}")
        for col in sorted(set(to["columns"]) | set(tn["columns"])):
            a, b = to["columns"].get(col), tn["columns"].get(col)
            if a != b:
                if a is None or b is None:
                    add(f"trace column {col}: {'added' if a is None else 'removed'}")
                else:
                    stats = ", ".join(f"{k} {a.get(k)!r} -> {b.get(k)!r}{_rel(a.get(k), b.get(k))}"
                                      for k in ("min", "max", "sum") if a.get(k) != b.get(k))
                    add(f"trace column {col}: changed" + (f" ({stats})" if stats else " (values reordered)"))
    if "rows" in old or "rows" in new:
        if old.get("columns") != new.get("columns"):
            add(f"sweep columns: {old.get('columns')} -> {new.get('columns')}")
        else:
            cols = old["columns"]
            ro, rn = old.get("rows", []), new.get("rows", [])
            if len(ro) != len(rn):
                add(f"sweep rows: {len(ro)} -> {len(rn)}")
            for i, (a, b) in enumerate(zip(ro, rn)):
                for c, x, y in zip(cols, a, b):
                    if x != y or type(x) is not type(y):
                        add(f"sweep row {i} ({a[0]}, {a[1]}) {c}: {x!r} -> {y!r}{_rel(x, y)}")
    return out
