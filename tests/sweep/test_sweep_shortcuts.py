"""Exact shortcuts of the sweep path: per-car caches and the compiled ax-only drive state give the numbers of
the full computations."""

import numpy as np

from lapsim.config.loader import load_car
from lapsim.solvers import ggv
from lapsim.vehicle.combined import CombinedEnvelope
from lapsim.vehicle import loads, powertrain


def test_load_model_once_per_car_same_numbers():
    car = load_car("fst05e")
    a = loads.load_model(car)
    assert loads.load_model(car) is a
    b = loads._load_model(car)
    for name in ("c0", "c_v2", "c_ax", "c_ay", "roll_front_per_ay", "roll_rear_per_ay", "lltd_front"):
        assert np.array_equal(getattr(a, name), getattr(b, name))


def test_grip_tables_kept_per_car_equal_fresh_ones():
    car = load_car("fst05e")
    lon = powertrain.Longitudinal(car)
    again = powertrain.Longitudinal(car)
    assert again.grip is lon.grip
    fresh = powertrain._grip_tables([(car, lon.fz_table_max, lon.pt.launch_slip_ratio)], 257, None)[0]
    other = powertrain.Longitudinal(load_car("fst05e"))      # another car object: its own table
    assert other.grip is not lon.grip
    for name in ("fz", "drive", "brake", "kappa_ref"):
        assert np.array_equal(getattr(fresh, name), getattr(lon.grip, name))
        assert np.array_equal(getattr(other.grip, name), getattr(lon.grip, name))


def test_cornering_model_shared_per_car():
    car = load_car("fst05e")
    assert ggv.cornering_model(car) is ggv.cornering_model(car)
    assert ggv.cornering_model(load_car("fst05e")) is not ggv.cornering_model(car)


def test_ax_max_fast_path_equals_state():
    car = load_car("fst05e")
    lon = powertrain.Longitudinal(car)
    v = np.linspace(1.0, 40.0, 64)
    fast = lon.ax_max(v)
    vv = np.broadcast_to(v[:, None], (v.size, lon.pt.n_gears))
    gg = np.broadcast_to(np.arange(lon.pt.n_gears), vv.shape)
    assert np.array_equal(fast, np.max(lon.state(vv, gg).ax, axis=-1))


def test_envelope_ax_max_fast_path_equals_state_path():
    env = CombinedEnvelope(load_car("fst05e"))
    v = np.linspace(3.0, 35.0, 7)[:, None] * np.ones((1, 5))
    ay = np.linspace(0.0, 1.0, 5)[None, :] * env.ay_pm(v[:, 0])[:, None]
    fast = env.ax_max(v, ay)
    env.lon.state = env.lon.state          # an instance attribute: ax_max goes through state()
    slow = env.ax_max(v, ay)
    assert np.array_equal(fast, slow)


def _chunk(events):
    from lapsim.sweep.execute import prepare
    from lapsim.sweep.study import study_from_cli
    from lapsim.sweep.worker import Chunk

    study = study_from_cli("fst05e", list(events), ["mass.front_fraction=linspace(0.42,0.54,2)",
                                                     "aero.cl_a=linspace(2.5,4.0,2)"])
    raw, src, _base, evs = prepare(study)
    return Chunk(raw, src, evs, list(enumerate(study.variants())))


def test_autocross_rows_independent_of_the_other_events_in_the_chunk():
    from lapsim.sweep.worker import run_chunk

    ggv.clear_cache()
    r1 = [r for r in run_chunk(_chunk(["autocross"])) if r["event"] == "autocross"]
    ggv.clear_cache()
    r2 = [r for r in run_chunk(_chunk(["skidpad", "acceleration", "autocross"])) if r["event"] == "autocross"]
    assert len(r1) == 4 and r1 == r2
