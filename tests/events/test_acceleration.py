"""Acceleration event: closed forms, integrator convergence, events, batching, shifts (issue 5)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lapsim.config.loader import load_car
from lapsim.constants import G
from lapsim.events import run_event
from lapsim.events.acceleration import solve, solve_batch
from lapsim.track import AccelerationTrack
from longitudinal_cars import F, H, L, M, MU, closed_car

T0 = AccelerationTrack("closed", 75.0, 0.0)
FS = AccelerationTrack("fs", 75.0, 0.3)


def test_awd_ideal_closed_form():
    r = solve(closed_car("all"), T0, {})
    t = math.sqrt(2 * 75 / (MU * G))
    assert r.summary["time_s"] == pytest.approx(t, rel=1e-3)
    assert r.summary["time_s"] == pytest.approx(t, rel=1e-9)  # constant a: RK4 + Hermite events are exact
    assert r.summary["trap_speed_mps"] == pytest.approx(MU * G * t, rel=1e-9)
    assert r.summary["time_0_100_s"] == pytest.approx(100 / 3.6 / (MU * G), rel=1e-9)
    assert r.summary["traction_limited_s"] == pytest.approx(t, rel=1e-9)


def test_rwd_closed_form():
    a = MU * G * (1 - F) / (1 - MU * H / L)
    r = solve(closed_car("rear"), T0, {})
    assert r.summary["time_s"] == pytest.approx(math.sqrt(2 * 75 / a), rel=1e-3)
    assert r.trace["ax_mps2"].to_numpy() == pytest.approx(a, rel=1e-9)


def test_staging_and_timing_convention():
    a = MU * G
    r = solve(closed_car("all"), FS, {})
    t_line = math.sqrt(2 * 0.3 / a)
    t_fin = math.sqrt(2 * 75.3 / a)
    assert r.summary["time_to_line_s"] == pytest.approx(t_line, rel=1e-9)
    assert r.summary["time_s"] == pytest.approx(t_fin - t_line, rel=1e-9)
    # ≈ 0.2 s shorter than from rest: √(0.6/a₀) − 0.3/v_trap (to first order)
    t_rest = math.sqrt(2 * 75 / a)
    est = math.sqrt(0.6 / a) - 0.3 / r.summary["trap_speed_mps"]
    assert t_rest - r.summary["time_s"] == pytest.approx(est, rel=0.01)
    s = r.trace["s_m"].to_numpy()
    assert s[0] == pytest.approx(-0.3) and s[-1] == pytest.approx(75.0)
    for col in ("t_s", "s_m", "x_m", "v_mps", "ax_mps2", "gear", "rpm", "drive_force_N", "traction_limit_N",
                "fz_fl_N", "fz_fr_N", "fz_rl_N", "fz_rr_N", "power_W"):
        assert col in r.trace.columns


@pytest.mark.parametrize("name", ["fst05e", "fsae-combustion"])
def test_step_halving_converged(name):
    car = load_car(name)
    t = [solve(car, FS, {"dt": dt}).summary["time_s"] for dt in (0.02, 0.01, 0.005)]
    assert abs(t[1] - t[2]) < 1e-3  # the default step 0.01 s
    assert abs(t[0] - t[1]) < 1e-3
    # the speed table is converged too
    t_dv = solve(car, FS, {"dv": 0.025}).summary["time_s"]
    assert abs(t_dv - t[1]) < 1e-3


def test_batch_equals_single_runs():
    cars = [load_car("fsae-combustion"), load_car("fst05e"),
            load_car("fsae-combustion", ["powertrain.final_drive=3.5"])]
    batch = solve_batch(cars, FS, {})
    for car, rb in zip(cars, batch):
        r1 = solve(car, FS, {})
        for k in ("time_s", "trap_speed_mps", "time_0_100_s", "shifts", "shifting_s"):
            assert rb.summary.get(k) == pytest.approx(r1.summary.get(k), rel=1e-12, abs=1e-12)
        assert len(rb.trace) == len(r1.trace)


def test_shifts_and_shift_time():
    car = load_car("fsae-combustion")
    r = solve(car, FS, {})
    n = r.summary["shifts"]
    assert n >= 2
    assert r.summary["shifting_s"] == pytest.approx(n * car.powertrain.shift_time, rel=1e-9)
    tr = r.trace
    assert (tr["mode"] == "shift").any()
    assert (np.diff(tr["gear"].to_numpy()) >= 0).all()
    # drive cut while shifting: no drive force, decelerating
    sh = tr[tr["shifting"]]
    assert (sh["ax_mps2"] < 0).all()
    # the regime times add up to the run from rest
    parts = sum(r.summary[k] for k in ("traction_limited_s", "torque_limited_s", "power_limited_s",
                                       "wheelie_limited_s", "shifting_s"))
    assert parts == pytest.approx(r.summary["time_from_rest_s"], rel=1e-9)
    # zero shift time: as many shifts, none costing time
    car0 = load_car("fsae-combustion", ["powertrain.shift_time=0"])
    r0 = solve(car0, FS, {})
    assert r0.summary["time_s"] < r.summary["time_s"]


def test_power_limit_distinction():
    free = solve(load_car("fst05e"), FS, {})
    lim = solve(load_car("fst05e", ["powertrain.power_limit=40000"]), FS, {})
    assert free.summary["power_limited_s"] == 0.0
    assert lim.summary["power_limited_s"] > 0.5
    assert lim.summary["time_s"] > free.summary["time_s"]
    assert lim.summary["power_peak_W"] == pytest.approx(40000.0, rel=1e-3)


def test_inertia_distinction_in_the_event():
    # traction-limited all the way: motor inertia changes nothing; torque-limited: it costs time
    base = dict(tires={"wheel_inertia": 0.0})
    t_trac = solve(closed_car("rear", **base), T0, {}).summary["time_s"]
    t_trac_i = solve(closed_car("rear", motor_inertia=0.05, **base), T0, {}).summary["time_s"]
    assert t_trac_i == pytest.approx(t_trac, rel=1e-12)
    weak = dict(rpm=[0.0, 1e5], torque=[300.0, 300.0])
    t_tq = solve(closed_car("rear", **weak), T0, {}).summary["time_s"]
    t_tq_i = solve(closed_car("rear", motor_inertia=0.05, **weak), T0, {}).summary["time_s"]
    m_eq = 0.05 / 0.25 ** 2
    assert t_tq_i == pytest.approx(t_tq * math.sqrt((M + m_eq) / M), rel=1e-9)  # constant a ∝ 1/(m + m_eq)


def test_run_event_default_track_and_options():
    r = run_event("acceleration", load_car("fst05e"))
    assert r.summary["staging_m"] == pytest.approx(0.3)
    from lapsim.errors import InputError
    with pytest.raises(InputError):
        run_event("acceleration", load_car("fst05e"), options={"speed_mps": 10.0})


@settings(max_examples=8, deadline=None)
@given(p=st.floats(30e3, 70e3), dp=st.floats(2e3, 30e3))
def test_more_power_never_slower(p, dp):
    a, b = solve_batch([load_car("fst05e", [f"powertrain.power_limit={p}"]),
                        load_car("fst05e", [f"powertrain.power_limit={p + dp}"])], FS, {})
    assert b.summary["time_s"] <= a.summary["time_s"] + 1e-9


@settings(max_examples=8, deadline=None)
@given(m=st.floats(220.0, 320.0), dm=st.floats(5.0, 60.0))
def test_heavier_never_faster(m, dm):
    a, b = solve_batch([load_car("fsae-combustion", [f"mass.total={m}"]),
                        load_car("fsae-combustion", [f"mass.total={m + dm}"])], FS, {})
    assert b.summary["time_s"] >= a.summary["time_s"] - 1e-9
