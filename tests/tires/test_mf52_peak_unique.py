"""mf52._peak_x on the distinct E values only (repeated rows, one C) gives the full iteration's numbers."""

import numpy as np

from lapsim.tires import mf52


def test_peak_x_distinct_values_equal_full_iteration():
    rng = np.random.default_rng(7)
    row = np.concatenate([rng.uniform(-3.0, 1.5, 250), [1.0, 1.0, -0.0, 0.0, 0.5, 0.5, 2.0]])
    e = np.stack([row, row, row[::-1], row])          # repeated rows, as a grip table's corners
    for c in (1.65, 1.0, 0.9, 3.0):
        cb = np.broadcast_to(c, e.shape)
        got = mf52._peak_x(cb, e)
        want = mf52._peak_x_core(cb, np.minimum(e, 1.0))
        assert got.shape == want.shape
        assert np.array_equal(got, want, equal_nan=True)
        assert np.array_equal(np.signbit(got), np.signbit(want))


def test_peak_slip_ratio_rows_independent():
    from lapsim.config.loader import load_car

    car = load_car("fst05e")
    tire = car.tires()[0]
    fz = np.linspace(0.0, 6000.0, 257)
    gam = np.array([[-0.02], [0.02], [-0.01], [0.0]])
    full = tire.peak_slip_ratio(np.maximum(np.stack([fz] * 4), 1.0), gam)
    for i in range(4):
        one = tire.peak_slip_ratio(np.maximum(fz[:40], 1.0), gam[i, 0])   # small: no de-duplication
        assert np.array_equal(full[i, :40], one)
