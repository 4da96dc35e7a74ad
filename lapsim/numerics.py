"""Small vectorised numerical kernels shared by the models."""

from __future__ import annotations

import numpy as np

#: np.arange(n, dtype=float) per n, for :func:`linspace` (read-only: callers get copies)
_RAMPS: dict = {}


def linspace(start, stop, num: int) -> np.ndarray:
    """``np.linspace(start, stop, num)`` for real scalars (float64, num ≥ 2), bit for bit: numpy's own steps
    (arange · (stop − start)/(num − 1) + start, the last value set to stop; the denormal-step branch too) without
    its argument handling (~10 µs a call; sweeps call it several times per variant)."""
    num = int(num)
    if num < 2:
        return np.linspace(start, stop, num)
    start, stop = float(start), float(stop)
    ramp = _RAMPS.get(num)
    if ramp is None:
        ramp = _RAMPS[num] = np.arange(num, dtype=float)
        ramp.flags.writeable = False
    delta = stop - start
    div = num - 1
    step = delta / div
    if step == 0:
        y = ramp / div
        y *= delta
    else:
        y = ramp * step
    y += start
    y[-1] = stop
    return y


def linspace_rows(start: float, stops: np.ndarray, num: int) -> np.ndarray:
    """``np.stack([linspace(start, s, num) for s in stops])``, bit for bit (each row's steps as there)."""
    stops = np.asarray(stops, dtype=float)
    if num < 2 or stops.ndim != 1:
        return np.stack([linspace(start, s, num) for s in stops])
    start = float(start)
    div = num - 1
    delta = stops - start
    step = delta / div
    ramp = np.arange(num, dtype=float)
    y = ramp[None, :] * step[:, None]
    zero = step == 0
    if zero.any():
        y[zero] = (ramp / div)[None, :] * delta[zero][:, None]
    y += start
    y[:, -1] = stops
    return y


def secant_root_below_cap(resid, cap, slope, iters: int, tol: float):
    """Smallest root of a convex increasing ``resid`` in [0, cap], element by element.

    Elements with ``resid(cap) <= 0`` return ``cap`` (the cap binds); the others start a secant iteration at the
    cap with a first step of ``resid(cap)/slope`` and stop when every step is below ``tol·(1 + |a|)`` or after
    ``iters`` iterations.  Convexity makes the secant from above monotone (no overshoot past the smallest root).
    Used by the traction limit (:mod:`lapsim.vehicle.powertrain`) and the braking limit (:mod:`lapsim.vehicle.brakes`).
    """
    g0 = resid(cap)
    below = g0 > 0.0  # the root lies below the cap
    a0 = cap
    a1 = cap - np.where(below, g0, 0.0) / slope
    g1 = resid(a1)
    for _ in range(iters):
        den = g1 - g0
        ok = below & (np.abs(den) > 0.0)
        a2 = np.where(ok, a1 - g1 * (a1 - a0) / np.where(ok, den, 1.0), a1)
        step = np.abs(a2 - a1)
        a0, g0, a1 = a1, g1, a2
        if not np.any(step > tol * (1.0 + np.abs(a1))):
            break
        g1 = resid(a1)
    return np.where(below, a1, cap)


def bilinear(xs: np.ndarray, ys: np.ndarray, table: np.ndarray, x, y):
    """The table z(x, y) at ``x``, ``y`` (arrays broadcast): bilinear between its points, held beyond its edges.

    xs (a,) and ys (b,) strictly increasing (one point: constant along that axis), table (a, b)."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    x = np.clip(x, xs[0], xs[-1])
    y = np.clip(y, ys[0], ys[-1])
    i = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, max(xs.size - 2, 0))
    j = np.clip(np.searchsorted(ys, y, side="right") - 1, 0, max(ys.size - 2, 0))
    if xs.size == 1:
        fx, i1 = np.zeros_like(x), i
    else:
        fx, i1 = (x - xs[i]) / (xs[i + 1] - xs[i]), i + 1
    if ys.size == 1:
        fy, j1 = np.zeros_like(y), j
    else:
        fy, j1 = (y - ys[j]) / (ys[j + 1] - ys[j]), j + 1
    return ((1 - fx) * (1 - fy) * table[i, j] + fx * (1 - fy) * table[i1, j] + (1 - fx) * fy * table[i, j1]
            + fx * fy * table[i1, j1])
