"""Event solvers.  Each module exposes ``solve(car, track, options: dict) -> Result`` and ``DEFAULT_TRACK``.

``options`` holds only the event options the user gave (``speed_mps``, ``standing_start`` ...); a module
raises :class:`lapsim.errors.InputError` for an option it does not take.  Modules are imported lazily.
"""

from __future__ import annotations

import importlib

#: event name -> module
EVENTS: dict[str, str] = {
    "skidpad": "lapsim.events.skidpad",
    "acceleration": "lapsim.events.acceleration",
    "braking": "lapsim.events.braking",
    "lap": "lapsim.events.lap",
    "autocross": "lapsim.events.autocross",
    "endurance": "lapsim.events.endurance",
    "step-steer": "lapsim.events.step_steer",
    "ramp-steer": "lapsim.events.ramp_steer",
    "manoeuvre": "lapsim.events.manoeuvre",
    "transient-skidpad": "lapsim.events.transient_skidpad",
    "launch": "lapsim.events.launch",
}


def event_module(name: str):
    """Import the module of event ``name``; :class:`InputError` when it is unknown or not available."""
    from lapsim.errors import InputError, did_you_mean

    if name not in EVENTS:
        raise InputError(f"unknown event {name!r}{did_you_mean(name, EVENTS)}; events: {', '.join(EVENTS)}")
    try:
        return importlib.import_module(EVENTS[name])
    except ModuleNotFoundError as err:
        if err.name == EVENTS[name]:
            raise InputError(f"event {name!r} is not implemented in this version of lapsim") from None
        raise


def run_event(name: str, car, track=None, options: dict | None = None):
    """Solve event ``name`` for ``car`` on ``track`` (a track reference or object; None = the event default)."""
    module = event_module(name)
    from lapsim.errors import InputError
    from lapsim.track import load_track

    options = dict(options or {})
    mesh = options.pop("mesh", None)   # a track option: applied when the track is loaded
    if track is None:
        track = module.DEFAULT_TRACK
    if isinstance(track, str) or hasattr(track, "__fspath__"):
        track = load_track(track, mesh=mesh)
    elif mesh is not None:
        raise InputError(f"lapsim run {name}: --mesh needs a track file or name (the track is already built)")
    if mesh is not None and getattr(track, "kind", None) != "circuit":
        raise InputError(f"lapsim run {name}: --mesh is not used by a {getattr(track, 'kind', '?')} track; it "
                         "applies to open and closed tracks (lap, autocross, endurance)")
    result = module.solve(car, track, options)
    result.prepend_notes(car.tire_notes())   # what reading the tire files ignored or doubted, with every result
    return result


#: option name in ``options`` -> the ``lapsim run`` flag that sets it (for error messages)
CLI_FLAGS = {"speed_mps": "--speed/--speed-kph", "standing_start": "--standing-start", "line": "--line",
             "steer_deg": "--steer-deg", "road_wheel_deg": "--road-wheel-deg", "steer_rate_deg": "--steer-rate-deg",
             "inputs": "--inputs", "duration_s": "--duration", "traction_control": "--traction-control",
             "ggv": "--speeds/--levels/--v-min", "mesh": "--mesh", "energy_strategy": "--energy-strategy"}


def reject_options(event: str, options: dict, allowed: tuple = ()) -> None:
    """Raise InputError for options the event does not take (naming the ``lapsim run`` flags it does take)."""
    from lapsim.errors import InputError

    bad = sorted(set(options) - set(allowed))
    if bad:
        opt = ", ".join(CLI_FLAGS.get(b, b) for b in bad)
        takes = [CLI_FLAGS[a] for a in allowed if a in CLI_FLAGS]
        raise InputError(f"lapsim run {event}: {opt} not used by this event"
                         + (f"; it takes {', '.join(takes)}" if takes else "; it takes no event options"))
