"""Accumulator and drive losses (issue 18 item 4): the cell model's I²R losses and power limit, the motor map, the
lumped thermal models and their derating, the car-file keys; every model off unless its keys are given."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.config.loader import load_car
from lapsim.constants import J_PER_KWH
from lapsim.errors import InputError
from lapsim.events import run_event
from lapsim.events.drive_limits import P_RTOL, T_TOL
from lapsim.events.energy_model import EnergyModel
from lapsim.vehicle.accumulator import Pack, open_circuit_voltage, power_max

#: the commented example of docs/physics-energy.md: 140 s 4 p cylindrical NMC cells on fst05e
CELLS = ["accumulator.capacity_kWh=8.4", "accumulator.cells_series=140", "accumulator.cells_parallel=4",
         "accumulator.cell_soc=[0.0, 0.1, 0.2, 0.5, 0.8, 0.9, 1.0]",
         "accumulator.cell_ocv_V=[3.0, 3.45, 3.55, 3.7, 3.95, 4.05, 4.2]",
         "accumulator.cell_resistance_ohm=0.012"]
MAP = ["powertrain.motor_efficiency_rpm=[0.0, 5000.0, 15000.0, 25000.0, 40000.0]",
       "powertrain.motor_efficiency_torque=[0.0, 6.0, 12.0, 24.0]",
       "powertrain.motor_efficiency=[[0.70, 0.80, 0.82, 0.80], [0.80, 0.90, 0.91, 0.89], [0.85, 0.94, 0.95, 0.93], "
       "[0.84, 0.94, 0.95, 0.93], [0.80, 0.91, 0.92, 0.90]]"]
GRID = {"ggv": {"n_speeds": 24, "n_levels": 15}}


def _flat_pack_model(ocv_cell=3.7, r_cell=0.01, ns=100, npar=2, extra=()):
    """An energy model of fst05e with a flat-OCV pack (the closed forms)."""
    car = load_car("fst05e", ["accumulator.capacity_kWh=10.0", f"accumulator.cells_series={ns}",
                              f"accumulator.cells_parallel={npar}", "accumulator.cell_soc=[0.0, 1.0]",
                              f"accumulator.cell_ocv_V=[{ocv_cell!r}, {ocv_cell!r}]",
                              f"accumulator.cell_resistance_ohm={r_cell!r}", *extra])
    return EnergyModel(car)


def _constant_power_lap(power_W, n=201, duration_s=100.0):
    """The channels of a lap drawing ``power_W`` at the terminals for ``duration_s`` (n nodes)."""
    dt = np.full(n - 1, duration_s / (n - 1))
    return {"power_W": np.full(n, float(power_W)), "e_int": power_W * dt, "dt_int": dt,
            "q_motor_int": np.zeros(n - 1), "eta_motor": np.ones(n)}


# ---------------------------------------------------------------------------------------------------------------
# closed forms
# ---------------------------------------------------------------------------------------------------------------
def test_i2r_closed_form_on_a_constant_power_straight():
    em = _flat_pack_model()
    v, r = 100 * 3.7, 100 * 0.01 / 2
    p = 40e3
    ch, state = em.lap_losses(_constant_power_lap(p), em.initial_state())
    i = (v - math.sqrt(v * v - 4 * r * p)) / (2 * r)      # P = (V − I R) I, the smaller root
    assert np.allclose(ch["pack_current_A"], i, rtol=1e-12)
    assert np.allclose(ch["pack_voltage_V"], v - i * r, rtol=1e-12)
    assert ch["e_pack_loss_J"] == pytest.approx(i * i * r * 100.0, rel=1e-12)
    assert state.energy_J == pytest.approx(p * 100.0 + i * i * r * 100.0, rel=1e-12)
    assert np.allclose(ch["power_W"], v * i, rtol=1e-12)        # the cells' power OCV·I = P + I²R


def test_the_power_above_ocv2_over_4r_has_no_current():
    em = _flat_pack_model()
    v, r = 100 * 3.7, 100 * 0.01 / 2
    ch, _ = em.lap_losses(_constant_power_lap(1.01 * v * v / (4 * r)), em.initial_state())
    assert ch["undeliverable"] is True
    ch, _ = em.lap_losses(_constant_power_lap(0.99 * v * v / (4 * r)), em.initial_state())
    assert ch["undeliverable"] is False


def test_ocv_table_endpoints_and_series_parallel():
    car = load_car("fst05e", CELLS)
    pack = EnergyModel(car).pack
    assert pack.resistance == pytest.approx(140 * 0.012 / 4)
    assert open_circuit_voltage(pack, 1.0) == pytest.approx(140 * 4.2)
    assert open_circuit_voltage(pack, 0.0) == pytest.approx(140 * 3.0)
    assert open_circuit_voltage(pack, 1.5) == pytest.approx(140 * 4.2)      # held beyond the ends
    assert open_circuit_voltage(pack, -0.2) == pytest.approx(140 * 3.0)
    assert open_circuit_voltage(pack, 0.35) == pytest.approx(140 * (3.55 + 0.5 * (3.7 - 3.55)))


def test_power_max_closed_forms():
    pack = Pack(np.array([0.0, 1.0]), np.array([400.0, 400.0]), 0.5, math.inf, 0.0, 1e7)
    assert power_max(pack, 0.5) == pytest.approx(400.0 ** 2 / (4 * 0.5))     # at I = OCV/(2R)
    limited = Pack(pack.soc, pack.ocv, 0.5, 100.0, 0.0, 1e7)
    assert power_max(limited, 0.5) == pytest.approx((400.0 - 100.0 * 0.5) * 100.0)
    v_min = Pack(pack.soc, pack.ocv, 0.5, math.inf, 350.0, 1e7)
    assert power_max(v_min, 0.5) == pytest.approx(350.0 * (400.0 - 350.0) / 0.5)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(2.5, 4.4), min_size=2, max_size=8), st.floats(1e-3, 2.0), st.floats(1.0, 1e3),
       st.floats(0.0, 2.5))
def test_power_limit_falls_with_soc(volts, r, i_max, v_min):
    ocv = np.sort(np.asarray(volts))
    pack = Pack(np.linspace(0.0, 1.0, ocv.size), 100 * ocv, r, i_max, 100 * v_min, 1e7)
    soc = np.linspace(-0.1, 1.1, 97)
    p = power_max(pack, soc)
    assert np.all(p >= 0.0)
    assert np.all(np.diff(p) >= -1e-9 * np.max(p))          # lower state of charge, no more power


def test_thermal_steady_state_and_time_constant():
    c, g, t_amb = 20000.0, 40.0, 25.0
    em = _flat_pack_model(extra=[f"accumulator.heat_capacity_J_per_K={c!r}", f"accumulator.cooling_W_per_K={g!r}",
                                 f"accumulator.temp_ambient_C={t_amb!r}"])
    tau = c / g
    ch, state = em.lap_losses(_constant_power_lap(30e3, n=2001, duration_s=8 * tau), em.initial_state())
    q = ch["e_pack_loss_J"] / (8 * tau)                      # constant loss power
    t = np.concatenate(([0.0], np.cumsum(ch["dt_int"])))
    exact = t_amb + q / g * (1.0 - np.exp(-t / tau))         # m c dT/dt = q − hA (T − T_amb), T(0) = T_amb
    assert np.allclose(ch["pack_temp_C"], exact, rtol=0, atol=1e-9)
    k = int(np.argmin(np.abs(t - tau)))
    assert (ch["pack_temp_C"][k] - t_amb) / (q / g) == pytest.approx(1.0 - math.exp(-t[k] / tau), rel=1e-12)
    assert state.temp_pack_C == pytest.approx(t_amb + q / g, rel=1e-3)   # 8 τ: within e⁻⁸ of the steady state


# ---------------------------------------------------------------------------------------------------------------
# the models in the events
# ---------------------------------------------------------------------------------------------------------------
def test_keys_off_the_bundled_cars_have_no_loss_model():
    for name in ("fst05e", "fsae-combustion", "losi-5t"):
        em = EnergyModel(load_car(name))
        assert em.losses is False and em.pack is None and em.motor_map is None
    r = run_event("lap", load_car("fst05e"), "endurance", {"standing_start": False, **GRID})
    assert not {"pack_loss_kWh", "power_limited_by", "pack_temp_max_C"} & set(r.summary)
    assert "pack_current_A" not in r.trace.columns


def test_pack_energy_is_wheel_energy_over_efficiencies_plus_losses():
    """E_cells = Σ F⁺ ds / η − η_r Σ F_regen ds (the wheel side through the drivetrain, today's accounting)
    + the motor losses (the map) + the cells' I²R: the same profile with and without the loss models."""
    drive = ["powertrain.efficiency=0.95", "powertrain.regen=true", "powertrain.regen_efficiency=0.9"]
    plain = run_event("lap", load_car("fst05e", ["accumulator.capacity_kWh=8.4", *drive]), "endurance",
                      {"standing_start": False, **GRID})
    r = run_event("lap", load_car("fst05e", [*CELLS, *MAP, *drive]), "endurance", {"standing_start": False, **GRID})
    s = r.summary
    assert s["power_limited_by"] == "none"
    assert np.array_equal(r.trace["v_mps"].to_numpy(), plain.trace["v_mps"].to_numpy())   # no limit bound
    assert s["energy_kWh"] == pytest.approx(plain.summary["energy_kWh"] + s["motor_loss_kWh"] + s["pack_loss_kWh"],
                                            rel=1e-12)
    assert s["motor_loss_kWh"] > 0.0 and s["pack_loss_kWh"] > 0.0
    assert s["energy_regen_kWh"] < plain.summary["energy_regen_kWh"]                        # η_m < 1 on the way back
    # the trace's energy is the integral of the cells' power (trapezoid, to the mesh's accuracy)
    t, p = r.trace["t_s"].to_numpy(), r.trace["power_W"].to_numpy()
    assert np.trapezoid(p, t) / J_PER_KWH == pytest.approx(s["energy_kWh"], rel=2e-2)


def test_motor_map_is_bilinear_and_held_at_its_edges():
    from lapsim.vehicle.accumulator import MotorMap

    m = MotorMap(np.array([0.0, 1000.0]), np.array([0.0, 10.0]), np.array([[0.5, 0.7], [0.8, 0.9]]))
    assert m.efficiency(0.0, 0.0) == pytest.approx(0.5)
    assert m.efficiency(1000.0, -10.0) == pytest.approx(0.9)                 # |torque|
    assert m.efficiency(500.0, 5.0) == pytest.approx(0.25 * (0.5 + 0.7 + 0.8 + 0.9))
    assert m.efficiency(5000.0, 50.0) == pytest.approx(0.9)                  # held beyond the table


def test_the_charge_current_limit_turns_regeneration_to_the_brakes():
    regen = [*CELLS, "powertrain.regen=true", "powertrain.regen_efficiency=0.9"]
    free = run_event("lap", load_car("fst05e", regen), "endurance", {"standing_start": False, **GRID})
    capped = run_event("lap", load_car("fst05e", [*regen, "accumulator.cell_charge_current_max_A=5.0"]), "endurance",
                       {"standing_start": False, **GRID})
    a, b = free.summary, capped.summary
    assert np.array_equal(free.trace["v_mps"].to_numpy(), capped.trace["v_mps"].to_numpy())   # the same braking
    assert float(free.trace["pack_current_A"].min()) < -4 * 5.0                             # it would charge harder
    assert float(capped.trace["pack_current_A"].min()) >= -4 * 5.0 * (1 + 1e-12)
    assert b["energy_regen_kWh"] < a["energy_regen_kWh"]
    # the drive's energy is the same; only the regeneration taken back and the I²R differ
    drive = a["energy_kWh"] + a["energy_regen_kWh"] - a["pack_loss_kWh"]
    assert b["energy_kWh"] == pytest.approx(drive - b["energy_regen_kWh"] + b["pack_loss_kWh"], rel=1e-9)


def test_the_pack_power_limit_slows_the_profile_and_holds():
    free = run_event("lap", load_car("fst05e"), "endurance", {"standing_start": False, **GRID})
    car = load_car("fst05e", [*CELLS, "accumulator.cell_current_max_A=20.0", "accumulator.initial_soc=0.5"])
    r = run_event("lap", car, "endurance", {"standing_start": False, **GRID})
    s = r.summary
    assert s["power_limited_by"] == "pack"
    assert s["time_s"] > free.summary["time_s"]
    assert s["pack_current_max_A"] <= 4 * 20.0 * (1.0 + 2 * P_RTOL)
    # the profile's power is within the pack's limit at every node, at its state of charge
    pack = EnergyModel(car).pack
    avail = power_max(pack, r.trace["soc"].to_numpy())
    drawn = r.trace["pack_voltage_V"].to_numpy() * r.trace["pack_current_A"].to_numpy()
    assert np.all(drawn <= avail * (1.0 + P_RTOL))
    assert np.max(drawn / avail) > 0.99                        # and it binds


def test_with_the_motor_map_the_power_limit_is_on_the_power_drawn():
    car = load_car("fst05e", [*MAP, "powertrain.power_limit=40000.0", "accumulator.capacity_kWh=8.0"])
    r = run_event("lap", car, "endurance", {"standing_start": False, **GRID})
    s = r.summary
    assert s["power_limited_by"] == "power_limit"
    assert s["power_limit_W"] < 40000.0                      # the envelope's limit, at the shaft
    drawn = r.trace["power_W"].to_numpy()                    # at the terminals (no cell model)
    assert np.max(drawn) <= 40000.0 * (1.0 + P_RTOL)
    assert np.max(drawn) >= 40000.0 / (1.0 + P_RTOL)


def test_derating_keeps_the_pack_at_its_temperature_limit():
    hot = [*CELLS, "accumulator.heat_capacity_J_per_K=1500.0", "accumulator.cooling_W_per_K=5.0",
           "accumulator.temp_initial_C=45.0"]
    r = run_event("lap", load_car("fst05e", hot), "endurance", {"standing_start": False, **GRID})
    s = r.summary
    assert s["power_limited_by"] == "pack_temp"
    assert 60.0 - T_TOL - 1e-9 <= s["pack_temp_max_C"] <= 60.0
    assert float(r.trace["pack_temp_C"].max()) <= 60.0
    cool = run_event("lap", load_car("fst05e", CELLS), "endurance", {"standing_start": False, **GRID})
    assert s["time_s"] > cool.summary["time_s"]


def test_derating_keeps_the_motor_at_its_temperature_limit():
    hot = [*MAP, "powertrain.motor_heat_capacity_J_per_K=800.0", "powertrain.motor_cooling_W_per_K=10.0",
           "powertrain.motor_temp_max_C=90.0"]
    free = run_event("lap", load_car("fst05e", [*MAP, "powertrain.motor_heat_capacity_J_per_K=800.0",
                                                "powertrain.motor_cooling_W_per_K=10.0"]), "endurance",
                     {"standing_start": False, **GRID})
    assert free.summary["motor_temp_max_C"] > 90.0 and free.summary["power_limited_by"] == "none"
    r = run_event("lap", load_car("fst05e", hot), "endurance", {"standing_start": False, **GRID})
    s = r.summary
    assert s["power_limited_by"] == "motor_temp"
    assert 90.0 - T_TOL - 1e-9 <= s["motor_temp_max_C"] <= 90.0
    assert s["time_s"] > free.summary["time_s"]
    assert "pack_temp_max_C" not in s and "pack_loss_kWh" not in s      # no cell model: the map alone


def test_endurance_budget_counts_the_cells_energy():
    free = run_event("endurance", load_car("fst05e", CELLS[1:] + ["accumulator.capacity_kWh=20.0"]), None, GRID)
    need = free.summary["energy_kWh"]
    terminal = run_event("endurance", load_car("fst05e", ["accumulator.capacity_kWh=20.0"]), None, GRID)
    assert need > terminal.summary["energy_kWh"]                # the I²R losses
    assert free.summary["pack_loss_kWh"] == pytest.approx(need - terminal.summary["energy_kWh"], rel=1e-9)
    soc = free.trace["soc"].to_numpy()
    assert np.all(np.diff(soc) <= 1e-15)                        # falling along the run (no regeneration)
    cap = 0.9 * need
    r = run_event("endurance", load_car("fst05e", CELLS[1:] + [f"accumulator.capacity_kWh={cap!r}"]), None, GRID)
    assert r.summary["energy_limited"] is True
    assert r.summary["energy_kWh"] <= cap * (1 + 1e-9)
    assert r.summary["energy_kWh"] >= cap * (1 - 1e-3)


# ---------------------------------------------------------------------------------------------------------------
# car-file keys
# ---------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("overrides, key, text", [
    (CELLS[:2], "accumulator.cell_soc", "required with accumulator.cells_series"),
    ([*CELLS[:4], "accumulator.cell_ocv_V=[3.0, 4.2]", CELLS[5]], "accumulator.cell_ocv_V", "must pair up"),
    ([*CELLS[:3], "accumulator.cell_soc=[0.0, 0.6, 0.5, 0.7, 0.8, 0.9, 1.0]", *CELLS[4:]], "accumulator.cell_soc[2]",
     "strictly increasing"),
    (["accumulator.cell_resistance_ohm=0.01"], "accumulator.cell_resistance_ohm", "needs accumulator.cells_series"),
    ([*CELLS, "accumulator.cooling_W_per_K=3.0"], "accumulator.cooling_W_per_K", "needs accumulator.heat_capacity"),
    (MAP[:2], "powertrain.motor_efficiency", "required with powertrain.motor_efficiency_rpm"),
    ([*MAP[:2], "powertrain.motor_efficiency=[[0.9, 0.9], [0.9, 0.9]]"], "powertrain.motor_efficiency",
     "one row per motor_efficiency_rpm"),
    ([*MAP[:2], "powertrain.motor_efficiency=[[0.9], [0.9, 0.9]]"], "powertrain.motor_efficiency",
     "rows of different lengths"),
    (["powertrain.motor_heat_capacity_J_per_K=3000.0"], "powertrain.motor_heat_capacity_J_per_K",
     "needs powertrain.motor_efficiency"),
])
def test_bad_loss_keys_are_one_line_errors(overrides, key, text):
    with pytest.raises(InputError) as err:
        load_car("fst05e", overrides)
    msg = str(err.value)
    assert "\n" not in msg and key in msg and text in msg, msg


def test_a_misspelt_loss_key_gets_did_you_mean():
    with pytest.raises(InputError, match='did you mean "cell_resistance_ohm"'):
        load_car("fst05e", [*CELLS[:5], "accumulator.cell_resistance=0.01"])


# ---------------------------------------------------------------------------------------------------------------
# the BSFC map (item 5)
# ---------------------------------------------------------------------------------------------------------------
BSFC = ["fuel.bsfc_rpm=[3000.0, 8000.0, 13000.0]", "fuel.bsfc_load=[0.1, 0.5, 1.0]",
        "fuel.bsfc_map=[[520.0, 330.0, 300.0], [480.0, 290.0, 270.0], [560.0, 340.0, 310.0]]"]


def test_a_constant_bsfc_map_is_the_constant_bsfc():
    const = run_event("lap", load_car("fsae-combustion", ["fuel.bsfc_g_per_kWh=300.0"]), "endurance",
                      {"standing_start": False})
    flat = ["fuel.bsfc_rpm=[3000.0, 13000.0]", "fuel.bsfc_load=[0.0, 1.0]", "fuel.bsfc_map=[[300.0, 300.0], "
            "[300.0, 300.0]]"]
    mapped = run_event("lap", load_car("fsae-combustion", flat), "endurance", {"standing_start": False})
    assert mapped.summary["fuel_kg"] == pytest.approx(const.summary["fuel_kg"], rel=1e-12)
    assert mapped.summary["energy_kWh"] == const.summary["energy_kWh"]


def test_bsfc_map_fuel_is_the_integral_of_power_times_bsfc():
    """fuel = ∫ BSFC(rpm, load) P dt, load = P / (ω T_full(rpm) · engines): the trace's nodes, trapezoid (the
    model's per-interval sum agrees to the mesh's accuracy)."""
    from lapsim.numerics import bilinear

    car = load_car("fsae-combustion", BSFC)
    r = run_event("lap", car, "endurance", {"standing_start": False})
    pt = EnergyModel(car).pt
    tr = r.trace
    p, rpm, t = tr["power_W"].to_numpy(), tr["rpm"].to_numpy(), tr["t_s"].to_numpy()
    omega = rpm * 2 * math.pi / 60
    load = p / (omega * pt.motors * pt.motor_torque(rpm))
    bsfc = bilinear(np.array([3000.0, 8000.0, 13000.0]), np.array([0.1, 0.5, 1.0]),
                    np.array([[520.0, 330.0, 300.0], [480.0, 290.0, 270.0], [560.0, 340.0, 310.0]]), rpm, load)
    fuel = np.trapezoid(bsfc / 1000.0 / J_PER_KWH * p, t)
    assert r.summary["fuel_kg"] == pytest.approx(fuel, rel=2e-2)
    # between the map's extremes times the crank energy
    e = r.summary["energy_kWh"]
    assert 270.0 / 1000.0 * e < r.summary["fuel_kg"] < 560.0 / 1000.0 * e
    endu = run_event("endurance", car, None)
    assert endu.summary["fuel_kg"] > 20 * r.summary["fuel_kg"]
    assert endu.summary["fuel_L"] == pytest.approx(endu.summary["fuel_kg"] / 0.745)


def test_fuel_limited_endurance_on_the_bsfc_map():
    """The fuel budget counts the map's fuel: ample fuel = the unconstrained run exactly; too little is met in
    litres (0.1 %), slower, and more fuel is never slower."""
    free = run_event("endurance", load_car("fsae-combustion", BSFC), None, GRID)
    need = free.summary["fuel_L"]
    ample = run_event("endurance", load_car("fsae-combustion", [*BSFC, f"fuel.capacity_L={1.001 * need!r}"]), None,
                      GRID)
    assert ample.summary["energy_limited"] is False
    for key, value in free.summary.items():
        assert ample.summary[key] == value, key
    times = []
    for share in (0.8, 0.85):
        cap = share * need
        r = run_event("endurance", load_car("fsae-combustion", [*BSFC, f"fuel.capacity_L={cap!r}"]), None, GRID)
        s = r.summary
        assert s["energy_limited"] is True
        assert cap * (1 - 1e-3) <= s["fuel_L"] <= cap * (1 + 1e-9)
        assert any("fuel-limited" in n and "L usable" in n for n in r.notes)
        times.append(s["time_total_s"])
    assert times[0] >= times[1] > free.summary["time_total_s"]


def test_too_little_fuel_on_the_map_says_so_in_litres():
    from lapsim.errors import SolverError

    with pytest.raises(SolverError, match=r"cannot finish on [0-9.]+ L of fuel"):
        run_event("endurance", load_car("fsae-combustion", [*BSFC, "fuel.capacity_L=0.05"]), None, GRID)


@pytest.mark.parametrize("overrides, key, text", [
    (BSFC[:2], "fuel.bsfc_map", "required with fuel.bsfc_rpm"),
    ([*BSFC, "fuel.bsfc_g_per_kWh=300.0"], "fuel.bsfc_g_per_kWh", "not both"),
    ([BSFC[0], "fuel.bsfc_load=[0.1, 0.5, 1.2]", BSFC[2]], "fuel.bsfc_load[2]", "out of range"),
    ([*BSFC[:2], "fuel.bsfc_map=[[300.0, 300.0, 300.0]]"], "fuel.bsfc_map", "one row per bsfc_rpm"),
])
def test_bad_bsfc_map_keys_are_one_line_errors(overrides, key, text):
    with pytest.raises(InputError) as err:
        load_car("fsae-combustion", overrides)
    msg = str(err.value)
    assert "\n" not in msg and key in msg and text in msg, msg


# ---------------------------------------------------------------------------------------------------------------
# the kernel
# ---------------------------------------------------------------------------------------------------------------
def _kernel_case():
    """pack_run on a lap of varying power (both signs), a 4-point OCV table and both thermal bodies: the outputs."""
    from lapsim.events import lap_jit

    n = 500
    t = np.linspace(0.0, 60.0, n)
    p = 40e3 * np.sin(t / 3.0) + 15e3
    dt = np.diff(t)
    e_el = 0.5 * (p[1:] + p[:-1]) * dt
    q_mot = 0.08 * np.abs(e_el)
    out = [np.empty(n) for _ in range(6)] + [np.empty(n - 1) for _ in range(3)]
    bad = lap_jit.pack_run(e_el, dt, p, q_mot, np.array([0.0, 0.2, 0.8, 1.0]), np.array([420.0, 490.0, 550.0, 588.0]),
                           0.5, 2e6, 0.9, 1e4, 40.0, 30000.0, 20.0, 25.0, 30.0, 2500.0, 30.0, 40.0, 45.0, *out)
    return bad, out


def test_lapsim_jit_0_runs_the_pack_kernel_to_the_same_bits():
    import hashlib
    import os
    import subprocess
    import sys

    here = os.path.dirname(os.path.abspath(__file__))
    code = ("import sys, hashlib; sys.path[:0] = [%r, %r]; from test_drive_losses import _kernel_case;"
            "bad, out = _kernel_case();"
            "print(sys.modules['lapsim.events.lap_jit'].__file__.endswith('lap_jit.py'));"
            "print(bad); [print(hashlib.sha256(a.tobytes()).hexdigest()) for a in out]"
            % (here, os.path.dirname(here)))
    res = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, LAPSIM_JIT="0"), capture_output=True,
                         text=True, check=True)
    lines = res.stdout.split()
    assert lines[0] == "True"
    bad, out = _kernel_case()
    assert lines[1] == str(bad) == "-1"
    assert lines[2:] == [hashlib.sha256(a.tobytes()).hexdigest() for a in out]


@settings(max_examples=80, deadline=None)
@given(st.floats(300.0, 700.0), st.floats(1e-3, 1.0), st.floats(-1.0, 0.99), st.floats(0.1, 10.0))
def test_the_kernel_current_is_the_root_of_p_equals_v_minus_ir_times_i(v, r, share, dt):
    """For any power up to the matched-load maximum (and any charging power): (OCV − I R) I = P to 1e-9, and the
    energy drawn is OCV · I · Δt."""
    from lapsim.events import lap_jit

    p = share * v * v / (4 * r)
    out = [np.empty(2) for _ in range(6)] + [np.empty(1) for _ in range(3)]
    bad = lap_jit.pack_run(np.array([p * dt]), np.array([dt]), np.array([p, p]), np.zeros(1), np.array([0.0, 1.0]),
                           np.array([v, v]), r, 1e12, 1.0, 0.0, math.inf, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                           *out)
    energy, current, volt = out[0], out[1], out[2]
    assert bad == -1
    assert (v - current[0] * r) * current[0] == pytest.approx(p, rel=1e-9, abs=1e-6)
    assert volt[0] == pytest.approx(v - current[0] * r, rel=1e-12)
    assert energy[1] == pytest.approx(v * current[0] * dt, rel=1e-9, abs=1e-6)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(2.0, 4.5), min_size=2, max_size=6, unique=True), st.data())
def test_any_monotone_ocv_table_loads_and_a_falling_one_is_refused_at_its_index(volts, data):
    from lapsim.bundled import resolve
    from lapsim.config.loader import car_from_dict
    from lapsim.config.toml import read_toml

    ocv = sorted(volts)
    soc = np.linspace(0.0, 1.0, len(ocv)).tolist()
    path = resolve("fst05e", "cars")
    raw = read_toml(path)
    raw["accumulator"] = {"capacity_kWh": 8.0, "cells_series": 100, "cell_soc": soc, "cell_ocv_V": ocv,
                          "cell_resistance_ohm": 0.01}
    car = car_from_dict(raw, source=path)
    assert open_circuit_voltage(EnergyModel(car).pack, 1.0) == pytest.approx(100 * ocv[-1])
    i = data.draw(st.integers(1, len(ocv) - 1))
    bad = ocv[:i - 1] + [ocv[i], ocv[i - 1]] + ocv[i + 1:]       # swap a neighbouring pair: falls at index i
    raw["accumulator"] = dict(raw["accumulator"], cell_ocv_V=bad)
    with pytest.raises(InputError, match=rf"accumulator\.cell_ocv_V\[{i}\]"):
        car_from_dict(raw, source=path)


def test_optimal_marginal_time_per_kwh_of_the_cells():
    """With the cell model dT/dE is per kWh drawn from the cells: the secants to two neighbouring budgets bracket it
    (T(E) convex; to 1 %, the central difference's step), and more capacity is never slower."""
    def run(cap):
        return run_event("endurance", load_car("fst05e", [f"accumulator.capacity_kWh={cap!r}", *CELLS[1:]]), None,
                         GRID).summary
    lo, mid, hi = run(7.6), run(7.8), run(8.0)
    assert lo["time_total_s"] >= mid["time_total_s"] >= hi["time_total_s"]
    left = (mid["time_total_s"] - lo["time_total_s"]) / (mid["energy_kWh"] - lo["energy_kWh"])
    right = (hi["time_total_s"] - mid["time_total_s"]) / (hi["energy_kWh"] - mid["energy_kWh"])
    d = mid["dtime_denergy_s_per_kWh"]
    assert left * 1.01 <= d <= right * 0.99, (left, d, right)      # within 1 % of the bracket
    assert -mid["lambda_s_per_J"] * J_PER_KWH < left                 # −λ alone leaves out the cells' I²R
