"""Measured tracks: centreline CSV, cone maps (YAML and CSV), format inference, smoothing, bad input."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.errors import InputError
from lapsim.solvers.qss import ConstantGGV, solve_qss
from lapsim.track import load_track, track_from_dict
from lapsim.track.formats import infer_format
from lapsim.track.smoothing import smooth_resample, three_point_curvature

TRACKS = Path(__file__).resolve().parents[2] / "tracks"


def write_track(tmp_path, geometry_name, text, **keys):
    (tmp_path / geometry_name).write_text(text)
    lines = [f'kind = "{keys.pop("kind", "closed")}"', f'file = "{geometry_name}"']
    lines += [f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"' for k, v in keys.items()]
    path = tmp_path / "track.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def circle_csv(radius=20.0, n=120, noise=0.0, seed=0, header=True):
    rng = np.random.default_rng(seed)
    th = np.linspace(0, 2 * math.pi, n, endpoint=False)
    x = radius * np.cos(th) + rng.normal(0, noise, n) if noise else radius * np.cos(th)
    y = radius * np.sin(th) + rng.normal(0, noise, n) if noise else radius * np.sin(th)
    rows = [f"{a:.5f},{b:.5f},1.5,2.0" for a, b in zip(x, y)]
    return ("# x_m,y_m,w_tr_right_m,w_tr_left_m\n" if header else "") + "\n".join(rows) + "\n"


def test_centreline_csv_circle(tmp_path):
    c = load_track(write_track(tmp_path, "circle.csv", circle_csv()))
    assert c.source == "centreline-csv" and c.closed
    assert math.isclose(c.length, 2 * math.pi * 20.0, rel_tol=2e-4)
    # counter-clockwise: left turn, positive; the default smoothing leaves clean points alone (a fixed 2 cm budget
    # cost ~1 % of curvature here)
    assert np.allclose(c.curvature_node, 1 / 20.0, rtol=1e-3)
    exact = load_track(write_track(tmp_path, "circle.csv", circle_csv(), smoothing=0.0))
    assert np.allclose(exact.curvature_node, 1 / 20.0, rtol=1e-3)
    assert np.allclose(c.width_left, 2.0) and np.allclose(c.width_right, 1.5)
    assert np.all(np.diff(c.s) <= 0.5 + 1e-12)
    assert c.x[-1] == c.x[0] and c.y[-1] == c.y[0]


def test_clockwise_centreline_has_negative_curvature(tmp_path):
    text = "\n".join(reversed(circle_csv(header=False).strip().splitlines())) + "\n"
    c = load_track(write_track(tmp_path, "cw.csv", text))
    assert np.all(c.curvature_node < 0)


def test_repeated_first_point_is_tolerated(tmp_path):
    text = circle_csv()
    text += text.splitlines()[1] + "\n"
    c = load_track(write_track(tmp_path, "rep.csv", text))
    assert math.isclose(c.length, 2 * math.pi * 20.0, rel_tol=2e-4)


def test_open_centreline(tmp_path):
    rows = "\n".join(f"{x:.3f},0.0" for x in np.arange(0.0, 50.01, 2.0))
    c = load_track(write_track(tmp_path, "line.csv", rows + "\n", kind="open"))
    assert math.isclose(c.length, 50.0, rel_tol=1e-9) and np.allclose(c.curvature_node, 0.0, atol=1e-9)
    assert np.all(np.isnan(c.width_left))


def test_format_inference(tmp_path):
    (tmp_path / "a.csv").write_text(circle_csv())
    (tmp_path / "b.csv").write_text("blue,0,1\nyellow,0,-1\n")
    (tmp_path / "c.csv").write_text("1.0,2.0\n")
    (tmp_path / "d.yml").write_text("cones_left: []\n")
    (tmp_path / "e.txt").write_text("hello\n")
    assert infer_format(tmp_path / "a.csv") == "centreline-csv"
    assert infer_format(tmp_path / "b.csv") == "cones-csv"
    assert infer_format(tmp_path / "c.csv") == "centreline-csv"
    assert infer_format(tmp_path / "d.yml") == "cones-yaml"
    with pytest.raises(InputError, match="set `format`"):
        infer_format(tmp_path / "e.txt")


def test_bundled_measured_examples_load():
    cones = load_track("conemap-example")
    assert cones.source == "cones-yaml" and cones.closed and 210 < cones.length < 225
    assert np.all(np.abs(cones.width_left - 1.75) < 0.3) and np.all(np.abs(cones.width_right - 1.75) < 0.3)
    assert len(cones.extras["cones_left"]) > 40
    line = load_track("endurance-centreline")
    exact = load_track("endurance")
    assert line.source == "centreline-csv"
    assert abs(line.length - exact.length) / exact.length < 1e-3


def _mirror_cone_yaml(src: Path, dst: Path):
    data = yaml.safe_load(src.read_text())
    flip = lambda rows: [[x, -y] for x, y in rows]  # noqa: E731
    mirrored = {"cones_left": flip(data["cones_right"]), "cones_right": flip(data["cones_left"]),
                "cones_orange_big": flip(data["cones_orange_big"]), "cones_orange": [],
                "starting_pose_front_wing": [data["starting_pose_front_wing"][0], -data["starting_pose_front_wing"][1],
                                             -data["starting_pose_front_wing"][2]]}
    dst.write_text(yaml.safe_dump(mirrored))


def test_mirrored_cone_map_gives_the_same_lap_time(tmp_path):
    _mirror_cone_yaml(TRACKS / "conemap-example.yaml", tmp_path / "mirror.yaml")
    (tmp_path / "mirror.toml").write_text('kind = "closed"\nfile = "mirror.yaml"\n')
    original = load_track("conemap-example")
    mirrored = load_track(tmp_path / "mirror.toml")
    assert np.allclose(mirrored.curvature_node, -original.curvature_node, atol=1e-9)
    ggv = ConstantGGV(1.5)
    t0, t1 = solve_qss(original, ggv).time, solve_qss(mirrored, ggv).time
    assert abs(t1 / t0 - 1) < 1e-6


def test_cones_csv_equals_cones_yaml(tmp_path):
    data = yaml.safe_load((TRACKS / "conemap-example.yaml").read_text())
    rows = ["tag,x,y"] + [f"blue,{x},{y}" for x, y in data["cones_left"]]
    rows += [f"yellow,{x},{y}" for x, y in data["cones_right"]]
    rows += [f"big_orange,{x},{y}" for x, y in data["cones_orange_big"]]
    csv_track = load_track(write_track(tmp_path, "cones.csv", "\n".join(rows) + "\n"))
    yaml_track = load_track("conemap-example")
    assert csv_track.source == "cones-csv"
    # the YAML has a start pose, the CSV only the big orange cones: the start differs by < 1 m, same lap
    assert abs(csv_track.length - yaml_track.length) < 0.5
    ggv = ConstantGGV(1.5)
    assert abs(solve_qss(csv_track, ggv).time / solve_qss(yaml_track, ggv).time - 1) < 0.01


def test_unordered_cones_are_ordered(tmp_path):
    data = yaml.safe_load((TRACKS / "conemap-example.yaml").read_text())
    rng = np.random.default_rng(3)
    for key in ("cones_left", "cones_right"):
        data[key] = [data[key][i] for i in rng.permutation(len(data[key]))]
    (tmp_path / "shuffled.yaml").write_text(yaml.safe_dump(data))
    (tmp_path / "s.toml").write_text('kind = "closed"\nfile = "shuffled.yaml"\n')
    a, b = load_track(tmp_path / "s.toml"), load_track("conemap-example")
    assert abs(a.length - b.length) < 1e-6


@pytest.mark.parametrize("name, text, words", [
    ("bad.csv", "# x_m,y_m\n1,2\n3,x\n", "bad.csv:3"),
    ("bad.csv", "1,2,3\n", "columns"),
    ("few.csv", "1,2\n3,4\n", "at least 4"),
    ("bad.yaml", "cones_left: [[0, 1]]\n", "cones_right"),
    ("bad2.yaml", "cones_left: [[0, 1]]\ncones_rigth: []\n", 'did you mean "cones_right"'),
    ("bad3.yaml", "cones_left: [[0, 1], [1]]\ncones_right: []\n", "cones_left[1]"),
    ("tags.csv", "blue,0,1\npurple,1,1\n", "unknown cone tag"),
    ("gap.yaml", "cones_left: [[0,1],[3,1],[6,1],[60,1]]\ncones_right: [[0,-1],[3,-1],[6,-1],[60,-1]]\n", "gap of"),
])
def test_bad_geometry_files(tmp_path, name, text, words):
    kind = "open" if name.startswith("gap") else "closed"
    with pytest.raises(InputError) as info:
        load_track(write_track(tmp_path, name, text, kind=kind))
    assert words in str(info.value) and "\n" not in str(info.value)


def test_missing_geometry_file(tmp_path):
    (tmp_path / "t.toml").write_text('kind = "closed"\nfile = "nope.csv"\n')
    with pytest.raises(InputError, match="does not exist") as info:
        load_track(tmp_path / "t.toml")
    assert info.value.key == "file"


def test_absolute_file_path(tmp_path):
    (tmp_path / "circle.csv").write_text(circle_csv())
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "t.toml").write_text(f'kind = "closed"\nfile = "{tmp_path / "circle.csv"}"\n')
    assert load_track(tmp_path / "sub" / "t.toml").source == "centreline-csv"


def test_spline_beats_three_point_curvature_on_noisy_points():
    """The measurement in docs/track-file.md: R = 15 m circle, 2 cm noise, points every 0.5 m."""
    rng = np.random.default_rng(1)
    n = int(round(2 * math.pi * 15 / 0.5))
    th = np.linspace(0, 2 * math.pi, n, endpoint=False)
    x = 15 * np.cos(th) + rng.normal(0, 0.02, n)
    y = 15 * np.sin(th) + rng.normal(0, 0.02, n)
    k3 = three_point_curvature(x, y, closed=True)
    spline = smooth_resample(x, y, closed=True, mesh=0.5, smoothing=0.02)
    rms3 = np.sqrt(np.mean((k3 - 1 / 15) ** 2))
    rms_spline = np.sqrt(np.mean((spline.curvature_node - 1 / 15) ** 2))
    assert rms_spline < 0.001 < 0.1 < rms3


def test_three_point_curvature_is_exact_on_a_clean_circle():
    th = np.linspace(0, 2 * math.pi, 50, endpoint=False)
    assert np.allclose(three_point_curvature(10 * np.cos(th), 10 * np.sin(th), True), 0.1)
    assert np.allclose(three_point_curvature(10 * np.cos(th), -10 * np.sin(th), True), -0.1)


def test_track_from_dict_relative_to_cwd(tmp_path, monkeypatch):
    (tmp_path / "circle.csv").write_text(circle_csv())
    monkeypatch.chdir(tmp_path)
    assert track_from_dict({"kind": "closed", "file": "circle.csv"}).closed


# -- the default smoothing follows the data's noise (issue 17) ------------------------------------------------------

def clothoid_hairpin(h=0.5, radius=4.0, ramp=6.0, arc=8.0, straight=30.0):
    """Points every ``h`` m of a hairpin with continuous curvature: straight, clothoid 0 -> 1/R over ``ramp`` m,
    ``arc`` m at 1/R, clothoid back, straight (heading and position integrated exactly to ~1e-9 m)."""
    knots = [0.0, straight, straight + ramp, straight + ramp + arc, straight + 2 * ramp + arc]
    total = knots[-1] + straight
    s = np.linspace(0.0, total, int(round(total / 1e-3)) + 1)
    kappa = np.interp(s, knots + [total], [0.0, 0.0, 1 / radius, 1 / radius, 0.0, 0.0])
    ds = np.diff(s)
    heading = np.concatenate(([0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * ds)))
    mid = heading[:-1] + 0.5 * np.diff(heading) - np.diff(kappa) * ds ** 2 / 24  # midpoint heading of each step
    x = np.concatenate(([0.0], np.cumsum(np.cos(mid) * ds)))
    y = np.concatenate(([0.0], np.cumsum(np.sin(mid) * ds)))
    si = np.arange(0.0, total + 1e-9, h)
    return np.interp(si, s, x), np.interp(si, s, y), 1 / radius


def _csv(x, y, fmt):
    return "# x_m,y_m,w_tr_right_m,w_tr_left_m\n" + "".join(f"{a:{fmt}},{b:{fmt}},2.0,2.0\n" for a, b in zip(x, y))


@pytest.mark.parametrize("fmt", [".6f", ".3f"])
def test_default_smoothing_leaves_a_clean_path_alone(tmp_path, fmt):
    """A clean clothoid hairpin at 0.5 m keeps its peak curvature (the fixed 2 cm budget raised it by 5 %), and
    its lap is the interpolated path's (the issue's optimal path: 12.865 s unsmoothed, 13.153 s with 2 cm)."""
    x, y, k_peak = clothoid_hairpin()
    text = _csv(x, y, fmt)
    auto = load_track(write_track(tmp_path, "hairpin.csv", text, kind="open"))
    assert auto.extras["noise_m"] < 3e-4                  # rounding to the file's digits at most
    assert np.max(np.abs(auto.curvature_interval)) == pytest.approx(k_peak, rel=1e-2)
    fixed = load_track(write_track(tmp_path, "hairpin.csv", text, kind="open", smoothing=0.02))
    assert np.max(np.abs(fixed.curvature_interval)) > 1.03 * k_peak     # what a fixed budget does to clean data
    # the lap against the interpolated exact points (interpolating the mm-rounded ones raises the peak by 3.4 %)
    exact = load_track(write_track(tmp_path, "exact.csv", _csv(x, y, ".9f"), kind="open", smoothing=0.0))
    ggv = ConstantGGV(1.5)
    t_auto, t_exact, t_fixed = (solve_qss(c, ggv).time for c in (auto, exact, fixed))
    assert abs(t_auto / t_exact - 1) < 1.5e-3 and t_fixed / t_exact - 1 > 2e-3


def test_clean_circle_keeps_its_curvature(tmp_path):
    c = load_track(write_track(tmp_path, "circle.csv", circle_csv(radius=10.0, n=126)))   # 0.5 m points
    assert c.extras["smoothing_m"] < 1e-4
    assert np.allclose(c.curvature_node, 0.1, rtol=1e-2)


def test_default_smoothing_still_smooths_noisy_points(tmp_path):
    x, y, k_peak = clothoid_hairpin()
    rng = np.random.default_rng(11)
    xn, yn = x + rng.normal(0.0, 0.02, x.size), y + rng.normal(0.0, 0.02, y.size)
    text = _csv(xn, yn, ".5f")
    auto = load_track(write_track(tmp_path, "noisy.csv", text, kind="open"))
    raw = load_track(write_track(tmp_path, "noisy.csv", text, kind="open", smoothing=0.0))
    assert 0.014 < auto.extras["noise_m"] < 0.026 and auto.extras["smoothing_m"] == auto.extras["noise_m"]
    clean = load_track(write_track(tmp_path, "clean.csv", _csv(x, y, ".6f"), kind="open"))

    def rms_error(c):   # curvature against the clean path's, at the same arc length
        return float(np.sqrt(np.mean((np.interp(clean.s, c.s, c.curvature_node) - clean.curvature_node) ** 2)))

    assert rms_error(auto) < 0.1 * rms_error(raw)
    ggv = ConstantGGV(1.5)
    t_auto, t_raw, t_clean = (solve_qss(c, ggv).time for c in (auto, raw, clean))
    assert abs(t_auto - t_clean) < 0.2 * abs(t_raw - t_clean)


def test_noise_estimate_of_synthetic_noise():
    from lapsim.track.smoothing import auto_smoothing, noise_estimate

    x, y, _ = clothoid_hairpin()
    rng = np.random.default_rng(2)
    assert noise_estimate(x, y, False) < 1e-9 and auto_smoothing(noise_estimate(x, y, False)) == 0.0
    for sigma in (0.002, 0.02, 0.05):
        est = [noise_estimate(x + rng.normal(0, sigma, x.size), y + rng.normal(0, sigma, y.size), False)
               for _ in range(5)]
        assert np.mean(est) == pytest.approx(sigma, rel=0.2)
    th = np.linspace(0, 2 * math.pi, 200, endpoint=False)
    assert noise_estimate(15 * np.cos(th), 15 * np.sin(th), True) < 1e-9


def test_smoothing_key_values(tmp_path):
    text = circle_csv(noise=0.01, seed=4)
    auto = load_track(write_track(tmp_path, "c.csv", text, smoothing="auto"))
    default = load_track(write_track(tmp_path, "c.csv", text))
    assert auto.extras["smoothing_m"] == default.extras["smoothing_m"] > 0.0
    assert load_track(write_track(tmp_path, "c.csv", text, smoothing=0.03)).extras["smoothing_m"] == 0.03
    for bad, words in (("much", 'a number in m or "auto"'), (-1.0, 'allowed: [0, 5] m or "auto"')):
        with pytest.raises(InputError) as info:
            load_track(write_track(tmp_path, "c.csv", text, smoothing=bad))
        assert words in str(info.value) and info.value.key == "smoothing"
    cones = load_track("conemap-example")             # cone maps keep their fixed default (docs/track-file.md)
    assert cones.extras["smoothing_m"] == 0.05 and cones.extras["noise_m"] > 0.01


# -- cone-map orientation does not depend on duplicates; colours must agree with the direction (issue 17) ---------

def _cone_variant(tmp_path, name, *, repeat_first=False, pose=True, swap=False, flip_after_x=None):
    data = yaml.safe_load((TRACKS / "conemap-example.yaml").read_text())
    left, right = data["cones_left"], data["cones_right"]
    if repeat_first:     # the closed-loop convention: each row ends with its first cone again
        left, right = left + [left[0]], right + [right[0]]
    if swap:
        left, right = right, left
    if flip_after_x is not None:   # the colours of the cones beyond x swapped (a mislabelled half of the map)
        nl = [c for c in left if c[0] <= flip_after_x] + [c for c in right if c[0] > flip_after_x]
        nr = [c for c in right if c[0] <= flip_after_x] + [c for c in left if c[0] > flip_after_x]
        left, right = nl, nr
    data["cones_left"], data["cones_right"] = left, right
    if not pose:
        data.pop("starting_pose_front_wing")
    (tmp_path / name).write_text(yaml.safe_dump(data))
    (tmp_path / (name + ".toml")).write_text(f'kind = "closed"\nfile = "{name}"\n')
    return tmp_path / (name + ".toml")


@pytest.mark.parametrize("pose", [True, False], ids=["start-pose", "no-pose"])
def test_repeated_first_cone_does_not_reverse_the_map(tmp_path, pose):
    """The issue: a repeated first cone made the orientation test take a zero-length step; the map was driven
    backwards with the widths swapped (and the racing line left the corridor)."""
    from lapsim.line import min_curvature_line
    from lapsim.track.cones import ordered_rows

    plain = load_track(_cone_variant(tmp_path, "plain.yaml", pose=pose))
    rep = load_track(_cone_variant(tmp_path, "rep.yaml", pose=pose, repeat_first=True))
    assert rep.length == pytest.approx(plain.length, abs=1e-9)
    assert np.mean(rep.curvature_node) > 0            # counter-clockwise, as laid out
    assert np.array_equal(rep.width_left, plain.width_left) and np.array_equal(rep.width_right, plain.width_right)
    assert np.array_equal(rep.curvature_interval, plain.curvature_interval)
    ggv = ConstantGGV(1.5)
    assert solve_qss(rep, ggv).time == solve_qss(plain, ggv).time
    # the racing line keeps half the car plus the margin from both cone rows
    line = min_curvature_line(rep, 0.6, 0.2)
    data = yaml.safe_load((TRACKS / "conemap-example.yaml").read_text())
    from lapsim.track.cones import project
    from lapsim.track.formats import ConeMap

    rows = ordered_rows(ConeMap(left=np.array(data["cones_left"]), right=np.array(data["cones_right"]),
                                orange=np.empty((0, 2)), big_orange=np.empty((0, 2))), True)
    pts = np.column_stack((line.circuit.x, line.circuit.y))
    for row in rows:
        assert np.min(project(pts, row, True)[2]) > 0.8 - 0.01


def test_repeated_cones_in_a_cone_csv(tmp_path):
    data = yaml.safe_load((TRACKS / "conemap-example.yaml").read_text())
    def rows(left, right):
        return "\n".join(["tag,x,y"] + [f"blue,{x},{y}" for x, y in left] + [f"yellow,{x},{y}" for x, y in right]
                         + [f"big_orange,{x},{y}" for x, y in data["cones_orange_big"]]) + "\n"
    left, right = data["cones_left"], data["cones_right"]
    plain = load_track(write_track(tmp_path, "a.csv", rows(left, right)))
    # the first cone repeated at the end, and one cone listed twice 5 cm apart (two detections of one cone)
    near = [[left[10][0] + 0.05, left[10][1]]]
    rep = load_track(write_track(tmp_path, "a.csv", rows(left + near + [left[0]], right + [right[0]])))
    assert np.array_equal(rep.width_left, plain.width_left) and np.array_equal(rep.width_right, plain.width_right)
    ggv = ConstantGGV(1.5)
    assert solve_qss(rep, ggv).time == solve_qss(plain, ggv).time


def test_cone_colours_against_the_start_yaw_are_refused(tmp_path):
    with pytest.raises(InputError) as info:
        load_track(_cone_variant(tmp_path, "swapped.yaml", swap=True))
    msg = str(info.value)
    assert "contradict the driving direction" in msg and "starting_pose_front_wing" in msg and "\n" not in msg
    assert info.value.key == "cones_left"
    # without a start pose the colours are the direction: the swapped map is the same loop driven the other way
    loop = load_track(_cone_variant(tmp_path, "swapped.yaml", swap=True, pose=False))
    assert np.mean(loop.curvature_node) < 0
    assert loop.length == pytest.approx(load_track("conemap-example").length, rel=1e-3)


def test_mixed_up_cone_colours_are_refused(tmp_path):
    for pose in (True, False):
        with pytest.raises(InputError) as info:
            load_track(_cone_variant(tmp_path, f"mixed{pose}.yaml", pose=pose, flip_after_x=30.0))
        assert "\n" not in str(info.value)
        assert any(w in str(info.value) for w in ("contradict", "cannot tell", "could not order")), str(info.value)


def test_a_few_mislabelled_cones_are_reported(tmp_path):
    from lapsim.config.loader import load_car
    from lapsim.events import run_event

    track = load_track(_cone_variant(tmp_path, "few.yaml", pose=False, flip_after_x=60.0))   # one hairpin's cones
    notes = track.extras["notes"]
    assert len(notes) == 2 and "cones_left: at 15 of 65 blue cones" in notes[0] and "wrong side" in notes[0]
    assert "notes" not in load_track("conemap-example").extras
    result = run_event("lap", load_car("fst05e"), track)
    assert result.notes[:2] == list(notes)


@settings(max_examples=12, deadline=None)
@given(picks=st.lists(st.tuples(st.booleans(), st.integers(0, 10_000), st.integers(0, 10_000),
                                st.floats(0.0, 0.15)), min_size=1, max_size=6),
       pose=st.booleans())
def test_duplicated_cones_anywhere_change_nothing(tmp_path_factory, picks, pose):
    """Exact copies of cones anywhere in a row, or copies up to 0.15 m off listed after their cone, leave the track
    as it was (the cone nearest the start, the direction and the widths do not depend on them)."""
    tmp = tmp_path_factory.mktemp("dups")
    data = yaml.safe_load((TRACKS / "conemap-example.yaml").read_text())
    if not pose:
        data.pop("starting_pose_front_wing")
    (tmp / "plain.yaml").write_text(yaml.safe_dump(data))
    original = {key: [list(c) for c in data[key]] for key in ("cones_left", "cones_right")}
    for left, which, where, off in picks:
        key = "cones_left" if left else "cones_right"
        row, src = data[key], original[key][which % len(original[key])]
        i = row.index(src)                                      # its first listing
        cone = [src[0] + off, src[1]]
        j = i + 1 + where % (len(row) - i) if off else where % (len(row) + 1)   # a near copy after its cone
        row.insert(j, cone)
    (tmp / "dup.yaml").write_text(yaml.safe_dump(data))
    a = track_from_dict({"kind": "closed", "file": str(tmp / "plain.yaml")}, path=tmp / "a.toml")
    b = track_from_dict({"kind": "closed", "file": str(tmp / "dup.yaml")}, path=tmp / "b.toml")
    assert np.array_equal(a.width_left, b.width_left) and np.array_equal(a.width_right, b.width_right)
    assert np.array_equal(a.curvature_interval, b.curvature_interval)


def test_open_cone_map_with_colours_against_its_start_is_refused(tmp_path):
    xs = np.arange(0.0, 31.0, 3.0)
    def cones(yl, yr):
        return ("cones_left: [" + ", ".join(f"[{x}, {yl}]" for x in xs) + "]\n"
                + "cones_right: [" + ", ".join(f"[{x}, {yr}]" for x in xs) + "]\n")
    ok = load_track(write_track(tmp_path, "open.yaml", cones(1.5, -1.5), kind="open"))
    assert ok.length == pytest.approx(30.0, abs=0.1) and np.allclose(ok.width_left, 1.5, atol=0.05)
    with pytest.raises(InputError) as info:        # blue on the right of the row running away from the start
        load_track(write_track(tmp_path, "open.yaml", cones(-1.5, 1.5), kind="open"))
    assert "contradict the driving direction given by the start" in str(info.value)
    assert info.value.key == "cones_left"
