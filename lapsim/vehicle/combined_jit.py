# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True, infer_types=True
"""Compiled kernels of the point-mass combined envelope (:class:`lapsim.vehicle.combined.CombinedEnvelope`).

* :func:`ay_pm` -- the point-mass steady lateral limit ay_pm(v): the Illinois root (powertrain_jit.illinois_*) of the
  steady margin min(P_drive − R − D, m·g·(1 − max ρ)) at ax = 0;
* :func:`decel` -- the braking limit on the combined loads (:meth:`CombinedEnvelope._decel`): the front, rear and
  hydraulic limits β·B ≤ P_f + m_wf·d, (1 − β)·B ≤ P_r + m_wr·d, B ≤ B_max with B = (m + m_wf + m_wr)·d − D − R(d),
  each tire's braking capacity reduced by the friction ellipse P_x·sqrt(1 − ρ²), by the secant from the cap with
  every element stopping on its own, the stalled ones finished by the Illinois root (all of them together).

Equations: ``docs/physics-lap.md``.  The car is the envelope's straight-line model as packed by
:func:`lapsim.vehicle.powertrain_jit.pack_lon` (with the combined model's lateral table): F (1, NFP), I (1, NIP)
int64, TB (NTB, 4·n_fz), whose element helpers this module calls at C level (``powertrain_jit.pxd``).  Cython
pure-Python mode: compiled ahead of time; ``LAPSIM_JIT=0`` runs this source as Python (the same numbers).
"""

from __future__ import annotations

import math

import cython
import numpy as np

from lapsim.constants import G

from cython.cimports.libc.math import isfinite

if cython.compiled:
    from cython.cimports.lapsim.vehicle.powertrain_jit import (CAP_DEFAULT, E_FZAY, E_NEED0, E_NEED1, F_CAY,
                                                               F_KDRAG, F_M, F_SHARE, F_SPLIT, I_DRIVE, IL_FOUND,
                                                               NE, NIL, T_BRAKE, combined_caps, illinois_next,
                                                               illinois_record, illinois_result, illinois_start,
                                                               lift_accel, loads_caps, nmax, nmin)
else:  # plain Python: Cython's shadow module resolves cython.cimports only for libc
    from lapsim.vehicle.powertrain_jit import (CAP_DEFAULT, E_FZAY, E_NEED0, E_NEED1, F_CAY, F_KDRAG, F_M, F_SHARE,
                                               F_SPLIT, I_DRIVE, IL_FOUND, NE, NIL, T_BRAKE, combined_caps,
                                               illinois_next, illinois_record, illinois_result, illinois_start,
                                               lift_accel, loads_caps, nmax, nmin)

# memoryview types of the kernel arguments (C-contiguous unless marked; C = read-only)
CMat = cython.typedef(cython.const[cython.double][:, ::1])
CVec = cython.typedef(cython.const[cython.double][::1])
CIMat = cython.typedef(cython.const[cython.longlong][:, ::1])
CIVec = cython.typedef(cython.const[cython.longlong][::1])
Mat = cython.typedef(cython.double[:, ::1])
Vec = cython.typedef(cython.double[::1])
BVec = cython.typedef(cython.uchar[::1])
IVec = cython.typedef(cython.longlong[::1])

cython.declare(INF=cython.double, G_=cython.double)
INF = math.inf
G_ = G


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _set_ay(F: CMat, k: cython.Py_ssize_t, ay: cython.double, el: Mat, e: cython.Py_ssize_t) -> cython.void:
    """The combined model's ``ay`` setter (ay in m/s²) for row e of el (·, NE): lateral force per axle
    (m·|ay|)·share and lateral load transfer c_ay·ay (N)."""
    m = F[k, F_M]
    a = abs(ay)
    el[e, E_NEED0] = (m * a) * F[k, F_SHARE]
    el[e, E_NEED1] = (m * a) * F[k, F_SHARE + 1]
    i: cython.Py_ssize_t
    for i in range(4):
        el[e, E_FZAY + i] = F[k, F_CAY + i] * ay


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _steady_margin(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, v: cython.double, ay: cython.double, el: Mat,
                   fz: Vec) -> cython.double:
    """The point-mass steady margin (N) at (v m/s, ay m/s²): the drive margin P_drive − R − D at ax = 0 or the
    lateral margin m·g·(1 − min(max ρ, 10)) of the worst axle, whichever is smaller (> 0: the car holds speed v
    at ay); el (1, NE), fz (4,): scratch."""
    _set_ay(F, k, ay, el, 0)
    lat_f, lat_r, rolling, cf, cr = combined_caps(F, I, k, TB, el, 0, v, 0.0, fz)
    rho = 0.0
    j: cython.Py_ssize_t
    r: cython.double
    s: cython.double
    for j in range(2):
        s = lat_f if j == 0 else lat_r
        need = el[0, E_NEED0 + j]
        if s > 0:
            r = need / s
        else:
            r = INF if need > 0 else 0.0
        rho = r if j == 0 else nmax(rho, r)
    drag = (F[k, F_KDRAG] * v) * v
    need_d = rolling + drag
    drive: cython.Py_ssize_t = I[k, I_DRIVE]
    cap: cython.double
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
            cap = nmin(cf / s, cr / (1.0 - s))
    return nmin(cap - need_d, (F[k, F_M] * G_) * (1.0 - nmin(rho, 10.0)))


def ay_pm(F: CMat, I: CIMat, TB: CMat, v: CVec, lo_in: CVec, hi_in: CVec, ftol: cython.double, out: Vec):
    """CombinedEnvelope.ay_pm: the Illinois root (illinois_*) of the steady margin on [lo_in, hi_in] (E,) (m/s²) at each speed of
    v (E,) (m/s) (xtol 1e-12, ``ftol`` N, 60 iterations, all speeds stopping together), into out (E,) (m/s²)."""
    k: cython.Py_ssize_t = 0
    E = v.shape[0]
    el: Mat = np.zeros((1, NE))
    fz: Vec = np.empty(4)
    B: Mat = np.empty((NIL, E))  # the Illinois state (powertrain_jit.illinois_start)
    e: cython.Py_ssize_t
    x: cython.double
    done: cython.bint
    with cython.nogil:
        for e in range(E):
            f_lo = nmax(_steady_margin(F, I, k, TB, v[e], lo_in[e], el, fz), 0.0)
            f_hi = _steady_margin(F, I, k, TB, v[e], hi_in[e], el, fz)
            illinois_start(B, e, lo_in[e], hi_in[e], f_lo, f_hi)
        for _ in range(60):
            done = True
            for e in range(E):
                if B[IL_FOUND, e] != 0.0:  # its root is kept, and it is done: not evaluated again
                    continue
                x = illinois_next(B, e)
                if not illinois_record(B, e, x, _steady_margin(F, I, k, TB, v[e], x, el, fz), 1e-12, ftol):
                    done = False
            if done:
                break
        for e in range(E):
            out[e] = illinois_result(B, e)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _resid(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, comb: cython.bint, el: Mat, q: cython.Py_ssize_t,
           vq: cython.double, dragq: cython.double, kind: cython.Py_ssize_t, cf: cython.double, cw: cython.double,
           m_tot: cython.double, b_max: cython.double, d: cython.double, fz: Vec) -> cython.double:
    """CombinedEnvelope._decel's residual (N) of limit ``kind`` (0 front, 1 rear, 2 hydraulic) at deceleration d
    (m/s²): cf·B − cap − cw·d, B = m_tot·d − D − R(d) (> 0: d is beyond the limit); vq m/s, dragq N."""
    # the loads of −d and the braking capacity p_left + p_right of axle ``kind`` (none for the hydraulic limit)
    rolling, c0, c1 = loads_caps(F, I, k, TB, T_BRAKE, comb, el, q, vq, -d, fz, kind, kind if kind < 2 else -1, 1)
    b = ((m_tot * d) - dragq) - rolling
    cap: cython.double
    if kind == 2:
        cap = b_max
    else:
        cap = c0 if kind == 0 else c1
    return ((cf * b) - cap) - (cw * d)


def decel(F: CMat, I: CIMat, TB: CMat, v: CVec, ay: CVec, comb: cython.bint, kinds: CIVec, beta: cython.double,
          m_tot: cython.double, m_wf: cython.double, m_wr: cython.double, b_max: cython.double, tol: cython.double,
          secant_iter: cython.Py_ssize_t, out: Vec):
    """CombinedEnvelope._decel at speeds v (n,) (m/s) and point-mass ay (n,) (m/s²) (``comb``: some ay ≠ 0): the
    smallest of the limits ``kinds`` (int64: 0 front, 1 rear, 2 hydraulic; brake balance beta, masses m_tot,
    m_wf, m_wr kg, hydraulic limit b_max N) and the rear lift, into out (n,) (m/s²; ≥ 0 not enforced: the caller
    takes max(d, 0))."""
    k: cython.Py_ssize_t = 0
    n = v.shape[0]
    nk = kinds.shape[0]
    Q = nk * n
    el: Mat = np.zeros((Q, NE))
    vq: Vec = np.empty(Q)
    dragq: Vec = np.empty(Q)
    kq: IVec = np.empty(Q, dtype=np.int64)
    cfq: Vec = np.empty(Q)
    cwq: Vec = np.empty(Q)
    capq: Vec = np.empty(Q)
    lift: Vec = np.empty(n)
    fz: Vec = np.empty(4)
    res: Vec = np.empty(Q)
    st_q: IVec = np.empty(Q, dtype=np.int64)
    st_lo: Vec = np.empty(Q)
    st_hi: Vec = np.empty(Q)
    B: Mat = np.empty((NIL, Q))  # the Illinois state of the stalled ones (at most Q)
    e: cython.Py_ssize_t
    j: cython.Py_ssize_t
    q: cython.Py_ssize_t
    s: cython.Py_ssize_t
    kd: cython.Py_ssize_t
    ns: cython.Py_ssize_t = 0
    stalled: cython.bint
    moving: cython.bint
    done: cython.bint
    x: cython.double
    a2: cython.double
    with cython.nogil:
        for e in range(n):
            lift[e] = lift_accel(F, k, v[e], True)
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
                capq[q] = lift[e] if isfinite(lift[e]) else CAP_DEFAULT
        for q in range(Q):
            res[q] = capq[q]
        for q in range(Q):
            a0 = capq[q]
            g0 = _resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max, a0, fz)
            if not (g0 > 0.0):
                continue
            lo_q = 0.0
            hi_q = a0
            a1 = a0 - g0 / m_tot
            g1 = _resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max, a1, fz)
            stalled = True
            for _ in range(secant_iter):
                if g1 > 0.0:
                    hi_q = nmin(hi_q, a1)
                else:
                    lo_q = nmax(lo_q, a1)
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
                g1 = _resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max, a1,
                            fz)
            if stalled:
                st_q[ns] = q
                st_lo[ns] = lo_q
                st_hi[ns] = hi_q
                ns += 1
        if ns:  # the stalled ones: the Illinois root of −resid on [min(lo, hi), hi], all together
            ftol = 1e-9 * m_tot
            for s in range(ns):
                q = st_q[s]
                lo_q = nmin(st_lo[s], st_hi[s])
                f_lo = nmax(-_resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max,
                                    lo_q, fz), 0.0)
                f_hi = -_resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max,
                               st_hi[s], fz)
                illinois_start(B, s, lo_q, st_hi[s], f_lo, f_hi)
            for _ in range(60):
                done = True
                for s in range(ns):
                    if B[IL_FOUND, s] != 0.0:  # its root is kept, and it is done: not evaluated again
                        continue
                    q = st_q[s]
                    x = illinois_next(B, s)
                    fx = -_resid(F, I, k, TB, comb, el, q, vq[q], dragq[q], kq[q], cfq[q], cwq[q], m_tot, b_max, x,
                                 fz)
                    if not illinois_record(B, s, x, fx, tol, ftol):
                        done = False
                if done:
                    break
            for s in range(ns):
                res[st_q[s]] = illinois_result(B, s)
        for e in range(n):
            d = res[e]
            for j in range(1, nk):
                d = nmin(d, res[j * n + e])
            out[e] = nmin(d, lift[e])
