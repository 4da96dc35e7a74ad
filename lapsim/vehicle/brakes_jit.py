"""Compiled roots of the straight-line braking limit (:class:`lapsim.vehicle.brakes.BrakeModel`).

The limits of ``docs/physics-longitudinal.md`` (brakes): with B(d) = (m + m_wf + m_wr)·d − D − R(d) the brake force
needed for the deceleration d (quasi-steady loads of −d),

    front      β·B − P_f(d) − m_wf·d = 0        rear       (1 − β)·B − P_r(d) − m_wr·d = 0
    hydraulic  B − B_max = 0                    both       B − P_f − P_r − (m_wf + m_wr)·d = 0 (ideal balance)

each solved by :func:`lapsim.numerics.secant_root_below_cap` from the cap (the rear-lift deceleration), all speeds
stopping together when every step is below tol·(1 + |d|).  The arithmetic and the stopping rule are numpy's, so
the two agree to rounding.  The car is its straight-line model as packed by
:func:`lapsim.vehicle.powertrain_jit.pack_lon`.  Only imported when :func:`lapsim.jit.enabled`.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.jit import njit
from lapsim.vehicle.powertrain_jit import CAP_DEFAULT, F_KDRAG, NE, T_BRAKE, _axle_range, _keep, _loads, _rolling

FRONT, REAR, HYDRAULIC, BOTH = 0, 1, 2, 3


@njit(inline="always")
def _resid(F, I, TB, el, kind, v, d, beta, m_tot, m_wf, m_wr, b_max, fz, p):
    """The residual of limit ``kind`` at deceleration d (BrakeModel.state's front/rear/hydraulic, ideal's both)."""
    _loads(F, 0, v, -d, False, el, 0, fz)
    rolling = _rolling(F, 0, fz)
    drag = (F[0, F_KDRAG] * v) * v
    b = ((m_tot * d) - drag) - rolling
    # the braking capacities p_left + p_right of the axles the limit uses (none for the hydraulic one)
    j0 = 1 if kind == REAR else 0
    j1 = 0 if kind == FRONT else (-1 if kind == HYDRAULIC else 1)
    s0, s1 = _axle_range(F, I, 0, TB, T_BRAKE, False, el, 0, fz, j0, j1, 1)
    if kind == HYDRAULIC:
        r = b - b_max
    elif kind == FRONT:
        r = ((beta * b) - s0) - m_wf * d
    elif kind == REAR:
        r = (((1.0 - beta) * b) - s1) - m_wr * d
    else:
        r = ((b - s0) - s1) - (m_wf + m_wr) * d
    _keep(F, I, TB, el, fz, p)
    return r


@njit
def root(F, I, TB, kind, v, cap_in, beta, m_tot, m_wf, m_wr, b_max, iters, tol, out):
    """secant_root_below_cap of limit ``kind`` at speeds v (cap: the rear-lift deceleration, 100 g where
    infinite; slope m_tot), all speeds together, into out."""
    E = v.shape[0]
    el = np.zeros((1, NE))
    fz = np.empty(4)
    p = np.empty(4)
    a0 = np.empty(E)
    a1 = np.empty(E)
    g0 = np.empty(E)
    g1 = np.empty(E)
    below = np.empty(E, dtype=np.bool_)
    for e in range(E):
        cap = cap_in[e] if math.isfinite(cap_in[e]) else CAP_DEFAULT
        a0[e] = cap
        g0[e] = _resid(F, I, TB, el, kind, v[e], cap, beta, m_tot, m_wf, m_wr, b_max, fz, p)
        below[e] = g0[e] > 0.0
        a1[e] = cap - (g0[e] if below[e] else 0.0) / m_tot
        g1[e] = _resid(F, I, TB, el, kind, v[e], a1[e], beta, m_tot, m_wf, m_wr, b_max, fz, p)
    for _ in range(iters):
        more = False
        for e in range(E):
            den = g1[e] - g0[e]
            ok = below[e] and (abs(den) > 0.0)
            a2 = a1[e] - g1[e] * (a1[e] - a0[e]) / den if ok else a1[e]
            step = abs(a2 - a1[e])
            a0[e] = a1[e]
            g0[e] = g1[e]
            a1[e] = a2
            if step > tol * (1.0 + abs(a2)):
                more = True
        if not more:
            break
        for e in range(E):
            g1[e] = _resid(F, I, TB, el, kind, v[e], a1[e], beta, m_tot, m_wf, m_wr, b_max, fz, p)
    for e in range(E):
        if below[e]:
            out[e] = a1[e]
        else:
            out[e] = cap_in[e] if math.isfinite(cap_in[e]) else CAP_DEFAULT
