"""The track objects :func:`lapsim.track.load_track` returns.

Three kinds, one frozen dataclass each:

* :class:`AccelerationTrack` -- a straight of ``length`` metres, started at rest ``staging`` metres behind the
  start line (FSAE D.9).
* :class:`SkidpadTrack` -- the FS/FSAE figure of eight, reduced to the radius of the driven line (FSAE D.10).
* :class:`Circuit` -- an open or closed path given as arrays over arc length ``s`` (autocross, endurance, any
  lap).  Conventions: ISO 8855 ground axes (x forward at s = 0, y to the left, z up); heading is the angle of the
  path tangent from +x, counter-clockwise positive; **curvature is signed, left turn positive** (kappa = dheading/ds).

Node/interval layout of a :class:`Circuit`: ``n`` nodes ``s[0] = 0 < s[1] < ... < s[n-1] = length`` and ``n - 1``
mesh intervals between them.  A closed circuit repeats its first point as its last node (``x[-1] == x[0]``), so open
and closed circuits share one layout and a solver reads "closed" as the periodic condition v[n-1] = v[0].
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Union

import numpy as np


def _with_digest(meta: dict, arrays=()) -> dict:
    """``meta`` plus ``sha256``: a digest of what the track is -- its description without the file ``path`` and
    the bytes of its geometry ``arrays`` -- so that two results on the same track compare as such wherever the
    file lies (``lapsim compare`` names a track change only where the digests differ)."""
    h = hashlib.sha256(json.dumps({k: v for k, v in meta.items() if k != "path"}, sort_keys=True,
                                  default=str).encode())
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return {**meta, "sha256": h.hexdigest()}


def frozen_array(a) -> np.ndarray:
    """A read-only float copy of ``a`` (the arrays of a frozen track)."""
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class AccelerationTrack:
    """Straight-line acceleration event (FSAE D.9).

    The car starts at rest with its foremost point ``staging`` behind the start line; timing runs from the start
    line over ``length``.  A simulated run therefore starts at s = 0 at rest and times s in [staging, staging + length].
    """

    #: Display name.
    name: str
    #: Timed distance, start line to finish line [m].
    length: float = 75.0
    #: Distance from the car's rest position to the start line [m].
    staging: float = 0.3
    #: File the track was loaded from (None for a track built in code).
    path: Path | None = None

    kind = "acceleration"

    def as_circuit(self, mesh: float = 0.5) -> "Circuit":
        """The run as an open straight of ``staging + length`` from rest (timed part: s >= staging)."""
        return _straight_or_circle(self.name, self.staging + self.length, None, mesh, standing=True, path=self.path)

    def as_metadata(self) -> dict:
        """JSON-ready description for result metadata."""
        return _with_digest({"kind": self.kind, "name": self.name, "length_m": self.length,
                             "staging_m": self.staging, "path": None if self.path is None else str(self.path)})


@dataclass(frozen=True)
class SkidpadTrack:
    """Skid pad figure of eight (FSAE D.10), reduced to the driven radius.

    ``radius`` is the radius of the path of the car's centre of gravity.  The default 9.125 m is the lane
    centreline (inner circle 15.25 m diameter, outer 21.25 m: the lane runs from r = 7.625 m to 10.625 m); a driver
    hugging the inner cones runs a tighter line, e.g. 8.5-9.0 m, which a track file sets with ``radius``.
    Timing: (right timed lap + left timed lap) / 2, one lap = 2*pi*radius.
    """

    #: Display name.
    name: str
    #: Radius of the driven path (CG) [m].
    radius: float = 9.125
    #: File the track was loaded from.
    path: Path | None = None

    kind = "skidpad"

    def as_circuit(self, mesh: float = 0.5, direction: str = "right") -> "Circuit":
        """One closed lap on the driven radius (``direction`` "right" or "left"), for a flying-lap solver."""
        return _straight_or_circle(self.name, None, (self.radius, direction), mesh, standing=False, path=self.path)

    @property
    def lap_length(self) -> float:
        """Length of one timed lap on the driven radius [m]."""
        return 2.0 * np.pi * self.radius

    def as_metadata(self) -> dict:
        """JSON-ready description for result metadata."""
        return _with_digest({"kind": self.kind, "name": self.name, "radius_m": self.radius,
                             "path": None if self.path is None else str(self.path)})


@dataclass(frozen=True, eq=False)
class Circuit:
    """An open or closed path sampled over arc length (see the module docstring for the layout).

    Array fields are read-only numpy arrays; per-node arrays have shape ``(n,)``, per-interval arrays ``(n-1,)``.
    """

    #: Display name.
    name: str
    #: True for a closed lap (last node == first node), False for an open course (start != finish).
    closed: bool
    #: Target mesh spacing the track was sampled with [m] (actual spacing: ``np.diff(s)``).
    mesh: float
    #: Arc length of each node [m], s[0] = 0, strictly increasing.
    s: np.ndarray
    #: Node positions [m] (ISO ground axes).
    x: np.ndarray
    y: np.ndarray
    #: Tangent angle from +x, counter-clockwise positive, unwrapped (continuous) [rad].
    heading: np.ndarray
    #: Signed curvature at each node [1/m] (left positive).  At a segment boundary this is the mean of the two
    #: one-sided values; use :attr:`curvature_interval` for the dynamics.
    curvature_node: np.ndarray
    #: Signed curvature of each mesh interval [1/m], shape (n-1,).  Segment tracks: the exact curvature of the
    #: segment the interval lies in (one-sided at segment boundaries).  Measured tracks: the mean of the node values.
    curvature_interval: np.ndarray
    #: Distance from the path to the left / right track edge [m] (NaN when the file gives no width).
    width_left: np.ndarray
    width_right: np.ndarray
    #: Height of the road at each node [m] (0 when not given).
    elevation: np.ndarray
    #: Bank angle at each node [rad]; positive when the road's right edge is higher than its left, i.e. a bank
    #: that helps a left (positive-curvature) turn.  0 when not given.
    banking: np.ndarray
    #: Grip factor at each node (multiplies the car's friction; 1 = the car file's tires as they are).
    grip: np.ndarray
    #: Sector boundaries [m], strictly inside (0, length); empty when the track defines no sectors.
    sectors: tuple[float, ...] = ()
    #: Laps in the event (1 for a single lap or an open course; endurance ~22).
    laps: int = 1
    #: Driver stints (FSAE endurance: 2, one driver change).
    stints: int = 1
    #: 1-based laps excluded from the scored time (FSAE D.12.13.1: the driver-change lap).
    excluded_laps: tuple[int, ...] = ()
    #: Whether the (first) lap starts at rest.  Open courses: True by default; closed laps: False (flying lap).
    standing_start: bool = False
    #: Geometry source: "segments", "centreline-csv", "cones-yaml", "cones-csv", or "arrays" (built in code).
    source: str = "arrays"
    #: File the track was loaded from.
    path: Path | None = None
    #: Free-form extra data (e.g. the cone positions of a cone map), for plots.
    extras: dict = field(default_factory=dict)

    kind = "circuit"

    @property
    def length(self) -> float:
        """Total path length [m]."""
        return float(self.s[-1])

    @property
    def ds(self) -> np.ndarray:
        """Mesh interval lengths [m], shape (n-1,)."""
        return np.diff(self.s)

    @property
    def n(self) -> int:
        """Number of nodes."""
        return int(self.s.size)

    def as_metadata(self) -> dict:
        """JSON-ready description for result metadata (scalars and short lists only)."""
        meta = {"kind": "closed" if self.closed else "open", "name": self.name, "length_m": self.length,
                "mesh_m": self.mesh, "nodes": self.n, "source": self.source, "laps": self.laps,
                "stints": self.stints, "excluded_laps": list(self.excluded_laps),
                "standing_start": self.standing_start, "sectors_m": list(self.sectors),
                "path": None if self.path is None else str(self.path)}
        return _with_digest(meta, (self.s, self.x, self.y, self.curvature_interval, self.width_left,
                                   self.width_right, self.elevation, self.banking, self.grip))

    def mirrored(self) -> "Circuit":
        """The same track reflected in the x axis: left turns become right turns, left/right widths swap."""
        extras = dict(self.extras)
        if "cones_left" in extras or "cones_right" in extras:
            flip = lambda c: np.asarray(c, dtype=float) * np.array([1.0, -1.0])  # noqa: E731
            extras["cones_left"], extras["cones_right"] = (flip(extras.get("cones_right", np.empty((0, 2)))),
                                                          flip(extras.get("cones_left", np.empty((0, 2)))))
        return replace(self, y=frozen_array(-self.y), heading=frozen_array(-self.heading),
                       curvature_node=frozen_array(-self.curvature_node),
                       curvature_interval=frozen_array(-self.curvature_interval),
                       width_left=self.width_right, width_right=self.width_left,
                       banking=frozen_array(-self.banking), name=f"{self.name} (mirrored)", extras=extras)


def make_circuit(name: str, closed: bool, mesh: float, s, x, y, heading, curvature_node, curvature_interval,
                 width_left=None, width_right=None, elevation=None, banking=None, grip=None, **kwargs) -> Circuit:
    """Build a :class:`Circuit` from array-likes, filling absent channels (NaN widths, flat, unbanked, grip 1)."""
    s = frozen_array(s)
    n = s.size
    if n < 2:
        raise ValueError("a circuit needs at least two nodes")
    if curvature_interval is None:
        k = np.asarray(curvature_node, dtype=float)
        curvature_interval = 0.5 * (k[1:] + k[:-1])

    def node(a, fill):
        return frozen_array(np.full(n, fill) if a is None else np.broadcast_to(np.asarray(a, dtype=float), (n,)))

    return Circuit(name=name, closed=bool(closed), mesh=float(mesh), s=s, x=node(x, 0.0), y=node(y, 0.0),
                   heading=node(heading, 0.0), curvature_node=node(curvature_node, 0.0),
                   curvature_interval=frozen_array(np.broadcast_to(np.asarray(curvature_interval, float), (n - 1,))),
                   width_left=node(width_left, np.nan), width_right=node(width_right, np.nan),
                   elevation=node(elevation, 0.0), banking=node(banking, 0.0), grip=node(grip, 1.0), **kwargs)


def _straight_or_circle(name, length, circle, mesh, standing, path) -> "Circuit":
    from lapsim.track.segments import Segment, sample_segments

    if circle is None:
        seg, closed = Segment(length, 0.0), False
    else:
        radius, direction = circle
        sign = {"left": 1.0, "right": -1.0}[direction]
        seg, closed = Segment(2.0 * np.pi * radius, sign / radius), True
    g = sample_segments([seg], mesh, closed)
    x, y = g.x.copy(), g.y.copy()
    if closed:
        x[-1], y[-1] = x[0], y[0]
    return make_circuit(name, closed, mesh, g.s, x, y, g.heading, g.curvature_node, g.curvature_interval,
                        standing_start=standing, source="segments", path=path)


#: Any object :func:`lapsim.track.load_track` returns.
Track = Union[AccelerationTrack, SkidpadTrack, Circuit]
