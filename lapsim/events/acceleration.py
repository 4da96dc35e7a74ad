"""Acceleration event: a standing start over the straight (FS/FSAE D.9), integrated in time.

Model (docs/physics-longitudinal.md): the quasi-steady straight-line model of
:class:`lapsim.vehicle.powertrain.Longitudinal` gives the acceleration a(v, gear) — drive force from the
powertrain or the tires (μx at the current loads, quasi-steady longitudinal transfer solved consistently with
that acceleration), drag, downforce, rolling resistance, rotating inertia, front-wheel lift — and a(v) with the
drive cut during a shift.  Since it depends on (v, gear, shifting) only, it is evaluated once per car on a
uniform speed grid (``dv``, default 0.05 m/s, linear between the nodes) and the state (x, v, gear, shift timer)
is integrated in time by classical RK4 with a fixed step (``dt``, default 10 ms), with

* upshifts at the speed where the next gear gives more wheel force (or at the rev limit), located exactly inside
  the step by cubic Hermite interpolation of v(t) and the step cut there; the drive is off for ``shift_time``
  (the step is cut at the end of the shift);
* the start line (x = staging), the finish (x = staging + length) and 100 km/h located by Hermite interpolation.

:func:`simulate` is batched: every argument has a leading variant axis and each variant has its own step cuts and
events (no shared step control), so a sweep integrates many cars at once (:func:`solve_batch`).

``time_s`` runs from the start line to the finish line; ``time_0_100_s`` from the start of motion (t = 0, at
rest ``staging`` behind the line).  Trace distance ``s_m`` is from the start line (negative while staging),
``x_m`` from the rest position.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.constants import G
from lapsim.errors import InputError, SolverError
from lapsim.numerics import linspace, linspace_rows
from lapsim.results import Result

DEFAULT_TRACK = "acceleration"

#: default integration step (s) and speed-grid spacing (m/s) of the a(v, gear) table
DT = 0.01
DV = 0.05
V_100 = 100.0 / 3.6
T_MAX = 300.0
#: a single car whose rev-limited top speed (×1.02) is below this (m/s) is tabulated up to it (no speed bound)
V_TABLE_DIRECT = 80.0


def _hermite(y0, d0, y1, d1, h, th):
    """Cubic Hermite interpolant on a step of length h at fraction th (values y, derivatives d)."""
    th2, th3 = th * th, th * th * th
    return ((2 * th3 - 3 * th2 + 1) * y0 + (th3 - 2 * th2 + th) * h * d0 + (-2 * th3 + 3 * th2) * y1
            + (th3 - th2) * h * d1)


def _hermite_d(y0, d0, y1, d1, h, th):
    """d/dθ of :func:`_hermite`."""
    th2 = th * th
    return ((6 * th2 - 6 * th) * y0 + (3 * th2 - 4 * th + 1) * h * d0 + (-6 * th2 + 6 * th) * y1
            + (3 * th2 - 2 * th) * h * d1)


def _hermite_root(y0, d0, y1, d1, h, target):
    """θ in [0, 1] where the Hermite interpolant reaches ``target`` (y0 < target ≤ y1 assumed)."""
    den = np.where(y1 != y0, y1 - y0, 1.0)
    th = np.clip((target - y0) / den, 0.0, 1.0)
    for _ in range(12):
        f = _hermite(y0, d0, y1, d1, h, th) - target
        df = _hermite_d(y0, d0, y1, d1, h, th)
        th = np.clip(th - f / np.where(np.abs(df) > 1e-300, df, 1e-300), 0.0, 1.0)
    return th


def _roots(y0, d0, y1, d1, h, target, c):
    """:func:`_hermite_root_1` for the variants ``c`` (an event concerns a few variants of a step: scalar
    Newton per variant is cheaper than array operations, and the same arithmetic as :func:`simulate_one`)."""
    return np.array([_hermite_root_1(float(y0[k]), float(d0[k]), float(y1[k]), float(d1[k]), float(h[k]),
                                     float(target[k])) for k in c])


def simulate(tables, dv, v_up, shift_time, staging, length, dt=DT, v_mark=V_100, t_max=T_MAX, nv=None):
    """Integrate a batch of standing-start runs.

    Parameters (leading axis n = variants)
    ----------
    tables : (n, 1 + G, Nv) acceleration (m/s²) on the speed grid v = k·dv; row 0 with the drive cut (shift),
        row 1 + g in 0-based gear g.
    dv : grid spacing (m/s)
    v_up : (n, G) upshift speed of each gear (inf = never)
    shift_time, staging, length : (n,) s, m, m
    dt : fixed step (s), a scalar or (n,)
    nv : (n,) number of speed nodes that belong to each variant (default all): a variant's lookups stay on its
        own nodes (the last cell extrapolates), so its run does not depend on the padding of the batch.

    Returns a dict of per-variant arrays (``t_line``, ``t_finish``, ``v_finish``, ``t_mark``, ``shifts``) and the
    step history ``hist`` (a tuple of (T, n) arrays t, x, v, gear, shifting; T rows, shared by the batch) plus
    ``events`` rows per variant.
    """
    tables = np.asarray(tables, dtype=float)
    n, n_rows, nv_tab = tables.shape
    v_up = np.asarray(v_up, dtype=float)
    shift_time = np.broadcast_to(np.asarray(shift_time, dtype=float), (n,))
    staging = np.broadcast_to(np.asarray(staging, dtype=float), (n,))
    x_finish = staging + np.broadcast_to(np.asarray(length, dtype=float), (n,))
    dt = np.broadcast_to(np.asarray(dt, dtype=float), (n,)).copy()
    # value and slope per cell: a = c0[i] + c1[i]·(v/dv − i), as one flat array indexed by row·nv + i
    c0 = tables.reshape(-1)
    c1 = np.diff(tables, axis=-1, append=tables[..., -1:]).reshape(-1)
    base = np.arange(n) * n_rows * nv_tab
    inv_dv = 1.0 / dv
    n_gears = v_up.shape[1]
    v_up_ext = np.concatenate([v_up, np.full((n, 1), np.inf)], axis=1)
    ar = np.arange(n)
    i_max = (nv_tab - 2 if nv is None else np.broadcast_to(np.asarray(nv, dtype=np.int64), (n,)) - 2)

    def acc(v, off, imax=i_max):
        xg = v * inv_dv
        i = xg.astype(np.int64)
        np.minimum(i, imax, out=i)
        j = off + i
        return c0[j] + c1[j] * (xg - i)

    def rk4(x, v, a0, h, off, imax=i_max):
        hh = 0.5 * h
        v2 = v + hh * a0
        k2 = acc(v2, off, imax)
        v3 = v + hh * k2
        k3 = acc(v3, off, imax)
        v4 = v + h * k3
        k4 = acc(v4, off, imax)
        h6 = h / 6.0
        return x + h6 * (v + 2.0 * (v2 + v3) + v4), v + h6 * (a0 + 2.0 * (k2 + k3) + k4)

    t = np.zeros(n)
    x = np.zeros(n)
    v = np.zeros(n)
    g = np.zeros(n, dtype=np.int64)
    sl = np.zeros(n)  # shift time left
    done = np.zeros(n, dtype=bool)
    pending = np.zeros(n, dtype=bool)
    t_line = np.where(staging <= 0.0, 0.0, np.nan)
    line_open = staging > 0.0
    mark_open = np.ones(n, dtype=bool)
    t_fin = np.full(n, np.nan)
    v_fin = np.full(n, np.nan)
    t_mark = np.full(n, np.nan)
    shifts = [[] for _ in range(n)]  # (t, v, from_gear)
    events = [[] for _ in range(n)]  # (t, x, v, gear, shifting) exact event rows
    hist = [(t, x, v, g, sl > 0)]
    vu = v_up_ext[ar, g]
    check_shift = True
    shifting = sl > 0.0
    off = base + (g + 1) * nv_tab
    a0 = acc(v, off)

    steps = 0
    while True:
        steps += 1
        if check_shift:  # shifts that start now (speed reached at the end of the last step, or already above)
            for _ in range(n_gears):
                start = ~done & ~shifting & (g < n_gears - 1) & (pending | (v >= vu))
                pending = np.zeros(n, dtype=bool)
                if not start.any():
                    break
                for k in np.nonzero(start)[0]:
                    shifts[k].append((t[k], v[k], int(g[k])))
                instant = start & (shift_time <= 0.0)
                g = np.where(instant, g + 1, g)
                sl = np.where(start & ~instant, shift_time, sl)
                shifting = sl > 0.0
                hist.append((t, x, v, g, shifting))  # the same instant, drive cut (or the new gear)
                vu = v_up_ext[ar, g]
                if not instant.any():
                    break
            off = base + np.where(shifting, 0, g + 1) * nv_tab
            a0 = acc(v, off)
            check_shift = False
        h = np.where(shifting, np.minimum(dt, sl), dt)
        h[done] = 0.0
        x1, v1 = rk4(x, v, a0, h, off)
        a1 = acc(v1, off)
        cross = (v1 >= vu) & ~shifting & ~done
        if cross.any():  # cut the step at the upshift speed (only the crossing variants are recomputed)
            c = np.nonzero(cross)[0]
            th = _roots(v, a0, v1, a1, h, vu, c)
            h[c] = th * h[c]
            im = i_max if np.ndim(i_max) == 0 else i_max[c]
            xc, vc = rk4(x[c], v[c], a0[c], h[c], off[c], im)
            x1[c], v1[c] = xc, vc
            a1[c] = acc(vc, off[c], im)
            pending = cross
            check_shift = True
        fin = (x1 >= x_finish) & ~done
        line = line_open & (x1 >= staging)
        mark = mark_open & (v1 >= v_mark) & ~done
        if line.any() or fin.any() or mark.any():
            for mask, target, which in ((line, staging, "line"), (fin, x_finish, "fin")):
                if mask.any():
                    c = np.nonzero(mask)[0]
                    th = _roots(x, v, x1, v1, h, target, c)
                    te = t[c] + th * h[c]
                    ve = _hermite(v[c], a0[c], v1[c], a1[c], h[c], th)
                    xe = _hermite(x[c], v[c], x1[c], v1[c], h[c], th)
                    for i, k in enumerate(c):
                        events[k].append((te[i], xe[i], ve[i], int(g[k]), bool(shifting[k])))
                    if which == "line":
                        t_line[c] = te
                        line_open = line_open & ~mask
                    else:
                        t_fin[c] = te
                        v_fin[c] = ve
            if mark.any():
                c = np.nonzero(mark)[0]
                th = _roots(v, a0, v1, a1, h, np.full(n, v_mark), c)
                te = t[c] + th * h[c]
                xe = _hermite(x[c], v[c], x1[c], v1[c], h[c], th)
                for i, k in enumerate(c):
                    if not (fin[k] and te[i] > t_fin[k]):
                        events[k].append((te[i], xe[i], v_mark, int(g[k]), bool(shifting[k])))
                        t_mark[k] = te[i]
                mark_open = mark_open & ~mark
            done = done | fin
        t = t + h
        x, v, a0 = x1, v1, a1
        hist.append((t, x, v, g, shifting))
        if shifting.any():
            ended = shifting & (sl - h <= 1e-12)
            sl = np.where(shifting, np.where(ended, 0.0, sl - h), sl)
            if ended.any():
                g = np.where(ended, g + 1, g)
                shifting = sl > 0.0
                vu = v_up_ext[ar, g]
                check_shift = True
                hist.append((t, x, v, g, shifting))  # the same instant, drive back in the new gear
        if done.all():
            break
        if steps % 256 == 0 and t[~done].min() > t_max:
            bad = np.nonzero(~done)[0]
            raise SolverError(f"acceleration: variant(s) {bad.tolist()} did not reach the finish within "
                              f"{t_max:g} s (top speed too low or no drive force)")
    hist = tuple(np.array(c) for c in zip(*hist))
    return {"t_line": t_line, "t_finish": t_fin, "v_finish": v_fin, "t_mark": t_mark, "shifts": shifts,
            "events": events, "hist": hist, "steps": steps}


def _hermite_root_1(y0, d0, y1, d1, h, target):
    """Scalar :func:`_hermite_root`."""
    th = (target - y0) / (y1 - y0) if y1 != y0 else 1.0
    th = min(max(th, 0.0), 1.0)
    for _ in range(12):
        th2, th3 = th * th, th * th * th
        f = ((2 * th3 - 3 * th2 + 1) * y0 + (th3 - 2 * th2 + th) * h * d0 + (-2 * th3 + 3 * th2) * y1
             + (th3 - th2) * h * d1) - target
        df = ((6 * th2 - 6 * th) * y0 + (3 * th2 - 4 * th + 1) * h * d0 + (-6 * th2 + 6 * th) * y1
              + (3 * th2 - 2 * th) * h * d1)
        if df == 0.0:
            break
        th_new = min(max(th - f / df, 0.0), 1.0)
        if th_new == th:  # a fixed point: the remaining iterations would return it unchanged
            break
        th = th_new
    return th


def simulate_one(table, dv, v_up, shift_time, staging, length, dt=DT, v_mark=V_100, t_max=T_MAX):
    """:func:`simulate` for one variant with Python floats (the same algorithm, ~10× faster for n = 1).

    ``table`` (1 + G, Nv), ``v_up`` (G,); returns the same dict with length-1 arrays.
    """
    table = np.asarray(table, dtype=float)
    rows = table.tolist()  # Python floats: scalar arithmetic on them is several times faster than on numpy's
    slopes = np.diff(table, axis=1, append=table[:, -1:]).tolist()
    nv = table.shape[1]
    i_max = nv - 2
    inv_dv = 1.0 / dv
    n_gears = len(v_up)
    vups = [float(u) for u in v_up] + [math.inf]
    shift_time, staging, dt = float(shift_time), float(staging), float(dt)
    x_finish = staging + float(length)

    def acc(v, r0, r1):
        xg = v * inv_dv
        i = int(xg)
        if i > i_max:
            i = i_max
        return r0[i] + r1[i] * (xg - i)

    t = x = v = 0.0
    g = 0
    sl = 0.0
    pending = False
    t_line = 0.0 if staging <= 0.0 else math.nan
    t_fin = v_fin = t_mark = math.nan
    shifts, events = [], []
    hist = [(t, x, v, g, False)]
    r0, r1 = rows[1], slopes[1]
    a0 = acc(v, r0, r1)
    check = True
    steps = 0
    while True:
        steps += 1
        if check:
            while sl <= 0.0 and g < n_gears - 1 and (pending or v >= vups[g]):
                pending = False
                shifts.append((t, v, g))
                if shift_time <= 0.0:
                    g += 1
                    hist.append((t, x, v, g, False))
                else:
                    sl = shift_time
                    hist.append((t, x, v, g, True))
                    break
            pending = False
            r0, r1 = (rows[0], slopes[0]) if sl > 0.0 else (rows[g + 1], slopes[g + 1])
            a0 = acc(v, r0, r1)
            check = False
        shifting = sl > 0.0
        h = min(dt, sl) if shifting else dt
        vu = vups[g]
        for _attempt in range(2):  # RK4 with the table lookups inlined (the same arithmetic as acc)
            hh = 0.5 * h
            v2 = v + hh * a0
            xg = v2 * inv_dv
            i = int(xg)
            if i > i_max:
                i = i_max
            k2 = r0[i] + r1[i] * (xg - i)
            v3 = v + hh * k2
            xg = v3 * inv_dv
            i = int(xg)
            if i > i_max:
                i = i_max
            k3 = r0[i] + r1[i] * (xg - i)
            v4 = v + h * k3
            xg = v4 * inv_dv
            i = int(xg)
            if i > i_max:
                i = i_max
            k4 = r0[i] + r1[i] * (xg - i)
            h6 = h / 6.0
            x1 = x + h6 * (v + 2.0 * (v2 + v3) + v4)
            v1 = v + h6 * (a0 + 2.0 * (k2 + k3) + k4)
            xg = v1 * inv_dv
            i = int(xg)
            if i > i_max:
                i = i_max
            a1 = r0[i] + r1[i] * (xg - i)
            if shifting or v1 < vu or pending:
                break
            h = _hermite_root_1(v, a0, v1, a1, h, vu) * h
            pending = check = True
        done = x1 >= x_finish
        if t_line != t_line and x1 >= staging:
            th = _hermite_root_1(x, v, x1, v1, h, staging)
            t_line = t + th * h
            events.append((t_line, float(_hermite(x, v, x1, v1, h, th)), float(_hermite(v, a0, v1, a1, h, th)),
                           g, shifting))
        if done:
            th = _hermite_root_1(x, v, x1, v1, h, x_finish)
            t_fin = t + th * h
            v_fin = float(_hermite(v, a0, v1, a1, h, th))
            events.append((t_fin, float(_hermite(x, v, x1, v1, h, th)), v_fin, g, shifting))
        if t_mark != t_mark and v1 >= v_mark:
            th = _hermite_root_1(v, a0, v1, a1, h, v_mark)
            te = t + th * h
            if not (done and te > t_fin):
                t_mark = te
                events.append((te, float(_hermite(x, v, x1, v1, h, th)), v_mark, g, shifting))
        t += h
        x, v, a0 = x1, v1, a1
        hist.append((t, x, v, g, shifting))
        if shifting:
            sl -= h
            if sl <= 1e-12:
                sl = 0.0
                g += 1
                check = True
                hist.append((t, x, v, g, False))
        if done:
            break
        if t > t_max:
            raise SolverError(f"acceleration: did not reach the finish within {t_max:g} s (top speed too low or "
                              "no drive force)")
    arr = np.array
    return {"t_line": arr([t_line]), "t_finish": arr([t_fin]), "v_finish": arr([v_fin]), "t_mark": arr([t_mark]),
            "shifts": [shifts], "events": [events], "steps": steps,
            "hist": tuple(np.array(c).reshape(-1, 1) for c in zip(*hist))}


# ------------------------------------------------------------------------------------------------------------

def _options(options):
    from lapsim.events import reject_options

    reject_options("acceleration", options, ("dt", "dv", "batched"))
    dt = float(options.get("dt", DT))
    dv = float(options.get("dv", DV))
    if not (0 < dt <= 0.05):
        raise InputError(f"dt must be in (0, 0.05] s, got {dt:g}")
    if not (0 < dv <= 1.0):
        raise InputError(f"dv must be in (0, 1] m/s, got {dv:g}")
    return dt, dv


def _track_params(track):
    length = float(getattr(track, "length", 75.0))
    staging = float(getattr(track, "staging", 0.3))
    if getattr(track, "kind", "acceleration") != "acceleration":
        raise InputError(f"the acceleration event needs an acceleration track (kind = \"acceleration\"), got "
                         f"kind = \"{track.kind}\"")
    return length, staging


def build_table(lon, dv=DV, v_max=None):
    """(1 + G, Nv) acceleration table of one :class:`Longitudinal` on v = k·dv up to ``v_max``, and the
    upshift speeds (G,) from the same table."""
    pt = lon.pt
    v_max = lon.v_table_max if v_max is None else v_max
    nv = int(np.ceil(v_max / dv)) + 2
    v = np.arange(nv) * dv
    ng = pt.n_gears
    vv = np.tile(v, ng + 1)
    gg = np.repeat(np.r_[0, np.arange(ng)], nv)
    ss = np.repeat(np.r_[True, np.zeros(ng, dtype=bool)], nv)
    st = lon.state(vv, gg, ss, a_traction=np.tile(lon.traction_accel(v), ng + 1))
    force = st.motor_force.reshape(ng + 1, nv)[1:]
    return st.ax.reshape(ng + 1, nv), table_shift_speeds(v, force)


def table_shift_speeds(v, force):
    """Upshift speed per gear from the tabulated powertrain force (slip included): the first v where gear g+1
    gives more force than gear g (which includes gear g reaching its rev limit); inf for the top gear."""
    ng = force.shape[0]
    out = np.full(ng, np.inf)
    for g in range(ng - 1):
        d = force[g + 1] - force[g]
        idx = np.nonzero((d > 1e-9 * (1.0 + np.abs(force[g]))) & (v > 0))[0]
        if idx.size:
            i = idx[0]
            d0, d1 = d[i - 1], d[i]
            out[g] = v[i - 1] + (v[i] - v[i - 1]) * (-d0) / (d1 - d0) if d1 != d0 else v[i]
    return np.maximum.accumulate(out)


def speed_bound(lon, distance):
    """Upper bound (m/s) of the speed reachable within ``distance`` from rest: sqrt(2·a_hi·distance)·1.1,
    a_hi the largest bound min(tire limit, powertrain force/m) on a coarse grid up to the top speed (never above
    the rev-limited top speed in the top gear)."""
    v_top = lon.pt.top_speed_rev()
    vc = linspace(0.0, min(v_top, 150.0), 16)
    # a ≤ the tires' limit and a ≤ (powertrain force)/m at every speed
    a_hi = max(float(np.max(np.minimum(lon.traction_accel(vc), lon.pt.max_drive_force(vc) / lon.m))), 0.5)
    return min(v_top * 1.02, np.sqrt(2.0 * a_hi * distance) * 1.1 + 1.0)


def _prepare(car, dv, distance):
    from lapsim.vehicle.powertrain import longitudinal

    lon = longitudinal(car)
    table, v_up = build_table(lon, dv, speed_bound(lon, distance))
    return lon, table, v_up


def _group_tables(batch, dv, distance):
    """The a(v, gear) tables of one :class:`lapsim.vehicle.powertrain.DriveBatch` (the same equations as
    :func:`build_table` after :func:`speed_bound`, car by car): a list of ((1 + G, nv) table, (G,) v_up) and
    the node channels of the fixed point (a dict of (n, G·nv) arrays, see DriveBatch.state(full=False))."""
    n = batch.n
    # speed extent of the table: the reachable-speed bound of speed_bound (tire and powertrain limits on 16
    # speeds), except for a single car whose rev-limited top speed (×1.02) is below V_TABLE_DIRECT: tabulated up
    # to that (cheaper for one car than the bound's root).  Any upper bound of the reachable speed gives the same
    # run, bit for bit: nodes beyond it are never read, and every node is computed on its own.
    v_top = np.array([lon.pt.top_speed_rev() for lon in batch.lons])
    v_max = v_top * 1.02
    if n > 1 or np.any(v_max > V_TABLE_DIRECT):
        vc = linspace_rows(0.0, np.minimum(v_top, 150.0), 16)
        a_t = batch.traction_accel(vc, np.ones(vc.shape, dtype=bool))
        f_max = batch.max_drive_force(vc)
        a_hi = np.maximum(np.max(np.minimum(a_t, f_max / batch.m), axis=1), 0.5)
        v_max = np.minimum(v_max, np.sqrt(2.0 * a_hi * distance) * 1.1 + 1.0)
    nv_k = np.ceil(v_max / dv).astype(np.int64) + 2
    nv = int(nv_k.max())
    v = np.arange(nv) * dv
    valid = np.broadcast_to(np.arange(nv) < nv_k[:, None], (n, nv))
    ng = batch.g_max
    vb = np.broadcast_to(v, (n, nv))
    lift = batch.a_lift(vb)
    a_tr = batch.traction_accel(vb, valid, lift=lift)
    vv = np.tile(v, (n, ng))
    gg = np.broadcast_to(np.repeat(np.arange(ng), nv), (n, ng * nv))
    ch = batch.state(vv, gg, np.zeros(vv.shape, dtype=bool), np.tile(valid, (1, ng)),
                     a_traction=np.tile(a_tr, (1, ng)), full=False, tiles=ng, lift_nodes=lift)
    # the drive cut: (m + m_wf + m_wr + r1)·a = −R0 − D, capped at the front-lift acceleration (closed form)
    a_shift = batch._linear_root(0.0, batch.m_wf + batch.m_wr, lift, batch.k_drag * vb * vb,
                                 batch._rolling_coefs(vb))
    ax, force = ch["ax"].reshape(n, ng, nv), ch["M"].reshape(n, ng, nv)
    out = []
    for k in range(n):
        gk, nk = int(batch.n_gears[k]), int(nv_k[k])
        table = np.concatenate([a_shift[k, None, :nk], ax[k, :gk, :nk]])
        out.append((table, table_shift_speeds(v[:nk], force[k, :gk, :nk])))
    return out, ch


def prepare_batch(cars, dv=DV, distance=75.3):
    """Straight-line models, a(v, gear) tables and upshift speeds of many cars at once.

    Returns (lons, batches, preps): ``lons[k]`` the :class:`Longitudinal` of car k, ``batches`` a list of
    (:class:`DriveBatch`, member indices, node channels) and ``preps[k]`` = (table, v_up) as :func:`build_table` gives them.
    Grip tables are built together (each tire model evaluated once on the stacked load grids), the tables per
    batch signature with the parameters stacked on a leading variant axis.
    """
    from lapsim.vehicle.powertrain import DriveBatch, batch_signature, longitudinal_many

    lons = longitudinal_many(cars)
    groups: dict = {}
    for k, lon in enumerate(lons):
        groups.setdefault(batch_signature(lon), []).append(k)
    preps = [None] * len(cars)
    batches = []
    for members in groups.values():
        batch = DriveBatch([lons[k] for k in members])
        tabs, channels = _group_tables(batch, dv, distance)
        batches.append((batch, members, channels))
        for k, prep in zip(members, tabs):
            preps[k] = prep
    return lons, batches, preps


def solve_batch(cars, track, options=None):
    """Solve the acceleration event for several cars at once (one integration, per-variant events).

    A variant's result does not depend on the other cars of the batch: tables, step cuts, event location and
    the trace solve are per variant (and for one car this is :func:`solve`)."""
    options = dict(options or {})
    dt, dv = _options(options)
    length, staging = _track_params(track)
    cars = list(cars)
    for car in cars:  # (a batch that raises is solved car by car: only the linear-tire cars fail)
        car.require_finite_grip("the acceleration's traction limit")
    lons, batches, preps = prepare_batch(cars, dv, staging + length)
    n = len(cars)
    gmax = max(p[0].shape[0] - 1 for p in preps)
    nv_k = np.array([p[0].shape[1] for p in preps])
    nv = int(nv_k.max())
    tables = np.empty((n, 1 + gmax, nv))
    v_up = np.full((n, gmax), np.inf)
    for k, (tab, vu) in enumerate(preps):
        g = tab.shape[0]
        # pad: extra gears never engaged; extra speeds extend the last value (never read: nv per variant)
        tables[k, :g, :tab.shape[1]] = tab
        tables[k, :g, tab.shape[1]:] = tab[:, -1:]
        tables[k, g:] = tables[k, g - 1]
        v_up[k, :len(vu)] = vu
    shift_time = np.array([lon.pt.shift_time for lon in lons])
    single = n == 1 and not options.get("batched")
    sim = _simulate_jit(preps, shift_time, staging, length, dt, dv, single)
    if sim is not None:  # the compiled integrator: each variant's run as simulate_one's, to rounding
        pass
    elif single:
        sim = simulate_one(tables[0], dv, v_up[0], shift_time[0], staging, length, dt)
    else:
        sim = simulate(tables, dv, v_up, shift_time, staging, length, dt, nv=nv_k)
    return _results(cars, lons, batches, preps, sim, track, length, staging, dt, dv)


def _simulate_jit(preps, shift_time, staging, length, dt, dv, single, v_mark=V_100, t_max=T_MAX):
    """The runs of the variants by :func:`lapsim.events.acceleration_jit.run` (one call per variant), as
    :func:`simulate`'s dict with the step history per variant (``hist_each``); None when
    :func:`lapsim.jit.enabled` is false."""
    from lapsim import jit

    if not jit.enabled():
        return None
    from lapsim.events import acceleration_jit as kern

    n = len(preps)
    out = {"t_line": np.empty(n), "t_finish": np.empty(n), "v_finish": np.empty(n), "t_mark": np.empty(n),
           "shifts": [], "events": [], "hist_each": [], "steps": 0}
    bad = []
    for k, (table, vu) in enumerate(preps):
        ok, t_line, t_fin, v_fin, t_mark, steps, hist, ev, sh = kern.run(
            np.ascontiguousarray(table, dtype=float), float(dv), np.ascontiguousarray(vu, dtype=float),
            float(shift_time[k]), float(staging), float(length), float(dt), float(v_mark), float(t_max))
        if not ok:
            bad.append(k)
            continue
        out["t_line"][k], out["t_finish"][k], out["v_finish"][k], out["t_mark"][k] = t_line, t_fin, v_fin, t_mark
        out["steps"] = max(out["steps"], steps)
        out["shifts"].append([(float(a), float(b), int(c)) for a, b, c in sh])
        out["events"].append([(float(a), float(b), float(c), int(d), bool(e)) for a, b, c, d, e in ev])
        out["hist_each"].append((hist[:, 0], hist[:, 1], hist[:, 2], hist[:, 3].astype(np.int64), hist[:, 4] != 0.0))
    if bad:
        if single:
            raise SolverError(f"acceleration: did not reach the finish within {t_max:g} s (top speed too low or "
                              "no drive force)")
        raise SolverError(f"acceleration: variant(s) {bad} did not reach the finish within {t_max:g} s (top speed "
                          "too low or no drive force)")
    return out


def solve(car, track, options):
    """Acceleration event of one car (see the module docstring)."""
    car.require_finite_grip("the acceleration's traction limit")
    return solve_batch([car], track, options)[0]


def _fraction_positive(m0, m1):
    """Share of a step on which a linearly interpolated margin is > 0 (2-d arrays: compiled when the kernels
    are enabled, the same values; ~60 µs of numpy for a run's 3 × 400 margins)."""
    from lapsim import jit

    if jit.enabled() and np.ndim(m0) == 2:
        from lapsim.events import acceleration_jit

        return acceleration_jit.fraction_positive(np.asarray(m0, dtype=float), np.asarray(m1, dtype=float))
    both = (m0 > 0) & (m1 > 0)
    cross = (m0 > 0) != (m1 > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        th = np.where(cross, m0 / np.where(m0 != m1, m0 - m1, 1.0), 0.0)
    return np.where(both, 1.0, np.where(cross, np.where(m0 > 0, th, 1.0 - th), 0.0))


def _trace_rows(sim, k):
    """(t, x, v, gear, shifting) arrays of variant k: the steps before the finish and the exact events, in time
    order (stable: the two rows of a shift boundary keep their order), exact repeats dropped."""
    if "hist_each" in sim:  # the compiled integrator's per-variant history
        ht, hx, hv, hg, hs = sim["hist_each"][k]
    else:
        ht, hx, hv, hg, hs = (c[:, k] for c in sim["hist"])
    t_fin = float(sim["t_finish"][k])
    keep = ht < t_fin - 1e-12
    ev = sim["events"][k]
    t = np.concatenate([ht[keep], [r[0] for r in ev]])
    x = np.concatenate([hx[keep], [r[1] for r in ev]])
    v = np.concatenate([hv[keep], [r[2] for r in ev]])
    g = np.concatenate([hg[keep], np.array([r[3] for r in ev], dtype=np.int64)]).astype(np.int64)
    s = np.concatenate([hs[keep], np.array([r[4] for r in ev], dtype=bool)]).astype(bool)
    order = np.argsort(t, kind="stable")
    t, x, v, g, s = t[order], x[order], v[order], g[order], s[order]
    keep = np.ones(len(t), dtype=bool)
    keep[1:] = (t[1:] - t[:-1] > 1e-12) | (s[1:] != s[:-1]) | (g[1:] != g[:-1])
    return t[keep], x[keep], np.maximum(v[keep], 0.0), g[keep], s[keep]


def _slip_check(rows, st, conv, v_up, dv):
    """The slip fixed point's unconverged elements of one run (LongState.converged, docs/physics-longitudinal.md
    §1): raise :class:`SolverError` if the run reads one — a trace point, a table node of a gear in the speed
    range driven in it (one node of margin for the Runge-Kutta stages), or a node the upshift speeds were
    found from (gears g and g+1 up to v_up[g]) — else return a note on the unread ones (or None).

    ``conv``: (G, nv) converged flags of the table nodes (row g = 0-based gear g), ``v_up`` (G,)."""
    _t, _x, v, gear, shifting = rows
    bad_trace = ~np.asarray(st.converged, dtype=bool)
    if bad_trace.any():
        i = np.flatnonzero(bad_trace)
        raise SolverError(f"acceleration: the driven-wheel slip did not converge at {len(i)} trace point(s) "
                          f"(first: gear {int(gear[i[0]]) + 1}, v = {float(v[i[0]]):.3f} m/s)")
    ng, nv = conv.shape
    bad = ~conv
    if not bad.any():
        return None
    read = np.zeros(conv.shape, dtype=bool)
    for g in range(ng):
        m = (gear == g) & ~shifting
        if m.any():
            i0 = int(np.floor(v[m].min() / dv))
            i1 = int(np.floor(v[m].max() / dv)) + 2
            read[g, max(i0, 0):min(i1, nv - 1) + 1] = True
        if g < ng - 1:  # the upshift speed of gear g compared gears g and g+1 up to it
            top = nv - 1 if not np.isfinite(v_up[g]) else min(int(np.floor(v_up[g] / dv)) + 1, nv - 1)
            read[g:g + 2, :top + 1] = True
    hit = bad & read
    if hit.any():
        g, i = (int(x[0]) for x in np.nonzero(hit))
        raise SolverError(f"acceleration: the driven-wheel slip did not converge at {int(hit.sum())} a(v, gear) "
                          f"table node(s) the run reads (first: gear {g + 1}, v = {i * dv:.3f} m/s)")
    g, i = (int(x[0]) for x in np.nonzero(bad))
    return (f"the driven-wheel slip did not converge at {int(bad.sum())} a(v, gear) table node(s) the run never "
            f"reads (first: gear {g + 1}, v = {i * dv:.3f} m/s); the result does not depend on them")


def _results(cars, lons, batches, preps, sim, track, length, staging, dt, dv):
    from lapsim.vehicle.powertrain import LongState

    rows = [_trace_rows(sim, k) for k in range(len(cars))]
    states = [None] * len(cars)
    slip_notes = [None] * len(cars)
    for batch, members, ch in batches:  # the trace channels: the quasi-steady state at the trace points
        kk = np.array([len(rows[k][0]) for k in members])
        K = int(kk.max())
        v = np.zeros((len(members), K))
        g = np.zeros((len(members), K), dtype=np.int64)
        s = np.zeros((len(members), K), dtype=bool)
        for i, k in enumerate(members):
            _, _, v[i, :kk[i]], g[i, :kk[i]], s[i, :kk[i]] = rows[k]
        st = batch.state(v, g, s, np.arange(K) < kk[:, None])
        ng = batch.g_max
        conv = ch["converged"].reshape(len(members), ng, -1)
        for i, k in enumerate(members):
            states[k] = LongState(**{f: getattr(st, f)[i, :kk[i]] for f in LongState.__dataclass_fields__})
            table, v_up = preps[k]
            gk, nk = table.shape[0] - 1, table.shape[1]
            slip_notes[k] = _slip_check(rows[k], states[k], conv[i, :gk, :nk], v_up, dv)
    return [_result(car, lon, sim, k, rows[k], states[k], preps[k][0], track, length, staging, dt, slip_notes[k])
            for k, (car, lon) in enumerate(zip(cars, lons))]


def _result(car, lon, sim, k, rows, st, table, track, length, staging, dt, slip_note=None):
    t, x, v, gear, shifting = rows
    t_fin = float(sim["t_finish"][k])

    # time per limiting regime from margins interpolated along each step
    h = np.diff(t)
    big = 1e6  # stands in for an absent (infinite) limit so margins stay finite
    a_mo, a_tr, a_li = (np.minimum(a, big) for a in (st.a_motor, st.a_traction, st.a_lift))
    m_tr = a_mo - a_tr                                   # > 0: tires limit
    m_wh = np.minimum(a_mo, a_tr) - a_li + 1e-9          # ≥ 0: front lift limits (the roots are capped at it)
    m_pw = np.minimum(st.torque_force, big) - np.minimum(st.power_force, big)  # > 0: power limits
    drive = ~(shifting[:-1] & shifting[1:])  # a step with the drive cut has both ends shifting
    sh = ~drive
    m = np.stack((m_wh, m_tr, m_pw))
    fp_wh, fp_tr, fp_pw = _fraction_positive(m[:, :-1], m[:, 1:])  # elementwise: the three margins in one call
    f_wh = fp_wh * drive
    f_tr = fp_tr * drive * (1 - f_wh)
    f_mo = drive * (1 - f_wh) - f_tr
    f_pw = fp_pw * f_mo
    f_tq = f_mo - f_pw
    # from the start of motion to the finish
    trac_s, torq_s, pow_s, wh_s, sh_s = (float(np.sum(h * f)) for f in (f_tr, f_tq, f_pw, f_wh, sh))

    t_line = float(sim["t_line"][k])
    t_mark = sim["t_mark"][k]
    v_trap = float(sim["v_finish"][k])
    shifts = sim["shifts"][k]
    summary = {
        "time_s": t_fin - t_line,
        "trap_speed_mps": v_trap,
        "trap_speed_kph": v_trap * 3.6,
        "time_from_rest_s": t_fin,
        "time_to_line_s": t_line,
        "shifts": len(shifts),
        "gear_final": int(gear[-1]) + 1,
        "ax_peak_g": float(np.max(st.ax) / G),
        "ax_launch_g": float(table[1, 0] / G),  # first gear at rest (the table's first node)
        "traction_limited_s": trac_s,
        "torque_limited_s": torq_s,
        "power_limited_s": pow_s,
        "wheelie_limited_s": wh_s,
        "shifting_s": sh_s,
        "power_peak_W": float(np.max(st.power)),
        "length_m": length,
        "staging_m": staging,
        "dt_s": dt,
    }
    if np.isfinite(t_mark):  # absent when the car does not reach 100 km/h before the finish
        summary["time_0_100_s"] = float(t_mark)

    def trace():
        import pandas as pd

        from lapsim.constants import CORNERS
        from lapsim.vehicle.powertrain import MODE_NAMES

        fz = st.fz
        return pd.DataFrame({
            "t_s": t, "s_m": x - staging, "x_m": x, "v_mps": v, "ax_mps2": st.ax, "ax_g": st.ax / G,
            "gear": gear + 1, "shifting": shifting, "mode": np.array(MODE_NAMES, dtype=object)[st.mode],
            "rpm": st.rpm, "kappa": st.kappa, "drive_force_N": st.drive_force,
            "traction_limit_N": st.traction_limit, "powertrain_force_N": st.motor_force, "drag_N": st.drag,
            "rolling_resistance_N": st.rolling, **{f"fz_{c}_N": fz[:, i] for i, c in enumerate(CORNERS)},
            "power_W": st.power,
        })

    notes = [] if slip_note is None else [slip_note]
    if wh_s > 0:
        notes.append(f"front wheels unloaded (wheelie-limited) for {wh_s:.3f} s: the drive force was held at "
                     "the value that keeps the front load at 0")
    for tire in getattr(lon, "tire_models", None) or car.tires():
        notes.extend(tire.warnings())
    meta = track.as_metadata() if hasattr(track, "as_metadata") else {"length_m": length, "staging_m": staging}
    return Result(event="acceleration", car=car, summary=summary, trace=trace, track=meta, notes=notes)
