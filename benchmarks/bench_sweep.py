"""Sweep benchmarks: per-variant cost of the events that exist, and of the sweep machinery itself.

Cases (names carry the variant count; divide the median by it for the per-variant cost):

* ``build_car_x256``: applying a variant's values to the raw car dict and validating it (``build_car``), the
  fixed cost every variant pays before any event runs.
* ``machinery_quick_x256``: a whole in-process chunk with a closed-form event (no solver) -- the sweep
  layer's own overhead per variant (copy, validate, event call, row building).
* ``<event>_x16``: one in-process chunk of 16 variants (``mass.front_fraction`` × ``aero.cl_a``) per event
  module that is available (skidpad, acceleration, autocross ...), using ``solve_batch`` when the module has it.
* ``sweep_jobs2_x32``: ``run_sweep`` of 32 variants of every available event on 2 worker processes, with
  table assembly (process start-up included); ``sweep_jobs2_x256`` the same with 256 variants:
  (x256 − x32) / 224 is the marginal wall time per variant (benchmarks/report.py's issue-7 row).

The issue's target is 10 000 variants of skidpad + acceleration + autocross in ≤ 60 s on 2 cores, i.e.
≈ 12 ms of core time per variant for all three events.
"""

from __future__ import annotations

import importlib
import math
import sys
import types
from pathlib import Path

N_EVENT = 16


def _quick_module():
    name = "lapsim_bench_quick_event"
    if name not in sys.modules:
        mod = types.ModuleType(name)

        def solve(car, track, options):
            from lapsim.results import Result

            a = car.powertrain.torque[0] * car.powertrain.final_drive / car.tires_rear.radius / car.mass.total
            return Result("quick", car, {"time_s": math.sqrt(2 * track.length / a)})

        mod.solve, mod.DEFAULT_TRACK = solve, "acceleration"
        sys.modules[name] = mod
    return name


def _available(names=("skidpad", "acceleration", "autocross")):
    from lapsim.events import EVENTS

    out = []
    for n in names:
        try:
            importlib.import_module(EVENTS[n])
        except Exception:  # noqa: BLE001 - not landed yet
            continue
        out.append(n)
    return out


def _chunk(events, n, car="fst05e"):
    from lapsim.sweep.execute import prepare
    from lapsim.sweep.study import study_from_cli
    from lapsim.sweep.worker import Chunk

    side = max(1, int(math.sqrt(n)))
    study = study_from_cli(car, list(events), [f"mass.front_fraction=linspace(0.42,0.54,{side})",
                                               f"aero.cl_a=linspace(2.5,4.0,{math.ceil(n / side)})"])
    raw, src, _base, evs = prepare(study)
    return study, Chunk(raw, src, evs, list(enumerate(study.variants()))[:n])


def cases():
    from lapsim.events import EVENTS
    from lapsim.sweep.execute import run_sweep
    from lapsim.config.loader import variant_builder
    from lapsim.sweep.worker import run_chunk

    out = []
    from lapsim.sweep.execute import prepare
    from lapsim.sweep.study import EventSpec, Study
    from lapsim.sweep.axes import make_axis

    EVENTS.setdefault("quick", _quick_module())
    study = Study(car="fst05e", events=[EventSpec("quick")],
                  axes=[make_axis("mass.front_fraction", "linspace(0.42,0.54,16)"),
                        make_axis("aero.cl_a", "linspace(2.5,4.0,16)")])
    raw, src, _base, evs = prepare(study)
    from lapsim.sweep.worker import Chunk

    variants = study.variants()
    chunk = Chunk(raw, src, evs, list(enumerate(variants)))
    # a sweep chunk's car building (one builder per chunk, as lapsim.sweep.worker.run_chunk does)
    out.append(("build_car_x256", lambda: [b(v) for b in [variant_builder(raw, Path(src))] for v in variants]))
    out.append(("machinery_quick_x256", lambda: run_chunk(chunk)))
    avail = _available()
    for ev in avail:
        _s, c = _chunk([ev], N_EVENT)
        out.append((f"{ev}_x{N_EVENT}", lambda c=c: run_chunk(c)))
    if avail:
        s32, _c = _chunk(avail, 32)
        out.append(("sweep_jobs2_x32_" + "+".join(avail), lambda: run_sweep(s32, jobs=2, chunk_size=8)))
        # the same with 256 variants (default chunking): (t256 − t32) / 224 is the marginal cost per variant,
        # without the worker processes' start-up
        s256, _c = _chunk(avail, 256)
        out.append(("sweep_jobs2_x256_" + "+".join(avail), lambda: run_sweep(s256, jobs=2)))
    return out
