"""Read a logged-data file into a :class:`Log`: lapsim channels in SI units on one time base.

Formats (detected from the content, not the suffix; docs/logs.md gives the layouts and their sources):

* ``motec-csv`` -- MoTeC i2 "Export Data" CSV: first row ``"Format","MoTeC CSV File"``, then key/value header rows
  (Venue, Vehicle, Driver, Device, Comment, Log Date, Log Time, Sample Rate, Duration, Range, Beacon Markers;
  a second key/value pair in columns 5-7 on some rows: Origin/Start/End Time, Start/End Distance), blank rows,
  the channel-name row, the units row, blank rows, one row per sample.  ``lapsim export --format motec-csv``
  writes this layout (``Device`` ``lapsim``).
* ``aim-csv`` -- AiM Race Studio CSV: first row ``"Format","AiM CSV File"``, then Session/Venue, Vehicle, Racer,
  Championship, Comment, Date, Time, Sample Rate, Duration, Segment, Beacon Markers, Segment Times, a blank row,
  the channel names, the units, a blank row, the data.  Beacon markers are the times at which each lap (segment)
  ends.
* ``csv`` -- a plain table: a header row of channel names (units as ``Speed [km/h]`` / ``Speed (km/h)``, a lapsim
  suffix such as ``v_mps``, or a units row under the names), comma, semicolon (decimal comma allowed) or tab
  separated; ``#`` comment lines are skipped.  ``lapsim export --format csv`` writes this.
* ``lapsim-result`` -- a lapsim result file (``.parquet``) read with :func:`lapsim.results.read_result`.

Cleaning (each step reported in ``Log.repairs`` or refused with one :class:`~lapsim.errors.InputError` line):
rows without a time are dropped; time that goes backwards is an error (naming the line); rows repeating the
previous time are dropped; a gap in time or an empty run of a channel (a dropout) up to ``max_gap`` seconds is
bridged by linear interpolation (held at the ends of the log), a longer one is an error; GPS fixes at exactly
(0, 0) (no fix yet) are dropouts; a channel with no data at all is ignored.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lapsim.constants import CORNERS
from lapsim.errors import InputError, did_you_mean
from lapsim.logs.channels import (CHANNELS, STANDARD_INDEX, allowed_units, normalise_name, suffix_unit,
                                  unit_factor)

#: Default longest dropout bridged by interpolation [s].
DEFAULT_MAX_GAP = 0.5
FORMAT_NAMES = {"motec-csv": "MoTeC i2 CSV export", "aim-csv": "AiM Race Studio CSV export",
                "csv": "plain CSV", "lapsim-result": "lapsim result file"}


@dataclass
class Log:
    """A cleaned log.  ``channels``: lapsim column (``v_mps``, ``ay_mps2`` ...) -> SI values at ``t``."""

    path: str
    format: str
    producer: str
    meta: dict
    t: np.ndarray
    channels: dict
    sources: dict                       # column -> (name in the log, unit in the log, scale)
    unused: list                        # [(name, unit)] columns not read
    beacons: tuple = ()
    repairs: list = field(default_factory=list)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0

    @property
    def rate_hz(self) -> float:
        dt = np.diff(self.t)
        return float(1.0 / np.median(dt)) if dt.size else 0.0

    def has(self, key: str) -> bool:
        return CHANNELS[key].column in self.channels

    def get(self, key: str) -> np.ndarray:
        return self.channels[CHANNELS[key].column]

    def require(self, keys, purpose: str) -> None:
        """Raise one line naming what ``purpose`` needs when a channel in ``keys`` is missing."""
        missing = [k for k in keys if not self.has(k)]
        if missing:
            raise InputError(f"missing channel{'s' if len(missing) > 1 else ''} {', '.join(missing)}: {purpose}; "
                             f"found: {', '.join(self.found()) or 'none'} (map a team's names with --channels "
                             "MAP.toml, docs/logs.md)", file=self.path)

    def found(self) -> list:
        return [c.key for c in CHANNELS.values() if c.column in self.channels and c.key != "time"]


# --------------------------------------------------------------------------------------------------------------
# Parsing
# --------------------------------------------------------------------------------------------------------------
def _sniff(line: str) -> str:
    counts = {d: 0 for d in (",", ";", "\t")}
    quoted = False
    for ch in line:
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch in counts:
            counts[ch] += 1
    return max(counts, key=lambda d: (counts[d], d == ","))


_NUM = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


def _is_number(cell: str, decimal_comma: bool) -> bool:
    c = cell.strip()
    if decimal_comma:
        c = c.replace(",", ".")
    return bool(_NUM.match(c)) or c.lower() in ("nan", "inf", "-inf")


def _blank(row) -> bool:
    return not any(c.strip() for c in row)


def _split_unit(name: str) -> tuple[str, str | None]:
    m = re.match(r"^(.*?)\s*[\[(]([^\[\]()]*)[\])]\s*$", name)
    if m and m.group(1).strip():
        return m.group(1).strip(), m.group(2).strip()
    return name.strip(), None


def _parse_text(text: str, path: str):
    """-> (format, meta, names, units, rows [(line number, cells)], decimal_comma)."""
    lines = text.splitlines()
    first = next((ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")), None)
    if first is None:
        raise InputError("the file is empty: no header and no data", file=path)
    delim = _sniff(first)
    decimal_comma = delim == ";"
    numbered = [(i + 1, row) for i, row in enumerate(csv.reader(lines, delimiter=delim))]
    head = next(row for _, row in numbered if not _blank(row))
    meta: dict = {}
    if head[0].strip().lower() == "format":
        kind = head[1].strip().lower() if len(head) > 1 else ""
        if "motec" in kind:
            fmt = "motec-csv"
        elif "aim" in kind:
            fmt = "aim-csv"
        else:
            raise InputError(f"header row Format is {head[1] if len(head) > 1 else ''!r}; allowed: \"MoTeC CSV "
                             "File\" (MoTeC i2 export), \"AiM CSV File\" (AiM Race Studio export)", file=path, line=1)
        k = 0
        while k < len(numbered) and not _blank(numbered[k][1]):
            row = [c.strip() for c in numbered[k][1]]
            if row[0]:
                if row[0] in ("Beacon Markers", "Segment Times"):
                    meta[row[0]] = [tok for c in row[1:] for tok in c.split()]
                else:
                    meta[row[0]] = row[1] if len(row) > 1 else ""
            if len(row) > 5 and row[4]:
                meta.setdefault(row[4], row[5])
            k += 1
        body = [(n, r) for n, r in numbered[k:] if not _blank(r)]
        if not body:
            raise InputError("the export has a header block but no channel-name row", file=path)
        names = [c.strip() for c in body[0][1]]
        units_row = body[1][1] if len(body) > 1 else []
        nonnum = [c for c in units_row if c.strip() and not _is_number(c, decimal_comma)]
        if len(body) > 1 and nonnum:
            units = [c.strip() for c in units_row] + [""] * (len(names) - len(units_row))
            data = body[2:]
        else:
            units = [""] * len(names)
            data = body[1:]
        units = [u for u in units[:len(names)]]
        return fmt, meta, names, units, data, decimal_comma
    body = [(n, r) for n, r in numbered if not _blank(r) and not r[0].lstrip().startswith("#")]
    header = [c.strip() for c in body[0][1]]
    if all(_is_number(c, decimal_comma) or not c for c in header):
        raise InputError("no header row: a plain CSV log needs a first row of channel names (e.g. "
                         "\"Time [s]\",\"Speed [km/h]\"); MoTeC/AiM exports start with a \"Format\" row", file=path,
                         line=body[0][0])
    names, units = [], []
    for cell in header:
        n, u = _split_unit(cell)
        names.append(n)
        units.append(u)
    data = body[1:]
    if data:
        cells = data[0][1]
        texty = [c for c in cells if c.strip() and not _is_number(c, decimal_comma)]
        # a units row: text cells and no numbers (a lapsim CSV's text column "limit" has numbers beside it)
        if texty and not any(_is_number(c, decimal_comma) for c in cells if c.strip()):
            units = [(u if u is not None else (cells[i].strip() if i < len(cells) else None))
                     for i, u in enumerate(units)]
            data = data[1:]
    return "csv", meta, names, units, data, decimal_comma


def _column(data, j: int, decimal_comma: bool, name: str, path: str, must_be_numeric: bool):
    """Column j as floats (NaN for empty cells); None when it holds text and need not be numeric."""
    cells = [(row[j].strip() if j < len(row) else "") or "nan" for _, row in data]
    if decimal_comma:
        cells = [c.replace(",", ".") for c in cells]
    try:
        return np.array(cells, dtype=float)
    except ValueError:
        pass
    out = np.full(len(data), np.nan)
    for i, cell in enumerate(cells):   # find the bad cell for the message
        try:
            out[i] = float(cell)
        except ValueError:
            if not must_be_numeric:
                return None
            line, row = data[i]
            raise InputError(f"channel {name!r}: {row[j].strip()!r} is not a number (a channel lapsim reads must "
                             "be numeric; an empty cell is a dropout)", file=path, line=line) from None
    return out


# --------------------------------------------------------------------------------------------------------------
# Channel matching, units
# --------------------------------------------------------------------------------------------------------------
def _match(names: list, channel_map: dict, path: str) -> dict:
    """{channel key: (column index, MapEntry or None)}."""
    chosen: dict = {}
    taken: set = set()
    exact = {n: j for j, n in reversed(list(enumerate(names)))}
    loose = {normalise_name(n): j for j, n in reversed(list(enumerate(names)))}
    for key, entry in (channel_map or {}).items():
        j = exact.get(entry.name, loose.get(normalise_name(entry.name)))
        if j is None:
            raise InputError(f"channel map: channels.{key} = {entry.name!r} is not a channel of this log"
                             f"{did_you_mean(entry.name, names)}; the log has: {', '.join(n for n in names if n)}",
                             file=path)
        chosen[key] = (j, entry)
        taken.add(j)
    best: dict = {}
    for j, n in enumerate(names):
        hit = STANDARD_INDEX.get(normalise_name(n))
        if hit is None or j in taken:
            continue
        key, rank = hit
        if key in chosen:
            continue
        if key not in best or rank < best[key][1]:
            best[key] = (j, rank)
    for key, (j, _) in best.items():
        chosen[key] = (j, None)
    return chosen


def _unit_for(key: str, name: str, file_unit, entry, path: str):
    ch = CHANNELS[key]
    unit = entry.unit if entry is not None and entry.unit is not None else file_unit
    if unit is None or (unit == "" and ch.quantity != "count"):
        unit = suffix_unit(name) if suffix_unit(name) is not None else unit
    if unit is None and ch.quantity == "count":
        unit = ""
    if unit is None or (unit == "" and ch.quantity != "count"):
        raise InputError(f"channel {name!r} ({key}): the log gives no unit; give it in the header (\"{name} "
                         f"[unit]\"), a units row, or a channel map ({key} = {{ name = \"{name}\", unit = \"...\" }}); "
                         f"allowed: {', '.join(allowed_units(ch))}", file=path)
    factor = unit_factor(unit, ch)
    if factor is None:
        raise InputError(f"channel {name!r} ({key}): unit {unit!r} is not a unit of {ch.quantity}; allowed: "
                         f"{', '.join(allowed_units(ch))}", file=path)
    return unit, factor


# --------------------------------------------------------------------------------------------------------------
# Cleaning
# --------------------------------------------------------------------------------------------------------------
def true_runs(mask: np.ndarray):
    """[(start, stop)] of the True runs of a boolean array (stop exclusive)."""
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _fill(t, v, name: str, key: str, max_gap: float, path: str, repairs: list):
    bad = ~np.isfinite(v)
    if not bad.any():
        return v
    good = np.flatnonzero(~bad)
    runs = true_runs(bad)
    longest, where = 0.0, 0.0
    for a, b in runs:
        t0 = t[a - 1] if a > 0 else t[a]
        t1 = t[b] if b < t.size else t[b - 1]
        if t1 - t0 > longest:
            longest, where = t1 - t0, t0
    if longest > max_gap:
        raise InputError(f"channel {name!r} ({key}): no data for {longest:.3g} s from t = {where:.3f} s, a dropout "
                         f"longer than --max-gap {max_gap:g} s (trim the log, or raise --max-gap to interpolate)",
                         file=path)
    out = v.copy()
    out[bad] = np.interp(t[bad], t[good], v[good])   # held at the ends
    repairs.append(f"{name} ({key}): {int(bad.sum())} empty sample{'s' if bad.sum() > 1 else ''} in {len(runs)} "
                   f"dropout{'s' if len(runs) > 1 else ''} (longest {longest:.3g} s at t = {where:.3f} s) filled by "
                   "linear interpolation")
    return out


def _clean_time(t, lines, path: str, max_gap: float, repairs: list):
    """-> index of the rows kept."""
    keep = np.flatnonzero(np.isfinite(t))
    if keep.size < t.size:
        repairs.append(f"{t.size - keep.size} row{'s' if t.size - keep.size > 1 else ''} without a time dropped")
    if keep.size < 2:
        raise InputError(f"needs at least 2 samples with a time, found {keep.size}", file=path)
    tk = t[keep]
    dt = np.diff(tk)
    back = np.flatnonzero(dt < 0)
    if back.size:
        i = back[0] + 1
        raise InputError(f"time goes backwards: t = {tk[i]:.6g} s after {tk[i - 1]:.6g} s; a log must be in time "
                         "order (export one session/outing, without appended runs)", file=path,
                         line=lines[keep[i]])
    dup = np.concatenate(([False], dt == 0))
    if dup.any():
        repairs.append(f"{int(dup.sum())} row{'s' if dup.sum() > 1 else ''} repeating the previous time dropped "
                       f"(first at t = {tk[np.flatnonzero(dup)[0]]:.6g} s)")
        keep, tk = keep[~dup], tk[~dup]
        dt = np.diff(tk)
    med = float(np.median(dt))
    gaps = np.flatnonzero(dt > 2.5 * med)
    if gaps.size:
        g = gaps[np.argmax(dt[gaps])]
        if dt[g] > max_gap:
            raise InputError(f"no samples for {dt[g]:.3g} s from t = {tk[g]:.6g} s, a dropout longer than --max-gap "
                             f"{max_gap:g} s (trim the log, or raise --max-gap to interpolate)", file=path,
                             line=lines[keep[g + 1]])
        repairs.append(f"{gaps.size} gap{'s' if gaps.size > 1 else ''} in time (samples missing; longest "
                       f"{dt[g]:.3g} s at t = {tk[g]:.6g} s, the sample interval is {med:.3g} s): channels are "
                       "interpolated linearly across them")
    return keep


def _number(meta: dict, key: str):
    try:
        value = float(str(meta.get(key, "")).split()[0].replace(",", "."))
    except (ValueError, IndexError):
        return None
    return value if np.isfinite(value) else None


def _beacons(meta: dict, t0: float, t1: float) -> tuple:
    out = []
    for tok in meta.get("Beacon Markers", []):
        try:
            out.append(float(tok.replace(",", ".")))
        except ValueError:
            continue
    return tuple(sorted(b for b in out if t0 < b <= t1 + 1e-6))


# --------------------------------------------------------------------------------------------------------------
def read_log(path, channel_map: dict | None = None, *, max_gap: float = DEFAULT_MAX_GAP) -> Log:
    """Read, match, convert and clean a log file.  ``channel_map``: from :func:`lapsim.logs.chmap.load_channel_map`."""
    path_s = str(path)
    if not (max_gap > 0 and np.isfinite(max_gap)):
        raise InputError(f"--max-gap: {max_gap:g} s is not allowed; allowed: > 0 s")
    p = Path(path)
    if p.suffix.lower() == ".parquet":
        fmt, meta, names, units, columns, lines = _from_result(p)
    else:
        from lapsim.config.toml import read_text

        fmt, meta, names, units, data, dec = _parse_text(read_text(p, "log file"), path_s)
        lines = np.array([n for n, _ in data], dtype=int)
        if not data:
            raise InputError("the log has channel names but no data rows", file=path_s)
        columns = None
    chosen = _match(names, channel_map, path_s)
    used = {j for j, _ in chosen.values()}
    repairs: list = []
    dropped = meta.pop("_dropped", ())
    if dropped:
        repairs.append(f"{', '.join(dropped)}: NaN where the run has no steady-state trim (trim_valid false): "
                       "not read")
    raw: dict = {}
    sources: dict = {}
    for key, (j, entry) in chosen.items():
        name = names[j]
        file_unit = units[j] if j < len(units) else None
        unit, factor = _unit_for(key, name, file_unit, entry, path_s)
        col = columns[j] if columns is not None else _column(data, j, dec, name, path_s, True)
        scale = entry.scale if entry is not None else 1.0
        raw[key] = col * factor * scale
        sources[CHANNELS[key].column] = (name, unit, scale)
    unused = []
    for j, n in enumerate(names):
        if j not in used and n:
            unused.append((n, (units[j] or "") if j < len(units) else ""))

    producer = {"motec-csv": "MoTeC i2", "aim-csv": "AiM Race Studio"}.get(fmt, "")
    if "lapsim" in (str(meta.get("Device", "")) + str(meta.get("Driver", ""))).lower() or fmt == "lapsim-result":
        producer = "lapsim"

    n = len(lines)
    if "time" in raw:
        t = raw.pop("time")
    else:
        rate = _number(meta, "Sample Rate")
        if rate is None or rate <= 0:
            raise InputError("no time channel (Time, t_s) and no Sample Rate in the header to rebuild it from; "
                             "map the time channel with --channels (time = \"...\")", file=path_s)
        start = _number(meta, "Start Time") or 0.0
        t = start + np.arange(n) / rate
        repairs.append(f"no time channel: time rebuilt from the header's Sample Rate {rate:g} Hz")
    keep = _clean_time(t, lines, path_s, max_gap, repairs)
    t = t[keep]
    for key in ("gps_lat", "gps_lon"):
        if key in raw:
            raw[key] = raw[key][keep]
    if "gps_lat" in raw and "gps_lon" in raw:
        nofix = (raw["gps_lat"] == 0) & (raw["gps_lon"] == 0)
        if nofix.any():
            raw["gps_lat"][nofix] = np.nan
            raw["gps_lon"][nofix] = np.nan
            repairs.append(f"{int(nofix.sum())} GPS sample{'s' if nofix.sum() > 1 else ''} at (0, 0) (no fix) "
                           "treated as dropouts")
    channels: dict = {}
    for key, v in raw.items():
        v = v if key in ("gps_lat", "gps_lon") else v[keep]
        col = CHANNELS[key].column
        name = sources[col][0]
        if not np.isfinite(v).any():
            repairs.append(f"{name} ({key}): no data at all: ignored")
            del sources[col]
            continue
        channels[col] = _fill(t, v, name, key, max_gap, path_s, repairs)
    if ("lat_deg" in channels) != ("lon_deg" in channels):
        have = "gps_lat" if "lat_deg" in channels else "gps_lon"
        repairs.append(f"{have} without its partner: GPS position ignored")
        channels.pop("lat_deg", None), channels.pop("lon_deg", None)
    return Log(path=path_s, format=fmt, producer=producer, meta=meta, t=t, channels=channels, sources=sources,
               unused=unused, beacons=_beacons(meta, float(t[0]), float(t[-1])), repairs=repairs)


#: The trace columns of :mod:`lapsim.events.wheels` that are NaN where ``trim_valid`` is false.
_TRIM_COLUMNS = ("steering_wheel_deg", "beta_deg") + tuple(f"alpha_{c}_deg" for c in CORNERS)


def _from_result(p: Path):
    from lapsim.results.io import read_result

    try:
        trace, metadata = read_result(p)
    except FileNotFoundError:
        raise InputError("no such file", file=str(p)) from None
    except Exception as err:  # noqa: BLE001 - any unreadable Parquet file is bad input
        raise InputError(f"not a lapsim result file ({type(err).__name__}: {err})", file=str(p)) from None
    import pandas as pd

    names, units, columns = [], [], []
    # a lap's trim channels are NaN where the run had no steady-state trim (trim_valid false, lapsim.events.wheels):
    # not dropouts of a sensor -- those columns are left out (said in the repairs), the rest of the result is read
    untrimmed = "trim_valid" in trace.columns and not bool(trace["trim_valid"].all())
    dropped = []
    for c in trace.columns:
        if untrimmed and c in _TRIM_COLUMNS and trace[c].isna().any():
            dropped.append(c)
            continue
        if pd.api.types.is_numeric_dtype(trace[c]) and not pd.api.types.is_bool_dtype(trace[c]):
            names.append(c)
            units.append(None)
            columns.append(trace[c].to_numpy(dtype=float))
    meta = {"Beacon Markers": [], "Device": "lapsim", "_dropped": dropped}
    from lapsim.export import beacon_markers

    meta["Beacon Markers"] = [repr(b) for b in beacon_markers(trace, metadata)]
    return "lapsim-result", meta, names, units, columns, np.arange(1, len(trace) + 1)


def log_summary(log: Log, laps=(), method: str = "none") -> dict:
    """JSON-ready description of a log (``lapsim log show --json``)."""
    chans = {}
    for col, (name, unit, scale) in log.sources.items():
        key = next(c.key for c in CHANNELS.values() if c.column == col)
        entry = {"column": col, "name": name, "unit": unit}
        if scale != 1.0:
            entry["scale"] = scale
        chans[key] = entry
    out = {"file": log.path, "format": log.format, "producer": log.producer, "samples": int(log.t.size),
           "duration_s": log.duration, "rate_hz": log.rate_hz, "channels": chans,
           "unused": [f"{n} [{u}]" if u else n for n, u in log.unused], "repairs": list(log.repairs),
           "lap_split": method, "laps": [lap.as_dict() for lap in laps]}
    for key in ("Venue", "Session", "Vehicle", "Driver", "Racer", "Log Date", "Date"):
        if str(log.meta.get(key, "")).strip():
            out.setdefault("venue" if key in ("Venue", "Session") else
                           "driver" if key in ("Driver", "Racer") else
                           "date" if key in ("Log Date", "Date") else "vehicle", str(log.meta[key]).strip())
    return out
