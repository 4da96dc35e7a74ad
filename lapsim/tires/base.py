"""The one interface every tire model implements.

Sign convention at this interface (the *lapsim vehicle convention*; stated once, here):

* Axes: ISO 8855 / ISO-W at the contact patch: x forward along the wheel heading, y to the left, z up.
* ``kappa`` (slip ratio) = (omega*R_e - Vx)/|Vx|: positive when driving, -1 for a locked wheel.
* ``alpha`` (slip angle, rad) = wheel heading minus the direction of the wheel-centre velocity
  (alpha = delta - atan(v_y_wheel/v_x_wheel)).  **Positive alpha gives positive (leftward) Fy.**
  The .tir files' ISO-W/TYDEX slip angle is alpha_W = -alpha; the MF implementation converts,
  nothing else in lapsim ever sees alpha_W.
* ``gamma`` (inclination angle to the road, rad), ISO sign: positive is a rotation about +x, i.e.
  the top of the wheel leaning to the vehicle's right.  (So negative *camber* is positive gamma on a
  left wheel and negative gamma on a right wheel.)
* ``side``: +1 for a wheel on the left of the car, -1 on the right.  A model whose data were measured
  on one side (TYRESIDE) mirrors itself for the other side (Fy, Mz odd; Fx even).
* Outputs ``fx``, ``fy`` (N) and ``mz`` (N*m) in that same contact-patch frame: fy > 0 to the left,
  mz > 0 counter-clockwise seen from above.
* ``fz`` (N) >= 0; a wheel with fz <= 0 carries no force (all outputs 0).

All methods take numpy arrays of any broadcastable shapes and return arrays of the broadcast shape.
"""

from __future__ import annotations

import abc

import numpy as np


class Tire(abc.ABC):
    """Abstract steady-state tire model (see the module docstring for the sign convention)."""

    #: Unloaded radius (m), or None when the model has none.
    unloaded_radius: float | None = None
    #: The model's row layout in the compiled kernels (:func:`lapsim.tires.tire_jit.pack`): "magic_formula",
    #: "friction", "fiala", "linear"; None: no kernel.
    kernel_model: str | None = None

    @abc.abstractmethod
    def forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        """Combined-slip steady-state forces: returns ``(fx, fy, mz)`` arrays."""

    @abc.abstractmethod
    def mu_x(self, fz, gamma=0.0):
        """Peak longitudinal friction coefficient max|Fx0|/Fz at pure slip (closed form, no root-finding)."""

    @abc.abstractmethod
    def mu_y(self, fz, gamma=0.0):
        """Peak lateral friction coefficient max|Fy0|/Fz at pure slip (closed form, no root-finding)."""

    @abc.abstractmethod
    def peak_slip_ratio(self, fz, gamma=0.0):
        """Slip ratio (>0, driving) at which pure-slip |Fx0| peaks."""

    @abc.abstractmethod
    def peak_slip_angle(self, fz, gamma=0.0):
        """Slip angle (rad, >0) at which pure-slip |Fy0| peaks."""

    @abc.abstractmethod
    def cornering_stiffness(self, fz, gamma=0.0):
        """dFy/dalpha at alpha = 0, kappa = 0 (N/rad, > 0 in the lapsim convention)."""

    @abc.abstractmethod
    def longitudinal_stiffness(self, fz, gamma=0.0):
        """dFx/dkappa at kappa = 0, alpha = 0 (N per unit slip ratio)."""

    def slip_range(self):
        """The slips the model's data cover, ``(alpha_max, kappa_min, kappa_max)`` (rad, slip ratio): |alpha| <=
        alpha_max and kappa_min <= kappa <= kappa_max.  Models fitted to measurements (Magic Formula) return
        their file's validity range; analytic ones (friction, Fiala, linear) have none: (inf, -inf, inf).  The
        steady-state solvers use it with their own physical bounds (``steady_state.validity_errors``)."""
        return (float("inf"), float("-inf"), float("inf"))

    #: Messages of reading the model's data (a Magic Formula file's unknown keys, ...); none for analytic tires.
    load_notes: tuple = ()

    def clip_notes(self, counts: dict) -> list[str]:
        """The notes of clip counts ``{kind: n}`` of this tire (:mod:`lapsim.tires.clips`; only models with a
        validity range clip)."""
        return [f"{type(self).__name__}: {n} input(s) clipped ({kind})" for kind, n in sorted(counts.items())]

    @staticmethod
    def _loaded(fz):
        """Boolean mask of wheels that carry load (fz > 0)."""
        return np.asarray(fz) > 0.0
