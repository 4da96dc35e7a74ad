"""The Magic Formula evaluation is bit-for-bit the formulation it replaced.

``_Reference`` below is a frozen copy of the evaluation code of ``lapsim/tires/mf52.py`` as it was before the
small-call optimisation (array-per-term evaluation, ``np.broadcast_arrays`` of the inputs, ``np.clip`` and the
clip bookkeeping on every call; the thread pool replaced by a serial ``map``, which changes nothing elementwise).
The model must give exactly the same bits for the same inputs (``np.array_equal``, NaN where NaN) for every
shape, layout, side, clipped or unloaded input, both equation forms and coefficient sets that exercise every
skipped-term branch, and ``warnings()`` must report the same clip counts at every point a caller asks for them.

Every test here runs under :func:`lapsim.jit.disabled`: it pins the numpy path (and the solvers' numpy paths in
the replay test).  The compiled kernel is compared with the numpy path in ``tests/test_tires_mf52_jit.py``.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest

from lapsim import jit
from lapsim.tires.mf52 import COEFFICIENT_DEFAULTS, MagicFormula52
from lapsim.tires.tir import read_tir

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = ROOT / "tires" / "fsae_10in_generic.tir"

_EPS = 1e-12


@pytest.fixture(autouse=True)
def _numpy_path():
    """The numpy implementation (not the compiled kernel) is what these tests pin."""
    with jit.disabled():
        yield


# ---- frozen reference (verbatim copy of the previous implementation) ---------------------------------------
def _mf(b, c, d, e, x):
    """Magic Formula ``D sin(C atan(Bx - E(Bx - atan(Bx))))`` (no vertical shift)."""
    bx = b * x
    return d * np.sin(c * np.arctan(bx - e * (bx - np.arctan(bx))))


def _cos_mf(b, c, e, x):
    """Weighting-function form ``cos(C atan(Bx - E(Bx - atan(Bx))))`` (C = 1: ``1/sqrt(1 + y^2)``)."""
    bx = b * x
    y = bx if (np.isscalar(e) and e == 0.0) else bx - e * (bx - np.arctan(bx))
    if np.isscalar(c) and c == 1.0:
        return _cos_atan(y)
    return np.cos(c * np.arctan(y))


@functools.lru_cache(maxsize=8192)
def _poly_plan(coeffs):
    """The coefficients of :func:`_poly` up to the last non-zero one (cached: the search calls the Magic Formula
    hundreds of times with the same coefficients, and this bookkeeping was a fixed cost of every call)."""
    last = max((i for i, c in enumerate(coeffs) if c != 0.0), default=0)
    return coeffs[1:last + 1]


def _poly(x, *coeffs):
    """``c0 + c1 x + c2 x^2 + ...`` skipping zero coefficients (returns the scalar c0 when all others are 0)."""
    out = coeffs[0]
    power = None
    for c in _poly_plan(coeffs):
        power = x if power is None else power * x
        if c != 0.0:
            out = out + c * power
    return out


def _cos_atan(x):
    """cos(atan(x)) = 1/sqrt(1 + x^2) (cheaper than the two transcendental calls)."""
    return 1.0 / np.sqrt(1.0 + x * x)


def _safe_div(num, den):
    den = np.where(np.abs(den) < _EPS, np.where(den < 0, -_EPS, _EPS), den)
    return num / den




class _Reference(MagicFormula52):
    """The previous evaluation path, verbatim (construction, coefficients and peak helpers are inherited)."""

    def __init__(self, coefficients, **scaling_overrides):
        super().__init__(coefficients, **scaling_overrides)
        self._clips = {}

    def _count(self, kind: str, mask) -> None:
        n = int(np.count_nonzero(mask))
        if n:
            self._clips[kind] = self._clips.get(kind, 0) + n

    def warnings(self) -> list[str]:
        msgs = self._load_warnings
        self._load_warnings = []
        p = self.p
        ranges = {"fz_low": f"Fz below FZMIN={p['FZMIN']:g} N (evaluated at FZMIN, forces scaled with Fz)",
                  "fz_high": f"Fz above FZMAX={p['FZMAX']:g} N (evaluated at FZMAX, forces scaled with Fz)",
                  "kappa": f"slip ratio outside KPUMIN..KPUMAX={p['KPUMIN']:g}..{p['KPUMAX']:g} (clipped)",
                  "alpha": f"slip angle outside ALPMIN..ALPMAX={p['ALPMIN']:g}..{p['ALPMAX']:g} rad (clipped)",
                  "gamma": f"inclination outside CAMMIN..CAMMAX={p['CAMMIN']:g}..{p['CAMMAX']:g} rad (clipped)"}
        for kind, n in sorted(self._clips.items()):
            msgs.append(f"{self.source or 'magic formula tire'}: {n} input(s) with {ranges[kind]}")
        self._clips = {}
        return msgs

    def _clip_fz(self, fz, count=True):
        p = self.p
        loaded = fz > 0.0
        lo = max(p["FZMIN"], 1e-6 * p["FNOMIN"])
        fz_c = np.clip(np.where(loaded, fz, p["FNOMIN"]), lo, p["FZMAX"])
        if count:
            self._count("fz_low", loaded & (fz < p["FZMIN"]))
            self._count("fz_high", loaded & (fz > p["FZMAX"]))
        return fz_c, loaded

    def _clip(self, x, lo, hi, kind):
        self._count(kind, (x < lo) | (x > hi))
        return np.clip(x, lo, hi)

    def _gammas(self, gs):
        """gamma_x, gamma_y (mu, K, E), gamma_y for the camber shifts, gamma_z (PAC2002 vs MF 6.1)."""
        p = self.p
        if self.form == "pac2002":
            gy = gs * p["LGAY"]
            return gs * p["LGAX"], gy, gy, gs * p["LGAZ"]
        return gs, gs, gs * p["LKYC"], gs

    def _mu_signed(self, fz_c, gamma_c):
        p = self.p
        fz0 = p["FNOMIN"] * p["LFZO"]
        dfz = (fz_c - fz0) / fz0
        gx, gy, _, _ = self._gammas(np.sin(gamma_c))
        mux = (p["PDX1"] + p["PDX2"] * dfz) * (1.0 - p["PDX3"] * gx * gx) * p["LMUX"]
        muy = (p["PDY1"] + p["PDY2"] * dfz) * (1.0 - p["PDY3"] * gy * gy) * p["LMUY"]
        return mux, muy

    def _lateral_stiffness(self, fz_c, dfz, gy):
        """K_ya (ISO-W, N/rad; negative for a normal tire), eq. (4.E25)/(PAC2002 36)."""
        p = self.p
        fz0 = p["FNOMIN"] * p["LFZO"]
        den = _poly(gy * gy, p["PKY2"] * fz0, p["PKY5"] * fz0)
        return ((p["PKY1"] * fz0 * p["LKY"]) * np.sin(p["PKY4"] * np.arctan(fz_c / den))
                * _poly(np.abs(gy), 1.0, -p["PKY3"]))

    def _longitudinal_stiffness(self, fz_c, dfz):
        p = self.p
        kx = fz_c * _poly(dfz, p["PKX1"] * p["LKX"], p["PKX2"] * p["LKX"])
        return kx * np.exp(p["PKX3"] * dfz) if p["PKX3"] != 0.0 else kx

    # -- the Magic Formula in ISO-W, measured side ---------------------------------------------------
    def _evaluate(self, fz, kappa, alpha_w, gamma, combined=True):
        """Fx, Fy, Mz (ISO-W, measured side) at already clipped inputs (fz > 0).

        Scalar factors are folded first and terms whose coefficients are zero are skipped (``_poly``), so a
        typical file costs far fewer array operations than the full formula; the equations are unchanged."""
        p = self.p
        fz0 = p["FNOMIN"] * p["LFZO"]
        r0 = p["UNLOADED_RADIUS"]
        dfz = (fz - fz0) * (1.0 / fz0)
        a = np.tan(alpha_w)          # alpha*  (4.E3)
        gs = np.sin(gamma)           # gamma*  (4.E4)
        gx, gy, gyv, gz = self._gammas(gs)
        mf61 = self.form == "mf61"
        cos_a = 1.0 / np.sqrt(1.0 + a * a)   # cos(alpha) for |alpha| < pi/2

        # ---- longitudinal force, pure slip (4.E9-4.E18)
        shx = _poly(dfz, p["PHX1"] * p["LHX"], p["PHX2"] * p["LHX"])
        svx = fz * _poly(dfz, p["PVX1"] * p["LVX"] * p["LMUX"], p["PVX2"] * p["LVX"] * p["LMUX"])
        kx = kappa + shx
        cx = p["PCX1"] * p["LCX"]
        mux = _poly(dfz, p["PDX1"] * p["LMUX"], p["PDX2"] * p["LMUX"]) * _poly(gx * gx, 1.0, -p["PDX3"])
        dx = mux * fz
        ex = _poly(dfz, p["PEX1"] * p["LEX"], p["PEX2"] * p["LEX"], p["PEX3"] * p["LEX"])
        if p["PEX4"] != 0.0:
            ex = ex * (1.0 - p["PEX4"] * np.sign(kx))
        ex = np.minimum(ex, 1.0)
        kxk = self._longitudinal_stiffness(fz, dfz)
        bx = _safe_div(kxk, cx * dx)
        fx0 = _mf(bx, cx, dx, ex, kx) + svx

        # ---- lateral force, pure slip (4.E19-4.E30)
        cy = p["PCY1"] * p["LCY"]
        muy = _poly(dfz, p["PDY1"] * p["LMUY"], p["PDY2"] * p["LMUY"]) * _poly(gy * gy, 1.0, -p["PDY3"])
        dy = muy * fz
        kya = self._lateral_stiffness(fz, dfz, gy)
        svyg = fz * _poly(dfz, p["PVY3"] * p["LMUY"], p["PVY4"] * p["LMUY"]) * gyv
        svy = fz * _poly(dfz, p["PVY1"] * p["LVY"] * p["LMUY"], p["PVY2"] * p["LVY"] * p["LMUY"]) + svyg
        if mf61:
            kyg0 = fz * _poly(dfz, p["PKY6"] * p["LKYC"], p["PKY7"] * p["LKYC"])
            shy = _poly(dfz, p["PHY1"] * p["LHY"], p["PHY2"] * p["LHY"]) + _safe_div(kyg0 * gs - svyg, kya)
        else:
            shy = _poly(dfz, p["PHY1"] * p["LHY"], p["PHY2"] * p["LHY"]) + p["PHY3"] * gy
        ay = a + shy
        ey_cam = _poly(gy, 1.0, 0.0, p["PEY5"])
        if p["PEY3"] != 0.0 or p["PEY4"] != 0.0:
            ey_cam = ey_cam - _poly(gy, p["PEY3"], p["PEY4"]) * np.sign(ay)
        ey = np.minimum(_poly(dfz, p["PEY1"] * p["LEY"], p["PEY2"] * p["LEY"]) * ey_cam, 1.0)
        by = _safe_div(kya, cy * dy)
        fy0 = _mf(by, cy, dy, ey, ay) + svy

        # ---- aligning moment, pure slip (4.E31-4.E49)
        sht = _poly(dfz, p["QHZ1"], p["QHZ2"]) + _poly(dfz, p["QHZ3"], p["QHZ4"]) * gz
        at = a + sht
        agz = np.abs(gz)
        bt = (_poly(dfz, p["QBZ1"], p["QBZ2"], p["QBZ3"]) * (p["LKY"] / p["LMUY"])
              * (1.0 + p["QBZ4"] * gz + p["QBZ5"] * agz + p["QBZ6"] * gz * gz))
        ct = p["QCZ1"]
        dt = (fz * (r0 / fz0 * p["LTR"]) * _poly(dfz, p["QDZ1"], p["QDZ2"])
              * (1.0 + p["QDZ3"] * (agz if mf61 else gz) + p["QDZ4"] * gz * gz))
        et = _poly(dfz, p["QEZ1"], p["QEZ2"], p["QEZ3"])
        if p["QEZ4"] != 0.0 or p["QEZ5"] != 0.0:
            et = et * (1.0 + _poly(gz, p["QEZ4"], p["QEZ5"]) * (2.0 / np.pi) * np.arctan(bt * ct * at))
        et = np.minimum(et, 1.0)
        shf = shy + _safe_div(svy, kya)
        ar = a + shf
        br = p["QBZ9"] * p["LKY"] / p["LMUY"] + p["QBZ10"] * cy * by
        gzr = gz * p["LKZC"] if mf61 else gz
        dr = fz * (r0 * p["LMUY"]) * (_poly(dfz, p["QDZ6"] * p["LRES"], p["QDZ7"] * p["LRES"])
                                      + _poly(dfz, p["QDZ8"], p["QDZ9"]) * gzr
                                      + _poly(dfz, p["QDZ10"], p["QDZ11"]) * gzr * np.abs(gzr))
        if not combined:
            t0 = dt * _cos_mf(bt, ct, et, at) * cos_a
            mzr0 = dr * _cos_atan(br * ar) * cos_a
            return fx0, fy0, -t0 * fy0 + mzr0

        # ---- longitudinal force, combined slip (4.E50-4.E57)
        shxa = p["RHX1"]
        bxa = _poly(gs * gs, p["RBX1"] * p["LXAL"], p["RBX3"] * p["LXAL"]) * _cos_atan(p["RBX2"] * kappa)
        exa = min(p["REX1"], 1.0) if p["REX2"] == 0.0 else np.minimum(p["REX1"] + p["REX2"] * dfz, 1.0)
        gxa = _cos_mf(bxa, p["RCX1"], exa, a + shxa)
        if shxa != 0.0:
            gxa = gxa / _cos_mf(bxa, p["RCX1"], exa, shxa)
        fx = np.maximum(gxa, 0.0) * fx0

        # ---- lateral force, combined slip (4.E58-4.E67)
        shyk = _poly(dfz, p["RHY1"], p["RHY2"])
        byk = _poly(gs * gs, p["RBY1"] * p["LYKA"], p["RBY4"] * p["LYKA"]) * _cos_atan(p["RBY2"] * (a - p["RBY3"]))
        eyk = min(p["REY1"], 1.0) if p["REY2"] == 0.0 else np.minimum(p["REY1"] + p["REY2"] * dfz, 1.0)
        gyk = _cos_mf(byk, p["RCY1"], eyk, kappa + shyk)
        if p["RHY1"] != 0.0 or p["RHY2"] != 0.0:
            gyk = gyk / _cos_mf(byk, p["RCY1"], eyk, shyk)
        if p["RVY1"] != 0.0 or p["RVY2"] != 0.0 or p["RVY3"] != 0.0:
            dvyk = (muy * fz) * (_poly(dfz, p["RVY1"], p["RVY2"]) + p["RVY3"] * gs) * _cos_atan(p["RVY4"] * a)
            svyk = dvyk * np.sin(p["RVY5"] * np.arctan(p["RVY6"] * kappa)) * p["LVYKA"]
        else:
            svyk = 0.0
        fy = np.maximum(gyk, 0.0) * fy0 + svyk

        # ---- aligning moment, combined slip (4.E71-4.E78)
        ratio2 = _safe_div(kxk, kya) ** 2 * (kappa * kappa)
        ateq = np.sqrt(at * at + ratio2) * np.sign(at)
        areq = np.sqrt(ar * ar + ratio2) * np.sign(ar)
        t = dt * _cos_mf(bt, ct, et, ateq) * cos_a
        mzr = dr * _cos_atan(br * areq) * cos_a
        s = r0 * p["LS"] * (_poly(fy, p["SSZ1"], p["SSZ2"] / fz0) + _poly(dfz, p["SSZ3"], p["SSZ4"]) * gs)
        mz = mzr - t * (fy - svyk) + s * fx
        return fx, fy, mz

    def _evaluate_parallel(self, fz, kappa, alpha_w, gamma, combined):
        """:meth:`_evaluate` on large inputs split into contiguous chunks evaluated by a thread pool (numpy
        releases the GIL inside its ufuncs); small inputs are evaluated directly."""
        n = fz.size
        workers = min(4, n // (1 << 17))
        if workers < 2:
            return self._evaluate(fz, kappa, alpha_w, gamma, combined=combined)
        shape = fz.shape
        flat = [np.ascontiguousarray(x).reshape(-1) for x in (fz, kappa, alpha_w, gamma)]
        bounds = np.linspace(0, n, workers + 1).astype(int)
        pieces = [[x[lo:hi] for x in flat] for lo, hi in zip(bounds[:-1], bounds[1:])]
        results = list(map(lambda args: self._evaluate(*args, combined=combined), pieces))
        return tuple(np.concatenate([np.broadcast_to(r[i], piece[0].shape) for r, piece in zip(results, pieces)])
                     .reshape(shape) for i in range(3))

    # -- public: ISO-W -----------------------------------------------------------------------------
    def forces_iso_w(self, fz, kappa, alpha_w, gamma=0.0, side=1, combined=True):
        """Fx, Fy, Mz in the .tir file's ISO-W axes (alpha_w = ISO-W slip angle), mirrored for ``side``
        (+1 left wheel, -1 right wheel) when it differs from TYRESIDE.  ``combined=False`` gives the pure-slip
        Fx0(kappa), Fy0(alpha), Mz0(alpha)."""
        fz, kappa, alpha_w, gamma, side = np.broadcast_arrays(
            np.asarray(fz, dtype=float), np.asarray(kappa, dtype=float), np.asarray(alpha_w, dtype=float),
            np.asarray(gamma, dtype=float), np.asarray(side, dtype=float))
        p = self.p
        m = np.where(side >= 0, 1.0, -1.0) * self._measured  # -1: mirror
        if self.tyreside == "SYMMETRIC":
            m = np.ones_like(m)
        fz_c, loaded = self._clip_fz(fz)
        k_c = self._clip(kappa, p["KPUMIN"], p["KPUMAX"], "kappa")
        a_c = self._clip(m * alpha_w, p["ALPMIN"], p["ALPMAX"], "alpha")
        g_c = self._clip(m * gamma, p["CAMMIN"], p["CAMMAX"], "gamma")
        fx, fy, mz = self._evaluate_parallel(fz_c, k_c, a_c, g_c, combined)
        scale = np.where(loaded, fz / fz_c, 0.0)
        return fx * scale, m * fy * scale, m * mz * scale

    # -- public: lapsim convention -----------------------------------------------------------------
    def forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        return self.forces_iso_w(fz, kappa, -np.asarray(alpha, dtype=float), gamma, side)

    def pure_forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        """Pure-slip Fx0(kappa), Fy0(alpha), Mz0(alpha) in the lapsim convention."""
        return self.forces_iso_w(fz, kappa, -np.asarray(alpha, dtype=float), gamma, side, combined=False)



# ---- tires ----------------------------------------------------------------------------------------------------
#: every coefficient a skipped-term branch looks at, set non-zero (and the shape factors of the weighting
#: functions away from 1), so the general paths run
_ALL_TERMS = dict(
    PHX1=0.002, PHX2=-0.001, PVX1=0.01, PVX2=-0.005, PKX2=-0.3, PEX3=0.05, PKY5=0.4, QHZ2=0.001, QHZ4=0.02,
    QBZ3=0.3, QBZ4=0.5, QBZ5=-0.4, QBZ6=0.2, QDZ3=0.3, QDZ4=-2.0, QEZ2=0.1, QEZ3=-0.05, QEZ5=0.3, QDZ7=0.001,
    QDZ9=0.02, QDZ10=0.1, QDZ11=-0.05, QBZ10=0.3, REX1=0.2, REX2=-0.1, RHX1=0.01, RBX3=5.0, RHY1=0.01,
    RHY2=-0.005, RBY3=0.02, RBY4=3.0, REY1=0.1, REY2=0.05, RVY2=0.005, RVY3=0.1, SSZ1=0.01, SSZ2=-0.02,
    SSZ3=0.1, SSZ4=-0.05, RCX1=1.1, RCY1=0.9, PEY4=0.1, PEY5=-0.5, PKY6=-0.7, PKY7=0.1, LGAX=0.9, LGAY=1.1,
    LGAZ=0.8, LKY=1.1, LMUY=0.95, LMUX=1.05, LKYC=0.9, LKZC=1.2, LXAL=0.9, LYKA=1.1, LVYKA=0.8, LS=1.2,
    LTR=0.9, LRES=1.1, LHX=0.7, LVX=1.3, LHY=0.9, LVY=1.2, LCX=1.02, LCY=0.98, LEX=0.9, LEY=1.1, LKX=1.1,
    LFZO=1.05)

#: the opposite: the optional terms of the bundled file switched off
_FEW_TERMS = dict(PEX4=0.0, PKX3=0.0, PEY3=0.0, PHY3=0.0, QEZ4=0.0, QHZ3=0.0, RVY1=0.0, PVY3=0.0, PVY4=0.0,
                  PDX3=0.0, PDY3=0.0, PKY3=0.0, QDZ8=0.0, QHZ1=0.0, PHY1=0.0, PHY2=0.0, PVY1=0.0, PVY2=0.0,
                  PDX2=0.0, PDY2=0.0, PEX2=0.0, PEY2=0.0, QBZ2=0.0, QDZ2=0.0, QDZ6=0.0, RBX2=0.0, RBY2=0.0)


def _random_coefficients(seed):
    """The bundled file with every coefficient scaled by a random factor and a random subset zeroed or set."""
    rng = np.random.default_rng(seed)
    coeffs = read_tir(BUNDLED)
    for key in COEFFICIENT_DEFAULTS:
        if key.startswith("L"):
            coeffs[key] = float(rng.choice([1.0, rng.uniform(0.8, 1.2)]))
            continue
        value = float(coeffs.get(key, COEFFICIENT_DEFAULTS[key]))
        u = rng.uniform()
        if u < 0.2:
            value = 0.0
        elif u < 0.35 and value == 0.0:
            value = float(rng.uniform(-0.05, 0.05))
        else:
            value *= float(rng.uniform(0.7, 1.3))
        coeffs[key] = value
    coeffs["FITTYP"] = int(rng.choice([6, 61]))
    for key in ("PCX1", "PDX1", "PKX1", "PCY1", "PDY1", "PKY1", "PKY2"):   # the required core stays non-zero
        coeffs[key] = float(read_tir(BUNDLED)[key]) * float(rng.uniform(0.8, 1.2))
    return coeffs


def _tires():
    base = read_tir(BUNDLED)
    minimal = {k: base[k] for k in ("FNOMIN", "UNLOADED_RADIUS", "PCX1", "PDX1", "PKX1", "PCY1", "PDY1", "PKY1",
                                    "PKY2")}
    specs = {
        "bundled": (base, {}),
        "bundled_scaled": (base, {"LMUX": 0.9, "LMUY": 0.85}),
        "right_measured": (dict(base, TYRESIDE="RIGHT"), {}),
        "symmetric": (dict(base, TYRESIDE="SYMMETRIC"), {}),
        "all_terms": (dict(base, **_ALL_TERMS), {}),
        "all_terms_mf61": (dict(base, **_ALL_TERMS, FITTYP=61), {}),
        "all_terms_right_mf61": (dict(base, **_ALL_TERMS, FITTYP=62, TYRESIDE="RIGHT"), {}),
        "few_terms": (dict(base, **_FEW_TERMS), {}),
        "few_terms_mf61": (dict(base, **_FEW_TERMS, FITTYP=61), {}),
        "minimal_defaults": (minimal, {}),
        **{f"random_{s}": (_random_coefficients(s), {}) for s in range(6)},
    }
    return {name: (MagicFormula52(dict(c), **o), _Reference(dict(c), **o)) for name, (c, o) in specs.items()}


TIRES = _tires()


# ---- inputs ---------------------------------------------------------------------------------------------------
def _values(rng, shape, lo, hi, specials):
    x = rng.uniform(lo, hi, shape)
    if x.size:
        flat = x.reshape(-1)
        pick = rng.uniform(size=flat.size) < 0.15
        flat[pick] = rng.choice(specials, int(pick.sum()))
    return x


def _inputs(rng, shape, clipped=True):
    """fz, kappa, alpha, gamma of ``shape``: in range, or (``clipped``) with loads <= 0, below FZMIN, above
    FZMAX and slips/inclinations outside the ranges, plus exact (signed) zeros."""
    if clipped:
        fz = _values(rng, shape, -300.0, 3500.0, [0.0, -0.0, -50.0, 50.0, 100.0, 2500.0, 4000.0, 1e-9])
        kappa = _values(rng, shape, -1.6, 1.6, [0.0, -0.0, 1.0, -1.0, 3.0])
        alpha = _values(rng, shape, -0.7, 0.7, [0.0, -0.0, 0.35, -0.35, 1.2])
        gamma = _values(rng, shape, -0.2, 0.2, [0.0, -0.0, 0.1047, -0.1047, 0.5])
    else:
        fz = _values(rng, shape, 150.0, 2400.0, [1000.0, 100.0, 2500.0])
        kappa = _values(rng, shape, -0.3, 0.3, [0.0, -0.0])
        alpha = _values(rng, shape, -0.3, 0.3, [0.0, -0.0])
        gamma = _values(rng, shape, -0.08, 0.08, [0.0, -0.0])
    return fz, kappa, alpha, gamma


def _sides(rng, shape):
    side = rng.choice([1.0, -1.0], shape)
    if side.size > 3:
        side.reshape(-1)[:3] = [0.0, -0.0, np.nan]      # 0 and -0 are left (side >= 0), NaN right
    return side


def _layouts(rng, clipped):
    """(fz, kappa, alpha, gamma, side) tuples of the shapes and memory layouts callers pass."""
    out = []
    for n in (1, 2, 4, 7, 40, 400, 3000):
        out.append((*_inputs(rng, (n,), clipped), _sides(rng, (n,))))
        out.append((*_inputs(rng, (n,), clipped), 1))
        out.append((*_inputs(rng, (n,), clipped), -1))
    for rows in (1, 5, 50):                                          # (rows, 4) with the car's sides
        out.append((*_inputs(rng, (rows, 4), clipped), np.array([1.0, -1.0, 1.0, -1.0])))
        out.append((*_inputs(rng, (4, rows), clipped), np.array([[1.0], [-1.0], [1.0], [-1.0]])))
        wide = _inputs(rng, (rows, 12), clipped)                     # strided column views (sparse Jacobians)
        out.append((*(x[:, ::3] for x in wide), np.array([1.0, -1.0, 1.0, -1.0])))
        out.append((*(x[:, 1::6] for x in wide), np.array([-1.0, 1.0])))
        out.append((*(x[..., :2] for x in wide), np.array([1.0, -1.0])))
        out.append((*(np.asfortranarray(x[:, :4]) for x in wide), np.array([1.0, -1.0, 1.0, -1.0])))
    fz, kappa, alpha, gamma = _inputs(rng, (6, 5), clipped)         # mixed broadcasting
    out.append((fz[:, :1], kappa[:1, :], alpha[0, 0], gamma[0], _sides(rng, (5,))))
    out.append((fz, kappa[0], float(alpha[0, 0]), 0.0, np.array([1, -1, 1, -1, 1])))
    out.append((float(fz[0, 0]), kappa, alpha, gamma[:, :1], 1))
    out.append((fz[0, 0], kappa[0, 0], alpha[0, 0], gamma[0, 0], -1.0))             # 0-d / numpy scalars
    out.append((float(fz[1, 1]), float(kappa[1, 1]), float(alpha[1, 1]), float(gamma[1, 1]), 1))
    out.append((list(fz[0]), list(kappa[0]), list(alpha[0]), list(gamma[0]), [1, -1, 1, -1, 1]))
    out.append((fz.astype(np.float32), kappa.astype(np.float32), alpha, gamma, np.int64(-1)))
    out.append((np.rint(fz).astype(int), kappa, alpha, gamma, np.array([1, -1, 1, -1, 1])))
    out.append((fz[:, :1], kappa, alpha, gamma, np.ones((6, 1))))                  # side of the full rank
    out.append((np.broadcast_to(fz[0, :1], (6, 5)), kappa, alpha, gamma, 1))        # stride-0 input
    return out


def _assert_same(got, want, where):
    assert len(got) == len(want) == 3, where
    for g, w, name in zip(got, want, ("fx", "fy", "mz")):
        assert type(g) is type(w), (where, name, type(g), type(w))
        g, w = np.asarray(g), np.asarray(w)
        assert g.shape == w.shape and g.dtype == w.dtype, (where, name, g.shape, w.shape, g.dtype, w.dtype)
        assert np.array_equal(g, w, equal_nan=True), (where, name, np.max(np.abs(g - w)))


def _copies(args):
    return [np.array(a, copy=True) if isinstance(a, np.ndarray) else a for a in args]


def _unchanged(args, before):
    for a, b in zip(args, before):
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b, equal_nan=True), "an input array was modified"


# ---- tests ----------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(TIRES))
@pytest.mark.parametrize("clipped", [False, True], ids=["in_range", "clipped"])
def test_bit_identical_to_reference(name, clipped):
    tire, ref = TIRES[name]
    assert tire.warnings() == ref.warnings()              # load-time messages
    rng = np.random.default_rng(sum(map(ord, name)) * 2 + clipped)
    for i, args in enumerate(_layouts(rng, clipped)):
        before = _copies(args)
        fz, kappa, alpha, gamma, side = args
        _assert_same(tire.forces(*args), ref.forces(*before), (name, i, "forces"))
        _assert_same(tire.pure_forces(*args), ref.pure_forces(*before), (name, i, "pure_forces"))
        _assert_same(tire.forces_iso_w(*args), ref.forces_iso_w(*before), (name, i, "forces_iso_w"))
        _assert_same(tire.forces_iso_w(*args, combined=False), ref.forces_iso_w(*before, combined=False),
                     (name, i, "forces_iso_w pure"))
        _unchanged(args, before)
        if i % 5 == 0:                                      # clip counts agree wherever they are read
            assert tire.warnings() == ref.warnings(), (name, i)
    assert tire.warnings() == ref.warnings()
    assert tire.warnings() == ref.warnings() == []


def test_keyword_and_default_arguments():
    tire, ref = TIRES["bundled"]
    _assert_same(tire.forces(800.0, 0.05, 0.1), ref.forces(800.0, 0.05, 0.1), "defaults")
    _assert_same(tire.forces(fz=800.0, kappa=0.05, alpha=0.1, gamma=0.02, side=-1),
                 ref.forces(fz=800.0, kappa=0.05, alpha=0.1, gamma=0.02, side=-1), "keywords")
    _assert_same(tire.forces_iso_w(800.0, 0.05, 0.1, combined=False),
                 ref.forces_iso_w(800.0, 0.05, 0.1, combined=False), "iso_w keywords")
    assert tire.warnings() == ref.warnings()


@pytest.mark.parametrize("name", ["all_terms", "bundled", "few_terms", "few_terms_mf61", "random_1"])
def test_non_finite_inputs(name):
    tire, ref = TIRES[name]
    vals = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 500.0])
    grid = np.meshgrid(vals, vals * 1e-3, vals * 1e-3, vals * 1e-4, indexing="ij")
    for combined in (True, False):
        _assert_same(tire.forces_iso_w(*grid, 1, combined), ref.forces_iso_w(*grid, 1, combined), combined)
        _assert_same(tire.forces_iso_w(*grid, -1, combined), ref.forces_iso_w(*grid, -1, combined), combined)
        _assert_same(tire.forces(*grid, np.array([1.0, -1.0] * 3), ), ref.forces(*grid, np.array([1.0, -1.0] * 3)),
                     combined)
    assert tire.warnings() == ref.warnings()
    if name != "all_terms":
        return
    nofzmax = TIRES["minimal_defaults"]                        # FZMAX = inf: an infinite load is "in range"
    fz = np.array([np.inf, 1e308, 800.0, np.nan])
    _assert_same(nofzmax[0].forces(fz, 0.1, 0.1), nofzmax[1].forces(fz, 0.1, 0.1), "fz inf")
    assert nofzmax[0].warnings() == nofzmax[1].warnings()


@pytest.mark.parametrize("name", ["bundled", "all_terms_right_mf61"])
def test_threaded_path_bit_identical(name):
    tire, ref = TIRES[name]
    rng = np.random.default_rng(3)
    n = 300_000
    fz, kappa, alpha, gamma = _inputs(rng, (n,), clipped=True)
    side = rng.choice([1.0, -1.0], n)
    _assert_same(tire.forces(fz, kappa, alpha, gamma, side), ref.forces(fz, kappa, alpha, gamma, side), name)
    cols = [x.reshape(-1, 4) for x in (fz, kappa, alpha, gamma)]
    _assert_same(tire.forces(*cols, np.array([1.0, -1.0, 1.0, -1.0])),
                 ref.forces(*cols, np.array([1.0, -1.0, 1.0, -1.0])), name)
    assert tire.warnings() == ref.warnings()


def _record(monkeypatch):
    """Record every public force call (outermost only) and every warnings() call on MagicFormula52 objects."""
    log = []
    depth = [0]

    def wrap(method):
        orig = getattr(MagicFormula52, method)

        @functools.wraps(orig)
        def wrapper(self, *args, **kwargs):
            if depth[0]:
                return orig(self, *args, **kwargs)
            depth[0] += 1
            try:
                saved = (_copies(args), dict(kwargs))
                out = orig(self, *args, **kwargs)
            finally:
                depth[0] -= 1
            log.append((id(self), self, method, saved, out if method == "warnings" else
                        tuple(np.array(o, copy=True) for o in out)))
            return out
        monkeypatch.setattr(MagicFormula52, method, wrapper)

    for method in ("forces", "pure_forces", "forces_iso_w", "warnings"):
        wrap(method)
    return log


def _replay(log):
    refs = {}
    for key, tire, method, (args, kwargs), out in log:
        ref = refs.get(key)
        if ref is None:
            ref = refs[key] = _Reference({**tire.p, "TYRESIDE": tire.tyreside,
                                          "FITTYP": 61 if tire.form == "mf61" else 6})
            ref.source = tire.source
            ref.warnings()
        got = getattr(_Reference, method)(ref, *args, **kwargs)
        if method == "warnings":
            assert got == out, (method, got, out)
        else:
            _assert_same(out, got, method)
    return len(log)


def test_solvers_see_the_same_forces_and_clip_counts(monkeypatch):
    """A skid-pad event and a lateral-limit sweep on the MF car: every force call the solvers make and every
    warnings() they read, replayed through the reference, agree exactly."""
    from lapsim.config.loader import load_car
    from lapsim.events import run_event
    from lapsim.solvers.steady_state import CorneringModel, lateral_limit
    from lapsim.track.types import SkidpadTrack

    car = load_car(ROOT / "cars" / "fst05e.toml")
    model = CorneringModel(car)
    for tire in (model.tire_f, model.tire_r):
        assert isinstance(tire, MagicFormula52)
        tire.warnings()                                      # start from no pending counts
    log = _record(monkeypatch)
    run_event("skidpad", car, SkidpadTrack(name="skidpad", radius=9.125))
    lateral_limit(car, np.linspace(8.0, 35.0, 6))
    for tire in (model.tire_f, model.tire_r):
        tire.warnings()
    monkeypatch.undo()
    assert sum(m == "warnings" for _, _, m, _, _ in log) >= 3
    assert _replay(log) > 20
