"""lapsim.numerics_jit.dense_solve: the one dense solve of the kernels (trim LM step, fold search systems)."""

import importlib.util

import numpy as np
import pytest

from lapsim import numerics_jit


def _source_module():
    """numerics_jit run from its .py source (what LAPSIM_JIT=0 runs)."""
    spec = importlib.util.spec_from_file_location("_numerics_jit_source", numerics_jit.__file__.split(".")[0] + ".py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _solve(mod, M, b):
    M, b = np.array(M, dtype=float), np.array(b, dtype=float)
    out = np.full(b.size, np.nan)
    return mod.solve(M, b, out), out


@pytest.mark.parametrize("mod", [numerics_jit, _source_module()], ids=["compiled", "source"])
def test_solves_random_systems_against_lapack_and_the_residual(mod):
    rng = np.random.default_rng(3)
    for n in range(1, 10):
        for _ in range(20):
            M = rng.normal(size=(n, n)) + 0.5 * n * np.eye(n) * rng.choice([-1, 1], n)
            b = rng.normal(size=n)
            st, x = _solve(mod, M, b)
            assert st == mod.SOLVED
            assert np.allclose(x, np.linalg.solve(M, b), rtol=1e-10, atol=1e-12)
            assert np.abs(M @ x - b).max() <= 1e-12 * (1 + np.abs(M).sum(axis=1).max() * np.abs(x).max())


def test_partial_pivoting_zero_diagonal_and_a_permutation():
    # a zero leading pivot: solvable only with row exchanges
    st, x = _solve(numerics_jit, [[0.0, 2.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 4.0]], [4.0, 3.0, 8.0])
    assert st == numerics_jit.SOLVED and x.tolist() == [3.0, 2.0, 2.0]
    # tiny pivot: without pivoting 1e-20 would be used and x lost; with it x = (1, 1) to rounding
    st, x = _solve(numerics_jit, [[1e-20, 1.0], [1.0, 1.0]], [1.0, 2.0])
    assert st == numerics_jit.SOLVED and np.allclose(x, [1.0, 1.0], rtol=1e-15)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")    # the source run's numpy scalars warn on 0·inf
@pytest.mark.parametrize("mod", [numerics_jit, _source_module()], ids=["compiled", "source"])
def test_singular_and_non_finite_are_reported(mod):
    st, x = _solve(mod, [[1.0, 2.0], [2.0, 4.0]], [1.0, 1.0])      # rank 1: the second pivot is exactly 0
    assert st == mod.SINGULAR and np.isnan(x).all()               # out not written
    st, _ = _solve(mod, [[0.0, 0.0], [0.0, 1.0]], [1.0, 1.0])      # a zero column
    assert st == mod.SINGULAR
    st, x = _solve(mod, [[np.nan, 1.0], [1.0, 1.0]], [1.0, 1.0])   # a NaN pivot propagates
    assert st == mod.NOT_FINITE and np.isnan(x).all()
    st, x = _solve(mod, [[1.0, 0.0], [0.0, 1e-300]], [1.0, 1e10])  # an overflowing component
    assert st == mod.NOT_FINITE and np.isinf(x[1]) and np.isnan(x[0])   # (1 − 0·inf)/1


def test_compiled_and_source_agree_bit_for_bit():
    src = _source_module()
    rng = np.random.default_rng(11)
    for n in (2, 5, 9):
        M, b = rng.normal(size=(n, n)), rng.normal(size=n)
        assert np.array_equal(_solve(src, M, b)[1], _solve(numerics_jit, M, b)[1])
