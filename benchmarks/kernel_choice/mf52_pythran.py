"""Experiment (issue 16 item 6): the MF 5.2 point kernel of ``lapsim/tires/mf52_jit.py`` for Pythran.

The kernel section of ``mf52_jit.py`` (from ``_lin`` to ``mf52_array``) copied verbatim with its ``@njit``
decorators removed (benchmarks/kernel_choice/README.md says how it was made), the parameter-layout indices
as plain module constants, and the ``pythran export`` lines below.  Runs as plain Python unchanged; ``pythran
-O2`` compiles it to a C++ extension.
"""

#pythran export mf52_point(float64[:], float64, float64, float64, float64, float64, bool, int64[:])
#pythran export mf52_array(float64[:], float64[:, :], float64, bool, float64[:, :], int, int)

import math

import numpy as np

_EPS = 1e-12
_TWO_PI = 2.0 / math.pi

MF61 = 0
MEASURED = 1
SYMMETRIC = 2
FZ_LO = 3
FZ_HI = 4
FZMIN = 5
FZMAX = 6
FNOMIN = 7
KPUMIN = 8
KPUMAX = 9
ALPMIN = 10
ALPMAX = 11
CAMMIN = 12
CAMMAX = 13
FZ0 = 14
INV_FZ0 = 15
LGAX = 16
LGAY = 17
LGAZ = 18
LKYC = 19
LKZC = 20
SHX_0 = 21
SHX_1 = 22
SVX_0 = 23
SVX_1 = 24
MUX_0 = 25
MUX_1 = 26
MPDX3 = 27
EX_0 = 28
EX_1 = 29
EX_2 = 30
PEX4 = 31
KX_0 = 32
KX_1 = 33
PKX3 = 34
CX = 35
CY = 36
MUY_0 = 37
MUY_1 = 38
MPDY3 = 39
KYDEN_0 = 40
KYDEN_1 = 41
KY_C = 42
PKY4 = 43
MPKY3 = 44
SVYG_0 = 45
SVYG_1 = 46
SVY_0 = 47
SVY_1 = 48
KYG0_0 = 49
KYG0_1 = 50
SHY_0 = 51
SHY_1 = 52
PHY3 = 53
PEY5 = 54
EY_SIGN = 55
EYCAM_0 = 56
EYCAM_1 = 57
EY_0 = 58
EY_1 = 59
SHT_0 = 60
SHT_1 = 61
SHTG_0 = 62
SHTG_1 = 63
BT_0 = 64
BT_1 = 65
BT_2 = 66
BT_L = 67
BT_CAM = 68
QBZ4 = 69
QBZ5 = 70
QBZ6 = 71
CT = 72
CT_ONE = 73
DT_C = 74
DT_0 = 75
DT_1 = 76
DT_CAM = 77
QDZ3 = 78
QDZ4 = 79
ET_0 = 80
ET_1 = 81
ET_2 = 82
ET_G = 83
ETG_0 = 84
ETG_1 = 85
ET_G2PI = 86
ET_ZERO = 87
BR0 = 88
BR1 = 89
DR_C = 90
DR0_0 = 91
DR0_1 = 92
DR1_0 = 93
DR1_1 = 94
DR2_0 = 95
DR2_1 = 96
SHXA = 97
SHXA_ON = 98
BXA_0 = 99
BXA_1 = 100
RBX2 = 101
EXA_CONST = 102
EXA = 103
EXA_0 = 104
EXA_1 = 105
EXA_ZERO = 106
RCX1 = 107
RCX_ONE = 108
SHYK_0 = 109
SHYK_1 = 110
SHYK_ON = 111
BYK_0 = 112
BYK_1 = 113
RBY2 = 114
RBY3 = 115
EYK_CONST = 116
EYK = 117
EYK_0 = 118
EYK_1 = 119
EYK_ZERO = 120
RCY1 = 121
RCY_ONE = 122
SVYK_ON = 123
DVYK_0 = 124
DVYK_1 = 125
RVY3 = 126
RVY4 = 127
RVY5 = 128
RVY6 = 129
LVYKA = 130
S_C = 131
SFY_0 = 132
SFY_1 = 133
SG_0 = 134
SG_1 = 135


# ---- the kernel ---------------------------------------------------------------------------------------------
def _lin(c0, c1, x):
    """``c0 + c1 x``; the constant c0 when c1 = 0 (the term is skipped)."""
    if c1 == 0.0:
        return c0
    return c0 + c1 * x


def _quad(c0, c1, c2, x):
    """``c0 + c1 x + c2 x^2``, each term with a zero coefficient skipped."""
    out = c0
    if c1 != 0.0:
        out = out + c1 * x
    if c2 != 0.0:
        out = out + c2 * (x * x)
    return out


def _sign(x):
    """numpy's sign: 1, -1, 0 (for either zero), NaN for NaN."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return x


def _min1(x):
    """numpy's ``minimum(x, 1)`` (NaN propagates)."""
    return x if (x < 1.0 or x != x) else 1.0


def _max0(x):
    """numpy's ``maximum(x, 0)`` (NaN propagates)."""
    return x if (x > 0.0 or x != x) else 0.0


def _safe_div(num, den):
    """``num / den`` with ``|den| < 1e-12`` replaced by ``+-1e-12`` (the sign of den, +1e-12 for a zero)."""
    if abs(den) < _EPS:
        den = -_EPS if den < 0.0 else _EPS
    return num / den


def _cos_atan(x):
    """cos(atan x) = 1/sqrt(1 + x^2)."""
    return 1.0 / math.sqrt(1.0 + x * x)


def _mf(b, c, d, e, x):
    """Magic Formula ``D sin(C atan(Bx - E(Bx - atan(Bx))))``."""
    bx = b * x
    return d * math.sin(c * math.atan(bx - e * (bx - math.atan(bx))))


def _cos_mf(b, c, e, x, e_zero, c_one):
    """Weighting function ``cos(C atan(Bx - E(Bx - atan(Bx))))``; ``e_zero``: E is the constant 0 (``y = Bx``),
    ``c_one``: C = 1 (``1/sqrt(1 + y^2)``)."""
    bx = b * x
    y = bx if e_zero else bx - e * (bx - math.atan(bx))
    if c_one:
        return 1.0 / math.sqrt(1.0 + y * y)
    return math.cos(c * math.atan(y))


def _evaluate(P, fz, kappa, alpha_w, gamma, combined):
    """Fx, Fy, Mz (ISO-W, the measured side) at clipped inputs with fz > 0: ``MagicFormula52._evaluate`` for one
    element (equation numbers of Pacejka 2006, section 4.3.2)."""
    mf61 = P[MF61] != 0.0
    dfz = (fz - P[FZ0]) * P[INV_FZ0]                        # (4.E2)
    a = math.tan(alpha_w)                                   # alpha*  (4.E3)
    gs = math.sin(gamma)                                    # gamma*  (4.E4)
    if mf61:
        gx = gs
        gy = gs
        gz = gs
        gyv = gs * P[LKYC]
    else:
        gy = gs * P[LGAY]
        gx = gs * P[LGAX]
        gyv = gy
        gz = gs * P[LGAZ]
    cos_a = 1.0 / math.sqrt(1.0 + a * a)                    # cos(alpha) for |alpha| < pi/2

    # ---- longitudinal force, pure slip (4.E9-4.E18)
    shx = _lin(P[SHX_0], P[SHX_1], dfz)                     # (4.E17)
    svx = fz * _lin(P[SVX_0], P[SVX_1], dfz)                # (4.E18)
    kx = kappa + shx                                        # (4.E10)
    mux = _lin(P[MUX_0], P[MUX_1], dfz)                     # (4.E13)
    if P[MPDX3] != 0.0:
        mux = mux * (1.0 + P[MPDX3] * (gx * gx))
    dx = mux * fz                                           # (4.E12)
    ex = _quad(P[EX_0], P[EX_1], P[EX_2], dfz)              # (4.E14)
    if P[PEX4] != 0.0:
        ex = ex * (1.0 - P[PEX4] * _sign(kx))
    ex = _min1(ex)
    kxk = fz * _lin(P[KX_0], P[KX_1], dfz)                  # (4.E15)
    if P[PKX3] != 0.0:
        kxk = kxk * math.exp(P[PKX3] * dfz)
    cx = P[CX]                                              # (4.E11)
    bx = _safe_div(kxk, cx * dx)                            # (4.E16)
    fx0 = _mf(bx, cx, dx, ex, kx) + svx                     # (4.E9)

    # ---- lateral force, pure slip (4.E19-4.E30)
    cy = P[CY]                                              # (4.E21)
    muy = _lin(P[MUY_0], P[MUY_1], dfz)                     # (4.E23)
    gy2 = gy * gy
    if P[MPDY3] != 0.0:
        muy = muy * (1.0 + P[MPDY3] * gy2)
    dy = muy * fz                                           # (4.E22)
    den = _lin(P[KYDEN_0], P[KYDEN_1], gy2)                 # (4.E25)
    kya = P[KY_C] * math.sin(P[PKY4] * math.atan(fz / den))
    if P[MPKY3] != 0.0:
        kya = kya * (1.0 + P[MPKY3] * abs(gy))
    svyg = fz * _lin(P[SVYG_0], P[SVYG_1], dfz) * gyv       # (4.E29)
    svy = fz * _lin(P[SVY_0], P[SVY_1], dfz) + svyg
    if mf61:                                                # (4.E27), MF 6.1: from K_yg0
        kyg0 = fz * _lin(P[KYG0_0], P[KYG0_1], dfz)
        shy = _lin(P[SHY_0], P[SHY_1], dfz) + _safe_div(kyg0 * gs - svyg, kya)
    else:                                                   # PAC2002 (38)
        shy = _lin(P[SHY_0], P[SHY_1], dfz) + P[PHY3] * gy
    ay = a + shy                                            # (4.E20)
    ey_cam = 1.0                                            # (4.E24)
    if P[PEY5] != 0.0:
        ey_cam = 1.0 + P[PEY5] * gy2
    if P[EY_SIGN] != 0.0:
        ey_cam = ey_cam - _lin(P[EYCAM_0], P[EYCAM_1], gy) * _sign(ay)
    ey = _min1(_lin(P[EY_0], P[EY_1], dfz) * ey_cam)
    by = _safe_div(kya, cy * dy)                            # (4.E26)
    fy0 = _mf(by, cy, dy, ey, ay) + svy                     # (4.E19)

    # ---- aligning moment, pure slip (4.E31-4.E49)
    sht = _lin(P[SHT_0], P[SHT_1], dfz) + _lin(P[SHTG_0], P[SHTG_1], dfz) * gz  # (4.E35)
    at = a + sht                                            # (4.E34)
    agz = abs(gz)
    bt = _quad(P[BT_0], P[BT_1], P[BT_2], dfz) * P[BT_L]    # (4.E40)
    if P[BT_CAM] != 0.0:
        bt = bt * (1.0 + P[QBZ4] * gz + P[QBZ5] * agz + P[QBZ6] * gz * gz)
    ct = P[CT]                                              # (4.E41)
    dt = fz * P[DT_C] * _lin(P[DT_0], P[DT_1], dfz)         # (4.E42)
    if P[DT_CAM] != 0.0:
        dt = dt * (1.0 + P[QDZ3] * (agz if mf61 else gz) + P[QDZ4] * gz * gz)
    et = _quad(P[ET_0], P[ET_1], P[ET_2], dfz)              # (4.E44)
    if P[ET_G] != 0.0:
        g2pi = P[ET_G2PI] if P[ETG_1] == 0.0 else (P[ETG_0] + P[ETG_1] * gz) * _TWO_PI
        et = et * (1.0 + g2pi * math.atan(bt * ct * at))
    et = _min1(et)
    et_zero = P[ET_ZERO] != 0.0
    ct_one = P[CT_ONE] != 0.0
    shf = shy + _safe_div(svy, kya)                         # (4.E38)
    ar = a + shf                                            # (4.E37)
    br = P[BR0] + P[BR1] * by                               # (4.E45)
    gzr = gz * P[LKZC] if mf61 else gz
    dr = fz * P[DR_C] * (_lin(P[DR0_0], P[DR0_1], dfz) + _lin(P[DR1_0], P[DR1_1], dfz) * gzr  # (4.E47)
                         + _lin(P[DR2_0], P[DR2_1], dfz) * gzr * abs(gzr))
    if not combined:
        t0 = dt * _cos_mf(bt, ct, et, at, et_zero, ct_one) * cos_a  # (4.E33)
        mzr0 = dr * _cos_atan(br * ar) * cos_a              # (4.E36)
        return fx0, fy0, -t0 * fy0 + mzr0                   # (4.E31)

    # ---- longitudinal force, combined slip (4.E50-4.E57)
    gs2 = gs * gs
    bxa = P[BXA_0] if P[BXA_1] == 0.0 else P[BXA_0] + P[BXA_1] * gs2  # (4.E54)
    bxa = bxa * _cos_atan(P[RBX2] * kappa)
    exa = P[EXA] if P[EXA_CONST] != 0.0 else _min1(_lin(P[EXA_0], P[EXA_1], dfz))  # (4.E56)
    exa_zero = P[EXA_ZERO] != 0.0
    rcx_one = P[RCX_ONE] != 0.0
    gxa = _cos_mf(bxa, P[RCX1], exa, a + P[SHXA], exa_zero, rcx_one)  # (4.E51, 4.E53)
    if P[SHXA_ON] != 0.0:
        gxa = gxa / _cos_mf(bxa, P[RCX1], exa, P[SHXA], exa_zero, rcx_one)  # (4.E52)
    fx = _max0(gxa) * fx0                                   # (4.E50)

    # ---- lateral force, combined slip (4.E58-4.E67)
    shyk = _lin(P[SHYK_0], P[SHYK_1], dfz)                  # (4.E65)
    byk = P[BYK_0] if P[BYK_1] == 0.0 else P[BYK_0] + P[BYK_1] * gs2  # (4.E62)
    byk = byk * _cos_atan(P[RBY2] * (a - P[RBY3]))
    eyk = P[EYK] if P[EYK_CONST] != 0.0 else _min1(_lin(P[EYK_0], P[EYK_1], dfz))  # (4.E64)
    eyk_zero = P[EYK_ZERO] != 0.0
    rcy_one = P[RCY_ONE] != 0.0
    gyk = _cos_mf(byk, P[RCY1], eyk, kappa + shyk, eyk_zero, rcy_one)  # (4.E59, 4.E61)
    if P[SHYK_ON] != 0.0:
        gyk = gyk / _cos_mf(byk, P[RCY1], eyk, shyk, eyk_zero, rcy_one)  # (4.E60)
    if P[SVYK_ON] != 0.0:
        dvyk = dy * (_lin(P[DVYK_0], P[DVYK_1], dfz) + P[RVY3] * gs) * _cos_atan(P[RVY4] * a)  # (4.E67)
        svyk = dvyk * math.sin(P[RVY5] * math.atan(P[RVY6] * kappa)) * P[LVYKA]  # (4.E66)
        fy = _max0(gyk) * fy0 + svyk                        # (4.E58)
        fy_s = fy - svyk
    else:
        fy = _max0(gyk) * fy0 + 0.0
        fy_s = fy

    # ---- aligning moment, combined slip (4.E71-4.E78)
    q = _safe_div(kxk, kya)
    ratio2 = q * q * (kappa * kappa)
    ateq = math.sqrt(at * at + ratio2) * _sign(at)          # (4.E77)
    areq = math.sqrt(ar * ar + ratio2) * _sign(ar)          # (4.E78)
    t = dt * _cos_mf(bt, ct, et, ateq, et_zero, ct_one) * cos_a  # (4.E72)
    mzr = dr * _cos_atan(br * areq) * cos_a                 # (4.E73)
    s = P[S_C] * (_lin(P[SFY_0], P[SFY_1], fy) + _lin(P[SG_0], P[SG_1], dfz) * gs)  # (4.E74)
    mz = mzr - t * fy_s + s * fx                            # (4.E71)
    return fx, fy, mz


def _mirror(P, side):
    """The mirror factor of a wheel on ``side`` (+1 left, -1 right; NaN counts as right): +1 on TYRESIDE (and
    always for SYMMETRIC), -1 on the other side."""
    if P[SYMMETRIC] != 0.0:
        return 1.0
    return P[MEASURED] if side >= 0.0 else -P[MEASURED]


def _point_w(P, fz, kappa, alpha_w, gamma_w, m, combined, counts):
    """One element of ``MagicFormula52._forces``: ``alpha_w``, ``gamma_w`` already mirrored (times m); the range
    test, clipping and counting, the load scaling and the mirrored outputs."""
    if (fz >= P[FZ_LO] and fz <= P[FZ_HI] and kappa >= P[KPUMIN] and kappa <= P[KPUMAX]
            and alpha_w >= P[ALPMIN] and alpha_w <= P[ALPMAX] and gamma_w >= P[CAMMIN] and gamma_w <= P[CAMMAX]):
        # loaded and in range (the usual case): nothing clipped or counted, Fz/Fz_c = 1 (x * 1.0 is exactly x,
        # so these are the unscaled outputs of the numpy path's in-range branch)
        fz_c = fz
        scale = 1.0
    else:
        loaded = fz > 0.0
        if loaded:
            if fz < P[FZMIN]:
                counts[0] += 1
            if fz > P[FZMAX]:
                counts[1] += 1
            fz_c = fz
        else:
            fz_c = P[FNOMIN]
        # np.clip: NaN stays NaN, a value equal to a bound is kept
        if fz_c < P[FZ_LO]:
            fz_c = P[FZ_LO]
        if fz_c > P[FZMAX]:
            fz_c = P[FZMAX]
        if kappa < P[KPUMIN]:
            counts[2] += 1
            kappa = P[KPUMIN]
        elif kappa > P[KPUMAX]:
            counts[2] += 1
            kappa = P[KPUMAX]
        if alpha_w < P[ALPMIN]:
            counts[3] += 1
            alpha_w = P[ALPMIN]
        elif alpha_w > P[ALPMAX]:
            counts[3] += 1
            alpha_w = P[ALPMAX]
        if gamma_w < P[CAMMIN]:
            counts[4] += 1
            gamma_w = P[CAMMIN]
        elif gamma_w > P[CAMMAX]:
            counts[4] += 1
            gamma_w = P[CAMMAX]
        scale = fz / fz_c if loaded else 0.0       # np.where(loaded, fz / fz_c, 0): a zero load carries nothing
    fx, fy, mz = _evaluate(P, fz_c, kappa, alpha_w, gamma_w, combined)
    return fx * scale, m * fy * scale, m * mz * scale


def mf52_point(P, fz, kappa, alpha, gamma, side, combined, counts):
    """``tire.forces(fz, kappa, alpha, gamma, side)`` (``combined``) or ``tire.pure_forces(...)`` for one wheel,
    in the lapsim convention (``alpha_W = -alpha``, mirrored for ``side`` +1.0 left / -1.0 right), with ``P`` =
    :func:`pack` ``(tire)``.  Clip events are added to ``counts`` (int64, length 5, order
    :data:`COUNT_KINDS`); merge them with :func:`add_counts`.  Returns ``(fx, fy, mz)``."""
    m = _mirror(P, side)
    return _point_w(P, fz, kappa, -m * alpha, gamma * m, m, combined, counts)


def mf52_array(P, X, alpha_sign, combined, out, lo, hi):
    """``MagicFormula52._forces`` over flat arrays, elements ``lo <= i < hi``: ``X`` (5, n) C-contiguous float64
    holds the broadcast inputs as rows fz, kappa, alpha, gamma, side; ``alpha_W = alpha_sign * alpha`` (-1.0: the
    lapsim convention, +1.0: ISO-W), mirrored per element for its side; ``combined`` True for combined slip, False
    for pure slip.  Writes rows fx, fy, mz of ``out`` (3, n) and returns the clip-event counts as a tuple in the
    order :data:`COUNT_KINDS`."""
    counts = np.zeros(5, np.int64)
    for i in range(lo, hi):
        m = _mirror(P, X[4, i])
        out[0, i], out[1, i], out[2, i] = _point_w(P, X[0, i], X[1, i], X[2, i] * (alpha_sign * m), X[3, i] * m,
                                                   m, combined, counts)
    return counts[0], counts[1], counts[2], counts[3], counts[4]


