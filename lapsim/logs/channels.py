"""lapsim's log channels, the units each may be logged in, and the standard logger names recognised without a map.

Every channel read from a log is stored under a lapsim column name in SI units (ISO 8855 signs: ``ay`` and
``yaw_rate`` positive in a left turn), whatever unit the file used: the unit is always taken from the file (the
units row of a MoTeC/AiM export, ``[unit]``/``(unit)`` in a plain CSV header, the suffix of a lapsim column such
as ``v_mps``) or from the channel map, and converted by the table :data:`UNITS`.  A unit that is not a unit of the
channel's quantity (``km/h`` for a lateral acceleration) is an error, never a guess.

Standard names (case and spacing ignored) come from the exports' own channel lists: MoTeC i2 (``Ground Speed``,
``G Force Lat``/``Long``, ``Steered Angle``, ``Throttle Pos``, ``Engine RPM``, ``Gear``, ``Wheel Speed FL``...,
``GPS Latitude``/``Longitude``, ``Lap Number``), AiM Race Studio (``GPS Speed`` in km/h, ``LateralAcc`` and
``InlineAcc`` in G, ``GPS LatAcc``/``GPS LonAcc``, ``YawRate`` in deg/s, ``RPM``, ``GPS Latitude``), and lapsim's
own export and trace columns (docs/logs.md lists them with the sources).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from lapsim.constants import CORNERS, G


@dataclass(frozen=True)
class Channel:
    key: str          # the name in a channel map and on the command line
    column: str       # lapsim's column (SI, unit suffix)
    quantity: str     # which units are allowed (UNITS)
    meaning: str


_CH = [
    Channel("time", "t_s", "time", "time since the start of the log"),
    Channel("distance", "s_m", "length", "distance travelled"),
    Channel("speed", "v_mps", "speed", "vehicle speed over ground"),
    Channel("ax", "ax_mps2", "acceleration", "longitudinal acceleration (forward > 0)"),
    Channel("ay", "ay_mps2", "acceleration", "lateral acceleration (left > 0, ISO 8855)"),
    Channel("yaw_rate", "yaw_rate_radps", "angular rate", "yaw rate (counter-clockwise from above > 0)"),
    Channel("gps_lat", "lat_deg", "geodetic", "GPS latitude (north > 0)"),
    Channel("gps_lon", "lon_deg", "geodetic", "GPS longitude (east > 0)"),
    Channel("x", "x_m", "length", "position x in a local ground frame"),
    Channel("y", "y_m", "length", "position y in a local ground frame (left of x)"),
    Channel("steer", "steer_deg", "angle", "steering-wheel angle (left > 0)"),
    Channel("body_slip", "beta_deg", "angle", "body slip angle β, the CG velocity's angle from the x axis (left > 0)"),
    Channel("throttle", "throttle", "ratio", "throttle / accelerator pedal position, 0..1"),
    Channel("brake_pressure", "brake_pressure_Pa", "pressure", "brake line pressure (front)"),
    Channel("rpm", "rpm", "rotational speed", "engine / motor speed"),
    Channel("gear", "gear", "count", "engaged gear"),
    Channel("lap", "lap", "count", "lap number (a lap starts where it changes)"),
] + [Channel(f"wheel_speed_{c}", f"wheel_speed_{c}_mps", "speed", f"wheel speed {c.upper()} (as a road speed)")
     for c in CORNERS] + [Channel(f"wheel_load_{c}", f"fz_{c}_N", "force",
                                  f"vertical tire load {c.upper()} (load cell, or from damper travel)")
                          for c in CORNERS] + [
    Channel(f"damper_{c}", f"damper_travel_{c}_m", "length",
            f"damper (spring) travel {c.upper()} from a damper pot, compression > 0, zeroed at the static ride height")
    for c in CORNERS]

CHANNELS: dict[str, Channel] = {c.key: c for c in _CH}
BY_COLUMN: dict[str, Channel] = {c.column: c for c in _CH}

_DEG = math.pi / 180.0
#: unit (normalised: lower case, no spaces, "°" -> "deg") -> (quantity, factor to SI).  "deg" is an angle for
#: steering (kept in degrees: the trace's ``steer_deg``) and a geodetic angle for GPS.
UNITS: dict[str, tuple[str, float]] = {
    "s": ("time", 1.0), "sec": ("time", 1.0), "ms": ("time", 1e-3),
    "m": ("length", 1.0), "mm": ("length", 1e-3), "km": ("length", 1000.0), "ft": ("length", 0.3048), "mi": ("length", 1609.344),
    "m/s": ("speed", 1.0), "mps": ("speed", 1.0), "km/h": ("speed", 1 / 3.6), "kph": ("speed", 1 / 3.6),
    "kmh": ("speed", 1 / 3.6), "km/hr": ("speed", 1 / 3.6), "mph": ("speed", 0.44704), "ft/s": ("speed", 0.3048),
    "m/s/s": ("acceleration", 1.0), "m/s^2": ("acceleration", 1.0), "m/s2": ("acceleration", 1.0),
    "m/s²": ("acceleration", 1.0), "mps2": ("acceleration", 1.0), "g": ("acceleration", G),
    "rad/s": ("angular rate", 1.0), "radps": ("angular rate", 1.0), "deg/s": ("angular rate", _DEG),
    "degps": ("angular rate", _DEG), "dps": ("angular rate", _DEG),
    "deg": ("angle", 1.0), "rad": ("angle", 1 / _DEG),
    "%": ("ratio", 0.01), "ratio": ("ratio", 1.0), "": ("count", 1.0),
    "pa": ("pressure", 1.0), "kpa": ("pressure", 1e3), "mpa": ("pressure", 1e6), "bar": ("pressure", 1e5),
    "psi": ("pressure", 6894.757293168),
    "n": ("force", 1.0), "kn": ("force", 1e3), "lbf": ("force", 4.4482216152605), "kgf": ("force", G),
    "rpm": ("rotational speed", 1.0), "rev/min": ("rotational speed", 1.0), "1/min": ("rotational speed", 1.0),
}
#: quantities a unit string may also stand for: "deg" is a geodetic angle for GPS channels; a count is unitless
#: ("" also allowed as "gear"/"#").
_ALIAS_QUANTITY = {("deg", "geodetic"): 1.0, ("gear", "count"): 1.0, ("#", "count"): 1.0, ("lap", "count"): 1.0}

#: Standard logger names -> channel key (normalised with :func:`normalise_name`).  First match wins per key, in
#: this order (a MoTeC "Ground Speed" before a "GPS Speed" in the same file).
STANDARD_NAMES: dict[str, tuple[str, ...]] = {
    "time": ("Time", "t_s", "t"),
    "distance": ("Distance", "s_m", "Distance on GPS Speed", "Dist"),
    "speed": ("Ground Speed", "Speed", "Vehicle Speed", "GPS Speed", "v_mps", "v", "v_kph"),
    "ax": ("G Force Long", "InlineAcc", "Accel Long", "Long Accel", "GPS LonAcc", "ax_mps2", "ax", "ax_g"),
    "ay": ("G Force Lat", "LateralAcc", "Accel Lat", "Lat Accel", "GPS LatAcc", "ay_mps2", "ay", "ay_g"),
    "yaw_rate": ("Yaw Rate", "YawRate", "Gyro Yaw Rate", "yaw_rate_radps", "yaw_rate_degps", "r"),
    "gps_lat": ("GPS Latitude", "Latitude", "lat_deg", "lat"),
    "gps_lon": ("GPS Longitude", "Longitude", "lon_deg", "lon"),
    "x": ("x_m", "x", "Pos X"),
    "y": ("y_m", "y", "Pos Y"),
    "steer": ("Steered Angle", "Steering Angle", "Steering Wheel Angle", "Steering", "steer_deg",
              "steering_wheel_deg", "steering_wheel"),
    "body_slip": ("Body Slip Angle", "Body Slip", "Vehicle Slip Angle", "Chassis Slip Angle", "beta_deg", "beta"),
    "throttle": ("Throttle Pos", "Throttle Position", "Throttle", "PPS", "TPS", "throttle", "throttle_pct"),
    "brake_pressure": ("Brake Pressure Front", "Brake Pres Front", "Brake Pressure", "Front Brake p",
                       "brake_pressure_Pa", "brake_pressure_bar"),
    "rpm": ("Engine RPM", "Engine Speed", "RPM", "Motor RPM", "rpm"),
    "gear": ("Gear", "gear"),
    "lap": ("Lap Number", "Lap", "lap"),
    **{f"wheel_speed_{c}": (f"Wheel Speed {c.upper()}", f"WheelSpeed {c.upper()}", f"Speed {c.upper()}",
                            f"wheel_speed_{c}_mps") for c in CORNERS},
    **{f"wheel_load_{c}": (f"Wheel Load {c.upper()}", f"Tyre Load {c.upper()}", f"Tire Load {c.upper()}",
                           f"fz_{c}_N", f"fz_{c}") for c in CORNERS},
    **{f"damper_{c}": (f"Damper Pos {c.upper()}", f"Damper {c.upper()}", f"Susp Pos {c.upper()}",
                       f"Shock Pos {c.upper()}", f"damper_travel_{c}_m") for c in CORNERS},
}


def normalise_name(name: str) -> str:
    """Case-, space- and underscore-insensitive form of a channel name: ``"G Force Lat"`` -> ``"gforcelat"``."""
    return re.sub(r"[\s_]+", "", str(name)).lower()


def normalise_unit(unit: str) -> str:
    u = str(unit).strip().replace("°", "deg").replace("º", "deg").replace(" ", "")
    return u if u == "G" else u.lower()


def _standard_index() -> dict[str, tuple[str, int]]:
    out: dict[str, tuple[str, int]] = {}
    for key, names in STANDARD_NAMES.items():
        for rank, name in enumerate(names):
            out.setdefault(normalise_name(name), (key, rank))
    return out


STANDARD_INDEX = _standard_index()


def unit_factor(unit: str, channel: Channel) -> float | None:
    """The factor from ``unit`` to the channel's SI column, or None when ``unit`` is not a unit of its quantity."""
    u = normalise_unit(unit)
    if u == "G":
        u = "g"
    if (u, channel.quantity) in _ALIAS_QUANTITY:
        return _ALIAS_QUANTITY[(u, channel.quantity)]
    hit = UNITS.get(u)
    if hit is None or hit[0] != channel.quantity:
        return None
    return hit[1]


def allowed_units(channel: Channel) -> list[str]:
    units = [u for u, (q, _) in UNITS.items() if q == channel.quantity]
    units += [u for (u, q) in _ALIAS_QUANTITY if q == channel.quantity]
    return [u if u else '""' for u in units]


def suffix_unit(name: str) -> str | None:
    """The unit a lapsim-style column name carries in its suffix (``v_mps`` -> ``m/s``), None without one."""
    from lapsim.export import channel_unit

    for suffix, unit in (("_Pa", "Pa"), ("_bar", "bar")):
        if name.endswith(suffix) and len(name) > len(suffix):
            return unit
    base, unit = channel_unit(name)
    return unit if base != name or name in ("rpm", "throttle") else None
