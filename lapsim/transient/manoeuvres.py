"""Standard manoeuvres: each builds the driver, the initial state, the end time and the stop events.

Angles in the arguments are in degrees; positive = left turn (ISO).  ``steer_deg`` is the steering-wheel angle,
``road_wheel_deg`` the mean front road-wheel angle (give one).  Every constant-speed manoeuvre starts in straight
running at ``speed`` (m/s) and holds the speed with the PI controller (:mod:`lapsim.transient.controllers`).

* :func:`step_steer` (ISO 7401 style): steer ramps from 0 to the final value between ``t_start`` and
  ``t_start + rise`` (default 1.0 s and 0.1 s), then held; run to ``t_start + hold``.
* :func:`ramp_steer` (ISO 4138 constant-speed, continuous slow-ramp method): steer = rate·(t − t_start) after
  ``t_start``; stops when |β| exceeds 15° (spin) or at the end time.
* :func:`sine_steer`: sine with dwell (``dwell = 0``: one full period of sine steer), amplitude, frequency.
* :func:`j_turn`: a step steer at open-loop constant throttle (the straight-running throttle), no speed control.
* :func:`launch`: standing start, full throttle from t = 0, optional traction control; stops at the finish line
  (``staging + length`` from the rest position).
* :func:`skidpad` (seed 000 §4.10.2): straight running at ``speed``, turn-in at ``t_turn``, steer ramped over
  ``ramp`` s (0 = a step) to the steer the steady state needs on ``radius`` at ``speed``, speed held; stops
  when the heading has turned 2π from turn-in ("one circle").
* :func:`from_table`: open-loop input table (:mod:`lapsim.transient.inputs`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lapsim.errors import InputError
from lapsim.transient.controllers import Driver, constant, default_pi_gains
from lapsim.transient.inputs import InputTable, ramp_shape, sine_with_dwell_shape
from lapsim.transient.model import Vehicle
from lapsim.transient.simulate import accel_per_throttle, initial_state


@dataclass
class Manoeuvre:
    name: str
    driver: Driver
    y0: np.ndarray
    t_end: float
    events: list = field(default_factory=list)
    t50: float | None = None         #: time the steer input passes 50 % (step metrics)
    info: dict = field(default_factory=dict)


#: Largest mean front road-wheel angle a manoeuvre may command [deg]: beyond it the tire slip angles leave every
#: tire model's range and the single-track kinematics of the steering (no lock stops) are meaningless.  A
#: steering-wheel angle is bounded by MAX_ROAD_WHEEL_DEG × steering.ratio (225° at the default ratio 5).
MAX_ROAD_WHEEL_DEG = 45.0


def check_road_wheel(peak_deg: float, is_road_wheel: bool, ratio: float, name: str, file=None, key=None) -> None:
    """Refuse a commanded steer whose mean front road-wheel angle exceeds :data:`MAX_ROAD_WHEEL_DEG`
    (``peak_deg``: the largest |angle| commanded, steering wheel unless ``is_road_wheel``)."""
    road = peak_deg if is_road_wheel else peak_deg / ratio
    if not abs(road) <= MAX_ROAD_WHEEL_DEG:
        bound = (f"|{name}| ≤ {MAX_ROAD_WHEEL_DEG:g}° (mean front road-wheel angle)" if is_road_wheel else
                 f"|road-wheel angle| ≤ {MAX_ROAD_WHEEL_DEG:g}°, i.e. |{name}| ≤ {MAX_ROAD_WHEEL_DEG * ratio:g} "
                 f"at steering.ratio {ratio:g}")
        what = "" if is_road_wheel else f" (a mean front road-wheel angle of {road:.4g}°)"
        raise InputError(f"{name} {peak_deg:g}°{what} is physically impossible; allowed: {bound}", file=file,
                         key=key)


def _steer(veh: Vehicle, steer_deg, road_wheel_deg, angle: bool = True):
    """(value rad, is_road_wheel); an ``angle`` (not a rate) is bounded by :func:`check_road_wheel`."""
    if steer_deg is not None and road_wheel_deg is not None:
        raise InputError("give --steer-deg (steering wheel) or --road-wheel-deg, not both")
    if road_wheel_deg is not None:
        if angle:
            check_road_wheel(road_wheel_deg, True, veh.steer.ratio, "--road-wheel-deg")
        return math.radians(road_wheel_deg), True
    if steer_deg is None:
        raise InputError("a steer angle is required: --steer-deg (steering wheel) or --road-wheel-deg")
    if angle:
        check_road_wheel(steer_deg, False, veh.steer.ratio, "--steer-deg")
    return math.radians(steer_deg), False


def _speed_driver(veh: Vehicle, speed: float, **kw) -> Driver:
    kp, ki = default_pi_gains(accel_per_throttle(veh, speed))
    return Driver(speed_target=constant(speed), kp=kp, ki=ki, **kw)


def _spin_event(limit_deg: float = 15.0):
    def spin(t, y):
        return math.radians(limit_deg) - abs(math.atan2(y[1], max(y[0], 1e-6)))
    spin.terminal = True
    spin.direction = -1
    return spin


def step_steer(veh, speed, steer_deg=None, road_wheel_deg=None, t_start=1.0, rise=0.1, hold=4.0) -> Manoeuvre:
    value, road = _steer(veh, steer_deg, road_wheel_deg)
    drv = _speed_driver(veh, speed, steer=lambda t: value * ramp_shape(t, t_start, rise), steer_is_road_wheel=road)
    return Manoeuvre("step-steer", drv, initial_state(veh, speed, drv), t_start + hold, [_spin_event()],
                     t50=t_start + 0.5 * rise, info={"t_start_s": t_start, "rise_s": rise})


def ramp_steer(veh, speed, rate_deg_s=None, road_wheel_rate_deg_s=None, t_start=1.0, duration=10.0) -> Manoeuvre:
    if rate_deg_s is None and road_wheel_rate_deg_s is None:
        rate_deg_s = 10.0
    value, road = _steer(veh, rate_deg_s, road_wheel_rate_deg_s, angle=False)
    drv = _speed_driver(veh, speed, steer=lambda t: value * np.maximum(np.asarray(t, float) - t_start, 0.0),
                        steer_is_road_wheel=road)
    return Manoeuvre("ramp-steer", drv, initial_state(veh, speed, drv), t_start + duration, [_spin_event()],
                     info={"t_start_s": t_start, "rate_deg_per_s": math.degrees(value), "road_wheel": road})


def sine_steer(veh, speed, amplitude_deg=None, road_wheel_amplitude_deg=None, freq_hz=0.7, dwell=0.0,
               t_start=1.0, after=3.0) -> Manoeuvre:
    value, road = _steer(veh, amplitude_deg, road_wheel_amplitude_deg)
    drv = _speed_driver(veh, speed, steer=lambda t: value * sine_with_dwell_shape(t, t_start, freq_hz, dwell),
                        steer_is_road_wheel=road)
    return Manoeuvre("sine-steer", drv, initial_state(veh, speed, drv), t_start + 1 / freq_hz + dwell + after,
                     [_spin_event(30.0)], info={"freq_hz": freq_hz, "dwell_s": dwell})


def j_turn(veh, speed, steer_deg=None, road_wheel_deg=None, t_start=1.0, rise=0.2, hold=4.0) -> Manoeuvre:
    value, road = _steer(veh, steer_deg, road_wheel_deg)
    probe = _speed_driver(veh, speed)
    y0 = initial_state(veh, speed, probe)
    u0 = float(probe.ki * y0[veh.layout.EI])
    y0[veh.layout.EI] = 0.0
    drv = Driver(steer=lambda t: value * ramp_shape(t, t_start, rise), steer_is_road_wheel=road,
                 throttle=constant(u0))
    return Manoeuvre("j-turn", drv, y0, t_start + hold, [_spin_event(30.0)], t50=t_start + 0.5 * rise,
                     info={"throttle": u0})


def launch(veh, length=75.0, staging=0.3, traction_control=False, tc_slip=None, t_max=15.0) -> Manoeuvre:
    drv = Driver(throttle=constant(1.0), traction_control=traction_control, tc_slip=tc_slip)
    y0 = initial_state(veh, 0.0)
    X = veh.layout.X

    def finish(t, y):
        return y[X] - (staging + length)
    finish.terminal = True
    finish.direction = 1
    return Manoeuvre("launch", drv, y0, t_max, [finish], info={"length_m": length, "staging_m": staging,
                                                              "traction_control": traction_control})


def skidpad(veh, steer_ref: float, speed=12.5, ramp=0.5, t_turn=0.5, t_max=20.0) -> Manoeuvre:
    """``steer_ref``: mean front road-wheel angle (rad) the steady state needs on the circle."""
    drv = _speed_driver(veh, speed, steer=lambda t: steer_ref * ramp_shape(t, t_turn, ramp), steer_is_road_wheel=True)
    psi = veh.layout.PSI

    def circle(t, y):
        return y[psi] - 2 * math.pi * math.copysign(1.0, steer_ref)
    circle.terminal = True
    circle.direction = 0
    return Manoeuvre("transient-skidpad", drv, initial_state(veh, speed, drv), t_max, [circle],
                     info={"t_turn_s": t_turn, "ramp_s": ramp})


def from_table(veh, table: InputTable, speed: float | None = None, duration: float | None = None) -> Manoeuvre:
    v0 = table.initial_speed if speed is None else speed
    road = table.has("road_wheel_deg")
    col = "road_wheel_deg" if road else "steer_deg"
    if table.has(col):
        values = table.columns[col]
        check_road_wheel(float(values[np.argmax(np.abs(values))]), road, veh.steer.ratio, col, file=table.source)
    steer = (lambda t: np.radians(table(col, t)))
    kw = dict(steer=steer, steer_is_road_wheel=road, throttle=lambda t: table("throttle", t),
              brake=lambda t: table("brake_pedal_N", t))
    if table.has("speed_mps"):
        drv = _speed_driver(veh, max(v0, 1.0), **kw)
        drv.speed_target = lambda t: table("speed_mps", t)
    else:
        drv = Driver(**kw)
    y0 = initial_state(veh, v0, drv if drv.speed_target is not None else None)
    end = table.end if duration is None else duration
    return Manoeuvre("manoeuvre", drv, y0, end, [_spin_event(60.0)], info={"inputs": table.source})


def replay(veh, t, road_wheel, throttle, speed: float, circle_from: float | None = None, t_max=None) -> Manoeuvre:
    """Open-loop replay of a run's road-wheel angle (rad) and throttle histories (seed 000 §6.2: the compliant
    skid pad with "identical inputs").  ``circle_from``: stop at 2π of yaw (the circle) as :func:`skidpad`."""
    t = np.asarray(t, float)
    rw, thr = np.asarray(road_wheel, float), np.asarray(throttle, float)
    drv = Driver(steer=lambda tt: np.interp(tt, t, rw), steer_is_road_wheel=True,
                 throttle=lambda tt: np.interp(tt, t, thr))
    events = [_spin_event(60.0)]
    if circle_from is not None:
        psi = veh.layout.PSI
        sign = math.copysign(1.0, float(rw[-1]) or 1.0)

        def circle(tt, y):
            return y[psi] - 2 * math.pi * sign
        circle.terminal = True
        circle.direction = 0
        events = [circle]
    return Manoeuvre("replay", drv, initial_state(veh, speed), float(t[-1]) + 5.0 if t_max is None else t_max,
                     events)
