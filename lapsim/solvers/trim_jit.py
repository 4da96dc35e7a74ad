"""Compiled trim residuals and forward-difference Jacobians of the steady-state cornering model.

The per-element arithmetic of :meth:`lapsim.solvers.steady_state.CorneringModel.trim_residuals` (and of the
``evaluate``/``_assemble``/:func:`lapsim.vehicle.drive.distribution_residuals` it calls) as one numba kernel over
a batch of rows, with Magic Formula tires (:func:`lapsim.tires.mf52_jit.mf52_point`).  The equations are those of
``docs/physics-cornering.md`` (seed 000 eq. 4.52–4.55 wheel kinematics, 4.63 force transformation, 4.70 yaw
moment); the order of every floating-point operation follows the numpy implementation, so the two agree to
rounding (the tire kernel's transcendental functions are libm's, numpy's are its own SIMD ones).

One kernel call replaces the ~200 numpy operations of a residual evaluation and the ~5 of its Jacobian, whose
per-call overhead dominated the small batches of the limit searches.  The Jacobian is the same forward
difference (step :data:`lapsim.solvers.steady_state._FD_STEP` on each unknown): a perturbation reuses a wheel's
tire forces wherever that wheel's tire inputs are bit for bit the unperturbed ones (δ moves only the front
wheels, a driven slip ratio only its wheel), which is what the numpy path's sparse evaluation does.

Only imported when :func:`lapsim.jit.enabled` (see :meth:`CorneringModel.jit_plan` for when it applies).
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.jit import njit
from lapsim.tires.mf52_jit import mf52_point

# ---- the packed per-car parameter row (CorneringModel._jit_pack) ---------------------------------------------
M, L, A_CG, B_CG, MG, TF, ACK, Q_CD, ROLL_F, ROLL_R = range(10)
_VEC = ("xw", "yw", "toe", "gamma0", "roll_camber", "crr", "k_toe_fy", "k_toe_fx", "k_toe_mz", "k_cam_fy", "wr",
        "lm_c0", "lm_c_v2", "lm_c_ax", "lm_c_ay")
XW, YW, TOE, GAMMA0, ROLL_CAMBER, CRR, K_TOE_FY, K_TOE_FX, K_TOE_MZ, K_CAM_FY, WR, LM_C0, LM_C_V2, LM_C_AX, \
    LM_C_AY = (10 + 4 * i for i in range(len(_VEC)))
N_PAR = 10 + 4 * len(_VEC)
_SCALARS = ("m", "l", "a", "b", "mg", "tf", "ackermann", "q_cd", "lm_roll_f", "lm_roll_r")

#: drive description (CorneringModel._jit_drive): integers
#: [n_driven, driven wheel 0..3 (−1 unused) x4, mode front, mode rear (−1 not driven, 0 equal, 1 locked,
#:  2 limited slip), split given (1) or ideal (0)]
#: floats [lsd_bias_ratio, lsd_preload, split_front, G]
_MODES = {"equal": 0, "locked": 1, "limited_slip": 2}


def pack_car(model) -> np.ndarray:
    """The parameter row of a single-car :class:`CorneringModel` (layout: the index constants above; computed
    once per model, which is immutable)."""
    row = model.__dict__.get("_jit_row")
    if row is not None:
        return row
    row = np.empty(N_PAR)
    for i, name in enumerate(_SCALARS):
        row[i] = float(model._param(name))
    for i, name in enumerate(_VEC):
        row[10 + 4 * i:14 + 4 * i] = model._param(name)   # (a scalar or 4 values)
    row.setflags(write=False)
    model._jit_row = row
    return row


def pack_drive(drive, g):
    ints = np.full(8, -1, dtype=np.int64)
    ints[0] = len(drive.driven)
    ints[1:1 + len(drive.driven)] = drive.driven
    for slot, axle in ((5, "front"), (6, "rear")):
        if axle in drive.axle_mode and axle in drive.driven_axles:
            ints[slot] = _MODES[drive.axle_mode[axle]]
    ints[7] = 0 if drive.split_front is None else 1
    floats = np.array([np.nan if drive.lsd_bias_ratio is None else float(drive.lsd_bias_ratio),
                       float(drive.lsd_preload), np.nan if drive.split_front is None else float(drive.split_front),
                       float(g)])
    return ints, floats


@njit
def _wheel_inputs(x, v, c, par, fz, kap, th, gam, dw0, ux, uy):
    """Loads, slip ratios, kinematic slip-angle offsets θ, inclinations and rigid road-wheel angles of one state
    (CorneringModel.evaluate up to the tire call).  Returns (cb, sb, v2)."""
    delta = x[0]
    beta = x[1]
    cb = math.cos(beta)
    sb = math.sin(beta)
    for i in range(4):
        ux[i] = cb - c * par[YW + i]
        uy[i] = sb + c * par[XW + i]
        th[i] = math.atan2(uy[i], ux[i])
    v2 = v * v
    v2c = v2 * c
    ay = v2c * cb
    ax = -v2c * sb
    roll_f = par[ROLL_F] * ay
    roll_r = par[ROLL_R] * ay
    for i in range(4):
        fz[i] = par[LM_C0 + i] + par[LM_C_V2 + i] * v * v + par[LM_C_AX + i] * ax + par[LM_C_AY + i] * ay
        roll = roll_f if i < 2 else roll_r
        gam[i] = par[GAMMA0 + i] + par[ROLL_CAMBER + i] * roll
    _steer(delta, par, dw0)     # Ackermann blend (CorneringModel._steer_angles)
    dw0[2] = 0.0 + par[TOE + 2]
    dw0[3] = 0.0 + par[TOE + 3]
    return cb, sb, v2


@njit
def _tire(tf, tr, side, w, fz, kappa, alpha, gamma, counts):
    if w < 2:
        return mf52_point(tf, fz, kappa, alpha, gamma, side[w], True, counts[0])
    return mf52_point(tr, fz, kappa, alpha, gamma, side[w], True, counts[1])


@njit
def _state(x, v, c, par, kappa_idx, n_drv, tf, tr, side, compliant, counts, base, reuse,
           fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz):
    """Tire forces of one state into fx/fy/mz (and dw, alpha, gm the wheel angles); with ``reuse`` (rigid
    models), wheels whose tire inputs equal those in ``base`` (rows: fz, kappa, alpha, gamma, fx, fy, mz) take
    its forces.  Returns (cb, sb, v2)."""
    cb, sb, v2 = _wheel_inputs(x, v, c, par, fz, kap, th, gam, dw0, ux, uy)
    for i in range(4):
        kap[i] = 0.0
    for j in range(n_drv):
        kap[kappa_idx[j]] = x[2 + j]
    if not compliant:
        for i in range(4):
            dw[i] = dw0[i] + 0.0
            alpha[i] = dw[i] - th[i]
            gm[i] = gam[i] + 0.0
            if reuse and base[0, i] == fz[i] and base[1, i] == kap[i] and base[2, i] == alpha[i] \
                    and base[3, i] == gm[i]:
                fx[i] = base[4, i]
                fy[i] = base[5, i]
                mz[i] = base[6, i]
            else:
                fx[i], fy[i], mz[i] = _tire(tf, tr, side, i, fz[i], kap[i], alpha[i], gm[i], counts)
        return cb, sb, v2
    # compliance: forces -> steer and camber changes -> forces, a fixed point (at most 8 passes, per element)
    ds = np.zeros(4)
    dg = np.zeros(4)
    ns = np.empty(4)
    ng = np.empty(4)
    for _ in range(8):
        for i in range(4):
            dw[i] = dw0[i] + ds[i]
            alpha[i] = dw[i] - th[i]
            fx[i], fy[i], mz[i] = _tire(tf, tr, side, i, fz[i], kap[i], alpha[i], gam[i] + dg[i], counts)
        c1 = 0.0
        c2 = 0.0
        for i in range(4):
            ns[i] = -par[K_TOE_FY + i] * fy[i] + par[K_TOE_MZ + i] * mz[i] + side[i] * par[K_TOE_FX + i] * fx[i]
            ng[i] = par[K_CAM_FY + i] * fy[i]
            c1 = max(c1, abs(ns[i] - ds[i]))
            c2 = max(c2, abs(ng[i] - dg[i]))
        # (numpy's max propagates NaN; so does this: a NaN change never counts as converged)
        change = c1 + c2
        for i in range(4):
            ds[i] = ns[i]
            dg[i] = ng[i]
        if change < 1e-13:
            break
    for i in range(4):
        dw[i] = dw0[i] + ds[i]
        alpha[i] = dw[i] - th[i]
        gm[i] = gam[i] + dg[i]
        fx[i], fy[i], mz[i] = _tire(tf, tr, side, i, fz[i], kap[i], alpha[i], gm[i], counts)
    return cb, sb, v2


@njit
def _cos_sin(dw, cs, lo, hi):
    """cs[0, i], cs[1, i] = cos, sin of the road-wheel angles dw[i], lo <= i < hi."""
    for i in range(lo, hi):
        cs[0, i] = math.cos(dw[i])
        cs[1, i] = math.sin(dw[i])


@njit
def _residuals(v, c, par, dint, dflt, cb, sb, v2, fz, kap, cs, ux, uy, fx, fy, mz, out, u):
    """The trim residuals of one state from its tire forces (CorneringModel._assemble + trim_residuals +
    distribution_residuals); ``cs`` the cos/sin of the road-wheel angles (:func:`_cos_sin`), ``u`` a (4,)
    buffer for the wheel speeds."""
    sfx = 0.0
    sfy = 0.0
    mzt = 0.0
    for i in range(4):
        cd = cs[0, i]
        sd = cs[1, i]
        fxt = fx[i] - par[CRR + i] * max(fz[i], 0.0)
        FX = fxt * cd - fy[i] * sd
        FY = fxt * sd + fy[i] * cd
        sfx += FX
        sfy += FY
        mzt += par[XW + i] * FY - par[YW + i] * FX + mz[i]
        u[i] = v * (ux[i] * cd + uy[i] * sd)
    drag = par[Q_CD] * v2
    f_t = sfx * cb + sfy * sb - drag
    f_n = -sfx * sb + sfy * cb
    m = par[M]
    mg_ = par[MG]
    out[0] = (f_n - m * v * v * c) / mg_
    out[1] = f_t / mg_
    out[2] = mzt / (mg_ * par[L])
    g = dflt[3]
    mgd = m * g
    k = 3
    for slot in range(2):
        mode = dint[5 + slot]
        if mode < 0:
            continue
        i = 2 * slot
        j = i + 1
        rad = par[WR + i]
        dT = (fx[i] - fx[j]) * rad
        s = ((1.0 + kap[i]) * u[i] - (1.0 + kap[j]) * u[j]) / max(v, 1e-6)
        scale = mgd * rad
        if mode == 0:
            r = dT / scale
        elif mode == 1:
            r = s
        else:
            tbr = dflt[0]
            cap = dflt[1] + (tbr - 1.0) / (tbr + 1.0) * abs((fx[i] + fx[j]) * rad)
            r = (dT - min(max(dT - scale * s, -cap), cap)) / scale
        out[k] = r
        k += 1
    if dint[5] >= 0 and dint[6] >= 0:
        if dint[7] == 0:
            f0 = max(fz[0], 0.0)
            f1 = max(fz[1], 0.0)
            f2 = max(fz[2], 0.0)
            f3 = max(fz[3], 0.0)
            share = (f0 + f1) / max(f0 + f1 + f2 + f3, 1e-9)
            ff = fx[0] + fx[1]
            out[k] = (ff - share * (fx[0] + fx[1] + fx[2] + fx[3])) / mgd
        else:
            tfq = (fx[0] + fx[1]) * par[WR + 0]
            trq = (fx[2] + fx[3]) * par[WR + 2]
            out[k] = (tfq - dflt[2] * (tfq + trq)) / (mgd * par[WR + 0])


@njit
def _steer(delta, par, dw0):
    """Road-wheel angles of the front wheels for the reference steer δ (CorneringModel._steer_angles)."""
    t = math.tan(delta)
    ll = par[L]
    h = par[TF] / 2
    lt = ll * t
    ht = h * t
    left_full = math.atan2(lt, ll - ht)
    right_full = math.atan2(lt, ll + ht)
    ack = par[ACK]
    dw0[0] = delta + ack * (left_full - delta) + par[TOE + 0]
    dw0[1] = delta + ack * (right_full - delta) + par[TOE + 1]


@njit
def _new_bufs(k):
    """Work arrays of :func:`_eval_one`."""
    return (np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4),
            np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty(4), np.empty((2, 4)),
            np.empty((2, 4)), np.empty(4), np.empty((7, 4)), np.empty(k), np.empty(k))


@njit
def _eval_one(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, f, jac,
              want_jac, bufs):
    """Residuals f (k,) and, with ``want_jac``, the forward-difference Jacobian jac (k, k) of one state.

    Rigid models re-evaluate only what a perturbation changes (every other quantity is the unperturbed value
    bit for bit, so the result equals the full evaluation): δ moves the front wheels' steer angles (their slip
    angles, forces and force directions), a driven slip ratio only its wheel's forces; β changes everything.
    Compliant models are evaluated in full (every force feeds every wheel's steer and camber)."""
    fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz, cs, cs0, u, base, xp, rp = bufs
    k = x.size
    cb, sb, v2 = _state(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, counts, base, False,
                        fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz)
    _cos_sin(dw, cs, 0, 4)
    _residuals(v, c, par, dint, dflt, cb, sb, v2, fz, kap, cs, ux, uy, fx, fy, mz, f, u)
    if not want_jac:
        return
    for i in range(4):
        base[0, i] = fz[i]
        base[1, i] = kap[i]
        base[2, i] = alpha[i]
        base[3, i] = gm[i]
        base[4, i] = fx[i]
        base[5, i] = fy[i]
        base[6, i] = mz[i]
        cs0[0, i] = cs[0, i]
        cs0[1, i] = cs[1, i]
    for j in range(k):
        for q in range(k):
            xp[q] = x[q] + 0.0
        xp[j] = x[j] + h
        if compliant or j == 1:
            # full evaluation (rigid: wheels with unchanged inputs still reuse their forces)
            cb2, sb2, v22 = _state(xp, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, counts, base,
                                   not compliant, fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz)
            _cos_sin(dw, cs, 0, 4)
            _residuals(v, c, par, dint, dflt, cb2, sb2, v22, fz, kap, cs, ux, uy, fx, fy, mz, rp, u)
            if not compliant:
                # back to the unperturbed state (the δ and κ perturbations start from it); every wheel's
                # forces are reused from ``base``
                _state(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, counts, base, True,
                       fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz)
        elif j == 0:
            _steer(xp[0], par, dw0)
            for i in range(2):
                dw[i] = dw0[i] + 0.0
                alpha[i] = dw[i] - th[i]
                if base[2, i] == alpha[i]:
                    fx[i] = base[4, i]
                    fy[i] = base[5, i]
                    mz[i] = base[6, i]
                else:
                    fx[i], fy[i], mz[i] = _tire(TFP, TRP, side, i, fz[i], kap[i], alpha[i], gm[i], counts)
            for i in range(2, 4):
                cs[0, i] = cs0[0, i]
                cs[1, i] = cs0[1, i]
            _cos_sin(dw, cs, 0, 2)
            _residuals(v, c, par, dint, dflt, cb, sb, v2, fz, kap, cs, ux, uy, fx, fy, mz, rp, u)
            _steer(x[0], par, dw0)          # back to the unperturbed front wheels
            for i in range(2):
                dw[i] = dw0[i] + 0.0
                alpha[i] = base[2, i]
                fx[i] = base[4, i]
                fy[i] = base[5, i]
                mz[i] = base[6, i]
        else:
            w = kappa_idx[j - 2]
            kap[w] = xp[j]
            fxw, fyw, mzw = _tire(TFP, TRP, side, w, fz[w], kap[w], alpha[w], gm[w], counts)
            fx[w] = fxw
            fy[w] = fyw
            mz[w] = mzw
            for i in range(4):
                cs[0, i] = cs0[0, i]
                cs[1, i] = cs0[1, i]
            _residuals(v, c, par, dint, dflt, cb, sb, v2, fz, kap, cs, ux, uy, fx, fy, mz, rp, u)
            kap[w] = base[1, w]
            fx[w] = base[4, w]
            fy[w] = base[5, w]
            mz[w] = base[6, w]
        for q in range(k):
            jac[q, j] = (rp[q] - f[q]) / h


@njit
def trim_eval(X, V, C, CI, PAR, TFP, TRP, side, kappa_idx, dint, dflt, compliant, h, want_jac, F, J, counts):
    """Trim residuals F (n, k) of the unknowns X (n, k) at speeds V and curvatures C of cars CI (rows of PAR),
    and with ``want_jac`` the forward-difference Jacobians J (n, k, k) = ∂F_i/∂x_j with step h."""
    n, k = X.shape
    n_drv = dint[0]
    bufs = _new_bufs(k)
    jac = np.empty((k, k))
    for e in range(n):
        _eval_one(X[e], V[e], C[e], PAR[CI[e]], kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h,
                  counts, F[e], J[e] if want_jac else jac, want_jac, bufs)


@njit
def _lm_step(J, F, lam, dx):
    """dx = −(JᵀJ + λ·(diag(JᵀJ) + 1e-12)·I)⁻¹ Jᵀ F (Gaussian elimination with partial pivoting; the
    pseudo-inverse where a pivot is exactly zero, as the numpy path falls back on a singular matrix)."""
    k = F.size
    A = np.empty((k, k))
    g = np.empty(k)
    for i in range(k):
        gi = 0.0
        for r in range(k):
            gi += J[r, i] * F[r]
        g[i] = gi
        for j in range(k):
            s = 0.0
            for r in range(k):
                s += J[r, i] * J[r, j]
            A[i, j] = s
    for i in range(k):
        A[i, i] = A[i, i] + lam * (A[i, i] + 1e-12)
    M = A.copy()
    b = g.copy()
    singular = False
    for col in range(k):
        piv = col
        best = abs(M[col, col])
        for r in range(col + 1, k):
            if abs(M[r, col]) > best:
                best = abs(M[r, col])
                piv = r
        if M[piv, col] == 0.0:
            singular = True
            break
        if piv != col:
            for j in range(k):
                tmp = M[col, j]
                M[col, j] = M[piv, j]
                M[piv, j] = tmp
            tmp = b[col]
            b[col] = b[piv]
            b[piv] = tmp
        for r in range(col + 1, k):
            fac = M[r, col] / M[col, col]
            for j in range(col, k):
                M[r, j] -= fac * M[col, j]
            b[r] -= fac * b[col]
    if singular:
        Ap = np.linalg.pinv(A)
        for i in range(k):
            s = 0.0
            for j in range(k):
                s += Ap[i, j] * g[j]
            dx[i] = -s
        return
    for i in range(k - 1, -1, -1):      # back substitution for y = A⁻¹ g (in dx), then dx = −y
        s = b[i]
        for j in range(i + 1, k):
            s -= M[i, j] * dx[j]
        dx[i] = s / M[i, i]
    for i in range(k):
        dx[i] = -dx[i]


@njit
def _absmax(f):
    """numpy's ``np.abs(f).max()`` (NaN if any element is NaN)."""
    mx = 0.0
    for q in range(f.size):
        a = abs(f[q])
        if a != a:
            return np.nan
        if a > mx:
            mx = a
    return mx


@njit
def trim_newton(X0, V, C, CI, PAR, TFP, TRP, side, kappa_idx, dint, dflt, compliant, h, tol, max_iter,
                step_max, lam_fail, stall_n, stall_f, groups, chain, X, OK, NORM, ITERS, F, J, counts):
    """The damped Newton (Levenberg–Marquardt) iteration of ``steady_state._newton`` on the trim residuals,
    element by element (each element's iterates depend only on its own inputs, as there).

    ``stall_n`` < 0: no stall test; ``groups`` > 0: rows are blocks of that many candidates of one search element
    in increasing order of the searched parameter, and a candidate not converged by the end of the iteration in
    which an earlier candidate of its block has failed is dropped (failed), exactly the numpy path's rule.
    ``chain`` (with ``groups``): the candidates of a block are solved in order, each from its predecessor's
    converged trim shifted by the difference of their warm starts (X[j−1] + X0[j] − X0[j−1], a much closer
    start than X0[j] alone), and the candidates after a block's first failure are not solved (reported failed
    with ITERS 0, their Jacobians zero): the limit search uses only the leading run of converged candidates and
    the first failure.  Outputs X (n, k), OK (n,) converged and not failed, NORM, ITERS, F (n, k) last residuals, J (n, k, k)."""
    n, k = X0.shape
    n_drv = dint[0]
    bufs = _new_bufs(k)
    xt = np.empty(k)
    ft = np.empty(k)
    jt = np.empty((k, k))
    dx = np.empty(k)
    gsize = groups if groups > 0 else 1
    never = max_iter + 1
    fmin = never
    prev_ok = False
    for e in range(n):
        first = e % gsize == 0
        if first:
            fmin = never            # a new block: no earlier failure
        par = PAR[CI[e]]
        v = V[e]
        c = C[e]
        x = X[e]
        f = F[e]
        jac = J[e]
        if chain and groups > 0 and not first and not prev_ok:
            for q in range(k):      # after the block's first failure: not solved
                x[q] = X0[e, q]
                f[q] = np.nan
                for j in range(k):
                    jac[q, j] = 0.0
            OK[e] = False
            NORM[e] = np.nan
            ITERS[e] = 0
            continue
        if chain and groups > 0 and not first:
            for q in range(k):
                x[q] = X[e - 1, q] + (X0[e, q] - X0[e - 1, q])
        else:
            for q in range(k):
                x[q] = X0[e, q]
        _eval_one(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, f, jac,
                  True, bufs)
        s = 0.0
        for q in range(k):
            s += f[q] * f[q]
        mx = _absmax(f)
        norm = math.sqrt(s)
        norm0 = norm
        lam = 1e-9
        conv = mx < tol
        fail = not np.isfinite(norm)
        fail_at = -1 if fail else never
        iters = 0
        for it in range(max_iter):
            if conv or fail:
                break
            _lm_step(jac, f, lam, dx)
            scale = 0.0
            for q in range(k):
                r = abs(dx[q]) / step_max[q]
                if r != r:
                    scale = np.nan
                    break
                if r > scale:
                    scale = r
            if not (scale <= 1.0):          # dx / max(scale, 1) (a NaN scale makes every component NaN)
                for q in range(k):
                    dx[q] = dx[q] / scale
            for q in range(k):
                xt[q] = x[q] + dx[q]
            _eval_one(xt, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, ft,
                      jt, True, bufs)
            st = 0.0
            for q in range(k):
                st += ft[q] * ft[q]
            nt = math.sqrt(st)
            if np.isfinite(nt) and nt < norm:
                for q in range(k):
                    x[q] = xt[q]
                    f[q] = ft[q]
                    for j in range(k):
                        jac[q, j] = jt[q, j]
                norm = nt
                lam = max(lam / 5.0, 1e-12)
            else:
                lam = lam * 8.0
            iters += 1
            conv = _absmax(f) < tol
            if lam > lam_fail or not np.isfinite(norm):
                fail = True
            if stall_n >= 0 and it + 1 >= stall_n and not conv and norm > stall_f * norm0:
                fail = True
            if groups > 0 and not conv and not fail and it >= fmin:
                fail = True                 # dropped: an earlier candidate of the block has failed
            if fail:
                fail_at = it
        if groups > 0 and fail and fail_at < fmin:
            fmin = max(fail_at, 0)
        OK[e] = conv and not fail
        prev_ok = OK[e]
        NORM[e] = norm
        ITERS[e] = iters
