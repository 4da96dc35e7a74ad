"""Quasi-steady vertical tire loads (derivation: docs/physics.md, "Wheel loads").

All four loads are linear in (1, v², ax, ay), so a car is reduced once to coefficients
``Fz = c0 + c_v2·v² + c_ax·ax + c_ay·ay`` (each shape (..., 4), corners FL, FR, RL, RR) and evaluating any
number of states is a few multiply-adds.

* static: W·front_fraction on the front axle, left_fraction of each axle on the left wheels;
* downforce ½ρ·ClA·v², balance_front of it on the front axle, split equally left/right;
* longitudinal transfer to the rear axle ΔFz_x = (m·ax·h + D·z_D)/l (forces at the ground transfer none;
  drag D = ½ρ·CdA·v² acts at z_D = aero.drag_height);
* lateral transfer per axle (ISO: ay > 0 is a left turn, the right wheels gain ΔF):
      ΔF_f·t_f = K_f·φ_f + m_sf·ay·z_f + 2·m_uf·ay·h_uf
      ΔF_r·t_r = K_r·φ_r + m_sr·ay·z_r + 2·m_ur·ay·h_ur
  with the sprung-mass roll moments about the roll centres M_f = m_sf·ay·(h_s − z_f),
  M_r = m_sr·ay·(h_s − z_r) shared through the chassis torsional spring K_c (front suspension – chassis –
  rear suspension in series, after Sorniotti et al., SAE 2010-01-0094, as used by seed 001 eq. 3–4):
      (K_f + K_c)·φ_f − K_c·φ_r = M_f,   −K_c·φ_f + (K_r + K_c)·φ_r = M_r.
  Summing gives ΔF_f·t_f + ΔF_r·t_r = m·ay·h exactly (the lateral CG shift in roll is neglected).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lapsim.constants import G
from lapsim.vehicle.aero import drag_height
from lapsim.vehicle.mass import mass_properties
from lapsim.vehicle.suspension import axle_rates


@dataclass(frozen=True)
class LoadModel:
    """Linear load-transfer coefficients of one car (or a batch of cars: leading axes)."""

    c0: Any      #: static loads, N, shape (..., 4)
    c_v2: Any    #: N per (m/s)²: downforce and drag-moment transfer
    c_ax: Any    #: N per m/s²: longitudinal transfer
    c_ay: Any    #: N per m/s²: lateral transfer
    roll_front_per_ay: Any  #: front sprung-mass roll angle per ay, rad/(m/s²)
    roll_rear_per_ay: Any   #: rear sprung-mass roll angle per ay, rad/(m/s²)
    lltd_front: Any          #: front share of the total lateral load transfer, ΔF_f·t_f... as loads: ΔF_f/(ΔF_f+ΔF_r)

    def loads(self, v, ax, ay):
        """Vertical loads (N), shape broadcast(v, ax, ay) + (4,); may be negative (wheel lift)."""
        v, ax, ay = (np.asarray(x, dtype=float)[..., None] for x in (v, ax, ay))
        return self.c0 + self.c_v2 * v * v + self.c_ax * ax + self.c_ay * ay

    def roll_angles(self, ay):
        """(front, rear) sprung-mass roll angles, rad (positive = rolled to the right, ISO)."""
        ay = np.asarray(ay, dtype=float)
        return self.roll_front_per_ay * ay, self.roll_rear_per_ay * ay


@dataclass(frozen=True)
class WheelLoads:
    """Result of :func:`wheel_loads`."""

    fz: Any          #: (..., 4) vertical loads FL, FR, RL, RR, N (not clipped)
    roll_front: Any  #: rad
    roll_rear: Any   #: rad
    lifted: Any      #: (..., 4) bool, load ≤ 0 (the wheel has lifted; the linear model no longer holds)

    @property
    def any_lift(self):
        """True where any wheel has lifted."""
        return np.any(self.lifted, axis=-1)


def _stack(*cols):
    if all(type(c) is float for c in cols):  # one car: the same array, without the broadcasting machinery
        return np.array(cols)
    return np.stack(np.broadcast_arrays(*[np.asarray(c, dtype=float) for c in cols]), axis=-1)


def load_model(car) -> LoadModel:
    """Reduce a car to its :class:`LoadModel` coefficients (see the module docstring for the equations).

    Computed once per :class:`lapsim.vehicle.car.Car` object (a car is immutable; kept in its ``memo()``, its
    arrays read-only): a sweep variant's cornering and straight-line models ask for it ~4 times."""
    from lapsim.vehicle.car import Car

    if type(car) is Car:
        memo = car.memo()
        lm = memo.get("load_model")
        if lm is None:
            lm = memo["load_model"] = _load_model(car)
            for a in (lm.c0, lm.c_v2, lm.c_ax, lm.c_ay):
                a.flags.writeable = False
        return lm
    return _load_model(car)


def _load_model(car) -> LoadModel:
    """:func:`load_model` computed (no cache)."""
    mp = mass_properties(car)
    aero, susp, geo = car.aero, car.suspension, car.geometry
    lf = car.mass.left_fraction
    ff = car.mass.front_fraction
    W = mp.weight
    c0 = _stack(W * ff * lf, W * ff * (1 - lf), W * (1 - ff) * lf, W * (1 - ff) * (1 - lf))

    q = 0.5 * aero.air_density  # ½ρ: force per (m/s)² per m²
    lift_f = q * aero.cl_a * aero.balance_front
    lift_r = q * aero.cl_a * (1.0 - aero.balance_front)
    drag_x = q * aero.cd_a * drag_height(car) / mp.l  # rear-axle gain per v² from the drag moment
    c_v2 = _stack(0.5 * lift_f - 0.5 * drag_x, 0.5 * lift_f - 0.5 * drag_x,
                  0.5 * lift_r + 0.5 * drag_x, 0.5 * lift_r + 0.5 * drag_x)
    dx = mp.m * mp.h / mp.l
    c_ax = _stack(-0.5 * dx, -0.5 * dx, 0.5 * dx, 0.5 * dx)

    kf = axle_rates(car, "front").roll_stiffness
    kr = axle_rates(car, "rear").roll_stiffness
    zf, zr = susp.roll_center_front, susp.roll_center_rear
    mf_ay = mp.m_sf * (mp.h_s - zf)  # sprung roll moment per ay, front
    mr_ay = mp.m_sr * (mp.h_s - zr)
    kc = susp.chassis_torsional_stiffness
    if kc is None:  # rigid chassis: one roll angle
        phi_f = phi_r = (mf_ay + mr_ay) / (kf + kr)
    else:
        det = kf * kr + kc * (kf + kr)
        phi_f = (mf_ay * (kr + kc) + kc * mr_ay) / det
        phi_r = (mr_ay * (kf + kc) + kc * mf_ay) / det
    tf, tr = geo.track_front, geo.track_rear
    dff = (kf * phi_f + mp.m_sf * zf + 2.0 * mp.m_uf * mp.h_uf) / tf  # per unit ay, N/(m/s²)
    dfr = (kr * phi_r + mp.m_sr * zr + 2.0 * mp.m_ur * mp.h_ur) / tr
    c_ay = _stack(-dff, dff, -dfr, dfr)
    return LoadModel(c0=c0, c_v2=c_v2, c_ax=c_ax, c_ay=c_ay, roll_front_per_ay=phi_f, roll_rear_per_ay=phi_r,
                     lltd_front=dff / (dff + dfr))


def link_transfer(car):
    """The load transfer the suspension links carry, not the springs (per unit a_x and a_y, N/(m/s²), (4,) each,
    FL, FR, RL, RR): laterally the roll-centre (geometric) share m_s,axle·z_rc/t and the unsprung masses' own
    2·m_u·h_u/t per axle (right wheels +), longitudinally the unsprung masses' 2·(m_uf·h_uf + m_ur·h_ur)/l (to the
    rear).  The rest of :func:`load_model`'s transfer, and all of the downforce, passes through the springs and
    bars (the vertical model's split, :mod:`lapsim.transient.vertical`, and :func:`travel_model`)."""
    mp = mass_properties(car)
    susp, geo = car.suspension, car.geometry
    zf, zr = float(susp.roll_center_front), float(susp.roll_center_rear)
    m_uf, m_ur, h_uf, h_ur = float(mp.m_uf), float(mp.m_ur), float(mp.h_uf), float(mp.h_ur)
    lat_f = (float(mp.m_sf) * zf + 2.0 * m_uf * h_uf) / float(geo.track_front)
    lat_r = (float(mp.m_sr) * zr + 2.0 * m_ur * h_ur) / float(geo.track_rear)
    lon = (2.0 * m_uf * h_uf + 2.0 * m_ur * h_ur) / float(mp.l)
    return (np.array([-0.5 * lon, -0.5 * lon, 0.5 * lon, 0.5 * lon]), np.array([-lat_f, lat_f, -lat_r, lat_r]))


@dataclass(frozen=True)
class TravelModel:
    """Quasi-steady suspension travel of one car (:func:`travel_model`): wheel travel s = t_v2·v² + t_ax·ax +
    t_ay·ay (m, + = bump/compression, from the static state at rest), each coefficient (4,) FL, FR, RL, RR."""

    t_v2: Any           #: m per (m/s)²: downforce and the drag couple on the springs
    t_ax: Any           #: m per m/s²: the sprung mass's pitch transfer
    t_ay: Any           #: m per m/s²: the elastic (sprung-mass roll) transfer
    motion_ratio: Any   #: (4,) spring (damper) travel / wheel travel

    def travel(self, v, ax, ay):
        """Wheel travel (m, + bump), shape broadcast(v, ax, ay) + (4,)."""
        v, ax, ay = (np.asarray(x, dtype=float)[..., None] for x in (v, ax, ay))
        return self.t_v2 * v * v + self.t_ax * ax + self.t_ay * ay


def travel_model(car) -> TravelModel | None:
    """The :class:`TravelModel` of ``car``, or None when the car gives an axle's roll stiffness instead of its
    spring rate and motion ratio (no wheel rate: the travel is undetermined).

    The springs and bars carry the spring-borne part of every load change of :func:`load_model` (the load model's
    transfer less :func:`link_transfer`): per axle, with the wheel rate k_w = k_spring·MR² and the bar's wheel rate
    k_b (:func:`lapsim.vehicle.suspension.axle_rates`), the symmetric part ½(ΔF_L + ΔF_R) compresses both wheels
    by ½(ΔF_L + ΔF_R)/k_w and the antisymmetric part ½(ΔF_R − ΔF_L) moves them ∓ by ½(ΔF_R − ΔF_L)/(k_w + 2·k_b)
    (the bar sees the difference).  The tires in series and the chassis torsion set how the roll moment splits
    between the axles (in the loads), not the suspension's compression under a given load.  The same state as the
    vertical model's equilibrium (:meth:`lapsim.transient.vertical.VerticalModel.equilibrium`, S·q).  Computed once
    per :class:`lapsim.vehicle.car.Car` object (kept in its ``memo()``, as :func:`load_model`)."""
    from lapsim.vehicle.car import Car

    if type(car) is Car:
        memo = car.memo()
        if "travel_model" not in memo:
            memo["travel_model"] = _travel_model(car)
        return memo["travel_model"]
    return _travel_model(car)


def _travel_model(car) -> TravelModel | None:
    """:func:`travel_model` computed (no cache)."""
    rates = {ax: axle_rates(car, ax) for ax in ("front", "rear")}
    if any(r.wheel_rate is None for r in rates.values()):
        return None
    lm = load_model(car)
    lon, lat = link_transfer(car)
    kw = np.array([rates["front"].wheel_rate] * 2 + [rates["rear"].wheel_rate] * 2, dtype=float)
    kb = np.array([rates["front"].arb_wheel_rate] * 2 + [rates["rear"].arb_wheel_rate] * 2, dtype=float)

    def travel_of(e):     # per wheel: ½(e + e_other)/k_w + ½(e − e_other)/(k_w + 2·k_b)
        e = np.asarray(e, dtype=float)
        other = e[[1, 0, 3, 2]]
        return 0.5 * (e + other) / kw + 0.5 * (e - other) / (kw + 2.0 * kb)

    s = car.suspension
    mr = np.array([s.motion_ratio_front] * 2 + [s.motion_ratio_rear] * 2, dtype=float)
    out = TravelModel(t_v2=travel_of(lm.c_v2), t_ax=travel_of(np.asarray(lm.c_ax) - lon),
                      t_ay=travel_of(np.asarray(lm.c_ay) - lat), motion_ratio=mr)
    for a in (out.t_v2, out.t_ax, out.t_ay, out.motion_ratio):
        a.flags.writeable = False
    return out


def wheel_loads(car, v, ax, ay) -> WheelLoads:
    """Quasi-steady vertical loads of the four tires at speed v (m/s) and CG accelerations ax, ay (m/s², ISO).

    Vectorised over any broadcastable v, ax, ay.  Loads are not clipped: ``lifted`` flags wheels whose load
    has reached 0, where a solver must treat the state as a wheel lift.
    """
    lm = load_model(car)
    fz = lm.loads(v, ax, ay)
    roll_f, roll_r = lm.roll_angles(ay)
    return WheelLoads(fz=fz, roll_front=roll_f, roll_rear=roll_r, lifted=fz <= 0.0)


__all__ = ["LoadModel", "TravelModel", "WheelLoads", "link_transfer", "load_model", "travel_model", "wheel_loads", "G"]
