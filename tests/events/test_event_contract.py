"""One contract test over every registered event (``lapsim.events.EVENTS``), through ``lapsim run``:

* exit 0, the summary as one JSON line: ``event``, ``car``, ``time_s`` (finite, > 0), scalar values only, no
  non-finite number, snake_case keys (unit suffixes as `_kWh`, `_N`);
* the result file: its metadata (version, event, car, digest, parameters, track, summary, notes) and its trace
  (non-empty, snake_case columns, a time or distance axis; the skid pad: one row per direction);
* exit 2 with one line for an option the event does not take and for a misspelt car key.

A new event must be added to :data:`ARGS` (the test fails otherwise), which is the point: it then meets the
contract every other event meets.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from lapsim.cli.main import main
from lapsim.events import EVENTS

ROOT = Path(__file__).resolve().parents[2]

#: event -> extra ``lapsim run`` arguments it needs, and one option it does not take
ARGS = {
    "skidpad": ([], "--steer-deg"),
    "acceleration": ([], "--steer-deg"),
    "braking": (["--speed-kph", "100"], "--steer-deg"),
    "lap": (["--track", "circle15"], "--steer-deg"),
    "autocross": ([], "--steer-deg"),
    "endurance": ([], "--steer-deg"),
    "step-steer": (["--speed-kph", "30", "--steer-deg", "8"], "--steer-rate-deg"),
    "ramp-steer": (["--speed-kph", "40"], "--traction-control"),
    "manoeuvre": (["--inputs", str(ROOT / "tests" / "data" / "inputs_step.toml")], "--traction-control"),
    "transient-skidpad": ([], "--traction-control"),
    "launch": ([], "--steer-rate-deg"),
}
_VALUE = {"--steer-deg": "5", "--steer-rate-deg": "5"}
KEY = re.compile(r"^[a-z][a-z0-9]*(_[a-zA-Z0-9]+)*$")  # snake_case; unit suffixes keep their case (_W, _kWh)
META_KEYS = {"lapsim_version", "event", "car", "car_sha256", "car_file", "parameters", "track", "summary", "notes"}


def _run(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def test_every_event_has_contract_arguments():
    assert set(ARGS) == set(EVENTS), "add the new event's arguments to ARGS"


@pytest.mark.parametrize("event", sorted(EVENTS))
def test_event_contract(event, tmp_path, capsys):
    from lapsim.results.io import read_result

    extra, _ = ARGS[event]
    out_file = tmp_path / f"{event}.parquet"
    code, out, err = _run(capsys, ["run", event, "fst05e", *extra, "--json", "--out", str(out_file)])
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == 1, out
    summary = json.loads(lines[0])
    assert summary["event"] == event and summary["car"] == "fst05e"
    assert isinstance(summary["time_s"], float) and math.isfinite(summary["time_s"]) and summary["time_s"] > 0
    for key, value in summary.items():
        assert KEY.match(key), key
        assert value is None or isinstance(value, (str, bool, int, float)), (key, value)
        if isinstance(value, float):
            assert math.isfinite(value), (key, value)

    trace, meta = read_result(out_file)
    assert META_KEYS <= set(meta), META_KEYS - set(meta)
    assert meta["event"] == event and meta["car"] == "fst05e"
    assert meta["summary"] == summary
    assert meta["parameters"]["name"] == "fst05e" and len(meta["car_sha256"]) == 64
    assert len(trace) > 0
    assert all(KEY.match(str(c)) for c in trace.columns), list(trace.columns)
    # a time or distance axis; the skid pad's trace is one steady state per direction
    assert {"t_s", "s_m"} & set(trace.columns) or event == "skidpad" and list(trace["direction"]) == ["right", "left"]


@pytest.mark.parametrize("event", sorted(EVENTS))
def test_event_refuses_an_option_it_does_not_take(event, capsys):
    extra, foreign = ARGS[event]
    code, out, err = _run(capsys, ["run", event, "fst05e", *extra, foreign, _VALUE.get(foreign, ""),
                                   "--no-write"] if foreign in _VALUE else
                          ["run", event, "fst05e", *extra, foreign, "--no-write"])
    assert code == 2, (out, err)
    assert len(err.strip().splitlines()) == 1 and foreign in err, err


@pytest.mark.parametrize("event", sorted(EVENTS))
def test_event_misspelt_key_is_one_line(event, capsys):
    extra, _ = ARGS[event]
    code, out, err = _run(capsys, ["run", event, "fst05e", *extra, "--set", "aero.cl_aa=3.0", "--no-write"])
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "aero.cl_aa" in err and "did you mean" in err, err
