"""Autocross (FSAE D.11): one run of the course from rest, point-mass map tracking with the car's GGV.

The bundled course ``tracks/autocross.toml`` is the default (``--track`` for another).  Same solver, summary and
trace as :mod:`lapsim.events.lap` (``time_s`` = the run time from the standing start to the finish).  An autocross
is timed from a standing start on any track (D.11): on a closed track one lap from rest at s = 0 to the finish
line at s = length, crossed at full speed (the run ends there, as on an open course: the speed at the line is
only capped by the cornering limit there, not by the flying lap's).  The ``standing_start`` option is accepted
and changes nothing; ``summary["standing_start"]`` is always true.
"""

from __future__ import annotations

import math

from lapsim.events.lap import OPTIONS, base_line, require_circuit, solve_circuit, solve_many

DEFAULT_TRACK = "autocross"
#: Standing start, free finish (solve_qss's v_end = inf: no cap beyond the cornering limit at the last node).
RUN = {"standing_start": True, "v_end": math.inf}


def solve(car, track, options):
    """Autocross event (see the module docstring)."""
    from lapsim.events import reject_options

    reject_options("autocross", options, OPTIONS)
    circuit = require_circuit("autocross", track)
    return solve_circuit(car, circuit, "autocross", line=options.get("line"), grid=options.get("ggv"), **RUN)


def solve_batch(cars, track, options):
    """:func:`solve` for the variants of a sweep chunk (GGVs of the chunk together, the track shared; each row
    equals its single solve: :func:`lapsim.events.lap.solve_many`)."""
    from lapsim.events import reject_options

    reject_options("autocross", options, OPTIONS)
    circuit = require_circuit("autocross", track)
    return solve_many(lambda car, ggv: solve_circuit(car, circuit, "autocross", line=options.get("line"), ggv=ggv,
                                                     **RUN), cars, options.get("ggv"))


def line_of(car, track, options):
    """The autocross's racing line for ``car`` solved once, for the standing start (None on the centreline;
    :func:`lapsim.events.lap.base_line`)."""
    from lapsim.events import reject_options

    reject_options("autocross", options, OPTIONS)
    circuit = require_circuit("autocross", track)
    return base_line(car, circuit, options.get("line"), standing_start=RUN["standing_start"], grid=options.get("ggv"))
