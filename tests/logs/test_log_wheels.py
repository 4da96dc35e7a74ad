"""Logged steering, body slip and wheel loads: recognised by their standard names with their units, and laid over
the lap trace's four-wheel channels (lapsim.events.wheels) by ``lapsim log overlay``.  A log of the simulated lap
itself (100 Hz, sensor noise) differs by the noise only; a steering sensor with a 5° offset shows as 5° RMS."""

from __future__ import annotations

import json

import numpy as np
import pytest
from log_helpers import run_cli, run_lap

from lapsim.constants import CORNERS
from lapsim.logs.laps import split_laps
from lapsim.logs.overlay import overlay, plot_overlay
from lapsim.logs.read import read_log
from lapsim.logs.track import pick_lap
from lapsim.solvers.ggv import car_ggv

NOISE = {"sw": 0.5, "beta": 0.1, "fz": 20.0, "damper": 0.3e-3}   # deg, deg, N, m (1 sigma)


def _plain_log(trace, rate=100.0, seed=3, sw_offset=0.0):
    """A plain CSV with the units in the header: the trace on a uniform time base, loads in kN."""
    rng = np.random.default_rng(seed)
    t1 = trace["t_s"].to_numpy(float)
    t = np.arange(0.0, t1[-1], 1.0 / rate)
    cols = {"Time [s]": t}

    def at(name):
        # (a sensor reads everywhere: where the simulation has no trim, the log bridges the gap linearly)
        y = trace[name].to_numpy(float)
        ok = np.isfinite(y)
        return np.interp(t, t1, np.interp(t1, t1[ok], y[ok]))

    cols["Ground Speed [km/h]"] = at("v_mps") * 3.6 + rng.normal(0, 0.1, t.size)
    cols["Long Accel [m/s/s]"] = at("ax_mps2")
    cols["Lat Accel [m/s/s]"] = at("ay_mps2")
    cols["Steering Wheel Angle [deg]"] = at("steering_wheel_deg") + sw_offset + rng.normal(0, NOISE["sw"], t.size)
    cols["Body Slip Angle [deg]"] = at("beta_deg") + rng.normal(0, NOISE["beta"], t.size)
    for c in CORNERS:
        cols[f"Wheel Load {c.upper()} [kN]"] = (at(f"fz_{c}_N") + rng.normal(0, NOISE["fz"], t.size)) / 1000.0
        cols[f"Damper Pos {c.upper()} [mm]"] = (at(f"damper_travel_{c}_m")
                                                 + rng.normal(0, NOISE["damper"], t.size)) * 1000.0
    head = ",".join(cols)
    rows = np.column_stack(list(cols.values()))
    return head + "\n" + "\n".join(",".join(f"{x:.6f}" for x in r) for r in rows) + "\n"


@pytest.fixture(scope="module")
def lap():
    return run_lap("conemap-example")


def test_channels_recognised_with_units(lap, tmp_path):
    path = tmp_path / "log.csv"
    path.write_text(_plain_log(lap.trace))
    log = read_log(path)
    assert {"steer", "body_slip", "wheel_load_fl", "wheel_load_rr", "damper_fl", "damper_rr"} <= set(log.found())
    assert log.sources["damper_travel_fl_m"][:2] == ("Damper Pos FL", "mm")
    assert log.sources["fz_fl_N"][:2] == ("Wheel Load FL", "kN")
    # kN -> N: the logged loads sum to weight + downforce (the simulation's) within the noise
    total = sum(log.get(f"wheel_load_{c}") for c in CORNERS)
    v = log.get("speed")
    car = lap.car
    from lapsim.constants import G
    from lapsim.vehicle.mass import mass_properties

    expected = mass_properties(car).m * G + 0.5 * car.aero.air_density * car.aero.cl_a * v * v
    assert np.abs(total - expected).mean() < 60.0


@pytest.mark.parametrize("offset", [0.0, 5.0])
def test_overlay_of_the_wheel_channels(lap, tmp_path, offset):
    path = tmp_path / "log.csv"
    path.write_text(_plain_log(lap.trace, sw_offset=offset))
    log = read_log(path)
    res = overlay(lap.trace, lap.metadata(), log, pick_lap(split_laps(log)[0], None), car_ggv(lap.car))
    su, se = res["summary"], res["series"]
    # (+ the resampling of a channel that steps where the lap's ax does -- braking to traction at an apex moves the
    # quasi-steady steering by a few degrees between two nodes -- from the nodes to 100 Hz and to the 0.5 m grid)
    assert su["steering_wheel_rms_diff_deg"] == pytest.approx(np.hypot(offset, NOISE["sw"]), rel=0.1, abs=0.15)
    assert su["beta_rms_diff_deg"] == pytest.approx(NOISE["beta"], rel=0.5)
    # a constant offset to the left is more lock in the left corners, less in the right ones
    for corner in su["corners"]:
        sign = 1.0 if corner["direction"] == "left" else -1.0
        assert corner["steering_wheel_excess_deg"] == pytest.approx(sign * offset, abs=0.3)
    for c in CORNERS:
        assert su[f"fz_{c}_rms_diff_N"] == pytest.approx(NOISE["fz"], rel=0.5)
        assert se[f"sim_fz_{c}_N"].shape == se["s_m"].shape
        # damper pots (mm) against the quasi-steady damper travel: the noise only
        assert su[f"damper_travel_{c}_rms_diff_m"] == pytest.approx(NOISE["damper"], rel=0.5)
    if not offset:
        return
    fig = plot_overlay(res, car_ggv(lap.car), tmp_path / "ov.png")
    gids = {ln.get_gid() for ax in fig.axes for ln in ax.lines}
    assert {"sim:steering_wheel_deg", "log:steering_wheel_deg", "sim:beta_deg", "log:fz_rr_N"} <= gids
    assert {"sim:damper_travel_fl_m", "log:damper_travel_rr_m", "diff:damper_travel_rl_m"} <= gids   # (last row)


def test_overlay_cli_json_has_the_wheel_keys(lap, tmp_path, capsys):
    from lapsim.results import write_result

    sim = write_result(lap, tmp_path / "sim.parquet")
    path = tmp_path / "log.csv"
    path.write_text(_plain_log(lap.trace))
    code, out, err = run_cli(["log", "overlay", str(sim), str(path), "--json", "--no-write"], capsys)
    assert code == 0, err
    s = json.loads(out)
    assert s["steering_wheel_rms_diff_deg"] < 1.0 and "fz_fl_rms_diff_N" in s


def test_a_result_with_untrimmed_nodes_reads_as_a_log(tmp_path):
    """A lapsim result whose trim channels are NaN somewhere (here a banked quarter of a circle) reads as a log:
    those columns are left out with a repair saying why, the loads and the rest are read."""
    from lapsim.config.loader import load_car
    from lapsim.events import run_event
    from lapsim.results import write_result
    from lapsim.track import load_track
    from lapsim.track.types import make_circuit

    base = load_track("circle15")
    bank = np.where(np.arange(base.n) < base.n // 4, 0.05, 0.0)
    circ = make_circuit("banked circle", True, base.mesh, base.s, base.x, base.y, base.heading, base.curvature_node,
                        base.curvature_interval, banking=bank)
    res = run_event("lap", load_car("fst05e"), circ, {})
    log = read_log(write_result(res, tmp_path / "banked.parquet"))
    assert "wheel_load_fl" in log.found() and "steer" not in log.found() and "body_slip" not in log.found()
    assert any("steering_wheel_deg, beta_deg" in r and "trim_valid false" in r for r in log.repairs)
