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


class Illinois:
    """The bracket of the Illinois method (regula falsi with halved stale weights; Dowell & Jarratt, BIT 11,
    1971) for a root search whose evaluations the caller makes (each may be a whole run): a *feasible* end
    (y_f, w_f) with f ≤ 0 and an *infeasible* one (y_i, w_i), f > 0 (or the other sign convention, consistently).

    :meth:`next` is the false-position point y_f − w_f·(y_i − y_f)/(w_i − w_f), the bracket's midpoint where
    that is not strictly inside it (or the weights are equal); :meth:`feasible` / :meth:`infeasible` move one end
    to an evaluated point, halving the other end's weight when the same end moves twice in a row.  The weights
    ``w_f``, ``w_i`` are the ends' values as the method has scaled them; the caller's stopping test reads the
    ends and weights it needs."""

    __slots__ = ("y_f", "w_f", "y_i", "w_i", "side")

    def __init__(self, y_f: float, f_f: float, y_i: float, f_i: float):
        self.y_f, self.w_f, self.y_i, self.w_i = y_f, f_f, y_i, f_i
        self.side = 0

    def next(self) -> float:
        y_f, y_i = self.y_f, self.y_i
        y = y_f - self.w_f * (y_i - y_f) / (self.w_i - self.w_f) if self.w_i != self.w_f else y_i
        if not (min(y_f, y_i) < y < max(y_f, y_i)):
            y = 0.5 * (y_f + y_i)
        return y

    def feasible(self, y: float, f: float) -> None:
        self.y_f, self.w_f = y, f
        if self.side == -1:
            self.w_i *= 0.5
        self.side = -1

    def infeasible(self, y: float, f: float) -> None:
        self.y_i, self.w_i = y, f
        if self.side == 1:
            self.w_f *= 0.5
        self.side = 1
