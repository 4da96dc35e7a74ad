"""Powertrain and straight-line drive limits: torque curve, gears, power limit, inertia, layouts (issue 5)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lapsim.constants import G
from lapsim.vehicle.powertrain import (POWER, TORQUE, TRACTION, DriveBatch, ax_max, longitudinal,
                                      longitudinal_many, powertrain)
from longitudinal_cars import F, H, L, M, MU, closed_car

RPM = 60.0 / (2 * math.pi)


def _max_drive_force(car, v):
    """The largest drive force over the gears at speed v, κ = 0 (the compiled kernel of DriveBatch)."""
    return float(DriveBatch(longitudinal_many([car])).max_drive_force(np.array([[float(v)]]))[0, 0])


def test_torque_curve_interpolation_and_rev_limit():
    car = closed_car(rpm=[0.0, 5000.0, 10000.0], torque=[20.0, 30.0, 10.0], motors=1)
    pt = powertrain(car)
    assert pt.motor_torque(2500.0) == pytest.approx(25.0)
    assert pt.motor_torque(7500.0) == pytest.approx(20.0)
    assert pt.motor_torque(10000.0) == pytest.approx(10.0)
    assert pt.motor_torque(10000.1) == 0.0  # rev limit: the curve's last rpm


def test_wheel_force_formula_and_gears():
    car = closed_car(rpm=[0.0, 10000.0], torque=[50.0, 50.0], gear_ratios=[3.0, 2.0], final_drive=2.5,
                     efficiency=0.9, motors=1)
    pt = powertrain(car)
    v = 10.0
    f = pt.wheel_force(v)
    assert f.shape == (2,)
    assert f[0] == pytest.approx(50 * 7.5 * 0.9 / 0.25)
    assert _max_drive_force(car, v) == pytest.approx(50 * 7.5 * 0.9 / 0.25)   # the first gear's
    assert _max_drive_force(car, 10000 / RPM * 0.25 / 7.5 * 1.01) == pytest.approx(50 * 5.0 * 0.9 / 0.25)
    assert f[1] == pytest.approx(50 * 5.0 * 0.9 / 0.25)
    rpm = pt.motor_rpm(v)
    assert rpm[0] == pytest.approx(v / 0.25 * 7.5 * RPM)
    # vectorised over speeds and gears
    vv = np.linspace(0, 40, 9)
    assert pt.wheel_force(vv).shape == (9, 2)
    # flat torque: first gear until its rev limit, then second (the intersection is the rev limit)
    v_rev1 = 10000 / RPM * 0.25 / 7.5
    assert pt.shift_speeds()[0] == pytest.approx(v_rev1, abs=0.02)
    assert pt.best_gear(v_rev1 * 0.99) == 0 and pt.best_gear(v_rev1 * 1.01) == 1
    assert np.isinf(pt.shift_speeds()[-1])


def test_shift_at_intersection_of_tractive_force_curves():
    # falling torque: the next gear gives more force before the rev limit (seed 001 fig. 4)
    car = closed_car(rpm=[0.0, 10000.0], torque=[100.0, 0.0], gear_ratios=[2.0, 1.0], final_drive=1.0,
                     motors=1)
    pt = powertrain(car)
    # F_g = T0 (1 - rpm/1e4) N_g/r with rpm = v N_g/r RPM -> equal at v with 2(1 - 2k v) = 1 - k v, k = RPM/(r 1e4)
    k = RPM / 0.25 / 1e4
    assert pt.shift_speeds()[0] == pytest.approx(1 / (3 * k), rel=1e-3)


def test_power_limit_with_slip():
    car = closed_car(power_limit=50000.0, efficiency=0.9)
    pt = powertrain(car)
    assert pt.power_force(20.0) == pytest.approx(50000 * 0.9 / 20.0)
    assert pt.power_force(20.0, kappa=0.1) == pytest.approx(50000 * 0.9 / (20.0 * 1.1))
    assert _max_drive_force(car, 20.0) == pytest.approx(50000 * 0.9 / 20.0)


def test_drive_forces_closed_form_over_speeds_slips_and_gears():
    """The kernel's drive force (Powertrain.wheel_force/torque_force/power_force) against the closed form
    min(motors·T(rpm)·N·η/r, P·η/(v·(1 + κ))), rpm = v·(1 + κ)/r·N·60/(2π), T linear in the curve, held at the
    clutch rpm below it and 0 above the rev limit; every gear, a given gear broadcast, κ ≠ 0, v = 0."""
    rpm_c, t_c = [2000.0, 6000.0, 9000.0, 12000.0], [40.0, 55.0, 50.0, 30.0]
    car = closed_car(rpm=rpm_c, torque=t_c, gear_ratios=[2.8, 2.0, 1.5], final_drive=3.0, efficiency=0.92,
                     motors=2, power_limit=60000.0)
    pt = powertrain(car)
    rng = np.random.default_rng(7)
    v = np.r_[0.0, rng.uniform(0.0, 45.0, 400)]
    kappa = rng.uniform(-0.05, 0.2, v.size)
    n = np.array([2.8, 2.0, 1.5]) * 3.0
    rpm = (v * (1 + kappa))[:, None] / 0.25 * n * RPM
    t = np.where(rpm > 12000.0, 0.0, np.interp(np.maximum(rpm, 2000.0), rpm_c, t_c))
    f_t = 2 * t * n * 0.92 / 0.25
    with np.errstate(divide="ignore"):
        f_p = np.where(v > 0, 60000.0 * 0.92 / (v * (1 + kappa)), np.inf)
    assert np.allclose(pt.torque_force(v, None, kappa), f_t, rtol=1e-12, atol=0.0)
    assert np.allclose(pt.power_force(v, kappa), f_p, rtol=1e-12, atol=0.0)
    assert np.isinf(pt.power_force(0.0))
    wf = pt.wheel_force(v, None, kappa)
    assert np.allclose(wf, np.minimum(f_t, f_p[:, None]), rtol=1e-12, atol=0.0)
    gear = rng.integers(0, 3, v.size)
    assert np.array_equal(pt.wheel_force(v, gear, kappa), wf[np.arange(v.size), gear])
    assert pt.wheel_force(v[:, None], np.arange(3)).shape == (v.size, 3)   # broadcast(v, gear)
    assert np.array_equal(pt.best_gear(v, kappa), np.argmax(wf, axis=-1))
    assert (t[rpm > 12000.0] == 0.0).all() and (rpm > 12000.0).any() and (rpm < 2000.0).any()


def test_slip_below_the_traction_limit_follows_the_friction_cubic():
    """Torque-limited: the driven tires' utilisation u = F_drive/P and their slip s = κ/κ_peak satisfy the
    friction tire's curve u = 1.5·s − 0.5·s³ (the slip the powertrain's force needs; κ_peak = 0.12 default)."""
    for t in (200.0, 500.0, 700.0):
        car = closed_car("rear", rpm=[0.0, 1e5], torque=[t, t], motors=1)
        st_ = longitudinal(car).state(np.linspace(0.0, 30.0, 7), 0)
        assert (st_.mode == TORQUE).all()
        u = st_.drive_force / st_.traction_limit
        s = st_.kappa / 0.12
        np.testing.assert_allclose(1.5 * s - 0.5 * s ** 3, u, rtol=1e-8, atol=1e-9)


def test_rwd_closed_form_and_awd():
    for v in (0.0, 10.0, 30.0):
        a = ax_max(closed_car("rear"), v)
        assert a == pytest.approx(MU * G * (1 - F) / (1 - MU * H / L), rel=1e-9)
        assert ax_max(closed_car("front"), v) == pytest.approx(MU * G * F / (1 + MU * H / L), rel=1e-9)
        assert ax_max(closed_car("all"), v) == pytest.approx(MU * G, rel=1e-9)


def test_awd_fixed_split_closed_form():
    for s in (0.2, 0.4, 0.6):
        a = ax_max(closed_car("all", torque_split_front=s), 5.0)
        front = MU * G * F / (s + MU * H / L)
        rear = MU * G * (1 - F) / ((1 - s) - MU * H / L)
        assert a == pytest.approx(min(front, rear), rel=1e-9)


def test_per_axle_ideal_awd_with_limited_motors():
    # one motor per axle, each able to give only 2000 N: m·a = min(P_f, 2000) + min(P_r, 2000); here the
    # unloading front axle is traction-limited and the rear motor-limited: m·a = μ(W·f − m·a·h/l) + 2000
    car = closed_car("all", layout="per_axle", motors=2, rpm=[0.0, 1e5], torque=[500.0, 500.0])
    lon = longitudinal(car)
    assert _max_drive_force(car, 5.0) == pytest.approx(4000.0)
    a = lon.ax_max(5.0)
    assert a == pytest.approx((MU * M * G * F + 2000.0) / (M + MU * M * H / L), rel=1e-9)
    st_ = lon.state(np.array([5.0]), 0)
    assert st_.mode[0] == TRACTION  # partly traction-limited counts as traction-limited


def test_open_diff_equal_torques_vs_locked():
    kw = dict(mass={"left_fraction": 0.45})
    a_open = ax_max(closed_car("rear", **kw), 0.0)
    a_locked = ax_max(closed_car("rear", differential="locked", **kw), 0.0)
    # open: twice the lightly loaded wheel (RL = 0.45·W_r + ½·m·a·h/l); locked: both wheels
    w_rear = lambda a: M * G * (1 - F) + M * a * H / L  # noqa: E731
    assert a_open == pytest.approx(0.9 * MU * M * G * (1 - F) / (M - MU * M * H / L), rel=1e-9)
    assert M * a_locked == pytest.approx(MU * w_rear(a_locked), rel=1e-9)
    assert a_open < a_locked


def test_inertia_costs_acceleration_when_torque_limited():
    # torque-limited: (m + m_motor + m_wheels)·a = F
    t, n, r, iw, im = 50.0, 8.0, 0.25, 0.3, 0.01
    car = closed_car("rear", rpm=[0.0, 1e5], torque=[t, t], final_drive=n, motors=1,
                     motor_inertia=im, tires={"wheel_inertia": iw})
    st_ = longitudinal(car).state(np.array([5.0]), 0)
    m_rot = im * n * n / r ** 2 + 4 * iw / r ** 2
    assert st_.mode[0] == TORQUE
    assert st_.ax[0] == pytest.approx((t * n / r) / (M + m_rot), rel=1e-12)


def test_inertia_costs_torque_not_acceleration_when_traction_limited():
    # traction-limited RWD: only the undriven (front) wheels slow the car; the motor inertia needs torque
    iw, im, n, r = 0.3, 0.01, 8.0, 0.25
    car = closed_car("rear", motor_inertia=im, final_drive=n, tires={"wheel_inertia": iw})
    st_ = longitudinal(car).state(np.array([5.0]), 0)
    m_wf = 2 * iw / r ** 2
    assert st_.mode[0] == TRACTION
    expected = MU * M * G * (1 - F) / (M + m_wf - MU * M * H / L)
    assert st_.ax[0] == pytest.approx(expected, rel=1e-12)
    # the hub torque covers the tire force and the driven-side inertia (rear wheels + motor)
    m_driven = 2 * iw / r ** 2 + im * n * n / r ** 2
    assert st_.wheel_torque_force[0] == pytest.approx(st_.drive_force[0] + m_driven * st_.ax[0], rel=1e-12)
    # all-wheel drive, traction-limited: no undriven wheel, so the inertias cost nothing at all
    car = closed_car("all", motor_inertia=im, final_drive=n, tires={"wheel_inertia": iw})
    assert ax_max(car, 5.0) == pytest.approx(MU * G, rel=1e-12)


def test_power_limited_state():
    car = closed_car("rear", power_limit=40000.0, tires={"peak_slip_ratio": 0.1})
    lon = longitudinal(car)
    st_ = lon.state(np.array([30.0]), 0)
    assert st_.mode[0] == POWER
    # P = Fx·v·(1+κ)/η: the power drawn equals the limit
    assert st_.power[0] == pytest.approx(40000.0, rel=1e-6)
    assert st_.ax[0] == pytest.approx(40000.0 / (30.0 * (1 + st_.kappa[0])) / M, rel=1e-6)


def test_launch_slip_ratio_lowers_mu():
    base = ax_max(closed_car("rear"), 0.0)
    # friction tire: Fx(κ)/Fx_peak = 1.5 s − 0.5 s³ with s = κ/κ_peak (κ_peak = 0.12 default)
    car = closed_car("rear", launch_slip_ratio=0.06)
    s = 0.06 / 0.12
    mu = MU * (1.5 * s - 0.5 * s ** 3)
    assert ax_max(car, 0.0) == pytest.approx(mu * G * (1 - F) / (1 - mu * H / L), rel=1e-6)
    assert ax_max(car, 0.0) < base


def test_front_lift_caps_acceleration():
    car = closed_car("rear", f=0.15, h=0.5, l=1.2, mu=2.0)
    a = ax_max(car, 0.0)
    assert a == pytest.approx(G * 0.15 * 1.2 / 0.5, rel=1e-9)  # front load = 0


@settings(max_examples=25, deadline=None)
@given(p1=st.floats(20e3, 80e3), dp=st.floats(1e3, 40e3), v=st.floats(1.0, 40.0))
def test_more_power_never_less_acceleration(p1, dp, v):
    a1 = ax_max(closed_car("rear", power_limit=p1), v)
    a2 = ax_max(closed_car("rear", power_limit=p1 + dp), v)
    assert a2 >= a1 - 1e-12
