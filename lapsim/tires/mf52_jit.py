"""Compiled (numba) Magic Formula 5.2 / PAC2002 kernel: the one implementation of the equations of
:class:`~lapsim.tires.mf52.MagicFormula52`, per element.

The equations are straight-line scalar code compiled once per machine (numba's cache), so a call costs little
more than the arithmetic.  ``MagicFormula52._forces`` calls :func:`forces` (array form, :func:`mf52_array`);
other kernels (the steady-state trim residuals) call :func:`mf52_point` per wheel.  ``LAPSIM_JIT=0`` runs this
source as Python.

Equations (Pacejka, *Tire and Vehicle Dynamics*, 2nd ed. 2006, section 4.3.2, in the PAC2002 / MF-Tyre 5.2 form,
with the MF 6.1 camber forms for FITTYP 61/62; ``docs/tires.md`` lists each one):

* inputs 4.E1-4.E4: ``F'z0 = FNOMIN LFZO``, ``dfz = (Fz - F'z0)/F'z0``, ``alpha* = tan alpha``,
  ``gamma* = sin gamma``;
* pure longitudinal slip 4.E9-4.E18 (``mu_x`` with PDX3, ``E_x`` with PEX3/PEX4 and ``<= 1``, ``K_xk`` with
  ``exp(PKX3 dfz)``);
* pure lateral slip 4.E19-4.E30 (``K_ya`` with PKY3 (PAC2002) / PKY4, PKY5; ``S_Hy`` with PHY3 gamma_y, or
  in MF 6.1 from ``K_yg0 = Fz (PKY6 + PKY7 dfz) LKYC``; ``E_y`` with PEY3-PEY5 and ``<= 1``);
* pure aligning moment 4.E31-4.E49 (``B_t`` with QBZ4-QBZ6, ``D_t`` with QDZ3/QDZ4, ``E_t`` with QEZ4/QEZ5
  and ``<= 1``, ``D_r`` with QDZ6-QDZ11);
* combined slip 4.E50-4.E67 (``G_xa`` with RHX1 and ``>= 0``, ``G_yk`` with RHY1/RHY2 and ``>= 0``,
  ``S_Vyk`` with RVY1-RVY6 and LVYKA) and the combined aligning moment 4.E71-4.E78 (``alpha_t,eq``,
  ``alpha_r,eq``, ``s`` with SSZ1-SSZ4).

Terms whose coefficient is zero are skipped (flags in the packed vector), and small denominators are guarded.
Per element: the validity-range clipping and clip counting, the load scaling ``Fz/Fz_clipped``, the zero force
at ``Fz <= 0`` and the TYRESIDE mirror (``lapsim.tires.mf52``'s module docstring).  Checked against hand-computed
points, closed forms and symmetry (``tests/tires/test_tires_mf52.py``) and for its shape, layout, clip-count and
chunking properties (``tests/tires/test_tires_mf52_jit.py``).

Interface
---------
* :func:`pack` ``(tire) -> P``: the tire's float64 parameter vector (layout: the index constants below),
  cached on the tire as ``tire._jit_params``.
* :func:`mf52_point` ``(P, fz, kappa, alpha, gamma, side, combined, counts) -> (fx, fy, mz)``: one wheel in the
  lapsim convention (``alpha_W = -alpha``), ``side`` +1.0 left / -1.0 right, ``combined`` True for ``forces``,
  False for ``pure_forces``; ``counts`` (int64, length 5) is incremented per clip event in the order
  :data:`COUNT_KINDS` = (fz_low, fz_high, kappa, alpha, gamma).  Callable from other ``njit`` functions.
* :func:`add_counts` ``(tire, counts)``: merge such counts into the tire's clip bookkeeping (``warnings()``).
* :func:`mf52_array`: the array form used by ``MagicFormula52._forces`` (through :func:`forces`).
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.jit import njit
from lapsim import threads

_EPS = 1e-12
_TWO_PI = 2.0 / math.pi

#: The clip-event kinds, in the order of the ``counts`` arrays (the keys of ``MagicFormula52._clips``).
COUNT_KINDS = ("fz_low", "fz_high", "kappa", "alpha", "gamma")

#: Layout of the packed parameter vector ``P`` (:func:`pack`).  Flags are 1.0 / 0.0.  ``*_0, *_1`` pairs are
#: the linear polynomials ``c0 + c1 x`` of the equations (``c1 = 0``: the term is skipped, the value is c0);
#: ``*_0, *_1, *_2`` the quadratic ones (each zero coefficient's term skipped).
LAYOUT = (
    # form and sides
    "MF61",          # 1.0: FITTYP 61/62 (MF 6.1 camber forms), 0.0: PAC2002
    "MEASURED",      # +1.0 TYRESIDE LEFT (or SYMMETRIC), -1.0 RIGHT
    "SYMMETRIC",     # 1.0: TYRESIDE SYMMETRIC (never mirrored)
    # validity ranges
    "FZ_LO",         # max(FZMIN, 1e-6 FNOMIN): lower load of the in-range test and of the load clip
    "FZ_HI",         # min(FZMAX, largest float): upper load of the in-range test (a finite load)
    "FZMIN", "FZMAX", "FNOMIN", "KPUMIN", "KPUMAX", "ALPMIN", "ALPMAX", "CAMMIN", "CAMMAX",
    # load and camber (4.E1-4.E4)
    "FZ0", "INV_FZ0", "LGAX", "LGAY", "LGAZ", "LKYC", "LKZC",
    # longitudinal, pure slip (4.E9-4.E18)
    "SHX_0", "SHX_1",             # S_Hx = (PHX1 + PHX2 dfz) LHX
    "SVX_0", "SVX_1",             # S_Vx / Fz = (PVX1 + PVX2 dfz) LVX LMUX
    "MUX_0", "MUX_1",             # (PDX1 + PDX2 dfz) LMUX
    "MPDX3",                      # -PDX3
    "EX_0", "EX_1", "EX_2",       # (PEX1 + PEX2 dfz + PEX3 dfz^2) LEX
    "PEX4",
    "KX_0", "KX_1",               # (PKX1 + PKX2 dfz) LKX
    "PKX3",
    "CX",                         # PCX1 LCX
    # lateral, pure slip (4.E19-4.E30)
    "CY",                         # PCY1 LCY
    "MUY_0", "MUY_1",             # (PDY1 + PDY2 dfz) LMUY
    "MPDY3",                      # -PDY3
    "KYDEN_0", "KYDEN_1",         # (PKY2 + PKY5 gamma_y^2) F'z0
    "KY_C",                       # PKY1 F'z0 LKY
    "PKY4",
    "MPKY3",                      # -PKY3
    "SVYG_0", "SVYG_1",           # (PVY3 + PVY4 dfz) LMUY
    "SVY_0", "SVY_1",             # (PVY1 + PVY2 dfz) LVY LMUY
    "KYG0_0", "KYG0_1",           # (PKY6 + PKY7 dfz) LKYC (MF 6.1)
    "SHY_0", "SHY_1",             # (PHY1 + PHY2 dfz) LHY
    "PHY3",
    "PEY5",
    "EY_SIGN",                    # flag: PEY3 or PEY4 non-zero
    "EYCAM_0", "EYCAM_1",         # PEY3 + PEY4 gamma_y
    "EY_0", "EY_1",               # (PEY1 + PEY2 dfz) LEY
    # aligning moment, pure slip (4.E31-4.E49)
    "SHT_0", "SHT_1",             # QHZ1 + QHZ2 dfz
    "SHTG_0", "SHTG_1",           # QHZ3 + QHZ4 dfz
    "BT_0", "BT_1", "BT_2",       # QBZ1 + QBZ2 dfz + QBZ3 dfz^2
    "BT_L",                       # LKY / LMUY
    "BT_CAM",                     # flag: QBZ4, QBZ5 or QBZ6 non-zero
    "QBZ4", "QBZ5", "QBZ6",
    "CT",                         # QCZ1
    "CT_ONE",                     # flag: QCZ1 == 1 (cos(atan y) = 1/sqrt(1 + y^2))
    "DT_C",                       # R0 / F'z0 LTR
    "DT_0", "DT_1",               # QDZ1 + QDZ2 dfz
    "DT_CAM",                     # flag: QDZ3 or QDZ4 non-zero
    "QDZ3", "QDZ4",
    "ET_0", "ET_1", "ET_2",       # QEZ1 + QEZ2 dfz + QEZ3 dfz^2
    "ET_G",                       # flag: QEZ4 or QEZ5 non-zero
    "ETG_0", "ETG_1",             # QEZ4 + QEZ5 gamma_z
    "ET_G2PI",                    # QEZ4 (2/pi), the factor when QEZ5 = 0
    "ET_ZERO",                    # flag: E_t is the constant 0 (the weighting function's short form)
    "BR0", "BR1",                 # B_r = QBZ9 LKY/LMUY + QBZ10 (PCY1 LCY) B_y
    "DR_C",                       # R0 LMUY
    "DR0_0", "DR0_1",             # (QDZ6 + QDZ7 dfz) LRES
    "DR1_0", "DR1_1",             # QDZ8 + QDZ9 dfz
    "DR2_0", "DR2_1",             # QDZ10 + QDZ11 dfz
    # longitudinal, combined slip (4.E50-4.E57)
    "SHXA",                       # RHX1
    "SHXA_ON",                    # flag: RHX1 non-zero
    "BXA_0", "BXA_1",             # (RBX1 + RBX3 gamma*^2) LXAL
    "RBX2",
    "EXA_CONST",                  # flag: REX2 == 0 (E_xa is the constant EXA)
    "EXA",                        # min(REX1, 1)
    "EXA_0", "EXA_1",             # REX1 + REX2 dfz
    "EXA_ZERO",                   # flag: E_xa is the constant 0
    "RCX1",
    "RCX_ONE",                    # flag: RCX1 == 1
    # lateral, combined slip (4.E58-4.E67)
    "SHYK_0", "SHYK_1",           # RHY1 + RHY2 dfz
    "SHYK_ON",                    # flag: RHY1 or RHY2 non-zero
    "BYK_0", "BYK_1",             # (RBY1 + RBY4 gamma*^2) LYKA
    "RBY2", "RBY3",
    "EYK_CONST",                  # flag: REY2 == 0
    "EYK",                        # min(REY1, 1)
    "EYK_0", "EYK_1",             # REY1 + REY2 dfz
    "EYK_ZERO",                   # flag: E_yk is the constant 0
    "RCY1",
    "RCY_ONE",                    # flag: RCY1 == 1
    "SVYK_ON",                    # flag: RVY1, RVY2 or RVY3 non-zero
    "DVYK_0", "DVYK_1",           # RVY1 + RVY2 dfz
    "RVY3", "RVY4", "RVY5", "RVY6",
    "LVYKA",
    # aligning moment, combined slip (4.E71-4.E78)
    "S_C",                        # R0 LS
    "SFY_0", "SFY_1",             # SSZ1 + SSZ2/F'z0 Fy
    "SG_0", "SG_1",               # SSZ3 + SSZ4 dfz
)
(MF61, MEASURED, SYMMETRIC,
 FZ_LO, FZ_HI, FZMIN, FZMAX, FNOMIN, KPUMIN, KPUMAX, ALPMIN, ALPMAX, CAMMIN, CAMMAX,
 FZ0, INV_FZ0, LGAX, LGAY, LGAZ, LKYC, LKZC,
 SHX_0, SHX_1, SVX_0, SVX_1, MUX_0, MUX_1, MPDX3, EX_0, EX_1, EX_2, PEX4, KX_0, KX_1, PKX3, CX,
 CY, MUY_0, MUY_1, MPDY3, KYDEN_0, KYDEN_1, KY_C, PKY4, MPKY3, SVYG_0, SVYG_1, SVY_0, SVY_1, KYG0_0, KYG0_1,
 SHY_0, SHY_1, PHY3, PEY5, EY_SIGN, EYCAM_0, EYCAM_1, EY_0, EY_1,
 SHT_0, SHT_1, SHTG_0, SHTG_1, BT_0, BT_1, BT_2, BT_L, BT_CAM, QBZ4, QBZ5, QBZ6, CT, CT_ONE, DT_C, DT_0, DT_1,
 DT_CAM, QDZ3, QDZ4, ET_0, ET_1, ET_2, ET_G, ETG_0, ETG_1, ET_G2PI, ET_ZERO, BR0, BR1, DR_C, DR0_0, DR0_1,
 DR1_0, DR1_1, DR2_0, DR2_1,
 SHXA, SHXA_ON, BXA_0, BXA_1, RBX2, EXA_CONST, EXA, EXA_0, EXA_1, EXA_ZERO, RCX1, RCX_ONE,
 SHYK_0, SHYK_1, SHYK_ON, BYK_0, BYK_1, RBY2, RBY3, EYK_CONST, EYK, EYK_0, EYK_1, EYK_ZERO, RCY1, RCY_ONE,
 SVYK_ON, DVYK_0, DVYK_1, RVY3, RVY4, RVY5, RVY6, LVYKA,
 S_C, SFY_0, SFY_1, SG_0, SG_1) = range(len(LAYOUT))
N_PARAMS = len(LAYOUT)


# ---- packing (Python) --------------------------------------------------------------------------------------
def pack(tire) -> np.ndarray:
    """The packed parameter vector of a :class:`~lapsim.tires.mf52.MagicFormula52` (layout :data:`LAYOUT`),
    cached as ``tire._jit_params`` (the tire is immutable after construction).

    The constants are folded from the tire's coefficients ``tire.p`` (:func:`_pack`)."""
    P = tire.__dict__.get("_jit_params")
    if P is None:
        P = tire._jit_params = _pack(tire)
    return P


def _pack(tire) -> np.ndarray:
    """The parameter vector from the tire's coefficients ``tire.p``: each product is the Python-float expression
    the equations spell out (the order of the factors is part of the number), zero tests as 0/1 flags."""
    p = tire.p
    P = np.zeros(N_PARAMS)

    def lin(i, c0, c1):
        """``c0 + c1 dfz``: c1 = 0 is stored as +0.0 (the term is then skipped)."""
        P[i], P[i + 1] = float(c0), (0.0 if c1 == 0.0 else float(c1))

    def quad(i, coeffs):
        """``c0 + c1 x + c2 x^2``: coefficients after the last non-zero one stay 0."""
        P[i] = float(coeffs[0])
        last = max((j for j, c in enumerate(coeffs) if c != 0.0), default=0)
        for j, c in enumerate(coeffs[1:last + 1]):
            P[i + 1 + j] = 0.0 if c == 0.0 else float(c)

    def unless(value, skip, default):
        """``value`` unless it equals ``skip`` (then ``default``: the neutral element the kernel uses)."""
        return default if value == skip else float(value)

    fz0 = p["FNOMIN"] * p["LFZO"]
    r0 = p["UNLOADED_RADIUS"]
    # the linear polynomials in dfz
    lin(SHX_0, p["PHX1"] * p["LHX"], p["PHX2"] * p["LHX"])
    lin(SVX_0, p["PVX1"] * p["LVX"] * p["LMUX"], p["PVX2"] * p["LVX"] * p["LMUX"])
    lin(MUX_0, p["PDX1"] * p["LMUX"], p["PDX2"] * p["LMUX"])
    lin(KX_0, p["PKX1"] * p["LKX"], p["PKX2"] * p["LKX"])
    lin(MUY_0, p["PDY1"] * p["LMUY"], p["PDY2"] * p["LMUY"])
    lin(SVYG_0, p["PVY3"] * p["LMUY"], p["PVY4"] * p["LMUY"])
    lin(SVY_0, p["PVY1"] * p["LVY"] * p["LMUY"], p["PVY2"] * p["LVY"] * p["LMUY"])
    lin(KYG0_0, p["PKY6"] * p["LKYC"], p["PKY7"] * p["LKYC"])
    lin(SHY_0, p["PHY1"] * p["LHY"], p["PHY2"] * p["LHY"])
    lin(EY_0, p["PEY1"] * p["LEY"], p["PEY2"] * p["LEY"])
    lin(SHT_0, p["QHZ1"], p["QHZ2"])
    lin(SHTG_0, p["QHZ3"], p["QHZ4"])
    lin(DT_0, p["QDZ1"], p["QDZ2"])
    lin(DR0_0, p["QDZ6"] * p["LRES"], p["QDZ7"] * p["LRES"])
    lin(DR1_0, p["QDZ8"], p["QDZ9"])
    lin(DR2_0, p["QDZ10"], p["QDZ11"])
    lin(SHYK_0, p["RHY1"], p["RHY2"])
    lin(DVYK_0, p["RVY1"], p["RVY2"])
    lin(SG_0, p["SSZ3"], p["SSZ4"])
    lin(EXA_0, p["REX1"], p["REX2"])
    lin(EYK_0, p["REY1"], p["REY2"])

    P[MF61] = float(tire.form == "mf61")
    P[MEASURED] = float(tire._measured)
    P[SYMMETRIC] = float(tire.tyreside == "SYMMETRIC")
    # validity ranges (a finite load is required: fz / fz_c is exactly 1 only for finite fz)
    P[FZ_LO], P[KPUMIN], P[ALPMIN], P[CAMMIN] = max(p["FZMIN"], 1e-6 * p["FNOMIN"]), p["KPUMIN"], p["ALPMIN"], \
        p["CAMMIN"]
    P[FZ_HI], P[KPUMAX], P[ALPMAX], P[CAMMAX] = min(p["FZMAX"], np.finfo(float).max), p["KPUMAX"], p["ALPMAX"], \
        p["CAMMAX"]
    P[FZMIN], P[FZMAX], P[FNOMIN] = p["FZMIN"], p["FZMAX"], p["FNOMIN"]
    P[FZ0], P[INV_FZ0] = fz0, 1.0 / fz0
    P[LGAX], P[LGAY], P[LGAZ] = (unless(p[n], 1.0, 1.0) for n in ("LGAX", "LGAY", "LGAZ"))
    P[LKYC], P[LKZC] = p["LKYC"], p["LKZC"]
    # longitudinal, pure slip
    P[MPDX3], P[PEX4], P[PKX3], P[CX] = (unless(-p["PDX3"], 0.0, 0.0), unless(p["PEX4"], 0.0, 0.0),
                                         unless(p["PKX3"], 0.0, 0.0), p["PCX1"] * p["LCX"])
    quad(EX_0, (p["PEX1"] * p["LEX"], p["PEX2"] * p["LEX"], p["PEX3"] * p["LEX"]))
    # lateral, pure slip
    P[CY], P[MPDY3] = p["PCY1"] * p["LCY"], unless(-p["PDY3"], 0.0, 0.0)
    lin(KYDEN_0, p["PKY2"] * fz0, p["PKY5"] * fz0)
    P[KY_C], P[PKY4], P[MPKY3] = p["PKY1"] * fz0 * p["LKY"], p["PKY4"], unless(-p["PKY3"], 0.0, 0.0)
    P[PHY3], P[PEY5] = p["PHY3"], unless(p["PEY5"], 0.0, 0.0)
    P[EY_SIGN] = float(p["PEY3"] != 0.0 or p["PEY4"] != 0.0)
    lin(EYCAM_0, p["PEY3"], p["PEY4"])
    # aligning moment, pure slip
    quad(BT_0, (p["QBZ1"], p["QBZ2"], p["QBZ3"]))
    P[BT_L] = unless(p["LKY"] / p["LMUY"], 1.0, 1.0)
    P[BT_CAM] = float(p["QBZ4"] != 0.0 or p["QBZ5"] != 0.0 or p["QBZ6"] != 0.0)
    P[QBZ4], P[QBZ5], P[QBZ6] = p["QBZ4"], p["QBZ5"], p["QBZ6"]
    P[CT], P[CT_ONE], P[DT_C] = p["QCZ1"], float(p["QCZ1"] == 1.0), r0 / fz0 * p["LTR"]
    P[DT_CAM] = float(p["QDZ3"] != 0.0 or p["QDZ4"] != 0.0)
    P[QDZ3], P[QDZ4] = p["QDZ3"], p["QDZ4"]
    et = (p["QEZ1"], p["QEZ2"], p["QEZ3"])
    quad(ET_0, et)
    et_g = p["QEZ4"] != 0.0 or p["QEZ5"] != 0.0
    P[ET_G] = float(et_g)
    lin(ETG_0, p["QEZ4"], p["QEZ5"])
    P[ET_G2PI] = p["QEZ4"] * (2.0 / np.pi)           # the factor when QEZ5 = 0 (a Python-float product)
    et_scalar = et[1] == 0.0 and et[2] == 0.0 and not et_g
    P[ET_ZERO] = float(et_scalar and min(et[0], 1.0) == 0.0)
    P[BR0], P[BR1] = p["QBZ9"] * p["LKY"] / p["LMUY"], p["QBZ10"] * (p["PCY1"] * p["LCY"])
    P[DR_C] = r0 * p["LMUY"]
    # combined slip
    P[SHXA], P[SHXA_ON] = p["RHX1"], float(p["RHX1"] != 0.0)
    lin(BXA_0, p["RBX1"] * p["LXAL"], p["RBX3"] * p["LXAL"])
    P[RBX2] = p["RBX2"]
    exa_const = p["REX2"] == 0.0
    P[EXA_CONST], P[EXA] = float(exa_const), (min(p["REX1"], 1.0) if exa_const else math.nan)
    P[EXA_ZERO], P[RCX1], P[RCX_ONE] = float(exa_const and min(p["REX1"], 1.0) == 0.0), p["RCX1"], \
        float(p["RCX1"] == 1.0)
    P[SHYK_ON] = float(p["RHY1"] != 0.0 or p["RHY2"] != 0.0)
    lin(BYK_0, p["RBY1"] * p["LYKA"], p["RBY4"] * p["LYKA"])
    P[RBY2], P[RBY3] = p["RBY2"], p["RBY3"]
    eyk_const = p["REY2"] == 0.0
    P[EYK_CONST], P[EYK] = float(eyk_const), (min(p["REY1"], 1.0) if eyk_const else math.nan)
    P[EYK_ZERO], P[RCY1], P[RCY_ONE] = float(eyk_const and min(p["REY1"], 1.0) == 0.0), p["RCY1"], \
        float(p["RCY1"] == 1.0)
    P[SVYK_ON] = float(p["RVY1"] != 0.0 or p["RVY2"] != 0.0 or p["RVY3"] != 0.0)
    P[RVY3], P[RVY4], P[RVY5], P[RVY6] = p["RVY3"], p["RVY4"], p["RVY5"], p["RVY6"]
    P[LVYKA] = unless(p["LVYKA"], 1.0, 1.0)
    P[S_C] = r0 * p["LS"]
    lin(SFY_0, p["SSZ1"], p["SSZ2"] / fz0)
    return P


def add_counts(tire, counts) -> None:
    """Add a ``counts`` array (clip events in the order :data:`COUNT_KINDS`) to the tire's clip bookkeeping,
    which ``tire.warnings()`` reports."""
    clips = tire._clips
    for kind, n in zip(COUNT_KINDS, counts):
        n = int(n)
        if n:
            clips[kind] = clips.get(kind, 0) + n


# ---- the kernel ---------------------------------------------------------------------------------------------
@njit
def _lin(c0, c1, x):
    """``c0 + c1 x``; the constant c0 when c1 = 0 (the term is skipped)."""
    if c1 == 0.0:
        return c0
    return c0 + c1 * x


@njit
def _quad(c0, c1, c2, x):
    """``c0 + c1 x + c2 x^2``, each term with a zero coefficient skipped."""
    out = c0
    if c1 != 0.0:
        out = out + c1 * x
    if c2 != 0.0:
        out = out + c2 * (x * x)
    return out


@njit
def _sign(x):
    """numpy's sign: 1, -1, 0 (for either zero), NaN for NaN."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return x


@njit
def _min1(x):
    """numpy's ``minimum(x, 1)`` (NaN propagates)."""
    return x if (x < 1.0 or x != x) else 1.0


@njit
def _max0(x):
    """numpy's ``maximum(x, 0)`` (NaN propagates)."""
    return x if (x > 0.0 or x != x) else 0.0


@njit
def _safe_div(num, den):
    """``num / den`` with ``|den| < 1e-12`` replaced by ``+-1e-12`` (the sign of den, +1e-12 for a zero)."""
    if abs(den) < _EPS:
        den = -_EPS if den < 0.0 else _EPS
    return num / den


@njit
def _cos_atan(x):
    """cos(atan x) = 1/sqrt(1 + x^2)."""
    return 1.0 / math.sqrt(1.0 + x * x)


@njit
def _mf(b, c, d, e, x):
    """Magic Formula ``D sin(C atan(Bx - E(Bx - atan(Bx))))``."""
    bx = b * x
    return d * math.sin(c * math.atan(bx - e * (bx - math.atan(bx))))


@njit
def _cos_mf(b, c, e, x, e_zero, c_one):
    """Weighting function ``cos(C atan(Bx - E(Bx - atan(Bx))))``; ``e_zero``: E is the constant 0 (``y = Bx``),
    ``c_one``: C = 1 (``1/sqrt(1 + y^2)``)."""
    bx = b * x
    y = bx if e_zero else bx - e * (bx - math.atan(bx))
    if c_one:
        return 1.0 / math.sqrt(1.0 + y * y)
    return math.cos(c * math.atan(y))


@njit
def _evaluate(P, fz, kappa, alpha_w, gamma, combined):
    """Fx, Fy, Mz (ISO-W, the measured side) at clipped inputs with fz > 0, one element (equation numbers of
    Pacejka 2006, section 4.3.2)."""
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


@njit
def _mirror(P, side):
    """The mirror factor of a wheel on ``side`` (+1 left, -1 right; NaN counts as right): +1 on TYRESIDE (and
    always for SYMMETRIC), -1 on the other side."""
    if P[SYMMETRIC] != 0.0:
        return 1.0
    return P[MEASURED] if side >= 0.0 else -P[MEASURED]


@njit
def _point_w(P, fz, kappa, alpha_w, gamma_w, m, combined, counts):
    """One element of ``MagicFormula52._forces``: ``alpha_w``, ``gamma_w`` already mirrored (times m); the range
    test, clipping and counting, the load scaling and the mirrored outputs."""
    if (fz >= P[FZ_LO] and fz <= P[FZ_HI] and kappa >= P[KPUMIN] and kappa <= P[KPUMAX]
            and alpha_w >= P[ALPMIN] and alpha_w <= P[ALPMAX] and gamma_w >= P[CAMMIN] and gamma_w <= P[CAMMAX]):
        # loaded and in range (the usual case): nothing clipped or counted, Fz/Fz_c = 1 (x * 1.0 is exactly x)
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


@njit
def mf52_point(P, fz, kappa, alpha, gamma, side, combined, counts):
    """``tire.forces(fz, kappa, alpha, gamma, side)`` (``combined``) or ``tire.pure_forces(...)`` for one wheel,
    in the lapsim convention (``alpha_W = -alpha``, mirrored for ``side`` +1.0 left / -1.0 right), with ``P`` =
    :func:`pack` ``(tire)``.  Clip events are added to ``counts`` (int64, length 5, order
    :data:`COUNT_KINDS`); merge them with :func:`add_counts`.  Returns ``(fx, fy, mz)``."""
    m = _mirror(P, side)
    return _point_w(P, fz, kappa, -m * alpha, gamma * m, m, combined, counts)


@njit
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


# ---- the array call of MagicFormula52._forces (Python) -----------------------------------------------------
_FLOAT = np.dtype(float)
_NO_CLIPS = (0, 0, 0, 0, 0)


def forces(tire, fz, kappa, alpha, gamma, side, combined, alpha_sign):
    """``MagicFormula52._forces`` through :func:`mf52_array`: the inputs broadcast as numpy does, the outputs of
    the broadcast shape (numpy float64 scalars for 0-d inputs).  The inputs are copied into one (5, n) block; calls of
    ``2 * CHUNK_MIN`` points or more are split into contiguous chunks over the kernels' thread pool
    (:mod:`lapsim.threads`; the kernel releases the GIL), which changes no element's result."""
    P = tire.__dict__.get("_jit_params")
    if P is None:
        P = pack(tire)
    fz = np.asarray(fz, dtype=_FLOAT)
    kappa = np.asarray(kappa, dtype=_FLOAT)
    alpha = np.asarray(alpha, dtype=_FLOAT)
    gamma = np.asarray(gamma, dtype=_FLOAT)
    side = np.asarray(side, dtype=_FLOAT)
    key = (fz.shape, kappa.shape, alpha.shape, gamma.shape, side.shape)
    plan = _SHAPES.get(key)
    if plan is None:
        plan = _shape_plan(key)
    block, flat, n, shaped = plan
    X = np.empty(block)
    X[0] = fz
    X[1] = kappa
    X[2] = alpha
    X[3] = gamma
    X[4] = side
    if flat is not None:
        X = X.reshape(flat)
    out = np.empty((3, n))
    if n >= 2 * CHUNK_MIN and threads.budget() > 1:
        parts = threads.map_chunks(lambda lo, hi: mf52_array(P, X, alpha_sign, combined, out, lo, hi), n, CHUNK_MIN)
        counts = tuple(int(c) for c in np.sum(parts, axis=0))
    else:
        counts = mf52_array(P, X, alpha_sign, combined, out, 0, n)
    if counts != _NO_CLIPS:
        add_counts(tire, counts)
    if shaped is None:                      # 1-D
        return out[0], out[1], out[2]
    if shaped is _SCALAR:                   # 0-d: numpy float64 scalars
        return out[0, 0], out[1, 0], out[2, 0]
    out = out.reshape(shaped)
    return out[0], out[1], out[2]


_SCALAR = (3,)
_SHAPES: dict = {}
#: the smallest chunk of points worth a thread of its own
CHUNK_MIN = 1 << 17


def _fits(small, shape):
    """Whether an array of shape ``small`` broadcasts into ``shape`` without enlarging it."""
    if len(small) > len(shape):
        return False
    for a, b in zip(reversed(small), reversed(shape)):
        if a != 1 and a != b:
            return False
    return True


def _shape_plan(key):
    """For the input shapes ``key``: the shape of the input block, the (5, n) shape to flatten it to (None if it
    is already (5, n)), n, and the (3,) + shape to reshape the outputs to (None for 1-D, ``_SCALAR`` for 0-d).
    Cached (the solvers call with a few fixed shapes)."""
    fz_shape = key[0]
    if all(s == fz_shape for s in key[1:4]) and _fits(key[4], fz_shape):
        shape = fz_shape
    else:
        shape = np.broadcast_shapes(*key)
    n = math.prod(shape)
    plan = ((5,) + shape, None if len(shape) == 1 else (5, n), n,
            None if len(shape) == 1 else _SCALAR if not shape else (3,) + shape)
    if len(_SHAPES) >= 256:
        _SHAPES.clear()
    _SHAPES[key] = plan
    return plan
