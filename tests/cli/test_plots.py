"""Plots: files are valid PNG/SVG of the expected pixel size, and the plotted data is the trace's data (checked
from the figure's artists, not pixels)."""

from __future__ import annotations

import struct
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from lapsim.constants import G

pytest.importorskip("matplotlib")


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG file"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def svg_root(path):
    root = ET.parse(path).getroot()
    assert root.tag.endswith("svg")
    return root


def artists(fig, gid):
    """All artists of a figure with this gid (lines, collections, patches, texts)."""
    out = []
    for ax in fig.axes:
        for art in (*ax.lines, *ax.collections, *ax.patches, *ax.texts):
            if art.get_gid() == gid:
                out.append(art)
    return out


def one(fig, gid):
    found = artists(fig, gid)
    assert len(found) == 1, f"{gid}: {len(found)} artists"
    return found[0]


# -- known results ------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def accel():
    from lapsim.config.loader import load_car
    from lapsim.events import run_event

    res = run_event("acceleration", load_car("fst05e"))
    return res.trace, res.metadata()


@pytest.fixture(scope="module")
def skid():
    from lapsim.config.loader import load_car
    from lapsim.events import run_event

    res = run_event("skidpad", load_car("fst05e"))
    return res.trace, res.metadata()


@pytest.fixture(scope="module")
def lap():
    """A lap-like trace: point-mass QSS on the bundled autocross (the lap events write the same columns)."""
    from lapsim.solvers.qss import ConstantGGV, solve_qss
    from lapsim.track import load_track

    c = load_track("autocross")
    r = solve_qss(c, ConstantGGV(mu=1.5, ax_drive=9.0))
    gear = np.clip(1 + (r.v // 8.0), 1, 4)
    trace = pd.DataFrame({"t_s": r.t, "s_m": r.s, "x_m": c.x, "y_m": c.y, "v_mps": r.v, "ax_mps2": r.ax,
                          "ay_mps2": r.ay, "limit": r.limit, "v_max_mps": r.v_max, "gear": gear,
                          "rpm": 1000.0 * r.v / gear})
    track = c.as_metadata()
    track["sectors_m"] = [250.0, 500.0]
    meta = {"event": "autocross", "car": "pointmass", "track": track, "summary": {"time_s": r.time}}
    return trace, meta


# -- files ----------------------------------------------------------------------------------------------------

def test_png_and_svg_written_with_expected_size(tmp_path, skid):
    from lapsim.plots import plot_result
    from lapsim.plots.style import DPI

    fig = plot_result(*skid, tmp_path / "a.png")
    w_in, h_in = fig.get_size_inches()
    assert png_size(tmp_path / "a.png") == (round(w_in * DPI), round(h_in * DPI)) == (1100, 780)
    plot_result(*skid, tmp_path / "a.svg")
    root = svg_root(tmp_path / "a.svg")
    assert float(root.get("width").removesuffix("pt")) == pytest.approx(w_in * 72)
    assert float(root.get("height").removesuffix("pt")) == pytest.approx(h_in * 72)
    assert not list(tmp_path.glob(".*tmp*")), "temporary file left behind"


def test_save_is_atomic_and_rejects_unknown_extension(tmp_path, skid):
    from lapsim.errors import InputError
    from lapsim.plots import plot_result, save

    fig = plot_result(*skid)
    with pytest.raises(InputError):
        save(fig, tmp_path / "x.jpg")
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "x.png").write_bytes(b"old")
    save(fig, tmp_path / "x.png")
    png_size(tmp_path / "x.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]


def test_same_figure_same_bytes(tmp_path, skid):
    from lapsim.plots import plot_result

    plot_result(*skid, tmp_path / "1.svg")
    plot_result(*skid, tmp_path / "2.svg")
    assert (tmp_path / "1.svg").read_bytes() == (tmp_path / "2.svg").read_bytes()


def test_package_import_is_light():
    import subprocess

    code = "import sys, lapsim.plots; print('matplotlib' in sys.modules, 'numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


# -- plotted data -----------------------------------------------------------------------------------------------

def test_acceleration_lines_are_the_trace(accel):
    from lapsim.plots import plot_result

    trace, meta = accel
    fig = plot_result(trace, meta)
    t, s = trace["t_s"].to_numpy(), trace["s_m"].to_numpy()
    for tag, x in (("t", t), ("s", s)):
        v = one(fig, f"v:{tag}")
        np.testing.assert_allclose(v.get_xdata(), x)
        np.testing.assert_allclose(v.get_ydata(), trace["v_mps"] * 3.6)
        np.testing.assert_allclose(one(fig, f"ax:{tag}").get_ydata(), trace["ax_mps2"] / G)
        np.testing.assert_allclose(one(fig, f"gear:{tag}").get_ydata(), trace["gear"])
        np.testing.assert_allclose(one(fig, f"force:traction_limit_N:{tag}").get_ydata(), trace["traction_limit_N"])
        np.testing.assert_allclose(one(fig, f"force:powertrain_force_N:{tag}").get_ydata(),
                                   trace["powertrain_force_N"])
    # the traction/torque mode shading covers the time axis where the trace says so
    shades = artists(fig, "shade:traction")
    assert shades
    t_trac = t[trace["mode"].to_numpy() == "traction"]
    xs = np.array([x for p in shades if p.axes is one(fig, "v:t").axes
                   for x in (p.get_x(), p.get_x() + p.get_width())])
    assert xs.min() == pytest.approx(t_trac.min()) and xs.max() >= t_trac.max()
    for ax in fig.axes:
        if ax.get_gid() != "note" and ax.get_ylabel():
            assert "[" in ax.get_ylabel(), ax.get_ylabel()


def test_every_axis_has_units(accel, skid, lap):
    from lapsim.plots import plot_result

    for trace, meta in (accel, skid, lap):
        fig = plot_result(trace, meta)
        for ax in fig.axes:
            if ax.get_gid() == "note" or ax.get_label() == "<colorbar>":
                continue
            assert "[" in ax.get_ylabel(), (meta["event"], ax.get_title(), ax.get_ylabel())
            if ax.get_xlabel():
                assert "[" in ax.get_xlabel(), ax.get_xlabel()
        # at least the bottom axes of each column carries an x label with a unit
        assert any("[" in ax.get_xlabel() for ax in fig.axes)


def test_skidpad_bars_are_the_wheel_loads_and_slip_angles(skid):
    from lapsim.plots import plot_result

    trace, meta = skid
    fig = plot_result(trace, meta)
    for _, row in trace.iterrows():
        d = row["direction"]
        for prefix, unit in (("fz", "N"), ("alpha", "deg")):
            patches = artists(fig, f"{prefix}:{d}")
            assert len(patches) == 4
            heights = [p.get_height() for p in sorted(patches, key=lambda p: p.get_x())]
            expected = [row[f"{prefix}_{w}_{unit}"] for w in ("fl", "fr", "rl", "rr")]
            np.testing.assert_allclose(heights, expected)


def test_lap_figure(lap, tmp_path):
    from lapsim.plots import plot_result
    from lapsim.plots.lap import apexes

    trace, meta = lap
    fig = plot_result(trace, meta, tmp_path / "lap.png")
    png_size(tmp_path / "lap.png")
    speed = one(fig, "speed")
    np.testing.assert_allclose(speed.get_xdata(), trace["s_m"])
    np.testing.assert_allclose(speed.get_ydata(), trace["v_mps"] * 3.6)
    # track map: one segment per interval, coloured by the interval's mean speed
    lc = one(fig, "map")
    v = trace["v_mps"].to_numpy()
    np.testing.assert_allclose(lc.get_array(), 0.5 * (v[1:] + v[:-1]) * 3.6)
    segs = lc.get_segments()
    assert len(segs) == len(trace) - 1
    np.testing.assert_allclose(segs[0][0], [trace["x_m"][0], trace["y_m"][0]])
    # apexes: local speed minima at the cornering limit
    ia = apexes(trace, v)
    assert len(ia) >= 5
    assert all(trace["limit"].iloc[max(i - 1, 0):i + 2].eq(2).any() for i in ia)
    apex = one(fig, "apex")
    np.testing.assert_allclose(apex.get_xdata(), trace["x_m"].to_numpy()[ia])
    # sectors: on the map at the boundary distances
    sec = one(fig, "sector")
    np.testing.assert_allclose(sec.get_xdata(), np.interp([250.0, 500.0], trace["s_m"], trace["x_m"]))
    # g-g: ay, ax in g
    gg = one(fig, "gg")
    off = gg.get_offsets()
    np.testing.assert_allclose(off[:, 0], trace["ay_mps2"] / G)
    np.testing.assert_allclose(off[:, 1], trace["ax_mps2"] / G)
    # limit shading: brake spans exist and cover braking samples
    assert artists(fig, "shade:brake") and artists(fig, "shade:corner") and artists(fig, "shade:accel")
    np.testing.assert_allclose(one(fig, "gear").get_ydata(), trace["gear"])
    np.testing.assert_allclose(one(fig, "rpm").get_ydata(), trace["rpm"])


def test_lap_figure_without_optional_channels(lap):
    from lapsim.plots import plot_result

    trace, meta = lap
    fig = plot_result(trace[["t_s", "s_m", "v_mps"]], meta)
    assert one(fig, "speed") is not None
    assert sum(ax.get_gid() == "note" for ax in fig.axes) == 3   # map, g-g, gear


def test_comparison_delta_time(accel, tmp_path):
    """B = A with the same path driven 2 % slower everywhere: Δt(s) = 0.02 t_A(s)."""
    from lapsim.plots import plot_comparison
    from lapsim.plots.compare import delta_time

    ta, ma = accel
    tb = ta.copy()
    tb["t_s"] = ta["t_s"] * 1.02
    tb["v_mps"] = ta["v_mps"] / 1.02
    fig = plot_comparison(ta, ma, tb, ma, tmp_path / "cmp.png")
    png_size(tmp_path / "cmp.png")
    np.testing.assert_allclose(one(fig, "v:A").get_ydata(), ta["v_mps"] * 3.6)
    np.testing.assert_allclose(one(fig, "v:B").get_ydata(), tb["v_mps"] * 3.6)
    dt = one(fig, "dt")
    s_grid, y = np.asarray(dt.get_xdata()), np.asarray(dt.get_ydata())
    t_of_s = np.interp(s_grid, ta["s_m"].to_numpy()[1:], ta["t_s"].to_numpy()[1:])
    np.testing.assert_allclose(y[1:], 0.02 * t_of_s[1:], rtol=1e-9, atol=1e-12)
    assert y[-1] == pytest.approx(0.02 * ta["t_s"].iloc[-1], rel=1e-6)
    grid, t_a, t_b, d = delta_time(ta, tb, n=11)
    assert grid[0] == pytest.approx(ta["s_m"].min()) and grid[-1] == pytest.approx(ta["s_m"].max())


def test_comparison_of_shifted_laps(lap):
    """Overlap only: B's trace covers less distance; Δt is computed on the common range."""
    from lapsim.plots.compare import delta_time

    ta, _ = lap
    tb = ta[ta["s_m"] <= 400.0].copy()
    tb["t_s"] = tb["t_s"] + 0.1 * tb["s_m"] / 400.0
    grid, _, _, d = delta_time(ta, tb, n=401)
    assert grid[-1] == pytest.approx(tb["s_m"].max())
    np.testing.assert_allclose(d, 0.1 * grid / 400.0, atol=1e-9)


def test_skidpad_comparison_bars(skid):
    from lapsim.plots import plot_comparison

    ta, ma = skid
    tb = ta.copy()
    tb["fz_fl_N"] = ta["fz_fl_N"] + 10.0
    fig = plot_comparison(ta, ma, tb, ma)
    bars = sorted(artists(fig, "fz:left:B"), key=lambda p: p.get_x())
    left = tb[tb["direction"] == "left"].iloc[0]
    assert bars[0].get_height() == pytest.approx(left["fz_fl_N"])


def test_sweep_one_and_two_keys():
    from lapsim.plots import plot_result

    params = {"aero": {"cl_a": 3.0}, "mass": {"front_fraction": 0.45}}
    rows = []
    for i, cl in enumerate([2.5, 3.0, 3.5]):
        for ev, base in (("skidpad", 4.6), ("acceleration", 3.8)):
            rows.append({"variant": i, "event": ev, "aero.cl_a": cl, "time_s": base - 0.05 * cl, "status": "ok"})
    df = pd.DataFrame(rows)
    meta = {"kind": "sweep", "car": "c", "varied_keys": ["aero.cl_a"], "parameters": params, "n_variants": 3}
    fig = plot_result(df, meta)
    line = one(fig, "sweep:skidpad")
    np.testing.assert_allclose(line.get_xdata(), [2.5, 3.0, 3.5])
    np.testing.assert_allclose(line.get_ydata(), [4.6 - 0.05 * c for c in (2.5, 3.0, 3.5)])
    assert one(fig, "sweep:acceleration") is not None
    assert all(b.get_xdata()[0] == 3.0 for b in artists(fig, "baseline"))

    rows = []
    for i, (cl, ff) in enumerate([(a, b) for a in (2.5, 3.0, 3.5) for b in (0.4, 0.45)]):
        rows.append({"variant": i, "event": "skidpad", "aero.cl_a": cl, "mass.front_fraction": ff,
                     "time_s": 5 - cl * 0.1 + ff, "status": "ok"})
    df = pd.DataFrame(rows)
    meta = {"kind": "sweep", "car": "c", "varied_keys": ["aero.cl_a", "mass.front_fraction"], "parameters": params}
    fig = plot_result(df, meta)
    mesh = one(fig, "heat:skidpad")
    arr = np.asarray(mesh.get_array()).reshape(2, 3)       # rows: front_fraction, columns: cl_a
    np.testing.assert_allclose(arr[1, 2], 5 - 0.35 + 0.45)
    np.testing.assert_allclose(arr[0, 0], 5 - 0.25 + 0.40)
    star = one(fig, "baseline")
    assert (star.get_xdata()[0], star.get_ydata()[0]) == (3.0, 0.45)


def test_unknown_result_kind_is_input_error():
    from lapsim.errors import InputError
    from lapsim.plots import plot_result

    with pytest.raises(InputError):
        plot_result(pd.DataFrame({"a": [1]}), {"event": "nonsense"})


# -- CLI ---------------------------------------------------------------------------------------------------------

def test_cli_plot_comparison(tmp_path, accel):
    from lapsim.cli.main import main
    from lapsim.results import write_table

    a = write_table(*accel, tmp_path / "a.parquet")
    b = write_table(accel[0].assign(t_s=accel[0]["t_s"] * 1.01), accel[1], tmp_path / "b.parquet")
    with pytest.raises(SystemExit) as exc:
        main(["plot", str(a), str(b), "--out", str(tmp_path / "cmp.svg")])
    assert exc.value.code == 0
    svg_root(tmp_path / "cmp.svg")


def test_cli_plot_comparison_of_different_events_exit_2(tmp_path, accel, skid, capsys):
    """Issue 17: an acceleration result against a skid-pad result drew four empty panels; now exit 2, one line."""
    from lapsim.cli.main import main
    from lapsim.results import write_table

    a = write_table(*accel, tmp_path / "a.parquet")
    b = write_table(*skid, tmp_path / "b.parquet")
    with pytest.raises(SystemExit) as exc:
        main(["plot", str(a), str(b), "--out", str(tmp_path / "cmp.png")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "acceleration result" in err and "skidpad result" in err
    assert not (tmp_path / "cmp.png").exists()


@pytest.mark.parametrize("argv", [["plot", "missing.parquet"], ["plot", "x.parquet", "--out", "x.gif"],
                                  ["plot", "a", "b", "c"]])
def test_cli_plot_bad_input_exit_2(tmp_path, argv, monkeypatch, capsys):
    from lapsim.cli.main import main

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "Traceback" not in err


def test_run_plot_option(tmp_path):
    from lapsim.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(["run", "skidpad", "fst05e", "--no-write", "--plot", str(tmp_path / "s.png")])
    assert exc.value.code == 0
    png_size(tmp_path / "s.png")


def test_real_autocross_with_ggv_envelope():
    """The landed lap events: the figure draws the car's GGV (lapsim.solvers.ggv) under the g-g scatter."""
    from lapsim.config.loader import load_car
    from lapsim.events import EVENTS, event_module
    from lapsim.plots import plot_result

    try:
        event_module("autocross")
    except Exception:
        pytest.skip("autocross event not available in this version")
    from lapsim.events import run_event

    res = run_event("autocross", load_car("fst05e"))
    fig = plot_result(res.trace, res.metadata())
    np.testing.assert_allclose(one(fig, "speed").get_ydata(), res.trace["v_mps"] * 3.6)
    env = [a for ax in fig.axes for a in ax.lines if str(a.get_gid()).startswith("ggv:")]
    assert len(env) == 3, [t.get_text() for ax in fig.axes for t in ax.texts]
    # the envelope encloses the car's lateral acceleration at the lowest drawn speed's corners, roughly
    assert max(np.max(np.abs(e.get_xdata())) for e in env) > 1.0
