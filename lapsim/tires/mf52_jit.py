# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""Compiled Magic Formula 5.2 / PAC2002 kernel (Cython pure-Python mode): the one implementation of the
equations of :class:`~lapsim.tires.mf52.MagicFormula52`, per element, and of their partial derivatives.

The equations are straight-line scalar C code compiled ahead of time (an extension module of this name, built at
install), so a call costs little more than the arithmetic.  ``MagicFormula52._forces`` calls :func:`forces`
(array form, :func:`mf52_array`); other kernels (the steady-state trim residuals) call :func:`mf52_point` per
wheel, :func:`lapsim.tires.mf52_d_jit.mf52_point_d` with the partial derivatives and :func:`branch_bits` (the
fold search's smooth-piece test).  ``LAPSIM_JIT=0`` runs this source as Python (the same numbers).

**One value path.**  :func:`_evaluate` computes the forces once; asked for them, it carries the partial
derivatives with respect to (Fz, kappa, alpha_W, gamma) along the same operations (``want_d``: the derivative
kernel is built on the value path, not beside it, so the values are the same bit for bit with or without) and
records which side of each non-smooth operation the point lies on (``want_b``, :func:`branch_bits`).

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
  False for ``pure_forces``; ``counts`` (int64, (5,)) is incremented per clip event in the order
  :data:`COUNT_KINDS` = (fz_low, fz_high, kappa, alpha, gamma).  A C function (``cpdef``, no GIL) for the other
  kernels (``from cython.cimports.lapsim.tires.mf52_jit import mf52_point``; ``mf52_jit.pxd``), callable from
  Python.
* :func:`branch_bits` ``(P, fz, kappa, alpha, gamma, side) -> int``: the smooth piece of the Magic Formula a
  point lies on (:data:`BRANCH_BITS`).
* :func:`add_counts` ``(tire, counts)``: add such counts to the open clip log (:mod:`lapsim.tires.clips`).
* :func:`mf52_array`: the array form used by ``MagicFormula52._forces`` (through :func:`forces`); its loop runs
  without the GIL, so :func:`forces` splits large calls over :mod:`lapsim.threads`.

The layout indices (``MF61`` ... ``SG_1``) are C variables of the compiled module (declared in ``mf52_jit.pxd``),
assigned from :data:`LAYOUT`'s order, and exported to Python by the same rule (``mf52_jit.FZ_LO`` etc.).
"""

import math

import cython
import numpy as np
from cython.cimports.libc.math import atan, cos, exp, sin, sqrt, tan

from lapsim import threads
from lapsim.tires import clips

_EPS = 1e-12
_TWO_PI = 2.0 / math.pi

#: The clip-event kinds, in the order of the ``counts`` arrays (:data:`lapsim.tires.clips.KINDS`).
COUNT_KINDS = clips.KINDS

#: Layout of the packed parameter vector ``P`` (:func:`pack`).  Flags are 1.0 / 0.0.  ``*_0, *_1`` pairs are
#: the linear polynomials ``c0 + c1 x`` of the equations (``c1 = 0``: the term is skipped, the value is c0);
#: ``*_0, *_1, *_2`` the quadratic ones (each zero coefficient's term skipped).
LAYOUT = (
    # the tire model of the row (``lapsim.tires.tire_jit``: every packed tire row has its model id in slot 0;
    # the Magic Formula's is 0.0)
    "MODEL",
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
(MODEL, MF61, MEASURED, SYMMETRIC,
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
if cython.compiled:     # the indices are C variables there: export them to Python from the same rule
    globals().update({name: i for i, name in enumerate(LAYOUT)})

#: The bits of :func:`branch_bits` (bit i is 1 << i): E_x, E_y, E_t clamped at 1; E_xa or E_yk clamped at 1;
#: G_xa, G_yk clamped at 0; alpha_r, alpha_t < 0; gamma_W < 0; an input outside its validity range; Fz <= 0.
BRANCH_BITS = ("ex_clamp", "ey_clamp", "et_clamp", "exa_eyk_clamp", "gxa_clamp", "gyk_clamp", "alpha_r_neg",
               "alpha_t_neg", "gamma_neg", "clipped", "unloaded")
N_BRANCH_BITS = len(BRANCH_BITS)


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
    P[MODEL] = 0.0      # the Magic Formula's model id (lapsim.tires.tire_jit.TIRE_MF)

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
    """Add a ``counts`` array (clip events in the order :data:`COUNT_KINDS`) for ``tire`` to the log of the open
    clip-recording block (:func:`lapsim.tires.clips.add`)."""
    clips.add(tire, counts)


# ---- the kernel ---------------------------------------------------------------------------------------------
# C helpers (``cython.cfunc``, inlined, no GIL; plain functions when interpreted).
@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _lin(c0: cython.double, c1: cython.double, x: cython.double) -> cython.double:
    """``c0 + c1 x``; the constant c0 when c1 = 0 (the term is skipped)."""
    if c1 == 0.0:
        return c0
    return c0 + c1 * x


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _quad(c0: cython.double, c1: cython.double, c2: cython.double, x: cython.double) -> cython.double:
    """``c0 + c1 x + c2 x^2``, each term with a zero coefficient skipped."""
    out: cython.double = c0
    if c1 != 0.0:
        out = out + c1 * x
    if c2 != 0.0:
        out = out + c2 * (x * x)
    return out


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _sign(x: cython.double) -> cython.double:
    """numpy's sign: 1, -1, 0 (for either zero), NaN for NaN."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return x


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _min1(x: cython.double) -> cython.double:
    """numpy's ``minimum(x, 1)`` (NaN propagates)."""
    return x if (x < 1.0 or x != x) else 1.0


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _max0(x: cython.double) -> cython.double:
    """numpy's ``maximum(x, 0)`` (NaN propagates)."""
    return x if (x > 0.0 or x != x) else 0.0


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _safe_div(num: cython.double, den: cython.double) -> cython.double:
    """``num / den`` with ``|den| < 1e-12`` replaced by ``+-1e-12`` (the sign of den, +1e-12 for a zero)."""
    if abs(den) < _EPS:
        den = -_EPS if den < 0.0 else _EPS
    return num / den


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _sdiv(num: cython.double, den: cython.double) -> tuple[cython.double, cython.double, cython.double]:
    """:func:`_safe_div` ``(num, den)`` as ``(q, 1/den', qd)`` with den' the guarded denominator and ``qd = q``
    (``0`` where the guard replaced den by a constant): ``dq = (dnum - qd dden) / den'``."""
    q: cython.double
    if abs(den) < _EPS:
        den = -_EPS if den < 0.0 else _EPS
        q = num / den
        return q, 1.0 / den, 0.0
    q = num / den
    return q, 1.0 / den, q


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _cos_atan(x: cython.double) -> cython.double:
    """cos(atan x) = 1/sqrt(1 + x^2)."""
    return 1.0 / sqrt(1.0 + x * x)


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _mf(b: cython.double, c: cython.double, d: cython.double, e: cython.double, x: cython.double,
        want_d: cython.bint) -> tuple[cython.double, cython.double, cython.double, cython.double, cython.double]:
    """Magic Formula ``D sin(C atan(Bx - E(Bx - atan(Bx))))`` and, with ``want_d``, its partials with respect to
    b, d, e, x (c is a constant; else 0): ``(value, v_b, v_d, v_e, v_x)``."""
    bx: cython.double = b * x
    r: cython.double = bx - atan(bx)
    y: cython.double = bx - e * r
    th: cython.double = c * atan(y)
    s: cython.double = sin(th)
    if not want_d:
        return d * s, 0.0, 0.0, 0.0, 0.0
    k: cython.double = d * cos(th) * c / (1.0 + y * y)          # d value / dy
    bb: cython.double = bx * bx
    kb: cython.double = k * (1.0 - e * bb / (1.0 + bb))         # d value / d(bx)
    return d * s, kb * x, s, -k * r, kb * b


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _cos_mf(b: cython.double, c: cython.double, e: cython.double, x: cython.double, e_zero: cython.bint,
            c_one: cython.bint,
            want_d: cython.bint) -> tuple[cython.double, cython.double, cython.double, cython.double]:
    """Weighting function ``cos(C atan(Bx - E(Bx - atan(Bx))))``; ``e_zero``: E is the constant 0 (``y = Bx``),
    ``c_one``: C = 1 (``1/sqrt(1 + y^2)``); with ``want_d`` its partials with respect to b, e, x (else 0):
    ``(value, v_b, v_e, v_x)``."""
    bx: cython.double = b * x
    y: cython.double
    r: cython.double = 0.0
    v: cython.double
    th: cython.double = 0.0
    if e_zero:
        y = bx
    else:
        r = bx - atan(bx)
        y = bx - e * r
    if c_one:
        v = 1.0 / sqrt(1.0 + y * y)
    else:
        th = c * atan(y)
        v = cos(th)
    if not want_d:
        return v, 0.0, 0.0, 0.0
    ybx: cython.double = 1.0
    ye: cython.double = 0.0
    bb: cython.double
    if not e_zero:
        bb = bx * bx
        ybx = 1.0 - e * bb / (1.0 + bb)
        ye = -r
    vy: cython.double
    if c_one:
        vy = -y * v * v * v
    else:
        vy = -sin(th) * c / (1.0 + y * y)
    k: cython.double = vy * ybx
    return v, k * x, vy * ye, k * b


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _evaluate(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha_w: cython.double,
              gamma: cython.double, combined: cython.bint, want_d: cython.bint, E: cython.p_double,
              want_b: cython.bint, bits: cython.p_int) -> tuple[cython.double, cython.double, cython.double]:
    """Fx, Fy, Mz (ISO-W, the measured side) at clipped inputs with fz > 0, one element (equation numbers of
    Pacejka 2006, section 4.3.2): the one value path of the Magic Formula.

    With ``want_d`` (``combined`` only) also the partials of (fx, fy, mz) with respect to (fz, kappa, alpha_w,
    gamma) into ``E`` (12 doubles: ``E[4 r + q]``, r = fx, fy, mz, q = fz, kappa, alpha_w, gamma), the
    derivative of the branch the values take (:mod:`lapsim.tires.mf52_d_jit` gives the rules); the values are
    the same operations either way.  Local suffixes: ``_f`` d/dfz, ``_k`` d/dkappa, ``_a`` d/dalpha_w, ``_g``
    d/dgamma.  With ``want_b`` (``combined`` only) ORs the branch bits of the non-smooth operations into
    ``bits[0]`` (:data:`BRANCH_BITS`)."""
    mf61: cython.bint = P[MF61] != 0.0
    i0: cython.double = P[INV_FZ0]                          # d dfz / dfz
    dfz: cython.double = (fz - P[FZ0]) * P[INV_FZ0]         # (4.E2)
    a: cython.double = tan(alpha_w)                         # alpha*  (4.E3)
    gs: cython.double = sin(gamma)                          # gamma*  (4.E4)
    gs_g: cython.double = 0.0
    gx: cython.double
    gy: cython.double
    gz: cython.double
    gyv: cython.double
    gx_g: cython.double = 0.0
    gy_g: cython.double = 0.0
    gz_g: cython.double = 0.0
    gyv_g: cython.double = 0.0
    if want_d:
        gs_g = cos(gamma)
    if mf61:
        gx = gs
        gy = gs
        gz = gs
        gyv = gs * P[LKYC]
        if want_d:
            gx_g = gs_g
            gy_g = gs_g
            gz_g = gs_g
            gyv_g = gs_g * P[LKYC]
    else:
        gy = gs * P[LGAY]
        gx = gs * P[LGAX]
        gyv = gy
        gz = gs * P[LGAZ]
        if want_d:
            gy_g = gs_g * P[LGAY]
            gx_g = gs_g * P[LGAX]
            gyv_g = gy_g
            gz_g = gs_g * P[LGAZ]
    a2: cython.double = 1.0 + a * a
    a_a: cython.double = a2                                 # d tan / d alpha = 1 + tan^2
    cos_a: cython.double = 1.0 / sqrt(a2)                   # cos(alpha) for |alpha| < pi/2
    b: cython.int = 0                                       # branch bits
    v: cython.double
    vb: cython.double
    vd: cython.double
    ve: cython.double
    vx: cython.double
    inv: cython.double
    qd: cython.double
    q: cython.double
    fac: cython.double
    w: cython.double

    # ---- longitudinal force, pure slip (4.E9-4.E18): fz, gamma; kx: fz, kappa
    shx: cython.double = _lin(P[SHX_0], P[SHX_1], dfz)      # (4.E17)
    l_svx: cython.double = _lin(P[SVX_0], P[SVX_1], dfz)
    svx: cython.double = fz * l_svx                         # (4.E18)
    kx: cython.double = kappa + shx                         # (4.E10)
    mux: cython.double = _lin(P[MUX_0], P[MUX_1], dfz)      # (4.E13)
    mux_f: cython.double = P[MUX_1] * i0
    mux_g: cython.double = 0.0
    if P[MPDX3] != 0.0:
        fac = 1.0 + P[MPDX3] * (gx * gx)
        if want_d:
            mux_g = mux * (P[MPDX3] * 2.0 * gx * gx_g)
            mux_f = mux_f * fac
        mux = mux * fac
    dx: cython.double = mux * fz                            # (4.E12)
    ex: cython.double = _quad(P[EX_0], P[EX_1], P[EX_2], dfz)  # (4.E14)
    ex_f: cython.double = 0.0
    if want_d:
        ex_f = (P[EX_1] + 2.0 * P[EX_2] * dfz) * i0
    if P[PEX4] != 0.0:
        fac = 1.0 - P[PEX4] * _sign(kx)
        ex = ex * fac
        ex_f = ex_f * fac
    if ex > 1.0:
        b |= 1
    if not (ex < 1.0 or ex != ex):
        ex_f = 0.0
    ex = _min1(ex)
    l_kx: cython.double = _lin(P[KX_0], P[KX_1], dfz)
    kxk: cython.double = fz * l_kx                          # (4.E15)
    kxk_f: cython.double = 0.0
    ee: cython.double
    if want_d:
        kxk_f = l_kx + fz * (P[KX_1] * i0)
    if P[PKX3] != 0.0:
        ee = exp(P[PKX3] * dfz)
        if want_d:
            kxk_f = kxk_f * ee + kxk * ee * (P[PKX3] * i0)
        kxk = kxk * ee
    cx: cython.double = P[CX]                               # (4.E11)
    bx: cython.double
    bx, inv, qd = _sdiv(kxk, cx * dx)                       # (4.E16)
    v, vb, vd, ve, vx = _mf(bx, cx, dx, ex, kx, want_d)
    fx0: cython.double = v + svx                            # (4.E9)
    fx0_f: cython.double = 0.0
    fx0_k: cython.double = 0.0
    fx0_g: cython.double = 0.0
    dx_f: cython.double
    dx_g: cython.double
    bx_f: cython.double
    bx_g: cython.double
    if want_d:
        dx_f = mux_f * fz + mux
        dx_g = mux_g * fz
        bx_f = (kxk_f - qd * (cx * dx_f)) * inv
        bx_g = -(qd * (cx * dx_g)) * inv
        fx0_f = (vb * bx_f + vd * dx_f + ve * ex_f + vx * (P[SHX_1] * i0)
                 + (l_svx + fz * (P[SVX_1] * i0)))
        fx0_k = vx
        fx0_g = vb * bx_g + vd * dx_g

    # ---- lateral force, pure slip (4.E19-4.E30): fz, gamma; ay: + alpha
    cy: cython.double = P[CY]                               # (4.E21)
    muy: cython.double = _lin(P[MUY_0], P[MUY_1], dfz)      # (4.E23)
    muy_f: cython.double = P[MUY_1] * i0
    muy_g: cython.double = 0.0
    gy2: cython.double = gy * gy
    gy2_g: cython.double = 2.0 * gy * gy_g
    if P[MPDY3] != 0.0:
        fac = 1.0 + P[MPDY3] * gy2
        if want_d:
            muy_g = muy * (P[MPDY3] * gy2_g)
            muy_f = muy_f * fac
        muy = muy * fac
    dy: cython.double = muy * fz                            # (4.E22)
    den: cython.double = _lin(P[KYDEN_0], P[KYDEN_1], gy2)  # (4.E25)
    rky: cython.double = fz / den
    th: cython.double = P[PKY4] * atan(rky)
    kya: cython.double = P[KY_C] * sin(th)
    kya_f: cython.double = 0.0
    kya_g: cython.double = 0.0
    kr: cython.double
    inv_den: cython.double
    if want_d:
        inv_den = 1.0 / den
        kr = P[KY_C] * cos(th) * P[PKY4] / (1.0 + rky * rky)
        kya_f = kr * inv_den
        kya_g = -kr * rky * (P[KYDEN_1] * gy2_g) * inv_den
    if P[MPKY3] != 0.0:
        fac = 1.0 + P[MPKY3] * abs(gy)
        if want_d:
            kya_g = kya_g * fac + kya * (P[MPKY3] * _sign(gy) * gy_g)
            kya_f = kya_f * fac
        kya = kya * fac
    l_svyg: cython.double = _lin(P[SVYG_0], P[SVYG_1], dfz)
    svyg: cython.double = fz * l_svyg * gyv                 # (4.E29)
    svyg_f: cython.double = 0.0
    svyg_g: cython.double = 0.0
    if want_d:
        svyg_f = (l_svyg + fz * (P[SVYG_1] * i0)) * gyv
        svyg_g = fz * l_svyg * gyv_g
    l_svy: cython.double = _lin(P[SVY_0], P[SVY_1], dfz)
    svy: cython.double = fz * l_svy + svyg
    svy_f: cython.double = 0.0
    svy_g: cython.double = svyg_g
    if want_d:
        svy_f = l_svy + fz * (P[SVY_1] * i0) + svyg_f
    shy: cython.double
    shy_f: cython.double = 0.0
    shy_g: cython.double = 0.0
    l_kyg0: cython.double
    kyg0: cython.double
    if mf61:                                                # (4.E27), MF 6.1: from K_yg0
        l_kyg0 = _lin(P[KYG0_0], P[KYG0_1], dfz)
        kyg0 = fz * l_kyg0
        q, inv, qd = _sdiv(kyg0 * gs - svyg, kya)
        shy = _lin(P[SHY_0], P[SHY_1], dfz) + q
        if want_d:
            shy_f = (P[SHY_1] * i0 + ((l_kyg0 + fz * (P[KYG0_1] * i0)) * gs - svyg_f - qd * kya_f) * inv)
            shy_g = (kyg0 * gs_g - svyg_g - qd * kya_g) * inv
    else:                                                   # PAC2002 (38)
        shy = _lin(P[SHY_0], P[SHY_1], dfz) + P[PHY3] * gy
        if want_d:
            shy_f = P[SHY_1] * i0
            shy_g = P[PHY3] * gy_g
    ay: cython.double = a + shy                             # (4.E20)
    ey_cam: cython.double = 1.0                             # (4.E24)
    ey_cam_g: cython.double = 0.0
    say: cython.double
    if P[PEY5] != 0.0:
        ey_cam = 1.0 + P[PEY5] * gy2
        ey_cam_g = P[PEY5] * gy2_g
    if P[EY_SIGN] != 0.0:
        say = _sign(ay)
        ey_cam = ey_cam - _lin(P[EYCAM_0], P[EYCAM_1], gy) * say
        ey_cam_g = ey_cam_g - P[EYCAM_1] * gy_g * say
    l_ey: cython.double = _lin(P[EY_0], P[EY_1], dfz)
    ey: cython.double = l_ey * ey_cam
    ey_f: cython.double = P[EY_1] * i0 * ey_cam
    ey_g: cython.double = l_ey * ey_cam_g
    if ey > 1.0:
        b |= 1 << 1
    if not (ey < 1.0 or ey != ey):
        ey_f = 0.0
        ey_g = 0.0
    ey = _min1(ey)
    by: cython.double
    by, inv, qd = _sdiv(kya, cy * dy)                       # (4.E26)
    v, vb, vd, ve, vx = _mf(by, cy, dy, ey, ay, want_d)
    fy0: cython.double = v + svy                            # (4.E19)
    fy0_f: cython.double = 0.0
    fy0_a: cython.double = 0.0
    fy0_g: cython.double = 0.0
    dy_f: cython.double = 0.0
    dy_g: cython.double = 0.0
    by_f: cython.double = 0.0
    by_g: cython.double = 0.0
    if want_d:
        dy_f = muy_f * fz + muy
        dy_g = muy_g * fz
        by_f = (kya_f - qd * (cy * dy_f)) * inv
        by_g = (kya_g - qd * (cy * dy_g)) * inv
        fy0_f = vb * by_f + vd * dy_f + ve * ey_f + vx * shy_f + svy_f
        fy0_a = vx * a_a
        fy0_g = vb * by_g + vd * dy_g + ve * ey_g + vx * shy_g + svy_g

    # ---- aligning moment, pure slip (4.E31-4.E49)
    l_shtg: cython.double = _lin(P[SHTG_0], P[SHTG_1], dfz)
    sht: cython.double = _lin(P[SHT_0], P[SHT_1], dfz) + l_shtg * gz  # (4.E35)
    sht_f: cython.double = (P[SHT_1] + P[SHTG_1] * gz) * i0
    sht_g: cython.double = l_shtg * gz_g
    at: cython.double = a + sht                             # (4.E34)
    agz: cython.double = abs(gz)
    agz_g: cython.double = _sign(gz) * gz_g
    bt: cython.double = _quad(P[BT_0], P[BT_1], P[BT_2], dfz) * P[BT_L]  # (4.E40)
    bt_f: cython.double = 0.0
    bt_g: cython.double = 0.0
    if want_d:
        bt_f = (P[BT_1] + 2.0 * P[BT_2] * dfz) * i0 * P[BT_L]
    if P[BT_CAM] != 0.0:
        fac = 1.0 + P[QBZ4] * gz + P[QBZ5] * agz + P[QBZ6] * gz * gz
        if want_d:
            bt_g = bt * (P[QBZ4] * gz_g + P[QBZ5] * agz_g + 2.0 * P[QBZ6] * gz * gz_g)
            bt_f = bt_f * fac
        bt = bt * fac
    ct: cython.double = P[CT]                               # (4.E41)
    l_dt: cython.double = _lin(P[DT_0], P[DT_1], dfz)
    fz_dt: cython.double = fz * P[DT_C]
    dt: cython.double = fz_dt * l_dt                        # (4.E42)
    dt_f: cython.double = 0.0
    dt_g: cython.double = 0.0
    if want_d:
        dt_f = P[DT_C] * l_dt + fz_dt * (P[DT_1] * i0)
    if P[DT_CAM] != 0.0:
        fac = 1.0 + P[QDZ3] * (agz if mf61 else gz) + P[QDZ4] * gz * gz
        if want_d:
            dt_g = dt * (P[QDZ3] * (agz_g if mf61 else gz_g) + 2.0 * P[QDZ4] * gz * gz_g)
            dt_f = dt_f * fac
        dt = dt * fac
    et: cython.double = _quad(P[ET_0], P[ET_1], P[ET_2], dfz)  # (4.E44)
    et_f: cython.double = 0.0
    et_a: cython.double = 0.0
    et_g: cython.double = 0.0
    g2pi: cython.double
    g2pi_g: cython.double = 0.0
    btc: cython.double
    z: cython.double
    atz: cython.double
    if want_d:
        et_f = (P[ET_1] + 2.0 * P[ET_2] * dfz) * i0
    if P[ET_G] != 0.0:
        if P[ETG_1] == 0.0:
            g2pi = P[ET_G2PI]
        else:
            g2pi = (P[ETG_0] + P[ETG_1] * gz) * _TWO_PI
            g2pi_g = P[ETG_1] * gz_g * _TWO_PI
        btc = bt * ct
        z = btc * at
        atz = atan(z)
        fac = 1.0 + g2pi * atz
        if want_d:
            w = et * g2pi / (1.0 + z * z)                   # d et / dz
            et_a = w * (btc * a_a)
            et_g = et * g2pi_g * atz + w * (bt_g * ct * at + btc * sht_g)
            et_f = et_f * fac + w * (bt_f * ct * at + btc * sht_f)
        et = et * fac
    if et > 1.0:
        b |= 1 << 2
    if not (et < 1.0 or et != et):
        et_f = 0.0
        et_a = 0.0
        et_g = 0.0
    et = _min1(et)
    et_zero: cython.bint = P[ET_ZERO] != 0.0
    ct_one: cython.bint = P[CT_ONE] != 0.0
    q, inv, qd = _sdiv(svy, kya)
    shf: cython.double = shy + q                            # (4.E38)
    shf_f: cython.double = 0.0
    shf_g: cython.double = 0.0
    if want_d:
        shf_f = shy_f + (svy_f - qd * kya_f) * inv
        shf_g = shy_g + (svy_g - qd * kya_g) * inv
    ar: cython.double = a + shf                             # (4.E37)
    if at < 0.0:
        b |= 1 << 7
    if want_b and a + shy + q < 0.0:                       # (the sign of alpha_r as the branch test sums it)
        b |= 1 << 6
    br: cython.double = P[BR0] + P[BR1] * by                # (4.E45)
    gzr: cython.double
    gzr_g: cython.double
    if mf61:
        gzr = gz * P[LKZC]
        gzr_g = gz_g * P[LKZC]
    else:
        gzr = gz
        gzr_g = gz_g
    l_dr1: cython.double = _lin(P[DR1_0], P[DR1_1], dfz)
    l_dr2: cython.double = _lin(P[DR2_0], P[DR2_1], dfz)
    agzr: cython.double = abs(gzr)
    fz_dr: cython.double = fz * P[DR_C]
    dr_in: cython.double = _lin(P[DR0_0], P[DR0_1], dfz) + l_dr1 * gzr + l_dr2 * gzr * agzr
    dr: cython.double = fz_dr * dr_in                       # (4.E47)
    t0: cython.double
    mzr0: cython.double
    if not combined:
        v, vb, ve, vx = _cos_mf(bt, ct, et, at, et_zero, ct_one, False)
        t0 = dt * v * cos_a                                 # (4.E33)
        mzr0 = dr * _cos_atan(br * ar) * cos_a              # (4.E36)
        return fx0, fy0, -t0 * fy0 + mzr0                   # (4.E31)

    # ---- longitudinal force, combined slip (4.E50-4.E57)
    gs2: cython.double = gs * gs
    gs2_g: cython.double = 2.0 * gs * gs_g
    bxa: cython.double
    bxa_g: cython.double = 0.0
    if P[BXA_1] == 0.0:                                     # (4.E54)
        bxa = P[BXA_0]
    else:
        bxa = P[BXA_0] + P[BXA_1] * gs2
        bxa_g = P[BXA_1] * gs2_g
    u: cython.double = P[RBX2] * kappa
    cu: cython.double = _cos_atan(u)
    bxa_k: cython.double = bxa * (-u * cu * (cu * cu) * P[RBX2])
    bxa_g = bxa_g * cu
    bxa = bxa * cu
    exa: cython.double
    exa_f: cython.double = 0.0
    if P[EXA_CONST] != 0.0:                                 # (4.E56)
        exa = P[EXA]
    else:
        exa = _lin(P[EXA_0], P[EXA_1], dfz)
        if exa > 1.0:
            b |= 1 << 3
        exa_f = P[EXA_1] * i0 if (exa < 1.0 or exa != exa) else 0.0
        exa = _min1(exa)
    exa_zero: cython.bint = P[EXA_ZERO] != 0.0
    rcx_one: cython.bint = P[RCX_ONE] != 0.0
    gxa: cython.double
    gxa, vb, ve, vx = _cos_mf(bxa, P[RCX1], exa, a + P[SHXA], exa_zero, rcx_one, want_d)  # (4.E51, 4.E53)
    gxa_f: cython.double = ve * exa_f
    gxa_k: cython.double = vb * bxa_k
    gxa_a: cython.double = vx * a_a
    gxa_g: cython.double = vb * bxa_g
    iv: cython.double
    if P[SHXA_ON] != 0.0:                                   # (4.E52)
        v, vb, ve, vx = _cos_mf(bxa, P[RCX1], exa, P[SHXA], exa_zero, rcx_one, want_d)
        gxa = gxa / v
        if want_d:
            iv = 1.0 / v
            gxa_f = (gxa_f - gxa * (ve * exa_f)) * iv
            gxa_k = (gxa_k - gxa * (vb * bxa_k)) * iv
            gxa_a = gxa_a * iv
            gxa_g = (gxa_g - gxa * (vb * bxa_g)) * iv
    if gxa < 0.0:
        b |= 1 << 4
    if not (gxa > 0.0 or gxa != gxa):
        gxa_f = 0.0
        gxa_k = 0.0
        gxa_a = 0.0
        gxa_g = 0.0
    gxa = _max0(gxa)
    fx: cython.double = gxa * fx0                           # (4.E50)

    # ---- lateral force, combined slip (4.E58-4.E67)
    shyk: cython.double = _lin(P[SHYK_0], P[SHYK_1], dfz)   # (4.E65)
    shyk_f: cython.double = P[SHYK_1] * i0
    byk: cython.double
    byk_g: cython.double = 0.0
    if P[BYK_1] == 0.0:                                     # (4.E62)
        byk = P[BYK_0]
    else:
        byk = P[BYK_0] + P[BYK_1] * gs2
        byk_g = P[BYK_1] * gs2_g
    u = P[RBY2] * (a - P[RBY3])
    cu = _cos_atan(u)
    byk_a: cython.double = byk * (-u * cu * (cu * cu) * P[RBY2] * a_a)
    byk_g = byk_g * cu
    byk = byk * cu
    eyk: cython.double
    eyk_f: cython.double = 0.0
    if P[EYK_CONST] != 0.0:                                 # (4.E64)
        eyk = P[EYK]
    else:
        eyk = _lin(P[EYK_0], P[EYK_1], dfz)
        if eyk > 1.0:
            b |= 1 << 3
        eyk_f = P[EYK_1] * i0 if (eyk < 1.0 or eyk != eyk) else 0.0
        eyk = _min1(eyk)
    eyk_zero: cython.bint = P[EYK_ZERO] != 0.0
    rcy_one: cython.bint = P[RCY_ONE] != 0.0
    gyk: cython.double
    gyk, vb, ve, vx = _cos_mf(byk, P[RCY1], eyk, kappa + shyk, eyk_zero, rcy_one, want_d)  # (4.E59, 4.E61)
    gyk_f: cython.double = ve * eyk_f + vx * shyk_f
    gyk_k: cython.double = vx
    gyk_a: cython.double = vb * byk_a
    gyk_g: cython.double = vb * byk_g
    if P[SHYK_ON] != 0.0:                                   # (4.E60)
        v, vb, ve, vx = _cos_mf(byk, P[RCY1], eyk, shyk, eyk_zero, rcy_one, want_d)
        gyk = gyk / v
        if want_d:
            iv = 1.0 / v
            gyk_f = (gyk_f - gyk * (ve * eyk_f + vx * shyk_f)) * iv
            gyk_k = gyk_k * iv
            gyk_a = (gyk_a - gyk * (vb * byk_a)) * iv
            gyk_g = (gyk_g - gyk * (vb * byk_g)) * iv
    if gyk < 0.0:
        b |= 1 << 5
    if not (gyk > 0.0 or gyk != gyk):
        gyk_f = 0.0
        gyk_k = 0.0
        gyk_a = 0.0
        gyk_g = 0.0
    gyk = _max0(gyk)
    fys_f: cython.double = gyk_f * fy0 + gyk * fy0_f        # of max(G_yk, 0) Fy0
    fys_k: cython.double = gyk_k * fy0
    fys_a: cython.double = gyk_a * fy0 + gyk * fy0_a
    fys_g: cython.double = gyk_g * fy0 + gyk * fy0_g
    fy: cython.double
    fy_s: cython.double
    fy_f: cython.double = fys_f
    fy_k: cython.double = fys_k
    fy_a: cython.double = fys_a
    fy_g: cython.double = fys_g
    l_dv: cython.double
    dv_in: cython.double
    dy_in: cython.double
    dvyk: cython.double
    svyk: cython.double
    sn: cython.double
    snl: cython.double
    if P[SVYK_ON] != 0.0:
        l_dv = _lin(P[DVYK_0], P[DVYK_1], dfz)
        dv_in = l_dv + P[RVY3] * gs
        u = P[RVY4] * a
        cu = _cos_atan(u)
        dy_in = dy * dv_in
        dvyk = dy_in * cu                                   # (4.E67)
        w = P[RVY6] * kappa
        th = P[RVY5] * atan(w)
        sn = sin(th)
        svyk = dvyk * sn * P[LVYKA]                         # (4.E66)
        fy = gyk * fy0 + svyk                               # (4.E58)
        fy_s = fy - svyk
        if want_d:
            snl = sn * P[LVYKA]
            fy_f = fys_f + (dy_f * dv_in + dy * (P[DVYK_1] * i0)) * cu * snl
            fy_k = fys_k + dvyk * (cos(th) * P[RVY5] * P[RVY6] / (1.0 + w * w)) * P[LVYKA]
            fy_a = fys_a + dy_in * (-u * cu * (cu * cu) * P[RVY4] * a_a) * snl
            fy_g = fys_g + (dy_g * dv_in + dy * (P[RVY3] * gs_g)) * cu * snl
    else:
        fy = gyk * fy0 + 0.0
        fy_s = fy

    # ---- aligning moment, combined slip (4.E71-4.E78)
    q, inv, qd = _sdiv(kxk, kya)
    kk: cython.double = kappa * kappa
    ratio2: cython.double = q * q * kk
    sat: cython.double = _sign(at)
    sq_t: cython.double = sqrt(at * at + ratio2)
    ateq: cython.double = sq_t * sat                        # (4.E77)
    sar: cython.double = _sign(ar)
    sq_r: cython.double = sqrt(ar * ar + ratio2)
    areq: cython.double = sq_r * sar                        # (4.E78)
    v, vb, ve, vx = _cos_mf(bt, ct, et, ateq, et_zero, ct_one, want_d)
    dtv: cython.double = dt * v
    t: cython.double = dtv * cos_a                          # (4.E72)
    bra: cython.double = br * areq
    cb: cython.double = _cos_atan(bra)
    drcb: cython.double = dr * cb
    mzr: cython.double = drcb * cos_a                       # (4.E73)
    l_sg: cython.double = _lin(P[SG_0], P[SG_1], dfz)
    s: cython.double = P[S_C] * (_lin(P[SFY_0], P[SFY_1], fy) + l_sg * gs)  # (4.E74)
    mz: cython.double = mzr - t * fy_s + s * fx             # (4.E71)
    if want_b:
        bits[0] |= b
    if not want_d:
        return fx, fy, mz

    # ---- the partials of the combined-slip outputs
    fx_f: cython.double = gxa_f * fx0 + gxa * fx0_f
    fx_k: cython.double = gxa_k * fx0 + gxa * fx0_k
    fx_a: cython.double = gxa_a * fx0
    fx_g: cython.double = gxa_g * fx0 + gxa * fx0_g
    cos_a_a: cython.double = -a * cos_a * (cos_a * cos_a) * a_a
    q_f: cython.double = (kxk_f - qd * kya_f) * inv
    q_g: cython.double = -(qd * kya_g) * inv
    h_f: cython.double = q * q_f * kk                       # half the partials of ratio2
    h_k: cython.double = q * q * kappa
    h_g: cython.double = q * q_g * kk
    c: cython.double = sat / sq_t if sat != 0.0 else 0.0
    ateq_f: cython.double = c * (at * sht_f + h_f)
    ateq_k: cython.double = c * h_k
    ateq_a: cython.double = c * (at * a_a)
    ateq_g: cython.double = c * (at * sht_g + h_g)
    c = sar / sq_r if sar != 0.0 else 0.0
    areq_f: cython.double = c * (ar * shf_f + h_f)
    areq_k: cython.double = c * h_k
    areq_a: cython.double = c * (ar * a_a)
    areq_g: cython.double = c * (ar * shf_g + h_g)
    t_f: cython.double = (dt_f * v + dt * (vb * bt_f + ve * et_f + vx * ateq_f)) * cos_a
    t_k: cython.double = dt * (vx * ateq_k) * cos_a
    t_a: cython.double = dt * (ve * et_a + vx * ateq_a) * cos_a + dtv * cos_a_a
    t_g: cython.double = (dt_g * v + dt * (vb * bt_g + ve * et_g + vx * ateq_g)) * cos_a
    br_f: cython.double = P[BR1] * by_f
    br_g: cython.double = P[BR1] * by_g
    dr_f: cython.double = P[DR_C] * dr_in + fz_dr * ((P[DR0_1] + P[DR1_1] * gzr + P[DR2_1] * gzr * agzr) * i0)
    dr_g: cython.double = fz_dr * ((l_dr1 + 2.0 * l_dr2 * agzr) * gzr_g)
    k: cython.double = dr * (-bra * cb * (cb * cb)) * cos_a  # d mzr / d(br areq)
    mzr_f: cython.double = dr_f * cb * cos_a + k * (br_f * areq + br * areq_f)
    mzr_k: cython.double = k * (br * areq_k)
    mzr_a: cython.double = k * (br * areq_a) + drcb * cos_a_a
    mzr_g: cython.double = dr_g * cb * cos_a + k * (br_g * areq + br * areq_g)
    sfy: cython.double = P[S_C] * P[SFY_1]
    s_f: cython.double = sfy * fy_f + P[S_C] * (P[SG_1] * i0 * gs)
    s_k: cython.double = sfy * fy_k
    s_a: cython.double = sfy * fy_a
    s_g: cython.double = sfy * fy_g + P[S_C] * (l_sg * gs_g)
    E[0] = fx_f
    E[1] = fx_k
    E[2] = fx_a
    E[3] = fx_g
    E[4] = fy_f
    E[5] = fy_k
    E[6] = fy_a
    E[7] = fy_g
    E[8] = mzr_f - (t_f * fy_s + t * fys_f) + (s_f * fx + s * fx_f)
    E[9] = mzr_k - (t_k * fy_s + t * fys_k) + (s_k * fx + s * fx_k)
    E[10] = mzr_a - (t_a * fy_s + t * fys_a) + (s_a * fx + s * fx_a)
    E[11] = mzr_g - (t_g * fy_s + t * fys_g) + (s_g * fx + s * fx_g)
    return fx, fy, mz


def mirror(P: cython.const[cython.double][::1], side: cython.double) -> cython.double:
    """The mirror factor of a wheel on ``side`` (+1 left, -1 right; NaN counts as right): +1 on TYRESIDE (and
    always for SYMMETRIC), -1 on the other side.  A C function (``cpdef``, no GIL), callable from Python."""
    if P[SYMMETRIC] != 0.0:
        return 1.0
    return P[MEASURED] if side >= 0.0 else -P[MEASURED]


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def point_w(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha_w: cython.double,
            gamma_w: cython.double, m: cython.double, combined: cython.bint, counts: cython.longlong[::1],
            want_d: cython.bint, D: cython.p_double) -> tuple[cython.double, cython.double, cython.double]:
    """One element of ``MagicFormula52._forces``: ``alpha_w``, ``gamma_w`` already mirrored (times m); the range
    test, clipping and counting, the load scaling and the mirrored outputs.  With ``want_d`` (``combined``) also
    the partials of the returned (fx, fy, mz) with respect to the lapsim-convention inputs (fz, kappa, alpha,
    gamma) (``alpha_W = -m alpha``, ``gamma_W = m gamma``) into ``D`` (12 doubles, ``D[4 r + q]``): the chain
    rule through the mirror, the clip (a clipped input has derivative 0; a clipped load ``d/dFz = F(Fz_c)/Fz_c``
    and the other partials times ``Fz/Fz_c``) and the load scaling (module docstring of
    :mod:`lapsim.tires.mf52_d_jit`)."""
    fz_c: cython.double
    scale: cython.double
    loaded: cython.bint = True
    fz_clip: cython.bint = False
    dk: cython.double = 1.0     # d(clipped input)/d(input): 0 where the input was clipped
    da: cython.double = 1.0
    dg: cython.double = 1.0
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
        scale = fz / fz_c if loaded else 0.0       # np.where(loaded, fz / fz_c, 0): a zero load carries nothing
    E = cython.declare(cython.double[12])
    fx: cython.double
    fy: cython.double
    mz: cython.double
    fx, fy, mz = _evaluate(P, fz_c, kappa, alpha_w, gamma_w, combined, want_d, E, False, cython.NULL)
    if want_d:
        _chain(E, D, fx, fy, mz, fz_c, m, scale, dk, da, dg, loaded, fz_clip)
    return fx * scale, m * fy * scale, m * mz * scale


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _chain(E: cython.p_double, D: cython.p_double, fx: cython.double, fy: cython.double, mz: cython.double,
           fz_c: cython.double, m: cython.double, scale: cython.double, dk: cython.double, da: cython.double,
           dg: cython.double, loaded: cython.bint, fz_clip: cython.bint) -> cython.void:
    """The partials ``D`` (lapsim convention, 12 doubles) from those of :func:`_evaluate` ``E`` (ISO-W, clipped
    inputs) and the unscaled values (fx, fy, mz) at the clipped load fz_c (:func:`point_w`)."""
    r: cython.Py_ssize_t
    if not loaded:                  # a zero load carries nothing: values 0, derivatives 0
        for r in range(12):
            D[r] = 0.0
        return
    sk: cython.double = scale * dk  # chain factors: kappa, alpha (alpha_W = -m alpha), gamma (gamma_W = m gamma);
    sa: cython.double = -m * scale * da
    sg: cython.double = m * scale * dg  # fy and mz are multiplied by m
    if fz_clip:                     # d/dfz of (fz / fz_c) F(fz_c) at a constant fz_c
        D[0] = fx / fz_c
        D[4] = m * fy / fz_c
        D[8] = m * mz / fz_c
    else:
        D[0] = E[0] * scale
        D[4] = m * E[4] * scale
        D[8] = m * E[8] * scale
    D[1] = E[1] * sk
    D[2] = E[2] * sa
    D[3] = E[3] * sg
    D[5] = m * E[5] * sk
    D[6] = m * E[6] * sa
    D[7] = m * E[7] * sg
    D[9] = m * E[9] * sk
    D[10] = m * E[10] * sa
    D[11] = m * E[11] * sg


def mf52_point(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
               gamma: cython.double, side: cython.double, combined: cython.bint,
               counts: cython.longlong[::1]) -> tuple[cython.double, cython.double, cython.double]:
    """``tire.forces(fz, kappa, alpha, gamma, side)`` (``combined``) or ``tire.pure_forces(...)`` for one wheel,
    in the lapsim convention (``alpha_W = -alpha``, mirrored for ``side`` +1.0 left / -1.0 right), with ``P`` =
    :func:`pack` ``(tire)`` (float64, (N_PARAMS,)); fz in N, kappa 1, alpha and gamma in rad.  Clip events are
    added to ``counts`` (int64, (5,), order :data:`COUNT_KINDS`); merge them with :func:`add_counts`.  Returns
    ``(fx, fy, mz)`` in N, N, N m.  A C function for the other kernels (``cpdef``, no GIL), callable from
    Python."""
    m: cython.double = mirror(P, side)
    return point_w(P, fz, kappa, -m * alpha, gamma * m, m, combined, counts, False, cython.NULL)


def branch_bits(P: cython.const[cython.double][::1], fz: cython.double, kappa: cython.double, alpha: cython.double,
                gamma: cython.double, side: cython.double) -> cython.int:
    """The branch bits of one wheel's combined-slip evaluation (``mf52_point``'s inputs; :data:`N_BRANCH_BITS`
    bits, :data:`BRANCH_BITS`): which side of each non-smooth operation of the Magic Formula the point lies on
    (Pacejka 2006, section 4.3.2) -- E_x, E_y, E_t, E_xa, E_yk clamped to <= 1 (4.E14, 4.E24, 4.E44, 4.E56,
    4.E64), G_xa, G_yk clamped to >= 0 (4.E50, 4.E58), the signs of alpha_r and alpha_t in the combined aligning
    moment (4.E77, 4.E78: a jump of M_z when kappa != 0), the sign of gamma (|gamma| terms), an input outside
    the validity range (clipped) and Fz <= 0 (a lifted wheel carries nothing).  Two points with equal bits lie
    on the same smooth piece.  Evaluated by :func:`_evaluate` at the clipped inputs (the load clipped to
    [FZ_LO, FZ_HI]); a C function for the fold search (``cpdef``, no GIL), callable from Python."""
    m: cython.double = mirror(P, side)
    alpha_w: cython.double = -m * alpha
    gamma_w: cython.double = gamma * m
    out = cython.declare(cython.int[1])
    if fz <= 0.0:
        return 1 << 10
    out[0] = 0
    if not (fz >= P[FZ_LO] and fz <= P[FZ_HI]):
        out[0] |= 1 << 9
    if not (kappa >= P[KPUMIN] and kappa <= P[KPUMAX] and alpha_w >= P[ALPMIN] and alpha_w <= P[ALPMAX]
            and gamma_w >= P[CAMMIN] and gamma_w <= P[CAMMAX]):
        out[0] |= 1 << 9
    if gamma_w < 0.0:
        out[0] |= 1 << 8
    fz_c: cython.double = min(max(fz, P[FZ_LO]), P[FZ_HI])
    kap: cython.double = min(max(kappa, P[KPUMIN]), P[KPUMAX])
    aw: cython.double = min(max(alpha_w, P[ALPMIN]), P[ALPMAX])
    gw: cython.double = min(max(gamma_w, P[CAMMIN]), P[CAMMAX])
    _evaluate(P, fz_c, kap, aw, gw, True, False, cython.NULL, True, out)
    return out[0]


def mf52_array(P: cython.const[cython.double][::1], X: cython.const[cython.double][:, ::1], alpha_sign: cython.double,
               combined: cython.bint, out: cython.double[:, ::1], lo: cython.Py_ssize_t, hi: cython.Py_ssize_t):
    """``MagicFormula52._forces`` over flat arrays, elements ``lo <= i < hi``: ``X`` (5, n) C-contiguous float64
    holds the broadcast inputs as rows fz (N), kappa (1), alpha (rad), gamma (rad), side (+1.0 left, -1.0
    right); ``alpha_W = alpha_sign * alpha`` (-1.0: the lapsim convention, +1.0: ISO-W), mirrored per element
    for its side; ``combined`` True for combined slip, False for pure slip.  Writes rows fx (N), fy (N), mz (N m)
    of ``out`` (3, n) and returns the clip-event counts as a tuple in the order :data:`COUNT_KINDS`.  The loop
    runs without the GIL (the thread pool of :func:`forces`)."""
    counts_a = np.zeros(5, np.int64)
    counts: cython.longlong[::1] = counts_a
    i: cython.Py_ssize_t
    m: cython.double
    fx: cython.double
    fy: cython.double
    mz: cython.double
    with cython.nogil:
        for i in range(lo, hi):
            m = mirror(P, X[4, i])
            fx, fy, mz = point_w(P, X[0, i], X[1, i], X[2, i] * (alpha_sign * m), X[3, i] * m, m, combined,
                                  counts, False, cython.NULL)
            out[0, i] = fx
            out[1, i] = fy
            out[2, i] = mz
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
_SHAPES = {}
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
