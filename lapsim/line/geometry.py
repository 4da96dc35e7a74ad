"""Geometry of a path offset along the centreline normals: points, discrete curvature and its Jacobian.

A racing line is the centreline moved sideways by ``n_i`` metres along the left unit normal at each mesh node::

    P_i = C_i + n_i * N_i,      N_i = (-sin h_i, cos h_i)      (h_i: centreline heading, n > 0 = left)

Its curvature at node i is the signed curvature of the circle through P_{i-1}, P_i, P_{i+1} (the Menger
curvature, seed 001 eq. 7)::

    a = P_i - P_{i-1},  b = P_{i+1} - P_i,  c = a + b,   kappa_i = 2 (a x b) / (|a| |b| |c|)

It is second-order accurate on smooth paths, exact on arcs whatever the spacing, and it is a *geometric* quantity:
it does not depend on how the nodes are spaced along the line, which is what lets the line keep the centreline's
node indices (no resampling) and still carry the curvature the optimiser saw.

Every formula here is written so that reflecting the track in the x axis (y -> -y, heading -> -heading, n -> -n)
reproduces the results bit for bit with the signs flipped: only products, sums and sign-symmetric functions of
the inputs are used (sin is evaluated as sign(h) sin|h|), never a branch on a sign.

Closed circuits: the node layout repeats the first node as the last (``lapsim.track.types``); here the ``m = n-1``
distinct nodes are used with periodic neighbours and the last node is appended again as a copy of the first.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def normals(circuit) -> tuple[np.ndarray, np.ndarray]:
    """Left unit normals (Nx, Ny) of the centreline at its nodes, from the heading, exactly mirror-symmetric."""
    h = np.asarray(circuit.heading, dtype=float)
    sin_h = np.sign(h) * np.sin(np.abs(h))     # odd in h bit for bit (libm sin need not be)
    return -sin_h, np.cos(np.abs(h))


def distinct(circuit) -> int:
    """Number of distinct nodes (the optimisation variables): n - 1 for a closed circuit, n for an open one."""
    return circuit.n - 1 if circuit.closed else circuit.n


def offset_points(circuit, offsets, nrm=None) -> tuple[np.ndarray, np.ndarray]:
    """Points of the offset path at the distinct nodes (see :func:`distinct`) for ``offsets`` at those nodes."""
    m = distinct(circuit)
    nx, ny = normals(circuit) if nrm is None else nrm
    n = np.asarray(offsets, dtype=float)
    return circuit.x[:m] + n * nx[:m], circuit.y[:m] + n * ny[:m]


def triples(m: int, closed: bool):
    """Indices (prev, cur, next) of the nodes that carry a curvature: all m nodes (periodic) or the interior."""
    if closed:
        cur = np.arange(m)
        return (cur - 1) % m, cur, (cur + 1) % m
    cur = np.arange(1, m - 1)
    return cur - 1, cur, cur + 1


def menger(px, py, closed: bool, with_gradient: bool = False):
    """Signed three-point curvature at each node that has two neighbours, with the node weights.

    Parameters
    ----------
    px, py : (m,) point coordinates [m] (closed paths: distinct nodes, no repeated first point).
    closed : periodic neighbours (m curvature values) or interior nodes only (m - 2 values).
    with_gradient : also return the gradients of kappa with respect to the three points.

    Returns ``(idx, kappa, weight)`` -- ``idx = (prev, cur, next)`` index arrays, ``kappa`` [1/m] and ``weight`` =
    (|a| + |b|)/2 [m], the length of path the node stands for -- and, with ``with_gradient``, ``(g_prev, g_cur,
    g_next)``, each a pair (d kappa/dx, d kappa/dy) of arrays [1/m^2].
    """
    ip, ic, inx = triples(px.size, closed)
    ax, ay = px[ic] - px[ip], py[ic] - py[ip]
    bx, by = px[inx] - px[ic], py[inx] - py[ic]
    cx, cy = ax + bx, ay + by
    la, lb, lc = np.hypot(ax, ay), np.hypot(bx, by), np.hypot(cx, cy)
    cross = ax * by - ay * bx
    two_over_d = 2.0 / (la * lb * lc)
    kappa = cross * two_over_d
    weight = 0.5 * (la + lb)
    if not with_gradient:
        return (ip, ic, inx), kappa, weight
    # kappa = 2 X / D, X = a x b, D = |a||b||c|, c = a + b:
    # dkappa/da = (2/D) (b_y, -b_x) - kappa (a/|a|^2 + c/|c|^2),  dkappa/db = (2/D) (-a_y, a_x) - kappa (b/|b|^2 + c/|c|^2)
    ia2, ib2, ic2 = 1.0 / (la * la), 1.0 / (lb * lb), 1.0 / (lc * lc)
    gax = two_over_d * by - kappa * (ax * ia2 + cx * ic2)
    gay = -two_over_d * bx - kappa * (ay * ia2 + cy * ic2)
    gbx = -two_over_d * ay - kappa * (bx * ib2 + cx * ic2)
    gby = two_over_d * ax - kappa * (by * ib2 + cy * ic2)
    # a = P_i - P_{i-1}, b = P_{i+1} - P_i
    grads = ((-gax, -gay), (gax - gbx, gay - gby), (gbx, gby))
    # weight = (|a| + |b|)/2: d/da = a/(2|a|), d/db = b/(2|b|)
    wax, way, wbx, wby = 0.5 * ax / la, 0.5 * ay / la, 0.5 * bx / lb, 0.5 * by / lb
    wgrads = ((-wax, -way), (wax - wbx, way - wby), (wbx, wby))
    return (ip, ic, inx), kappa, weight, grads, wgrads


def curvature_jacobian(circuit, offsets, nrm=None):
    """Residuals r_k = sqrt(w_k) kappa_k of the curvature objective (sum r_k^2 = sum w_k kappa_k^2) and their
    sparse Jacobian with respect to the offsets.

    Returns ``(kappa, weight, residual, J)``: kappa (r,) [1/m] and weight (r,) [m] as in :func:`menger`, the
    residuals (r,) [1/sqrt(m)] and J a ``scipy.sparse.csr_matrix`` (r, m), J[k, j] = d r_k / d n_j
    = sqrt(w_k) d kappa_k/d n_j + kappa_k / (2 sqrt(w_k)) d w_k / d n_j (three non-zeros per row).
    """
    nrm = normals(circuit) if nrm is None else nrm
    m = distinct(circuit)
    px, py = offset_points(circuit, offsets, nrm)
    idx, kappa, weight, grads, wgrads = menger(px, py, circuit.closed, with_gradient=True)
    nx, ny = nrm[0][:m], nrm[1][:m]
    sw = np.sqrt(weight)
    half_k_over_sw = 0.5 * kappa / sw
    rows = np.arange(kappa.size)
    data, cols = [], []
    for col, (gx, gy), (hx, hy) in zip(idx, grads, wgrads):
        data.append(sw * (gx * nx[col] + gy * ny[col]) + half_k_over_sw * (hx * nx[col] + hy * ny[col]))
        cols.append(col)
    jac = sp.csr_matrix((np.concatenate(data), (np.tile(rows, 3), np.concatenate(cols))), shape=(kappa.size, m))
    return kappa, weight, sw * kappa, jac


def node_curvature(px, py, closed: bool) -> np.ndarray:
    """Curvature at every distinct node: periodic, or with the end nodes copying their neighbour (open)."""
    _, kappa, _ = menger(px, py, closed)
    if closed:
        return kappa
    return np.concatenate((kappa[:1], kappa, kappa[-1:]))


def turning_heading(px, py, closed: bool, heading0: float) -> np.ndarray:
    """Heading of the polyline at its nodes [rad], continuous, built from the turning angles.

    Chord j's direction is the first chord's ``atan2`` plus the sum of the turning angles atan2(a x b, a . b) before
    it, shifted by a multiple of 2 pi to lie near ``heading0``; a node's heading is the mean of its two chords
    (one-sided at open ends).  Closed paths: ``px, py`` include the repeated closing node.
    """
    dx, dy = np.diff(px), np.diff(py)
    turn = np.arctan2(dx[:-1] * dy[1:] - dy[:-1] * dx[1:], dx[:-1] * dx[1:] + dy[:-1] * dy[1:])
    first = np.arctan2(dy[0], dx[0])
    first += 2.0 * np.pi * np.round((heading0 - first) / (2.0 * np.pi))
    chord = first + np.concatenate(([0.0], np.cumsum(turn)))
    h = np.empty(px.size)
    h[1:-1] = 0.5 * (chord[1:] + chord[:-1])
    if closed:
        last_turn = np.arctan2(dx[-1] * dy[0] - dy[-1] * dx[0], dx[-1] * dx[0] + dy[-1] * dy[0])
        h[0] = chord[0] - 0.5 * last_turn
        h[-1] = chord[-1] + 0.5 * last_turn
    else:
        h[0], h[-1] = chord[0], chord[-1]
    return h
