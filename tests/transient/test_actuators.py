"""The transient model's drive: one engine through an open centre differential, and the rev limiter's taper
(lapsim/transient/actuators.py).  The bundled losi-5t (one two-stroke, all-wheel drive, torque_split_front 0.35)
runs onto its rev limit within the 75 m straight."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.transient.actuators import REV_BAND, RPM_PER_RAD_S
from lapsim.transient.model import build_vehicle


@pytest.fixture(scope="module")
def losi():
    return load_car("losi-5t")


def test_centre_differential_one_unit(losi):
    """Torque split s_f : 1 − s_f at every wheel-speed state; the unit turns at s_f·ω_f + (1 − s_f)·ω_r."""
    act = build_vehicle(losi).act
    sf = losi.powertrain.torque_split_front
    rng = np.random.default_rng(3)
    omega = rng.uniform(5.0, 100.0, (4, 50))
    t = act.available_drive(omega)
    front, rear = t[0] + t[1], t[2] + t[3]
    assert np.all(front + rear > 0)
    np.testing.assert_allclose(front / (front + rear), sf, rtol=1e-12)
    np.testing.assert_array_equal(t[0], t[1])
    np.testing.assert_array_equal(t[2], t[3])
    # the same torque as the unit alone at the weighted speed
    w_unit = sf * omega[:2].mean(axis=0) + (1 - sf) * omega[2:].mean(axis=0)
    np.testing.assert_allclose(front + rear, act._unit_torque(w_unit) * act.motors, rtol=1e-12)
    # a faster rear axle (wheel spin) raises the unit's speed by (1 − s_f) of its excess only
    base = np.full((4, 1), 60.0)
    spin = base.copy()
    spin[2:] += 10.0
    assert act._unit_torque(np.array([60.0 + (1 - sf) * 10.0])) == pytest.approx(
        act.available_drive(spin).sum() / act.motors)


def test_rev_limiter_taper_is_continuous(losi):
    """Below the rev limit the quasi-steady curve exactly; above it a linear taper to 0 over REV_BAND."""
    act = build_vehicle(losi).act
    pt = act.pt
    n = act.ratios[0]
    w_lim = pt.rev_limit / RPM_PER_RAD_S / n
    w = w_lim * np.array([0.9, 0.999, 1.0, 1.0 + REV_BAND / 2, 1.0 + REV_BAND, 1.1])
    t = act._unit_torque(w) / (n * act.efficiency)
    t_curve = pt.motor_torque(w * n * RPM_PER_RAD_S)
    np.testing.assert_allclose(t[:3], t_curve[:3], rtol=1e-12)
    assert t[3] == pytest.approx(0.5 * pt.motor_torque(pt.rev_limit))
    assert t[4] == 0.0 and t[5] == 0.0


def test_losi_launch_runs_onto_the_limiter(losi):
    """The launch reaches the finish on the rev limit: the wheels turn within the limiter's band, the drive
    torque balancing drag and rolling resistance (it used to stop at t = 3.5 s, the integrator's step collapsing
    at the old torque jump, with the axles as two engines)."""
    from lapsim.events import run_event

    res = run_event("launch", losi)
    v_rev = losi.powertrain.rpm[-1] / RPM_PER_RAD_S / losi.powertrain.gear_ratios[0] * losi.tires_rear.radius
    tr = res.trace
    w_r = np.mean([tr[f"omega_{c}_radps"].iloc[-1] for c in ("fl", "fr", "rl", "rr")]) * losi.tires_rear.radius
    assert v_rev < w_r < v_rev * (1 + REV_BAND)
    assert res.summary["trap_speed_mps"] == pytest.approx(v_rev, rel=REV_BAND)
    assert math.isfinite(res.summary["time_s"]) and res.summary["time_s"] > 0
