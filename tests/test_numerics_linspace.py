"""lapsim.numerics.linspace / linspace_rows: numpy's linspace bit for bit (the sweep path relies on it)."""

import numpy as np
import pytest

from lapsim.numerics import linspace, linspace_rows


@pytest.mark.parametrize("a, b, n", [(1.0, 87.3, 64), (0.0, 1.0, 21), (0.5, 1e-310, 16), (0.0, 0.0, 16),
                                     (3.0, 3.0, 5), (-2.0, 5e-324, 7), (1e-320, 2e-320, 9), (0.0, -4.2, 16),
                                     (0.0, np.float64(33.1), 41), (1, 7, 4), (2.0, 5.0, 1), (2.0, 5.0, 0)])
def test_linspace_bit_for_bit(a, b, n):
    x, y = linspace(a, b, n), np.linspace(a, b, n)
    assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
    assert x.flags.writeable


def test_linspace_random_and_rows():
    rng = np.random.default_rng(7)
    for a, b, n in zip(rng.normal(size=500) * 50, rng.normal(size=500) * 80, rng.integers(2, 100, 500)):
        assert linspace(a, b, n).tobytes() == np.linspace(a, b, n).tobytes()
    stops = np.concatenate([rng.uniform(0, 150, 200), [0.0, 1e-320, -3.0, np.nan]])
    for n in (16, 2, 3):
        assert linspace_rows(0.0, stops, n).tobytes() == np.stack([np.linspace(0.0, s, n) for s in stops]).tobytes()
