"""Batched acceleration/straight-line kernels: a variant's result never depends on the rest of the batch
(issue 5: per-variant step control; issue 7: identical rows whatever the chunking), and the stacked kernel is
Longitudinal.state (issue 5 performance work)."""

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.events.acceleration import solve, solve_batch
from lapsim.track import AccelerationTrack
from lapsim.vehicle.powertrain import DriveBatch, longitudinal, longitudinal_many
from longitudinal_cars import closed_car

FS = AccelerationTrack("fs", 75.0, 0.3)


def _cars():
    return [load_car("fsae-combustion"), load_car("fst05e"),
            load_car("fsae-combustion", ["powertrain.final_drive=3.5"]),
            load_car("fst05e", ["powertrain.power_limit=40000"]),
            load_car("fsae-combustion", ["mass.front_fraction=0.40"]),
            closed_car("all", rpm=[0.0, 8000.0, 16000.0], torque=[300.0, 280.0, 150.0], final_drive=6.0,
                       power_limit=60000.0, tires={"load_sensitivity": -1e-4})]


def _same(a, b):
    assert a.summary == b.summary
    assert a.trace.equals(b.trace)


def test_row_identical_whatever_the_chunk_composition():
    cars = _cars()
    full = solve_batch(cars, FS, {})
    # other compositions and orders: every variant's row and trace exactly equal
    for chunk in ([0, 2], [2, 0, 5], [1, 3], [4, 1, 0], [5, 4, 3, 2, 1, 0]):
        part = solve_batch([cars[i] for i in chunk], FS, {})
        for i, r in zip(chunk, part):
            _same(r, full[i])
    # a one-car batch through the batched integrator is the same run too
    for i in (0, 1):
        _same(solve_batch([cars[i]], FS, {"batched": True})[0], full[i])


def test_single_equals_batched_1e12():
    cars = _cars()
    batch = solve_batch(cars, FS, {})
    for car, rb in zip(cars, batch):
        r1 = solve(car, FS, {})
        for k, v in r1.summary.items():
            if isinstance(v, float):
                assert rb.summary[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
            else:
                assert rb.summary[k] == v, k
        assert len(rb.trace) == len(r1.trace)
        for col in ("t_s", "v_mps", "ax_mps2", "rpm", "power_W", "fz_rl_N"):
            np.testing.assert_allclose(rb.trace[col], r1.trace[col], rtol=1e-12, atol=1e-9)


LAYOUTS = [dict(drive="rear"), dict(drive="front"), dict(drive="all"), dict(drive="all", torque_split_front=0.35),
           dict(drive="all", layout="per_axle", motors=2), dict(drive="all", torque_split_front=0.4,
                                                                 layout="per_axle", motors=2),
           dict(drive="rear", differential="locked", mass={"left_fraction": 0.46}),
           dict(drive="rear", differential="limited_slip", lsd_bias_ratio=2.0, lsd_preload=20.0,
                mass={"left_fraction": 0.45}),
           dict(drive="rear", launch_slip_ratio=0.08)]


@pytest.mark.parametrize("kw", LAYOUTS)
def test_drive_batch_is_longitudinal_state(kw):
    kw = dict(kw)
    kw.setdefault("motors", 1)
    base = dict(rpm=[0.0, 6000.0, 12000.0], torque=[260.0, 240.0, 120.0], gear_ratios=[3.0, 2.0, 1.5],
                final_drive=3.0, power_limit=50000.0, tires={"load_sensitivity": -1.2e-4, "wheel_inertia": 0.3},
                motor_inertia=0.01, aero={"cl_a": 3.0, "cd_a": 1.2})
    base.update(kw)
    # the second car: another ratio and another torque curve (one interpolation per curve in the batch)
    cars = [closed_car(**base), closed_car(**{**base, "final_drive": 3.6, "torque": [250.0, 250.0, 100.0]})]
    lons = longitudinal_many(cars)
    batch = DriveBatch(lons)
    v = np.linspace(0.0, 45.0, 91)
    vv = np.tile(v, (2, 3))
    gg = np.tile(np.repeat(np.arange(3), v.size), (2, 1))
    ss = np.zeros(vv.shape, dtype=bool)
    ss[:, ::7] = True  # some elements with the drive cut
    st = batch.state(vv, gg, ss)
    for k, car in enumerate(cars):
        ref = longitudinal(car).state(vv[k], gg[k], ss[k])
        # the grip tables are the same tables
        np.testing.assert_array_equal(lons[k].grip.drive, longitudinal(car).grip.drive)
        # the same drive-point kernel, element by element: the same numbers
        for f in ref.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(st, f)[k], getattr(ref, f), err_msg=f)


def test_lazy_trace_pickles_and_copies():
    import copy
    import dataclasses
    import pickle

    r = solve(load_car("fst05e"), FS, {})
    r2 = pickle.loads(pickle.dumps(r))
    assert r2.summary == r.summary and r2.trace.equals(r.trace)
    assert dataclasses.replace(r, notes=[]).trace.equals(r.trace)
    assert copy.deepcopy(r).trace.equals(r.trace)
