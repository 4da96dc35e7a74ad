"""``load_track(ref)``: read a track/event TOML file into a :mod:`lapsim.track.types` object.

Every problem is an :class:`lapsim.errors.InputError` naming the file, the key path, what is wrong and what is
allowed.  The keys are documented in ``docs/track-file.md``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from lapsim.bundled import resolve
from lapsim.errors import InputError
from lapsim.track._schema import Table
from lapsim.track.types import AccelerationTrack, SkidpadTrack, Track

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: Allowed values of the top-level ``kind`` key.
KINDS = ("acceleration", "skidpad", "open", "closed")

#: Skid pad lane (FSAE D.10): inner circle 15.25 m diameter, outer 21.25 m.
SKIDPAD_LANE_INNER_RADIUS = 7.625
SKIDPAD_LANE_OUTER_RADIUS = 10.625


def load_track(ref: str | Path, *, mesh: float | None = None) -> Track:
    """Load a track file: ``ref`` is a path, or the bare name of a bundled track (``"skidpad"``).

    A geometry file (``.csv``/``.txt``: TUM racetrack or centreline CSV, cone CSV; ``.yaml``/``.yml``: cone map) is
    a track by itself: :func:`geometry_track_table` (all other keys at their defaults).

    ``mesh`` [m] overrides the file's ``mesh`` (open/closed tracks only; ignored for the other kinds).
    Returns an :class:`AccelerationTrack`, :class:`SkidpadTrack` or :class:`Circuit`.
    """
    from lapsim.config.toml import read_text

    from lapsim.track import formats

    path = resolve(ref, "tracks")
    if path.suffix.lower() in formats.GEOMETRY_SUFFIXES:
        return track_from_dict(geometry_track_table(path), path=path, mesh=mesh)
    text = read_text(path, "track file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"not valid TOML: {err}", file=str(path)) from None
    return track_from_dict(data, path=path, mesh=mesh)


def track_from_dict(data: dict, path: Path | None = None, *, mesh: float | None = None) -> Track:
    """Build a track from an already-parsed TOML mapping (``path`` locates relative ``file`` keys and errors)."""
    table = Table(data, path)
    kind = table.string("kind", required=True, choices=KINDS)
    name = table.string("name", default=Path(path).stem if path is not None else kind)
    if kind == "acceleration":
        table.check_keys(("kind", "name", "length", "staging"))
        return AccelerationTrack(
            name=name,
            length=table.number("length", 75.0, lo=0.0, hi=1000.0, lo_open=True, unit="m"),
            staging=table.number("staging", 0.3, lo=0.0, hi=10.0, unit="m"),
            path=path)
    if kind == "skidpad":
        table.check_keys(("kind", "name", "radius"))
        return SkidpadTrack(
            name=name,
            radius=table.number("radius", 9.125, lo=SKIDPAD_LANE_INNER_RADIUS, hi=SKIDPAD_LANE_OUTER_RADIUS,
                                unit="m",
                                hint=" (the skid pad lane, FSAE D.10)"),
            path=path)
    from lapsim.track.circuit import circuit_from_table

    return circuit_from_table(table, name=name, closed=(kind == "closed"), path=path, mesh_override=mesh)


def geometry_track_table(path: Path) -> dict:
    """The track table of a geometry file given directly as the track: format from the suffix and header
    (:func:`~lapsim.track.formats.infer_format`), ``kind = "closed"`` when the path closes
    (:func:`~lapsim.track.formats.path_closes`; for a cone map the blue row chained from the start), else
    ``"open"``.  (Here, not in ``formats``: it needs the cone ordering of :mod:`lapsim.track.cones`, which reads
    ``formats``' types.)"""
    import numpy as np

    from lapsim.track import formats
    from lapsim.track.cones import order_row, start_point

    path = Path(path)
    try:
        fmt = formats.infer_format(path)
    except InputError as err:
        raise InputError(f"{err.message.split(';')[0]}: expected a centreline CSV ('# x_m,y_m,w_tr_right_m,"
                         "w_tr_left_m' or x,y rows), a cone CSV (tag,x,y rows) or a cone-map YAML; or write a "
                         "track TOML file with file and format", file=str(path)) from None
    if fmt == "centreline-csv":
        line = formats.read_centreline_csv(path)
        closed = formats.path_closes(np.column_stack((line.x, line.y)))
    else:
        cmap = formats.read_cones_yaml(path) if fmt == "cones-yaml" else formats.read_cones_csv(path)
        closed = len(cmap.left) >= 3 and formats.path_closes(order_row(cmap.left, start_point(cmap)[0], True))
    return {"kind": "closed" if closed else "open", "file": path.name, "format": fmt}
