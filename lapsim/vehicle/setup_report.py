"""The K&C-style setup report (seed 002): static corner loads, rates, roll stiffness, LLTD, roll gradient.

Pure function of the car (and an optional state); returns a flat dict of unit-suffixed scalars.
"""

from __future__ import annotations

import math

from lapsim.constants import CORNERS, G
from lapsim.errors import InputError
from lapsim.vehicle.loads import load_model
from lapsim.vehicle.mass import mass_properties
from lapsim.vehicle.suspension import axle_rates, ride_frequency, ride_rate


def setup_report(car, speed: float = 0.0, ax: float = 0.0, ay: float = 0.0) -> dict:
    """Setup numbers of ``car``, plus the four loads at (speed m/s, ax, ay m/s²)."""
    mp = mass_properties(car)
    lm = load_model(car)
    out: dict = {"car": car.name, "mass_kg": mp.m, "sprung_mass_kg": mp.m_s,
                 "cg_to_front_axle_m": mp.a, "sprung_cg_height_m": mp.h_s}
    static = lm.loads(0.0, 0.0, 0.0)
    for i, c in enumerate(CORNERS):
        out[f"static_fz_{c}_N"] = float(static[i])
    total = float(static.sum())
    out["front_axle_pct"] = 100.0 * float(static[0] + static[1]) / total
    out["left_side_pct"] = 100.0 * float(static[0] + static[2]) / total
    out["cross_weight_pct"] = 100.0 * float(static[0] + static[3]) / total  # FL + RR
    k_axles = {}
    for axle, corners in (("front", (0, 1)), ("rear", (2, 3))):
        rates = axle_rates(car, axle)
        k_axles[axle] = rates.roll_stiffness
        out[f"roll_stiffness_{axle}_Nm_per_deg"] = rates.roll_stiffness * math.pi / 180.0
        out[f"roll_stiffness_susp_{axle}_Nm_per_deg"] = rates.roll_stiffness_susp * math.pi / 180.0
        if rates.wheel_rate is not None:
            out[f"wheel_rate_{axle}_N_per_m"] = rates.wheel_rate
            out[f"arb_wheel_rate_{axle}_N_per_m"] = rates.arb_wheel_rate
            k_t = getattr(car, f"tires_{axle}").vertical_stiffness
            m_unsprung = getattr(mp, "m_uf" if axle == "front" else "m_ur")
            corner_sprung = float(static[corners[0]] + static[corners[1]]) / 2.0 / G - m_unsprung
            out[f"ride_frequency_{axle}_Hz"] = ride_frequency(ride_rate(rates.wheel_rate, k_t), corner_sprung)
    kf, kr = k_axles["front"], k_axles["rear"]
    out["roll_stiffness_front_share"] = kf / (kf + kr)
    out["lltd_front"] = float(lm.lltd_front)
    out["roll_gradient_front_deg_per_g"] = math.degrees(float(lm.roll_front_per_ay) * G)
    out["roll_gradient_rear_deg_per_g"] = math.degrees(float(lm.roll_rear_per_ay) * G)
    if car.suspension.chassis_torsional_stiffness is not None:
        out["chassis_torsional_stiffness_Nm_per_deg"] = car.suspension.chassis_torsional_stiffness * math.pi / 180
    out["state_speed_mps"], out["state_ax_mps2"], out["state_ay_mps2"] = float(speed), float(ax), float(ay)
    fz = lm.loads(speed, ax, ay)
    if (fz < 0).any():
        raise InputError(_negative_load_message(lm, speed, ax, ay, fz))
    for i, c in enumerate(CORNERS):
        out[f"fz_{c}_N"] = float(fz[i])
    out["wheel_lift"] = bool((fz <= 0).any())
    phi_f, phi_r = lm.roll_angles(ay)
    out["roll_front_deg"] = math.degrees(float(phi_f))
    out["roll_rear_deg"] = math.degrees(float(phi_r))
    return out


def lift_ay(lm, speed: float, ax: float, sign: float) -> float:
    """|ay| (m/s²) at which the first wheel lifts (its load reaches 0) turning to the side ``sign`` (+1 left) at
    (speed, ax); the loads are affine in ay.  0 when a load is already ≤ 0 at ay = 0, inf when no wheel unloads."""
    base = lm.loads(speed, ax, 0.0)
    if (base <= 0).any():
        return 0.0
    slope = sign * lm.c_ay  # load change per m/s² of |ay|
    falling = slope < 0
    return float((base[falling] / -slope[falling]).min()) if falling.any() else math.inf


def _negative_load_message(lm, speed, ax, ay, fz) -> str:
    i = int(fz.argmin())
    state = f"speed {speed:g} m/s, ax {ax:g} m/s², ay {ay:g} m/s² ({ay / G:.3g} g)"
    head = f"the {CORNERS[i].upper()} wheel load would be {float(fz[i]):.0f} N < 0 at {state}"
    lift = lift_ay(lm, speed, ax, 1.0 if ay >= 0 else -1.0)
    if lift == 0.0:
        return f"{head}: a wheel lifts already at ay = 0 (from ax and speed); the load-transfer model does not apply"
    return (f"{head}: the inner wheels lift at |ay| = {lift:.4g} m/s² ({lift / G:.4g} g), beyond which the "
            f"load-transfer model does not apply; allowed: |ay| ≤ {lift:.4g} m/s² at this speed and ax")
