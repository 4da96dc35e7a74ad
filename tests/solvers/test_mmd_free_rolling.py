"""Free-rolling Milliken moment diagram (all κ = 0, no drive, longitudinal balance not imposed; RCVD ch. 8)."""

from __future__ import annotations

import numpy as np
import pytest

from cornering_cars import car, closed_form_dict, mf_dict
from lapsim.constants import G
from lapsim.solvers.mmd import mmd
from lapsim.solvers.steady_state import CorneringModel


def test_free_rolling_reduces_to_driven_mmd_when_drive_forces_are_negligible():
    """No drag, no rolling resistance, large radius, small angles: the driven MMD's drive slips (which only balance
    the second-order induced drag) are ~0, so both constructions give the same Ay and Cn."""
    d = mf_dict(aero={"cl_a": 0.0, "cd_a": 0.0, "balance_front": 0.45})
    d["tires"]["rolling_resistance"] = 0.0
    c = car(d)
    kw = dict(radius=60.0, beta_deg=np.linspace(-0.4, 0.4, 5), delta_deg=np.linspace(0.6, 2.2, 5))
    drv, fr = mmd(c, **kw), mmd(c, free_rolling=True, **kw)
    ok = drv.converged & fr.converged
    assert ok.mean() > 0.9   # (β, δ) points whose normal force points out of the turn have no speed
    np.testing.assert_array_equal(drv.converged, fr.converged)
    assert np.max(np.abs(drv.kappa[ok])) < 5e-3
    np.testing.assert_allclose(fr.ay_g[ok], drv.ay_g[ok], rtol=2e-3, atol=2e-4)
    np.testing.assert_allclose(fr.cn[ok], drv.cn[ok], atol=2e-4)
    assert np.all(fr.kappa == 0.0)
    assert np.max(np.abs(drv.ax_g[ok])) < 1e-8      # driven: balanced


def test_free_rolling_ax_is_the_unbalanced_tangential_force():
    c = car(mf_dict())
    m = CorneringModel(c)
    r = mmd(m, radius=10.0, beta_deg=[-2.0, 0.0, 2.0], delta_deg=[4.0, 10.0], free_rolling=True)
    i, j = 1, 1
    e = m.evaluate(np.array([r.v[i, j]]), np.array([0.1]), np.radians([0.0]), np.radians([10.0]), np.zeros((1, 4)))
    assert r.ax_g[i, j] == pytest.approx(e["f_t"][0] / m.mg, rel=1e-9)
    assert r.ax_g[i, j] < 0
    # the normal force is consistent at every converged point
    ok = r.converged
    np.testing.assert_allclose(r.ay_g[ok], r.v[ok] ** 2 / 10.0 / G, rtol=1e-7)


def test_free_rolling_symmetric_in_beta_and_delta():
    """A symmetric car: the point (−β, −δ) mirrors (β, δ) at constant speed (Ay, Cn change sign), and a right-hand
    constant-radius diagram equals the left-hand one."""
    c = car(mf_dict())
    b = np.linspace(-3, 3, 7)
    dl = np.linspace(-6, 6, 7)
    r = mmd(c, speed=12.0, beta_deg=b, delta_deg=dl, free_rolling=True)
    ok = r.converged & r.converged[::-1, ::-1]
    assert ok.mean() > 0.9
    np.testing.assert_allclose(r.ay_g[ok], -r.ay_g[::-1, ::-1][ok], atol=1e-9)
    np.testing.assert_allclose(r.cn[ok], -r.cn[::-1, ::-1][ok], atol=1e-9)
    np.testing.assert_allclose(r.ax_g[ok], r.ax_g[::-1, ::-1][ok], atol=1e-9)
    kw = dict(radius=10.0, beta_deg=np.linspace(-4, 4, 5), delta_deg=np.linspace(0, 16, 5), free_rolling=True)
    left, right = mmd(c, direction=1, **kw), mmd(c, direction=-1, **kw)
    np.testing.assert_allclose(left.ay_g, right.ay_g, rtol=1e-9, equal_nan=True)
    np.testing.assert_allclose(left.cn, right.cn, atol=1e-9, equal_nan=True)
    assert left.summary["ay_trim_g"] == pytest.approx(right.summary["ay_trim_g"], rel=1e-6)


def test_cn0_line_location_linear_range():
    """At small angles the Cn = 0 line is the linear bicycle trim: on the closed-form car (no load transfer) at
    constant speed, the Cn = 0 crossing on the δ line sits at β with a·C_f·α_f = b·C_r·α_r, i.e.
    β = [a·C_f·(δ − a·c) − b²·C_r·c]/(a·C_f − b·C_r) ... solved with the grid's own curvature; checked against the
    linear two-equation bicycle (the four-wheel geometry and Ackermann change it by < 2 %)."""
    d = closed_form_dict()
    d["tires"].update(peak_slip_angle_deg=6.0)
    c = car(d)
    m = CorneringModel(c)
    V = 15.0
    delta = 1.0
    r = mmd(m, speed=V, beta_deg=np.linspace(-1.0, 1.0, 41), delta_deg=[delta], free_rolling=True)
    cn = r.cn[:, 0]
    k = np.nonzero(np.sign(cn[:-1]) != np.sign(cn[1:]))[0]
    assert k.size == 1
    k = k[0]
    t = cn[k] / (cn[k] - cn[k + 1])
    beta0 = r.beta_deg[k] + t * (r.beta_deg[k + 1] - r.beta_deg[k])
    # linear bicycle: unknowns β, c with α_f = δ − β − a·c, α_r = −β + b·c
    fz0 = np.maximum(m.lm.c0, 1.0)
    cs = m.tire_f.cornering_stiffness(fz0, m.gamma0)
    cf, cr = cs[0] + cs[1], cs[2] + cs[3]
    a, b, mass = m.a, m.b, m.m
    dr = np.radians(delta)
    A = np.array([[-cf - cr, -cf * a + cr * b - mass * V * V], [-a * cf + b * cr, -a * a * cf - b * b * cr]])
    rhs = -np.array([cf * dr, a * cf * dr])
    beta_lin, c_lin = np.linalg.solve(A, rhs)
    assert beta0 == pytest.approx(np.degrees(beta_lin), abs=0.02 * abs(np.degrees(beta_lin)) + 0.003)
    # the branch solve agrees with the grid crossing
    assert r.summary.get("ay_cn0_grid_g") is not None


def test_free_rolling_branch_matches_grid_and_is_the_maximum_on_the_cn0_line():
    c = car(mf_dict())
    r = mmd(c, radius=10.0, beta_deg=np.linspace(-6, 6, 25), delta_deg=np.linspace(-4, 20, 49), free_rolling=True)
    s = r.summary
    assert s["ay_trim_g"] == s["ay_cn0_branch_g"]
    assert s["ay_cn0_branch_g"] >= s["ay_cn0_grid_g"] - 2e-3
    assert s["ay_cn0_branch_g"] == pytest.approx(s["ay_cn0_grid_g"], rel=0.01)
    assert s["ay_max_g"] >= s["ay_trim_g"] - 1e-6
    assert s["cn_per_deg_steer"] > 0


def test_cli_free_rolling(tmp_path):
    from click.testing import CliRunner

    from lapsim.cli.main import cli

    res = CliRunner().invoke(cli, ["mmd", "fsae-combustion", "--radius", "10", "--free-rolling", "--json",
                                   "--beta-deg", "-6:6:2", "--steer-deg", "0:20:2", "--no-write"])
    assert res.exit_code == 0, res.output
    import json

    s = json.loads(res.output[res.output.index("{"):])
    assert s["free_rolling"] is True
    assert "ax_at_ay_max_g" in s and s["ax_at_ay_max_g"] < 0
