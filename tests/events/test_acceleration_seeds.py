"""Seed validation of the acceleration event (issue 5): seed 000 FST 05e numbers, seed 001 batch trends."""

import math

import numpy as np
import pytest

from lapsim.config.loader import car_from_dict, load_car
from lapsim.config.toml import read_toml
from lapsim.bundled import resolve
from lapsim.constants import G
from lapsim.events.acceleration import solve, solve_batch
from lapsim.track import AccelerationTrack

FROM_REST = AccelerationTrack("from rest", 75.0, 0.0)
FS = AccelerationTrack("fs", 75.0, 0.3)


def test_seed000_fst05e_from_rest():
    # seed 000 §4.10.1: 4.073 s over 75 m from the start of acceleration; 0-100 km/h 2.94 s.
    # tires.lambda_mu_x is tuned to the 4.073 s (cars/fst05e.toml); 0-100 is a prediction.
    r = solve(load_car("fst05e"), FROM_REST, {})
    assert r.summary["time_s"] == pytest.approx(4.073, rel=0.03)
    assert r.summary["time_0_100_s"] == pytest.approx(2.94, rel=0.05)
    assert r.summary["traction_limited_s"] > 0.5  # launch is traction-limited (seed notes §3.1)
    assert r.summary["shifts"] == 0


def test_seed000_fst05e_fs_staging_shorter():
    car = load_car("fst05e")
    rest = solve(car, FROM_REST, {}).summary
    fs = solve(car, FS, {}).summary
    gain = rest["time_s"] - fs["time_s"]
    est = math.sqrt(0.6 / (rest["ax_launch_g"] * G)) - 0.3 / fs["trap_speed_mps"]
    assert 0.15 < gain < 0.3
    assert gain == pytest.approx(est, rel=0.03)


def _combustion(**set_):
    return load_car("fsae-combustion", [f"{k}={v}" for k, v in set_.items()])


def test_seed001_final_drive_interior_optimum():
    # seed 001 fig. 5: acceleration time vs final drive has a minimum; everything else held fixed
    fds = [2.0, 2.4, 2.7, 3.0, 3.4, 3.9, 4.4]
    t = np.array([r.summary["time_s"] for r in solve_batch(
        [_combustion(**{"powertrain.final_drive": f}) for f in fds], FS, {})])
    i = int(np.argmin(t))
    assert 0 < i < len(fds) - 1
    assert t[0] > t[i] + 0.05 and t[-1] > t[i] + 0.05


def _closed_combustion(**changes):
    """The seed 001 car reduced so the whole run is traction-limited and the closed form holds:
    load-insensitive friction tires, no aero, rolling resistance or inertia, an engine that never limits."""
    raw = read_toml(resolve("fsae-combustion", "cars"))
    raw["tires"] = {"model": "friction", "mu_x": 1.5, "mu_y": 1.5, "radius": 0.23, "rolling_resistance": 0.0,
                    "wheel_inertia": 0.0}
    raw["aero"] = {}
    raw["powertrain"] = {"kind": "electric", "drive": "rear", "rpm": [0.0, 1e5], "torque": [1e4, 1e4],
                         "differential": "open"}
    for key, value in changes.items():
        table, k = key.split(".")
        raw[table][k] = value
    return car_from_dict(raw)


def test_seed001_wheelbase_trend_and_closed_form_slope():
    # seed 001 fig. 17: shorter wheelbase is faster, and the gain grows as it shrinks (RWD), until the front
    # lifts.  Held fixed: everything else in cars/fsae-combustion.toml (mass, CG height, 53 % rear, ...).
    wbs = np.array([1.3, 1.4, 1.5, 1.6, 1.7, 1.8])
    t = np.array([r.summary["time_s"] for r in solve_batch(
        [_combustion(**{"geometry.wheelbase": w}) for w in wbs], FS, {})])
    assert np.all(np.diff(t) > 0)            # shorter is faster
    assert np.all(np.diff(t, 2) < 0)         # ... with a growing gain as it shrinks (concave rising)
    # slope of the closed form t = sqrt(2L/a), a = μg(1−f)/(1 − μh/l) on the fully traction-limited car
    mu, f, h, length = 1.5, 0.47, 0.30, 75.0
    rs = solve_batch([_closed_combustion(**{"geometry.wheelbase": w}) for w in wbs], FROM_REST, {})
    tc = np.array([r.summary["time_s"] for r in rs])
    a = mu * G * (1 - f) / (1 - mu * h / wbs)
    assert tc == pytest.approx(np.sqrt(2 * length / a), rel=1e-3)
    slope_sim = np.diff(tc) / np.diff(wbs)
    slope_cf = np.diff(np.sqrt(2 * length / a)) / np.diff(wbs)
    assert slope_sim == pytest.approx(slope_cf, rel=1e-3)
    # until the front lifts: a = g·f·l/h caps it; a very short car is wheelie-limited
    r = solve(_closed_combustion(**{"geometry.wheelbase": 0.5, "mass.cg_height": 0.35}), FROM_REST, {})
    assert r.summary["wheelie_limited_s"] > 0
    assert r.summary["ax_peak_g"] == pytest.approx(0.47 * 0.5 / 0.35, rel=1e-6)


def test_seed001_rear_weight_trend_and_closed_form_slope():
    # seed 001 fig. 18: more weight on the rear is faster, with diminishing returns (in time)
    ffs = np.array([0.3, 0.35, 0.4, 0.47, 0.55, 0.65])
    t = np.array([r.summary["time_s"] for r in solve_batch(
        [_combustion(**{"mass.front_fraction": f}) for f in ffs], FS, {})])
    assert np.all(np.diff(t) > 0)   # more front weight (less rear) is slower
    slope = np.diff(t) / np.diff(ffs)
    assert np.all(np.diff(slope) > 0)  # diminishing returns: each shift of weight rearwards gains less
    # ... until the front lifts: with 80 % on the rear the launch is wheelie-limited and slower again
    r20 = solve(_combustion(**{"mass.front_fraction": 0.2}), FS, {}).summary
    assert r20["wheelie_limited_s"] > 0 and r20["time_s"] > t[0]
    mu, h, l, length = 1.5, 0.30, 1.55, 75.0
    tc = np.array([r.summary["time_s"] for r in solve_batch(
        [_closed_combustion(**{"mass.front_fraction": f}) for f in ffs], FROM_REST, {})])
    a = mu * G * (1 - ffs) / (1 - mu * h / l)
    assert tc == pytest.approx(np.sqrt(2 * length / a), rel=1e-3)
    assert np.diff(tc) / np.diff(ffs) == pytest.approx(np.diff(np.sqrt(2 * length / a)) / np.diff(ffs), rel=1e-3)
