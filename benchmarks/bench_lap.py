"""Lap-event benchmarks (issue 6): the car's GGV and the autocross with it.

* ``ggv_build_fst05e_default_grid`` -- :func:`lapsim.solvers.ggv.build_ggv` on the default 30 x 21 grid (trimmed
  lateral limit over all speeds in one batch + the point-mass combined envelope), no cache.
* ``ggv_build_fst05e_no_trim_part`` -- the same without the trim: top speed, point-mass limit and the table
  (the compiled envelope kernels, lapsim/vehicle/combined_jit.py and lapsim/vehicle/powertrain_jit.py: 48.5 ms with
  numpy, ``LAPSIM_JIT=0``, 5.7 ms compiled; target <= 15 ms).
* ``autocross_fst05e_cached_ggv`` -- ``run_event("autocross")`` on the loaded bundled track (0.5 m) with the GGV
  cached: QSS + drive/energy channels + summary + trace table (target <= 20 ms for the QSS part).
* ``qss_autocross_fst05e_cached_ggv`` -- the QSS alone with the car's cached GGV.
* ``autocross_fst05e_with_ggv_build`` -- the event including the GGV build (cache cleared each time;
  target <= 100 ms).
* ``autocross_fst05e_cached_ggv_trace`` -- the event with its trace table and notes built (what ``lapsim run``
  writes): the QSS channels plus the per-wheel channels (:mod:`lapsim.events.wheels`: the loads and the
  look-up of the car's trim table, built once with its GGV).  ``..._trace_no_wheels`` -- the same event, trace
  and notes with the per-wheel channels left out (the table as before them), for the comparison (issue 19:
  ≤ 1.5x).
* ``autocross_fst05e_with_ggv_build_trace`` -- the event with the GGV build (cache cleared) and its trace: what the
  first ``lapsim run`` of a car pays (the GGV, then the trim table with the trace).
* ``wheel_trim_table_fst05e`` -- the one-time build of that trim table (:func:`lapsim.events.wheels.build_trim_table`
  on the GGV's speeds, with its longitudinal levels), paid by the first trace of a car.
* ``endurance_fst05e_cached_ggv`` -- ``run_event("endurance")`` (25 laps) with the GGV cached, unconstrained.
* ``endurance_fst05e_energy_limited_80pct`` -- the same car with ``accumulator.capacity_kWh`` at 80 % of the
  unconstrained energy: the ``optimal`` strategy's search (issue 18 target: <= 3x the unconstrained run).
* ``endurance_fst05e_lift_and_coast_80pct``, ``endurance_fst05e_power_cap_80pct`` -- the other strategies there
  (power-cap builds the capped car's GGV per step: the GGV cache is warm after the first run).
* ``ggv_build_fst05e_friction_default_grid``, ``autocross_fst05e_friction_with_ggv_build`` -- the same car on
  friction tires (the golden ``config-friction`` tires: mu 1.45/1.55, load sensitivity -1.5e-4/N, peaks at 7 deg
  and kappa 0.1); the trim and fold search on the kernels for every tire model (issue 16 target: the friction-tire
  autocross within 1.25x of the MF car's).
* ``endurance_fst05e_cells_cached_ggv`` -- the unconstrained endurance with the cell model of docs/physics-energy.md
  (10 kWh, no limit binds): the cost of the loss run (kernel ``lap_jit.pack_run``, every lap in order).
* ``endurance_fst05e_cells_pack_limited_cold`` -- with its 45 A cell current limit the pack's power limit binds: the
  rounds of the fixed point (each a capped car's GGV build, the GGV cache cleared before each run).
* ``endurance_fst05e_cells_derated_cold`` -- with the pack thermal model too (40 kJ/K, 30 W/K): the derating search
  to 60 °C (GGV cache cleared before each run).
* ``autocross_sweep_chunk_distinct_x8`` -- a sweep chunk (``run_chunk``, ``solve_batch``) of 8 *distinct*
  variants (``aero.cl_a`` x ``mass.front_fraction``) with the GGV cache cleared before every run, so every variant
  builds its GGV: divide by 8 for the real per-variant cost.  (``bench_sweep``'s ``autocross_x16`` repeats the same
  16 variants, so after its warm-up run every GGV is a cache hit and it measures QSS + channels only.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lapsim.config.loader import load_car
from lapsim.events import run_event
from lapsim.events.wheels import build_trim_table
from lapsim.solvers import ggv as ggv_mod
from lapsim.solvers.qss import solve_qss
from lapsim.track import load_track
from lapsim.vehicle.combined import CombinedEnvelope


def _no_trim(car):
    env = CombinedEnvelope(car)
    vt = ggv_mod.top_speed(car, env.lon)
    sp = np.linspace(ggv_mod.DEFAULT_V_MIN, vt, ggv_mod.DEFAULT_N_SPEEDS)
    lv = np.linspace(0.0, 1.0, ggv_mod.DEFAULT_N_LEVELS)
    ay = env.ay_pm(sp)[:, None] * lv[None, :]
    vv = np.broadcast_to(sp[:, None], ay.shape)
    return env.ax_max(vv, ay), env.ax_min(vv, ay)


def _fst05e_friction():
    from lapsim.config.loader import car_from_dict
    from lapsim.config.toml import read_toml

    path = Path(__file__).resolve().parents[1] / "cars" / "fst05e.toml"
    raw = read_toml(path)
    raw["tires"] = {"model": "friction", "mu_x": 1.45, "mu_y": 1.55, "load_sensitivity": -1.5e-4,
                    "reference_load": 700.0, "peak_slip_angle_deg": 7.0, "peak_slip_ratio": 0.1, "radius": 0.229,
                    "rolling_resistance": 0.015, "wheel_inertia": 0.2}
    return car_from_dict(raw, source=path)


def _with_trace(result):
    return result.trace, result.notes


def _trace_no_wheels(car, circuit):
    """The same event, trace table and notes with the per-wheel channels left out (``lap_wheels`` giving no
    columns and no notes, for this call only): what the trace cost before them."""
    from unittest import mock

    with mock.patch("lapsim.events.lap.lap_wheels", lambda *a, **k: (lambda: ({}, []))):
        return _with_trace(run_event("autocross", car, circuit))


def cases():
    car = load_car("fst05e")
    fric = _fst05e_friction()
    auto = load_track("autocross", mesh=0.5)
    grid = ggv_mod.car_ggv(car)
    run_event("autocross", car, auto)  # warm the caches

    def with_build():
        ggv_mod.clear_cache()
        return run_event("autocross", car, auto)

    from lapsim.sweep.execute import prepare
    from lapsim.sweep.study import study_from_cli
    from lapsim.sweep.worker import Chunk, run_chunk

    study = study_from_cli("fst05e", ["autocross"], ["mass.front_fraction=linspace(0.44,0.50,2)",
                                                     "aero.cl_a=linspace(2.5,4.0,4)"])
    raw, src, _base, evs = prepare(study)
    chunk = Chunk(raw, src, evs, list(enumerate(study.variants())))

    def distinct_chunk():
        ggv_mod.clear_cache()
        rows = run_chunk(chunk)
        assert len(rows) == 8 and all(r["status"] == "ok" for r in rows)
        return rows

    def fric_with_build():
        ggv_mod.clear_cache()
        return run_event("autocross", fric, auto)

    endu = load_track("endurance", mesh=0.5)
    e0 = run_event("endurance", car, endu).summary["energy_kWh"]
    limited = load_car("fst05e", [f"accumulator.capacity_kWh={0.8 * e0!r}"])
    run_event("endurance", limited, endu)

    def strategy(name):
        return lambda: run_event("endurance", limited, endu, {"energy_strategy": name})

    cells = ["accumulator.capacity_kWh=10.0", "accumulator.cells_series=140", "accumulator.cells_parallel=4",
             "accumulator.cell_soc=[0.0, 0.1, 0.2, 0.5, 0.8, 0.9, 1.0]",
             "accumulator.cell_ocv_V=[3.0, 3.45, 3.55, 3.7, 3.95, 4.05, 4.2]", "accumulator.cell_resistance_ohm=0.012"]
    with_cells = load_car("fst05e", cells)
    pack_limited = load_car("fst05e", [*cells, "accumulator.cell_current_max_A=45.0"])
    derated = load_car("fst05e", [*cells, "accumulator.cell_current_max_A=45.0",
                                  "accumulator.heat_capacity_J_per_K=40000.0", "accumulator.cooling_W_per_K=30.0"])
    run_event("endurance", with_cells, endu)

    def cold(car):
        def run():
            ggv_mod.clear_cache()
            return run_event("endurance", car, endu)
        return run

    return [
        ("ggv_build_fst05e_default_grid", lambda: ggv_mod.build_ggv(car)),
        ("endurance_fst05e_cached_ggv", lambda: run_event("endurance", car, endu)),
        ("endurance_fst05e_energy_limited_80pct", strategy("optimal")),
        ("endurance_fst05e_lift_and_coast_80pct", strategy("lift-and-coast")),
        ("endurance_fst05e_power_cap_80pct", strategy("power-cap")),
        ("endurance_fst05e_cells_cached_ggv", lambda: run_event("endurance", with_cells, endu)),
        ("endurance_fst05e_cells_pack_limited_cold", cold(pack_limited)),
        ("endurance_fst05e_cells_derated_cold", cold(derated)),
        ("ggv_build_fst05e_no_trim_part", lambda: _no_trim(car)),
        ("qss_autocross_fst05e_cached_ggv", lambda: solve_qss(auto, grid)),
        ("autocross_fst05e_cached_ggv", lambda: run_event("autocross", car, auto)),
        ("autocross_fst05e_with_ggv_build", with_build),
        ("autocross_fst05e_with_ggv_build_trace", lambda: _with_trace(with_build())),
        ("autocross_fst05e_cached_ggv_trace", lambda: _with_trace(run_event("autocross", car, auto))),
        ("autocross_fst05e_cached_ggv_trace_no_wheels", lambda: _trace_no_wheels(car, auto)),
        ("wheel_trim_table_fst05e",
         lambda: build_trim_table(car, grid.speed, ay_max=grid.ay_max(grid.speed), ggv=grid)),
        ("autocross_sweep_chunk_distinct_x8", distinct_chunk),
        ("ggv_build_fst05e_friction_default_grid", lambda: ggv_mod.build_ggv(fric)),
        ("autocross_fst05e_friction_with_ggv_build", fric_with_build),
    ]
