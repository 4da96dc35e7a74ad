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
    _check_bsfc_map(fu, fail)
    if fu["capacity_L"] is not None and fu["bsfc_g_per_kWh"] is None and fu["bsfc_map"] is None:
        fail("fuel.capacity_L", "needs fuel.bsfc_g_per_kWh or fuel.bsfc_map (the fuel used is computed from the "
             "crank energy)")
    if acc["soc_min"] > 0.0 and acc["soc_min"] >= acc["initial_soc"]:
        fail("accumulator.soc_min", f"{acc['soc_min']:g} leaves no usable energy; allowed: soc_min < "
             f"initial_soc ({acc['initial_soc']:g})")

    derived = derived or {}
    s = {**s, **derived}  # what the car uses
    _check_cells(acc, fail)
    _check_motor_map(pt, fail)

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


#: the cell model's keys that need accumulator.cells_series, and the thermal keys that need heat_capacity_J_per_K
_CELL_KEYS = ("cells_parallel", "cell_soc", "cell_ocv_V", "cell_resistance_ohm", "cell_current_max_A",
              "cell_charge_current_max_A", "cell_voltage_min_V", "heat_capacity_J_per_K")
_PACK_THERMAL_KEYS = ("cooling_W_per_K", "temp_ambient_C", "temp_initial_C", "temp_max_C")
_MOTOR_THERMAL_KEYS = ("motor_cooling_W_per_K", "motor_temp_ambient_C", "motor_temp_initial_C", "motor_temp_max_C")


def _increasing(values, key, fail, what="strictly increasing") -> None:
    for i in range(1, len(values)):
        if values[i] <= values[i - 1]:
            fail(f"{key}[{i}]", f"must be {what} ({values[i - 1]:g} then {values[i]:g})")


def _check_cells(acc: dict, fail) -> None:
    """The cell model (accumulator.cells_series ...) complete and consistent; the pack thermal keys with it."""
    if acc["cells_series"] is None:
        for key in _CELL_KEYS:
            if acc[key] is not None:
                fail(f"accumulator.{key}", "needs accumulator.cells_series (the cell model: cells_series, cell_soc, "
                     "cell_ocv_V, cell_resistance_ohm)")
    else:
        for key in ("cell_soc", "cell_ocv_V", "cell_resistance_ohm", "capacity_kWh"):
            if acc[key] is None:
                fail(f"accumulator.{key}", "required with accumulator.cells_series (the cell model: cells_series, "
                     "cell_soc, cell_ocv_V, cell_resistance_ohm and the usable capacity_kWh)")
        soc, ocv = acc["cell_soc"], acc["cell_ocv_V"]
        if len(soc) != len(ocv):
            fail("accumulator.cell_ocv_V", f"has {len(ocv)} values but accumulator.cell_soc has {len(soc)}; they "
                 "must pair up")
        if len(soc) < 2:
            fail("accumulator.cell_soc", "needs at least two points")
        for i, x in enumerate(soc):
            if not 0.0 <= x <= 1.0:
                fail(f"accumulator.cell_soc[{i}]", f"{x:g} is out of range; allowed: 0 ≤ x ≤ 1")
        _increasing(soc, "accumulator.cell_soc", fail)
        for i, v in enumerate(ocv):
            if v <= 0.0:
                fail(f"accumulator.cell_ocv_V[{i}]", f"{v:g} V: the open-circuit voltage must be > 0")
            if i and v < ocv[i - 1]:
                fail(f"accumulator.cell_ocv_V[{i}]", f"{v:g} V after {ocv[i - 1]:g} V: the open-circuit voltage must "
                     "not fall as the state of charge rises")
        vmin = acc["cell_voltage_min_V"]
        if vmin is not None and vmin >= max(ocv):
            fail("accumulator.cell_voltage_min_V", f"{vmin:g} V leaves no power: allowed below the highest "
                 f"cell_ocv_V ({max(ocv):g} V)")
    if acc["heat_capacity_J_per_K"] is None:
        for key in _PACK_THERMAL_KEYS:
            if acc[key] is not None:
                fail(f"accumulator.{key}", "needs accumulator.heat_capacity_J_per_K (the pack thermal model)")


def _map_keys(table: dict, section: str, keys: tuple, label: str, fail) -> bool:
    """Whether the map of ``keys`` (its row axis, its column axis, its values) in ``table`` is given; all three
    or none (else ``fail`` on the first missing one)."""
    given = [k for k in keys if table[k] is not None]
    if given and len(given) < 3:
        missing = next(k for k in keys if table[k] is None)
        fail(f"{section}.{missing}", f"required with {section}.{given[0]} (the {label}: {', '.join(keys[:2])} and "
             f"{keys[2]})")
    return bool(given)


def _map_shape(table: dict, section: str, keys: tuple, fail) -> None:
    """The map's values ``keys[2]``: one row per ``keys[0]``, one column per ``keys[1]``."""
    rows, cols, values = (table[k] for k in keys)
    if len(values) != len(rows) or len(values[0]) != len(cols):
        fail(f"{section}.{keys[2]}", f"is {len(values)} × {len(values[0])}; it must be one row per {keys[0]} "
             f"({len(rows)}) and one column per {keys[1]} ({len(cols)})")


def _check_motor_map(pt: dict, fail) -> None:
    """powertrain.motor_efficiency with its two axes, shaped to them; the motor thermal keys with it."""
    keys = ("motor_efficiency_rpm", "motor_efficiency_torque", "motor_efficiency")
    given = _map_keys(pt, "powertrain", keys, "motor map", fail)
    if given:
        rpm, torque, eta = (pt[k] for k in keys)
        _increasing(rpm, "powertrain.motor_efficiency_rpm", fail)
        _increasing(torque, "powertrain.motor_efficiency_torque", fail)
        if torque[0] < 0.0:
            fail("powertrain.motor_efficiency_torque[0]", f"{torque[0]:g} N·m: the map is over |torque| ≥ 0")
        _map_shape(pt, "powertrain", keys, fail)
        for i, row in enumerate(eta):
            for j, e in enumerate(row):
                if not 0.0 < e <= 1.0:
                    fail(f"powertrain.motor_efficiency[{i}][{j}]", f"{e:g} is out of range; allowed: 0 < x ≤ 1")
    if pt["motor_heat_capacity_J_per_K"] is not None and not given:
        fail("powertrain.motor_heat_capacity_J_per_K", "needs powertrain.motor_efficiency (the motor losses that "
             "heat it)")
    if pt["motor_heat_capacity_J_per_K"] is None:
        for key in _MOTOR_THERMAL_KEYS:
            if pt[key] is not None:
                fail(f"powertrain.{key}", "needs powertrain.motor_heat_capacity_J_per_K (the motor thermal model)")


def _check_bsfc_map(fu: dict, fail) -> None:
    """fuel.bsfc_map with its two axes, shaped to them, its values in range; not with the constant BSFC."""
    keys = ("bsfc_rpm", "bsfc_load", "bsfc_map")
    if not _map_keys(fu, "fuel", keys, "BSFC map", fail):
        return
    if fu["bsfc_g_per_kWh"] is not None:
        fail("fuel.bsfc_g_per_kWh", "give either the constant bsfc_g_per_kWh or the bsfc_map, not both")
    rpm, load, table = fu["bsfc_rpm"], fu["bsfc_load"], fu["bsfc_map"]
    _increasing(rpm, "fuel.bsfc_rpm", fail)
    _increasing(load, "fuel.bsfc_load", fail)
    for i, x in enumerate(load):
        if not 0.0 <= x <= 1.0:
            fail(f"fuel.bsfc_load[{i}]", f"{x:g} is out of range; allowed: 0 ≤ x ≤ 1")
    _map_shape(fu, "fuel", keys, fail)
    for i, row in enumerate(table):
        for j, b in enumerate(row):
            if not 100.0 <= b <= 2000.0:
                fail(f"fuel.bsfc_map[{i}][{j}]", f"{b:g} g/kWh is out of range; allowed: 100 ≤ x ≤ 2000")
