"""GGV from the vehicle model: closed forms through the full model, edge consistency, mesh convergence, symmetry,
cache, properties."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cornering_cars import closed_form_dict, merge
from lapsim.config.loader import car_from_dict, load_car
from lapsim.constants import G
from lapsim.solvers.ggv import build_ggv, car_ggv, top_speed, trimmed_lateral_limit
from lapsim.vehicle.combined import combined_envelope
from lapsim.solvers.qss import GGVGrid, solve_qss
from lapsim.track import load_track
from track_helpers import segments
from lapsim.vehicle.brakes import brake_model

MU = 1.4


def closed_form_car(**extra):
    """The closed-form car (tests/cornering_cars.py) with Ackermann steering (it trims on tight radii too)."""
    return car_from_dict(closed_form_dict(steering={"ackermann": 1.0}, **extra))


@pytest.fixture(scope="module")
def fst05e():
    return load_car("fst05e")


@pytest.fixture(scope="module")
def fst05e_ggv(fst05e):
    return car_ggv(fst05e)


# --------------------------------------------------------------------------------------------------------------
# closed forms through the full vehicle-model GGV
# --------------------------------------------------------------------------------------------------------------
def test_closed_circle_r60_through_vehicle_ggv():
    car = closed_form_car()
    ggv = car_ggv(car)
    radius = 60.0
    r = solve_qss(segments("closed", (radius, 360.0, "left")), ggv)
    t_hand = 2 * math.pi * radius / math.sqrt(MU * G * radius)
    assert abs(r.time / t_hand - 1) < 1e-3
    # the cornering limit holds its speed: ax_max(v, ay_max(v)) >= 0 everywhere on the grid
    assert np.all(ggv.ax_max_table[:, -1] >= 0.0)


def _awd_car(tv=False):
    d = closed_form_dict(drive="all", layout="per_wheel", steering={"ackermann": 1.0},
                         powertrain={"torque_vectoring": tv, "rpm": [0.0, 60000.0], "torque": [400.0, 400.0]},
                         tires={"wheel_inertia": 0.0})
    beta_star = 0.47 + MU * 0.01 / 1.55  # ideal balance f + mu h / l (brakes module docstring)
    d["brakes"] = {"balance_front": beta_star}
    return car_from_dict(d)


@pytest.mark.parametrize("mesh", [0.5, 0.1])
def test_straight_hairpin_straight_awd_ideal_balance(mesh):
    """All-wheel drive with the ideal split (not torque-limited) gives a = mu g on the straights, brakes at the
    ideal balance give mu g of braking; the hairpin speed is the model's own limit on R = 5 m (limit_on_radius,
    the issue's alternative to torque vectoring, whose per-speed SLSQP trim costs seconds).  The grid holds that
    speed as a node (the envelope is otherwise flat in v: no aero, no drag)."""
    from lapsim.solvers.steady_state import limit_on_radius

    car = _awd_car()
    l1, radius, l2 = 60.0, 5.0, 60.0
    vh = float(limit_on_radius(car, np.array([radius]), np.array([1.0])).v[0])
    ggv = car_ggv(car, speeds=[3.0, vh, 50.0])
    # lateral_limit (searched on curvature at v) and limit_on_radius (searched on v at R) agree to ~0.2 %
    assert abs(ggv.ay_max(vh) * radius / vh ** 2 - 1) < 3e-3
    assert np.allclose(ggv.ax_max_table[:, 0], MU * G, rtol=1e-9)
    assert np.allclose(ggv.ax_min_table[:, 0], -MU * G, rtol=1e-9)
    a = b = MU * G
    c = segments("open", l1, (radius, 180.0, "left"), l2, mesh=mesh)
    r = solve_qss(c, ggv)
    for _ in range(50):  # the envelope's own limit on R: v = sqrt(R ay_max(v))
        vh = math.sqrt(float(ggv.ay_max(vh)) * radius)
    vp = math.sqrt((l1 + vh * vh / (2 * b)) / (1 / (2 * a) + 1 / (2 * b)))
    t_hand = vp / a + (vp - vh) / b + math.pi * radius / vh + (math.sqrt(vh * vh + 2 * a * l2) - vh) / a
    assert abs(r.time / t_hand - 1) < 1e-3


def test_ideal_balance_matches_brake_model():
    car = _awd_car()
    beta, d = brake_model(car).ideal(np.array([10.0]))
    assert abs(beta[0] - car.brakes.balance_front) < 1e-9
    assert abs(d[0] / (MU * G) - 1) < 1e-9


# --------------------------------------------------------------------------------------------------------------
# the real vehicle GGV
# --------------------------------------------------------------------------------------------------------------
def test_default_grid_and_edge(fst05e, fst05e_ggv):
    g = fst05e_ggv
    assert isinstance(g, GGVGrid)
    assert g.speed.size >= 20 and g.levels.size == 21    # 20 base speeds + the refinement's nodes
    assert g.speed[0] == 3.0 and abs(g.v_top - top_speed(fst05e)) < 1e-9
    assert np.all(g.ax_max_table[:, -1] >= 0.0)      # holds speed at the lateral limit
    assert np.all(g.ax_min_table <= 0.0)
    assert np.all(np.diff(g.ax_max_table, axis=1) <= 1e-9)   # less drive with more lateral
    assert np.all(np.diff(g.ax_min_table, axis=1) >= -1e-9)  # less braking with more lateral
    assert g.ay_max_table[-1] > g.ay_max_table[0]   # downforce
    # ay_max is the trimmed four-wheel limit
    sp = g.speed[[5, 20]]
    assert np.allclose(trimmed_lateral_limit(fst05e, sp), g.ay_max_table[[5, 20]], rtol=1e-9)
    # straight line: the point-mass row at ay = 0 is the straight-line model
    from lapsim.vehicle.powertrain import longitudinal
    assert np.allclose(g.ax_max_table[:-1, 0], longitudinal(fst05e).ax_max(g.speed[:-1]), rtol=1e-6, atol=1e-9)
    assert np.allclose(g.ax_min_table[:, 0], -brake_model(fst05e).decel(g.speed), rtol=1e-6)


def test_cache_per_car(fst05e, fst05e_ggv):
    assert car_ggv(fst05e) is fst05e_ggv
    other = load_car("fst05e", ["aero.cl_a=2.0"])
    assert other.sha256() != fst05e.sha256()
    # a variant is a different envelope (built on a small grid to stay fast)
    g2 = car_ggv(other, n_speeds=4)
    assert g2.ay_max_table[-1] < fst05e_ggv.ay_max(g2.speed[-1])


def test_asymmetric_car_takes_the_smaller_direction():
    d = merge(closed_form_dict(steering={"ackermann": 1.0}), {"mass": {"left_fraction": 0.53}})
    car = car_from_dict(d)
    sp = np.array([8.0, 20.0])
    from lapsim.solvers.steady_state import lateral_limit
    both = np.minimum(np.abs(lateral_limit(car, sp, 1)), np.abs(lateral_limit(car, sp, -1)))
    assert np.allclose(trimmed_lateral_limit(car, sp), both, rtol=1e-12)


def test_combined_point_mass_closed_form():
    """Load-insensitive tires, no drag, all-wheel drive with the ideal split: the drive force is the sum of the
    axles' ellipses, m a = mu [sqrt(F_f(a)^2 - (m ay b/l / mu)^2) + sqrt(F_r(a)^2 - (m ay a/l / mu)^2)] with the
    axle loads F_f = m g f - m a h/l, F_r = m g (1 - f) + m a h/l (a fixed point, solved here by iteration).
    Torque vectoring, so each axle delivers P_left + P_right (the small lateral transfer does not cost)."""
    car = _awd_car(tv=True)
    env = combined_envelope(car)
    m, f, h, l = 250.0, 0.47, 0.01, 1.55
    for r in (0.0, 0.3, 0.6, 0.9):
        ay = r * MU * G
        a = 0.0
        for _ in range(100):
            ff, fr = m * G * f - m * a * h / l, m * G * (1 - f) + m * a * h / l
            a = MU * (math.sqrt(ff ** 2 - (m * ay * f / MU) ** 2) + math.sqrt(fr ** 2 - (m * ay * (1 - f) / MU) ** 2)) / m
        assert abs(float(env.ax_max(12.0, ay)) / a - 1) < 1e-6
    ax_min = env.ax_min(np.full(4, 12.0), np.array([0.0, 0.3, 0.6, 0.9]) * MU * G)
    assert np.all(np.diff(ax_min) > 0) and abs(ax_min[0] / (MU * G) + 1) < 1e-9
    assert abs(env.ay_pm(np.array([12.0]))[0] / (MU * G) - 1) < 1e-6


# --------------------------------------------------------------------------------------------------------------
# mesh convergence and symmetry with the real vehicle GGV
# --------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("track", ["autocross", "conemap-example"])
def test_mesh_convergence(fst05e_ggv, track):
    t05 = solve_qss(load_track(track, mesh=0.5), fst05e_ggv).time
    t01 = solve_qss(load_track(track, mesh=0.1), fst05e_ggv).time
    assert abs(t05 / t01 - 1) < 2e-3


@pytest.mark.parametrize("track", ["autocross", "conemap-example"])
def test_mirrored_track_same_time(fst05e_ggv, track):
    c = load_track(track)
    t0 = solve_qss(c, fst05e_ggv).time
    t1 = solve_qss(c.mirrored(), fst05e_ggv).time
    assert abs(t1 / t0 - 1) < 1e-6


def test_long_format(fst05e_ggv):
    cols = fst05e_ggv.as_long()
    assert set(cols) == {"speed_mps", "ay_mps2", "ax_max_mps2", "ax_min_mps2"}
    assert cols["speed_mps"].size == fst05e_ggv.speed.size * 21


# --------------------------------------------------------------------------------------------------------------
# properties
# --------------------------------------------------------------------------------------------------------------
_HAIRPINS = None


def _short_track():
    global _HAIRPINS
    if _HAIRPINS is None:
        _HAIRPINS = segments("open", 30.0, (8.0, 180.0, "left"), 30.0, (15.0, 90.0, "right"), 20.0, mesh=1.0)
    return _HAIRPINS


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mu=st.floats(1.0, 1.7), gain=st.floats(0.02, 0.3))
def test_more_grip_never_slower(mu, gain):
    d0 = closed_form_dict(mu=mu, steering={"ackermann": 1.0})
    d1 = closed_form_dict(mu=mu + gain, steering={"ackermann": 1.0})
    t0 = solve_qss(_short_track(), build_ggv(car_from_dict(d0), n_speeds=6)).time
    t1 = solve_qss(_short_track(), build_ggv(car_from_dict(d1), n_speeds=6)).time
    assert t1 <= t0 * (1 + 1e-9)


def test_ggv_batch_stacked_equals_single_builds():
    """ggv_batch solves the trimmed limits of a chunk's cars in one stacked search (cars sharing the tire
    objects, an asymmetric car in both directions): every GGV equals its single build_ggv within 1e-9
    relative, for two different chunk compositions."""
    from lapsim.solvers.ggv import clear_cache, ggv_batch

    cars = [load_car("fst05e", [f"aero.cl_a={cl}", f"mass.front_fraction={f}", f"mass.left_fraction={lf}"])
            for cl, f, lf in ((2.8, 0.45, 0.5), (3.6, 0.48, 0.5), (3.2, 0.46, 0.52))]
    single = [build_ggv(c) for c in cars]

    def same(a, b):
        for name in ("speed", "ay_max_table", "ax_max_table", "ax_min_table"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-12)

    clear_cache()
    for s, b in zip(single, ggv_batch(cars)):
        same(s, b)
    clear_cache()
    for s, b in zip([single[2], single[0], single[2]], ggv_batch([cars[2], cars[0], cars[2]])):
        same(s, b)
    clear_cache()
