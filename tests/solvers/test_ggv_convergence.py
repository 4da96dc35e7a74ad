"""The GGV refuses a drive state whose slip fixed point did not converge (never a made-up envelope)."""

import dataclasses

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.errors import SolverError
from lapsim.solvers.ggv import CombinedEnvelope


def test_unconverged_drive_state_is_a_solver_error():
    env = CombinedEnvelope(load_car("fst05e"))
    v, ay = np.array([10.0, 20.0]), np.array([0.0, 5.0])
    good = env.ax_max(v, ay)
    assert np.all(np.isfinite(good))
    real_state = env.lon.state

    def unconverged(vv, gg):
        st = real_state(vv, gg)
        return dataclasses.replace(st, converged=np.zeros(np.shape(st.ax), dtype=bool))

    env.lon.state = unconverged
    with pytest.raises(SolverError, match="did not converge at v = 10.00 m/s"):
        env.ax_max(v, ay)
