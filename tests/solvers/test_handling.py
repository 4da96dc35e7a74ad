"""Handling diagram (issue 4; seed 002 orderings) and compliance."""

from __future__ import annotations

import numpy as np
import pytest

from cornering_cars import car, mf_dict, realistic_dict
from lapsim.config.loader import load_car
from lapsim.solvers.handling import handling
from lapsim.solvers.steady_state import CorneringModel, limit_on_radius, trim


def test_linear_understeer_gradient_matches_bicycle_formula():
    """K = (m_f/C_f − m_r/C_r)·g with the axle cornering stiffnesses (Gillespie eq. 6.15): low-load-transfer car."""
    d = realistic_dict(mass={"cg_height": 0.05, "unsprung_front": 0.0, "unsprung_rear": 0.0},
                       aero={"cl_a": 0.0, "cd_a": 0.0}, tires={"rolling_resistance": 0.0, "load_sensitivity": 0.0})
    c = car(d)
    r = handling(c, radius=40.0, n=12, linear_g=0.3)
    m = CorneringModel(c)
    fz = m.lm.c0
    cs_f = 2 * m.tire_f.cornering_stiffness(fz[0])
    cs_r = 2 * m.tire_r.cornering_stiffness(fz[2])
    mf, mr = m.m * m.b / m.l, m.m * m.a / m.l
    k = np.degrees((mf / cs_f - mr / cs_r) * 9.80665)
    assert r.summary["understeer_gradient_deg_per_g"] == pytest.approx(k, abs=0.05)


def test_seed002_stiffer_front_more_understeer_and_no_arb_more_roll():
    base = handling(load_car("losi-5t"), speed=8.33, n=10).summary
    stiff = handling(load_car("losi-5t", ["suspension.spring_rate_front=3634"]), speed=8.33, n=10).summary
    no_arb = handling(load_car("losi-5t", ["suspension.arb_rate_front=0", "suspension.arb_rate_rear=0"]),
                      speed=8.33, n=10).summary
    assert stiff["understeer_gradient_deg_per_g"] > base["understeer_gradient_deg_per_g"]
    assert stiff["ay_max_g"] < base["ay_max_g"]
    ratio = no_arb["roll_gradient_deg_per_g"] / base["roll_gradient_deg_per_g"]
    # the roll gradient scales with 1/roll stiffness: (K_springs + K_bar)/K_springs for the car file's estimated
    # bar (seed 002's "almost double" needs a bar as stiff as the springs in roll, ≈ 900 N/m — not published)
    from lapsim.vehicle.suspension import axle_rates
    c = load_car("losi-5t")
    cn = load_car("losi-5t", ["suspension.arb_rate_front=0", "suspension.arb_rate_rear=0"])
    k = sum(axle_rates(c, a).roll_stiffness for a in ("front", "rear"))
    kn = sum(axle_rates(cn, a).roll_stiffness for a in ("front", "rear"))
    assert ratio == pytest.approx(k / kn, rel=0.02)
    assert ratio > 1.3
    doubled = handling(load_car("losi-5t", ["suspension.arb_rate_front=900", "suspension.arb_rate_rear=900"]),
                       speed=8.33, n=10).summary
    assert no_arb["roll_gradient_deg_per_g"] / doubled["roll_gradient_deg_per_g"] == pytest.approx(2.0, rel=0.1)


def test_compliance_off_is_exactly_rigid_and_on_changes_the_trim():
    rigid = car(mf_dict())
    zeros = car(mf_dict(compliance={"toe_fy_front_deg_per_kN": 0.0, "camber_fy_front_deg_per_kN": 0.0}))
    a = trim(rigid, 10.0, 9.125, 1.0)
    b = trim(zeros, 10.0, 9.125, 1.0)
    assert np.array_equal(a.x, b.x)
    comp = car(mf_dict(compliance={"toe_fy_front_deg_per_kN": 0.25, "camber_fy_front_deg_per_kN": 0.3,
                                   "camber_fy_rear_deg_per_kN": 0.3, "toe_mz_front_deg_per_kNm": 5.0}))
    c = trim(comp, 10.0, 9.125, 1.0)
    assert c.converged.all()
    assert c.delta[()] > a.delta[()]  # compliance understeer: more steer for the same trim
    la = limit_on_radius(rigid, np.array([9.125]), np.array([1.0])).v[0]
    lc = limit_on_radius(comp, np.array([9.125]), np.array([1.0])).v[0]
    assert lc < la  # camber compliance out of the turn costs grip
    # the fixed point is solved: the compliance angles match the forces of the state
    m = CorneringModel(comp)
    ch = m.evaluate(c.v, c.c, c.beta, c.delta, m.kappa_of(c.x))
    expect = -m.k_toe_fy * ch["fy"] + m.k_toe_mz * ch["mz"] + m.side * m.k_toe_fx * ch["fx"]
    np.testing.assert_allclose(ch["d_steer"], expect, atol=1e-12)


def test_equal_toe_compliance_is_absorbed_by_steer():
    """Toe compliance proportional to each wheel's side force on a no-load-transfer car only re-maps δ."""
    from cornering_cars import closed_form_dict

    base = closed_form_dict(tires={"peak_slip_angle_deg": 6.0, "peak_slip_ratio": 0.1})
    a = limit_on_radius(car(base), np.array([30.0]), np.array([1.0]))
    b = limit_on_radius(car({**base, "compliance": {"toe_fy_front_deg_per_kN": 0.3}}), np.array([30.0]),
                        np.array([1.0]))
    assert b.v[0] == pytest.approx(a.v[0], rel=2e-3)
    assert b.delta[0] > a.delta[0]


def test_compliance_fixed_point_is_per_element():
    """The compliance fixed point stops per element: an element's forces do not depend on the batch."""
    import numpy as np

    from lapsim.solvers.steady_state import CorneringModel

    m = CorneringModel(car(mf_dict(compliance={"toe_fy_front_deg_per_kN": 0.25, "camber_fy_front_deg_per_kN": 0.3,
                                               "toe_mz_rear_deg_per_kNm": 0.5})))
    kap = np.array([0.0, 0.0, 0.02, 0.01])
    one = m.evaluate(np.array([10.0]), np.array([0.05]), np.array([0.01]), np.array([0.05]), kap[None])
    two = m.evaluate(np.array([10.0, 20.0]), np.array([0.05, 0.1]), np.array([0.01, -0.05]),
                     np.array([0.05, 0.25]), np.stack([kap, 3 * kap]))
    for key in ("f_n", "f_t", "m_z"):
        assert two[key][0] == one[key][0], key
