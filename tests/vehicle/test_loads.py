"""Physics of the quasi-steady wheel loads (lapsim.vehicle.loads)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import make_car
from lapsim.constants import G
from lapsim.vehicle.aero import downforce
from lapsim.vehicle.loads import load_model, wheel_loads
from lapsim.vehicle.mass import mass_properties

states = st.tuples(st.floats(0, 40), st.floats(-20, 15), st.floats(-25, 25))


@given(states)
@settings(max_examples=60, deadline=None)
def test_loads_sum_to_weight_plus_downforce(state):
    v, ax, ay = state
    car = make_car()
    fz = wheel_loads(car, v, ax, ay).fz
    assert fz.sum() == pytest.approx(car.mass.total * G + downforce(car.aero, v), rel=1e-12)


@given(states)
@settings(max_examples=60, deadline=None)
def test_lateral_transfer_moment_balance(state):
    """ΔF_front·t_front + ΔF_rear·t_rear = m·ay·h (lateral CG shift in roll neglected)."""
    v, ax, ay = state
    car = make_car(suspension={"chassis_torsional_stiffness": 2e5})
    fz = wheel_loads(car, v, ax, ay).fz
    static = wheel_loads(car, v, ax, 0.0).fz
    dff = fz[1] - static[1]  # right wheels gain in a left turn (ay > 0)
    dfr = fz[3] - static[3]
    lhs = dff * car.geometry.track_front + dfr * car.geometry.track_rear
    assert lhs == pytest.approx(car.mass.total * ay * car.mass.cg_height, rel=1e-9, abs=1e-9)


def test_longitudinal_transfer_closed_form():
    car = make_car(aero={"cl_a": 0.0, "cd_a": 0.0})
    ax = 8.0
    fz = wheel_loads(car, 0.0, ax, 0.0).fz
    m, h, l, f = 250.0, 0.30, 1.55, 0.47
    assert fz[2] + fz[3] == pytest.approx(m * G * (1 - f) + m * ax * h / l, rel=1e-12)
    assert fz[0] + fz[1] == pytest.approx(m * G * f - m * ax * h / l, rel=1e-12)


def test_drag_moment_transfers_load_to_rear():
    car = make_car(aero={"cl_a": 0.0, "cd_a": 1.0, "drag_height": 0.5, "air_density": 1.2})
    v = 20.0
    drag = 0.5 * 1.2 * 1.0 * v * v
    fz = wheel_loads(car, v, 0.0, 0.0).fz
    static = wheel_loads(car, 0.0, 0.0, 0.0).fz
    assert (fz[2] + fz[3]) - (static[2] + static[3]) == pytest.approx(drag * 0.5 / 1.55, rel=1e-12)


def test_downforce_split_by_balance():
    car = make_car(aero={"cl_a": 3.0, "balance_front": 0.4, "cd_a": 0.0})
    v = 25.0
    lift = 0.5 * 1.225 * 3.0 * v * v
    d = wheel_loads(car, v, 0, 0).fz - wheel_loads(car, 0, 0, 0).fz
    assert d[0] + d[1] == pytest.approx(0.4 * lift)
    assert d[2] + d[3] == pytest.approx(0.6 * lift)
    assert d[0] == pytest.approx(d[1])


def _lateral_split(car, ay=10.0):
    fz = wheel_loads(car, 0.0, 0.0, ay).fz
    st = wheel_loads(car, 0.0, 0.0, 0.0).fz
    return fz[1] - st[1], fz[3] - st[3]


def test_rigid_chassis_limit_and_hand_calculation():
    """Rigid chassis: elastic transfer split by roll stiffness; hand-computed with the seed-002 textbook form."""
    car = make_car()
    mp = mass_properties(car)
    ay = 10.0
    kf, kr = 40000.0, 30000.0
    zf, zr = 0.03, 0.05
    h_ra = zf + (zr - zf) * mp.a_s / mp.l  # roll-axis height under the sprung CG
    m_el = mp.m_s * ay * (mp.h_s - h_ra)
    dff = (m_el * kf / (kf + kr) + mp.m_sf * ay * zf + 2 * mp.m_uf * ay * mp.h_uf) / 1.22
    dfr = (m_el * kr / (kf + kr) + mp.m_sr * ay * zr + 2 * mp.m_ur * ay * mp.h_ur) / 1.18
    got = _lateral_split(car, ay)
    assert got[0] == pytest.approx(dff, rel=1e-12)
    assert got[1] == pytest.approx(dfr, rel=1e-12)
    # a very stiff chassis converges to the rigid result
    stiff = _lateral_split(make_car(suspension={"chassis_torsional_stiffness": 1e12}), ay)
    assert stiff[0] == pytest.approx(dff, rel=1e-6)


def test_soft_chassis_limit_each_axle_carries_its_own_moment():
    car = make_car(suspension={"chassis_torsional_stiffness": 1e-6})
    mp = mass_properties(car)
    ay = 10.0
    dff = (mp.m_sf * ay * (mp.h_s - 0.03) + mp.m_sf * ay * 0.03 + 2 * mp.m_uf * ay * mp.h_uf) / 1.22
    assert _lateral_split(car, ay)[0] == pytest.approx(dff, rel=1e-6)


def test_softer_chassis_moves_transfer_toward_own_axle():
    """Front roll-stiffer car: a softer chassis reduces the front share (seed 001 fig. 20 mechanism)."""
    shares = []
    for kc in (None, 5e5, 1e5, 2e4):
        f, r = _lateral_split(make_car(suspension={"chassis_torsional_stiffness": kc}))
        shares.append(f * 1.22 / (f * 1.22 + r * 1.18))
    assert all(a > b for a, b in zip(shares, shares[1:]))


@given(states)
@settings(max_examples=40, deadline=None)
def test_left_right_symmetry(state):
    v, ax, ay = state
    car = make_car()
    a = wheel_loads(car, v, ax, ay).fz
    b = wheel_loads(car, v, ax, -ay).fz
    np.testing.assert_allclose(a[[1, 0, 3, 2]], b, rtol=1e-12, atol=1e-9)


def test_left_fraction_shifts_static_loads():
    car = make_car(mass={"left_fraction": 0.52})
    fz = wheel_loads(car, 0, 0, 0).fz
    assert (fz[0] + fz[2]) / fz.sum() == pytest.approx(0.52)


def test_wheel_lift_reported_not_clipped():
    car = make_car()
    res = wheel_loads(car, 0.0, 0.0, 3.0 * G)
    assert res.fz[0] < 0 and res.lifted[0] and res.any_lift


def test_vectorised_equals_scalar():
    car = make_car()
    rng = np.random.default_rng(1)
    v, ax, ay = rng.uniform(0, 30, 50), rng.uniform(-10, 10, 50), rng.uniform(-20, 20, 50)
    batch = wheel_loads(car, v, ax, ay).fz
    for i in range(50):
        np.testing.assert_allclose(batch[i], wheel_loads(car, v[i], ax[i], ay[i]).fz, rtol=1e-14)


def test_roll_from_springs_equals_given_roll_stiffness():
    """Seed 000 eq. 3.2-3.5: K_phi = t^2 (k MR^2 + 2 k_arb MR_arb^2)/2."""
    t = 1.22
    k, mr, karb = 30000.0, 0.9, 10000.0
    kphi = t * t * (k * mr * mr + 2 * karb * mr * mr) / 2
    a = make_car(suspension={"roll_stiffness_front": None, "spring_rate_front": k, "motion_ratio_front": mr,
                             "arb_rate_front": karb})
    b = make_car(suspension={"roll_stiffness_front": kphi})
    np.testing.assert_allclose(wheel_loads(a, 10, 2, 12).fz, wheel_loads(b, 10, 2, 12).fz, rtol=1e-12)


def test_tire_vertical_stiffness_in_series_reduces_roll_stiffness():
    lm_rigid = load_model(make_car())
    lm_soft = load_model(make_car(tires={"vertical_stiffness": 150000.0}))
    assert lm_soft.roll_front_per_ay > lm_rigid.roll_front_per_ay
    assert math.isclose(float(lm_rigid.roll_front_per_ay), float(lm_rigid.roll_rear_per_ay))


def test_stack_of_floats_equals_the_broadcast_stack():
    from lapsim.vehicle.loads import _stack

    cols = (0.1, 1.0 / 3.0, -2.5e-7, 1234.5)
    fast = _stack(*cols)
    slow = np.stack(np.broadcast_arrays(*[np.asarray(c, dtype=float) for c in cols]), axis=-1)
    assert fast.dtype == slow.dtype and fast.shape == slow.shape and fast.tobytes() == slow.tobytes()
    batch = _stack(np.array([0.1, 0.2]), 1.0, 2.0, 3.0)  # a batch of cars: broadcast
    assert batch.shape == (2, 4) and batch[1].tolist() == [0.2, 1.0, 2.0, 3.0]
