"""The straight-line drive state against closed forms derived here (independent of the kernels' arithmetic).

Each check runs through both production paths: :meth:`Longitudinal.state` (the GGV's model) and the acceleration
event (:class:`DriveBatch`, its tables and trace), which share one drive-point kernel."""

import math

import numpy as np
import pytest

from lapsim.constants import G
from lapsim.events.acceleration import solve
from lapsim.track import AccelerationTrack
from lapsim.vehicle.powertrain import POWER, TRACTION, DriveBatch, longitudinal, longitudinal_many
from longitudinal_cars import F, H, L, M, MU, closed_car

TRACK = AccelerationTrack("fs", 75.0, 0.3)
RHO = 1.225


def test_constant_force_straight_line_closed_form():
    """Flat torque below the traction limit, no drag, rolling resistance or rotating inertia: a = F/m constant,
    so x = a·t²/2 and time_s = sqrt(2(x0 + L)/a) − sqrt(2·x0/a), trap speed sqrt(2·a·(x0 + L))."""
    t, r = 300.0, 0.25
    car = closed_car("rear", rpm=[0.0, 1e5], torque=[t, t], motors=1, efficiency=1.0, motor_inertia=0.0)
    a = t / r / M
    assert a < MU * G * (1 - F) / (1 - MU * H / L)  # below the tires' limit
    s = solve(car, TRACK, {}).summary
    x0, x1 = 0.3, 75.3
    assert s["time_s"] == pytest.approx(math.sqrt(2 * x1 / a) - math.sqrt(2 * x0 / a), rel=1e-9)
    assert s["trap_speed_mps"] == pytest.approx(math.sqrt(2 * a * x1), rel=1e-9)
    assert s["ax_peak_g"] == pytest.approx(a / G, rel=1e-12)
    assert s["traction_limited_s"] == 0.0 and s["torque_limited_s"] == pytest.approx(s["time_from_rest_s"])


@pytest.mark.parametrize("drive", ["rear", "front", "all"])
def test_traction_limited_launch(drive):
    """Traction-limited from rest: m·a = μ·(static + transferred load of the driven axle(s)),
    RWD a = μg(1−f)/(1 − μh/l), FWD a = μg·f/(1 + μh/l), AWD a = μg; through the event's table."""
    expected = {"rear": MU * G * (1 - F) / (1 - MU * H / L), "front": MU * G * F / (1 + MU * H / L),
                "all": MU * G}[drive]
    r = solve(closed_car(drive), TRACK, {})
    assert r.summary["ax_launch_g"] * G == pytest.approx(expected, rel=1e-9)
    tr = r.trace
    first = tr.iloc[0]
    assert first["mode"] == "traction"
    # the driven axle's load at that acceleration: static + m·a·h/l (rear) carries exactly μ·Fz
    fz_rear = first["fz_rl_N"] + first["fz_rr_N"]
    if drive == "rear":
        assert fz_rear == pytest.approx(M * G * (1 - F) + M * expected * H / L, rel=1e-9)
        assert first["drive_force_N"] == pytest.approx(MU * fz_rear, rel=1e-9)


def test_power_limited_drive_force_times_speed_is_the_power():
    """Power-limited (no rotating inertia): F_drive·v·(1 + κ)/η = P_lim, and the car's m·a = F_drive."""
    p_lim, eff = 40000.0, 0.9
    car = closed_car("rear", power_limit=p_lim, efficiency=eff, motor_inertia=0.0, motors=1)
    tr = solve(car, AccelerationTrack("long", 300.0, 0.3), {}).trace
    pw = tr[tr["mode"] == "power"]
    assert len(pw) > 10
    v, k = pw["v_mps"].to_numpy(), pw["kappa"].to_numpy()
    np.testing.assert_allclose(pw["drive_force_N"] * v * (1 + k) / eff, p_lim, rtol=1e-9)
    np.testing.assert_allclose(pw["power_W"], p_lim, rtol=1e-9)
    np.testing.assert_allclose(M * pw["ax_mps2"], pw["drive_force_N"], rtol=1e-9)
    # the same state on the Longitudinal path
    lon = longitudinal(car)
    st = lon.state(v, 0)
    assert (st.mode == POWER).all()
    np.testing.assert_allclose(st.drive_force * v * (1 + st.kappa) / eff, p_lim, rtol=1e-9)


@pytest.mark.parametrize("drive", ["rear", "all"])
def test_loads_sum_to_weight_plus_downforce(drive):
    """Longitudinal transfer moves load between the axles and conserves it: Σ Fz = m·g + ½·ρ·c_l·A·v²."""
    cl_a = 3.0
    car = closed_car(drive, aero={"cl_a": cl_a, "cd_a": 1.1, "air_density": RHO}, power_limit=60000.0)
    v = np.linspace(0.0, 40.0, 41)
    st = longitudinal(car).state(v, 0)
    np.testing.assert_allclose(st.fz.sum(axis=-1), M * G + 0.5 * RHO * cl_a * v * v, rtol=1e-12)
    # front axle: static minus the transfer m·a·h/l (no aero balance given: cl_a split by the weight)
    tr = solve(car, TRACK, {}).trace
    fz = tr[["fz_fl_N", "fz_fr_N", "fz_rl_N", "fz_rr_N"]].to_numpy()
    vt = tr["v_mps"].to_numpy()
    np.testing.assert_allclose(fz.sum(axis=1), M * G + 0.5 * RHO * cl_a * vt * vt, rtol=1e-12)


def test_fixed_split_awd_axle_forces_sum():
    """Fixed split s: the front tires get s·τ, the rear (1 − s)·τ of the axle torque τ, and the drive force is
    their sum; traction-limited at the axle that saturates first (closed form of test_powertrain)."""
    s = 0.4
    car = closed_car("all", torque_split_front=s)
    front = MU * G * F / (s + MU * H / L)
    rear = MU * G * (1 - F) / ((1 - s) - MU * H / L)
    r = solve(car, TRACK, {})
    assert r.summary["ax_launch_g"] * G == pytest.approx(min(front, rear), rel=1e-9)
    st = longitudinal(car).state(np.array([5.0]), 0)
    assert st.mode[0] == TRACTION
    a = st.ax[0]
    # the saturated front axle delivers μ·Fz_front; the total is that over s
    fz_front = st.fz[0, 0] + st.fz[0, 1]
    assert st.drive_force[0] == pytest.approx(MU * fz_front / s, rel=1e-9)
    assert M * a == pytest.approx(st.drive_force[0], rel=1e-9)


def test_ideal_awd_per_axle_limited_motors_through_the_event():
    """One motor per axle, each able to give 2000 N at the wheels: m·a = μ(W·f − m·a·h/l) + 2000 (front
    traction-limited, rear motor-limited), in the event's table as in Longitudinal (a mixed combination)."""
    car = closed_car("all", layout="per_axle", motors=2, rpm=[0.0, 1e5], torque=[500.0, 500.0])
    expected = (MU * M * G * F + 2000.0) / (M + MU * M * H / L)
    assert solve(car, TRACK, {}).summary["ax_launch_g"] * G == pytest.approx(expected, rel=1e-9)
    v = np.linspace(0.0, 20.0, 21)
    lon = longitudinal(car)
    ref = lon.state(v, 0)
    st = DriveBatch(longitudinal_many([car])).state(v[None], np.zeros((1, v.size), dtype=np.int64),
                                                   np.zeros((1, v.size), dtype=bool))
    np.testing.assert_array_equal(st.ax[0], ref.ax)
    np.testing.assert_allclose(ref.ax[:3], expected, rtol=1e-9)


def test_gear_out_of_range_is_an_error():
    lon = longitudinal(closed_car("rear"))
    with pytest.raises(ValueError, match="gear index out of range"):
        lon.state(np.array([1.0]), 1)
    with pytest.raises(ValueError, match="0-based integer gear"):
        lon.state(np.array([1.0]), 0.0)
