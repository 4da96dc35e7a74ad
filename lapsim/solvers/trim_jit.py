# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True, infer_types=True
"""Compiled trim residuals and Jacobians of the steady-state cornering model (Cython pure-Python mode).

The one implementation of the steady-state cornering model's equations (the trim residuals of
:meth:`lapsim.solvers.steady_state.CorneringModel.trim_residuals` and every channel of
:meth:`~lapsim.solvers.steady_state.CorneringModel.evaluate`, :func:`trim_detail`) as one compiled kernel over
a batch of rows, with any tire model (:func:`lapsim.tires.tire_jit.tire_point`: the packed tire row's model id picks
the Magic Formula, friction, Fiala or linear tire).  The equations are those of
``docs/physics-cornering.md`` (seed 000 eq. 4.52–4.55 wheel kinematics, 4.63 force transformation, 4.70 yaw
moment).

**Analytic Jacobian** (rigid models, :func:`eval_jac`): forward mode along the directions (δ, β, κ_driven..., v,
c) through the chain, per wheel i:

* u_x,i = cos β − c·y_i, u_y,i = sin β + c·x_i, θ_i = atan2(u_y, u_x): ∂θ = (u_x ∂u_y − u_y ∂u_x)/(u_x² + u_y²);
* a_y = v²c cos β, a_x = −v²c sin β; F_z,i = c0 + c_v2 v² + c_ax a_x + c_ay a_y; γ_i = γ0 + k_γ,i·k_roll·a_y;
* front road-wheel angles δ_i = δ + A(δ_i,full − δ) + toe, δ_i,full = atan2(L tan δ, L ∓ ½t tan δ), so
  ∂δ_i,full/∂δ = (1 + tan²δ)·L² / ((L ∓ ½t tan δ)² + (L tan δ)²);
* α_i = δ_i − θ_i, κ_i the driven wheel's unknown; (F_x, F_y, M_z)_i and their 3 × 4 partial derivatives from
  one tire call per wheel (:func:`lapsim.tires.tire_jit.tire_point_d`; the Magic Formula's ≈ 1.3 × a plain call);
* the assembly of :func:`_residuals` differentiated term by term (rolling resistance through max(F_z, 0), the
  force rotation by δ_i, the drag, the differential and axle-split residuals on the branch their max/min/clip
  take).

The residuals are computed by the same functions as the residual-only evaluation (bit for bit the same), and
∂R/∂v, ∂R/∂c come with them (the fold search's ∂R/∂u column, exact).  Where the model is not smooth (a clip, a
clamp, a lifted wheel) this is the derivative of the branch the value takes.  The forward difference it replaced
cost 12 tire calls per state on a rear-driven car (+ 4 for ∂R/∂u) and had a truncation error of up to ≈ 1e-5
relative.  Compliant models (their steer and camber are a fixed point of the forces) keep the forward difference
with step :data:`lapsim.solvers.steady_state._FD_STEP`, each perturbed state evaluated in full.

The per-state functions (:func:`state`, :func:`residuals`, :func:`eval_one`, :func:`eval_jac`, ...) are C
functions without the GIL declared in ``trim_jit.pxd`` for the fold search (``lapsim.solvers.fold_jit``);
:func:`trim_eval` and :func:`trim_newton` are the Python entry points (their loops release the GIL), and
:func:`eval_jac` is callable from Python too.  ``LAPSIM_JIT=0`` runs this source as Python (the same numbers).
"""

import math

import cython
import numpy as np
from cython.cimports.libc.math import atan2, cos, fabs, isfinite, sin, sqrt, tan

if cython.compiled:
    from cython.cimports.lapsim.numerics_jit import SINGULAR, dense_solve
    from cython.cimports.lapsim.tires.tire_jit import tire_point, tire_point_d
else:
    from lapsim.numerics_jit import SINGULAR, dense_solve
    from lapsim.tires.tire_jit import tire_point, tire_point_d

_NAN = math.nan
#: The largest number of unknowns (δ, β and a slip ratio per driven wheel) the kernels' fixed scratch holds.
K_MAX = 8

# ---- the packed per-car parameter row (CorneringModel._jit_pack) ---------------------------------------------
# (C variables of the compiled module, declared in trim_jit.pxd; fold_jit cimports them)
M, L, A_CG, B_CG, MG, TF, ACK, Q_CD, ROLL_F, ROLL_R = range(10)
_VEC = ("xw", "yw", "toe", "gamma0", "roll_camber", "crr", "k_toe_fy", "k_toe_fx", "k_toe_mz", "k_cam_fy", "wr",
        "lm_c0", "lm_c_v2", "lm_c_ax", "lm_c_ay")
XW, YW, TOE, GAMMA0, ROLL_CAMBER, CRR, K_TOE_FY, K_TOE_FX, K_TOE_MZ, K_CAM_FY, WR, LM_C0, LM_C_V2, LM_C_AX, \
    LM_C_AY = (10 + 4 * i for i in range(len(_VEC)))
#: the path-tangential acceleration a_t (m/s², + speeding up) the trim holds (CorneringModel.a_t; 0: steady)
AT = 10 + 4 * len(_VEC)
N_PAR = AT + 1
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
    row[AT] = float(getattr(model, "a_t", 0.0))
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


def new_bufs(k):
    """Work arrays of the kernels that evaluate states (:func:`eval_one`, :func:`eval_jac`), allocated once per
    batch: W (17, 4) the per-wheel values (rows fz, kap, th, gam, dw0, ux, uy, dw, alpha, gm, fx, fy, mz, u, the
    compliance steer ds and camber dg, then the scalars f_t, f_n, m_z, drag of :func:`residuals`), CS
    (2, 4) cos/sin of the road-wheel angles, XK (4, k) a perturbed state, its residuals and ∂R/∂v, ∂R/∂c where the
    caller does not want them, JB (11, 4, k + 2) per wheel and direction (the k unknowns, v, c) the sensitivities
    of :func:`eval_jac`, D (3, 4) a tire's partial derivatives.  Passed to the kernels as ``*bufs``."""
    if not 0 < k <= K_MAX:
        raise ValueError(f"trim kernels: {k} unknowns, at most {K_MAX} supported")
    return (np.empty((17, 4)), np.empty((2, 4)), np.empty((4, k)), np.zeros((11, 4, k + 2)), np.empty((3, 4)))


# ---- the kernels (C functions without the GIL when compiled) -------------------------------------------------
@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _steer(delta: cython.double, par: cython.const[cython.double][::1], dw0: cython.double[::1]) -> cython.void:
    """Road-wheel angles of the front wheels for the reference steer δ (CorneringModel._steer_angles)."""
    t = tan(delta)
    ll = par[L]
    h = par[TF] / 2
    lt = ll * t
    ht = h * t
    left_full = atan2(lt, ll - ht)
    right_full = atan2(lt, ll + ht)
    ack = par[ACK]
    dw0[0] = delta + ack * (left_full - delta) + par[TOE + 0]
    dw0[1] = delta + ack * (right_full - delta) + par[TOE + 1]


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _accel(v2: cython.double, c: cython.double, cb: cython.double, sb: cython.double,
           par: cython.const[cython.double][::1]) -> tuple[cython.double, cython.double, cython.double, cython.double]:
    """(a_y, a_x, roll_front, roll_rear) of a state: a_y = a_t sin β + v²c cos β, a_x = a_t cos β − v²c sin β
    (m/s², vehicle axes; a_t = par[AT] the acceleration along the path, 0 in a steady state), the roll angles
    (rad) of the load model per unit a_y.  (∂/∂β: ∂a_y = a_x, ∂a_x = −a_y for any a_t.)"""
    v2c = v2 * c
    at = par[AT]
    if at == 0.0:
        ay = v2c * cb
        return ay, -v2c * sb, par[ROLL_F] * ay, par[ROLL_R] * ay
    ay = at * sb + v2c * cb
    return ay, at * cb - v2c * sb, par[ROLL_F] * ay, par[ROLL_R] * ay


def wheel_inputs(x: cython.const[cython.double][::1], v: cython.double, c: cython.double,
                 par: cython.const[cython.double][::1], fz: cython.double[::1], kap: cython.double[::1],
                 th: cython.double[::1], gam: cython.double[::1], dw0: cython.double[::1], ux: cython.double[::1],
                 uy: cython.double[::1]) -> tuple[cython.double, cython.double, cython.double]:
    """Loads fz (N), kinematic slip-angle offsets θ (rad), inclinations gam (rad), rigid road-wheel angles dw0
    (rad) and the wheel-velocity directions ux, uy (1) of one state (CorneringModel.evaluate up to the tire
    call), each (4,); x the unknowns (k,) [δ, β, κ...], v (m/s), c (1/m), par the car row (N_PAR,).  ``kap``
    is not touched.  Returns (cos β, sin β, v²)."""
    delta = x[0]
    beta = x[1]
    cb = cos(beta)
    sb = sin(beta)
    i: cython.Py_ssize_t
    for i in range(4):
        ux[i] = cb - c * par[YW + i]
        uy[i] = sb + c * par[XW + i]
        th[i] = atan2(uy[i], ux[i])
    v2 = v * v
    ay, ax, roll_f, roll_r = _accel(v2, c, cb, sb, par)
    for i in range(4):
        fz[i] = par[LM_C0 + i] + par[LM_C_V2 + i] * v * v + par[LM_C_AX + i] * ax + par[LM_C_AY + i] * ay
        roll = roll_f if i < 2 else roll_r
        gam[i] = par[GAMMA0 + i] + par[ROLL_CAMBER + i] * roll
    _steer(delta, par, dw0)     # Ackermann blend (CorneringModel._steer_angles)
    dw0[2] = 0.0 + par[TOE + 2]
    dw0[3] = 0.0 + par[TOE + 3]
    return cb, sb, v2


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _tire(tf: cython.const[cython.double][::1], tr: cython.const[cython.double][::1],
          side: cython.const[cython.double][::1], w: cython.Py_ssize_t, fz: cython.double, kappa: cython.double,
          alpha: cython.double, gamma: cython.double,
          counts: cython.longlong[:, ::1]) -> tuple[cython.double, cython.double, cython.double]:
    if w < 2:
        return tire_point(tf, fz, kappa, alpha, gamma, side[w], counts[0])
    return tire_point(tr, fz, kappa, alpha, gamma, side[w], counts[1])


def state(x: cython.const[cython.double][::1], v: cython.double, c: cython.double,
          par: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1],
          n_drv: cython.Py_ssize_t, tf: cython.const[cython.double][::1], tr: cython.const[cython.double][::1],
          side: cython.const[cython.double][::1], compliant: cython.bint, counts: cython.longlong[:, ::1],
          W: cython.double[:, ::1]) -> tuple[cython.double, cython.double, cython.double]:
    """Tire forces of one state into W's rows fx, fy, mz (N, N, N m; and dw, alpha, gm the wheel angles, rad),
    from the unknowns x (k,) at speed v (m/s) and curvature c (1/m); tf, tr the packed front/rear tires, side
    (4,) +1 left / −1 right, counts (2, 5) int64 the front/rear clip events, W (17, 4) of :func:`new_bufs`.
    Returns (cos β, sin β, v²)."""
    fz: cython.double[::1] = W[0]
    kap: cython.double[::1] = W[1]
    th: cython.double[::1] = W[2]
    gam: cython.double[::1] = W[3]
    dw0: cython.double[::1] = W[4]
    ux: cython.double[::1] = W[5]
    uy: cython.double[::1] = W[6]
    dw: cython.double[::1] = W[7]
    alpha: cython.double[::1] = W[8]
    gm: cython.double[::1] = W[9]
    fx: cython.double[::1] = W[10]
    fy: cython.double[::1] = W[11]
    mz: cython.double[::1] = W[12]
    cb, sb, v2 = wheel_inputs(x, v, c, par, fz, kap, th, gam, dw0, ux, uy)
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    for i in range(4):
        kap[i] = 0.0
    for j in range(n_drv):
        kap[kappa_idx[j]] = x[2 + j]
    if not compliant:
        for i in range(4):
            dw[i] = dw0[i] + 0.0
            alpha[i] = dw[i] - th[i]
            gm[i] = gam[i] + 0.0
            W[14, i] = 0.0
            W[15, i] = 0.0
            fx[i], fy[i], mz[i] = _tire(tf, tr, side, i, fz[i], kap[i], alpha[i], gm[i], counts)
        return cb, sb, v2
    # compliance: forces -> steer and camber changes -> forces, a fixed point (at most 8 passes, per element)
    ds = cython.declare(cython.double[4])
    dg = cython.declare(cython.double[4])
    ns = cython.declare(cython.double[4])
    ng = cython.declare(cython.double[4])
    for i in range(4):
        ds[i] = 0.0
        dg[i] = 0.0
    it: cython.int
    for it in range(8):
        for i in range(4):
            dw[i] = dw0[i] + ds[i]
            alpha[i] = dw[i] - th[i]
            fx[i], fy[i], mz[i] = _tire(tf, tr, side, i, fz[i], kap[i], alpha[i], gam[i] + dg[i], counts)
        c1 = 0.0
        c2 = 0.0
        for i in range(4):
            ns[i] = -par[K_TOE_FY + i] * fy[i] + par[K_TOE_MZ + i] * mz[i] + side[i] * par[K_TOE_FX + i] * fx[i]
            ng[i] = par[K_CAM_FY + i] * fy[i]
            c1 = max(c1, fabs(ns[i] - ds[i]))
            c2 = max(c2, fabs(ng[i] - dg[i]))
        # (Python's max: a NaN change after a finite one is not taken, as in the numba kernel this replaced)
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
        W[14, i] = ds[i]
        W[15, i] = dg[i]
        fx[i], fy[i], mz[i] = _tire(tf, tr, side, i, fz[i], kap[i], alpha[i], gm[i], counts)
    return cb, sb, v2


def cos_sin(dw: cython.double[::1], cs: cython.double[:, ::1]) -> cython.void:
    """cs[0, i], cs[1, i] = cos, sin of the road-wheel angles dw[i] (rad), i < 4."""
    i: cython.Py_ssize_t
    for i in range(4):
        cs[0, i] = cos(dw[i])
        cs[1, i] = sin(dw[i])


def residuals(v: cython.double, c: cython.double, par: cython.const[cython.double][::1],
              dint: cython.const[cython.longlong][::1], dflt: cython.const[cython.double][::1], cb: cython.double,
              sb: cython.double, v2: cython.double, W: cython.double[:, ::1], cs: cython.double[:, ::1],
              out: cython.double[::1]) -> cython.void:
    """The trim residuals ``out`` (k,) of one state from its tire forces (the force sums in vehicle axes with
    rolling resistance and drag, the yaw moment, the drive distribution): W (17, 4) as :func:`state` left it (row u receives the wheel
    speeds, m/s), ``cs`` the cos/sin of the road-wheel angles (:func:`cos_sin`), dint (8,) int64 and dflt (4,)
    of :func:`pack_drive`."""
    piece = cython.declare(cython.double[2])
    piece[0] = 2.0
    piece[1] = 2.0
    _residuals_p(v, c, par, dint, dflt, cb, sb, v2, W, cs, out, piece, False)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _residuals_p(v: cython.double, c: cython.double, par: cython.const[cython.double][::1],
                 dint: cython.const[cython.longlong][::1], dflt: cython.const[cython.double][::1], cb: cython.double,
                 sb: cython.double, v2: cython.double, W: cython.double[:, ::1], cs: cython.double[:, ::1],
                 out: cython.double[::1], piece: cython.p_double, record: cython.bint) -> cython.void:
    """:func:`residuals` with the limited-slip clip's piece per driven-axle slot: ``record`` writes the piece
    the state is on into ``piece`` (+1 clipped at +cap, −1 at −cap, 0 locked); else a piece of −1, 0 or +1 is
    taken whatever the state (a value ≥ 2: free).  The forward-difference Jacobian of compliant models evaluates
    its perturbations on the piece of the state (a generalized Jacobian, as the analytic one): on the same piece the values are those of the free clip bit for bit."""
    sfx = 0.0
    sfy = 0.0
    mzt = 0.0
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    for i in range(4):
        cd = cs[0, i]
        sd = cs[1, i]
        fxt = W[10, i] - par[CRR + i] * max(W[0, i], 0.0)
        FX = fxt * cd - W[11, i] * sd
        FY = fxt * sd + W[11, i] * cd
        sfx += FX
        sfy += FY
        mzt += par[XW + i] * FY - par[YW + i] * FX + W[12, i]
        W[13, i] = v * (W[5, i] * cd + W[6, i] * sd)
    drag = par[Q_CD] * v2
    f_t = sfx * cb + sfy * sb - drag
    f_n = -sfx * sb + sfy * cb
    W[16, 0] = f_t
    W[16, 1] = f_n
    W[16, 2] = mzt
    W[16, 3] = drag
    m = par[M]
    mg_ = par[MG]
    out[0] = (f_n - m * v * v * c) / mg_
    out[1] = (f_t - m * par[AT]) / mg_
    out[2] = mzt / (mg_ * par[L])
    g = dflt[3]
    mgd = m * g
    k: cython.Py_ssize_t = 3
    slot: cython.Py_ssize_t
    r: cython.double
    for slot in range(2):
        mode = dint[5 + slot]
        if mode < 0:
            continue
        i = 2 * slot
        j = i + 1
        rad = par[WR + i]
        dT = (W[10, i] - W[10, j]) * rad
        s = ((1.0 + W[1, i]) * W[13, i] - (1.0 + W[1, j]) * W[13, j]) / max(v, 1e-6)
        scale = mgd * rad
        if mode == 0:
            r = dT / scale
        elif mode == 1:
            r = s
        else:
            tbr = dflt[0]
            cap = dflt[1] + (tbr - 1.0) / (tbr + 1.0) * fabs((W[10, i] + W[10, j]) * rad)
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
            f0 = max(W[0, 0], 0.0)
            f1 = max(W[0, 1], 0.0)
            f2 = max(W[0, 2], 0.0)
            f3 = max(W[0, 3], 0.0)
            share = (f0 + f1) / max(f0 + f1 + f2 + f3, 1e-9)
            ff = W[10, 0] + W[10, 1]
            out[k] = (ff - share * (W[10, 0] + W[10, 1] + W[10, 2] + W[10, 3])) / mgd
        else:
            tfq = (W[10, 0] + W[10, 1]) * par[WR + 0]
            trq = (W[10, 2] + W[10, 3]) * par[WR + 2]
            out[k] = (tfq - dflt[2] * (tfq + trq)) / (mgd * par[WR + 0])


def eval_one(x: cython.const[cython.double][::1], v: cython.double, c: cython.double,
             par: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1],
             n_drv: cython.Py_ssize_t, TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1],
             side: cython.const[cython.double][::1], compliant: cython.bint, dint: cython.const[cython.longlong][::1],
             dflt: cython.const[cython.double][::1], h: cython.double, counts: cython.longlong[:, ::1],
             f: cython.double[::1], jac: cython.double[:, ::1], want_jac: cython.bint, W: cython.double[:, ::1],
             CS: cython.double[:, ::1], XK: cython.double[:, ::1], JB: cython.double[:, :, ::1],
             D: cython.double[:, ::1]) -> cython.void:
    """Residuals f (k,) and, with ``want_jac``, the Jacobian jac (k, k) of one state x (k,) at speed v (m/s) and
    curvature c (1/m): analytic for rigid models (:func:`eval_jac`), the forward difference with step h for
    compliant ones (every force feeds every wheel's steer and camber; each perturbed state is evaluated in
    full).  ``W`` ... ``D``: :func:`new_bufs`."""
    if want_jac and not compliant:
        eval_jac(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, dint, dflt, counts, f, jac, XK[2], XK[3],
                 W, CS, XK, JB, D)
        return
    _eval_fd(x, v, c, x.shape[0], kappa_idx[0:0], 1.0, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt,
             h, counts, f, jac, want_jac, W, CS, XK)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _eval_fd(x: cython.const[cython.double][::1], v: cython.double, c: cython.double, m: cython.Py_ssize_t,
             sel: cython.const[cython.longlong][::1], sg: cython.double, par: cython.const[cython.double][::1],
             kappa_idx: cython.const[cython.longlong][::1], n_drv: cython.Py_ssize_t,
             TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1],
             side: cython.const[cython.double][::1], compliant: cython.bint, dint: cython.const[cython.longlong][::1],
             dflt: cython.const[cython.double][::1], h: cython.double, counts: cython.longlong[:, ::1],
             f: cython.double[::1], jac: cython.double[:, ::1], want_jac: cython.bint, W: cython.double[:, ::1],
             CS: cython.double[:, ::1], XK: cython.double[:, ::1]) -> cython.void:
    """Residuals f (k,) of the state s = (x (k,), v, c) and, with ``want_jac``, forward-difference columns
    jac[:, j] = (R(s + h·e_d) − f)/h, j < m, each perturbed state evaluated in full on the limited-slip pieces of
    s (:func:`_residuals_p`): direction d = j (the unknowns x; ``sel`` empty) or d = sel[j] of the extended state
    [x..., v, c] (sel (m,) int64; the speed stepped by sg·h: sg = −1 where v = |s_v| of a negative s_v)."""
    cb, sb, v2 = state(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, counts, W)
    cos_sin(W[7], CS)
    piece = cython.declare(cython.double[2])
    piece[0] = 2.0
    piece[1] = 2.0
    _residuals_p(v, c, par, dint, dflt, cb, sb, v2, W, CS, f, piece, True)
    if not want_jac:
        return
    xp: cython.double[::1] = XK[0]
    rp: cython.double[::1] = XK[1]
    k = x.shape[0]
    j: cython.Py_ssize_t
    q: cython.Py_ssize_t
    d: cython.Py_ssize_t
    for j in range(m):
        d = j if sel.shape[0] == 0 else sel[j]
        for q in range(k):
            xp[q] = x[q] + 0.0
        vp = v
        cp = c
        if d < k:
            xp[d] = x[d] + h
        elif d == k:
            vp = v + sg * h
        else:
            cp = c + h
        cb2, sb2, v22 = state(xp, vp, cp, par, kappa_idx, n_drv, TFP, TRP, side, compliant, counts, W)
        cos_sin(W[7], CS)
        _residuals_p(vp, cp, par, dint, dflt, cb2, sb2, v22, W, CS, rp, piece, False)
        for q in range(k):
            jac[q, j] = (rp[q] - f[q]) / h


def eval_jac(x: cython.const[cython.double][::1], v: cython.double, c: cython.double,
             par: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1],
             n_drv: cython.Py_ssize_t, TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1],
             side: cython.const[cython.double][::1], dint: cython.const[cython.longlong][::1],
             dflt: cython.const[cython.double][::1], counts: cython.longlong[:, ::1], f: cython.double[::1],
             JX: cython.double[:, ::1], RV: cython.double[::1], RC: cython.double[::1], W: cython.double[:, ::1],
             cs: cython.double[:, ::1], XK: cython.double[:, ::1], JB: cython.double[:, :, ::1],
             D: cython.double[:, ::1]) -> cython.void:
    """Residuals f (k,) of the rigid model at x (k,), speed v (m/s), curvature c (1/m) (bit for bit
    :func:`eval_one`'s), their Jacobian JX (k, k) = ∂R/∂x and the columns RV = ∂R/∂v (s/m), RC = ∂R/∂c (m), each
    (k,); ``W`` ... ``D`` of :func:`new_bufs` (``*bufs``).

    Forward mode along the directions d = (δ, β, κ_driven..., v, c) (module docstring, **Analytic Jacobian**):
    the tire inputs' sensitivities, each wheel's tire once with its partial derivatives
    (:func:`lapsim.tires.tire_jit.tire_point_d`), then :func:`residuals` differentiated term by term."""
    fz: cython.double[::1] = W[0]
    kap: cython.double[::1] = W[1]
    th: cython.double[::1] = W[2]
    gam: cython.double[::1] = W[3]
    dw0: cython.double[::1] = W[4]
    ux: cython.double[::1] = W[5]
    uy: cython.double[::1] = W[6]
    dw: cython.double[::1] = W[7]
    alpha: cython.double[::1] = W[8]
    gm: cython.double[::1] = W[9]
    fx: cython.double[::1] = W[10]
    fy: cython.double[::1] = W[11]
    mz: cython.double[::1] = W[12]
    u: cython.double[::1] = W[13]
    dfz: cython.double[:, ::1] = JB[0]
    dkap: cython.double[:, ::1] = JB[1]
    dal: cython.double[:, ::1] = JB[2]
    dgam: cython.double[:, ::1] = JB[3]
    dux: cython.double[:, ::1] = JB[4]
    duy: cython.double[:, ::1] = JB[5]
    dfx: cython.double[:, ::1] = JB[6]
    dfy: cython.double[:, ::1] = JB[7]
    dmz: cython.double[:, ::1] = JB[8]
    dw_d: cython.double[:, ::1] = JB[9]
    du: cython.double[:, ::1] = JB[10]
    d: cython.Py_ssize_t
    i: cython.Py_ssize_t
    ic: cython.Py_ssize_t
    iv: cython.Py_ssize_t
    j: cython.Py_ssize_t
    k: cython.Py_ssize_t
    nd: cython.Py_ssize_t
    row: cython.Py_ssize_t
    slot: cython.Py_ssize_t
    t2: cython.Py_ssize_t
    mode: cython.longlong
    cython.declare(a_a=cython.double, a_fz=cython.double, a_g=cython.double, a_k=cython.double, ack=cython.double)
    cython.declare(arg=cython.double, ax=cython.double, ay=cython.double, cap=cython.double, cax=cython.double)
    cython.declare(cay=cython.double, cb=cython.double, cd=cython.double, dFX=cython.double, dFY=cython.double)
    cython.declare(dT=cython.double, dax_b=cython.double, dax_c=cython.double, dax_v=cython.double)
    cython.declare(day_b=cython.double)
    cython.declare(day_c=cython.double, day_v=cython.double, dcap=cython.double, dcb=cython.double, dcc=cython.double)
    cython.declare(dcd=cython.double, dclip=cython.double, dden=cython.double, ddrag=cython.double, ddt=cython.double)
    cython.declare(ddw=cython.double, den=cython.double, den_l=cython.double, den_r=cython.double, df0=cython.double)
    cython.declare(df1=cython.double, df2=cython.double, df3=cython.double, dfn=cython.double, dfsum=cython.double)
    cython.declare(dft=cython.double, dfull_l=cython.double, dfull_r=cython.double, dfxt=cython.double)
    cython.declare(dlo=cython.double)
    cython.declare(dmzt=cython.double, ds=cython.double, dsb=cython.double, dsd=cython.double, dsfx=cython.double)
    cython.declare(dsfy=cython.double, dshare=cython.double, dtf=cython.double, dth=cython.double, dtr=cython.double)
    cython.declare(dvv=cython.double, dvv_=cython.double, f0=cython.double, f1=cython.double, f2=cython.double)
    cython.declare(f3=cython.double, fsum=cython.double, fxt=cython.double, g=cython.double, h=cython.double)
    cython.declare(kb=cython.double)
    cython.declare(kr=cython.double, ll=cython.double, lo=cython.double, lt=cython.double, m=cython.double)
    cython.declare(mg_=cython.double)
    cython.declare(mgd=cython.double, r=cython.double, r0=cython.double, r1=cython.double, r2=cython.double)
    cython.declare(rad=cython.double)
    cython.declare(s=cython.double, sb=cython.double, scale=cython.double, sd=cython.double, sec2=cython.double)
    cython.declare(sfx=cython.double, sfxa=cython.double, sfy=cython.double, share=cython.double, t=cython.double)
    cython.declare(tbr=cython.double, tot=cython.double, v2=cython.double, vv=cython.double)
    k = x.shape[0]
    nd = k + 2
    iv = k          # direction of v
    ic = k + 1      # direction of c
    cb, sb, v2 = wheel_inputs(x, v, c, par, fz, kap, th, gam, dw0, ux, uy)
    for i in range(4):
        kap[i] = 0.0
    for j in range(n_drv):
        kap[kappa_idx[j]] = x[2 + j]
    # ---- the sensitivities of the tire inputs
    ay, ax, roll_f_, roll_r_ = _accel(v2, c, cb, sb, par)
    # (d ay, d ax) per direction: β, v, c (zero for δ and κ)
    day_b, dax_b = ax, -ay
    day_v, dax_v = 2.0 * v * c * cb, -2.0 * v * c * sb
    day_c, dax_c = v2 * cb, -v2 * sb
    t = tan(x[0])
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
        for t2 in range(2):
            d = 1 if t2 == 0 else ic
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
        gm[i] = gam[i] + 0.0
        if i < 2:
            fx[i], fy[i], mz[i] = tire_point_d(TFP, fz[i], kap[i], alpha[i], gm[i], side[i], counts[0], D)
        else:
            fx[i], fy[i], mz[i] = tire_point_d(TRP, fz[i], kap[i], alpha[i], gm[i], side[i], counts[1], D)
        for d in range(nd):
            a_fz = dfz[i, d]
            a_k = dkap[i, d]
            a_a = dal[i, d]
            a_g = dgam[i, d]
            dfx[i, d] = D[0, 0] * a_fz + D[0, 1] * a_k + D[0, 2] * a_a + D[0, 3] * a_g
            dfy[i, d] = D[1, 0] * a_fz + D[1, 1] * a_k + D[1, 2] * a_a + D[1, 3] * a_g
            dmz[i, d] = D[2, 0] * a_fz + D[2, 1] * a_k + D[2, 2] * a_a + D[2, 3] * a_g
    cos_sin(dw, cs)
    residuals(v, c, par, dint, dflt, cb, sb, v2, W, cs, f)
    # ---- the assembly, differentiated (residuals term by term)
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


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _put(JX: cython.double[:, ::1], RV: cython.double[::1], RC: cython.double[::1], k: cython.Py_ssize_t,
         d: cython.Py_ssize_t, row: cython.Py_ssize_t, value: cython.double) -> cython.void:
    """Store ∂R_row along direction d: a column of JX (d < k), RV (d = k) or RC (d = k + 1)."""
    if d < k:
        JX[row, d] = value
    elif d == k:
        RV[row] = value
    else:
        RC[row] = value


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def sel_eval(z: cython.const[cython.double][::1], base: cython.const[cython.double][::1],
             sel: cython.const[cython.longlong][::1], rsel: cython.const[cython.longlong][::1], absv: cython.bint,
             par: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1],
             n_drv: cython.Py_ssize_t, TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1],
             side: cython.const[cython.double][::1], compliant: cython.bint, dint: cython.const[cython.longlong][::1],
             dflt: cython.const[cython.double][::1], h: cython.double, counts: cython.longlong[:, ::1],
             f: cython.double[::1], jac: cython.double[:, ::1], want_jac: cython.bint, W: cython.double[:, ::1],
             CS: cython.double[:, ::1], XK: cython.double[:, ::1], JB: cython.double[:, :, ::1],
             D: cython.double[:, ::1], S: cython.double[:, ::1], SJ: cython.double[:, ::1]) -> cython.void:
    """A reduced system of the trim equations (the MMD's, :mod:`lapsim.solvers.mmd`): the extended state
    s = base (k + 2,) [δ, β, κ_driven..., v, c] with s[sel] = z (m,) the unknowns (the speed v = |s_v| with
    ``absv``), residuals f (m,) = R[rsel] and, with ``want_jac``, jac (m, m) = ∂R[rsel]/∂s[sel] -- the columns
    of :func:`eval_jac` (rigid: JX, ∂R/∂v, ∂R/∂c) or forward differences (compliant, :func:`_eval_fd`).
    ``W`` ... ``D``: :func:`new_bufs` (k); S (4, k + 2), SJ (k, k + 2) scratch."""
    kf = base.shape[0] - 2
    m = sel.shape[0]
    sx: cython.double[::1] = S[0]
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    q: cython.Py_ssize_t
    d: cython.Py_ssize_t
    ri: cython.Py_ssize_t
    for q in range(kf + 2):
        sx[q] = base[q]
    for j in range(m):
        sx[sel[j]] = z[j]
    v = sx[kf]
    sg = 1.0
    if absv and v < 0.0:
        v = -v
        sg = -1.0
    c = sx[kf + 1]
    r: cython.double[::1] = S[1, 0:kf]
    rigid: cython.bint = want_jac and not compliant
    if rigid:
        eval_jac(sx[0:kf], v, c, par, kappa_idx, n_drv, TFP, TRP, side, dint, dflt, counts, r, SJ, S[2, 0:kf],
                 S[3, 0:kf], W, CS, XK, JB, D)
    else:
        _eval_fd(sx[0:kf], v, c, m, sel, sg, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts,
                 r, SJ, want_jac, W, CS, XK)
    for i in range(m):
        ri = rsel[i]
        f[i] = r[ri]
        if not want_jac:
            continue
        for j in range(m):
            d = sel[j]
            if not rigid:
                jac[i, j] = SJ[ri, j]
            elif d < kf:
                jac[i, j] = SJ[ri, d]
            elif d == kf:
                jac[i, j] = sg * S[2, ri]
            else:
                jac[i, j] = S[3, ri]


def trim_eval(X: cython.const[cython.double][:, ::1], V: cython.const[cython.double][::1],
              C: cython.const[cython.double][::1], CI: cython.const[cython.longlong][::1],
              PAR: cython.const[cython.double][:, ::1], TFP: cython.const[cython.double][::1],
              TRP: cython.const[cython.double][::1], side: cython.const[cython.double][::1],
              kappa_idx: cython.const[cython.longlong][::1], dint: cython.const[cython.longlong][::1],
              dflt: cython.const[cython.double][::1], compliant: cython.bint, h: cython.double, want_jac: cython.bint,
              F: cython.double[:, ::1], J: cython.double[:, :, ::1], counts: cython.longlong[:, ::1]):
    """Trim residuals F (n, k) of the unknowns X (n, k) [δ (rad), β (rad), κ_driven...] at speeds V (n,) (m/s) and
    curvatures C (n,) (1/m) of cars CI (n,) int64 (rows of PAR (ncar, N_PAR)), and with ``want_jac`` the
    Jacobians J (n, k, k) = ∂F_i/∂x_j (analytic; compliant: forward differences with step h; J may be (0, k, k)
    without).  TFP, TRP: ``tire_jit.pack`` of the front/rear tire (any model); side (4,); kappa_idx (n_driven,) int64 the
    driven wheels; dint, dflt: :func:`pack_drive`; counts (2, 5) int64 receives the front/rear clip events.
    Runs without the GIL."""
    n = X.shape[0]
    k = X.shape[1]
    n_drv: cython.Py_ssize_t = dint[0]
    W, CS, XK, JB, D = new_bufs(k)
    jac_a = np.empty((k, k))
    Wv: cython.double[:, ::1] = W
    CSv: cython.double[:, ::1] = CS
    XKv: cython.double[:, ::1] = XK
    JBv: cython.double[:, :, ::1] = JB
    Dv: cython.double[:, ::1] = D
    jac: cython.double[:, ::1] = jac_a
    e: cython.Py_ssize_t
    with cython.nogil:
        for e in range(n):
            if want_jac:    # (not a conditional expression of two memoryviews: Cython's acquisition count)
                eval_one(X[e], V[e], C[e], PAR[CI[e]], kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h,
                         counts, F[e], J[e], True, Wv, CSv, XKv, JBv, Dv)
            else:
                eval_one(X[e], V[e], C[e], PAR[CI[e]], kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h,
                         counts, F[e], jac, False, Wv, CSv, XKv, JBv, Dv)


#: Per-wheel rows of :func:`trim_detail`'s output DW (n, N_DETAIL_W, 4) and its scalars DS (n, N_DETAIL_S).
DETAIL_W = ("fz", "kappa", "fx", "fy", "mz", "alpha", "gamma", "steer", "u", "d_steer", "d_gamma")
DETAIL_S = ("f_t", "f_n", "m_z", "drag", "ay", "ax", "roll_f", "roll_r")
#: the W row (:func:`new_bufs`) of each DETAIL_W entry
_DETAIL_ROWS = (0, 1, 10, 11, 12, 8, 9, 7, 13, 14, 15)


def trim_detail(X: cython.const[cython.double][:, ::1], V: cython.const[cython.double][::1],
                C: cython.const[cython.double][::1], CI: cython.const[cython.longlong][::1],
                PAR: cython.const[cython.double][:, ::1], TFP: cython.const[cython.double][::1],
                TRP: cython.const[cython.double][::1], side: cython.const[cython.double][::1],
                kappa_idx: cython.const[cython.longlong][::1], dint: cython.const[cython.longlong][::1],
                dflt: cython.const[cython.double][::1], compliant: cython.bint, R: cython.double[:, ::1],
                DW: cython.double[:, :, ::1], DS: cython.double[:, ::1], counts: cython.longlong[:, ::1]):
    """Every channel of the states X (n, 2 + len(kappa_idx)) [δ (rad), β (rad), the slip ratios of the wheels
    kappa_idx (int64)] at speeds V (n,) (m/s), curvatures C (n,) (1/m) of cars CI (n,): the residuals R (n, k)
    (k of the drive dint: 3 + its distribution equations) and, from the same evaluation (:func:`state`,
    :func:`residuals`), per wheel DW (n, N_DETAIL_W, 4) rows :data:`DETAIL_W` -- F_z, κ, F_x, F_y (N), M_z (N m),
    α, γ, the road-wheel angle δ_i, the wheel's ground speed along its heading u (m/s), the compliance steer and
    camber (rad) -- and the scalars DS (n, N_DETAIL_S) :data:`DETAIL_S` -- the force along and normal to the path
    (drag included) f_t, f_n (N), the yaw moment m_z (N m), the drag (N), a_y, a_x (m/s²) and the roll angles
    (rad).  Other arguments as :func:`trim_eval`.  Runs without the GIL."""
    n = X.shape[0]
    k = R.shape[1]
    n_drv: cython.Py_ssize_t = kappa_idx.shape[0]
    W, CS, XK, JB, D = new_bufs(k)
    Wv: cython.double[:, ::1] = W
    CSv: cython.double[:, ::1] = CS
    rows_a = np.array(_DETAIL_ROWS, dtype=np.int64)
    rows: cython.longlong[::1] = rows_a
    nrow: cython.Py_ssize_t = rows_a.shape[0]
    out_a = np.empty(K_MAX)
    out: cython.double[::1] = out_a
    e: cython.Py_ssize_t
    i: cython.Py_ssize_t
    q: cython.Py_ssize_t
    with cython.nogil:
        for e in range(n):
            par: cython.const[cython.double][::1] = PAR[CI[e]]
            cb, sb, v2 = state(X[e], V[e], C[e], par, kappa_idx, n_drv, TFP, TRP, side, compliant, counts, Wv)
            cos_sin(Wv[7], CSv)
            residuals(V[e], C[e], par, dint, dflt, cb, sb, v2, Wv, CSv, out)
            for q in range(k):
                R[e, q] = out[q]
            for q in range(nrow):
                for i in range(4):
                    DW[e, q, i] = Wv[rows[q], i]
            for i in range(4):
                DS[e, i] = Wv[16, i]
            ay, ax, roll_f, roll_r = _accel(v2, C[e], cb, sb, par)
            DS[e, 4] = ay
            DS[e, 5] = ax
            DS[e, 6] = roll_f
            DS[e, 7] = roll_r


def lm_step(J: cython.double[:, ::1], F: cython.double[::1], lam: cython.double,
            dx: cython.double[::1]) -> cython.void:
    """dx = −(JᵀJ + λ·(diag(JᵀJ) + 1e-12)·I)⁻¹ Jᵀ F (:func:`lapsim.numerics_jit.dense_solve`; the
    pseudo-inverse (numpy's, with the GIL) where a pivot is exactly zero).  k ≤ K_MAX (C scratch)."""
    k = F.shape[0]
    A = cython.declare(cython.double[64])       # (K_MAX, K_MAX), row-major, leading dimension K_MAX
    g = cython.declare(cython.double[8])
    Mm = cython.declare(cython.double[64])
    b = cython.declare(cython.double[8])
    y = cython.declare(cython.double[8])
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    r: cython.Py_ssize_t
    for i in range(k):
        gi = 0.0
        for r in range(k):
            gi += J[r, i] * F[r]
        g[i] = gi
        for j in range(k):
            s = 0.0
            for r in range(k):
                s += J[r, i] * J[r, j]
            A[i * 8 + j] = s
    for i in range(k):
        A[i * 8 + i] = A[i * 8 + i] + lam * (A[i * 8 + i] + 1e-12)
    for i in range(k):
        for j in range(k):
            Mm[i * 8 + j] = A[i * 8 + j]
        b[i] = g[i]
    if dense_solve(Mm, 8, b, y, k) == SINGULAR:
        with cython.gil:
            _pinv_step(A, g, k, dx)
        return
    for i in range(k):
        dx[i] = -y[i]                   # dx = −A⁻¹ g (a non-finite system gives its non-finite step)


@cython.cfunc
def _pinv_step(A: cython.p_double, g: cython.p_double, k: cython.Py_ssize_t, dx: cython.double[::1]):
    """dx = −pinv(A) g for :func:`lm_step`'s singular case (numpy's SVD pseudo-inverse; with the GIL)."""
    Ad = np.empty((k, k))
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    for i in range(k):
        for j in range(k):
            Ad[i, j] = A[i * 8 + j]
    Ap = np.linalg.pinv(Ad)
    for i in range(k):
        s = 0.0
        for j in range(k):
            s += Ap[i, j] * g[j]
        dx[i] = -s


def lm_trial(J: cython.double[:, ::1], F: cython.double[::1], lam: cython.double,
             step_max: cython.const[cython.double][::1], x: cython.double[::1], dx: cython.double[::1],
             xt: cython.double[::1]) -> cython.void:
    """The trial point xt = x + dx of a damped Newton iteration (:func:`trim_newton`, ``fold_jit.lm_trims``): the
    step dx of :func:`lm_step`, scaled down to the caps step_max (k,) where it exceeds them (a NaN step makes
    every component NaN)."""
    k = F.shape[0]
    q: cython.Py_ssize_t
    lm_step(J, F, lam, dx)
    scale = 0.0
    for q in range(k):
        r = fabs(dx[q]) / step_max[q]
        if r != r:
            scale = _NAN
            break
        if r > scale:
            scale = r
    if not (scale <= 1.0):          # dx / max(scale, 1) (a NaN scale makes every component NaN)
        for q in range(k):
            dx[q] = dx[q] / scale
    for q in range(k):
        xt[q] = x[q] + dx[q]


def lm_failed(lam: cython.double, lam_fail: cython.double, norm: cython.double, norm0: cython.double,
              conv: cython.bint, it: cython.int, stall_n: cython.int, stall_f: cython.double) -> cython.bint:
    """The failure test after iteration ``it`` of a damped Newton iteration: λ above lam_fail, a non-finite
    residual norm, or (stall_n ≥ 0) not converged after stall_n iterations with the norm above stall_f × the
    first one."""
    if lam > lam_fail or not isfinite(norm):
        return True
    return stall_n >= 0 and it + 1 >= stall_n and not conv and norm > stall_f * norm0


def absmax(f: cython.double[::1]) -> cython.double:
    """numpy's ``np.abs(f).max()`` (NaN if any element is NaN)."""
    mx = 0.0
    q: cython.Py_ssize_t
    for q in range(f.shape[0]):
        a = fabs(f[q])
        if a != a:
            return _NAN
        if a > mx:
            mx = a
    return mx


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _eval_x(z: cython.const[cython.double][::1], v: cython.double, c: cython.double,
            par: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1],
            n_drv: cython.Py_ssize_t, TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1],
            side: cython.const[cython.double][::1], compliant: cython.bint, dint: cython.const[cython.longlong][::1],
            dflt: cython.const[cython.double][::1], h: cython.double, counts: cython.longlong[:, ::1],
            f: cython.double[::1], jac: cython.double[:, ::1], want_jac: cython.bint, W: cython.double[:, ::1],
            CS: cython.double[:, ::1], XK: cython.double[:, ::1], JB: cython.double[:, :, ::1],
            D: cython.double[:, ::1], base: cython.const[cython.double][::1], sel: cython.const[cython.longlong][::1],
            rsel: cython.const[cython.longlong][::1], absv: cython.bint, S: cython.double[:, ::1],
            SJ: cython.double[:, ::1]) -> cython.void:
    """:func:`eval_one` of the trim unknowns z, or (``sel`` non-empty) :func:`sel_eval` of a reduced system."""
    if sel.shape[0] == 0:
        eval_one(z, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, f, jac, want_jac,
                 W, CS, XK, JB, D)
    else:
        sel_eval(z, base, sel, rsel, absv, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts,
                 f, jac, want_jac, W, CS, XK, JB, D, S, SJ)


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def lm_solve(x: cython.double[::1], v: cython.double, c: cython.double, par: cython.const[cython.double][::1],
             kappa_idx: cython.const[cython.longlong][::1], n_drv: cython.Py_ssize_t,
             TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1],
             side: cython.const[cython.double][::1], compliant: cython.bint, dint: cython.const[cython.longlong][::1],
             dflt: cython.const[cython.double][::1], h: cython.double, tol: cython.double, max_iter: cython.int,
             step_max: cython.const[cython.double][::1], lam_fail: cython.double, stall_n: cython.int,
             stall_f: cython.double, fmin: cython.Py_ssize_t, lazy: cython.bint, counts: cython.longlong[:, ::1],
             f: cython.double[::1], jac: cython.double[:, ::1], ft: cython.double[::1], jt: cython.double[:, ::1],
             dx: cython.double[::1], xt: cython.double[::1], W: cython.double[:, ::1], CS: cython.double[:, ::1],
             XK: cython.double[:, ::1], JB: cython.double[:, :, ::1], D: cython.double[:, ::1],
             base: cython.const[cython.double][::1], sel: cython.const[cython.longlong][::1],
             rsel: cython.const[cython.longlong][::1], absv: cython.bint, S: cython.double[:, ::1],
             SJ: cython.double[:, ::1]) -> tuple[cython.bint, cython.bint, cython.Py_ssize_t, cython.Py_ssize_t,
                                                 cython.double, cython.Py_ssize_t, cython.Py_ssize_t]:
    """The damped Newton (Levenberg–Marquardt) iteration of one element, the one of :func:`trim_newton` and of
    ``fold_jit.lm_trims``: from the start x (k,) (overwritten with the last iterate; f (k,), jac (k, k) receive its
    residuals and Jacobian), λ from 1e-9, the step :func:`lm_trial`, a trial taken when its residual norm is finite
    and smaller (λ/5, at least 1e-12), else λ·8; converged at max |f| < tol, failed by :func:`lm_failed` or, not
    converged at an iteration ≥ ``fmin`` (an earlier candidate of the block has failed), dropped.

    ``lazy``: a trial's Jacobian is evaluated only once it is accepted and another step follows (a rejected trial
    costs one residual evaluation; jac is then the last but one iterate's at the end), else with the trial (into
    ft, jt).  The same iterates either way.  Evaluations by :func:`_eval_x` (``base`` ... ``SJ``: a reduced system
    when ``sel`` is non-empty).  Returns (converged, failed, the iteration at which it failed (−1: at the start,
    max_iter + 1: never), iterations, residual norm, evaluations with Jacobian, residual-only evaluations)."""
    cython.declare(conv=cython.bint, fail=cython.bint, have_jac=cython.bint, fail_at=cython.Py_ssize_t)
    cython.declare(iters=cython.Py_ssize_t, n_e=cython.Py_ssize_t, n_r=cython.Py_ssize_t, lam=cython.double)
    cython.declare(norm=cython.double, norm0=cython.double, nt=cython.double, s=cython.double, st=cython.double)
    k = x.shape[0]
    q: cython.Py_ssize_t
    j: cython.Py_ssize_t
    it: cython.int
    _eval_x(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, f, jac, True, W, CS,
            XK, JB, D, base, sel, rsel, absv, S, SJ)
    n_e = 1
    n_r = 0
    s = 0.0
    for q in range(k):
        s += f[q] * f[q]
    norm = sqrt(s)
    norm0 = norm
    lam = 1e-9
    conv = absmax(f) < tol
    fail = not isfinite(norm)
    fail_at = -1 if fail else max_iter + 1
    have_jac = True
    iters = 0
    for it in range(max_iter):
        if conv or fail:
            break
        if not have_jac:        # the accepted point's Jacobian (its residuals again, bit for bit the same)
            _eval_x(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, f, jac, True,
                    W, CS, XK, JB, D, base, sel, rsel, absv, S, SJ)
            n_e += 1
            have_jac = True
        lm_trial(jac, f, lam, step_max, x, dx, xt)
        if lazy:
            _eval_x(xt, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, ft, jac,
                    False, W, CS, XK, JB, D, base, sel, rsel, absv, S, SJ)
            n_r += 1
        else:
            _eval_x(xt, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, ft, jt,
                    True, W, CS, XK, JB, D, base, sel, rsel, absv, S, SJ)
            n_e += 1
        st = 0.0
        for q in range(k):
            st += ft[q] * ft[q]
        nt = sqrt(st)
        if isfinite(nt) and nt < norm:
            for q in range(k):
                x[q] = xt[q]
                f[q] = ft[q]
                if not lazy:
                    for j in range(k):
                        jac[q, j] = jt[q, j]
            norm = nt
            lam = max(lam / 5.0, 1e-12)
            have_jac = not lazy
        else:
            lam = lam * 8.0
        iters += 1
        conv = absmax(f) < tol
        if lm_failed(lam, lam_fail, norm, norm0, conv, it, stall_n, stall_f):
            fail = True
        if not conv and not fail and it >= fmin:
            fail = True                 # dropped: an earlier candidate of the block has failed
        if fail:
            fail_at = it
    return conv, fail, fail_at, iters, norm, n_e, n_r


def trim_newton(X0: cython.const[cython.double][:, ::1], V: cython.const[cython.double][::1],
                C: cython.const[cython.double][::1], CI: cython.const[cython.longlong][::1],
                PAR: cython.const[cython.double][:, ::1], TFP: cython.const[cython.double][::1],
                TRP: cython.const[cython.double][::1], side: cython.const[cython.double][::1],
                kappa_idx: cython.const[cython.longlong][::1], dint: cython.const[cython.longlong][::1],
                dflt: cython.const[cython.double][::1], compliant: cython.bint, h: cython.double, tol: cython.double,
                max_iter: cython.int, step_max: cython.const[cython.double][::1], lam_fail: cython.double,
                stall_n: cython.int, stall_f: cython.double, groups: cython.int, chain: cython.bint,
                BASE: cython.const[cython.double][:, ::1], SEL: cython.const[cython.longlong][::1],
                RSEL: cython.const[cython.longlong][::1], absv: cython.bint,
                X: cython.double[:, ::1], OK: cython.uchar[::1], NORM: cython.double[::1],
                ITERS: cython.longlong[::1], F: cython.double[:, ::1], J: cython.double[:, :, ::1],
                counts: cython.longlong[:, ::1]):
    """The damped Newton (Levenberg–Marquardt) iteration of ``steady_state._newton`` on the trim residuals,
    element by element (each element's iterates depend only on its own inputs, as there).  Inputs as
    :func:`trim_eval` (X0 (n, k) the starts), tol on max |F|, step_max (k,) the step cap per unknown, lam_fail
    the λ at which an element fails.

    ``stall_n`` < 0: no stall test; ``groups`` > 0: rows are blocks of that many candidates of one search element
    in increasing order of the searched parameter, and a candidate not converged by the end of the iteration in
    which an earlier candidate of its block has failed is dropped (failed).
    ``chain`` (with ``groups``): the candidates of a block are solved in order, each from its predecessor's
    converged trim shifted by the difference of their warm starts (X[j−1] + X0[j] − X0[j−1], a much closer
    start than X0[j] alone), and the candidates after a block's first failure are not solved (reported failed
    with ITERS 0, their Jacobians zero): the limit search uses only the leading run of converged candidates and
    the first failure.  Outputs X (n, k), OK (n,) bool converged and not failed, NORM (n,) |F|₂, ITERS (n,)
    int64, F (n, k) last residuals, J (n, k, k).

    A reduced system (SEL non-empty, :func:`sel_eval`): the unknowns X0 (n, m) are the components SEL (m,) of the
    extended states BASE (n, k + 2) [δ, β, κ_driven..., v, c] (the rest held; v = |s_v| with ``absv``), the
    residuals the rows RSEL (m,) of the trim residuals; V and C are then not read.  Runs without the GIL."""
    cython.declare(c=cython.double, conv=cython.bint, fail=cython.bint, fail_at=cython.Py_ssize_t, first=cython.bint)
    cython.declare(fmin=cython.Py_ssize_t, gsize=cython.Py_ssize_t, iters=cython.Py_ssize_t, k=cython.Py_ssize_t)
    cython.declare(never=cython.Py_ssize_t, norm=cython.double, prev_ok=cython.bint, v=cython.double)
    n = X0.shape[0]
    k = X0.shape[1]
    n_drv: cython.Py_ssize_t = dint[0]
    nsel: cython.Py_ssize_t = SEL.shape[0]
    kf = BASE.shape[1] - 2 if nsel > 0 else k
    W, CS, XK, JB, D = new_bufs(kf)
    Wv: cython.double[:, ::1] = W
    CSv: cython.double[:, ::1] = CS
    XKv: cython.double[:, ::1] = XK
    JBv: cython.double[:, :, ::1] = JB
    Dv: cython.double[:, ::1] = D
    Sv: cython.double[:, ::1] = np.empty((4, kf + 2))
    SJv: cython.double[:, ::1] = np.zeros((kf, kf + 2))
    xt: cython.double[::1] = np.empty(k)
    ft: cython.double[::1] = np.empty(k)
    jt: cython.double[:, ::1] = np.empty((k, k))
    dx: cython.double[::1] = np.empty(k)
    brow: cython.const[cython.double][::1] = np.zeros(kf + 2)   # the element's BASE row (a reduced system)
    n_e: cython.Py_ssize_t
    n_r: cython.Py_ssize_t
    with cython.nogil:
        gsize = groups if groups > 0 else 1
        never = max_iter + 1
        fmin = never
        prev_ok = False
        e: cython.Py_ssize_t
        q: cython.Py_ssize_t
        j: cython.Py_ssize_t
        for e in range(n):
            first = e % gsize == 0
            if first:
                fmin = never            # a new block: no earlier failure
            par: cython.const[cython.double][::1] = PAR[CI[e]]
            v = V[e]
            c = C[e]
            x: cython.double[::1] = X[e]
            f: cython.double[::1] = F[e]
            jac: cython.double[:, ::1] = J[e]
            if chain and groups > 0 and not first and not prev_ok:
                for q in range(k):      # after the block's first failure: not solved
                    x[q] = X0[e, q]
                    f[q] = _NAN
                    for j in range(k):
                        jac[q, j] = 0.0
                OK[e] = False
                NORM[e] = _NAN
                ITERS[e] = 0
                continue
            if chain and groups > 0 and not first:
                for q in range(k):
                    x[q] = X[e - 1, q] + (X0[e, q] - X0[e - 1, q])
            else:
                for q in range(k):
                    x[q] = X0[e, q]
            if nsel > 0:
                brow = BASE[e]
            conv, fail, fail_at, iters, norm, n_e, n_r = lm_solve(
                x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, tol, max_iter, step_max,
                lam_fail, stall_n, stall_f, fmin, False, counts, f, jac, ft, jt, dx, xt, Wv, CSv, XKv, JBv, Dv, brow,
                SEL, RSEL, absv, Sv, SJv)
            if groups > 0 and fail and fail_at < fmin:
                fmin = max(fail_at, 0)
            OK[e] = conv and not fail
            prev_ok = OK[e]
            NORM[e] = norm
            ITERS[e] = iters
