"""Linear tire: Fy = Cα·α, Fx = Cκ·κ (no saturation, no aligning moment, no camber effect).

The tire of the textbook linear bicycle model (Milliken & Milliken, *Race Car Vehicle Dynamics*, ch. 5;
Gillespie, *Fundamentals of Vehicle Dynamics*, ch. 6), used to check the transient model against the analytic
bicycle model in its linear limit.  Sign convention: :mod:`lapsim.tires.base` (positive alpha gives positive
Fy).  The stiffnesses are constants per tire (N/rad and N per unit slip ratio), independent of the load as
long as the wheel is loaded; a wheel with fz <= 0 carries no force.  The friction is unlimited: ``mu_x``,
``mu_y`` and the peak slips are ``inf``.  Symmetric, so ``side`` changes nothing.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.errors import InputError
from lapsim.tires.base import Tire


class LinearTire(Tire):
    """Fy = cornering_stiffness·α, Fx = longitudinal_stiffness·κ (see the module docstring)."""

    kernel_model = "linear"

    def __init__(self, cornering_stiffness: float, longitudinal_stiffness: float):
        for name, value in (("cornering_stiffness", cornering_stiffness),
                            ("longitudinal_stiffness", longitudinal_stiffness)):
            if not (math.isfinite(float(value)) and float(value) > 0.0):
                raise InputError(f"must be a positive number, got {value!r}", key=f"tires.{name}")
        self.c_alpha = float(cornering_stiffness)
        self.c_kappa = float(longitudinal_stiffness)

    def __repr__(self) -> str:
        return f"LinearTire(cornering_stiffness={self.c_alpha:g}, longitudinal_stiffness={self.c_kappa:g})"

    def forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        """Evaluated by the compiled kernel :func:`lapsim.tires.tire_jit.forces` (shared with the trim)."""
        from lapsim.tires import tire_jit

        return tire_jit.forces(self, fz, kappa, alpha, gamma, side)

    def _full(self, fz, gamma, value):
        fz, _ = np.broadcast_arrays(np.asarray(fz, dtype=float), np.asarray(gamma, dtype=float))
        return np.full(fz.shape, value)

    def mu_x(self, fz, gamma=0.0):
        return self._full(fz, gamma, np.inf)

    def mu_y(self, fz, gamma=0.0):
        return self._full(fz, gamma, np.inf)

    def peak_slip_ratio(self, fz, gamma=0.0):
        return self._full(fz, gamma, np.inf)

    def peak_slip_angle(self, fz, gamma=0.0):
        return self._full(fz, gamma, np.inf)

    def cornering_stiffness(self, fz, gamma=0.0):
        return self._full(fz, gamma, self.c_alpha)

    def longitudinal_stiffness(self, fz, gamma=0.0):
        return self._full(fz, gamma, self.c_kappa)
