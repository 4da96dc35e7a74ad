"""Seed 001 (Singh & Palanivelu 2018) §2.2.2: Milliken moment diagram on a 10 m radius, free-rolling construction
(the paper's bicycle-plus-roll model has no drivetrain).  cars/fsae-combustion.toml is estimated (only the 53 %
rear split is published) and nothing in it is tuned to these figures, so every value here is a prediction: the
tolerances are the honest size of the disagreement, the orderings are the check.  Known difference: lapsim's
four-wheel car is more understeering at R = 10 m (the outer front's induced drag −y·F_X and the aligning moments,
≈ −0.05 and −0.01 in Cn at the trim, which a bicycle model with equal left/right slip angles does not have)."""

from __future__ import annotations

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.constants import G
from lapsim.solvers.mmd import mmd
from lapsim.solvers.steady_state import limit_on_radius, trim

BETA = np.linspace(-8, 8, 17)
STEER = np.linspace(-4, 20, 25)
SEED = {0.47: dict(ay_max=1.62, cn=0.01, ay_trim=1.60), 0.70: dict(ay_max=1.61, cn=-0.03, ay_trim=1.55)}


@pytest.fixture(scope="module")
def free_rolling():
    return {ff: mmd(load_car("fsae-combustion", [f"mass.front_fraction={ff}"]), radius=10.0, beta_deg=BETA,
                    delta_deg=STEER, free_rolling=True).summary for ff in (0.47, 0.70)}


@pytest.mark.parametrize("ff", [0.47, 0.70])
def test_seed001_free_rolling_max_ay(free_rolling, ff):
    # prediction: 1.591 g / 1.574 g vs the paper's 1.62 / 1.61 g (−2 %)
    assert free_rolling[ff]["ay_max_g"] == pytest.approx(SEED[ff]["ay_max"], rel=0.05)


@pytest.mark.parametrize("ff", [0.47, 0.70])
def test_seed001_free_rolling_trim_ay(free_rolling, ff):
    # prediction: 1.447 g / 1.436 g vs 1.60 / 1.55 g (−10 % / −7 %): the estimated car is more understeering
    s = free_rolling[ff]
    assert s["ay_trim_g"] == pytest.approx(SEED[ff]["ay_trim"], rel=0.12)
    assert s["ay_trim_g"] < s["ay_max_g"]


def test_seed001_orderings(free_rolling):
    """The 30 %-rear car is the more understeering one: lower Cn at max Ay, lower Ay at Cn = 0 and lower max Ay."""
    a, b = free_rolling[0.47], free_rolling[0.70]
    assert b["cn_at_ay_max"] < a["cn_at_ay_max"]
    assert b["ay_trim_g"] < a["ay_trim_g"]
    assert b["ay_max_g"] < a["ay_max_g"]
    # known difference, recorded: the four-wheel car is understeering at its max Ay where the paper's is neutral
    assert a["cn_at_ay_max"] < SEED[0.47]["cn"]


def test_seed001_drive_costs_grip_at_10m(free_rolling):
    """Driven (RWD, LSD) the yaw moment of the locked-ish differential and the drive force needed to balance the
    induced drag lower the Cn = 0 limit below the free-rolling one (computed on the exact Cn = 0 branch)."""
    drv = mmd(load_car("fsae-combustion"), radius=10.0, beta_deg=BETA, delta_deg=STEER).summary
    assert drv["ay_cn0_branch_g"] < free_rolling[0.47]["ay_trim_g"]


# ------------------------------------------------------------------------------------------------------------
# Regression: the limit search once took a candidate on which the capped Newton iteration failed (10 iterations,
# stall test, from a distant warm start) as the permanent upper bracket although a trim exists there; every front
# ARB rate then reported ≈ 1.39–1.40 g and the 30 %-rear car 1.02 g.  The search now re-tries such failures by
# continuation from the trim just below before they may bound it (steady_state._multisection / _retry).
# ------------------------------------------------------------------------------------------------------------
def test_limit_on_radius_not_below_an_existing_trim_soft_front_bar():
    car = load_car("fsae-combustion", ["suspension.arb_rate_front=5000"])
    ay = 1.46 * G
    t = trim(car, np.sqrt(ay * 10.0), 10.0, ladder=20)
    assert t.converged                                   # a trim exists at 1.46 g ...
    lim = limit_on_radius(car, np.array([10.0]))
    assert abs(lim.ay[0]) >= ay * (1 - 1e-4)            # ... so the limit cannot be 1.3876 g


def test_limit_on_radius_not_below_an_existing_trim_30pct_rear():
    car = load_car("fsae-combustion", ["mass.front_fraction=0.7"])
    ay = 1.20 * G
    t = trim(car, np.sqrt(ay * 10.0), 10.0, ladder=20)
    assert t.converged
    lim = limit_on_radius(car, np.array([10.0]))
    assert abs(lim.ay[0]) >= ay * (1 - 1e-4)            # reported 1.019 g before the fix


def test_limit_30pct_rear_reaches_the_end_of_the_branch():
    """Trims exist up to 1.230 g (inner rear saturated near κ = 0.13, the LSD from slipping to locked)."""
    lim = limit_on_radius(load_car("fsae-combustion", ["mass.front_fraction=0.7"]), np.array([10.0]))
    assert abs(lim.ay[0]) / G >= 1.22


@pytest.fixture(scope="module")
def arb_limits():
    out = {}
    for k in (5000, 10000, 15000):
        car = load_car("fsae-combustion", [f"suspension.arb_rate_front={k}"])
        out[k] = (car, limit_on_radius(car, np.array([10.0])))
    return out


def test_front_arb_orders_the_limit(arb_limits):
    """A stiffer front bar moves load transfer forward: strictly lower limit (1.469 / 1.407 / 1.389 g)."""
    ay = [abs(arb_limits[k][1].ay[0]) for k in (5000, 10000, 15000)]
    assert ay[0] > ay[1] > ay[2]


@pytest.mark.parametrize("k", [5000, 10000, 15000])
def test_front_arb_limit_is_the_end_of_the_trimmed_branch(arb_limits, k):
    """The reported limit is the end of the branch the fine-ladder continuation follows: a trim 0.5 % below the
    reported speed, none 0.5 % above it.  With the 10 000 N/m bar the branch has two humps (a dense
    pseudo-arclength walk from the start trim: 11.7112 m/s, a dip, then 11.7444 m/s; issue 17, "Branches with
    two humps" in docs/physics-cornering.md): the limit is the higher one, which natural continuation in v, ending
    at the first, cannot reach — so the trim below is taken 0.5 % below (11.686 m/s, below the first hump)."""
    car, lim = arb_limits[k]
    v = float(lim.v[0])
    assert trim(car, v * 0.995, 10.0, ladder=40).converged
    assert not trim(car, v * 1.005, 10.0, ladder=40).converged
    if k == 10000:
        assert abs(v / 11.74439 - 1.0) < 1e-5, v
