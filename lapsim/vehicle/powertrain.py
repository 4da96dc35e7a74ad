"""Powertrain and quasi-steady straight-line drive limits (equations: docs/physics-longitudinal.md).

Two layers, both vectorised over speeds (and gears):

**The powertrain alone** (:class:`Powertrain`, built by :func:`powertrain`): the torque curve per motor/engine
interpolated linearly in ``rpm`` (0 above the last rpm = the rev limit; below ``launch_rpm``, default the
curve's first rpm, the clutch slips and the engine is held there, its inertia decoupled), times ``motors``, times the total ratio ``N = gear_ratio × final_drive`` and the
``efficiency`` η, over the driven-tire radius r (seed 000 eq. 4.36–4.38, seed 001 §2.2.1, Gillespie eq. 2-10)::

    rpm   = v·(1 + κ)·N/r · 60/(2π)
    F_T   = motors · T(rpm) · N · η / r                 torque-curve limit at the driven wheels
    F_P   = P_lim · η / (v·(1 + κ))                     power limit (P = Fx·v·(1 + κ)/η)
    F     = min(F_T, F_P)

``κ`` is the driven wheels' slip ratio: with slip the motor side turns faster than v/r.  Upshift speed of gear g:
where gear g+1 gives more wheel force than gear g (the intersection of the tractive-force curves, seed 001
fig. 4), which includes the rev limit (F of gear g drops to 0 there).  Rotating inertia reflected to the driven
wheels as an equivalent mass (Gillespie eq. 2-10)::

    m_motor(g) = motors · I_motor · N_g² / r²           m_wheels(axle) = 2 · I_wheel / r²

**The car on the straight** (:class:`Longitudinal`, built by :func:`longitudinal`): the drive force is the
smaller of the powertrain's and the tires' (at the quasi-steady loads, made consistent with the acceleration),
with the rotating inertia treated as the issue prescribes: when the run is torque/power-limited the whole
rotating inertia costs acceleration, ``(m + m_rot)·a = F − R − D``; when traction-limited the driven tires
deliver their limit regardless, the driven-side inertia only costs motor torque, and only the undriven wheels slow
the car, ``(m + m_undriven)·a = P_tire − R − D``.  Layouts (axle level, straight line, ay = 0): rear, front, all
with fixed ``torque_split_front`` or ideal allocation, one central unit or one unit per axle/wheel.  On an axle,
equal wheel torques (open differential, or per-wheel motors without torque vectoring) give 2·min(P_left,
P_right); locked differential / torque vectoring give P_left + P_right; a limited-slip differential
P_low + min(P_high, TBR·P_low + preload/r).  Left and right loads are equal unless ``mass.left_fraction`` ≠ 0.5.

Public API for the GGV / map tracker (all vectorised over ``v``)::

    pt = powertrain(car)
    pt.wheel_force(v, gear=None, kappa=0)  -> (..., n_gears) or (...) N       drive force at the wheels
    pt.max_drive_force(v, kappa=0)         -> (...) N   best gear, power limit included
    pt.best_gear(v, kappa=0)               -> (...) int (0-based)
    pt.shift_speeds()                      -> (n_gears,) m/s upshift speed of each gear (inf for the top gear)
    lon = longitudinal(car)
    lon.ax_max(v)                          -> (...) m/s²  best gear, traction + power + inertia + lift, ay = 0
    lon.state(v, gear)                     -> LongState (every channel, see its fields)
    ax_max(car, v)                         -> shortcut for longitudinal(car).ax_max(v)

The braking counterpart (``ax_min``) is :func:`lapsim.vehicle.brakes.ax_min`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from lapsim.constants import G

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)

#: limiting-mode codes of :class:`LongState` (``MODE_NAMES[code]``)
TRACTION, TORQUE, POWER, WHEELIE, SHIFT = 0, 1, 2, 3, 4
MODE_NAMES = ("traction", "torque", "power", "wheelie", "shift")


def _kernels():
    """The compiled kernels (:mod:`lapsim.vehicle.powertrain_jit`) when :func:`lapsim.jit.enabled`, else None."""
    from lapsim import jit

    if not jit.enabled():
        return None
    from lapsim.vehicle import powertrain_jit

    return powertrain_jit


def slip_shape(u):
    """Slip ratio / reference slip at tire utilisation u = Fx/Fx_peak in [0, 1].

    The inverse of the friction tire's cubic slip curve u = 1.5·s − 0.5·s³ (lapsim.tires.friction):
    s = 2·sin(asin(u)/3); s(0) = 0, s(1) = 1, slope 2/3 at 0.  Used as the shape for any tire to estimate the
    driven wheels' slip below the traction limit (it only enters the motor speed and the power limit).
    """
    u = np.clip(u, 0.0, 1.0)
    return 2.0 * np.sin(np.arcsin(u) / 3.0)


@dataclass(frozen=True)
class Powertrain:
    """The drive unit(s) of a car: torque curve, ratios, limits and reflected inertia (see module docstring)."""

    kind: str
    drive: str
    layout: str
    motors: int
    rpm: np.ndarray          #: torque-curve speeds, rpm
    torque: np.ndarray       #: torque per motor/engine, N·m
    ratios: np.ndarray       #: total ratio per gear, gear_ratio × final_drive
    efficiency: float
    shift_time: float
    motor_inertia: float     #: per motor, kg·m²
    power_limit: float | None
    radius: float            #: driven-tire radius, m (rear for rear/all drive, front for front drive)
    differential: str
    lsd_bias_ratio: float | None
    lsd_preload: float
    torque_split_front: float | None
    torque_vectoring: bool
    launch_slip_ratio: float | None
    launch_rpm: float | None = None

    @property
    def n_gears(self) -> int:
        return len(self.ratios)

    @property
    def rev_limit(self) -> float:
        """The curve's last rpm: no torque above it."""
        return float(self.rpm[-1])

    @property
    def clutch_rpm(self) -> float:
        """Engine speed held by the slipping clutch at launch: ``launch_rpm``, else the curve's first rpm."""
        return float(self.rpm[0]) if self.launch_rpm is None else float(self.launch_rpm)

    def motor_torque(self, rpm):
        """Torque per motor (N·m) at ``rpm``: linear in the curve, 0 above the rev limit; below the clutch rpm
        (the launch: clutch slipping) the torque at the clutch rpm."""
        rpm = np.maximum(np.asarray(rpm, dtype=float), self.clutch_rpm)
        t = np.interp(rpm, self.rpm, self.torque)
        return np.where(rpm > self.rev_limit, 0.0, t)

    def _ratios(self, gear):
        return self.ratios if gear is None else self.ratios[np.asarray(gear)]

    def motor_rpm(self, v, gear=None, kappa=0.0):
        """Motor/engine speed (rpm); shape (..., n_gears) for ``gear=None``, else broadcast(v, gear)."""
        n = self._ratios(gear)
        w = np.asarray(v, dtype=float) * (1.0 + np.asarray(kappa, dtype=float)) / self.radius
        if gear is None:
            w = w[..., None]
        return w * n * RPM_PER_RAD_S

    def torque_force(self, v, gear=None, kappa=0.0):
        """Torque-curve limit of the total drive force at the driven wheels (N), before inertia."""
        n = self._ratios(gear)
        t = self.motor_torque(self.motor_rpm(v, gear, kappa))
        return self.motors * t * n * self.efficiency / self.radius

    def power_force(self, v, kappa=0.0):
        """Power limit of the drive force (N): P_lim·η/(v·(1+κ)); inf when unlimited or at v = 0."""
        v = np.asarray(v, dtype=float)
        if self.power_limit is None:
            return np.full(np.broadcast_shapes(v.shape, np.shape(kappa)), np.inf)
        vs = v * (1.0 + np.asarray(kappa, dtype=float))
        with np.errstate(divide="ignore"):
            return np.where(vs > 0.0, self.power_limit * self.efficiency / np.maximum(vs, 1e-300), np.inf)

    def wheel_force(self, v, gear=None, kappa=0.0):
        """Drive force at the driven wheels (N) = min(torque curve, power limit); (..., n_gears) for gear=None."""
        ft = self.torque_force(v, gear, kappa)
        fp = self.power_force(v, kappa)
        if gear is None:
            fp = fp[..., None]
        return np.minimum(ft, fp)

    def best_gear(self, v, kappa=0.0):
        """0-based gear giving the most wheel force at ``v`` (lowest such gear on ties)."""
        return np.argmax(self.wheel_force(v, None, kappa), axis=-1)

    def max_drive_force(self, v, kappa=0.0):
        """Largest drive force over the gears (N), power limit included, no shift (the GGV's envelope)."""
        return np.max(self.wheel_force(v, None, kappa), axis=-1)

    def motor_equivalent_mass(self, gear=None):
        """Motor/engine inertia reflected to the driven wheels as a mass (kg): motors·I·N²/r² (Gillespie 2-10)."""
        n = self._ratios(gear)
        return self.motors * self.motor_inertia * n * n / self.radius ** 2

    def top_speed_rev(self):
        """Speed (m/s, κ = 0) at the rev limit in the top gear."""
        return self.rev_limit / RPM_PER_RAD_S * self.radius / float(self.ratios[-1])

    def shift_speeds(self, kappa=0.0, dv=0.01):
        """Upshift speed of each gear (m/s): the first v where gear g+1 gives more force (rev limit included).

        The top gear gets inf.  Found on a grid of spacing ``dv`` and refined by linear interpolation of the
        force difference.
        """
        out = np.full(self.n_gears, np.inf)
        if self.n_gears == 1:
            return out
        v = np.arange(0.0, self.rev_limit / RPM_PER_RAD_S * self.radius / float(self.ratios.min()) + dv, dv)
        f = self.wheel_force(v, None, kappa)
        for g in range(self.n_gears - 1):
            d = f[:, g + 1] - f[:, g]
            idx = np.nonzero((d > 1e-9) & (v > 0))[0]
            if idx.size == 0:
                continue
            i = idx[0]
            if i == 0:
                out[g] = v[0]
                continue
            d0, d1 = d[i - 1], d[i]
            out[g] = v[i - 1] + (v[i] - v[i - 1]) * (0.0 - d0) / (d1 - d0) if d1 != d0 else v[i]
        # a later gear can never be shifted out of before an earlier one is
        return np.maximum.accumulate(out)


def powertrain(car) -> Powertrain:
    """Build the :class:`Powertrain` of a car."""
    pt = car.powertrain
    radius = car.tires_front.radius if pt.drive == "front" else car.tires_rear.radius
    return Powertrain(
        kind=pt.kind, drive=pt.drive, layout=pt.layout, motors=int(pt.motors),
        rpm=np.asarray(pt.rpm, dtype=float), torque=np.asarray(pt.torque, dtype=float),
        ratios=np.asarray(pt.gear_ratios, dtype=float) * float(pt.final_drive),
        efficiency=float(pt.efficiency), shift_time=float(pt.shift_time), motor_inertia=float(pt.motor_inertia),
        power_limit=None if pt.power_limit is None else float(pt.power_limit), radius=float(radius),
        differential=pt.differential, lsd_bias_ratio=pt.lsd_bias_ratio, lsd_preload=float(pt.lsd_preload or 0.0),
        torque_split_front=pt.torque_split_front, torque_vectoring=bool(pt.torque_vectoring),
        launch_slip_ratio=getattr(pt, "launch_slip_ratio", None), launch_rpm=getattr(pt, "launch_rpm", None))


# ------------------------------------------------------------------------------------------------------------
# tire grip tables

class GripTable:
    """Per-corner longitudinal force capacity vs load, tabulated once per car (fast in the solvers).

    ``drive`` is the driving capacity: the tire's Fx at ``launch_slip_ratio`` if given, else the peak μx·Fz;
    ``brake`` the peak μx·Fz (ABS-ideal braking).  ``kappa_ref`` the driven wheels' reference slip (the launch
    target, else the tire's peak slip at that load).  Static camber enters through the inclination angle.
    Loads ≤ 0 carry nothing.  Piecewise linear on ``n`` loads up to ``fz_max``.
    """

    def __init__(self, car, fz_max: float, n: int = 257, launch_slip: float | None = None):
        tf, tr = car.tires()
        self.fz = np.linspace(0.0, fz_max, n)
        cam_f = math.radians(car.suspension.camber_front_deg)
        cam_r = math.radians(car.suspension.camber_rear_deg)
        # ISO inclination: negative camber = top towards the car = +gamma on a left wheel, -gamma on a right one
        corners = ((tf, -cam_f, 1), (tf, cam_f, -1), (tr, -cam_r, 1), (tr, cam_r, -1))
        drive, brake, kref = [], [], []
        for tire, gamma, side in corners:
            mu = np.asarray(tire.mu_x(self.fz, gamma), dtype=float)
            peak = mu * self.fz
            brake.append(peak)
            if launch_slip is None:
                drive.append(peak)
                kref.append(np.asarray(tire.peak_slip_ratio(np.maximum(self.fz, 1.0), gamma), dtype=float)
                            * np.ones_like(self.fz))
            else:
                fx = np.asarray(tire.forces(self.fz, launch_slip, 0.0, gamma, side)[0], dtype=float)
                drive.append(np.maximum(fx, 0.0))
                kref.append(np.full_like(self.fz, launch_slip))
            tire.warnings()  # table building may touch the model's range edges; not the run's business
        self.drive = np.array(drive)
        self.brake = np.array(brake)
        self.kappa_ref = np.array(kref)
        self._dfz = self.fz[1] - self.fz[0]
        self._inv_dfz = 1.0 / self._dfz
        self._offsets = np.arange(4) * n
        self._flat = {id(t): (t.ravel().copy(), np.diff(t, axis=1, append=t[:, -1:]).ravel())
                      for t in (self.drive, self.brake, self.kappa_ref)}

    def _lookup(self, table, fz):
        """Piecewise-linear lookup per corner; loads ≤ 0 give the value at 0 (0 for the capacities), loads above
        ``fz_max`` the value there (fz_max covers every load the car can reach)."""
        n = len(self.fz)
        x = np.minimum(np.maximum(np.asarray(fz, dtype=float) * self._inv_dfz, 0.0), n - 1.000001)
        i = x.astype(np.int64)
        idx = i + self._offsets
        flat, slope = self._flat[id(table)]
        return flat[idx] + slope[idx] * (x - i)

    def drive_force(self, fz):
        """(..., 4) driving force capacity (N) at corner loads ``fz`` (..., 4)."""
        return self._lookup(self.drive, fz)

    def brake_force(self, fz):
        """(..., 4) braking force capacity (N, magnitude) at corner loads ``fz`` (..., 4)."""
        return self._lookup(self.brake, fz)

    def kappa(self, fz):
        """(..., 4) reference slip ratio of the driven wheels."""
        return self._lookup(self.kappa_ref, fz)


def axle_capacity(p_left, p_right, pt: Powertrain, radius: float):
    """Drive-force capacity of one driven axle from its wheels' capacities (differential rule, docstring)."""
    lo, hi = np.minimum(p_left, p_right), np.maximum(p_left, p_right)
    if pt.layout == "per_wheel":
        return lo + hi if pt.torque_vectoring else 2.0 * lo
    if pt.differential == "locked":
        return lo + hi
    if pt.differential == "limited_slip":
        return lo + np.minimum(hi, pt.lsd_bias_ratio * lo + pt.lsd_preload / radius)
    return 2.0 * lo


# ------------------------------------------------------------------------------------------------------------
# the car on the straight

@dataclass
class LongState:
    """Quasi-steady straight-line state at (v, gear); every field broadcast to the shape of v."""

    ax: Any              #: acceleration, m/s²
    mode: Any            #: limiting mode code (TRACTION, TORQUE, POWER, WHEELIE, SHIFT)
    a_traction: Any      #: acceleration if the tires limited (m/s²)
    a_motor: Any         #: acceleration if the powertrain limited (m/s²)
    a_lift: Any          #: acceleration at which a front wheel unloads (m/s²)
    fz: Any              #: (..., 4) corner loads at ax, N
    drive_force: Any     #: total longitudinal force of the driven tires at the ground, N
    traction_limit: Any  #: drive-force capacity of the driven axles at these loads, N
    motor_force: Any     #: powertrain limit at the wheels (before inertia), N
    torque_force: Any    #: torque-curve limit, N
    power_force: Any     #: power limit, N (inf = none)
    wheel_torque_force: Any  #: force equivalent of the torque actually delivered at the driven hubs (incl. inertia), N
    rpm: Any             #: motor/engine speed, rpm
    kappa: Any           #: driven-wheel slip ratio (estimate below the traction limit)
    power: Any           #: power drawn (accumulator / crank), W
    drag: Any            #: N
    rolling: Any         #: N
    m_rot: Any           #: rotating equivalent mass costing acceleration in this state, kg
    #: False where the slip fixed point has no converged solution (neither a root nor a sliding state): the
    #: element's other channels are not a solution and must not be used
    converged: Any = None

    @classmethod
    def assemble(cls, *, v, shifting, ax, a_t, a_m, lift, fz, cap, rolling, f_drive, f_hub, M, f_t, f_p, m_mot,
                 kappa, rpm, drag, converged, efficiency, m_w_undriven, m_wf, m_wr) -> "LongState":
        """The state from the solved forces: limiting mode, power drawn (at the slipping hub speed v·(1 + κ)) and
        the rotating mass that costs acceleration (shared by :meth:`Longitudinal.state` and :class:`DriveBatch`)."""
        traction = a_t <= np.minimum(a_m, lift)
        mode = np.where(ax >= lift - 1e-12, WHEELIE, np.where(traction, TRACTION, np.where(f_t <= f_p, TORQUE,
                                                                                               POWER)))
        mode = np.where(shifting, SHIFT, mode)
        vs = v * (1.0 + kappa)
        power = np.where(shifting, 0.0, (f_hub + m_mot * ax) * vs / efficiency)
        m_rot = np.where(mode == TRACTION, m_w_undriven, m_mot + m_wf + m_wr)
        return cls(ax=ax, mode=mode, a_traction=a_t, a_motor=a_m, a_lift=lift, fz=fz, drive_force=f_drive,
                   traction_limit=cap, motor_force=M, torque_force=f_t, power_force=f_p,
                   wheel_torque_force=f_hub + m_mot * ax, rpm=rpm, kappa=kappa, power=power, drag=drag,
                   rolling=rolling, m_rot=m_rot, converged=converged)


def all_gears(v, n_gears: int):
    """(v (..., n_gears), gear (..., n_gears)): every 0-based gear at each speed of ``v`` (an array), as broadcast
    views (not to be written to); for one gear ``v[..., None]`` and zeros (no broadcasting: ~10 µs a call less)."""
    if n_gears == 1:
        vv = v[..., None]
        return vv, np.zeros(vv.shape, dtype=np.int64)
    vv = np.broadcast_to(v[..., None], v.shape + (n_gears,))
    return vv, np.broadcast_to(np.arange(n_gears), vv.shape)


def _node_repeat(v, extra=()):
    """r > 1 when the elements of a state call are r gears of each node (the last axis of ``v`` and of the
    per-element ``extra`` arrays, flattened (E, ...), constant along it), else 1: the compiled kernel then solves
    the gear-independent roots once per node."""
    if v.ndim < 2 or v.shape[-1] < 2:
        return 1
    r = v.shape[-1]
    if not np.array_equal(v, np.broadcast_to(v[..., :1], v.shape)):
        return 1
    for x in extra:
        y = x.reshape((-1, r) + x.shape[1:])
        if not np.array_equal(y, np.broadcast_to(y[:, :1], y.shape)):
            return 1
    return r


class Longitudinal:
    """A car reduced for straight-line drive: loads, grip tables, powertrain, inertia (see module docstring)."""

    #: Newton iterations cap and tolerance for the implicit ax <-> load relation
    NEWTON_ITER = 40
    NEWTON_TOL = 1e-10
    KAPPA_ITER = 8

    def __init__(self, car, grip: "GripTable | None" = None):
        self._setup(car)
        # grip_tables: GripTable's tables element for element, each tire object evaluated once for its corners
        self.grip = grip if grip is not None else grip_tables([(car, self.fz_table_max,
                                                                self.pt.launch_slip_ratio)])[0]

    def _setup(self, car):
        """Everything but the grip table (:func:`longitudinal_many` builds those for many cars at once)."""
        from lapsim.vehicle.loads import load_model
        from lapsim.vehicle.mass import mass_properties

        self.car = car
        self.pt = powertrain(car)
        self.lm = load_model(car)
        mp = mass_properties(car)
        self.m = float(mp.m)
        c0, cv2, cax = (np.asarray(c, dtype=float) for c in (self.lm.c0, self.lm.c_v2, self.lm.c_ax))
        self.c0, self.cv2, self.cax = c0, cv2, cax
        self.crr = np.array([car.tires_front.rolling_resistance] * 2 + [car.tires_rear.rolling_resistance] * 2,
                            dtype=float)
        q = 0.5 * car.aero.air_density
        self.k_drag = q * car.aero.cd_a
        self.r_f, self.r_r = float(car.tires_front.radius), float(car.tires_rear.radius)
        iw_f = float(car.tires_front.wheel_inertia or 0.0)
        iw_r = float(car.tires_rear.wheel_inertia or 0.0)
        self.m_wf = 2.0 * iw_f / self.r_f ** 2
        self.m_wr = 2.0 * iw_r / self.r_r ** 2
        v_top = max(self.pt.top_speed_rev() * 1.05, 60.0)
        fz_max = float(np.sum(c0) + np.sum(cv2) * min(v_top, 120.0) ** 2) * 1.05 + 1.0
        self.v_table_max = v_top
        self.fz_table_max = fz_max
        d = self.pt.drive
        self.driven = {"rear": (2, 3), "front": (0, 1), "all": (0, 1, 2, 3)}[d]

    # -- pieces ---------------------------------------------------------------------------------------------
    def loads(self, v, a):
        v = np.asarray(v, dtype=float)[..., None]
        a = np.asarray(a, dtype=float)[..., None]
        return self.c0 + self.cv2 * v * v + self.cax * a

    def a_lift(self, v):
        """Acceleration at which the first front wheel unloads (m/s²), inf if none can."""
        v = np.asarray(v, dtype=float)
        base = self.c0[:2] + self.cv2[:2] * (v[..., None] ** 2)
        with np.errstate(divide="ignore"):
            lim = np.where(self.cax[:2] < 0, base / np.maximum(-self.cax[:2], 1e-300), np.inf)
        return np.min(lim, axis=-1)

    def rolling(self, v, a):
        return np.sum(self.crr * self.loads(v, a), axis=-1)

    def axle_caps(self, fz):
        """(front, rear) drive capacities (N) at corner loads fz (..., 4)."""
        p = self.grip.drive_force(fz)
        return (axle_capacity(p[..., 0], p[..., 1], self.pt, self.r_f),
                axle_capacity(p[..., 2], p[..., 3], self.pt, self.r_r))

    # -- the implicit solve ---------------------------------------------------------------------------------
    def _combos(self):
        """The layout's constraint combinations (docstring): list of (traction_terms, motor_coef, m_extra).

        The total tire force of a combination is ``Σ c·P_axle(a) + motor_coef·M`` (``traction_terms`` a tuple
        of (axle index, c)), the rotating mass it carries ``m_extra`` (a constant or a function of the motor
        mass ``m_mot``); the acceleration solves (m + m_extra)·a = force(a) − R(a) − D.  Combinations without
        traction terms are linear in a (closed form); the others depend on the tires at the loads of a.
        """
        pt, m_wf, m_wr = self.pt, self.m_wf, self.m_wr
        if pt.drive in ("rear", "front"):
            j = 1 if pt.drive == "rear" else 0
            m_wj, m_wu = (m_wr, m_wf) if j == 1 else (m_wf, m_wr)
            return [(((j, 1.0),), 0.0, lambda mm: m_wu), ((), 1.0, lambda mm: mm + m_wj + m_wu)]
        s = pt.torque_split_front
        per_axle = pt.layout in ("per_axle", "per_wheel")
        if s is None:  # ideal allocation
            combos = [(((0, 1.0), (1, 1.0)), 0.0, lambda mm: 0.0),
                      ((), 1.0, lambda mm: mm + m_wf + m_wr)]
            if per_axle:  # each axle min(P_j, M/2 − (m_mot/2 + m_wj)·a): the two mixed combinations too
                combos += [(((0, 1.0),), 0.5, lambda mm: 0.5 * mm + m_wr),
                           (((1, 1.0),), 0.5, lambda mm: 0.5 * mm + m_wf)]
            return combos
        if s <= 0.0 or s >= 1.0:
            j = 1 if s <= 0.0 else 0
            m_wj, m_wu = (m_wr, m_wf) if j == 1 else (m_wf, m_wr)
            return [(((j, 1.0),), 0.0, lambda mm: m_wu), ((), 1.0, lambda mm: mm + m_wj + m_wu)]
        # fixed split s of the torque τ delivered to the axles: the tires get s·τ − m_wf·a and (1−s)·τ − m_wr·a;
        # the car m·a = τ − (m_wf + m_wr)·a − R − D; τ ≤ (P_f + m_wf·a)/s, τ ≤ (P_r + m_wr·a)/(1 − s)
        combos = [(((0, 1.0 / s),), 0.0, lambda mm: m_wf + m_wr - m_wf / s),
                  (((1, 1.0 / (1 - s)),), 0.0, lambda mm: m_wf + m_wr - m_wr / (1 - s))]
        if per_axle:  # each axle's own motors: s·τ ≤ M/2 − (m_mot/2)·a, likewise rear
            combos += [((), 0.5 / s, lambda mm: m_wf + m_wr + 0.5 * mm / s),
                       ((), 0.5 / (1 - s), lambda mm: m_wf + m_wr + 0.5 * mm / (1 - s))]
        else:
            combos += [((), 1.0, lambda mm: mm + m_wf + m_wr)]
        return combos

    def _rolling_coefs(self, v):
        """R(a) = r0 + r1·a (rolling resistance of the four tires at speed v)."""
        v2 = np.asarray(v, dtype=float)[..., None] ** 2
        return np.sum(self.crr * (self.c0 + self.cv2 * v2), axis=-1), float(np.sum(self.crr * self.cax))

    def _linear_root(self, force, m_extra, v, a_cap, drag, rr=None):
        """Closed form of (m + m_extra)·a = force − r0 − r1·a − D, capped at a_cap (rr = (r0, r1) if known)."""
        r0, r1 = self._rolling_coefs(v) if rr is None else rr
        return np.minimum((force - r0 - drag) / (self.m + m_extra + r1), a_cap)

    def _traction_root(self, terms, const, m_extra, v, a_cap, drag):
        """Root of g(a) = (m + m_extra)·a − Σ c·P_axle(a) − const + R(a) + D, capped at a_cap.

        g is convex and increasing (tire capacity concave in load, loads affine in a), so a secant iteration
        started from the cap stays on the right of the root and converges monotonically (exactly, once two
        iterates share a linear piece of the tabulated capacity; closed form when the capacity is linear).
        """
        m_tot = self.m + m_extra

        def g(a):
            fz = self.loads(v, a)
            caps = self.axle_caps(fz)
            return m_tot * a - sum(c * caps[j] for j, c in terms) - const + np.sum(self.crr * fz, axis=-1) + drag

        from lapsim.numerics import secant_root_below_cap

        cap = np.where(np.isfinite(a_cap), a_cap, 100.0 * G)
        return secant_root_below_cap(g, cap, m_tot, self.NEWTON_ITER, self.NEWTON_TOL)

    def traction_accel(self, v):
        """Acceleration (m/s²) of the tire-only constraint combinations at speeds v (independent of gear and
        slip; capped at the front-lift acceleration)."""
        v = np.asarray(v, dtype=float)
        drag = self.k_drag * v * v
        lift = self.a_lift(v)
        a_t = np.full(v.shape, np.inf)
        for terms, mcoef, mextra in self._combos():
            if terms and mcoef == 0.0:
                a_t = np.minimum(a_t, self._traction_root(terms, 0.0, mextra(0.0), v, lift, drag))
        return a_t

    #: slip fixed point: tolerance of the plain iteration (|Φ(κ) − κ|), of the bracketed fallback (bracket width
    #: in κ, residual), the fallback's scan points on [0, κ_ref] and its iteration cap
    KAPPA_TOL = 1e-9
    KAPPA_XTOL = 1e-10
    KAPPA_RTOL = 1e-12     #: the fallback's root: |Φ(κ) − κ| below this (else the bracket closes to KAPPA_XTOL)
    KAPPA_SCAN = 4
    KAPPA_FALLBACK_ITER = 200

    def _slip_context(self, v, gear, shifting, a_t, lift, drag):
        """What one pass of the slip fixed point needs besides κ (arrays of the states' shape)."""
        pt = self.pt
        combos = self._combos()
        rr = self._rolling_coefs(v)
        return {"v": v, "gear": gear, "shifting": shifting, "a_t": a_t, "lift": lift, "drag": drag, "rr": rr,
                "m_mot_g": pt.motor_equivalent_mass(gear),
                "mixed": [c for c in combos if not (c[0] and c[1] == 0.0)],
                "a_shift": self._linear_root(0.0, self.m_wf + self.m_wr, v, lift, drag, rr),
                "m_wu": {"rear": self.m_wf, "front": self.m_wr, "all": 0.0}[pt.drive],
                "m_wd": {"rear": self.m_wr, "front": self.m_wf, "all": self.m_wf + self.m_wr}[pt.drive],
                "kref": None}

    def _slip_pass(self, kappa, c):
        """One pass of the slip fixed point at slip ``kappa``: every channel of that state and the slip Φ(κ) the
        tires need for its drive force (``kappa_new``).  Sets ``c["kref"]`` on the first pass."""
        pt = self.pt
        v, gear, shifting, lift, drag, rr = c["v"], c["gear"], c["shifting"], c["lift"], c["drag"], c["rr"]
        f_t = pt.torque_force(v, gear, kappa)
        f_p = pt.power_force(v, kappa)
        M = np.where(shifting, 0.0, np.minimum(f_t, f_p))
        # below the launch rpm the clutch slips: the engine is held there (its torque at that speed), its
        # inertia decoupled from the car
        slipping = pt.motor_rpm(v, gear, kappa) < pt.clutch_rpm
        m_mot = np.where(shifting | slipping, 0.0, c["m_mot_g"])
        a_m = np.full(v.shape, np.inf)
        a_tm = c["a_t"]
        for terms, mcoef, mextra in c["mixed"]:
            if terms:  # a traction term and a motor term (all-wheel drive, one unit per axle)
                a_tm = np.minimum(a_tm, self._traction_root(terms, mcoef * M, mextra(m_mot), v, lift, drag))
            else:
                a_m = np.minimum(a_m, self._linear_root(mcoef * M, mextra(m_mot), v, lift, drag, rr))
        ax = np.where(shifting, c["a_shift"], np.minimum(np.minimum(a_tm, a_m), lift))
        fz = self.loads(v, ax)
        cap_f, cap_r = self.axle_caps(fz)
        cap = {"rear": cap_r, "front": cap_f, "all": cap_f + cap_r}[pt.drive]
        # tire force of the driven axles = total minus what the undriven wheels need (negative)
        rolling = np.sum(self.crr * fz, axis=-1)
        f_drive = self.m * ax + c["m_wu"] * ax + rolling + drag
        f_hub = np.where(shifting, 0.0, f_drive + c["m_wd"] * ax)  # torque/r delivered to the driven hubs
        u = np.where(cap > 0, np.maximum(f_drive, 0.0) / np.where(cap > 0, cap, 1.0), 1.0)
        if c["kref"] is None:  # reference slip at the first iterate's loads (it varies little with load)
            c["kref"] = self.grip.kappa(fz)[..., list(self.driven)].mean(axis=-1)
        kappa_new = np.where(shifting, 0.0, c["kref"] * slip_shape(u))
        return {"f_t": f_t, "f_p": f_p, "M": M, "m_mot": m_mot, "a_m": a_m, "a_tm": a_tm, "ax": ax, "fz": fz,
                "cap": cap, "rolling": rolling, "f_drive": f_drive, "f_hub": f_hub, "kappa_new": kappa_new}

    #: the channels of a slip pass that depend on the element only (merged element by element)
    _PASS_KEYS = ("f_t", "f_p", "M", "m_mot", "a_m", "a_tm", "ax", "fz", "cap", "rolling", "f_drive", "f_hub")

    def _slip_fallback(self, c, bad):
        """:meth:`_slip_solve` of the elements ``bad`` only (compacted; a subclass's per-element ``ay`` too).

        Returns (pass dict of the states' shape, with ``kappa_new``, valid at ``bad``; converged mask, True
        off ``bad``)."""
        shape = bad.shape
        if bad.all():
            return self._slip_solve(c, bad)
        ix = np.nonzero(bad)
        sub = dict(c)
        for key in ("v", "gear", "shifting", "a_t", "lift", "drag", "m_mot_g", "a_shift", "kref"):
            sub[key] = np.broadcast_to(c[key], shape)[ix]
        sub["rr"] = (np.broadcast_to(c["rr"][0], shape)[ix], c["rr"][1])
        ay = getattr(self, "ay", None)  # the combined (GGV) model's lateral acceleration, per element
        per_element = ay is not None and np.shape(ay) == shape
        if per_element:
            self.ay = np.asarray(ay)[ix]
        try:
            q, ok_sub = self._slip_solve(sub, np.ones(len(ix[0]), dtype=bool))
        finally:
            if per_element:
                self.ay = ay
        out = {}
        for key, x in q.items():
            full = np.zeros(shape + np.shape(x)[1:], dtype=np.asarray(x).dtype)
            full[ix] = x
            out[key] = full
        ok = np.ones(shape, dtype=bool)
        ok[ix] = ok_sub
        return out, ok

    def _slip_solve(self, c, bad):
        """The slip fixed point κ = Φ(κ) of the elements ``bad`` (boolean, the states' shape) that the plain
        iteration did not converge, solved as a root of r(κ) = Φ(κ) − κ (docs/physics-longitudinal.md §1).

        r(0) = Φ(0) ≥ 0 and r(κ_ref) ≤ 0 (Φ ≤ κ_ref), so a scan of ``KAPPA_SCAN`` + 1 points on [0, κ_ref] finds
        the first sign change (+ to −: the least slip at which the tires' slip falls through the powertrain's
        demand, a stable state of the wheel), refined by Illinois with a bisection safeguard to a bracket of
        ``KAPPA_XTOL``.  The root is the bracket's middle if the states at its two ends agree (ax within 1e-9
        relative): r may be steep there (Φ has an infinite slope at u = 1) but is continuous.  The scan includes
        both sides of the slips at which the engine reaches the rev limit and the clutch rpm, so a jump is
        bracketed by the scan itself.

        r is continuous except where the engine reaches the rev limit (torque → 0) or the clutch rpm (its
        inertia couples); both make r jump down, and a bracket that closes on such a jump has no fixed point.
        The state there is the *sliding* one: the limiter (or the slipping clutch) holds the engine at that rpm,
        the slip is the one of that rpm, κ*, and the driven tires deliver the force of κ*
        (u* = 1.5·s − 0.5·s³, s = κ*/κ_ref) — less than the powertrain could give on the lower-slip side, more
        than on the other.  Its acceleration solves (m + m_wu)·a + R(a) + D = u*·P(a), bracketed by the two
        sides' accelerations (:meth:`_sliding`).  An element with neither (iteration cap, or a sliding
        bracket without a sign change) is flagged not converged.  Every element stops on its own.

        Returns (pass dict as :meth:`_slip_pass` with kappa, at the ``bad`` elements; converged mask)."""
        kref = c["kref"]
        shape = kref.shape
        zero = np.zeros(shape)
        ev = lambda k: self._slip_pass(k, c)  # noqa: E731
        # scan: first point with r <= 0
        p0 = ev(np.where(bad, 0.0, zero))
        lo, r_lo = zero.copy(), p0["kappa_new"] - 0.0
        exact = bad & (r_lo <= 0.0)  # Φ(0) = 0: κ = 0 (no drive force)
        found = ~bad | exact
        hi, r_hi = kref.copy(), np.full(shape, -1.0)
        # the scan points: the grid, and both sides of the slips at which the engine reaches the rev limit or
        # the clutch rpm (r's only jumps), so that a jump is bracketed at once
        pts = [kref * (j / self.KAPPA_SCAN) for j in range(1, self.KAPPA_SCAN)] + [kref]
        cr = self.pt.motor_rpm(c["v"], c["gear"], 0.0)
        d = 0.25 * self.KAPPA_XTOL
        with np.errstate(divide="ignore", invalid="ignore"):
            for rpm_s in (self.pt.rev_limit, self.pt.clutch_rpm):
                ks = np.where(cr > 0.0, rpm_s / np.where(cr > 0.0, cr, 1.0) - 1.0, np.nan)
                ks = np.where((ks - d > 0.0) & (ks + d < kref), ks, np.nan)
                pts += [ks - d, ks + d]
        pts = np.sort(np.stack(pts, axis=-1), axis=-1)  # NaN (no such slip) last, after κ_ref
        for j in range(pts.shape[-1]):
            kj = pts[..., j]
            use = ~found & np.isfinite(kj)
            if not use.any():
                break
            kj = np.where(use, kj, 0.0)
            r = ev(kj)["kappa_new"] - kj
            newly = use & (r <= 0.0)
            hi, r_hi = np.where(newly, kj, hi), np.where(newly, r, r_hi)
            found = found | newly
            step = use & ~newly
            lo, r_lo = np.where(step, kj, lo), np.where(step, r, r_lo)
        root = exact | (bad & (r_hi == 0.0))
        x = np.where(exact, 0.0, hi)
        act = bad & ~root
        side = np.zeros(shape)
        width_old = hi - lo
        it = 0
        while act.any() and it < self.KAPPA_FALLBACK_ITER:
            it += 1
            den = r_lo - r_hi
            xs = np.where(den > 0, hi + r_hi * (hi - lo) / np.where(den > 0, den, 1.0), 0.5 * (lo + hi))
            bis = (it % 3 == 0) & ((hi - lo) > 0.5 * width_old)  # Illinois stalls (a jump): bisect
            xs = np.where(bis | ~((xs > lo) & (xs < hi)), 0.5 * (lo + hi), xs)
            if it % 3 == 0:
                width_old = np.where(act, hi - lo, width_old)
            r = ev(np.where(act, xs, zero))["kappa_new"] - xs
            hit = act & (np.abs(r) <= self.KAPPA_RTOL)
            pos = act & (r > 0.0)
            neg = act & (r < 0.0)
            r_hi = np.where(pos & (side > 0), 0.5 * r_hi, r_hi)  # Illinois: halve the end kept twice
            r_lo = np.where(neg & (side < 0), 0.5 * r_lo, r_lo)
            lo, r_lo = np.where(pos, xs, lo), np.where(pos, r, r_lo)
            hi, r_hi = np.where(neg, xs, hi), np.where(neg, r, r_hi)
            side = np.where(pos, 1.0, np.where(neg, -1.0, side))
            root = root | hit
            x = np.where(hit, xs, x)
            act = act & ~hit & ((hi - lo) > self.KAPPA_XTOL)
        # the states at both ends of the closed brackets: a continuous root, or a jump (sliding state)
        closed = bad & ~root
        if closed.any():
            p_lo, p_hi = ev(np.where(closed, lo, zero)), ev(np.where(closed, hi, zero))
            da = np.abs(p_hi["ax"] - p_lo["ax"])
            cont = closed & ((hi - lo) <= self.KAPPA_XTOL) & (da <= 1e-9 * (1.0 + np.abs(p_lo["ax"])))
            jump = closed & ((hi - lo) <= self.KAPPA_XTOL) & ~cont
        else:
            cont = jump = closed
        x = np.where(cont, 0.5 * (lo + hi), x)
        p = ev(np.where(root | cont, x, zero))
        p["kappa_new"] = np.where(root | cont, x, p["kappa_new"])
        ok = root | cont
        if jump.any():
            ks = 0.5 * (lo + hi)
            sl = self._sliding(c, p_lo, p_hi, ks, jump)
            for key in self._PASS_KEYS:
                p[key] = np.where(jump if np.ndim(p[key]) == len(shape) else jump[..., None], sl[key], p[key])
            p["kappa_new"] = np.where(jump, ks, p["kappa_new"])
            ok = ok | (jump & sl["ok"])
        return p, ok | ~bad

    def _sliding(self, c, p_lo, p_hi, ks, mask):
        """The sliding state at the jump slip ``ks`` (see :meth:`_slip_fallback`), for the elements ``mask``."""
        pt = self.pt
        v, drag, lift = c["v"], c["drag"], c["lift"]
        s = np.clip(ks / np.where(c["kref"] > 0, c["kref"], 1.0), 0.0, 1.0)
        u_s = 1.5 * s - 0.5 * s ** 3
        m_u = self.m + c["m_wu"]

        def g(a):
            fz = self.loads(v, a)
            cf, cr = self.axle_caps(fz)
            cap = {"rear": cr, "front": cf, "all": cf + cr}[pt.drive]
            return m_u * a + np.sum(self.crr * fz, axis=-1) + drag - u_s * cap

        a_hi, a_lo = np.where(mask, p_lo["ax"], 0.0), np.where(mask, p_hi["ax"], 0.0)
        g_hi, g_lo = g(a_hi), g(a_lo)
        ok = mask & (g_hi >= 0.0) & (g_lo <= 0.0)
        a = np.where(g_hi == 0.0, a_hi, a_lo)
        act = ok & (g_hi != 0.0) & (g_lo != 0.0)
        side = np.zeros(a.shape)
        tol = 1e-13 * (1.0 + np.abs(a_hi))
        for _ in range(200):
            if not act.any():
                break
            den = g_hi - g_lo
            an = np.where(den > 0, a_hi - g_hi * (a_hi - a_lo) / np.where(den > 0, den, 1.0), 0.5 * (a_lo + a_hi))
            an = np.where((an > a_lo) & (an < a_hi), an, 0.5 * (a_lo + a_hi))
            gn = g(an)
            pos, neg = act & (gn > 0.0), act & (gn < 0.0)
            g_lo = np.where(pos & (side > 0), 0.5 * g_lo, g_lo)
            g_hi = np.where(neg & (side < 0), 0.5 * g_hi, g_hi)
            a_hi, g_hi = np.where(pos, an, a_hi), np.where(pos, gn, g_hi)
            a_lo, g_lo = np.where(neg, an, a_lo), np.where(neg, gn, g_lo)
            side = np.where(pos, 1.0, np.where(neg, -1.0, side))
            a = np.where(act, an, a)
            act = act & (gn != 0.0) & ((a_hi - a_lo) > tol)
        ok = ok & ~act
        a = np.minimum(a, lift)
        fz = self.loads(v, a)
        cf, cr = self.axle_caps(fz)
        cap = {"rear": cr, "front": cf, "all": cf + cr}[pt.drive]
        rolling = np.sum(self.crr * fz, axis=-1)
        f_drive = self.m * a + c["m_wu"] * a + rolling + drag
        m_mot = p_lo["m_mot"]  # the lower-slip side's inertia (clutch: slipping; rev limit: engaged)
        # the motor force delivered: the least M at which every combination with a motor term allows a, i.e.
        # the largest of their residuals' roots in M at a: mcoef·M = (m + m_extra)·a + R + D − Σ c·P_j(a)
        axle = (cf, cr)
        M = np.full(a.shape, -np.inf)
        for terms, mcoef, mextra in c["mixed"]:
            need = (self.m + mextra(m_mot)) * a + rolling + drag - sum(cj * axle[j] for j, cj in terms)
            M = np.maximum(M, need / mcoef)
        return {"f_t": p_lo["f_t"], "f_p": p_lo["f_p"], "M": M, "m_mot": m_mot, "a_m": a, "a_tm": p_lo["a_tm"],
                "ax": a, "fz": fz, "cap": cap, "rolling": rolling, "f_drive": f_drive,
                "f_hub": f_drive + c["m_wd"] * a, "ok": ok}

    def slip_elements(self, v, gear, a_t, kref):
        """The bracketed slip solve (:meth:`_slip_fallback`) of drive elements (1-D arrays ``v``, 0-based
        ``gear``, tire-only acceleration ``a_t``, reference slip ``kref``): a dict of ax, M, f_t, f_p, m_mot,
        a_m, a_tm, kappa and ``converged`` (what :class:`DriveBatch` hands over when its iteration stalls)."""
        v = np.asarray(v, dtype=float)
        q = self._slip_elements_jit(v, gear, a_t, kref)
        if q is not None:
            return q
        c = self._slip_context(v, np.asarray(gear), np.zeros(v.shape, dtype=bool), np.asarray(a_t, dtype=float),
                               self.a_lift(v), self.k_drag * v * v)
        c["kref"] = np.asarray(kref, dtype=float)
        p, ok = self._slip_solve(c, np.ones(v.shape, dtype=bool))
        return {"ax": p["ax"], "M": p["M"], "f_t": p["f_t"], "f_p": np.broadcast_to(p["f_p"], v.shape),
                "m_mot": p["m_mot"], "a_m": p["a_m"], "a_tm": p["a_tm"], "kappa": p["kappa_new"], "converged": ok}

    # -- the compiled path (lapsim.vehicle.powertrain_jit) ---------------------------------------------------
    def _jit_pack(self):
        """(kernels, packed rows) for the compiled kernels, or None (numba off); packed once."""
        kern = _kernels()
        if kern is None:
            return None
        pk = self.__dict__.get("_jit_rows")
        if pk is None:
            pk = self._jit_rows = kern.pack_lon(self)
        return kern, pk

    def _jit_lateral(self, shape):
        """The combined model's per-element lateral inputs for a call on ``shape``: (comb, |ay|, lateral force per
        axle (E, 2), lateral load transfer (E, 4)); comb False for the straight line."""
        z = np.zeros((1, 4))
        return False, z[0], z, z

    def _lateral_shape(self):
        """The shape of the combined model's lateral acceleration (() for the straight line)."""
        return ()

    def _elements(self, v, gear, shifting):
        """``v`` broadcast to the shape of the call's elements: v, gear, shifting (and the combined model's ay)."""
        shape = np.broadcast_shapes(v.shape, np.shape(gear), np.shape(shifting), self._lateral_shape())
        return v if shape == v.shape else np.broadcast_to(v, shape)

    def _jit_elements(self, v, gear, shifting):
        """Flat contiguous (v, gear, shifting) for a kernel; a gear that is not a 0-based index in range is a
        ValueError."""
        g = np.asarray(gear)
        if g.dtype.kind not in "iu":
            raise ValueError(f"gear must be a 0-based integer gear index, got dtype {g.dtype}")
        if v.size and g.size and (int(g.min()) < 0 or int(g.max()) >= self.pt.n_gears):  # the gears before
            raise ValueError(f"gear index out of range 0..{self.pt.n_gears - 1}: "       # broadcasting
                             f"{int(g.min())}..{int(g.max())}")
        gf = np.ascontiguousarray(g if g.shape == v.shape else np.broadcast_to(g, v.shape),
                                  dtype=np.int64).reshape(-1)
        sh = np.asarray(shifting, dtype=bool)
        sf = (np.zeros(v.size, dtype=bool) if sh.ndim == 0 and not sh else
              np.ascontiguousarray(sh if sh.shape == v.shape else np.broadcast_to(sh, v.shape)).reshape(-1))
        return np.ascontiguousarray(v, dtype=float).reshape(-1), gf, sf

    def _lon_state_kernel(self, v, gear, shifting, a_traction):
        """The call of :func:`lapsim.vehicle.powertrain_jit.lon_state` behind :meth:`_state_jit`: (kernels, pass
        channels P (E, NO), slip (E,), converged (E,), front lift (E,)), or None where it does not apply."""
        jp = self._jit_pack()
        if jp is None:
            return None
        kern, (F, I, R, (cx, cy, TB)) = jp
        lat = self._jit_lateral(v.shape)
        els = self._jit_elements(v, gear, shifting)
        if lat is None or els is None:
            return None
        comb, ay_abs, need, fzay = lat
        vf, gf, sf = els
        E = vf.size
        has_at = a_traction is not None
        at_in = (np.ascontiguousarray(np.broadcast_to(np.asarray(a_traction, dtype=float), v.shape)).reshape(-1)
                 if has_at else np.zeros(1))
        P = np.empty((E, kern.NO))
        kappa = np.empty(E)
        conv = np.empty(E, dtype=bool)
        rep = 1 if has_at else _node_repeat(v, (need, fzay) if comb else ())
        lift = kern.lon_state(F, I, R, cx, cy, TB, vf, gf, sf, at_in, has_at, comb, ay_abs, need, fzay, rep,
                              self.KAPPA_ITER, self.KAPPA_TOL, self.KAPPA_SCAN, self.KAPPA_XTOL, self.KAPPA_RTOL,
                              self.KAPPA_FALLBACK_ITER, self.NEWTON_ITER, self.NEWTON_TOL, P, kappa, conv)
        return kern, P, kappa, conv, lift

    def _ax_jit(self, v, gear, shifting=False):
        """(ax, converged) of :meth:`state` at the same elements (the same kernel call, the other channels not
        assembled), or None where the kernel does not apply."""
        v = self._elements(v, gear, shifting)
        out = self._lon_state_kernel(v, gear, shifting, None)
        if out is None:
            return None
        kern, P, _kappa, conv, _lift = out
        return P[:, kern.O_AX].reshape(v.shape), conv.reshape(v.shape)

    def _state_jit(self, v, gear, shifting, a_traction):
        """:meth:`state` by :func:`lapsim.vehicle.powertrain_jit.lon_state`, or None where it does not apply."""
        out = self._lon_state_kernel(v, gear, shifting, a_traction)
        if out is None:
            return None
        kern, P, kappa, conv, lift = out
        sh = v.shape
        col = lambda j: P[:, j].reshape(sh)  # noqa: E731
        pt = self.pt
        kappa = kappa.reshape(sh)
        gear = np.broadcast_to(np.asarray(gear), sh)
        shifting = np.broadcast_to(np.asarray(shifting, dtype=bool), sh)
        rpm = np.maximum(pt.motor_rpm(v, gear, kappa), pt.clutch_rpm)
        m_w_undriven = {"rear": self.m_wf, "front": self.m_wr, "all": 0.0}[pt.drive]
        return LongState.assemble(v=v, shifting=shifting, ax=col(kern.O_AX), a_t=col(kern.O_ATM),
                                  a_m=col(kern.O_AM), lift=lift.reshape(sh),
                                  fz=P[:, kern.O_FZ:kern.O_FZ + 4].reshape(sh + (4,)), cap=col(kern.O_CAP),
                                  rolling=col(kern.O_ROLL), f_drive=col(kern.O_FDRIVE), f_hub=col(kern.O_FHUB),
                                  M=col(kern.O_M), f_t=col(kern.O_FT), f_p=col(kern.O_FP), m_mot=col(kern.O_MMOT),
                                  kappa=kappa, rpm=rpm, drag=self.k_drag * v * v, converged=conv.reshape(sh),
                                  efficiency=pt.efficiency, m_w_undriven=m_w_undriven, m_wf=self.m_wf,
                                  m_wr=self.m_wr)

    def _slip_elements_jit(self, v, gear, a_t, kref):
        """:meth:`slip_elements` by :func:`lapsim.vehicle.powertrain_jit.lon_slip_elements` (straight line only),
        or None where it does not apply."""
        jp = self._jit_pack()
        if jp is None or v.ndim != 1:
            return None
        lat = self._jit_lateral(v.shape)
        els = self._jit_elements(v, gear, False)
        if lat is None or lat[0] or els is None:
            return None
        kern, (F, I, R, (cx, cy, TB)) = jp
        vf, gf, _ = els
        E = vf.size
        P = np.empty((E, kern.NO))
        kappa = np.empty(E)
        conv = np.empty(E, dtype=bool)
        kern.lon_slip_elements(F, I, R, cx, cy, TB, vf, gf, np.ascontiguousarray(a_t, dtype=float).reshape(-1),
                               np.ascontiguousarray(kref, dtype=float).reshape(-1), self.KAPPA_SCAN,
                               self.KAPPA_XTOL, self.KAPPA_RTOL, self.KAPPA_FALLBACK_ITER, P, kappa, conv)
        return {"ax": P[:, kern.O_AX], "M": P[:, kern.O_M], "f_t": P[:, kern.O_FT], "f_p": P[:, kern.O_FP],
                "m_mot": P[:, kern.O_MMOT], "a_m": P[:, kern.O_AM], "a_tm": P[:, kern.O_ATM], "kappa": kappa,
                "converged": conv}

    def state(self, v, gear=0, shifting=False, a_traction=None) -> LongState:
        """Every straight-line channel at speeds ``v`` in 0-based ``gear`` (``shifting``: drive cut).

        ``a_traction``: :meth:`traction_accel` at these speeds if already known (tables over many gears).
        The slip fixed point κ = Φ(κ) is iterated element by element (at most ``KAPPA_ITER`` passes): a pass
        at κ gives f = Φ(κ); an element stops when |f − κ| < ``KAPPA_TOL`` (κ := f, that pass's state).  Else,
        after a plain step (κ = Φ(x), x the previous iterate), the next iterate is Aitken's (Steffensen's)
        x_A = f − (f − κ)² / ((f − κ) − (κ − x)) when the denominator is ≠ 0 and 0 ≤ x_A ≤ κ_ref (else f);
        after an accepted x_A the next step is plain.  (The plain iteration converges linearly, ~7 passes to
        1e-9; this one ~4.)  An element whose residual after an Aitken step is not below half the one before it
        (not contracting), or still unconverged at its last pass, is solved by :meth:`_slip_fallback`, and
        ``converged`` flags the ones that still are not; a NaN residual stops an element with its pass."""
        v = self._elements(np.asarray(v, dtype=float), gear, shifting)
        jst = self._state_jit(v, gear, shifting, a_traction)
        if jst is not None:  # the compiled kernel: the same equations and stopping rules (to rounding)
            return jst
        gear = np.broadcast_to(np.asarray(gear), v.shape)
        shifting = np.broadcast_to(np.asarray(shifting, dtype=bool), v.shape)
        pt = self.pt
        drag = self.k_drag * v * v
        lift = self.a_lift(v)
        # combinations without the powertrain: independent of gear and slip, solved once
        a_t = self.traction_accel(v) if a_traction is None else np.broadcast_to(a_traction, v.shape)
        c = self._slip_context(v, gear, shifting, a_t, lift, drag)
        kappa = np.zeros(v.shape)
        xprev = np.zeros(v.shape)
        dprev = np.full(v.shape, np.inf)
        plain = np.zeros(v.shape, dtype=bool)  # kappa = Φ(xprev): the next pass may extrapolate
        aitk = np.zeros(v.shape, dtype=bool)   # kappa came from an accepted Aitken step
        active = np.ones(v.shape, dtype=bool)
        bad = np.zeros(v.shape, dtype=bool)    # handed to the fallback
        p = None
        for it in range(self.KAPPA_ITER):
            q = self._slip_pass(kappa, c)
            if p is None:
                p = q
            else:  # the elements still iterating take the new pass, the stopped ones keep theirs
                for key in self._PASS_KEYS + ("kappa_new",):
                    m = active if np.ndim(q[key]) == v.ndim else active[..., None]
                    p[key] = np.where(m, q[key], p[key])
            f = q["kappa_new"]
            d = np.abs(f - kappa)
            conv = active & (d < self.KAPPA_TOL)
            real = active & ~conv & (d == d)
            stall = real & ((it == self.KAPPA_ITER - 1) | (aitk & (d > 0.5 * dprev)))
            step = real & ~stall
            with np.errstate(divide="ignore", invalid="ignore"):
                den = (f - kappa) - (kappa - xprev)
                xa = f - ((f - kappa) * (f - kappa)) / den
            acc = step & plain & (den != 0.0) & (xa >= 0.0) & (xa <= c["kref"])
            nxt = np.where(acc, xa, f)
            xprev = np.where(step, kappa, xprev)
            dprev = np.where(step, d, dprev)
            kappa = np.where(step, nxt, np.where(active, f, kappa))
            aitk = np.where(step, acc, aitk)
            plain = np.where(step, ~acc, plain)
            bad |= stall
            active &= ~(conv | stall | (d != d))  # NaN: stops with this pass's row, no fallback
            if not active.any():
                break
        converged = not bad.any()
        ok = np.ones(v.shape, dtype=bool)
        if not converged:
            q, ok = self._slip_fallback(c, bad)
            for key in self._PASS_KEYS:
                m = bad if np.ndim(p[key]) == v.ndim else bad[..., None]
                p[key] = np.where(m, q[key], p[key])
            kappa = np.where(bad, q["kappa_new"], kappa)
        f_t, f_p, M, m_mot, a_m, a_tm, ax, fz, cap, rolling, f_drive, f_hub = (p[k] for k in self._PASS_KEYS)
        m_w_undriven = c["m_wu"]
        rpm = np.maximum(pt.motor_rpm(v, gear, kappa), pt.clutch_rpm)
        return LongState.assemble(v=v, shifting=shifting, ax=ax, a_t=a_tm, a_m=a_m, lift=lift, fz=fz, cap=cap,
                                  rolling=rolling, f_drive=f_drive, f_hub=f_hub, M=M, f_t=f_t, f_p=f_p, m_mot=m_mot,
                                  kappa=kappa, rpm=rpm, drag=drag, converged=ok, efficiency=pt.efficiency,
                                  m_w_undriven=m_w_undriven, m_wf=self.m_wf, m_wr=self.m_wr)

    def ax_max(self, v, gear=None):
        """Largest straight-line acceleration (m/s²) at speeds v: best gear (or the given one), ay = 0."""
        v = np.asarray(v, dtype=float)
        if gear is not None:
            return self.state(v, gear).ax
        vv, gg = all_gears(v, self.pt.n_gears)
        fast = self._ax_jit(vv, gg) if "state" not in self.__dict__ else None
        if fast is not None:  # the compiled state's ax (what state(vv, gg).ax returns)
            ax = fast[0]
            return ax[..., 0].copy() if ax.shape[-1] == 1 else np.max(ax, axis=-1)  # one gear: its own max
        return np.max(self.state(vv, gg).ax, axis=-1)


# ------------------------------------------------------------------------------------------------------------
# many cars at once (the acceleration event's batched path; the sweep calls it per chunk)

def _grip_from_arrays(fz, drive, brake, kappa_ref) -> GripTable:
    g = GripTable.__new__(GripTable)
    g.fz, g.drive, g.brake, g.kappa_ref = fz, drive, brake, kappa_ref
    n = len(fz)
    g._dfz = fz[1] - fz[0]
    g._inv_dfz = 1.0 / g._dfz
    g._offsets = np.arange(4) * n
    g._flat = {id(t): (t.ravel().copy(), np.diff(t, axis=1, append=t[:, -1:]).ravel())
               for t in (g.drive, g.brake, g.kappa_ref)}
    return g


def grip_tables(specs, n: int = 257, tires=None) -> list[GripTable]:
    """:class:`GripTable` of many cars: ``specs`` = [(car, fz_max, launch_slip), ...].

    The same tables as ``GripTable(car, fz_max, n, launch_slip)`` element for element, but every tire model
    object is evaluated once for the whole list (its rows stacked), and identical inputs (same tire object,
    inclination, load grid and launch slip -- e.g. variants that differ only in mass distribution) once only.

    Each table is kept for its :class:`lapsim.vehicle.car.Car` object while the object lives (per load range,
    grid size and launch slip; a car is immutable; the tables are shared, never modified), so the straight-line models of several events
    of one car (the acceleration event's, the GGV build's) tabulate its tires once.
    """
    from lapsim.vehicle.car import Car

    specs = list(specs)
    tires = None if tires is None else list(tires)
    done: dict = {}
    todo = []
    for j, (car, fz_max, launch) in enumerate(specs):
        key = (float(fz_max), int(n), None if launch is None else float(launch))
        cache = _car_grips(car, create=False) if type(car) is Car else None
        own = tires is None or _same_tires(tires[j], car)
        if cache is not None and own and key in cache:
            done[j] = cache[key]
        else:
            todo.append(j)
    if todo:
        built = _grip_tables([specs[j] for j in todo], n, None if tires is None else [tires[j] for j in todo])
        for j, g in zip(todo, built):
            done[j] = g
            car, fz_max, launch = specs[j]
            if type(car) is Car and (tires is None or _same_tires(tires[j], car)):
                key = (float(fz_max), int(n), None if launch is None else float(launch))
                _car_grips(car, create=True)[key] = g
    return [done[j] for j in range(len(specs))]


def _car_grips(car, create):
    """The grip tables kept for ``car`` (a dict {(fz_max, n, launch slip): GripTable} in the car object's
    :meth:`~lapsim.vehicle.car.Car.memo`, so it goes with the car and is never pickled: GripTable._flat is keyed
    by the arrays' ids), or None (``create`` False and none kept, or not a Car)."""
    memo = getattr(type(car), "memo", None)
    if memo is None:
        return {} if create else None
    d = car.memo()
    tables = d.get("grip_tables")
    if tables is None and create:
        tables = d["grip_tables"] = {}
    return tables


def _same_tires(pair, car) -> bool:
    """``pair`` is the car's own (front, rear) tire objects."""
    return type(car).__name__ == "Car" and all(a is b for a, b in zip(pair, car.tires()))


def _grip_tables(specs, n, tires) -> list[GripTable]:
    """:func:`grip_tables` computed (no cache)."""
    tires_of = {} if tires is None else {id(spec[0]): t for spec, t in zip(specs, tires)}
    keys, rows = [], {}  # per spec: 4 corners × (peak key, drive key, kappa key); rows: key -> (tire, fz, gamma, side)
    grids = {}
    for car, fz_max, launch in specs:
        gk = (float(fz_max), n)
        if gk not in grids:
            grids[gk] = np.linspace(0.0, fz_max, n)
        fz = grids[gk]
        tf, tr = tires_of.get(id(car)) or car.tires()
        cam_f = math.radians(car.suspension.camber_front_deg)
        cam_r = math.radians(car.suspension.camber_rear_deg)
        corners = ((tf, -cam_f, 1), (tf, cam_f, -1), (tr, -cam_r, 1), (tr, cam_r, -1))
        ck = []
        for tire, gamma, side in corners:
            pk = ("mu", id(tire), gamma, gk)
            rows.setdefault(pk, (tire, fz, gamma, side, None))
            if launch is None:
                kk = ("kref", id(tire), gamma, gk)
                rows.setdefault(kk, (tire, fz, gamma, side, None))
                ck.append((pk, pk, kk, None))
            else:
                dk = ("fx", id(tire), gamma, side, float(launch), gk)
                rows.setdefault(dk, (tire, fz, gamma, side, float(launch)))
                ck.append((pk, dk, None, float(launch)))
        keys.append((fz, ck))
    # evaluate: one call per (kind, tire object, launch slip) on the stacked rows
    groups: dict = {}
    for key, (tire, fz, gamma, side, launch) in rows.items():
        groups.setdefault((key[0], key[1], launch), []).append(key)
    values = {}
    tires = {}
    for (kind, tid, launch), ks in groups.items():
        tire = rows[ks[0]][0]
        tires[tid] = tire
        fz = np.stack([rows[k][1] for k in ks])
        gamma = np.array([[rows[k][2]] for k in ks])
        if kind == "mu":
            out = np.asarray(tire.mu_x(fz, gamma), dtype=float) * fz
        elif kind == "kref":
            out = np.asarray(tire.peak_slip_ratio(np.maximum(fz, 1.0), gamma), dtype=float) * np.ones_like(fz)
        else:
            side = np.array([[rows[k][3]] for k in ks])
            out = np.maximum(np.asarray(tire.forces(fz, launch, 0.0, gamma, side)[0], dtype=float), 0.0)
        out = np.broadcast_to(out, fz.shape)
        for i, k in enumerate(ks):
            values[k] = out[i]
    for tire in tires.values():
        tire.warnings()  # table building may touch the model's range edges; not the run's business
    out = []
    for fz, ck in keys:
        brake = np.array([values[pk] for pk, _, _, _ in ck])
        drive = np.array([values[dk] for _, dk, _, _ in ck])
        kref = np.array([values[kk] if kk is not None else np.full_like(fz, la) for _, _, kk, la in ck])
        out.append(_grip_from_arrays(fz, drive, brake, kref))
    return out


def longitudinal_many(cars) -> list["Longitudinal"]:
    """:func:`longitudinal` of many cars, their grip tables built together (:func:`grip_tables`)."""
    cars = list(cars)
    lons = []
    for car in cars:
        lon = Longitudinal.__new__(Longitudinal)
        lon._setup(car)
        lons.append(lon)
    tires = [car.tires() for car in cars]
    grips = grip_tables([(lon.car, lon.fz_table_max, lon.pt.launch_slip_ratio) for lon in lons], tires=tires)
    for lon, g, t in zip(lons, grips, tires):
        lon.grip = g
        lon.tire_models = t  # (front, rear) tire objects, fetched once
    return lons


def _bcast(x, shape):
    """np.broadcast_to, skipped when x already has the shape (broadcast_to costs ~10 µs a call)."""
    x = np.asarray(x, dtype=float)
    return x if x.shape == shape else np.broadcast_to(x, shape)


def batch_signature(lon: "Longitudinal"):
    """Structure of a car's straight-line model: cars with equal signatures share one :class:`DriveBatch`."""
    pt = lon.pt
    s = pt.torque_split_front
    split = None if pt.drive != "all" else ("ideal" if s is None else "rear" if s <= 0.0 else
                                            "front" if s >= 1.0 else "fixed")
    return (pt.drive, pt.layout, pt.differential, bool(pt.torque_vectoring), split, len(lon.grip.fz),
            lon.driven)


class DriveBatch:
    """The straight-line model of n cars of one :func:`batch_signature`, parameters stacked on a leading
    variant axis, evaluated on element arrays of shape (n, K) (the acceleration event's tables and traces).

    :meth:`state` is :meth:`Longitudinal.state` (the same equations and, largely, the same operations), with
    iterations that stop for each variant or element on its own so that no result depends on the rest of the
    batch: the secant roots stop when the variant's own ``valid`` elements have converged; the slip fixed point
    stops element by element (only the unconverged elements are evaluated again), except for ideal all-wheel
    drive with a unit per axle/wheel, whose mixed tire/motor roots stop per variant.  Longitudinal.state stops
    all of its elements together, so the two agree to the fixed point's tolerance (slip 1e-9), not bit for bit.
    """

    NEWTON_ITER = Longitudinal.NEWTON_ITER
    NEWTON_TOL = Longitudinal.NEWTON_TOL
    KAPPA_ITER = Longitudinal.KAPPA_ITER
    #: elements per block of the slip fixed point (its working set stays in the CPU cache)
    BLOCK = 32768

    def __init__(self, lons):
        self.lons = list(lons)
        n = self.n = len(self.lons)
        sig = {batch_signature(lon) for lon in self.lons}
        if len(sig) != 1:
            raise ValueError("DriveBatch needs cars of one batch_signature")
        lon0 = self.lons[0]
        pt0 = lon0.pt
        self.drive, self.layout, self.differential = pt0.drive, pt0.layout, pt0.differential
        self.torque_vectoring = bool(pt0.torque_vectoring)
        self.split = batch_signature(lon0)[4]
        self.driven = lon0.driven
        col = lambda f: np.array([float(f(lon)) for lon in self.lons]).reshape(n, 1)  # noqa: E731
        self.m = col(lambda l: l.m)
        self.c0 = np.array([l.c0 for l in self.lons]).reshape(n, 1, 4)
        self.cv2 = np.array([l.cv2 for l in self.lons]).reshape(n, 1, 4)
        self.cax = np.array([l.cax for l in self.lons]).reshape(n, 1, 4)
        self.crr = np.array([l.crr for l in self.lons]).reshape(n, 1, 4)
        self.k_drag = col(lambda l: l.k_drag)
        self.r_f, self.r_r = col(lambda l: l.r_f), col(lambda l: l.r_r)
        self.m_wf, self.m_wr = col(lambda l: l.m_wf), col(lambda l: l.m_wr)
        self.r1 = col(lambda l: np.sum(l.crr * l.cax))
        pts = [l.pt for l in self.lons]
        self.pts = pts
        self.n_gears = np.array([p.n_gears for p in pts])
        g = self.g_max = int(self.n_gears.max())
        # gears padded with the top gear (a duplicate row, never engaged)
        self.ratios = np.array([np.r_[p.ratios, np.full(g - p.n_gears, p.ratios[-1])] for p in pts])
        self.motors = col(lambda l: l.pt.motors)
        self.eff = col(lambda l: l.pt.efficiency)
        self.radius = col(lambda l: l.pt.radius)
        self.motor_inertia = col(lambda l: l.pt.motor_inertia)
        self.p_lim = col(lambda l: np.inf if l.pt.power_limit is None else l.pt.power_limit)
        self.clutch = col(lambda l: l.pt.clutch_rpm)
        self.rev = col(lambda l: l.pt.rev_limit)
        self.shift_time = np.array([p.shift_time for p in pts])
        s = [p.torque_split_front for p in pts]
        self.s = col(lambda l: 0.5 if l.pt.torque_split_front is None else l.pt.torque_split_front)
        if self.differential == "limited_slip":
            self.lsd_tbr = col(lambda l: l.pt.lsd_bias_ratio)
            self.lsd_pre_f = col(lambda l: l.pt.lsd_preload) / self.r_f
            self.lsd_pre_r = col(lambda l: l.pt.lsd_preload) / self.r_r
        del s
        # torque curves: one np.interp per distinct curve
        curves: dict = {}
        for k, p in enumerate(pts):
            curves.setdefault((p.rpm.tobytes(), p.torque.tobytes()), (p.rpm, p.torque, []))[2].append(k)
        self._curves = [(r, t, np.array(ix)) for r, t, ix in curves.values()]
        # grip tables, flat: index (k·4 + corner)·nf + i
        nf = self.nf = len(lon0.grip.fz)
        self.inv_dfz = np.array([l.grip._inv_dfz for l in self.lons]).reshape(n, 1, 1)
        self.offsets = ((np.arange(n)[:, None] * 4 + np.arange(4)) * nf).reshape(n, 1, 4)
        self._tab = {}
        for name in ("drive", "kappa_ref"):
            flats = [l.grip._flat[id(getattr(l.grip, name))] for l in self.lons]
            self._tab[name] = (np.concatenate([f for f, _ in flats]), np.concatenate([s_ for _, s_ in flats]))

    # -- pieces (vectorised as Longitudinal's, per-variant parameters broadcast) -----------------------------
    def _lookup(self, name, fz):
        x = np.minimum(np.maximum(fz * self.inv_dfz, 0.0), self.nf - 1.000001)
        i = x.astype(np.int64)
        idx = i + self.offsets
        flat, slope = self._tab[name]
        return flat[idx] + slope[idx] * (x - i)

    def loads(self, v, a):
        v = v[..., None]
        a = a[..., None]
        return self.c0 + self.cv2 * v * v + self.cax * a

    def a_lift(self, v):
        jp = self._jit_pack() if np.ndim(v) == 2 else None
        if jp is not None:
            v = np.ascontiguousarray(v, dtype=float)
            out = np.empty(v.shape)
            jp[0].batch_lift(jp[1][0], v, out)
            return out
        base = self.c0[..., :2] + self.cv2[..., :2] * (v[..., None] ** 2)
        cax = self.cax[..., :2]
        with np.errstate(divide="ignore"):
            lim = np.where(cax < 0, base / np.maximum(-cax, 1e-300), np.inf)
        return np.min(lim, axis=-1)

    def _axle(self, lo_hi, pre):
        lo, hi = lo_hi
        if self.layout == "per_wheel":
            return lo + hi if self.torque_vectoring else 2.0 * lo
        if self.differential == "locked":
            return lo + hi
        if self.differential == "limited_slip":
            return lo + np.minimum(hi, self.lsd_tbr * lo + pre)
        return 2.0 * lo

    def axle_caps(self, fz):
        p = self._lookup("drive", fz)
        pf = (np.minimum(p[..., 0], p[..., 1]), np.maximum(p[..., 0], p[..., 1]))
        pr = (np.minimum(p[..., 2], p[..., 3]), np.maximum(p[..., 2], p[..., 3]))
        lsd = self.differential == "limited_slip"
        return (self._axle(pf, self.lsd_pre_f if lsd else None), self._axle(pr, self.lsd_pre_r if lsd else None))

    def _combos(self):
        """As :meth:`Longitudinal._combos`, plus a flag: True for the tire-only combinations."""
        m_wf, m_wr = self.m_wf, self.m_wr
        if self.drive in ("rear", "front") or self.split in ("rear", "front"):
            j = 1 if (self.drive == "rear" or self.split == "rear") else 0
            m_wj, m_wu = (m_wr, m_wf) if j == 1 else (m_wf, m_wr)
            return [(((j, 1.0),), 0.0, lambda mm: m_wu, True), ((), 1.0, lambda mm: mm + m_wj + m_wu, False)]
        per_axle = self.layout in ("per_axle", "per_wheel")
        if self.split == "ideal":
            combos = [(((0, 1.0), (1, 1.0)), 0.0, lambda mm: 0.0, True),
                      ((), 1.0, lambda mm: mm + m_wf + m_wr, False)]
            if per_axle:
                combos += [(((0, 1.0),), 0.5, lambda mm: 0.5 * mm + m_wr, False),
                           (((1, 1.0),), 0.5, lambda mm: 0.5 * mm + m_wf, False)]
            return combos
        s = self.s
        combos = [(((0, 1.0 / s),), 0.0, lambda mm: m_wf + m_wr - m_wf / s, True),
                  (((1, 1.0 / (1 - s)),), 0.0, lambda mm: m_wf + m_wr - m_wr / (1 - s), True)]
        if per_axle:
            combos += [((), 0.5 / s, lambda mm: m_wf + m_wr + 0.5 * mm / s, False),
                       ((), 0.5 / (1 - s), lambda mm: m_wf + m_wr + 0.5 * mm / (1 - s), False)]
        else:
            combos += [((), 1.0, lambda mm: mm + m_wf + m_wr, False)]
        return combos

    def _rolling_coefs(self, v):
        v2 = v[..., None] ** 2
        return np.sum(self.crr * (self.c0 + self.cv2 * v2), axis=-1), self.r1

    def _linear_root(self, force, m_extra, a_cap, drag, rr):
        r0, r1 = rr
        return np.minimum((force - r0 - drag) / (self.m + m_extra + r1), a_cap)

    @staticmethod
    def _undone(err, valid):
        """(n,) True where a variant still has a valid element with ``err`` True."""
        return np.any(err & valid, axis=tuple(range(1, err.ndim)))

    def _traction_root(self, terms, const, m_extra, v, a_cap, drag, valid, L0=None, r0=None):
        """Root of :meth:`Longitudinal._traction_root`'s g(a) (secant from the cap, capped), element by element:
        each element stops when its own step is below the tolerance (the iteration is exact once two iterates
        share a linear piece of the tabulated capacity), only the unconverged elements are evaluated again, in
        cache-sized blocks.  Only the corners of the axles in ``terms`` are looked up; R(a) = r0 + r1·a."""
        n, K = v.shape
        E = n * K
        axles = sorted({j for j, _ in terms})
        corners = [c for j in axles for c in (2 * j, 2 * j + 1)]
        nc = len(corners)
        vv = v[..., None]
        if L0 is None:
            L0 = self.c0 + self.cv2 * vv * vv
        if r0 is None:
            r0 = np.sum(self.crr * (self.c0 + self.cv2 * vv ** 2), axis=-1)
        b2 = lambda x: _bcast(x, (n, K)).reshape(E)  # noqa: E731
        b3 = lambda x: _bcast(x, (n, K, nc)).reshape(E, nc)  # noqa: E731
        m_tot = b2(self.m + m_extra)
        lsd = self.differential == "limited_slip"
        cols = [b2(r0 - const + drag), b2(self.m + m_extra + self.r1), b2(self.inv_dfz.reshape(n, 1))]
        cols += [b2(_bcast(c, (n, 1))) for _, c in terms]
        if lsd:
            cols += [b2(self.lsd_tbr)] + [b2(self.lsd_pre_f if j == 0 else self.lsd_pre_r) for j in axles]
        cols += [b3(L0[..., corners])[:, i] for i in range(nc)]
        cols += [b3(self.cax[..., corners])[:, i] for i in range(nc)]
        cols += [b3(self.offsets[..., corners])[:, i].astype(float) for i in range(nc)]
        P = np.stack(cols)
        nt = len(terms)
        i_c = 3 + nt + ((1 + len(axles)) if lsd else 0)
        tab, slope = self._tab["drive"]
        nf1 = self.nf - 1.000001
        kk = [2 * axles.index(j) for j, _ in terms]

        def g(a, Q):
            tot = Q[0] + Q[1] * a
            x = np.minimum(np.maximum((Q[i_c:i_c + nc] + Q[i_c + nc:i_c + 2 * nc] * a) * Q[2], 0.0), nf1)
            j = x.astype(np.int64)
            idx = j + Q[i_c + 2 * nc:i_c + 3 * nc].astype(np.int64)
            p = tab[idx] + slope[idx] * (x - j)
            for t, k in enumerate(kk):
                lo, hi = np.minimum(p[k], p[k + 1]), np.maximum(p[k], p[k + 1])
                if lsd:
                    cap_j = lo + np.minimum(hi, Q[3 + nt] * lo + Q[4 + nt + k // 2])
                else:
                    cap_j = self._axle((lo, hi), None)
                tot = tot - Q[3 + t] * cap_j
            return tot

        cap = b2(np.where(np.isfinite(a_cap), a_cap, 100.0 * G))
        out = cap.copy()
        B = self.BLOCK
        for s in range(0, E, B):
            Q = P[:, s:s + B]
            c0_ = cap[s:s + B]
            g0 = g(c0_, Q)
            W = np.flatnonzero(g0 > 0.0)  # the root lies below the cap
            if len(W) == 0:
                continue
            if len(W) < len(c0_):
                Q, g0, a0 = np.take(Q, W, axis=1), g0[W], c0_[W]
            else:
                W, a0 = None, c0_
            a1 = a0 - g0 / (m_tot[s:s + B] if W is None else m_tot[s:s + B][W])
            g1 = g(a1, Q)
            res = np.empty(len(a1))
            pos = np.arange(len(a1))
            for _ in range(self.NEWTON_ITER):
                den = g1 - g0
                ok = np.abs(den) > 0.0
                a2 = np.where(ok, a1 - g1 * (a1 - a0) / np.where(ok, den, 1.0), a1)
                step = np.abs(a2 - a1)
                a0, g0, a1 = a1, g1, a2
                more = step > self.NEWTON_TOL * (1.0 + np.abs(a1))
                if not more.all():
                    res[pos[~more]] = a1[~more]
                    if not more.any():
                        break
                    pos, Q, a0, g0, a1 = pos[more], np.take(Q, np.flatnonzero(more), axis=1), a0[more], g0[more], \
                        a1[more]
                g1 = g(a1, Q)
            else:
                res[pos] = a1
            if W is None:
                out[s:s + B] = res
            else:
                out[s + W] = res
        return out.reshape(n, K)

    def _jit_pack(self):
        """(kernels, packed rows) for the compiled kernels, or None (numba off, or a mixed layout); packed once."""
        kern = _kernels()
        if kern is None:
            return None
        pk = self.__dict__.get("_jit_rows")
        if pk is None:
            pk = self._jit_rows = kern.pack_batch(self)
        return kern, pk

    def traction_accel(self, v, valid, lift=None):
        jp = self._jit_pack()
        if jp is not None:  # the compiled per-element secant (the same arithmetic and stopping rule)
            kern, (F, I, (_cx, _cy, TB)) = jp
            v = np.ascontiguousarray(v, dtype=float)
            out = np.empty(v.shape)
            kern.batch_traction(F, I, TB, v, v if lift is None else np.ascontiguousarray(_bcast(lift, v.shape)),
                                lift is not None, out)
            return out
        drag = self.k_drag * v * v
        lift = self.a_lift(v) if lift is None else lift
        vv = v[..., None]
        L0 = self.c0 + self.cv2 * vv * vv
        r0 = np.sum(self.crr * (self.c0 + self.cv2 * vv ** 2), axis=-1)
        a_t = np.full(v.shape, np.inf)
        for terms, mcoef, mextra, tire_only in self._combos():
            if tire_only:
                a_t = np.minimum(a_t, self._traction_root(terms, 0.0, mextra(0.0), v, lift, drag, valid, L0, r0))
        return a_t

    def _torque(self, rpm):
        """Torque per motor at rpm (n, K): as Powertrain.motor_torque, each variant its own curve."""
        rpm = np.maximum(rpm, self.clutch)
        t = np.empty_like(rpm)
        if len(self._curves) == 1:
            r, tq, _ = self._curves[0]
            t[...] = np.interp(rpm, r, tq)
        else:
            for r, tq, ix in self._curves:
                t[ix] = np.interp(rpm[ix], r, tq)
        return np.where(rpm > self.rev, 0.0, t)

    def max_drive_force(self, v):
        """(n, K) Powertrain.max_drive_force at speeds v (n, K), κ = 0."""
        jp = self._jit_pack()
        if jp is not None:
            kern, (F, I, (cx, cy, _TB)) = jp
            v = np.ascontiguousarray(v, dtype=float)
            out = np.empty(v.shape)
            kern.batch_max_drive_force(F, I, cx, cy, np.ascontiguousarray(self.ratios, dtype=float),
                                       self.n_gears.astype(np.int64), v, out)
            return out
        return np.stack([lon.pt.max_drive_force(v[k]) for k, lon in enumerate(self.lons)])

    def _lean(self):
        """True when no constraint combination mixes tires and motors (all but ideal all-wheel drive with a
        unit per axle/wheel): the slip fixed point then iterates element by element (:meth:`_drive_point`)."""
        return all(tire_only or not terms for terms, _, _, tire_only in self._combos())

    def _drive_point(self, v, n_g, m_mot_g, a_t, lift, drag, r0, L0, sel, gear=None):
        """The slip fixed point of :meth:`Longitudinal.state` for the drive elements ``sel`` (flat indices
        into (n, K)), each element iterated until its own slip changes by < 1e-9 (KAPPA_ITER passes at most),
        Steffensen-accelerated: after a plain step κ = Φ(x) the next iterate is Aitken's
        x_A = Φ(κ) − (Φ(κ) − κ)² / ((Φ(κ) − κ) − (κ − x)) when that denominator is ≠ 0 and 0 ≤ x_A ≤ κ_ref (else
        Φ(κ)), and after an accepted x_A a plain step.

        A converged element keeps its iterate, so evaluating it again reproduces its state exactly; the
        working set is compacted to the unconverged elements whenever they are fewer than half of it, and the
        elements are processed in cache-sized blocks (elements are independent: neither changes a result).
        An element whose residual after an Aitken step is not below half the one before it (not contracting), or
        still unconverged after KAPPA_ITER passes, is handed to its car's bracketed solve
        (:meth:`Longitudinal.slip_elements`, with this iteration's reference slip).
        Returns flat (E,) arrays ax, M, f_t, f_p, m_mot, a_m, kappa, converged."""
        jp = self._jit_pack()
        if jp is not None and len(sel):  # the compiled kernel (no blocks: it holds one element at a time)
            return self._drive_point_jit(jp, v, n_g, m_mot_g, a_t, lift, drag, r0, L0, sel, gear)
        if len(sel) > self.BLOCK:
            parts = [self._drive_point(v, n_g, m_mot_g, a_t, lift, drag, r0, L0, sel[i:i + self.BLOCK], gear)
                     for i in range(0, len(sel), self.BLOCK)]
            return {k: np.concatenate([p_[k] for p_ in parts]) for k in parts[0]}
        n, K = v.shape
        E = len(sel)
        if E == 0:
            out = {k: np.empty(0) for k in ("ax", "M", "f_t", "f_p", "m_mot", "a_m", "kappa")}
            out["converged"] = np.ones(0, dtype=bool)
            return out
        contiguous = int(sel[-1]) - int(sel[0]) + 1 == E
        s0 = int(sel[0])
        if contiguous:  # a slice of the flat arrays (views), per-variant values repeated over their runs
            flat = lambda x: _bcast(x, (n, K)).reshape(-1)[s0:s0 + E]  # noqa: E731
            k0, k1 = s0 // K, (s0 + E - 1) // K
            counts = np.minimum(np.arange(k0, k1 + 1) * K + K, s0 + E) - np.maximum(np.arange(k0, k1 + 1) * K, s0)
            rep = lambda a: np.repeat(a[k0:k1 + 1], counts, axis=0)  # noqa: E731
        else:
            ev = sel // K
            flat = lambda x: _bcast(x, (n, K)).reshape(-1)[sel]  # noqa: E731
            rep = lambda a: a[ev]  # noqa: E731
        per = lambda x: rep(_bcast(x, (n, 1)).reshape(n))  # noqa: E731
        d = list(self.driven)
        nd = len(d)
        ve, nge, mmg = flat(v), flat(n_g), flat(m_mot_g)
        radius, m, r1, eff = per(self.radius), per(self.m), per(self.r1), per(self.eff)
        cols = {
            "cr": ve / radius * nge * RPM_PER_RAD_S,      # motor rpm per (1 + κ)
            "clutch": per(self.clutch), "rev": per(self.rev),
            "cft": per(self.motors) * nge * eff / radius,   # torque -> wheel force
            "mmg": mmg, "r0d": flat(r0) + flat(drag), "lift": flat(lift),
            "atl": np.minimum(flat(a_t), flat(lift)),
            "fda": m + per({"rear": self.m_wf, "front": self.m_wr, "all": 0.0}[self.drive]) + r1,
            "inv": per(self.inv_dfz.reshape(n, 1)),
        }
        power = bool(np.isfinite(self.p_lim).any())
        if power:
            cols["v"], cols["pe"] = ve, per(self.p_lim) * eff
        motor = []
        for c, (_terms, mcoef, mextra, tire_only) in enumerate(self._combos()):
            if not tire_only:
                beta = mextra(np.zeros((n, 1)))
                alpha = mextra(np.ones((n, 1))) - beta
                cols[f"mc{c}"], cols[f"ma{c}"], cols[f"mb{c}"] = per(mcoef), per(alpha), m + per(beta) + r1
                motor.append(c)
        lsd = self.differential == "limited_slip"
        if lsd:
            cols["tbr"] = per(self.lsd_tbr)
            for j in sorted({c // 2 for c in d}):
                cols[f"pre{j}"] = per(self.lsd_pre_f if j == 0 else self.lsd_pre_r)
        L0f = L0.reshape(n * K, 4)
        Ld = L0f[s0:s0 + E] if contiguous else L0f[sel]
        Ld = Ld[:, d]
        caxd = rep(self.cax.reshape(n, 4))
        offd = rep(self.offsets.reshape(n, 4))
        cols["L"] = np.ascontiguousarray(Ld.T)            # (nd, E) loads at a = 0 of the driven corners
        cols["c"] = np.ascontiguousarray(caxd[:, d].T)    # their load per unit acceleration
        cols["o"] = np.ascontiguousarray(offd[:, d].T)    # their grip-table offsets
        cid = None
        if len(self._curves) > 1:
            cv = np.zeros(n)
            for c, (_r, _t, ix) in enumerate(self._curves):
                cv[ix] = c
            cols["cid"] = rep(cv)
        keys = ("ax", "M", "f_t", "f_p", "m_mot", "a_m", "kappa")
        out = {k: np.empty(E) for k in keys}
        W = None      # working set (indices into the block), None = all
        kq = np.zeros(E)
        tab, slope = self._tab["drive"]
        ktab, kslope = self._tab["kappa_ref"]
        nf1 = self.nf - 1.000001
        res = None
        stalled = None  # block positions of the elements handed to the bracketed solve, and their κ_ref
        stl_parts = []
        xprev = np.zeros(E)      # the previous iterate
        dprev = np.full(E, np.inf)  # the previous residual |Φ − κ|
        plain = np.zeros(E, dtype=bool)  # kq = Φ(xprev): the next pass may extrapolate
        aitk = np.zeros(E, dtype=bool)   # kq came from an accepted Aitken step
        stl = np.zeros(E, dtype=bool)    # handed to the bracketed solve

        def flush(res):
            for key in keys:
                if W is None:
                    out[key][:] = res[key]
                else:
                    out[key][W] = res[key]

        for it in range(self.KAPPA_ITER):
            col = cols.__getitem__
            opk = 1.0 + kq
            rpm = col("cr") * opk
            cl = col("clutch")
            q = np.maximum(rpm, cl)
            if cid is None and len(self._curves) == 1:
                tq = np.interp(q, self._curves[0][0], self._curves[0][1])
            else:
                tq = np.empty_like(q)
                ca = col("cid")
                for c, (r_, t_, _ix) in enumerate(self._curves):
                    mk = ca == c
                    tq[mk] = np.interp(q[mk], r_, t_)
            f_t = col("cft") * np.where(q > col("rev"), 0.0, tq)
            if power:
                vs = col("v") * opk
                with np.errstate(divide="ignore"):
                    f_p = np.where(vs > 0.0, col("pe") / np.maximum(vs, 1e-300), np.inf)
                M = np.minimum(f_t, f_p)
            else:
                f_p = np.full(q.shape, np.inf)
                M = f_t
            m_mot = np.where(rpm < cl, 0.0, col("mmg"))
            r0d, lif = col("r0d"), col("lift")
            a_m = None
            for c in motor:
                am = np.minimum((col(f"mc{c}") * M - r0d) / (col(f"mb{c}") + col(f"ma{c}") * m_mot), lif)
                a_m = am if a_m is None else np.minimum(a_m, am)
            ax = np.minimum(col("atl"), a_m)
            x = np.minimum(np.maximum((col("L") + col("c") * ax) * col("inv"), 0.0), nf1)
            i = x.astype(np.int64)
            w = x - i
            idx = i + col("o")
            p = tab[idx] + slope[idx] * w
            caps = []
            for j in range(0, nd, 2):
                lo, hi = np.minimum(p[j], p[j + 1]), np.maximum(p[j], p[j + 1])
                if lsd:
                    caps.append(lo + np.minimum(hi, col("tbr") * lo + col(f"pre{d[j] // 2}")))
                else:
                    caps.append(self._axle((lo, hi), None))
            cap = caps[0] if len(caps) == 1 else caps[0] + caps[1]
            f_drive = col("fda") * ax + r0d
            pos = cap > 0
            u = np.where(pos, np.maximum(f_drive, 0.0) / np.where(pos, cap, 1.0), 1.0)
            if it == 0:  # reference slip at the first iterate's loads
                cols["kref"] = np.sum(ktab[idx] + kslope[idx] * w, axis=0) / nd
            k_new = cols["kref"] * slip_shape(u)
            res = {"ax": ax, "M": M, "f_t": f_t, "f_p": f_p, "m_mot": m_mot, "a_m": a_m, "kappa": k_new}
            d_ = np.abs(k_new - kq)
            more = (d_ >= 1e-9) & ~stl  # NaN: converged (kept)
            st_now = more & ((it == self.KAPPA_ITER - 1) | (aitk & (d_ > 0.5 * dprev)))
            if st_now.any():  # to the bracketed solve; kept in the working set with its iterate (same state)
                loc = np.flatnonzero(st_now)
                stl_parts.append((loc if W is None else W[loc], cols["kref"][loc]))
                stl = stl | st_now
            go = more & ~st_now
            nm = int(np.count_nonzero(go))
            if nm == 0:
                break
            with np.errstate(divide="ignore", invalid="ignore"):  # Steffensen (Aitken Δ²) after a plain step
                den = (k_new - kq) - (kq - xprev)
                xa = k_new - ((k_new - kq) * (k_new - kq)) / den
            acc = go & plain & (den != 0.0) & (xa >= 0.0) & (xa <= cols["kref"])
            xprev = np.where(go, kq, xprev)
            dprev = np.where(go, d_, dprev)
            aitk = np.where(go, acc, aitk)
            plain = np.where(go, ~acc, plain)
            kq = np.where(go, np.where(acc, xa, k_new), kq)  # the others keep their iterate (same state)
            if nm < 0.5 * len(kq):  # compact the working set
                flush(res)
                sub = np.flatnonzero(go)
                W = sub if W is None else W[sub]
                cols = {k: x_[..., sub] for k, x_ in cols.items()}
                kq, xprev, dprev, aitk, plain, stl = (a_[sub] for a_ in (kq, xprev, dprev, aitk, plain, stl))
        if stl_parts:
            stalled = (np.concatenate([a_ for a_, _ in stl_parts]), np.concatenate([b_ for _, b_ in stl_parts]))
        flush(res)
        out["converged"] = np.ones(E, dtype=bool)
        if stalled is not None:
            pos, kref = stalled
            g_all = np.zeros(n * K, dtype=np.int64) if gear is None else np.asarray(gear).reshape(-1)
            fl = sel[pos]
            ev = fl // K
            a_te = _bcast(a_t, (n, K)).reshape(-1)[fl]
            ve, ge = v.reshape(-1)[fl], g_all[fl]
            for k in np.unique(ev):
                mk = ev == k
                q = self.lons[int(k)].slip_elements(ve[mk], ge[mk], a_te[mk], kref[mk])
                for key in keys:
                    out[key][pos[mk]] = q[key]
                out["converged"][pos[mk]] = q["converged"]
        return out

    def _drive_point_jit(self, jp, v, n_g, m_mot_g, a_t, lift, drag, r0, L0, sel, gear):
        """:meth:`_drive_point` by :func:`lapsim.vehicle.powertrain_jit.batch_drive_point` (every element on its
        own, the same arithmetic); the stalled elements go to their car's :meth:`Longitudinal.slip_elements`."""
        kern, (F, I, (cx, cy, TB)) = jp
        n, K = v.shape
        E = len(sel)
        if E == n * K:  # every element (the tables): no gather
            fl = lambda x: np.ascontiguousarray(_bcast(x, (n, K))).reshape(-1)  # noqa: E731
            ev = np.repeat(np.arange(n, dtype=np.int64), K)
            L = np.ascontiguousarray(np.broadcast_to(L0, (n, K, 4))).reshape(E, 4)
        else:
            fl = lambda x: np.ascontiguousarray(_bcast(x, (n, K)).reshape(-1)[sel])  # noqa: E731
            ev = (sel // K).astype(np.int64)
            L = np.ascontiguousarray(np.broadcast_to(L0, (n, K, 4)).reshape(n * K, 4)[sel])
        ve, a_te = fl(v), fl(a_t)
        res = np.empty((8, E))
        kref = np.empty(E)
        stalled = np.empty(E, dtype=bool)
        kern.batch_drive_point(F, I, cx, cy, TB, ev, ve, fl(n_g), fl(m_mot_g), a_te, fl(lift), fl(drag), fl(r0), L,
                               self.KAPPA_ITER, 1e-9, res, kref, stalled)
        keys = ("ax", "M", "f_t", "f_p", "m_mot", "a_m", "kappa", "a_tm")
        out = dict(zip(keys, res))
        out["converged"] = np.ones(E, dtype=bool)
        if stalled.any():
            pos = np.flatnonzero(stalled)
            g_all = np.zeros(n * K, dtype=np.int64) if gear is None else np.asarray(gear).reshape(-1)
            ge, ep = g_all[sel[pos]], ev[pos]
            for k in np.unique(ep):
                mk = ep == k
                q = self.lons[int(k)].slip_elements(ve[pos[mk]], ge[mk], a_te[pos[mk]], kref[pos[mk]])
                for key in keys:
                    out[key][pos[mk]] = q[key]
                out["converged"][pos[mk]] = q["converged"]
        return out

    def _tiles_jit(self, v, gear, shifting, a_traction, tiles, lift_nodes):
        """The ``full=False`` channels of a tiled call (the a(v, gear) tables) by
        :func:`lapsim.vehicle.powertrain_jit.batch_drive_tiles`: the per-node terms once, nothing tiled; None
        where it does not apply (numba off, a mixed layout, a drive cut, the tire-only roots not given)."""
        jp = self._jit_pack()
        if jp is None or a_traction is None or shifting.any():
            return None
        kern, (F, I, (cx, cy, TB)) = jp
        n, K = v.shape
        vn = np.ascontiguousarray(v[:, :K // tiles])
        lift = self.a_lift(vn) if lift_nodes is None else lift_nodes
        a_t = np.ascontiguousarray(np.broadcast_to(a_traction, (n, K)))
        gear = np.ascontiguousarray(gear, dtype=np.int64)
        res = np.empty((8, n * K))
        kref = np.empty(n * K)
        stalled = np.empty(n * K, dtype=bool)
        kern.batch_drive_tiles(F, I, cx, cy, TB, gear, np.ascontiguousarray(self.ratios, dtype=float), a_t, vn,
                               np.ascontiguousarray(np.broadcast_to(lift, vn.shape)), self.KAPPA_ITER, 1e-9, res,
                               kref, stalled)
        keys = ("ax", "M", "f_t", "f_p", "m_mot", "a_m", "kappa", "a_tm")
        out = dict(zip(keys, res))
        conv = np.ones(n * K, dtype=bool)
        if stalled.any():
            pos = np.flatnonzero(stalled)
            ep = pos // K
            vf, gf, af = v.reshape(-1)[pos], gear.reshape(-1)[pos], a_t.reshape(-1)[pos]
            for k in np.unique(ep):
                mk = ep == k
                q = self.lons[int(k)].slip_elements(vf[mk], gf[mk], af[mk], kref[pos[mk]])
                for key in keys:
                    out[key][pos[mk]] = q[key]
                conv[pos[mk]] = q["converged"]
        return {"ax": out["ax"].reshape(n, K), "M": out["M"].reshape(n, K), "f_t": out["f_t"].reshape(n, K),
                "f_p": out["f_p"].reshape(n, K), "a_m": out["a_m"].reshape(n, K),
                "kappa": out["kappa"].reshape(n, K), "a_t": out["a_tm"].reshape(n, K), "converged": conv.reshape(n, K)}

    def _state_lean(self, v, gear, shifting, valid, a_traction, full=True, tiles=1, lift_nodes=None):
        n, K = v.shape
        if tiles > 1 and not full:
            jt = self._tiles_jit(v, gear, shifting, a_traction, tiles, lift_nodes)
            if jt is not None:
                return jt
        if tiles > 1:  # v = the same nodes repeated ``tiles`` times (one block per gear): per-node work once
            vn = v[:, :K // tiles]
            drag, lift = (np.tile(x, (1, tiles)) for x in
                          (self.k_drag * vn * vn, self.a_lift(vn) if lift_nodes is None else lift_nodes))
            r0n, r1 = self._rolling_coefs(vn)
            rr = (np.tile(r0n, (1, tiles)), r1)
            vv = vn[..., None]
            L0 = np.tile(self.c0 + self.cv2 * vv * vv, (1, tiles, 1))
        else:
            drag = self.k_drag * v * v
            lift = self.a_lift(v)
            rr = self._rolling_coefs(v)
            vv = v[..., None]
            L0 = self.c0 + self.cv2 * vv * vv
        n_g = np.take_along_axis(self.ratios, gear, axis=1)
        m_mot_g = self.motors * self.motor_inertia * n_g * n_g / self.radius ** 2
        a_t = (self.traction_accel(v, valid, lift=lift) if a_traction is None
               else np.broadcast_to(a_traction, v.shape))
        sel = np.flatnonzero(~shifting.reshape(-1))
        pt = self._drive_point(v, n_g, m_mot_g, a_t, lift, drag, rr[0], L0, sel, gear)
        pt.setdefault("a_tm", np.broadcast_to(a_t, v.shape).reshape(-1)[sel])
        a_shift = self._linear_root(0.0, self.m_wf + self.m_wr, lift, drag, rr)
        if len(sel) == n * K:
            ax, M, f_t, f_p, m_mot, a_m, kappa, a_tm, conv = (pt[k].reshape(n, K) for k in
                                                              ("ax", "M", "f_t", "f_p", "m_mot", "a_m", "kappa",
                                                               "a_tm", "converged"))
        else:  # drive cut: no drive force, no slip, the motor declutched (as Longitudinal.state)
            f_t = self.motors * self._torque(v / self.radius * n_g * RPM_PER_RAD_S) * n_g * self.eff / self.radius
            with np.errstate(divide="ignore"):
                f_p = np.where(v > 0.0, self.p_lim * self.eff / np.maximum(v, 1e-300), np.inf)
            zero = np.zeros(v.shape)
            a_m = np.full(v.shape, np.inf)
            for terms, mcoef, mextra, tire_only in self._combos():
                if not terms:  # the motor-only combinations at M = 0
                    a_m = np.minimum(a_m, self._linear_root(mcoef * zero, mextra(zero), lift, drag, rr))
            ax, M, m_mot, kappa = a_shift.copy(), zero.copy(), zero.copy(), zero.copy()
            a_tm = np.array(np.broadcast_to(a_t, v.shape))
            conv = np.ones(v.shape, dtype=bool)
            for key, arr in (("ax", ax), ("M", M), ("f_t", f_t), ("f_p", f_p), ("m_mot", m_mot), ("a_m", a_m),
                             ("kappa", kappa), ("a_tm", a_tm), ("converged", conv)):
                arr.reshape(-1)[sel] = pt[key]
        if not full:
            return {"ax": ax, "M": M, "f_t": f_t, "f_p": f_p, "a_m": a_m, "kappa": kappa, "a_t": a_tm,
                    "converged": conv}
        fz = self.loads(v, ax)
        cap_f, cap_r = self.axle_caps(fz)
        cap = {"rear": cap_r, "front": cap_f, "all": cap_f + cap_r}[self.drive]
        rolling = np.sum(self.crr * fz, axis=-1)
        m_w_undriven = {"rear": self.m_wf, "front": self.m_wr, "all": 0.0}[self.drive]
        m_w_driven = {"rear": self.m_wr, "front": self.m_wf, "all": self.m_wf + self.m_wr}[self.drive]
        f_drive = self.m * ax + m_w_undriven * ax + rolling + drag
        f_hub = np.where(shifting, 0.0, f_drive + m_w_driven * ax)
        return self._channels(v, shifting, ax, a_tm, a_m, lift, fz, cap, rolling, f_drive, f_hub, M, f_t, f_p,
                              m_mot, kappa, n_g, drag, conv)

    def _channels(self, v, shifting, ax, a_t, a_m, lift, fz, cap, rolling, f_drive, f_hub, M, f_t, f_p, m_mot,
                  kappa, n_g, drag, converged) -> LongState:
        rpm = np.maximum(v * (1.0 + kappa) / self.radius * n_g * RPM_PER_RAD_S, self.clutch)
        m_w_undriven = {"rear": self.m_wf, "front": self.m_wr, "all": 0.0}[self.drive]
        return LongState.assemble(v=v, shifting=shifting, ax=ax, a_t=a_t, a_m=a_m, lift=lift, fz=fz, cap=cap,
                                  rolling=rolling, f_drive=f_drive, f_hub=f_hub, M=M, f_t=f_t, f_p=f_p, m_mot=m_mot,
                                  kappa=kappa, rpm=rpm, drag=drag, converged=converged, efficiency=self.eff,
                                  m_w_undriven=m_w_undriven, m_wf=self.m_wf, m_wr=self.m_wr)

    def state(self, v, gear, shifting, valid, a_traction=None, full=True, tiles=1, lift_nodes=None) -> LongState:
        """:meth:`Longitudinal.state` at element arrays (n, K) (``valid``: the elements that count for the
        variant's convergence; padding elements are computed but never decide anything).

        ``full=False``: only the fixed point's channels, a dict of (n, K) arrays ax, M (motor force), f_t,
        f_p, a_m, kappa, a_t (what an a(v, gear) table needs).  ``tiles``: v is the same speeds repeated that
        many times (one block per gear), so the per-speed terms (drag, lift, loads at a = 0, ``lift_nodes`` if
        given) are computed once."""
        v = np.asarray(v, dtype=float)
        gear = np.asarray(gear)
        shifting = np.asarray(shifting, dtype=bool)
        if self._jit_pack() is not None or self._lean():
            return self._state_lean(v, gear, shifting, valid, a_traction, full=full, tiles=tiles,
                                    lift_nodes=lift_nodes)
        drag = self.k_drag * v * v
        lift = self.a_lift(v)
        n_g = np.take_along_axis(self.ratios, gear, axis=1)
        m_mot_g = self.motors * self.motor_inertia * n_g * n_g / self.radius ** 2
        combos = self._combos()
        a_t = self.traction_accel(v, valid) if a_traction is None else a_traction
        mixed = [c for c in combos if not c[3]]
        rr = self._rolling_coefs(v)
        a_shift = self._linear_root(0.0, self.m_wf + self.m_wr, lift, drag, rr)
        kappa = np.zeros(v.shape)   # the iterate the body uses
        kappa_out = kappa           # the slip reported (per variant: the last update)
        kref = None
        m_w_undriven = {"rear": self.m_wf, "front": self.m_wr, "all": 0.0}[self.drive]
        m_w_driven = {"rear": self.m_wr, "front": self.m_wf, "all": self.m_wf + self.m_wr}[self.drive]
        eff, radius = self.eff, self.radius
        active = np.ones(self.n, dtype=bool)
        driven = list(self.driven)
        stall = np.zeros(v.shape, dtype=bool)  # per element: |Δκ| ≥ 1e-9 at its variant's last pass
        for it in range(self.KAPPA_ITER):
            w = v * (1.0 + kappa) / radius
            rpm_mot = w * n_g * RPM_PER_RAD_S
            f_t = self.motors * self._torque(rpm_mot) * n_g * eff / radius
            vs = v * (1.0 + kappa)
            with np.errstate(divide="ignore"):
                f_p = np.where(vs > 0.0, self.p_lim * eff / np.maximum(vs, 1e-300), np.inf)
            M = np.where(shifting, 0.0, np.minimum(f_t, f_p))
            slipping = rpm_mot < self.clutch
            m_mot = np.where(shifting | slipping, 0.0, m_mot_g)
            a_m = np.full(v.shape, np.inf)
            a_tm = a_t
            for terms, mcoef, mextra, _ in mixed:
                if terms:
                    a_tm = np.minimum(a_tm, self._traction_root(terms, mcoef * M, mextra(m_mot), v, lift, drag,
                                                                valid))
                else:
                    a_m = np.minimum(a_m, self._linear_root(mcoef * M, mextra(m_mot), lift, drag, rr))
            ax = np.where(shifting, a_shift, np.minimum(np.minimum(a_tm, a_m), lift))
            fz = self.loads(v, ax)
            cap_f, cap_r = self.axle_caps(fz)
            cap = {"rear": cap_r, "front": cap_f, "all": cap_f + cap_r}[self.drive]
            rolling = np.sum(self.crr * fz, axis=-1)
            f_drive = self.m * ax + m_w_undriven * ax + rolling + drag
            f_hub = np.where(shifting, 0.0, f_drive + m_w_driven * ax)
            u = np.where(cap > 0, np.maximum(f_drive, 0.0) / np.where(cap > 0, cap, 1.0), 1.0)
            if kref is None:
                kref = self._lookup("kappa_ref", fz)[..., driven].mean(axis=-1)
            kappa_new = np.where(shifting, 0.0, kref * slip_shape(u))
            act = active[:, None]
            kappa_out = np.where(act, kappa_new, kappa_out)
            stall = np.where(act, np.abs(kappa_new - kappa) >= 1e-9, stall)
            active &= self._undone(np.abs(kappa_new - kappa) >= 1e-9, valid)
            if not active.any():
                break
            # converged variants keep their iterate: the next pass reproduces their state exactly
            kappa = np.where(active[:, None], kappa_new, kappa)
        kappa = kappa_out
        conv = np.ones(v.shape, dtype=bool)
        bad = stall & np.asarray(valid, dtype=bool) & ~shifting
        if bad.any():  # the variant's cap was reached: each stalled element by its car's bracketed solve
            f_p = np.array(np.broadcast_to(f_p, v.shape))
            ax, M, f_t, m_mot, a_m, a_tm = (np.array(x) for x in (ax, M, f_t, m_mot, a_m,
                                                                  np.broadcast_to(a_tm, v.shape)))
            for k in np.flatnonzero(bad.any(axis=1)):
                ix = np.flatnonzero(bad[k])
                q = self.lons[int(k)].slip_elements(v[k, ix], gear[k, ix], np.broadcast_to(a_t, v.shape)[k, ix],
                                                    kref[k, ix])
                for arr, key in ((ax, "ax"), (M, "M"), (f_t, "f_t"), (f_p, "f_p"), (m_mot, "m_mot"), (a_m, "a_m"),
                                 (a_tm, "a_tm"), (kappa, "kappa"), (conv, "converged")):
                    arr[k, ix] = q[key]
            fz = np.where(bad[..., None], self.loads(v, ax), fz)
            cap_f, cap_r = self.axle_caps(fz)
            cap = np.where(bad, {"rear": cap_r, "front": cap_f, "all": cap_f + cap_r}[self.drive], cap)
            rolling = np.where(bad, np.sum(self.crr * fz, axis=-1), rolling)
            f_drive = np.where(bad, self.m * ax + m_w_undriven * ax + rolling + drag, f_drive)
            f_hub = np.where(bad, f_drive + m_w_driven * ax, f_hub)
        if not full:
            return {"ax": ax, "M": M, "f_t": f_t, "f_p": np.broadcast_to(f_p, v.shape), "a_m": a_m, "kappa": kappa,
                    "a_t": a_tm, "converged": conv}
        rpm = np.maximum(v * (1.0 + kappa) / radius * n_g * RPM_PER_RAD_S, self.clutch)
        return LongState.assemble(v=v, shifting=shifting, ax=ax, a_t=a_tm, a_m=a_m, lift=lift, fz=fz, cap=cap,
                                  rolling=rolling, f_drive=f_drive, f_hub=f_hub, M=M, f_t=f_t, f_p=f_p, m_mot=m_mot,
                                  kappa=kappa, rpm=rpm, drag=drag, converged=conv, efficiency=eff,
                                  m_w_undriven=m_w_undriven, m_wf=self.m_wf, m_wr=self.m_wr)


def longitudinal(car) -> Longitudinal:
    """Reduce a car for straight-line drive (see :class:`Longitudinal`)."""
    return Longitudinal(car)


def ax_max(car, v, gear=None):
    """Largest straight-line acceleration (m/s²) of ``car`` at speeds ``v`` (best gear), ay = 0."""
    return longitudinal(car).ax_max(v, gear)


__all__ = ["Powertrain", "powertrain", "GripTable", "Longitudinal", "LongState", "longitudinal", "ax_max",
           "longitudinal_many", "grip_tables", "DriveBatch", "batch_signature",
           "axle_capacity", "slip_shape", "MODE_NAMES", "TRACTION", "TORQUE", "POWER", "WHEELIE", "SHIFT"]
