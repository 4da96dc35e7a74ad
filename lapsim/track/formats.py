"""Readers for the geometry files users already have (formats: ``docs/track-file.md``).

* ``centreline-csv`` -- TUM racetrack-database convention: header ``# x_m,y_m,w_tr_right_m,w_tr_left_m``, one row
  per centreline point, closed tracks not repeating the first point.  Two-column files (x, y) are accepted too.
* ``cones-yaml`` -- FSSIM / FS-Driverless cone map: ``cones_left`` (blue) and ``cones_right`` (yellow) lists of
  ``[x, y]``, optional ``cones_orange``, ``cones_orange_big`` and ``starting_pose_front_wing`` ``[x, y, yaw]``.
* ``cones-csv`` -- rows ``tag,x,y[,...]`` with tag ``blue`` (left), ``yellow`` (right), ``orange``, ``big_orange``;
  an optional header row starting with ``tag``; further columns (variances, ...) are ignored.

Every reader returns plain numpy arrays and raises :class:`InputError` with the file and line of a bad row.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lapsim.errors import InputError

FORMATS = ("centreline-csv", "cones-yaml", "cones-csv")

#: cone-CSV tag -> ConeMap field
CONE_TAGS = {"blue": "left", "yellow": "right", "orange": "orange", "big_orange": "big_orange",
             "orange_big": "big_orange", "big-orange": "big_orange"}


@dataclass(frozen=True)
class Centreline:
    """Centreline points (N,) and the distances to the right/left edges (NaN when the file has none) [m]."""

    x: np.ndarray
    y: np.ndarray
    w_right: np.ndarray
    w_left: np.ndarray


@dataclass(frozen=True)
class ConeMap:
    """Cone positions, each an (N, 2) array [m]; left = blue, right = yellow."""

    left: np.ndarray
    right: np.ndarray
    orange: np.ndarray
    big_orange: np.ndarray
    #: (x, y, yaw [rad]) of the car's front wing at the start, or None.
    start_pose: tuple | None = None


def infer_format(path: Path, key: str = "file") -> str:
    """Format of a geometry file from its extension and, for ``.csv``, its first data line."""
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return "cones-yaml"
    if suffix in (".csv", ".txt"):
        for _, line in _lines(path):
            text = line.strip()
            if not text:
                continue
            if text.startswith("#"):
                if "x_m" in text:
                    return "centreline-csv"
                continue
            first = text.split(",")[0].strip().lower()
            if first in CONE_TAGS or first == "tag":
                return "cones-csv"
            if first.startswith("x"):  # a header row without '#': x_m,y_m,... or x,y
                return "centreline-csv"
            try:
                float(first)
            except ValueError:
                break
            return "centreline-csv"
    raise InputError(f"cannot tell the format of {path.name}; set `format` to one of "
                     f"{', '.join(repr(f) for f in FORMATS)}", key=key)


#: A path closes (a closed track) when its last point is within this many typical (median) point spacings of its
#: first: TUM-style closed centrelines do not repeat the first point, so the closing step is one ordinary spacing.
CLOSURE_SPACINGS = 3.0

#: File suffixes read as a geometry file when given directly as a track (``--track FILE``).
GEOMETRY_SUFFIXES = (".csv", ".txt", ".yaml", ".yml")


def path_closes(points: np.ndarray) -> bool:
    """True when the ordered ``points`` (N, 2) end where they start (see :data:`CLOSURE_SPACINGS`)."""
    steps = np.hypot(*np.diff(points, axis=0).T)
    steps = steps[steps > 1e-9]
    if steps.size == 0:
        return False
    return bool(np.hypot(*(points[-1] - points[0])) <= CLOSURE_SPACINGS * float(np.median(steps)))


def read_centreline_csv(path: Path) -> Centreline:
    """Read a TUM-style centreline CSV (see the module docstring)."""
    rows = []
    ncol = None
    for lineno, raw in _lines(path):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        fields = [f.strip() for f in text.split(",")]
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if not rows and ncol is None and fields[0].lower().startswith("x"):
                continue  # a header row without '#'
            raise InputError(f"expected numbers x_m,y_m[,w_tr_right_m,w_tr_left_m], got {text[:60]!r}",
                             file=str(path), line=lineno) from None
        if len(values) not in (2, 4) or (ncol is not None and len(values) != ncol):
            raise InputError(f"expected {ncol or '2 or 4'} columns (x_m,y_m,w_tr_right_m,w_tr_left_m), "
                             f"got {len(values)}", file=str(path), line=lineno)
        if not np.all(np.isfinite(values)) or (len(values) == 4 and min(values[2:]) < 0):
            raise InputError("values must be finite and widths >= 0", file=str(path), line=lineno)
        ncol = len(values)
        rows.append(values)
    if len(rows) < 4:
        raise InputError(f"needs at least 4 centreline points, found {len(rows)}", file=str(path))
    a = np.array(rows)
    nan = np.full(len(rows), np.nan)
    return Centreline(x=a[:, 0], y=a[:, 1], w_right=a[:, 2] if ncol == 4 else nan,
                      w_left=a[:, 3] if ncol == 4 else nan)


def read_cones_yaml(path: Path) -> ConeMap:
    """Read an FSSIM-style YAML cone map (see the module docstring)."""
    import yaml

    from lapsim.config.toml import read_text

    text = read_text(path, "cone map")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        raise InputError(f"not valid YAML: {getattr(err, 'problem', err)}", file=str(path),
                         line=None if mark is None else mark.line + 1) from None
    if not isinstance(data, dict):
        raise InputError("expected a mapping with cones_left and cones_right", file=str(path))
    allowed = ("cones_left", "cones_right", "cones_orange", "cones_orange_big", "starting_pose_front_wing",
               "starting_pose_cg", "tk_device_distance_x", "tk_device_distance_y")
    from lapsim.errors import did_you_mean

    for key in data:
        if key not in allowed:
            raise InputError(f"unknown key{did_you_mean(str(key), allowed)}; allowed: {', '.join(allowed)}",
                             file=str(path), key=str(key))

    def cones(key, required):
        value = data.get(key)
        if value is None:
            if required:
                raise InputError("missing required list of [x, y] cone positions", file=str(path), key=key)
            return np.empty((0, 2))
        if not isinstance(value, list):
            raise InputError("expected a list of [x, y]", file=str(path), key=key)
        out = []
        for i, item in enumerate(value):
            if (not isinstance(item, (list, tuple)) or len(item) < 2
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in item[:2])):
                raise InputError(f"expected [x, y] numbers, got {item!r}", file=str(path), key=f"{key}[{i}]")
            out.append([float(item[0]), float(item[1])])
        return np.array(out).reshape(-1, 2)

    pose = data.get("starting_pose_front_wing")
    if pose is not None:
        if (not isinstance(pose, list) or len(pose) != 3
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in pose)):
            raise InputError("expected [x, y, yaw_rad]", file=str(path), key="starting_pose_front_wing")
        pose = tuple(float(v) for v in pose)
    return ConeMap(left=cones("cones_left", True), right=cones("cones_right", True),
                   orange=cones("cones_orange", False), big_orange=cones("cones_orange_big", False),
                   start_pose=pose)


def read_cones_csv(path: Path) -> ConeMap:
    """Read a ``tag,x,y`` cone CSV (see the module docstring)."""
    groups: dict[str, list] = {"left": [], "right": [], "orange": [], "big_orange": []}
    for lineno, raw in _lines(path):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        fields = [f.strip() for f in text.split(",")]
        tag = fields[0].lower()
        if tag == "tag":
            continue
        if tag not in CONE_TAGS:
            from lapsim.errors import did_you_mean

            raise InputError(f"unknown cone tag {fields[0]!r}{did_you_mean(tag, CONE_TAGS)}; allowed: blue (left), "
                             "yellow (right), orange, big_orange", file=str(path), line=lineno)
        try:
            x, y = float(fields[1]), float(fields[2])
        except (IndexError, ValueError):
            raise InputError(f"expected tag,x,y, got {text[:60]!r}", file=str(path), line=lineno) from None
        if not (np.isfinite(x) and np.isfinite(y)):
            raise InputError("cone position must be finite", file=str(path), line=lineno)
        groups[CONE_TAGS[tag]].append((x, y))
    arrays = {k: np.array(v, dtype=float).reshape(-1, 2) for k, v in groups.items()}
    return ConeMap(**arrays)


def _lines(path: Path):
    """(line number, line) of a UTF-8 text file (:func:`lapsim.config.toml.read_text`: a BOM is dropped)."""
    from lapsim.config.toml import read_text

    yield from enumerate(read_text(path, "geometry file").splitlines(), start=1)
