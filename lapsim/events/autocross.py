"""Autocross (FSAE D.11): one run of the open course from rest, point-mass map tracking with the car's GGV.

The bundled course ``tracks/autocross.toml`` is the default (``--track`` for another).  Same solver, summary and
trace as :mod:`lapsim.events.lap` (``time_s`` = the run time from the standing start to the finish).  On a closed
track the ``standing_start`` option times a first lap from rest; without it the flying lap.
"""

from __future__ import annotations

from lapsim.events.lap import OPTIONS, require_circuit, solve_circuit, solve_many

DEFAULT_TRACK = "autocross"


def solve(car, track, options):
    """Autocross event (see the module docstring)."""
    from lapsim.events import reject_options

    reject_options("autocross", options, OPTIONS)
    circuit = require_circuit("autocross", track)
    return solve_circuit(car, circuit, "autocross", standing_start=options.get("standing_start"),
                         line=options.get("line"), grid=options.get("ggv"))


def solve_batch(cars, track, options):
    """:func:`solve` for the variants of a sweep chunk (GGVs of the chunk together, the track shared; each row
    equals its single solve: :func:`lapsim.events.lap.solve_many`)."""
    from lapsim.events import reject_options

    reject_options("autocross", options, OPTIONS)
    circuit = require_circuit("autocross", track)
    return solve_many(lambda car, ggv: solve_circuit(car, circuit, "autocross",
                                                     standing_start=options.get("standing_start"),
                                                     line=options.get("line"), ggv=ggv), cars, options.get("ggv"))
