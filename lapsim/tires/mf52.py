"""Magic Formula 5.2 / PAC2002 steady-state tire model (and the MF 6.1 subset that maps onto it).

Equations: ``docs/tires.md`` lists every one with its number.  They follow the MSC ADAMS PAC2002 / TNO MF-Tyre
5.2 formulation (Pacejka, *Tyre and Vehicle Dynamics*, 2nd ed. 2006, section 4.3.2, with the PAC2002 camber
forms: ``gamma_y = gamma* LGAY``, ``S_Hy`` with ``PHY3 gamma_y``, ``B_t`` with ``QBZ4 gamma + QBZ5 |gamma|``,
``D_t`` with ``QDZ3 gamma``).  Slips use ``alpha* = tan(alpha)`` and ``gamma* = sin(gamma)`` as in the book
(4.E3, 4.E4).  For FITTYP 61/62 files the MF 6.1 camber forms are used where they differ (``K_ya`` with PKY4/PKY5,
``S_Hy`` from the camber stiffness PKY6/PKY7, ``E_y`` with PEY5, ``D_t`` with ``QDZ3 |gamma|``, ``B_t`` with QBZ6,
``D_r`` with QDZ10/QDZ11, ``B_xa`` with RBX3, ``B_yk`` with RBY4); pressure (evaluated at nominal pressure,
where every PPX/PPY/PPZ term vanishes), turn slip and speed terms (LMUV) are not modelled.

**Axes.**  Internally everything is ISO-W (TYDEX W), as in the .tir file, for the side the tire was measured on
(TYRESIDE).  At the :class:`~lapsim.tires.base.Tire` boundary (see ``base.py`` for the lapsim convention)::

    alpha_W = -alpha          fx = Fx_W     fy = Fy_W     mz = Mz_W      gamma as-is

and a wheel on the other side than TYRESIDE is mirrored::

    Fx_R(kappa, alpha_W, gamma) =  Fx_L(kappa, -alpha_W, -gamma)
    Fy_R(kappa, alpha_W, gamma) = -Fy_L(kappa, -alpha_W, -gamma)      (Mz likewise)

so a car with conicity / ply-steer shifts (PHY1, PVY1, ...) turns left exactly as it turns right.

**Validity ranges.**  Inputs are clipped like MF-Tyre does: kappa to [KPUMIN, KPUMAX], alpha_W to
[ALPMIN, ALPMAX], gamma to [CAMMIN, CAMMAX] (the force is held at the range edge).  A load outside
[FZMIN, FZMAX] is evaluated at the clipped load and the forces and moment are scaled by ``Fz/Fz_clipped``, i.e. the
friction coefficient and the normalised curve shape are held at the range edge (no extrapolation of the dfz
polynomials into negative mu).  Every clipping is counted per kind and reported once by :meth:`warnings`.
A wheel with ``Fz <= 0`` carries no force.
"""

from __future__ import annotations

import functools
import math
import os
import re
from pathlib import Path

import numpy as np

from lapsim import jit as _jit
from lapsim.errors import InputError
from lapsim.tires.base import Tire

#: Scaling factors (all default to 1).
SCALING_KEYS = ("LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LGAX", "LCY", "LMUY", "LEY", "LKY", "LHY",
                "LVY", "LGAY", "LTR", "LRES", "LGAZ", "LXAL", "LYKA", "LVYKA", "LS", "LMX", "LVMX", "LMY",
                "LSGKP", "LSGAL", "LGYR", "LKYC", "LKZC", "LMUV", "LCZ", "LIP", "LMP", "LKXC")

#: Magic Formula coefficients used by the steady-state force/moment equations, with their defaults.
COEFFICIENT_DEFAULTS: dict[str, float] = {
    **{k: 0.0 for k in (
        "PCX1 PDX1 PDX2 PDX3 PEX1 PEX2 PEX3 PEX4 PKX1 PKX2 PKX3 PHX1 PHX2 PVX1 PVX2 "
        "RBX1 RBX2 RBX3 RCX1 REX1 REX2 RHX1 "
        "PCY1 PDY1 PDY2 PDY3 PEY1 PEY2 PEY3 PEY4 PEY5 PKY1 PKY2 PKY3 PKY5 PKY6 PKY7 PHY1 PHY2 PHY3 "
        "PVY1 PVY2 PVY3 PVY4 RBY1 RBY2 RBY3 RBY4 RCY1 REY1 REY2 RHY1 RHY2 RVY1 RVY2 RVY3 RVY4 RVY5 RVY6 "
        "QBZ1 QBZ2 QBZ3 QBZ4 QBZ5 QBZ6 QBZ9 QBZ10 QCZ1 QDZ1 QDZ2 QDZ3 QDZ4 QDZ6 QDZ7 QDZ8 QDZ9 QDZ10 QDZ11 "
        "QEZ1 QEZ2 QEZ3 QEZ4 QEZ5 QHZ1 QHZ2 QHZ3 QHZ4 SSZ1 SSZ2 SSZ3 SSZ4").split()},
    "PKY4": 2.0,
    **{k: 1.0 for k in SCALING_KEYS},
}
COEFFICIENT_DEFAULTS["LHX"] = COEFFICIENT_DEFAULTS["LVX"] = 1.0

#: Keys without which the model is meaningless.
REQUIRED_KEYS = ("FNOMIN", "UNLOADED_RADIUS", "PCX1", "PDX1", "PKX1", "PCY1", "PDY1", "PKY1", "PKY2")

#: Validity ranges and their defaults when the file has none (effectively unclipped).
RANGE_DEFAULTS = {"FZMIN": 0.0, "FZMAX": math.inf, "KPUMIN": -1.5, "KPUMAX": 1.5,
                  "ALPMIN": -math.pi / 2, "ALPMAX": math.pi / 2, "CAMMIN": -math.pi / 2, "CAMMAX": math.pi / 2}

#: Other keys a .tir may carry that this steady-state model does not need (accepted silently).
_OTHER_KEYS = re.compile(
    r"^(FILE_TYPE|FILE_VERSION|FILE_FORMAT|PROPERTY_FILE_FORMAT|FUNCTION_NAME|FITTYP|USE_MODE|TYRESIDE|LONGVL|"
    r"VXLOW|CONTACT_MODEL|MF_VERSION|TIRE_VERSION|WIDTH|ASPECT_RATIO|RIM_RADIUS|RIM_WIDTH|BELT_WIDTH|TIRE_MASS|"
    r"VERTICAL_STIFFNESS|VERTICAL_DAMPING|BREFF|DREFF|FREFF|Q_RE0|Q_V1|Q_V2|Q_FZ\d+|Q_FCX|Q_FCY|Q_FCY2|Q_CAM\d*|"
    r"Q_RA\d|Q_RB\d|Q_FCX\d|Q_FCY\d|BOTTOM_OFFST|BOTTOM_STIFF|PFZ1|QFZ\d+|QPFZ\d+|QV\d|INFLPRES|NOMPRES|"
    r"PRESMIN|PRESMAX|PP[XYZ]\d+|QP[XYZ]\d+|QSX\d+|QSY\d+|PT[XY]\d+|QTZ\d+|MBELT|PDXP\d|PKYP\d|PDYP\d|PHYP\d|"
    r"QDTP\d|QCRP\d|QBRP\d|QDRP\d|PECP\d|LKZC|LMUV|LCZ|LIP|LMP|LKXC|LKYC|CAMMIN|CAMMAX|FZMIN|FZMAX|KPUMIN|"
    r"KPUMAX|ALPMIN|ALPMAX|FNOMIN|UNLOADED_RADIUS|Q_.*|SWITCH_INTEG|N_TIRE_STATES|.*_RATIO|MC_.*)$")

_EPS = 1e-12

#: Threads used for large evaluations, and the smallest chunk worth a thread.
_THREADS = max(1, min(4, os.cpu_count() or 1))
_CHUNK_MIN = 1 << 17
_POOL = None


_POOL_PID = None


def _pool():
    """The shared thread pool, re-created in a forked child (threads do not survive a fork)."""
    global _POOL, _POOL_PID
    if _POOL is None or _POOL_PID != os.getpid():
        from concurrent.futures import ThreadPoolExecutor

        _POOL = ThreadPoolExecutor(max_workers=_THREADS, thread_name_prefix="lapsim-mf")
        _POOL_PID = os.getpid()
    return _POOL


_KERNEL = None


def _kernel():
    """:mod:`lapsim.tires.mf52_jit` (imported on first use: it loads numba)."""
    global _KERNEL
    if _KERNEL is None:
        from lapsim.tires import mf52_jit

        _KERNEL = mf52_jit
    return _KERNEL


def _fittyp_form(values: dict, file: str | None) -> str:
    fittyp = values.get("FITTYP")
    if fittyp is None:
        fmt = str(values.get("PROPERTY_FILE_FORMAT", "PAC2002")).upper()
        return "mf61" if fmt.startswith("MF_6") or fmt.startswith("MF6") else "pac2002"
    try:
        fittyp = int(float(fittyp))
    except (TypeError, ValueError):
        raise InputError(f"FITTYP must be a number, got {fittyp!r}", file=file, key="FITTYP") from None
    if fittyp in (5, 6):
        return "pac2002"
    if fittyp in (61, 62):
        return "mf61"
    raise InputError(f"FITTYP {fittyp} is not supported; allowed: 6 (PAC2002 / MF 5.2), 61 or 62 (MF 6.1/6.2)",
                     file=file, key="FITTYP")


def _mf(b, c, d, e, x):
    """Magic Formula ``D sin(C atan(Bx - E(Bx - atan(Bx))))`` (no vertical shift)."""
    bx = b * x
    return d * np.sin(c * np.arctan(bx - e * (bx - np.arctan(bx))))


def _cos_mf(b, c, e, x, e_zero, c_one):
    """Weighting-function form ``cos(C atan(Bx - E(Bx - atan(Bx))))`` (C = 1: ``1/sqrt(1 + y^2)``).

    ``e_zero``/``c_one``: E is the scalar 0 / C the scalar 1 (decided once per tire; a numpy-scalar E that
    happens to be 0 at a 0-d input takes the short form too, as it always has)."""
    bx = b * x
    y = bx if (e_zero or (type(e) is np.float64 and e == 0.0)) else bx - e * (bx - np.arctan(bx))
    if c_one:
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
    return _ONE / np.sqrt(_ONE + x * x)


def _safe_div(num, den):
    den = np.where(np.abs(den) < _EPS, np.where(den < 0, -_EPS, _EPS), den)
    return num / den


_EPS_0D = np.array(_EPS)


def _tiny(den) -> bool:
    """Whether some ``|den| < _EPS`` (where :func:`_safe_div` replaces the denominator)."""
    return bool(np.count_nonzero(np.less(np.abs(den), _EPS_0D)))


def _safe_div_fast(num, den, tiny=None):
    """:func:`_safe_div`, with the guard's two ``np.where`` only when some ``|den| < _EPS`` (otherwise they
    return ``den`` itself, so the quotient is the same); ``tiny``: :func:`_tiny` of ``den`` if known."""
    if _tiny(den) if tiny is None else tiny:
        return _safe_div(num, den)
    return num / den


def _c(value):
    """A constant operand: a 0-d float64 array (numpy converts a Python-float operand on every operation, which
    costs about as much as the arithmetic on a few hundred elements; the values and the results are the same)."""
    return np.array(float(value))


_ONE, _ZERO, _TWO_PI = _c(1.0), _c(0.0), _c(2.0 / np.pi)


def _lin_plan(c0, c1):
    """The plan of ``_poly(x, c0, c1)`` for :func:`_lin`: (c0, c1 or None when c1 = 0) as constants."""
    return _c(c0), (None if c1 == 0.0 else _c(c1))


def _lin(x, plan):
    """``_poly(x, c0, c1)``: ``c0 + c1 x``, or the constant c0 when c1 = 0."""
    c0, c1 = plan
    return c0 if c1 is None else c0 + c1 * x


def _poly_plan_0d(coeffs):
    """The plan of ``_poly(x, *coeffs)`` for :func:`_polyp`: c0 and the coefficients up to the last non-zero one
    (None for a zero one, whose term is skipped), as constants."""
    return _c(coeffs[0]), tuple(None if c == 0.0 else _c(c) for c in _poly_plan(tuple(coeffs)))


def _polyp(x, plan):
    """:func:`_poly` from a :func:`_poly_plan_0d` plan (the same operations in the same order)."""
    out, coeffs = plan
    power = None
    for c in coeffs:
        power = x if power is None else power * x
        if c is not None:
            out = out + c * power
    return out


def _fits(small, shape):
    """Whether an array of shape ``small`` broadcasts into ``shape`` without enlarging it."""
    if len(small) > len(shape):
        return False
    for a, b in zip(reversed(small), reversed(shape)):
        if a != 1 and a != b:
            return False
    return True


#: The linear polynomials in dfz evaluated as one block (``MagicFormula52._dfz_polys``); the first
#: ``_N_PURE_POLYS`` are those of the pure-slip equations.
_DFZ_POLYS = ("shx", "svx", "mux", "kx", "muy", "svyg", "svy", "kyg0", "shy", "ey", "sht", "sht_g", "dt",
              "dr0", "dr1", "dr2", "shyk", "dvyk", "s_g", "exa", "eyk")
_N_PURE_POLYS = 16
(SHX, SVX, MUX, KX, MUY, SVYG, SVY, KYG0, SHY, EY, SHT, SHT_G, DT, DR0, DR1, DR2, SHYK, DVYK, S_G, EXA,
 EYK) = range(len(_DFZ_POLYS))


class _Plan:
    """Per-tire folded constants and skip flags of :meth:`MagicFormula52._evaluate` (see ``_build_plan``)."""


def _peak_x(c, e):
    """Normalised slip ``u = B*x`` where ``sin(C atan(u - E(u - atan u)))`` peaks: root of
    ``g(u) = (1-E) u + E atan(u) - tan(pi/(2C)) = 0`` by 8 vectorised Newton steps (g' > 0 for E <= 1).
    Returns inf where C <= 1 (the curve never peaks) or E = 1 with no root.

    Elementwise: with one C for all elements (the peak helpers' scalar C broadcast) and many repeated E (the
    rows of a grip table's corners share their loads), the iteration runs on the distinct E values only and is
    scattered back -- the same numbers as the full iteration."""
    c = np.asarray(c, dtype=float)
    e = np.minimum(np.asarray(e, dtype=float), 1.0)
    if e.size > 64 and c.size and np.all(c == c.flat[0]) and not np.isnan(e).any():
        shape = np.broadcast_shapes(c.shape, e.shape)
        eu, inv = np.unique(e, return_inverse=True)
        if eu.size < e.size:
            return _peak_x_core(np.full(eu.shape, c.flat[0]), eu)[inv.reshape(-1)].reshape(shape)
    return _peak_x_core(c, e)


def _peak_x_core(c, e):
    """:func:`_peak_x` elementwise on every element (``e`` already capped at 1)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        target = np.where(c > 1.0, np.tan(np.pi / (2.0 * np.maximum(c, 1.0 + 1e-12))), np.inf)
    finite = np.isfinite(target) & ~((e >= 1.0) & (target >= np.pi / 2))
    t = np.where(finite, target, 1.0)
    # g is concave for E >= 0 and g(t) <= 0, convex for E < 0 and g(t) >= 0: Newton from u = t converges
    # monotonically, never overshooting the root.
    u = t
    for _ in range(8):
        g = (1.0 - e) * u + e * np.arctan(u) - t
        dg = (1.0 - e) + e / (1.0 + u * u)
        u = u - g / dg
    return np.where(finite, u, np.inf)


class MagicFormula52(Tire):
    """Magic Formula 5.2 / PAC2002 tire from a dict of .tir coefficients (see the module docstring).

    Parameters
    ----------
    coefficients : dict
        ``{KEY: value}`` as returned by :func:`lapsim.tires.tir.read_tir` (SI units, upper-case keys).  Missing
        optional coefficients take their defaults (0, scalings 1, PKY4 = 2); FNOMIN, UNLOADED_RADIUS and the core
        shape/peak/stiffness coefficients are required.
    **scaling_overrides
        Scaling factors (``LMUX=0.9``, ...) that replace the file's values.
    """

    def __init__(self, coefficients: dict, **scaling_overrides):
        source = coefficients.get("_file")
        self.source = None if source is None else str(source)
        lines = coefficients.get("_lines", {})
        self._load_warnings: list[str] = list(coefficients.get("_warnings", []))
        values = {k.upper(): v for k, v in coefficients.items() if not k.startswith("_")}
        for key in REQUIRED_KEYS:
            if key not in values:
                section = "[VERTICAL]" if key == "FNOMIN" else None
                raise InputError(f"missing required key {key}", file=self.source, line=lines.get(section))
        for key, value in scaling_overrides.items():
            key = key.upper()
            if key not in SCALING_KEYS:
                raise InputError(f"unknown scaling factor {key}; allowed: {', '.join(SCALING_KEYS)}")
            values[key] = float(value)
        self.form = _fittyp_form(values, self.source)
        p = dict(COEFFICIENT_DEFAULTS)
        p.update(RANGE_DEFAULTS)
        unknown = []
        for key, value in values.items():
            if key in p or key in ("FNOMIN", "UNLOADED_RADIUS"):
                if not isinstance(value, (int, float)):
                    raise InputError(f"{key} must be a number, got {value!r}", file=self.source,
                                     line=lines.get(key))
                p[key] = float(value)
            elif not _OTHER_KEYS.match(key):
                unknown.append(key)
        if unknown:
            self._load_warnings.append(
                f"{self.source or 'coefficients'}: ignored unknown keys: {', '.join(sorted(unknown))}")
        if p["FNOMIN"] <= 0 or p["UNLOADED_RADIUS"] <= 0:
            raise InputError("FNOMIN and UNLOADED_RADIUS must be positive", file=self.source,
                             line=lines.get("FNOMIN"))
        for key in ("LFZO", "LMUX", "LMUY"):
            if p[key] <= 0:
                raise InputError(f"scaling factor {key} must be positive, got {p[key]}", file=self.source)
        if p["FZMIN"] >= p["FZMAX"] or p["KPUMIN"] >= p["KPUMAX"] or p["ALPMIN"] >= p["ALPMAX"] \
                or p["CAMMIN"] >= p["CAMMAX"]:
            raise InputError("a validity range has MIN >= MAX", file=self.source)
        inflpres, nompres = values.get("INFLPRES"), values.get("NOMPRES")
        if isinstance(inflpres, float) and isinstance(nompres, float) and abs(inflpres - nompres) > 1e-9 * nompres:
            self._load_warnings.append(f"{self.source or 'coefficients'}: INFLPRES differs from NOMPRES; "
                                       "pressure dependence is not modelled (evaluated at nominal pressure)")
        self.p = p
        side = str(values.get("TYRESIDE", "LEFT")).strip().upper()
        if side not in ("LEFT", "RIGHT", "SYMMETRIC"):
            raise InputError(f"TYRESIDE must be LEFT, RIGHT or SYMMETRIC, got {side!r}", file=self.source,
                             line=lines.get("TYRESIDE"))
        self.tyreside = side
        self._measured = -1 if side == "RIGHT" else 1
        self.unloaded_radius = p["UNLOADED_RADIUS"]
        self.vertical_stiffness = values.get("VERTICAL_STIFFNESS") if isinstance(
            values.get("VERTICAL_STIFFNESS"), float) else None
        self.nominal_load = p["FNOMIN"]
        self._clips: dict[str, int] = {}
        self._mirrors: dict = {}
        self._mus: dict = {}
        self._plan = self._build_plan()
        self._check_sign_consistency()

    # -- construction ------------------------------------------------------------------------------
    @classmethod
    def from_tir(cls, path, **scaling_overrides) -> "MagicFormula52":
        """Read a .tir file (see :mod:`lapsim.tires.tir`)."""
        from lapsim.tires.tir import read_tir

        return cls(read_tir(Path(path)), **scaling_overrides)

    @classmethod
    def from_dict(cls, coefficients: dict, **scaling_overrides) -> "MagicFormula52":
        """Same as the constructor: a plain ``{KEY: value}`` dict of SI coefficients."""
        return cls(coefficients, **scaling_overrides)

    def __repr__(self) -> str:
        return f"MagicFormula52({self.source or 'inline'}, form={self.form}, TYRESIDE={self.tyreside})"

    def _check_sign_consistency(self):
        """Warn when mu changes sign inside the load/camber range (the file would flip forces)."""
        p = self.p
        fz = np.array([max(p["FZMIN"], 1e-3 * p["FNOMIN"]), min(p["FZMAX"], 10 * p["FNOMIN"])])
        for gam in (p["CAMMIN"], 0.0, p["CAMMAX"]):
            mux, muy = self._mu_signed(fz, gam)
            if np.any(mux * mux[0] <= 0) or np.any(muy * muy[0] <= 0):
                self._load_warnings.append(
                    f"{self.source or 'coefficients'}: friction coefficient changes sign inside the "
                    "FZMIN..FZMAX / CAMMIN..CAMMAX range; the coefficients look wrong")
                return

    # -- helpers -----------------------------------------------------------------------------------
    def _count(self, kind: str, mask) -> None:
        n = int(np.count_nonzero(mask))
        if n:
            self._clips[kind] = self._clips.get(kind, 0) + n

    def warnings(self) -> list[str]:
        msgs = self._load_warnings
        self._load_warnings = []
        if not self._clips:
            return msgs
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
    def _build_plan(self):
        """Everything :meth:`_evaluate` and :meth:`_forces` need that depends only on the coefficients, folded
        once per tire: each product is the same Python-float expression the equations spell out (so the folded
        constants are the very numbers the per-call arithmetic used), stored as a 0-d float64 array (numpy
        converts a Python float operand on every call; a 0-d array it does not), with the zero tests that
        decide which terms are skipped kept as Python booleans."""
        p = self.p
        k = _Plan()
        A = _c
        fz0 = p["FNOMIN"] * p["LFZO"]
        r0 = p["UNLOADED_RADIUS"]
        k.fz0, k.inv_fz0 = A(fz0), A(1.0 / fz0)
        k.mf61 = self.form == "mf61"
        k.LGAX, k.LGAY, k.LGAZ = (None if p[n] == 1.0 else A(p[n]) for n in ("LGAX", "LGAY", "LGAZ"))
        k.LKYC, k.LKZC = A(p["LKYC"]), A(p["LKZC"])
        # longitudinal, pure slip
        k.shx = _lin_plan(p["PHX1"] * p["LHX"], p["PHX2"] * p["LHX"])
        k.svx = _lin_plan(p["PVX1"] * p["LVX"] * p["LMUX"], p["PVX2"] * p["LVX"] * p["LMUX"])
        k.cx = A(p["PCX1"] * p["LCX"])
        k.mux = _lin_plan(p["PDX1"] * p["LMUX"], p["PDX2"] * p["LMUX"])
        k.mPDX3 = None if p["PDX3"] == 0.0 else A(-p["PDX3"])
        ex = (p["PEX1"] * p["LEX"], p["PEX2"] * p["LEX"], p["PEX3"] * p["LEX"])
        k.ex = _poly_plan_0d(ex)
        k.ex_scalar = (A(np.minimum(ex[0], 1.0)) if _poly_plan(ex) == () and p["PEX4"] == 0.0 else None)
        k.PEX4 = None if p["PEX4"] == 0.0 else A(p["PEX4"])
        k.kx = _lin_plan(p["PKX1"] * p["LKX"], p["PKX2"] * p["LKX"])
        k.PKX3 = None if p["PKX3"] == 0.0 else A(p["PKX3"])
        # lateral, pure slip
        k.cy = A(p["PCY1"] * p["LCY"])
        k.muy = _lin_plan(p["PDY1"] * p["LMUY"], p["PDY2"] * p["LMUY"])
        k.mPDY3 = None if p["PDY3"] == 0.0 else A(-p["PDY3"])
        k.ky_den = _lin_plan(p["PKY2"] * fz0, p["PKY5"] * fz0)
        k.ky_c, k.PKY4 = A(p["PKY1"] * fz0 * p["LKY"]), A(p["PKY4"])
        k.mPKY3 = None if p["PKY3"] == 0.0 else A(-p["PKY3"])
        k.svyg = _lin_plan(p["PVY3"] * p["LMUY"], p["PVY4"] * p["LMUY"])
        k.svy = _lin_plan(p["PVY1"] * p["LVY"] * p["LMUY"], p["PVY2"] * p["LVY"] * p["LMUY"])
        k.kyg0 = _lin_plan(p["PKY6"] * p["LKYC"], p["PKY7"] * p["LKYC"])
        k.shy = _lin_plan(p["PHY1"] * p["LHY"], p["PHY2"] * p["LHY"])
        k.PHY3 = A(p["PHY3"])
        k.PEY5 = None if p["PEY5"] == 0.0 else A(p["PEY5"])
        k.ey_sign = p["PEY3"] != 0.0 or p["PEY4"] != 0.0
        k.ey_cam = _lin_plan(p["PEY3"], p["PEY4"])
        k.ey = _lin_plan(p["PEY1"] * p["LEY"], p["PEY2"] * p["LEY"])
        # aligning moment, pure slip
        k.sht, k.sht_g = _lin_plan(p["QHZ1"], p["QHZ2"]), _lin_plan(p["QHZ3"], p["QHZ4"])
        k.bt = _poly_plan_0d((p["QBZ1"], p["QBZ2"], p["QBZ3"]))
        k.bt_l = None if p["LKY"] / p["LMUY"] == 1.0 else A(p["LKY"] / p["LMUY"])
        k.QBZ4, k.QBZ5, k.QBZ6 = A(p["QBZ4"]), A(p["QBZ5"]), A(p["QBZ6"])
        k.ct = A(p["QCZ1"])
        k.dt_c, k.dt = A(r0 / fz0 * p["LTR"]), _lin_plan(p["QDZ1"], p["QDZ2"])
        k.QDZ3, k.QDZ4 = A(p["QDZ3"]), A(p["QDZ4"])
        k.bt_cam = p["QBZ4"] != 0.0 or p["QBZ5"] != 0.0 or p["QBZ6"] != 0.0
        k.dt_cam = p["QDZ3"] != 0.0 or p["QDZ4"] != 0.0
        et = (p["QEZ1"], p["QEZ2"], p["QEZ3"])
        k.et = _poly_plan_0d(et)
        k.et_g = p["QEZ4"] != 0.0 or p["QEZ5"] != 0.0
        k.et_gc = _lin_plan(p["QEZ4"], p["QEZ5"])
        k.et_g2pi = A(p["QEZ4"] * (2.0 / np.pi))        # the factor when QEZ5 = 0 (a Python-float product)
        et_scalar = _poly_plan(et) == () and not k.et_g  # E_t is then np.minimum(QEZ1, 1.0), a numpy scalar
        k.et_zero = et_scalar and float(np.minimum(et[0], 1.0)) == 0.0
        k.ct_one = p["QCZ1"] == 1.0
        k.br0, k.br1 = A(p["QBZ9"] * p["LKY"] / p["LMUY"]), A(p["QBZ10"] * (p["PCY1"] * p["LCY"]))
        k.dr_c = A(r0 * p["LMUY"])
        k.dr = (_lin_plan(p["QDZ6"] * p["LRES"], p["QDZ7"] * p["LRES"]), _lin_plan(p["QDZ8"], p["QDZ9"]),
                _lin_plan(p["QDZ10"], p["QDZ11"]))
        # combined slip
        k.shxa, k.shxa_on = A(p["RHX1"]), p["RHX1"] != 0.0
        k.bxa, k.RBX2 = _lin_plan(p["RBX1"] * p["LXAL"], p["RBX3"] * p["LXAL"]), A(p["RBX2"])
        k.exa = A(min(p["REX1"], 1.0)) if p["REX2"] == 0.0 else None
        k.exa_zero = p["REX2"] == 0.0 and min(p["REX1"], 1.0) == 0.0
        k.REX1, k.REX2, k.RCX1, k.rcx_one = A(p["REX1"]), A(p["REX2"]), A(p["RCX1"]), p["RCX1"] == 1.0
        k.shyk, k.shyk_on = _lin_plan(p["RHY1"], p["RHY2"]), p["RHY1"] != 0.0 or p["RHY2"] != 0.0
        k.byk, k.RBY2, k.RBY3 = _lin_plan(p["RBY1"] * p["LYKA"], p["RBY4"] * p["LYKA"]), A(p["RBY2"]), A(p["RBY3"])
        k.eyk = A(min(p["REY1"], 1.0)) if p["REY2"] == 0.0 else None
        k.eyk_zero = p["REY2"] == 0.0 and min(p["REY1"], 1.0) == 0.0
        k.REY1, k.REY2, k.RCY1, k.rcy_one = A(p["REY1"]), A(p["REY2"]), A(p["RCY1"]), p["RCY1"] == 1.0
        k.svyk = p["RVY1"] != 0.0 or p["RVY2"] != 0.0 or p["RVY3"] != 0.0
        k.dvyk, k.RVY3, k.RVY4 = _lin_plan(p["RVY1"], p["RVY2"]), A(p["RVY3"]), A(p["RVY4"])
        k.RVY5, k.RVY6 = A(p["RVY5"]), A(p["RVY6"])
        k.LVYKA = None if p["LVYKA"] == 1.0 else A(p["LVYKA"])
        k.s_c, k.s_fy, k.s_g = A(r0 * p["LS"]), _lin_plan(p["SSZ1"], p["SSZ2"] / fz0), _lin_plan(p["SSZ3"], p["SSZ4"])
        # the linear polynomials in dfz, evaluated together (one multiply and one add for all of them)
        k.exa_lin, k.eyk_lin = _lin_plan(p["REX1"], p["REX2"]), _lin_plan(p["REY1"], p["REY2"])
        plans = [getattr(k, name) for name in _DFZ_POLYS[:13]] + list(k.dr) + [k.shyk, k.dvyk, k.s_g, k.exa_lin,
                                                                               k.eyk_lin]
        k.dfz_polys = {}
        for combined in (False, True):
            used = len(plans) if combined else _N_PURE_POLYS
            rows = [(i, plan) for i, plan in enumerate(plans[:used]) if plan[1] is not None]
            k.dfz_polys[combined] = ([plan[0] for plan in plans], [i for i, _ in rows],
                                     np.array([float(plan[0]) for _, plan in rows]),
                                     np.array([float(plan[1]) for _, plan in rows]), {})
        # validity ranges: the in-range test of the fast path (rows fz, kappa, alpha_W, gamma) ...
        fz_lo = max(p["FZMIN"], 1e-6 * p["FNOMIN"])
        k.lo = np.array([fz_lo, p["KPUMIN"], p["ALPMIN"], p["CAMMIN"]])
        # ... where a finite load is required (fz / fz_c is exactly 1 only for finite fz)
        k.hi = np.array([min(p["FZMAX"], np.finfo(float).max), p["KPUMAX"], p["ALPMAX"], p["CAMMAX"]])
        k.bounds = {}
        return k

    def _dfz_polys(self, dfz, combined):
        """The polynomials ``c0 + c1 dfz`` of the equations (index by the ``_DFZ_POLYS`` positions): the
        constant c0 where c1 = 0, else a row of one ``C0 + C1 dfz`` block (the same two operations per
        element as evaluating each on its own)."""
        consts, pos, c0, c1, shaped = self._plan.dfz_polys[combined]
        if not pos:
            return consts
        cols = shaped.get(np.ndim(dfz))
        if cols is None:
            tail = (1,) * np.ndim(dfz)
            cols = shaped[np.ndim(dfz)] = (c0.reshape((-1,) + tail), c1.reshape((-1,) + tail))
        block = cols[1] * dfz
        np.add(cols[0], block, out=block)
        out = list(consts)
        for i, row in zip(pos, block):
            out[i] = row
        return out

    def _evaluate(self, fz, kappa, alpha_w, gamma, combined=True):
        """Fx, Fy, Mz (ISO-W, measured side) at already clipped inputs (fz > 0).

        Scalar factors are folded once (:meth:`_build_plan`), terms whose coefficients are zero are skipped
        (``_lin``, ``_polyp``), shared terms are computed once and factors of exactly 1 are not applied, so a
        typical file costs far fewer array operations than the full formula; the equations, and the order of
        every floating-point operation, are those of the term-by-term evaluation (bit for bit the same
        results, ``tests/test_tires_mf52_bitexact.py``)."""
        k = self._plan
        dfz = (fz - k.fz0) * k.inv_fz0
        V = self._dfz_polys(dfz, combined)
        a = np.tan(alpha_w)          # alpha*  (4.E3)
        gs = np.sin(gamma)           # gamma*  (4.E4)
        mf61 = k.mf61
        if mf61:
            gx = gy = gz = gs
            gyv = gs * k.LKYC
        else:
            gy = gs if k.LGAY is None else gs * k.LGAY
            gx = gs if k.LGAX is None else gs * k.LGAX
            gyv = gy
            gz = gs if k.LGAZ is None else gs * k.LGAZ
        gx2 = gy2 = None
        if combined:
            # cos(atan x) of alpha* and of the three combined-slip arguments that need only the inputs, as one
            # block (the same four operations per element as each on its own)
            arg = np.empty((4 if k.svyk else 3,) + np.shape(a))
            np.copyto(arg[0, ...], a)
            np.multiply(k.RBX2, kappa, out=arg[1, ...])
            np.multiply(k.RBY2, a - k.RBY3, out=arg[2, ...])
            if k.svyk:
                np.multiply(k.RVY4, a, out=arg[3, ...])
            ca = _cos_atan(arg)
            cos_a = ca[0, ...] if ca.ndim > 1 else ca[0]
        else:
            cos_a = _ONE / np.sqrt(_ONE + a * a)   # cos(alpha) for |alpha| < pi/2

        # ---- longitudinal force, pure slip (4.E9-4.E18)
        shx = V[SHX]
        svx = fz * V[SVX]
        kx = kappa + shx
        mux = V[MUX]
        if k.mPDX3 is not None:
            gx2 = gx * gx
            mux = mux * (_ONE + k.mPDX3 * gx2)
        dx = mux * fz
        if k.ex_scalar is not None:
            ex = k.ex_scalar
        else:
            ex = _polyp(dfz, k.ex)
            if k.PEX4 is not None:
                ex = ex * (_ONE - k.PEX4 * np.sign(kx))
            ex = np.minimum(ex, _ONE)
        kxk = fz * V[KX]
        if k.PKX3 is not None:
            kxk = kxk * np.exp(k.PKX3 * dfz)
        cx = k.cx
        bx = _safe_div_fast(kxk, cx * dx)
        fx0 = _mf(bx, cx, dx, ex, kx) + svx

        # ---- lateral force, pure slip (4.E19-4.E30)
        cy = k.cy
        muy = V[MUY]
        if k.mPDY3 is not None:
            gy2 = gx2 if (gy is gx and gx2 is not None) else gy * gy
            muy = muy * (_ONE + k.mPDY3 * gy2)
        dy = muy * fz
        # K_ya (ISO-W, N/rad; negative for a normal tire), eq. (4.E25)/(PAC2002 36)
        if k.ky_den[1] is not None:
            if gy2 is None:
                gy2 = gx2 if (gy is gx and gx2 is not None) else gy * gy
        den = _lin(gy2, k.ky_den)
        kya = k.ky_c * np.sin(k.PKY4 * np.arctan(fz / den))
        if k.mPKY3 is not None:
            kya = kya * (_ONE + k.mPKY3 * np.abs(gy))
        kya_tiny = _tiny(kya)                   # kya divides three terms
        svyg = fz * V[SVYG] * gyv
        svy = fz * V[SVY] + svyg
        if mf61:
            kyg0 = fz * V[KYG0]
            shy = V[SHY] + _safe_div_fast(kyg0 * gs - svyg, kya, kya_tiny)
        else:
            shy = V[SHY] + k.PHY3 * gy
        ay = a + shy
        ey_cam = None                       # 1.0
        if k.PEY5 is not None:
            if gy2 is None:
                gy2 = gx2 if (gy is gx and gx2 is not None) else gy * gy
            ey_cam = _ONE + k.PEY5 * gy2
        if k.ey_sign:
            ey_cam = (_ONE if ey_cam is None else ey_cam) - _lin(gy, k.ey_cam) * np.sign(ay)
        ey = V[EY]
        if ey_cam is not None:
            ey = ey * ey_cam
        ey = np.minimum(ey, _ONE)
        by = _safe_div_fast(kya, cy * dy)
        fy0 = _mf(by, cy, dy, ey, ay) + svy

        # ---- aligning moment, pure slip (4.E31-4.E49)
        sht = V[SHT] + V[SHT_G] * gz
        at = a + sht
        # The camber factors of B_t and D_t are exactly 1 for every finite gamma* when their coefficients are
        # all zero (1 + 0 gz + ... = 1), and gamma* is finite unless gamma is NaN, where Fy (through S_Vyg)
        # and so Mz are NaN anyway: a factor of 1 is not applied.
        agz = np.abs(gz) if (k.bt_cam or (mf61 and k.dt_cam)) else None
        bt = _polyp(dfz, k.bt)
        if k.bt_l is not None:
            bt = bt * k.bt_l
        if k.bt_cam:
            bt = bt * (_ONE + k.QBZ4 * gz + k.QBZ5 * agz + k.QBZ6 * gz * gz)
        ct = k.ct
        dt = fz * k.dt_c * V[DT]
        if k.dt_cam:
            dt = dt * (_ONE + k.QDZ3 * (agz if mf61 else gz) + k.QDZ4 * gz * gz)
        et = _polyp(dfz, k.et)
        if k.et_g:
            g2pi = k.et_g2pi if k.et_gc[1] is None else _lin(gz, k.et_gc) * _TWO_PI
            et = et * (_ONE + g2pi * np.arctan(bt * ct * at))
        et = np.minimum(et, _ONE)
        shf = shy + _safe_div_fast(svy, kya, kya_tiny)
        ar = a + shf
        br = k.br0 + k.br1 * by
        gzr = gz * k.LKZC if mf61 else gz
        dr = fz * k.dr_c * (V[DR0] + V[DR1] * gzr + V[DR2] * gzr * np.abs(gzr))
        if not combined:
            t0 = dt * _cos_mf(bt, ct, et, at, k.et_zero, k.ct_one) * cos_a
            mzr0 = dr * _cos_atan(br * ar) * cos_a
            return fx0, fy0, -t0 * fy0 + mzr0

        # ---- longitudinal force, combined slip (4.E50-4.E57)
        bxa = k.bxa
        bxa = (bxa[0] if bxa[1] is None else bxa[0] + bxa[1] * (gs * gs)) * (ca[1, ...] if ca.ndim > 1 else ca[1])
        exa = k.exa if k.exa is not None else np.minimum(V[EXA], _ONE)
        gxa = _cos_mf(bxa, k.RCX1, exa, a + k.shxa, k.exa_zero, k.rcx_one)
        if k.shxa_on:
            gxa = gxa / _cos_mf(bxa, k.RCX1, exa, k.shxa, k.exa_zero, k.rcx_one)
        fx = np.maximum(gxa, _ZERO) * fx0

        # ---- lateral force, combined slip (4.E58-4.E67)
        shyk = V[SHYK]
        byk = k.byk
        byk = (byk[0] if byk[1] is None else byk[0] + byk[1] * (gs * gs)) * (ca[2, ...] if ca.ndim > 1 else ca[2])
        eyk = k.eyk if k.eyk is not None else np.minimum(V[EYK], _ONE)
        gyk = _cos_mf(byk, k.RCY1, eyk, kappa + shyk, k.eyk_zero, k.rcy_one)
        if k.shyk_on:
            gyk = gyk / _cos_mf(byk, k.RCY1, eyk, shyk, k.eyk_zero, k.rcy_one)
        if k.svyk:
            dvyk = dy * (V[DVYK] + k.RVY3 * gs) * (ca[3, ...] if ca.ndim > 1 else ca[3])
            svyk = dvyk * np.sin(k.RVY5 * np.arctan(k.RVY6 * kappa))
            if k.LVYKA is not None:
                svyk = svyk * k.LVYKA
            fy = np.maximum(gyk, _ZERO) * fy0 + svyk
            fy_s = fy - svyk
        else:
            fy = fy_s = np.maximum(gyk, _ZERO) * fy0 + _ZERO

        # ---- aligning moment, combined slip (4.E71-4.E78)
        ratio2 = _safe_div_fast(kxk, kya, kya_tiny) ** 2 * (kappa * kappa)
        ateq = np.sqrt(at * at + ratio2) * np.sign(at)
        areq = np.sqrt(ar * ar + ratio2) * np.sign(ar)
        t = dt * _cos_mf(bt, ct, et, ateq, k.et_zero, k.ct_one) * cos_a
        mzr = dr * _cos_atan(br * areq) * cos_a
        s = k.s_c * (_lin(fy, k.s_fy) + V[S_G] * gs)
        mz = mzr - t * fy_s + s * fx
        return fx, fy, mz

    def _evaluate_parallel(self, fz, kappa, alpha_w, gamma, combined):
        """:meth:`_evaluate` on large inputs split into contiguous chunks evaluated by a thread pool (numpy
        releases the GIL inside its ufuncs); small inputs are evaluated directly."""
        n = fz.size
        workers = min(_THREADS, n // _CHUNK_MIN)
        if workers < 2:
            return self._evaluate(fz, kappa, alpha_w, gamma, combined=combined)
        shape = fz.shape
        flat = [np.ascontiguousarray(x).reshape(-1) for x in (fz, kappa, alpha_w, gamma)]
        bounds = np.linspace(0, n, workers + 1).astype(int)
        pieces = [[x[lo:hi] for x in flat] for lo, hi in zip(bounds[:-1], bounds[1:])]
        results = list(_pool().map(lambda args: self._evaluate(*args, combined=combined), pieces))
        return tuple(np.concatenate([np.broadcast_to(r[i], piece[0].shape) for r, piece in zip(results, pieces)])
                     .reshape(shape) for i in range(3))

    def _mirror(self, side):
        """(m, uniform) for ``side``: the mirror factor m = +1 (the measured side) or -1 per wheel, as a float
        or an array of side's own shape (cached for the small side arrays the solvers pass every call), and
        m's value when every wheel has the same one (else None)."""
        if type(side) is not int and type(side) is not float:
            side = np.asarray(side, dtype=float)
            if side.ndim:
                if self.tyreside == "SYMMETRIC":
                    return np.ones(side.shape), 1.0
                key = (side.shape, side.tobytes()) if side.size <= 64 else None
                hit = self._mirrors.get(key) if key is not None else None
                if hit is not None:
                    return hit
                m = np.where(side >= 0, 1.0, -1.0) * self._measured
                uniform = float(m.flat[0]) if np.all(m == m.flat[0]) else None
                if key is not None:
                    if len(self._mirrors) >= 256:
                        self._mirrors.clear()
                    m.setflags(write=False)
                    self._mirrors[key] = (m, uniform)
                return m, uniform
            side = float(side)
        if self.tyreside == "SYMMETRIC":
            return 1.0, 1.0
        m = (1.0 if side >= 0 else -1.0) * self._measured
        return m, m

    # -- public: ISO-W -----------------------------------------------------------------------------
    def forces_iso_w(self, fz, kappa, alpha_w, gamma=0.0, side=1, combined=True):
        """Fx, Fy, Mz in the .tir file's ISO-W axes (alpha_w = ISO-W slip angle), mirrored for ``side``
        (+1 left wheel, -1 right wheel) when it differs from TYRESIDE.  ``combined=False`` gives the pure-slip
        Fx0(kappa), Fy0(alpha), Mz0(alpha)."""
        return self._forces(fz, kappa, alpha_w, gamma, side, combined, 1.0)

    def _forces(self, fz, kappa, alpha, gamma, side, combined, alpha_sign):
        """:meth:`forces_iso_w` of ``alpha_W = alpha_sign * alpha``.

        The inputs are copied into one (4, ...) block (loads, slip ratios, mirrored slip angles and
        inclinations), which one comparison checks against the validity ranges; when every wheel is loaded
        and inside them (the usual case) the clipping, its bookkeeping and the load scaling are identities
        and are skipped, otherwise each input is clipped and counted as before.

        When :func:`lapsim.jit.enabled`, the compiled kernel (:func:`lapsim.tires.mf52_jit.forces`) evaluates
        the same, per element; this numpy code is the path under :func:`lapsim.jit.disabled` or without
        numba."""
        if _jit.enabled():
            return (_KERNEL or _kernel()).forces(self, fz, kappa, alpha, gamma, side, combined, alpha_sign)
        fz = np.asarray(fz, dtype=float)
        kappa = np.asarray(kappa, dtype=float)
        alpha = np.asarray(alpha, dtype=float)
        gamma = np.asarray(gamma, dtype=float)
        m, uniform = self._mirror(side)
        shape = fz.shape
        m_shape = () if uniform is not None and type(m) is float else m.shape
        if not (kappa.shape == shape and alpha.shape == shape and gamma.shape == shape
                and _fits(m_shape, shape)):
            shape = np.broadcast_shapes(shape, kappa.shape, alpha.shape, gamma.shape, m_shape)
        k = self._plan
        x = np.empty((4,) + shape)
        x0, x1, x2, x3 = x[0, ...], x[1, ...], x[2, ...], x[3, ...]
        np.copyto(x0, fz)
        np.copyto(x1, kappa)
        if uniform is not None:
            ma = uniform * alpha_sign
            if ma == 1.0:
                np.copyto(x2, alpha)
            else:
                np.negative(alpha, out=x2)
            if uniform == 1.0:
                np.copyto(x3, gamma)
            else:
                np.negative(gamma, out=x3)
        else:
            np.multiply(alpha, m if alpha_sign == 1.0 else -m, out=x2)
            np.multiply(gamma, m, out=x3)
        lo, hi = k.bounds.get(len(shape), (None, None))
        if lo is None:
            lo, hi = k.bounds[len(shape)] = (k.lo.reshape((4,) + (1,) * len(shape)),
                                             k.hi.reshape((4,) + (1,) * len(shape)))
        n = x0.size
        if np.count_nonzero(np.logical_and(x >= lo, x <= hi)) == 4 * n:
            # loaded and in range everywhere: fz_c = fz, nothing clipped or counted, Fz/Fz_c = 1
            if n >= 2 * _CHUNK_MIN:
                fx, fy, mz = self._evaluate_parallel(x0, x1, x2, x3, combined)
            else:
                fx, fy, mz = self._evaluate(x0, x1, x2, x3, combined)
            if uniform == 1.0:
                return fx, fy, mz
            if uniform == -1.0:                    # m * x = -x exactly
                return fx, np.negative(fy), np.negative(mz)
            return fx, m * fy, m * mz
        p = self.p
        fz_c, loaded = self._clip_fz(x0)
        k_c = self._clip(x1, p["KPUMIN"], p["KPUMAX"], "kappa")
        a_c = self._clip(x2, p["ALPMIN"], p["ALPMAX"], "alpha")
        g_c = self._clip(x3, p["CAMMIN"], p["CAMMAX"], "gamma")
        fx, fy, mz = self._evaluate_parallel(fz_c, k_c, a_c, g_c, combined)
        scale = np.where(loaded, x0 / fz_c, 0.0)
        return fx * scale, m * fy * scale, m * mz * scale

    # -- public: lapsim convention -----------------------------------------------------------------
    def forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        return self._forces(fz, kappa, alpha, gamma, side, True, -1.0)

    def pure_forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        """Pure-slip Fx0(kappa), Fy0(alpha), Mz0(alpha) in the lapsim convention."""
        return self._forces(fz, kappa, alpha, gamma, side, False, -1.0)

    def _peak_inputs(self, fz, gamma):
        fz, gamma = np.broadcast_arrays(np.asarray(fz, dtype=float), np.asarray(gamma, dtype=float))
        p = self.p
        fz_c, loaded = self._clip_fz(fz, count=False)
        g_c = np.clip(gamma, p["CAMMIN"], p["CAMMAX"])
        fz0 = p["FNOMIN"] * p["LFZO"]
        return fz, fz_c, loaded, g_c, (fz_c - fz0) / fz0

    def _mu_pair(self, fz, gamma):
        """Signed (μx, μy) at loads ``fz`` and inclinations ``gamma`` (broadcast), kept for the last few distinct
        inputs (compared bit for bit): the solvers ask for μx and μy, of the front and the rear tire, at the same
        loads.  Elementwise, so the inputs are not broadcast first."""
        fz, gamma = np.asarray(fz, dtype=float), np.asarray(gamma, dtype=float)
        key = (fz.shape, fz.tobytes(), gamma.shape, gamma.tobytes())
        pair = self._mus.get(key)
        if pair is None:
            p = self.p
            fz_c, _ = self._clip_fz(fz, count=False)
            pair = self._mu_signed(fz_c, np.clip(gamma, p["CAMMIN"], p["CAMMAX"]))
            if len(self._mus) >= 8:
                self._mus.clear()
            self._mus[key] = pair
        return pair

    def mu_x(self, fz, gamma=0.0):
        return np.abs(self._mu_pair(fz, gamma)[0])

    def slip_range(self):
        """The .tir file's fitted slips: |alpha| <= min(-ALPMIN, ALPMAX) (the file's alpha_W = -alpha, and the data
        are mirrored for the other side, so the smaller half-range holds on both), KPUMIN <= kappa <= KPUMAX."""
        p = self.p
        return (float(min(-p["ALPMIN"], p["ALPMAX"])), float(p["KPUMIN"]), float(p["KPUMAX"]))

    def mu_y(self, fz, gamma=0.0):
        return np.abs(self._mu_pair(fz, gamma)[1])

    def longitudinal_stiffness(self, fz, gamma=0.0):
        fz, fz_c, loaded, _, dfz = self._peak_inputs(fz, gamma)
        return np.where(loaded, self._longitudinal_stiffness(fz_c, dfz) * fz / fz_c, 0.0)

    def cornering_stiffness(self, fz, gamma=0.0):
        fz, fz_c, loaded, g_c, dfz = self._peak_inputs(fz, gamma)
        _, gy, _, _ = self._gammas(np.sin(g_c))
        return np.where(loaded, -self._lateral_stiffness(fz_c, dfz, gy) * fz / fz_c, 0.0)

    def peak_slip_ratio(self, fz, gamma=0.0):
        """Driving-side slip ratio of the pure-slip Fx0 peak, from the curve's own origin (shifts ignored)."""
        p = self.p
        _, fz_c, _, g_c, dfz = self._peak_inputs(fz, gamma)
        gx, _, _, _ = self._gammas(np.sin(g_c))
        cx = p["PCX1"] * p["LCX"]
        dx = (p["PDX1"] + p["PDX2"] * dfz) * (1.0 - p["PDX3"] * gx * gx) * p["LMUX"] * fz_c
        bx = _safe_div(self._longitudinal_stiffness(fz_c, dfz), cx * dx)
        ex = np.minimum((p["PEX1"] + p["PEX2"] * dfz + p["PEX3"] * dfz * dfz) * (1.0 - p["PEX4"]) * p["LEX"], 1.0)
        u = _peak_x(np.broadcast_to(cx, ex.shape), ex)
        return np.minimum(u / np.abs(bx), p["KPUMAX"])

    def peak_slip_angle(self, fz, gamma=0.0):
        """Slip angle (rad, > 0 in lapsim terms) of the pure-slip Fy0 peak, from the curve's own origin.

        Positive lapsim alpha is negative alpha_W, so the E_y branch with sgn(alpha_y) = -1 is used."""
        p = self.p
        _, fz_c, _, g_c, dfz = self._peak_inputs(fz, gamma)
        _, gy, _, _ = self._gammas(np.sin(g_c))
        cy = p["PCY1"] * p["LCY"]
        dy = (p["PDY1"] + p["PDY2"] * dfz) * (1.0 - p["PDY3"] * gy * gy) * p["LMUY"] * fz_c
        by = _safe_div(self._lateral_stiffness(fz_c, dfz, gy), cy * dy)
        ey = np.minimum((p["PEY1"] + p["PEY2"] * dfz)
                        * (1.0 + p["PEY5"] * gy * gy + (p["PEY3"] + p["PEY4"] * gy)) * p["LEY"], 1.0)
        u = _peak_x(np.broadcast_to(cy, ey.shape), ey)
        return np.minimum(np.arctan(u / np.abs(by)), max(-p["ALPMIN"], p["ALPMAX"]))
