"""Cone map -> ordered centreline points and local track widths.

Steps (all symmetric in left/right, so a mirrored map with the cone colours swapped gives the mirrored centreline):

1. Start point: ``starting_pose_front_wing`` if given, else the centroid of the big orange cones, else of the orange
   cones, else the midpoint of the first listed blue and yellow cones.
2. Each cone row loses its duplicates (cones closer than :data:`SAME_CONE_M` to one kept before: a repeated cone,
   e.g. the first cone repeated at the end of a closed row) and is chained nearest-neighbour from its cone nearest
   the start.  The chain runs in the driving direction: along the start yaw when the pose is given, otherwise so
   that the other row lies on the correct side (yellow to the right of the blue row) at most cones (a vote over the
   whole row, not one step: :func:`side_votes`).  Colours that contradict the driving direction -- the other row on
   the wrong side at more than a third of a row's cones (:data:`CLEAR_VOTE`) -- are an :class:`InputError`; fewer
   such cones add a note (``Circuit.extras["notes"]``, shown with every lap run on the track).  A chain step much
   longer than the row's typical spacing means the row could not be ordered (an :class:`InputError` naming where).
3. Every cone is projected onto the opposite row's polyline; the midpoint of cone and foot point is a centreline
   point, ordered by the mean of the two rows' arc-length fractions at that pair.
4. The caller smooths and resamples those points (:mod:`lapsim.track.smoothing`) and measures the widths as the
   distances from the resampled centreline to the two cone polylines (:func:`edge_distances`).
"""

from __future__ import annotations

import numpy as np

from lapsim.errors import InputError
from lapsim.track.formats import ConeMap

#: A chain step longer than this many times the median step, and longer than MIN_GAP_M, is an ordering failure.
GAP_FACTOR = 4.0
MIN_GAP_M = 10.0
#: Centreline points closer than this to the previous one are dropped (the spline needs distinct points) [m].
MIN_POINT_SPACING_M = 0.2
#: Cones of one row closer than this are one cone (the base of a small FS cone is 0.228 m square: two distinct cones
#: cannot stand closer) [m].
SAME_CONE_M = 0.2
#: The side vote of a row must be at least this clear (share of its cones) to fix a direction or to pass the colour
#: check.
CLEAR_VOTE = 2.0 / 3.0


def start_point(cones: ConeMap) -> tuple[np.ndarray, float | None]:
    """Start position and, when known, start yaw [rad] (see step 1)."""
    if cones.start_pose is not None:
        return np.array(cones.start_pose[:2]), cones.start_pose[2]
    if len(cones.big_orange):
        return cones.big_orange.mean(axis=0), None
    if len(cones.orange):
        return cones.orange.mean(axis=0), None
    return 0.5 * (cones.left[0] + cones.right[0]), None


def unique_cones(row: np.ndarray) -> np.ndarray:
    """The row without repeated cones: a cone closer than :data:`SAME_CONE_M` to one earlier in the list is dropped
    (file order kept)."""
    row = np.asarray(row, dtype=float).reshape(-1, 2)
    if len(row) < 2:
        return row
    d = np.hypot(row[:, None, 0] - row[None, :, 0], row[:, None, 1] - row[None, :, 1])
    keep = np.ones(len(row), dtype=bool)
    for i in range(1, len(row)):
        keep[i] = not np.any(d[i, :i][keep[:i]] < SAME_CONE_M)
    return row[keep]


def order_row(row: np.ndarray, start: np.ndarray, closed: bool) -> np.ndarray:
    """Nearest-neighbour chain of a cone row beginning at the cone nearest ``start`` (direction not yet fixed)."""
    n = len(row)
    d = np.hypot(row[:, None, 0] - row[None, :, 0], row[:, None, 1] - row[None, :, 1])
    np.fill_diagonal(d, np.inf)
    current = int(np.argmin(np.hypot(*(row - start).T)))
    order = [current]
    visited = np.zeros(n, dtype=bool)
    visited[current] = True
    for _ in range(n - 1):
        dist = np.where(visited, np.inf, d[current])
        current = int(np.argmin(dist))
        visited[current] = True
        order.append(current)
    return row[order]


def side_votes(chain: np.ndarray, other: np.ndarray, side: float, closed: bool) -> tuple[int, int]:
    """``(agree, against)``: cones of ``chain`` (in its order) with the nearest cone of the ``other`` row on the
    correct side of the chain's local direction, and on the wrong side.  The correct side of the left (blue) row,
    ``side`` = +1, is the right; of the right (yellow) row, ``side`` = -1, the left.  The local direction at a cone is
    from its predecessor to its successor (one-sided at the ends of an open row)."""
    if closed:
        ahead, behind = np.roll(chain, -1, axis=0), np.roll(chain, 1, axis=0)
    else:
        ahead = np.vstack((chain[1:], chain[-1:]))
        behind = np.vstack((chain[:1], chain[:-1]))
    t = ahead - behind
    near = other[np.argmin(np.hypot(chain[:, None, 0] - other[None, :, 0], chain[:, None, 1] - other[None, :, 1]),
                           axis=1)]
    r = near - chain
    cross = side * (t[:, 0] * r[:, 1] - t[:, 1] * r[:, 0])   # < 0: the other row on the correct side
    return int(np.sum(cross < 0.0)), int(np.sum(cross > 0.0))


def _reverse(chain: np.ndarray, closed: bool) -> np.ndarray:
    """The chain driven the other way (a closed chain keeps its first cone)."""
    return np.concatenate((chain[:1], chain[:0:-1])) if closed else chain[::-1]


def _orient(chain: np.ndarray, other: np.ndarray, yaw: float | None, side: float, closed: bool,
            file=None, key: str = "", notes: list | None = None) -> np.ndarray:
    """The chain in the driving direction (see step 2), or an :class:`InputError` when the colours contradict it;
    a clear vote with some cones against it adds a note to ``notes``."""
    colour, other_colour = ("blue", "yellow") if side > 0 else ("yellow", "blue")
    where, wrong_side = ("right", "left") if side > 0 else ("left", "right")
    if closed and yaw is not None:   # along the start yaw: the start cone's successor lies ahead of its predecessor
        d = chain[1] - chain[-1]
        if d[0] * np.cos(yaw) + d[1] * np.sin(yaw) < 0.0:
            chain = _reverse(chain, closed)
    agree, against = side_votes(chain, other, side, closed)
    votes = agree + against
    if votes == 0:
        return chain
    if closed and yaw is None and against > agree:   # no yaw: the colours give the direction
        chain = _reverse(chain, closed)
        agree, against = against, agree
    if agree < CLEAR_VOTE * votes:
        if closed and yaw is None:
            what = "cannot tell the driving direction from the cone colours"
        else:
            how = ("the starting_pose_front_wing yaw" if yaw is not None else
                   "the start (the row runs away from its cone nearest the start)")
            what = f"the cone colours contradict the driving direction given by {how}"
        raise InputError(f"{what}: the {other_colour} row lies to the {where} of the {colour} row at {agree} of "
                         f"{votes} {colour} cones and to the {wrong_side} at {against}; blue cones (cones_left) "
                         "belong on the left of the driving direction, yellow (cones_right) on the right",
                         file=file, key=key)
    if against and notes is not None:
        place = "" if file is None else f"{file}: "
        notes.append(f"{place}{key}: at {against} of {votes} {colour} cones the nearest {other_colour} cone lies to "
                     f"the {wrong_side} of the driving direction (the wrong side); check those cones' colours")
    return chain


def _check_gaps(chain: np.ndarray, closed: bool, file, key: str) -> None:
    pts = np.vstack((chain, chain[:1])) if closed else chain
    steps = np.hypot(*np.diff(pts, axis=0).T)
    limit = max(GAP_FACTOR * float(np.median(steps)), MIN_GAP_M)
    bad = np.flatnonzero(steps > limit)
    if bad.size:
        i = int(bad[0])
        raise InputError(f"could not order the cone row: a gap of {steps[i]:.1f} m after the cone at "
                         f"({chain[i, 0]:.2f}, {chain[i, 1]:.2f}) (typical spacing {np.median(steps):.1f} m); "
                         "check for missing or misplaced cones", file=file, key=key)


def project(points: np.ndarray, poly: np.ndarray, closed: bool):
    """Nearest points on polyline ``poly`` for each of ``points``.

    Returns (foot (N,2), fraction of the polyline's length at the foot in [0, 1], distance (N,)).
    """
    verts = np.vstack((poly, poly[:1])) if closed else poly
    a = verts[:-1]
    seg = verts[1:] - a
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate(([0.0], np.cumsum(seg_len)))
    rel = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("nmk,mk->nm", rel, seg) / np.maximum(seg_len ** 2, 1e-300), 0.0, 1.0)
    foot = a[None] + t[..., None] * seg[None]
    dist = np.hypot(points[:, None, 0] - foot[..., 0], points[:, None, 1] - foot[..., 1])
    j = np.argmin(dist, axis=1)
    idx = np.arange(len(points))
    frac = (cum[j] + t[idx, j] * seg_len[j]) / cum[-1]
    return foot[idx, j], frac, dist[idx, j]


def centreline_points(cones: ConeMap, closed: bool, file=None, notes: list | None = None) -> np.ndarray:
    """Ordered centreline points (M, 2) between the blue (left) and yellow (right) rows (steps 1-3); colour notes
    (:func:`ordered_rows`) go to ``notes``."""
    for key, row in (("cones_left", cones.left), ("cones_right", cones.right)):
        if len(row) < 3:
            raise InputError(f"needs at least 3 cones, found {len(row)}", file=file, key=key)
    left, right = ordered_rows(cones, closed, file, notes)
    _check_gaps(left, closed, file, "cones_left")
    _check_gaps(right, closed, file, "cones_right")
    # arc-length fraction of each cone along its own row
    own_l = _own_fraction(left, closed)
    own_r = _own_fraction(right, closed)
    foot_r, fr, _ = project(left, right, closed)
    foot_l, fl, _ = project(right, left, closed)
    mids = np.vstack((0.5 * (left + foot_r), 0.5 * (right + foot_l)))
    fa = np.concatenate((own_l, fl))
    fb = np.concatenate((fr, own_r))
    if closed:  # pair fractions on either side of the start/finish seam
        fb = np.where(fb - fa > 0.5, fb - 1.0, np.where(fa - fb > 0.5, fb + 1.0, fb))
        progress = np.mod(0.5 * (fa + fb), 1.0)
    else:
        progress = 0.5 * (fa + fb)
    mids = mids[np.argsort(progress, kind="stable")]
    keep = [0]
    for i in range(1, len(mids)):
        if np.hypot(*(mids[i] - mids[keep[-1]])) >= MIN_POINT_SPACING_M:
            keep.append(i)
    pts = mids[keep]
    if closed and np.hypot(*(pts[-1] - pts[0])) < MIN_POINT_SPACING_M:
        pts = pts[:-1]
    return pts


def _own_fraction(chain: np.ndarray, closed: bool) -> np.ndarray:
    pts = np.vstack((chain, chain[:1])) if closed else chain
    cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))))
    return cum[:len(chain)] / cum[-1]


def ordered_rows(cones: ConeMap, closed: bool, file=None, notes: list | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The two cone rows without duplicates, in driving order (step 2; as used by :func:`centreline_points`).
    Colours that contradict the direction raise :class:`InputError`; a few cones against a clear majority append a
    note to ``notes`` (when given)."""
    start, yaw = start_point(cones)
    left, right = unique_cones(cones.left), unique_cones(cones.right)
    for key, row in (("cones_left", left), ("cones_right", right)):
        if len(row) < 3:
            raise InputError(f"needs at least 3 distinct cones, found {len(row)}", file=file, key=key)
    return (_orient(order_row(left, start, closed), right, yaw, +1.0, closed, file, "cones_left", notes),
            _orient(order_row(right, start, closed), left, yaw, -1.0, closed, file, "cones_right", notes))


def edge_distances(x, y, cones: ConeMap, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each centreline node to the blue (left) and yellow (right) cone polylines [m]."""
    left, right = ordered_rows(cones, closed)
    pts = np.column_stack((x, y))
    _, _, dl = project(pts, left, closed)
    _, _, dr = project(pts, right, closed)
    return dl, dr
