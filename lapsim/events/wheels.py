"""Per-wheel channels of a lap trace: wheel loads, steering-wheel angle, body slip and slip angles at every node.

For logged data (``lapsim log overlay``: load-cell, steering and body-slip sensors) the point-mass lap
(:mod:`lapsim.events.lap`) gets the four-wheel model's channels at each mesh node, the nodes in batches
(docs/physics-lap.md, "Per-wheel channels"):

* ``fz_fl_N`` ... ``fz_rr_N`` -- :func:`lapsim.vehicle.loads.load_model` at the node's (v, ax, ay): the linear
  quasi-steady load transfer the GGV's combined states use, Fz = c0 + c_v2·v² + c_ax·ax + c_ay·ay.  Their sum is
  m·g + ½ρ·ClA·v² exactly (the transfers cancel); not clipped (≤ 0: a lifted wheel).
* ``steering_wheel_deg``, ``beta_deg``, ``alpha_fl_deg`` ... -- the yaw-balanced four-wheel steady-state trim
  (:func:`lapsim.solvers.steady_state.trim`) at the node's speed v and path curvature κ, at constant speed: the
  node's ax is not in it (no drive/brake force beyond the resistances, no longitudinal load transfer).
* ``trim_valid`` -- False where that trim does not exist or is not a state of the model (not converged, outside
  :func:`lapsim.solvers.steady_state.validity_errors`, or a banked or grip-scaled node the trim does not model);
  the three trim channels are NaN there and the run's notes say how many nodes and where.  A node at the cornering
  limit whose trim at exactly its (v, κ) does not exist (the GGV's tolerance) gets the lateral-limit trim at its
  speed (:func:`trim_along`).
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.constants import CORNERS

#: Trace columns this module adds, in order (the names of the skid-pad and transient traces).
COLUMNS = (tuple(f"fz_{c}_N" for c in CORNERS) + ("steering_wheel_deg", "beta_deg")
           + tuple(f"alpha_{c}_deg" for c in CORNERS) + ("trim_valid",))


def wheel_loads_along(car, v, ax, ay):
    """Vertical tire loads (N), shape (n, 4) FL, FR, RL, RR, at speeds ``v`` (n,) m/s and path accelerations
    ``ax``, ``ay`` (n,) m/s² (ISO): Fz = c0 + c_v2·v² + c_ax·ax + c_ay·ay
    (:func:`lapsim.vehicle.loads.load_model`)."""
    from lapsim.vehicle.loads import load_model

    return load_model(car).loads(v, ax, ay)


#: Nodes whose lateral acceleration is below this share of the envelope's ay_max(v) start the trim's Newton
#: iteration from the linear bicycle guess (one solve: far from the limit the trim has one solution); the others
#: by the continuation from rest of :func:`lapsim.solvers.steady_state.trim`, which keeps the low-slip branch
#: where a second, high-slip solution exists near the limit.
LINEAR_START_BELOW = 0.5
#: A node at the cornering limit whose v²·|κ| exceeds the four-wheel lateral limit at its speed by at most this share
#: (the tolerance of the GGV's tabulated ay_max(v): ≤ 0.3 % of the direct trim, docs/physics-lap.md) gets the limit
#: trim at that speed; beyond it the node has no trim.
LIMIT_AY_RTOL = 3e-3


def trim_along(car, v, curvature, ay_max=None, usable=None, peak=None):
    """The constant-speed steady-state trim at each (v, κ): ``(steering_wheel, beta, alpha, ok, why)``.

    ``v`` (n,) m/s ≥ 0, ``curvature`` (n,) 1/m (left +); ``ay_max`` (n,) m/s²: the envelope's lateral limit at
    each v (None: every node by continuation); ``usable`` (n,) bool: nodes to solve (default all); ``peak`` (n,)
    ≥ 1: |κ| over the larger |κ| of the node's two mesh intervals, where it is above them (the QSS limits the speed
    on the intervals' curvature, so a node at a curvature peak may sit above the limit by that ratio; default 1).
    Returns the
    steering-wheel angle and body slip (n,) rad, slip angles (n, 4) rad -- NaN where ``ok`` is False -- and
    ``why`` (n,): the reason per node without a trim (None where ``ok``).

    The distinct (v, κ) are solved in batches by :func:`lapsim.solvers.steady_state.trim` (see
    :data:`LINEAR_START_BELOW`); a node whose trim does not converge is at the cornering limit: within
    :data:`LIMIT_AY_RTOL` (times ``peak``) of the four-wheel lateral limit at its speed
    (:func:`lapsim.solvers.steady_state.lateral_limit`, the GGV's ay_max(v)) it gets that limit trim, else none.  Every state is checked by :func:`lapsim.solvers.steady_state.validity_errors`."""
    from lapsim.errors import SolverError
    from lapsim.solvers.ggv import cornering_model
    from lapsim.solvers.steady_state import lateral_limit, trim, validity_errors

    v = np.asarray(v, dtype=float)
    c = np.asarray(curvature, dtype=float)
    n = v.size
    sw, beta, alpha = np.full(n, np.nan), np.full(n, np.nan), np.full((n, 4), np.nan)
    ok = np.zeros(n, bool)
    why = [None] * n
    todo = np.ones(n, bool) if usable is None else np.asarray(usable, bool).copy()
    for i in np.flatnonzero(~todo):
        why[i] = "banked or grip-scaled node (the trim is on a flat road at the tires' own grip)"
    if not todo.any():
        return sw, beta, alpha, ok, why
    model = cornering_model(car)
    idx = np.flatnonzero(todo)
    # the distinct states only (an arc at its limit speed, a lap repeated: one solve each)
    # (as one complex key: np.unique's 1-D sort, lexicographic in (v, κ), exact)
    uniq, first, inv = np.unique(v[idx] + 1j * c[idx], return_index=True, return_inverse=True)
    inv = inv.ravel()
    uv, uc = uniq.real.copy(), uniq.imag.copy()
    m = uv.size
    allow = (1.0 + LIMIT_AY_RTOL) * (np.ones(m) if peak is None else np.maximum(np.asarray(peak, float)[idx][first],
                                                                                 1.0))
    with np.errstate(over="ignore"):   # |κ| below 1/DBL_MAX: a straight (R = inf)
        radius = np.divide(1.0, np.abs(uc), out=np.full(m, np.inf), where=uc != 0.0)
    sgn = np.sign(uc)
    k = model.n_unknowns
    x = np.zeros((m, k))
    conv = np.zeros(m, bool)
    u_sw, u_alpha, u_fz = np.zeros(m), np.zeros((m, 4)), np.zeros((m, 4))
    if ay_max is None:
        low = np.zeros(m, bool)
    else:
        aym = np.asarray(ay_max, dtype=float)[idx][first]
        low = uv * uv * np.abs(uc) < LINEAR_START_BELOW * aym

    def put(sel, res):
        x[sel], conv[sel] = res.x, res.converged
        u_sw[sel] = res.channels["steering_wheel"]
        u_alpha[sel], u_fz[sel] = res.channels["alpha"], res.channels["fz"]

    for sel, start in ((np.flatnonzero(low), True), (np.flatnonzero(~low), False)):
        if sel.size:
            x0 = model.linear_guess(uv[sel], uc[sel]) if start else None
            put(sel, trim(model, uv[sel], radius[sel], sgn[sel], x0=x0))
    bad: list = [None] * m
    fail = np.flatnonzero(~conv)
    if fail.size and model.drive.torque_vectoring:
        for j in fail:   # (the limit search would optimise the allocation per node: seconds each)
            bad[j] = ("no steady-state trim with equal drive torques (torque vectoring: the envelope's limit "
                      "optimises the allocation, the trim does not)")
    elif fail.size:   # at the cornering limit: the limit trim at the node's speed, when within the tolerance
        speeds, back = np.unique(np.stack([uv[fail], np.where(sgn[fail] < 0, -1.0, 1.0)], axis=1), axis=0,
                                 return_inverse=True)
        back = back.ravel()
        lims = _limits(model, speeds, lateral_limit, SolverError)
        for j, r in zip(fail, back):
            lim = lims[r]
            if isinstance(lim, str):
                bad[j] = lim
                continue
            excess = abs(uc[j]) / abs(lim[0])     # = v²|κ| / ay_lim(v)
            if excess > allow[j]:
                bad[j] = (f"no steady-state trim: v = {uv[j]:.4g} m/s on R = {radius[j]:.4g} m is "
                          f"{100 * (excess - 1):.2g} % above the four-wheel lateral limit at that speed (more than "
                          f"the GGV's {100 * LIMIT_AY_RTOL:g} % tolerance"
                          + (f" and the node's curvature peak {100 * (allow[j] / (1 + LIMIT_AY_RTOL) - 1):.2g} %)"
                             if allow[j] > 1.0 + LIMIT_AY_RTOL else ")"))
                continue
            x[j], u_sw[j], u_alpha[j], u_fz[j] = lim[1], lim[2], lim[3], lim[4]
            conv[j] = True
    for j in np.flatnonzero(~conv):
        if bad[j] is None:
            bad[j] = "no steady-state trim converged"
    good = np.flatnonzero(conv)
    if good.size:
        reasons = validity_errors(model, uv[good], uc[good], x[good], ch={"alpha": u_alpha[good], "fz": u_fz[good]},
                                  allow_lift=True)
        for j, r in zip(good, reasons):
            if r is not None:
                conv[j] = False
                bad[j] = r
    sw[idx] = np.where(conv, u_sw, np.nan)[inv]
    beta[idx] = np.where(conv, x[:, 1], np.nan)[inv]
    alpha[idx] = np.where(conv[:, None], u_alpha, np.nan)[inv]
    ok[idx] = conv[inv]
    for i, j in zip(idx, inv):
        if bad[j] is not None:
            why[i] = bad[j]
    return sw, beta, alpha, ok, why


def _limits(model, speeds, lateral_limit, error) -> list:
    """Per (speed, sign) row of ``speeds``: ``(c_lim, x, steering_wheel, alpha, fz)`` of the four-wheel lateral
    limit trim at that speed (:func:`lapsim.solvers.steady_state.lateral_limit`, the source of the GGV's
    ay_max(v)), or the reason (text) there is none.  One batched search per direction; when it raises, each
    speed alone."""
    def unpack(res, i):
        ch = res.channels
        return (float(res.c[i]), np.asarray(res.x[i]), float(ch["steering_wheel"][i]), np.asarray(ch["alpha"][i]),
                np.asarray(ch["fz"][i]))

    out: list = [None] * speeds.shape[0]
    for sg in (-1.0, 1.0):
        rows = np.flatnonzero(speeds[:, 1] == sg)
        if not rows.size:
            continue
        try:
            res = lateral_limit(model, speeds[rows, 0], direction=sg, detail=True)
            for k, i in enumerate(rows):
                out[i] = unpack(res, k)
        except error:
            for i in rows:
                try:
                    out[i] = unpack(lateral_limit(model, speeds[i:i + 1, 0], direction=sg, detail=True), 0)
                except error as err:
                    out[i] = f"no steady-state trim at the cornering limit at v = {speeds[i, 0]:.4g} m/s ({err})"
    return out


def wheel_columns(car, circuit, res, ggv=None, label="") -> tuple[dict, list]:
    """The trace columns :data:`COLUMNS` of a QSS result ``res`` on ``circuit`` (``ggv``: the envelope it was
    solved on, for :data:`LINEAR_START_BELOW`) and the notes they need: which
    nodes have no trim (NaN trim channels, ``trim_valid`` False) and where a wheel load reaches zero (``label``
    names the lap in them, e.g. " (flying lap)")."""
    v, ax, ay = (np.asarray(a, dtype=float) for a in (res.v, res.ax, res.ay))
    kappa = np.asarray(circuit.curvature_node, dtype=float)
    fz = wheel_loads_along(car, v, ax, ay)
    flat = (np.asarray(circuit.banking, dtype=float) == 0.0) & (np.asarray(circuit.grip, dtype=float) == 1.0)
    aym = None if ggv is None else np.asarray(ggv.ay_max(np.minimum(v, ggv.v_top)), dtype=float)
    sw, beta, alpha, ok, why = trim_along(car, v, kappa, ay_max=aym, usable=flat, peak=curvature_peak(circuit))
    deg = 180.0 / math.pi
    cols = {f"fz_{c}_N": fz[:, w] for w, c in enumerate(CORNERS)}
    cols["steering_wheel_deg"] = sw * deg
    cols["beta_deg"] = beta * deg
    for w, c in enumerate(CORNERS):
        cols[f"alpha_{c}_deg"] = alpha[:, w] * deg
    cols["trim_valid"] = ok
    return cols, notes_of(np.asarray(res.s, dtype=float), fz, ok, why, label)


def curvature_peak(circuit):
    """Per node, |κ_node| / max(|κ| of its mesh intervals) where that is above 1, else 1: how far a node at a
    curvature peak may sit above the cornering limit the QSS applies on the intervals (a closed track's node 0
    and n−1 are one point: both intervals)."""
    kn = np.abs(np.asarray(circuit.curvature_node, dtype=float))
    ki = np.abs(np.asarray(circuit.curvature_interval, dtype=float))
    if ki.size == 0:
        return np.ones(kn.size)
    left = np.concatenate(([ki[-1] if circuit.closed else ki[0]], ki))
    right = np.concatenate((ki, [ki[0] if circuit.closed else ki[-1]]))
    near = np.maximum(left, right)
    return np.where(kn > near, kn / np.where(near > 0, near, np.inf), 1.0)


def notes_of(s, fz, ok, why, label="") -> list:
    """The notes of :func:`wheel_columns`: nodes without a trim (count, distance ranges, the first reason) and
    wheels whose load reaches zero."""
    from lapsim.logs.read import true_runs

    notes = []
    if not ok.all():
        runs = true_runs(~ok)
        where = ", ".join(f"{s[a]:.1f}" if b - a == 1 else f"{s[a]:.1f}–{s[b - 1]:.1f}" for a, b in runs[:4])
        more = f" and {len(runs) - 4} more" if len(runs) > 4 else ""
        first = next(w for w in why if w is not None)
        notes.append(f"per-wheel channels{label}: {int(np.sum(~ok))} of {ok.size} nodes have no steady-state trim "
                     f"(s = {where}{more} m): steering_wheel_deg, beta_deg and alpha_*_deg are NaN there "
                     f"(trim_valid false); first reason: {first}")
    lifted = fz <= 0.0
    for w, corner in enumerate(CORNERS):
        if lifted[:, w].any():
            i = int(np.argmin(fz[:, w]))
            notes.append(f"per-wheel channels{label}: wheel {corner.upper()} load reaches zero at "
                         f"{int(lifted[:, w].sum())} nodes (lowest {fz[i, w]:.0f} N at s = {s[i]:.1f} m; the "
                         "linear load transfer's value: the wheel lifts there)")
    return notes
