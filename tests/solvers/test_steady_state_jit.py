"""The compiled trim kernel (lapsim/solvers/trim_jit.py) against the numpy implementation it replaces.

The residuals agree to rounding (the tire kernel's libm transcendental functions vs numpy's own); the
kernel's Jacobian is analytic for rigid models (checked against central differences; the numpy path's forward
difference is within its truncation error of it) and the same forward difference for compliant ones; limits to the limit search's tolerance (both
searches stop within LIMIT_RTOL below the same fold).  Per-element independence holds on the kernel path too:
a stacked batch equals the single-car solves exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from cornering_cars import car as build_car
from cornering_cars import mf_dict
from lapsim import jit
from lapsim.config.loader import load_car
from lapsim.solvers import steady_state as ss


CARS = {
    "fst05e": lambda: load_car("fst05e"),
    "combustion-lsd": lambda: load_car("fsae-combustion"),
    "locked": lambda: build_car(mf_dict(powertrain={"layout": "central", "motors": 1, "differential": "locked"})),
    "lsd-preload": lambda: build_car(mf_dict(powertrain={"layout": "central", "motors": 1,
                                                         "differential": "limited_slip", "lsd_bias_ratio": 2.0,
                                                         "lsd_preload": 10.0})),
    "awd-ideal": lambda: build_car(mf_dict(powertrain={"drive": "all", "layout": "per_wheel", "motors": 4})),
    "awd-split": lambda: build_car(mf_dict(powertrain={"drive": "all", "layout": "per_axle", "motors": 2,
                                                       "torque_split_front": 0.35})),
    "compliant": lambda: build_car(mf_dict(compliance={"toe_fy_front_deg_per_kN": 0.25,
                                                       "camber_fy_rear_deg_per_kN": 0.3,
                                                       "toe_mz_front_deg_per_kNm": 5.0,
                                                       "toe_fx_rear_deg_per_kN": 0.1})),
    "parallel-toe": lambda: build_car(mf_dict(steering={"ackermann": 0.0},
                                              suspension={"toe_front_deg": -0.2, "toe_rear_deg": 0.15,
                                                          "roll_camber_front": 0.5})),
}


def _states(model, n=40, seed=0):
    rng = np.random.default_rng(seed)
    v = rng.uniform(4.0, 32.0, n)
    c = rng.uniform(-0.11, 0.11, n)
    x = model.linear_guess(v, c) + rng.normal(0.0, 0.03, (n, model.n_unknowns))
    return x, v, c


@pytest.mark.parametrize("name", sorted(CARS))
def test_residuals_and_jacobian_match_numpy(name):
    model = ss.CorneringModel(CARS[name]())
    assert model.jit_eval() is not None
    x, v, c = _states(model)
    f_jit = model.trim_residuals(x, v, c)
    *_, f0, j_jit = ss._newton(model.trim_residuals, x, [v, c], max_iter=0)
    with jit.disabled():
        assert model.jit_eval() is None
        f_np = model.trim_residuals(x, v, c)
        *_, f0_np, j_np = ss._newton(model.trim_residuals, x, [v, c], max_iter=0)
        j_c = _central(model, x, [v, c])
    assert np.all(np.isfinite(f_jit))
    np.testing.assert_allclose(f_jit, f_np, rtol=0, atol=1e-12)
    np.testing.assert_allclose(f0, f0_np, rtol=0, atol=1e-12)
    scale = max(1.0, np.abs(j_c).max())
    if model.compliant:
        # forward differences with h = 1e-7 amplify the residuals' rounding differences by 1/h
        np.testing.assert_allclose(j_jit, j_np, rtol=0, atol=2e-7 * scale)
    else:
        # analytic: within the central difference's own error (≈ 1e-10 here), far closer than the numpy path's
        # forward difference (truncation ≈ h·|R''|/2, up to ≈ 1e-5 relative)
        np.testing.assert_allclose(j_jit, j_c, rtol=0, atol=1e-8 * scale)
        assert np.abs(j_jit - j_c).max() < 0.1 * np.abs(j_np - j_c).max()


def _central(model, x, params, h=1e-6):
    """Central differences of the trim residuals (∂R/∂x, (n, k, k))."""
    k = x.shape[1]
    out = np.empty(x.shape + (k,))
    for j in range(k):
        xp, xm = x.copy(), x.copy()
        xp[:, j] += h
        xm[:, j] -= h
        out[:, :, j] = (model.trim_residuals(xp, *params) - model.trim_residuals(xm, *params)) / (2 * h)
    return out


@pytest.mark.parametrize("name", sorted(n for n in CARS if n != "compliant"))
def test_analytic_speed_and_curvature_derivatives(name):
    """The kernel's ∂R/∂v and ∂R/∂c (the fold search's ∂R/∂u column) against central differences, and its
    residuals bit for bit those of the residual-only evaluation."""
    from lapsim.solvers import trim_jit

    model = ss.CorneringModel(CARS[name]())
    jt = model.jit_eval()
    x, v, c = _states(model, n=25, seed=4)
    f_ref = model.trim_residuals(x, v, c)
    k = model.n_unknowns
    bufs = trim_jit.new_bufs(k)
    counts = np.zeros((2, 5), dtype=np.int64)
    for e in range(x.shape[0]):
        f, jx, rv, rc = np.empty(k), np.empty((k, k)), np.empty(k), np.empty(k)
        trim_jit.eval_jac(x[e], v[e], c[e], jt.PAR[0], jt.kidx, jt.dint[0], jt.TFP, jt.TRP, jt.side, jt.dint,
                          jt.dflt, counts, f, jx, rv, rc, *bufs)
        assert np.array_equal(f, f_ref[e])
        hv, hc = 1e-5 * v[e], 1e-7
        one = x[e:e + 1]
        rv_c = (model.trim_residuals(one, v[e:e + 1] + hv, c[e:e + 1])
                - model.trim_residuals(one, v[e:e + 1] - hv, c[e:e + 1]))[0] / (2 * hv)
        rc_c = (model.trim_residuals(one, v[e:e + 1], c[e:e + 1] + hc)
                - model.trim_residuals(one, v[e:e + 1], c[e:e + 1] - hc))[0] / (2 * hc)
        np.testing.assert_allclose(rv, rv_c, rtol=0, atol=1e-7 * max(1.0, np.abs(rv_c).max()))
        np.testing.assert_allclose(rc, rc_c, rtol=0, atol=1e-7 * max(1.0, np.abs(rc_c).max()))


def test_residuals_broadcast_like_numpy():
    model = ss.CorneringModel(load_car("fst05e"))
    x = np.array([0.02, -0.01, 0.01, 0.012])
    v = np.array([[8.0], [12.0]])
    c = np.array([0.05, -0.05, 0.1])
    f = model.trim_residuals(x, v, c)
    with jit.disabled():
        f_np = model.trim_residuals(x, v, c)
    assert f.shape == f_np.shape == (2, 3, 4)
    np.testing.assert_allclose(f, f_np, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["fst05e", "combustion-lsd", "awd-ideal", "compliant"])
def test_limits_match_numpy_within_the_search_tolerance(name):
    car = CARS[name]()
    r = ss.limit_on_radius(car, np.array([9.125, 9.125]), np.array([-1.0, 1.0]))
    speeds = np.array([8.0, 14.0, 22.0, 30.0])
    ay = ss.lateral_limit(car, speeds)
    with jit.disabled():
        r_np = ss.limit_on_radius(car, np.array([9.125, 9.125]), np.array([-1.0, 1.0]))
        ay_np = ss.lateral_limit(car, speeds)
    np.testing.assert_allclose(r.v, r_np.v, rtol=3 * ss.LIMIT_RTOL)
    np.testing.assert_allclose(ay, ay_np, rtol=6 * ss.LIMIT_RTOL)
    assert list(r.limit) == list(r_np.limit)


def test_stacked_equals_single_on_the_kernel_path():
    cars = [load_car("fst05e", [f"aero.cl_a={cl:.2f}"]) for cl in (2.5, 3.2, 4.0)]
    speeds = [np.linspace(8.0, 30.0, 6), np.linspace(9.0, 31.0, 5), np.linspace(7.0, 28.0, 7)]
    models = [ss.CorneringModel(c) for c in cars]
    stacked = ss.lateral_limit(ss.CorneringModel.stacked(models), speeds)
    for m, s, got in zip(models, speeds, stacked):
        assert np.array_equal(got, ss.lateral_limit(m, s))


def test_kernel_results_do_not_depend_on_the_batch():
    model = ss.CorneringModel(load_car("fsae-combustion"))
    x, v, c = _states(model, n=25, seed=4)
    f_all = model.trim_residuals(x, v, c)
    for i in (0, 7, 24):
        assert np.array_equal(model.trim_residuals(x[i:i + 1], v[i:i + 1], c[i:i + 1])[0], f_all[i])


def test_every_tire_model_runs_on_the_kernels():
    from cornering_cars import closed_form_dict

    model = ss.CorneringModel(build_car(closed_form_dict()))
    assert model.jit_eval() is not None


def test_compiled_newton_follows_the_numpy_rules_with_groups_and_stall():
    """Blocks of 5 candidates past the limit (some fail, later ones are dropped): the compiled iteration and
    the numpy one (on the same kernel residuals) agree on every flag and iteration count."""
    model = ss.CorneringModel(load_car("fst05e"))
    v = np.repeat([[11.0, 12.0, 12.8, 13.4, 14.5]], 4, axis=0).ravel() * np.repeat([0.97, 1.0, 1.02, 1.05], 5)
    c = np.full(v.size, 1.0 / 9.125)
    x0 = np.repeat(model.linear_guess(np.array([11.0]), np.array([c[0]])), v.size, axis=0)
    kw = dict(max_iter=10, lam_fail=1e2, stall=(4, 1e-3), groups=5)
    fast = ss._newton(model.trim_residuals, x0, [v, c], **kw)
    ref = ss._newton(lambda *a: model.trim_residuals(*a), x0, [v, c], **kw)
    assert fast[1].any() and not fast[1].all()          # both outcomes occur
    assert np.array_equal(fast[1], ref[1])
    assert np.array_equal(fast[3], ref[3])
    np.testing.assert_allclose(fast[0][fast[1]], ref[0][ref[1]], rtol=0, atol=1e-8)
