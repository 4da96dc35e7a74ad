"""Tire benchmarks: one combined-slip Magic Formula evaluation over 10^6 points (target <= 0.5 s), and the small
calls the steady-state and transient solvers make (4, 40 and 400 wheel states as (n/4, 4) blocks with the car's
sides +1, -1, +1, -1; each case is 100 calls, so its time in ms is the per-call cost in units of 10 µs), on the
compiled kernel (``lapsim.tires.mf52_jit``, the one implementation; the numpy column below is the removed numpy
implementation, for the record).

Per call (bundled fsae_10in_generic.tir, 2-core development machine, min of 7 runs; docs/tires.md "Speed"):

    states      numpy path    compiled kernel
    4           247 µs        15.8 µs
    40          263 µs        34.3 µs
    400         392 µs         218 µs
    10^6        308 ms         261 ms     (mf52_combined_1e6, one call, 2 threads)

"""

from __future__ import annotations

from pathlib import Path

N_POINTS = 1_000_000
TIR = Path(__file__).resolve().parents[1] / "tires" / "fsae_10in_generic.tir"


def _mf_case():
    import numpy as np

    from lapsim.tires.mf52 import MagicFormula52

    tire = MagicFormula52.from_tir(TIR)
    rng = np.random.default_rng(0)
    fz = rng.uniform(200.0, 2000.0, N_POINTS)
    kappa = rng.uniform(-0.3, 0.3, N_POINTS)
    alpha = rng.uniform(-0.3, 0.3, N_POINTS)
    gamma = rng.uniform(-0.05, 0.05, N_POINTS)

    def run():
        tire.forces(fz, kappa, alpha, gamma, 1)

    return run


def _mf_small_case(states):
    import numpy as np

    from lapsim.tires.mf52 import MagicFormula52

    tire = MagicFormula52.from_tir(TIR)
    rng = np.random.default_rng(1)
    shape = (states // 4, 4)
    fz = rng.uniform(200.0, 2000.0, shape)
    kappa = rng.uniform(-0.3, 0.3, shape)
    alpha = rng.uniform(-0.3, 0.3, shape)
    gamma = rng.uniform(-0.05, 0.05, shape)
    side = np.array([1.0, -1.0, 1.0, -1.0])

    def run():
        for _ in range(100):
            tire.forces(fz, kappa, alpha, gamma, side)

    return run


def _friction_case():
    import numpy as np

    from lapsim.tires.friction import FrictionTire

    tire = FrictionTire(1.5, 1.6, load_sensitivity=-1e-4)
    rng = np.random.default_rng(0)
    fz = rng.uniform(200.0, 2000.0, N_POINTS)
    kappa = rng.uniform(-0.3, 0.3, N_POINTS)
    alpha = rng.uniform(-0.3, 0.3, N_POINTS)
    return lambda: tire.forces(fz, kappa, alpha)


def cases():
    return [("mf52_combined_1e6", _mf_case()), ("friction_combined_1e6", _friction_case()),
            *((f"mf52_combined_{n}_states_x100", _mf_small_case(n)) for n in (4, 40, 400))]
