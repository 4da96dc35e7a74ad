"""Damper potentiometers laid over the simulation (issue 19 item 5): writes docs/img/log-overlay-dampers.png and
prints the overlay's damper keys (quoted in docs/logs.md, "Damper potentiometers: a walkthrough").

    .venv/bin/python validation/log_dampers.py

The "car on track" is fst05e with front springs 25 % softer than its car file says (spring_rate_front 18 → 13.5
kN/m); its lap on the cone-map loop is logged at 100 Hz as a plain CSV (speed, accelerations, steering and the four
damper pots in mm, each with sensor noise) and laid over the car file's own simulation with `lapsim log overlay`
(the library call behind it).  The front dampers then travel a third more than the model's in every corner and under
braking while the rears agree: the sign that the front wheel rate is lower than the file's.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from lapsim.config.loader import load_car
from lapsim.constants import CORNERS
from lapsim.events import run_event
from lapsim.logs.laps import split_laps
from lapsim.logs.overlay import overlay, plot_overlay
from lapsim.logs.read import read_log
from lapsim.logs.track import pick_lap
from lapsim.solvers.ggv import car_ggv
from lapsim.track import load_track

OUT = Path(__file__).resolve().parents[1] / "docs" / "img" / "log-overlay-dampers.png"
SOFT = ["suspension.spring_rate_front=13500"]
NOISE = {"v": 0.1 / 3.6, "a": 0.15, "sw": 0.5, "damper": 0.3e-3}   # m/s, m/s², deg, m (1 sigma)


def plain_log(trace, rate=100.0, seed=7) -> str:
    """The lap ``trace`` as a logger's plain CSV with units in the header (channels bridged across the
    simulation's untrimmed nodes, as a sensor reads everywhere)."""
    rng = np.random.default_rng(seed)
    t1 = trace["t_s"].to_numpy(float)
    t = np.arange(0.0, t1[-1], 1.0 / rate)

    def at(name):
        y = trace[name].to_numpy(float)
        ok = np.isfinite(y)
        return np.interp(t, t1, np.interp(t1, t1[ok], y[ok]))

    cols = {"Time [s]": t, "Ground Speed [km/h]": (at("v_mps") + rng.normal(0, NOISE["v"], t.size)) * 3.6,
            "Long Accel [m/s/s]": at("ax_mps2") + rng.normal(0, NOISE["a"], t.size),
            "Lat Accel [m/s/s]": at("ay_mps2") + rng.normal(0, NOISE["a"], t.size),
            "Steering Wheel Angle [deg]": at("steering_wheel_deg") + rng.normal(0, NOISE["sw"], t.size)}
    for c in CORNERS:
        cols[f"Damper Pos {c.upper()} [mm]"] = (at(f"damper_travel_{c}_m")
                                                + rng.normal(0, NOISE["damper"], t.size)) * 1000.0
    rows = np.column_stack(list(cols.values()))
    return ",".join(cols) + "\n" + "\n".join(",".join(f"{x:.5f}" for x in r) for r in rows) + "\n"


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    track = load_track("conemap-example")
    car = load_car("fst05e")
    sim = run_event("lap", car, track, {})
    real = run_event("lap", load_car("fst05e", overrides=SOFT), track, {})
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "soft-front.csv"
        path.write_text(plain_log(real.trace))
        log = read_log(path)
    res = overlay(sim.trace, sim.metadata(), log, pick_lap(split_laps(log)[0], None), car_ggv(car))
    su, se = res["summary"], res["series"]
    for c in CORNERS:
        print(f"damper_travel_{c}_rms_diff_m = {su[f'damper_travel_{c}_rms_diff_m'] * 1e3:.2f} mm")
    ratio = {}
    for c in CORNERS:
        s, lg = se[f"sim_damper_travel_{c}_m"], se[f"log_damper_travel_{c}_m"]
        big = np.abs(s) > 3e-3
        ratio[c] = float(np.median(lg[big] / s[big]))
        print(f"{c}: median log/sim damper travel where |sim| > 3 mm: {ratio[c]:.3f} ({int(big.sum())} points)")
    print(f"steering_wheel_rms_diff_deg = {su['steering_wheel_rms_diff_deg']:.2f}, delta_s = {su['delta_s']:+.3f}")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    plot_overlay(res, car_ggv(car), OUT, title="fst05e simulation against a log of the car with 25 % softer front "
                                                "springs (damper pots)")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
