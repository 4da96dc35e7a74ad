# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True, infer_types=True
"""Compiled tire kernels behind one dispatch (Cython pure-Python mode): every tire model as a packed row with its
model id, and the one implementation of the friction, Fiala and linear tires' force equations.

A *tire row* is a float64 vector whose slot :data:`MODEL` (0) holds the model id: :data:`TIRE_MF` (the Magic
Formula row of :func:`lapsim.tires.mf52_jit.pack`, whose layout begins with that slot), :data:`TIRE_FRICTION`,
:data:`TIRE_FIALA` or :data:`TIRE_LINEAR` (the layouts below, packed by :func:`pack`).  The kernels that need a
tire (the steady-state trim, ``lapsim.solvers.trim_jit``, and its fold search) call :func:`tire_point` (values),
:func:`tire_point_d` (values and partial derivatives) and :func:`tire_bits` (the smooth piece), which dispatch on
the id: the Magic Formula to :mod:`lapsim.tires.mf52_jit` / :mod:`lapsim.tires.mf52_d_jit` (its one value path),
the others to the kernels here.  The Python tire classes (:class:`~lapsim.tires.friction.FrictionTire`,
:class:`~lapsim.tires.fiala.FialaTire`, :class:`~lapsim.tires.linear.LinearTire`) evaluate their forces through
:func:`forces` (and the friction tire its peak friction through :func:`friction_mu`): one source per equation.
``LAPSIM_JIT=0`` runs this source as Python (the same numbers).

Equations (lapsim convention, ``lapsim.tires.base``; each model's module docstring has the derivation):

* friction (``lapsim.tires.friction``): ``mu(Fz) = mu0 + k (Fz - Fz0)``, held at the peak force ``P* = mu(Fz*)
  Fz*`` above ``Fz* = (k Fz0 - mu0)/(2k)`` (k < 0: ``mu = P*/Fz``), clipped at 0; ``s_x = kappa/kappa_p``,
  ``s_y = alpha/alpha_p``, ``rho = sqrt(s_x^2 + s_y^2)``, ``g = 1.5 - 0.5 rho^2`` (rho <= 1) else ``1/rho``;
  ``Fx = mu_x Fz g s_x``, ``Fy = mu_y Fz g s_y``, ``Mz = 0``; Fz clamped at 0.
* Fiala (ADAMS/Chrono, ``lapsim.tires.fiala``): alpha clipped to ``|alpha| <= pi/2 - 1e-9``, ``S = min(1,
  sqrt(kappa^2 + tan^2 alpha))``, ``mu = mu_s - (mu_s - mu_k) S``; ``Fx = C_k kappa`` for ``|kappa| <= mu Fz /
  (2 C_k)``, else ``sgn(kappa) (mu Fz - (mu Fz)^2 / (4 |kappa| C_k))``; ``H = 1 - C_a |tan alpha| / (3 mu Fz)``,
  ``Fy = sgn(alpha) mu Fz (1 - H^3)`` for H > 0 else ``sgn(alpha) mu Fz``; ``Mz = -sgn(alpha) 2 mu Fz w (1 - H)
  H^3`` for H > 0 (0 without a width w).
* linear (``lapsim.tires.linear``): ``Fx = C_k kappa``, ``Fy = C_a alpha``, ``Mz = 0`` where Fz > 0, else 0.

None of them has a camber effect or depends on ``side`` (symmetric), and none clips against a validity range
(their clip counts stay 0).  Partial derivatives (:func:`tire_point_d`) are those of the branch the value takes
(a clamp, a branch switch or ``sgn`` has derivative 0; ``|x|`` has ``sgn x``; ``S`` at 0 has derivative 0).
"""

import math

import cython
import numpy as np
from cython.cimports.libc.math import fabs, sqrt, tan

if cython.compiled:
    from cython.cimports.lapsim.tires.mf52_d_jit import mf52_point_d
    from cython.cimports.lapsim.tires.mf52_jit import branch_bits, mf52_point
else:
    from lapsim.tires.mf52_d_jit import mf52_point_d
    from lapsim.tires.mf52_jit import branch_bits, mf52_point

#: Model ids (slot :data:`MODEL` of a tire row).
TIRE_MF, TIRE_FRICTION, TIRE_FIALA, TIRE_LINEAR = range(4)
#: Layouts of the rows :func:`pack` builds (slot 0 is the model id in each).
FRICTION_LAYOUT = ("MODEL", "FR_MUX", "FR_MUY", "FR_K", "FR_FZ0", "FR_KP", "FR_AP", "FR_FZSX", "FR_FZSY", "FR_PSX",
                   "FR_PSY")
FIALA_LAYOUT = ("MODEL", "FI_CA", "FI_CK", "FI_MUS", "FI_MUK", "FI_W")
LINEAR_LAYOUT = ("MODEL", "LI_CA", "LI_CK")
MODEL, FR_MUX, FR_MUY, FR_K, FR_FZ0, FR_KP, FR_AP, FR_FZSX, FR_FZSY, FR_PSX, FR_PSY = range(len(FRICTION_LAYOUT))
_M, FI_CA, FI_CK, FI_MUS, FI_MUK, FI_W = range(len(FIALA_LAYOUT))
_M, LI_CA, LI_CK = range(len(LINEAR_LAYOUT))
if cython.compiled:     # the indices are C variables there: export them to Python from the same rule
    globals().update({name: i for layout in (FRICTION_LAYOUT, FIALA_LAYOUT, LINEAR_LAYOUT)
                      for i, name in enumerate(layout)})
    globals().update(TIRE_MF=0, TIRE_FRICTION=1, TIRE_FIALA=2, TIRE_LINEAR=3)

#: Branch bits of the analytic models (:func:`tire_bits`; the Magic Formula's are ``mf52_jit.BRANCH_BITS``):
#: friction -- 0 saturated (rho > 1), 1/2 mu_x/mu_y at the held peak force (Fz > Fz*), 3/4 mu_x/mu_y clipped at
#: 0; Fiala -- 0 Fx sliding, 1 Fy sliding, 2 S clamped at 1, 3 kappa < 0, 4 alpha < 0, 5 alpha clipped; all --
#: 10 Fz <= 0 (:data:`UNLOADED_BIT`, as the Magic Formula's).
UNLOADED_BIT = 1 << 10
#: The bits of :func:`tire_bits` whose switch leaves the equations continuously differentiable (C1): the forces
#: and their partials (:func:`tire_point_d`) agree on both sides of the switch (:func:`tire_c1_bits`).  Friction
#: -- 0 (rho = 1: g = 1.5 - 0.5 rho^2 and 1/rho meet with g s and its gradient equal, ``d(g s_x)/ds_x = s_y^2``),
#: 1/2 (Fz = Fz*: d(mu Fz)/dFz = mu + k Fz* = 0 on the parabola, 0 on the held peak); Fiala -- 0 (|kappa| =
#: kappa_c: C_k kappa and mu Fz - (mu Fz)^2/(4 |kappa| C_k) meet with slope C_k and d/d(mu Fz) = 0), 1 (H = 0:
#: 1 - H^3 has d/dH = -3 H^2 = 0 there, and M_z ~ (1 - H) H^3 too).  The others (clamps at 0, S clamped at 1,
#: sign switches, the alpha clip, Fz <= 0) are kinks of the forces themselves.
FRICTION_C1_BITS = 1 | 2 | 4
FIALA_C1_BITS = 1 | 2
if cython.compiled:
    globals().update(UNLOADED_BIT=UNLOADED_BIT, FRICTION_C1_BITS=FRICTION_C1_BITS, FIALA_C1_BITS=FIALA_C1_BITS)

_ALPHA_MAX = 0.5 * math.pi - 1e-9


# ---- packing (Python) --------------------------------------------------------------------------------------
def pack(tire) -> np.ndarray:
    """The tire row of a tire object (cached as ``tire._jit_params``; the tires are immutable): the Magic
    Formula's :func:`lapsim.tires.mf52_jit.pack`, the friction, Fiala and linear tires' rows (layouts above).
    Raises TypeError for any other model."""
    P = getattr(tire, "__dict__", {}).get("_jit_params")
    if P is not None:
        return P
    model = getattr(tire, "kernel_model", None)    # (the class says which row it has: no import of the classes)
    if model == "magic_formula":
        from lapsim.tires import mf52_jit

        return mf52_jit.pack(tire)
    if model == "friction":
        P = np.zeros(len(FRICTION_LAYOUT))
        k, fz0 = tire.load_sensitivity, tire.reference_load
        P[MODEL], P[FR_K], P[FR_FZ0] = TIRE_FRICTION, k, fz0
        P[FR_MUX], P[FR_MUY] = tire.mu_x0, tire.mu_y0
        P[FR_KP], P[FR_AP] = tire.peak_slip_ratio_value, tire.alpha_peak
        # the load Fz* of the largest peak force and that force P* per direction (k < 0; friction docstring)
        for i_fz, i_p, mu0 in ((FR_FZSX, FR_PSX, tire.mu_x0), (FR_FZSY, FR_PSY, tire.mu_y0)):
            if k < 0.0:
                fz_star = (k * fz0 - mu0) / (2.0 * k)
                P[i_fz], P[i_p] = fz_star, (mu0 + k * (fz_star - fz0)) * fz_star
            else:
                P[i_fz], P[i_p] = math.inf, math.nan
    elif model == "fiala":
        P = np.zeros(len(FIALA_LAYOUT))
        P[MODEL], P[FI_CA], P[FI_CK], P[FI_MUS], P[FI_MUK] = (TIRE_FIALA, tire.c_alpha, tire.c_kappa, tire.mu_s,
                                                              tire.mu_k)
        P[FI_W] = 0.0 if tire.width is None else tire.width
    elif model == "linear":
        P = np.zeros(len(LINEAR_LAYOUT))
        P[MODEL], P[LI_CA], P[LI_CK] = TIRE_LINEAR, tire.c_alpha, tire.c_kappa
    else:
        raise TypeError(f"no tire kernel for {type(tire).__name__}")
    P.setflags(write=False)
    tire._jit_params = P
    return P


# ---- the kernels (C functions without the GIL when compiled) -----------------------------------------------
@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _sgn(x: cython.double) -> cython.double:
    """numpy's sign: -1, 0 or +1 (a zero or NaN is returned as it is)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _fr_mu(P: cython.const[cython.double][::1], lateral: cython.bint, fz: cython.double,
           dp: cython.p_double) -> cython.double:
    """The friction tire's mu(Fz) (1) of one direction at the load fz (N), and dp[0] = d(mu Fz)/dFz (1) on the
    branch the value takes (module docstring)."""
    mu0: cython.double = P[FR_MUY] if lateral else P[FR_MUX]
    k: cython.double = P[FR_K]
    mu: cython.double
    if k == 0.0:
        dp[0] = mu0
        return mu0
    if k < 0.0 and fz > (P[FR_FZSY] if lateral else P[FR_FZSX]):
        mu = (P[FR_PSY] if lateral else P[FR_PSX]) / fz      # the peak force held: mu Fz = P*
        dp[0] = 0.0
    else:
        mu = mu0 + k * (fz - P[FR_FZ0])
        dp[0] = mu + k * fz
    if mu < 0.0:
        mu = 0.0
        dp[0] = 0.0
    return mu


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _friction(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
              want_d: cython.bint, D: cython.p_double) -> tuple[cython.double, cython.double, cython.double]:
    """Friction-ellipse tire (module docstring): (fx, fy, mz) in N, N, N m at load fz (N), slip ratio kappa,
    slip angle alpha (rad); with ``want_d`` the partials ``D[4 r + q]`` (out r = fx, fy, mz; in q = fz, kappa,
    alpha, gamma)."""
    dpx = cython.declare(cython.double[1])
    dpy = cython.declare(cython.double[1])
    loaded: cython.bint = fz > 0.0
    if fz < 0.0:
        fz = 0.0            # Fz <= 0 carries no force (mu Fz = 0)
    kp: cython.double = P[FR_KP]
    ap: cython.double = P[FR_AP]
    sx: cython.double = kappa / kp
    sy: cython.double = alpha / ap
    rho: cython.double = sqrt(sx * sx + sy * sy)     # (not hypot: Python's math.hypot is not libm's)
    q: cython.double = 0.0
    gx: cython.double
    gy: cython.double
    if rho <= 1.0:
        q = 1.5 - 0.5 * rho * rho
        gx = q * sx
        gy = q * sy
    else:
        gx = sx / rho
        gy = sy / rho
    mux: cython.double = _fr_mu(P, False, fz, dpx)
    muy: cython.double = _fr_mu(P, True, fz, dpy)
    px: cython.double = mux * fz
    py: cython.double = muy * fz
    fx: cython.double = px * gx
    fy: cython.double = py * gy
    if want_d:
        r: cython.Py_ssize_t
        for r in range(12):
            D[r] = 0.0
        if loaded:
            if rho <= 1.0:
                gxx = q - sx * sx
                gxy = -sx * sy
                gyy = q - sy * sy
            else:
                r3 = rho * rho * rho
                gxx = sy * sy / r3
                gxy = -sx * sy / r3
                gyy = sx * sx / r3
            D[0] = dpx[0] * gx
            D[1] = px * gxx / kp
            D[2] = px * gxy / ap
            D[4] = dpy[0] * gy
            D[5] = py * gxy / kp
            D[6] = py * gyy / ap
    return fx, fy, 0.0


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _fiala(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
           want_d: cython.bint, D: cython.p_double) -> tuple[cython.double, cython.double, cython.double]:
    """Fiala tire (module docstring), arguments as :func:`_friction`."""
    ca: cython.double = P[FI_CA]
    ck: cython.double = P[FI_CK]
    mus: cython.double = P[FI_MUS]
    muk: cython.double = P[FI_MUK]
    w: cython.double = P[FI_W]
    loaded: cython.bint = fz > 0.0
    if fz < 0.0:
        fz = 0.0
    da: cython.double = 1.0             # d(clipped alpha)/d alpha
    if alpha > _ALPHA_MAX:
        alpha = _ALPHA_MAX
        da = 0.0
    elif alpha < -_ALPHA_MAX:
        alpha = -_ALPHA_MAX
        da = 0.0
    ta: cython.double = tan(alpha)
    s_raw: cython.double = sqrt(kappa * kappa + ta * ta)
    sc: cython.double = 1.0 if s_raw > 1.0 else s_raw
    mu: cython.double = mus - (mus - muk) * sc
    muf: cython.double = mu * fz
    # longitudinal: elastic below kappa_c = mu Fz / (2 C_k)
    ak: cython.double = fabs(kappa)
    x_el: cython.bint = ak <= muf / (2.0 * ck)
    fx: cython.double
    if x_el:
        fx = ck * kappa
    else:
        fx = _sgn(kappa) * (muf - muf * muf / (4.0 * max(ak, 1e-300) * ck))
    # lateral: elastic while H > 0
    tabs: cython.double = fabs(ta)
    h: cython.double = 1.0 - ca * tabs / (3.0 * muf) if muf > 0.0 else 0.0
    y_el: cython.bint = h > 0.0
    if h < 0.0:
        h = 0.0
    sg: cython.double = _sgn(alpha)
    h3: cython.double = h * h * h
    fy: cython.double = sg * muf * ((1.0 - h3) if y_el else 1.0)
    mz: cython.double = 0.0
    if y_el and w != 0.0:
        mz = -sg * 2.0 * muf * w * (1.0 - h) * h3
    if want_d:
        r: cython.Py_ssize_t
        for r in range(12):
            D[r] = 0.0
        if loaded:
            # mu Fz along (fz, kappa, alpha): mu, and dmu through S where it is not clamped
            m_f: cython.double = mu
            m_k: cython.double = 0.0
            m_a: cython.double = 0.0
            if s_raw < 1.0 and s_raw > 0.0:
                m_k = -(mus - muk) * (kappa / s_raw) * fz
                m_a = -(mus - muk) * (ta * (1.0 + ta * ta) / s_raw) * da * fz
            if x_el:
                D[1] = ck
            else:
                cx = _sgn(kappa) * (1.0 - muf / (2.0 * ak * ck))
                D[0] = cx * m_f
                D[1] = muf * muf / (4.0 * ck * kappa * kappa) + cx * m_k
                D[2] = cx * m_a
            if y_el:
                hm = (1.0 - h) / muf                        # dH/d(mu Fz)
                h_f = hm * m_f
                h_k = hm * m_k
                h_a = hm * m_a - ca * sg * (1.0 + ta * ta) / (3.0 * muf) * da
                c1 = 1.0 - h3
                c2 = muf * 3.0 * h * h
                D[4] = sg * (c1 * m_f - c2 * h_f)
                D[5] = sg * (c1 * m_k - c2 * h_k)
                D[6] = sg * (c1 * m_a - c2 * h_a)
                if w != 0.0:
                    e1 = (1.0 - h) * h3
                    e2 = muf * (3.0 * h * h * (1.0 - h) - h3)
                    D[8] = -sg * 2.0 * w * (e1 * m_f + e2 * h_f)
                    D[9] = -sg * 2.0 * w * (e1 * m_k + e2 * h_k)
                    D[10] = -sg * 2.0 * w * (e1 * m_a + e2 * h_a)
                if sg == 0.0:
                    # α = 0: sg·|tan α| = tan α on both sides, so F_y ≈ C_α·tan α and M_z ≈ −(2/3)·w·C_α·tan α
                    # (the terms above carry sg², 1 on either side but 0 here); m_a = 0 at tan α = 0
                    D[6] = c2 * ca / (3.0 * muf) * da
                    if w != 0.0:
                        D[10] = 2.0 * w * e2 * ca / (3.0 * muf) * da
            else:
                D[4] = sg * m_f
                D[5] = sg * m_k
                D[6] = sg * m_a
    return fx, fy, mz


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _linear(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
            want_d: cython.bint, D: cython.p_double) -> tuple[cython.double, cython.double, cython.double]:
    """Linear tire (module docstring), arguments as :func:`_friction`."""
    on: cython.bint = fz > 0.0
    if want_d:
        r: cython.Py_ssize_t
        for r in range(12):
            D[r] = 0.0
        if on:
            D[1] = P[LI_CK]
            D[6] = P[LI_CA]
    if not on:
        return 0.0, 0.0, 0.0
    return P[LI_CK] * kappa, P[LI_CA] * alpha, 0.0


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _analytic(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
              want_d: cython.bint, D: cython.p_double) -> tuple[cython.double, cython.double, cython.double]:
    """The friction, Fiala or linear tire of row P (by its model id)."""
    model: cython.double = P[MODEL]
    if model == TIRE_FRICTION:
        return _friction(P, fz, kappa, alpha, want_d, D)
    if model == TIRE_FIALA:
        return _fiala(P, fz, kappa, alpha, want_d, D)
    return _linear(P, fz, kappa, alpha, want_d, D)


def tire_point(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
               gamma: cython.double, side: cython.double,
               counts: cython.longlong[::1]) -> tuple[cython.double, cython.double, cython.double]:
    """Combined-slip forces ``(fx, fy, mz)`` (N, N, N m) of one wheel of the tire row P (:func:`pack`) at load fz
    (N), slip ratio kappa, slip angle alpha and inclination gamma (rad), ``side`` +1.0 left / -1.0 right (lapsim
    convention); the Magic Formula adds its clip events to ``counts`` (int64, (5,)).  A C function for the other
    kernels (``cpdef``, no GIL), callable from Python."""
    G = cython.declare(cython.double[12])
    if P[MODEL] == TIRE_MF:
        return mf52_point(P, fz, kappa, alpha, gamma, side, True, counts)
    return _analytic(P, fz, kappa, alpha, False, G)


def tire_point_d(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
                 gamma: cython.double, side: cython.double, counts: cython.longlong[::1],
                 D: cython.double[:, ::1]) -> tuple[cython.double, cython.double, cython.double]:
    """:func:`tire_point` (the same values bit for bit) and its partial derivatives ``D`` (float64, (3, 4)):
    ``D[r, q] = d out_r / d in_q``, out = (fx, fy, mz), in = (fz, kappa, alpha, gamma) (the Magic Formula's:
    :func:`lapsim.tires.mf52_d_jit.mf52_point_d`).  A C function (``cpdef``, no GIL), callable from Python."""
    G = cython.declare(cython.double[12])
    if P[MODEL] == TIRE_MF:
        return mf52_point_d(P, fz, kappa, alpha, gamma, side, counts, D)
    fx: cython.double
    fy: cython.double
    mz: cython.double
    fx, fy, mz = _analytic(P, fz, kappa, alpha, True, G)
    r: cython.Py_ssize_t
    q: cython.Py_ssize_t
    for r in range(3):
        for q in range(4):
            D[r, q] = G[4 * r + q]
    return fx, fy, mz


def tire_bits(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
              gamma: cython.double, side: cython.double) -> cython.int:
    """The smooth piece of one wheel's evaluation (:func:`tire_point`'s inputs) as bits (at most 11): the Magic
    Formula's ``mf52_jit.branch_bits``, the analytic models' bits above (:data:`UNLOADED_BIT` for Fz <= 0).  Two
    points with equal bits lie on the same smooth piece of the tire's equations.  ``cpdef``, no GIL."""
    model: cython.double = P[MODEL]
    if model == TIRE_MF:
        return branch_bits(P, fz, kappa, alpha, gamma, side)
    if not (fz > 0.0):
        return UNLOADED_BIT
    bits: cython.int = 0
    if model == TIRE_FRICTION:
        sx = kappa / P[FR_KP]
        sy = alpha / P[FR_AP]
        if not (sqrt(sx * sx + sy * sy) <= 1.0):
            bits |= 1
        if P[FR_K] < 0.0 and fz > P[FR_FZSX]:
            bits |= 2
        if P[FR_K] < 0.0 and fz > P[FR_FZSY]:
            bits |= 4
        if P[FR_K] > 0.0 and P[FR_MUX] + P[FR_K] * (fz - P[FR_FZ0]) < 0.0:
            bits |= 8
        if P[FR_K] > 0.0 and P[FR_MUY] + P[FR_K] * (fz - P[FR_FZ0]) < 0.0:
            bits |= 16
        return bits
    if model == TIRE_FIALA:
        if alpha > _ALPHA_MAX or alpha < -_ALPHA_MAX:
            bits |= 32
            alpha = min(max(alpha, -_ALPHA_MAX), _ALPHA_MAX)
        ta = tan(alpha)
        s_raw = sqrt(kappa * kappa + ta * ta)
        if s_raw > 1.0:
            bits |= 4
        muf = (P[FI_MUS] - (P[FI_MUS] - P[FI_MUK]) * min(s_raw, 1.0)) * fz
        if not (fabs(kappa) <= muf / (2.0 * P[FI_CK])):
            bits |= 1
        if not (1.0 - P[FI_CA] * fabs(ta) / (3.0 * muf) > 0.0):
            bits |= 2
        if kappa < 0.0:
            bits |= 8
        if alpha < 0.0:
            bits |= 16
    return bits


def tire_c1_bits(P: cython.const[cython.double][::1]) -> cython.int:
    """The bits of :func:`tire_bits` of the tire row P across whose switch the tire's forces stay continuously
    differentiable (:data:`FRICTION_C1_BITS`, :data:`FIALA_C1_BITS`; none for the Magic Formula and the linear
    tire): a fold search may treat states that differ only in these bits as on one smooth piece (its g = du/ds is
    continuous there).  ``cpdef``, no GIL."""
    model: cython.double = P[MODEL]
    if model == TIRE_FRICTION:
        return FRICTION_C1_BITS
    if model == TIRE_FIALA:
        return FIALA_C1_BITS
    return 0


def tire_array(P: cython.const[cython.double][::1], X: cython.const[cython.double][:, ::1],
               out: cython.double[:, ::1]) -> cython.void:
    """:func:`tire_point` over flat arrays: ``X`` (5, n) float64 rows fz (N), kappa (1), alpha (rad), gamma (rad),
    side (+1.0 left, -1.0 right); writes rows fx (N), fy (N), mz (N m) of ``out`` (3, n).  An analytic tire only
    (the Magic Formula's array form is ``mf52_jit.forces``, with its clip bookkeeping)."""
    counts_a = np.zeros(5, np.int64)
    counts: cython.longlong[::1] = counts_a
    i: cython.Py_ssize_t
    fx: cython.double
    fy: cython.double
    mz: cython.double
    with cython.nogil:
        for i in range(X.shape[1]):
            fx, fy, mz = tire_point(P, X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], counts)
            out[0, i] = fx
            out[1, i] = fy
            out[2, i] = mz


def slip_stiffness_array(P: cython.const[cython.double][::1], X: cython.const[cython.double][:, ::1],
                         counts: cython.longlong[::1], out: cython.double[:, ::1]) -> cython.void:
    """The slip stiffnesses of :func:`tire_point_d` over flat arrays: ``X`` (5, n) as :func:`tire_array`; writes
    rows ∂F_x/∂κ (N) and ∂F_y/∂α (N/rad) of ``out`` (2, n); counts (5,) int64 receives the Magic Formula's clip
    events (any tire model)."""
    D_a = np.empty((3, 4))
    D: cython.double[:, ::1] = D_a
    i: cython.Py_ssize_t
    with cython.nogil:
        for i in range(X.shape[1]):
            tire_point_d(P, X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], counts, D)
            out[0, i] = D[0, 1]
            out[1, i] = D[1, 2]


def friction_mu_array(P: cython.const[cython.double][::1], fz: cython.const[cython.double][::1],
                      lateral: cython.bint, out: cython.double[::1]) -> cython.void:
    """The friction tire's mu(Fz) (1) of one direction (``lateral``: mu_y, else mu_x) at loads fz (n,) (N) into
    out (n,)."""
    dp = cython.declare(cython.double[1])
    i: cython.Py_ssize_t
    with cython.nogil:
        for i in range(fz.shape[0]):
            out[i] = _fr_mu(P, lateral, fz[i], dp)


# ---- the array calls of the tire classes (Python) ----------------------------------------------------------
def _rows(fz, kappa, alpha, gamma, side):
    """The tire inputs broadcast as numpy does, as the rows (5, n) of :func:`tire_array`, and their shape."""
    args = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (fz, kappa, alpha, gamma, side)))
    X = np.empty((5, args[0].size))
    for row, a in zip(X, args):
        row[:] = a.ravel()
    return X, args[0].shape


def forces(tire, fz, kappa, alpha, gamma, side):
    """``tire.forces(fz, kappa, alpha, gamma, side)`` of a friction, Fiala or linear tire through
    :func:`tire_array`: the inputs broadcast as numpy does, three arrays (fx, fy, mz) of the broadcast shape."""
    P = pack(tire)
    X, shape = _rows(fz, kappa, alpha, gamma, side)
    out = np.empty((3, X.shape[1]))
    tire_array(P, X, out)
    return out[0].reshape(shape), out[1].reshape(shape), out[2].reshape(shape)


def slip_stiffness(tire, fz, kappa, alpha, gamma, side):
    """(∂F_x/∂κ, ∂F_y/∂α) of any tire model at the inputs (broadcast as numpy does): the analytic partial
    derivatives of :func:`tire_point_d`, the ones the trim Jacobian uses; a Magic Formula tire's clip events go to
    its bookkeeping (``warnings()``) as its force calls' do."""
    from lapsim.tires import mf52_jit

    P = pack(tire)
    X, shape = _rows(fz, kappa, alpha, gamma, side)
    out = np.empty((2, X.shape[1]))
    counts = np.zeros(5, dtype=np.int64)
    slip_stiffness_array(P, X, counts, out)
    if counts.any():
        mf52_jit.add_counts(tire, counts)
    return out[0].reshape(shape), out[1].reshape(shape)


def friction_mu(tire, fz, lateral):
    """mu_x(Fz) (``lateral`` False) or mu_y(Fz) of a friction tire at loads ``fz`` (any shape, N)."""
    P = pack(tire)
    fz = np.asarray(fz, dtype=float)
    flat = np.ascontiguousarray(fz.ravel())
    out = np.empty(flat.size)
    friction_mu_array(P, flat, bool(lateral), out)
    return out.reshape(fz.shape)
