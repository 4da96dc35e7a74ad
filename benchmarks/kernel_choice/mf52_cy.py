"""Experiment (issue 16 item 6): the MF 5.2 combined-slip point evaluation of ``lapsim/tires/mf52_jit.py``
(``mf52_point`` and its helpers ``_point_w``, ``_mirror``, ``_evaluate``, ``_lin`` ... ``_cos_mf``, and the array
loop ``mf52_array``) ported faithfully to Cython's pure-Python mode.

The same file runs two ways:

* plain Python (``import mf52_cy`` with no built extension next to it): ``import cython`` is Cython's shadow
  module, the ``cython.*`` annotations are no-ops and ``cython.cimports.libc.math`` is Python's ``math``;
* compiled: ``cythonize``/``cython -3`` + a C compiler make ``mf52_cy.<abi>.so``, which Python imports in its
  place; the helpers become C functions (``cython.cfunc``, inlined), the inputs typed memoryviews, the maths
  the C library's.

The equations, the order of every operation and the parameter layout (``P`` = ``lapsim.tires.mf52_jit.pack``)
are those of ``mf52_jit`` (read that module for the equation numbers); this is a copy for the measurement only
(benchmarks/kernel_choice/README.md), not a second implementation in ``lapsim/``.
"""

import cython
from cython.cimports.libc.math import atan, cos, exp, sin, sqrt, tan

_EPS = cython.declare(cython.double, 1e-12)
_TWO_PI = cython.declare(cython.double, 0.6366197723675814)   # 2/pi, the value of mf52_jit._TWO_PI

# ---- the packed parameter layout (generated from lapsim.tires.mf52_jit.LAYOUT) ----------------------------
MF61 = cython.declare(cython.Py_ssize_t, 0)
MEASURED = cython.declare(cython.Py_ssize_t, 1)
SYMMETRIC = cython.declare(cython.Py_ssize_t, 2)
FZ_LO = cython.declare(cython.Py_ssize_t, 3)
FZ_HI = cython.declare(cython.Py_ssize_t, 4)
FZMIN = cython.declare(cython.Py_ssize_t, 5)
FZMAX = cython.declare(cython.Py_ssize_t, 6)
FNOMIN = cython.declare(cython.Py_ssize_t, 7)
KPUMIN = cython.declare(cython.Py_ssize_t, 8)
KPUMAX = cython.declare(cython.Py_ssize_t, 9)
ALPMIN = cython.declare(cython.Py_ssize_t, 10)
ALPMAX = cython.declare(cython.Py_ssize_t, 11)
CAMMIN = cython.declare(cython.Py_ssize_t, 12)
CAMMAX = cython.declare(cython.Py_ssize_t, 13)
FZ0 = cython.declare(cython.Py_ssize_t, 14)
INV_FZ0 = cython.declare(cython.Py_ssize_t, 15)
LGAX = cython.declare(cython.Py_ssize_t, 16)
LGAY = cython.declare(cython.Py_ssize_t, 17)
LGAZ = cython.declare(cython.Py_ssize_t, 18)
LKYC = cython.declare(cython.Py_ssize_t, 19)
LKZC = cython.declare(cython.Py_ssize_t, 20)
SHX_0 = cython.declare(cython.Py_ssize_t, 21)
SHX_1 = cython.declare(cython.Py_ssize_t, 22)
SVX_0 = cython.declare(cython.Py_ssize_t, 23)
SVX_1 = cython.declare(cython.Py_ssize_t, 24)
MUX_0 = cython.declare(cython.Py_ssize_t, 25)
MUX_1 = cython.declare(cython.Py_ssize_t, 26)
MPDX3 = cython.declare(cython.Py_ssize_t, 27)
EX_0 = cython.declare(cython.Py_ssize_t, 28)
EX_1 = cython.declare(cython.Py_ssize_t, 29)
EX_2 = cython.declare(cython.Py_ssize_t, 30)
PEX4 = cython.declare(cython.Py_ssize_t, 31)
KX_0 = cython.declare(cython.Py_ssize_t, 32)
KX_1 = cython.declare(cython.Py_ssize_t, 33)
PKX3 = cython.declare(cython.Py_ssize_t, 34)
CX = cython.declare(cython.Py_ssize_t, 35)
CY = cython.declare(cython.Py_ssize_t, 36)
MUY_0 = cython.declare(cython.Py_ssize_t, 37)
MUY_1 = cython.declare(cython.Py_ssize_t, 38)
MPDY3 = cython.declare(cython.Py_ssize_t, 39)
KYDEN_0 = cython.declare(cython.Py_ssize_t, 40)
KYDEN_1 = cython.declare(cython.Py_ssize_t, 41)
KY_C = cython.declare(cython.Py_ssize_t, 42)
PKY4 = cython.declare(cython.Py_ssize_t, 43)
MPKY3 = cython.declare(cython.Py_ssize_t, 44)
SVYG_0 = cython.declare(cython.Py_ssize_t, 45)
SVYG_1 = cython.declare(cython.Py_ssize_t, 46)
SVY_0 = cython.declare(cython.Py_ssize_t, 47)
SVY_1 = cython.declare(cython.Py_ssize_t, 48)
KYG0_0 = cython.declare(cython.Py_ssize_t, 49)
KYG0_1 = cython.declare(cython.Py_ssize_t, 50)
SHY_0 = cython.declare(cython.Py_ssize_t, 51)
SHY_1 = cython.declare(cython.Py_ssize_t, 52)
PHY3 = cython.declare(cython.Py_ssize_t, 53)
PEY5 = cython.declare(cython.Py_ssize_t, 54)
EY_SIGN = cython.declare(cython.Py_ssize_t, 55)
EYCAM_0 = cython.declare(cython.Py_ssize_t, 56)
EYCAM_1 = cython.declare(cython.Py_ssize_t, 57)
EY_0 = cython.declare(cython.Py_ssize_t, 58)
EY_1 = cython.declare(cython.Py_ssize_t, 59)
SHT_0 = cython.declare(cython.Py_ssize_t, 60)
SHT_1 = cython.declare(cython.Py_ssize_t, 61)
SHTG_0 = cython.declare(cython.Py_ssize_t, 62)
SHTG_1 = cython.declare(cython.Py_ssize_t, 63)
BT_0 = cython.declare(cython.Py_ssize_t, 64)
BT_1 = cython.declare(cython.Py_ssize_t, 65)
BT_2 = cython.declare(cython.Py_ssize_t, 66)
BT_L = cython.declare(cython.Py_ssize_t, 67)
BT_CAM = cython.declare(cython.Py_ssize_t, 68)
QBZ4 = cython.declare(cython.Py_ssize_t, 69)
QBZ5 = cython.declare(cython.Py_ssize_t, 70)
QBZ6 = cython.declare(cython.Py_ssize_t, 71)
CT = cython.declare(cython.Py_ssize_t, 72)
CT_ONE = cython.declare(cython.Py_ssize_t, 73)
DT_C = cython.declare(cython.Py_ssize_t, 74)
DT_0 = cython.declare(cython.Py_ssize_t, 75)
DT_1 = cython.declare(cython.Py_ssize_t, 76)
DT_CAM = cython.declare(cython.Py_ssize_t, 77)
QDZ3 = cython.declare(cython.Py_ssize_t, 78)
QDZ4 = cython.declare(cython.Py_ssize_t, 79)
ET_0 = cython.declare(cython.Py_ssize_t, 80)
ET_1 = cython.declare(cython.Py_ssize_t, 81)
ET_2 = cython.declare(cython.Py_ssize_t, 82)
ET_G = cython.declare(cython.Py_ssize_t, 83)
ETG_0 = cython.declare(cython.Py_ssize_t, 84)
ETG_1 = cython.declare(cython.Py_ssize_t, 85)
ET_G2PI = cython.declare(cython.Py_ssize_t, 86)
ET_ZERO = cython.declare(cython.Py_ssize_t, 87)
BR0 = cython.declare(cython.Py_ssize_t, 88)
BR1 = cython.declare(cython.Py_ssize_t, 89)
DR_C = cython.declare(cython.Py_ssize_t, 90)
DR0_0 = cython.declare(cython.Py_ssize_t, 91)
DR0_1 = cython.declare(cython.Py_ssize_t, 92)
DR1_0 = cython.declare(cython.Py_ssize_t, 93)
DR1_1 = cython.declare(cython.Py_ssize_t, 94)
DR2_0 = cython.declare(cython.Py_ssize_t, 95)
DR2_1 = cython.declare(cython.Py_ssize_t, 96)
SHXA = cython.declare(cython.Py_ssize_t, 97)
SHXA_ON = cython.declare(cython.Py_ssize_t, 98)
BXA_0 = cython.declare(cython.Py_ssize_t, 99)
BXA_1 = cython.declare(cython.Py_ssize_t, 100)
RBX2 = cython.declare(cython.Py_ssize_t, 101)
EXA_CONST = cython.declare(cython.Py_ssize_t, 102)
EXA = cython.declare(cython.Py_ssize_t, 103)
EXA_0 = cython.declare(cython.Py_ssize_t, 104)
EXA_1 = cython.declare(cython.Py_ssize_t, 105)
EXA_ZERO = cython.declare(cython.Py_ssize_t, 106)
RCX1 = cython.declare(cython.Py_ssize_t, 107)
RCX_ONE = cython.declare(cython.Py_ssize_t, 108)
SHYK_0 = cython.declare(cython.Py_ssize_t, 109)
SHYK_1 = cython.declare(cython.Py_ssize_t, 110)
SHYK_ON = cython.declare(cython.Py_ssize_t, 111)
BYK_0 = cython.declare(cython.Py_ssize_t, 112)
BYK_1 = cython.declare(cython.Py_ssize_t, 113)
RBY2 = cython.declare(cython.Py_ssize_t, 114)
RBY3 = cython.declare(cython.Py_ssize_t, 115)
EYK_CONST = cython.declare(cython.Py_ssize_t, 116)
EYK = cython.declare(cython.Py_ssize_t, 117)
EYK_0 = cython.declare(cython.Py_ssize_t, 118)
EYK_1 = cython.declare(cython.Py_ssize_t, 119)
EYK_ZERO = cython.declare(cython.Py_ssize_t, 120)
RCY1 = cython.declare(cython.Py_ssize_t, 121)
RCY_ONE = cython.declare(cython.Py_ssize_t, 122)
SVYK_ON = cython.declare(cython.Py_ssize_t, 123)
DVYK_0 = cython.declare(cython.Py_ssize_t, 124)
DVYK_1 = cython.declare(cython.Py_ssize_t, 125)
RVY3 = cython.declare(cython.Py_ssize_t, 126)
RVY4 = cython.declare(cython.Py_ssize_t, 127)
RVY5 = cython.declare(cython.Py_ssize_t, 128)
RVY6 = cython.declare(cython.Py_ssize_t, 129)
LVYKA = cython.declare(cython.Py_ssize_t, 130)
S_C = cython.declare(cython.Py_ssize_t, 131)
SFY_0 = cython.declare(cython.Py_ssize_t, 132)
SFY_1 = cython.declare(cython.Py_ssize_t, 133)
SG_0 = cython.declare(cython.Py_ssize_t, 134)
SG_1 = cython.declare(cython.Py_ssize_t, 135)


# ---- the kernel ------------------------------------------------------------------------------------------
@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _lin(c0: cython.double, c1: cython.double, x: cython.double) -> cython.double:
    if c1 == 0.0:
        return c0
    return c0 + c1 * x


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _quad(c0: cython.double, c1: cython.double, c2: cython.double, x: cython.double) -> cython.double:
    out: cython.double = c0
    if c1 != 0.0:
        out = out + c1 * x
    if c2 != 0.0:
        out = out + c2 * (x * x)
    return out


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _sign(x: cython.double) -> cython.double:
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return x


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _min1(x: cython.double) -> cython.double:
    return x if (x < 1.0 or x != x) else 1.0


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _max0(x: cython.double) -> cython.double:
    return x if (x > 0.0 or x != x) else 0.0


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
@cython.cdivision(True)
def _safe_div(num: cython.double, den: cython.double) -> cython.double:
    if abs(den) < _EPS:
        den = -_EPS if den < 0.0 else _EPS
    return num / den


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
@cython.cdivision(True)
def _cos_atan(x: cython.double) -> cython.double:
    return 1.0 / sqrt(1.0 + x * x)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _mf(b: cython.double, c: cython.double, d: cython.double, e: cython.double, x: cython.double) -> cython.double:
    bx: cython.double = b * x
    return d * sin(c * atan(bx - e * (bx - atan(bx))))


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
@cython.cdivision(True)
def _cos_mf(b: cython.double, c: cython.double, e: cython.double, x: cython.double, e_zero: cython.bint,
            c_one: cython.bint) -> cython.double:
    bx: cython.double = b * x
    y: cython.double = bx if e_zero else bx - e * (bx - atan(bx))
    if c_one:
        return 1.0 / sqrt(1.0 + y * y)
    return cos(c * atan(y))


@cython.cfunc
@cython.exceptval(check=False)
@cython.nogil
@cython.cdivision(True)
@cython.boundscheck(False)
@cython.wraparound(False)
def _evaluate(P: cython.double[::1], fz: cython.double, kappa: cython.double, alpha_w: cython.double,
              gamma: cython.double, combined: cython.bint) -> tuple[cython.double, cython.double, cython.double]:
    mf61: cython.bint = P[MF61] != 0.0
    gx: cython.double
    gy: cython.double
    gz: cython.double
    gyv: cython.double
    dfz: cython.double = (fz - P[FZ0]) * P[INV_FZ0]
    a: cython.double = tan(alpha_w)
    gs: cython.double = sin(gamma)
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
    cos_a: cython.double = 1.0 / sqrt(1.0 + a * a)

    # ---- longitudinal force, pure slip (4.E9-4.E18)
    shx: cython.double = _lin(P[SHX_0], P[SHX_1], dfz)
    svx: cython.double = fz * _lin(P[SVX_0], P[SVX_1], dfz)
    kx: cython.double = kappa + shx
    mux: cython.double = _lin(P[MUX_0], P[MUX_1], dfz)
    if P[MPDX3] != 0.0:
        mux = mux * (1.0 + P[MPDX3] * (gx * gx))
    dx: cython.double = mux * fz
    ex: cython.double = _quad(P[EX_0], P[EX_1], P[EX_2], dfz)
    if P[PEX4] != 0.0:
        ex = ex * (1.0 - P[PEX4] * _sign(kx))
    ex = _min1(ex)
    kxk: cython.double = fz * _lin(P[KX_0], P[KX_1], dfz)
    if P[PKX3] != 0.0:
        kxk = kxk * exp(P[PKX3] * dfz)
    cx: cython.double = P[CX]
    bx: cython.double = _safe_div(kxk, cx * dx)
    fx0: cython.double = _mf(bx, cx, dx, ex, kx) + svx

    # ---- lateral force, pure slip (4.E19-4.E30)
    cy: cython.double = P[CY]
    muy: cython.double = _lin(P[MUY_0], P[MUY_1], dfz)
    gy2: cython.double = gy * gy
    if P[MPDY3] != 0.0:
        muy = muy * (1.0 + P[MPDY3] * gy2)
    dy: cython.double = muy * fz
    den: cython.double = _lin(P[KYDEN_0], P[KYDEN_1], gy2)
    kya: cython.double = P[KY_C] * sin(P[PKY4] * atan(fz / den))
    if P[MPKY3] != 0.0:
        kya = kya * (1.0 + P[MPKY3] * abs(gy))
    svyg: cython.double = fz * _lin(P[SVYG_0], P[SVYG_1], dfz) * gyv
    svy: cython.double = fz * _lin(P[SVY_0], P[SVY_1], dfz) + svyg
    kyg0: cython.double
    shy: cython.double
    if mf61:
        kyg0 = fz * _lin(P[KYG0_0], P[KYG0_1], dfz)
        shy = _lin(P[SHY_0], P[SHY_1], dfz) + _safe_div(kyg0 * gs - svyg, kya)
    else:
        shy = _lin(P[SHY_0], P[SHY_1], dfz) + P[PHY3] * gy
    ay: cython.double = a + shy
    ey_cam: cython.double = 1.0
    if P[PEY5] != 0.0:
        ey_cam = 1.0 + P[PEY5] * gy2
    if P[EY_SIGN] != 0.0:
        ey_cam = ey_cam - _lin(P[EYCAM_0], P[EYCAM_1], gy) * _sign(ay)
    ey: cython.double = _min1(_lin(P[EY_0], P[EY_1], dfz) * ey_cam)
    by: cython.double = _safe_div(kya, cy * dy)
    fy0: cython.double = _mf(by, cy, dy, ey, ay) + svy

    # ---- aligning moment, pure slip (4.E31-4.E49)
    sht: cython.double = _lin(P[SHT_0], P[SHT_1], dfz) + _lin(P[SHTG_0], P[SHTG_1], dfz) * gz
    at: cython.double = a + sht
    agz: cython.double = abs(gz)
    bt: cython.double = _quad(P[BT_0], P[BT_1], P[BT_2], dfz) * P[BT_L]
    if P[BT_CAM] != 0.0:
        bt = bt * (1.0 + P[QBZ4] * gz + P[QBZ5] * agz + P[QBZ6] * gz * gz)
    ct: cython.double = P[CT]
    dt: cython.double = fz * P[DT_C] * _lin(P[DT_0], P[DT_1], dfz)
    if P[DT_CAM] != 0.0:
        dt = dt * (1.0 + P[QDZ3] * (agz if mf61 else gz) + P[QDZ4] * gz * gz)
    et: cython.double = _quad(P[ET_0], P[ET_1], P[ET_2], dfz)
    g2pi: cython.double
    if P[ET_G] != 0.0:
        g2pi = P[ET_G2PI] if P[ETG_1] == 0.0 else (P[ETG_0] + P[ETG_1] * gz) * _TWO_PI
        et = et * (1.0 + g2pi * atan(bt * ct * at))
    et = _min1(et)
    et_zero: cython.bint = P[ET_ZERO] != 0.0
    ct_one: cython.bint = P[CT_ONE] != 0.0
    shf: cython.double = shy + _safe_div(svy, kya)
    ar: cython.double = a + shf
    br: cython.double = P[BR0] + P[BR1] * by
    gzr: cython.double = gz * P[LKZC] if mf61 else gz
    dr: cython.double = fz * P[DR_C] * (_lin(P[DR0_0], P[DR0_1], dfz) + _lin(P[DR1_0], P[DR1_1], dfz) * gzr
                                        + _lin(P[DR2_0], P[DR2_1], dfz) * gzr * abs(gzr))
    t0: cython.double
    mzr0: cython.double
    if not combined:
        t0 = dt * _cos_mf(bt, ct, et, at, et_zero, ct_one) * cos_a
        mzr0 = dr * _cos_atan(br * ar) * cos_a
        return fx0, fy0, -t0 * fy0 + mzr0

    # ---- longitudinal force, combined slip (4.E50-4.E57)
    gs2: cython.double = gs * gs
    bxa: cython.double = P[BXA_0] if P[BXA_1] == 0.0 else P[BXA_0] + P[BXA_1] * gs2
    bxa = bxa * _cos_atan(P[RBX2] * kappa)
    exa: cython.double = P[EXA] if P[EXA_CONST] != 0.0 else _min1(_lin(P[EXA_0], P[EXA_1], dfz))
    exa_zero: cython.bint = P[EXA_ZERO] != 0.0
    rcx_one: cython.bint = P[RCX_ONE] != 0.0
    gxa: cython.double = _cos_mf(bxa, P[RCX1], exa, a + P[SHXA], exa_zero, rcx_one)
    if P[SHXA_ON] != 0.0:
        gxa = gxa / _cos_mf(bxa, P[RCX1], exa, P[SHXA], exa_zero, rcx_one)
    fx: cython.double = _max0(gxa) * fx0

    # ---- lateral force, combined slip (4.E58-4.E67)
    shyk: cython.double = _lin(P[SHYK_0], P[SHYK_1], dfz)
    byk: cython.double = P[BYK_0] if P[BYK_1] == 0.0 else P[BYK_0] + P[BYK_1] * gs2
    byk = byk * _cos_atan(P[RBY2] * (a - P[RBY3]))
    eyk: cython.double = P[EYK] if P[EYK_CONST] != 0.0 else _min1(_lin(P[EYK_0], P[EYK_1], dfz))
    eyk_zero: cython.bint = P[EYK_ZERO] != 0.0
    rcy_one: cython.bint = P[RCY_ONE] != 0.0
    gyk: cython.double = _cos_mf(byk, P[RCY1], eyk, kappa + shyk, eyk_zero, rcy_one)
    if P[SHYK_ON] != 0.0:
        gyk = gyk / _cos_mf(byk, P[RCY1], eyk, shyk, eyk_zero, rcy_one)
    dvyk: cython.double
    svyk: cython.double
    fy: cython.double
    fy_s: cython.double
    if P[SVYK_ON] != 0.0:
        dvyk = dy * (_lin(P[DVYK_0], P[DVYK_1], dfz) + P[RVY3] * gs) * _cos_atan(P[RVY4] * a)
        svyk = dvyk * sin(P[RVY5] * atan(P[RVY6] * kappa)) * P[LVYKA]
        fy = _max0(gyk) * fy0 + svyk
        fy_s = fy - svyk
    else:
        fy = _max0(gyk) * fy0 + 0.0
        fy_s = fy

    # ---- aligning moment, combined slip (4.E71-4.E78)
    q: cython.double = _safe_div(kxk, kya)
    ratio2: cython.double = q * q * (kappa * kappa)
    ateq: cython.double = sqrt(at * at + ratio2) * _sign(at)
    areq: cython.double = sqrt(ar * ar + ratio2) * _sign(ar)
    t: cython.double = dt * _cos_mf(bt, ct, et, ateq, et_zero, ct_one) * cos_a
    mzr: cython.double = dr * _cos_atan(br * areq) * cos_a
    s: cython.double = P[S_C] * (_lin(P[SFY_0], P[SFY_1], fy) + _lin(P[SG_0], P[SG_1], dfz) * gs)
    mz: cython.double = mzr - t * fy_s + s * fx
    return fx, fy, mz


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
@cython.boundscheck(False)
@cython.wraparound(False)
def _mirror(P: cython.double[::1], side: cython.double) -> cython.double:
    if P[SYMMETRIC] != 0.0:
        return 1.0
    return P[MEASURED] if side >= 0.0 else -P[MEASURED]


@cython.cfunc
@cython.exceptval(check=False)
@cython.nogil
@cython.cdivision(True)
@cython.boundscheck(False)
@cython.wraparound(False)
def _point_w(P: cython.double[::1], fz: cython.double, kappa: cython.double, alpha_w: cython.double,
             gamma_w: cython.double, m: cython.double, combined: cython.bint,
             counts: cython.longlong[::1]) -> tuple[cython.double, cython.double, cython.double]:
    fz_c: cython.double
    scale: cython.double
    loaded: cython.bint
    if (fz >= P[FZ_LO] and fz <= P[FZ_HI] and kappa >= P[KPUMIN] and kappa <= P[KPUMAX]
            and alpha_w >= P[ALPMIN] and alpha_w <= P[ALPMAX] and gamma_w >= P[CAMMIN] and gamma_w <= P[CAMMAX]):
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
        scale = fz / fz_c if loaded else 0.0
    fx: cython.double
    fy: cython.double
    mz: cython.double
    fx, fy, mz = _evaluate(P, fz_c, kappa, alpha_w, gamma_w, combined)
    return fx * scale, m * fy * scale, m * mz * scale


def mf52_point(P: cython.double[::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
               gamma: cython.double, side: cython.double, combined: cython.bint, counts: cython.longlong[::1]):
    """``mf52_jit.mf52_point``: one wheel in the lapsim convention; returns (fx, fy, mz)."""
    m: cython.double = _mirror(P, side)
    return _point_w(P, fz, kappa, -m * alpha, gamma * m, m, combined, counts)


@cython.boundscheck(False)
@cython.wraparound(False)
def mf52_array(P: cython.double[::1], X: cython.double[:, ::1], alpha_sign: cython.double, combined: cython.bint,
               out: cython.double[:, ::1], lo: cython.Py_ssize_t, hi: cython.Py_ssize_t):
    """``mf52_jit.mf52_array``: elements lo <= i < hi of the (5, n) input block into the (3, n) output block;
    returns the clip counts (a tuple of 5)."""
    counts_a = bytearray(40)              # 5 int64 (no numpy needed at run time)
    counts: cython.longlong[::1] = memoryview(counts_a).cast("q")
    i: cython.Py_ssize_t
    m: cython.double
    fx: cython.double
    fy: cython.double
    mz: cython.double
    with cython.nogil:
        for i in range(lo, hi):
            m = _mirror(P, X[4, i])
            fx, fy, mz = _point_w(P, X[0, i], X[1, i], X[2, i] * (alpha_sign * m), X[3, i] * m, m, combined,
                                  counts)
            out[0, i] = fx
            out[1, i] = fy
            out[2, i] = mz
    return counts[0], counts[1], counts[2], counts[3], counts[4]
