# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True, infer_types=True
"""Compiled roots of the straight-line braking limit (:class:`lapsim.vehicle.brakes.BrakeModel`).

The limits of ``docs/physics-longitudinal.md`` (brakes): with B(d) = (m + m_wf + m_wr)·d − D − R(d) the brake force
needed for the deceleration d (quasi-steady loads of −d),

    front      β·B − P_f(d) − m_wf·d = 0        rear       (1 − β)·B − P_r(d) − m_wr·d = 0
    hydraulic  B − B_max = 0                    both       B − P_f − P_r − (m_wf + m_wr)·d = 0 (ideal balance)

each solved by a secant from the cap (the rear-lift deceleration; the cap where the residual there is ≤ 0, else
a first step residual/m_tot; residuals convex and increasing, so the iterates stay above the smallest root), all
speeds stopping together when every step is below tol·(1 + |d|).  The car is its straight-line model as packed by
:func:`lapsim.vehicle.powertrain_jit.pack_lon`, whose element helpers this module calls at C level
(``powertrain_jit.pxd``).  Cython pure-Python mode: compiled ahead of time; ``LAPSIM_JIT=0`` runs this source as
Python (the same numbers).
"""

from __future__ import annotations

import cython
import numpy as np

from cython.cimports.libc.math import isfinite

if cython.compiled:
    from cython.cimports.lapsim.vehicle.powertrain_jit import CAP_DEFAULT, F_KDRAG, NE, T_BRAKE, loads_caps
else:  # plain Python: Cython's shadow module resolves cython.cimports only for libc
    from lapsim.vehicle.powertrain_jit import CAP_DEFAULT, F_KDRAG, NE, T_BRAKE, loads_caps

# memoryview types of the kernel arguments (C-contiguous unless marked; C = read-only)
CMat = cython.typedef(cython.const[cython.double][:, ::1])
CVec = cython.typedef(cython.const[cython.double][::1])
CIMat = cython.typedef(cython.const[cython.longlong][:, ::1])
Mat = cython.typedef(cython.double[:, ::1])
Vec = cython.typedef(cython.double[::1])
BVec = cython.typedef(cython.uchar[::1])

cython.declare(FRONT=cython.Py_ssize_t, REAR=cython.Py_ssize_t, HYDRAULIC=cython.Py_ssize_t,
               BOTH=cython.Py_ssize_t)
FRONT, REAR, HYDRAULIC, BOTH = 0, 1, 2, 3
globals().update(FRONT=FRONT, REAR=REAR, HYDRAULIC=HYDRAULIC, BOTH=BOTH)  # compiled: C values as attributes


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _resid(F: CMat, I: CIMat, TB: CMat, el: Mat, kind: cython.Py_ssize_t, v: cython.double, d: cython.double,
           beta: cython.double, m_tot: cython.double, m_wf: cython.double, m_wr: cython.double, b_max: cython.double,
           fz: Vec) -> cython.double:
    """The residual (N) of limit ``kind`` at deceleration d (m/s²) and speed v (m/s) (BrakeModel.state's
    front/rear/hydraulic, ideal's both)."""
    # the quasi-steady loads of −d, and the braking capacities p_left + p_right of the axles the limit uses (none
    # for the hydraulic one)
    j0: cython.Py_ssize_t = 1 if kind == REAR else 0
    j1: cython.Py_ssize_t = 0 if kind == FRONT else (-1 if kind == HYDRAULIC else 1)
    rolling, s0, s1 = loads_caps(F, I, 0, TB, T_BRAKE, False, el, 0, v, -d, fz, j0, j1, 1)
    drag = (F[0, F_KDRAG] * v) * v
    b = ((m_tot * d) - drag) - rolling
    r: cython.double
    if kind == HYDRAULIC:
        r = b - b_max
    elif kind == FRONT:
        r = ((beta * b) - s0) - m_wf * d
    elif kind == REAR:
        r = (((1.0 - beta) * b) - s1) - m_wr * d
    else:
        r = ((b - s0) - s1) - (m_wf + m_wr) * d
    return r


def root(F: CMat, I: CIMat, TB: CMat, kind: cython.Py_ssize_t, v: CVec, cap_in: CVec, beta: cython.double,
         m_tot: cython.double, m_wf: cython.double, m_wr: cython.double, b_max: cython.double, iters: cython.Py_ssize_t,
         tol: cython.double, out: Vec):
    """The secant root from the cap (module docstring) of limit ``kind`` at speeds v (E,) (m/s) (cap_in (E,): the rear-lift deceleration,
    m/s², 100 g where infinite; slope m_tot kg; brake balance beta, wheel masses m_wf, m_wr kg, hydraulic limit
    b_max N), all speeds together, into out (E,) (m/s²).  F (1, NFP), I (1, NIP), TB: ``pack_lon``'s rows."""
    E = v.shape[0]
    el: Mat = np.zeros((1, NE))
    fz: Vec = np.empty(4)
    a0: Vec = np.empty(E)
    a1: Vec = np.empty(E)
    g0: Vec = np.empty(E)
    g1: Vec = np.empty(E)
    below: BVec = np.empty(E, dtype=np.uint8)
    e: cython.Py_ssize_t
    cap: cython.double
    a2: cython.double
    more: cython.bint
    ok: cython.bint
    with cython.nogil:
        for e in range(E):
            cap = cap_in[e] if isfinite(cap_in[e]) else CAP_DEFAULT
            a0[e] = cap
            g0[e] = _resid(F, I, TB, el, kind, v[e], cap, beta, m_tot, m_wf, m_wr, b_max, fz)
            below[e] = g0[e] > 0.0
            a1[e] = cap - (g0[e] if below[e] else 0.0) / m_tot
            g1[e] = _resid(F, I, TB, el, kind, v[e], a1[e], beta, m_tot, m_wf, m_wr, b_max, fz)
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
                g1[e] = _resid(F, I, TB, el, kind, v[e], a1[e], beta, m_tot, m_wf, m_wr, b_max, fz)
        for e in range(E):
            if below[e]:
                out[e] = a1[e]
            else:
                out[e] = cap_in[e] if isfinite(cap_in[e]) else CAP_DEFAULT
