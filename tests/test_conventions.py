"""Issue 17 conventions: printed units of `_per_` keys, braking distance increasing, MMD/handling unconverged
points reported, the straight-ahead MMD point without a radius."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize("key, unit", [
    ("yaw_rate_gain_per_s", "1/s"), ("yaw_rate_gain_sw_per_s", "1/s"),  # printed "s" before
    ("cn_per_deg_steer", "1/deg"), ("cn_per_deg_beta", "1/deg"),
    ("ay_gain_g_per_deg", "g/deg"), ("ay_gain_sw_g_per_deg", "g/deg"), ("steer_rate_deg_per_s", "deg/s"),
    ("understeer_gradient_deg_per_g", "deg/g"), ("roll_stiffness_front_Nm_per_deg", "N·m/deg"),
    ("wheel_rate_front_N_per_m", "N/m"), ("steering_column_deg_per_Nm", "deg/N·m"),
    ("toe_fy_front_deg_per_kN", "deg/kN"), ("toe_mz_front_deg_per_kNm", "deg/kN·m"),
    ("co2_limit_kg_per_100km", "kg/100 km"),
    ("torque_per_pedal_front", ""), ("co2_kg_per_unit", ""),          # no unit denominator: no unit
    ("time_s", "s"), ("ax_mps2", "m/s²"), ("v_mps", "m/s"), ("distance_to_stop_m", "m"), ("cn", ""),
])
def test_unit_of(key, unit):
    from lapsim.cli.common import unit_of

    assert unit_of(key) == unit


def test_step_steer_gain_printed_per_second(capsys):
    from lapsim.cli.common import print_summary

    print_summary({"yaw_rate_gain_per_s": 3.25}, as_json=False)
    assert capsys.readouterr().out.split() == ["yaw_rate_gain_per_s", "3.25", "1/s"]


def test_braking_distance_increases_and_distance_to_stop_is_its_own_column():
    """Constant deceleration (no aero, load-insensitive μ, ideal balance): s(t) = v0·t − a·t²/2 increasing from 0
    to the stopping distance; distance_to_stop_m = distance_m − s_m (before issue 17 s_m held the latter)."""
    import numpy as np

    from lapsim.constants import G
    from lapsim.events.braking import solve
    from longitudinal_cars import F, H, L, MU, closed_car

    v0 = 20.0
    r = solve(closed_car(brakes={"balance_front": F + MU * H / L}), None, {"speed_mps": v0})
    tr, s = r.trace, r.summary
    t, x = tr["t_s"].to_numpy(), tr["s_m"].to_numpy()
    assert x[0] == 0.0 and np.all(np.diff(x) > 0) and x[-1] == pytest.approx(s["distance_m"], rel=1e-12)
    a = MU * G
    np.testing.assert_allclose(x, v0 * t - 0.5 * a * t * t, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(tr["distance_to_stop_m"], s["distance_m"] - x, rtol=0, atol=1e-12)
    assert tr["distance_to_stop_m"].iloc[-1] == 0.0
