"""lapsim.numerics.Illinois: the bracket of the Illinois method the energy and drive-limit searches share."""

import math

import pytest

from lapsim.numerics import Illinois


def _solve(fun, lo, hi, tol=1e-13, steps=100):
    """Root of an increasing fun on [lo, hi] (fun(lo) ≤ 0 < fun(hi)), the feasible end at or below it."""
    ill = Illinois(lo, fun(lo), hi, fun(hi))
    n = 0
    while abs(ill.y_i - ill.y_f) > tol and n < steps:
        y = ill.next()
        assert min(lo, hi) < y < max(lo, hi)
        f = fun(y)
        n += 1
        if f <= 0.0:
            ill.feasible(y, f)
        else:
            ill.infeasible(y, f)
        if f == 0.0:
            break
    return ill, n


@pytest.mark.parametrize("fun, root", [(lambda y: y ** 3 - 2.0, 2.0 ** (1 / 3)),
                                       (lambda y: math.exp(y) - 5.0, math.log(5.0)),
                                       (lambda y: math.atan(10 * (y - 0.3)), 0.3)])
def test_converges_to_the_root_from_the_feasible_side(fun, root):
    ill, n = _solve(fun, 0.0, 3.0)
    assert fun(ill.y_f) <= 0.0
    assert ill.y_f == pytest.approx(root, abs=1e-12)
    assert n < 40      # superlinear (order ≈ 1.44); plain regula falsi needs hundreds on the atan


def test_a_repeated_end_halves_the_other_weight():
    ill = Illinois(0.0, -1.0, 1.0, 3.0)
    assert ill.next() == 0.25                       # false position: 0 − (−1)(1 − 0)/(3 + 1)
    ill.feasible(0.25, -0.5)
    assert ill.w_i == 3.0                           # the first move halves nothing
    ill.feasible(0.5, -0.25)
    assert ill.w_i == 1.5                           # the same end twice: the stale end's weight halved
    ill.infeasible(0.75, 0.5)
    assert (ill.w_f, ill.w_i) == (-0.25, 0.5)


def test_midpoint_where_false_position_leaves_the_bracket():
    assert Illinois(0.0, -1.0, 1.0, -1.0).next() == 0.5          # equal weights: no secant
    assert Illinois(2.0, 1.0, 0.0, 3.0).next() == 1.0            # a step outside [0, 2]
