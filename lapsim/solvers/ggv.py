"""The car's GGV envelope from the vehicle model, tabulated as a :class:`lapsim.solvers.envelope.GGVGrid`.

Equations, sources and measurements: ``docs/physics-lap.md``.  In short, on a speed grid (default
:data:`DEFAULT_N_SPEEDS` speeds from :data:`DEFAULT_V_MIN` to the straight-line top speed) x normalised lateral
levels r = |ay|/ay_max(v) (default :data:`DEFAULT_N_LEVELS`, 0..1):

* **ay_max(v)** -- the four-wheel *yaw-trimmed* steady-state limit at R = v²/ay
  (:func:`lapsim.solvers.steady_state.lateral_limit`, all speeds in one batch).  It is a steady state at constant
  speed, so the driven tires also carry the drag and rolling resistance there.  A car with
  ``mass.left_fraction != 0.5`` is solved in both directions and the smaller value is kept (the QSS envelope is
  symmetric in ±ay).
* **combined states** (|ay| < ay_max) are *not* yaw-trimmed (the model is
  :class:`lapsim.vehicle.combined.CombinedEnvelope`): a point mass whose lateral force m·ay is shared by
  the axles per the static moment balance (front b/l, rear a/l), within an axle in proportion to the wheels'
  lateral capacity (equal utilisation); quasi-steady loads from :mod:`lapsim.vehicle.loads` with ax and ay
  (ax solved consistently with its own load transfer); each tire's longitudinal capacity reduced by the friction
  ellipse with the tire model's own peaks at its load, P_x·sqrt(1 − ρ²), ρ = axle lateral force / Σ μy·Fz.
  Driving then follows :class:`lapsim.vehicle.powertrain.Longitudinal` (differential/TV/AWD rules, best gear,
  torque and power limits, rotating inertia, drag, rolling resistance, front lift); braking follows
  :class:`lapsim.vehicle.brakes.BrakeModel` at the car's balance.
* **consistency at the edge**: the point-mass model has its own steady lateral limit ay_pm(v) (the largest ay at
  which the tires can still carry drag + rolling resistance at ax = 0 and no axle exceeds its lateral capacity).
  Row r of the table is evaluated at ay = r·ay_pm(v) and stored at |ay| = r·ay_max(v): the shape of the combined
  envelope is the point mass's, its lateral scale the trimmed limit's.  So ax_max(v, ay_max(v)) = 0 exactly
  (the car holds its speed in a long corner; it never has to decelerate at the limit) and ax_min(v, ay_max) is the
  coast-down deceleration.

Public API::

    car_ggv(car, **grid) -> GGVGrid            cached per car (car.sha256()) and grid
    build_ggv(car, speeds=None, n_levels=21, n_speeds=30, v_min=3.0, v_top=None) -> GGVGrid   (no cache)
    top_speed(car) -> float                     straight-line top speed (ax_max(v, 0) = 0), m/s
    ggv_batch(cars, **grid) -> list[GGVGrid]    sweep variants (each cached; identical variants built once)
    shared_longitudinal(car) -> Longitudinal    the straight-line model its GGV build made (energy accounting)
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

from lapsim.constants import G
from lapsim.numerics import linspace
from lapsim.tires import clips
from lapsim.vehicle.combined import CombinedEnvelope
from lapsim.vehicle.powertrain import Longitudinal

#: Default speed grid: this many base speeds, evenly spaced from DEFAULT_V_MIN to the top speed, then refined for
#: ay_max (:func:`refine_speeds`: a node at the kink of ay_max(v) where the limit radius reaches R_MIN, nodes
#: where the second differences estimate an interpolation error above AY_REFINE_RTOL, and checked midpoints the
#: interpolation misses by more than AY_CHECK_RTOL, which bisect a step of ay_max(v) down to AY_STEP_H).
DEFAULT_N_SPEEDS = 20
DEFAULT_V_MIN = 3.0
#: Target of the refinement: the linear interpolation error of ay_max between grid nodes, estimated from the
#: second differences of the nodes (|ay''|·h²/8), relative (issue 17: ≤ 0.3 % of the direct trim anywhere).
AY_REFINE_RTOL = 1e-3
#: Refinement passes (each one batched limit search over the new nodes) and the most nodes one pass puts into
#: an interval; no interval is split below AY_REFINE_HMIN (m/s: a step of ay_max(v) is located, not chased).
AY_REFINE_PASSES = 3
AY_REFINE_SPLIT = 4
AY_REFINE_HMIN = 0.02
#: Check passes after the estimate's passes (:func:`refine_speeds`): the midpoint of every interval whose estimate
#: exceeds AY_CHECK_FRAC·AY_REFINE_RTOL (and of both halves of an interval split by a check) is trimmed directly;
#: where the interpolation misses it by more than AY_CHECK_RTOL the midpoint becomes a node.  A step of ay_max(v)
#: (a miss of half the step, at whatever interval width) is so bisected down to AY_STEP_H m/s and noted
#: (:func:`grid_steps`).  At most AY_CHECK_PASSES passes and AY_CHECK_SPLITS splits per car and pass.
AY_CHECK_RTOL = 1.5e-3
AY_CHECK_FRAC = 0.25
#: A smooth interval (no step) is checked only where its estimate exceeds AY_CHECK_EST·AY_REFINE_RTOL (0.2 %,
#: two thirds of the 0.3 % target): the estimate passes leave intervals just above 0.1 % behind on every car, and
#: trimming all of them cost a sweep ~1 ms per variant (+15 %) for no node (session 8)
AY_CHECK_EST = 2.0
AY_STEP_H = 4e-3
AY_CHECK_PASSES = 12
AY_CHECK_SPLITS = 6
#: Default number of normalised lateral levels |ay|/ay_max in [0, 1].
DEFAULT_N_LEVELS = 21
#: Cache size (cars x grids).
_CACHE_SIZE = 64

_CACHE: "OrderedDict[tuple, object]" = OrderedDict()
#: car.sha256() -> the envelope's straight-line model, for the energy accounting (lapsim.events.lap)
_LONS: "OrderedDict[str, object]" = OrderedDict()


def cornering_model(car):
    """``CorneringModel(car)`` (the default drive and compliance), one per :class:`lapsim.vehicle.car.Car` object
    while the object lives: the skid pad and the GGV build of a sweep variant share it (and what it computes once,
    e.g. its friction bound).  Other car types get a new model."""
    from lapsim.solvers.steady_state import CorneringModel
    from lapsim.vehicle.car import Car

    if type(car) is not Car:
        return CorneringModel(car)
    d = car.memo()          # kept on the car object: it goes with the car
    model = d.get("cornering_model")
    if model is None:
        model = d["cornering_model"] = CorneringModel(car)
    return model


# --------------------------------------------------------------------------------------------------------------
# Top speed, lateral limit, the grid
# --------------------------------------------------------------------------------------------------------------
def top_speed(car, lon: Longitudinal | None = None) -> float:
    """Straight-line top speed (m/s): the first speed where ax_max(v, ay = 0) falls to 0 (drag, rev limit)."""
    lon = Longitudinal(car) if lon is None else lon
    v_rev = lon.pt.top_speed_rev()
    lo, hi = 1.0, min(max(v_rev * 1.02, 5.0), 150.0)
    # three rounds of a 64-point scan, each on the bracket of the first sign change, then linear interpolation
    for _ in range(3):
        v = linspace(lo, hi, 64)
        a = lon.ax_max(v)
        neg = np.nonzero(a <= 0.0)[0]
        if neg.size == 0:
            return float(hi)
        i = int(neg[0])
        if i == 0:
            return float(lo)
        lo, hi = float(v[i - 1]), float(v[i])
        a_lo, a_hi = float(a[i - 1]), float(a[i])
    return lo + (hi - lo) * a_lo / (a_lo - a_hi)


def _symmetric(car) -> bool:
    return float(car.mass.left_fraction) == 0.5


@clips.ignoring  # the search's clippings are not a result's
def trimmed_lateral_limit(car, speeds, model=None, limit_speed=False):
    """ay_max(v) (m/s², > 0) from the four-wheel trim at each speed; min of both directions for an asymmetric car.

    ``lateral_limit`` starts its low-speed branch on a tight radius (``R_MIN`` = 3 m) and itself retries a car
    that does not trim there (e.g. very small peak slips with parallel steer) on larger minimum radii.
    ``limit_speed``: return ``(ay_max, kinks)``, kinks the limit speed on that radius per direction.  A speed
    without a valid limit state on that radius where other speeds have one is NaN (``invalid="nan"``): the GGV
    leaves it out of its grid and notes it (:func:`_finish`).
    """
    from lapsim.solvers.steady_state import lateral_limit

    model = cornering_model(car) if model is None else model
    directions = (1.0,) if _symmetric(car) else (1.0, -1.0)
    out, kinks = None, []
    for d in directions:
        ay, vk = lateral_limit(model, speeds, direction=d, limit_speed=True, invalid="nan")
        ay = np.abs(ay)
        kinks.append(vk)
        out = ay if out is None else np.minimum(out, ay)
    return (out, kinks) if limit_speed else out


def _estimates(v, ay, kinks, steps=False):
    """The estimated linear interpolation error of each interval of the grid (v, ay_max), relative:
    max(|D_i|, |D_i+1|)·h_i²/8 ÷ ay_i from the second divided differences D at its end nodes, leaving out stencils
    that contain a kink (their slope jump is not curvature).  Zeros for fewer than three nodes.  ``steps``: also
    the step estimate of each interval, |D_i+1 − D_i|/2·h_i²/8 ÷ ay_i (0 where a kink left a D out; the end
    intervals, one D each: their estimate) (:func:`_check_speeds`)."""
    h = v[1:] - v[:-1]
    if v.size < 3:
        return (np.zeros(h.size), np.zeros(h.size)) if steps else np.zeros(h.size)
    s = (ay[1:] - ay[:-1]) / h
    d2 = np.zeros(v.size)
    d2[1:-1] = 2.0 * (s[1:] - s[:-1]) / (h[1:] + h[:-1])
    for k in kinks:
        d2[1:-1] = np.where((v[:-2] < k) & (k < v[2:]), 0.0, d2[1:-1])
    scale = h * h / 8.0 / ay[:-1]
    est = np.maximum(np.abs(d2[:-1]), np.abs(d2[1:])) * scale
    if not steps:
        return est
    step = np.where(d2[:-1] * d2[1:] != 0.0, 0.5 * np.abs(d2[1:] - d2[:-1]) * scale, 0.0)
    step[[0, -1]] = est[[0, -1]]    # the end intervals have one second difference: it decides
    return est, step


def _new_speeds(v, ay, kinks, tol=AY_REFINE_RTOL, est=None):
    """The nodes one refinement pass adds to the grid (v, ay_max) (increasing; none that are nodes already).

    The kinks of ay_max(v) (the limit speeds on the minimum radius: ay_max is constant below, rising above) become
    nodes.  Elsewhere an interval whose estimated interpolation error (:func:`_estimates`) is above ``tol`` gets
    m = ceil(√(est/tol)) − 1 evenly spaced nodes (1 to AY_REFINE_SPLIT, spacing ≥ AY_REFINE_HMIN).  ``est``: the
    grid's :func:`_estimates` if already computed."""
    v = np.asarray(v, dtype=float)
    ay = np.asarray(ay, dtype=float)
    new = [k for k in kinks if v[0] < k < v[-1] and not np.any(v == k)]
    h = v[1:] - v[:-1]
    if est is None:
        est = _estimates(v, ay, kinks)
    for i in np.nonzero(est > tol)[0]:
        if any(v[i] < k < v[i + 1] for k in kinks):   # (the kink becomes a node first)
            continue
        m = min(int(math.ceil(math.sqrt(est[i] / tol))) - 1, AY_REFINE_SPLIT, int(h[i] / AY_REFINE_HMIN) - 1)
        if m >= 1:
            new.extend((v[i] + h[i] * np.arange(1, m + 1) / (m + 1)).tolist())
    return np.unique(np.asarray(new, dtype=float))


def _check_speeds(v, ay, kinks, split, checked, estimates=None):
    """The midpoints one check pass trims (:data:`AY_CHECK_RTOL`), of the intervals wider than AY_STEP_H not
    checked before (``checked``: their left nodes) that

    * the estimate's passes left above AY_CHECK_EST·AY_REFINE_RTOL (intervals at AY_REFINE_HMIN, or out of
      passes), or
    * look like a step: a step J (relative) between two nodes moves the second differences at them by
      ±|J|·ay/h² in opposite directions (the step estimate of :func:`_estimates` ≈ |J|/8, whatever the
      spacing); checked above AY_CHECK_FRAC·AY_REFINE_RTOL (on a smooth stretch D changes slowly), or
    * are a half of an interval a check split (``split``: the nodes it added): the half whose slope differs
      more from the slope beyond it (the one holding a step), or both where neither differs 3 times more.

    A step J inside an interval makes its midpoint miss by |J|/2 wherever the step lies, and the interpolation
    next to it by up to |J|: the check at AY_CHECK_RTOL finds every step above 2·AY_CHECK_RTOL."""
    h = v[1:] - v[:-1]
    est, step = _estimates(v, ay, kinks, steps=True) if estimates is None else estimates
    pick = (est > AY_CHECK_EST * AY_REFINE_RTOL) | (step > AY_CHECK_FRAC * AY_REFINE_RTOL)
    if len(split):
        s = (ay[1:] - ay[:-1]) / h
        for k in np.nonzero(np.isin(v[1:-1], split))[0] + 1:    # node k splits intervals k-1 (left), k (right)
            dev_l = abs(s[k - 1] - s[k - 2]) * h[k - 1] if k >= 2 else 0.0
            dev_r = abs(s[k] - s[k + 1]) * h[k] if k + 1 < s.size else 0.0
            pick[k - 1] |= not dev_r > 3.0 * dev_l
            pick[k] |= not dev_l > 3.0 * dev_r
    pick &= h > AY_STEP_H
    if len(checked):
        pick &= ~np.isin(v[:-1], checked)
    return 0.5 * (v[:-1][pick] + v[1:][pick]), v[:-1][pick]


def grid_steps(v, ay) -> list:
    """The steps of ay_max(v) the check passes bisected (:func:`refine_speeds`): (v_lo, v_hi, relative change)
    of each interval not wider than AY_STEP_H whose ay_max changes by more than AY_CHECK_RTOL."""
    v = np.asarray(v, dtype=float)
    ay = np.asarray(ay, dtype=float)
    rel = (ay[1:] - ay[:-1]) / ay[:-1]
    i = np.nonzero((v[1:] - v[:-1] <= AY_STEP_H) & (np.abs(rel) > AY_CHECK_RTOL))[0]
    return [(float(v[k]), float(v[k + 1]), float(rel[k])) for k in i]


def refine_speeds(grids, solve):
    """Refine the speed grids of several cars together: ``grids`` a list of base speed arrays, ``solve(list of
    speed arrays) -> list of (ay_max, kinks)`` (None for a car without new speeds; an exception in a car's place
    ends that car's refinement with it).  Returns per car (speeds, ay_max) or the exception.  Every car's nodes
    depend only on its own values, so a car refined with others equals its own refinement
    (:func:`ggv_batch`).  Each pass is one ``solve``: in the first AY_REFINE_PASSES the nodes of
    :func:`_new_speeds`, and in every pass (up to AY_CHECK_PASSES more) the midpoints :func:`_check_speeds`
    picks on the intervals the pass's new nodes leave whole (so the checks of a car without a step cost no pass
    of their own): a midpoint the interpolation misses by more than AY_CHECK_RTOL becomes a node (the largest
    AY_CHECK_SPLITS misses of a car per pass)."""
    first = solve([np.asarray(g, dtype=float) for g in grids])
    state = []
    # speeds without a valid limit state (ay_max NaN: :func:`trimmed_lateral_limit`) take no part in the
    # estimates and checks; they are returned as they came, NaN, for :func:`_finish` to leave out and note
    dropped = [np.zeros(0) for _ in grids]
    for j, (g, r) in enumerate(zip(grids, first)):
        if isinstance(r, BaseException):
            state.append(r)
        else:
            g, ay = np.asarray(g, dtype=float), np.asarray(r[0], dtype=float)
            ok = np.isfinite(ay)
            dropped[j] = g[~ok]
            state.append([g[ok], ay[ok], list(r[1])])

    def add(j, new, ay_new):
        ay_new = np.asarray(ay_new, dtype=float)
        ok = np.isfinite(ay_new)
        dropped[j] = np.concatenate([dropped[j], np.asarray(new, dtype=float)[~ok]])
        v = np.concatenate([state[j][0], np.asarray(new, dtype=float)[ok]])
        ay = np.concatenate([state[j][1], ay_new[ok]])
        order = np.argsort(v, kind="stable")
        state[j][0], state[j][1] = v[order], ay[order]

    split = [np.zeros(0) for _ in state]
    checked = [np.zeros(0) for _ in state]
    none = np.zeros(0)
    for it in range(AY_REFINE_PASSES + AY_CHECK_PASSES):
        todo = {}
        for j, st in enumerate(state):
            if not isinstance(st, BaseException):
                est = _estimates(st[0], st[1], st[2], steps=True)   # (once for both)
                new = _new_speeds(st[0], st[1], st[2], est=est[0]) if it < AY_REFINE_PASSES else none
                mid, left = _check_speeds(st[0], st[1], st[2], split[j], checked[j], estimates=est)
                if new.size and mid.size:   # not the intervals this pass's estimate splits
                    right = st[0][np.searchsorted(st[0], left) + 1]
                    keep = np.searchsorted(new, left, side="right") == np.searchsorted(new, right, side="left")
                    mid, left = mid[keep], left[keep]
                if new.size or mid.size:
                    todo[j] = (new, mid, left)
        if not todo:
            break
        res = solve([np.concatenate(todo[j][:2]) if j in todo else None for j in range(len(state))])
        for j, (new, mid, left) in todo.items():
            if isinstance(res[j], BaseException):
                state[j] = res[j]
                continue
            ay_new = np.asarray(res[j][0], dtype=float)
            trim, ay_new = ay_new[new.size:], ay_new[:new.size]
            no_state = ~np.isfinite(trim)   # a midpoint without a valid limit state: its interval goes unchecked
            dropped[j] = np.concatenate([dropped[j], mid[no_state]])
            miss = np.where(no_state, 0.0, np.abs(np.interp(mid, state[j][0], state[j][1]) / trim - 1.0))
            bad = np.nonzero(miss > AY_CHECK_RTOL)[0]
            bad = bad[np.argsort(-miss[bad], kind="stable")[:AY_CHECK_SPLITS]]
            ok = miss <= AY_CHECK_RTOL
            checked[j] = np.concatenate([checked[j], left[ok]])
            split[j] = np.concatenate([split[j], mid[bad]])
            if new.size or bad.size:
                add(j, np.concatenate([new, mid[bad]]), np.concatenate([ay_new, trim[bad]]))
    out = []
    for j, st in enumerate(state):
        if isinstance(st, BaseException) or not dropped[j].size:
            out.append(st if isinstance(st, BaseException) else (st[0], st[1]))
            continue
        v = np.concatenate([st[0], dropped[j]])
        order = np.argsort(v, kind="stable")
        out.append((v[order], np.concatenate([st[1], np.full(dropped[j].size, np.nan)])[order]))
    return out


def _refined_single(car, speeds):
    """(speeds, ay_max) of one car's refined default grid (:func:`refine_speeds`)."""
    model = cornering_model(car)
    (out,) = refine_speeds([speeds], lambda sl: [None if s is None else
                                                 trimmed_lateral_limit(car, s, model, limit_speed=True) for s in sl])
    if isinstance(out, BaseException):
        raise out
    return out


@clips.ignoring  # the envelope's clippings are no result's notes
def build_ggv(car, speeds=None, n_levels: int = DEFAULT_N_LEVELS, n_speeds: int = DEFAULT_N_SPEEDS,
              v_min: float = DEFAULT_V_MIN, v_top: float | None = None, presolved=None):
    """The GGV of ``car`` as a :class:`GGVGrid` (no cache; see :func:`car_ggv`).

    ``speeds`` (m/s, increasing) replaces the default grid of ``n_speeds`` base speeds from ``v_min`` to the
    top speed (:func:`top_speed`, or ``v_top``); the default grid is refined for ay_max (:func:`refine_speeds`),
    a given one is used as it is.  ``presolved``: ``(envelope, speeds, ay_max)`` of this car and grid whose
    trimmed lateral limit :func:`ggv_batch` has already solved in a stacked batch (the same numbers).
    """
    car.require_finite_grip("the GGV envelope (the limits a lap is driven at)")
    pre = presolved
    if pre is not None:  # ggv_batch solved this car's trimmed limit in a stacked batch (the same numbers)
        env, speeds, ay_max = pre
        return _finish(car, env, speeds, n_levels, ay_max)
    given = speeds is not None
    env, speeds = _prepare(car, speeds, n_speeds, v_min, v_top)
    if given:
        return _finish(car, env, speeds, n_levels, trimmed_lateral_limit(car, speeds))
    speeds, ay_max = _refined_single(car, speeds)
    return _finish(car, env, speeds, n_levels, ay_max)


def _prepare(car, speeds, n_speeds, v_min, v_top):
    """The envelope model and the speed grid of a build (everything before the trimmed lateral limit)."""
    env = CombinedEnvelope(car)
    _remember_longitudinal(car, env.lon)
    if speeds is None:
        vt = top_speed(car, env.lon) if v_top is None else float(v_top)
        speeds = linspace(min(v_min, 0.5 * vt), vt, int(n_speeds))
    return env, np.asarray(speeds, dtype=float)


def _finish(car, env, speeds, n_levels, ay_max):
    """The rest of a build, given ay_max(speeds) from the trimmed lateral limit."""
    from lapsim.solvers.envelope import GGVGrid

    speeds, ay_max, invalid = _valid_nodes(speeds, ay_max)
    levels = linspace(0.0, 1.0, int(n_levels))
    ay_pm = env.ay_pm(speeds)
    ay = ay_pm[:, None] * levels[None, :]
    vv = np.broadcast_to(speeds[:, None], ay.shape)
    edge = np.zeros(ay.shape, dtype=bool)
    edge[:, -1] = True
    ax_max = env.ax_max(vv, ay, edge=edge)
    ax_min = env.ax_min(vv, ay)
    # the edge is the steady state (ax = 0 up to the root tolerance), and the top speed is where ax_max(v, 0)
    # reaches 0 (a rev limit can make it jump below 0 there): never below 0 on either
    ax_max[:, -1] = np.maximum(ax_max[:, -1], 0.0)
    ax_max[-1, :] = np.maximum(ax_max[-1, :], 0.0)
    ax_max = np.where(np.abs(ax_max) < 1e-9, 0.0, ax_max)
    ax_min = np.minimum(ax_min, 0.0)
    return GGVGrid(speed=speeds, ay_max_table=ay_max, ax_max_table=ax_max, ax_min_table=ax_min, levels=levels,
                   notes=hump_notes(np.intersect1d(cornering_model(car).take_open_humps("v"), speeds).tolist())
                   + step_notes(grid_steps(speeds, ay_max)) + invalid_notes(invalid))


def _valid_nodes(speeds, ay_max):
    """(speeds, ay_max, left out): the nodes whose ay_max is a valid limit state, and the speeds (m/s) that have
    none (NaN: :func:`trimmed_lateral_limit`); :class:`SolverError` if no node has one."""
    speeds, ay_max = np.asarray(speeds, dtype=float), np.asarray(ay_max, dtype=float)
    ok = np.isfinite(ay_max)
    if ok.all():
        return speeds, ay_max, ()
    if ok.sum() < 2:
        from lapsim.errors import SolverError

        raise SolverError(f"GGV: {int((~ok).sum())} of {ok.size} speeds have no lateral-limit state inside the "
                          "model's validity on the minimum radius (docs/physics-cornering.md, \"Validity\")")
    return speeds[ok], ay_max[ok], tuple(float(v) for v in speeds[~ok])


def invalid_notes(speeds) -> tuple:
    """The note of a build that left out ``speeds`` (m/s) without a valid limit state (none: no note)."""
    if not speeds:
        return ()
    v = sorted(speeds)
    shown = ", ".join(f"{s:.3f}" for s in v[:4]) + (", ..." if len(v) > 4 else "")
    from lapsim.solvers.steady_state import R_MIN

    return (f"ay_max has no limit state inside the model's validity at {len(v)} speed(s) ({shown} m/s) on the "
            f"{R_MIN:g} m minimum radius where the neighbouring speeds have one (a slip angle or body slip beyond its "
            "bound): they are left out of the GGV, whose ay_max is interpolated there from the neighbouring "
            "speeds (docs/physics-cornering.md, \"Validity\")",)


def hump_notes(speeds) -> tuple:
    """The note of a build whose lateral limit may be a lower hump at ``speeds`` (m/s; none: no note)."""
    if not speeds:
        return ()
    v = sorted(set(float(s) for s in speeds))
    for digits in (2, 3, 4):   # as few decimals as tell the speeds apart (a bisected step's nodes are mm/s apart)
        texts = [f"{s:.{digits}f}" for s in v]
        if len(set(texts)) == len(texts):
            break
    shown = ", ".join(texts[:4]) + (", ..." if len(v) > 4 else "")
    return (f"ay_max at {len(v)} speed(s) of the GGV ({shown} m/s) may be below the cornering limit: the trim "
            "branch rises again past the fold found or could not be followed far enough past it to rule that out "
            "(docs/physics-cornering.md, \"Branches with two humps\")",)


def step_notes(steps) -> tuple:
    """The note of a build whose ay_max(v) steps (:func:`grid_steps`; none: no note)."""
    if not steps:
        return ()
    shown = ", ".join(f"{100.0 * r:+.2f} % at {0.5 * (a + b):.3f}" for a, b, r in steps[:4])
    return (f"ay_max(v) of the GGV steps at {len(steps)} speed(s) ({shown}{', ...' if len(steps) > 4 else ''} "
            "m/s): on the lower side the limit search may have found the lower of two humps of the trim branch, "
            "or the branch gains a hump there; nodes within "
            f"{AY_STEP_H * 1e3:.0f} mm/s either side resolve the step (docs/physics-lap.md, \"Refinement\")",)


def grid_options(n_speeds=None, n_levels=None, v_min=None) -> dict:
    """:func:`car_ggv`'s grid keywords from the command line's ``--speeds``, ``--levels``, ``--v-min`` (None:
    the default); :class:`lapsim.errors.InputError` for a value outside its range."""
    from lapsim.errors import InputError

    if n_speeds is not None and not (2 <= int(n_speeds) <= 400):
        raise InputError(f"--speeds {n_speeds} is not allowed; allowed: 2 to 400")
    if n_levels is not None and not (2 <= int(n_levels) <= 201):
        raise InputError(f"--levels {n_levels} is not allowed; allowed: 2 to 201")
    if v_min is not None and not (0.0 < float(v_min) < 100.0):
        raise InputError(f"--v-min {v_min:g} m/s is not allowed; allowed: 0 < v < 100 m/s")
    return {"n_speeds": DEFAULT_N_SPEEDS if n_speeds is None else int(n_speeds),
            "n_levels": DEFAULT_N_LEVELS if n_levels is None else int(n_levels),
            "v_min": DEFAULT_V_MIN if v_min is None else float(v_min)}


def _key(car, speeds, n_levels, n_speeds, v_min, v_top):
    sp = None if speeds is None else tuple(np.asarray(speeds, dtype=float).tolist())
    return (car.sha256(), sp, int(n_levels), int(n_speeds), float(v_min), v_top)


def car_ggv(car, speeds=None, n_levels: int = DEFAULT_N_LEVELS, n_speeds: int = DEFAULT_N_SPEEDS,
            v_min: float = DEFAULT_V_MIN, v_top: float | None = None, presolved=None):
    """:func:`build_ggv`, cached per car (``car.sha256()``) and grid (in-process LRU of 64 entries);
    ``presolved`` as for :func:`build_ggv` (used on a cache miss)."""
    key = _key(car, speeds, n_levels, n_speeds, v_min, v_top)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    grid = build_ggv(car, speeds, n_levels, n_speeds, v_min, v_top, presolved=presolved)
    _store(key, grid)
    return grid


def _store(key, grid) -> None:
    _CACHE[key] = grid
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)


def clear_cache() -> None:
    """Forget every cached GGV (and the straight-line models kept with them)."""
    _CACHE.clear()
    _LONS.clear()


def _remember_longitudinal(car, lon) -> None:
    key = car.sha256()
    _LONS[key] = lon
    _LONS.move_to_end(key)
    while len(_LONS) > _CACHE_SIZE:
        _LONS.popitem(last=False)


def shared_longitudinal(car):
    """The straight-line model of ``car`` (:class:`lapsim.vehicle.powertrain.Longitudinal` parameters), reusing
    the one its GGV build made (same car.sha256()) instead of tabulating the tires again; else a new one.  At
    ay = 0 the envelope's model *is* the straight-line model (loads, capacities, roots all hand over)."""
    lon = _LONS.get(car.sha256())
    if lon is not None:
        return lon
    from lapsim.vehicle.powertrain import longitudinal

    return longitudinal(car)


def ggv_batch(cars, errors: bool = False, **grid) -> list:
    """GGVs of several cars (sweep variants), each through the cache: identical variants (equal
    ``car.sha256()``) are built once.  ``errors=True``: a variant whose build raises gets the exception in its
    place instead of aborting the batch.

    The trimmed lateral limits of the variants not in the cache are solved together first: cars sharing the
    tire objects and the drivetrain structure (:meth:`CorneringModel.group_key`, as in
    :func:`lapsim.events.skidpad.solve_batch`) go into one stacked :func:`lateral_limit` over all their speeds
    (both directions of an asymmetric car in the same batch); every element's arithmetic is its own car's, so
    each GGV equals its single :func:`build_ggv`, whatever the chunk.  Each variant is then built by
    :func:`car_ggv` as usual, given the pre-solved limit (``presolved``); torque-vectoring cars, cars alone in
    their group and cars whose stacked part failed solve their own."""
    shas, todo = [], {}
    for c in cars:
        sha = c.sha256()
        shas.append(sha)
        if sha not in todo:
            todo[sha] = c
    presolved = {}
    if len(todo) > 1:
        try:
            presolved = _presolve(list(todo.values()), grid)
        except Exception:  # noqa: BLE001 - an optimisation only: the builds below solve their own
            pass
    built = {}
    for sha, c in todo.items():
        try:
            built[sha] = car_ggv(c, presolved=presolved.get(_key(c, *_grid_args(grid))), **grid)
        except Exception as err:  # noqa: BLE001 - one failing variant must not fail its chunk
            if not errors:
                raise
            built[sha] = err
    return [built[sha] for sha in shas]


def _grid_args(grid):
    return (grid.get("speeds"), grid.get("n_levels", DEFAULT_N_LEVELS), grid.get("n_speeds", DEFAULT_N_SPEEDS),
            grid.get("v_min", DEFAULT_V_MIN), grid.get("v_top"))


@clips.ignoring  # (as build_ggv)
def _presolve(cars, grid) -> dict:
    """cache key -> (envelope, speeds, ay_max) for the cars not in the cache that share a stacked group with
    another one, the trimmed lateral limits of each group in one stacked search."""
    from lapsim.solvers.steady_state import CorneringModel, lateral_limit

    speeds0, n_levels, n_speeds, v_min, v_top = _grid_args(grid)
    groups: dict = {}
    for c in cars:
        try:
            key = _key(c, speeds0, n_levels, n_speeds, v_min, v_top)
            if key in _CACHE:
                continue
            model = cornering_model(c)
            if model.drive.torque_vectoring:
                continue
            groups.setdefault(model.group_key(), []).append((c, key, model))
        except Exception:  # noqa: BLE001 - the single build reports it
            continue
    out = {}
    for members in groups.values():
        if len(members) < 2:
            continue
        prep = []
        for c, key, model in members:
            try:
                env, speeds = _prepare(c, speeds0, n_speeds, v_min, v_top)
            except Exception:  # noqa: BLE001
                continue
            prep.append((c, key, model, env, speeds))
        # one block of elements per car and direction (an asymmetric car: +1 and -1, the smaller kept)
        rows = [(j, d) for j, p in enumerate(prep) for d in ((1.0,) if _symmetric(p[0]) else (1.0, -1.0))]
        if len(rows) < 2:
            continue
        given = speeds0 is not None

        def solve(speed_lists, prep=prep, rows=rows):
            """One stacked lateral limit over the cars with speeds (both directions of an asymmetric car, the
            smaller kept): per car (ay_max, kinks), None without speeds, or the exception."""
            use = [(j, d) for j, d in rows if speed_lists[j] is not None]
            res: list = [None] * len(prep)
            if not use:
                return res
            if len(use) == 1:   # one car, one direction: its own call
                j, d = use[0]
                try:
                    res[j] = trimmed_lateral_limit(prep[j][0], speed_lists[j], prep[j][2], limit_speed=True)
                except Exception as err:  # noqa: BLE001
                    res[j] = err
                return res
            st = CorneringModel.stacked([prep[j][2] for j, _ in use])
            ays = lateral_limit(st, [speed_lists[j] for j, _ in use], direction=[d for _, d in use],
                                errors=True, limit_speed=True, invalid="nan")
            for (j, _d), r in zip(use, ays):
                if isinstance(r, BaseException) or isinstance(res[j], BaseException):
                    res[j] = r if isinstance(r, BaseException) else res[j]
                    continue
                ay = np.abs(r[0])
                res[j] = (ay, [r[1]]) if res[j] is None else (np.minimum(res[j][0], ay), res[j][1] + [r[1]])
            return res

        try:
            if given:
                got = [r if r is None or isinstance(r, BaseException) else (p[4], r[0])
                       for p, r in zip(prep, solve([p[4] for p in prep]))]
            else:
                got = refine_speeds([p[4] for p in prep], solve)
        except Exception:  # noqa: BLE001
            continue
        for (c, key, model, env, speeds), r in zip(prep, got):
            if r is not None and not isinstance(r, BaseException):
                out[key] = (env, r[0], r[1])
    return out


__all__ = ["build_ggv", "car_ggv", "clear_cache", "ggv_batch",
           "shared_longitudinal", "refine_speeds", "grid_steps", "grid_options", "AY_REFINE_RTOL", "AY_CHECK_RTOL",
           "top_speed", "trimmed_lateral_limit", "DEFAULT_N_SPEEDS", "DEFAULT_N_LEVELS", "DEFAULT_V_MIN", "G"]
