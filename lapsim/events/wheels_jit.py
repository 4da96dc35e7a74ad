# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""Compiled per-node look-up of the per-wheel lap channels' trim table (:class:`lapsim.events.wheels.TrimTable`).

The equations are those of ``docs/physics-lap.md`` ("Per-wheel channels"), the one implementation of them; per
node (speed v, path curvature κ, left +):

* direction d = 1 (κ ≥ 0: left turn or straight) or 0 (right); v clamped to the table's speeds, cell i and
  w = (v − v_i)/h_i;
* longitudinal level a = ax / ax_hi(v) (ax ≥ 0) or ax / ax_lo(v) (ax < 0; ax_hi, ax_lo > 0 linear in v on the
  table's speeds), clamped to the table's levels wlev[0] .. wlev[nw − 1]; cell k of wlev, weight w_a (nw = 1: the
  one level, w_a = 0);
* ay_ref(v, a): per level the cubic Hermite interpolant of the nodes' ay_ref with the slopes m (PCHIP),
  (1 + 2w)(1 − w)²·y_i + w²(3 − 2w)·y_i+1 + h·w(1 − w)·((1 − w)·m_i − w·m_i+1), linear in a between levels;
* level r = v²|κ| / ay_ref(v, a); r > allow: beyond the limit (status 2); else r ← min(r, 1), u = 1 − √(1 − r),
  cell j of the even u grid, weight w_u;
* dyn: trilinear in (w_a, w, w_u) over the cell's eight corners (a corner of weight 0 unused; a used corner
  without a state: status 4, its flat index reported); kin: linear in |κ| on the even grid 0..kin_top
  (|κ| > kin_top: status 3); channel = kin + dyn (6 channels; NaN: status 5).

A Cython pure-Python-mode module (docs/kernels.md): compiled at install into an extension of the same name; under
``LAPSIM_JIT=0`` this source runs as plain Python, with the same numbers.  Flat arrays: ay_ref, ay_slope (2·nw·nv,)
in (direction, level, speed) order; dyn (2·nw·nv·nu·6,) and holes (2·nw·nv·nu,) in (direction, level, speed, u,
channel) order; ax_hi, ax_lo (nv,); kin (2·nk·6,).
"""

import cython
from cython.cimports.libc.math import fabs, isnan, sqrt

ro = cython.typedef(cython.const[cython.double])  #: a read-only float64 element (inputs may be read-only arrays)

#: status codes of :func:`lookup` (literals inside it: a module global is a Python object there)
OK, SKIPPED, OVER, BEYOND, HOLE, NO_KIN = 0, 1, 2, 3, 4, 5


def lookup(v: ro[:], c: ro[:], ax: ro[:], allow: ro[:], speed: ro[:], nu: cython.Py_ssize_t, wlev: ro[:],
           ax_hi: ro[:], ax_lo: ro[:], ay_ref: ro[:], ay_slope: ro[:], dyn: ro[:],
           holes: cython.const[cython.uchar][:], kin_top: cython.double, nk: cython.Py_ssize_t, kin: ro[:],
           out: cython.double[:], status: cython.int[:], hole: cython.longlong[:], level: cython.double[:]) -> None:
    """The channels of n nodes: v (n,) m/s, c (n,) 1/m, ax (n,) m/s², allow (n,) the largest level accepted (≥ 1;
    NaN: the node is skipped, status 1); the table (module docstring); outputs out (n·6,) rad (NaN unless status
    0), status (n,), hole (n,) (the flat index of a missing corner, else −1), level (n,) (r before the clamp; NaN
    if skipped)."""
    n: cython.Py_ssize_t = v.shape[0]
    nv: cython.Py_ssize_t = speed.shape[0]
    nw: cython.Py_ssize_t = wlev.shape[0]
    m: cython.Py_ssize_t
    q: cython.Py_ssize_t
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    k: cython.Py_ssize_t
    kk: cython.Py_ssize_t
    ka: cython.Py_ssize_t
    lo: cython.Py_ssize_t
    hi: cython.Py_ssize_t
    mid: cython.Py_ssize_t
    d: cython.Py_ssize_t
    f: cython.Py_ssize_t
    f0: cython.Py_ssize_t
    fk: cython.Py_ssize_t
    cn: cython.Py_ssize_t
    st: cython.int
    acc = cython.declare(cython.double[6])
    vm: cython.double
    vc: cython.double
    ak: cython.double
    h: cython.double
    w: cython.double
    wa: cython.double
    lim: cython.double
    aa: cython.double
    ref: cython.double
    rk: cython.double
    wl: cython.double
    lev: cython.double
    uu: cython.double
    t: cython.double
    wu: cython.double
    wk: cython.double
    wt: cython.double
    val: cython.double
    nan: cython.double = float("nan")
    for m in range(n):
        for q in range(6):
            out[m * 6 + q] = nan
        hole[m] = -1
        level[m] = nan
        if isnan(allow[m]):
            status[m] = 1
            continue
        vm = v[m]
        ak = fabs(c[m])
        d = 1 if c[m] >= 0.0 else 0
        vc = vm
        if vc < speed[0]:
            vc = speed[0]
        if vc > speed[nv - 1]:
            vc = speed[nv - 1]
        lo = 0
        hi = nv - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if speed[mid] <= vc:
                lo = mid
            else:
                hi = mid
        i = lo
        h = speed[i + 1] - speed[i]
        w = (vc - speed[i]) / h
        # the longitudinal level and its cell
        ka = 0
        wa = 0.0
        if nw > 1:
            aa = ax[m]
            if aa >= 0.0:
                lim = (1.0 - w) * ax_hi[i] + w * ax_hi[i + 1]
            else:
                lim = (1.0 - w) * ax_lo[i] + w * ax_lo[i + 1]
            if lim > 1e-9:
                aa = aa / lim
            elif aa > 0.0:
                aa = wlev[nw - 1]
            elif aa < 0.0:
                aa = wlev[0]
            if aa < wlev[0]:
                aa = wlev[0]
            if aa > wlev[nw - 1]:
                aa = wlev[nw - 1]
            ka = 0
            while ka < nw - 2 and wlev[ka + 1] < aa:
                ka += 1
            wa = (aa - wlev[ka]) / (wlev[ka + 1] - wlev[ka])
        ref = 0.0
        for kk in range(2):
            wl = (1.0 - wa) if kk == 0 else wa
            if not (wl > 0.0):
                continue
            f = (d * nw + ka + kk) * nv + i
            rk = ((1.0 + 2.0 * w) * (1.0 - w) * (1.0 - w) * ay_ref[f] + w * w * (3.0 - 2.0 * w) * ay_ref[f + 1]
                  + h * w * (1.0 - w) * ((1.0 - w) * ay_slope[f] - w * ay_slope[f + 1]))
            ref += wl * rk
        lev = vm * vm * ak / ref
        level[m] = lev
        if lev > allow[m]:
            status[m] = 2
            continue
        if ak > kin_top:
            status[m] = 3
            continue
        if lev > 1.0:
            lev = 1.0
        uu = 1.0 - sqrt(1.0 - lev)
        t = uu * (nu - 1)
        j = cython.cast(cython.Py_ssize_t, t)
        if j > nu - 2:
            j = nu - 2
        wu = t - j
        st = 0
        for q in range(6):
            acc[q] = 0.0
        for kk in range(2):
            wl = (1.0 - wa) if kk == 0 else wa
            if not (wl > 0.0):
                continue
            f0 = ((d * nw + ka + kk) * nv + i) * nu + j
            for cn in range(4):
                if cn == 0:
                    f = f0
                    wt = (1.0 - w) * (1.0 - wu)
                elif cn == 1:
                    f = f0 + nu
                    wt = w * (1.0 - wu)
                elif cn == 2:
                    f = f0 + 1
                    wt = (1.0 - w) * wu
                else:
                    f = f0 + nu + 1
                    wt = w * wu
                if wt > 0.0:
                    if holes[f]:
                        if st == 0:
                            hole[m] = f
                        st = 4
                    else:
                        wt = wt * wl
                        for q in range(6):
                            acc[q] += wt * dyn[f * 6 + q]
        if st != 0:
            status[m] = st
            continue
        t = ak * ((nk - 1) / kin_top) if kin_top > 0.0 else 0.0
        k = cython.cast(cython.Py_ssize_t, t)
        if k > nk - 2:
            k = nk - 2
        wk = t - k
        fk = d * nk + k
        for q in range(6):
            val = (1.0 - wk) * kin[fk * 6 + q] + wk * kin[(fk + 1) * 6 + q] + acc[q]
            if isnan(val):
                st = 5
            out[m * 6 + q] = val
        if st != 0:
            for q in range(6):
                out[m * 6 + q] = nan
        status[m] = st
