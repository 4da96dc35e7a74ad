"""The GGV envelopes the point-mass QSS reads, and their kernel form.

* :class:`GGVGrid` -- the tabulated envelope the car's GGV is built into (:func:`lapsim.solvers.ggv.build_ggv`,
  its producer) and :mod:`lapsim.solvers.qss` drives laps on;
* :class:`ConstantGGV` -- the closed-form friction ellipse (tests, studies of a point mass);
* :func:`kernel_envelope` -- the packed parameter vector of either for the kernels of :mod:`lapsim.solvers.qss_jit`,
  :func:`kernel_form` -- any other envelope tabulated into a GGVGrid for them, :func:`evaluate` -- the vectorised
  look-ups of both types (the kernels are the one implementation of the envelope equations).

GGV protocol (all in m/s^2, arrays broadcast): ``ay_max(v)``, ``ax_max(v, ay)``, ``ax_min(v, ay)`` (|ay| beyond
``ay_max(v)`` is treated as |ay| = ay_max(v)), ``v_top`` (m/s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lapsim.constants import G
from lapsim.solvers import qss_jit

#: Default top speed of a closed-form envelope [m/s] (no power limit: only caps the cornering limit on straights).
DEFAULT_V_TOP = 100.0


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
    #: What the build could not certify, one line each (e.g. speeds whose ay_max may be the lower of two humps of
    #: the trim branch: docs/physics-cornering.md, "Branches with two humps"); the events add them to their notes.
    notes: tuple = ()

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

    # -- vectorised protocol (the kernel look-ups of lapsim.solvers.qss_jit) -------------------------------
    def ay_max(self, v):
        """Lateral limit [m/s^2] at speed ``v``: linear in speed (``np.interp``'s formula and edge rules)."""
        return evaluate(self, AY_MAX, v)

    def ax_max(self, v, ay):
        """Largest longitudinal acceleration [m/s^2] at speed ``v`` and lateral acceleration ``ay``: bilinear in v
        and the level |ay| / ay_max(v) (clipped to [0, 1]); speeds outside the grid use the end rows."""
        return evaluate(self, AX_MAX, v, ay)

    def ax_min(self, v, ay):
        """Most negative longitudinal acceleration (<= 0) [m/s^2] at ``v`` and ``ay``."""
        return evaluate(self, AX_MIN, v, ay)

    def as_long(self) -> dict:
        """Long-format columns (one row per speed x level): speed_mps, ay_mps2, ax_max_mps2, ax_min_mps2."""
        ay = self.ay_max_table[:, None] * self.levels[None, :]
        return {"speed_mps": np.repeat(self.speed, self.levels.size), "ay_mps2": ay.ravel(),
                "ax_max_mps2": self.ax_max_table.ravel(), "ax_min_mps2": self.ax_min_table.ravel()}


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
        """mu g [m/s^2] at every speed."""
        return evaluate(self, AY_MAX, v)

    def ax_max(self, v, ay):
        """mu_x g sqrt(1 - (ay / (mu g))^2) [m/s^2] (0 beyond the ellipse), capped at ``ax_drive``."""
        return evaluate(self, AX_MAX, v, ay)

    def ax_min(self, v, ay):
        """-mu_x g sqrt(1 - (ay / (mu g))^2) [m/s^2] (0 beyond the ellipse)."""
        return evaluate(self, AX_MIN, v, ay)


#: what :func:`evaluate` returns (the ``which`` argument of :func:`lapsim.solvers.qss_jit.envelope_table`)
AX_MAX, AX_MIN, AY_MAX = 0, 1, 2
#: speeds [0, v_top] an envelope other than a GGVGrid or ConstantGGV is tabulated on (:func:`kernel_form`) ...
SAMPLED_SPEEDS = 201
#: ... and normalised lateral levels
SAMPLED_LEVELS = 21


def evaluate(ggv, which: int, v, ay=0.0):
    """``ax_max`` / ``ax_min`` / ``ay_max`` (``which``) of a :class:`GGVGrid` or :class:`ConstantGGV` at the
    broadcast (v, ay) by the kernel :func:`lapsim.solvers.qss_jit.envelope_table`: an array of the broadcast shape,
    a numpy float for scalars (NaN in, NaN out)."""
    v, ay = np.broadcast_arrays(np.asarray(v, dtype=np.float64), np.asarray(ay, dtype=np.float64))
    out = np.empty(v.shape)
    qss_jit.envelope_table(flat_f64(v), flat_f64(ay), kernel_envelope(ggv), which, out.reshape(-1))
    return out if out.ndim else out[()]


def kernel_form(ggv, v_top: float):
    """The envelope the QSS kernels read for ``ggv``: a :class:`GGVGrid` or :class:`ConstantGGV` itself; any other
    envelope (the protocol in the module docstring; subclasses too, whose methods may differ) tabulated into a
    :class:`GGVGrid` of :data:`SAMPLED_SPEEDS` speeds on [0, ``v_top``] x :data:`SAMPLED_LEVELS` levels
    (:meth:`GGVGrid.from_ggv`), so that the cornering limit and the passes read the same table.  Linear
    interpolation of a smooth envelope: errors O(h^2) in the speed step h (docs/track-file.md)."""
    kind = type(ggv)
    if kind is GGVGrid or kind is ConstantGGV:
        return ggv
    return GGVGrid.from_ggv(ggv, np.linspace(0.0, float(v_top), SAMPLED_SPEEDS), SAMPLED_LEVELS)


def kernel_envelope(ggv) -> np.ndarray:
    """The packed parameter vector (:data:`lapsim.solvers.qss_jit.LAYOUT`) of a :class:`GGVGrid` (its tables;
    packed once per grid) or a :class:`ConstantGGV` (its constants); TypeError for anything else
    (:func:`kernel_form` first)."""
    if isinstance(ggv, GGVGrid):
        pack = ggv.__dict__.get("_kernel_pack")
        if pack is None:
            pack = qss_jit.pack_grid(ggv)
            object.__setattr__(ggv, "_kernel_pack", pack)  # derived from read-only arrays: valid for its life
        return pack
    if isinstance(ggv, ConstantGGV):
        return qss_jit.pack_ellipse(ggv)
    raise TypeError(f"no kernel form of a {type(ggv).__name__} envelope (lapsim.solvers.envelope.kernel_form)")


def flat_f64(a) -> np.ndarray:
    """A contiguous 1-d float64 view (or copy) of ``a`` (the kernels' array arguments; read-only is fine)."""
    return np.ascontiguousarray(a, dtype=np.float64).ravel()
