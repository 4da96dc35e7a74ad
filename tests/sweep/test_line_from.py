"""Issue 21 item 4: racing lines in ``lapsim sweep`` -- ``--line`` for every event, and ``--line-from base`` (the
base car's line solved once, every variant timed by the QSS on it) against ``--line-from variant`` (each variant
its own line, the behaviour of a study ``[[event]]`` with ``line = ...``).  The min-curvature line (cheap) for most;
one min-time case when the optional extra is installed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.errors import InputError
from lapsim.events.lap import solve_circuit
from lapsim.sweep import EventSpec, Study, make_axis, run_sweep
from lapsim.track import load_track

CORNER = """kind = "open"
name = "corner"
width = 5.0
mesh = 1.0
[[segment]]
type = "straight"
length = 30
[[segment]]
type = "arc"
radius = 10
angle_deg = 90
direction = "left"
[[segment]]
type = "straight"
length = 30
"""
TRACK = None   # the corner's file (the fixture below)


@pytest.fixture(autouse=True)
def corner_track(tmp_path_factory):
    """A 90° corner between two straights (the min-curvature line cuts it; a wider car cuts it less)."""
    global TRACK
    path = tmp_path_factory.mktemp("tracks") / "corner.toml"
    if not path.exists():
        path.write_text(CORNER)
    TRACK = str(path)
    yield


def _study(line="min-curvature", line_from="base", axis=("aero.cl_a", "2.5,3.5,4.5"), event="lap", track=None):
    return Study(car="fst05e", events=[EventSpec(event, track=track or TRACK, options={"line": line})],
                 axes=[make_axis(*axis)], line_from=line_from)


def _width_study(values: str, line_from="base"):
    """Variants of the car's track width (front and rear together: the line's corridor uses the wider)."""
    study = _study(line_from=line_from)
    study.axes = []
    study.zips = [[make_axis("geometry.track_front", values), make_axis("geometry.track_rear", values)]]
    return study


def _car(row, *keys):
    return load_car("fst05e", [f"{key}={float(row[key])!r}" for key in keys])


WIDTH = ("geometry.track_front", "geometry.track_rear")


def _count_line_solves(monkeypatch):
    """Count the min-curvature solves (every racing line starts with one: lapsim.line.apply)."""
    import lapsim.line.apply as apply

    calls = []
    real = apply.min_curvature_line

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(apply, "min_curvature_line", counted)
    return calls


def test_base_line_is_solved_once_and_every_variant_is_timed_on_it(monkeypatch):
    """--line-from base: one line solve for the whole sweep; each row is the QSS of its own car on the base car's
    line (the variant's trace drives exactly those offsets); the metadata names the line by its offsets' digest."""
    calls = _count_line_solves(monkeypatch)
    res = run_sweep(_width_study("1.0,1.1,1.185"), jobs=1)
    assert len(calls) == 1
    df = res.table
    assert (df["status"] == "ok").all()
    assert list(df["line"]) == ["min-curvature"] * 3 and list(df["line_from"]) == ["base"] * 3
    meta = res.metadata
    assert meta["line_from"] == "base" and meta["study"]["line_from"] == "base"
    line = meta["base_lines"]["lap"]
    assert line["kind"] == "min-curvature" and line["line_from"] == "base" and len(line["sha256"]) == 64
    json.dumps(meta)  # JSON-ready (the Parquet metadata)
    # the base car's line, as the parent solved it
    track = load_track(TRACK)
    base = load_car("fst05e")
    from lapsim.events.lap import base_line

    fixed = base_line(base, track, "min-curvature")
    assert fixed.sha256 == line["sha256"]
    for _, row in df.iterrows():
        car = _car(row, *WIDTH)
        on_base = solve_circuit(car, track, "lap", line=fixed)
        np.testing.assert_array_equal(on_base.trace["line_offset_m"], fixed.offset)
        assert row["time_s"] == on_base.summary["time_s"]
        assert row["time_centreline_s"] == on_base.summary["time_centreline_s"]
    # the base car's own row (track_front = 1.185, the car file's) is `lapsim run --line min-curvature`
    own = solve_circuit(base, track, "lap", line="min-curvature").summary
    assert df["time_s"].iloc[2] == own["time_s"] and df["time_centreline_s"].iloc[2] == own["time_centreline_s"]


def test_line_from_variant_is_each_variants_own_line(monkeypatch):
    """--line-from variant (the default): one line per variant, each row = that car's single run on its own line;
    a narrower car's own line differs from the base car's, so its time does too."""
    calls = _count_line_solves(monkeypatch)
    own = run_sweep(_width_study("1.0,1.185", line_from="variant"), jobs=1)
    assert len(calls) == 2 and own.metadata["line_from"] == "variant" and own.metadata["base_lines"] == {}
    track = load_track(TRACK)
    for _, row in own.table.iterrows():
        single = solve_circuit(_car(row, *WIDTH), track, "lap", line="min-curvature").summary
        assert row["time_s"] == single["time_s"] and row["line_from"] == "variant"
    base = run_sweep(_width_study("1.0,1.185"), jobs=1).table
    assert base["time_s"].iloc[1] == own.table["time_s"].iloc[1]      # the base car: the same line either way
    assert base["time_s"].iloc[0] != own.table["time_s"].iloc[0]      # the narrow car: the base car's line


def test_min_curvature_line_does_not_depend_on_aero():
    """The min-curvature line is geometry only (track widths, the car's half track): varying the downforce, the
    base car's line and each variant's own line are the same line, so both modes give identical times."""
    base = run_sweep(_study(), jobs=1).table
    own = run_sweep(_study(line_from="variant"), jobs=1).table
    assert list(base["time_s"]) == list(own["time_s"])
    assert base["time_s"].is_monotonic_decreasing  # more downforce: faster on the same line


def test_wider_variant_than_the_base_line_fits_is_a_failed_row():
    """A variant wider than the base car may leave the base line's corridor: its row fails, saying so (never a time
    on a line the car does not fit); the others are solved."""
    res = run_sweep(_width_study("1.185,1.6"), jobs=1)
    df = res.table
    assert list(df["status"]) == ["ok", "failed"] and res.n_failed_rows == 1
    assert "leaves this car's corridor" in df["error"].iloc[1] and "--line-from variant" in df["error"].iloc[1]


def test_jobs_and_dask_ship_the_parents_line(monkeypatch):
    """Local worker processes and a Dask cluster give the serial table; on Dask (in-process workers, so the solves
    are counted) the line is still solved once, in the parent."""
    ref = run_sweep(_study(), jobs=1)
    pooled = run_sweep(_study(), jobs=2, chunk_size=1)
    assert pooled.table.equals(ref.table) and pooled.metadata == ref.metadata
    distributed = pytest.importorskip("distributed")
    calls = _count_line_solves(monkeypatch)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                                  host="127.0.0.1", dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        dask = run_sweep(_study(), executor="dask", scheduler=client, chunk_size=1)
    assert dask.table.equals(ref.table) and len(calls) == 1


def test_resume_digest_holds_line_from(tmp_path):
    """Kept parts of a --line-from variant sweep are another study for --line-from base (and back): refused."""
    parts = tmp_path / "s.parquet.parts"
    run_sweep(_study(line_from="variant"), jobs=1, parts=parts)
    with pytest.raises(InputError, match="different study.*line_from"):
        run_sweep(_study(line_from="base"), jobs=1, parts=parts)
    again = run_sweep(_study(line_from="variant"), jobs=1, parts=parts)   # the same study resumes
    assert again.n_kept == 3


def test_study_file_line_from(tmp_path):
    from lapsim.sweep import load_study

    p = tmp_path / "study.toml"
    p.write_text('car = "fst05e"\nline_from = "base"\n[[event]]\nname = "lap"\ntrack = "circle15"\n'
                 'line = "min-curvature"\n[[axis]]\nkey = "aero.cl_a"\nvalues = [3.0, 4.0]\n')
    study = load_study(p)
    assert study.line_from == "base"
    p.write_text('car = "fst05e"\nline_from = "bsae"\nevents = ["lap"]\n')
    with pytest.raises(InputError, match="line_from") as err:
        load_study(p)
    assert "'variant' or 'base'" in str(err.value)


# ---------------------------------------------------------------- CLI
def _cli(args, capsys):
    from lapsim.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(args)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_cli_line_and_line_from(tmp_path, capsys):
    """`lapsim sweep --line KIND --line-from base` on a lap: the rows and the written metadata state it."""
    import pyarrow.parquet as pq

    out = tmp_path / "s.parquet"
    p = tmp_path / "study.toml"
    p.write_text(f'car = "fst05e"\n[[event]]\nname = "lap"\ntrack = "{TRACK}"\n'
                 '[[axis]]\nkey = "aero.cl_a"\nvalues = [3.0, 4.0]\n')
    code, _, err = _cli(["sweep", "--study", str(p), "--line", "min-curvature", "--line-from", "base", "--jobs", "1",
                         "--quiet", "--out", str(out)], capsys)
    assert code == 0, err
    table = pq.read_table(out)
    meta = json.loads(table.schema.metadata[b"lapsim"])
    assert meta["line_from"] == "base" and meta["base_lines"]["lap"]["kind"] == "min-curvature"
    df = table.to_pandas()
    assert list(df["line"]) == ["min-curvature"] * 2 and list(df["line_from"]) == ["base"] * 2
    # the base car's row (aero.cl_a = 3.0 is not the car file's: --set makes it the base) is `lapsim run`
    code, _, err = _cli(["sweep", "--study", str(p), "--set", "aero.cl_a=3.0", "--line", "min-curvature",
                         "--line-from", "base", "--jobs", "1", "--quiet", "--out", str(out)], capsys)
    assert code == 0, err
    row = pq.read_table(out).to_pandas().iloc[0]
    code, stdout, _ = _cli(["run", "lap", "fst05e", "--track", TRACK, "--set", "aero.cl_a=3.0", "--line",
                            "min-curvature", "--no-write", "--json"], capsys)
    single = json.loads(stdout)
    assert code in (0, None) and row["time_s"] == single["time_s"]
    assert row["time_centreline_s"] == single["time_centreline_s"]


def test_resume_command_repeats_line_options():
    from lapsim.cli.sweep import resume_command

    cmd = resume_command(car="fst05e", study_file=None, events=["lap"], varies=["aero.cl_a=3,4"], overrides=[],
                         jobs=None, chunk_size=None, executor="local", scheduler=None, points_ref=None, scoring=None,
                         progress_file=None, quiet=True, as_json=False, out="s.parquet", fmt="parquet", plot=None,
                         line="min-time", line_from="base")
    assert "--line min-time --line-from base" in cmd and cmd.endswith("--resume")


@pytest.mark.parametrize("args, needle", [
    (["--event", "skidpad", "--line", "min-curvature"], "event skidpad takes no racing line"),
    (["--event", "skidpad", "--line-from", "base"], "needs an event on a racing line"),
    (["--event", "autocross", "--line", "centreline", "--line-from", "base"], "needs an event on a racing line"),
    (["--event", "autocross", "--line-from", "bsae"], "bsae"),
])
def test_cli_bad_combinations_exit_2_with_one_line(args, needle, capsys):
    code, _, err = _cli(["sweep", "fst05e", *args, "--vary", "aero.cl_a=3,4", "--jobs", "1", "--no-write"], capsys)
    assert code == 2 and needle in err
    if "bsae" not in args:   # (a bad choice is click's usage error, as for every option)
        assert err.count("\n") == 1


def test_min_time_base_line(monkeypatch):
    """--line min-time --line-from base: one optimal-control solve (for the base car), its solver status in the
    metadata; the base car's row is `lapsim run --line min-time` of the base car, the other variant is timed on the
    base car's line (not its own, which is at least as fast for it)."""
    pytest.importorskip("casadi")
    import lapsim.line.ocp as ocp

    calls = []
    real = ocp.ocp_line

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(ocp, "ocp_line", counted)
    base = load_car("fst05e")
    cl_a = float(base.params["aero"]["cl_a"])
    res = run_sweep(_study(line="min-time", axis=("aero.cl_a", f"{cl_a!r},{cl_a + 1.0!r}"), track="circle15"),
                    jobs=1)
    assert len(calls) == 1
    monkeypatch.setattr(ocp, "ocp_line", real)
    df = res.table
    assert (df["status"] == "ok").all() and list(df["line_from"]) == ["base"] * 2
    meta = res.metadata["base_lines"]["lap"]
    assert meta["info"]["solver_status"] == "Solve_Succeeded" and meta["info"]["solver_iterations"] > 0
    track = load_track("circle15")
    single = solve_circuit(base, track, "lap", line="min-time").summary
    assert df["time_s"].iloc[0] == single["time_s"]
    from lapsim.events.lap import base_line

    fixed = base_line(base, track, "min-time")
    assert fixed.sha256 == meta["sha256"]
    grippy = _car(df.iloc[1], "aero.cl_a")
    assert df["time_s"].iloc[1] == solve_circuit(grippy, track, "lap", line=fixed).summary["time_s"]
    own = solve_circuit(grippy, track, "lap", line="min-time").summary["time_s"]
    assert own <= df["time_s"].iloc[1] * (1 + 1e-3)   # its own optimum is no slower (to the OCP's 0.1 %)
