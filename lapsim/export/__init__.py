"""Export results for data-analysis tools: MoTeC-style CSV (i2 / Pi Toolbox import), plain CSV, JSON.

* :func:`resample` -- a trace on a uniform time base at ``rate`` Hz (at most :data:`MAX_RATE` Hz and
  :data:`MAX_SAMPLES` samples): numeric channels linearly interpolated, discrete channels (gear, integer and
  boolean columns) held at their last value (zero-order hold), text channels held likewise.  The trace's last
  sample (the finish) is always kept: the last interval may be shorter than 1/rate.
* :func:`motec_csv_text` / :func:`csv_text` / :func:`json_text` -- the file contents (deterministic: no dates).
* :func:`export_result` -- write one of the formats atomically (temporary file + rename).

Channel names and units come from the unit-suffixed trace columns (``v_mps`` -> ``v`` [m/s]); see
:func:`channel_unit`.  In the MoTeC file ``Throttle Pos`` is in % (0-100; the trace's ``throttle`` is 0-1),
``Distance`` is the distance travelled (non-decreasing: a trace whose ``s_m`` decreases, such as braking's distance
to the stop, is exported as the cumulative |Δs| from 0), and ``Beacon Markers`` lists the time at the end of every
lap (multi-lap runs, from the ``lap`` column; lap and autocross: the finish).
"""

from __future__ import annotations

FORMATS = ("motec-csv", "csv", "json")
#: --out suffixes of each format.
SUFFIXES = {"motec-csv": (".csv",), "csv": (".csv",), "json": (".json",)}
#: Default sample rate of the MoTeC export [Hz].
DEFAULT_RATE = 50.0
#: Largest --rate [Hz] (a data logger's rate; the solvers' own samples are far coarser).
MAX_RATE = 1000.0
#: Largest number of resampled rows (about 0.1-1 GB of text; an endurance run of ~1500 s allows ~660 Hz).
MAX_SAMPLES = 1_000_000
#: Columns always held (zero-order hold) rather than interpolated.
HELD = ("gear", "shifting", "lap", "stint", "limit", "mode", "direction", "sector")

#: Column suffix -> (MoTeC unit string).  Longest suffixes first.
_SUFFIX_UNITS = (
    ("_mps2", "m/s/s"), ("_radps", "rad/s"), ("_degps", "deg/s"), ("_mps", "m/s"), ("_kph", "km/h"),
    ("_kWh", "kWh"), ("_Nm", "N.m"), ("_pct", "%"), ("_deg", "deg"), ("_rad", "rad"), ("_kg", "kg"),
    ("_W", "W"), ("_N", "N"), ("_V", "V"), ("_A", "A"), ("_C", "C"), ("_s", "s"), ("_m", "m"), ("_g", "G"),
)
#: Bare columns with a known unit.
_BARE_UNITS = {"rpm": "rpm", "throttle": "ratio", "kappa": "ratio"}
#: Channels the MoTeC export scales: column -> (factor, unit).  Throttle Pos is a percentage in i2.
_MOTEC_SCALE = {"throttle": (100.0, "%")}
#: Well-known channels under the names i2 / Pi Toolbox users expect.
#: (Other channels keep the trace's name without the unit suffix; i2 converts units by the units row.)
_MOTEC_NAMES = {"t_s": "Time", "s_m": "Distance", "v_mps": "Ground Speed", "gear": "Gear", "rpm": "Engine RPM",
                "throttle": "Throttle Pos", "steer_deg": "Steered Angle"}


def channel_unit(column: str) -> tuple[str, str]:
    """(channel name without the unit suffix, unit) of a trace column."""
    if column in _BARE_UNITS:
        return column, _BARE_UNITS[column]
    for suffix, unit in _SUFFIX_UNITS:
        if column.endswith(suffix) and len(column) > len(suffix):
            return column[: -len(suffix)], unit
    return column, ""


def _is_held(name, series) -> bool:
    import pandas as pd

    return (name in HELD or pd.api.types.is_bool_dtype(series) or pd.api.types.is_integer_dtype(series)
            or not pd.api.types.is_numeric_dtype(series))


def resample(trace, rate: float, time_column: str = "t_s"):
    """``trace`` on t = t0, t0 + 1/rate, ... <= t_end.  Returns a new DataFrame (same columns, same order)."""
    import numpy as np
    import pandas as pd

    from lapsim.errors import InputError

    if not (rate > 0 and np.isfinite(rate) and rate <= MAX_RATE):
        raise InputError(f"--rate: {rate:g} Hz is not allowed; allowed: 0 < rate <= {MAX_RATE:g} Hz")
    if time_column not in trace.columns:
        raise InputError(f"this result has no time channel ({time_column}): it cannot be resampled in time "
                         "(export it with --format csv or json without --rate)")
    t = trace[time_column].to_numpy(dtype=float)
    if t.size == 0:
        return trace.iloc[:0].copy()
    order = np.argsort(t, kind="stable")
    t = t[order]
    src = trace.iloc[order].reset_index(drop=True)
    t0, t1 = float(t[0]), float(t[-1])
    if not (np.isfinite(t0) and np.isfinite(t1)):
        raise InputError(f"the time channel ({time_column}) is not finite: it cannot be resampled")
    if (t1 - t0) * rate + 2 > MAX_SAMPLES:
        raise InputError(f"--rate: {rate:g} Hz gives {(t1 - t0) * rate + 1:.4g} samples over this {t1 - t0:.6g} s "
                         f"result; allowed: at most {MAX_SAMPLES} samples (rate <= "
                         f"{(MAX_SAMPLES - 2) / max(t1 - t0, 1e-12):.4g} Hz here)")
    n = int(np.floor((t1 - t0) * rate + 1e-9)) + 1
    tk = t0 + np.arange(n) / rate
    if t1 - tk[-1] > 1e-9 * max(1.0, abs(t1)):   # keep the last sample (the finish)
        tk = np.append(tk, t1)
    out = {}
    # held channels: the last sample at or before tk
    idx = np.clip(np.searchsorted(t, tk, side="right") - 1, 0, t.size - 1)
    for name in src.columns:
        series = src[name]
        if name == time_column:
            out[name] = tk
        elif _is_held(name, series):
            out[name] = series.to_numpy()[idx]
        else:
            out[name] = _interp_nonstrict(tk, t, series.to_numpy(dtype=float))
    return pd.DataFrame(out, columns=list(src.columns))


def _interp_nonstrict(tk, t, y):
    """Linear interpolation that tolerates repeated times (an instantaneous step: the later sample wins after it)."""
    import numpy as np

    # np.interp needs increasing xp; at a repeated time keep the last sample so a step is taken at that instant
    keep = np.concatenate((np.diff(t) > 0, [True]))
    return np.interp(tk, t[keep], y[keep])


def _fmt(value) -> str:
    import math

    if value is None:
        return ""
    if isinstance(value, (bool,)) or type(value).__name__ == "bool_":
        return "1" if value else "0"
    if isinstance(value, str):
        return value
    try:
        f = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(f):
        return ""
    if f == int(f) and abs(f) < 1e15:
        return str(int(f))
    return f"{f:.9g}"


def _q(text: str) -> str:
    return '"' + str(text).replace('"', "'") + '"'


def motec_channels(trace):
    """The numeric channels of a MoTeC export: [(column, name, unit)], time first, then distance."""
    import pandas as pd

    cols = [c for c in trace.columns
            if pd.api.types.is_numeric_dtype(trace[c]) or pd.api.types.is_bool_dtype(trace[c])]
    cols.sort(key=lambda c: (c != "t_s", c != "s_m"))
    out, used = [], set()
    for c in cols:
        base, unit = channel_unit(c)
        name = _MOTEC_NAMES.get(c, base)
        if name in used:          # ax_mps2 -> "ax", then ax_g keeps its full column name
            name = c
        used.add(name)
        out.append((c, name, unit))
    return out


def motec_distance(data):
    """The MoTeC ``Distance`` channel: ``s_m`` when it never decreases, else the distance travelled (the cumulative
    |Δs| from 0), so it always increases along the run; None without ``s_m``."""
    import numpy as np

    if "s_m" not in data.columns:
        return None
    s = data["s_m"].to_numpy(dtype=float)
    if s.size < 2 or not (np.diff(s) < 0).any():
        return s
    return np.concatenate(([0.0], np.cumsum(np.abs(np.diff(s)))))


def beacon_markers(trace, metadata: dict) -> list:
    """Times [s] of the MoTeC beacon markers: the end of every lap (a ``lap`` column: multi-lap runs), or the
    finish of a single lap or autocross; [] otherwise."""
    import numpy as np

    if "t_s" not in trace.columns or not len(trace):
        return []
    t = trace["t_s"].to_numpy(dtype=float)
    if "lap" in trace.columns:
        lap = trace["lap"].to_numpy()
        return [float(np.max(t[lap == k])) for k in dict.fromkeys(lap.tolist())]
    if metadata.get("event") in ("lap", "autocross"):
        return [float(t[-1])]
    return []


def motec_header(metadata: dict, data, rate: float, markers=()) -> list[list[str]]:
    """The header block of a MoTeC i2 CSV file (the layout i2 writes and reads back), as rows of fields."""
    track = metadata.get("track") or {}
    t = data["t_s"].to_numpy(dtype=float) if "t_s" in data.columns and len(data) else [0.0]
    s = motec_distance(data) if len(data) else None
    duration = float(t[-1] - t[0]) if len(t) else 0.0
    comment = f"lapsim {metadata.get('lapsim_version', '')} {metadata.get('event', '')}".strip()
    return [
        ["Format", "MoTeC CSV File", "", "", "Workbook", ""],
        ["Venue", str(track.get("name", "")), "", "", "Worksheet", ""],
        ["Vehicle", str(metadata.get("car", "")), "", "", "Vehicle Desc",
         f"car_sha256 {metadata.get('car_sha256', '')}"],
        ["Driver", "lapsim", "", "", "Engine ID", ""],
        ["Device", "lapsim", "", "", "Date", ""],
        ["Comment", comment, "", "", "Time", ""],
        ["Log Date", "", "", "", "Origin Time", _fmt(float(t[0])), "s"],
        ["Log Time", "", "", "", "Start Time", _fmt(float(t[0])), "s"],
        ["Sample Rate", _fmt(rate), "Hz", "", "End Time", _fmt(float(t[-1])), "s"],
        ["Duration", _fmt(duration), "s", "", "Start Distance", _fmt(float(s[0])) if s is not None else "0", "m"],
        ["Range", "entire outing", "", "", "End Distance", _fmt(float(s[-1])) if s is not None else "0", "m"],
        ["Beacon Markers", *[_fmt(m) for m in markers]] if markers else ["Beacon Markers", ""],
    ]


def motec_csv_text(trace, metadata: dict, rate: float = DEFAULT_RATE) -> str:
    """MoTeC-style CSV: header block, blank rows, channel-name row, units row, blank rows, data at ``rate`` Hz."""
    data = resample(trace, rate)
    chans = motec_channels(data)
    lines = [",".join(_q(f) for f in row) for row in motec_header(metadata, data, rate,
                                                                  beacon_markers(trace, metadata))]
    lines += ["", ""]
    lines.append(",".join(_q(name) for _, name, _ in chans))
    lines.append(",".join(_q(_MOTEC_SCALE.get(c, (1.0, unit))[1]) for c, _, unit in chans))
    lines += ["", ""]
    arrays = []
    for c, _, _ in chans:
        if c == "s_m":
            arrays.append(motec_distance(data))
        elif c in _MOTEC_SCALE:
            arrays.append(data[c].to_numpy(dtype=float) * _MOTEC_SCALE[c][0])
        else:
            arrays.append(data[c].to_numpy())
    step = 20000                      # rows formatted at a time (bounds the memory of the per-cell strings)
    for i in range(0, len(data), step):
        columns = [_quoted_column(a[i:i + step]) for a in arrays]
        lines.append("\n".join(",".join(row) for row in zip(*columns)))
    return "\n".join(lines) + "\n"


def _quoted_column(a) -> list:
    """``[_q(_fmt(x)) for x in a]`` for a numeric or boolean column, vectorised (the same text)."""
    import numpy as np

    a = np.asarray(a)
    if a.dtype.kind == "b":
        return np.where(a, '"1"', '"0"').tolist()
    if a.dtype.kind in "iu":
        return [f'"{x}"' for x in a.tolist()]
    if a.dtype.kind != "f":
        return [_q(_fmt(x)) for x in a.tolist()]
    a = a.astype(float)
    finite = np.isfinite(a)
    whole = finite & (np.abs(a) < 1e15)
    whole[whole] = a[whole] == np.trunc(a[whole])
    text = np.full(a.shape, '""', dtype=object)
    if whole.any():
        text[whole] = ['"' + s + '"' for s in a[whole].astype(np.int64).astype(str).tolist()]
    rest = finite & ~whole
    if rest.any():
        text[rest] = ['"' + s + '"' for s in np.char.mod("%.9g", a[rest]).tolist()]
    return text.tolist()


def csv_text(trace, rate: float | None = None) -> str:
    """Plain CSV of the trace (its own columns), resampled when ``rate`` is given."""
    data = trace if rate is None else resample(trace, rate)
    return data.to_csv(index=False, float_format="%.10g", lineterminator="\n")


def json_text(trace, metadata: dict, rate: float | None = None) -> str:
    """JSON: {"metadata", "channels": {column: unit}, "records": [{column: value}, ...]}; NaN -> null."""
    import json
    import math

    data = trace if rate is None else resample(trace, rate)
    records = []
    cols = list(data.columns)
    arrays = [data[c].tolist() for c in cols]
    for i in range(len(data)):
        rec = {}
        for c, a in zip(cols, arrays):
            v = a[i]
            if isinstance(v, float) and not math.isfinite(v):
                v = None
            rec[c] = v
        records.append(rec)
    doc = {"metadata": metadata, "channels": {c: channel_unit(c)[1] for c in cols},
           "rate_hz": rate, "records": records}
    return json.dumps(doc, sort_keys=False, separators=(",", ":"), default=str, allow_nan=False) + "\n"


def export_text(trace, metadata: dict, fmt: str, rate: float | None = None) -> str:
    from lapsim.errors import InputError

    if fmt == "motec-csv":
        if "t_s" not in trace.columns:
            raise InputError(f"motec-csv needs a time channel (t_s) and this {metadata.get('event', '')} result has "
                             "none; use --format csv or json")
        return motec_csv_text(trace, metadata, DEFAULT_RATE if rate is None else rate)
    if fmt == "csv":
        return csv_text(trace, rate)
    if fmt == "json":
        return json_text(trace, metadata, rate)
    raise InputError(f"unknown export format {fmt!r}; allowed: {', '.join(FORMATS)}")


def export_result(trace, metadata: dict, path, fmt: str = "motec-csv", rate: float | None = None):
    """Write ``trace`` in ``fmt`` to ``path`` atomically; returns the Path."""
    from pathlib import Path

    from lapsim.results.io import atomic_write

    text = export_text(trace, metadata, fmt, rate)
    path = Path(path)
    atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8", newline="\n"))
    return path
