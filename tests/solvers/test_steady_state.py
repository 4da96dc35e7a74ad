"""Acceptance tests of the four-wheel steady-state cornering model (issue 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from cornering_cars import car, closed_form_dict, mf_dict, realistic_dict
from cornering_derivation import limit_ratio
from lapsim.constants import G
from lapsim.solvers.steady_state import CorneringModel, lateral_limit, limit_on_radius, trim
from lapsim.vehicle.loads import load_model

MU = 1.4


def _limit(d, R, direction=1.0):
    r = limit_on_radius(car(d), np.array([R]), np.array([direction]))
    return r


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_closed_form_r60_no_aero(direction):
    r = _limit(closed_form_dict(), 60.0, direction)
    assert abs(abs(r.ay[0]) / (MU * G) - 1.0) < 1e-3


def test_closed_form_r60_downforce():
    d = closed_form_dict(cl_a=1.0)  # balance_front = front_fraction = 0.47, cd_a = 0
    c = car(d)
    r = limit_on_radius(c, np.array([60.0]), np.array([1.0]))
    m, rho, R = 250.0, 1.225, 60.0
    v = math.sqrt(MU * m * G * R / (m - MU * rho * 1.0 * R / 2))
    assert abs(r.v[0] / v - 1.0) < 1e-3


@pytest.mark.parametrize("drive,layout,mode", [("rear", "per_wheel", "equal"), ("front", "per_wheel", "equal"),
                                               ("all", "central", "ideal")])
def test_skidpad_radius_loss_matches_derivation(drive, layout, mode):
    """At 9.125 m the trimmed car stays below μ·g: the aligned-wheel derivation (tests/cornering_derivation.py,
    docs/physics-cornering.md) is the configuration with every wheel heading along its velocity; the model may
    do slightly better by sliding saturated wheels (finite peak slips), never better than the bicycle bound."""
    R = 9.125
    d = closed_form_dict(drive=drive, layout=layout, steering={"ackermann": 1.0})
    c = car(d)
    m = CorneringModel(c)
    sim = _limit(d, R).ay[0] / (MU * G)
    ay = sim * MU * G
    for _ in range(3):
        fz = load_model(c).loads(math.sqrt(ay * R), 0.0, ay)
        ay = limit_ratio(m.a, m.b, m.tf, m.tr, fz, MU, R, drive=drive, mode=mode, ideal_share=0.47) \
            * MU * fz.sum() / m.m
    derived = ay / (MU * G)
    bicycle = R / math.sqrt(R * R + m.a * m.b)
    assert 0.003 < 1.0 - derived < 0.012          # the 4-wheel loss is real, ≈ 0.9 %
    assert derived - 2e-4 <= sim <= derived + 3.5e-3
    assert sim < bicycle


def test_awd_torque_vectoring_reaches_mu_g():
    d = closed_form_dict(drive="all", layout="per_wheel", steering={"ackermann": 1.0},
                         powertrain={"torque_vectoring": True})
    r = _limit(d, 9.125)
    assert abs(r.ay[0] / (MU * G) - 1.0) < 1e-3


def test_rwd_torque_vectoring_beats_equal_torque():
    base = _limit(closed_form_dict(steering={"ackermann": 1.0}), 9.125).ay[0]
    tv = _limit(closed_form_dict(steering={"ackermann": 1.0}, powertrain={"torque_vectoring": True}), 9.125).ay[0]
    assert tv > base * (1 + 1e-4)


def test_left_equals_right_for_symmetric_mf_car():
    r = limit_on_radius(car(mf_dict()), np.array([9.125, 9.125]), np.array([-1.0, 1.0]))
    assert abs(r.v[0] / r.v[1] - 1.0) < 1e-6
    np.testing.assert_allclose(r.channels["fz"][0], r.channels["fz"][1][[1, 0, 3, 2]], rtol=1e-5)


def test_left_fraction_gives_different_laps():
    r = limit_on_radius(car(mf_dict(mass={"left_fraction": 0.53})), np.array([9.125, 9.125]),
                        np.array([-1.0, 1.0]))
    assert abs(r.v[0] / r.v[1] - 1.0) > 1e-3


def test_batch_composition_does_not_change_results():
    c = car(mf_dict())
    alone = limit_on_radius(c, np.array([9.125]), np.array([1.0]))
    batch = limit_on_radius(c, np.array([15.0, 9.125, 30.0, 9.125]), np.array([1.0, 1.0, -1.0, -1.0]))
    assert abs(batch.v[1] / alone.v[0] - 1.0) < 1e-9
    np.testing.assert_allclose(batch.x[1], alone.x[0], rtol=1e-7, atol=1e-12)


def test_trim_is_converged_and_never_silent_above_the_limit():
    c = car(mf_dict())
    lim = limit_on_radius(c, np.array([9.125]), np.array([1.0])).v[0]
    r = trim(c, np.array([0.6 * lim, 0.9 * lim, 1.05 * lim]), 9.125, 1.0)
    assert r.converged.tolist() == [True, True, False]
    m = CorneringModel(c)
    res = m.trim_residuals(r.x[:2], r.v[:2], r.c[:2])
    assert np.max(np.abs(res)) < 1e-9


def _mirror_check(d, v, R, beta, delta, k):
    m = CorneringModel(car(d))
    kap = np.array([0.0, 0.0, k, 0.5 * k])
    a = m.evaluate(np.array(v), np.array(1 / R), np.array(beta), np.array(delta), kap)
    b = m.evaluate(np.array(v), np.array(-1 / R), np.array(-beta), np.array(-delta), kap[[1, 0, 3, 2]])
    scale = m.mg
    assert abs(a["f_t"] - b["f_t"]) < 1e-8 * scale
    assert abs(a["f_n"] + b["f_n"]) < 1e-8 * scale
    assert abs(a["m_z"] + b["m_z"]) < 1e-8 * scale * m.l


@settings(max_examples=25, deadline=None)
@given(v=st.floats(3.0, 25.0), R=st.floats(5.0, 100.0), beta=st.floats(-0.1, 0.1), delta=st.floats(-0.3, 0.3),
       k=st.floats(-0.05, 0.05))
def test_mirror_symmetry_friction(v, R, beta, delta, k):
    _mirror_check(realistic_dict(steering={"ackermann": 0.6}, suspension={"roll_camber_front": 0.5}),
                  v, R, beta, delta, k)


@settings(max_examples=15, deadline=None)
@given(v=st.floats(3.0, 25.0), R=st.floats(5.0, 100.0), beta=st.floats(-0.1, 0.1), delta=st.floats(-0.3, 0.3),
       k=st.floats(-0.05, 0.05))
def test_mirror_symmetry_mf(v, R, beta, delta, k):
    _mirror_check(mf_dict(steering={"ackermann": 0.6}, suspension={"roll_camber_front": 0.5, "toe_front_deg": -0.2}),
                  v, R, beta, delta, k)


def test_differentials_order_on_skidpad():
    """Open/equal torque ≥ limited slip ≥ locked for a RWD car on the skid pad (the LSD pushes the inner wheel)."""
    lims = {}
    for diff, extra in (("open", {}), ("limited_slip", {"lsd_bias_ratio": 2.0, "lsd_preload": 10.0}),
                        ("locked", {})):
        d = mf_dict(powertrain={"layout": "central", "motors": 1, "differential": diff, **extra})
        lims[diff] = _limit(d, 9.125).v[0]
    assert lims["open"] >= lims["limited_slip"] - 1e-6 >= lims["locked"] - 2e-6


def test_roll_camber_changes_the_limit():
    base = _limit(mf_dict(), 9.125).v[0]
    out = _limit(mf_dict(suspension={"roll_camber_front": 0.8, "roll_camber_rear": 0.8}), 9.125).v[0]
    assert out < base  # wheels leaning out of the turn lose camber grip


def test_lateral_limit_batched_over_speeds():
    c = car(mf_dict())
    v = np.linspace(8.0, 30.0, 6)
    ay = lateral_limit(c, v)
    assert ay.shape == v.shape and np.all(np.isfinite(ay))
    assert ay[-1] > ay[0]  # downforce
    # each value is the limit on its own radius R = v²/ay
    r = limit_on_radius(c, np.array([v[3] ** 2 / ay[3]]), np.array([1.0]))
    assert abs(r.v[0] / v[3] - 1.0) < 1e-4
    # independent of the batch
    assert abs(lateral_limit(c, v[3:4])[0] / ay[3] - 1.0) < 1e-9


def test_seed000_fst05e_skidpad_ay():
    """Seed 000 Table 6.1: 1.796 g at 45 km/h (R = v²/ay ≈ 8.87 m); tuned scalar: tires.lambda_mu_y."""
    from lapsim.config.loader import load_car

    c = load_car("fst05e")
    r = limit_on_radius(c, np.array([8.87]), np.array([1.0]))
    assert abs(r.ay[0] / G / 1.796 - 1.0) < 0.03


def test_parallel_steer_closed_form_trims_on_a_tight_radius():
    """Parallel steer (ackermann = 0) on R = 8 m: the fronts' geometric slip angles differ by ≈ 1.6°, far past the
    0.3° peak slip; the trim exists (outer front past its peak, inner in its linear range) and must be found."""
    r = _limit(closed_form_dict(), 8.0)
    assert r.converged.all()
    assert 0.9 < abs(r.ay[0]) / (MU * G) < 1.0


def test_lateral_limit_smooth_in_speed_closed_form_ackermann():
    """ay_max(v) of the closed-form car with full Ackermann has no dip (> 2 % between neighbours) on a 30-speed
    grid: once 0.785 μg near 6.8 m/s (a false failure of the limit search) between 0.93 and 0.97 μg."""
    ay = lateral_limit(car(closed_form_dict(steering={"ackermann": 1.0})), np.linspace(3.0, 30.0, 30))
    assert np.all(ay[1:] >= 0.98 * ay[:-1])


def test_limit_on_radius_agrees_with_lateral_limit_fst05e():
    """Both searches find the same limit (R = 5 m: the speed search and the curvature search at that speed)."""
    from lapsim.config.loader import load_car

    c = load_car("fst05e")
    r = limit_on_radius(c, np.array([5.0]), np.array([1.0]))
    ay = lateral_limit(c, r.v)
    assert abs(ay[0] / abs(r.ay[0]) - 1.0) < 1e-4


def test_lateral_limit_retries_larger_minimum_radii():
    """The parallel-steer closed-form car has no trim on R_MIN = 3 m (fronts 11° apart geometrically, 0.3° peak
    slip): lateral_limit itself retries on 6, 12, 25 m and returns the envelope."""
    ay = lateral_limit(car(closed_form_dict()), np.array([5.0, 15.0, 30.0]))
    assert np.all(np.isfinite(ay)) and np.all(ay > 0.8 * MU * G) and np.all(ay < MU * G)


def test_stacked_lateral_limit_equals_single_cars():
    """Several cars sharing the tire object in one stacked lateral_limit (per-car speed grids, per-car
    directions): each car's row equals its single call within 1e-9 relative, whatever the stack's composition;
    detail=True too."""
    cars = [car(mf_dict(mass={"front_fraction": ff}, aero={"cl_a": cl})) for ff, cl in
            ((0.44, 2.5), (0.50, 3.5), (0.47, 1.0))]
    models = [CorneringModel(c) for c in cars]
    assert len({m.group_key() for m in models}) == 1
    speeds = [np.linspace(3.0, 25.0, 7), np.linspace(4.0, 31.0, 9), np.array([12.0, 20.0])]
    dirs = [1.0, -1.0, 1.0]
    single = [lateral_limit(m, v, direction=d) for m, v, d in zip(models, speeds, dirs)]
    stacked = lateral_limit(CorneringModel.stacked(models), speeds, direction=dirs)
    assert len(stacked) == 3
    for s, b in zip(single, stacked):
        np.testing.assert_allclose(b, s, rtol=1e-9, atol=0)
    # another composition: a subset, reordered, one car twice
    other = lateral_limit(CorneringModel.stacked([models[2], models[0], models[2]]),
                          [speeds[2], speeds[0], speeds[2]], direction=[dirs[2], dirs[0], dirs[2]])
    for s, b in zip([single[2], single[0], single[2]], other):
        np.testing.assert_allclose(b, s, rtol=1e-9, atol=0)
    det = lateral_limit(CorneringModel.stacked(models), speeds, direction=dirs, detail=True)
    one = lateral_limit(models[1], speeds[1], direction=dirs[1], detail=True)
    np.testing.assert_allclose(det[1].v, one.v, rtol=1e-9)
    np.testing.assert_allclose(det[1].c, one.c, rtol=1e-9)
    np.testing.assert_allclose(det[1].channels["fz"], one.channels["fz"], rtol=1e-9)
    assert list(det[1].limit) == list(one.limit)


def test_stacked_lateral_limit_splits_a_group_with_a_car_needing_the_ladder():
    """A car without a trim on R_MIN (parallel steer, 0.3° peak slip) in a stack with one that has: the group is
    split and each car gets its single result (the first via R_MIN_LADDER); errors=True puts a failing car's
    exception in its place."""
    ok = CorneringModel(car(closed_form_dict(steering={"ackermann": 1.0})))
    lad = CorneringModel(car(closed_form_dict()))
    lad.tire_f, lad.tire_r = ok.tire_f, ok.tire_r   # equal friction tires: share the objects to stack them
    v = np.array([5.0, 15.0, 30.0])
    single = [lateral_limit(m, v) for m in (ok, lad)]
    stacked = lateral_limit(CorneringModel.stacked([ok, lad, ok]), [v, v, v])
    for s, b in zip([single[0], single[1], single[0]], stacked):
        np.testing.assert_allclose(b, s, rtol=1e-9, atol=0)
    bad = lateral_limit(CorneringModel.stacked([ok, lad]), [v, np.array([-1.0])], errors=True)
    np.testing.assert_allclose(bad[0], single[0], rtol=1e-9, atol=0)
    assert isinstance(bad[1], Exception)
