"""Load-sensitive friction tire: a friction ellipse with a smooth slip curve.

The simplest tire that still behaves like one, and the one whose peaks are known in closed form, so
solvers can be checked against hand calculations.  Sign convention: :mod:`lapsim.tires.base`.  The equations
below are evaluated by the compiled kernel :mod:`lapsim.tires.tire_jit` (forces and mu(Fz)), the one
implementation the trim kernels use too; this class holds the parameters.

**Friction coefficient** (separately for x and y, each with its own ``mu0``)::

    mu_lin(Fz) = mu0 + k * (Fz - Fz0)                    k = load_sensitivity (1/N), Fz0 = reference_load

The peak force ``P(Fz) = mu_lin(Fz) * Fz`` is a parabola in Fz.  For ``k < 0`` it has its maximum at
``dP/dFz = mu0 - k*Fz0 + 2*k*Fz = 0``, i.e.::

    Fz* = (k*Fz0 - mu0) / (2*k)

Above ``Fz*`` a real tire does not lose force with more load, so the model holds the peak force
constant there: ``mu(Fz) = P(Fz*) / Fz`` for ``Fz > Fz*``.  Hence ``mu(Fz)*Fz`` never decreases with load
and ``mu >= P(Fz*)/Fz > 0``.  For ``k > 0`` the peak force already rises with load wherever ``mu_lin >= 0``;
``mu`` is clipped at 0 so it is never negative.  With ``k = 0`` the peak is exactly ``mu0 * Fz``.

**Slip curve** (normalised slip ``s = slip / slip_peak``, ``f`` applied to the magnitude)::

    f(s) = 1.5*s - 0.5*s**3     for |s| <= 1   (odd cubic, f(1) = 1, f'(1) = 0)
    f(s) = sign(s)              for |s| >  1   (stays at the peak: no fall-off)

so the curve is C1, rises monotonically from 0 to the peak ``mu*Fz`` reached exactly at ``slip_peak``
and stays there.  The slope at zero slip is ``1.5 * mu * Fz / slip_peak``.

**Combined slip** (friction ellipse on normalised slips)::

    rho = sqrt((kappa/kappa_p)**2 + (alpha/alpha_p)**2)
    g(rho) = f(rho)/rho = 1.5 - 0.5*rho**2 (rho <= 1),  1/rho (rho > 1)
    Fx = mu_x*Fz * g(rho) * kappa/kappa_p,   Fy = mu_y*Fz * g(rho) * alpha/alpha_p

At ``alpha = 0`` (or ``kappa = 0``) this is exactly the pure-slip curve; once ``rho >= 1`` the force lies
on the ellipse ``(Fx/(mu_x Fz))**2 + (Fy/(mu_y Fz))**2 = 1``.  The model has no aligning moment
(``mz = 0``), no camber effect, and is symmetric, so ``side`` changes nothing.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.errors import InputError
from lapsim.tires.base import Tire

#: Default slip angle (deg) at which the friction tire reaches its lateral peak.
DEFAULT_PEAK_SLIP_ANGLE_DEG = 8.0
#: Default slip ratio at which the friction tire reaches its longitudinal peak.
DEFAULT_PEAK_SLIP_RATIO = 0.10
#: Slope of the normalised slip curve at zero slip, f'(0).
SLOPE_AT_ZERO = 1.5


def _positive(name: str, value) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise InputError(f"must be a positive number, got {value!r}", key=name)
    return value


class FrictionTire(Tire):
    """Friction-ellipse tire with load-sensitive mu and a C1 cubic slip curve (equations: module docstring).

    Parameters
    ----------
    mu_x, mu_y : float
        Peak friction coefficients at ``reference_load`` (-).
    load_sensitivity : float
        ``k`` in ``mu = mu0 + k (Fz - Fz0)`` (1/N); usually negative (mu falls with load).
    reference_load : float
        ``Fz0`` (N).
    peak_slip_angle_deg : float
        Slip angle at which |Fy| reaches its peak (deg).
    peak_slip_ratio : float
        Slip ratio at which |Fx| reaches its peak (-).
    unloaded_radius : float or None
        Radius (m), informational.
    """

    kernel_model = "friction"

    def __init__(self, mu_x: float, mu_y: float, load_sensitivity: float = 0.0,
                 reference_load: float = 1000.0,
                 peak_slip_angle_deg: float = DEFAULT_PEAK_SLIP_ANGLE_DEG,
                 peak_slip_ratio: float = DEFAULT_PEAK_SLIP_RATIO,
                 unloaded_radius: float | None = None):
        self.mu_x0 = _positive("mu_x", mu_x)
        self.mu_y0 = _positive("mu_y", mu_y)
        self.load_sensitivity = float(load_sensitivity)
        if not math.isfinite(self.load_sensitivity):
            raise InputError(f"must be a finite number, got {load_sensitivity!r}", key="load_sensitivity")
        self.reference_load = _positive("reference_load", reference_load)
        self.peak_slip_angle_deg = _positive("peak_slip_angle_deg", peak_slip_angle_deg)
        self.peak_slip_ratio_value = _positive("peak_slip_ratio", peak_slip_ratio)
        self.alpha_peak = math.radians(self.peak_slip_angle_deg)
        self.unloaded_radius = None if unloaded_radius is None else float(unloaded_radius)

    def __repr__(self) -> str:
        return (f"FrictionTire(mu_x={self.mu_x0}, mu_y={self.mu_y0}, load_sensitivity={self.load_sensitivity}, "
                f"reference_load={self.reference_load}, peak_slip_angle_deg={self.peak_slip_angle_deg}, "
                f"peak_slip_ratio={self.peak_slip_ratio_value})")

    # -- peaks -------------------------------------------------------------------------------------
    def mu_x(self, fz, gamma=0.0):
        from lapsim.tires import tire_jit

        fz, _ = np.broadcast_arrays(np.asarray(fz, dtype=float), np.asarray(gamma, dtype=float))
        return tire_jit.friction_mu(self, fz, lateral=False)

    def mu_y(self, fz, gamma=0.0):
        from lapsim.tires import tire_jit

        fz, _ = np.broadcast_arrays(np.asarray(fz, dtype=float), np.asarray(gamma, dtype=float))
        return tire_jit.friction_mu(self, fz, lateral=True)

    def peak_slip_ratio(self, fz, gamma=0.0):
        shape = np.broadcast_shapes(np.shape(fz), np.shape(gamma))
        return np.full(shape, self.peak_slip_ratio_value)

    def peak_slip_angle(self, fz, gamma=0.0):
        shape = np.broadcast_shapes(np.shape(fz), np.shape(gamma))
        return np.full(shape, self.alpha_peak)

    def cornering_stiffness(self, fz, gamma=0.0):
        fz = np.maximum(np.asarray(fz, dtype=float), 0.0)
        return SLOPE_AT_ZERO * self.mu_y(fz, gamma) * fz / self.alpha_peak

    def longitudinal_stiffness(self, fz, gamma=0.0):
        fz = np.maximum(np.asarray(fz, dtype=float), 0.0)
        return SLOPE_AT_ZERO * self.mu_x(fz, gamma) * fz / self.peak_slip_ratio_value

    # -- forces ----------------------------------------------------------------------------------------
    def forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        """Evaluated by the compiled kernel :func:`lapsim.tires.tire_jit.forces` (the one implementation of the
        equations of the module docstring, shared with the steady-state trim)."""
        from lapsim.tires import tire_jit

        return tire_jit.forces(self, fz, kappa, alpha, gamma, side)
