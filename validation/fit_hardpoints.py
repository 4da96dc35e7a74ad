"""Estimated hardpoint sets for the bundled cars (issue 22): fit a double-wishbone corner per axle so that the values
the hardpoints derive (lapsim.vehicle.kinematics.static_derived) match the car file's typed constants, and write
``cars/<car>-hardpoints.toml``: the base car file with the typed roll centres and motion ratios replaced by the
fitted [suspension.<axle>.hardpoints] tables (docs/kinematics.md, "The bundled hardpoint sets").

    .venv/bin/python validation/fit_hardpoints.py            # fit, print the residuals, write the two car files
    .venv/bin/python validation/fit_hardpoints.py --check    # fit and print only

The corner is a template (the FS-like front corner of tests/data/hardpoints-fs.toml, pivot axes along x; the rear
the same corner a wheelbase behind) with six free
coordinates per axle, solved by Newton's method with a finite-difference Jacobian (6 equations, 6 unknowns):

* the lower and the upper wishbone's inboard pivot height (both pivots of a wishbone together): with the ball joints
  fixed they place the front-view instant centre, i.e. the roll-centre height and the roll camber;
* the wheel centre's y: the contact-point track = geometry.track_<axle>;
* the tie rod's inner height: zero bump steer;
* the spring's and the ARB drop link's arms on the bellcrank (scaled along their radius from the pivot axis): the
  spring and ARB motion ratios (the typed arb_motion_ratio_<axle>, absent = motion_ratio_<axle>).

The targets are the base car's values, defaults included: both cars leave roll_camber_<axle> at its default 0 (the
wheel keeps its static inclination to the ground in roll), which needs full camber compensation, i.e. a front-view
instant centre on the centre plane (swing-arm length t/2): the upper wishbone then slopes steeply down inboard.
That is what "consistent with the typed constants" asks for, not a typical FS geometry (roll camber 0.5-0.8).
Points are written to 1 µm (3 decimals of a mm).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from lapsim.config.toml import read_toml
from lapsim.vehicle.kinematics import MM, corner_from_table, solve_corner, static_derived, static_track

ROOT = Path(__file__).resolve().parents[1]
TEMPLATE = read_toml(ROOT / "tests" / "data" / "hardpoints-fs.toml")["suspension"]
CARS = ("fst05e", "fsae-combustion")
#: the typed keys the hardpoints replace (removed from the base file's text)
REPLACED = ("roll_center", "motion_ratio", "arb_motion_ratio", "roll_camber")


def _template(axle: str, wheelbase: float) -> dict:
    """The template corner: the FS-like front corner (pushrod on the lower wishbone, ARB drop link), for the rear
    moved back by the wheelbase (its tie rod a toe link fixed to the chassis)."""
    shift = np.array([0.0 if axle == "front" else -wheelbase / MM, 0.0, 0.0])
    return {k: (list(np.array(v) + shift) if isinstance(v, list) else v)
            for k, v in TEMPLATE["front"]["hardpoints"].items()}


def _apply(hp0: dict, x: np.ndarray) -> dict:
    """The template with the six free coordinates ``x`` (mm, mm, mm, mm, -, -)."""
    zl, zu, wy, zt, ks, ka = x
    hp = {k: (list(v) if isinstance(v, list) else v) for k, v in hp0.items()}
    for k in ("lower_front", "lower_rear"):
        hp[k][2] = zl
    for k in ("upper_front", "upper_rear"):
        hp[k][2] = zu
    hp["wheel_center"][1] = wy
    hp["tie_rod_inner"][2] = zt
    pivot, axis = np.array(hp0["bellcrank_pivot"]), np.array(hp0["bellcrank_axis"])
    n = (axis - pivot) / np.linalg.norm(axis - pivot)
    for key, scale in (("spring_bellcrank", ks), ("arb_bellcrank", ka)):
        p = np.array(hp0[key])
        foot = pivot + n * np.dot(p - pivot, n)
        q = foot + scale * (p - foot)
        hp[key] = [float(v) for v in q]
    if "arb_arm" in hp0:  # the drop link keeps its length and direction: the arm end moves with the bellcrank end
        hp["arb_arm"] = [float(v) for v in np.array(hp["arb_bellcrank"]) + np.array(hp0["arb_arm"])
                         - np.array(hp0["arb_bellcrank"])]
    return hp


def derived_of(hp: dict, camber_deg: float, toe_deg: float) -> dict:
    """static_derived of the corner, with its track (m) and bump steer (rad/m)."""
    corner = corner_from_table(hp, camber_deg, toe_deg)
    out = static_derived(solve_corner(corner, np.zeros(1)))
    d = solve_corner(corner, np.array([-1e-4, 1e-4]))
    out["track_m"] = static_track(corner)
    out["bump_steer"] = float((d.toe[1] - d.toe[0]) / 2e-4)
    return out


def _targets(s: dict, g: dict, axle: str) -> np.ndarray:
    mr = s[f"motion_ratio_{axle}"]
    arb = s.get(f"arb_motion_ratio_{axle}", mr)
    return np.array([s.get(f"roll_center_{axle}", 0.0), s.get(f"roll_camber_{axle}", 0.0), g[f"track_{axle}"], 0.0,
                     mr, arb])


def _residual(hp0, x, camber, toe, target):
    return _residual_of(_apply(hp0, x), camber, toe, target)


def fit_axle(s: dict, g: dict, axle: str) -> tuple[dict, np.ndarray]:
    """(fitted hardpoints rounded to 1 µm, residuals of the rounded set) of one axle of the base car."""
    hp0 = _template(axle, g["wheelbase"])
    camber, toe = s.get(f"camber_{axle}_deg", 0.0), s.get(f"toe_{axle}_deg", 0.0)
    target = _targets(s, g, axle)
    # start: the front-view instant centre on the centre plane at the roll-centre height (roll camber 0, RC h)
    h = target[0] / MM
    lbj, ubj = hp0["lower_outer"], hp0["upper_outer"]
    zl = h + (lbj[2] - h) * hp0["lower_front"][1] / lbj[1]
    zu = h + (ubj[2] - h) * hp0["upper_front"][1] / ubj[1]
    x = np.array([zl, zu, hp0["wheel_center"][1], hp0["tie_rod_inner"][2], 1.0, 1.0])
    step = np.array([1e-3, 1e-3, 1e-3, 1e-3, 1e-6, 1e-6])
    for _ in range(50):
        r = _residual(hp0, x, camber, toe, target)
        if np.max(np.abs(r)) < 1e-9:
            break
        jac = np.empty((6, 6))
        for j in range(6):
            dx = np.zeros(6)
            dx[j] = step[j]
            jac[:, j] = (_residual(hp0, x + dx, camber, toe, target) - _residual(hp0, x - dx, camber, toe, target)) \
                / (2 * step[j])
        dx = np.linalg.solve(jac, -r)
        x = x + dx * min(1.0, 20.0 / max(1e-12, float(np.max(np.abs(dx[:4])))))  # ≤ 20 mm a step
    else:
        raise SystemExit(f"{axle}: the fit did not converge (residuals {r})")
    hp = _apply(hp0, x)
    hp = {k: ([round(v, 3) for v in p] if isinstance(p, list) else p) for k, p in hp.items()}
    return hp, _residual_of(hp, camber, toe, target)


def _residual_of(hp, camber, toe, target):
    d = derived_of(hp, camber, toe)
    return np.array([d["roll_center_m"], d["roll_camber_deg_per_deg"], d["track_m"], d["bump_steer"],
                     d["motion_ratio"], d["arb_motion_ratio"]]) - target


def car_text(name: str, fitted: dict) -> str:
    """cars/<name>-hardpoints.toml: the base file's text, name and description changed, the replaced typed keys'
    lines dropped, the hardpoint tables before [tires]."""
    lines = []
    for ln in (ROOT / "cars" / f"{name}.toml").read_text().splitlines():
        if ln.startswith("name = "):
            ln = f'name = "{name}-hardpoints"'
        elif ln.startswith("description = "):
            ln = ln[:-1] + '; suspension from estimated hardpoints"'
        elif any(ln.startswith(f"{k}_{a}") for k in REPLACED for a in ("front", "rear")):
            continue
        lines.append(ln)
    head = [f"# {name} with its suspension as hardpoints (issue 22): written by validation/fit_hardpoints.py, do not",
            "# edit by hand. ESTIMATED points, not the real car's: fitted so that the derived roll centres, roll",
            "# cambers and motion ratios reproduce the typed constants of cars/" + name + ".toml, whose lines",
            "# they replace (docs/kinematics.md, \"The bundled hardpoint sets\"); everything else is that file's.", ""]
    tables = []
    for axle in ("front", "rear"):
        tables.append(f"[suspension.{axle}.hardpoints]   # ESTIMATED (fitted), mm, left corner")
        for k, v in fitted[axle].items():
            tables.append(f'{k} = "{v}"' if isinstance(v, str) else f"{k} = [{', '.join(f'{c:.3f}' for c in v)}]")
        tables.append("")
    i = lines.index("[tires]")
    return "\n".join(head + lines[:i] + tables + lines[i:]) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fit and print only, write nothing")
    args = parser.parse_args(argv)
    print("| car | axle | roll centre (mm) | roll camber | motion ratio | ARB motion ratio | bump steer (°/m) "
          "| track (mm) |")
    print("|---|---|---|---|---|---|---|---|")
    for name in CARS:
        raw = read_toml(ROOT / "cars" / f"{name}.toml")
        fitted = {}
        for axle in ("front", "rear"):
            fitted[axle], res = fit_axle(raw["suspension"], raw["geometry"], axle)
            print(f"| {name} | {axle} | {res[0] / MM:+.2e} | {res[1]:+.2e} | {res[4]:+.2e} | {res[5]:+.2e} | "
                  f"{math.degrees(res[3]):+.2e} | {res[2] / MM:+.2e} |")
        if not args.check:
            path = ROOT / "cars" / f"{name}-hardpoints.toml"
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_text(car_text(name, fitted), encoding="utf-8")
            tmp.replace(path)
            print(f"wrote {path.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
