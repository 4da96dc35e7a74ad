"""Transient model acceptance tests (issue 9): linear limit vs the analytic bicycle model, steady state vs the
quasi-steady trim, launch vs the quasi-steady acceleration event, the seed 000 transient skid pad, inputs, CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.errors import InputError
from lapsim.transient.manoeuvres import ramp_steer, step_steer
from lapsim.transient.model import build_vehicle
from lapsim.transient.simulate import simulate
from lapsim.transient.trim import steady_state
from tests.conftest import make_car

DATA = Path(__file__).resolve().parents[1] / "data"
C_F, C_R = 30000.0, 38000.0  # linear tire cornering stiffness per tire, N/rad


def linear_car():
    return make_car(tires={"model": "linear", "cornering_stiffness": C_F, "longitudinal_stiffness": 60000.0,
                           "radius": 0.228, "mu_x": None, "mu_y": None, "wheel_inertia": 0.2,
                           "rolling_resistance": 0.0,
                           "rear": {"cornering_stiffness": C_R}},
                    aero={"cl_a": 0.0, "cd_a": 0.0}, mass={"yaw_inertia": 95.0})


def bicycle(car, u, spin_inertia=True):
    """Analytic linear bicycle model of ``car`` at speed u: state matrix A (vy, r), input B (δ), steady r/δ.

    The four-wheel model's wheels must change their spin speeds ω_i = (v_x − r·y_i)/R when the car yaws, so their
    spin inertia adds Σ I_w·(y_i/R)² to the yaw inertia (5.5 kg·m² here, 5.8 %: 2.9 % on the natural frequency);
    ``spin_inertia`` includes it (the classical bicycle model has massless wheels)."""
    m = car.mass.total
    l = car.geometry.wheelbase
    a = (1 - car.mass.front_fraction) * l
    b = l - a
    iz = car.mass.yaw_inertia
    if spin_inertia:
        r_w, i_w = car.tires_front.radius, car.tires_front.wheel_inertia
        iz += 2 * i_w * ((car.geometry.track_front / 2 / r_w) ** 2 + (car.geometry.track_rear / 2 / r_w) ** 2)
    cf, cr = 2 * C_F, 2 * C_R
    A = np.array([[-(cf + cr) / (m * u), -u - (a * cf - b * cr) / (m * u)],
                  [-(a * cf - b * cr) / (iz * u), -(a * a * cf + b * b * cr) / (iz * u)]])
    B = np.array([cf / m, a * cf / iz])
    k_us = m / l * (b / cf - a / cr)  # rad per m/s²
    return A, B, u / (l + k_us * u * u)


def wn_zeta(A):
    wn = math.sqrt(np.linalg.det(A))
    return wn, -np.trace(A) / (2 * wn)


@pytest.fixture(scope="module")
def linear_step():
    car = linear_car()
    veh = build_vehicle(car)
    u = 15.0
    man = step_steer(veh, u, road_wheel_deg=0.5, t_start=0.5, rise=0.05, hold=1.5)
    return car, u, man, simulate(veh, man.driver, man.y0, man.t_end, man.events, dt_out=0.0005)


def test_linear_limit_yaw_gain_matches_bicycle(linear_step):
    car, u, man, run = linear_step
    _, _, gain = bicycle(car, u)
    r_ss = np.mean(run.ch["r"][run.t > run.t[-1] - 0.3])
    sim_gain = r_ss / math.radians(0.5)
    assert sim_gain == pytest.approx(gain, rel=0.02)


def test_linear_limit_step_response_matches_bicycle(linear_step):
    """Natural frequency and damping of the simulated response (identified by least squares on the model's own
    v̇y, ṙ along the run) match the analytic bicycle model within 2 %; so does the r(t) history."""
    from scipy.signal import lsim, StateSpace

    car, u, man, run = linear_step
    A, B, _ = bicycle(car, u)
    ch = run.ch
    sel = (run.t > 0.5) & (run.t < 0.8)  # the live part of the response (the body modes settle in ~0.1 s)
    X = np.column_stack([ch["vy"][sel], ch["r"][sel], ch["delta_ref"][sel]])
    Y = np.column_stack([ch["dvy"][sel], ch["dr"][sel]])
    coef = np.linalg.lstsq(X, Y, rcond=None)[0].T
    wn_s, z_s = wn_zeta(coef[:, :2])
    wn_b, z_b = wn_zeta(A)
    assert wn_s == pytest.approx(wn_b, rel=0.02)
    assert z_s == pytest.approx(z_b, rel=0.02)
    wn_0, _ = wn_zeta(bicycle(car, u, spin_inertia=False)[0])  # massless wheels: 2.9 % higher
    assert wn_0 > wn_b * 1.02
    # the yaw-rate history itself (same input)
    sys = StateSpace(A, B[:, None], np.eye(2), np.zeros((2, 1)))
    _, yb, _ = lsim(sys, ch["delta_ref"], run.t)
    r_ss = abs(yb[-1, 1])
    assert np.max(np.abs(ch["r"] - yb[:, 1])) < 0.02 * r_ss


def _their_trim():
    try:
        from lapsim.solvers.steady_state import trim
    except ImportError:
        return None
    return trim


@pytest.fixture(scope="module")
def fst05e():
    return load_car("fst05e")


def test_step_steer_steady_state_equals_trim(fst05e):
    """MF tires, 12.5 m/s, 3° road-wheel step: the state reached equals the quasi-steady trim within 1 %."""
    veh = build_vehicle(fst05e)
    v, d = 12.5, math.radians(3.0)
    man = step_steer(veh, v, road_wheel_deg=3.0, hold=3.0)
    run = simulate(veh, man.driver, man.y0, man.t_end, man.events)
    r_end, ay_end, v_end = run.ch["r"][-1], run.ch["ay"][-1], run.ch["v"][-1]
    trim = _their_trim()
    if trim is not None:  # the steady-state model's trim on the radius reached needs the same steer and ay
        res = trim(fst05e, v_end, v_end / r_end)
        assert float(res.delta) == pytest.approx(d, rel=0.01)
        assert float(res.ay) == pytest.approx(ay_end, rel=0.01)
    own = steady_state(veh, v, delta_ref=d)  # and the transient model's own steady state
    assert own.yaw_rate == pytest.approx(r_end, rel=0.01)
    assert own.ay == pytest.approx(ay_end, rel=0.01)


def test_ramp_steer_follows_trim(fst05e):
    """A slow constant-speed ramp (2°/s at the steering wheel) stays within 1 % of the trim at the same steer."""
    veh = build_vehicle(fst05e)
    v = 12.5
    man = ramp_steer(veh, v, rate_deg_s=2.0, duration=6.0)
    run = simulate(veh, man.driver, man.y0, man.t_end, man.events)
    trim = _their_trim()
    for i in (np.searchsorted(run.t, 4.0), run.t.size - 1):
        d, r, ay, vv = (run.ch[k][i] for k in ("delta_ref", "r", "ay", "v"))
        if trim is not None:
            assert float(trim(fst05e, vv, vv / r).delta) == pytest.approx(d, rel=0.01)
        own = steady_state(veh, v, delta_ref=d)
        assert own.ay == pytest.approx(ay, rel=0.01)


def test_launch_traction_control_matches_quasi_steady(fst05e):
    from lapsim.events import run_event

    qss = run_event("acceleration", fst05e).summary["time_s"]
    tc = run_event("launch", fst05e, options={"traction_control": True})
    free = run_event("launch", fst05e)
    assert tc.summary["time_s"] == pytest.approx(qss, rel=0.02)
    assert free.summary["time_s"] > tc.summary["time_s"]
    # seed 000: rear wheel spin at launch that settles
    assert free.summary["kappa_max_rl"] > 0.5
    assert free.summary["kappa_final_rl"] < 0.1
    assert tc.summary["kappa_max_rl"] < 0.2
    tr = free.trace
    assert {"t_s", "x_m", "omega_rl_radps", "kappa_rl", "fx_rl_N", "fz_rl_N"} <= set(tr.columns)


def test_transient_skidpad_seed000_and_compliant_replay(fst05e):
    """Seed 000 §4.10.2: one circle within 5 % of 4.722 s with the 0.5 s ramp; a step is quicker.  Then the
    compliant open-loop replay of that run's steer and throttle: larger radius, higher speed, longer time
    (seed: 4.722 -> 4.735 s, 45 -> 45.1 km/h)."""
    from lapsim.events import run_event
    from lapsim.transient.manoeuvres import replay

    res = run_event("transient-skidpad", fst05e)
    s = res.summary
    assert s["time_s"] == pytest.approx(4.722, rel=0.05)
    assert s["time_steady_s"] < s["time_step_s"] < s["time_s"]
    assert s["path_radius_final_m"] == pytest.approx(s["radius_m"], rel=0.01)
    # compliant replay (front toe compliance 0.11 deg/kN: seed 000's 0.2° at the most loaded front wheel)
    comp = load_car("fst05e", ["compliance.toe_fy_front_deg_per_kN=0.11"])
    veh = build_vehicle(comp)
    tr = res.trace
    man = replay(veh, tr["t_s"].to_numpy(), np.radians(tr["road_wheel_deg"].to_numpy()),
                 tr["throttle"].to_numpy(), speed=s["speed_mps"], circle_from=0.5)
    run = simulate(veh, man.driver, man.y0, man.t_end, man.events)
    t_comp = run.t_event - 0.5
    late = run.t > 3.0
    radius = np.mean(run.ch["v"][late] ** 2 / np.abs(run.ch["ay"][late]))
    assert t_comp > s["time_s"]
    assert radius > s["radius_m"]
    assert np.max(run.ch["v"]) > s["speed_max_mps"]


def test_tolerance_convergence(fst05e):
    """Tightening the tolerances (rtol 1e-5 -> 1e-8, atol 100× smaller) changes the step-steer metrics by
    < 0.1 %."""
    from lapsim.transient.metrics import step_summary

    veh = build_vehicle(fst05e)
    out = []
    for rtol, scale in ((1e-5, 1.0), (1e-8, 0.01)):
        man = step_steer(veh, 15.0, steer_deg=20.0, hold=2.0)
        run = simulate(veh, man.driver, man.y0, man.t_end, man.events, rtol=rtol, atol_scale=scale)
        out.append(step_summary(run.t, run.ch, man.t50))
    for key in ("yaw_rate_ss_degps", "ay_ss_g", "beta_ss_deg", "yaw_rate_response_time_s"):
        assert out[0][key] == pytest.approx(out[1][key], rel=1e-3), key


def test_input_tables_and_manoeuvre_event(fst05e):
    from lapsim.events import run_event

    res = run_event("manoeuvre", fst05e, options={"inputs": str(DATA / "inputs_step.toml")})
    s = res.summary
    assert s["time_s"] == pytest.approx(3.0)
    assert s["ay_max_g"] > 0.3 and s["heading_final_deg"] > 0  # a left turn
    brake = run_event("manoeuvre", fst05e, options={"inputs": str(DATA / "inputs_brake.toml")})
    assert brake.summary["speed_final_mps"] < 1.0
    assert brake.summary["ax_min_g"] < -0.9
    for col in ("t_s", "x_m", "y_m", "v_mps", "vx_mps", "vy_mps", "yaw_rate_radps", "ay_mps2", "beta_deg",
                "steer_deg", "omega_fl_radps", "kappa_fl", "alpha_fl_deg", "fz_fl_N", "fx_fl_N", "fy_fl_N"):
        assert col in res.trace.columns


@pytest.mark.parametrize("text, key", [
    ("t_s = [0.0, 1.0]\nsteer_dge = [0.0, 1.0]", "steer_dge"),
    ("t_s = [0.0, 0.0]\nsteer_deg = [0.0, 1.0]", "t_s"),
    ("t_s = [0.0, 1.0]\nthrottle = [0.0, 1.5]", "throttle"),
    ("t_s = [0.0, 1.0]\nthrottle = [0.0]", "throttle"),
    ("steer_deg = [0.0]", "t_s"),
])
def test_bad_input_tables(tmp_path, text, key):
    from lapsim.transient.inputs import read_inputs

    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(InputError) as err:
        read_inputs(p)
    assert key in str(err.value)


def test_linear_tire():
    from lapsim.tires.linear import LinearTire

    t = LinearTire(30000.0, 50000.0)
    fx, fy, mz = t.forces(np.array([1000.0, 0.0]), 0.01, -0.02, 0.0, -1)
    assert fx.tolist() == [500.0, 0.0] and fy.tolist() == [-600.0, 0.0] and mz.tolist() == [0.0, 0.0]
    assert t.cornering_stiffness(800.0) == 30000.0 and np.isinf(t.mu_y(800.0))
    with pytest.raises(InputError):
        make_car(tires={"model": "linear", "radius": 0.23, "mu_x": None, "mu_y": None,
                        "cornering_stiffness": 30000.0})


def _main(argv, capsys):
    from lapsim.cli.main import main

    try:
        main(argv)
        code = 0
    except SystemExit as err:
        code = err.code or 0
    return code, capsys.readouterr()


def test_cli_step_steer_and_option_rejection(tmp_path, capsys):
    out = tmp_path / "s.parquet"
    code, cap = _main(["run", "step-steer", "fst05e", "--speed-kph", "30", "--steer-deg", "8", "--json",
                       "--out", str(out)], capsys)
    assert code == 0, cap.err
    s = json.loads(cap.out.strip().splitlines()[-1])
    assert s["event"] == "step-steer" and s["time_s"] == pytest.approx(5.0)
    assert s["yaw_rate_gain_per_s"] > 0 and out.exists()
    code, cap = _main(["run", "launch", "fst05e", "--steer-deg", "8", "--no-write"], capsys)
    assert code == 2 and "--steer-deg" in cap.err
    code, cap = _main(["run", "step-steer", "fst05e", "--speed-kph", "30", "--no-write"], capsys)
    assert code == 2


def test_brakes_through_the_hydraulic_chain():
    """With a hydraulic chain in the car file, the wheel brake torques are the chain's (lapsim.vehicle.brakes)."""
    from lapsim.transient.actuators import actuators
    from lapsim.vehicle.brakes import hydraulic

    chain = {"pedal_ratio": 4.0, "balance_bar_front": 0.55, "master_cylinder_diameter_front": 0.0159,
             "master_cylinder_diameter_rear": 0.0175, "caliper_piston_diameter_front": 0.025,
             "caliper_piston_diameter_rear": 0.025, "caliper_pistons_front": 2, "caliper_pistons_rear": 1,
             "pad_mu_front": 0.45, "pad_mu_rear": 0.45, "rotor_radius_front": 0.09, "rotor_radius_rear": 0.08,
             "pedal_force_max": 800.0}
    car = make_car(brakes=chain)
    act = actuators(car)
    h = hydraulic(car.params["brakes"], car.tires_front.radius, car.tires_rear.radius)
    t = act.brake(np.array([500.0, 2000.0]), np.full((4, 2), 50.0))
    assert t[0, 0] + t[1, 0] == pytest.approx(h.torque_per_pedal_front * 500.0)
    assert t[2, 1] + t[3, 1] == pytest.approx(h.torque_per_pedal_rear * 800.0)  # capped at pedal_force_max


def test_compliant_ackermann_steady_state_equals_trim():
    """With compliance, Ackermann and roll camber on, the step-steer steady state still equals the steady-state
    model's trim (which iterates the same compliance laws) within 1 %; the steering geometry is the same."""
    trim = _their_trim()
    if trim is None:
        pytest.skip("lapsim.solvers.steady_state not available")
    from lapsim.solvers.steady_state import CorneringModel

    car = load_car("fst05e", ["compliance.toe_fy_front_deg_per_kN=0.3", "compliance.camber_fy_front_deg_per_kN=0.2",
                              "steering.ackermann=0.6", "suspension.roll_camber_front=0.5"])
    veh = build_vehicle(car)
    assert veh.layout.compliance
    d = np.linspace(-0.3, 0.3, 7)
    e = CorneringModel(car).evaluate(10.0, 0.0, 0.0, d, np.zeros((d.size, 4)))   # the trim kernel's road wheels
    np.testing.assert_allclose(veh.steer.road_wheel(d).T, e["steer"] - e["d_steer"], atol=1e-12)
    man = step_steer(veh, 12.5, road_wheel_deg=4.0, hold=3.0)
    run = simulate(veh, man.driver, man.y0, man.t_end, man.events)
    r, v, ay = run.ch["r"][-1], run.ch["v"][-1], run.ch["ay"][-1]
    res = trim(car, v, v / r)
    assert float(res.delta) == pytest.approx(math.radians(4.0), rel=0.01)
    assert float(res.ay) == pytest.approx(ay, rel=0.01)


def test_sine_with_dwell_and_j_turn_run(fst05e):
    from lapsim.transient.inputs import sine_with_dwell_shape
    from lapsim.transient.manoeuvres import j_turn, sine_steer

    t = np.linspace(0, 3, 3001)
    s = sine_with_dwell_shape(t, 0.5, 1.0, dwell=0.5)
    assert s[t < 0.5].max() == 0 and s.min() == pytest.approx(-1.0) and s.max() == pytest.approx(1.0, abs=1e-5)
    assert np.all(s[(t > 1.25) & (t < 1.75)] == -1.0) and np.all(s[t > 2.0] == 0.0)
    veh = build_vehicle(fst05e)
    man = sine_steer(veh, 15.0, amplitude_deg=30.0, freq_hz=0.7, dwell=0.5)
    run = simulate(veh, man.driver, man.y0, man.t_end, man.events)
    assert run.ch["r"].max() > 0 > run.ch["r"].min()
    assert abs(run.ch["r"][-1]) < 0.05  # recovers after the dwell (a stable car)
    man = j_turn(veh, 15.0, steer_deg=60.0)
    run = simulate(veh, man.driver, man.y0, man.t_end, man.events)
    assert run.ch["v"][-1] < 15.0  # open-loop throttle: the turn scrubs speed
    assert run.ch["psi"][-1] > 1.0
