"""Steering: steering-wheel angle -> the four road-wheel angles (rad), wheel order FL, FR, RL, RR.

δ_ref = δ_SW / ``steering.ratio`` is the mean front road-wheel angle; the front wheels follow the Ackermann blend of
the steady-state model (its trim kernel, ``lapsim.solvers.trim_jit``; docs/physics-cornering.md)::

    δ_L,full = atan2(l·tan δ, l − (t_f/2)·tan δ),  δ_R,full = atan2(l·tan δ, l + (t_f/2)·tan δ)
    δ_i = δ + A·(δ_i,full − δ)         A = steering.ackermann (0 parallel, 1 full Ackermann)

plus the static toe (toe-in positive steers the left wheel to the right); the rear wheels carry their toe only
(seed 000 §4.7.1: rear steer fixed at 0).  The same formula as the steady-state trim, so a transient run and the
trim see the same wheel angles for the same steering-wheel angle.  Vectorised: ``delta_sw`` of any shape gives
(4, *shape).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Steering:
    """Steering geometry of one car."""

    ratio: float        #: steering-wheel angle / mean front road-wheel angle
    ackermann: float    #: Ackermann share A
    wheelbase: float    #: m
    half_track: float   #: front track / 2, m
    toe: np.ndarray     #: (4, 1) static toe as a steer angle, rad

    def road_wheel(self, delta_ref):
        """(4, *shape) road-wheel angles for the mean front road-wheel angle ``delta_ref`` (rad)."""
        d = np.asarray(delta_ref, dtype=float)
        t = np.tan(d)
        l, h = self.wheelbase, self.half_track
        A = self.ackermann
        if A == 0.0:
            dl = dr = d
        else:
            dl = d + A * (np.arctan2(l * t, l - h * t) - d)
            dr = d + A * (np.arctan2(l * t, l + h * t) - d)
        out = np.empty((4,) + d.shape)
        out[0], out[1], out[2:] = dl, dr, 0.0
        out += self.toe.reshape((4,) + (1,) * d.ndim)
        return out

    def from_wheel(self, delta_sw):
        """(4, *shape) road-wheel angles for the steering-wheel angle ``delta_sw`` (rad)."""
        return self.road_wheel(np.asarray(delta_sw, dtype=float) / self.ratio)


def steering(car) -> Steering:
    """The :class:`Steering` of ``car`` (``[steering]`` ratio/ackermann; defaults 5 and 0 when the table is absent)."""
    st = getattr(car, "steering", None)
    ratio = float(getattr(st, "ratio", None) or 5.0)
    ack = float(getattr(st, "ackermann", None) or 0.0)
    susp = car.suspension
    tfd, trd = math.radians(susp.toe_front_deg), math.radians(susp.toe_rear_deg)
    toe = np.array([-tfd, tfd, -trd, trd])[:, None]
    return Steering(ratio=ratio, ackermann=ack, wheelbase=float(car.geometry.wheelbase),
                    half_track=float(car.geometry.track_front) / 2.0, toe=toe)
