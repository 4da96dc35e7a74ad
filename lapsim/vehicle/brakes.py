"""Brakes: fixed balance or the hydraulic chain, and the quasi-steady straight-line braking limit.

Hydraulic chain (seed 000 §4.6.2, eq. 4.39–4.46; line losses neglected), per axle j ∈ {front, rear}::

    F_B   = PR · F_P                          pushrod force (PR = pedal_ratio = 1/sin τ, eq. 4.39–4.40)
    F_Bj  = F_B · bar_j                       balance bar: bar_front = e_R/(e_F + e_R), bar_rear = 1 − bar_front (4.41)
    p_j   = F_Bj / A_MC,j                     line pressure (4.42), A_MC = π·d_MC²/4
    F_clamp,j = 2 · p_j · n_j · A_C,j         opposed caliper, n pistons per side (4.43–4.44), A_C = π·d_C²/4
    T_j   = 2 wheels · μ_pad,j · F_clamp,j · R_rotor,j                                                    (4.45–4.46)

so the brake force per axle T_j/r_j is linear in the pedal force and the balance it implies,
β = (T_f/r_f)/(T_f/r_f + T_r/r_r), does not depend on it.  With ``pedal_force_max`` the chain also caps the brake
force of each axle.

Straight-line braking at speed v with balance β (front share of the brake force B), deceleration d > 0,
rotating inertia of the wheels m_wj = 2·I_w/r_j² (and, for an electric car, the motors, which stay coupled to
the driven wheels; a combustion engine is declutched)::

    tire force   F_j = B_j − m_wj·d            (the brake also decelerates the wheels)
    car          m·d = F_f + F_r + D + R(d)    →   B = (m + m_wf + m_wr)·d − D − R(d)
    limits       β·B ≤ P_f(d) + m_wf·d,  (1 − β)·B ≤ P_r(d) + m_wr·d,  B_j ≤ T_j,max/r_j,  rear load ≥ 0

with P_j the tire capacity μx·Fz summed over the axle at the quasi-steady loads of d (longitudinal transfer
m·d·h/l and the drag moment).  Each limit is an equation in d with a convex increasing residual; d is the
smallest root (first axle to its limit), found by a secant iteration to 1e-10 (closed form when μ is
load-independent): with μ constant, no aero and no inertia (f = front weight fraction)::

    d = min(μ·g·f/(β − μ·h/l), μ·g·(1 − f)/(1 − β + μ·h/l)),      ideal β* = f + μ·h/l  →  d = μ·g.

The ideal balance at a speed is the β at which both axles reach their limit together (all four tires at peak).

Public API (vectorised over v): :func:`brake_model`, ``BrakeModel.decel(v)``, ``BrakeModel.ideal(v)``,
:func:`ax_min`, :func:`hydraulic`, :func:`balance_front`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np


#: default balance when neither balance_front nor the chain is given (schema doc)
DEFAULT_BALANCE = 0.6
#: tolerance of the balance_front vs hydraulic-chain cross-check
BALANCE_TOLERANCE = 0.005

#: keys that define the chain's geometry: giving any requires all
CHAIN_KEYS = ("balance_bar_front", "master_cylinder_diameter_front", "master_cylinder_diameter_rear",
              "caliper_piston_diameter_front", "caliper_piston_diameter_rear", "pad_mu_front", "pad_mu_rear",
              "rotor_radius_front", "rotor_radius_rear")

LIMIT_NAMES = ("front", "rear", "hydraulic", "rear_lift")


@dataclass(frozen=True)
class Hydraulic:
    """Result of :func:`hydraulic`: torque per unit pedal force and the implied balance."""

    torque_per_pedal_front: float  #: N·m of axle brake torque per N of pedal force (both wheels), per pedal_ratio=1
    torque_per_pedal_rear: float
    balance_front: float           #: implied brake-force share on the front axle
    torque_max_front: float | None  #: axle torque at pedal_force_max (N·m), None without it
    torque_max_rear: float | None


def _chain_values(b: dict):
    return {k: b.get(k) for k in CHAIN_KEYS}


def has_chain(b: dict) -> bool:
    """True when any of the chain's geometry keys is given (dict of the [brakes] table)."""
    return any(b.get(k) is not None for k in CHAIN_KEYS)


def hydraulic(b: dict, r_front: float | None, r_rear: float | None) -> Hydraulic:
    """Evaluate the chain (seed 000 eq. 4.39–4.46) from the [brakes] params dict and the tire radii (m).

    A radius of None (not yet known) counts as equal front and rear radii.
    """
    pr = b.get("pedal_ratio") or 1.0
    bar_f = b["balance_bar_front"]
    out = {}
    for axle, share in (("front", bar_f), ("rear", 1.0 - bar_f)):
        a_mc = math.pi * b[f"master_cylinder_diameter_{axle}"] ** 2 / 4.0
        a_c = math.pi * b[f"caliper_piston_diameter_{axle}"] ** 2 / 4.0
        n = b.get(f"caliper_pistons_{axle}") or 1
        p_per_pedal = pr * share / a_mc                                 # Pa per N of pedal force
        clamp = 2.0 * p_per_pedal * n * a_c                              # N per N, one caliper
        out[axle] = 2.0 * b[f"pad_mu_{axle}"] * clamp * b[f"rotor_radius_{axle}"]  # both wheels, N·m per N
    if r_front is None or r_rear is None:
        r_front = r_rear = 1.0
    ff, fr = out["front"] / r_front, out["rear"] / r_rear
    fmax = b.get("pedal_force_max")
    return Hydraulic(out["front"], out["rear"], ff / (ff + fr),
                     None if fmax is None else out["front"] * fmax, None if fmax is None else out["rear"] * fmax)


def check_brakes(p: dict, fail) -> None:
    """Cross-check of the [brakes] table (registered in lapsim.config.extra_checks.CHECKS)."""
    b = p.get("brakes", {})
    pt = p.get("powertrain", {})
    lr = pt.get("launch_rpm")
    if lr is not None and pt.get("rpm") and lr > pt["rpm"][-1]:
        fail("powertrain.launch_rpm", f"{lr:g} rpm is above the rev limit (the last powertrain.rpm, "
             f"{pt['rpm'][-1]:g})")
    if not has_chain(b):
        for k in ("pedal_force_max", "pedal_ratio"):
            if b.get(k) is not None:
                fail(f"brakes.{k}", "needs the hydraulic chain (" + ", ".join(CHAIN_KEYS) + ")")
        return
    missing = [k for k in CHAIN_KEYS if b.get(k) is None]
    if missing:
        fail(f"brakes.{missing[0]}", "missing: the hydraulic chain needs all of " + ", ".join(CHAIN_KEYS))
    if b.get("pedal_force_max") is not None and b.get("pedal_ratio") is None:
        fail("brakes.pedal_ratio", "required with brakes.pedal_force_max")
    tires = p.get("tires", {})
    rf = tires.get("front", {}).get("radius")
    rr = tires.get("rear", {}).get("radius")
    h = hydraulic(b, rf, rr)
    beta = b.get("balance_front")
    if beta is not None and abs(beta - h.balance_front) > BALANCE_TOLERANCE:
        fail("brakes.balance_front", f"{beta:g} contradicts the hydraulic chain, whose balance is "
             f"{h.balance_front:.4f} (give one or the other, or make them agree within {BALANCE_TOLERANCE:g})")


def balance_front(car) -> float:
    """The car's brake balance: balance_front, else the chain's, else DEFAULT_BALANCE."""
    b = car.brakes
    if b.balance_front is not None:
        return float(b.balance_front)
    params = car.params.get("brakes", {})
    if has_chain(params):
        return hydraulic(params, car.tires_front.radius, car.tires_rear.radius).balance_front
    return DEFAULT_BALANCE


@dataclass
class BrakeState:
    """Straight-line braking at speeds v (fields broadcast to v's shape)."""

    decel: Any           #: deceleration d > 0, m/s²
    limit: Any           #: index into LIMIT_NAMES of the binding limit
    d_front: Any         #: deceleration at which the front axle reaches its limit
    d_rear: Any
    d_hydraulic: Any     #: inf without a pedal-force limit
    d_lift: Any          #: rear wheels unload
    fz: Any              #: (..., 4) loads at decel
    brake_force: Any     #: total brake force B, N
    brake_force_front: Any
    brake_force_rear: Any
    drag: Any
    rolling: Any


class BrakeModel:
    """A car reduced for straight-line braking (see the module docstring)."""

    ITER = 40
    TOL = 1e-10

    def __init__(self, car, balance: float | None = None, lon=None):
        from lapsim.vehicle.powertrain import longitudinal

        self.car = car
        self.lon = lon if lon is not None else longitudinal(car)
        lon = self.lon
        self.m = lon.m
        self.beta = balance_front(car) if balance is None else float(balance)
        pt = lon.pt
        # rotating inertia decelerated by the brakes: wheels, plus the motors of an electric car (coupled)
        self.m_wf, self.m_wr = lon.m_wf, lon.m_wr
        if pt.kind == "electric":
            m_mot = float(pt.motor_equivalent_mass(0))
            if pt.drive == "rear":
                self.m_wr += m_mot
            elif pt.drive == "front":
                self.m_wf += m_mot
            else:
                self.m_wf += 0.5 * m_mot
                self.m_wr += 0.5 * m_mot
        params = car.params.get("brakes", {})
        self.b_max = np.inf
        if has_chain(params):
            h = hydraulic(params, car.tires_front.radius, car.tires_rear.radius)
            if h.torque_max_front is not None:
                # the chain fixes the split, so the axle caps are reached together: B ≤ B_f,max + B_r,max
                self.b_max = h.torque_max_front / car.tires_front.radius + h.torque_max_rear / car.tires_rear.radius

    def d_lift(self, v):
        """Deceleration at which the first rear wheel unloads (m/s²; inf if none can) at speeds v (m/s):
        :func:`lapsim.vehicle.powertrain_jit.lift_accel` of the rear axle."""
        kern, (F, _I, _R, _t) = self.lon._jit_pack()
        v = np.asarray(v, dtype=float)
        out = np.empty(v.size)
        kern.batch_lift(F, np.ascontiguousarray(v).reshape(1, -1), True, out.reshape(1, -1))
        return out.reshape(v.shape)

    def _caps(self, fz):
        p = self.lon.grip.brake_force(fz)
        return p[..., 0] + p[..., 1], p[..., 2] + p[..., 3]

    def _root(self, kind, v, beta, m_tot, cap):
        """The deceleration (m/s²) of limit ``kind`` (lapsim.vehicle.brakes_jit: FRONT, REAR, HYDRAULIC, BOTH) at
        speeds v, capped at the rear lift ``cap``: the compiled secant from the cap (straight line; the combined
        model's braking is lapsim.vehicle.combined_jit.decel)."""
        from lapsim.vehicle import brakes_jit

        F, I, _R, (_cx, _cy, TB) = self.lon._jit_pack()[1]
        v = np.asarray(v, dtype=float)
        out = np.empty(v.size)
        brakes_jit.root(F, I, TB, kind, np.ascontiguousarray(v.ravel()),
                        np.ascontiguousarray(np.broadcast_to(cap, v.shape)).ravel(), float(beta), m_tot, self.m_wf,
                        self.m_wr, float(self.b_max) if np.isfinite(self.b_max) else 0.0, self.ITER, self.TOL, out)
        return out.reshape(v.shape)

    def _b_total(self, v, d):
        """Brake force B needed for deceleration d: (m + m_w)·d − D − R(d)."""
        fz = self.lon.loads(v, -d)
        rolling = np.sum(self.lon.crr * fz, axis=-1)
        drag = self.lon.k_drag * v * v
        return (self.m + self.m_wf + self.m_wr) * d - drag - rolling, fz

    def state(self, v, balance=None) -> BrakeState:
        """Braking limit at speeds v with balance ``balance`` (default the car's)."""
        v = np.asarray(v, dtype=float)
        beta = self.beta if balance is None else float(balance)
        m_tot = self.m + self.m_wf + self.m_wr
        lift = self.d_lift(v)
        # front: β·B(d) = P_f(d) + m_wf·d; rear: (1 − β)·B(d) = P_r(d) + m_wr·d; hydraulic: B(d) = B_max
        d_f = self._root(0, v, beta, m_tot, lift) if beta > 0 else np.full(v.shape, np.inf)
        d_r = self._root(1, v, beta, m_tot, lift) if beta < 1 else np.full(v.shape, np.inf)
        if np.isfinite(self.b_max):
            d_h = self._root(2, v, beta, m_tot, lift)
        else:
            d_h = np.full(v.shape, np.inf)
        stack = np.stack(np.broadcast_arrays(d_f, d_r, d_h, lift))
        limit = np.argmin(stack, axis=0)
        d = np.min(stack, axis=0)
        b, fz = self._b_total(v, d)
        return BrakeState(decel=d, limit=limit, d_front=d_f, d_rear=d_r, d_hydraulic=d_h, d_lift=lift, fz=fz,
                          brake_force=b, brake_force_front=beta * b, brake_force_rear=(1 - beta) * b,
                          drag=self.lon.k_drag * v * v, rolling=np.sum(self.lon.crr * fz, axis=-1))

    def decel(self, v, balance=None):
        """Largest deceleration (m/s², > 0) at speeds v with the car's (or the given) balance."""
        return self.state(v, balance).decel

    def ideal(self, v):
        """(ideal balance β*, its deceleration d*) at speeds v: all four tires at their limit together.

        Solves m_tot·d = P_f(d) + P_r(d) + m_wf·d + m_wr·d + D + R(d) − ... i.e. B(d) = P_f + P_r + (m_wf+m_wr)·d,
        then β* = (P_f + m_wf·d)/B (rear lift caps d).
        """
        v = np.asarray(v, dtype=float)
        m_tot = self.m + self.m_wf + self.m_wr
        lift = self.d_lift(v)
        d = self._root(3, v, self.beta, m_tot, lift)  # B(d) = P_f + P_r + (m_wf + m_wr)·d
        b, fz = self._b_total(v, d)
        pf, _ = self._caps(fz)
        beta = np.where(b > 0, (pf + self.m_wf * d) / np.where(b > 0, b, 1.0), 0.5)
        return np.clip(beta, 0.0, 1.0), d


def brake_model(car, balance=None) -> BrakeModel:
    """Reduce a car for straight-line braking."""
    return BrakeModel(car, balance)


def ax_min(car, v, balance=None):
    """Most negative straight-line acceleration (m/s²) of ``car`` at speeds v (its balance), ay = 0."""
    return -BrakeModel(car, balance).decel(v)


__all__ = ["Hydraulic", "hydraulic", "check_brakes", "balance_front", "BrakeModel", "BrakeState", "brake_model",
           "ax_min", "LIMIT_NAMES", "CHAIN_KEYS", "DEFAULT_BALANCE"]
