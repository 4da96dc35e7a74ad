"""Per-wheel drive-force distribution in steady state (derivation: docs/physics-cornering.md, "Drive").

At constant speed the wheels spin steadily, so each driven wheel's torque is T_i = fx_i·R_i (fx the tire's
longitudinal force; rolling resistance is a separate force at the contact patch).  What ties the driven wheels
together is the drivetrain:

* ``open`` differential, or ``layout = "per_wheel"`` without torque vectoring: equal torques on the two wheels of
  an axle (seed 000: one motor per rear wheel, same command) — ΔT = 0;
* ``locked``: equal wheel speeds, (1 + κ_L)·u_L = (1 + κ_R)·u_R with u the wheel-centre speed along its heading;
* ``limited_slip``: locked while the torque difference it needs stays within the capacity
  ΔT_max = preload + (TBR − 1)/(TBR + 1)·|T_L + T_R|; beyond that the slower wheel receives ΔT_max more than the
  faster one (a clutch LSD passes torque from the faster to the slower side).  All three are one semismooth
  residual  r = ΔT − clip(ΔT − C·s, −ΔT_max, ΔT_max)  with s the normalised speed difference (ΔT_max = 0: open,
  ∞: locked);
* all-wheel drive: a fixed ``torque_split_front`` of the torque on the front axle, or, absent, the ideal
  allocation: axle drive forces proportional to the axle loads (the "ideal" proportioning of Gillespie ch. 3);
* ``torque_vectoring``: free per-wheel allocation — the trim solver chooses the torques (no residual here).

Everything is vectorised over leading axes; wheel order FL, FR, RL, RR.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


#: wheel indices of each axle
AXLES = {"front": (0, 1), "rear": (2, 3)}


@dataclass(frozen=True)
class DriveConfig:
    """How the driven wheels share the drive force (see the module docstring)."""

    driven: tuple          #: indices of the driven wheels (into FL, FR, RL, RR)
    axle_mode: dict        #: axle -> "equal" | "locked" | "limited_slip" for driven axles
    lsd_bias_ratio: float | None
    lsd_preload: float     #: N·m
    split_front: float | None  #: torque share on the front axle (AWD), None = ideal (load-proportional)
    torque_vectoring: bool
    radius: tuple          #: rolling radius per wheel, m

    @property
    def n_driven(self) -> int:
        return len(self.driven)

    @property
    def driven_axles(self) -> tuple:
        return tuple(ax for ax, idx in AXLES.items() if idx[0] in self.driven)

    def describe(self) -> str:
        parts = [f"{ax}: {self.axle_mode[ax]}" for ax in self.driven_axles]
        if len(self.driven_axles) == 2:
            parts.append("split " + ("ideal (load-proportional)" if self.split_front is None
                                     else f"{self.split_front:g} front"))
        if self.torque_vectoring:
            parts = ["torque vectoring (free per-wheel allocation)"]
        return "; ".join(parts)


def drive_config(car) -> DriveConfig:
    """The :class:`DriveConfig` of a car's ``[powertrain]`` table."""
    pt = car.powertrain
    driven = {"rear": (2, 3), "front": (0, 1), "all": (0, 1, 2, 3)}[pt.drive]
    if pt.layout == "per_wheel":
        mode = "equal"  # one motor per wheel, same command (torque vectoring handled by the solver)
    else:
        mode = {"open": "equal", "locked": "locked", "limited_slip": "limited_slip"}[pt.differential]
    axles = [ax for ax, idx in AXLES.items() if idx[0] in driven]
    rf, rr = float(car.tires_front.radius), float(car.tires_rear.radius)
    return DriveConfig(driven=driven, axle_mode={ax: mode for ax in axles},
                       lsd_bias_ratio=pt.lsd_bias_ratio, lsd_preload=float(pt.lsd_preload or 0.0),
                       split_front=pt.torque_split_front, torque_vectoring=bool(pt.torque_vectoring),
                       radius=(rf, rf, rr, rr))


def wheel_torques(cfg: DriveConfig, fx):
    """Drive torque at each wheel (..., 4), N·m: fx·R on driven wheels, 0 elsewhere."""
    fx = np.asarray(fx, dtype=float)
    mask = np.zeros(4)
    mask[list(cfg.driven)] = 1.0
    return fx * np.asarray(cfg.radius) * mask
