"""Compiled kernels of the point-mass QSS solver (:mod:`lapsim.solvers.qss`).

The sequential forward/backward passes, the closed-lap periodic iteration, the cornering-limit root and the
result arrays, as numba kernels.  The equations are those of ``docs/track-file.md`` ("Point-mass QSS solver"):

* envelope look-ups -- :meth:`GGVGrid.scalar_functions` (bilinear in speed and the normalised level
  r = |ay| / ay_max(v): ``lo = a + q (b - a)``, ``hi = c + q (d - c)``, ``lo + w (hi - lo)``) and
  :meth:`ConstantGGV.scalar_functions` (ax = mu_x g sqrt(1 - (ay / (mu g))^2), capped at ``ax_drive``);
* forward pass (eq. 2): u_m = u_i + a(v_i) ds, u_i+1 = min(u_i + 2 a(sqrt(u_m)) ds, u_limit,i+1), with
  a(v) = grip ax_max(v, (u kappa cos(bank) - g sin(bank)) / grip) - g dz/ds;
* backward pass (eq. 3): the same midpoint step with d(v) = g dz/ds - grip ax_min(v, ay / grip), capped by the
  forward pass;
* periodic flying lap: the passes repeated, the backward pass from min(u_0, forward end), until the start speed
  repeats (|dv(0)| <= tol, |u_end - u_0| small);
* cornering limit (eq. 1): the first root of grip ay_max(v) = |v^2 kappa cos(bank) - g sin(bank)|, bracketed on
  the 49 speeds of [0, v_top] and bisected 40 times; ay_max(v) is ``np.interp`` of the grid (numpy's formula,
  ``slope * (x - x_j) + y_j`` with its exact-node and NaN rules);
* result arrays (eq. 4): v = sqrt(u), dt = 2 ds / (v_i + v_i+1) summed in order, ax from (u_i+1 - u_i) / (2 ds),
  the limit codes.

Every floating-point operation is the one of the Python reference in the same order (math.sqrt is IEEE
correctly rounded in both; no fast-math, so no reassociation or fused multiply-add), so the results are bit for
bit those of the Python/numpy path (``tests/solvers/test_qss_jit.py`` checks it).  The one outside dependency is
``np.interp``: it is bit for bit numpy's on builds of numpy that do not contract ``slope * dx + y`` into a fused
multiply-add (x86-64 wheels; an FMA build would differ in the last bit of ay_max).

The envelope is packed once per envelope (:func:`lapsim.solvers.envelope.kernel_envelope`) into one float64 array
(a header of constants, then the grid's tables; a :class:`ConstantGGV` is the header alone).  Only imported when
:func:`lapsim.jit.enabled`.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.jit import njit

#: The envelope is one float64 array (one array argument: numba reference-counts every array handed to a helper,
#: and with several arrays and branches those counts stay inside the hot loop).  Header slots:
KIND, NV, NL, UNIFORM_V, UNIFORM_L, V0, V1, INV_DV, INV_DL, TOP, C_AX, C_INV, C_CAP, C_AY = range(14)
#: then, for a grid: speed (nv), ay_max (nv), diff(ay_max) (nv - 1), levels (nl), ax_max (nv*nl), ax_min (nv*nl),
#: and the slopes of ay_max over speed (nv - 1, np.interp's (y_i+1 - y_i) / (x_i+1 - x_i))
HEADER = 14
GRID, ELLIPSE = 0.0, 1.0


def _all_close(d, step, rtol, atol) -> bool:
    """``np.allclose(d, step, rtol=rtol, atol=atol)`` of a float array and a float: its test |d − step| ≤ atol +
    rtol·|step| directly where everything is finite (np.allclose costs ~70 µs a call), else np.allclose."""
    if math.isfinite(step) and bool(np.isfinite(d).all()):
        return bool((np.abs(d - step) <= atol + rtol * abs(step)).all())
    return bool(np.allclose(d, step, rtol=rtol, atol=atol))


def pack_grid(grid) -> np.ndarray:
    """Kernel envelope of a :class:`GGVGrid` (the same constants :meth:`GGVGrid.scalar_functions` uses)."""
    sp = np.asarray(grid.speed, dtype=np.float64)
    lv = np.asarray(grid.levels, dtype=np.float64)
    nv, nl = sp.size, lv.size
    h = np.zeros(HEADER)
    h[KIND], h[NV], h[NL] = GRID, nv, nl
    dsp = sp[1:] - sp[:-1]  # np.diff's own subtraction (np.diff adds ~5 µs of argument handling a call)
    h[UNIFORM_V] = _all_close(dsp, (sp[-1] - sp[0]) / (nv - 1), 1e-12, 0.0)
    h[UNIFORM_L] = _all_close(lv[1:] - lv[:-1], 1.0 / (nl - 1), 0.0, 1e-12)
    v0, v1 = float(sp[0]), float(sp[-1])
    h[V0], h[V1], h[INV_DV], h[INV_DL], h[TOP] = v0, v1, (nv - 1) / (v1 - v0), float(nl - 1), float(nv - 1)
    aym = np.asarray(grid.ay_max_table, dtype=np.float64)
    daym = aym[1:] - aym[:-1]
    slopes = daym / dsp      # numpy's interp slope, elementwise (same values)
    return np.concatenate((h, sp, aym, daym, lv, np.ravel(grid.ax_max_table), np.ravel(grid.ax_min_table),
                           slopes)).astype(np.float64, copy=False)


def pack_ellipse(ggv) -> np.ndarray:
    """Kernel envelope of a :class:`ConstantGGV` (the constants of its ``scalar_functions``)."""
    h = np.zeros(HEADER)
    h[KIND] = ELLIPSE
    h[C_AX] = ggv._ax
    h[C_INV] = 1.0 / (ggv.mu * ggv.g)
    h[C_CAP] = math.inf if ggv.ax_drive is None else float(ggv.ax_drive)
    h[C_AY] = ggv.mu * ggv.g
    return h


# ----------------------------------------------------------------------------------------------------------
# envelope look-ups
# ----------------------------------------------------------------------------------------------------------
@njit
def _bisect_right(a, x, lo, hi):
    """``bisect.bisect_right(a[lo:hi], x) + lo``."""
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit
def _locate(e, x, xp, n, uniform, x0, inv):
    """``bisect_right(e[xp:xp+n], x) - 1 + xp`` for a non-NaN x >= e[xp] (the last node <= x): on a (nearly)
    uniform grid from the guess (x - x0) * inv, moved until e[j] <= x < e[j+1] holds (so the same index as the
    bisection whatever the rounding of the guess); otherwise by bisection."""
    if not uniform:
        return _bisect_right(e, x, xp, xp + n) - 1
    g = (x - x0) * inv
    j = int(g) if g < n else n - 1
    if j < 0:
        j = 0
    j += xp
    while j > xp and x < e[j]:
        j -= 1
    while j < xp + n - 1 and e[j + 1] <= x:
        j += 1
    return j


@njit(inline="always")
def _grid_ax(v, ay, e, table):
    """:meth:`GGVGrid.scalar_functions`'s look-up in the table starting at ``e[table]``: bilinear in v and
    r = |ay| / ay_max(v), the same operations in the same order."""
    nv, nl = int(e[NV]), int(e[NL])
    sp, aym = HEADER, HEADER + nv
    daym = aym + nv
    lev = daym + nv - 1
    if e[UNIFORM_V] != 0.0:
        x = (v - e[V0]) * e[INV_DV]
        if x <= 0.0:
            i, w = 0, 0.0
        elif x >= e[TOP]:
            i, w = nv - 2, 1.0
        else:
            i = int(x)
            w = x - i
    elif v <= e[V0]:
        i, w = 0, 0.0
    elif v >= e[V1]:
        i, w = nv - 2, 1.0
    else:
        i = _bisect_right(e, v, sp, sp + nv) - 1 - sp
        w = (v - e[sp + i]) / (e[sp + i + 1] - e[sp + i])
    r = (ay if ay >= 0.0 else -ay) / (e[aym + i] + w * e[daym + i])
    if r >= 1.0:
        j, q = nl - 2, 1.0
    elif e[UNIFORM_L] != 0.0:
        x = r * e[INV_DL]
        j = int(x)
        q = x - j
    else:
        j = _bisect_right(e, r, lev, lev + nl) - 1 - lev
        q = (r - e[lev + j]) / (e[lev + j + 1] - e[lev + j])
    k = table + i * nl + j
    a = e[k]
    lo = a + q * (e[k + 1] - a)
    b = e[k + nl]
    hi = b + q * (e[k + nl + 1] - b)
    return lo + w * (hi - lo)


@njit(inline="always")
def ax_max(v, ay, e):
    """Largest longitudinal acceleration at (v, ay): the grid look-up, or the ellipse capped at ax_drive."""
    if e[KIND] == GRID:
        nv, nl = int(e[NV]), int(e[NL])
        return _grid_ax(v, ay, e, HEADER + 3 * nv - 1 + nl)
    r = ay * e[C_INV]
    r2 = r * r
    a = e[C_AX] * math.sqrt(1.0 - r2) if r2 < 1.0 else 0.0
    cap = e[C_CAP]
    return a if a < cap else cap


@njit(inline="always")
def ax_min(v, ay, e):
    """Most negative longitudinal acceleration at (v, ay): the grid look-up, or the ellipse's braking edge."""
    if e[KIND] == GRID:
        nv, nl = int(e[NV]), int(e[NL])
        return _grid_ax(v, ay, e, HEADER + 3 * nv - 1 + nl + nv * nl)
    r = ay * e[C_INV]
    r2 = r * r
    return -e[C_AX] * math.sqrt(1.0 - r2) if r2 < 1.0 else 0.0


@njit
def _clip(x, lo, hi):
    """``np.clip`` of one float as numpy does it: x below lo gives lo, above hi gives hi, otherwise (ties of
    +-0.0 and NaN included) x itself."""
    if x < lo:
        x = lo
    if x > hi:
        x = hi
    return x


@njit
def grid_table(v, ay, e, which, out):
    """:meth:`GGVGrid.ax_max` / :meth:`GGVGrid.ax_min` (``which`` 0 / 1) over arrays: the vectorised table
    interpolation of :meth:`GGVGrid._table` element by element, the same operations (clip, searchsorted-right,
    w = (v - v_i) / (v_i+1 - v_i), ay_max = A_i (1 - w) + A_i+1 w, r = clip(|ay| / ay_max, 0, 1), the level
    weight q, then t (1 - q) + t' q per row and lo (1 - w) + hi w)."""
    nv, nl = int(e[NV]), int(e[NL])
    sp, aym = HEADER, HEADER + nv
    lev = aym + 2 * nv - 1
    table = lev + nl + which * nv * nl
    uv, ul = e[UNIFORM_V] != 0.0, e[UNIFORM_L] != 0.0
    for m in range(v.size):
        x = _clip(v[m], e[sp], e[sp + nv - 1])
        if math.isnan(x):
            i = nv - 1                                     # searchsorted puts NaN last
        else:                                              # searchsorted(speed, x, 'right') - 1
            i = _locate(e, x, sp, nv, uv, e[V0], e[INV_DV]) - sp
        i = 0 if i < 0 else (nv - 2 if i > nv - 2 else i)
        w = (x - e[sp + i]) / (e[sp + i + 1] - e[sp + i])
        a = e[aym + i] * (1 - w) + e[aym + i + 1] * w
        y = ay[m]
        r = _clip(abs(y) / a, 0.0, 1.0)
        if math.isnan(r):
            j = nl - 1
        else:
            j = _locate(e, r, lev, nl, ul, 0.0, e[INV_DL]) - lev
        j = 0 if j < 0 else (nl - 2 if j > nl - 2 else j)
        q = (r - e[lev + j]) / (e[lev + j + 1] - e[lev + j])
        k = table + i * nl + j
        lo = e[k] * (1 - q) + e[k + 1] * q
        hi = e[k + nl] * (1 - q) + e[k + nl + 1] * q
        out[m] = lo * (1 - w) + hi * w


# ----------------------------------------------------------------------------------------------------------
# the passes
# ----------------------------------------------------------------------------------------------------------
@njit
def forward(u0, ds, kc, gs, ig, gp, gr, ulim, flat, e, out):
    """Forward pass (eq. 2) into ``out`` (n nodes): u_m = u + a(sqrt u) ds, u' = u + 2 a(sqrt u_m) ds, then
    u' clipped to [0, ulim].  ``flat``: no bank, grade or grip factor (the Python path's no-op-free form)."""
    sqrt = math.sqrt
    out[0] = u0
    u = u0
    n1 = ds.size
    if flat:
        for j in range(n1):
            d, k = ds[j], kc[j]
            um = u + ax_max(sqrt(u), u * k, e) * d
            if um < 0.0:
                um = 0.0
            u = u + 2.0 * ax_max(sqrt(um), um * k, e) * d
            lim = ulim[j + 1]
            if u > lim:
                u = lim
            elif u < 0.0:
                u = 0.0
            out[j + 1] = u
        return
    for j in range(n1):
        d, k, g_s, i_g, g_p, g_r = ds[j], kc[j], gs[j], ig[j], gp[j], gr[j]
        a1 = g_p * ax_max(sqrt(u), (u * k - g_s) * i_g, e) - g_r
        um = u + a1 * d
        if um < 0.0:
            um = 0.0
        a2 = g_p * ax_max(sqrt(um), (um * k - g_s) * i_g, e) - g_r
        u = u + 2.0 * a2 * d
        lim = ulim[j + 1]
        if u > lim:
            u = lim
        elif u < 0.0:
            u = 0.0
        out[j + 1] = u


@njit
def backward(fwd, u_end, ds, kc, gs, ig, gp, gr, flat, e, out):
    """Backward pass (eq. 3) from the last node into ``out``: the midpoint step with d(v) = g dz/ds -
    grip ax_min(v, ay/grip) >= 0, clipped to [0, forward pass]."""
    sqrt = math.sqrt
    n = fwd.size
    u = fwd[n - 1] if fwd[n - 1] < u_end else u_end   # Python's min(u_end, fwd[-1])
    out[n - 1] = u
    if flat:
        for j in range(n - 2, -1, -1):
            d, k = ds[j], kc[j]
            um = u - ax_min(sqrt(u), u * k, e) * d
            if um < 0.0:
                um = 0.0
            u = u - 2.0 * ax_min(sqrt(um), um * k, e) * d
            f = fwd[j]
            if u > f:
                u = f
            elif u < 0.0:
                u = 0.0
            out[j] = u
        return
    for j in range(n - 2, -1, -1):
        d, k, g_s, i_g, g_p, g_r = ds[j], kc[j], gs[j], ig[j], gp[j], gr[j]
        d1 = g_r - g_p * ax_min(sqrt(u), (u * k - g_s) * i_g, e)
        um = u + d1 * d
        if um < 0.0:
            um = 0.0
        d2 = g_r - g_p * ax_min(sqrt(um), (um * k - g_s) * i_g, e)
        u = u + 2.0 * d2 * d
        f = fwd[j]
        if u > f:
            u = f
        elif u < 0.0:
            u = 0.0
        out[j] = u


@njit
def periodic(ds, kc, gs, ig, gp, gr, ulim, flat, tol, max_iter, e, fwd, out):
    """Periodic flying lap (:func:`lapsim.solvers.qss._periodic_py`): forward from u0 (first: ulim[0]), backward
    from min(u0, forward end) (the lap ends no faster than it starts), until
    |sqrt(u[0]) - sqrt(u0)| <= tol and |u[-1] - u[0]| <= 1e-9 max(u[0], 1); else u0 = min(u[0], u[-1]).
    Fills ``fwd`` (the last forward pass) and ``out``; returns (converged, rounds)."""
    u0 = ulim[0]
    n = out.size
    for it in range(max_iter):
        forward(u0, ds, kc, gs, ig, gp, gr, ulim, flat, e, fwd)
        backward(fwd, u0, ds, kc, gs, ig, gp, gr, flat, e, out)     # ends at min(u0, fwd[-1])
        a = out[0]
        scale = 1.0 if 1.0 > a else a                    # Python's max(u[0], 1.0)
        if abs(math.sqrt(a) - math.sqrt(u0)) <= tol and abs(out[n - 1] - a) <= 1e-9 * scale:
            return True, it + 1
        u0 = a if a < out[n - 1] else out[n - 1]
    return False, max_iter


# ----------------------------------------------------------------------------------------------------------
# per-interval constants
# ----------------------------------------------------------------------------------------------------------
@njit
def track_intervals(s, kap, banking, grip_n, elev, g, ds, bank, grip, inv_grip, grade, g_lat, kc):
    """The recurrence's per-interval constants, numpy's expressions element by element: ds = s_j+1 - s_j, bank and
    grip the means of their node values, grade = g dz / ds, 1 / grip; g_lat = g sin(bank) and kc = kappa cos(bank)
    written for an unbanked interval (bank = +-0: g * bank and kappa exactly).  Returns (banked, bad_grip, flat):
    any bank != 0 (the caller then takes sin/cos from numpy), any grip <= 0, and no bank/grade/grip factor at all
    (qss._flat)."""
    banked = False
    bad = False
    flat = True
    for j in range(kap.size):
        d = s[j + 1] - s[j]
        ds[j] = d
        b = 0.5 * (banking[j + 1] + banking[j])
        bank[j] = b
        gp = 0.5 * (grip_n[j + 1] + grip_n[j])
        grip[j] = gp
        gr = g * (elev[j + 1] - elev[j]) / d
        grade[j] = gr
        if gp <= 0:
            bad = True
        ig = 1.0 / gp
        inv_grip[j] = ig
        if b != 0.0:
            banked = True
        g_lat[j] = g * b
        kc[j] = kap[j]
        if gr != 0.0 or gp != 1.0 or ig != 1.0 or b != 0.0:
            flat = False
    return banked, bad, flat


@njit
def node_limits(vlim, closed, vn, ulim):
    """Node limits from the intervals' cornering limits: np.minimum of the two adjacent intervals (numpy's NaN and
    tie rules), the ends one-sided, or Python's min of the first and last interval on a closed lap; ulim = vn^2."""
    n1 = vlim.size
    for i in range(1, n1):
        a, b = vlim[i], vlim[i - 1]
        if math.isnan(a):
            vn[i] = a
        elif math.isnan(b):
            vn[i] = b
        else:
            vn[i] = a if a < b else b
    if closed:
        a, b = vlim[0], vlim[n1 - 1]
        vn[0] = vn[n1] = b if b < a else a
    else:
        vn[0], vn[n1] = vlim[0], vlim[n1 - 1]
    for i in range(n1 + 1):
        ulim[i] = vn[i] * vn[i]


# ----------------------------------------------------------------------------------------------------------
# cornering limit
# ----------------------------------------------------------------------------------------------------------
@njit
def _interp(x, e, xp, yp, n, slopes):
    """``np.interp(x, e[xp:xp+n], e[yp:yp+n])`` for one x (numpy's compiled_base formula and special cases);
    ``slopes`` >= 0: the offset of the precomputed slopes (y_i+1 - y_i) / (x_i+1 - x_i), else computed here."""
    if math.isnan(x):
        return x
    if x < e[xp]:
        return e[yp]
    if x > e[xp + n - 1]:
        return e[yp + n - 1]
    uniform = xp == HEADER and e[UNIFORM_V] != 0.0      # the grid's own speeds: index from the guess
    j = _locate(e, x, xp, n, uniform, e[V0], e[INV_DV]) - xp      # xp[j] <= x < xp[j+1]
    if j >= n - 1:
        return e[yp + n - 1]
    if e[xp + j] == x:
        return e[yp + j]
    if slopes >= 0:
        slope = e[slopes + j]
    else:
        slope = (e[yp + j + 1] - e[yp + j]) / (e[xp + j + 1] - e[xp + j])
    r = slope * (x - e[xp + j]) + e[yp + j]
    if math.isnan(r):
        r = slope * (x - e[xp + j + 1]) + e[yp + j + 1]
        if math.isnan(r) and e[yp + j] == e[yp + j + 1]:
            r = e[yp + j]
    return r


@njit
def _margin(v, k, gl, gr, e):
    """grip ay_max(v) - |v^2 kappa - g_lat| (eq. 1's residual, numpy's operation order); ay_max is
    :meth:`GGVGrid.ay_max` (np.interp) or the ellipse's constant mu g."""
    if e[KIND] == ELLIPSE:
        ay = e[C_AY]
    else:
        nv, nl = int(e[NV]), int(e[NL])
        ay = _interp(v, e, HEADER, HEADER + nv, nv, HEADER + 3 * nv - 1 + nl + 2 * nv * nl)
    return gr * ay - abs(v * v * k - gl)


@njit
def cornering(kc, gl, grip, vs, v_top, n_bisect, e, out):
    """Cornering limit per interval (eq. 1): the first sample of ``vs`` with a negative margin brackets the root,
    ``n_bisect`` bisections keep the side with margin >= 0; no negative sample (or |kappa| <= 1e-12) gives v_top.
    Runs of equal (kappa, g_lat, grip) reuse the previous root (a segment arc's intervals)."""
    n = kc.size
    nvs = vs.size
    have = False
    pk = pg = pr = pv = 0.0
    for j in range(n):
        k, g, r = kc[j], gl[j], grip[j]
        if not abs(k) > 1e-12:
            out[j] = v_top
            continue
        if have and k == pk and g == pg and r == pr:
            out[j] = pv
            continue
        first = -1
        for i in range(nvs):
            if _margin(vs[i], k, g, r, e) < 0.0:
                first = i
                break
        if first < 0:
            val = v_top
        else:
            lo = 0.0 if first == 0 else vs[first - 1]
            hi = vs[first]
            for _ in range(n_bisect):
                mid = 0.5 * (lo + hi)
                if _margin(mid, k, g, r, e) >= 0.0:
                    lo = mid
                else:
                    hi = mid
            val = lo
        out[j] = val
        have, pk, pg, pr, pv = True, k, g, r, val


# ----------------------------------------------------------------------------------------------------------
# result arrays
# ----------------------------------------------------------------------------------------------------------
@njit
def result_arrays(u, fwd, ulim, ds, kappa_node, periodic_lap, v, ax, ay, t, limit):
    """v = sqrt(u); t = cumulative 2 ds / (v_i + v_i+1) (eq. 4, summed in order like np.cumsum); ax = mean of the
    adjacent intervals' (u_i+1 - u_i) / (2 ds) (one-sided at the ends of an open run, wrapped on a periodic lap);
    ay = u kappa_node; limit codes (2 corner at u >= ulim (1 - 1e-12), 1 brake below the forward pass, 0 accel;
    a periodic lap's node 0 takes the code of its last node, the same point).
    Returns the first interval where v_i + v_i+1 <= 0 (the car comes to rest), or -1."""
    n = u.size
    for i in range(n):
        v[i] = math.sqrt(u[i])
    t[0] = 0.0
    acc = 0.0
    for j in range(n - 1):
        vs = v[j + 1] + v[j]
        if vs <= 0.0:
            return j
        acc = acc + 2.0 * ds[j] / vs
        t[j + 1] = acc
    prev = (u[1] - u[0]) / (2.0 * ds[0])
    first = prev
    for j in range(1, n - 1):
        cur = (u[j + 1] - u[j]) / (2.0 * ds[j])
        ax[j] = 0.5 * (cur + prev)
        prev = cur
    if periodic_lap:
        ax[0] = ax[n - 1] = 0.5 * (first + prev)
    else:
        ax[0], ax[n - 1] = first, prev
    c = 1 - 1e-12
    for i in range(n):
        ay[i] = u[i] * kappa_node[i]
        if u[i] >= ulim[i] * c:
            limit[i] = 2
        elif u[i] < fwd[i] * c:
            limit[i] = 1
        else:
            limit[i] = 0
    if periodic_lap:            # node 0 is the last node: its limit (node 0 is the forward pass's start)
        limit[0] = limit[n - 1]
    return -1
