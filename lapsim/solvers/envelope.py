"""The GGV envelopes the point-mass QSS reads, and their kernel form.

* :class:`GGVGrid` -- the tabulated envelope the car's GGV is built into (:func:`lapsim.solvers.ggv.build_ggv`,
  its producer) and :mod:`lapsim.solvers.qss` drives laps on;
* :class:`ConstantGGV` -- the closed-form friction ellipse (tests, studies of a point mass);
* :func:`kernel_envelope` -- the packed parameter vector of either for the kernels of :mod:`lapsim.solvers.qss_jit`.

GGV protocol (all in m/s^2, arrays broadcast): ``ay_max(v)``, ``ax_max(v, ay)``, ``ax_min(v, ay)`` (|ay| beyond
``ay_max(v)`` is treated as |ay| = ay_max(v)), ``v_top`` (m/s), optionally ``scalar_functions()``.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from lapsim.constants import G

#: Default top speed of a closed-form envelope [m/s] (no power limit: only caps the cornering limit on straights).
DEFAULT_V_TOP = 100.0
#: GGVGrid.ax_max / ax_min on this many points or more use the compiled table look-up when the kernels are enabled.
_TABLE_JIT_MIN = 16


@dataclass(frozen=True, eq=False)
class GGVGrid:
    """Tabulated GGV: a speed grid x normalised lateral levels, linearly interpolated.

    Row ``i`` holds the envelope at ``speed[i]``: ``ay_max[i]`` and, at the lateral accelerations
    ``|ay| = levels[j] * ay_max[i]`` (``levels`` from 0 to 1), ``ax_max[i, j]`` and ``ax_min[i, j]``.
    Interpolation is linear in speed and in the normalised level |ay|/ay_max(v), so the envelope's edge is exact
    at every speed.  Speeds outside the grid use the end rows.
    """

    #: Speed grid [m/s], strictly increasing, shape (nv,).
    speed: np.ndarray
    #: Lateral limit at each speed [m/s^2], > 0, shape (nv,).
    ay_max_table: np.ndarray
    #: Longitudinal limits [m/s^2], shape (nv, nl); ax_min <= 0.
    ax_max_table: np.ndarray
    ax_min_table: np.ndarray
    #: Normalised lateral levels |ay|/ay_max, 0 = levels[0] < ... < levels[-1] = 1, shape (nl,).
    levels: np.ndarray

    def __post_init__(self):
        for name in ("speed", "ay_max_table", "ax_max_table", "ax_min_table", "levels"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        # (the checks use the array methods: np.any/np.all add ~3 µs a call, a sweep builds a grid per variant)
        sp, lv = self.speed, self.levels
        nv, nl = sp.size, lv.size
        if nv < 2 or (sp[1:] - sp[:-1] <= 0).any():  # np.diff's subtraction, without its ~5 µs of overhead
            raise ValueError("GGVGrid.speed must have >= 2 strictly increasing values")
        if nl < 2 or lv[0] != 0.0 or lv[-1] != 1.0 or (lv[1:] - lv[:-1] <= 0).any():
            raise ValueError("GGVGrid.levels must increase strictly from 0 to 1")
        if self.ay_max_table.shape != (nv,) or (self.ay_max_table <= 0).any():
            raise ValueError("GGVGrid.ay_max_table must have shape (nv,) and be > 0")
        for name in ("ax_max_table", "ax_min_table"):
            if getattr(self, name).shape != (nv, nl):
                raise ValueError(f"GGVGrid.{name} must have shape ({nv}, {nl})")
        if (self.ax_min_table > 0).any():
            raise ValueError("GGVGrid.ax_min_table must be <= 0")
        if not (np.isfinite(self.ax_max_table).all() and np.isfinite(self.ax_min_table).all()):
            raise ValueError("GGVGrid tables must be finite")

    @classmethod
    def from_ggv(cls, ggv, speed, n_levels: int = 21) -> "GGVGrid":
        """Sample any GGV object (the protocol in the module docstring) on ``speed`` x ``n_levels`` levels."""
        speed = np.asarray(speed, dtype=float)
        levels = np.linspace(0.0, 1.0, n_levels)
        aym = np.asarray(ggv.ay_max(speed), dtype=float) * np.ones_like(speed)
        ay = aym[:, None] * levels[None, :]
        vv = np.broadcast_to(speed[:, None], ay.shape)
        return cls(speed=speed, ay_max_table=aym, ax_max_table=ggv.ax_max(vv, ay),
                   ax_min_table=np.minimum(ggv.ax_min(vv, ay), 0.0), levels=levels)

    @property
    def v_top(self) -> float:
        """Highest tabulated speed [m/s]."""
        return float(self.speed[-1])

    # -- vectorised protocol -------------------------------------------------------------------------------
    def _speed_weights(self, v):
        v = np.clip(np.asarray(v, dtype=float), self.speed[0], self.speed[-1])
        i = np.clip(np.searchsorted(self.speed, v, side="right") - 1, 0, self.speed.size - 2)
        w = (v - self.speed[i]) / (self.speed[i + 1] - self.speed[i])
        return i, w

    def ay_max(self, v):
        """Lateral limit [m/s^2] at speed ``v``."""
        return np.interp(v, self.speed, self.ay_max_table)

    def _table(self, table, v, ay):
        v, ay = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(ay, dtype=float))
        i, w = self._speed_weights(v)
        aym = self.ay_max_table[i] * (1 - w) + self.ay_max_table[i + 1] * w
        r = np.clip(np.abs(ay) / aym, 0.0, 1.0)
        j = np.clip(np.searchsorted(self.levels, r, side="right") - 1, 0, self.levels.size - 2)
        q = (r - self.levels[j]) / (self.levels[j + 1] - self.levels[j])
        lo = table[i, j] * (1 - q) + table[i, j + 1] * q
        hi = table[i + 1, j] * (1 - q) + table[i + 1, j + 1] * q
        return lo * (1 - w) + hi * w

    def _table_jit(self, which, v, ay):
        """:meth:`_table` by the kernel :func:`lapsim.solvers.qss_jit.grid_table` (the same operations element by
        element, bit for bit) for arrays of :data:`_TABLE_JIT_MIN` or more points when the kernels are enabled;
        None otherwise."""
        v, ay = np.asarray(v, dtype=float), np.asarray(ay, dtype=float)
        if max(v.size, ay.size) < _TABLE_JIT_MIN or type(self) is not GGVGrid:
            return None
        kj = jit_kernels()
        if kj is None:
            return None
        v, ay = np.broadcast_arrays(v, ay)
        out = np.empty(v.shape)
        kj.grid_table(flat_f64(v), flat_f64(ay), kernel_envelope(self, kj), which, out.reshape(-1))
        return out

    def ax_max(self, v, ay):
        """Largest longitudinal acceleration [m/s^2] at speed ``v`` and lateral acceleration ``ay``."""
        out = self._table_jit(0, v, ay)
        return self._table(self.ax_max_table, v, ay) if out is None else out

    def ax_min(self, v, ay):
        """Most negative longitudinal acceleration (<= 0) [m/s^2] at ``v`` and ``ay``."""
        out = self._table_jit(1, v, ay)
        return self._table(self.ax_min_table, v, ay) if out is None else out

    def as_long(self) -> dict:
        """Long-format columns (one row per speed x level): speed_mps, ay_mps2, ax_max_mps2, ax_min_mps2."""
        ay = self.ay_max_table[:, None] * self.levels[None, :]
        return {"speed_mps": np.repeat(self.speed, self.levels.size), "ay_mps2": ay.ravel(),
                "ax_max_mps2": self.ax_max_table.ravel(), "ax_min_mps2": self.ax_min_table.ravel()}

    # -- scalar fast path for the sequential QSS loop ----------------------------------------------------
    def scalar_functions(self):
        """``(ax_max_f, ax_min_f)``: plain-float versions of :meth:`ax_max` / :meth:`ax_min` (same results).

        Bilinear lookup on flattened Python lists; a uniform speed grid and uniform levels are indexed directly,
        otherwise by bisection.
        """
        sp = self.speed.tolist()
        aym = self.ay_max_table.tolist()
        daym = np.diff(self.ay_max_table).tolist()
        lev = self.levels.tolist()
        nv, nl = len(sp), len(lev)
        uniform_v = bool(np.allclose(np.diff(self.speed), (sp[-1] - sp[0]) / (nv - 1), rtol=1e-12, atol=0))
        uniform_l = bool(np.allclose(np.diff(self.levels), 1.0 / (nl - 1), rtol=0, atol=1e-12))
        inv_dv = (nv - 1) / (sp[-1] - sp[0])
        inv_dl = float(nl - 1)
        v0, v1, top = sp[0], sp[-1], float(nv - 1)

        def make(table):
            flat = table.ravel().tolist()

            def f(v, ay):
                if uniform_v:
                    x = (v - v0) * inv_dv
                    if x <= 0.0:
                        i, w = 0, 0.0
                    elif x >= top:
                        i, w = nv - 2, 1.0
                    else:
                        i = int(x)
                        w = x - i
                elif v <= v0:
                    i, w = 0, 0.0
                elif v >= v1:
                    i, w = nv - 2, 1.0
                else:
                    i = bisect_right(sp, v) - 1
                    w = (v - sp[i]) / (sp[i + 1] - sp[i])
                r = (ay if ay >= 0.0 else -ay) / (aym[i] + w * daym[i])
                if r >= 1.0:
                    j, q = nl - 2, 1.0
                elif uniform_l:
                    x = r * inv_dl
                    j = int(x)
                    q = x - j
                else:
                    j = bisect_right(lev, r) - 1
                    q = (r - lev[j]) / (lev[j + 1] - lev[j])
                k = i * nl + j
                a = flat[k]
                lo = a + q * (flat[k + 1] - a)
                b = flat[k + nl]
                hi = b + q * (flat[k + nl + 1] - b)
                return lo + w * (hi - lo)

            return f

        return make(self.ax_max_table), make(self.ax_min_table)


@dataclass(frozen=True)
class ConstantGGV:
    """Closed-form friction ellipse: ay_max = mu*g, (ax/(mu_x*g))^2 + (ay/(mu*g))^2 <= 1.

    ``mu_x`` defaults to ``mu`` (friction circle).  ``ax_drive`` optionally caps the driving acceleration
    (a traction- or power-limited car) [m/s^2]; braking always reaches the ellipse.  No aero, no drag, so the
    envelope does not depend on speed; ``v_top`` caps the speed on straights.
    """

    mu: float = 1.0
    g: float = G
    mu_x: float | None = None
    ax_drive: float | None = None
    v_top: float = DEFAULT_V_TOP

    @property
    def _ax(self) -> float:
        return (self.mu if self.mu_x is None else self.mu_x) * self.g

    def ay_max(self, v):
        return np.full_like(np.asarray(v, dtype=float), self.mu * self.g)

    def _edge(self, ay):
        r = np.minimum(np.abs(np.asarray(ay, dtype=float)) / (self.mu * self.g), 1.0)
        return self._ax * np.sqrt(1.0 - r * r)

    def ax_max(self, v, ay):
        a = self._edge(ay) + 0.0 * np.asarray(v, dtype=float)
        return a if self.ax_drive is None else np.minimum(a, self.ax_drive)

    def ax_min(self, v, ay):
        return -self._edge(ay) + 0.0 * np.asarray(v, dtype=float)

    def scalar_functions(self):
        ax = self._ax
        inv = 1.0 / (self.mu * self.g)
        cap = math.inf if self.ax_drive is None else float(self.ax_drive)
        sqrt = math.sqrt

        def fmax(v, ay):
            r = ay * inv
            r2 = r * r
            a = ax * sqrt(1.0 - r2) if r2 < 1.0 else 0.0
            return a if a < cap else cap

        def fmin(v, ay):
            r = ay * inv
            r2 = r * r
            return -ax * sqrt(1.0 - r2) if r2 < 1.0 else 0.0

        return fmax, fmin


def jit_kernels():
    """The kernel module when the compiled kernels are enabled, else None."""
    from lapsim import jit

    if not jit.enabled():
        return None
    from lapsim.solvers import qss_jit

    return qss_jit


def kernel_envelope(ggv, kj):
    """Kernel parameters of an envelope the kernels can evaluate exactly like its ``scalar_functions``: a
    :class:`GGVGrid` (packed once per grid) or a :class:`ConstantGGV`; None for anything else."""
    if type(ggv) is GGVGrid:
        pack = ggv.__dict__.get("_kernel_pack")
        if pack is None:
            pack = kj.pack_grid(ggv)
            object.__setattr__(ggv, "_kernel_pack", pack)  # derived from read-only arrays: valid for its life
        return pack
    if type(ggv) is ConstantGGV:
        return kj.pack_ellipse(ggv)
    return None


def flat_f64(a) -> np.ndarray:
    """A writable contiguous 1-d float64 copy-or-view of ``a`` (one kernel signature for every caller)."""
    a = np.ascontiguousarray(a, dtype=np.float64).ravel()
    return a if a.flags.writeable else a.copy()
