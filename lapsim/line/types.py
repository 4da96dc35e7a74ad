"""The :class:`RacingLine` result and :func:`line_to_circuit`, which turns lateral offsets into a solver-ready path.

The line keeps the centreline's node indices: node i of the line is the centreline's node i moved by ``offset[i]``
along the centreline's left normal.  Its own arc length accumulates the chords c between those points, each
lengthened to the arc of the interval's curvature k through it, c (1 + k^2 c^2 / 24) (exact to O(c^5) on an arc),
so the mesh spacing varies a little (shorter on the inside of a corner, longer outside).  Its node curvature is
the three-point curvature of :mod:`lapsim.line.geometry` -- the quantity the optimiser minimised -- and each
interval carries the mean of its two node values, as for measured tracks.  Every other channel (elevation, banking, grip)
stays with its node; sector boundaries move with the arc length.  The result is a plain
:class:`lapsim.track.Circuit`, so :func:`lapsim.solvers.qss.solve_qss` runs on it unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from lapsim.line import geometry
from lapsim.track.types import Circuit, frozen_array


def full_offsets(circuit, offsets) -> np.ndarray:
    """Offsets at all n nodes from the distinct-node values (a closed circuit repeats the first at the end)."""
    n = np.asarray(offsets, dtype=float)
    if circuit.closed and n.size == circuit.n - 1:
        n = np.append(n, n[0])
    if n.shape != (circuit.n,):
        raise ValueError(f"offsets must have shape ({circuit.n},) (or ({circuit.n - 1},) on a closed circuit), "
                         f"got {n.shape}")
    return n


def line_to_circuit(circuit: Circuit, offsets, *, kind: str = "offset") -> Circuit:
    """The path ``centreline + offsets * left normal`` as a :class:`Circuit` on its own arc length.

    Parameters
    ----------
    circuit : the track (a :class:`Circuit` with widths).
    offsets : (n,) lateral offsets at the nodes [m], left positive (closed circuits: the last equals the first;
        (n-1,) values are accepted and closed).
    kind : label for the circuit's name and ``extras["line_kind"]``.

    Returns a :class:`Circuit` with ``source`` and ``path`` of the track, widths measured from the line
    (``width_left - offset``, ``width_right + offset``), and ``extras`` holding ``line_offset`` (n,),
    ``centreline_s`` (n,) and ``line_kind`` besides the track's own extras.
    """
    n_full = full_offsets(circuit, offsets)
    closed = circuit.closed
    m = geometry.distinct(circuit)
    nrm = geometry.normals(circuit)
    px, py = geometry.offset_points(circuit, n_full[:m], nrm)
    k_node = geometry.node_curvature(px, py, closed)
    if closed:
        px, py, k_node = np.append(px, px[0]), np.append(py, py[0]), np.append(k_node, k_node[0])
    chord = np.hypot(np.diff(px), np.diff(py))
    if np.any(chord <= 0.0) or not np.all(np.isfinite(chord)):
        raise ValueError("the offset path has coincident nodes (offsets beyond the centre of curvature?)")
    k_int = 0.5 * (k_node[1:] + k_node[:-1])
    # arc length of each interval: the arc of curvature k_int over the chord, c (1 + (k c)^2 / 24) to O(c^5)
    s = np.concatenate(([0.0], np.cumsum(chord * (1.0 + (k_int * chord) ** 2 / 24.0))))
    heading = geometry.turning_heading(px, py, closed, float(circuit.heading[0]))
    sectors = tuple(float(v) for v in np.interp(circuit.sectors, circuit.s, s)) if circuit.sectors else ()
    extras = dict(circuit.extras)
    extras.update(line_offset=frozen_array(n_full), centreline_s=circuit.s, line_kind=kind)
    return replace(circuit, name=f"{circuit.name} ({kind} line)", s=frozen_array(s), x=frozen_array(px), y=frozen_array(py),
                   heading=frozen_array(heading), curvature_node=frozen_array(k_node),
                   curvature_interval=frozen_array(k_int),
                   width_left=frozen_array(circuit.width_left - n_full), width_right=frozen_array(circuit.width_right + n_full),
                   sectors=sectors, extras=extras)


def curvature_integral(circuit: Circuit) -> float:
    """Integral of the squared curvature over the path, sum of kappa_interval^2 * ds [1/m]."""
    return float(np.sum(np.asarray(circuit.curvature_interval) ** 2 * np.diff(circuit.s)))


@dataclass(frozen=True, eq=False)
class RacingLine:
    """A racing line on a track: the offsets, the bounds they respected, and the line as a :class:`Circuit`.

    Attribute access falls through to :attr:`circuit`, so a ``RacingLine`` can be passed wherever a circuit is
    read (``solve_qss(line, ggv)``; ``line.x``, ``line.s``, ``line.curvature_interval``, ``line.width_left``).
    """

    #: "centreline", "min-curvature" or "min-time".
    kind: str
    #: The line as a circuit on its own arc length (see :func:`line_to_circuit`).
    circuit: Circuit
    #: The track it was computed on.
    centreline: Circuit
    #: Lateral offset from the centreline at each node [m], left positive, shape (n,).
    offset: np.ndarray
    #: Bounds on the offset [m] (car half-track and margin taken off the widths), shape (n,).
    lower: np.ndarray
    upper: np.ndarray
    #: Outer iterations (min-curvature) or lap-time evaluations (min-time).
    iterations: int = 0
    #: Whether the iteration met its tolerance.
    converged: bool = True
    #: Numbers worth reporting (integral of kappa^2, lengths, times, ...), JSON-ready scalars.
    info: dict = field(default_factory=dict)

    def __getattr__(self, item):
        if item.startswith("__"):
            raise AttributeError(item)
        return getattr(object.__getattribute__(self, "circuit"), item)


@dataclass(frozen=True, eq=False)
class FixedLine:
    """A racing line solved once and driven by other cars: a sweep's ``--line-from base`` (docs/sweeps.md).

    Given as an event's ``line`` option instead of a kind, the lap events time the car on :attr:`circuit` as it
    is (no line solve; :func:`lapsim.events.lap.on_line`).  Picklable: the parent of a sweep solves it once and
    ships it to the workers (local processes or Dask) inside the chunks.
    """

    #: "min-curvature" or "min-time": how the line was solved.
    kind: str
    #: The line as a circuit on its own arc length (:func:`line_to_circuit`; ``extras["line_offset"]``).
    circuit: Circuit
    #: The solve's JSON-ready metadata (:func:`lapsim.line.apply_line`'s info, for the car it was solved for).
    info: dict
    #: Which car's line it is: "base" (the study's car without the variations).
    source: str = "base"

    @property
    def offset(self) -> np.ndarray:
        """The lateral offset from the centreline at each node [m], left positive, shape (n,)."""
        return np.asarray(self.circuit.extras["line_offset"], dtype=float)

    @property
    def sha256(self) -> str:
        """SHA-256 of the offsets (float64, little-endian): equal digests, the same line."""
        import hashlib

        return hashlib.sha256(np.ascontiguousarray(self.offset, dtype="<f8").tobytes()).hexdigest()

    def fits(self, centreline: Circuit) -> bool:
        """Whether the line was solved on ``centreline`` (the same nodes at the same arc lengths)."""
        s = self.circuit.extras.get("centreline_s")
        return s is not None and np.array_equal(np.asarray(s), np.asarray(centreline.s))

    def to_metadata(self) -> dict:
        """``{kind, line_from, sha256, n_nodes, info}`` (JSON-ready; the sweep's metadata and resume digest)."""
        return {"kind": self.kind, "line_from": self.source, "sha256": self.sha256, "n_nodes": int(self.circuit.n),
                "info": {k: v.item() if hasattr(v, "item") else v for k, v in self.info.items()}}
