"""The FS/FSAE skid pad: one timed right lap and one timed left lap at the steady-state cornering limit.

Each lap is 2πR/v with v the maximum speed at which the four-wheel model trims on the driven radius R
(:func:`lapsim.solvers.steady_state.limit_on_radius`); scored time = (right + left)/2 (FSAE D.10).  R is the
track file's ``radius``: 9.125 m is the lane centreline; a driver hugging the inner cones runs a tighter line, set
it with ``radius`` in a track file (``--track my-skidpad.toml``).  Physics: docs/physics-cornering.md.

Summary: the scored ``time_s``, both laps, and the state of the **left-hand** lap (ISO signs: a left turn has
positive steer, yaw rate and ay) — β, δ, steering-wheel angle, per-wheel loads and slip angles — plus the limiting
factor.  The trace has one row per direction (right first) with every per-wheel channel.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.constants import CORNERS, G
from lapsim.errors import InputError
from lapsim.events import reject_options
from lapsim.results import Result
from lapsim.tires import clips

DEFAULT_TRACK = "skidpad"


def trace_table(model, res, names):
    """Per-direction rows of every channel (pandas DataFrame)."""
    import pandas as pd

    ch = res.channels
    deg = np.degrees
    rows = {"direction": list(names), "radius_m": res.radius, "v_mps": res.v, "ay_mps2": np.abs(res.ay),
            "ay_g": np.abs(res.ay) / G, "lap_time_s": 2 * math.pi * res.radius / res.v,
            "beta_deg": deg(res.beta), "steer_deg": deg(res.delta),
            "steering_wheel_deg": deg(ch["steering_wheel"]),
            "roll_front_deg": deg(ch["roll_f"]), "roll_rear_deg": deg(ch["roll_r"]),
            "drag_N": ch["drag"] * np.ones_like(res.v), "limit": list(res.limit)}
    per = {"fz": ("N", 1.0, "fz"), "alpha": ("deg", 180 / math.pi, "alpha"), "kappa": ("", 1.0, "kappa"),
           "fx": ("N", 1.0, "fx"), "fy": ("N", 1.0, "fy"), "mz": ("Nm", 1.0, "mz"),
           "gamma": ("deg", 180 / math.pi, "gamma"), "delta": ("deg", 180 / math.pi, "steer"),
           "torque": ("Nm", 1.0, "torque")}
    for name, (unit, scale, key) in per.items():
        for w, corner in enumerate(CORNERS):
            col = f"{name}_{corner}" + (f"_{unit}" if unit else "")
            rows[col] = ch[key][..., w] * scale
    return pd.DataFrame(rows)


def _radius(track, options):
    reject_options("skidpad", options, ())
    radius = getattr(track, "radius", None)
    if getattr(track, "kind", None) != "skidpad" or radius is None:
        raise InputError(f"lapsim run skidpad needs a skid-pad track (kind = \"skidpad\"), got "
                         f"{getattr(track, 'kind', type(track).__name__)!r}")
    return radius


def solve(car, track, options) -> Result:
    car.require_finite_grip("the skid pad's cornering limit")
    radius = _radius(track, options)
    from lapsim.solvers.steady_state import CorneringModel, limit_on_radius, state_channels

    model = CorneringModel(car)
    with clips.recording():  # the clippings seen while searching are not the result's; the final states' are
        res = limit_on_radius(model, np.array([radius, radius]), np.array([-1.0, 1.0]))
    with clips.recording() as log:
        res.channels = state_channels(model, res.v, res.c, res.x)
    return _result(car, model, track, radius, res, _hump_notes(model, radius) + _tire_notes(model, log))


def _hump_notes(model, radius):
    """The note of a limit on the radius that may be the lower of two humps of the trim branch (issue 17)."""
    if not model.take_open_humps("R"):
        return []
    return [f"the limit speed on R = {radius:g} m may be below the cornering limit: the trim branch rises again past "
            "the fold found or could not be followed far enough past it to rule that out "
            "(docs/physics-cornering.md, \"Branches with two humps\")"]


def _tire_notes(model, log):
    """The clip notes of the model's tires in ``log`` (:class:`lapsim.tires.clips.ClipLog`)."""
    return log.notes((model.tire_f, model.tire_r))


def _notes_alone(model, res):
    """The tire notes of one car of a stacked batch, as a function for :class:`Result` (called when the notes are
    first read; a sweep never reads them): its final states evaluated alone, in a clip log of their own."""
    from lapsim.solvers.steady_state import state_channels

    def notes():
        with clips.recording() as log:
            state_channels(model, res.v, res.c, res.x)
        return _tire_notes(model, log)

    return notes


def solve_batch(cars: list, track, options) -> list:
    """:func:`solve` for many cars: cars sharing the tire objects and the drivetrain structure are solved in one
    stacked limit search (:meth:`CorneringModel.stacked`; every element's arithmetic is its own car's, so a
    row equals its single :func:`solve`).  Torque-vectoring cars and cars that fail go through :func:`solve`.
    When the batch clipped tire inputs, each car's own notes are found by evaluating it alone, when read."""
    radius = _radius(track, options)
    from lapsim.solvers.ggv import cornering_model
    from lapsim.solvers.steady_state import (CorneringModel, TrimResult, check_validity, classify_limit,
                                             limit_search_on_radius, state_channels)

    out: list = [None] * len(cars)
    groups: dict = {}
    for i, car in enumerate(cars):
        try:
            car.require_finite_grip("the skid pad's cornering limit")
            model = cornering_model(car)
        except Exception as err:  # noqa: BLE001 - a failed variant is a row
            out[i] = err
            continue
        if model.drive.torque_vectoring:
            continue
        groups.setdefault(model.group_key(), []).append((i, model))
    for members in groups.values():
        if len(members) < 2:
            continue
        idx = [i for i, _ in members]
        models = [m for _, m in members]
        try:
            st = CorneringModel.stacked(models)
            n = len(models)
            ci = np.repeat(np.arange(n), 2)
            R = np.full(2 * n, float(radius))
            c = np.tile([-1.0, 1.0], n) / R
            with clips.recording():  # the search's clippings are not the results'
                r = limit_search_on_radius(st, R, c, ci)
                ch = state_channels(st, r.v, r.c, r.x, ci)
                # (as limit_on_radius; a car outside the validity is solved alone below, its error its row)
                check_validity(st, r.v, r.c, r.x, ci=ci, ch=ch, allow_lift=True)
                limit = classify_limit(st, ch)
            with clips.recording() as log:
                ch = state_channels(st, r.v, r.c, r.x, ci)
            clipped = bool(_tire_notes(st, log))
        except Exception:  # noqa: BLE001 - solve the group's cars one by one
            continue
        per_element = {k for k, val in ch.items() if np.ndim(val) and np.shape(val)[0] == 2 * n}
        for j, (i, model) in enumerate(members):
            sl = slice(2 * j, 2 * j + 2)
            res = TrimResult(v=r.v[sl], c=r.c[sl], x=r.x[sl], converged=r.converged[sl], limit=limit[sl])
            res.channels = {k: (val[sl] if k in per_element else val) for k, val in ch.items()}
            notes = _notes_alone(model, res) if clipped else []  # attribute the final clippings to their car
            try:
                out[i] = _result(cars[i], model, track, radius, res, notes)
            except Exception as err:  # noqa: BLE001
                out[i] = err
    for i, car in enumerate(cars):
        if out[i] is None:
            try:
                out[i] = solve(car, track, options)
            except Exception as err:  # noqa: BLE001
                out[i] = err
    return out


def _result(car, model, track, radius, res, tire_notes) -> Result:
    times = 2 * math.pi * radius / res.v
    t_right, t_left = float(times[0]), float(times[1])
    ch = res.channels
    L = 1  # the left-hand lap
    summary = {
        "time_s": 0.5 * (t_right + t_left),
        "time_right_s": t_right,
        "time_left_s": t_left,
        "ay_g": float(abs(res.ay[L]) / G),
        "speed_mps": float(res.v[L]),
        "radius_m": float(radius),
        "beta_deg": float(np.degrees(res.beta[L])),
        "steer_deg": float(np.degrees(res.delta[L])),
        "steering_wheel_deg": float(np.degrees(ch["steering_wheel"][L])),
        "roll_deg": float(np.degrees(ch["roll_f"][L])),
    }
    for corner, fz in zip(CORNERS, ch["fz"][L].tolist()):
        summary[f"fz_{corner}_N"] = fz
    for corner, alpha in zip(CORNERS, np.degrees(ch["alpha"][L]).tolist()):
        summary[f"alpha_{corner}_deg"] = alpha
    lim_r, lim_l = str(res.limit[0]), str(res.limit[1])
    summary["limit"] = lim_l if lim_l == lim_r else f"right: {lim_r}; left: {lim_l}"
    if abs(t_right - t_left) > 1e-9 * t_left:
        summary["ay_right_g"] = float(abs(res.ay[0]) / G)
        summary["speed_right_mps"] = float(res.v[0])
    lift = []
    lifted = ch["fz"] <= 0.0
    for d, name in enumerate(("right", "left") if lifted.any() else ()):
        for w, corner in enumerate(CORNERS):
            if lifted[d, w]:
                lift.append(f"{name} lap: wheel {corner.upper()} has lifted (Fz = {ch['fz'][d, w]:.0f} N)")
    # tire_notes: a list, or a function giving it (a batch's car, see _notes_alone)
    notes = (lambda: lift + tire_notes()) if callable(tire_notes) else lift + tire_notes

    def trace():
        return trace_table(model, res, ("right", "left"))

    meta = track.as_metadata() if hasattr(track, "as_metadata") else {"kind": "skidpad", "radius_m": radius}
    return Result(event="skidpad", car=car, summary=summary, trace=trace, track=meta, notes=notes)
