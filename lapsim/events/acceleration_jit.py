"""The integrator of the acceleration event (its one implementation; the numpy twins were removed, issue 16).

One standing-start run on the car's a(v, gear) table: classical RK4 with the fixed step ``dt``, the table linear
between its nodes v = k·dv; the step cut at the upshift speed and at the end of a shift (drive cut for
``shift_time``), the start line, the finish and 100 km/h located by cubic Hermite interpolation of the step
(``docs/physics-longitudinal.md`` §3).  Every variant is integrated on its own (no shared step control), so a
sweep row equals its single run.  ``LAPSIM_JIT=0`` runs this source as Python.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.jit import njit
from lapsim.vehicle.powertrain_jit import _keep


@njit
def _hermite(y0, d0, y1, d1, h, th):
    """Cubic Hermite interpolant on a step of length h at fraction th."""
    th2 = th * th
    th3 = th * th * th
    return ((2 * th3 - 3 * th2 + 1) * y0 + (th3 - 2 * th2 + th) * h * d0 + (-2 * th3 + 3 * th2) * y1
            + (th3 - th2) * h * d1)


@njit
def _hermite_root(y0, d0, y1, d1, h, target):
    """θ in [0, 1] where the Hermite interpolant reaches ``target`` (Newton from the
    linear guess, at most 12 steps, stopping at a fixed point)."""
    th = (target - y0) / (y1 - y0) if y1 != y0 else 1.0
    th = 0.0 if 0.0 > th else th
    th = 1.0 if 1.0 < th else th
    for _ in range(12):
        th2 = th * th
        th3 = th * th * th
        f = ((2 * th3 - 3 * th2 + 1) * y0 + (th3 - 2 * th2 + th) * h * d0 + (-2 * th3 + 3 * th2) * y1
             + (th3 - th2) * h * d1) - target
        df = ((6 * th2 - 6 * th) * y0 + (3 * th2 - 4 * th + 1) * h * d0 + (-6 * th2 + 6 * th) * y1
              + (3 * th2 - 2 * th) * h * d1)
        if df == 0.0:
            break
        th_new = th - f / df
        th_new = 0.0 if 0.0 > th_new else th_new
        th_new = 1.0 if 1.0 < th_new else th_new
        if th_new == th:
            break
        th = th_new
    return th


@njit(inline="always")
def _push(buf, n, a, b, c, d, e):
    """Append the row (a, b, c, d, e) at row n of buf (doubled when full); returns buf."""
    if n >= buf.shape[0]:
        new = np.empty((2 * buf.shape[0], buf.shape[1]))
        new[:n] = buf[:n]
        buf = new
    buf[n, 0] = a
    buf[n, 1] = b
    buf[n, 2] = c
    if buf.shape[1] > 3:
        buf[n, 3] = d
        buf[n, 4] = e
    _keep(buf)
    return buf


@njit(inline="always")
def _acc(table, slopes, row, v, inv_dv, i_max):
    xg = v * inv_dv
    i = int(xg)
    if i > i_max:
        i = i_max
    return table[row, i] + slopes[row, i] * (xg - i)


@njit
def run(table, dv, v_up, shift_time, staging, length, dt, v_mark, t_max):
    """One run: (ok, t_line, t_finish, v_finish, t_mark, steps, hist (T, 5), events (E, 5), shifts (S, 3)) with
    rows (t, x, v, gear, shifting) and (t, v, gear); ok False when the finish is not reached within t_max."""
    nrow, nv = table.shape
    slopes = np.empty((nrow, nv))
    for r in range(nrow):
        for i in range(nv - 1):
            slopes[r, i] = table[r, i + 1] - table[r, i]
        slopes[r, nv - 1] = table[r, nv - 1] - table[r, nv - 1]
    i_max = nv - 2
    inv_dv = 1.0 / dv
    n_gears = v_up.shape[0]
    vups = np.empty(n_gears + 1)
    vups[:n_gears] = v_up
    vups[n_gears] = math.inf
    x_finish = staging + length
    t = 0.0
    x = 0.0
    v = 0.0
    g = 0
    sl = 0.0
    pending = False
    t_line = 0.0 if staging <= 0.0 else math.nan
    t_fin = math.nan
    v_fin = math.nan
    t_mark = math.nan
    hist = np.empty((max(64, int(4.0 / dt) + 16), 5))
    nh = 0
    events = np.empty((4, 5))
    ne = 0
    shifts = np.empty((max(n_gears, 1), 3))
    nsh = 0
    hist = _push(hist, nh, t, x, v, g, 0.0)
    nh += 1
    row = 1
    a0 = _acc(table, slopes, row, v, inv_dv, i_max)
    check = True
    steps = 0
    ok = True
    x1 = v1 = a1 = 0.0
    while True:
        steps += 1
        if check:
            while sl <= 0.0 and g < n_gears - 1 and (pending or v >= vups[g]):
                pending = False
                shifts = _push(shifts, nsh, t, v, g, 0.0, 0.0)
                nsh += 1
                if shift_time <= 0.0:
                    g += 1
                    hist = _push(hist, nh, t, x, v, g, 0.0)
                    nh += 1
                else:
                    sl = shift_time
                    hist = _push(hist, nh, t, x, v, g, 1.0)
                    nh += 1
                    break
            pending = False
            row = 0 if sl > 0.0 else g + 1
            a0 = _acc(table, slopes, row, v, inv_dv, i_max)
            check = False
        shifting = sl > 0.0
        h = (sl if sl < dt else dt) if shifting else dt
        vu = vups[g]
        for _attempt in range(2):
            hh = 0.5 * h
            v2 = v + hh * a0
            k2 = _acc(table, slopes, row, v2, inv_dv, i_max)
            v3 = v + hh * k2
            k3 = _acc(table, slopes, row, v3, inv_dv, i_max)
            v4 = v + h * k3
            k4 = _acc(table, slopes, row, v4, inv_dv, i_max)
            h6 = h / 6.0
            x1 = x + h6 * (v + 2.0 * (v2 + v3) + v4)
            v1 = v + h6 * (a0 + 2.0 * (k2 + k3) + k4)
            a1 = _acc(table, slopes, row, v1, inv_dv, i_max)
            if shifting or v1 < vu or pending:
                break
            h = _hermite_root(v, a0, v1, a1, h, vu) * h
            pending = True
            check = True
        sf = 1.0 if shifting else 0.0
        done = x1 >= x_finish
        if t_line != t_line and x1 >= staging:
            th = _hermite_root(x, v, x1, v1, h, staging)
            t_line = t + th * h
            events = _push(events, ne, t_line, _hermite(x, v, x1, v1, h, th), _hermite(v, a0, v1, a1, h, th), g, sf)
            ne += 1
        if done:
            th = _hermite_root(x, v, x1, v1, h, x_finish)
            t_fin = t + th * h
            v_fin = _hermite(v, a0, v1, a1, h, th)
            events = _push(events, ne, t_fin, _hermite(x, v, x1, v1, h, th), v_fin, g, sf)
            ne += 1
        if t_mark != t_mark and v1 >= v_mark:
            th = _hermite_root(v, a0, v1, a1, h, v_mark)
            te = t + th * h
            if not (done and te > t_fin):
                t_mark = te
                events = _push(events, ne, te, _hermite(x, v, x1, v1, h, th), v_mark, g, sf)
                ne += 1
        t += h
        x = x1
        v = v1
        a0 = a1
        hist = _push(hist, nh, t, x, v, g, sf)
        nh += 1
        if shifting:
            sl -= h
            if sl <= 1e-12:
                sl = 0.0
                g += 1
                check = True
                hist = _push(hist, nh, t, x, v, g, 0.0)
                nh += 1
        if done:
            break
        if t > t_max:
            ok = False
            break
    return ok, t_line, t_fin, v_fin, t_mark, steps, hist[:nh].copy(), events[:ne].copy(), shifts[:nsh].copy()


@njit
def fraction_positive(m0, m1):
    """:func:`lapsim.events.acceleration._fraction_positive` elementwise on 2-d arrays (the same operations per
    element: 1 where both ends are > 0, the crossing's share θ = m0 / (m0 − m1) or 1 − θ where one is, else 0)."""
    n0, n1 = m0.shape
    out = np.empty((n0, n1))
    for i in range(n0):
        for j in range(n1):
            a = m0[i, j]
            b = m1[i, j]
            pa = a > 0
            pb = b > 0
            if pa and pb:
                out[i, j] = 1.0
            elif pa != pb:
                th = a / ((a - b) if a != b else 1.0)
                out[i, j] = th if pa else 1.0 - th
            else:
                out[i, j] = 0.0
    return out
