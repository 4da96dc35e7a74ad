"""Compiled kernels of the point-mass combined envelope (:class:`lapsim.solvers.ggv.CombinedEnvelope`).

* :func:`ay_pm` -- the point-mass steady lateral limit ay_pm(v): the Illinois root (``ggv._illinois``) of the
  steady margin min(P_drive − R − D, m·g·(1 − max ρ)) at ax = 0 (:meth:`CombinedEnvelope._steady_margin`);
* :func:`decel` -- the braking limit on the combined loads (:meth:`CombinedEnvelope._decel`): the front, rear and
  hydraulic limits β·B ≤ P_f + m_wf·d, (1 − β)·B ≤ P_r + m_wr·d, B ≤ B_max with B = (m + m_wf + m_wr)·d − D − R(d),
  each tire's braking capacity reduced by the friction ellipse P_x·sqrt(1 − ρ²), by the secant from the cap with
  every element stopping on its own, the stalled ones finished by the Illinois root (all of them together).

Equations: ``docs/physics-lap.md``.  The per-element arithmetic and every stopping rule are numpy's, so the two
agree to rounding.  The car is the envelope's straight-line model as packed by
:func:`lapsim.vehicle.powertrain_jit.pack_lon` (with the combined model's lateral table).  Only imported when
:func:`lapsim.jit.enabled`.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.constants import G
from lapsim.jit import njit
from lapsim.vehicle.powertrain_jit import (CAP_DEFAULT, E_FZAY, E_NEED0, E_NEED1, F_C0, F_CAX, F_CAY, F_CV2,
                                           F_KDRAG, F_M, F_SHARE, F_SPLIT, I_DRIVE, NE, T_BRAKE, _axle_caps,
                                           _axle_pair, _keep, _lat_axles, _loads, _mn, _mx, _rolling)


@njit(inline="always")
def _set_ay(F, k, ay, el, e):
    """The combined model's ``ay`` setter for row e of el: lateral force per axle (m·|ay|)·share and lateral load
    transfer c_ay·ay."""
    m = F[k, F_M]
    a = abs(ay)
    el[e, E_NEED0] = (m * a) * F[k, F_SHARE]
    el[e, E_NEED1] = (m * a) * F[k, F_SHARE + 1]
    for i in range(4):
        el[e, E_FZAY + i] = F[k, F_CAY + i] * ay
    _keep(F, el)


@njit(inline="always")
def _steady_margin(F, I, k, TB, v, ay, el, fz, p):
    """CombinedEnvelope._steady_margin at (v, ay): the drive margin P_drive − R − D at ax = 0 or the lateral margin
    m·g·(1 − min(max ρ, 10)) of the worst axle, whichever is smaller (> 0: the car holds speed v at ay)."""
    _set_ay(F, k, ay, el, 0)
    _loads(F, k, v, 0.0, True, el, 0, fz)
    lat_f, lat_r = _lat_axles(F, I, k, TB, fz)
    rho = 0.0
    for j in range(2):
        s = lat_f if j == 0 else lat_r
        need = el[0, E_NEED0 + j]
        if s > 0:
            r = need / s
        else:
            r = math.inf if need > 0 else 0.0
        rho = r if j == 0 else _mx(rho, r)
    drag = (F[k, F_KDRAG] * v) * v
    need_d = _rolling(F, k, fz) + drag
    cf, cr = _axle_caps(F, I, k, TB, True, el, 0, fz, p)
    drive = I[k, I_DRIVE]
    if drive == 0:
        cap = cr
    elif drive == 1:
        cap = cf
    else:
        s = F[k, F_SPLIT]
        if s != s:
            cap = cf + cr
        elif s <= 0.0:
            cap = cr
        elif s >= 1.0:
            cap = cf
        else:
            cap = _mn(cf / s, cr / (1.0 - s))
    out = _mn(cap - need_d, (F[k, F_M] * G) * (1.0 - _mn(rho, 10.0)))
    _keep(F, I, TB, el, fz, p)
    return out


@njit
def ay_pm(F, I, TB, v, lo, hi, ftol, out):
    """CombinedEnvelope.ay_pm: ggv._illinois of the steady margin on [lo, hi] at each speed (xtol 1e-12,
    ``ftol``, 60 iterations, all speeds stopping together), into out."""
    k = 0
    E = v.shape[0]
    el = np.zeros((1, NE))
    fz = np.empty(4)
    p = np.empty(4)
    lo = lo.copy()
    hi = hi.copy()
    f_lo = np.empty(E)
    f_hi = np.empty(E)
    for e in range(E):
        f_lo[e] = _mx(_steady_margin(F, I, k, TB, v[e], lo[e], el, fz, p), 0.0)
        f_hi[e] = _steady_margin(F, I, k, TB, v[e], hi[e], el, fz, p)
    xtol = 1e-12
    side = np.zeros(E)
    found = np.zeros(E, dtype=np.bool_)
    root = lo.copy()
    for _ in range(60):
        done = True
        for e in range(E):
            if found[e]:  # its root is kept, and it is done: not evaluated again (the same numbers)
                continue
            den = f_lo[e] - f_hi[e]
            x = lo[e] + f_lo[e] * (hi[e] - lo[e]) / den if den > 0 else 0.5 * (lo[e] + hi[e])
            x = _mn(_mx(x, lo[e]), hi[e])
            fx = _steady_margin(F, I, k, TB, v[e], x, el, fz, p)
            if (not found[e]) and abs(fx) <= ftol:
                root[e] = x
                found[e] = True
            if fx >= 0.0:
                lo[e] = x
                f_lo[e] = fx
                if side[e] > 0:
                    f_hi[e] = 0.5 * f_hi[e]
                side[e] = 1.0
            else:
                hi[e] = x
                f_hi[e] = fx
                if side[e] < 0:
                    f_lo[e] = 0.5 * f_lo[e]
                side[e] = -1.0
            if not (found[e] or (hi[e] - lo[e] <= xtol * (1.0 + abs(hi[e])))):
                done = False
        if done:
            break
    for e in range(E):
        out[e] = root[e] if found[e] else lo[e]


@njit(inline="always")
def _resid(F, I, k, TB, comb, el, q, vq, dragq, kind, cf, cw, m_tot, b_max, d, fz, p):
    """CombinedEnvelope._decel's residual of limit ``kind`` (0 front, 1 rear, 2 hydraulic) at deceleration d:
    cf·B − cap − cw·d, B = m_tot·d − D − R(d) (> 0: d is beyond the limit)."""
    _loads(F, k, vq, -d, comb, el, q, fz)
    rolling = _rolling(F, k, fz)
    b = ((m_tot * d) - dragq) - rolling
    if kind == 2:
        cap = b_max
    else:  # the braking capacity p_left + p_right of axle ``kind`` (the other axle's lookups left out)
        pa, pb = _axle_pair(F, I, k, TB, T_BRAKE, comb, el, q, fz, kind)
        cap = pa + pb
    r = ((cf * b) - cap) - (cw * d)
    _keep(F, I, TB, el, fz, p)
    return r


@njit(inline="always")
def _d_lift(F, k, v):
    """BrakeModel.d_lift: the deceleration at which the first rear wheel unloads (inf if none can)."""
    out = math.inf
    for i in range(2, 4):
        base = F[k, F_C0 + i] + F[k, F_CV2 + i] * (v * v)
        cax = F[k, F_CAX + i]
        lim = base / _mx(cax, 1e-300) if cax > 0 else math.inf
        out = lim if i == 2 else _mn(out, lim)
    _keep(F)
    return out


@njit
def decel(F, I, TB, v, ay, comb, kinds, beta, m_tot, m_wf, m_wr, b_max, tol, secant_iter, out):
    """CombinedEnvelope._decel at speeds v and point-mass ay (``comb``: some ay ≠ 0): the smallest of the limits
    ``kinds`` and the rear lift, into out (≥ 0 not enforced: the caller takes max(d, 0))."""
    k = 0
    n = v.shape[0]
    nk = kinds.shape[0]
    Q = nk * n
    el = np.zeros((Q, NE))
    vq = np.empty(Q)
    dragq = np.empty(Q)
    kq = np.empty(Q, dtype=np.int64)
    cfq = np.empty(Q)
    cwq = np.empty(Q)
    capq = np.empty(Q)
    lift = np.empty(n)
    for e in range(n):
        lift[e] = _d_lift(F, k, v[e])
    for j in range(nk):
        kd = kinds[j]
        for e in range(n):
            q = j * n + e
            ve = v[e]
            vq[q] = ve
            if comb:
                _set_ay(F, k, ay[e], el, q)
            dragq[q] = (F[k, F_KDRAG] * ve) * ve
            kq[q] = kd
            cfq[q] = beta if kd == 0 else (1.0 - beta if kd == 1 else 1.0)
            cwq[q] = m_wf if kd == 0 else (m_wr if kd == 1 else 0.0)
            capq[q] = lift[e] if math.isfinite(lift[e]) else CAP_DEFAULT
    fz = np.empty(4)
    p = np.empty(4)
    res = capq.copy()
    st_q = np.empty(Q, dtype=np.int64)
    st_lo = np.empty(Q)
    st_hi = np.empty(Q)
    ns = 0
    for q in range(Q):
        a0 = capq[q]
        g0 = _resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max, a0, fz, p)
        if not (g0 > 0.0):
            continue
        lo = 0.0
        hi = a0
        a1 = a0 - g0 / m_tot
        g1 = _resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max, a1, fz, p)
        stalled = True
        for _ in range(secant_iter):
            if g1 > 0.0:
                hi = _mn(hi, a1)
            else:
                lo = _mx(lo, a1)
            den = g1 - g0
            a2 = a1 - g1 * (a1 - a0) / den if abs(den) > 0.0 else a1
            moving = abs(a2 - a1) > tol * (1.0 + abs(a2))
            res[q] = a2
            if not moving:
                stalled = False
                break
            a0 = a1
            g0 = g1
            a1 = a2
            g1 = _resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max, a1, fz, p)
        if stalled:
            st_q[ns] = q
            st_lo[ns] = lo
            st_hi[ns] = hi
            ns += 1
    if ns:  # the stalled ones: ggv._illinois of −resid on [min(lo, hi), hi], all together
        ftol = 1e-9 * m_tot
        lo = np.empty(ns)
        hi = np.empty(ns)
        f_lo = np.empty(ns)
        f_hi = np.empty(ns)
        for s in range(ns):
            q = st_q[s]
            hi[s] = st_hi[s]
            lo[s] = _mn(st_lo[s], st_hi[s])
            f_lo[s] = _mx(-_resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max,
                                  lo[s], fz, p), 0.0)
            f_hi[s] = -_resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max,
                              hi[s], fz, p)
        side = np.zeros(ns)
        found = np.zeros(ns, dtype=np.bool_)
        root = lo.copy()
        for _ in range(60):
            done = True
            for s in range(ns):
                if found[s]:  # its root is kept, and it is done: not evaluated again (the same numbers)
                    continue
                q = st_q[s]
                den = f_lo[s] - f_hi[s]
                x = lo[s] + f_lo[s] * (hi[s] - lo[s]) / den if den > 0 else 0.5 * (lo[s] + hi[s])
                x = _mn(_mx(x, lo[s]), hi[s])
                fx = -_resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max, x,
                             fz, p)
                if (not found[s]) and abs(fx) <= ftol:
                    root[s] = x
                    found[s] = True
                if fx >= 0.0:
                    lo[s] = x
                    f_lo[s] = fx
                    if side[s] > 0:
                        f_hi[s] = 0.5 * f_hi[s]
                    side[s] = 1.0
                else:
                    hi[s] = x
                    f_hi[s] = fx
                    if side[s] < 0:
                        f_lo[s] = 0.5 * f_lo[s]
                    side[s] = -1.0
                if not (found[s] or (hi[s] - lo[s] <= tol * (1.0 + abs(hi[s])))):
                    done = False
            if done:
                break
        for s in range(ns):
            res[st_q[s]] = root[s] if found[s] else lo[s]
    for e in range(n):
        d = res[e]
        for j in range(1, nk):
            d = _mn(d, res[j * n + e])
        out[e] = _mn(d, lift[e])
