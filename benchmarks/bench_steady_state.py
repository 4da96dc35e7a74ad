"""Steady-state cornering benchmarks: one skid-pad solve with MF tires (target ≤ 20 ms), a batched
lateral_limit over 30 speeds (the GGV's lateral envelope, target ≈ 60 ms).

Measured on the shared 2-core development machine (median of 5-7 runs, minimum in brackets; the per-variant sweep
cost is ``sweep.skidpad_x16`` in bench_sweep.py ÷ 16).  "first" = before the batched search work, "sparse J" =
sparse forward-difference Jacobians (docs/performance.md, "Cornering limit", fifth pass), "MF fast" = after the Magic Formula
small-call fast path (docs/tires.md, Speed), "now" = the solver's per-call overhead cut (sixth pass; all bit for
bit the same results, tests/solvers/test_steady_state_bitexact.py):

    case                                   first          sparse J       MF fast        now
    skidpad_limit_mf_both_directions       94 ms (71)     57 ms (57)     44.7 ms (44.6)  37.7 ms (37.5)
    skidpad_event_mf                       97 ms (71)     60 ms (60)     47.6 ms (47.5)  40.5 ms (40.4)
    lateral_limit_mf_30_speeds             274 ms (257)   149 ms (149)   122 ms (122)    108 ms (108)
    lateral_limit_mf_30_speeds_stacked_x8  --             557 ms (555)   528 ms (516)    500 ms (500) = 62.5 ms/car
    skid pad per variant in a sweep        115 ms (77)    11.4 ms        (not re-measured)

``lateral_limit_mf_30_speeds_stacked_x8``: 8 distinct cars (``aero.cl_a`` 2.5..4.0) sharing the tire objects,
each with its own 30-speed grid, in one stacked :func:`lateral_limit` (what ``ggv_batch`` does in a sweep chunk);
every car's result equals its single call exactly.  The single call is overhead-bound on a batch of 31
elements; the stacked one is compute-bound (MF 5.2 evaluation ≈ 65 % before the sparse Jacobians, ≈ 26 000
residual rows per car).  The skid-pad limit now spends ≈ 18 ms in tire calls and ≈ 18 ms in the solver's own
numpy/Python work.
With the compiled kernels and the fold search (docs/performance.md, "Cornering limit", "Seventh pass"; medians of 7):
skidpad_limit_mf_both_directions 4.6 ms, skidpad_event_mf 6.1 ms, lateral_limit_mf_30_speeds 8.2 ms,
lateral_limit_mf_30_speeds_stacked_x8 46.5 ms (5.8 ms per car); the table above is the numpy path's history.
docs/performance.md ("History", "Cornering limit") lists what changed and what is left.
"""

from pathlib import Path

import numpy as np

from lapsim.config.loader import load_car
from lapsim.events import run_event
from lapsim.solvers.steady_state import CorneringModel, lateral_limit, limit_on_radius
from lapsim.track.types import SkidpadTrack

_CAR = Path(__file__).resolve().parents[1] / "cars" / "fst05e.toml"


def cases():
    car = load_car(_CAR)
    track = SkidpadTrack(name="skidpad", radius=9.125)
    speeds = np.linspace(8.0, 35.0, 30)
    # 8 distinct cars (aero.cl_a) sharing the tire objects, their own speed grids: one stacked lateral_limit
    cars8 = [load_car(_CAR, [f"aero.cl_a={cl:.2f}"]) for cl in np.linspace(2.5, 4.0, 8)]
    models8 = [CorneringModel(c) for c in cars8]
    speeds8 = [np.linspace(8.0, 33.0 + i, 30) for i in range(8)]
    return [
        ("lateral_limit_mf_30_speeds_stacked_x8",
         lambda: lateral_limit(CorneringModel.stacked(models8), speeds8)),
        ("skidpad_limit_mf_both_directions", lambda: limit_on_radius(car, np.array([9.125, 9.125]),
                                                                     np.array([-1.0, 1.0]))),
        ("skidpad_event_mf", lambda: run_event("skidpad", car, track)),
        ("lateral_limit_mf_30_speeds", lambda: lateral_limit(car, speeds)),
    ]
