"""Motors and brakes of the transient model: driver commands -> torque on each wheel (N·m), FL, FR, RL, RR.

**Drive** (seed 000 eq. 4.36–4.38): T_wheel = throttle · T_M(ω_M) · N · η per motor, ω_M = N·ω_wheel, with the
torque curve, ratios, efficiency and power limit of :mod:`lapsim.vehicle.powertrain` (the curve: linear in rpm,
first value below the first rpm, 0 above the rev limit).  Layouts:

* ``per_wheel`` (seed 000: one motor per rear wheel): each driven wheel has motors/n_driven motors turning at
  N·ω of *its* wheel, all with the same throttle;
* ``central`` / ``per_axle``: one unit (per axle) turning at N times the mean speed of the wheels it drives, its
  torque shared equally between them (an open differential), split by the axle's differential
  (:meth:`Actuators.differential`).  All-wheel drive ``central`` is one unit through an open centre differential
  that splits its torque ``torque_split_front`` : 1 − ``torque_split_front`` (absent = 50/50); its power balance
  T·ω_unit = T_f·ω_f + T_r·ω_r fixes the unit's speed at ω_unit = s_f·ω_f + (1 − s_f)·ω_r (ω_f, ω_r the axles'
  mean wheel speeds; Gillespie ch. 2, the planetary centre differential).  On an axle: ``open`` equal torques;
  ``locked`` a stiff viscous coupling ΔT = 2·C_lock·(ω_L − ω_R) from the faster wheel to the slower one
  (C_lock = :data:`C_LOCK`: the two wheels turn together to ~1 % of their geometric speed difference in a
  corner); ``limited_slip`` the same coupling clipped at the bias limit of the steady-state model,
  |T_R − T_L| ≤ preload + (TBR − 1)/(TBR + 1)·|T_L + T_R| (docs/physics-cornering.md);
* several gears: the gear giving the most torque at the current speed (ideal, instantaneous shifts;
  ``shift_time`` is not modelled in the transient run).

The torque curve is :meth:`lapsim.vehicle.powertrain.Powertrain.motor_torque` (the quasi-steady model's), with
one regularisation: above the rev limit the torque falls linearly to 0 over :data:`REV_BAND` of the rev limit
instead of jumping to 0 (a jump makes the right-hand side discontinuous where a car runs on its limiter, and the
implicit integrator's step collapses; the band plays the role of a real limiter's cut-in, like ω_ε for the
brakes below).  Below the rev limit the torque is the quasi-steady curve's exactly.
The power limit caps each motor at P_lim/motors / ω_M.  Motor inertia is reflected to its wheel(s) as
motors·I_M·N₁²/n_driven (first gear), added to the wheel's spin inertia.

**Brakes**: pedal force F_P (N) -> brake torque per wheel through the hydraulic chain of
:func:`lapsim.vehicle.brakes.hydraulic` (seed 000 eq. 4.39–4.46; capped at ``pedal_force_max``) when the car file
has it; otherwise a lumped total gain ``pedal_gain`` · F_P (N·m per N, default :data:`DEFAULT_PEDAL_GAIN`) split
by the car's balance (:func:`lapsim.vehicle.brakes.balance_front`) front/rear and equally left/right.
The brake torque opposes the wheel's rotation with a smooth sign ω/max(|ω|, ω_ε) (ω_ε = 0.5 rad/s), so a locked
wheel stops at ω = 0 instead of reversing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RPM_PER_RAD_S = 60.0 / (2.0 * np.pi)

#: Default lumped brake gain: total brake torque per N of pedal force (N·m/N).  An estimate: an FS car needs
#: ~1000 N·m in total for ~1.7 g at ~500 N of pedal force.
DEFAULT_PEDAL_GAIN = 2.0

#: Wheel speed (rad/s) below which brake and rolling-resistance torques fade linearly to 0 (smooth sign).
OMEGA_EPS = 0.5

#: Width of the rev limiter's taper, as a share of the rev limit: the torque at the rev limit falls linearly to 0
#: between rpm_max and rpm_max·(1 + REV_BAND) (module docstring).
REV_BAND = 0.005

#: N·m·s/rad: the locked (and the limited-slip, within its bias) differential's coupling per rad/s of speed
#: difference between its wheels.  Stiff (the coupled mode's time constant I_w/(2 C_lock) ≈ 0.02 ms, which the
#: implicit integrator absorbs like the wheel-slip modes) so that ΔT of a few hundred N·m leaves a speed difference
#: of a few hundredths of a rad/s against the several rad/s the geometry imposes in a corner.
C_LOCK = 5000.0


@dataclass(frozen=True)
class Actuators:
    """Torque generators of one car; arrays (4, 1) per wheel."""

    ratios: np.ndarray          #: total ratio per gear
    efficiency: float
    power_limit: float | None
    motors: int
    layout: str
    driven: np.ndarray          #: (4, 1) 1.0 on driven wheels
    share: np.ndarray           #: (4, 1) share of one unit's torque per wheel (per_wheel: motors per wheel)
    groups: tuple               #: (wheel indices, torque share per wheel (4,), unit-speed weights (4,)) per unit
                                #: turning at Σ weight·ω (central/per_axle), empty for per_wheel
    motor_inertia_wheel: np.ndarray  #: (4, 1) reflected motor inertia per wheel, kg·m²
    brake_per_N: np.ndarray     #: (4, 1) brake torque per N of pedal force, N·m/N
    pt: object                  #: the :class:`lapsim.vehicle.powertrain.Powertrain` (torque curve, rev limit)
    pedal_max: float | None = None  #: brakes.pedal_force_max: the chain's torque stops rising above it
    diff_axles: tuple = ()      #: ((left, right) wheel indices, "locked" | "limited_slip") of the coupled axles
    lsd_bias_ratio: float = 1.0
    lsd_preload: float = 0.0    #: N·m

    def differential(self, omega, t_drive):
        """(4, k) torque each coupled axle's differential moves between its wheels (N·m; + on the wheel that
        receives), for wheel speeds ``omega`` and the drive torques ``t_drive`` (4, k) it splits (module
        docstring).  Zero on open axles and on per-wheel motors."""
        out = np.zeros_like(t_drive)
        for (i, j), mode in self.diff_axles:
            tc = C_LOCK * (omega[i] - omega[j])             # from the faster wheel i to the slower j when > 0
            if mode == "limited_slip":
                tbr = self.lsd_bias_ratio
                cap = 0.5 * (self.lsd_preload + (tbr - 1.0) / (tbr + 1.0) * np.abs(t_drive[i] + t_drive[j]))
                tc = np.clip(tc, -cap, cap)
            out[i] -= tc
            out[j] += tc
        return out

    def _unit_torque(self, omega_motor_base):
        """Torque per motor at the wheel side for wheel-speed-equivalent ``omega`` (rad/s), best gear."""
        w = np.abs(omega_motor_base)[None] * self.ratios.reshape((-1,) + (1,) * np.ndim(omega_motor_base))
        rpm = w * RPM_PER_RAD_S
        lim = self.pt.rev_limit
        taper = np.clip((lim * (1.0 + REV_BAND) - rpm) / (lim * REV_BAND), 0.0, 1.0)
        t = self.pt.motor_torque(np.minimum(rpm, lim)) * taper
        if self.power_limit is not None:
            t = np.minimum(t, self.power_limit / self.motors / np.maximum(w, 1e-9))
        t_wheel = t * self.ratios.reshape((-1,) + (1,) * np.ndim(omega_motor_base)) * self.efficiency
        return t_wheel.max(axis=0) if len(self.ratios) > 1 else t_wheel[0]

    def available_drive(self, omega):
        """(4, k) full-throttle drive torque per wheel (N·m) at wheel speeds ``omega`` (4, k)."""
        if self.layout == "per_wheel":
            return self.driven * self.share * self._unit_torque(omega)
        out = np.zeros_like(omega)
        for idx, share, weight in self.groups:
            t = self._unit_torque(np.tensordot(weight, omega, axes=(0, 0)))
            for i in idx:
                out[i] = share[i] * t
        return out

    def brake(self, pedal_N, omega):
        """(4, k) brake torque (N·m, opposing the rotation: same sign as ω) for pedal force ``pedal_N`` (k,)."""
        sgn = omega / np.maximum(np.abs(omega), OMEGA_EPS)
        pedal = np.maximum(pedal_N, 0.0)
        if self.pedal_max is not None:
            pedal = np.minimum(pedal, self.pedal_max)
        return self.brake_per_N * pedal * sgn


def brake_gains(car, pedal_gain: float = DEFAULT_PEDAL_GAIN):
    """(4, 1) brake torque per N of pedal force and the pedal-force cap: from the hydraulic chain of
    :mod:`lapsim.vehicle.brakes` when the car has one, else ``pedal_gain`` split by the car's balance."""
    from lapsim.vehicle import brakes as B

    params = car.params.get("brakes", {})
    if B.has_chain(params):
        h = B.hydraulic(params, car.tires_front.radius, car.tires_rear.radius)
        per = np.array([h.torque_per_pedal_front / 2] * 2 + [h.torque_per_pedal_rear / 2] * 2)[:, None]
        return per, params.get("pedal_force_max")
    bf = B.balance_front(car)
    return np.array([bf / 2, bf / 2, (1 - bf) / 2, (1 - bf) / 2])[:, None] * float(pedal_gain), None


def actuators(car, pedal_gain: float = DEFAULT_PEDAL_GAIN) -> Actuators:
    """The :class:`Actuators` of ``car`` (see the module docstring)."""
    from lapsim.vehicle.powertrain import powertrain

    p = car.powertrain
    pt = powertrain(car)
    ratios = np.asarray(pt.ratios, float)
    eff, plim, motors, i_mot = float(pt.efficiency), pt.power_limit, int(pt.motors), float(pt.motor_inertia)
    driven_idx = {"rear": (2, 3), "front": (0, 1), "all": (0, 1, 2, 3)}[p.drive]
    driven = np.zeros((4, 1))
    driven[list(driven_idx)] = 1.0
    n_driven = len(driven_idx)
    share = np.zeros((4, 1))

    def unit(idx, per_wheel, weight):
        return tuple(idx), np.asarray(per_wheel, dtype=float), np.asarray(weight, dtype=float)

    groups: tuple = ()
    if p.layout == "per_wheel":
        share[list(driven_idx)] = motors / n_driven
    elif p.drive == "all" and p.layout == "central":  # one unit, open centre differential (module docstring)
        sf = 0.5 if p.torque_split_front is None else float(p.torque_split_front)
        groups = (unit((0, 1, 2, 3), [sf * motors / 2] * 2 + [(1 - sf) * motors / 2] * 2,
                       [sf / 2] * 2 + [(1 - sf) / 2] * 2),)
    elif p.drive == "all":  # per_axle: motors shared between the two axles
        groups = (unit((0, 1), [motors / 4.0] * 2 + [0.0] * 2, [0.5, 0.5, 0.0, 0.0]),
                  unit((2, 3), [0.0] * 2 + [motors / 4.0] * 2, [0.0, 0.0, 0.5, 0.5]))
    else:
        w = np.zeros(4)
        w[list(driven_idx)] = 0.5
        groups = (unit(driven_idx, w * motors, w),)
    if p.layout == "per_wheel":
        share_m = share
    else:
        share_m = np.zeros((4, 1))
        for idx, s, _ in groups:
            share_m[list(idx), 0] = s[list(idx)]
    i_wheel = share_m * i_mot * float(ratios[0]) ** 2
    brake, pedal_max = brake_gains(car, pedal_gain)
    diff_axles = ()
    if p.layout != "per_wheel" and p.differential in ("locked", "limited_slip"):
        pairs = [pair for pair in ((0, 1), (2, 3)) if driven[pair[0], 0] > 0]
        diff_axles = tuple((pair, p.differential) for pair in pairs)
    tbr = float(p.lsd_bias_ratio) if getattr(p, "lsd_bias_ratio", None) is not None else 1.0
    return Actuators(ratios=ratios, efficiency=eff, power_limit=plim, motors=motors,
                     layout=p.layout, driven=driven, share=share, groups=groups, motor_inertia_wheel=i_wheel,
                     brake_per_N=brake, pt=pt, pedal_max=pedal_max, diff_axles=diff_axles, lsd_bias_ratio=tbr,
                     lsd_preload=float(getattr(p, "lsd_preload", 0.0) or 0.0))
