"""The GGV refuses a drive state whose slip fixed point did not converge (never a made-up envelope)."""

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.errors import SolverError
from lapsim.vehicle.combined import CombinedEnvelope


def test_unconverged_drive_state_is_a_solver_error():
    env = CombinedEnvelope(load_car("fst05e"))
    v, ay = np.array([10.0, 20.0]), np.array([0.0, 5.0])
    good = env.ax_max(v, ay)
    assert np.all(np.isfinite(good))
    real = env.lon.ax_conv

    def unconverged(vv, gg):  # the kernel's (ax, converged) with every element flagged
        ax, _conv = real(vv, gg)
        return ax, np.zeros(np.shape(ax), dtype=bool)

    env.lon.ax_conv = unconverged
    with pytest.raises(SolverError, match="did not converge at v = 10.00 m/s"):
        env.ax_max(v, ay)
