"""Suspension kinematics benchmark: both axles' curves of one car (``car_kinematics``: 13 travel points from −30 to
+30 mm, the static derivatives; target ≤ 0.5 s, issue 22), the FS-like corners of tests/data/hardpoints-fs.toml on
a copy of fst05e.

2-core development machine shared with other jobs (load 12), min of 7 runs: 82 ms (docs/kinematics.md).
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _case():
    import tempfile

    import numpy as np

    from lapsim.config.loader import load_car
    from lapsim.vehicle.kinematics import MM, car_kinematics

    base = (ROOT / "cars" / "fst05e.toml").read_text()  # less the typed keys the hardpoints derive (refused)
    base = "\n".join(ln for ln in base.splitlines() if not ln.startswith(("roll_center_", "motion_ratio_"))) + "\n"
    i = base.index("[tires]")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "car.toml"
        path.write_text(base[:i] + (ROOT / "tests" / "data" / "hardpoints-fs.toml").read_text() + "\n" + base[i:])
        car = load_car(path)
    travel = np.arange(-30.0, 31.0, 5.0) * MM
    return lambda: car_kinematics(car, travel)


def cases():
    return [("car_curves_13_points", _case())]
