"""Checks that involve more than one key (run after the per-key schema validation)."""

from __future__ import annotations

from pathlib import Path

from lapsim.errors import InputError


def cross_check(p: dict, file: str | None, source: Path | None = None, derived: dict | None = None) -> None:
    """Raise :class:`InputError` for inconsistent combinations of keys in the resolved params ``p``; ``derived``:
    the suspension values the hardpoints derive (:func:`lapsim.vehicle.kinematics.derived_suspension`, already
    checked), which the car uses in place of the typed keys."""

    def fail(key, msg):
        raise InputError(msg, file=file, key=key)

    m, g, s, pt = p["mass"], p["geometry"], p["suspension"], p["powertrain"]
    unsprung = 2 * (m["unsprung_front"] + m["unsprung_rear"])
    if unsprung >= m["total"]:
        fail("mass.unsprung_front", f"the four unsprung masses ({unsprung:g} kg) must be less than mass.total "
             f"({m['total']:g} kg)")
    if m["cg_height"] > 0.8 * g["wheelbase"] + 0.5:
        fail("mass.cg_height", f"{m['cg_height']:g} m is implausible for a wheelbase of {g['wheelbase']:g} m "
             "(mm/m mix-up?)")

    fu, acc = p["fuel"], p["accumulator"]
    if fu["capacity_L"] is not None and fu["bsfc_g_per_kWh"] is None:
        fail("fuel.capacity_L", "needs fuel.bsfc_g_per_kWh (the fuel used is computed from the crank energy)")
    if acc["soc_min"] > 0.0 and acc["soc_min"] >= acc["initial_soc"]:
        fail("accumulator.soc_min", f"{acc['soc_min']:g} leaves no usable energy; allowed: soc_min < "
             f"initial_soc ({acc['initial_soc']:g})")

    derived = derived or {}
    s = {**s, **derived}  # what the car uses
    for axle in ("front", "rear"):
        rc = s[f"roll_center_{axle}"]
        if rc > m["cg_height"]:
            if f"roll_center_{axle}" in derived:
                fail(f"suspension.{axle}.hardpoints", f"the hardpoints put the roll centre at {rc:.4g} m, above the "
                     f"centre of gravity (mass.cg_height {m['cg_height']:g} m): the body would roll into the turn; "
                     "allowed: a roll centre ≤ mass.cg_height")
            fail(f"suspension.roll_center_{axle}", f"{rc:g} m is above the centre of gravity (mass.cg_height "
                 f"{m['cg_height']:g} m): the body would roll into the turn; allowed: roll_center_{axle} ≤ "
                 "mass.cg_height")

    for axle in ("front", "rear"):
        k_roll = s[f"roll_stiffness_{axle}"]
        spring, mr = s[f"spring_rate_{axle}"], s[f"motion_ratio_{axle}"]
        if k_roll is not None and spring is not None:
            fail(f"suspension.roll_stiffness_{axle}", f"give either roll_stiffness_{axle} or "
                 f"spring_rate_{axle}/motion_ratio_{axle}, not both")
        if k_roll is None:
            if spring is None or mr is None:
                fail(f"suspension.roll_stiffness_{axle}", f"missing: give roll_stiffness_{axle} (N·m/rad) or "
                     f"spring_rate_{axle} (N/m) with motion_ratio_{axle} (or [suspension.{axle}.hardpoints])")
        elif s[f"arb_rate_{axle}"]:
            fail(f"suspension.arb_rate_{axle}", f"the bar is part of roll_stiffness_{axle}; give "
                 "spring_rate/motion_ratio/arb_rate instead of roll_stiffness to specify it separately")

    rpm, torque = pt["rpm"], pt["torque"]
    if len(rpm) != len(torque):
        fail("powertrain.torque", f"has {len(torque)} values but powertrain.rpm has {len(rpm)}; they must pair up")
    if len(rpm) < 2:
        fail("powertrain.rpm", "needs at least two points")
    for i in range(1, len(rpm)):
        if rpm[i] <= rpm[i - 1]:
            fail(f"powertrain.rpm[{i}]", f"rpm must be strictly increasing ({rpm[i - 1]:g} then {rpm[i]:g})")
    if rpm[0] < 0:
        fail("powertrain.rpm[0]", "must be ≥ 0")
    for i, t in enumerate(torque):
        if t < 0:
            fail(f"powertrain.torque[{i}]", f"{t:g} N·m: torque must be ≥ 0 (braking is [brakes])")
    if max(torque) <= 0:
        fail("powertrain.torque", "all zero: the car cannot move")
    for i, r in enumerate(pt["gear_ratios"]):
        if r <= 0:
            fail(f"powertrain.gear_ratios[{i}]", f"{r:g}: ratios must be > 0")
        if i and r >= pt["gear_ratios"][i - 1]:
            fail(f"powertrain.gear_ratios[{i}]", f"{r:g} after {pt['gear_ratios'][i - 1]:g}: the ratios must "
                 "strictly decrease with the gear number (first gear first, the highest ratio)")
    if pt["differential"] == "limited_slip" and pt["lsd_bias_ratio"] is None:
        fail("powertrain.lsd_bias_ratio", 'required with differential = "limited_slip"')
    # lsd_* with another differential, torque_split_front with one driven axle, ... given explicitly are refused
    # after these checks (lapsim.config.applicability), unless an override changed the choice that makes them unused.
    driven = 4 if pt["drive"] == "all" else 2
    if pt["layout"] == "per_wheel" and pt["motors"] != driven:
        fail("powertrain.motors", f'layout = "per_wheel" with drive = "{pt["drive"]}" needs {driven} motors, '
             f'got {pt["motors"]}')
    if pt["layout"] == "per_axle" and pt["motors"] != driven // 2:
        fail("powertrain.motors", f'layout = "per_axle" with drive = "{pt["drive"]}" needs {driven // 2} '
             f'motor(s), got {pt["motors"]}')
    if pt["layout"] == "central" and pt["motors"] != 1 and pt["kind"] == "combustion":
        fail("powertrain.motors", 'a combustion car with layout = "central" has one engine')
    if pt["torque_vectoring"] and pt["layout"] != "per_wheel":
        fail("powertrain.torque_vectoring", 'needs layout = "per_wheel" (one motor per driven wheel)')

    from lapsim.config import extra_checks

    for check in extra_checks.CHECKS:
        check(p, fail)
