# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True, infer_types=True
"""Compiled kernels of the quasi-steady straight-line drive state (:mod:`lapsim.vehicle.powertrain`): its one
implementation (issue 16; ``LAPSIM_JIT=0`` runs this source as Python, with the same numbers).

* :func:`lon_state` -- :meth:`Longitudinal.state`: the roots of the combinations with traction terms
  (:func:`_mixed_root`: a secant from the cap on the straight line, Illinois on [−20 g, cap] in the combined
  model; every element on its own), and each element's drive point (:func:`_drive_point`): the driven-wheel slip
  fixed point κ = Φ(κ) (:func:`_lon_pass`, Steffensen-accelerated) and the bracketed fallback of the elements it
  leaves unconverged (:func:`_slip_solve`: scan, Illinois, the sliding state of :func:`_sliding`), with the
  point-mass combined-slip extension of :class:`lapsim.vehicle.combined.CombinedLongitudinal` (lateral load
  transfer, friction ellipse P_x·sqrt(1 − ρ²), the lateral front-lift limit);
* :func:`batch_state`, :func:`batch_traction` -- :class:`DriveBatch`: the same drive point and roots for the
  elements of many cars (one packed row per variant);
* :func:`lon_traction`, :func:`lon_slip_residual`, :func:`batch_lift`, :func:`batch_max_drive_force` -- the
  tire-only acceleration, the fixed point's residual (a check), the front lift, the powertrain's force.

The equations are those of ``docs/physics-longitudinal.md`` (§1: drive force min(F_T, F_P) at the motor speed
v·(1 + κ)·N/r, the constraint combinations (m + m_extra)·a = F − R(a) − D, the slip shape
κ = κ_ref·2·sin(asin(u)/3), u = F_drive/P) and ``docs/physics-lap.md`` (the combined envelope).

Cython pure-Python mode (``docs/kernels.md``): compiled ahead of time into the extension module of the same name;
``LAPSIM_JIT=0`` runs this source as Python (the same numbers).  The element helpers are C functions
(``cython.cfunc``, inlined where they are small); :mod:`lapsim.vehicle.brakes_jit` and
:mod:`lapsim.vehicle.combined_jit` call the ones declared in ``powertrain_jit.pxd`` at C level.

Array arguments (all float64 unless marked int64; SI units):

* ``F`` (n, NFP): the packed per-car float row (layout ``F_*`` below: kg, N, N/(m/s)², N/(m/s²), m, kg·m², W,
  rpm, ...); ``I`` (n, NIP) int64: the per-car int row (``I_*``); ``R`` (G,): gear ratios (motor/wheel);
* ``cx``, ``cy``: the torque curves' rpm and N·m per motor, concatenated (each car's at I_COFF, I_CLEN long);
* ``TB`` (NTB, 4·n_fz·n): the grip tables, value and slope per load cell (N, N per cell; ``T_*`` rows);
* ``el`` (E, NE): the per-element context (``E_*``); ``fz``, ``p`` (4,): corner loads N, capacities N (scratch);
* ``P``/``O``/``W`` (E or 3, NO): the channels of a pass (``O_*``: N, kg, m/s², N);
* ``S`` (≥ 4 + NIL, nodes), ``B`` (NIL, n): scratch of the all-together roots, the Illinois state (``IL_*``).

The C helpers take these arrays under the same names (their docstrings name the others).

Every layout is covered: the constraint combinations are tire-only (solved once per node), motor-only (closed
form in each pass) or mixed (ideal all-wheel drive with a unit per axle/wheel: an axle's tires plus half the
motor force, a root in each pass of the slip fixed point, :func:`_mixed_root`).
"""

from __future__ import annotations

import math

import cython
import numpy as np

from lapsim.constants import G

from cython.cimports.libc.math import asin, isfinite, pow, sin, sqrt

# memoryview types of the kernel arguments (C-contiguous unless marked; C = read-only)
CMat = cython.typedef(cython.const[cython.double][:, ::1])
CVec = cython.typedef(cython.const[cython.double][::1])
CIMat = cython.typedef(cython.const[cython.longlong][:, ::1])
CIVec = cython.typedef(cython.const[cython.longlong][::1])
CBVec = cython.typedef(cython.const[cython.uchar][::1])
Mat = cython.typedef(cython.double[:, ::1])
Vec = cython.typedef(cython.double[::1])
BVec = cython.typedef(cython.uchar[::1])
IVec = cython.typedef(cython.longlong[::1])

cython.declare(RPM=cython.double, INF=cython.double, NAN=cython.double, CAP_DEFAULT=cython.double,
               LO_DEFAULT=cython.double)
RPM = 60.0 / (2.0 * math.pi)
INF = math.inf
NAN = math.nan
CAP_DEFAULT = 100.0 * G       #: the roots' cap where the front-lift acceleration is infinite
LO_DEFAULT = -20.0 * G        #: the combined traction root's lower bracket

cython.declare(F_M=cython.Py_ssize_t, F_C0=cython.Py_ssize_t, F_CV2=cython.Py_ssize_t, F_CAX=cython.Py_ssize_t,
               F_CRR=cython.Py_ssize_t, F_KDRAG=cython.Py_ssize_t, F_MWF=cython.Py_ssize_t, F_MWR=cython.Py_ssize_t,
               F_MOTORS=cython.Py_ssize_t, F_EFF=cython.Py_ssize_t, F_RADIUS=cython.Py_ssize_t,
               F_INERTIA=cython.Py_ssize_t, F_RADIUS2=cython.Py_ssize_t, F_PE=cython.Py_ssize_t,
               F_CLUTCH=cython.Py_ssize_t, F_REV=cython.Py_ssize_t, F_INV=cython.Py_ssize_t, F_XTOP=cython.Py_ssize_t,
               F_TBR=cython.Py_ssize_t, F_PRE_F=cython.Py_ssize_t, F_PRE_R=cython.Py_ssize_t, F_R1=cython.Py_ssize_t,
               F_MWU=cython.Py_ssize_t, F_MWD=cython.Py_ssize_t, F_MWS=cython.Py_ssize_t,
               F_HASP=cython.Py_ssize_t, F_SPLIT=cython.Py_ssize_t, F_CAY=cython.Py_ssize_t,
               F_SHARE=cython.Py_ssize_t, F_TC=cython.Py_ssize_t, TC_N=cython.Py_ssize_t, F_MC=cython.Py_ssize_t,
               MC_N=cython.Py_ssize_t, F_NITER=cython.Py_ssize_t, F_NTOL=cython.Py_ssize_t, NFP=cython.Py_ssize_t,
               I_DRIVE=cython.Py_ssize_t, I_RULE=cython.Py_ssize_t, I_NF=cython.Py_ssize_t, I_GOFF=cython.Py_ssize_t,
               I_COFF=cython.Py_ssize_t, I_CLEN=cython.Py_ssize_t, I_ROFF=cython.Py_ssize_t, I_NG=cython.Py_ssize_t,
               I_NTC=cython.Py_ssize_t, I_NMC=cython.Py_ssize_t, I_ND=cython.Py_ssize_t, I_D0=cython.Py_ssize_t,
               I_NXC=cython.Py_ssize_t, NIP=cython.Py_ssize_t,
               O_FT=cython.Py_ssize_t, O_FP=cython.Py_ssize_t, O_M=cython.Py_ssize_t, O_MMOT=cython.Py_ssize_t,
               O_AM=cython.Py_ssize_t, O_ATM=cython.Py_ssize_t, O_AX=cython.Py_ssize_t, O_FZ=cython.Py_ssize_t,
               O_CAP=cython.Py_ssize_t, O_ROLL=cython.Py_ssize_t, O_FDRIVE=cython.Py_ssize_t,
               O_FHUB=cython.Py_ssize_t, O_KNEW=cython.Py_ssize_t, NO=cython.Py_ssize_t,
               E_V=cython.Py_ssize_t, E_N=cython.Py_ssize_t, E_MMG=cython.Py_ssize_t, E_SH=cython.Py_ssize_t,
               E_AT=cython.Py_ssize_t, E_LIFT=cython.Py_ssize_t, E_DRAG=cython.Py_ssize_t, E_R0=cython.Py_ssize_t,
               E_ASHIFT=cython.Py_ssize_t, E_KREF=cython.Py_ssize_t, E_NEED0=cython.Py_ssize_t,
               E_NEED1=cython.Py_ssize_t, E_FZAY=cython.Py_ssize_t, NE=cython.Py_ssize_t,
               T_DRIVE=cython.Py_ssize_t, T_KREF=cython.Py_ssize_t, T_BRAKE=cython.Py_ssize_t, T_LAT=cython.Py_ssize_t,
               NTB=cython.Py_ssize_t, IL_LO=cython.Py_ssize_t, IL_HI=cython.Py_ssize_t, IL_FLO=cython.Py_ssize_t,
               IL_FHI=cython.Py_ssize_t, IL_SIDE=cython.Py_ssize_t, IL_FOUND=cython.Py_ssize_t,
               IL_ROOT=cython.Py_ssize_t, NIL=cython.Py_ssize_t)
# ---- the packed per-car float row ----------------------------------------------------------------------------
F_M, F_C0, F_CV2, F_CAX, F_CRR = 0, 1, 5, 9, 13
(F_KDRAG, F_MWF, F_MWR, F_MOTORS, F_EFF, F_RADIUS, F_INERTIA, F_RADIUS2, F_PE, F_CLUTCH, F_REV, F_INV, F_XTOP,
 F_TBR, F_PRE_F, F_PRE_R, F_R1, F_MWU, F_MWD, F_MWS, _F_FREE, F_HASP, F_SPLIT) = range(17, 40)
F_CAY = 40                    #: 4 lateral load-transfer coefficients (combined model)
F_SHARE = 44                  #: 2 static lateral shares (front b/l, rear a/l)
#: combinations with traction terms, 4 x TC_N: n_terms, j1, c1, j2, c2, beta, q1, m_tot, mcoef, alpha -- first
#: the I_NTC tire-only ones (mcoef 0, m_extra = beta; q1 = m + beta + r1, m_tot = m + beta), then the I_NXC mixed
#: ones (ideal all-wheel drive with a unit per axle/wheel: force Σ c·P_j(a) + mcoef·M, m_extra = alpha·m_mot + beta)
F_TC = 46
TC_N = 10
F_MC = F_TC + 4 * TC_N        #: motor-only combinations, 2 x MC_N: mcoef, type, p1, p2, p3, ma, mb
MC_N = 7
F_NITER = F_MC + 2 * MC_N     #: the straight-line secant roots' iteration cap and tolerance (Longitudinal.NEWTON_*)
F_NTOL = F_NITER + 1
NFP = F_NTOL + 1
# ---- the packed per-car int row ------------------------------------------------------------------------------
(I_DRIVE, I_RULE, I_NF, I_GOFF, I_COFF, I_CLEN, I_ROFF, I_NG, I_NTC, I_NMC, I_ND, I_D0) = range(12)
I_NXC = I_D0 + 4              #: the number of mixed tire/motor combinations (after the I_NTC tire-only ones)
NIP = I_NXC + 1
# ---- columns of a pass (the channels of the drive state, LongState) ------------------------------------------
O_FT, O_FP, O_M, O_MMOT, O_AM, O_ATM, O_AX, O_FZ, O_CAP, O_ROLL, O_FDRIVE, O_FHUB, O_KNEW = (0, 1, 2, 3, 4, 5, 6,
                                                                                           7, 11, 12, 13, 14, 15)
NO = 16
# ---- columns of the per-element context of a Longitudinal call -----------------------------------------------
(E_V, E_N, E_MMG, E_SH, E_AT, E_LIFT, E_DRAG, E_R0, E_ASHIFT, E_KREF, E_NEED0, E_NEED1) = range(12)
E_FZAY = 12
NE = 16
# ---- rows of the table array TB: value and slope per cell, corner-major (GripTable._flat) -------------------
T_DRIVE, T_KREF, T_BRAKE, T_LAT = 0, 2, 4, 6
NTB = 8
# ---- rows of the state B of an Illinois root search (illinois_start ...): one column per element -------------
IL_LO, IL_HI, IL_FLO, IL_FHI, IL_SIDE, IL_FOUND, IL_ROOT = range(7)
NIL = 7

# compiled, the names above are C variables: the same values as module attributes for Python callers (one table)
globals().update(
    RPM=RPM, INF=INF, CAP_DEFAULT=CAP_DEFAULT, LO_DEFAULT=LO_DEFAULT,
    F_M=F_M, F_C0=F_C0, F_CV2=F_CV2, F_CAX=F_CAX, F_CRR=F_CRR, F_KDRAG=F_KDRAG, F_MWF=F_MWF, F_MWR=F_MWR,
    F_MOTORS=F_MOTORS, F_EFF=F_EFF, F_RADIUS=F_RADIUS, F_INERTIA=F_INERTIA, F_RADIUS2=F_RADIUS2, F_PE=F_PE,
    F_CLUTCH=F_CLUTCH, F_REV=F_REV, F_INV=F_INV, F_XTOP=F_XTOP, F_TBR=F_TBR, F_PRE_F=F_PRE_F, F_PRE_R=F_PRE_R,
    F_R1=F_R1, F_MWU=F_MWU, F_MWD=F_MWD, F_MWS=F_MWS, F_HASP=F_HASP, F_SPLIT=F_SPLIT, F_CAY=F_CAY,
    F_SHARE=F_SHARE, F_TC=F_TC, TC_N=TC_N, F_MC=F_MC, MC_N=MC_N, F_NITER=F_NITER, F_NTOL=F_NTOL, NFP=NFP,
    I_DRIVE=I_DRIVE, I_RULE=I_RULE, I_NF=I_NF, I_GOFF=I_GOFF, I_COFF=I_COFF, I_CLEN=I_CLEN, I_ROFF=I_ROFF,
    I_NG=I_NG, I_NTC=I_NTC, I_NMC=I_NMC, I_ND=I_ND, I_D0=I_D0, I_NXC=I_NXC, NIP=NIP,
    O_FT=O_FT, O_FP=O_FP, O_M=O_M, O_MMOT=O_MMOT, O_AM=O_AM, O_ATM=O_ATM, O_AX=O_AX, O_FZ=O_FZ, O_CAP=O_CAP,
    O_ROLL=O_ROLL, O_FDRIVE=O_FDRIVE, O_FHUB=O_FHUB, O_KNEW=O_KNEW, NO=NO,
    E_V=E_V, E_N=E_N, E_MMG=E_MMG, E_SH=E_SH, E_AT=E_AT, E_LIFT=E_LIFT, E_DRAG=E_DRAG, E_R0=E_R0,
    E_ASHIFT=E_ASHIFT, E_KREF=E_KREF, E_NEED0=E_NEED0, E_NEED1=E_NEED1, E_FZAY=E_FZAY, NE=NE,
    T_DRIVE=T_DRIVE, T_KREF=T_KREF, T_BRAKE=T_BRAKE, T_LAT=T_LAT, NTB=NTB,
    IL_LO=IL_LO, IL_HI=IL_HI, IL_FLO=IL_FLO, IL_FHI=IL_FHI, IL_SIDE=IL_SIDE, IL_FOUND=IL_FOUND, IL_ROOT=IL_ROOT,
    NIL=NIL)

_DRIVES = {"rear": 0, "front": 1, "all": 2}


# ==============================================================================================================
# packing (Python)
# ==============================================================================================================
def _rule(pt) -> int:
    """axle_capacity's rule: 0 = 2·min, 1 = sum, 2 = limited slip."""
    if pt.layout == "per_wheel":
        return 1 if pt.torque_vectoring else 0
    if pt.differential == "locked":
        return 1
    if pt.differential == "limited_slip":
        return 2
    return 0


def _split_code(pt) -> int:
    """The drive-capacity rule of the point-mass steady margin: 0 rear, 1 front, 2 both (ideal), 3 rear
    (split <= 0), 4 front (split >= 1), 5 fixed split."""
    if pt.drive == "rear":
        return 0
    if pt.drive == "front":
        return 1
    s = pt.torque_split_front
    if s is None:
        return 2
    return 3 if s <= 0.0 else 4 if s >= 1.0 else 5


def lon_combos(lon):
    """The constraint combinations of a :class:`Longitudinal` (its ``_combos``) as packed values:
    ([(terms, m_extra(0))] tire-only, [(terms, mcoef, alpha, beta)] mixed, [(mcoef, type, p1, p2, p3)] motor-only),
    a mixed combination's m_extra(m_mot) = alpha·m_mot + beta, a motor combination's written as ``_combos`` does:
    type 0 = (m_mot + p1) + p2, type 1 = (p1 + p2) + (0.5·m_mot)/p3."""
    pt, m_wf, m_wr = lon.pt, lon.m_wf, lon.m_wr
    s = pt.torque_split_front
    per_axle = pt.layout in ("per_axle", "per_wheel")
    fixed = pt.drive == "all" and s is not None and 0.0 < s < 1.0
    if pt.drive in ("rear", "front") or (pt.drive == "all" and s is not None and not fixed):
        j = 1 if (pt.drive == "rear" or (pt.drive == "all" and s <= 0.0)) else 0
        m_wj, m_wu = (m_wr, m_wf) if j == 1 else (m_wf, m_wr)
        mot = [(m_wj, m_wu)]
    elif s is None:
        mot = [(m_wf, m_wr)]
    else:
        mot = None
    tire, mixed, motor = [], [], []
    for terms, mcoef, mextra in lon._combos():
        if terms and mcoef == 0.0:
            tire.append((terms, float(mextra(0.0))))
        elif terms:  # ideal allocation, a unit per axle: P_j(a) + M/2, m_extra = m_mot/2 + the other axle's wheels
            (j, _c), = terms
            mixed.append((terms, float(mcoef), 0.5, m_wr if j == 0 else m_wf))
        elif mot is not None:
            motor.append((float(mcoef), 0, float(mot[0][0]), float(mot[0][1]), 1.0))
        elif per_axle:  # m_wf + m_wr + 0.5·m_mot/s, then /(1 − s)
            motor.append((float(mcoef), 1, m_wf, m_wr, s if len(motor) == 0 else 1 - s))
        else:
            motor.append((float(mcoef), 0, m_wf, m_wr, 1.0))
    assert len(tire) <= 2 and len(mixed) <= 2 and len(motor) <= 2, "the packed rows hold two of each kind"
    return tire, mixed, motor


def _pack_terms(F, o, terms):
    F[..., o] = len(terms)
    for t, (j, cc) in enumerate(terms):
        F[..., o + 1 + 2 * t], F[..., o + 2 + 2 * t] = j, cc


def pack_unit(pt, F):
    """Write the drive unit's values of a :class:`lapsim.vehicle.powertrain.Powertrain` into a packed float row F
    (NFP,): motors, efficiency, radius (and its square), motor inertia, power limit (F_HASP, F_PE = P·η), clutch
    rpm and rev limit."""
    F[F_MOTORS], F[F_EFF], F[F_RADIUS], F[F_INERTIA] = pt.motors, pt.efficiency, pt.radius, pt.motor_inertia
    F[F_RADIUS2] = pt.radius ** 2
    F[F_HASP] = 0.0 if pt.power_limit is None else 1.0
    F[F_PE] = np.inf if pt.power_limit is None else pt.power_limit * pt.efficiency
    F[F_CLUTCH], F[F_REV] = pt.clutch_rpm, pt.rev_limit


def pack_powertrain(pt):
    """(F, I, R, cx, cy): the packed rows (1, NFP), (1, NIP) of a lone :class:`Powertrain` for
    :func:`unit_forces` and :func:`unit_torques` (only the drive unit's values set, :func:`pack_unit`; the rest
    zero), its total ratios (G,) and its torque curve (rpm, N·m)."""
    F = np.zeros(NFP)
    pack_unit(pt, F)
    I = np.zeros(NIP, dtype=np.int64)
    I[I_COFF], I[I_CLEN], I[I_NG] = 0, len(pt.rpm), pt.n_gears
    return (F.reshape(1, NFP), I.reshape(1, NIP), np.ascontiguousarray(pt.ratios, dtype=float),
            np.ascontiguousarray(pt.rpm, dtype=float), np.ascontiguousarray(pt.torque, dtype=float))


def pack_lon(lon):
    """(F, I, R, (crx, cry, TB)): the float and int rows (1, NFP), (1, NIP) of a single :class:`Longitudinal`
    (its ``CombinedLongitudinal`` subclass included), its ratios, its torque curve and its tables TB (rows
    T_DRIVE, T_KREF, T_BRAKE, T_LAT: value and slope; the lateral rows zero for the straight-line model)."""
    tire, mixed, motor = lon_combos(lon)
    pt = lon.pt
    F = np.zeros(NFP)
    F[F_M] = lon.m
    F[F_C0:F_C0 + 4], F[F_CV2:F_CV2 + 4], F[F_CAX:F_CAX + 4], F[F_CRR:F_CRR + 4] = lon.c0, lon.cv2, lon.cax, lon.crr
    F[F_KDRAG], F[F_MWF], F[F_MWR] = lon.k_drag, lon.m_wf, lon.m_wr
    pack_unit(pt, F)
    g = lon.grip
    F[F_INV] = g._inv_dfz
    F[F_XTOP] = len(g.fz) - 1.000001
    F[F_TBR] = np.nan if pt.lsd_bias_ratio is None else pt.lsd_bias_ratio
    F[F_PRE_F], F[F_PRE_R] = pt.lsd_preload / lon.r_f, pt.lsd_preload / lon.r_r
    F[F_R1] = float((lon.crr * lon.cax).sum())  # np.sum's reduction without its Python wrapper
    F[F_MWU] = {"rear": lon.m_wf, "front": lon.m_wr, "all": 0.0}[pt.drive]
    F[F_MWD] = {"rear": lon.m_wr, "front": lon.m_wf, "all": lon.m_wf + lon.m_wr}[pt.drive]
    F[F_MWS] = lon.m_wf + lon.m_wr
    F[F_SPLIT] = np.nan if pt.torque_split_front is None else pt.torque_split_front
    F[F_NITER], F[F_NTOL] = lon.NEWTON_ITER, lon.NEWTON_TOL
    if hasattr(lon, "c_ay"):
        F[F_CAY:F_CAY + 4] = lon.c_ay
        F[F_SHARE:F_SHARE + 2] = lon.share
    for c, (terms, mx) in enumerate(tire):
        o = F_TC + c * TC_N
        _pack_terms(F, o, terms)
        F[o + 5], F[o + 6], F[o + 7] = mx, lon.m + mx + F[F_R1], lon.m + mx
    for c, (terms, mcoef, alpha, beta) in enumerate(mixed):
        o = F_TC + (len(tire) + c) * TC_N
        _pack_terms(F, o, terms)
        F[o + 5], F[o + 8], F[o + 9] = beta, mcoef, alpha
    for c, (mcoef, typ, p1, p2, p3) in enumerate(motor):
        o = F_MC + c * MC_N
        F[o:o + 5] = mcoef, typ, p1, p2, p3
    I = np.zeros(NIP, dtype=np.int64)
    I[I_DRIVE], I[I_RULE], I[I_NF] = _DRIVES[pt.drive], _rule(pt), len(g.fz)
    I[I_COFF], I[I_CLEN], I[I_ROFF], I[I_NG] = 0, len(pt.rpm), 0, pt.n_gears
    I[I_NTC], I[I_NMC], I[I_NXC] = len(tire), len(motor), len(mixed)
    I[I_ND] = len(lon.driven)
    I[I_D0:I_D0 + len(lon.driven)] = lon.driven
    I[I_D0 + len(lon.driven):I_NXC] = -1
    lat = getattr(lon, "lat_flat", None)  # the combined model's lateral table (value, slope per cell)
    gd, gs = g._flat[id(g.drive)]
    gk, gks = g._flat[id(g.kappa_ref)]
    gb, gbs = g._flat[id(g.brake)]
    TB = np.zeros((NTB, gd.size))
    TB[T_DRIVE], TB[T_DRIVE + 1], TB[T_KREF], TB[T_KREF + 1], TB[T_BRAKE], TB[T_BRAKE + 1] = gd, gs, gk, gks, gb, gbs
    if lat is not None:
        TB[T_LAT], TB[T_LAT + 1] = lat
    return (F.reshape(1, NFP), I.reshape(1, NIP), np.ascontiguousarray(pt.ratios, dtype=float),
            (np.ascontiguousarray(pt.rpm, dtype=float), np.ascontiguousarray(pt.torque, dtype=float), TB))


def pack_batch(lons, g_max):
    """(F, I, R, (crx, cry, TB)) of the :class:`Longitudinal` models ``lons`` of a :class:`DriveBatch`: their
    :func:`pack_lon` rows stacked, each variant's torque curve, gear ratios (padded to ``g_max`` with its top
    gear: a duplicate, never engaged) and tables at its offsets I_COFF, I_ROFF, I_GOFF."""
    packs = [lon._jit_pack()[1] for lon in lons]
    F = np.ascontiguousarray(np.concatenate([pk[0] for pk in packs]))
    I = np.ascontiguousarray(np.concatenate([pk[1] for pk in packs]))
    R = np.concatenate([np.r_[pk[2], np.full(g_max - len(pk[2]), pk[2][len(pk[2]) - 1])] for pk in packs])
    off = goff = 0
    for k, pk in enumerate(packs):
        I[k, I_COFF], I[k, I_ROFF], I[k, I_GOFF] = off, k * g_max, goff
        off += len(pk[3][0])
        goff += pk[3][2].shape[1]
    return F, I, np.ascontiguousarray(R, dtype=float), (
        np.ascontiguousarray(np.concatenate([pk[3][0] for pk in packs])),
        np.ascontiguousarray(np.concatenate([pk[3][1] for pk in packs])),
        np.ascontiguousarray(np.concatenate([pk[3][2] for pk in packs], axis=1)))


# ==============================================================================================================
# element primitives (C functions; the ones other kernel modules call are declared in powertrain_jit.pxd)
# ==============================================================================================================
@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def nmin(a: cython.double, b: cython.double) -> cython.double:
    """np.minimum (NaN propagates)."""
    if a != a or b != b:
        return a + b
    return a if a <= b else b


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def nmax(a: cython.double, b: cython.double) -> cython.double:
    """np.maximum (NaN propagates)."""
    if a != a or b != b:
        return a + b
    return a if a >= b else b


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _interp(x: cython.double, xp: CVec, fp: CVec, off: cython.Py_ssize_t, n: cython.Py_ssize_t) -> cython.double:
    """np.interp(x, xp[off:off+n], fp[off:off+n]) (its arithmetic: slope Δy/Δx, y_j + slope·(x − x_j));
    xp, fp (≥ off + n,): the concatenated curves (rpm, N·m)."""
    last = off + n - 1
    r: cython.double
    j: cython.Py_ssize_t
    if x != x:
        r = x
    elif n == 1:
        r = fp[off]
    elif x > xp[last]:
        r = fp[last]
    elif x < xp[off]:
        r = fp[off]
    elif x == xp[last]:
        r = fp[last]
    else:
        j = off  # the cell xp[j] <= x < xp[j + 1] (linear: the curves are short)
        while xp[j + 1] <= x:
            j += 1
        if xp[j] == x:
            r = fp[j]
        else:
            slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
            r = slope * (x - xp[j]) + fp[j]
            if r != r:
                r = slope * (x - xp[j + 1]) + fp[j + 1]
                if r != r and fp[j] == fp[j + 1]:
                    r = fp[j]
    return r


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _slip_shape(u: cython.double) -> cython.double:
    """slip_shape: 2·sin(asin(clip(u, 0, 1))/3)."""
    u = nmin(nmax(u, 0.0), 1.0)
    return 2.0 * sin(asin(u) / 3.0)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _axle(a: cython.double, b: cython.double, rule: cython.Py_ssize_t, tbr: cython.double,
          pre: cython.double) -> cython.double:
    """axle_capacity of one axle from its wheels' capacities (N): rule 0 = 2·min, 1 = sum, 2 = limited slip
    (torque bias ratio tbr, preload pre in N at the contact patch)."""
    lo = nmin(a, b)
    hi = nmax(a, b)
    if rule == 0:
        return 2.0 * lo
    if rule == 1:
        return lo + hi
    return lo + nmin(hi, tbr * lo + pre)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _cell(fz: cython.double, inv: cython.double, xtop: cython.double) -> tuple[cython.double, cython.double]:
    """GripTable._lookup's clamped table coordinate x and the unclamped one (the lateral extrapolation)."""
    x = nmax(fz * inv, 0.0)
    return nmin(x, xtop), x


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def corner_loads(F: CMat, k: cython.Py_ssize_t, v: cython.double, a: cython.double, comb: cython.bint, el: Mat,
                 e: cython.Py_ssize_t, fz: Vec) -> cython.void:
    """Longitudinal.loads (+ the lateral transfer el[e, E_FZAY:] of the combined model) at speed v (m/s) and
    acceleration a (m/s²) into fz (4,) (N)."""
    i: cython.Py_ssize_t
    for i in range(4):
        f = (F[k, F_C0 + i] + (F[k, F_CV2 + i] * v) * v) + F[k, F_CAX + i] * a
        if comb:
            f = f + el[e, E_FZAY + i]
        fz[i] = f


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def axle_range(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, tab: cython.Py_ssize_t, comb: cython.bint, el: Mat,
               e: cython.Py_ssize_t, fz: Vec, j0: cython.Py_ssize_t, j1: cython.Py_ssize_t,
               rule: cython.Py_ssize_t) -> tuple[cython.double, cython.double]:
    """(front, rear) capacities (N) of the axles j0..j1 (0 front, 1 rear; the others 0.0) at loads fz (4,) (N):
    the TB rows ``tab``, ``tab + 1`` (T_DRIVE or T_BRAKE) of each tire (linear in the load's table cell; with the
    friction ellipse sqrt(1 − ρ²) of its axle when ``comb``, ρ = m·|ay|·share / Σ :func:`_lat_wheel`), combined
    per axle by :func:`_axle` with
    ``rule`` (1: the sum, which is p_left + p_right).  The other axle's lookups, and for the straight line the
    lateral ones, are left out."""
    inv = F[k, F_INV]
    xtop = F[k, F_XTOP]
    nf: cython.Py_ssize_t = I[k, I_NF]
    goff: cython.Py_ssize_t = I[k, I_GOFF]
    tbr = F[k, F_TBR]
    c0 = 0.0
    c1 = 0.0
    j: cython.Py_ssize_t
    s: cython.Py_ssize_t
    i: cython.Py_ssize_t
    jj: cython.Py_ssize_t
    pv: cython.double
    lt: cython.double
    for j in range(j0, j1 + 1):
        pa = 0.0
        pb = 0.0
        lat = 0.0
        for s in range(2):
            i = 2 * j + s
            xc, x = _cell(fz[i], inv, xtop)
            if xc != xc:
                pv = xc
            else:
                jj = cython.cast(cython.Py_ssize_t, xc)
                ix = goff + i * nf + jj
                pv = TB[tab, ix] + TB[tab + 1, ix] * (xc - jj)
            lt = _lat_cell(F, I, k, TB, i, xc, x) if comb else 0.0
            if s == 0:
                pa = pv
                lat = lt
            else:
                pb = pv
                lat = lat + lt
        if comb:
            r = el[e, E_NEED0 + j] / nmax(lat, 1e-100)
            ef = sqrt(nmax(1.0 - r * r, 0.0))
            pa = pa * ef
            pb = pb * ef
        c = _axle(pa, pb, rule, tbr, F[k, F_PRE_F] if j == 0 else F[k, F_PRE_R])
        if j == 0:
            c0 = c
        else:
            c1 = c
    return c0, c1


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _by_drive(drive: cython.Py_ssize_t, cf: cython.double, cr: cython.double) -> cython.double:
    if drive == 0:
        return cr
    if drive == 1:
        return cf
    return cf + cr


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _drive_cap(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, comb: cython.bint, el: Mat, e: cython.Py_ssize_t,
               fz: Vec) -> cython.double:
    """_by_drive(drive, *axle_range(...)): the driven axles' capacity (N; cf + cr for all-wheel drive) at loads
    fz (4,), the undriven axle's lookups left out."""
    drive: cython.Py_ssize_t = I[k, I_DRIVE]
    cf, cr = axle_range(F, I, k, TB, T_DRIVE, comb, el, e, fz, 1 if drive == 0 else 0, 0 if drive == 1 else 1,
                        I[k, I_RULE])
    return _by_drive(drive, cf, cr)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _lat_wheel(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, i: cython.Py_ssize_t,
               fz: cython.double) -> cython.double:
    """Lateral capacity μy·Fz (N) of tire i at load fz (N): the table row T_LAT, extrapolated above the table
    (the unclamped coordinate of :func:`_cell`); NaN for a NaN load."""
    xc, x = _cell(fz, F[k, F_INV], F[k, F_XTOP])
    return _lat_cell(F, I, k, TB, i, xc, x)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _lat_cell(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, i: cython.Py_ssize_t, xc: cython.double,
              x: cython.double) -> cython.double:
    """:func:`_lat_wheel` of tire i at the load's table cell (xc, x) from :func:`_cell` (a caller that has the
    cell already does not compute it twice)."""
    if xc != xc:
        return xc
    j: cython.Py_ssize_t = cython.cast(cython.Py_ssize_t, xc)
    ix = I[k, I_GOFF] + i * I[k, I_NF] + j
    return TB[T_LAT, ix] + TB[T_LAT + 1, ix] * (x - j)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _lat_front(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, fz: Vec) -> cython.double:
    """Lateral capacity μy·Fz (N) of the two front tires at loads fz (4,) (the combined model's lateral lookup,
    extrapolated)."""
    return _lat_wheel(F, I, k, TB, 0, fz[0]) + _lat_wheel(F, I, k, TB, 1, fz[1])


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def lat_axles(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, fz: Vec) -> tuple[cython.double, cython.double]:
    """(front, rear) lateral capacity Σ μy·Fz (N) of the axles at loads fz (4,) (the combined model's lateral
    lookup, extrapolated above the table)."""
    return (_lat_wheel(F, I, k, TB, 0, fz[0]) + _lat_wheel(F, I, k, TB, 1, fz[1]),
            _lat_wheel(F, I, k, TB, 2, fz[2]) + _lat_wheel(F, I, k, TB, 3, fz[3]))


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def rolling_force(F: CMat, k: cython.Py_ssize_t, fz: Vec) -> cython.double:
    """The rolling resistance Σ crr·Fz (N) at loads fz (4,) (N)."""
    return ((F[k, F_CRR] * fz[0] + F[k, F_CRR + 1] * fz[1]) + F[k, F_CRR + 2] * fz[2]) + F[k, F_CRR + 3] * fz[3]


@cython.cfunc
@cython.exceptval(check=False)
@cython.nogil
def loads_caps(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, tab: cython.Py_ssize_t, comb: cython.bint, el: Mat,
               e: cython.Py_ssize_t, v: cython.double, a: cython.double, fz: Vec, j0: cython.Py_ssize_t,
               j1: cython.Py_ssize_t, rule: cython.Py_ssize_t) -> tuple[cython.double, cython.double, cython.double]:
    """The tire side of a straight-line residual in one call (what brakes_jit and combined_jit call across modules,
    where C calls are not inlined): the loads at speed v (m/s) and acceleration a (m/s²) into fz (4,)
    (:func:`corner_loads`), and (rolling resistance, front, rear capacity of the axles j0..j1) (N) there
    (:func:`rolling_force`, :func:`axle_range`)."""
    corner_loads(F, k, v, a, comb, el, e, fz)
    rolling = rolling_force(F, k, fz)
    c0, c1 = axle_range(F, I, k, TB, tab, comb, el, e, fz, j0, j1, rule)
    return rolling, c0, c1


@cython.cfunc
@cython.exceptval(check=False)
@cython.nogil
def combined_caps(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, el: Mat, e: cython.Py_ssize_t, v: cython.double,
                  a: cython.double,
                  fz: Vec) -> tuple[cython.double, cython.double, cython.double, cython.double, cython.double]:
    """The combined model's tire side at speed v (m/s) and acceleration a (m/s²) in one call (for combined_jit): the
    loads into fz (4,), and (front, rear lateral capacity, rolling resistance, front, rear drive capacity) (N)
    (:func:`lat_axles`, :func:`rolling_force`, :func:`axle_range` of both axles with the friction ellipse)."""
    corner_loads(F, k, v, a, True, el, e, fz)
    lat_f, lat_r = lat_axles(F, I, k, TB, fz)
    rolling = rolling_force(F, k, fz)
    cf, cr = axle_range(F, I, k, TB, T_DRIVE, True, el, e, fz, 0, 1, I[k, I_RULE])
    return lat_f, lat_r, rolling, cf, cr


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _unit_torque(F: CMat, I: CIMat, k: cython.Py_ssize_t, cx: CVec, cy: CVec, rpm: cython.double) -> cython.double:
    """Torque per motor (N·m) of car k's drive unit at motor speed rpm: linear in its curve (cx, cy at I_COFF,
    I_CLEN), 0 above the rev limit, below the clutch rpm the torque at the clutch rpm (the launch)."""
    q = nmax(rpm, F[k, F_CLUTCH])
    t = _interp(q, cx, cy, I[k, I_COFF], I[k, I_CLEN])
    if q > F[k, F_REV]:
        t = 0.0
    return t


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _unit_force(F: CMat, I: CIMat, k: cython.Py_ssize_t, cx: CVec, cy: CVec, v: cython.double,
                opk: cython.double, n: cython.double) -> tuple[cython.double, cython.double, cython.double]:
    """(F_T, F_P, rpm) of car k's drive unit(s) at speed v (m/s), driven-wheel slip 1 + κ = ``opk`` and total ratio
    n: the torque-curve force motors·T(rpm)·n·η/r (T = 0 above the rev limit, the torque at the clutch rpm below
    it), the power-limit force P·η/(v·(1 + κ)) (inf when unlimited or at rest) and the motor speed
    rpm = v·(1 + κ)/r·n·60/(2π)."""
    radius = F[k, F_RADIUS]
    w = (v * opk) / radius
    rpm = (w * n) * RPM
    t = _unit_torque(F, I, k, cx, cy, rpm)
    f_t = (((F[k, F_MOTORS] * t) * n) * F[k, F_EFF]) / radius
    f_p: cython.double
    if F[k, F_HASP] != 0.0:
        vs = v * opk
        f_p = F[k, F_PE] / nmax(vs, 1e-300) if vs > 0.0 else INF
    else:
        f_p = INF
    return f_t, f_p, rpm


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def lift_accel(F: CMat, k: cython.Py_ssize_t, v: cython.double, rear: cython.bint) -> cython.double:
    """The straight-line acceleration magnitude (m/s²) at which the first wheel of an axle unloads at speed v (m/s)
    (inf if none can): the front axle under acceleration (Longitudinal.a_lift), the rear under braking (``rear``,
    BrakeModel.d_lift).  Wheel i unloads where c0_i + c_v2,i·v² + c_ax,i·a = 0."""
    out = INF
    i: cython.Py_ssize_t
    i0: cython.Py_ssize_t = 2 if rear else 0
    lim: cython.double
    sc: cython.double
    for i in range(i0, i0 + 2):
        base = F[k, F_C0 + i] + F[k, F_CV2 + i] * (v * v)
        sc = F[k, F_CAX + i] if rear else -F[k, F_CAX + i]
        lim = base / nmax(sc, 1e-300) if sc > 0 else INF
        out = lim if i == i0 else nmin(out, lim)
    return out


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _r0(F: CMat, k: cython.Py_ssize_t, v: cython.double) -> cython.double:
    """R(a) = r0 + r1·a: r0 = Σ crr·(c0 + cv2·v²) (N) at speed v (m/s)."""
    v2 = v * v
    s = 0.0
    i: cython.Py_ssize_t
    for i in range(4):
        t = F[k, F_CRR + i] * (F[k, F_C0 + i] + F[k, F_CV2 + i] * v2)
        s = t if i == 0 else s + t
    return s


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _m_extra(F: CMat, k: cython.Py_ssize_t, o: cython.Py_ssize_t, m_mot: cython.double) -> cython.double:
    """A motor combination's m_extra(m_mot) (kg) as Longitudinal._combos writes it (lon_combos)."""
    mx: cython.double
    if F[k, o + 1] == 0.0:
        mx = (m_mot + F[k, o + 2]) + F[k, o + 3]
    else:
        mx = (F[k, o + 2] + F[k, o + 3]) + (0.5 * m_mot) / F[k, o + 4]
    return mx


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _shift_accel(F: CMat, k: cython.Py_ssize_t, el: Mat, e: cython.Py_ssize_t) -> cython.double:
    """The drive cut's acceleration (m/s²): (m + m_wf + m_wr + r1)·a = −r0 − D, capped at the front lift."""
    return nmin(((0.0 - el[e, E_R0]) - el[e, E_DRAG]) / ((F[k, F_M] + F[k, F_MWS]) + F[k, F_R1]), el[e, E_LIFT])


# ==============================================================================================================
# Longitudinal: one pass of the slip fixed point
# ==============================================================================================================
@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _lon_pass(kap: cython.double, F: CMat, I: CIMat, k: cython.Py_ssize_t, cx: CVec, cy: CVec, TB: CMat,
              comb: cython.bint, el: Mat, e: cython.Py_ssize_t, first: cython.bint, reuse: cython.bint, O: Mat,
              oi: cython.Py_ssize_t, fz: Vec, B: Mat) -> cython.void:
    """One pass of the slip fixed point of element e at slip ``kap`` into row ``oi`` of O (NO columns): F_T at the
    motor speed v·(1 + κ)·N/r, F_P = P·η/(v·(1 + κ)), the motor-only roots (m + m_extra)·a = mcoef·M − R(a) − D,
    the mixed ones, ax, the loads and capacities at ax, F_drive, u = F_drive/P and Φ(κ) = κ_ref·slip_shape(u).
    Sets el[e, E_KREF] (the mean κ_ref of the driven tires at these loads) when ``first``; fz (4,), B (NIL, 1):
    scratch.
    ``reuse``: row oi holds this element's previous pass; where ax equals its ax the tire side (loads, capacities,
    u, Φ: functions of ax alone) is kept, the same numbers without the table lookups."""
    v = el[e, E_V]
    n = el[e, E_N]
    sh: cython.bint = el[e, E_SH] != 0.0
    lift = el[e, E_LIFT]
    drag = el[e, E_DRAG]
    r0 = el[e, E_R0]
    f_t, f_p, rpm = _unit_force(F, I, k, cx, cy, v, 1.0 + kap, n)
    M = 0.0 if sh else nmin(f_t, f_p)
    m_mot = 0.0 if (sh or rpm < F[k, F_CLUTCH]) else el[e, E_MMG]
    m = F[k, F_M]
    r1 = F[k, F_R1]
    a_m = INF
    c: cython.Py_ssize_t
    for c in range(I[k, I_NMC]):
        o = F_MC + c * MC_N
        mx = _m_extra(F, k, o, m_mot)
        a_m = nmin(a_m, nmin((((F[k, o] * M) - r0) - drag) / ((m + mx) + r1), lift))
    a_tm = el[e, E_AT]
    ntc: cython.Py_ssize_t = I[k, I_NTC]
    for c in range(ntc, ntc + (0 if sh else I[k, I_NXC])):  # the mixed combinations: P_j(a) + mcoef·M (not
        o = F_TC + c * TC_N                                     # in a drive cut: a_tm is the tires' a_t there)
        mx = F[k, o + 9] * m_mot + F[k, o + 5]
        a_tm = nmin(a_tm, _mixed_root(F, I, k, TB, comb, el, e, c, F[k, o + 8] * M, m + mx,
                                      cython.cast(cython.Py_ssize_t, F[k, F_NITER]), F[k, F_NTOL], fz, B))
    ax = _shift_accel(F, k, el, e) if sh else nmin(nmin(a_tm, a_m), lift)
    O[oi, O_FT] = f_t
    O[oi, O_FP] = f_p
    O[oi, O_M] = M
    O[oi, O_MMOT] = m_mot
    O[oi, O_AM] = a_m
    O[oi, O_ATM] = a_tm
    if reuse and ax == O[oi, O_AX]:
        return
    O[oi, O_AX] = ax
    corner_loads(F, k, v, ax, comb, el, e, fz)
    nd: cython.Py_ssize_t
    t_: cython.Py_ssize_t
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    kv: cython.double
    cap = _drive_cap(F, I, k, TB, comb, el, e, fz)
    rolling = rolling_force(F, k, fz)
    f_drive = (((m * ax) + (F[k, F_MWU] * ax)) + rolling) + drag
    f_hub = 0.0 if sh else f_drive + F[k, F_MWD] * ax
    u = nmax(f_drive, 0.0) / cap if cap > 0 else 1.0
    if first:
        nd = I[k, I_ND]
        s = 0.0
        for t_ in range(nd):
            i = I[k, I_D0 + t_]
            xc, _x = _cell(fz[i], F[k, F_INV], F[k, F_XTOP])
            if xc != xc:
                kv = xc
            else:
                j = cython.cast(cython.Py_ssize_t, xc)
                ix = I[k, I_GOFF] + i * I[k, I_NF] + j
                kv = TB[T_KREF, ix] + TB[T_KREF + 1, ix] * (xc - j)
            s = kv if t_ == 0 else s + kv
        el[e, E_KREF] = s / nd
    knew = 0.0 if sh else el[e, E_KREF] * _slip_shape(u)
    for i in range(4):
        O[oi, O_FZ + i] = fz[i]
    O[oi, O_CAP] = cap
    O[oi, O_ROLL] = rolling
    O[oi, O_FDRIVE] = f_drive
    O[oi, O_FHUB] = f_hub
    O[oi, O_KNEW] = knew


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _g_slide(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, comb: cython.bint, el: Mat, e: cython.Py_ssize_t,
             a: cython.double, m_u: cython.double, u_s: cython.double, fz: Vec) -> cython.double:
    """The sliding state's g(a) = (m + m_wu)·a + R(a) + D − u*·P(a) (N)."""
    corner_loads(F, k, el[e, E_V], a, comb, el, e, fz)
    return ((m_u * a + rolling_force(F, k, fz)) + el[e, E_DRAG]) - u_s * _drive_cap(F, I, k, TB, comb, el, e, fz)


@cython.cfunc
@cython.exceptval(check=False)
@cython.nogil
def _sliding(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, comb: cython.bint, el: Mat, e: cython.Py_ssize_t,
             W: Mat, il: cython.Py_ssize_t, ih: cython.Py_ssize_t, ks: cython.double, O: Mat, oi: cython.Py_ssize_t,
             fz: Vec) -> cython.bint:
    """The sliding state of element e at the jump slip ks (the states at the bracket's ends in rows il (low
    slip) and ih (high slip) of W (3, NO)) into row ``oi`` of O (O_KNEW untouched): the driven tires deliver u*·P
    at the slip of the held engine speed, u* = 1.5·s − 0.5·s³, s = κ*/κ_ref, bracketed by the two sides'
    accelerations; returns ok."""
    drag = el[e, E_DRAG]
    lift = el[e, E_LIFT]
    kref = el[e, E_KREF]
    m = F[k, F_M]
    s = nmin(nmax(ks / (kref if kref > 0 else 1.0), 0.0), 1.0)
    u_s = 1.5 * s - 0.5 * pow(s, 3.0)
    m_u = m + F[k, F_MWU]
    a_hi = W[il, O_AX]
    a_lo = W[ih, O_AX]
    g_hi = 0.0
    g_lo = 0.0
    ok: cython.bint = False
    act: cython.bint = False
    a = 0.0
    side = 0.0
    tol = 0.0
    an: cython.double
    step: cython.Py_ssize_t
    # g at a_hi, at a_lo, then up to 200 Illinois steps (one loop around a single evaluation)
    for step in range(202):
        if step == 0:
            an = a_hi
        elif step == 1:
            an = a_lo
        else:
            if not act:
                break
            den = g_hi - g_lo
            an = a_hi - g_hi * (a_hi - a_lo) / den if den > 0 else 0.5 * (a_lo + a_hi)
            if not ((an > a_lo) and (an < a_hi)):
                an = 0.5 * (a_lo + a_hi)
        gn = _g_slide(F, I, k, TB, comb, el, e, an, m_u, u_s, fz)
        if step == 0:
            g_hi = gn
            continue
        if step == 1:
            g_lo = gn
            ok = (g_hi >= 0.0) and (g_lo <= 0.0)
            a = a_hi if g_hi == 0.0 else a_lo
            act = ok and (g_hi != 0.0) and (g_lo != 0.0)
            side = 0.0
            tol = 1e-13 * (1.0 + abs(a_hi))
            continue
        pos: cython.bint = gn > 0.0
        neg: cython.bint = gn < 0.0
        if pos and side > 0:
            g_lo = 0.5 * g_lo
        if neg and side < 0:
            g_hi = 0.5 * g_hi
        if pos:
            a_hi = an
            g_hi = gn
            side = 1.0
        elif neg:
            a_lo = an
            g_lo = gn
            side = -1.0
        a = an
        act = (gn != 0.0) and ((a_hi - a_lo) > tol)
    ok = ok and not act
    a = nmin(a, lift)
    corner_loads(F, k, el[e, E_V], a, comb, el, e, fz)
    cap = _drive_cap(F, I, k, TB, comb, el, e, fz)
    rolling = rolling_force(F, k, fz)
    f_drive = (((m * a) + (F[k, F_MWU] * a)) + rolling) + drag
    m_mot = W[il, O_MMOT]
    # the motor force delivered: the least M at which every motor combination allows a
    M = -INF
    c: cython.Py_ssize_t
    for c in range(I[k, I_NMC]):
        o = F_MC + c * MC_N
        need = (((m + _m_extra(F, k, o, m_mot)) * a + rolling) + drag) - 0
        M = nmax(M, need / F[k, o])
    ntc: cython.Py_ssize_t = I[k, I_NTC]
    if I[k, I_NXC] > 0:  # the mixed ones: mcoef·M = (m + m_extra)·a + R + D − c·P_j(a)
        cf, cr = axle_range(F, I, k, TB, T_DRIVE, comb, el, e, fz, 0, 1, I[k, I_RULE])
        for c in range(ntc, ntc + I[k, I_NXC]):
            o = F_TC + c * TC_N
            jx = cython.cast(cython.Py_ssize_t, F[k, o + 1])
            need = ((((m + (F[k, o + 9] * m_mot + F[k, o + 5])) * a + rolling) + drag)
                    - (0 + F[k, o + 2] * (cf if jx == 0 else cr)))
            M = nmax(M, need / F[k, o + 8])
    O[oi, O_FT] = W[il, O_FT]
    O[oi, O_FP] = W[il, O_FP]
    O[oi, O_M] = M
    O[oi, O_MMOT] = m_mot
    O[oi, O_AM] = a
    O[oi, O_ATM] = W[il, O_ATM]
    O[oi, O_AX] = a
    i: cython.Py_ssize_t
    for i in range(4):
        O[oi, O_FZ + i] = fz[i]
    O[oi, O_CAP] = cap
    O[oi, O_ROLL] = rolling
    O[oi, O_FDRIVE] = f_drive
    O[oi, O_FHUB] = f_drive + F[k, F_MWD] * a
    return ok


@cython.cfunc
@cython.exceptval(check=False)
@cython.nogil
def _sort_nan_last(a: Vec) -> cython.void:
    """np.sort of a short 1-D array (NaN last), insertion sort in place."""
    n = a.shape[0]
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    for i in range(1, n):
        x = a[i]
        j = i - 1
        while j >= 0 and (a[j] != a[j] or (x == x and a[j] > x)):
            a[j + 1] = a[j]
            j -= 1
        a[j + 1] = x


@cython.cfunc
@cython.exceptval(check=False)
@cython.nogil
def _slip_solve(F: CMat, I: CIMat, k: cython.Py_ssize_t, cx: CVec, cy: CVec, TB: CMat, comb: cython.bint, el: Mat,
                e: cython.Py_ssize_t, kscan: cython.Py_ssize_t, xtol: cython.double, rtol: cython.double,
                fb_iter: cython.Py_ssize_t, P: Mat, oi: cython.Py_ssize_t, W: Mat, fz: Vec, B: Mat, pts: Vec,
                has0: cython.bint, k0: cython.double) -> tuple[cython.double, cython.bint]:
    """The bracketed slip solve of element e (its κ_ref in el[e, E_KREF]; docs/physics-longitudinal.md §1): the
    root of r(κ) = Φ(κ) − κ on
    [0, κ_ref] (scan of ``kscan`` + 1 points and both sides of the rev-limit and clutch slips, Illinois with a
    bisection every third step if the bracket has not halved, to ``xtol``/``rtol``), the bracket's middle where
    the two ends' states agree, else the sliding state.  The pass at the solution into row oi of P (·, NO) (W
    (3, NO): three scratch rows, pts (kscan + 4,): scratch); returns (κ, converged).

    Written as one loop around a single pass (Φ(0), the scan, the Illinois steps, the bracket's two ends, the
    solution).  The rows of the passes at the bracket's ends (rl, rh)
    and of the last pass are kept: a pass at a slip they hold (the bracket's ends, a root hit by the last step) is
    not evaluated again -- a pass depends on the slip alone, so the same numbers as a repeated pass.
    ``has0``: Φ(0) is ``k0`` (lon_state's first pass, at κ = 0), not evaluated again."""
    kref = el[e, E_KREF]
    npt = kscan + 4
    j: cython.Py_ssize_t
    s: cython.Py_ssize_t
    for j in range(1, kscan):
        pts[j - 1] = kref * (cython.cast(cython.double, j) / kscan)
    pts[kscan - 1] = kref
    v = el[e, E_V]
    cr = (((v * (1.0 + 0.0)) / F[k, F_RADIUS]) * el[e, E_N]) * RPM
    d = 0.25 * xtol
    ks: cython.double
    for s in range(2):
        rpm_s = F[k, F_REV] if s == 0 else F[k, F_CLUTCH]
        ks = rpm_s / cr - 1.0 if cr > 0.0 else NAN
        if not ((ks - d > 0.0) and (ks + d < kref)):
            ks = NAN
        pts[kscan + 2 * s] = ks - d
        pts[kscan + 2 * s + 1] = ks + d
    _sort_nan_last(pts)
    lo = 0.0
    r_lo = 0.0
    hi = kref
    r_hi = -1.0
    exact: cython.bint = False
    found: cython.bint = False
    root: cython.bint = False
    x = 0.0
    act: cython.bint = False
    side = 0.0
    width_old = 0.0
    it: cython.Py_ssize_t = 0
    j = 0
    cont: cython.bint = False
    jump: cython.bint = False
    # phase 0: Φ(0), 1: scan, 2: Illinois, 3: the bracket's low end, 4: its high end, 5: the solution
    phase: cython.Py_ssize_t = 0
    kap = 0.0
    rl: cython.Py_ssize_t = -1  # the rows of W holding the passes at lo and hi (-1: none), and the last pass
    rh: cython.Py_ssize_t = -1
    rlast: cython.Py_ssize_t = -1
    row: cython.Py_ssize_t
    klast = 0.0
    r = 0.0
    continue_pass: cython.bint = False
    xs: cython.double
    while True:
        row = -1
        if phase == 0 and has0:
            r = k0 - kap
            continue_pass = False
        else:
            continue_pass = True
        if continue_pass and phase >= 3:  # the bracket's ends and the solution: a slip evaluated already?
            if kap == lo and rl >= 0:
                row = rl
            elif kap == hi and rh >= 0:
                row = rh
            elif kap == klast and rlast >= 0:
                row = rlast
        if continue_pass:
            if row < 0:
                row = 0 if (rl != 0 and rh != 0) else (1 if (rl != 1 and rh != 1) else 2)
                _lon_pass(kap, F, I, k, cx, cy, TB, comb, el, e, False, False, W, row, fz, B)
                rlast = row
                klast = kap
            r = W[row, O_KNEW] - kap
        if phase == 5:
            break
        if phase == 0:
            r_lo = r
            rl = row
            exact = r_lo <= 0.0
            found = exact
        elif phase == 1:
            if r <= 0.0:
                hi = kap
                r_hi = r
                rh = row
                found = True
            else:
                lo = kap
                r_lo = r
                rl = row
            j += 1
        elif phase == 2:
            hit: cython.bint = abs(r) <= rtol
            pos: cython.bint = r > 0.0
            neg: cython.bint = r < 0.0
            if pos and side > 0:
                r_hi = 0.5 * r_hi
            if neg and side < 0:
                r_lo = 0.5 * r_lo
            if pos:
                lo = kap
                r_lo = r
                rl = row
                side = 1.0
            elif neg:
                hi = kap
                r_hi = r
                rh = row
                side = -1.0
            if hit:
                root = True
                x = kap
            act = (not hit) and ((hi - lo) > xtol)
        elif phase == 3:
            rl = row
        elif phase == 4:
            rh = row
            da = abs(W[rh, O_AX] - W[rl, O_AX])
            closed: cython.bint = (hi - lo) <= xtol
            cont = closed and (da <= 1e-9 * (1.0 + abs(W[rl, O_AX])))
            jump = closed and not cont
        # the next pass
        if phase <= 1:
            if j < npt and not found and isfinite(pts[j]):
                phase = 1
                kap = pts[j]
                continue
            root = exact or (r_hi == 0.0)
            x = 0.0 if exact else hi
            act = not root
            side = 0.0
            width_old = hi - lo
            it = 0
            phase = 2
        if phase == 2:
            if act and it < fb_iter:
                it += 1
                den = r_lo - r_hi
                xs = hi + r_hi * (hi - lo) / den if den > 0 else 0.5 * (lo + hi)
                bis: cython.bint = (it % 3 == 0) and ((hi - lo) > 0.5 * width_old)
                if bis or not ((xs > lo) and (xs < hi)):
                    xs = 0.5 * (lo + hi)
                if it % 3 == 0:
                    width_old = hi - lo
                kap = xs
                continue
            if not root:
                phase = 3
                kap = lo
                continue
        elif phase == 3:
            phase = 4
            kap = hi
            continue
        if cont:
            x = 0.5 * (lo + hi)
        phase = 5
        kap = x if (root or cont) else 0.0
    sol: cython.bint = root or cont
    c: cython.Py_ssize_t
    for c in range(NO):
        P[oi, c] = W[row, c]
    kappa = x if sol else W[row, O_KNEW]
    ok: cython.bint = sol
    if jump:
        ks = 0.5 * (lo + hi)
        ok = _sliding(F, I, k, TB, comb, el, e, W, rl, rh, ks, P, oi, fz)
        kappa = ks
    return kappa, ok


# ==============================================================================================================
# Longitudinal: the traction roots and the state
# ==============================================================================================================
@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _g_trac(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, comb: cython.bint, el: Mat, e: cython.Py_ssize_t,
            c: cython.Py_ssize_t, a: cython.double, const: cython.double, m_tot: cython.double,
            fz: Vec) -> cython.double:
    """The residual g(a) (N) of combination c (with traction terms): m_tot·a − Σ c_j·P_j(a) −
    const + R(a) + D (const = mcoef·M of a mixed combination, 0 for a tire-only one)."""
    o = F_TC + c * TC_N
    corner_loads(F, k, el[e, E_V], a, comb, el, e, fz)
    nt = cython.cast(cython.Py_ssize_t, F[k, o])
    j0: cython.Py_ssize_t = 1
    j1: cython.Py_ssize_t = 0
    t: cython.Py_ssize_t
    j: cython.Py_ssize_t
    for t in range(nt):  # the axles the combination uses
        j = cython.cast(cython.Py_ssize_t, F[k, o + 1 + 2 * t])
        j0 = min(j0, j)
        j1 = max(j1, j)
    cf, cr = axle_range(F, I, k, TB, T_DRIVE, comb, el, e, fz, j0, j1, I[k, I_RULE])
    s: cython.double = 0.0
    for t in range(nt):
        j = cython.cast(cython.Py_ssize_t, F[k, o + 1 + 2 * t])
        term = F[k, o + 2 + 2 * t] * (cf if j == 0 else cr)
        s = 0 + term if t == 0 else s + term
    return (((m_tot * a - s) - const) + rolling_force(F, k, fz)) + el[e, E_DRAG]


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def illinois_start(B: Mat, s: cython.Py_ssize_t, lo: cython.double, hi: cython.double, f_lo: cython.double,
                   f_hi: cython.double) -> cython.void:
    """Start element s of an Illinois root search (modified regula falsi; the shared state) on [lo, hi] with the values
    f(lo) ≥ 0 ≥ f(hi): its column of the state B (NIL, n) (rows IL_*)."""
    B[IL_LO, s] = lo
    B[IL_HI, s] = hi
    B[IL_FLO, s] = f_lo
    B[IL_FHI, s] = f_hi
    B[IL_SIDE, s] = 0.0
    B[IL_FOUND, s] = 0.0
    B[IL_ROOT, s] = lo


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def illinois_next(B: Mat, s: cython.Py_ssize_t) -> cython.double:
    """The next point of element s: the false position lo + f_lo·(hi − lo)/(f_lo − f_hi) (the bisection where
    f_lo − f_hi ≤ 0), clamped to [lo, hi]."""
    lo = B[IL_LO, s]
    hi = B[IL_HI, s]
    den = B[IL_FLO, s] - B[IL_FHI, s]
    x = lo + B[IL_FLO, s] * (hi - lo) / den if den > 0 else 0.5 * (lo + hi)
    return nmin(nmax(x, lo), hi)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def illinois_record(B: Mat, s: cython.Py_ssize_t, x: cython.double, fx: cython.double, xtol: cython.double,
                    ftol: cython.double) -> cython.bint:
    """Record f(x) = fx of element s: x is its root once |fx| ≤ ftol (kept from then on); the bracket end of
    fx's sign moves to x, the other end's value halved when the same end moved before (Illinois).  Returns True
    when element s is done (its root found, or its bracket below xtol·(1 + |hi|))."""
    if (B[IL_FOUND, s] == 0.0) and abs(fx) <= ftol:
        B[IL_ROOT, s] = x
        B[IL_FOUND, s] = 1.0
    if fx >= 0.0:
        B[IL_LO, s] = x
        B[IL_FLO, s] = fx
        if B[IL_SIDE, s] > 0:
            B[IL_FHI, s] = 0.5 * B[IL_FHI, s]
        B[IL_SIDE, s] = 1.0
    else:
        B[IL_HI, s] = x
        B[IL_FHI, s] = fx
        if B[IL_SIDE, s] < 0:
            B[IL_FLO, s] = 0.5 * B[IL_FLO, s]
        B[IL_SIDE, s] = -1.0
    return B[IL_FOUND, s] != 0.0 or (B[IL_HI, s] - B[IL_LO, s] <= xtol * (1.0 + abs(B[IL_HI, s])))


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def illinois_result(B: Mat, s: cython.Py_ssize_t) -> cython.double:
    """Element s's root: the one found, else the bracket's low end (f ≥ 0 there)."""
    return B[IL_ROOT, s] if B[IL_FOUND, s] != 0.0 else B[IL_LO, s]


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _mixed_root(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, comb: cython.bint, el: Mat, e: cython.Py_ssize_t,
                c: cython.Py_ssize_t, const: cython.double, m_tot: cython.double, iters: cython.Py_ssize_t,
                tol: cython.double, fz: Vec, B: Mat) -> cython.double:
    """The root (m/s²) of :func:`_g_trac` of combination c for element e alone, capped at its front lift: the
    straight line's secant from the cap (g convex increasing: first step g/m_tot, steps until one is
    below tol·(1 + |a|), ``iters`` at most), or with ``comb`` the combined model's bracketed root on [−20 g, cap]
    (where g may have a kink: an axle carries nothing until it can hold its lateral share): the shared Illinois
    (:func:`illinois_start` ...) of −g in column 0 of B (NIL, 1), bracket below 1e-11·(1 + |hi|) or residual below
    1e-9·m_tot, 80 steps, the root or the bracket's feasible end (g ≤ 0).  The one root of the combinations with
    traction terms (tire-only: const 0; mixed), every element on its own."""
    lift = el[e, E_LIFT]
    cap = lift if isfinite(lift) else CAP_DEFAULT
    g0 = _g_trac(F, I, k, TB, comb, el, e, c, cap, const, m_tot, fz)
    if not (g0 > 0.0):
        return cap
    a2: cython.double
    x: cython.double
    if not comb:
        a0 = cap
        a1 = cap - g0 / m_tot
        g1 = _g_trac(F, I, k, TB, comb, el, e, c, a1, const, m_tot, fz)
        for _ in range(iters):
            den = g1 - g0
            a2 = a1 - g1 * (a1 - a0) / den if abs(den) > 0.0 else a1
            step = abs(a2 - a1)
            a0 = a1
            g0 = g1
            a1 = a2
            if not (step > tol * (1.0 + abs(a1))):
                break
            g1 = _g_trac(F, I, k, TB, comb, el, e, c, a1, const, m_tot, fz)
        return a1
    illinois_start(B, 0, LO_DEFAULT, cap, -_g_trac(F, I, k, TB, comb, el, e, c, LO_DEFAULT, const, m_tot, fz), -g0)
    ftol = 1e-9 * m_tot
    for _ in range(80):
        x = illinois_next(B, 0)
        if illinois_record(B, 0, x, -_g_trac(F, I, k, TB, comb, el, e, c, x, const, m_tot, fz), 1e-11, ftol):
            break
    return illinois_result(B, 0)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _margin_lift(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, el: Mat, e: cython.Py_ssize_t, a: cython.double,
                 need: cython.double, fz: Vec) -> cython.double:
    """CombinedLongitudinal.a_lift's margin (N): front lateral capacity at the loads of a minus m·|ay|·b/l."""
    corner_loads(F, k, el[e, E_V], a, True, el, e, fz)
    return _lat_front(F, I, k, TB, fz) - need


@cython.cfunc
@cython.exceptval(check=False)
@cython.nogil
def _lift_combined(F: CMat, I: CIMat, k: cython.Py_ssize_t, TB: CMat, el: Mat, nodes: CIVec, ay_abs: CVec, out: Vec,
                   fz: Vec, S: Mat) -> cython.void:
    """CombinedLongitudinal.a_lift of a rear-driven car at ay ≠ 0 for the elements ``nodes`` (|ay| in ay_abs
    (E,), m/s²): the straight front lift, or where the unloading front axle can no longer carry its lateral share
    μy·Fz_front(a) = m·|ay|·b/l (the shared Illinois (illinois_*) over all elements together: xtol
    1e-12, ftol 1e-9·m, 60 iterations), into out (len(nodes),) (m/s²); S (4 + NIL, len(nodes)): scratch."""
    E = nodes.shape[0]
    lift = S[0]
    m_hi = S[1]
    need = S[2]
    ok_hi = S[3]  # 1.0 / 0.0
    B: Mat = S[4:4 + NIL, :]
    allok: cython.bint = True
    m = F[k, F_M]
    q: cython.Py_ssize_t
    e: cython.Py_ssize_t
    x: cython.double
    hi: cython.double
    for q in range(E):
        e = nodes[q]
        lift[q] = lift_accel(F, k, el[e, E_V], False)
        need[q] = (m * ay_abs[e]) * F[k, F_SHARE]
        hi = lift[q] if isfinite(lift[q]) else CAP_DEFAULT
        B[IL_HI, q] = hi
        m_hi[q] = _margin_lift(F, I, k, TB, el, e, hi, need[q], fz)
        ok_hi[q] = m_hi[q] >= 0.0
        allok = allok and ok_hi[q] != 0.0
    if allok:
        for q in range(E):
            out[q] = lift[q]
        return
    for q in range(E):
        f_lo = nmax(_margin_lift(F, I, k, TB, el, nodes[q], 0.0, need[q], fz), 0.0)
        if ok_hi[q] != 0.0:
            illinois_start(B, q, 0.0, 0.0 + 1.0, f_lo, -1.0)
        else:
            illinois_start(B, q, 0.0, B[IL_HI, q], f_lo, m_hi[q])
    ftol = 1e-9 * m
    for _ in range(60):
        done: cython.bint = True
        for q in range(E):
            if B[IL_FOUND, q] != 0.0:  # its root is kept, and it is done
                continue
            x = illinois_next(B, q)
            if not illinois_record(B, q, x, _margin_lift(F, I, k, TB, el, nodes[q], x, need[q], fz), 1e-12, ftol):
                done = False
        if done:
            break
    for q in range(E):
        rt = illinois_result(B, q)
        out[q] = lift[q] if ok_hi[q] != 0.0 else nmin(rt, lift[q])


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _context_elem(F: CMat, I: CIMat, k: cython.Py_ssize_t, R: CVec, v: cython.double, gear: cython.longlong,
                  sh: cython.bint, el: Mat, e: cython.Py_ssize_t, lift: cython.double,
                  has_lift: cython.bint) -> cython.void:
    """Row e of the per-element context el (·, NE) of car k at speed v (m/s), 0-based gear and drive cut sh: v,
    ratio N, motor mass motors·I·N²/r², drive cut, drag (k·v)·v, r0 and the straight front lift (``lift`` if
    ``has_lift``: :func:`lift_accel` at v computed before; a_t and κ_ref are set later)."""
    n = R[I[k, I_ROFF] + gear]
    el[e, E_V] = v
    el[e, E_N] = n
    el[e, E_MMG] = (((F[k, F_MOTORS] * F[k, F_INERTIA]) * n) * n) / F[k, F_RADIUS2]
    el[e, E_SH] = 1.0 if sh else 0.0
    el[e, E_DRAG] = (F[k, F_KDRAG] * v) * v
    el[e, E_R0] = _r0(F, k, v)
    el[e, E_LIFT] = lift if has_lift else lift_accel(F, k, v, False)


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
@cython.nogil
def _drive_point(F: CMat, I: CIMat, k: cython.Py_ssize_t, cx: CVec, cy: CVec, TB: CMat, comb: cython.bint, el: Mat,
                 e: cython.Py_ssize_t, kiter: cython.Py_ssize_t, ktol: cython.double, kscan: cython.Py_ssize_t,
                 xtol: cython.double, rtol: cython.double, fb_iter: cython.Py_ssize_t, P: Mat, oi: cython.Py_ssize_t,
                 W: Mat, fz: Vec, B: Mat, pts: Vec) -> tuple[cython.double, cython.bint]:
    """The drive point of element e (its context in row e of el: E_AT, E_ASHIFT set): the slip fixed point
    κ = Φ(κ) and the pass at it into row oi of P (·, NO); returns (κ, converged).  W (3, NO), pts (kscan + 4,),
    fz (4,), B (NIL, 1): scratch.

    κ_0 = 0; a pass at κ gives f = Φ(κ) and d = |f − κ|; it stops at d < ``ktol`` (κ := f, the row of that pass).
    Else, after a plain step (κ = Φ(x), x the previous iterate) the next iterate is Aitken's (Steffensen's)
    x_A = f − (f − κ)² / ((f − κ) − (κ − x)), taken when the denominator is ≠ 0 and 0 ≤ x_A ≤ κ_ref (else f, a
    plain step); after an accepted x_A the next step is plain.  An element whose residual after an Aitken step
    is not below half the residual before it (not contracting), or that is still unconverged at its ``kiter``-th
    pass, goes to the bracketed fallback (:func:`_slip_solve`); a NaN residual stops it with its pass."""
    kap = 0.0
    xprev = 0.0
    dprev = INF
    k0 = 0.0
    plain: cython.bint = False  # kap = Φ(xprev) (a plain step): the next pass may extrapolate
    aitk: cython.bint = False   # kap came from an accepted Aitken step
    fb: cython.bint = False
    it: cython.Py_ssize_t
    for it in range(kiter):
        _lon_pass(kap, F, I, k, cx, cy, TB, comb, el, e, it == 0, it > 0, P, oi, fz, B)
        f = P[oi, O_KNEW]
        if it == 0:
            k0 = f  # Φ(0): the fallback's first value
        d = abs(f - kap)
        if d < ktol:
            kap = f
            break
        if d == d:
            if it == kiter - 1 or (aitk and d > 0.5 * dprev):
                fb = True
                break
            nxt = f
            aitk = False
            if plain:
                den = (f - kap) - (kap - xprev)
                if den != 0.0:
                    xa = f - ((f - kap) * (f - kap)) / den
                    if xa >= 0.0 and xa <= el[e, E_KREF]:
                        nxt = xa
                        aitk = True
            plain = not aitk
            xprev = kap
            dprev = d
            kap = nxt
        else:  # NaN: stops with this pass's row (not handed to the fallback)
            kap = f
            break
    if fb:
        return _slip_solve(F, I, k, cx, cy, TB, comb, el, e, kscan, xtol, rtol, fb_iter, P, oi, W, fz, B, pts,
                           kiter > 0, k0)
    return kap, True


def lon_state(F: CMat, I: CIMat, R: CVec, cx: CVec, cy: CVec, TB: CMat, v: CVec, gear: CIVec, sh: CBVec, a_t_in: CVec,
              has_at: cython.bint, comb: cython.bint, ay_abs: CVec, need: CMat, fzay: CMat, rep: cython.Py_ssize_t,
              kiter: cython.Py_ssize_t, ktol: cython.double, kscan: cython.Py_ssize_t, xtol: cython.double,
              rtol: cython.double, fb_iter: cython.Py_ssize_t, P: Mat, kappa: Vec, conv: BVec):
    """:meth:`Longitudinal.state` of one car (F (1, NFP), I (1, NIP), R (G,), cx/cy/TB: see the module docstring)
    at elements (v (E,) m/s, gear (E,) int64 0-based, drive cut ``sh`` (E,) bool): the pass channels at the
    solution into P (E, NO), the slip into ``kappa`` (E,), the converged flags into ``conv`` (E,) bool; returns
    the front-lift acceleration (E,) (m/s²).

    ``comb``: the combined model with lateral acceleration |ay| (``ay_abs`` (E,), m/s²), lateral force per axle
    ``need`` (E, 2) (N) and lateral load transfer ``fzay`` (E, 4) (N) (the call has some ay ≠ 0); ``has_at``:
    ``a_t_in`` (E,) (m/s²) is the tire-only acceleration already known, else the tire-only roots
    (:func:`_mixed_root` with no motor term, each element on its own).  ``rep`` > 1: the elements are ``rep``
    gears of each (v, ay) node (element e of node e // rep): the gear-independent front lift and tire-only roots
    are solved on the nodes.  Each element's drive point: :func:`_drive_point`."""
    E = v.shape[0]
    k: cython.Py_ssize_t = 0
    el: Mat = np.zeros((E, NE))
    fz: Vec = np.empty(4)
    B: Mat = np.empty((NIL, 1))
    nn = E // rep
    nodes: IVec = np.arange(nn, dtype=np.int64) * rep
    tmp: Vec = np.empty(nn)
    S: Mat = np.empty((4 + NIL, nn))
    W: Mat = np.empty((3, NO))
    pts: Vec = np.empty(kscan + 4)
    lift_out = np.empty(E)
    lift: Vec = lift_out
    e: cython.Py_ssize_t
    i: cython.Py_ssize_t
    c: cython.Py_ssize_t
    q: cython.Py_ssize_t
    with cython.nogil:
        for e in range(E):
            _context_elem(F, I, k, R, v[e], gear[e], sh[e], el, e, 0.0, False)
        if comb:
            for e in range(E):
                el[e, E_NEED0] = need[e, 0]
                el[e, E_NEED1] = need[e, 1]
                for i in range(4):
                    el[e, E_FZAY + i] = fzay[e, i]
        if comb and I[k, I_DRIVE] == 0:
            _lift_combined(F, I, k, TB, el, nodes, ay_abs, tmp, fz, S)
            for e in range(E):
                el[e, E_LIFT] = tmp[e // rep]
        if has_at:
            for e in range(E):
                el[e, E_AT] = a_t_in[e]
        else:
            for q in range(nn):
                e = nodes[q]
                a_t = INF
                for c in range(I[k, I_NTC]):
                    a_t = nmin(a_t, _mixed_root(F, I, k, TB, comb, el, e, c, 0.0, F[k, F_TC + c * TC_N + 7],
                                                cython.cast(cython.Py_ssize_t, F[k, F_NITER]), F[k, F_NTOL], fz, B))
                tmp[q] = a_t
            for e in range(E):
                el[e, E_AT] = tmp[e // rep]
        for e in range(E):
            kappa[e], conv[e] = _drive_point(F, I, k, cx, cy, TB, comb, el, e, kiter, ktol, kscan, xtol, rtol,
                                             fb_iter, P, e, W, fz, B, pts)
            lift[e] = el[e, E_LIFT]
    return lift_out


def lon_traction(F: CMat, I: CIMat, TB: CMat, v: CVec, out: Vec):
    """:meth:`Longitudinal.traction_accel`: the tire-only acceleration (m/s²) of one car on the straight at
    speeds v (E,) (m/s) into out (E,): the least root of its tire-only combinations (:func:`_mixed_root`, capped at
    the front lift)."""
    el: Mat = np.zeros((1, NE))
    fz: Vec = np.empty(4)
    B: Mat = np.empty((NIL, 1))
    e: cython.Py_ssize_t
    c: cython.Py_ssize_t
    k: cython.Py_ssize_t = 0
    with cython.nogil:
        for e in range(v.shape[0]):
            el[0, E_V] = v[e]
            el[0, E_DRAG] = (F[k, F_KDRAG] * v[e]) * v[e]
            el[0, E_LIFT] = lift_accel(F, k, v[e], False)
            a_t = INF
            for c in range(I[k, I_NTC]):
                a_t = nmin(a_t, _mixed_root(F, I, k, TB, False, el, 0, c, 0.0, F[k, F_TC + c * TC_N + 7],
                                            cython.cast(cython.Py_ssize_t, F[k, F_NITER]), F[k, F_NTOL], fz, B))
            out[e] = a_t


def lon_slip_residual(F: CMat, I: CIMat, R: CVec, cx: CVec, cy: CVec, TB: CMat, v: CVec, gear: CIVec, kappa: CVec,
                      out: Vec):
    """Φ(κ) − κ of the straight-line slip fixed point of one car at elements (v (E,) m/s, gear (E,) int64, slip
    kappa (E,)) into out (E,): the tire-only roots, the first pass at κ = 0 (the reference slip) and the pass at
    κ, as :func:`_drive_point` evaluates them."""
    el: Mat = np.zeros((1, NE))
    Pe: Mat = np.empty((1, NO))
    fz: Vec = np.empty(4)
    B: Mat = np.empty((NIL, 1))
    e: cython.Py_ssize_t
    c: cython.Py_ssize_t
    k: cython.Py_ssize_t = 0
    with cython.nogil:
        for e in range(v.shape[0]):
            _context_elem(F, I, k, R, v[e], gear[e], False, el, 0, 0.0, False)
            a_t = INF
            for c in range(I[k, I_NTC]):
                a_t = nmin(a_t, _mixed_root(F, I, k, TB, False, el, 0, c, 0.0, F[k, F_TC + c * TC_N + 7],
                                            cython.cast(cython.Py_ssize_t, F[k, F_NITER]), F[k, F_NTOL], fz, B))
            el[0, E_AT] = a_t
            _lon_pass(0.0, F, I, k, cx, cy, TB, False, el, 0, True, False, Pe, 0, fz, B)
            _lon_pass(kappa[e], F, I, k, cx, cy, TB, False, el, 0, False, False, Pe, 0, fz, B)
            out[e] = Pe[0, O_KNEW] - kappa[e]


# ==============================================================================================================
# DriveBatch: the cars of a batch stacked (one row of F, I per variant)
# ==============================================================================================================
def batch_state(F: CMat, I: CIMat, R: CVec, cx: CVec, cy: CVec, TB: CMat, ev: CIVec, v: CVec, gear: CIVec, sh: CBVec,
                a_t: CVec, lift_in: CVec, has_lift: cython.bint, kiter: cython.Py_ssize_t, ktol: cython.double,
                kscan: cython.Py_ssize_t, xtol: cython.double, rtol: cython.double, fb_iter: cython.Py_ssize_t,
                cols: CIVec, out: Mat, kappa: Vec, conv: BVec, lift: Vec):
    """:meth:`DriveBatch.state`: the drive point (:func:`_drive_point`, as :func:`lon_state`'s) of the elements E
    of a batch (variant ev (E,) int64, speed v (E,) m/s, 0-based gear (E,) int64, drive cut sh (E,) bool, tire-only
    acceleration a_t (E,) m/s², and when ``has_lift`` the front lift lift_in (E,) m/s² as :func:`batch_lift` gives
    it): the pass columns ``cols`` (C,) int64 (O_*) at the solution into out (E, C), the slip into kappa (E,), the
    converged flags into conv (E,) bool, the front lift into lift (E,) (m/s²)."""
    el: Mat = np.zeros((1, NE))
    Pe: Mat = np.empty((1, NO))
    W: Mat = np.empty((3, NO))
    fz: Vec = np.empty(4)
    B: Mat = np.empty((NIL, 1))
    pts: Vec = np.empty(kscan + 4)
    e: cython.Py_ssize_t
    j: cython.Py_ssize_t
    k: cython.Py_ssize_t
    with cython.nogil:
        for e in range(v.shape[0]):
            k = ev[e]
            _context_elem(F, I, k, R, v[e], gear[e], sh[e] != 0, el, 0, lift_in[e] if has_lift else 0.0, has_lift)
            el[0, E_AT] = a_t[e]
            kappa[e], conv[e] = _drive_point(F, I, k, cx, cy, TB, False, el, 0, kiter, ktol, kscan, xtol, rtol,
                                             fb_iter, Pe, 0, W, fz, B, pts)
            for j in range(cols.shape[0]):
                out[e, j] = Pe[0, cols[j]]
            lift[e] = el[0, E_LIFT]


def batch_traction(F: CMat, I: CIMat, TB: CMat, V: CMat, LIFT: CMat, has_lift: cython.bint, out: Mat):
    """DriveBatch.traction_accel at speeds V (n, K) (m/s) into out (n, K) (m/s²): :func:`lon_traction` of each
    variant (the front-lift cap LIFT (n, K), or computed when not ``has_lift``)."""
    n = V.shape[0]
    K = V.shape[1]
    el: Mat = np.zeros((1, NE))
    fz: Vec = np.empty(4)
    B: Mat = np.empty((NIL, 1))
    k: cython.Py_ssize_t
    j: cython.Py_ssize_t
    c: cython.Py_ssize_t
    with cython.nogil:
        for k in range(n):
            for j in range(K):
                v = V[k, j]
                el[0, E_V] = v
                el[0, E_DRAG] = (F[k, F_KDRAG] * v) * v
                el[0, E_LIFT] = LIFT[k, j] if has_lift else lift_accel(F, k, v, False)
                a_t = INF
                for c in range(I[k, I_NTC]):
                    a_t = nmin(a_t, _mixed_root(F, I, k, TB, False, el, 0, c, 0.0, F[k, F_TC + c * TC_N + 7],
                                                cython.cast(cython.Py_ssize_t, F[k, F_NITER]), F[k, F_NTOL], fz, B))
                out[k, j] = a_t


def batch_lift(F: CMat, V: CMat, rear: cython.bint, out: Mat):
    """DriveBatch.a_lift at speeds V (n, K) (m/s) into out (n, K) (m/s²): the acceleration at which the first
    front wheel unloads; ``rear``: the deceleration at which the first rear wheel unloads (BrakeModel.d_lift)
    (:func:`lift_accel`)."""
    n = V.shape[0]
    K = V.shape[1]
    k: cython.Py_ssize_t
    j: cython.Py_ssize_t
    with cython.nogil:
        for k in range(n):
            for j in range(K):
                out[k, j] = lift_accel(F, k, V[k, j], rear)


def batch_max_drive_force(F: CMat, I: CIMat, cx: CVec, cy: CVec, ratios: CMat, n_gears: CIVec, V: CMat, out: Mat):
    """DriveBatch.max_drive_force at speeds V (n, K) (m/s) into out (n, K) (N): of each variant (gear ratios
    ``ratios`` (n, G), ``n_gears`` (n,) int64), κ = 0, the largest over its gears of min(F_T, F_P)
    (:func:`_unit_force`)."""
    n = V.shape[0]
    K = V.shape[1]
    k: cython.Py_ssize_t
    j: cython.Py_ssize_t
    g: cython.Py_ssize_t
    f_p: cython.double
    with cython.nogil:
        for k in range(n):
            for j in range(K):
                v = V[k, j]
                best = 0.0
                for g in range(n_gears[k]):
                    f_t, f_p, rpm = _unit_force(F, I, k, cx, cy, v, 1.0, ratios[k, g])
                    f = nmin(f_t, f_p)
                    best = f if g == 0 else nmax(best, f)
                out[k, j] = best


def unit_forces(F: CMat, I: CIMat, cx: CVec, cy: CVec, ratios: CVec, V: CVec, OPK: CVec, FT: Mat, FP: Vec):
    """Powertrain.torque_force and power_force of the drive unit packed in row 0 of (F, I) (:func:`pack_powertrain`)
    at speeds V (m,) (m/s) and driven-wheel slips 1 + κ OPK (m,): into FT (m, G) the torque-curve force of every
    gear of ``ratios`` (G ≥ 1,) and into FP (m,) the power-limit force (N) (:func:`_unit_force`)."""
    m = V.shape[0]
    G = ratios.shape[0]
    j: cython.Py_ssize_t
    g: cython.Py_ssize_t
    f_p: cython.double
    with cython.nogil:
        for j in range(m):
            f_p = INF
            for g in range(G):
                f_t, f_p, rpm = _unit_force(F, I, 0, cx, cy, V[j], OPK[j], ratios[g])
                FT[j, g] = f_t
            FP[j] = f_p


def unit_torques(F: CMat, I: CIMat, cx: CVec, cy: CVec, RPM_IN: CVec, out: Vec):
    """Powertrain.motor_torque of the drive unit packed in row 0 of (F, I) at motor speeds RPM_IN (m,) (rpm) into
    out (m,) (N·m per motor) (:func:`_unit_torque`)."""
    m = RPM_IN.shape[0]
    j: cython.Py_ssize_t
    with cython.nogil:
        for j in range(m):
            out[j] = _unit_torque(F, I, 0, cx, cy, RPM_IN[j])
