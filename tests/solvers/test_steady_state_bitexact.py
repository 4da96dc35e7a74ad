"""The steady-state solver's per-call fast path is bit for bit the reference implementation.

``_frozen_steady_state.py`` is a verbatim copy of ``lapsim/solvers/steady_state.py`` taken before the per-call
overhead work (commit 1a8f11f); every result here must be ``np.array_equal`` to it (same trims, same limits,
same channels, same limiting factors).  Both use the same tire objects, so only the solver's arithmetic is
compared.  The limit searches are the exception since issue 17 (fast-candidate failures are only tentative, the
limited-slip clip's forward differences stay on one piece, resumed brackets grow, an unverified bracket raises):
their limits are compared within the search tolerance (:func:`_same_limit`), the trims and residuals still bit for
bit.  The comparisons run with the compiled kernels off (``lapsim.jit.disabled()``): they pin the numpy
implementation, which ``tests/solvers/test_steady_state_jit.py`` compares with the kernels.
"""

from __future__ import annotations

import numpy as np
import pytest

import _frozen_steady_state as ref
from cornering_cars import car as build_car
from cornering_cars import closed_form_dict, mf_dict
from lapsim.config.loader import load_car
from lapsim.solvers import steady_state as ss


@pytest.fixture(autouse=True)
def _numpy_path():
    from lapsim import jit

    with jit.disabled():
        yield


def _same(a, b, path="result"):
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            _same(a[k], b[k], f"{path}[{k!r}]")
        return
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{i}]")
        return
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype, path
    if a.dtype.kind in "fc":
        assert np.array_equal(a, b, equal_nan=True), path
    else:
        assert np.array_equal(a, b), path


def _same_limit(a, b):
    """Limits of the changed search (issue 17) against the frozen one: both stop within LIMIT_RTOL below the
    limit, so their parameters agree to that; the limiting factor is the same."""
    for name in ("v", "c"):
        np.testing.assert_allclose(np.abs(getattr(a, name)), np.abs(getattr(b, name)), rtol=1.5 * ss.LIMIT_RTOL,
                                   err_msg=name)
    np.testing.assert_array_equal(np.sign(a.c), np.sign(b.c))
    _same(a.converged, b.converged, "converged")
    _same(a.limit, b.limit, "limit")


def _same_ay(a, b):
    np.testing.assert_allclose(a, b, rtol=3 * ss.LIMIT_RTOL)


def _same_trim(a, b):
    for name in ("v", "c", "x", "converged", "limit"):
        _same(getattr(a, name), getattr(b, name), name)
    _same(a.channels, b.channels, "channels")


@pytest.fixture(scope="module")
def fst05e():
    return load_car("fst05e")


def test_skidpad_limit_bit_for_bit(fst05e):
    R, d = np.array([9.125, 9.125]), np.array([-1.0, 1.0])
    _same_limit(ss.limit_on_radius(fst05e, R, d), ref.limit_on_radius(fst05e, R, d))
    _same_limit(ss.limit_on_radius(fst05e, 9.125), ref.limit_on_radius(fst05e, 9.125))


def test_lateral_limit_30_speeds_bit_for_bit(fst05e):
    speeds = np.linspace(8.0, 35.0, 30)
    _same_ay(ss.lateral_limit(fst05e, speeds), ref.lateral_limit(fst05e, speeds))
    _same_limit(ss.lateral_limit(fst05e, speeds[::3], direction=-1, detail=True),
                ref.lateral_limit(fst05e, speeds[::3], direction=-1, detail=True))


def test_trim_bit_for_bit(fst05e):
    v, R = np.array([8.0, 12.0, 15.0, 20.0]), np.array([9.125, 15.0, 30.0, 60.0])
    _same_trim(ss.trim(fst05e, v, R, direction=np.array([1, -1, 1, -1])),
               ref.trim(fst05e, v, R, direction=np.array([1, -1, 1, -1])))
    # residuals and a solve_batch of a plain function (no forward-difference plan)
    m_new, m_ref = ss.CorneringModel(fst05e), ref.CorneringModel(fst05e)
    x = np.random.default_rng(3).normal(0.0, 0.05, (7, m_new.n_unknowns))
    vv, cc = np.linspace(5.0, 25.0, 7), np.linspace(-0.1, 0.1, 7)
    _same(m_new.trim_residuals(x, vv, cc), m_ref.trim_residuals(x, vv, cc))
    _same(m_new.evaluate(vv, cc, x[:, 1], x[:, 0], m_new.kappa_of(x), detail=True),
          m_ref.evaluate(vv, cc, x[:, 1], x[:, 0], m_ref.kappa_of(x), detail=True))
    fun_new = lambda x, v, c: m_new.trim_residuals(x, v, c)  # noqa: E731
    fun_ref = lambda x, v, c: m_ref.trim_residuals(x, v, c)  # noqa: E731
    g = m_new.linear_guess(vv, cc)
    _same(ss.solve_batch(fun_new, g, [vv, cc]), ref.solve_batch(fun_ref, g, [vv, cc]))


@pytest.mark.parametrize("extra", [
    {"powertrain": {"layout": "central", "motors": 1, "differential": "limited_slip", "lsd_bias_ratio": 2.0,
                    "lsd_preload": 10.0}},
    {"powertrain": {"layout": "central", "motors": 1, "differential": "locked"}},
    {"steering": {"ackermann": 0.0}, "suspension": {"toe_front_deg": -0.2, "roll_camber_front": 0.5}},
    {"compliance": {"toe_fy_front_deg_per_kN": 0.25, "camber_fy_rear_deg_per_kN": 0.3,
                    "toe_mz_front_deg_per_kNm": 5.0}},
], ids=["lsd", "locked", "parallel-steer", "compliant"])
def test_other_cars_bit_for_bit(extra):
    car = build_car(mf_dict(**extra))
    _same_limit(ss.limit_on_radius(car, 9.125, -1), ref.limit_on_radius(car, 9.125, -1))
    speeds = np.array([9.0, 17.0, 26.0])
    _same_ay(ss.lateral_limit(car, speeds), ref.lateral_limit(car, speeds))


def test_awd_and_stacked_bit_for_bit(fst05e):
    car = build_car(closed_form_dict(drive="all", mu=1.5))
    _same_limit(ss.limit_on_radius(car, 12.0), ref.limit_on_radius(car, 12.0))
    cars = [load_car("fst05e", [f"aero.cl_a={cl:.2f}"]) for cl in (2.5, 3.5)]
    speeds = [np.linspace(8.0, 30.0, 6), np.linspace(9.0, 31.0, 5)]
    new = ss.lateral_limit(ss.CorneringModel.stacked([ss.CorneringModel(c) for c in cars]), speeds, detail=True)
    old = ref.lateral_limit(ref.CorneringModel.stacked([ref.CorneringModel(c) for c in cars]), speeds,
                            detail=True)
    for a, b in zip(new, old):
        _same_limit(a, b)
