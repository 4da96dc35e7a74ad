"""Fiala brush tire as in ADAMS/Tire and Project Chrono (``ChFialaTire``), in the lapsim convention (``base.py``).

Parameters: ``C_a`` = cornering_stiffness (N/rad), ``C_k`` = longitudinal_stiffness (N per unit slip),
``mu_s`` = mu_static, ``mu_k`` = mu_sliding, optional tire ``width`` (m, only for the aligning moment).

Equations (comprehensive slip ``S = min(1, sqrt(kappa^2 + tan^2 alpha))``)::

    mu = mu_s - (mu_s - mu_k) * S                                   friction blends with combined slip

    kappa_c = mu Fz / (2 C_k)                                       longitudinal: elastic below kappa_c
    Fx = C_k kappa                                  |kappa| <= kappa_c
    Fx = sgn(kappa) (mu Fz - (mu Fz)^2 / (4 |kappa| C_k))   otherwise

    alpha_c = atan(3 mu Fz / C_a)                                   lateral: elastic below alpha_c
    H  = 1 - C_a |tan alpha| / (3 mu Fz)
    Fy = sgn(alpha) mu Fz (1 - H^3)                 |alpha| <= alpha_c
    Fy = sgn(alpha) mu Fz                           otherwise
    Mz = -sgn(alpha) 2 mu Fz width (1 - H) H^3      |alpha| <= alpha_c, else 0   (0 without a width)

Fx and Fy are computed from their own slips (the model couples them only through mu), exactly as ADAMS does;
there is no camber effect and the model is symmetric (``side`` changes nothing).  ADAMS writes Fy with the
opposite sign because of its slip-angle sign; in lapsim positive alpha gives positive Fy and a restoring
(negative) Mz.

The peaks ``mu_x``, ``mu_y`` and the slips at the peaks are max over a fixed grid of 401 slips
(|kappa| <= 1, |alpha| <= 60 deg) refined by a fixed parabola step: vectorised, no root finding.  With
``mu_s == mu_k`` they are exact: ``mu_y = mu``, peak at ``alpha_c``, and ``mu_x`` is the value at kappa = 1.

The force equations are evaluated by the compiled kernel :mod:`lapsim.tires.tire_jit`, the one implementation the
trim kernels use too; this class holds the parameters and the peaks.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.errors import InputError
from lapsim.tires.base import Tire

_GRID_N = 401


def _positive(name, value):
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise InputError(f"must be a positive number, got {value!r}", key=name)
    return value


class FialaTire(Tire):
    """Fiala tire (equations in the module docstring)."""

    kernel_model = "fiala"

    def __init__(self, cornering_stiffness: float, longitudinal_stiffness: float, mu_static: float,
                 mu_sliding: float | None = None, width: float | None = None,
                 unloaded_radius: float | None = None):
        self.c_alpha = _positive("cornering_stiffness", cornering_stiffness)
        self.c_kappa = _positive("longitudinal_stiffness", longitudinal_stiffness)
        self.mu_s = _positive("mu_static", mu_static)
        self.mu_k = self.mu_s if mu_sliding is None else _positive("mu_sliding", mu_sliding)
        self.width = None if width is None else _positive("width", width)
        self.unloaded_radius = None if unloaded_radius is None else float(unloaded_radius)

    def __repr__(self) -> str:
        return (f"FialaTire(cornering_stiffness={self.c_alpha}, longitudinal_stiffness={self.c_kappa}, "
                f"mu_static={self.mu_s}, mu_sliding={self.mu_k})")

    def forces(self, fz, kappa, alpha, gamma=0.0, side=1):
        """Evaluated by the compiled kernel :func:`lapsim.tires.tire_jit.forces` (the one implementation of the
        equations of the module docstring, shared with the steady-state trim)."""
        from lapsim.tires import tire_jit

        return tire_jit.forces(self, fz, kappa, alpha, gamma, side)

    # -- peaks on a fixed grid ---------------------------------------------------------------------
    def _peak(self, fz, gamma, lateral):
        fz, _ = np.broadcast_arrays(np.asarray(fz, dtype=float), np.asarray(gamma, dtype=float))
        fzp = np.maximum(fz, 1e-9)[..., None]
        # pure slip: the forces at kappa = 0 (lateral) or alpha = 0 (mu then follows the one slip)
        if lateral:
            grid = np.linspace(0.0, math.radians(60.0), _GRID_N)
            f = self.forces(fzp, 0.0, grid)[1] / fzp
        else:
            grid = np.linspace(0.0, 1.0, _GRID_N)
            f = self.forces(fzp, grid, 0.0)[0] / fzp
        i = np.clip(np.argmax(f, axis=-1), 1, _GRID_N - 2)
        y0, y1, y2 = (np.take_along_axis(f, (i + d)[..., None], axis=-1)[..., 0] for d in (-1, 0, 1))
        den = y0 - 2.0 * y1 + y2
        with np.errstate(divide="ignore", invalid="ignore"):
            shift = np.where(den < 0, 0.5 * (y0 - y2) / den, 0.0)
        shift = np.clip(shift, -1.0, 1.0)
        step = grid[1] - grid[0]
        x = grid[i] + shift * step
        peak = np.maximum(f.max(axis=-1), y1 - 0.25 * (y0 - y2) * shift)
        exact = self.mu_s == self.mu_k
        if exact and lateral:
            x = np.arctan(3.0 * self.mu_s * fz / self.c_alpha)
            peak = np.full(fz.shape, self.mu_s)
        elif exact:
            x = np.ones(fz.shape)
            peak = self.forces(fz, 1.0, 0.0)[0] / np.maximum(fz, 1e-9)
        return peak, x

    def mu_x(self, fz, gamma=0.0):
        return self._peak(fz, gamma, lateral=False)[0]

    def mu_y(self, fz, gamma=0.0):
        return self._peak(fz, gamma, lateral=True)[0]

    def peak_slip_ratio(self, fz, gamma=0.0):
        return self._peak(fz, gamma, lateral=False)[1]

    def peak_slip_angle(self, fz, gamma=0.0):
        return self._peak(fz, gamma, lateral=True)[1]

    def cornering_stiffness(self, fz, gamma=0.0):
        fz, _ = np.broadcast_arrays(np.asarray(fz, dtype=float), np.asarray(gamma, dtype=float))
        return np.where(fz > 0, self.c_alpha, 0.0)

    def longitudinal_stiffness(self, fz, gamma=0.0):
        fz, _ = np.broadcast_arrays(np.asarray(fz, dtype=float), np.asarray(gamma, dtype=float))
        return np.where(fz > 0, self.c_kappa, 0.0)
