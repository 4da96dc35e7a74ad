"""Compiled trim residuals and Jacobians of the steady-state cornering model.

The per-element arithmetic of :meth:`lapsim.solvers.steady_state.CorneringModel.trim_residuals` (and of the
``evaluate``/``_assemble``/:func:`lapsim.vehicle.drive.distribution_residuals` it calls) as one numba kernel over
a batch of rows, with Magic Formula tires (:func:`lapsim.tires.mf52_jit.mf52_point`).  The equations are those of
``docs/physics-cornering.md`` (seed 000 eq. 4.52–4.55 wheel kinematics, 4.63 force transformation, 4.70 yaw
moment); the order of every floating-point operation follows the numpy implementation, so the two agree to
rounding (the tire kernel's transcendental functions are libm's, numpy's are its own SIMD ones).

**Analytic Jacobian** (rigid models, :func:`eval_jac`): forward mode along the directions (δ, β, κ_driven..., v,
c) through the chain, per wheel i:

* u_x,i = cos β − c·y_i, u_y,i = sin β + c·x_i, θ_i = atan2(u_y, u_x): ∂θ = (u_x ∂u_y − u_y ∂u_x)/(u_x² + u_y²);
* a_y = v²c cos β, a_x = −v²c sin β; F_z,i = c0 + c_v2 v² + c_ax a_x + c_ay a_y; γ_i = γ0 + k_γ,i·k_roll·a_y;
* front road-wheel angles δ_i = δ + A(δ_i,full − δ) + toe, δ_i,full = atan2(L tan δ, L ∓ ½t tan δ), so
  ∂δ_i,full/∂δ = (1 + tan²δ)·L² / ((L ∓ ½t tan δ)² + (L tan δ)²);
* α_i = δ_i − θ_i, κ_i the driven wheel's unknown; (F_x, F_y, M_z)_i and their 3 × 4 partial derivatives from
  one tire call per wheel (:func:`lapsim.tires.mf52_d_jit.mf52_point_d`, ≈ 1.3 × a plain call);
* the assembly of :func:`_residuals` differentiated term by term (rolling resistance through max(F_z, 0), the
  force rotation by δ_i, the drag, the differential and axle-split residuals on the branch their max/min/clip
  take).

The residuals are computed by the same functions as the residual-only evaluation (bit for bit the same), and
∂R/∂v, ∂R/∂c come with them (the fold search's ∂R/∂u column, exact).  Where the model is not smooth (a clip, a
clamp, a lifted wheel) this is the derivative of the branch the value takes.  The forward difference it replaced
cost 12 tire calls per state on a rear-driven car (+ 4 for ∂R/∂u) and had a truncation error of up to ≈ 1e-5
relative.  Compliant models (their steer and camber are a fixed point of the forces) keep the forward difference
with step :data:`lapsim.solvers.steady_state._FD_STEP`, each perturbed state evaluated in full.

Note on numba's cache: a kernel's cache is invalidated by edits to its own file only, not to the files of the
kernels it calls (``mf52_jit``, ``mf52_d_jit``); delete the ``__pycache__/*.nbi`` files after editing those.

Only imported when :func:`lapsim.jit.enabled` (see :meth:`CorneringModel.jit_plan` for when it applies).
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.jit import njit
from lapsim.tires.mf52_d_jit import mf52_point_d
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
def _state(x, v, c, par, kappa_idx, n_drv, tf, tr, side, compliant, counts,
           fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz):
    """Tire forces of one state into fx/fy/mz (and dw, alpha, gm the wheel angles).  Returns (cb, sb, v2)."""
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
    _residuals_p(v, c, par, dint, dflt, cb, sb, v2, fz, kap, cs, ux, uy, fx, fy, mz, out, u, np.full(2, 2.0),
                 False)


@njit
def _residuals_p(v, c, par, dint, dflt, cb, sb, v2, fz, kap, cs, ux, uy, fx, fy, mz, out, u, piece, record):
    """:func:`_residuals` with the limited-slip clip's piece per driven-axle slot: ``record`` writes the piece
    the state is on into ``piece`` (+1 clipped at +cap, −1 at −cap, 0 locked); else a piece of −1, 0 or +1 is
    taken whatever the state (a value ≥ 2: free).  The forward-difference Jacobian of compliant models evaluates
    its perturbations on the piece of the state (``distribution_residuals(fd_block=...)``'s rule on the numpy
    path): on the same piece the values are those of the free clip bit for bit."""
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
            z = dT - scale * s
            pc = piece[slot]
            if record:
                pc = 1.0 if z > cap else (-1.0 if z < -cap else 0.0)
                piece[slot] = pc
            if pc == 1.0:
                r = (dT - cap) / scale
            elif pc == -1.0:
                r = (dT - (-cap)) / scale
            elif pc == 0.0:
                r = (dT - z) / scale
            else:
                r = (dT - min(max(z, -cap), cap)) / scale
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
    """Work arrays of :func:`_eval_one` and :func:`eval_jac`, as a few arrays (a kernel's argument list grows by
    every array it is passed; one (4,) array each would cost ≈ 1.3 µs per call): W (14, 4) the per-wheel values
    (:func:`_unpack`), CS (2, 4) cos/sin of the road-wheel angles, XK (4, k) a perturbed state, its residuals and
    ∂R/∂v, ∂R/∂c where the caller does not want them, JB (11, 4, k + 2) per wheel and direction (the k unknowns,
    v, c) the sensitivities of :func:`eval_jac`, D (3, 4) a tire's partial derivatives."""
    return (np.empty((14, 4)), np.empty((2, 4)), np.empty((4, k)), np.zeros((11, 4, k + 2)), np.empty((3, 4)))


@njit
def _unpack(W):
    """The per-wheel rows of W: fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz, u."""
    return (W[0], W[1], W[2], W[3], W[4], W[5], W[6], W[7], W[8], W[9], W[10], W[11], W[12], W[13])


@njit
def _eval_one(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, f, jac,
              want_jac, bufs):
    """Residuals f (k,) and, with ``want_jac``, the Jacobian jac (k, k) of one state: analytic for rigid models
    (:func:`eval_jac`), the forward difference with step h for compliant ones (every force feeds every wheel's
    steer and camber; each perturbed state is evaluated in full)."""
    W, cs, XK, JB, D = bufs
    if want_jac and not compliant:
        eval_jac(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, dint, dflt, counts, f, jac, XK[2], XK[3], bufs)
        return
    fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz, u = _unpack(W)
    xp = XK[0]
    rp = XK[1]
    k = x.size
    cb, sb, v2 = _state(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, counts,
                        fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz)
    _cos_sin(dw, cs, 0, 4)
    piece = np.full(2, 2.0)
    _residuals_p(v, c, par, dint, dflt, cb, sb, v2, fz, kap, cs, ux, uy, fx, fy, mz, f, u, piece, True)
    if not want_jac:
        return
    for j in range(k):
        for q in range(k):
            xp[q] = x[q] + 0.0
        xp[j] = x[j] + h
        cb2, sb2, v22 = _state(xp, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, counts,
                               fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz)
        _cos_sin(dw, cs, 0, 4)
        _residuals_p(v, c, par, dint, dflt, cb2, sb2, v22, fz, kap, cs, ux, uy, fx, fy, mz, rp, u, piece, False)
        for q in range(k):
            jac[q, j] = (rp[q] - f[q]) / h


@njit
def eval_jac(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, dint, dflt, counts, f, JX, RV, RC, bufs):
    """Residuals f (k,) of the rigid model at x, speed v, curvature c (bit for bit ``trim_jit._eval_one``'s),
    their Jacobian JX (k, k) = ∂R/∂x and the columns RV = ∂R/∂v, RC = ∂R/∂c (k,); ``bufs`` of :func:`_new_bufs`.

    Forward mode along the directions d = (δ, β, κ_driven..., v, c) (module docstring, **Analytic Jacobian**):
    the tire inputs' sensitivities, each wheel's tire once with its partial derivatives
    (:func:`lapsim.tires.mf52_d_jit.mf52_point_d`), then ``_residuals`` differentiated term by term."""
    W, cs, XK, JB, D = bufs
    fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz, u = _unpack(W)
    dfz, dkap, dal, dgam, dux, duy, dfx, dfy, dmz, dw_d, du = (JB[0], JB[1], JB[2], JB[3], JB[4], JB[5], JB[6],
                                                               JB[7], JB[8], JB[9], JB[10])
    k = x.size
    nd = k + 2
    iv = k          # direction of v
    ic = k + 1      # direction of c
    cb, sb, v2 = _wheel_inputs(x, v, c, par, fz, kap, th, gam, dw0, ux, uy)
    for i in range(4):
        kap[i] = 0.0
    for j in range(n_drv):
        kap[kappa_idx[j]] = x[2 + j]
    # ---- the sensitivities of the tire inputs
    v2c = v2 * c
    ay = v2c * cb
    ax = -v2c * sb
    # (d ay, d ax) per direction: β, v, c (zero for δ and κ)
    day_b, dax_b = ax, -ay
    day_v, dax_v = 2.0 * v * c * cb, -2.0 * v * c * sb
    day_c, dax_c = v2 * cb, -v2 * sb
    t = math.tan(x[0])
    ll = par[L]
    h = par[TF] / 2
    sec2 = 1.0 + t * t
    lt = ll * t
    den_l = ll - h * t          # left: L − h tan δ, right: L + h tan δ
    den_r = ll + h * t
    dfull_l = sec2 * ll * ll / (den_l * den_l + lt * lt)
    dfull_r = sec2 * ll * ll / (den_r * den_r + lt * lt)
    ack = par[ACK]
    for i in range(4):
        for d in range(nd):
            dfz[i, d] = 0.0
            dkap[i, d] = 0.0
            dal[i, d] = 0.0
            dgam[i, d] = 0.0
            dux[i, d] = 0.0
            duy[i, d] = 0.0
            dw_d[i, d] = 0.0
        cax = par[LM_C_AX + i]
        cay = par[LM_C_AY + i]
        dfz[i, 1] = cax * dax_b + cay * day_b
        dfz[i, iv] = par[LM_C_V2 + i] * 2.0 * v + cax * dax_v + cay * day_v
        dfz[i, ic] = cax * dax_c + cay * day_c
        kr = par[ROLL_CAMBER + i] * (par[ROLL_F] if i < 2 else par[ROLL_R])
        dgam[i, 1] = kr * day_b
        dgam[i, iv] = kr * day_v
        dgam[i, ic] = kr * day_c
        dux[i, 1] = -sb
        duy[i, 1] = cb
        dux[i, ic] = -par[YW + i]
        duy[i, ic] = par[XW + i]
        r2 = ux[i] * ux[i] + uy[i] * uy[i]
        for d in (1, ic):
            dth = (ux[i] * duy[i, d] - uy[i] * dux[i, d]) / r2
            dal[i, d] = -dth
        if i < 2:
            dw_d[i, 0] = 1.0 - ack + ack * (dfull_l if i == 0 else dfull_r)
            dal[i, 0] = dw_d[i, 0]
    for j in range(n_drv):
        dkap[kappa_idx[j], 2 + j] = 1.0
    # ---- tire forces and their derivatives
    for i in range(4):
        dw[i] = dw0[i] + 0.0
        alpha[i] = dw[i] - th[i]
        P = TFP if i < 2 else TRP
        gm[i] = gam[i] + 0.0
        fx[i], fy[i], mz[i] = mf52_point_d(P, fz[i], kap[i], alpha[i], gm[i], side[i], counts[0 if i < 2 else 1],
                                           D)
        for d in range(nd):
            a_fz = dfz[i, d]
            a_k = dkap[i, d]
            a_a = dal[i, d]
            a_g = dgam[i, d]
            dfx[i, d] = D[0, 0] * a_fz + D[0, 1] * a_k + D[0, 2] * a_a + D[0, 3] * a_g
            dfy[i, d] = D[1, 0] * a_fz + D[1, 1] * a_k + D[1, 2] * a_a + D[1, 3] * a_g
            dmz[i, d] = D[2, 0] * a_fz + D[2, 1] * a_k + D[2, 2] * a_a + D[2, 3] * a_g
    _cos_sin(dw, cs, 0, 4)
    _residuals(v, c, par, dint, dflt, cb, sb, v2, fz, kap, cs, ux, uy, fx, fy, mz, f, u)
    # ---- the assembly, differentiated (trim_jit._residuals term by term)
    m = par[M]
    mg_ = par[MG]
    g = dflt[3]
    mgd = m * g
    sfx = 0.0
    sfy = 0.0
    for i in range(4):
        fxt = fx[i] - par[CRR + i] * max(fz[i], 0.0)
        sfx += fxt * cs[0, i] - fy[i] * cs[1, i]
        sfy += fxt * cs[1, i] + fy[i] * cs[0, i]
    for d in range(nd):
        dsfx = 0.0
        dsfy = 0.0
        dmzt = 0.0
        for i in range(4):
            cd = cs[0, i]
            sd = cs[1, i]
            ddw = dw_d[i, d]
            dcd = -sd * ddw
            dsd = cd * ddw
            fxt = fx[i] - par[CRR + i] * max(fz[i], 0.0)
            dfxt = dfx[i, d] - (par[CRR + i] * dfz[i, d] if fz[i] > 0.0 else 0.0)
            dFX = dfxt * cd + fxt * dcd - dfy[i, d] * sd - fy[i] * dsd
            dFY = dfxt * sd + fxt * dsd + dfy[i, d] * cd + fy[i] * dcd
            dsfx += dFX
            dsfy += dFY
            dmzt += par[XW + i] * dFY - par[YW + i] * dFX + dmz[i, d]
            # wheel speed u_i = v (u_x cos δ_i + u_y sin δ_i)
            dvv = 1.0 if d == iv else 0.0
            du[i, d] = (dvv * (ux[i] * cd + uy[i] * sd)
                        + v * (dux[i, d] * cd + ux[i] * dcd + duy[i, d] * sd + uy[i] * dsd))
        dcb = -sb if d == 1 else 0.0
        dsb = cb if d == 1 else 0.0
        dvv = 1.0 if d == iv else 0.0
        dcc = 1.0 if d == ic else 0.0
        ddrag = par[Q_CD] * 2.0 * v * dvv
        dft = dsfx * cb + sfx * dcb + dsfy * sb + sfy * dsb - ddrag
        dfn = -dsfx * sb - sfx * dsb + dsfy * cb + sfy * dcb
        r0 = (dfn - m * (2.0 * v * c * dvv + v2 * dcc)) / mg_
        r1 = dft / mg_
        r2 = dmzt / (mg_ * par[L])
        _put(JX, RV, RC, k, d, 0, r0)
        _put(JX, RV, RC, k, d, 1, r1)
        _put(JX, RV, RC, k, d, 2, r2)
        row = 3
        for slot in range(2):
            mode = dint[5 + slot]
            if mode < 0:
                continue
            i = 2 * slot
            j = i + 1
            rad = par[WR + i]
            scale = mgd * rad
            ddt = (dfx[i, d] - dfx[j, d]) * rad
            if mode == 0:
                r = ddt / scale
            else:
                vv = max(v, 1e-6)
                s = ((1.0 + kap[i]) * u[i] - (1.0 + kap[j]) * u[j]) / vv
                dvv_ = dvv if v > 1e-6 else 0.0
                ds = (dkap[i, d] * u[i] + (1.0 + kap[i]) * du[i, d] - dkap[j, d] * u[j]
                      - (1.0 + kap[j]) * du[j, d] - s * dvv_) / vv
                if mode == 1:
                    r = ds
                else:
                    tbr = dflt[0]
                    kb = (tbr - 1.0) / (tbr + 1.0)
                    sfxa = (fx[i] + fx[j]) * rad
                    cap = dflt[1] + kb * abs(sfxa)
                    dcap = kb * (1.0 if sfxa > 0.0 else (-1.0 if sfxa < 0.0 else 0.0)) * (dfx[i, d] + dfx[j, d]) * rad
                    dT = (fx[i] - fx[j]) * rad
                    arg = dT - scale * s
                    # min(max(arg, −cap), cap) as Python's max/min pick
                    if -cap > arg:
                        lo = -cap
                        dlo = -dcap
                    else:
                        lo = arg
                        dlo = ddt - scale * ds
                    dclip = dcap if cap < lo else dlo
                    r = (ddt - dclip) / scale
            _put(JX, RV, RC, k, d, row, r)
            row += 1
        if dint[5] >= 0 and dint[6] >= 0:
            if dint[7] == 0:
                f0 = max(fz[0], 0.0)
                f1 = max(fz[1], 0.0)
                f2 = max(fz[2], 0.0)
                f3 = max(fz[3], 0.0)
                df0 = dfz[0, d] if fz[0] > 0.0 else 0.0
                df1 = dfz[1, d] if fz[1] > 0.0 else 0.0
                df2 = dfz[2, d] if fz[2] > 0.0 else 0.0
                df3 = dfz[3, d] if fz[3] > 0.0 else 0.0
                tot = f0 + f1 + f2 + f3
                den = max(tot, 1e-9)
                dden = (df0 + df1 + df2 + df3) if tot > 1e-9 else 0.0
                share = (f0 + f1) / den
                dshare = (df0 + df1 - share * dden) / den
                fsum = fx[0] + fx[1] + fx[2] + fx[3]
                dfsum = dfx[0, d] + dfx[1, d] + dfx[2, d] + dfx[3, d]
                r = (dfx[0, d] + dfx[1, d] - dshare * fsum - share * dfsum) / mgd
            else:
                dtf = (dfx[0, d] + dfx[1, d]) * par[WR + 0]
                dtr = (dfx[2, d] + dfx[3, d]) * par[WR + 2]
                r = (dtf - dflt[2] * (dtf + dtr)) / (mgd * par[WR + 0])
            _put(JX, RV, RC, k, d, row, r)


@njit
def _put(JX, RV, RC, k, d, row, value):
    """Store ∂R_row along direction d: a column of JX (d < k), RV (d = k) or RC (d = k + 1)."""
    if d < k:
        JX[row, d] = value
    elif d == k:
        RV[row] = value
    else:
        RC[row] = value




@njit
def trim_eval(X, V, C, CI, PAR, TFP, TRP, side, kappa_idx, dint, dflt, compliant, h, want_jac, F, J, counts):
    """Trim residuals F (n, k) of the unknowns X (n, k) at speeds V and curvatures C of cars CI (rows of PAR),
    and with ``want_jac`` the Jacobians J (n, k, k) = ∂F_i/∂x_j (analytic; compliant: forward differences with
    step h)."""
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
