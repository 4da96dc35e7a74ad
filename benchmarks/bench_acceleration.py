"""Issue 5 benchmarks: one acceleration run (fst05e, fsae-combustion), one braking run, batches of variants.

The single runs read ``result.trace`` so that they include the trace DataFrame (built lazily: a sweep reads only
the summary).  Batched cases carry the variant count in the name; divide the median by it for the per-variant
cost (issue 7 budget: ≈ 3 ms of core time per variant for the acceleration event; the performance pass aimed at
≤ 10 ms per run and ≤ 4 ms per batched variant).

The numbers are the compiled kernels' (lapsim/vehicle/powertrain_jit.py, brakes_jit.py,
lapsim/events/acceleration_jit.py) when numba is installed; ``LAPSIM_JIT=0 python benchmarks/run.py
acceleration.`` measures the numpy reference.  The first run in a fresh checkout compiles them (≈ 35 s, cached on
disk); the harness's warm-up run absorbs that.  Min of 9 runs, 2-core machine at load ≈ 1 (docs/physics-longitudinal.md
"Speed"):

=================================  ===========  ==========
case                               numpy        compiled
=================================  ===========  ==========
acceleration_fst05e                21.5 ms      5.7 ms
acceleration_fsae_combustion       28.9 ms      6.8 ms
braking_fst05e                     11.5 ms      5.1 ms
acceleration_batch16_combustion    385 ms       65 ms
acceleration_batch100_combustion   2.11 s       0.40 s
acceleration_batch100_fst05e       1.40 s       0.30 s
braking_batch16_fst05e             154 ms       67 ms
=================================  ===========  ==========
"""

from lapsim.config.loader import load_car
from lapsim.events.acceleration import solve as accel, solve_batch
from lapsim.events.braking import solve as brake, solve_batch as brake_batch
from lapsim.track import load_track


def cases():
    ev = load_car("fst05e")
    ic = load_car("fsae-combustion")
    track = load_track("acceleration")
    batch = [load_car("fsae-combustion", [f"powertrain.final_drive={2.0 + 0.15 * k}"]) for k in range(16)]
    # 100 variants: a final-drive sweep of the 6-speed car (every variant its own gearing, top speed and load
    # grid, so nothing is shared but the tire model) and a weight-distribution × downforce sweep of the EV
    batch100_ic = [load_car("fsae-combustion", [f"powertrain.final_drive={2.0 + 0.024 * k:.3f}"])
                   for k in range(100)]
    batch100_ev = [load_car("fst05e", [f"mass.front_fraction={0.40 + 0.015 * (k // 10):.3f}",
                                       f"aero.cl_a={2.5 + 0.15 * (k % 10):.2f}"]) for k in range(100)]
    brake16 = [load_car("fst05e", [f"brakes.balance_front={0.55 + 0.01 * k:.2f}"]) for k in range(16)]
    return [
        ("acceleration_fst05e", lambda: accel(ev, track, {}).trace),
        ("acceleration_fsae_combustion", lambda: accel(ic, track, {}).trace),
        ("braking_fst05e", lambda: brake(ev, None, {})),
        ("acceleration_batch16_combustion", lambda: solve_batch(batch, track, {})),
        ("acceleration_batch100_combustion", lambda: solve_batch(batch100_ic, track, {})),
        ("acceleration_batch100_fst05e", lambda: solve_batch(batch100_ev, track, {})),
        ("braking_batch16_fst05e", lambda: brake_batch(brake16, None, {})),
    ]
