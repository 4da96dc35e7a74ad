"""Accumulator cells, motor/inverter efficiency and the lumped thermal bodies (docs/physics-energy.md, "Drive losses").

Plain parameter dataclasses built from the car file (:func:`pack_of`, :func:`motor_map_of`, :func:`pack_thermal_of`,
:func:`motor_thermal_of`; each None when its keys are absent, so a car without them keeps today's numbers) and the
pure numeric functions of the equations that are not in the per-interval kernel
(:func:`lapsim.events.lap_jit.pack_run`, the one implementation of the current, the I²R loss and the heating along
a lap):

* the pack of ``cells_series`` × ``cells_parallel`` cells: OCV_pack(soc) = cells_series · OCV_cell(soc), R_pack =
  cells_series · R_cell / cells_parallel, I_max = cells_parallel · I_cell,max (charging: I_cell,charge), V_min =
  cells_series · V_cell,min;
* the largest terminal power (:func:`power_max`): P(I) = (OCV − I R) I rises to OCV²/(4R) at I = OCV/(2R); with the
  current and voltage limits I* = min(OCV/(2R), I_max, (OCV − V_min)/R) and P_max = (OCV − I* R) I*;
* the motor + inverter efficiency map η_m(rpm, torque), bilinear and held at its edges (:meth:`MotorMap.efficiency`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lapsim.numerics import bilinear

#: ambient temperature when the car file gives none [°C]
T_AMBIENT_DEFAULT = 25.0
#: the Formula Student rules' maximum cell temperature, the pack's limit when temp_max_C is absent [°C]
T_CELL_MAX_DEFAULT = 60.0


@dataclass(frozen=True)
class Pack:
    """The accumulator's cells in series × parallel, seen at its terminals."""

    soc: np.ndarray          #: (k,) states of charge of the OCV table, strictly increasing
    ocv: np.ndarray          #: (k,) pack open-circuit voltage at ``soc`` [V]
    resistance: float        #: pack internal resistance [Ω]
    current_max: float       #: pack discharge current limit [A] (inf: none)
    voltage_min: float       #: pack minimum terminal voltage [V] (0: none)
    capacity_J: float        #: usable energy of SoC 1 → 0 (accumulator.capacity_kWh) [J]
    charge_current_max: float = math.inf   #: pack charging current limit [A] (inf: none)


@dataclass(frozen=True)
class Thermal:
    """A lumped thermal body: c dT/dt = P_loss − g (T − T_ambient)."""

    heat_capacity: float     #: c = m·c_p [J/K]
    conductance: float       #: g = h·A [W/K] (0: adiabatic)
    t_ambient: float         #: [°C]
    t_initial: float         #: [°C]
    t_max: float             #: limit [°C] (inf: none)

    @property
    def time_constant(self) -> float:
        """τ = c / g [s] (inf when adiabatic)."""
        return self.heat_capacity / self.conductance if self.conductance > 0.0 else math.inf


@dataclass(frozen=True)
class MotorMap:
    """Motor + inverter efficiency over shaft speed and torque per motor."""

    rpm: np.ndarray          #: (a,) strictly increasing
    torque: np.ndarray       #: (b,) N·m per motor, strictly increasing, ≥ 0
    eta: np.ndarray          #: (a, b) efficiency in (0, 1]

    def efficiency(self, rpm, torque):
        """η_m at ``rpm`` and |``torque``| (arrays broadcast; bilinear in the table, held at its edges) [-]."""
        return bilinear(self.rpm, self.torque, self.eta, rpm, np.abs(np.asarray(torque, dtype=float)))


def pack_of(car) -> Pack | None:
    """The car's :class:`Pack` (``accumulator.cells_series`` ... given), else None."""
    acc = car.accumulator
    if acc.cells_series is None:
        return None
    ns, npar = int(acc.cells_series), int(acc.cells_parallel or 1)
    return Pack(soc=np.asarray(acc.cell_soc, dtype=float), ocv=ns * np.asarray(acc.cell_ocv_V, dtype=float),
                resistance=ns * float(acc.cell_resistance_ohm) / npar,
                current_max=math.inf if acc.cell_current_max_A is None else npar * float(acc.cell_current_max_A),
                voltage_min=0.0 if acc.cell_voltage_min_V is None else ns * float(acc.cell_voltage_min_V),
                capacity_J=float(acc.capacity_kWh) * 3.6e6,
                charge_current_max=math.inf if acc.cell_charge_current_max_A is None else
                npar * float(acc.cell_charge_current_max_A))


def _thermal(heat_capacity, cooling, ambient, initial, t_max, t_max_default) -> Thermal | None:
    """A :class:`Thermal` from its car-file values (None: not given; no heat capacity: no model): cooling 0,
    ambient :data:`T_AMBIENT_DEFAULT`, initial the ambient and limit ``t_max_default`` unless given."""
    if heat_capacity is None:
        return None
    t_amb = T_AMBIENT_DEFAULT if ambient is None else float(ambient)
    return Thermal(float(heat_capacity), float(cooling or 0.0), t_amb, t_amb if initial is None else float(initial),
                   t_max_default if t_max is None else float(t_max))


def pack_thermal_of(car) -> Thermal | None:
    """The pack's :class:`Thermal` (``accumulator.heat_capacity_J_per_K`` given), else None."""
    acc = car.accumulator
    return _thermal(acc.heat_capacity_J_per_K, acc.cooling_W_per_K, acc.temp_ambient_C, acc.temp_initial_C,
                    acc.temp_max_C, T_CELL_MAX_DEFAULT)


def motor_map_of(car) -> MotorMap | None:
    """The car's :class:`MotorMap` (``powertrain.motor_efficiency`` given), else None."""
    pt = car.powertrain
    if pt.motor_efficiency is None:
        return None
    return MotorMap(np.asarray(pt.motor_efficiency_rpm, dtype=float),
                    np.asarray(pt.motor_efficiency_torque, dtype=float), np.asarray(pt.motor_efficiency, dtype=float))


def motor_thermal_of(car) -> Thermal | None:
    """One motor's :class:`Thermal` (``powertrain.motor_heat_capacity_J_per_K`` given), else None."""
    pt = car.powertrain
    return _thermal(pt.motor_heat_capacity_J_per_K, pt.motor_cooling_W_per_K, pt.motor_temp_ambient_C,
                    pt.motor_temp_initial_C, pt.motor_temp_max_C, math.inf)


def open_circuit_voltage(pack: Pack, soc):
    """Pack OCV at ``soc`` (array, -): linear in the table, held beyond its ends [V]."""
    return np.interp(np.asarray(soc, dtype=float), pack.soc, pack.ocv)


def power_max(pack: Pack, soc):
    """Largest terminal power the pack delivers at ``soc`` (array, -) [W]: P = (OCV − I* R) I* with
    I* = min(OCV/(2R), I_max, (OCV − V_min)/R) (0 when OCV ≤ V_min)."""
    v = open_circuit_voltage(pack, soc)
    r = pack.resistance
    i = np.minimum(np.minimum(v / (2.0 * r), pack.current_max), np.maximum(v - pack.voltage_min, 0.0) / r)
    return (v - i * r) * i
