"""Milliken moment diagram (issue 4; seed 001 §2.2.2)."""

from __future__ import annotations

import numpy as np
import pytest

from cornering_cars import car, mf_dict
from lapsim.solvers.mmd import mmd
from lapsim.solvers.steady_state import CorneringModel


def test_mmd_constant_radius_consistent_and_cn0_is_trim():
    c = car(mf_dict())
    r = mmd(c, radius=10.0, beta_deg=np.linspace(-4, 4, 9), delta_deg=np.linspace(0, 16, 9))
    ok = r.converged
    assert ok.mean() > 0.5
    # every point: the normal force matches m v²/R
    np.testing.assert_allclose(r.ay_g[ok], (r.v[ok] ** 2 / 10.0) / 9.80665, rtol=1e-7)
    s = r.summary
    assert s["ay_max_g"] >= s["ay_trim_g"] - 1e-6
    assert s["ay_cn0_grid_g"] == pytest.approx(s["ay_trim_g"], rel=0.03)
    assert s["cn_per_deg_steer"] > 0


def test_mmd_constant_speed():
    c = car(mf_dict())
    r = mmd(c, speed=12.0, beta_deg=np.linspace(-3, 3, 7), delta_deg=np.linspace(-2, 14, 9))
    ok = r.converged
    np.testing.assert_allclose(r.ay_g[ok], 12.0 ** 2 * r.c[ok] / 9.80665, rtol=1e-7, atol=1e-9)
    assert r.summary["cn_per_deg_steer"] > 0


def test_seed001_weight_distribution_ordering():
    """Seed 001: the 30 %-rear car is the more understeering one (Cn at max Ay lower) and reaches a lower Ay at
    Cn = 0 than the 53 %-rear car; on the fsae-combustion car (RWD, so also traction-limited at 30 % rear)."""
    from lapsim.config.loader import load_car

    out = {}
    for ff in (0.47, 0.70):
        r = mmd(load_car("fsae-combustion", [f"mass.front_fraction={ff}"]), radius=10.0,
                beta_deg=np.linspace(-6, 6, 7), delta_deg=np.linspace(-4, 20, 9))
        out[ff] = r.summary
    assert out[0.70]["cn_at_ay_max"] < out[0.47]["cn_at_ay_max"]
    assert out[0.70]["ay_trim_g"] < out[0.47]["ay_trim_g"]
    assert out[0.70]["ay_max_g"] < out[0.47]["ay_max_g"]
