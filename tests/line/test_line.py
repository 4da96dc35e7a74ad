"""Acceptance tests of issue 10: minimum-curvature and minimum-time racing lines."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from lapsim.errors import InputError, SolverError
from lapsim.line import (apply_line, curvature_integral, line_settings, line_to_circuit, min_curvature_line,
                         min_time_line)
from lapsim.solvers.qss import ConstantGGV, solve_qss
from lapsim.track import load_track, track_from_dict

ROOT = Path(__file__).resolve().parents[2]
HALF_CAR = 0.6      # half of a 1.2 m track
MARGIN = 0.2
GGV = ConstantGGV(mu=1.5, ax_drive=6.0)     # symmetric; traction-capped so a shorter line can pay


def corner(direction="left", width=5.0, mesh=0.5):
    return track_from_dict({"kind": "open", "name": "corner", "width": width, "mesh": mesh, "segment": [
        {"type": "straight", "length": 40},
        {"type": "arc", "radius": 10, "angle_deg": 90, "direction": direction},
        {"type": "straight", "length": 40}]})


@pytest.fixture(scope="module")
def corner_line():
    return corner(), min_curvature_line(corner(), HALF_CAR, MARGIN)


def test_corner_outside_apex_outside(corner_line):
    track, line = corner_line
    s, n = track.s, line.offset
    lo, hi = line.lower, line.upper
    arc_mid = 40 + 0.25 * math.pi * 10
    at = lambda where: n[np.argmin(np.abs(s - where))]  # noqa: E731
    # a left turn: outside = right edge (negative offset), apex = left edge
    assert at(25.0) == pytest.approx(lo[0], abs=0.02)
    assert at(arc_mid) == pytest.approx(hi[0], abs=0.1)
    assert at(track.length - 25.0) == pytest.approx(lo[0], abs=0.02)
    assert np.all(n >= lo - 1e-9) and np.all(n <= hi + 1e-9)


def test_corner_curvature_below_centreline_and_arc_bound(corner_line):
    track, line = corner_line
    corridor = 5.0 - 2 * HALF_CAR - 2 * MARGIN
    r_in, r_out = 10.0 - corridor / 2, 10.0 + corridor / 2
    rho = (math.sqrt(2) * r_out - r_in) / (math.sqrt(2) - 1)
    bound = math.pi / (2 * rho)
    k2 = curvature_integral(line.circuit)
    print(f"\n90-deg corner: int k^2 ds = {k2:.5f} 1/m (bound pi/(2 rho) = {bound:.5f}, rho = {rho:.3f} m; "
          f"centreline {curvature_integral(track):.5f}); peak |k| {np.max(np.abs(line.curvature_node)):.4f} "
          f"vs {np.max(np.abs(track.curvature_node)):.4f} 1/m")
    assert k2 <= bound
    assert np.max(np.abs(line.curvature_node)) < np.max(np.abs(track.curvature_node))
    assert line.converged and line.info["iterations"] >= 2
    # the regularisation is small: 1000x less changes int k^2 by < 0.5 %
    weak = min_curvature_line(track, HALF_CAR, MARGIN, regularisation=1e-12)
    assert curvature_integral(weak.circuit) == pytest.approx(k2, rel=5e-3)


def test_corner_faster_than_centreline(corner_line):
    track, line = corner_line
    assert solve_qss(line, GGV).time < solve_qss(track, GGV).time


def test_straight_stays_on_centreline():
    track = track_from_dict({"kind": "open", "width": 4.0, "segment": [{"type": "straight", "length": 100}]})
    line = min_curvature_line(track, HALF_CAR, MARGIN)
    assert np.max(np.abs(line.offset)) < 1e-12
    assert line.length == pytest.approx(100.0, abs=1e-9)


def test_mirrored_track_gives_mirrored_line(corner_line):
    track, line = corner_line
    for mirror in (track.mirrored(), corner("right")):
        ml = min_curvature_line(mirror, HALF_CAR, MARGIN)
        assert np.max(np.abs(ml.offset + line.offset)) <= 1e-9
        assert np.max(np.abs(ml.y + line.y)) <= 1e-9
        t, tm = solve_qss(line, GGV).time, solve_qss(ml, GGV).time
        assert tm == pytest.approx(t, rel=1e-6)


def test_no_width_is_an_input_error():
    track = track_from_dict({"kind": "open", "segment": [{"type": "straight", "length": 10}]})
    with pytest.raises(InputError, match="width"):
        min_curvature_line(track, HALF_CAR, MARGIN)


def test_not_converging_is_a_solver_error():
    with pytest.raises(SolverError, match="did not converge"):
        min_curvature_line(corner(), HALF_CAR, MARGIN, max_iter=1)


# -- bundled autocross and a cone map: min-time <= min-curvature <= centreline ---------------------------------------

def _ordering(track, label, evaluations=6, **qss):
    t_c = solve_qss(track, GGV, **qss).time
    mc = min_curvature_line(track, HALF_CAR, MARGIN)
    t_mc = solve_qss(mc, GGV, **qss).time
    mt = min_time_line(track, GGV, HALF_CAR, MARGIN, start=mc, max_evaluations=evaluations, qss_kwargs=qss)
    t_mt = solve_qss(mt, GGV, **qss).time
    print(f"\n{label}: centreline {t_c:.3f} s, min-curvature {t_mc:.3f} s ({100 * (t_c - t_mc) / t_c:.2f} %), "
          f"min-time {t_mt:.3f} s ({100 * (t_mc - t_mt) / t_mc:.2f} % more; {mt.info['evaluations']} evaluations)")
    assert t_mt <= t_mc <= t_c
    assert mt.info["time_s"] == pytest.approx(t_mt, rel=1e-12)
    return mc, mt


def test_bundled_autocross_ordering():
    track = load_track(ROOT / "tracks" / "autocross.toml")
    _ordering(track, "autocross")


def cone_map(tmp_path: Path, mirror: bool = False) -> Path:
    """A closed cone map (~150 m, corners of 6-40 m radius), 110 cones per side, width 4 m."""
    t = np.linspace(0.0, 2 * np.pi, 111)[:-1]
    # a smooth closed curve (an egg with a dent): radius varies 22..34 m
    r = 28 + 6 * np.cos(2 * t) + 2.0 * np.sin(3 * t)
    cx, cy = r * np.cos(t), 0.6 * r * np.sin(t)
    dx, dy = np.gradient(cx), np.gradient(cy)
    h = np.hypot(dx, dy)
    nx, ny = -dy / h, dx / h
    left = np.column_stack((cx + 2.0 * nx, cy + 2.0 * ny))
    right = np.column_stack((cx - 2.0 * nx, cy - 2.0 * ny))
    if mirror:
        left, right = right * [1, -1], left * [1, -1]
    lines = ["cones_left:"] + [f"  - [{x:.6f}, {y:.6f}]" for x, y in left]
    lines += ["cones_right:"] + [f"  - [{x:.6f}, {y:.6f}]" for x, y in right]
    start = (cx[0], -cy[0] if mirror else cy[0], (-1 if mirror else 1) * math.atan2(dy[0], dx[0]))
    lines.append(f"starting_pose_front_wing: [{start[0]:.6f}, {start[1]:.6f}, {start[2]:.9f}]")
    path = tmp_path / ("cones_mirror.yaml" if mirror else "cones.yaml")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_cone_map_ordering_and_mirror(tmp_path):
    track = track_from_dict({"kind": "closed", "file": str(cone_map(tmp_path))}, path=tmp_path / "t.toml")
    assert np.all(np.isfinite(track.width_left)) and np.min(track.width_left + track.width_right) > 3.5
    mc, _ = _ordering(track, "cone map", evaluations=5)
    assert mc.offset[0] == mc.offset[-1]          # periodic
    assert mc.x[0] == mc.x[-1] and mc.y[0] == mc.y[-1]
    mirror = track_from_dict({"kind": "closed", "file": str(cone_map(tmp_path, mirror=True))},
                             path=tmp_path / "m.toml")
    mm = min_curvature_line(mirror, HALF_CAR, MARGIN)
    assert solve_qss(mm, GGV).time == pytest.approx(solve_qss(mc, GGV).time, rel=1e-6)
    exact = min_curvature_line(track.mirrored(), HALF_CAR, MARGIN)
    assert np.max(np.abs(exact.offset + mc.offset)) <= 1e-9


def test_centreline_csv_with_widths(tmp_path):
    t = np.linspace(0.0, 2 * np.pi, 201)[:-1]
    x, y = 40 * np.cos(t), 25 * np.sin(t)
    rows = ["# x_m,y_m,w_tr_right_m,w_tr_left_m"] + [f"{a:.5f},{b:.5f},2.5,2.5" for a, b in zip(x, y)]
    (tmp_path / "ellipse.csv").write_text("\n".join(rows) + "\n")
    track = track_from_dict({"kind": "closed", "file": "ellipse.csv"}, path=tmp_path / "ellipse.toml")
    line = min_curvature_line(track, HALF_CAR, MARGIN)
    assert line.info["kappa2_integral"] < line.info["kappa2_integral_centreline"]
    assert solve_qss(line, GGV).time < solve_qss(track, GGV).time
    # an ellipse is symmetric about both axes: the line at the two ends of the major axis is the same
    i_half = np.argmin(np.abs(track.s - track.length / 2))
    assert line.offset[i_half] == pytest.approx(line.offset[0], abs=0.02)


# -- line_to_circuit, [line] and apply_line --------------------------------------------------------------------------

def test_line_to_circuit_zero_offsets_is_the_centreline():
    track = corner()
    c = line_to_circuit(track, np.zeros(track.n))
    assert np.allclose(c.s, track.s, rtol=0, atol=1e-4)   # segment-boundary nodes: half curvature
    assert np.allclose(c.x, track.x) and np.allclose(c.y, track.y)
    # three-point curvature is exact on the arc and the straights (interior of each segment)
    inside = np.abs(track.curvature_node - 0.1) < 1e-12
    assert np.allclose(c.curvature_node[inside], 0.1, rtol=1e-9)
    assert np.allclose(c.width_left, track.width_left)


def test_line_table_and_apply_line(tmp_path):
    from tests.conftest import make_car

    src = (ROOT / "tracks" / "autocross.toml").read_text()
    path = tmp_path / "ax.toml"
    path.write_text(src + '\n[line]\nkind = "min-curvature"\nmargin = 0.3\n')
    track = load_track(path)
    assert line_settings(track).kind == "min-curvature" and line_settings(track).margin == 0.3
    car = make_car()
    circuit, info = apply_line(track, None, car, GGV)
    assert info["kind"] == "min-curvature" and info["margin_m"] == 0.3
    assert info["half_car_width_m"] == pytest.approx(0.61)
    assert info["time_line_s"] < info["time_centreline_s"]
    assert circuit.extras["line_offset"].shape == (track.n,)
    same, info_c = apply_line(track, "centreline", car)
    assert same is track and info_c["kind"] == "centreline"
    path.write_text(src + '\n[line]\nkind = "min-curv"\n')
    with pytest.raises(InputError, match="line.kind"):
        apply_line(load_track(path), None, car)
    path.write_text(src + '\n[line]\nmargine = 0.1\n')
    with pytest.raises(InputError, match="did you mean"):
        line_settings(load_track(path))
