"""Export: MoTeC-style CSV header, channel and units rows, time resampling (linear; gear held), rate, CSV, JSON."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pandas as pd
import pytest

META = {"lapsim_version": "0.1.0", "event": "acceleration", "car": "testcar", "car_sha256": "abc",
        "track": {"name": "FSAE acceleration (75 m)"}, "summary": {"time_s": 1.0}}


def known_trace():
    """t = 0 .. 1.0 s at irregular samples; v = 10 t (linear: exact under interpolation); a gear change at 0.5 s
    with a repeated time row (the shift instant); an integer and a text channel."""
    t = np.array([0.0, 0.013, 0.2, 0.37, 0.5, 0.5, 0.61, 0.8, 0.999, 1.0])
    gear = np.array([1, 1, 1, 1, 1, 2, 2, 2, 2, 2])
    return pd.DataFrame({"t_s": t, "s_m": 5.0 * t ** 2, "v_mps": 10.0 * t, "ax_mps2": np.full(t.size, 10.0),
                         "gear": gear, "rpm": 1000.0 + 100.0 * t, "mode": np.where(t < 0.5, "traction", "power"),
                         "shifting": t == 0.5})


def rows_of(text):
    return list(csv.reader(io.StringIO(text)))


def test_motec_header_names_units_and_rate():
    from lapsim.export import motec_csv_text

    rows = rows_of(motec_csv_text(known_trace(), META, rate=20.0))
    assert rows[0][:2] == ["Format", "MoTeC CSV File"]
    assert [r[0] for r in rows[:12]] == ["Format", "Venue", "Vehicle", "Driver", "Device", "Comment", "Log Date",
                                         "Log Time", "Sample Rate", "Duration", "Range", "Beacon Markers"]
    assert rows[1][1] == "FSAE acceleration (75 m)" and rows[2][1] == "testcar"
    assert rows[8][1:3] == ["20", "Hz"]
    assert float(rows[9][1]) == pytest.approx(1.0) and rows[9][2] == "s"
    assert rows[12] == [] and rows[13] == []
    names, units = rows[14], rows[15]
    assert names[:3] == ["Time", "Distance", "Ground Speed"]
    assert dict(zip(names, units)) == {"Time": "s", "Distance": "m", "Ground Speed": "m/s", "ax": "m/s/s",
                                       "Gear": "", "Engine RPM": "rpm", "shifting": ""}
    assert "mode" not in names            # text channels are not MoTeC channels
    assert rows[16] == [] and rows[17] == []
    data = np.array(rows[18:], dtype=float)
    assert data.shape == (21, len(names))           # 0, 0.05, ..., 1.0 s at 20 Hz
    np.testing.assert_allclose(np.diff(data[:, 0]), 0.05)


def test_resampled_values_at_known_times():
    from lapsim.export import resample

    out = resample(known_trace(), 50.0)
    tk = np.arange(51) / 50.0
    np.testing.assert_allclose(out["t_s"], tk, atol=1e-12)
    np.testing.assert_allclose(out["v_mps"], 10.0 * tk, atol=1e-12)          # linear channel: exact
    # s = 5 t^2 interpolated linearly between the samples 0.37 and 0.5 at t = 0.4
    s = known_trace()["s_m"]
    expect = s[3] + (s[4] - s[3]) * (0.4 - 0.37) / (0.5 - 0.37)
    assert out.loc[20, "s_m"] == pytest.approx(expect, rel=1e-12)
    # gear held: 1 before the shift instant, 2 from it on (never 1.5)
    assert set(out["gear"]) == {1, 2}
    np.testing.assert_array_equal(out["gear"], np.where(tk < 0.5, 1, 2))
    assert out["gear"].dtype.kind == "i"
    np.testing.assert_array_equal(out["mode"], np.where(tk < 0.5, "traction", "power"))


def test_rate_respected_and_end_inclusive():
    from lapsim.export import resample

    for rate, n in ((50.0, 51), (10.0, 11), (7.0, 8), (1000.0, 1001)):
        out = resample(known_trace(), rate)
        assert len(out) == n
        assert np.allclose(np.diff(out["t_s"]), 1.0 / rate)
        assert out["t_s"].iloc[-1] <= 1.0 + 1e-12


def test_bad_rate_and_no_time_channel_are_input_errors():
    from lapsim.errors import InputError
    from lapsim.export import export_text, resample

    with pytest.raises(InputError):
        resample(known_trace(), 0.0)
    with pytest.raises(InputError, match="time channel"):
        export_text(pd.DataFrame({"fz_fl_N": [1.0]}), {"event": "skidpad"}, "motec-csv")
    # a skid-pad table exports as plain CSV / JSON
    assert export_text(pd.DataFrame({"fz_fl_N": [1.0]}), {"event": "skidpad"}, "csv").splitlines() == \
        ["fz_fl_N", "1"]


def test_plain_csv_and_json():
    from lapsim.export import export_text

    tr = known_trace()
    text = export_text(tr, META, "csv")
    back = pd.read_csv(io.StringIO(text))
    assert list(back.columns) == list(tr.columns)
    np.testing.assert_allclose(back["v_mps"], tr["v_mps"])
    assert len(pd.read_csv(io.StringIO(export_text(tr, META, "csv", rate=10.0)))) == 11
    doc = json.loads(export_text(tr.assign(v_mps=tr["v_mps"].where(tr["t_s"] > 0)), META, "json"))
    assert doc["metadata"] == META
    assert doc["channels"]["v_mps"] == "m/s" and doc["channels"]["gear"] == ""
    assert len(doc["records"]) == len(tr)
    assert doc["records"][0]["v_mps"] is None and doc["records"][-1]["v_mps"] == 10.0
    assert doc["records"][5]["gear"] == 2 and doc["records"][5]["mode"] == "power"


def test_cli_export_real_result(tmp_path):
    from lapsim.cli.main import main
    from lapsim.config.loader import load_car
    from lapsim.events import run_event
    from lapsim.results import read_result, write_result

    res = run_event("acceleration", load_car("fst05e"))
    src = write_result(res, tmp_path / "a.parquet")
    out = tmp_path / "a.csv"
    with pytest.raises(SystemExit) as exc:
        main(["export", str(src), "--format", "motec-csv", "--rate", "50", "--out", str(out)])
    assert exc.value.code == 0
    rows = rows_of(out.read_text())
    names = rows[14]
    data = np.array(rows[18:], dtype=float)
    trace, _ = read_result(src)
    t_end = trace["t_s"].iloc[-1]
    assert len(data) == int(np.floor(t_end * 50 + 1e-9)) + 2     # the 50 Hz grid and the finish (kept)
    assert data[-1, 0] == pytest.approx(t_end, abs=1e-8)
    v = data[:, names.index("Ground Speed")]
    np.testing.assert_allclose(v, np.interp(data[:, 0], trace["t_s"], trace["v_mps"]), rtol=1e-8, atol=1e-8)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    # json and bad input
    with pytest.raises(SystemExit) as exc:
        main(["export", str(src), "--format", "json", "--out", str(tmp_path / "a.json")])
    assert exc.value.code == 0
    assert json.loads((tmp_path / "a.json").read_text())["metadata"]["event"] == "acceleration"
    for argv in (["export", str(tmp_path / "none.parquet")], ["export", str(src), "--rate", "-1", "--no-write"],
                 ["export", str(src), "--out", str(src)]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
