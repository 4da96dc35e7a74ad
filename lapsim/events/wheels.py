"""Per-wheel channels of a lap trace: wheel loads, steering-wheel angle, body slip and slip angles at every node.

For logged data (``lapsim log overlay``: load-cell, steering and body-slip sensors) the point-mass lap
(:mod:`lapsim.events.lap`) gets the four-wheel model's channels at each mesh node (docs/physics-lap.md,
"Per-wheel channels"):

* ``fz_fl_N`` ... ``fz_rr_N`` -- :func:`lapsim.vehicle.loads.load_model` at the node's (v, ax, ay): the linear
  quasi-steady load transfer the GGV's combined states use, Fz = c0 + c_v2·v² + c_ax·ax + c_ay·ay.  Their sum is
  m·g + ½ρ·ClA·v² exactly (the transfers cancel); not clipped (≤ 0: a lifted wheel).
* ``steering_wheel_deg``, ``beta_deg``, ``alpha_fl_deg`` ... -- the yaw-balanced four-wheel steady-state trim
  (:func:`lapsim.solvers.steady_state.trim`) at the node's speed v and path curvature κ, at constant speed: the
  node's ax is not in it (no drive/brake force beyond the resistances, no longitudinal load transfer).  Tabulated
  once per car (:class:`TrimTable`, :func:`trim_table`: kept with the car's GGV) and interpolated per node
  (:func:`trim_along`, the kernel :func:`lapsim.events.wheels_jit.lookup`).
* ``trim_valid`` -- False where that trim does not exist or is not a state of the model (beyond the limit by more
  than the GGV's tolerance, a table point the node needs not converged or outside
  :func:`lapsim.solvers.steady_state.validity_errors`, or a banked or grip-scaled node the trim does not model);
  the three trim channels are NaN there and the run's notes say how many nodes and where.  A node at the cornering
  limit within the GGV's tolerance gets the lateral-limit row of the table.
* ``susp_travel_fl_m`` ... -- quasi-steady wheel travel (m, + bump, from the static state at rest) at the node's
  (v, ax, ay), :func:`lapsim.vehicle.loads.travel_model` (the vertical model's equilibrium); ``damper_travel_*_m``
  the same × the motion ratio (spring/damper travel, what a damper pot reads).  Exact at every node.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from lapsim.constants import CORNERS
from lapsim.solvers.envelope import flat_f64

#: Trace columns this module adds, in order (the names of the skid-pad and transient traces).
COLUMNS = (tuple(f"fz_{c}_N" for c in CORNERS) + ("steering_wheel_deg", "beta_deg")
           + tuple(f"alpha_{c}_deg" for c in CORNERS) + ("trim_valid",)
           + tuple(f"susp_travel_{c}_m" for c in CORNERS) + tuple(f"damper_travel_{c}_m" for c in CORNERS))


def linear_channels(car, v, ax, ay):
    """The channels linear in (1, v², ax, ay) at speeds ``v`` (n,) m/s and path accelerations ``ax``, ``ay`` (n,)
    m/s² (ISO), in one matrix product: ``(fz (n, 4) N, wheel travel (n, 4) m, damper travel (n, 4) m)`` -- the
    loads Fz = c0 + c_v2·v² + c_ax·ax + c_ay·ay (:func:`lapsim.vehicle.loads.load_model`) and the quasi-steady
    travel s = t_v2·v² + t_ax·ax + t_ay·ay, + bump, and × the motion ratio at the damper
    (:func:`lapsim.vehicle.loads.travel_model`; both travels None when the car has no wheel rates)."""
    from lapsim.vehicle.loads import load_model, travel_model

    lm, tm = load_model(car), travel_model(car)
    v = np.asarray(v, dtype=float)
    X = np.column_stack([np.ones(v.size), v * v, np.asarray(ax, dtype=float), np.asarray(ay, dtype=float)])
    cols = [np.stack([lm.c0, lm.c_v2, lm.c_ax, lm.c_ay])]              # (4, 4): one row per input
    if tm is not None:
        T = np.stack([np.zeros(4), tm.t_v2, tm.t_ax, tm.t_ay])
        cols += [T, T * tm.motion_ratio]
    out = X @ np.concatenate(cols, axis=1)
    if tm is None:
        return out, None, None
    return out[:, :4], out[:, 4:8], out[:, 8:]


def wheel_loads_along(car, v, ax, ay):
    """Vertical tire loads (N), shape (n, 4) FL, FR, RL, RR, at speeds ``v`` (n,) m/s and path accelerations
    ``ax``, ``ay`` (n,) m/s² (ISO): Fz = c0 + c_v2·v² + c_ax·ax + c_ay·ay (:func:`linear_channels`)."""
    return linear_channels(car, v, ax, ay)[0]


def travel_along(car, v, ax, ay):
    """Quasi-steady suspension travel at speeds ``v`` (n,) and path accelerations ``ax``, ``ay`` (n,) (ISO):
    ``(wheel travel (n, 4) m, + bump, damper travel (n, 4) m = wheel travel × motion ratio)``
    (:func:`linear_channels`), or None when the car has no wheel rates (a roll stiffness given)."""
    _, s, d = linear_channels(car, v, ax, ay)
    return None if s is None else (s, d)


#: A node at the cornering limit whose v²·|κ| exceeds the four-wheel lateral limit at its speed by at most this share
#: (the tolerance of the GGV's tabulated ay_max(v): ≤ 0.3 % of the direct trim, docs/physics-lap.md) gets the limit
#: trim at that speed; beyond it the node has no trim.
LIMIT_AY_RTOL = 3e-3
#: Points of the trim table's lateral coordinate u = 1 − √(1 − r), r = |ay|/ay_ref(v), evenly from 0 to 1 (so
#: r = 1 − (1 − u)²: the levels crowd towards the limit, where the trim branch folds and β, δ, α grow like
#: √(1 − r); in u they are smooth and the interpolation linear in u is second order).
TABLE_N_U = 21
#: The kinematic part's curvature grid: this many |κ| evenly from 0 to the table's largest (1/R_MIN).
TABLE_N_KIN = 33
#: Speed of the kinematic trims, m/s (rolling: ay = v²κ ≤ 0.09 m/s² on R ≥ 3 m) and of the table's first row.
V_KIN = 0.5
#: Where the continuation in r does not reach a state (next to a fold of the branch: the limit may be on another
#: hump, docs/physics-cornering.md "Branches with two humps"), the warm starts tried in turn: the previous
#: level's state moved this share of the way to the level-1 state at that speed.
BRIDGE = (0.5, 0.9)
#: The table's speeds: the GGV's nodes, refined where the trim state (less its kinematic part) is not linear in v
#: between them -- near the limit it bends sharply, and the limit state jumps where the limit moves to another hump
#: of the trim branch (docs/physics-cornering.md): an interval whose second differences estimate an interpolation
#: error above REFINE_TOL_DEG (deg, any channel and level) is halved, REFINE_PASSES times at most, down to
#: 2·REFINE_HMIN (m/s) (:func:`_refine`).
REFINE_TOL_DEG = 0.5
REFINE_PASSES = 3
REFINE_HMIN = 0.02
#: The right-turn table is the mirror image of the left one (the car is symmetric) when probe trims in both
#: directions agree to this, rad; else it is solved.
MIRROR_TOL = 1e-8
#: The channels of the table, in order: steering-wheel angle, β, α FL, FR, RL, RR (rad), and their mirror image
#: (a right turn of a symmetric car): every sign flips, left and right wheels swap.
N_CH = 6
_MIRROR = np.array([0, 1, 3, 2, 5, 4])
#: The table's longitudinal levels a = ax / ax_lim(v): the path acceleration as a share of the GGV's straight-line
#: limit at that speed (ax_max(v, 0) for a > 0, −ax_min(v, 0) for a < 0).  A node's a is clamped to the outer
#: levels: within the last 3 % of the straight-line limit the state is taken at 97 % (on the limit itself the trim
#: is singular: the tires at their peak slip).  Denser towards the ends, where the combined lateral limit falls
#: steeply (ay_ref(v, a) is interpolated linearly between levels).
AX_LEVELS = (-0.97, -0.9, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 0.9, 0.97)


@dataclass(frozen=True, eq=False)
class TrimTable:
    """The quasi-steady trim state of a car tabulated once (:func:`build_trim_table`), per turn direction (index
    0 right, 1 left) and longitudinal level a = ax / ax_lim(v) (:data:`AX_LEVELS`), as a kinematic part and a
    dynamic remainder:

    channel(v, a, κ) = kin(|κ|) + dyn(v, a, u),   u = 1 − √(1 − r),   r = v²|κ| / ay_ref(v, a)

    (the 6 channels of :data:`N_CH`, rad).  kin: the rolling trim at :data:`V_KIN` (Ackermann geometry, toe), linear
    in |κ|; dyn: the trim at the path acceleration a·ax_lim(v) minus kin at the table's (level, speed, u) points,
    trilinear in (a, v, u).  The split keeps the interpolation in v smooth: at a fixed level κ = r·ay_ref/v²
    changes like 1/v², the kinematic steer with it, while what the tires add follows ay."""

    #: speeds, m/s, increasing, shape (nv,): :data:`V_KIN` (dyn = 0) then the GGV's speed nodes, refined
    #: (:data:`REFINE_TOL_DEG`)
    speed: np.ndarray
    #: the u points, shape (nu,), evenly 0..1
    u: np.ndarray
    #: the longitudinal levels a, shape (nw,), increasing, one of them 0 (:attr:`i0`): :data:`AX_LEVELS`, or (0,)
    #: for a table at constant speed
    w: np.ndarray
    #: the GGV's straight-line ax_max(v, 0) and −ax_min(v, 0) at the speeds, m/s², shape (nv,) each (> 0; a level a
    #: is the path acceleration a·ax_hi (a > 0) or a·ax_lo (a < 0))
    ax_hi: np.ndarray
    ax_lo: np.ndarray
    #: level-1 lateral acceleration per direction, level and speed, m/s², shape (2, nw, nv): the four-wheel lateral
    #: limit at that path acceleration (:func:`lapsim.solvers.steady_state.lateral_limit` of the
    #: :func:`lapsim.solvers.steady_state.accelerated` model), below its kink speed v²/r_min
    ay_ref: np.ndarray
    #: its slopes d(ay_ref)/dv at the speeds, 1/s, shape (2, nw, nv) (:func:`pchip_slopes`: ay_ref is a monotone
    #: piecewise-cubic Hermite interpolant in v)
    ay_slope: np.ndarray
    #: the dynamic remainder, rad, shape (2, nw, nv, nu, 6); 0 where there is no state (:attr:`holes`, :attr:`why`)
    dyn: np.ndarray
    #: where dyn has no state, shape (2·nw·nv·nu,) bool (dyn is 0 there: the look-up's weights skip it)
    holes: np.ndarray
    #: the kinematic part's |κ| grid, 1/m, shape (nk,), evenly from 0
    kin_c: np.ndarray
    #: the kinematic part, rad, shape (2, nk, 6)
    kin: np.ndarray
    #: per direction, {(level index, speed index, u index): reason} of the NaN entries of dyn
    why: tuple
    #: whether the right-turn half is the mirror image of the left (the probe of :data:`MIRROR_TOL`)
    mirrored: bool

    @property
    def i0(self) -> int:
        """The index of the level a = 0 (the trims at constant speed)."""
        return int(np.flatnonzero(self.w == 0.0)[0])


#: GGV object -> {car.sha256(): TrimTable}: the table lives as long as the car's cached GGV it was built on
_TABLES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def trim_table(car, ggv) -> TrimTable:
    """The :class:`TrimTable` of ``car`` on the speed nodes of its GGV ``ggv`` (a :class:`GGVGrid`; any other
    envelope: the default speed grid up to its top speed), built once per car and GGV object and kept with it
    (the GGV's cache, :func:`lapsim.solvers.ggv.car_ggv`, keeps both)."""
    try:
        per = _TABLES.setdefault(ggv, {})
    except TypeError:       # an envelope that cannot be weakly referenced: no cache
        per = {}
    key = car.sha256()
    table = per.get(key)
    if table is None:
        speeds = getattr(ggv, "speed", None)
        if speeds is None:
            from lapsim.solvers.ggv import DEFAULT_N_SPEEDS, DEFAULT_V_MIN

            speeds = np.linspace(DEFAULT_V_MIN, float(ggv.v_top), DEFAULT_N_SPEEDS)
        table = per[key] = build_trim_table(car, speeds, ay_max=ggv.ay_max(speeds), ggv=ggv)
    return table


def build_trim_table(car, speeds, ay_max=None, ggv=None) -> TrimTable:
    """The :class:`TrimTable` of ``car`` on ``speeds`` (m/s, increasing, > :data:`V_KIN`) x :data:`TABLE_N_U` u
    points.  Per direction: the level-1 row is :func:`lapsim.solvers.steady_state.lateral_limit` at each speed (the
    GGV's own ay_max(v)); below its kink speed (where the limit radius would fall under r_min) the trim on r_min at
    that speed.  The other levels by continuation in r from the straight (each level warm-started from the one
    below, all speeds in one batch; :data:`BRIDGE` where it fails), then :func:`lapsim.solvers.steady_state.trim`
    once more from the solutions for their channels; every state checked by
    :func:`lapsim.solvers.steady_state.validity_errors` (NaN and a reason where there is none).  Speeds are added
    where the states bend between them (:func:`_refine`).  The right-turn
    half is the mirror of the left when the car is symmetric (:data:`MIRROR_TOL`), else solved.  Raises
    :class:`lapsim.errors.SolverError` where the lateral limit does.

    A torque-vectoring car: its lateral limit optimises the drive allocation (SciPy, seconds per speed), the trim
    uses equal torques, so the limit is not solved again: ``ay_max`` (m/s² at ``speeds``, its GGV's: required)
    gives ay_ref (v²/R_MIN where the limit radius would be below R_MIN), the level-1 row has no states (the
    torque-vectoring reason), and the speeds are not refined.

    With the car's envelope ``ggv`` the table has the longitudinal levels :data:`AX_LEVELS` (else the one level 0,
    the trims at constant speed): level a ≠ 0 is the same construction on the final speeds for the model
    :func:`lapsim.solvers.steady_state.accelerated` to the path acceleration a·ax_lim(v) (ax_lim the GGV's
    straight-line ax_max(v, 0), or −ax_min(v, 0) for a < 0), the force shared by the drive where the car needs a
    tractive force there and by the brakes (:func:`lapsim.solvers.steady_state.braking_drive`) where it needs a
    brake force (m·a_t + drag + rolling resistance < 0); a speed whose lateral limit at that acceleration does not
    exist has no states at that level (its reason kept).  A torque-vectoring car has the level 0 only."""
    from lapsim.solvers.ggv import cornering_model
    from lapsim.solvers.steady_state import lateral_limit

    model = cornering_model(car)
    speeds = np.asarray(speeds, dtype=float)
    u = np.linspace(0.0, 1.0, TABLE_N_U)
    r = 1.0 - (1.0 - u) ** 2
    tv = bool(model.drive.torque_vectoring)
    if tv and ay_max is None:
        raise ValueError("build_trim_table: a torque-vectoring car needs its GGV's ay_max at the speeds")
    first = _tv_rows(model, speeds, ay_max, 1.0) if tv else lateral_limit(model, speeds, direction=1.0, detail=True)
    kin_c = np.linspace(0.0, float(np.abs(first.c).max()), TABLE_N_KIN)   # (the r_min curvature: the largest)
    kin_l = _kinematic(model, kin_c, 1.0)
    left = _half(model, speeds, r, 1.0, first)
    if not tv:
        left = _refine(model, left, r, 1.0, kin_c, kin_l)
    mirrored = _is_mirror(model, left["speed"], left["k1"])
    if mirrored:
        kin_r = kin_l[:, _MIRROR] * -1.0
        right = _mirror_half(left)
    elif tv:
        kin_r = _kinematic(model, kin_c, -1.0)
        right = _half(model, speeds, r, -1.0, _tv_rows(model, speeds, ay_max, -1.0))
    else:
        kin_r = _kinematic(model, kin_c, -1.0)
        right = _refine(model, _new_half(model, speeds, r, -1.0), r, -1.0, kin_c, kin_r)
        for half, other, sg in ((left, right, 1.0), (right, left, -1.0)):
            miss = np.setdiff1d(other["speed"], half["speed"])
            if miss.size:
                merged = _merge_halves(half, _new_half(model, miss, r, sg))
                half.clear()
                half.update(merged)
    speeds = left["speed"]
    sp = np.concatenate(([V_KIN], speeds))
    if ggv is None or tv:
        w = np.zeros(1)
        ax_hi = ax_lo = np.ones(sp.size)
        levels = [(right, left)]
    else:
        w = np.array(AX_LEVELS, dtype=float)
        ax_hi = np.maximum(np.asarray(ggv.ax_max(sp, np.zeros(sp.size)), dtype=float), 0.0)
        ax_lo = np.maximum(-np.asarray(ggv.ax_min(sp, np.zeros(sp.size)), dtype=float), 0.0)
        from lapsim import threads
        from lapsim.solvers.steady_state import CorneringModel, braking_drive, mu_bound

        brakes = CorneringModel(car, drive=braking_drive(car))
        mu_bound(model)
        mu_bound(brakes)          # (cached on the models before the levels share them)

        def level(a):
            at = a * (ax_hi[1:] if a > 0 else ax_lo[1:])
            lh = _accel_half(brakes, model, speeds, r, 1.0, at, left["k1"])
            rh = _mirror_half(lh) if mirrored else _accel_half(brakes, model, speeds, r, -1.0, at, right["k1"])
            return rh, lh

        # the levels a != 0 are independent (each starts from the level-0 limits) and their trims run in the
        # kernels without the GIL: on threads of their own when the budget has two or more (the same numbers; not
        # the shared pool, whose chunked evaluations a level may wait on)
        moving = [float(a) for a in w if a != 0.0]
        if threads.budget() > 1:
            from concurrent.futures import ThreadPoolExecutor

            with ThreadPoolExecutor(max_workers=threads.budget(), thread_name_prefix="lapsim-trim-table") as ex:
                solved = dict(zip(moving, ex.map(level, moving)))
        else:
            solved = dict(zip(moving, map(level, moving)))
        levels = [(right, left) if a == 0.0 else solved[float(a)] for a in w]
    ay_ref, dyn, why = [[], []], [[], []], [{}, {}]
    for k, pair in enumerate(levels):
        for d, (half, kin) in enumerate(zip(pair, (kin_r, kin_l))):
            k1 = half["k1"]
            dyn[d].append(np.concatenate([np.zeros((1, u.size, N_CH)), _dyn_of(half, r, kin_c, kin)]))
            ay_ref[d].append(np.concatenate(([V_KIN * V_KIN * k1[0]], speeds * speeds * k1)))
            why[d].update({(k, int(np.searchsorted(sp, v0)), j): txt for (v0, j), txt in half["why"].items()})
    ay_ref, dyn = np.array(ay_ref), np.array(dyn)
    slopes = np.array([[pchip_slopes(sp, a) for a in per] for per in ay_ref])
    return TrimTable(speed=sp, u=u, w=w, ax_hi=ax_hi, ax_lo=ax_lo, ay_ref=ay_ref, ay_slope=slopes,
                     dyn=np.nan_to_num(dyn, nan=0.0), holes=np.isnan(dyn).any(axis=-1).ravel(), kin_c=kin_c,
                     kin=np.array([kin_r, kin_l]), why=tuple(why), mirrored=mirrored)


def _accel_half(brakes, model, speeds, r, sg, at, k1_0):
    """:func:`_half` of direction ``sg`` at the path accelerations ``at`` (m/s², one per speed): per speed the
    :func:`lapsim.solvers.steady_state.accelerated` copy of the drive model, or of the brake model where the
    straight-line force m·a_t + drag + rolling resistance is negative, stacked (one batch per model), and the
    limit curvature at each speed (:func:`_accel_limits`).  A speed without a limit has no states at this level
    (its reason kept; ``k1_0``, the level-0 limit curvatures, stand in for its ay_ref).  ``brakes``: the car's
    model on :func:`lapsim.solvers.steady_state.braking_drive`."""
    from lapsim.solvers.steady_state import CorneringModel, mu_bound, accelerated

    v2 = speeds * speeds
    fz = np.maximum(np.asarray(model.lm.c0, float) + np.asarray(model.lm.c_v2, float) * v2[:, None], 0.0)
    need = model.m * at + model.q_cd * v2 + (fz * model.crr).sum(axis=1)
    brake = need < 0.0
    parts = []
    for use_brakes in (False, True):
        idx = np.flatnonzero(brake == use_brakes)
        if not idx.size:
            continue
        base = brakes if use_brakes else model
        mu_bound(base)            # (once: the copies keep it)
        stk = CorneringModel.stacked([accelerated(base, float(at[i])) for i in idx])
        lim, reasons, top = _accel_limits(stk, speeds[idx], sg)
        good = np.flatnonzero([w is None for w in reasons])
        if good.size:
            sub = type(lim)(**{key: (val[good] if key != "channels" else {q: a[good] for q, a in val.items()})
                               for key, val in vars(lim).items()})
            part = _half(stk, speeds[idx[good]], r, sg, sub, ci=good)
            a_of = {float(speeds[idx[j]]): float(at[idx[j]]) for j in good}
            part["why"] = {key: f"with a path acceleration of {a_of[key[0]]:.3g} m/s²: {txt}"
                           for key, txt in part["why"].items()}
            for j in good:
                if top[j] is not None:
                    part["why"][(float(speeds[idx[j]]), r.size - 1)] = (
                        f"no quasi-steady trim at v = {speeds[idx[j]]:.4g} m/s with a path acceleration of "
                        f"{at[idx[j]]:.3g} m/s² at its lateral limit ({top[j]})")
            parts.append(part)
        for j in np.flatnonzero([w is not None for w in reasons]):
            i = idx[j]
            reason = (f"no quasi-steady trim at v = {speeds[i]:.4g} m/s with a path acceleration of {at[i]:.3g} "
                      f"m/s² ({reasons[j]})")
            parts.append({"speed": speeds[i:i + 1], "k1": k1_0[i:i + 1], "vals": np.full((1, r.size, N_CH), np.nan),
                          "below": np.zeros(1, bool), "why": {(float(speeds[i]), jj): reason for jj in range(r.size)}})
    half = parts[0]
    for other in parts[1:]:
        half = _merge_halves(half, other)
    return half


def _accel_limits(stk, speeds, sg):
    """The lateral limits of the accelerated cars of the stacked model ``stk`` (car j at ``speeds[j]``) in
    direction ``sg``: the limit |κ| at that speed by :func:`lapsim.solvers.steady_state.limit_search` (the
    lateral limit's own search, from the start and below the bound :func:`lapsim.solvers.steady_state.
    lateral_limit` uses, capped at 1/R_MIN: there the level-1 state is the trim on R_MIN), the element's start
    the largest of the start curvature × 0.6^k (k < 6) that trims.  Returns (a namespace of c, v (inf where capped),
    x, channels "steering_wheel", "alpha" per car; a reason per car where it has no limit, else None; a reason
    per car where its limit state is outside the model's validity, else None).  A limit outside the validity (the
    search followed the branch onto a drift hump) still scales the car's levels r: its lower levels are solved and
    checked one by one, the limit row has no state."""
    from types import SimpleNamespace

    from lapsim.constants import G
    from lapsim.solvers.steady_state import (R_MIN, state_channels, mu_bound, limit_search, solve_batch,
                                             validity_errors)

    n = speeds.size
    ci = np.arange(n)
    P = stk.params(ci)
    mu = mu_bound(stk)
    v2 = speeds * speeds
    c_cap = 1.0 / R_MIN
    c_hi = np.minimum(1.5 * mu * (P.mg + P.q_cl * v2) / (P.m * v2), c_cap)
    c0 = np.minimum(0.3 * mu * G / v2, 0.5 * c_cap)
    start = np.full(n, np.nan)
    for k in range(6):                       # the largest start that trims (as the search's own start)
        todo = np.flatnonzero(np.isnan(start))
        if not todo.size:
            break
        c = sg * c0[todo] * 0.6 ** k
        _, conv, _, _ = solve_batch(stk.trim_residuals, stk.linear_guess(speeds[todo], c, ci[todo]),
                                    [speeds[todo], c, ci[todo]])
        start[todo[conv]] = c0[todo[conv]] * 0.6 ** k
    reasons = [None if np.isfinite(start[j]) else "no trim even at low lateral acceleration" for j in range(n)]
    top = [None] * n
    c = np.full(n, np.nan)
    x = np.full((n, stk.n_unknowns), np.nan)
    ok = np.flatnonzero(np.isfinite(start))
    if ok.size:
        p, xs = limit_search(stk, speeds[ok], np.full(ok.size, sg), np.zeros(ok.size, bool), start[ok], c_hi[ok],
                             ci=ci[ok])
        c[ok], x[ok] = sg * p, xs
    capped = np.abs(c) >= c_cap * (1.0 - 1e-12)
    c = np.where(capped, sg * c_cap, c)
    ch = {"steering_wheel": np.full(n, np.nan), "alpha": np.full((n, 4), np.nan)}
    if ok.size:
        e = state_channels(stk, speeds[ok], c[ok], x[ok], ci[ok], utilisation=False)
        ch["steering_wheel"][ok], ch["alpha"][ok] = e["steering_wheel"], e["alpha"]
        bad = validity_errors(stk, speeds[ok], c[ok], x[ok], ci=ci[ok], ch={"alpha": e["alpha"], "fz": e["fz"]},
                              allow_lift=True)
        for j, w in zip(ok, bad):
            if w is not None and not capped[j]:
                top[j] = f"the lateral limit there is outside the model's validity: {w}"
                ch["steering_wheel"][j], ch["alpha"][j] = np.nan, np.nan
    return SimpleNamespace(c=c, v=np.where(capped, np.inf, speeds), x=x, channels=ch), reasons, top


def pchip_slopes(x, y):
    """Slopes (n,) at the nodes ``x`` (n,), increasing, of the monotone piecewise-cubic Hermite interpolant of ``y``
    (n,) (Fritsch & Butland 1984, as scipy's PchipInterpolator): at an interior node the weighted harmonic mean of
    the neighbouring secants δ, (w1 + w2)/(w1/δ_{k−1} + w2/δ_k), w1 = 2h_k + h_{k−1}, w2 = h_k + 2h_{k−1}, 0 where
    they differ in sign (an extremum); at the ends the adjacent secant.  No overshoot between nodes: a kink of the
    data (the kink speed of ay_max(v)) stays a kink."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    h = x[1:] - x[:-1]
    dl = (y[1:] - y[:-1]) / h
    m = np.empty(x.size)
    m[0], m[-1] = dl[0], dl[-1]
    if x.size > 2:
        w1, w2 = 2.0 * h[1:] + h[:-1], h[1:] + 2.0 * h[:-1]
        same = dl[:-1] * dl[1:] > 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            m[1:-1] = np.where(same, (w1 + w2) / (w1 / np.where(same, dl[:-1], 1.0) + w2 / np.where(same, dl[1:], 1.0)),
                               0.0)
    return m


def _tv_rows(model, speeds, ay_max, sg):
    """Stand-in for the lateral-limit trims of a torque-vectoring car (:func:`build_trim_table`): the level-1
    curvature min(ay_max/v², 1/R_MIN) per speed (the speeds where that is 1/R_MIN marked below the kink, as the
    lateral limit's own result marks them), no states."""
    from types import SimpleNamespace

    from lapsim.solvers.steady_state import R_MIN

    speeds = np.asarray(speeds, dtype=float)
    k_lim = np.asarray(ay_max, dtype=float) / (speeds * speeds)
    below = k_lim > 1.0 / R_MIN
    return SimpleNamespace(c=sg * np.minimum(k_lim, 1.0 / R_MIN), v=np.where(below, np.inf, speeds),
                           x=np.full((speeds.size, model.n_unknowns), np.nan), channels=None)


def _half(model, speeds, r, sg, lim, ci=None):
    """One direction ``sg`` of :func:`build_trim_table` on ``speeds`` with their lateral-limit trims ``lim``: a
    dict of the speeds, the level-1 |κ| per speed "k1" (nv,), the channels "vals" (nv, nu, 6) rad, "below" (nv,)
    (the speeds below the kink) and "why" {(speed, j): reason} of the NaN entries.  Every speed's column is its
    own (the batched iterations are per element), so halves on different speeds merge (:func:`_merge_halves`).
    ``ci`` (nv,): with a stacked ``model`` the car (its :func:`lapsim.solvers.steady_state.accelerated` copy) of
    each speed."""
    from lapsim.solvers.steady_state import state_channels, solve_batch, trim, validity_errors

    k1 = np.abs(np.asarray(lim.c, dtype=float))
    below = np.asarray(lim.v, dtype=float) > speeds   # its r_min state is at the kink speed, not this one
    tv = bool(model.drive.torque_vectoring)
    nv, nu, k = speeds.size, r.size, model.n_unknowns
    X = np.full((nv, nu, k), np.nan)
    ok = np.zeros((nv, nu), bool)
    x = model.linear_guess(speeds, np.zeros(nv), ci)
    xl = np.asarray(lim.x, dtype=float)

    def cars(rows):
        return [] if ci is None else [ci[rows]]

    for j in range(nu):
        rows = np.flatnonzero(below) if j == nu - 1 else np.arange(nv)
        if not rows.size:
            break
        c = sg * r[j] * k1[rows]
        xj, conv, _, _ = solve_batch(model.trim_residuals, x[rows], [speeds[rows], c] + cars(rows))
        for w in (() if tv else BRIDGE):
            miss = np.flatnonzero(~conv)
            if not miss.size:
                break
            xp = x[rows[miss]]
            xb, cb, _, _ = solve_batch(model.trim_residuals, xp + w * (xl[rows[miss]] - xp),
                                       [speeds[rows[miss]], c[miss]] + cars(rows[miss]))
            xj[miss[cb]], conv[miss[cb]] = xb[cb], True
        X[rows, j], ok[rows, j] = xj, conv
        x[rows[conv]] = xj[conv]          # the next level starts from the last state reached
    why: dict = {}
    if tv:
        top = np.flatnonzero(~below)
        for i in top:        # the limit optimises the drive allocation, the trim uses equal torques
            why[(int(i), nu - 1)] = ("no steady-state trim with equal drive torques at the limit (torque "
                                     "vectoring: the envelope's limit optimises the allocation, the trim does not)")
    V = np.broadcast_to(speeds[:, None], (nv, nu))
    C = sg * r[None, :] * k1[:, None]
    done = np.zeros((nv, nu), bool)
    if not tv:
        done[~below, -1] = True
    for i, j in zip(*np.nonzero(~ok & ~done)):
        if (int(i), int(j)) not in why:
            why[(int(i), int(j))] = (("no steady-state trim with equal drive torques (torque vectoring)" if tv else
                                      "no steady-state trim converged")
                                     + f" at v = {V[i, j]:.4g} m/s on R = {1.0 / abs(C[i, j]):.4g} m")
    vals = np.full((nv, nu, N_CH), np.nan)
    if not tv:    # the limit row: the lateral-limit trim itself (its validity checked by lateral_limit)
        top = ~below
        vals[top, -1] = np.column_stack([lim.channels["steering_wheel"], xl[:, 1], lim.channels["alpha"]])[top]
    g = np.flatnonzero(ok.ravel())
    if g.size:
        cv, vv = C.ravel()[g], V.ravel()[g]
        with np.errstate(divide="ignore"):
            radius = np.where(cv != 0.0, 1.0 / np.abs(cv), np.inf)
        if ci is None:
            res = trim(model, vv, radius, sg, x0=X.reshape(-1, k)[g])
            ch, xs, conv = res.channels, res.x, np.asarray(res.converged, bool)
        else:     # (trim's final solve, per car)
            cg = np.repeat(ci, nu)[g]
            xs, conv, _, _ = solve_batch(model.trim_residuals, X.reshape(-1, k)[g], [vv, cv, cg])
            ch = state_channels(model, vv, cv, xs, cg, utilisation=False)
        reasons = validity_errors(model, vv, cv, xs, ci=None if ci is None else cg,
                                  ch={"alpha": ch["alpha"], "fz": ch["fz"]}, allow_lift=True)
        fine = conv & np.array([w is None for w in reasons])
        flat = vals.reshape(-1, N_CH)
        flat[g[fine], 0], flat[g[fine], 1] = ch["steering_wheel"][fine], xs[fine, 1]
        flat[g[fine], 2:] = ch["alpha"][fine]
        for n in np.flatnonzero(~fine):
            i, j = divmod(int(g[n]), nu)
            why[(i, j)] = (reasons[n] if conv[n] else
                           f"no steady-state trim converged at v = {vv[n]:.4g} m/s on R = {radius[n]:.4g} m")
    return {"speed": speeds, "k1": k1, "vals": vals, "below": below,
            "why": {(float(speeds[i]), j): w for (i, j), w in why.items()}}


def _mirror_half(half):
    """The right-turn half of a symmetric car: the left half mirrored (:data:`_MIRROR`)."""
    return dict(half, vals=-half["vals"][..., _MIRROR], why=dict(half["why"]))


def _merge_halves(a, b):
    """Two halves (:func:`_half`) of one direction on different speeds as one, ordered by speed."""
    sp = np.concatenate([a["speed"], b["speed"]])
    o = np.argsort(sp, kind="stable")
    return {"speed": sp[o], "k1": np.concatenate([a["k1"], b["k1"]])[o],
            "vals": np.concatenate([a["vals"], b["vals"]])[o], "below": np.concatenate([a["below"], b["below"]])[o],
            "why": {**a["why"], **b["why"]}}


def _new_half(model, speeds, r, sg):
    """:func:`_half` on ``speeds`` with their lateral-limit trims solved here (one batch)."""
    from lapsim.solvers.steady_state import lateral_limit

    return _half(model, speeds, r, sg, lateral_limit(model, speeds, direction=sg, detail=True))


def _dyn_of(half, r, kin_c, kin):
    """The remainder the table interpolates, channels − kin(r·k1), (nv, nu, 6) rad (NaN where no state)."""
    kap = r[None, :] * half["k1"][:, None]
    # kin at each table point's |κ| (linear in |κ| on the even grid, as the look-up)
    base = np.stack([np.interp(kap, kin_c, kin[:, q]) for q in range(N_CH)], axis=-1)
    return half["vals"] - base


def _refine(model, half, r, sg, kin_c, kin):
    """``half`` (:func:`_half`) with speeds added where its remainder (:func:`_dyn_of`) is not linear in v between
    them to :data:`REFINE_TOL_DEG`: the interpolation error of interval i estimated from the second divided
    differences D at its end nodes, max(|D_i|, |D_i+1|)·h_i²/8, the largest over the levels and channels (a
    stencil across the kink speed left out: its slope jump is not curvature); such an interval is halved,
    :data:`REFINE_PASSES` passes at most (one batch each), none below 2·:data:`REFINE_HMIN`."""
    for _ in range(REFINE_PASSES):
        sp = half["speed"]
        if sp.size < 3:
            break
        y = np.degrees(_dyn_of(half, r, kin_c, kin))
        h = sp[1:] - sp[:-1]
        sl = (y[1:] - y[:-1]) / h[:, None, None]
        d2 = np.zeros(y.shape)
        d2[1:-1] = 2.0 * (sl[1:] - sl[:-1]) / (h[1:] + h[:-1])[:, None, None]
        bl = half["below"]
        d2[1:-1][(bl[:-2] != bl[1:-1]) | (bl[1:-1] != bl[2:])] = 0.0
        a2 = np.nan_to_num(np.abs(d2), nan=0.0).reshape(sp.size, -1).max(axis=1)
        est = np.maximum(a2[:-1], a2[1:]) * h * h / 8.0
        split = np.flatnonzero((est > REFINE_TOL_DEG) & (h > 2.0 * REFINE_HMIN))
        if not split.size:
            break
        half = _merge_halves(half, _new_half(model, 0.5 * (sp[split] + sp[split + 1]), r, sg))
    return half


def _is_mirror(model, speeds, k1) -> bool:
    """Whether the car's right turns are its left turns mirrored: probe trims at the middle speed on two levels
    (r = 0.3, 0.6, one Newton solve each from the linear guess), both directions, agree mirrored (δ and β change
    sign) to :data:`MIRROR_TOL` rad."""
    from lapsim.solvers.steady_state import solve_batch

    i = speeds.size // 2
    c = np.array([0.3, 0.6, -0.3, -0.6]) * k1[i]
    v = np.full(c.size, speeds[i])
    x, conv, _, _ = solve_batch(model.trim_residuals, model.linear_guess(v, c), [v, c])
    return bool(conv.all() and np.abs(x[:2, :2] + x[2:, :2]).max() <= MIRROR_TOL)


def _kinematic(model, kin_c, sg):
    """The rolling trims at :data:`V_KIN` on the curvatures ``sg``·``kin_c``: channels (nk, 6) rad (NaN where none
    converged or the state is outside the model's validity)."""
    from lapsim.solvers.steady_state import trim, validity_errors

    c = sg * kin_c
    with np.errstate(divide="ignore"):
        radius = np.where(kin_c > 0.0, 1.0 / kin_c, np.inf)
    v = np.full(kin_c.size, V_KIN)
    res = trim(model, v, radius, sg, x0=model.linear_guess(v, c))
    ch = res.channels
    good = res.converged & np.array([w is None for w in validity_errors(
        model, v, c, res.x, ch={"alpha": ch["alpha"], "fz": ch["fz"]}, allow_lift=True)])
    out = np.column_stack([ch["steering_wheel"], res.x[:, 1], ch["alpha"]])
    out[~good] = np.nan
    return out


def trim_along(table: TrimTable, v, curvature, usable=None, peak=None, ax=None):
    """The quasi-steady trim at each (v, ax, κ) from the car's :class:`TrimTable`:
    ``(steering_wheel, beta, alpha, ok, why)``.

    ``v`` (n,) m/s ≥ 0, ``curvature`` (n,) 1/m (left +), ``ax`` (n,) m/s² the path acceleration (default 0: the
    trims at constant speed; a = ax/ax_lim(v) clamped to the table's outer levels); ``usable`` (n,) bool: nodes the trim models (default all;
    the others get the banked/grip reason); ``peak`` (n,) ≥ 1: |κ| over the larger |κ| of the node's two mesh
    intervals, where it is above them (the QSS limits the speed on the intervals' curvature, so a node at a
    curvature peak may sit above the limit by that ratio; default 1).  Returns the steering-wheel angle and body
    slip (n,) rad, slip angles (n, 4) rad -- NaN where ``ok`` is False -- and ``why`` (n,): the reason per node
    without a trim (None where ``ok``).

    channel = kin(|κ|) + dyn(v, u) (:class:`TrimTable`): v clamped to the table's speeds, r = v²|κ|/ay_ref(v)
    (ay_ref the PCHIP interpolant in v, :func:`pchip_slopes`); a node with r > 1 within :data:`LIMIT_AY_RTOL` (times ``peak``) gets r = 1, the limit
    row; beyond it, beyond the kinematic grid (R below the table's smallest radius) or where a table point the
    interpolation uses has no state, the node has none.  The per-node arithmetic is the kernel
    :func:`lapsim.events.wheels_jit.lookup`."""
    v = np.asarray(v, dtype=float)
    c = np.asarray(curvature, dtype=float)
    n = v.size
    why: list = [None] * n
    todo = np.ones(n, bool) if usable is None else np.asarray(usable, bool).copy()
    for i in np.flatnonzero(~todo):
        why[i] = "banked or grip-scaled node (the trim is on a flat road at the tires' own grip)"
    from lapsim.events import wheels_jit as wj

    idx = np.flatnonzero(todo)

    allow = np.full(n, np.nan)
    allow[idx] = (1.0 + LIMIT_AY_RTOL) * (1.0 if peak is None else np.maximum(np.asarray(peak, float)[idx], 1.0))
    out = np.empty((n, N_CH))
    status = np.empty(n, np.intc)
    hole = np.empty(n, np.int64)
    lev = np.empty(n)
    kc = table.kin_c
    axs = np.zeros(n) if ax is None else flat_f64(ax)
    wj.lookup(flat_f64(v), flat_f64(c), axs, allow, table.speed, table.u.size, table.w, table.ax_hi, table.ax_lo,
              table.ay_ref.ravel(), table.ay_slope.ravel(), table.dyn.ravel(), table.holes.view(np.uint8),
              float(kc[-1]), kc.size, table.kin.ravel(), out.reshape(-1), status, hole, lev)
    nu, nv, nw = table.u.size, table.speed.size, table.w.size
    for m in np.flatnonzero((status != wj.OK) & (status != wj.SKIPPED)):
        code, ak = int(status[m]), abs(float(c[m]))
        if code == wj.OVER:
            extra = allow[m] / (1 + LIMIT_AY_RTOL) - 1
            why[m] = (f"no steady-state trim: v = {v[m]:.4g} m/s on R = {1.0 / ak:.4g} m is "
                      f"{100 * (lev[m] - 1):.2g} % above the four-wheel lateral limit at that speed and path acceleration (more than "
                      f"the GGV's {100 * LIMIT_AY_RTOL:g} % tolerance"
                      + (f" and the node's curvature peak {100 * extra:.2g} %)" if extra > 0 else ")"))
        elif code == wj.BEYOND:
            why[m] = (f"no steady-state trim: R = {1.0 / ak:.4g} m is below the trim table's smallest radius "
                      f"{1.0 / kc[-1]:.4g} m (the lateral limit's minimum radius)")
        elif code == wj.HOLE:
            d = 1 if c[m] >= 0.0 else 0
            lv, rest = divmod(int(hole[m]) - d * nw * nv * nu, nv * nu)
            a, b = divmod(rest, nu)
            why[m] = table.why[d].get((lv, a, b), "no steady-state trim at the trim table's point next to it")
        else:
            why[m] = "no kinematic (rolling) trim at this curvature"
    ok = status == wj.OK
    sw, beta, alpha = out[:, 0], out[:, 1], out[:, 2:]
    return sw, beta, alpha, ok, why


def wheel_columns(car, circuit, res, ggv=None, label="") -> tuple[dict, list]:
    """The trace columns :data:`COLUMNS` of a QSS result ``res`` on ``circuit`` (``ggv``: the envelope it was
    solved on; its trim table, :func:`trim_table`) and the notes they need: which
    nodes have no trim (NaN trim channels, ``trim_valid`` False) and where a wheel load reaches zero (``label``
    names the lap in them, e.g. " (flying lap)")."""
    v, ax, ay = (np.asarray(a, dtype=float) for a in (res.v, res.ax, res.ay))
    kappa = np.asarray(circuit.curvature_node, dtype=float)
    fz, trav, damp = linear_channels(car, v, ax, ay)
    flat = (np.asarray(circuit.banking, dtype=float) == 0.0) & (np.asarray(circuit.grip, dtype=float) == 1.0)
    from lapsim.errors import SolverError

    try:
        if ggv is None:
            from lapsim.solvers.ggv import car_ggv

            ggv = car_ggv(car)
        table = trim_table(car, ggv)
    except SolverError as err:        # no table: every node without a trim, the loads still there
        n = v.size
        sw, beta, alpha, ok = np.full(n, np.nan), np.full(n, np.nan), np.full((n, 4), np.nan), np.zeros(n, bool)
        why = [f"no steady-state trim table for the car ({err})"] * n
    else:
        sw, beta, alpha, ok, why = trim_along(table, v, kappa, usable=flat, peak=curvature_peak(circuit), ax=ax)
    deg = 180.0 / math.pi
    cols = {f"fz_{c}_N": fz[:, w] for w, c in enumerate(CORNERS)}
    cols["steering_wheel_deg"] = sw * deg
    cols["beta_deg"] = beta * deg
    for w, c in enumerate(CORNERS):
        cols[f"alpha_{c}_deg"] = alpha[:, w] * deg
    cols["trim_valid"] = ok
    tr = (trav, damp)
    extra = []
    if trav is None:
        tr = (np.full((v.size, 4), np.nan),) * 2
        extra.append(f"per-wheel channels{label}: susp_travel_*_m and damper_travel_*_m are NaN (the car gives an "
                     "axle's roll_stiffness, not spring_rate and motion_ratio: no wheel rate)")
    for w, c in enumerate(CORNERS):
        cols[f"susp_travel_{c}_m"] = tr[0][:, w]
    for w, c in enumerate(CORNERS):
        cols[f"damper_travel_{c}_m"] = tr[1][:, w]
    return cols, notes_of(np.asarray(res.s, dtype=float), fz, ok, why, label) + extra


def curvature_peak(circuit):
    """Per node, |κ_node| / max(|κ| of its mesh intervals) where that is above 1, else 1: how far a node at a
    curvature peak may sit above the cornering limit the QSS applies on the intervals (a closed track's node 0
    and n−1 are one point: both intervals)."""
    kn = np.abs(np.asarray(circuit.curvature_node, dtype=float))
    ki = np.abs(np.asarray(circuit.curvature_interval, dtype=float))
    if ki.size == 0:
        return np.ones(kn.size)
    left = np.concatenate(([ki[-1] if circuit.closed else ki[0]], ki))
    right = np.concatenate((ki, [ki[0] if circuit.closed else ki[-1]]))
    near = np.maximum(left, right)
    return np.where(kn > near, kn / np.where(near > 0, near, np.inf), 1.0)


def notes_of(s, fz, ok, why, label="") -> list:
    """The notes of :func:`wheel_columns`: nodes without a trim (count, distance ranges, the first reason) and
    wheels whose load reaches zero."""
    from lapsim.logs.read import true_runs

    notes = []
    if not ok.all():
        runs = true_runs(~ok)
        where = ", ".join(f"{s[a]:.1f}" if b - a == 1 else f"{s[a]:.1f}–{s[b - 1]:.1f}" for a, b in runs[:4])
        more = f" and {len(runs) - 4} more" if len(runs) > 4 else ""
        first = next(w for w in why if w is not None)
        notes.append(f"per-wheel channels{label}: {int(np.sum(~ok))} of {ok.size} nodes have no steady-state trim "
                     f"(s = {where}{more} m): steering_wheel_deg, beta_deg and alpha_*_deg are NaN there "
                     f"(trim_valid false); first reason: {first}")
    lifted = fz <= 0.0
    for w, corner in enumerate(CORNERS):
        if lifted[:, w].any():
            i = int(np.argmin(fz[:, w]))
            notes.append(f"per-wheel channels{label}: wheel {corner.upper()} load reaches zero at "
                         f"{int(lifted[:, w].sum())} nodes (lowest {fz[i, w]:.0f} N at s = {s[i]:.1f} m; the "
                         "linear load transfer's value: the wheel lifts there)")
    return notes
