"""Endurance on a limited energy (issue 18): the strategies, the budget, the coast physics, fuel, the contracts."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.constants import J_PER_KWH
from lapsim.errors import InputError, SolverError
from lapsim.events import run_event
from lapsim.events.energy_model import EnergyModel
from lapsim.track import load_track

ROOT = Path(__file__).resolve().parents[2]
STRATEGIES = ("optimal", "power-cap", "lift-and-coast")


@pytest.fixture(scope="module")
def track():
    return load_track("endurance")


@pytest.fixture(scope="module")
def free(track):
    """The unconstrained endurance of fst05e (no capacity)."""
    return run_event("endurance", load_car("fst05e"), track)


def _run(track, capacity, strategy=None, extra=()):
    car = load_car("fst05e", [f"accumulator.capacity_kWh={capacity!r}", *extra])
    return run_event("endurance", car, track, {"energy_strategy": strategy} if strategy else {})


@pytest.fixture(scope="module")
def at75(track, free):
    """Each strategy on 75 % of the unconstrained energy."""
    cap = 0.75 * free.summary["energy_kWh"]
    return cap, {name: _run(track, cap, name) for name in STRATEGIES}


def test_ample_capacity_is_the_unconstrained_run_exactly(track, free):
    r = _run(track, 1.0001 * free.summary["energy_kWh"])
    s = r.summary
    assert s["energy_limited"] is False and s["energy_strategy"] == "optimal"
    assert s["dtime_denergy_s_per_kWh"] == 0.0
    for key, value in free.summary.items():
        assert s[key] == value, key
    assert np.array_equal(r.trace["v_mps"].to_numpy(), free.trace["v_mps"].to_numpy())
    assert s["soc_end"] >= 0.0


def test_each_strategy_uses_the_budget(at75):
    cap, runs = at75
    for name, r in runs.items():
        s = r.summary
        assert s["energy_limited"] is True and s["energy_strategy"] == name
        assert cap * (1 - 1e-3) <= s["energy_kWh"] <= cap * (1 + 1e-9), name
        assert s["soc_end"] >= 0.0 and abs(s["soc_end"]) < 1e-3
        # the trace's cumulative energy is the summary's (the channels count every strategy's profile)
        assert r.trace["energy_kWh"].iloc[-1] == pytest.approx(s["energy_kWh"], rel=1e-12)
        assert s["dtime_denergy_s_per_kWh"] < 0.0
        assert any("energy-limited" in n for n in r.notes)


def test_optimal_is_at_least_as_fast_as_the_others(at75, free):
    _cap, runs = at75
    t = {name: r.summary["time_s"] for name, r in runs.items()}
    assert t["optimal"] <= t["power-cap"] and t["optimal"] <= t["lift-and-coast"]
    assert t["optimal"] > free.summary["time_s"]
    # power-cap: the capped car's own peak power never exceeds its cap (an envelope with that power limit)
    r = runs["power-cap"]
    assert r.trace["power_W"].max() <= r.summary["power_cap_W"] * (1 + 1e-6)


def test_time_does_not_increase_with_capacity(track, free, at75):
    e0 = free.summary["energy_kWh"]
    s60, s90 = (_run(track, f * e0).summary for f in (0.6, 0.9))
    s75 = at75[1]["optimal"].summary
    times = [s["time_s"] for s in (s60, s75, s90, free.summary)]
    assert all(a >= b for a, b in zip(times, times[1:])), times
    # dT/dE (the time of all laps) is the slope of T(E), which is convex: a finite difference lies between its
    # ends' values
    for lo, hi in ((s60, s75), (s75, s90)):
        slope = (hi["time_total_s"] - lo["time_total_s"]) / (hi["energy_kWh"] - lo["energy_kWh"])
        assert lo["dtime_denergy_s_per_kWh"] < slope < hi["dtime_denergy_s_per_kWh"] < 0.0


def test_coast_follows_the_drag_closed_form(track):
    """Coasting without rolling resistance on the flat: m_eff dv/dt = -k v^2, so v(s) = v_lift exp(-k (s -
    s_lift) / m_eff) with k = rho CdA / 2 and m_eff = m + wheels + reflected motor inertia (Newton; the channels
    then draw no energy there)."""
    extra = ("tires.rolling_resistance=0.0",)
    free = run_event("endurance", load_car("fst05e", list(extra)), track)
    r = _run(track, 0.85 * free.summary["energy_kWh"], "lift-and-coast", extra)
    car = load_car("fst05e", list(extra))
    em = EnergyModel.of(car)
    k = 0.5 * car.aero.air_density * car.aero.cd_a
    m_eff = em.m + em.m_w + float(np.asarray(em.pt.motor_equivalent_mass(0)))
    lap = r.trace[r.trace["lap"] == 5]
    coast = (lap["limit"] == "coast").to_numpy()
    assert coast.sum() > 20
    starts = np.flatnonzero(coast & ~np.roll(coast, 1))
    s, v = lap["s_m"].to_numpy(), lap["v_mps"].to_numpy()
    checked = 0
    for i in starts:
        j = i
        while j + 1 < coast.size and coast[j + 1]:
            j += 1
        if j - i < 10:
            continue
        pred = v[i] * np.exp(-k * (s[i:j + 1] - s[i]) / m_eff)
        assert np.max(np.abs(v[i:j + 1] / pred - 1.0)) < 1e-3
        assert np.all(lap["power_W"].to_numpy()[i + 1:j] == 0.0)
        checked += 1
    assert checked >= 3


def test_optimal_cruise_speed_closed_form():
    """v*(λ) minimises the time-plus-priced-energy per metre of a cruise, 1/v + λ (k v^2)/η: d/dv = 0 gives
    v* = (η / (2 λ k))^(1/3)."""
    from lapsim.events.energy import cruise_speed

    em = EnergyModel.of(load_car("fst05e", ["tires.rolling_resistance=0.0"]))
    k = float(em.k_drag + em.r_v2)
    for lam in (1e-6, 1e-5, 1e-4):
        v = cruise_speed(em, lam)
        cost = lambda x: 1.0 / x + lam * k * x * x / float(em.eta)  # noqa: E731
        assert cost(v) <= min(cost(v * 0.99), cost(v * 1.01))
        assert v == pytest.approx((float(em.eta) / (2 * lam * k)) ** (1 / 3), rel=1e-12)


def test_too_little_energy_is_a_solver_error(track):
    with pytest.raises(SolverError, match="cannot finish"):
        _run(track, 0.05, "lift-and-coast")


def test_cli_exit_1_with_the_reason_and_bad_strategies_exit_2(tmp_path):
    cmd = [sys.executable, "-m", "lapsim.cli.main", "run", "endurance", "fst05e", "--no-write", "--mesh", "2",
           "--set", "accumulator.capacity_kWh=0.05"]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 1 and "cannot finish" in proc.stderr and "Traceback" not in proc.stderr
    bad = tmp_path / "t.toml"
    text = (ROOT / "tracks" / "endurance.toml").read_text(encoding="utf-8")
    bad.write_text("energy_strategy = \"lift-coast\"\n" + text, encoding="utf-8")
    with pytest.raises(InputError, match="energy_strategy.*lift-and-coast") as err:
        load_track(str(bad))
    assert err.value.exit_code == 2
    with pytest.raises(InputError, match="allowed"):
        run_event("endurance", load_car("fst05e"), "endurance", {"energy_strategy": "coast"})


def test_strategy_defaults_car_then_track(track):
    from lapsim.events.energy import strategy_of

    car = load_car("fst05e")
    assert strategy_of(car, track, {}) == "optimal"
    t2 = type(track)(**{**track.__dict__, "extras": dict(track.extras, energy_strategy="power-cap")})
    assert strategy_of(car, t2, {}) == "power-cap"
    car2 = load_car("fst05e", ["powertrain.energy_strategy=lift-and-coast"])
    assert strategy_of(car2, t2, {}) == "lift-and-coast"
    assert strategy_of(car2, t2, {"energy_strategy": "optimal"}) == "optimal"


def test_energy_keys_apply_only_where_used():
    with pytest.raises(InputError, match="fuel.bsfc_g_per_kWh.*combustion|combustion.*fuel"):
        load_car("fst05e", ["fuel.bsfc_g_per_kWh=250"])
    with pytest.raises(InputError, match="regen"):
        load_car("fst05e", ["powertrain.regen_efficiency=0.7"])
    with pytest.raises(InputError, match="bsfc"):
        load_car("fsae-combustion", ["fuel.capacity_L=4"])
    with pytest.raises(InputError, match="soc_min"):
        load_car("fst05e", ["accumulator.soc_min=1.0"])


def test_constant_bsfc_fuel_is_the_integral_of_power(track):
    """fuel = ∫ P · BSFC dt on a constant BSFC (the trapezoid of the power_W trace: within 1 %, its own error);
    litres = kg / density."""
    car = load_car("fsae-combustion", ["fuel.bsfc_g_per_kWh=320"])
    r = run_event("autocross", car)
    s = r.summary
    tr = r.trace
    p, t = tr["power_W"].to_numpy(), tr["t_s"].to_numpy()
    integral = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t))) * 320.0 / 1000.0 / J_PER_KWH
    assert s["fuel_kg"] == pytest.approx(integral, rel=1e-2)
    assert s["fuel_kg"] == pytest.approx(s["energy_kWh"] * 0.320, rel=1e-12)
    assert s["fuel_L"] == pytest.approx(s["fuel_kg"] / 0.745, rel=1e-12)
    assert not any("no fuel model" in n for n in r.notes)


def test_fuel_limited_endurance(track):
    free = run_event("endurance", load_car("fsae-combustion", ["fuel.bsfc_g_per_kWh=320"]), track)
    cap_l = 0.8 * free.summary["fuel_L"]
    r = run_event("endurance", load_car("fsae-combustion", ["fuel.bsfc_g_per_kWh=320",
                                                            f"fuel.capacity_L={cap_l!r}"]), track)
    s = r.summary
    assert s["energy_limited"] is True
    assert cap_l * (1 - 1e-3) <= s["fuel_L"] <= cap_l * (1 + 1e-9)
    assert s["time_s"] > free.summary["time_s"]
    assert math.isfinite(s["dtime_denergy_s_per_kWh"]) and s["dtime_denergy_s_per_kWh"] < 0


def test_pack_mass_follows_capacity():
    from lapsim.events.energy import with_power_limit

    car = load_car("fst05e", ["accumulator.capacity_kWh=6.0", "accumulator.mass_per_kWh=5.0"])
    assert car.mass.total == pytest.approx(268.0 + 30.0) and car.params["mass"]["total"] == 268.0
    assert with_power_limit(car, 40_000.0).mass.total == car.mass.total   # rebuilt from its params: the same mass
    with pytest.raises(InputError, match="capacity_kWh"):
        load_car("fst05e", ["accumulator.mass_per_kWh=5.0"])


def test_regeneration_bookkeeping_conserves_energy(track):
    """Regeneration changes what the accumulator gives, not the drive: net + regenerated = the drive energy of
    the same profile without regeneration (exactly); the regenerated energy is at most regen_efficiency × the
    driven axle's share of the brake work, and the default efficiency is the drive's."""
    def run(*extra):
        return run_event("autocross", load_car("fst05e", list(extra)))

    eff = run("powertrain.efficiency=0.9")
    regen = run("powertrain.efficiency=0.9", "powertrain.regen=true")
    same = run("powertrain.efficiency=0.9", "powertrain.regen=true", "powertrain.regen_efficiency=0.9")
    low = run("powertrain.efficiency=0.9", "powertrain.regen=true", "powertrain.regen_efficiency=0.6")
    assert same.summary == regen.summary                                # absent = the drive's efficiency
    assert eff.summary["time_s"] == low.summary["time_s"]              # the QSS does not see regeneration
    for r in (regen, low):
        s = r.summary
        assert s["energy_kWh"] + s["energy_regen_kWh"] == pytest.approx(eff.summary["energy_kWh"], rel=1e-12)
    assert 0.0 < low.summary["energy_regen_kWh"] < regen.summary["energy_regen_kWh"]
    car = load_car("fst05e", ["powertrain.regen=true"])
    em = EnergyModel.of(car)
    from lapsim.solvers.ggv import car_ggv
    from lapsim.solvers.qss import solve_qss

    auto = load_track("autocross")
    g = car_ggv(car)
    ch = em.channels(auto, solve_qss(auto, g), g)
    brake_work = float(np.sum(ch["b_int"] * np.diff(auto.s)))
    assert ch["e_regen_J"] <= em.eta_regen * em.regen_share * brake_work * (1 + 1e-12)
