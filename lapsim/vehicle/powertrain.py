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
    pt.best_gear(v, kappa=0)               -> (...) int (0-based)
    pt.shift_speeds()                      -> (n_gears,) m/s upshift speed of each gear (inf for the top gear)
    lon = longitudinal(car)
    lon.ax_max(v)                          -> (...) m/s²  best gear, traction + power + inertia + lift, ay = 0
    lon.state(v, gear)                     -> LongState (every channel, see its fields)
    ax_max(car, v)                         -> shortcut for longitudinal(car).ax_max(v)
    DriveBatch(longitudinal_many(cars)).state(v, gear, shifting)  -> LongState (n, K): many cars at once

The drive state (the traction roots, the driven-wheel slip fixed point and its fallback) is the compiled kernel
:mod:`lapsim.vehicle.powertrain_jit`, its one implementation; :class:`Longitudinal` and :class:`DriveBatch` pack
the cars' parameters for it and assemble its channels.

The braking counterpart (``ax_min``) is :func:`lapsim.vehicle.brakes.ax_min`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from lapsim.constants import G
from lapsim.tires import clips

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)

#: limiting-mode codes of :class:`LongState` (``MODE_NAMES[code]``)
TRACTION, TORQUE, POWER, WHEELIE, SHIFT = 0, 1, 2, 3, 4
MODE_NAMES = ("traction", "torque", "power", "wheelie", "shift")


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

    def _kernel_rows(self):
        """The packed rows of :func:`lapsim.vehicle.powertrain_jit.pack_powertrain` (packed once) and the kernels."""
        from lapsim.vehicle import powertrain_jit as kern

        pk = self.__dict__.get("_packed")
        if pk is None:
            pk = kern.pack_powertrain(self)
            object.__setattr__(self, "_packed", pk)  # a cache on the frozen dataclass, not a field
        return kern, pk

    def motor_torque(self, rpm):
        """Torque per motor (N·m) at ``rpm``: linear in the curve, 0 above the rev limit; below the clutch rpm
        (the launch: clutch slipping) the torque at the clutch rpm (the kernel's
        :func:`~lapsim.vehicle.powertrain_jit.unit_torques`)."""
        kern, (F, I, _R, cx, cy) = self._kernel_rows()
        rpm = np.asarray(rpm, dtype=float)
        out = np.empty(rpm.size)
        kern.unit_torques(F, I, cx, cy, np.ascontiguousarray(rpm.ravel()), out)
        return out.reshape(rpm.shape)

    def _forces(self, v, gear, kappa):
        """(torque-curve force (..., n_gears) for gear=None, else of ``gear``; power-limit force (...)) (N) of the
        kernel :func:`~lapsim.vehicle.powertrain_jit.unit_forces`, the elements broadcast(v, kappa[, gear])."""
        kern, (F, I, R, cx, cy) = self._kernel_rows()
        v, kappa = np.asarray(v, dtype=float), np.asarray(kappa, dtype=float)
        sh = np.broadcast_shapes(v.shape, kappa.shape) if gear is None else \
            np.broadcast_shapes(v.shape, kappa.shape, np.shape(gear))
        vv = np.ascontiguousarray(np.broadcast_to(v, sh).ravel())
        opk = np.ascontiguousarray(np.broadcast_to(1.0 + kappa, sh).ravel())
        ft = np.empty((vv.size, R.size))
        fp = np.empty(vv.size)
        kern.unit_forces(F, I, cx, cy, R, vv, opk, ft, fp)
        ft = ft.reshape(sh + (R.size,))
        if gear is not None:
            g = np.broadcast_to(np.asarray(gear), sh)[..., None]
            ft = np.take_along_axis(ft, g, axis=-1)[..., 0]
        return ft, fp.reshape(sh)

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
        """Torque-curve limit of the total drive force at the driven wheels (N), before inertia:
        motors·T(rpm)·N·η/r; (..., n_gears) for gear=None."""
        return self._forces(v, gear, kappa)[0]

    def power_force(self, v, kappa=0.0):
        """Power limit of the drive force (N): P_lim·η/(v·(1+κ)); inf when unlimited or at v = 0."""
        return self._forces(v, None, kappa)[1]

    def wheel_force(self, v, gear=None, kappa=0.0):
        """Drive force at the driven wheels (N) = min(torque curve, power limit); (..., n_gears) for gear=None."""
        ft, fp = self._forces(v, gear, kappa)
        if gear is None:
            fp = fp[..., None]
        return np.minimum(ft, fp)

    def best_gear(self, v, kappa=0.0):
        """0-based gear giving the most wheel force at ``v`` (lowest such gear on ties)."""
        return np.argmax(self.wheel_force(v, None, kappa), axis=-1)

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
    Loads ≤ 0 carry nothing.  Piecewise linear on ``n`` loads up to ``fz_max``.  Built by :func:`grip_tables`
    (the kernels read the flat value/slope rows ``_flat``).
    """

    def _lookup(self, table, fz):
        """Piecewise-linear lookup per corner; loads ≤ 0 give the value at 0 (0 for the capacities), loads above
        ``fz_max`` the value there (fz_max covers every load the car can reach)."""
        n = len(self.fz)
        x = np.minimum(np.maximum(np.asarray(fz, dtype=float) * self._inv_dfz, 0.0), n - 1.000001)
        i = x.astype(np.int64)
        idx = i + self._offsets
        flat, slope = self._flat[id(table)]
        return flat[idx] + slope[idx] * (x - i)

    def brake_force(self, fz):
        """(..., 4) braking force capacity (N, magnitude) at corner loads ``fz`` (..., 4)."""
        return self._lookup(self.brake, fz)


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
    """A car reduced for straight-line drive: loads, grip tables, powertrain, inertia (see module docstring).

    The drive state is the compiled kernel :func:`lapsim.vehicle.powertrain_jit.lon_state` (docs/kernels.md):
    the tire-only roots, the slip fixed point κ = Φ(κ) of each element and its bracketed fallback."""

    #: the secant roots' iteration cap and tolerance (the implicit ax <-> load relation)
    NEWTON_ITER = 40
    NEWTON_TOL = 1e-10
    #: slip fixed point: passes of the Steffensen-accelerated iteration and its tolerance |Φ(κ) − κ|; the bracketed
    #: fallback's scan points on [0, κ_ref], bracket width in κ, residual and iteration cap
    KAPPA_ITER = 8
    KAPPA_TOL = 1e-9
    KAPPA_XTOL = 1e-10
    KAPPA_RTOL = 1e-12
    KAPPA_SCAN = 4
    KAPPA_FALLBACK_ITER = 200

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

    def _combos(self):
        """The layout's constraint combinations (docstring): list of (traction_terms, motor_coef, m_extra).

        The total tire force of a combination is ``Σ c·P_axle(a) + motor_coef·M`` (``traction_terms`` a tuple
        of (axle index, c)), the rotating mass it carries ``m_extra`` (a constant or a function of the motor
        mass ``m_mot``); the acceleration solves (m + m_extra)·a = force(a) − R(a) − D.  Combinations without
        traction terms are linear in a (closed form); the others depend on the tires at the loads of a.  (What
        :func:`lapsim.vehicle.powertrain_jit.pack_lon` packs for the kernels.)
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

    # -- the kernels ------------------------------------------------------------------------------------------
    def _jit_pack(self):
        """(kernels, packed rows (F, I, R, (cx, cy, TB))) for the compiled kernels (packed once)."""
        from lapsim.vehicle import powertrain_jit as kern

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

    def _flat_elements(self, v, gear, shifting):
        """Flat contiguous (v, gear, shifting) of the elements (v already of their shape); a gear that is not a
        0-based index in range is a ValueError."""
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

    def _solve(self, v, gear, shifting, a_traction):
        """:func:`lapsim.vehicle.powertrain_jit.lon_state` at the elements of ``v`` (their shape): (kernels, pass
        channels P (E, NO), slip (E,), converged (E,), front lift (E,))."""
        kern, (F, I, R, (cx, cy, TB)) = self._jit_pack()
        comb, ay_abs, need, fzay = self._jit_lateral(v.shape)
        vf, gf, sf = self._flat_elements(v, gear, shifting)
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
                              self.KAPPA_FALLBACK_ITER, P, kappa, conv)
        return kern, P, kappa, conv, lift

    # -- the model ------------------------------------------------------------------------------------------
    def loads(self, v, a):
        """(..., 4) corner loads (N) at speeds v (m/s) and acceleration a (m/s²): c0 + c_v2·v² + c_ax·a."""
        v = np.asarray(v, dtype=float)[..., None]
        a = np.asarray(a, dtype=float)[..., None]
        return self.c0 + self.cv2 * v * v + self.cax * a

    def a_lift(self, v):
        """Acceleration (m/s²) at which the first front wheel unloads at speeds v (m/s), inf if none can."""
        kern, (F, _I, _R, _t) = self._jit_pack()
        v = np.asarray(v, dtype=float)
        out = np.empty(v.size)
        kern.batch_lift(F, np.ascontiguousarray(v).reshape(1, -1), False, out.reshape(1, -1))
        return out.reshape(v.shape)

    def traction_accel(self, v):
        """Acceleration (m/s²) of the tire-only constraint combinations at speeds v (independent of gear and
        slip; capped at the front-lift acceleration)."""
        kern, (F, I, _R, (_cx, _cy, TB)) = self._jit_pack()
        v = np.asarray(v, dtype=float)
        out = np.empty(v.size)
        kern.lon_traction(F, I, TB, np.ascontiguousarray(v).reshape(-1), out)
        return out.reshape(v.shape)

    def state(self, v, gear=0, shifting=False, a_traction=None) -> LongState:
        """Every straight-line channel at speeds ``v`` in 0-based ``gear`` (``shifting``: drive cut), shape of
        the elements (v, gear, shifting broadcast).

        ``a_traction``: :meth:`traction_accel` at these speeds if already known (tables over many gears).
        The slip fixed point κ = Φ(κ) is solved element by element (docs/physics-longitudinal.md §1;
        :func:`lapsim.vehicle.powertrain_jit.lon_state`): Steffensen-accelerated passes (at most
        ``KAPPA_ITER``, to |Φ(κ) − κ| < ``KAPPA_TOL``), then the bracketed fallback; ``converged`` flags the
        elements with neither a root nor a sliding state."""
        v = self._elements(np.asarray(v, dtype=float), gear, shifting)
        kern, P, kappa, conv, lift = self._solve(v, gear, shifting, a_traction)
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

    def ax_conv(self, v, gear, shifting=False):
        """(ax, converged) of :meth:`state` at the same elements (the same kernel call, the other channels not
        assembled)."""
        v = self._elements(np.asarray(v, dtype=float), gear, shifting)
        kern, P, _kappa, conv, _lift = self._solve(v, gear, shifting, None)
        return P[:, kern.O_AX].reshape(v.shape), conv.reshape(v.shape)

    def slip_residual(self, v, gear, kappa):
        """Φ(κ) − κ of the slip fixed point at slips ``kappa`` (the elements' shape; v, 0-based gear broadcast):
        one pass of the drive state at κ, with the reference slip of its first pass (κ = 0), as the solver
        evaluates it; 0 at a fixed point (a check of :meth:`state`'s slip)."""
        kern, (F, I, R, (cx, cy, TB)) = self._jit_pack()
        kappa = np.asarray(kappa, dtype=float)
        v = self._elements(np.asarray(v, dtype=float), gear, np.zeros(kappa.shape, dtype=bool))
        vf, gf, _sf = self._flat_elements(v, gear, False)
        out = np.empty(vf.size)
        kern.lon_slip_residual(F, I, R, cx, cy, TB, vf, gf,
                               np.ascontiguousarray(np.broadcast_to(kappa, v.shape)).reshape(-1), out)
        return out.reshape(v.shape)

    def ax_max(self, v, gear=None):
        """Largest straight-line acceleration (m/s²) at speeds v: best gear (or the given one), ay = 0."""
        v = np.asarray(v, dtype=float)
        if gear is not None:
            return self.state(v, gear).ax
        vv, gg = all_gears(v, self.pt.n_gears)
        ax = self.ax_conv(vv, gg)[0]
        return ax[..., 0].copy() if ax.shape[-1] == 1 else np.max(ax, axis=-1)  # one gear: its own max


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

    Per corner (ISO inclination: negative camber = +γ on a left wheel, −γ on a right one) on ``n`` loads
    0..fz_max: ``brake`` = μx(Fz, γ)·Fz, ``drive`` the same (or the tire's Fx at the launch slip, ≥ 0, when
    given), ``kappa_ref`` the tire's peak slip ratio at max(Fz, 1 N) (or the launch slip).  Every tire model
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


@clips.ignoring  # table building may touch the model's range edges; not the run's business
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
    for (kind, tid, launch), ks in groups.items():
        tire = rows[ks[0]][0]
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
    """The straight-line model of n cars of one :func:`batch_signature` (the acceleration event's tables and
    traces), evaluated on element arrays of shape (n, K): every element is its variant's :class:`Longitudinal`
    drive point, by the same kernel (:func:`lapsim.vehicle.powertrain_jit.batch_state`), on its own, so that no
    result depends on the rest of the batch and a car's batched states are its :meth:`Longitudinal.state`'s."""

    KAPPA_ITER = Longitudinal.KAPPA_ITER

    def __init__(self, lons):
        self.lons = list(lons)
        n = self.n = len(self.lons)
        sig = {batch_signature(lon) for lon in self.lons}
        if len(sig) != 1:
            raise ValueError("DriveBatch needs cars of one batch_signature")
        self.drive = self.lons[0].pt.drive
        col = lambda f: np.array([float(f(lon)) for lon in self.lons]).reshape(n, 1)  # noqa: E731
        self.m = col(lambda l: l.m)
        self.m_wf, self.m_wr = col(lambda l: l.m_wf), col(lambda l: l.m_wr)
        self.eff = col(lambda l: l.pt.efficiency)
        self.radius = col(lambda l: l.pt.radius)
        self.clutch = col(lambda l: l.pt.clutch_rpm)
        self.k_drag = col(lambda l: l.k_drag)
        pts = [l.pt for l in self.lons]
        self.n_gears = np.array([p.n_gears for p in pts])
        g = self.g_max = int(self.n_gears.max())
        # gears padded with the top gear (a duplicate row, never engaged)
        self.ratios = np.array([np.r_[p.ratios, np.full(g - p.n_gears, p.ratios[-1])] for p in pts])
        self.shift_time = np.array([p.shift_time for p in pts])

    def _jit_pack(self):
        """(kernels, packed rows (F, I, R, (cx, cy, TB)) of the variants) (packed once)."""
        from lapsim.vehicle import powertrain_jit as kern

        pk = self.__dict__.get("_jit_rows")
        if pk is None:
            pk = self._jit_rows = kern.pack_batch(self.lons, self.g_max)
        return kern, pk

    def a_lift(self, v):
        """(n, K) :meth:`Longitudinal.a_lift` of each variant at speeds v (n, K)."""
        kern, (F, _I, _R, _t) = self._jit_pack()
        v = np.ascontiguousarray(v, dtype=float)
        out = np.empty(v.shape)
        kern.batch_lift(F, v, False, out)
        return out

    def traction_accel(self, v, lift=None):
        """(n, K) :meth:`Longitudinal.traction_accel` of each variant at speeds v (n, K) (``lift``: their front
        lift if known)."""
        kern, (F, I, _R, (_cx, _cy, TB)) = self._jit_pack()
        v = np.ascontiguousarray(v, dtype=float)
        out = np.empty(v.shape)
        kern.batch_traction(F, I, TB, v, v if lift is None else np.ascontiguousarray(_bcast(lift, v.shape)),
                            lift is not None, out)
        return out

    def max_drive_force(self, v):
        """(n, K) the largest drive force over each variant's gears (N, power limit included, no shift) at speeds
        v (n, K), κ = 0 (:func:`lapsim.vehicle.powertrain_jit.batch_max_drive_force`)."""
        kern, (F, I, _R, (cx, cy, _TB)) = self._jit_pack()
        v = np.ascontiguousarray(v, dtype=float)
        out = np.empty(v.shape)
        kern.batch_max_drive_force(F, I, cx, cy, np.ascontiguousarray(self.ratios, dtype=float),
                                   self.n_gears.astype(np.int64), v, out)
        return out

    #: the pass channels of a ``full=False`` call, in :func:`batch_state`'s output order
    _TABLE_KEYS = ("ax", "M", "f_t", "f_p", "a_m", "a_t")

    def state(self, v, gear, shifting, a_traction=None, full=True, lift=None):
        """:meth:`Longitudinal.state` of each variant at element arrays v, gear (0-based), shifting (n, K)
        (``a_traction``: their :meth:`traction_accel` if known; ``lift``: their :meth:`a_lift`, likewise).

        ``full=False``: only what an a(v, gear) table needs, a dict of (n, K) arrays ax, M (motor force), f_t,
        f_p, a_m, a_t (the tire-involving combinations' acceleration), kappa, converged."""
        kern, (F, I, R, (cx, cy, TB)) = self._jit_pack()
        v = np.asarray(v, dtype=float)
        n, K = v.shape
        a_t = self.traction_accel(v) if a_traction is None else a_traction
        lon = self.lons[0]
        cols = ([kern.O_AX, kern.O_M, kern.O_FT, kern.O_FP, kern.O_AM, kern.O_ATM] if not full else
                list(range(kern.NO)))
        E = n * K
        out = np.empty((E, len(cols)))
        kappa = np.empty(E)
        conv = np.empty(E, dtype=bool)
        lift_out = np.empty(E)
        kern.batch_state(F, I, R, cx, cy, TB, np.repeat(np.arange(n, dtype=np.int64), K),
                         np.ascontiguousarray(v).reshape(-1),
                         np.ascontiguousarray(np.broadcast_to(gear, (n, K)), dtype=np.int64).reshape(-1),
                         np.ascontiguousarray(np.broadcast_to(shifting, (n, K)), dtype=bool).reshape(-1),
                         np.ascontiguousarray(_bcast(a_t, (n, K))).reshape(-1),
                         np.zeros(1) if lift is None else np.ascontiguousarray(_bcast(lift, (n, K))).reshape(-1),
                         lift is not None, self.KAPPA_ITER, lon.KAPPA_TOL,
                         lon.KAPPA_SCAN, lon.KAPPA_XTOL, lon.KAPPA_RTOL, lon.KAPPA_FALLBACK_ITER,
                         np.array(cols, dtype=np.int64), out, kappa, conv, lift_out)
        if not full:
            ch = {key: out[:, j].reshape(n, K) for j, key in enumerate(self._TABLE_KEYS)}
            ch["kappa"], ch["converged"] = kappa.reshape(n, K), conv.reshape(n, K)
            return ch
        col = lambda j: out[:, j].reshape(n, K)  # noqa: E731
        shifting = np.broadcast_to(np.asarray(shifting, dtype=bool), (n, K))
        kappa = kappa.reshape(n, K)
        n_g = np.take_along_axis(self.ratios, np.broadcast_to(gear, (n, K)), axis=1)
        rpm = np.maximum(v * (1.0 + kappa) / self.radius * n_g * RPM_PER_RAD_S, self.clutch)
        m_w_undriven = {"rear": self.m_wf, "front": self.m_wr, "all": 0.0}[self.drive]
        return LongState.assemble(v=v, shifting=shifting, ax=col(kern.O_AX), a_t=col(kern.O_ATM),
                                  a_m=col(kern.O_AM), lift=lift_out.reshape(n, K),
                                  fz=out[:, kern.O_FZ:kern.O_FZ + 4].reshape(n, K, 4), cap=col(kern.O_CAP),
                                  rolling=col(kern.O_ROLL), f_drive=col(kern.O_FDRIVE), f_hub=col(kern.O_FHUB),
                                  M=col(kern.O_M), f_t=col(kern.O_FT), f_p=col(kern.O_FP), m_mot=col(kern.O_MMOT),
                                  kappa=kappa, rpm=rpm, drag=self.k_drag * v * v, converged=conv.reshape(n, K),
                                  efficiency=self.eff, m_w_undriven=m_w_undriven, m_wf=self.m_wf, m_wr=self.m_wr)


def longitudinal(car) -> Longitudinal:
    """Reduce a car for straight-line drive (see :class:`Longitudinal`)."""
    return Longitudinal(car)


def ax_max(car, v, gear=None):
    """Largest straight-line acceleration (m/s²) of ``car`` at speeds ``v`` (best gear), ay = 0."""
    return longitudinal(car).ax_max(v, gear)


__all__ = ["Powertrain", "powertrain", "GripTable", "Longitudinal", "LongState", "longitudinal", "ax_max",
           "longitudinal_many", "grip_tables", "DriveBatch", "batch_signature",
           "MODE_NAMES", "TRACTION", "TORQUE", "POWER", "WHEELIE", "SHIFT"]
