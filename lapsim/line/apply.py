"""``apply_line``: the one call the lap events make to run on a racing line instead of the centreline."""

from __future__ import annotations

from lapsim.line.config import KINDS, line_settings
from lapsim.line.mincurv import half_track, min_curvature_line


def apply_line(circuit, kind: str | None, car, ggv=None, *, margin: float | None = None,
               regularisation: float | None = None, half_car_width: float | None = None,
               min_time_options: dict | None = None, standing_start: bool | None = None):
    """Return ``(circuit_for_solver, line_info)`` for the racing line ``kind`` on ``circuit``.

    Parameters
    ----------
    circuit : the loaded :class:`lapsim.track.Circuit`.
    kind : "centreline", "min-curvature", "min-time", or None for the track file's ``[line] kind`` (default
        "centreline") -- the CLI's ``--line`` passes its value, None when not given.
    car : the :class:`lapsim.vehicle.car.Car` (its ``geometry.track_front/rear`` give the half width); may be None
        when ``half_car_width`` is given.
    ggv : the GGV envelope the event solves with (needed for "min-time"; used to report the lap times otherwise).
    margin, regularisation : override the track file's ``[line]`` values (None: the file's, else the defaults).
    half_car_width : override half the car's track width [m].
    min_time_options : extra keyword arguments of :func:`lapsim.line.ocp.ocp_line` (``tol``, ``max_iter``).
    standing_start : the start the line is optimised for and timed with (None: ``circuit.standing_start``), as
        :func:`lapsim.solvers.qss.solve_qss`.

    "min-time" is the optimal-control line of :mod:`lapsim.line.ocp` (the optional extra ``lapsim[ocp]``; without
    it an :class:`lapsim.errors.InputError` naming the extra), warm-started from the min-curvature line.

    Returns the circuit to give ``solve_qss`` (the track itself for "centreline") and a JSON-ready dict for the
    result metadata: ``kind``, ``margin_m``, ``regularisation``, iterations/convergence, ``kappa2_integral`` and
    lengths of line and centreline; with a ``ggv`` also ``time_centreline_s`` and ``time_line_s``.  The line's
    per-node offset is in ``circuit_for_solver.extras["line_offset"]`` (and x, y, curvature in the circuit itself)
    for the trace.
    """
    settings = line_settings(circuit)
    kind = settings.kind if kind is None else kind
    if kind not in KINDS:
        raise ValueError(f"unknown line kind {kind!r}; allowed: {', '.join(KINDS)}")
    margin = settings.margin if margin is None else float(margin)
    regularisation = settings.regularisation if regularisation is None else float(regularisation)
    if kind == "centreline":
        return circuit, {"kind": "centreline", "length_m": circuit.length}
    if half_car_width is None:
        if car is None:
            raise ValueError("apply_line needs the car (or half_car_width) for a racing line")
        half_car_width = half_track(car)
    if kind == "min-time":
        if ggv is None:
            raise ValueError("the min-time line needs the GGV envelope (ggv=...)")
        from lapsim.line.ocp import casadi_module, ocp_line

        casadi_module()  # the missing extra is an InputError before any line is computed
    line = min_curvature_line(circuit, half_car_width, margin, regularisation=regularisation)
    if kind == "min-time":
        line = ocp_line(circuit, ggv, half_car_width, margin, standing_start=standing_start, start=line,
                        **(min_time_options or {}))
    info = {k: v for k, v in line.info.items() if not isinstance(v, list)}
    if ggv is not None:
        info.update(line_times(circuit, line.circuit, ggv, standing_start))
    return line.circuit, info


def line_times(circuit, path, ggv, standing_start: bool | None = None) -> dict:
    """``time_centreline_s`` and ``time_line_s``: the QSS times (:func:`lapsim.solvers.qss.solve_qss`) of the
    envelope ``ggv`` on the centreline ``circuit`` and on the line ``path``, for the start ``standing_start``."""
    from lapsim.solvers.qss import solve_qss

    return {"time_centreline_s": solve_qss(circuit, ggv, standing_start=standing_start).time,
            "time_line_s": solve_qss(path, ggv, standing_start=standing_start).time}


def fixed_line(circuit, kind: str | None, car, ggv, *, standing_start: bool | None = None, source: str = "base"):
    """The racing line ``kind`` of ``car`` on ``circuit`` (:func:`apply_line`, the same arguments) solved once, as a
    :class:`lapsim.line.types.FixedLine` other cars can be timed on; None when ``kind`` (or the track file's
    ``[line]``) is the centreline.  ``source`` labels whose line it is ("base": a sweep's base car)."""
    from lapsim.line.types import FixedLine

    settings = line_settings(circuit)
    kind = settings.kind if kind is None else kind
    if kind == "centreline":
        return None
    path, info = apply_line(circuit, kind, car, ggv, standing_start=standing_start)
    return FixedLine(kind=kind, circuit=path, info=info, source=source)
