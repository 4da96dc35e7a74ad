"""A second test-only event for the sweep tests (registered as ``quick2``): no ``solve_batch``, so the worker
loops ``solve``.  A real, cheap computation: the standing-start time over the track at the car's tractive
acceleration F/m, plus the time to cover the staging distance."""

from __future__ import annotations

import math

DEFAULT_TRACK = "acceleration"


def solve(car, track, options):
    from lapsim.results import Result

    force = car.powertrain.torque[0] * car.powertrain.final_drive / car.tires_rear.radius
    a = force / car.mass.total
    t = math.sqrt(2.0 * (track.length + track.staging) / a) - math.sqrt(2.0 * track.staging / a)
    return Result("quick2", car, {"time_s": t, "trap_speed_mps": a * math.sqrt(2.0 * (track.length + track.staging) / a)})


def test_quick2_is_kinematics():
    from conftest import make_car
    from lapsim.track import load_track

    car = make_car()
    r = solve(car, load_track("acceleration"), {})
    a = 100.0 * 4.0 / 0.228 / 250.0
    assert math.isclose(r.summary["trap_speed_mps"] ** 2, 2 * a * 75.3, rel_tol=1e-12)
