"""Handling diagram: quasi-steady ramp steer at constant speed, or constant radius with increasing speed.

A sequence of trims (:func:`lapsim.solvers.steady_state.trim`, each warm-started from the last) from low lateral
acceleration to the limit.  Channels vs Ay: δ, δ − l/R (the understeer part; Gillespie eq. 6.15: δ = l/R + K·ay),
β, roll angle, per-wheel loads.  In the linear range (Ay ≤ ``linear_g``):

* understeer gradient K (deg/g) = slope of δ − l/R vs Ay/g (positive = understeer);
* roll gradient (deg/g) = slope of the front-axle roll angle vs Ay/g;
* characteristic speed √(l/K) (K > 0, K in rad/(m/s²)) or critical speed √(−l/K) (K < 0).

A point below the limit that does not trim is not a state: its row keeps the target Ay, speed and radius but
every solved channel is NaN (``converged`` False), the summary counts it (``unconverged_points``), a note says so,
and the gradients are fitted on the converged points (a :class:`SolverError` when fewer than 3 remain in the
linear range).  The continuation goes on from the last converged point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lapsim.constants import CORNERS, G
from lapsim.errors import InputError, SolverError
from lapsim.solvers.steady_state import as_model, lateral_limit, limit_on_radius, solve_batch, state_channels


@dataclass
class HandlingResult:
    mode: str
    value: float
    table: object            #: pandas DataFrame, one row per point
    summary: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)  #: what the user must know (unconverged points …)


def handling(car, speed=None, radius=None, n=30, linear_g=0.4, direction=1.0) -> HandlingResult:
    """Handling diagram at constant ``speed`` (m/s, ramp steer) or constant ``radius`` (m, increasing speed)."""
    import pandas as pd

    if (radius is None) == (speed is None):
        raise InputError("handling: give --speed or --radius, not both")
    model = as_model(car)
    sgn = 1.0 if direction >= 0 else -1.0
    if speed is not None:
        if not speed > 0:
            raise InputError("handling: --speed must be > 0")
        lim = lateral_limit(model, np.array([float(speed)]), direction=sgn, detail=True)
        ay_lim = abs(float(lim.ay[0]))
        frac = np.linspace(0.0, 1.0, n + 1)[1:] ** 1.0
        c_lim = abs(float(lim.c[0]))
        vs = np.full(n, float(speed)) if lim.v[0] == speed else np.full(n, float(lim.v[0]))
        cs = sgn * c_lim * frac
        mode, value = "speed", float(speed)
    else:
        if not radius > 0:
            raise InputError("handling: --radius must be > 0")
        lim = limit_on_radius(model, np.array([float(radius)]), np.array([sgn]))
        ay_lim = abs(float(lim.ay[0]))
        frac = np.linspace(0.0, 1.0, n + 1)[1:]
        vs = float(lim.v[0]) * np.sqrt(frac)
        cs = np.full(n, sgn / float(radius))
        mode, value = "radius", float(radius)
    # continuation from the lowest point; the last point is the limit state itself
    xs = np.zeros((n, model.n_unknowns))
    conv = np.zeros(n, bool)
    x = model.linear_guess(vs[:1], cs[:1])
    for j in range(n - 1):
        xj, cj, _, _ = solve_batch(model.trim_residuals, x, [vs[j:j + 1], cs[j:j + 1]])
        conv[j] = cj[0]
        if cj[0]:
            x = xj
            xs[j] = xj[0]
    xs[-1] = lim.x.reshape(-1, model.n_unknowns)[0]
    vs[-1], cs[-1] = float(lim.v.ravel()[0]), float(lim.c.ravel()[0])
    conv[-1] = True
    ch = state_channels(model, vs, cs, xs)
    ay = np.abs(vs * vs * cs)
    deg = np.degrees

    def solved(a):  # a channel of the trimmed states: NaN where the point did not trim
        return np.where(conv, a, np.nan)

    delta = sgn * deg(xs[:, 0])
    cols = {"ay_g": ay / G, "v_mps": vs, "radius_m": 1.0 / np.abs(cs), "steer_deg": solved(delta),
            "steer_minus_ackermann_deg": solved(delta - deg(model.l * np.abs(cs))),
            "beta_deg": solved(sgn * deg(xs[:, 1])), "steering_wheel_deg": solved(sgn * deg(ch["steering_wheel"])),
            "roll_front_deg": solved(sgn * deg(ch["roll_f"])), "roll_rear_deg": solved(sgn * deg(ch["roll_r"]))}
    for w, corner in enumerate(CORNERS):
        cols[f"fz_{corner}_N"] = solved(ch["fz"][:, w])
    for w, corner in enumerate(CORNERS):
        cols[f"alpha_{corner}_deg"] = solved(sgn * deg(ch["alpha"][:, w]))
    cols["converged"] = conv.copy()
    table = pd.DataFrame(cols)
    lin = (table["ay_g"] <= min(linear_g, 0.5 * ay_lim / G)) & conv
    if lin.sum() < 3:
        lin = pd.Series(np.isin(np.arange(n), np.flatnonzero(conv)[:3]))
    if lin.sum() < 3:
        raise SolverError(f"handling: {np.sum(~conv)} of {n - 1} point(s) below the limit did not trim: too few "
                          "trimmed states for the gradients")
    ayl = table["ay_g"][lin].to_numpy()
    K = float(np.polyfit(ayl, table["steer_minus_ackermann_deg"][lin].to_numpy(), 1)[0])
    roll_g = float(np.polyfit(ayl, table["roll_front_deg"][lin].to_numpy(), 1)[0])
    summary = {"mode": mode, ("speed_mps" if mode == "speed" else "radius_m"): value,
               "ay_max_g": ay_lim / G, "understeer_gradient_deg_per_g": K, "roll_gradient_deg_per_g": roll_g,
               "limit": str(lim.limit.ravel()[0]), "unconverged_points": int(np.sum(~conv))}
    k_si = math.radians(K) / G  # rad per m/s²
    if k_si > 1e-9:
        summary["characteristic_speed_mps"] = math.sqrt(model.l / k_si)
    elif k_si < -1e-9:
        summary["critical_speed_mps"] = math.sqrt(-model.l / k_si)
    notes = []
    if not conv.all():
        notes.append(f"{int(np.sum(~conv))} of {n - 1} point(s) below the limit did not trim: NaN in the table "
                     "(converged = false), left out of the gradients")
    return HandlingResult(mode=mode, value=value, table=table, summary=summary, notes=notes)
