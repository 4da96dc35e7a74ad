"""Braking event: maximum straight-line braking from ``options["speed_mps"]`` (default 100 km/h) to rest.

The deceleration at each speed is the quasi-steady limit of :class:`lapsim.vehicle.brakes.BrakeModel` with the
car's balance (fixed ``brakes.balance_front`` or the hydraulic chain's): the first axle to reach its tire limit,
the hydraulic torque limit (pedal_force_max) or rear-wheel lift sets it, with the load transfer solved consistently
(secant iteration to 1e-10, exact when μ is load-independent), drag, downforce and rolling resistance included.
Since d depends on v only, the stop is integrated in speed, t = ∫ dv/d(v), s = ∫ v dv/d(v) (trapezoid on
``n`` = 2001 speeds, error far below 1 µs; halving n is a test).

The event takes no track: ``DEFAULT_TRACK = None`` (``run_event`` then passes ``track=None``); a track given
with ``--track`` is refused (it would change nothing).  Summary: ``time_s`` (stopping time), ``distance_m``, ``decel_mean_g``
(v0/time/g), ``decel_peak_g``, ``limiting_axle`` (the limit binding for the longest time: "front", "rear",
"hydraulic" or "rear_lift"), ``ideal_balance_front`` (at the start speed), ``balance_front``, and with the ideal
balance held at every speed ``distance_ideal_m``/``time_ideal_s``.  Trace (time order, from the start speed
to rest): ``t_s``, ``s_m`` (distance travelled, increasing from 0 to ``distance_m``), ``distance_to_stop_m``
(``distance_m − s_m``), ``v_mps``, ``ax_mps2`` …
"""

from __future__ import annotations

import numpy as np

from lapsim.constants import CORNERS, G
from lapsim.errors import InputError
from lapsim.tires import clips

DEFAULT_TRACK = None
DEFAULT_SPEED = 100.0 / 3.6
N_POINTS = 2001


def _integrate(v, d):
    """Cumulative time and distance from v[-1] (the start, highest speed) down to v[0] = 0."""
    inv = 1.0 / d
    dv = np.diff(v)
    dt = 0.5 * (inv[1:] + inv[:-1]) * dv
    ds = 0.5 * (v[1:] * inv[1:] + v[:-1] * inv[:-1]) * dv
    # from the top: t(v) = ∫_v^{v0} dv/d
    t = np.r_[np.cumsum(dt[::-1])[::-1], 0.0]
    s = np.r_[np.cumsum(ds[::-1])[::-1], 0.0]
    return t, s


def _speed_options(options):
    from lapsim.events import reject_options

    reject_options("braking", options, ("speed_mps", "n_points"))
    v0 = float(options.get("speed_mps", DEFAULT_SPEED))
    n = int(options.get("n_points", N_POINTS))
    if not (0.0 < v0 < 150.0):
        raise InputError(f"--speed must be in (0, 150) m/s, got {v0:g}")
    return v0, n


def solve(car, track, options):
    """Braking event (see the module docstring)."""
    _no_track(track)
    car.require_finite_grip("the braking limit")
    return _solve(car, options, None)


def _no_track(track) -> None:
    if track is not None:
        from lapsim.errors import InputError

        raise InputError("lapsim run braking: the braking event takes no --track (a straight-line stop from "
                         "--speed/--speed-kph)")


def solve_batch(cars, track, options=None):
    """The braking event of several cars: the straight-line models (grip tables) are built together, each tire
    model evaluated once on the stacked load grids (:func:`lapsim.vehicle.powertrain.longitudinal_many`); each
    car's stop is then solved on its own, so a result is exactly :func:`solve`'s."""
    from lapsim.vehicle.powertrain import longitudinal_many

    _no_track(track)
    options = dict(options or {})
    _speed_options(options)
    cars = list(cars)
    for car in cars:  # (a batch that raises is solved car by car: only the linear-tire cars fail)
        car.require_finite_grip("the braking limit")
    return [_solve(car, options, lon) for car, lon in zip(cars, longitudinal_many(cars))]


def _solve(car, options, lon):
    import pandas as pd

    from lapsim.results import Result
    from lapsim.vehicle.brakes import LIMIT_NAMES, BrakeModel

    v0, n = _speed_options(options)
    with clips.recording() as log:  # the stop's tire clippings (the grip tables' are not the run's)
        bm = BrakeModel(car, lon=lon)
        v = np.linspace(0.0, v0, n)
        st = bm.state(v)
        beta_i, d_i = bm.ideal(v)
    t_rev, s_rev = _integrate(v, st.decel)
    stop_t, stop_s = float(t_rev[0]), float(s_rev[0])
    ti, si = _integrate(v, d_i)
    beta_star0 = float(beta_i[-1])
    # time per binding limit (each interval attributed by its two ends' limit; ends differing share it)
    h = np.diff(t_rev) * -1.0
    share = np.zeros(len(LIMIT_NAMES))
    for k in range(len(LIMIT_NAMES)):
        share[k] = np.sum(h * 0.5 * ((st.limit[1:] == k).astype(float) + (st.limit[:-1] == k)))
    order = slice(None, None, -1)  # trace in time order: from v0 down to 0
    summary = {
        "time_s": stop_t,
        "distance_m": stop_s,
        "speed_mps": v0,
        "decel_mean_g": v0 / stop_t / G,
        "decel_peak_g": float(np.max(st.decel) / G),
        "decel_start_g": float(st.decel[-1] / G),
        "decel_low_speed_g": float(st.decel[0] / G),
        "limiting_axle": LIMIT_NAMES[int(np.argmax(share))],
        "limiting_axle_start": LIMIT_NAMES[int(st.limit[-1])],
        "front_limited_s": float(share[0]),
        "rear_limited_s": float(share[1]),
        "hydraulic_limited_s": float(share[2]),
        "rear_lift_limited_s": float(share[3]),
        "balance_front": float(bm.beta),
        "ideal_balance_front": beta_star0,
        "ideal_balance_low_speed_front": float(beta_i[0]),
        "decel_ideal_start_g": float(d_i[-1] / G),
        "time_ideal_s": float(ti[0]),
        "distance_ideal_m": float(si[0]),
    }
    fz = st.fz[order]
    trace = pd.DataFrame({
        # s_m: distance travelled since the brakes went on (increasing, like every trace); the distance still
        # needed to stop is its own column
        "t_s": t_rev[order], "s_m": s_rev[order], "distance_to_stop_m": (stop_s - s_rev)[order],
        "v_mps": v[order], "ax_mps2": -st.decel[order],
        "ax_g": -st.decel[order] / G, "limit": [LIMIT_NAMES[k] for k in st.limit[order]],
        "brake_force_front_N": st.brake_force_front[order], "brake_force_rear_N": st.brake_force_rear[order],
        "drag_N": st.drag[order], "rolling_resistance_N": st.rolling[order],
        **{f"fz_{c}_N": fz[:, i] for i, c in enumerate(CORNERS)},
        "ideal_balance_front": beta_i[order],
    })
    notes = []
    if share[3] > 0:
        notes.append(f"rear wheels unloaded (stoppie-limited) for {share[3]:.3f} s")
    notes.extend(log.notes(getattr(bm.lon, "tire_models", None) or car.tires()))
    meta = {"kind": "braking", "speed_mps": v0}
    return Result(event="braking", car=car, summary=summary, trace=trace, track=meta, notes=notes)
