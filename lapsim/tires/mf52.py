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
polynomials into negative mu).  Every clipping is counted per kind, into the log of the open
:func:`lapsim.tires.clips.recording` block, from which the result that made the call takes its notes
(:meth:`clip_notes` words them).  A wheel with ``Fz <= 0`` carries no force.

**One implementation.**  The equations are evaluated by the compiled kernel :mod:`lapsim.tires.mf52_jit`, per
element (``LAPSIM_JIT=0`` runs its source as Python); the derivative kernel :mod:`lapsim.tires.mf52_d_jit`
is built on the same value path (``mf52_jit._evaluate`` carries the partials along its own operations).  This module holds the coefficients, the validity ranges, the mirroring and
the peak (μ, stiffness, peak-slip) helpers.
"""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path

import numpy as np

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

#: The transient coefficients kept for the relaxation lengths (lapsim.tires.relaxation); not used in steady state.
RELAXATION_KEYS = ("PTX1", "PTX2", "PTX3", "PTY1", "PTY2")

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

_KERNEL = None


def _kernel():
    """:mod:`lapsim.tires.mf52_jit` (imported on first use; the compiled extension, or its source under
    ``LAPSIM_JIT=0``)."""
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


def _safe_div(num, den):
    den = np.where(np.abs(den) < _EPS, np.where(den < 0, -_EPS, _EPS), den)
    return num / den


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

    kernel_model = "magic_formula"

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
            import difflib

            def hinted(key):
                close = difflib.get_close_matches(key, list(p), n=1, cutoff=0.8)
                return f"{key} (did you mean {close[0]}?)" if close else key

            self._load_warnings.append(f"{self.source or 'coefficients'}: ignored unknown keys: "
                                       + ", ".join(hinted(k) for k in sorted(unknown)))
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
        self.vertical_damping = values.get("VERTICAL_DAMPING") if isinstance(
            values.get("VERTICAL_DAMPING"), float) else None
        self.nominal_load = p["FNOMIN"]
        #: the transient coefficients of the file (PAC2002 relaxation lengths; lapsim.tires.relaxation)
        self.relaxation_coefficients = {k: float(values[k]) for k in RELAXATION_KEYS
                                        if isinstance(values.get(k), (int, float))}
        self._mirrors: dict = {}
        self._mus: dict = {}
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
    @property
    def load_notes(self) -> tuple:
        """The messages of reading the coefficients (unknown keys, pressure, sign changes of mu)."""
        return tuple(self._load_warnings)

    def clip_notes(self, counts: dict) -> list[str]:
        """The notes of clip ``counts`` ``{kind: n}`` (:mod:`lapsim.tires.clips`), one per kind, sorted."""
        msgs = []
        p = self.p
        ranges = {"fz_low": f"Fz below FZMIN={p['FZMIN']:g} N (evaluated at FZMIN, forces scaled with Fz)",
                  "fz_high": f"Fz above FZMAX={p['FZMAX']:g} N (evaluated at FZMAX, forces scaled with Fz)",
                  "kappa": f"slip ratio outside KPUMIN..KPUMAX={p['KPUMIN']:g}..{p['KPUMAX']:g} (clipped)",
                  "alpha": f"slip angle outside ALPMIN..ALPMAX={p['ALPMIN']:g}..{p['ALPMAX']:g} rad (clipped)",
                  "gamma": f"inclination outside CAMMIN..CAMMAX={p['CAMMIN']:g}..{p['CAMMAX']:g} rad (clipped)"}
        for kind, n in sorted(counts.items()):
            msgs.append(f"{self.source or 'magic formula tire'}: {n} input(s) with {ranges[kind]}")
        return msgs

    def _clip_fz(self, fz):
        """Loads clipped to the validity range (unloaded wheels at FNOMIN) and the loaded mask, for the peak
        helpers (the force kernel clips and counts on its own)."""
        p = self.p
        loaded = fz > 0.0
        lo = max(p["FZMIN"], 1e-6 * p["FNOMIN"])
        fz_c = np.clip(np.where(loaded, fz, p["FNOMIN"]), lo, p["FZMAX"])
        return fz_c, loaded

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

        Evaluated per element by the kernel (:func:`lapsim.tires.mf52_jit.forces`), the one implementation of
        the Magic Formula: inputs outside the file's validity ranges are clipped (and counted,
        :mod:`lapsim.tires.clips`), a wheel with Fz <= 0 carries nothing, and forces at a clipped load are scaled
        with Fz / Fz_clipped."""
        return (_KERNEL or _kernel()).forces(self, fz, kappa, alpha, gamma, side, combined, alpha_sign)

    # -- public: lapsim convention -----------------------------------------------------------------
    def forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        return self._forces(fz, kappa, alpha, gamma, side, True, -1.0)

    def pure_forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        """Pure-slip Fx0(kappa), Fy0(alpha), Mz0(alpha) in the lapsim convention."""
        return self._forces(fz, kappa, alpha, gamma, side, False, -1.0)

    def _peak_inputs(self, fz, gamma):
        fz, gamma = np.broadcast_arrays(np.asarray(fz, dtype=float), np.asarray(gamma, dtype=float))
        p = self.p
        fz_c, loaded = self._clip_fz(fz)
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
            fz_c, _ = self._clip_fz(fz)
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
