"""The trim Jacobian's sparse tire evaluation (CorneringModel._fd_plan) on the numpy path: bit for bit the full
forward difference.  On the kernel path rigid models have the analytic Jacobian (trim_jit.eval_jac): it must agree
with central differences of the kernel's residuals; compliant models keep the full forward difference there."""

from __future__ import annotations

import numpy as np
import pytest

from cornering_cars import car, closed_form_dict, mf_dict, realistic_dict
from lapsim.config.loader import load_car
from lapsim.solvers import steady_state
from lapsim.solvers.steady_state import CorneringModel, _newton


@pytest.fixture(autouse=True, params=[1, None], ids=["sparse-always", "default-threshold"])
def sparse_min(request, monkeypatch):
    """Every batch size through the sparse path, and the solver's own threshold."""
    if request.param is not None:
        monkeypatch.setattr(steady_state, "_FD_SPARSE_MIN", request.param)


@pytest.fixture(autouse=True, params=["numpy", "jit"])
def path(request):
    from lapsim import jit

    if request.param == "numpy":
        with jit.disabled():
            yield request.param
    else:
        yield request.param


def _states(model, n=40, seed=0, ci=None):
    rng = np.random.default_rng(seed)
    v = rng.uniform(5.0, 35.0, n)
    c = rng.choice([-1.0, 1.0], n) / rng.uniform(4.0, 80.0, n)
    x = model.linear_guess(v, c, ci)
    x = x + rng.normal(0.0, 0.03, x.shape)          # off the trim: every tire branch, some clipping
    x[:5, 2:] += rng.uniform(-0.6, 0.6, (5, x.shape[1] - 2))
    return x, v, c


def _both(model, x, params):
    fast = _newton(model.trim_residuals, x, params, max_iter=0)
    full = _newton(lambda *a: model.trim_residuals(*a), x, params, max_iter=0)  # not the bound method: full
    return fast, full


CARS = {
    "fst05e": lambda: load_car("fst05e"),
    "fsae-combustion": lambda: load_car("fsae-combustion"),
    "mf": lambda: car(mf_dict()),
    "mf-awd": lambda: car(mf_dict(powertrain={"drive": "all", "motors": 4})),
    "realistic": lambda: car(realistic_dict()),
    "realistic-rear-tire": lambda: car(realistic_dict(tires={"rear": {"mu_y": 1.6}})),
    "closed-form-awd-tv": lambda: car(closed_form_dict(drive="all", powertrain={"torque_vectoring": True})),
}


@pytest.mark.parametrize("name", sorted(CARS))
def test_sparse_fd_jacobian_is_bit_for_bit_the_full_one(name):
    model = CorneringModel(CARS[name]())
    x, v, c = _states(model)
    fast, full = _both(model, x, [v, c])
    assert fast[4].shape == (x.shape[0], model.n_unknowns) and np.all(np.isfinite(full[5]))
    assert np.array_equal(fast[4], full[4])      # residuals
    _same_jacobian(model, x, [v, c], fast[5], full[5])


def _same_jacobian(model, x, params, fast, full):
    """numpy path: bit for bit; kernel path (analytic): within 1e-8 of the central differences' scale, and much
    closer to them than the forward difference ``full`` is."""
    if model.jit_eval() is None or model.compliant:
        assert np.array_equal(fast, full)
        return
    k = x.shape[1]
    cen, cen2 = np.empty_like(fast), np.empty_like(fast)
    for out, h in ((cen, 1e-6), (cen2, 2e-6)):
        for j in range(k):
            xp, xm = x.copy(), x.copy()
            xp[:, j] += h
            xm[:, j] -= h
            out[:, :, j] = (model.trim_residuals(xp, *params) - model.trim_residuals(xm, *params)) / (2 * h)
    # Richardson's extrapolation of the central differences (error O(h^4): the friction tire's small peak slips
    # give the residuals third derivatives whose O(h^2) error alone reaches 1e-6)
    cen = (4.0 * cen - cen2) / 3.0
    # (rows with a clipped or switching branch between x − h and x + h are not smooth there: skipped)
    fd_err = np.abs(full - cen).max(axis=(1, 2))
    err = np.abs(fast - cen).max(axis=(1, 2))
    scale = np.maximum(1.0, np.abs(cen).max(axis=(1, 2)))
    smooth = fd_err < 1e-4 * scale
    assert smooth.sum() >= 0.8 * x.shape[0]
    assert np.all(err[smooth] < 1e-8 * scale[smooth])


def test_sparse_fd_jacobian_stacked_and_after_newton_steps(path):
    cars = [load_car("fst05e", [f"aero.cl_a={cl}"]) for cl in (2.5, 3.5, 4.0)]
    model = CorneringModel.stacked([CorneringModel(cr) for cr in cars])
    ci = np.repeat(np.arange(3), 20)
    x, v, c = _states(model, n=60, seed=3, ci=ci)
    fast, full = _both(model, x, [v, c, ci])
    assert np.array_equal(fast[4], full[4])
    _same_jacobian(model, x, [v, c, ci], fast[5], full[5])
    # whole iterations: the same iterates, convergence flags and last Jacobians
    fast = _newton(model.trim_residuals, x, [v, c, ci], max_iter=8)
    full = _newton(lambda *a: model.trim_residuals(*a), x, [v, c, ci], max_iter=8)
    if path == "numpy":
        for a, b in zip(fast, full):
            assert np.array_equal(a, b)
    else:
        # the compiled iteration (analytic Jacobian) against the numpy one on the kernel's residuals (forward
        # differences): where both converge, the same trims to the residual tolerance
        both = fast[1] & full[1]
        assert both.sum() >= 0.9 * full[1].sum()
        np.testing.assert_allclose(fast[0][both], full[0][both], rtol=0, atol=1e-7)


def test_compliant_model_keeps_the_full_evaluation():
    d = mf_dict(compliance={"toe_fy_front_deg_per_kN": 0.1, "camber_fy_rear_deg_per_kN": 0.05})
    model = CorneringModel(car(d))
    assert model.compliant
    x, v, c = _states(model, n=10)
    fast, full = _both(model, x, [v, c])
    assert np.array_equal(fast[4], full[4]) and np.array_equal(fast[5], full[5])
