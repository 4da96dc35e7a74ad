"""Issue 21: the minimum-time line as an optimal-control problem (lapsim.line.ocp), on short tracks and coarse
meshes (each solve a few seconds)."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from lapsim.constants import G
from lapsim.errors import InputError, SolverError
from lapsim.line import apply_line, min_curvature_line
from lapsim.solvers.qss import ConstantGGV, GGVGrid, solve_qss
from lapsim.track import track_from_dict

pytest.importorskip("casadi")

from lapsim.line.ocp import MISSING_EXTRA, ocp_line  # noqa: E402

HALF_CAR, MARGIN = 0.6, 0.2
GGV = ConstantGGV(mu=1.5, ax_drive=6.0)


def corner(direction="left", mesh=1.0, closed=False):
    return track_from_dict({"kind": "open", "name": "corner", "width": 5.0, "mesh": mesh, "segment": [
        {"type": "straight", "length": 30},
        {"type": "arc", "radius": 10, "angle_deg": 90, "direction": direction},
        {"type": "straight", "length": 30}]})


def _check(track, line, ggv, standing, rel=1e-3):
    """Inside the corridor at every node; the QSS on the line gives the OCP's time (0.1 %; the difference is the
    two discretisations', second order in the mesh); no slower than the min-curvature line it started from."""
    assert np.all(line.offset >= line.lower - 1e-9) and np.all(line.offset <= line.upper + 1e-9)
    t_qss = solve_qss(line, ggv, standing_start=standing).time
    assert line.info["time_s"] == t_qss
    t_flying = solve_qss(line, ggv, standing_start=False).time if track.closed else t_qss
    assert line.info["time_flying_s"] == t_flying
    assert t_flying == pytest.approx(line.info["time_ocp_s"], rel=rel)
    assert t_qss < line.info["time_start_s"]
    assert line.info["solver_status"] == "Solve_Succeeded" and line.info["solver_iterations"] > 0
    return t_qss


def test_ring_hugs_the_inside_edge_closed_form():
    """Constant-mu ring, flying lap: a concentric circle of radius R takes 2 pi R / sqrt(mu g R), increasing in R,
    so the optimum is the inside edge (the min-curvature line goes outside)."""
    width, radius = 5.0, 15.0
    ring = track_from_dict({"kind": "closed", "name": "ring", "width": width, "mesh": 1.0,
                            "segment": [{"type": "arc", "radius": radius, "angle_deg": 360, "direction": "left"}]})
    ggv = ConstantGGV(mu=1.5)
    line = ocp_line(ring, ggv, HALF_CAR, MARGIN, standing_start=False)
    r_in = radius - (width / 2 - HALF_CAR - MARGIN)
    assert np.max(np.abs(line.offset - line.upper)) < 1e-3
    t_exact = 2 * math.pi * r_in / math.sqrt(1.5 * G * r_in)
    t = _check(ring, line, ggv, False)
    assert t == pytest.approx(t_exact, rel=2e-4)
    mc = min_curvature_line(ring, HALF_CAR, MARGIN)
    assert np.mean(mc.offset) < 0.0 and solve_qss(mc, ggv).time > t


@pytest.mark.parametrize("standing", [True, False])
def test_open_corner_standing_and_flying(standing):
    track = corner()
    line = ocp_line(track, GGV, HALF_CAR, MARGIN, standing_start=standing)
    _check(track, line, GGV, standing)
    assert line.info["standing_start"] is standing and not line.info["periodic"]


def test_mirror_symmetry():
    left, right = corner("left"), corner("right")
    a = ocp_line(left, GGV, HALF_CAR, MARGIN, standing_start=True)
    b = ocp_line(right, GGV, HALF_CAR, MARGIN, standing_start=True)
    assert np.max(np.abs(a.offset + b.offset)) < 1e-4
    assert b.info["time_s"] == pytest.approx(a.info["time_s"], rel=1e-7)


def test_tabulated_envelope_and_closed_standing_start():
    """The car's kind of envelope (a GGVGrid, through its smooth splines), on a closed track from rest: the line
    is the flying lap's, the standing lap is timed on it."""
    track = track_from_dict({"kind": "closed", "name": "oval", "width": 4.0, "mesh": 1.0, "segment": [
        {"type": "straight", "length": 30}, {"type": "arc", "radius": 12, "angle_deg": 180, "direction": "left"},
        {"type": "straight", "length": 30}, {"type": "arc", "radius": 12, "angle_deg": 180, "direction": "left"}]})
    grid = GGVGrid.from_ggv(GGV, np.linspace(0.0, 40.0, 9))
    line = ocp_line(track, grid, HALF_CAR, MARGIN, standing_start=True)
    _check(track, line, grid, True, rel=2e-3)   # 1 m mesh: 0.14 % (0.06 % at 0.5 m)
    assert line.offset[0] == line.offset[-1]
    assert np.max(np.abs(solve_qss(line, grid).ay)) <= 1.5 * G * (1 + 1e-3)   # no zig-zag through the limit


def test_not_converging_is_a_solver_error():
    with pytest.raises(SolverError, match="did not converge"):
        ocp_line(corner(), GGV, HALF_CAR, MARGIN, max_iter=2)


def test_missing_extra_is_an_input_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)   # import casadi -> ImportError
    with pytest.raises(InputError, match=r"lapsim\[ocp\]") as err:
        apply_line(corner(), "min-time", None, GGV, half_car_width=HALF_CAR)
    assert str(err.value) == MISSING_EXTRA and err.value.exit_code == 2


def test_cli_missing_extra_exits_2_before_the_ggv(monkeypatch, capsys):
    """``lapsim run autocross CAR --line min-time`` without CasADi: one line naming the extra, exit 2, and no GGV
    built first (the check runs before it)."""
    from lapsim.cli.main import main
    from lapsim.solvers import ggv as ggv_module

    monkeypatch.setitem(sys.modules, "casadi", None)
    monkeypatch.setattr(ggv_module, "build_ggv", lambda *a, **k: pytest.fail("the GGV was built"))
    with pytest.raises(SystemExit) as exc:
        main(["run", "autocross", "fst05e", "--line", "min-time"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: {MISSING_EXTRA}" and "\n" not in err


def test_bundled_cone_map_min_time_beats_min_curvature_and_reports_the_solver():
    """The bundled closed cone map (217 m, 0.5 m mesh) with the fst05e GGV, through the lap event: the min-time
    line is no slower than the min-curvature line, lies in the corridor, its QSS time is the OCP's within 0.1 %,
    and the metadata names the solver's status and iteration count.  (Every bundled track: make validate.)"""
    from lapsim.config.loader import load_car
    from lapsim.events.lap import solve_circuit
    from lapsim.track import load_track

    car = load_car("fst05e")
    track = load_track("conemap-example")
    mc = solve_circuit(car, track, "lap", line="min-curvature")
    mt = solve_circuit(car, track, "lap", line="min-time")
    info = mt.track["line"]
    assert info["kind"] == "min-time" and mt.summary["line"] == "min-time"
    assert info["solver_status"] == "Solve_Succeeded" and info["solver_iterations"] > 0
    assert mt.summary["time_s"] <= mc.summary["time_s"]
    assert mt.summary["time_s"] == pytest.approx(info["time_s"], rel=1e-12)
    assert abs(info["consistency_percent"]) < 0.1
    from lapsim.line.mincurv import half_track, offset_bounds

    offset = np.asarray(mt.trace["line_offset_m"], dtype=float)
    lower, upper, _ = offset_bounds(track, half_track(car), MARGIN)
    assert np.all(offset >= lower - 1e-9) and np.all(offset <= upper + 1e-9)


def test_cli_line_that_does_not_converge_exits_1(monkeypatch, capsys):
    """A min-time line IPOPT does not converge on is exit 1 with the reason, not a result."""
    import functools

    from lapsim.cli.main import main
    from lapsim.line import ocp

    monkeypatch.setattr(ocp, "ocp_line", functools.partial(ocp.ocp_line, max_iter=2))
    with pytest.raises(SystemExit) as exc:
        main(["run", "lap", "fst05e", "--track", "conemap-example", "--line", "min-time", "--no-write"])
    assert exc.value.code == 1
    err = capsys.readouterr().err.strip()
    assert "did not converge" in err and "Maximum_Iterations_Exceeded" in err and "\n" not in err


def test_merged_chords_envelope_within_chord_tol_of_the_qss_table():
    """The OCP's envelope is the minimum (ax_max) / maximum (ax_min) of the chord lines kept after merging
    neighbours within CHORD_TOL.  On fst05e's GGV it lies inside the QSS's table by at most CHORD_TOL and outside
    it by at most 1e-3 m/s^2 (the table's ax_max is slightly convex in |ay| at a few low-speed points, where a
    merged chord can pass above it), with fewer chords than the table's 20 intervals."""
    from lapsim.config.loader import load_car
    from lapsim.line.ocp import CHORD_TOL, chord_breakpoints
    from lapsim.solvers.ggv import car_ggv

    grid = car_ggv(load_car("fst05e"))
    levels = np.asarray(grid.levels, dtype=float)
    speed = np.linspace(0.0, grid.v_top, 38)
    ay = np.asarray(grid.ay_max(speed))[:, None] * levels[None, :]
    vv = np.repeat(speed[:, None], levels.size, axis=1)
    for table, sign in ((np.asarray(grid.ax_max(vv, ay)), 1.0), (np.asarray(grid.ax_min(vv, ay)), -1.0)):
        keep = chord_breakpoints(table, levels, CHORD_TOL)
        assert keep[0] == 0 and keep[-1] == levels.size - 1 and keep.size < levels.size
        lv, tb = levels[keep], table[:, keep]
        slope = np.diff(tb, axis=1) / np.diff(lv)
        lines = (tb[:, :-1] - slope * lv[:-1])[:, :, None] + slope[:, :, None] * levels[None, None, :]
        envelope = lines.min(axis=1) if sign > 0 else lines.max(axis=1)
        outside = sign * (envelope - table)
        assert np.max(outside) <= 1e-3
        assert np.max(-outside) <= CHORD_TOL + 1e-12


def test_envelope_at_and_just_above_the_top_speed_is_the_top_speed_envelope():
    """The mean speed sqrt(u + 1e-9) of an interval driven at the top speed lies just above the envelope's speed
    grid, where CasADi's B-spline is 0: the envelope is clamped to its grid there (the 1/5-scale car, at its top
    speed over the autocross's straights, got ay_max = 0 and an infinite level: IPOPT stopped at iteration 0)."""
    import casadi as ca

    from lapsim.config.loader import load_car
    from lapsim.line.ocp import SmoothEnvelope
    from lapsim.solvers.ggv import car_ggv

    grid = car_ggv(load_car("losi-5t"))
    env = SmoothEnvelope(grid)
    v = ca.DM([[grid.v_top * 0.5, grid.v_top, grid.v_top + 1e-9, grid.v_top * 1.2]]).T
    aym = np.asarray(env.lateral(v), dtype=float).ravel()
    assert np.all(np.isfinite(aym)) and np.all(aym > 0.5 * float(grid.ay_max(grid.v_top)))
    assert aym[2] == aym[1] == aym[3]
    for expr, _, _ in env.constraints(v, ca.DM.ones(4, 1) * 0.5, ca.DM.zeros(4, 1)):
        values = np.asarray(ca.evalf(expr), dtype=float).reshape(4, -1)   # vec of (chords, speeds): per speed
        assert np.all(np.isfinite(values)) and np.all(values[2] == values[1]) and np.all(values[3] == values[1])


def test_sweep_event_option_solves_one_min_time_line_per_variant():
    """A study's ``[[event]]`` with ``line = "min-time"`` runs the optimal-control line for every variant: each row is
    that variant's own min-time lap, equal to the single run of that car (and a grippier car's line is faster)."""
    from lapsim.config.loader import load_car
    from lapsim.events.lap import solve_circuit
    from lapsim.sweep import EventSpec, Study, make_axis, run_sweep
    from lapsim.track import load_track

    study = Study(car="fst05e", events=[EventSpec("lap", track="circle15", options={"line": "min-time"})],
                  axes=[make_axis("aero.cl_a", "2.5,4.0")])
    df = run_sweep(study, jobs=1).table
    assert (df["status"] == "ok").all() and list(df["line"]) == ["min-time", "min-time"]
    track = load_track("circle15")
    for _, row in df.iterrows():
        car = load_car("fst05e", [f"aero.cl_a={row['aero.cl_a']!r}"])
        single = solve_circuit(car, track, "lap", line="min-time").summary["time_s"]
        assert row["time_s"] == pytest.approx(single, rel=1e-9)
    assert df["time_s"].iloc[1] < df["time_s"].iloc[0]
