"""lap / autocross / endurance events: track handling, summary and trace contract, endurance scoring, energy."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cornering_cars import closed_form_dict
from lapsim.config.loader import car_from_dict, load_car
from lapsim.constants import G
from lapsim.errors import InputError
from lapsim.events import run_event
from lapsim.events.endurance import scored_time, stint_starts
from lapsim.events.energy_model import EnergyModel
from lapsim.track import load_track, track_from_dict

ROOT = Path(__file__).resolve().parents[2]

TRACE = ["s_m", "x_m", "y_m", "curvature_1pm", "v_mps", "ax_mps2", "ay_mps2", "t_s", "gear", "rpm", "limit",
         "throttle", "brake", "power_W", "energy_kWh", "v_max_mps"]
SUMMARY = ["event", "car", "time_s", "distance_m", "speed_mean_mps", "speed_max_mps", "speed_min_mps",
           "full_throttle_pct", "braking_pct", "cornering_pct", "energy_kWh"]


@pytest.fixture(scope="module")
def fst05e():
    return load_car("fst05e")


@pytest.fixture(scope="module")
def autocross(fst05e):
    return run_event("autocross", fst05e)


def test_lap_needs_a_track(fst05e):
    with pytest.raises(InputError, match="needs a track"):
        run_event("lap", fst05e)
    with pytest.raises(InputError, match="open or closed track"):
        run_event("lap", fst05e, "skidpad")
    with pytest.raises(InputError, match="closed track"):
        run_event("endurance", fst05e, "autocross")
    with pytest.raises(InputError, match="not used"):
        run_event("autocross", fst05e, None, {"speed_mps": 3.0})


def test_cli_lap_without_track_exits_2():
    proc = subprocess.run([sys.executable, "-m", "lapsim.cli.main", "run", "lap", "fst05e", "--no-write"],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    assert "needs a track" in proc.stderr and "Traceback" not in proc.stderr


def test_autocross_summary_and_trace(autocross):
    s = autocross.summary
    for key in SUMMARY:
        assert key in s
    assert list(autocross.trace.columns[:len(TRACE)]) == TRACE
    tr = autocross.trace
    assert s["time_s"] == pytest.approx(tr["t_s"].iloc[-1])
    assert s["distance_m"] == pytest.approx(tr["s_m"].iloc[-1])
    assert s["speed_min_mps"] == 0.0 and tr["v_mps"].iloc[0] == 0.0  # standing start
    assert s["full_throttle_pct"] + s["braking_pct"] + s["cornering_pct"] == pytest.approx(100.0)
    assert set(tr["limit"]) <= {"accel", "brake", "corner"}
    assert tr["throttle"].between(0, 1).all() and tr["brake"].between(0, 1).all()
    assert (tr["gear"] >= 1).all()
    assert 40.0 < s["time_s"] < 60.0


def test_lap_event_on_closed_track_flying_and_standing(fst05e):
    fly = run_event("lap", fst05e, "endurance")
    stand = run_event("lap", fst05e, "endurance", {"standing_start": True})
    assert fly.trace["v_mps"].iloc[0] == pytest.approx(fly.trace["v_mps"].iloc[-1], rel=1e-9)
    assert stand.trace["v_mps"].iloc[0] == 0.0
    assert stand.summary["time_s"] > fly.summary["time_s"]
    # sectors: the bundled endurance defines them; they add up to the lap
    secs = [v for k, v in fly.summary.items() if k.startswith("sector_")]
    assert len(secs) >= 2 and sum(secs) == pytest.approx(fly.summary["time_s"], rel=1e-12)


def test_autocross_is_timed_from_a_standing_start_on_any_track(fst05e):
    """Issue 17: an autocross on a closed track used to report the periodic flying lap (standing_start false)."""
    from lapsim.solvers.ggv import car_ggv
    from lapsim.solvers.qss import solve_qss

    track = load_track("conemap-example")
    ggv = car_ggv(fst05e)
    ax = run_event("autocross", fst05e, track)
    again = run_event("autocross", fst05e, track, {"standing_start": True})      # the flag changes nothing
    fly = run_event("lap", fst05e, track)
    lap_standing = run_event("lap", fst05e, track, {"standing_start": True})
    assert ax.summary["standing_start"] is True and ax.trace["v_mps"].iloc[0] == 0.0
    assert again.summary["time_s"] == ax.summary["time_s"]
    # from rest to the finish line, crossed at full speed (not capped at the flying lap's speed there)
    free = solve_qss(track, ggv, standing_start=True, v_end=math.inf)
    assert ax.summary["time_s"] == free.time and not free.periodic
    assert fly.summary["time_s"] < ax.summary["time_s"] <= lap_standing.summary["time_s"]
    assert ax.trace["v_mps"].iloc[-1] >= lap_standing.trace["v_mps"].iloc[-1]
    # an open course whose file says standing_start = false is still an autocross from rest
    src = dict(kind="open", standing_start=False, width=4.0,
               segment=[{"type": "straight", "length": 40.0},
                        {"type": "arc", "radius": 10.0, "angle_deg": 90.0, "direction": "left"},
                        {"type": "straight", "length": 30.0}])
    open_track = track_from_dict(src, "o.toml")
    assert run_event("lap", fst05e, open_track).trace["v_mps"].iloc[0] > 0.0
    ax_open = run_event("autocross", fst05e, open_track)
    assert ax_open.summary["standing_start"] is True and ax_open.trace["v_mps"].iloc[0] == 0.0


def test_endurance_scoring(fst05e):
    res = run_event("endurance", fst05e)
    s = res.summary
    track = load_track("endurance")
    assert s["laps"] == track.laps and s["stints"] == track.stints
    tr = res.trace
    lap_times = tr.groupby("lap")["t_s"].agg(lambda t: t.iloc[-1] - t.iloc[0]).to_numpy()
    assert lap_times.size == track.laps
    excluded = [int(x) for x in s["excluded_laps"].split(",")]
    assert excluded == list(track.excluded_laps)
    assert s["time_total_s"] == pytest.approx(lap_times.sum(), rel=1e-12)
    assert s["time_s"] == pytest.approx(lap_times.sum() - sum(lap_times[k - 1] for k in excluded), rel=1e-12)
    # stint starts from rest; the others are the flying lap
    starts = stint_starts(track.laps, track.stints)
    first_v = tr.groupby("lap")["v_mps"].first().to_numpy()
    for k in range(1, track.laps + 1):
        assert (first_v[k - 1] == 0.0) == (k in starts)
    assert s["energy_kWh"] == pytest.approx(
        len(starts) * s["energy_lap_standing_kWh"] + (track.laps - len(starts)) * s["energy_lap_kWh"], rel=1e-9)


def test_scored_time_helper():
    assert scored_time([10.0, 11.0, 12.0, 13.0], [3]) == pytest.approx(34.0)
    assert stint_starts(25, 2) == [1, 13]
    assert stint_starts(22, 2) == [1, 12]


def _energy_by_hand(car, res):
    """∫ F·v dt with F = m_eff·a + drag + rolling resistance per constant-acceleration interval, ÷ efficiency."""
    em = EnergyModel(car)
    tr = res.trace
    v, s = tr["v_mps"].to_numpy(), tr["s_m"].to_numpy()
    u = v * v
    ds = np.diff(s)
    a = np.diff(u) / (2 * ds)
    um = 0.5 * (u[1:] + u[:-1])
    lon = em.lon
    gear = em.pt.best_gear(0.5 * (v[1:] + v[:-1]))
    m_eff = lon.m + lon.m_wf + lon.m_wr + em.pt.motor_equivalent_mass(gear)
    drag = 0.5 * car.aero.air_density * car.aero.cd_a * um
    fz = lon.c0 + lon.cv2 * um[:, None] + lon.cax * a[:, None]
    f = m_eff * a + drag + np.sum(lon.crr * fz, axis=1)
    return float(np.sum(np.maximum(f, 0.0) * ds) / em.eta)


def test_energy_consistency(fst05e, autocross):
    e_hand = _energy_by_hand(fst05e, autocross)
    assert autocross.summary["energy_kWh"] * 3.6e6 == pytest.approx(e_hand, rel=1e-9)
    # the power trace integrates to the same energy (node quadrature vs exact intervals)
    tr = autocross.trace
    e_trace = np.trapezoid(tr["power_W"], tr["t_s"]) if hasattr(np, "trapezoid") else np.trapz(tr["power_W"],
                                                                                                 tr["t_s"])
    assert e_trace / 3.6e6 == pytest.approx(autocross.summary["energy_kWh"], rel=1e-2)
    assert tr["energy_kWh"].iloc[-1] == pytest.approx(autocross.summary["energy_kWh"], rel=1e-12)


def test_regen_and_state_of_charge():
    car = load_car("fst05e", ["powertrain.regen=true", "accumulator.capacity_kWh=0.2",
                              "accumulator.initial_soc=0.9"])
    plain = load_car("fst05e")
    r = run_event("autocross", car)
    p = run_event("autocross", plain)
    assert r.summary["time_s"] == pytest.approx(p.summary["time_s"], rel=1e-12)  # energy does not change the lap
    assert 0.0 < r.summary["energy_regen_kWh"]
    assert r.summary["energy_kWh"] == pytest.approx(p.summary["energy_kWh"] - r.summary["energy_regen_kWh"],
                                                    rel=1e-9)
    soc = r.trace["soc"].to_numpy()
    assert soc[0] == pytest.approx(0.9)
    assert soc[-1] == pytest.approx(0.9 - r.summary["energy_kWh"] / 0.2, rel=1e-9)
    assert r.summary["soc_end"] < 0.0 and any("accumulator empty" in n for n in r.notes)
    assert (r.trace["power_W"] < 0).any()  # regenerating somewhere


def test_combustion_car_energy_at_the_crank():
    r = run_event("autocross", load_car("fsae-combustion"))
    assert r.summary["energy_kWh"] > 0.0 and "energy_regen_kWh" not in r.summary
    assert any("crank" in n for n in r.notes)
    assert r.trace["gear"].max() > 1  # shifts up on the straights


def test_closed_form_car_circle_lap_event():
    car = car_from_dict(closed_form_dict(steering={"ackermann": 1.0}))
    track = track_from_dict({"kind": "closed", "segment": [{"type": "arc", "radius": 60.0, "angle_deg": 360.0,
                                                            "direction": "right"}]}, "c.toml")
    r = run_event("lap", car, track)
    assert r.summary["time_s"] == pytest.approx(2 * math.pi * 60.0 / math.sqrt(1.4 * G * 60.0), rel=1e-3)
    assert r.summary["cornering_pct"] == pytest.approx(100.0)
    assert r.summary["energy_kWh"] == pytest.approx(0.0, abs=1e-12)  # no drag, no rolling resistance, constant v


def test_cli_autocross_json(tmp_path):
    out = tmp_path / "ax.parquet"
    proc = subprocess.run([sys.executable, "-m", "lapsim.cli.main", "run", "autocross", "fst05e", "--json",
                           "--out", str(out)], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    s = json.loads(proc.stdout)
    assert s["event"] == "autocross" and s["time_s"] > 0 and out.is_file()
