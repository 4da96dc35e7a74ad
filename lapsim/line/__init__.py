"""Racing lines inside the track width: minimum curvature and minimum (QSS lap) time.

Public API::

    min_curvature_line(circuit, half_car_width, margin=0.2, regularisation=1e-9) -> RacingLine
    ocp_line(circuit, ggv, half_car_width, margin=0.2, standing_start=None, start=None) -> RacingLine   # min-time
    min_time_line(circuit, ggv, half_car_width, margin=0.2, start=None, max_evaluations=60) -> RacingLine
    line_to_circuit(circuit, offsets) -> Circuit
    apply_line(circuit, kind, car, ggv=None, margin=None) -> (circuit_for_solver, line_info)
    fixed_line(circuit, kind, car, ggv, standing_start=None) -> FixedLine | None   # solved once, driven by others
    line_settings(track) -> LineSettings          # the track file's [line] table

Method, equations and measurements: ``docs/racing-line.md``.  Modules: :mod:`~lapsim.line.geometry` (offset path,
three-point curvature and its Jacobian), :mod:`~lapsim.line.qp` (sparse box-constrained least squares),
:mod:`~lapsim.line.mincurv` (bounds, the re-linearised iteration), :mod:`~lapsim.line.ocp` (the minimum-time
optimal control, ``--line min-time``; CasADi from the extra ``lapsim[ocp]``), :mod:`~lapsim.line.mintime` (the
earlier lap-time search),
:mod:`~lapsim.line.types` (:class:`RacingLine`, :func:`line_to_circuit`), :mod:`~lapsim.line.config` ([line]),
:mod:`~lapsim.line.apply` (the events' entry point).
"""

from lapsim.line.apply import apply_line, fixed_line, line_times
from lapsim.line.config import KINDS, LineSettings, line_settings, settings_from_dict
from lapsim.line.mincurv import (DEFAULT_MARGIN, DEFAULT_REGULARISATION, half_track, min_curvature_line,
                                 offset_bounds)
from lapsim.line.mintime import min_time_line
from lapsim.line.ocp import ocp_line
from lapsim.line.types import FixedLine, RacingLine, curvature_integral, line_to_circuit

__all__ = ["apply_line", "fixed_line", "line_times", "FixedLine", "KINDS", "LineSettings", "line_settings",
           "settings_from_dict", "DEFAULT_MARGIN", "DEFAULT_REGULARISATION", "half_track", "min_curvature_line",
           "offset_bounds", "min_time_line", "ocp_line", "RacingLine", "curvature_integral", "line_to_circuit"]
