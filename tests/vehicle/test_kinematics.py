"""Suspension kinematics from hardpoints (lapsim.vehicle.kinematics; derivations in docs/kinematics.md)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.config.loader import load_car
from lapsim.config.toml import read_toml
from lapsim.errors import InputError
from lapsim.vehicle.kinematics import (MM, corner_from_table, poses, roll_camber, roll_center_height,
                                       roll_centre_in_roll, solve_corner)

REPO = Path(__file__).resolve().parents[2]
TRAVEL = np.arange(-30.0, 31.0, 5.0) * MM


def _table(**points):
    """A hardpoints table (mm) as the validator returns it: ARB points absent unless given."""
    return {"rod_on": "lower", "arb_bellcrank": None, "arb_arm": None, **points}


HARDPOINTS = REPO / "tests" / "data" / "hardpoints-fs.toml"
#: an FS-like front corner (pushrod, bellcrank, ARB drop link)
FS = _table(**read_toml(HARDPOINTS)["suspension"]["front"]["hardpoints"])


def _parallelogram(rod_on="upright"):
    """Equal, parallel, horizontal wishbones and a tie rod parallel to them, all 350 mm long; a vertical rod on the
    upright drives a bellcrank with arms a = 60 mm (rod, ⟂ the rod) and b = 90 mm (spring, ⟂ the spring)."""
    return _table(lower_front=[150, 200, 100], lower_rear=[-150, 200, 100], lower_outer=[0, 550, 100],
                  upper_front=[150, 180, 300], upper_rear=[-150, 180, 300], upper_outer=[0, 530, 300],
                  tie_rod_inner=[80, 190, 200], tie_rod_outer=[80, 540, 200], wheel_center=[0, 600, 230],
                  rod_on=rod_on, rod_outer=[0, 500, 200], rod_inner=[0, 500, 400], bellcrank_pivot=[0, 440, 400],
                  bellcrank_axis=[50, 440, 400], spring_bellcrank=[0, 440, 490], spring_chassis=[0, 140, 490])


def test_parallel_equal_wishbones_keep_camber_and_put_the_roll_centre_on_the_ground():
    corner = corner_from_table(_parallelogram(), 0.0, 0.0)
    cu = solve_corner(corner, TRAVEL)
    # the upright translates: no camber or toe change relative to the body
    assert np.max(np.abs(cu.camber)) < 1e-9
    assert np.max(np.abs(cu.toe)) < 1e-9
    assert np.allclose(roll_camber(cu), 1.0, atol=1e-6)  # the wheel rolls with the body
    # roll centre: the line through C parallel to the arms; on the ground at static, −C_y·tan α in travel
    h = roll_center_height(cu)
    assert abs(h[TRAVEL == 0.0][0]) < 1e-9
    alpha = np.arcsin(TRAVEL / 0.350)
    assert np.allclose(h, -cu.contact[:, 1] * np.tan(alpha), rtol=0, atol=1e-7)
    # and the contact point moves in on the arm's arc: y = 0.6 − 0.35(1 − cos α)
    assert np.allclose(cu.contact[:, 1], 0.6 - 0.35 * (1 - np.cos(alpha)), atol=1e-9)


def test_bellcrank_motion_ratio_by_hand():
    """At static the upright moves straight up, so the rod's inner end rises with the wheel and turns the
    bellcrank by dz/a; the spring end moves b·dz/a along the spring: MR = b/a = 90/60."""
    cu = solve_corner(corner_from_table(_parallelogram(), 0.0, 0.0), 0.0)
    assert float(cu.motion_ratio) == pytest.approx(1.5, rel=1e-6)


def test_textbook_roll_centre_by_hand():
    """2-D wishbones (pivot axes along x): lower arm (y, z) = (200, 110)→(570, 120), upper (250, 280)→(550, 340),
    both in mm.  Their lines meet at the front-view instant centre: z = 110 + (y − 200)/37 = 280 + (y − 250)/5
    gives IC = (−725, 85); the line from the contact point (600, 0) through it crosses y = 0 at
    85·600/(600 + 725) = 38.4906 mm (Milliken ch. 17).  A tie rod on the line through the IC steers no toe in
    bump (to first order)."""
    hp = _table(lower_front=[150, 200, 110], lower_rear=[-150, 200, 110], lower_outer=[0, 570, 120],
                upper_front=[150, 250, 280], upper_rear=[-150, 250, 280], upper_outer=[0, 550, 340],
                wheel_center=[0, 600, 230], rod_outer=[0, 530, 130], rod_inner=[0, 260, 420],
                bellcrank_pivot=[0, 220, 380], bellcrank_axis=[100, 220, 380], spring_bellcrank=[0, 180, 430],
                spring_chassis=[0, 20, 450])
    ic = np.array([60.0, -725.0, 85.0])
    outer = np.array([60.0, 560.0, 140.0])
    d = (ic - outer) / np.linalg.norm(ic - outer)
    hp.update(tie_rod_outer=list(outer), tie_rod_inner=list(outer + (220 - 560) / d[1] * d))
    cu = solve_corner(corner_from_table(hp, 0.0, 0.0), np.array([-1e-4, 0.0, 1e-4]))
    assert roll_center_height(cu)[1] / MM == pytest.approx(85 * 600 / 1325, abs=1e-6)
    assert abs(cu.toe[2] - cu.toe[0]) / 2e-4 < 1e-5  # rad/m: no bump steer


def _textbook():
    """The wishbones of test_textbook_roll_centre_by_hand (pivot axes along x), with a tie rod that is the lower arm's
    radius moved 60 mm forward: the upright then only turns about x (no toe or caster change at any travel), so
    the motion is planar and the front view exact."""
    return _table(lower_front=[150, 200, 110], lower_rear=[-150, 200, 110], lower_outer=[0, 570, 120],
                  upper_front=[150, 250, 280], upper_rear=[-150, 250, 280], upper_outer=[0, 550, 340],
                  tie_rod_inner=[60, 200, 110], tie_rod_outer=[60, 570, 120], wheel_center=[0, 600, 230],
                  rod_outer=[0, 530, 130], rod_inner=[0, 260, 420], bellcrank_pivot=[0, 220, 380],
                  bellcrank_axis=[100, 220, 380], spring_bellcrank=[0, 180, 430], spring_chassis=[0, 20, 450])


def _meet(p1, d1, p2, d2):
    """Where the 2-D lines p1 + a·d1 and p2 + b·d2 meet."""
    a = np.linalg.solve(np.array([d1, -d2]).T, p2 - p1)[0]
    return p1 + a * d1


def test_roll_centre_in_roll_by_the_instant_centres():
    """In body roll φ the left wheel droops by z and the right one bumps by z, with the ground through both contact
    points at angle φ.  Independently of the solver's velocities: each side's front-view instant centre is where
    its wishbones' lines (inboard pivot → ball joint, in the rolled pose) meet, its n-line runs from the contact
    point through it, and the roll centre is where the two n-lines meet; its height is measured square to the
    ground.  At φ = 0 it is the heave roll centre (38.4906 mm); the height is even in φ, the offset odd."""
    corner = corner_from_table(_textbook(), 0.0, 0.0)
    phi = np.radians([-3.0, -1.0, 0.0, 1.0, 3.0])
    rc = roll_centre_in_roll(corner, phi)
    assert rc.height[2] / MM == pytest.approx(85 * 600 / 1325, abs=1e-6)
    assert rc.lateral[2] == pytest.approx(0.0, abs=1e-12)
    assert np.allclose(rc.height, rc.height[::-1], rtol=0, atol=1e-9)
    assert np.allclose(rc.lateral, -rc.lateral[::-1], rtol=0, atol=1e-9)
    p0 = corner.points
    assert np.max(np.abs(solve_corner(corner, rc.travel).toe)) < 1e-12  # planar: the construction below is exact
    for i in (0, 1, 3, 4):
        z = rc.travel[i]
        ends = []
        for travel, s in ((-z, 1.0), (z, -1.0)):  # left corner; the right is the mirror image of the left at +z
            pose = poses(corner, np.array([travel]))
            yz = {k: pose[k][0, 1:] * [s, 1.0] for k in ("lower_outer", "upper_outer", "contact")}
            low, up = p0["lower_front"][1:] * [s, 1.0], p0["upper_front"][1:] * [s, 1.0]
            ic = _meet(low, yz["lower_outer"] - low, up, yz["upper_outer"] - up)
            ends.append((yz["contact"], ic - yz["contact"]))
        (cl, dl), (cr, dr) = ends
        assert math.atan2(cr[1] - cl[1], cl[0] - cr[0]) == pytest.approx(phi[i], abs=1e-9)  # the ground's angle
        p = _meet(cl, dl, cr, dr)
        e = (cl - cr) / np.linalg.norm(cl - cr)
        assert rc.height[i] == pytest.approx(np.dot(p - cl, [-e[1], e[0]]), abs=1e-9)
        assert rc.lateral[i] == pytest.approx(np.dot(p - (cl + cr) / 2, e), abs=1e-9)
    assert abs(rc.lateral[3]) > 0.01  # it migrates (by tens of mm per degree here): the check has teeth


def test_parallel_equal_wishbones_have_no_roll_centre_in_roll():
    """Parallel equal wishbones: in roll both n-lines keep the arms' common slope, so they never meet (NaN)."""
    rc = roll_centre_in_roll(corner_from_table(_parallelogram(), 0.0, 0.0), np.radians([-2.0, 2.0]))
    assert np.all(np.isnan(rc.height)) and np.all(np.isnan(rc.lateral))
    assert rc.travel[1] == pytest.approx(-rc.travel[0], abs=1e-12) and rc.travel[1] > 0


def _mirror_checks(hp, camber_deg, toe_deg):
    left = corner_from_table(hp, camber_deg, toe_deg)
    right = left.mirrored()
    rack = np.array([-8.0, 0.0, 8.0]) * MM
    z, r = np.meshgrid(TRAVEL[::3], rack)
    a, b = solve_corner(left, z, r), solve_corner(right, z, -r)
    for name in ("camber", "toe", "motion_ratio", "kingpin_inclination", "caster", "scrub_radius", "trail"):
        assert np.allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-10), name
    assert np.allclose(a.contact * [1, -1, 1], b.contact, atol=1e-12)
    assert np.allclose(roll_center_height(a), roll_center_height(b), atol=1e-9)
    return a


def test_left_right_symmetric_hardpoints_give_symmetric_curves():
    a = _mirror_checks(FS, -1.5, 0.1)
    # the static pose is the file's: camber and toe at zero travel and rack (row 1, column 2 of the grid)
    assert a.travel[1, 2] == 0.0 and a.rack[1, 2] == 0.0
    assert math.degrees(a.camber[1, 2]) == pytest.approx(-1.5, abs=1e-9)
    assert math.degrees(a.toe[1, 2]) == pytest.approx(0.1, abs=1e-9)


_JITTER = st.lists(st.floats(-15.0, 15.0), min_size=3, max_size=3)


@settings(max_examples=15, deadline=None)
@given(st.fixed_dictionaries({k: _JITTER for k in ("lower_outer", "upper_outer", "tie_rod_inner", "tie_rod_outer",
                                                   "rod_outer", "spring_chassis")}),
       st.sampled_from(["lower", "upper", "upright"]))
def test_links_keep_their_lengths_and_mirror(jitter, rod_on):
    """For perturbed FS geometries: every link keeps its length at every travel and steer (the solve closes),
    the static pose is reproduced at zero travel, and the mirror image gives the same curves."""
    hp = {k: (list(np.add(v, jitter[k])) if k in jitter else v) for k, v in FS.items()}
    hp["rod_on"] = rod_on
    corner = corner_from_table(hp, -1.0, 0.0)
    p0 = corner.points
    z, r = np.meshgrid(TRAVEL, np.array([-10.0, 0.0, 10.0]) * MM)
    pose = poses(corner, z, r)
    tri = p0["tie_rod_inner"] + r[..., None] * [0.0, 1.0, 0.0]
    for (a, pa), (b, pb) in (((pose["lower_outer"], "lower_outer"), (pose["upper_outer"], "upper_outer")),
                             ((pose["tie_rod_outer"], "tie_rod_outer"), (tri, "tie_rod_inner")),
                             ((pose["lower_outer"], "lower_outer"), (p0["lower_front"], "lower_front")),
                             ((pose["upper_outer"], "upper_outer"), (p0["upper_rear"], "upper_rear"))):
        assert np.allclose(np.linalg.norm(a - b, axis=-1), np.linalg.norm(p0[pa] - p0[pb]), atol=1e-9)
    assert np.allclose(pose["wheel_center"][..., 2] - p0["wheel_center"][2], z, atol=1e-9)
    assert np.allclose(pose["wheel_center"][1, 6], p0["wheel_center"], atol=1e-9)
    _mirror_checks(hp, -1.0, 0.0)


# ---- the car file and the command ---------------------------------------------------------------------------

def _car_text(extra: str) -> str:
    """fst05e with the ``extra`` text before [tires], less the typed keys that the hardpoints of ``extra`` derive
    (the pair is refused)."""
    base = (REPO / "cars" / "fst05e.toml").read_text()
    axles = [a for a in ("front", "rear") if f"[suspension.{a}.hardpoints]" in extra]
    base = "\n".join(ln for ln in base.splitlines()
                     if not any(ln.startswith((f"roll_center_{a}", f"motion_ratio_{a}")) for a in axles)) + "\n"
    i = base.index("[tires]")
    return base[:i] + extra + "\n" + base[i:]


def _hardpoints_toml(hp: dict, axle="front", drop=()) -> str:
    lines = [f"[suspension.{axle}.hardpoints]"]
    for k, v in hp.items():
        if k in drop or v is None:
            continue
        lines.append(f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {[float(x) for x in v]}")
    return "\n".join(lines) + "\n"


def _write(tmp_path, extra) -> Path:
    path = tmp_path / "car.toml"
    path.write_text(_car_text(extra))
    return path


def test_car_file_hardpoints_load_and_leave_other_cars_unchanged(tmp_path):
    car = load_car(_write(tmp_path, HARDPOINTS.read_text()))
    assert car.params["suspension"]["rear"]["hardpoints"]["rod_on"] == "upper"
    assert car.params["suspension"]["front"]["hardpoints"]["lower_outer"] == [0.0, 565.0, 120.0]
    plain = load_car("fst05e")
    assert "front" not in plain.params["suspension"] and "rear" not in plain.params["suspension"]


@pytest.mark.parametrize("extra, key, words", [
    (_hardpoints_toml(FS, drop=("upper_outer",)), "suspension.front.hardpoints.upper_outer", "required"),
    (_hardpoints_toml(FS).replace("lower_outer", "lower_outr"), "suspension.front.hardpoints.lower_outr",
     'did you mean "lower_outer"'),
    (_hardpoints_toml(FS).replace("[0.0, 590.0, 229.0]", "[590.0, 229.0]"), "suspension.front.hardpoints.wheel_center",
     "[x, y, z]"),
    (_hardpoints_toml(FS, drop=("arb_arm",)), "suspension.front.hardpoints.arb_arm", "both or neither"),
    (_hardpoints_toml(FS).replace("[0.0, 590.0, 229.0]", "[0.0, 700.0, 229.0]"),
     "suspension.front.hardpoints.wheel_center", "track"),
    (_hardpoints_toml(FS).replace("[100.0, 220.0, 380.0]", "[0.0, 220.0, 380.0]"),
     "suspension.front.hardpoints.bellcrank_axis", "1 mm apart"),
    (_hardpoints_toml(FS).replace("[0.0, 20.0, 450.0]", "[0.0, 400.0, 450.0]"),
     "suspension.front.hardpoints.spring_bellcrank", "extends in bump"),
])
def test_bad_hardpoints_are_one_line_errors_with_the_key(tmp_path, extra, key, words):
    with pytest.raises(InputError) as err:
        load_car(_write(tmp_path, extra))
    text = str(err.value)
    assert key in text and words in text and "\n" not in text


def _cli(capsys, *args):
    from lapsim.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(list(args))
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_kinematics_command(tmp_path, capsys):
    path = _write(tmp_path, _hardpoints_toml(FS))
    code, out, err = _cli(capsys, "kinematics", str(path), "--travel-mm", "-20:20:10", "--rack-mm", "-10,10",
                          "--roll-deg", "-2,0,2", "--json")
    assert code == 0, err
    res = json.loads(out)
    assert res["travel_mm"] == [-20.0, -10.0, 0.0, 10.0, 20.0] and "rear" not in res
    front = res["front"]
    assert front["curves"]["camber_deg"][2] == pytest.approx(-1.5, abs=1e-9)
    assert front["static"]["roll_center_m"] * 1000 == pytest.approx(front["curves"]["roll_center_mm"][2], abs=1e-9)
    # left and right road wheels at ±rack are each other's mirror image
    roll = front["roll"]
    assert roll["roll_deg"] == pytest.approx([-2.0, 0.0, 2.0])
    assert roll["roll_center_mm"][1] == pytest.approx(front["static"]["roll_center_m"] * 1000, abs=1e-6)
    assert roll["roll_center_lateral_mm"][0] == pytest.approx(-roll["roll_center_lateral_mm"][2], abs=1e-9)
    steer = front["steer"]
    assert steer["steer_left_deg"][0] == pytest.approx(-steer["steer_right_deg"][1], abs=1e-9)
    from lapsim.plots.kinematics import kinematics_figure

    gids = {line.get_gid() for ax in kinematics_figure(res).axes for line in ax.get_lines()}
    assert {"front:camber_deg", "front:roll_center_mm", "front:arb_motion_ratio", "steer:left"} <= gids
    code, out, err = _cli(capsys, "kinematics", "fst05e")
    assert code == 2 and err.count("\n") == 1 and "hardpoints" in err


def test_unreachable_travel_is_a_solver_error(capsys, tmp_path):
    from lapsim.errors import SolverError

    with pytest.raises(SolverError, match="does not reach a wheel travel of 400 mm"):
        solve_corner(corner_from_table(FS, 0.0, 0.0), np.array([0.0, 0.4]))
    code, out, err = _cli(capsys, "kinematics", str(_write(tmp_path, _hardpoints_toml(FS))), "--travel-mm", "400")
    assert code == 1 and err.count("\n") == 1
