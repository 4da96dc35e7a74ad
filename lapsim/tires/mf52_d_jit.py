"""Compiled (numba) Magic Formula 5.2 / PAC2002 kernel with analytic partial derivatives: one wheel's
``(Fx, Fy, Mz)`` of :func:`lapsim.tires.mf52_jit.mf52_point` (combined slip) and their partial derivatives with
respect to ``(Fz, kappa, alpha, gamma)``, for analytic Jacobians of the steady-state trim residuals.

Interface
---------
* :func:`mf52_point_d` ``(P, fz, kappa, alpha, gamma, side, counts, D) -> (fx, fy, mz)``: the arguments of
  ``mf52_point(P, fz, kappa, alpha, gamma, side, True, counts)`` plus ``D``, a float64 (3, 4) array it fills with
  ``D[r, q] = d out_r / d in_q``, out = (fx, fy, mz), in = (fz, kappa, alpha, gamma) in the lapsim convention as
  passed (the mirror ``alpha_W = -m alpha``, ``gamma_W = m gamma``, ``Fy, Mz`` times ``m``, ``m = _mirror(P,
  side)``, is inside the derivatives).  The returned values are bit for bit those of ``mf52_point`` (the same
  floating-point operations in the same order) and ``counts`` is incremented by the same clip events.
  Callable from other ``njit`` functions; allocates nothing.

Equations (Pacejka, *Tire and Vehicle Dynamics*, 2nd ed. 2006, section 4.3.2; the PAC2002 / MF 5.2 form, MF 6.1
camber forms for FITTYP 61/62), as ``mf52_jit._evaluate`` evaluates them:

* 4.E2-4.E4: ``dfz = (Fz - F'z0)/F'z0``, ``alpha* = tan alpha_W``, ``gamma* = sin gamma_W``; ``gamma_x,y,z``
  are gamma* times constants;
* 4.E9-4.E18: ``Fx0 = Dx sin(Cx atan(Bx kx - Ex(Bx kx - atan(Bx kx)))) + S_Vx``, ``kx = kappa + S_Hx(dfz)``,
  ``Dx = mu_x(dfz, gamma_x) Fz``, ``Ex = min(E(dfz) (1 - PEX4 sgn kx), 1)``, ``K_xk = Fz K(dfz) exp(PKX3 dfz)``,
  ``Bx = K_xk/(Cx Dx)``;
* 4.E19-4.E30: ``Fy0`` likewise in ``alpha_y = alpha* + S_Hy``, with ``K_ya = KY_C sin(PKY4 atan(Fz/den(gamma_y^2)))
  (1 - PKY3 |gamma_y|)``, ``S_Vy``, ``S_Hy`` (PHY3 gamma_y, or MF 6.1 ``(K_yg0 gamma* - S_Vyg)/K_ya``),
  ``Ey = min(E(dfz) (1 + PEY5 gamma_y^2 - (PEY3 + PEY4 gamma_y) sgn alpha_y), 1)``;
* 4.E31-4.E49: ``alpha_t = alpha* + S_Ht``, ``B_t``, ``D_t``, ``E_t = min(E(dfz)(1 + g(gamma_z) (2/pi)
  atan(B_t C_t alpha_t)), 1)``, ``alpha_r = alpha* + S_Hy + S_Vy/K_ya``, ``B_r = BR0 + BR1 By``, ``D_r``;
* 4.E50-4.E57: ``Fx = max(G_xa, 0) Fx0``, ``G_xa = cos(C atan(B_xa x - E(B_xa x - atan B_xa x)))``,
  ``x = alpha* + S_Hxa``, divided by its value at ``x = S_Hxa`` (RHX1 != 0), ``B_xa = B(gamma*^2)
  cos(atan(RBX2 kappa))``;
* 4.E58-4.E67: ``Fy = max(G_yk, 0) Fy0 + S_Vyk``, ``G_yk`` likewise in ``kappa + S_Hyk`` with ``B_yk = B(gamma*^2)
  cos(atan(RBY2 (alpha* - RBY3)))``, ``S_Vyk = Dy (RVY1 + RVY2 dfz + RVY3 gamma*) cos(atan(RVY4 alpha*))
  sin(RVY5 atan(RVY6 kappa)) LVYKA``;
* 4.E71-4.E78: ``Mz = D_r cos(atan(B_r alpha_r,eq)) cos alpha - t (Fy - S_Vyk) + s Fx``,
  ``t = D_t cos(C_t atan(B_t alpha_t,eq - E_t(...))) cos alpha``, ``alpha_{t,r},eq = sgn(alpha_{t,r})
  sqrt(alpha_{t,r}^2 + (K_xk/K_ya)^2 kappa^2)``, ``s = R0 LS (SSZ1 + SSZ2 Fy/F'z0 + (SSZ3 + SSZ4 dfz) gamma*)``.

Derivative rules.  The derivatives are those of the branch the value computation takes: quantities of (Fz,
gamma) only (dfz, gamma*, mu, D, K, B, C, E, S_H, S_V, ...) carry two partials, the slip-dependent ones four;
``d tan a = 1 + tan^2 a``, ``d atan y = 1/(1 + y^2)``, ``d sin(C atan y) = C cos(C atan y)/(1 + y^2)``,
``d (1 + y^2)^(-1/2) = -y (1 + y^2)^(-3/2)``, ``d sqrt = 1/(2 sqrt)``.  ``sgn`` is a constant (derivative 0; so
``alpha_eq`` has derivative 0 where ``alpha = 0`` exactly), ``|x|`` has derivative ``sgn x``, a clamped
``min(E, 1)`` / ``max(G, 0)`` is a constant, the small-denominator guard (``|den| < 1e-12`` -> ``+-1e-12``)
differentiates ``num/const``.  Clipped inputs: a kappa, alpha or gamma outside its validity range has derivative
0; a load outside the range is evaluated at ``Fz_c`` and scaled by ``Fz/Fz_c``, so ``d/dFz = F(Fz_c)/Fz_c`` and
the other partials are scaled by ``Fz/Fz_c``.  ``Fz <= 0`` (not loaded): values as ``mf52_point`` (zero) and all
derivatives 0.  NaN inputs give NaN (no exceptions).

Note: numba's on-disk cache is invalidated by edits of this file only, not of :mod:`lapsim.tires.mf52_jit`
whose helpers it compiles in: after changing that module, clear this module's cache too.
"""

from __future__ import annotations

import math

from lapsim.jit import njit
from lapsim.tires.mf52_jit import (  # noqa: F401  (the layout constants used below)
    _EPS, _TWO_PI, _cos_atan, _lin, _max0, _min1, _mirror, _quad, _sign,
    ALPMAX, ALPMIN, BR0, BR1, BT_0, BT_1, BT_2, BT_CAM, BT_L, BXA_0, BXA_1, BYK_0, BYK_1, CAMMAX, CAMMIN, CT,
    CT_ONE, CX, CY, DR0_0, DR0_1, DR1_0, DR1_1, DR2_0, DR2_1, DR_C, DT_0, DT_1, DT_C, DT_CAM, DVYK_0, DVYK_1,
    ET_0, ET_1, ET_2, ET_G, ET_G2PI, ET_ZERO, ETG_0, ETG_1, EX_0, EX_1, EX_2, EXA, EXA_0, EXA_1, EXA_CONST,
    EXA_ZERO, EY_0, EY_1, EY_SIGN, EYCAM_0, EYCAM_1, EYK, EYK_0, EYK_1, EYK_CONST, EYK_ZERO, FNOMIN, FZ0, FZ_HI,
    FZ_LO, FZMAX, FZMIN, INV_FZ0, KPUMAX, KPUMIN, KX_0, KX_1, KY_C, KYDEN_0, KYDEN_1, KYG0_0, KYG0_1, LGAX,
    LGAY, LGAZ, LKYC, LKZC, LVYKA, MF61, MPDX3, MPDY3, MPKY3, MUX_0, MUX_1, MUY_0, MUY_1, PEX4, PEY5, PHY3,
    PKX3, PKY4, QBZ4, QBZ5, QBZ6, QDZ3, QDZ4, RBX2, RBY2, RBY3, RCX1, RCX_ONE, RCY1, RCY_ONE, RVY3, RVY4, RVY5,
    RVY6, S_C, SFY_0, SFY_1, SG_0, SG_1, SHT_0, SHT_1, SHTG_0, SHTG_1, SHX_0, SHX_1, SHXA, SHXA_ON, SHY_0,
    SHY_1, SHYK_0, SHYK_1, SHYK_ON, SVX_0, SVX_1, SVY_0, SVY_1, SVYG_0, SVYG_1, SVYK_ON,
)


# ---- helpers: value (as mf52_jit computes it) and partials ---------------------------------------------------
@njit
def _sdiv(num, den):
    """``mf52_jit._safe_div(num, den)`` as ``(q, 1/den', qd)`` with den' the guarded denominator and ``qd = q``
    (``0`` where the guard replaced den by a constant): ``dq = (dnum - qd dden) / den'``."""
    if abs(den) < _EPS:
        den = -_EPS if den < 0.0 else _EPS
        q = num / den
        return q, 1.0 / den, 0.0
    q = num / den
    return q, 1.0 / den, q


@njit
def _mf_d(b, c, d, e, x):
    """``mf52_jit._mf(b, c, d, e, x) = d sin(c atan(bx - e(bx - atan bx)))`` and its partials with respect to
    b, d, e, x (c is a constant)."""
    bx = b * x
    r = bx - math.atan(bx)
    y = bx - e * r
    th = c * math.atan(y)
    s = math.sin(th)
    k = d * math.cos(th) * c / (1.0 + y * y)          # d value / dy
    bb = bx * bx
    kb = k * (1.0 - e * bb / (1.0 + bb))             # d value / d(bx)
    return d * s, kb * x, s, -k * r, kb * b


@njit
def _cos_mf_d(b, c, e, x, e_zero, c_one):
    """``mf52_jit._cos_mf(b, c, e, x, e_zero, c_one)`` and its partials with respect to b, e, x."""
    bx = b * x
    if e_zero:
        y = bx
        ybx = 1.0
        ye = 0.0
    else:
        r = bx - math.atan(bx)
        y = bx - e * r
        bb = bx * bx
        ybx = 1.0 - e * bb / (1.0 + bb)
        ye = -r
    if c_one:
        v = 1.0 / math.sqrt(1.0 + y * y)
        vy = -y * v * v * v
    else:
        th = c * math.atan(y)
        v = math.cos(th)
        vy = -math.sin(th) * c / (1.0 + y * y)
    k = vy * ybx
    return v, k * x, vy * ye, k * b


# ---- the Magic Formula with partials ---------------------------------------------------------------------------
@njit
def _evaluate_d(P, fz, kappa, alpha_w, gamma):
    """``mf52_jit._evaluate(P, fz, kappa, alpha_w, gamma, True)`` (clipped inputs, fz > 0, ISO-W, measured side)
    and the partials of (fx, fy, mz) with respect to (fz, kappa, alpha_w, gamma): a 15-tuple ``fx, fy, mz,
    fx_f, fx_k, fx_a, fx_g, fy_f, ..., mz_g``.  Suffixes: ``_f`` d/dfz, ``_k`` d/dkappa, ``_a`` d/dalpha_w,
    ``_g`` d/dgamma."""
    mf61 = P[MF61] != 0.0
    i0 = P[INV_FZ0]                                         # d dfz / dfz
    dfz = (fz - P[FZ0]) * P[INV_FZ0]                        # (4.E2)
    a = math.tan(alpha_w)                                   # alpha*  (4.E3)
    gs = math.sin(gamma)                                    # gamma*  (4.E4)
    gs_g = math.cos(gamma)
    if mf61:
        gx = gs
        gy = gs
        gz = gs
        gyv = gs * P[LKYC]
        gx_g = gs_g
        gy_g = gs_g
        gz_g = gs_g
        gyv_g = gs_g * P[LKYC]
    else:
        gy = gs * P[LGAY]
        gx = gs * P[LGAX]
        gyv = gy
        gz = gs * P[LGAZ]
        gy_g = gs_g * P[LGAY]
        gx_g = gs_g * P[LGAX]
        gyv_g = gy_g
        gz_g = gs_g * P[LGAZ]
    a2 = 1.0 + a * a
    a_a = a2                                                # d tan / d alpha = 1 + tan^2
    cos_a = 1.0 / math.sqrt(a2)                             # cos(alpha) for |alpha| < pi/2
    cos_a_a = -a * cos_a * (cos_a * cos_a) * a_a

    # ---- longitudinal force, pure slip (4.E9-4.E18): fz, gamma; kx: fz, kappa
    shx = _lin(P[SHX_0], P[SHX_1], dfz)                     # (4.E17)
    shx_f = P[SHX_1] * i0
    l_svx = _lin(P[SVX_0], P[SVX_1], dfz)
    svx = fz * l_svx                                        # (4.E18)
    svx_f = l_svx + fz * (P[SVX_1] * i0)
    kx = kappa + shx                                        # (4.E10)
    mux = _lin(P[MUX_0], P[MUX_1], dfz)                     # (4.E13)
    mux_f = P[MUX_1] * i0
    mux_g = 0.0
    if P[MPDX3] != 0.0:
        fac = 1.0 + P[MPDX3] * (gx * gx)
        mux_g = mux * (P[MPDX3] * 2.0 * gx * gx_g)
        mux = mux * fac
        mux_f = mux_f * fac
    dx = mux * fz                                           # (4.E12)
    dx_f = mux_f * fz + mux
    dx_g = mux_g * fz
    ex = _quad(P[EX_0], P[EX_1], P[EX_2], dfz)              # (4.E14)
    ex_f = (P[EX_1] + 2.0 * P[EX_2] * dfz) * i0
    if P[PEX4] != 0.0:
        fac = 1.0 - P[PEX4] * _sign(kx)
        ex = ex * fac
        ex_f = ex_f * fac
    if not (ex < 1.0 or ex != ex):
        ex_f = 0.0
    ex = _min1(ex)
    l_kx = _lin(P[KX_0], P[KX_1], dfz)
    kxk = fz * l_kx                                         # (4.E15)
    kxk_f = l_kx + fz * (P[KX_1] * i0)
    if P[PKX3] != 0.0:
        ee = math.exp(P[PKX3] * dfz)
        kxk_f = kxk_f * ee + kxk * ee * (P[PKX3] * i0)
        kxk = kxk * ee
    cx = P[CX]                                              # (4.E11)
    bx, inv, qd = _sdiv(kxk, cx * dx)                       # (4.E16)
    bx_f = (kxk_f - qd * (cx * dx_f)) * inv
    bx_g = -(qd * (cx * dx_g)) * inv
    v, vb, vd, ve, vx = _mf_d(bx, cx, dx, ex, kx)
    fx0 = v + svx                                           # (4.E9)
    fx0_f = vb * bx_f + vd * dx_f + ve * ex_f + vx * shx_f + svx_f
    fx0_k = vx
    fx0_g = vb * bx_g + vd * dx_g

    # ---- lateral force, pure slip (4.E19-4.E30): fz, gamma; ay: + alpha
    cy = P[CY]                                              # (4.E21)
    muy = _lin(P[MUY_0], P[MUY_1], dfz)                     # (4.E23)
    muy_f = P[MUY_1] * i0
    muy_g = 0.0
    gy2 = gy * gy
    gy2_g = 2.0 * gy * gy_g
    if P[MPDY3] != 0.0:
        fac = 1.0 + P[MPDY3] * gy2
        muy_g = muy * (P[MPDY3] * gy2_g)
        muy = muy * fac
        muy_f = muy_f * fac
    dy = muy * fz                                           # (4.E22)
    dy_f = muy_f * fz + muy
    dy_g = muy_g * fz
    den = _lin(P[KYDEN_0], P[KYDEN_1], gy2)                 # (4.E25)
    inv_den = 1.0 / den
    rky = fz / den
    th = P[PKY4] * math.atan(rky)
    kya = P[KY_C] * math.sin(th)
    kr = P[KY_C] * math.cos(th) * P[PKY4] / (1.0 + rky * rky)
    kya_f = kr * inv_den
    kya_g = -kr * rky * (P[KYDEN_1] * gy2_g) * inv_den
    if P[MPKY3] != 0.0:
        fac = 1.0 + P[MPKY3] * abs(gy)
        kya_g = kya_g * fac + kya * (P[MPKY3] * _sign(gy) * gy_g)
        kya_f = kya_f * fac
        kya = kya * fac
    l_svyg = _lin(P[SVYG_0], P[SVYG_1], dfz)
    fz_svyg = fz * l_svyg
    svyg = fz_svyg * gyv                                    # (4.E29)
    svyg_f = (l_svyg + fz * (P[SVYG_1] * i0)) * gyv
    svyg_g = fz_svyg * gyv_g
    l_svy = _lin(P[SVY_0], P[SVY_1], dfz)
    svy = fz * l_svy + svyg
    svy_f = l_svy + fz * (P[SVY_1] * i0) + svyg_f
    svy_g = svyg_g
    if mf61:                                                # (4.E27), MF 6.1: from K_yg0
        l_kyg0 = _lin(P[KYG0_0], P[KYG0_1], dfz)
        kyg0 = fz * l_kyg0
        kyg0_f = l_kyg0 + fz * (P[KYG0_1] * i0)
        q, inv, qd = _sdiv(kyg0 * gs - svyg, kya)
        shy = _lin(P[SHY_0], P[SHY_1], dfz) + q
        shy_f = P[SHY_1] * i0 + (kyg0_f * gs - svyg_f - qd * kya_f) * inv
        shy_g = (kyg0 * gs_g - svyg_g - qd * kya_g) * inv
    else:                                                   # PAC2002 (38)
        shy = _lin(P[SHY_0], P[SHY_1], dfz) + P[PHY3] * gy
        shy_f = P[SHY_1] * i0
        shy_g = P[PHY3] * gy_g
    ay = a + shy                                            # (4.E20)
    ey_cam = 1.0                                            # (4.E24)
    ey_cam_g = 0.0
    if P[PEY5] != 0.0:
        ey_cam = 1.0 + P[PEY5] * gy2
        ey_cam_g = P[PEY5] * gy2_g
    if P[EY_SIGN] != 0.0:
        say = _sign(ay)
        ey_cam = ey_cam - _lin(P[EYCAM_0], P[EYCAM_1], gy) * say
        ey_cam_g = ey_cam_g - P[EYCAM_1] * gy_g * say
    l_ey = _lin(P[EY_0], P[EY_1], dfz)
    ey = l_ey * ey_cam
    ey_f = P[EY_1] * i0 * ey_cam
    ey_g = l_ey * ey_cam_g
    if not (ey < 1.0 or ey != ey):
        ey_f = 0.0
        ey_g = 0.0
    ey = _min1(ey)
    by, inv, qd = _sdiv(kya, cy * dy)                       # (4.E26)
    by_f = (kya_f - qd * (cy * dy_f)) * inv
    by_g = (kya_g - qd * (cy * dy_g)) * inv
    v, vb, vd, ve, vx = _mf_d(by, cy, dy, ey, ay)
    fy0 = v + svy                                           # (4.E19)
    fy0_f = vb * by_f + vd * dy_f + ve * ey_f + vx * shy_f + svy_f
    fy0_a = vx * a_a
    fy0_g = vb * by_g + vd * dy_g + ve * ey_g + vx * shy_g + svy_g

    # ---- aligning moment, pure slip (4.E31-4.E49)
    l_shtg = _lin(P[SHTG_0], P[SHTG_1], dfz)
    sht = _lin(P[SHT_0], P[SHT_1], dfz) + l_shtg * gz       # (4.E35)
    sht_f = (P[SHT_1] + P[SHTG_1] * gz) * i0
    sht_g = l_shtg * gz_g
    at = a + sht                                            # (4.E34)
    agz = abs(gz)
    agz_g = _sign(gz) * gz_g
    bt = _quad(P[BT_0], P[BT_1], P[BT_2], dfz) * P[BT_L]    # (4.E40)
    bt_f = (P[BT_1] + 2.0 * P[BT_2] * dfz) * i0 * P[BT_L]
    bt_g = 0.0
    if P[BT_CAM] != 0.0:
        fac = 1.0 + P[QBZ4] * gz + P[QBZ5] * agz + P[QBZ6] * gz * gz
        bt_g = bt * (P[QBZ4] * gz_g + P[QBZ5] * agz_g + 2.0 * P[QBZ6] * gz * gz_g)
        bt = bt * fac
        bt_f = bt_f * fac
    ct = P[CT]                                              # (4.E41)
    l_dt = _lin(P[DT_0], P[DT_1], dfz)
    fz_dt = fz * P[DT_C]
    dt = fz_dt * l_dt                                       # (4.E42)
    dt_f = P[DT_C] * l_dt + fz_dt * (P[DT_1] * i0)
    dt_g = 0.0
    if P[DT_CAM] != 0.0:
        fac = 1.0 + P[QDZ3] * (agz if mf61 else gz) + P[QDZ4] * gz * gz
        dt_g = dt * (P[QDZ3] * (agz_g if mf61 else gz_g) + 2.0 * P[QDZ4] * gz * gz_g)
        dt = dt * fac
        dt_f = dt_f * fac
    et = _quad(P[ET_0], P[ET_1], P[ET_2], dfz)              # (4.E44)
    et_f = (P[ET_1] + 2.0 * P[ET_2] * dfz) * i0
    et_a = 0.0
    et_g = 0.0
    if P[ET_G] != 0.0:
        if P[ETG_1] == 0.0:
            g2pi = P[ET_G2PI]
            g2pi_g = 0.0
        else:
            g2pi = (P[ETG_0] + P[ETG_1] * gz) * _TWO_PI
            g2pi_g = P[ETG_1] * gz_g * _TWO_PI
        btc = bt * ct
        z = btc * at
        atz = math.atan(z)
        fac = 1.0 + g2pi * atz
        w = et * g2pi / (1.0 + z * z)                       # d et / dz
        et_a = w * (btc * a_a)
        et_g = et * g2pi_g * atz + w * (bt_g * ct * at + btc * sht_g)
        et_f = et_f * fac + w * (bt_f * ct * at + btc * sht_f)
        et = et * fac
    if not (et < 1.0 or et != et):
        et_f = 0.0
        et_a = 0.0
        et_g = 0.0
    et = _min1(et)
    et_zero = P[ET_ZERO] != 0.0
    ct_one = P[CT_ONE] != 0.0
    q, inv, qd = _sdiv(svy, kya)
    shf = shy + q                                           # (4.E38)
    shf_f = shy_f + (svy_f - qd * kya_f) * inv
    shf_g = shy_g + (svy_g - qd * kya_g) * inv
    ar = a + shf                                            # (4.E37)
    br = P[BR0] + P[BR1] * by                               # (4.E45)
    br_f = P[BR1] * by_f
    br_g = P[BR1] * by_g
    if mf61:
        gzr = gz * P[LKZC]
        gzr_g = gz_g * P[LKZC]
    else:
        gzr = gz
        gzr_g = gz_g
    l_dr1 = _lin(P[DR1_0], P[DR1_1], dfz)
    l_dr2 = _lin(P[DR2_0], P[DR2_1], dfz)
    agzr = abs(gzr)
    fz_dr = fz * P[DR_C]
    dr_in = _lin(P[DR0_0], P[DR0_1], dfz) + l_dr1 * gzr + l_dr2 * gzr * agzr
    dr = fz_dr * dr_in                                      # (4.E47)
    dr_f = P[DR_C] * dr_in + fz_dr * ((P[DR0_1] + P[DR1_1] * gzr + P[DR2_1] * gzr * agzr) * i0)
    dr_g = fz_dr * ((l_dr1 + 2.0 * l_dr2 * agzr) * gzr_g)

    # ---- longitudinal force, combined slip (4.E50-4.E57)
    gs2 = gs * gs
    gs2_g = 2.0 * gs * gs_g
    if P[BXA_1] == 0.0:                                     # (4.E54)
        bxa = P[BXA_0]
        bxa_g = 0.0
    else:
        bxa = P[BXA_0] + P[BXA_1] * gs2
        bxa_g = P[BXA_1] * gs2_g
    u = P[RBX2] * kappa
    cu = _cos_atan(u)
    bxa_k = bxa * (-u * cu * (cu * cu) * P[RBX2])
    bxa_g = bxa_g * cu
    bxa = bxa * cu
    if P[EXA_CONST] != 0.0:                                 # (4.E56)
        exa = P[EXA]
        exa_f = 0.0
    else:
        exa = _lin(P[EXA_0], P[EXA_1], dfz)
        exa_f = P[EXA_1] * i0 if (exa < 1.0 or exa != exa) else 0.0
        exa = _min1(exa)
    exa_zero = P[EXA_ZERO] != 0.0
    rcx_one = P[RCX_ONE] != 0.0
    gxa, vb, ve, vx = _cos_mf_d(bxa, P[RCX1], exa, a + P[SHXA], exa_zero, rcx_one)  # (4.E51, 4.E53)
    gxa_f = ve * exa_f
    gxa_k = vb * bxa_k
    gxa_a = vx * a_a
    gxa_g = vb * bxa_g
    if P[SHXA_ON] != 0.0:                                   # (4.E52)
        v, vb, ve, vx = _cos_mf_d(bxa, P[RCX1], exa, P[SHXA], exa_zero, rcx_one)
        gxa = gxa / v
        iv = 1.0 / v
        gxa_f = (gxa_f - gxa * (ve * exa_f)) * iv
        gxa_k = (gxa_k - gxa * (vb * bxa_k)) * iv
        gxa_a = gxa_a * iv
        gxa_g = (gxa_g - gxa * (vb * bxa_g)) * iv
    if not (gxa > 0.0 or gxa != gxa):
        gxa_f = 0.0
        gxa_k = 0.0
        gxa_a = 0.0
        gxa_g = 0.0
    gxa = _max0(gxa)
    fx = gxa * fx0                                          # (4.E50)
    fx_f = gxa_f * fx0 + gxa * fx0_f
    fx_k = gxa_k * fx0 + gxa * fx0_k
    fx_a = gxa_a * fx0
    fx_g = gxa_g * fx0 + gxa * fx0_g

    # ---- lateral force, combined slip (4.E58-4.E67)
    shyk = _lin(P[SHYK_0], P[SHYK_1], dfz)                  # (4.E65)
    shyk_f = P[SHYK_1] * i0
    if P[BYK_1] == 0.0:                                     # (4.E62)
        byk = P[BYK_0]
        byk_g = 0.0
    else:
        byk = P[BYK_0] + P[BYK_1] * gs2
        byk_g = P[BYK_1] * gs2_g
    u = P[RBY2] * (a - P[RBY3])
    cu = _cos_atan(u)
    byk_a = byk * (-u * cu * (cu * cu) * P[RBY2] * a_a)
    byk_g = byk_g * cu
    byk = byk * cu
    if P[EYK_CONST] != 0.0:                                 # (4.E64)
        eyk = P[EYK]
        eyk_f = 0.0
    else:
        eyk = _lin(P[EYK_0], P[EYK_1], dfz)
        eyk_f = P[EYK_1] * i0 if (eyk < 1.0 or eyk != eyk) else 0.0
        eyk = _min1(eyk)
    eyk_zero = P[EYK_ZERO] != 0.0
    rcy_one = P[RCY_ONE] != 0.0
    gyk, vb, ve, vx = _cos_mf_d(byk, P[RCY1], eyk, kappa + shyk, eyk_zero, rcy_one)  # (4.E59, 4.E61)
    gyk_f = ve * eyk_f + vx * shyk_f
    gyk_k = vx
    gyk_a = vb * byk_a
    gyk_g = vb * byk_g
    if P[SHYK_ON] != 0.0:                                   # (4.E60)
        v, vb, ve, vx = _cos_mf_d(byk, P[RCY1], eyk, shyk, eyk_zero, rcy_one)
        gyk = gyk / v
        iv = 1.0 / v
        gyk_f = (gyk_f - gyk * (ve * eyk_f + vx * shyk_f)) * iv
        gyk_k = gyk_k * iv
        gyk_a = (gyk_a - gyk * (vb * byk_a)) * iv
        gyk_g = (gyk_g - gyk * (vb * byk_g)) * iv
    if not (gyk > 0.0 or gyk != gyk):
        gyk_f = 0.0
        gyk_k = 0.0
        gyk_a = 0.0
        gyk_g = 0.0
    gyk = _max0(gyk)
    fys_f = gyk_f * fy0 + gyk * fy0_f                       # of max(G_yk, 0) Fy0
    fys_k = gyk_k * fy0
    fys_a = gyk_a * fy0 + gyk * fy0_a
    fys_g = gyk_g * fy0 + gyk * fy0_g
    if P[SVYK_ON] != 0.0:
        l_dv = _lin(P[DVYK_0], P[DVYK_1], dfz)
        dv_in = l_dv + P[RVY3] * gs
        u = P[RVY4] * a
        cu = _cos_atan(u)
        dy_in = dy * dv_in
        dvyk = dy_in * cu                                   # (4.E67)
        dvyk_f = (dy_f * dv_in + dy * (P[DVYK_1] * i0)) * cu
        dvyk_a = dy_in * (-u * cu * (cu * cu) * P[RVY4] * a_a)
        dvyk_g = (dy_g * dv_in + dy * (P[RVY3] * gs_g)) * cu
        w = P[RVY6] * kappa
        th = P[RVY5] * math.atan(w)
        sn = math.sin(th)
        svyk = dvyk * sn * P[LVYKA]                         # (4.E66)
        snl = sn * P[LVYKA]
        fy = gyk * fy0 + svyk                               # (4.E58)
        fy_s = fy - svyk
        fy_f = fys_f + dvyk_f * snl
        fy_k = fys_k + dvyk * (math.cos(th) * P[RVY5] * P[RVY6] / (1.0 + w * w)) * P[LVYKA]
        fy_a = fys_a + dvyk_a * snl
        fy_g = fys_g + dvyk_g * snl
    else:
        fy = gyk * fy0 + 0.0
        fy_s = fy
        fy_f = fys_f
        fy_k = fys_k
        fy_a = fys_a
        fy_g = fys_g

    # ---- aligning moment, combined slip (4.E71-4.E78)
    q, inv, qd = _sdiv(kxk, kya)
    q_f = (kxk_f - qd * kya_f) * inv
    q_g = -(qd * kya_g) * inv
    qq = q * q
    kk = kappa * kappa
    ratio2 = qq * kk
    h_f = q * q_f * kk                                      # half the partials of ratio2
    h_k = qq * kappa
    h_g = q * q_g * kk
    sat = _sign(at)
    sq = math.sqrt(at * at + ratio2)
    ateq = sq * sat                                         # (4.E77)
    c = sat / sq if sat != 0.0 else 0.0
    ateq_f = c * (at * sht_f + h_f)
    ateq_k = c * h_k
    ateq_a = c * (at * a_a)
    ateq_g = c * (at * sht_g + h_g)
    sar = _sign(ar)
    sq = math.sqrt(ar * ar + ratio2)
    areq = sq * sar                                         # (4.E78)
    c = sar / sq if sar != 0.0 else 0.0
    areq_f = c * (ar * shf_f + h_f)
    areq_k = c * h_k
    areq_a = c * (ar * a_a)
    areq_g = c * (ar * shf_g + h_g)
    v, vb, ve, vx = _cos_mf_d(bt, ct, et, ateq, et_zero, ct_one)
    dtv = dt * v
    t = dtv * cos_a                                         # (4.E72)
    t_f = (dt_f * v + dt * (vb * bt_f + ve * et_f + vx * ateq_f)) * cos_a
    t_k = dt * (vx * ateq_k) * cos_a
    t_a = dt * (ve * et_a + vx * ateq_a) * cos_a + dtv * cos_a_a
    t_g = (dt_g * v + dt * (vb * bt_g + ve * et_g + vx * ateq_g)) * cos_a
    bra = br * areq
    cb = _cos_atan(bra)
    drcb = dr * cb
    mzr = drcb * cos_a                                      # (4.E73)
    k = dr * (-bra * cb * (cb * cb)) * cos_a                # d mzr / d(br areq)
    mzr_f = dr_f * cb * cos_a + k * (br_f * areq + br * areq_f)
    mzr_k = k * (br * areq_k)
    mzr_a = k * (br * areq_a) + drcb * cos_a_a
    mzr_g = dr_g * cb * cos_a + k * (br_g * areq + br * areq_g)
    l_sg = _lin(P[SG_0], P[SG_1], dfz)
    s = P[S_C] * (_lin(P[SFY_0], P[SFY_1], fy) + l_sg * gs)  # (4.E74)
    sfy = P[S_C] * P[SFY_1]
    s_f = sfy * fy_f + P[S_C] * (P[SG_1] * i0 * gs)
    s_k = sfy * fy_k
    s_a = sfy * fy_a
    s_g = sfy * fy_g + P[S_C] * (l_sg * gs_g)
    mz = mzr - t * fy_s + s * fx                            # (4.E71)
    mz_f = mzr_f - (t_f * fy_s + t * fys_f) + (s_f * fx + s * fx_f)
    mz_k = mzr_k - (t_k * fy_s + t * fys_k) + (s_k * fx + s * fx_k)
    mz_a = mzr_a - (t_a * fy_s + t * fys_a) + (s_a * fx + s * fx_a)
    mz_g = mzr_g - (t_g * fy_s + t * fys_g) + (s_g * fx + s * fx_g)
    return (fx, fy, mz, fx_f, fx_k, fx_a, fx_g, fy_f, fy_k, fy_a, fy_g, mz_f, mz_k, mz_a, mz_g)


@njit
def mf52_point_d(P, fz, kappa, alpha, gamma, side, counts, D):
    """``mf52_jit.mf52_point(P, fz, kappa, alpha, gamma, side, True, counts)`` (the same values bit for bit and
    the same clip counts) and its partial derivatives: fills ``D`` (float64, (3, 4)) with ``D[r, q] = d out_r /
    d in_q``, out = (fx, fy, mz), in = (fz, kappa, alpha, gamma) in the lapsim convention.  Returns
    ``(fx, fy, mz)``.  See the module docstring for the derivative rules."""
    m = _mirror(P, side)
    alpha_w = -m * alpha
    gamma_w = gamma * m
    dk = 1.0                        # d(clipped input)/d(input): 0 where the input was clipped
    da = 1.0
    dg = 1.0
    fz_clip = False
    loaded = True
    if (fz >= P[FZ_LO] and fz <= P[FZ_HI] and kappa >= P[KPUMIN] and kappa <= P[KPUMAX]
            and alpha_w >= P[ALPMIN] and alpha_w <= P[ALPMAX] and gamma_w >= P[CAMMIN] and gamma_w <= P[CAMMAX]):
        fz_c = fz
        scale = 1.0
    else:                           # mf52_jit._point_w's clipping and counting
        loaded = fz > 0.0
        if loaded:
            if fz < P[FZMIN]:
                counts[0] += 1
            if fz > P[FZMAX]:
                counts[1] += 1
            fz_c = fz
        else:
            fz_c = P[FNOMIN]
        if fz_c < P[FZ_LO]:
            fz_c = P[FZ_LO]
            fz_clip = True
        if fz_c > P[FZMAX]:
            fz_c = P[FZMAX]
            fz_clip = True
        if kappa < P[KPUMIN]:
            counts[2] += 1
            kappa = P[KPUMIN]
            dk = 0.0
        elif kappa > P[KPUMAX]:
            counts[2] += 1
            kappa = P[KPUMAX]
            dk = 0.0
        if alpha_w < P[ALPMIN]:
            counts[3] += 1
            alpha_w = P[ALPMIN]
            da = 0.0
        elif alpha_w > P[ALPMAX]:
            counts[3] += 1
            alpha_w = P[ALPMAX]
            da = 0.0
        if gamma_w < P[CAMMIN]:
            counts[4] += 1
            gamma_w = P[CAMMIN]
            dg = 0.0
        elif gamma_w > P[CAMMAX]:
            counts[4] += 1
            gamma_w = P[CAMMAX]
            dg = 0.0
        scale = fz / fz_c if loaded else 0.0    # a zero load carries nothing (values 0, derivatives 0)
    # the values are bit for bit those of mf52_jit._evaluate (tests/tires/test_mf52_derivatives.py)
    (fx, fy, mz, fx_f, fx_k, fx_a, fx_g, fy_f, fy_k, fy_a, fy_g,
     mz_f, mz_k, mz_a, mz_g) = _evaluate_d(P, fz_c, kappa, alpha_w, gamma_w)
    if loaded:
        sk = scale * dk             # chain factors: kappa, alpha (alpha_W = -m alpha), gamma (gamma_W = m gamma);
        sa = -m * scale * da
        sg = m * scale * dg         # fy and mz are multiplied by m
        if fz_clip:                 # d/dfz of (fz / fz_c) F(fz_c) at a constant fz_c
            D[0, 0] = fx / fz_c
            D[1, 0] = m * fy / fz_c
            D[2, 0] = m * mz / fz_c
        else:
            D[0, 0] = fx_f * scale
            D[1, 0] = m * fy_f * scale
            D[2, 0] = m * mz_f * scale
        D[0, 1] = fx_k * sk
        D[0, 2] = fx_a * sa
        D[0, 3] = fx_g * sg
        D[1, 1] = m * fy_k * sk
        D[1, 2] = m * fy_a * sa
        D[1, 3] = m * fy_g * sg
        D[2, 1] = m * mz_k * sk
        D[2, 2] = m * mz_a * sa
        D[2, 3] = m * mz_g * sg
    else:
        for r in range(3):
            for j in range(4):
                D[r, j] = 0.0
    return fx * scale, m * fy * scale, m * mz * scale
