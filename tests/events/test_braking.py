"""Braking event: closed forms at fixed balance, ideal balance, convergence, hydraulic limit (issue 5)."""

import math

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.constants import G
from lapsim.events import run_event
from lapsim.events.braking import solve
from lapsim.vehicle.brakes import ax_min, brake_model
from longitudinal_cars import F, H, L, MU, closed_car

V0 = 100 / 3.6


@pytest.mark.parametrize("beta", [0.45, 0.55, 0.65, F + MU * H / L, 0.8, 0.9])
def test_fixed_balance_closed_form(beta):
    a = min(MU * G * F / (beta - MU * H / L), MU * G * (1 - F) / (1 - beta + MU * H / L))
    r = solve(closed_car(brakes={"balance_front": beta}), None, {})
    s = r.summary
    assert s["decel_peak_g"] * G == pytest.approx(a, rel=1e-3)
    assert s["decel_mean_g"] * G == pytest.approx(a, rel=1e-3)
    assert s["distance_m"] == pytest.approx(V0 ** 2 / (2 * a), rel=1e-3)
    assert s["time_s"] == pytest.approx(V0 / a, rel=1e-3)
    assert s["ideal_balance_front"] == pytest.approx(F + MU * H / L, rel=1e-3)
    assert s["decel_ideal_start_g"] == pytest.approx(MU, rel=1e-3)
    front_first = MU * G * F / (beta - MU * H / L) <= MU * G * (1 - F) / (1 - beta + MU * H / L)
    if abs(beta - (F + MU * H / L)) > 1e-6:
        assert s["limiting_axle"] == ("front" if front_first else "rear")


def test_ideal_balance_gives_mu_g():
    beta = F + MU * H / L
    assert -ax_min(closed_car(brakes={"balance_front": beta}), 20.0) == pytest.approx(MU * G, rel=1e-9)


def test_load_transfer_consistent_to_1e_6():
    car = load_car("fst05e")
    bm = brake_model(car)
    st = bm.state(np.array([V0]))
    d = st.decel[0]
    # the loads used are those of the solved deceleration, and the binding axle is exactly at its limit
    fz = bm.lon.loads(V0, -d)
    pf, pr = bm._caps(fz)
    b = st.brake_force[0]
    lim = {0: bm.beta * b - pf - bm.m_wf * d, 1: (1 - bm.beta) * b - pr - bm.m_wr * d}[int(st.limit[0])]
    assert abs(lim) / b < 1e-6
    # force balance
    assert bm.m * d + (bm.m_wf + bm.m_wr) * d == pytest.approx(b + st.drag[0] + st.rolling[0], rel=1e-9)


def test_aero_raises_decel_and_moves_ideal_balance():
    r = run_event("braking", load_car("fst05e"))
    s = r.summary
    assert s["decel_peak_g"] > s["decel_low_speed_g"]  # downforce and drag help at speed
    assert s["time_s"] > 0 and s["distance_m"] > 0
    assert 1.5 < s["decel_peak_g"] < 3.0  # seed 000: "almost 3 G" peak
    # rearward aero balance (0.45 < static 0.47 + transfer) moves the ideal balance rearwards at speed
    assert s["ideal_balance_front"] < s["ideal_balance_low_speed_front"]
    tr = r.trace
    assert tr["v_mps"].iloc[0] == pytest.approx(V0) and tr["v_mps"].iloc[-1] == 0.0
    assert np.all(np.diff(tr["t_s"]) > 0)


def test_speed_option_and_integration_converged():
    car = load_car("fst05e")
    a = solve(car, None, {"speed_mps": 30.0})
    b = solve(car, None, {"speed_mps": 30.0, "n_points": 1001})
    assert abs(a.summary["time_s"] - b.summary["time_s"]) < 1e-5
    assert abs(a.summary["distance_m"] - b.summary["distance_m"]) < 1e-4


def test_hydraulic_limit():
    chain = {"pedal_ratio": 4.0, "balance_bar_front": 0.5, "master_cylinder_diameter_front": 0.0159,
             "master_cylinder_diameter_rear": 0.0191, "caliper_piston_diameter_front": 0.025,
             "caliper_piston_diameter_rear": 0.025, "pad_mu_front": 0.45, "pad_mu_rear": 0.45,
             "rotor_radius_front": 0.09, "rotor_radius_rear": 0.08}
    strong = solve(closed_car(brakes=chain), None, {}).summary
    weak = solve(closed_car(brakes={**chain, "pedal_force_max": 300.0}), None, {}).summary
    assert weak["limiting_axle"] == "hydraulic"
    # B_max = F_P·PR·Σ_j bar_j/A_MC,j·2·A_C,j·2·μ_pad·R_j / r, and m·d = B_max (no aero/rr/inertia)
    a_mc = lambda d: math.pi * d * d / 4  # noqa: E731
    bmax = 0.0
    for share, mc, rr in ((0.5, 0.0159, 0.09), (0.5, 0.0191, 0.08)):
        bmax += 300.0 * 4.0 * share / a_mc(mc) * 2 * a_mc(0.025) * 2 * 0.45 * rr / 0.25
    assert weak["decel_peak_g"] * G == pytest.approx(bmax / 300.0, rel=1e-9)
    assert strong["limiting_axle"] in ("front", "rear")


def test_solve_batch_equals_solve():
    from lapsim.events.braking import solve_batch

    cars = [load_car("fst05e"), load_car("fsae-combustion"), load_car("fst05e", ["brakes.balance_front=0.7"]),
            closed_car(brakes={"balance_front": 0.6})]
    for car, rb in zip(cars, solve_batch(cars, None, {"speed_mps": 25.0})):
        r1 = solve(car, None, {"speed_mps": 25.0})
        assert rb.summary == r1.summary
        assert rb.trace.equals(r1.trace)
