"""Skid-pad event (issue 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cornering_cars import car, mf_dict
from lapsim.constants import CORNERS, G
from lapsim.errors import InputError
from lapsim.events import run_event
from lapsim.track.types import SkidpadTrack


def test_skidpad_summary_and_trace():
    c = car(mf_dict())
    res = run_event("skidpad", c, SkidpadTrack(name="t", radius=9.125))
    s = res.summary
    for key in ("time_s", "ay_g", "speed_mps", "beta_deg", "steer_deg", "steering_wheel_deg", "limit",
                *[f"fz_{w}_N" for w in CORNERS], *[f"alpha_{w}_deg" for w in CORNERS]):
        assert key in s
    assert s["time_s"] == pytest.approx(0.5 * (s["time_right_s"] + s["time_left_s"]))
    assert s["time_left_s"] == pytest.approx(2 * math.pi * 9.125 / s["speed_mps"])
    assert s["ay_g"] == pytest.approx(s["speed_mps"] ** 2 / 9.125 / G)
    assert s["limit"] in ("total grip", "front axle", "rear axle", "yaw balance")
    t = res.trace
    assert list(t["direction"]) == ["right", "left"]
    for ch in ("fz", "alpha", "kappa", "fx", "fy"):
        for w in CORNERS:
            assert any(col.startswith(f"{ch}_{w}") for col in t.columns)
    # loads sum to weight + downforce
    v = t["v_mps"].to_numpy()
    down = 0.5 * 1.225 * 2.5 * v * v
    fz = t[[f"fz_{w}_N" for w in CORNERS]].to_numpy().sum(axis=1)
    np.testing.assert_allclose(fz, 280.0 * G + down, rtol=1e-9)


def test_skidpad_asymmetric_car_gives_different_laps():
    c = car(mf_dict(mass={"left_fraction": 0.53}))
    s = run_event("skidpad", c, SkidpadTrack(name="t", radius=9.125)).summary
    assert s["time_right_s"] != pytest.approx(s["time_left_s"], rel=1e-4)


def test_skidpad_rejects_options():
    with pytest.raises(InputError):
        run_event("skidpad", car(mf_dict()), SkidpadTrack(name="t"), {"speed_mps": 10.0})


def test_tighter_line_is_faster():
    c = car(mf_dict())
    a = run_event("skidpad", c, SkidpadTrack(name="a", radius=9.125)).summary["time_s"]
    b = run_event("skidpad", c, SkidpadTrack(name="b", radius=8.6)).summary["time_s"]
    assert b < a


def test_solve_batch_rows_equal_single_solves():
    """The stacked batch (cars sharing the tire object) gives each car's single solve within 1e-9 relative,
    whatever else is in the batch; a torque-vectoring car and an invalid entry go their own way."""
    from lapsim.events import skidpad

    track = SkidpadTrack(name="t", radius=9.125)
    cars = [car(mf_dict(mass={"front_fraction": ff}, aero={"cl_a": cl})) for ff, cl in
            ((0.44, 2.5), (0.5, 3.0), (0.47, 1.0))]
    cars.append(car(mf_dict(mass={"left_fraction": 0.53})))
    batch = skidpad.solve_batch(cars, track, {})
    assert len(batch) == len(cars)
    for c, rb in zip(cars, batch):
        rs = skidpad.solve(c, track, {})
        for key, value in rs.summary.items():
            if isinstance(value, float):
                assert rb.summary[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
            else:
                assert rb.summary[key] == value, key
        assert rb.notes == rs.notes
        np.testing.assert_allclose(rb.trace.select_dtypes("number").to_numpy(),
                                   rs.trace.select_dtypes("number").to_numpy(), rtol=1e-9, atol=1e-9)
    # batch composition: the same car alone in a smaller batch
    again = skidpad.solve_batch(cars[1:3], track, {})
    assert again[0].summary["time_s"] == pytest.approx(batch[1].summary["time_s"], rel=1e-9)


def test_batch_notes_of_clipping_cars_equal_single_solves():
    """A batch that clipped tire inputs gives each car its own notes (evaluated alone when read, whatever the tires
    counted in between); they pickle as a list."""
    import pickle

    from lapsim.events import skidpad

    track = SkidpadTrack(name="t", radius=9.125)
    cars = [car(mf_dict(mass={"front_fraction": ff}, aero={"cl_a": cl})) for ff, cl in
            ((0.35, 0.5), (0.45, 2.5), (0.35, 2.5), (0.3, 0.5))]
    batch = skidpad.solve_batch(cars, track, {})
    tire = cars[0].tires()[0]
    tire.forces(np.array([10.0, 5000.0]), 0.0, 0.0)  # clippings counted outside any solve
    single = [skidpad.solve(c, track, {}).notes for c in cars]
    assert any("FZMIN" in n for notes in single for n in notes) and not single[1]
    tire.forces(np.array([10.0]), 0.0, 0.0)
    for r, notes in zip(batch, single):
        assert r.notes == notes
    again = skidpad.solve_batch(cars[:1], track, {})[0]
    assert pickle.loads(pickle.dumps(skidpad.solve_batch(cars, track, {})[0])).notes == single[0] == again.notes
