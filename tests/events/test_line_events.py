"""The racing line wired into the lap events and `lapsim run --line`."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from lapsim.config.loader import load_car
from lapsim.errors import InputError
from lapsim.events import run_event

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def car():
    return load_car("fst05e")


def test_min_curvature_line_beats_centreline_on_autocross(car):
    centre = run_event("autocross", car, None, {})
    line = run_event("autocross", car, None, {"line": "min-curvature"})
    assert centre.summary["line"] == "centreline" and "time_centreline_s" not in centre.summary
    assert line.summary["line"] == "min-curvature"
    assert line.summary["time_centreline_s"] == pytest.approx(centre.summary["time_s"], rel=1e-12)
    assert line.summary["time_s"] < centre.summary["time_s"]
    assert "line_offset_m" in line.trace.columns and "line_offset_m" not in centre.trace.columns
    meta = line.metadata()["track"]["line"]
    assert meta["kind"] == "min-curvature" and meta["time_line_s"] == pytest.approx(line.summary["time_s"])


def test_line_option_rejected_by_other_events(car):
    with pytest.raises(InputError, match="--line"):
        run_event("skidpad", car, None, {"line": "min-curvature"})


def test_cli_line_option():
    proc = subprocess.run([sys.executable, "-m", "lapsim.cli.main", "run", "autocross", "fst05e", "--line",
                           "min-curvature", "--no-write", "--json"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["line"] == "min-curvature"
    bad = subprocess.run([sys.executable, "-m", "lapsim.cli.main", "run", "autocross", "fst05e", "--line", "apex"],
                         capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode == 2


def test_bad_line_table_is_caught_when_the_track_loads(tmp_path):
    from lapsim.track import load_track

    f = tmp_path / "t.toml"
    f.write_text('kind = "open"\nwidth = 5.0\n[[segment]]\ntype = "straight"\nlength = 50.0\n'
                 '[line]\nkind = "min-curvatur"\n')
    with pytest.raises(InputError, match="line.kind"):
        load_track(f)
    f.write_text('kind = "open"\nwidth = 5.0\n[[segment]]\ntype = "straight"\nlength = 50.0\n'
                 '[line]\nkind = "min-curvature"\nmargin = 0.3\n')
    from lapsim.line.config import line_settings

    settings = line_settings(load_track(f))
    assert settings.kind == "min-curvature" and settings.margin == 0.3


def test_racing_line_trace_carries_its_corridor_and_the_map_draws_it(car):
    import numpy as np

    from lapsim.plots import plot_result

    res = run_event("autocross", car, None, {"line": "min-curvature"})
    tr = res.trace
    from lapsim.track import load_track

    track = load_track("autocross")
    width = np.hypot(tr["x_left_m"] - tr["x_right_m"], tr["y_left_m"] - tr["y_right_m"])
    assert np.allclose(width, track.width_left + track.width_right, atol=1e-9)
    # the driven line lies inside the corridor: its offset from the centreline is within the half widths
    off = np.hypot(tr["x_m"] - tr["x_centre_m"], tr["y_m"] - tr["y_centre_m"])
    assert np.allclose(off, np.abs(tr["line_offset_m"]), atol=1e-6)
    assert np.all(off <= 0.5 * width + 1e-9)
    fig = plot_result(tr, res.metadata())
    gids = {a.get_gid() for a in fig.findobj()}
    assert {"corridor_centre", "corridor_left", "corridor_right"} <= gids


def test_centreline_lap_on_a_cone_map_draws_cones_and_edges():
    """A centreline lap of a cone map carries the corridor and the cones (metadata), and its track map draws
    both, as a racing-line run's does (issue 17)."""
    import numpy as np

    from lapsim.config.loader import load_car
    from lapsim.events import run_event
    from lapsim.plots import plot_result

    res = run_event("lap", load_car("fst05e"), "conemap-example", {})
    tr, meta = res.trace, res.metadata()
    assert {"x_left_m", "y_left_m", "x_right_m", "y_right_m"} <= set(tr.columns)
    cones = meta["track"]["cones"]
    assert len(cones["left"]) > 10 and len(cones["right"]) > 10
    # every blue (left) cone is nearer the left edge than the right one
    left = np.array(cones["left"])
    dl = np.min(np.hypot(left[:, :1] - tr["x_left_m"].to_numpy(), left[:, 1:] - tr["y_left_m"].to_numpy()), axis=1)
    dr = np.min(np.hypot(left[:, :1] - tr["x_right_m"].to_numpy(), left[:, 1:] - tr["y_right_m"].to_numpy()), axis=1)
    assert np.all(dl < dr)
    fig = plot_result(tr, meta)
    gids = {a.get_gid() for a in fig.findobj()}
    assert {"corridor_left", "corridor_right", "cones_left", "cones_right"} <= gids
