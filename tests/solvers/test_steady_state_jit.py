"""The trim kernel (lapsim/solvers/trim_jit.py), the one implementation of the steady-state cornering equations,
checked against itself and physics: its analytic Jacobians against central differences of its own residuals
(every tire model, every drivetrain; compliant models: the forward difference), ∂R/∂v and ∂R/∂c likewise, the
detail channels against the residuals they produce, broadcasting and per-element independence (a stacked
batch equals the single-car solves exactly)."""

from __future__ import annotations

import numpy as np
import pytest

from cornering_cars import car as build_car
from cornering_cars import closed_form_dict, mf_dict, realistic_dict
from lapsim.config.loader import load_car
from lapsim.constants import G
from lapsim.solvers import steady_state as ss

_FRICTION = {"model": "friction", "mu_x": 1.45, "mu_y": 1.55, "load_sensitivity": -1.5e-4, "reference_load": 700.0,
             "peak_slip_angle_deg": 7.0, "peak_slip_ratio": 0.1, "radius": 0.229}
_FIALA = {"model": "fiala", "cornering_stiffness": 45000.0, "longitudinal_stiffness": 60000.0, "mu_static": 1.6,
          "mu_sliding": 1.4, "radius": 0.229}
_LINEAR = {"model": "linear", "cornering_stiffness": 45000.0, "longitudinal_stiffness": 60000.0, "radius": 0.229}


def _with_tires(tires):
    raw = mf_dict()
    raw["tires"] = dict(tires)
    return build_car(raw)


CARS = {
    "fst05e": lambda: load_car("fst05e"),
    "combustion-lsd": lambda: load_car("fsae-combustion"),
    "losi-5t-fiala": lambda: load_car("losi-5t"),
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
    "friction": lambda: _with_tires(_FRICTION),
    "fiala": lambda: _with_tires(_FIALA),
    "linear": lambda: _with_tires(_LINEAR),
    "realistic-rear-tire": lambda: build_car(realistic_dict(tires={"rear": {"mu_y": 1.6}})),
    "closed-form-awd-tv": lambda: build_car(closed_form_dict(drive="all", powertrain={"torque_vectoring": True})),
}


def _states(model, n=40, seed=0):
    rng = np.random.default_rng(seed)
    v = rng.uniform(4.0, 32.0, n)
    c = rng.uniform(-0.11, 0.11, n)
    x = model.linear_guess(v, c) + rng.normal(0.0, 0.03, (n, model.n_unknowns))
    x[:5, 2:] += rng.uniform(-0.6, 0.6, (5, model.n_unknowns - 2))      # some wheels far past their peaks
    return x, v, c


def _central(model, x, params, h=1e-6):
    """Central differences of the trim residuals (∂R/∂x, (n, k, k)), Richardson-extrapolated from the steps h and
    2h (error O(h⁴): the friction tire's small peak slips give third derivatives whose O(h²) error alone reaches
    1e-6)."""
    k = x.shape[1]
    out = []
    for step in (h, 2 * h):
        d = np.empty(x.shape + (k,))
        for j in range(k):
            xp, xm = x.copy(), x.copy()
            xp[:, j] += step
            xm[:, j] -= step
            d[:, :, j] = (model.trim_residuals(xp, *params) - model.trim_residuals(xm, *params)) / (2 * step)
        out.append(d)
    return (4.0 * out[0] - out[1]) / 3.0, out[0]


@pytest.mark.parametrize("name", sorted(CARS))
def test_jacobian_matches_central_differences(name):
    """Analytic Jacobian (rigid) within 1e-8 of the residuals' scale of the extrapolated central differences on
    the rows where the residuals are smooth there (the two steps agree); compliant models' forward difference
    (h = trim_settings.FD_STEP) within its truncation error."""
    model = ss.CorneringModel(CARS[name]())
    x, v, c = _states(model)
    *_, f0, jac = ss._newton(model.trim_residuals, x, [v, c], max_iter=0)
    assert np.array_equal(f0, model.trim_residuals(x, v, c))     # the Jacobian's residuals are the residuals
    cen, cen_h = _central(model, x, [v, c])
    scale = np.maximum(1.0, np.abs(cen).max(axis=(1, 2)))
    # a clip, a branch switch or a C1 join within 2e-6 of the state: not smooth there, skipped
    smooth = np.abs(cen - cen_h).max(axis=(1, 2)) < 1e-4 * scale
    assert smooth.sum() >= 0.7 * x.shape[0]
    err = np.abs(jac - cen).max(axis=(1, 2))
    tol = 2e-5 if model.compliant else 1e-8
    assert np.all(err[smooth] < tol * scale[smooth]), (err / scale)[smooth].max()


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
        np.testing.assert_allclose(rv, rv_c, rtol=0, atol=2e-6 * max(1.0, np.abs(rv_c).max()))
        np.testing.assert_allclose(rc, rc_c, rtol=0, atol=2e-6 * max(1.0, np.abs(rc_c).max()))


@pytest.mark.parametrize("name", ["fst05e", "combustion-lsd", "awd-split", "compliant", "friction", "fiala"])
def test_detail_channels_are_the_residuals_state(name):
    """evaluate() (trim_detail) gives the residuals of trim_residuals bit for bit, and its channels satisfy the
    equations the residuals are made of: the force balance from the wheel forces (eq. 4.63, drag along −v), the
    yaw moment (eq. 4.70), and the loads summing to weight + downforce (± the x/y load transfers' zero sum)."""
    model = ss.CorneringModel(CARS[name]())
    x, v, c = _states(model, n=30, seed=2)
    e = model.evaluate(v, c, x[:, 1], x[:, 0], model.kappa_of(x))
    assert np.array_equal(e["residuals"], model.trim_residuals(x, v, c))
    fxt = e["fx"] - model.crr * np.maximum(e["fz"], 0.0)
    cd, sd = np.cos(e["steer"]), np.sin(e["steer"])
    FX, FY = fxt * cd - e["fy"] * sd, fxt * sd + e["fy"] * cd
    beta = x[:, 1]
    f_t = FX.sum(-1) * np.cos(beta) + FY.sum(-1) * np.sin(beta) - e["drag"]
    f_n = -FX.sum(-1) * np.sin(beta) + FY.sum(-1) * np.cos(beta)
    m_z = (model.xw * FY - model.yw * FX + e["mz"]).sum(-1)
    np.testing.assert_allclose(e["f_t"], f_t, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(e["f_n"], f_n, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(e["m_z"], m_z, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(e["residuals"][:, 0], (e["f_n"] - model.m * v * v * c) / model.mg, rtol=1e-13,
                               atol=1e-15)
    downforce = model.q_cl * v * v
    np.testing.assert_allclose(e["fz"].sum(-1), model.mg + downforce, rtol=1e-12)
    np.testing.assert_allclose(e["drag"], model.q_cd * v * v, rtol=1e-15)
    np.testing.assert_allclose(e["ay"], v * v * c * np.cos(beta), rtol=1e-15)
    if not model.compliant:
        assert not e["d_steer"].any() and not e["d_gamma"].any()


def test_residuals_broadcast():
    model = ss.CorneringModel(load_car("fst05e"))
    x = np.array([0.02, -0.01, 0.01, 0.012])
    v = np.array([[8.0], [12.0]])
    c = np.array([0.05, -0.05, 0.1])
    f = model.trim_residuals(x, v, c)
    assert f.shape == (2, 3, 4)
    for i in range(2):
        for j in range(3):
            assert np.array_equal(f[i, j], model.trim_residuals(x[None], v[i], c[j:j + 1])[0])


def test_kernel_results_do_not_depend_on_the_batch():
    model = ss.CorneringModel(load_car("fsae-combustion"))
    x, v, c = _states(model, n=25, seed=4)
    f_all = model.trim_residuals(x, v, c)
    for i in (0, 7, 24):
        assert np.array_equal(model.trim_residuals(x[i:i + 1], v[i:i + 1], c[i:i + 1])[0], f_all[i])


def test_every_tire_model_runs_on_the_kernels():
    from lapsim.tires import tire_jit

    for name, model_id in (("friction", tire_jit.TIRE_FRICTION), ("fiala", tire_jit.TIRE_FIALA),
                           ("linear", tire_jit.TIRE_LINEAR), ("fst05e", tire_jit.TIRE_MF)):
        jt = ss.CorneringModel(CARS[name]()).jit_eval()
        assert jt.TFP[tire_jit.MODEL] == jt.TRP[tire_jit.MODEL] == model_id


def test_stacked_equals_single_on_the_kernel_path():
    cars = [load_car("fst05e", [f"aero.cl_a={cl:.2f}"]) for cl in (2.5, 3.2, 4.0)]
    speeds = [np.linspace(8.0, 30.0, 6), np.linspace(9.0, 31.0, 5), np.linspace(7.0, 28.0, 7)]
    models = [ss.CorneringModel(c) for c in cars]
    stacked = ss.lateral_limit(ss.CorneringModel.stacked(models), speeds)
    for m, s, got in zip(models, speeds, stacked):
        assert np.array_equal(got, ss.lateral_limit(m, s))


def test_constant_mu_friction_circle_on_a_large_radius():
    """Closed form: a friction tire without load sensitivity on a car without aero, load transfer (CG height ->
    0) or rolling resistance reaches a point mass's v = sqrt(mu_y g R) on R = 400 m, less the friction the tires'
    induced drag takes (each force is normal to its wheel, α_p off the path: a drag ≈ m·a_y·sin α_p that the
    driven wheels' Fx must balance on their friction ellipse, a loss of order α_p²): the deficit is small and
    falls quadratically with the peak slip angle α_p (4x per halving; 3.6x measured between 1° and 0.5°)."""
    R = 400.0
    v_cf = np.sqrt(1.55 * G * R)
    deficit = []
    for alpha_p in (1.0, 0.5):
        raw = mf_dict(aero={"cl_a": 0.0, "cd_a": 0.0}, mass={"cg_height": 0.001},
                      suspension={"roll_center_front": 0.0, "roll_center_rear": 0.0})
        raw["tires"] = dict(_FRICTION, load_sensitivity=0.0, rolling_resistance=0.0, peak_slip_angle_deg=alpha_p,
                            peak_slip_ratio=0.02 * alpha_p)
        r = ss.limit_on_radius(build_car(raw), np.array([R, R]), np.array([1.0, -1.0]))
        assert abs(r.v[0] - r.v[1]) < 1e-13 * r.v[0]      # left = right (to the wheel sums' rounding)
        deficit.append(1.0 - r.v[0] / v_cf)
    assert 0.0 < deficit[1] < deficit[0] < 4e-4
    assert 2.5 < deficit[0] / deficit[1] < 5.0
