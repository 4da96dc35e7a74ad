"""Resampling of measured paths with a smoothing spline, and seed 001's three-point-circle curvature.

Measured tracks (centreline CSV, cone maps) are point clouds with position noise of centimetres to decimetres.
Curvature is a second derivative: a finite-difference estimate on such points -- such as seed 001's eq. 7, the
circle through three consecutive points -- amplifies the noise by ~1/ds^2 and gives a curvature trace whose peaks are
noise, not corners.  lapsim therefore fits a parametric smoothing spline (``scipy.interpolate.splprep``, quintic,
periodic for closed tracks) through the points with a smoothing budget of ``smoothing`` metres RMS deviation, and
takes positions, heading and the analytic curvature of the spline, resampled at equal arc-length steps of at most
``mesh``.  ``docs/track-file.md`` reports the measurement behind this choice.

The budget should match the data's noise: any budget spends itself, so a clean path smoothed with a few centimetres
is bent by a few centimetres where that lowers the spline's roughness most -- at a hairpin's entry, raising its peak
curvature (a clean clothoid hairpin at 0.5 m: +5 % with 2 cm, +2.3 % with 1 mm).  :func:`noise_estimate` measures
the noise from the points themselves and :func:`auto_smoothing` turns it into the default budget (0, an
interpolating spline, for clean data).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Spline degree: quintic, so the curvature (2nd derivative) is C2 and the QSS speed trace has no kinks from it.
SPLINE_DEGREE = 5
#: Dense evaluation points per output interval for the arc-length table.
_OVERSAMPLE = 8
#: Order of the divided differences of :func:`noise_estimate`: they vanish on any polynomial of lower degree, so a
#: smooth path contributes ~ h^6 |r^(6)| (below 0.1 mm for 0.5 m points on a 4 m hairpin, ~3 mm for 2.5 m points on
#: a 5 m one) and the noise dominates.
NOISE_ORDER = 6
#: Median of a chi-square variable with one degree of freedom (median(z^2) for z ~ N(0, 1)).
_CHI2_MEDIAN = 0.454936423119572
#: A noise estimate below this [m] is clean data (rounding of exact coordinates): the spline interpolates (a
#: budget this small is below FITPACK's resolution, which then returns garbage).
CLEAN_NOISE_M = 1e-5


@dataclass(frozen=True)
class Resampled:
    """A smoothed path at equal arc-length steps.  Closed paths repeat the first node at the end."""

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature_node: np.ndarray
    #: Spline curvature at each interval's midpoint, shape (n-1,).
    curvature_interval: np.ndarray
    #: Raw-point values interpolated to the nodes, one array per input channel.
    channels: tuple


def chord_parameter(x: np.ndarray, y: np.ndarray, closed: bool) -> np.ndarray:
    """Cumulative chord length of the points (with the closing chord appended for a closed path)."""
    if closed:
        x = np.append(x, x[0])
        y = np.append(y, y[0])
    return np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))))


def noise_estimate(x, y, closed: bool) -> float:
    """Position noise [m] (1 sigma, normal to the path) of ordered points, from the points alone.

    Each run of ``NOISE_ORDER + 1`` consecutive points gives the divided difference of order ``NOISE_ORDER`` of x and
    y over the chord parameter (:func:`chord_parameter`; wrapped on a closed path), which is zero for any polynomial
    path of lower degree, so what remains is noise.  Its component normal to the run's chord, divided by the
    norm of the difference weights, is one sample of the normal noise (N(0, sigma^2) for independent noise; the
    noise along the path only moves the points along it, which the chord parameter absorbs and the spline does not
    need to smooth).  The estimate is the median of those samples' squares over the path, scaled to a variance, so
    a few corners with large differences (points much sparser than the corner radius) do not count.  Exact for
    clean data up to rounding; for Gaussian noise of 2 cm on 0.5 m points of a hairpin it gives 1.9 cm.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = x.size
    m = min(NOISE_ORDER, n - 1)
    if m < 2:
        return 0.0
    u = chord_parameter(x, y, closed)
    if closed:
        wrap = np.arange(n + m) % n
        uu = np.concatenate((u[:-1], u[:m] + u[-1]))
        xx, yy = x[wrap], y[wrap]
    else:
        uu, xx, yy = u, x, y
    win = np.lib.stride_tricks.sliding_window_view
    U, X, Y = win(uu, m + 1), win(xx, m + 1), win(yy, m + 1)
    w = np.ones(U.shape)
    for j in range(m + 1):
        for k in range(m + 1):
            if k != j:
                w[:, j] /= U[:, j] - U[:, k]
    w /= np.sqrt(np.sum(w * w, axis=1))[:, None]
    tx, ty = X[:, -1] - X[:, 0], Y[:, -1] - Y[:, 0]
    chord = np.hypot(tx, ty)
    ok = chord > 0
    r = (np.sum(w * Y, axis=1) * tx - np.sum(w * X, axis=1) * ty)[ok] / chord[ok]
    if r.size == 0:
        return 0.0
    return float(math.sqrt(np.median(r * r) / _CHI2_MEDIAN))


def auto_smoothing(noise: float) -> float:
    """Default smoothing budget [m] of measured points with :func:`noise_estimate` ``noise``: the noise itself (the
    smoothing spline's classic choice s = N sigma^2), or 0 (interpolate) below :data:`CLEAN_NOISE_M`."""
    return float(noise) if noise >= CLEAN_NOISE_M else 0.0


def smooth_resample(x, y, *, closed: bool, mesh: float, smoothing: float, channels=()) -> Resampled:
    """Fit a smoothing spline through points ``(x, y)`` [m] and resample it every <= ``mesh`` metres.

    Parameters
    ----------
    x, y : (N,) arrays of ordered points; a closed path must not repeat its first point.
    closed : periodic spline, output ends on its first node.
    mesh : target spacing [m]; the output has ``ceil(L / mesh)`` equal intervals.
    smoothing : allowed RMS distance of the spline from the points [m] (splprep ``s = N * smoothing**2``);
        0 interpolates the points exactly.
    channels : sequence of (N,) arrays (e.g. track widths) carried to the output nodes by linear interpolation
        in the chord parameter.
    """
    from scipy.interpolate import splev, splprep

    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    u = chord_parameter(x, y, closed)
    if closed:
        xs, ys = np.append(x, x[0]), np.append(y, y[0])
    else:
        xs, ys = x, y
    # Duplicate points (zero chords) break splprep; the caller has removed them.
    k = min(SPLINE_DEGREE, xs.size - 1 - (1 if closed else 0))
    tck, _ = splprep([xs, ys], u=u, s=xs.size * smoothing ** 2, k=k, per=1 if closed else 0, quiet=2)
    u_end = u[-1]
    # arc-length table on a dense parameter grid (Simpson would be overkill: the grid is 8x the mesh)
    dense_n = max(64, int(math.ceil(u_end / mesh)) * _OVERSAMPLE)
    ud = np.linspace(0.0, u_end, dense_n + 1)
    dx, dy = splev(ud, tck, der=1)
    speed = np.hypot(dx, dy)
    sd = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(ud))))
    length = sd[-1]
    n_int = max(1, int(math.ceil(length / mesh - 1e-9)))
    s = np.linspace(0.0, length, n_int + 1)
    s_mid = 0.5 * (s[1:] + s[:-1])
    u_nodes = np.interp(s, sd, ud)
    u_mid = np.interp(s_mid, sd, ud)
    px, py = splev(u_nodes, tck)
    d1x, d1y = splev(u_nodes, tck, der=1)
    d2x, d2y = splev(u_nodes, tck, der=2)
    k_node = _curvature(d1x, d1y, d2x, d2y)
    m1x, m1y = splev(u_mid, tck, der=1)
    m2x, m2y = splev(u_mid, tck, der=2)
    k_int = _curvature(m1x, m1y, m2x, m2y)
    heading = np.unwrap(np.arctan2(d1y, d1x))
    px, py = np.asarray(px), np.asarray(py)
    if closed:  # make the closing node exact
        px[-1], py[-1] = px[0], py[0]
        k_node[-1] = k_node[0] = 0.5 * (k_node[0] + k_node[-1])
    out_channels = []
    for ch in channels:
        ch = np.asarray(ch, dtype=float)
        if closed:
            ch = np.append(ch, ch[0])
        out_channels.append(np.interp(u_nodes, u, ch))
    return Resampled(s=s, x=px, y=py, heading=heading, curvature_node=k_node, curvature_interval=k_int,
                     channels=tuple(out_channels))


def _curvature(d1x, d1y, d2x, d2y) -> np.ndarray:
    """Signed curvature of a parametric curve from its first and second derivatives (left positive)."""
    d1x, d1y, d2x, d2y = (np.asarray(a, dtype=float) for a in (d1x, d1y, d2x, d2y))
    return (d1x * d2y - d1y * d2x) / np.hypot(d1x, d1y) ** 3


def three_point_curvature(x, y, closed: bool) -> np.ndarray:
    """Signed curvature of the circle through each point and its two neighbours (seed 001 eq. 7).

    Seed 001 writes it as R = a / (2 sin P) with a the chord opposite the middle point; equivalently
    kappa = 4 * area / (a*b*c) (Menger curvature), signed here by the turn direction (left positive).
    Open paths copy the neighbouring value to the two end points.  Kept for comparison (see the module docstring).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if closed:
        xp, yp = np.concatenate(([x[-1]], x, [x[0]])), np.concatenate(([y[-1]], y, [y[0]]))
    else:
        xp, yp = x, y
    ax, ay = xp[1:-1] - xp[:-2], yp[1:-1] - yp[:-2]
    bx, by = xp[2:] - xp[1:-1], yp[2:] - yp[1:-1]
    cross = ax * by - ay * bx
    a = np.hypot(ax, ay)
    b = np.hypot(bx, by)
    c = np.hypot(xp[2:] - xp[:-2], yp[2:] - yp[:-2])
    k = 2.0 * cross / (a * b * c)
    if closed:
        return k
    return np.concatenate(([k[0]], k, [k[-1]]))
