"""The energy model of the lap events: drive and energy channels along a QSS trace, the accumulator's state.

:class:`EnergyModel` (one per car, :meth:`EnergyModel.of`) turns a speed profile into the drive channels (gear,
rpm, throttle, brake, power) and the energy drawn from the accumulator or delivered at the crank, with the
drive-loss models (cells, motor map, thermal) when the car file has them; :class:`PackState` is the accumulator
between two laps.  Used by the lap events (:mod:`lapsim.events.lap`, endurance), the drive limits
(:mod:`lapsim.events.drive_limits`) and the energy strategies (:mod:`lapsim.events.energy`).  Equations and
sources: ``docs/physics-lap.md``, ``docs/physics-energy.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lapsim.constants import G, J_PER_KWH

#: fuel density by ``fuel.type`` when ``fuel.density_kg_per_L`` is absent [kg/L] (EN 228 gasoline 0.720-0.775,
#: EN 15293 E85 0.760-0.800: the middles)
FUEL_DENSITY = {"gasoline": 0.745, "e85": 0.781}
_ENERGY_CACHE: dict = {}


# --------------------------------------------------------------------------------------------------------------
# Drive channels and energy along a QSS trace
# --------------------------------------------------------------------------------------------------------------
class EnergyModel:
    """What the energy accounting needs from a car (docs/physics-lap.md, "Energy")."""

    def __init__(self, car):
        from lapsim.solvers.ggv import shared_longitudinal
        from lapsim.vehicle.brakes import balance_front

        # the straight-line model's traction tables need a friction limit: refused here, before any table is
        # built from an unlimited μ (the GGV refuses the same car with the same line)
        car.require_finite_grip("the GGV envelope (the limits a lap is driven at)")
        lon = shared_longitudinal(car)  # the GGV build's straight-line model when there is one (no new tables)
        self.lon, self.pt = lon, lon.pt
        self.m = lon.m
        self.m_w = lon.m_wf + lon.m_wr
        self.electric = self.pt.kind == "electric"
        self.regen = bool(self.electric and car.powertrain.regen)
        self.eta = float(self.pt.efficiency)
        #: wheel -> accumulator efficiency of regeneration (powertrain.regen_efficiency, default the drive's)
        self.eta_regen = self.eta if car.powertrain.regen_efficiency is None else \
            float(car.powertrain.regen_efficiency)
        beta = balance_front(car)
        self.regen_share = {"rear": 1.0 - beta, "front": beta, "all": 1.0}[self.pt.drive]
        self.r0 = np.sum(lon.crr * lon.c0)
        self.r_v2 = np.sum(lon.crr * lon.cv2)
        self.r_ax = np.sum(lon.crr * lon.cax)
        self.k_drag = lon.k_drag
        acc = car.accumulator
        self.capacity_kWh = None if acc.capacity_kWh is None else float(acc.capacity_kWh)
        self.soc0 = float(acc.initial_soc)
        self.soc_min = float(acc.soc_min)
        fuel = car.fuel
        #: combustion with fuel.bsfc_g_per_kWh: fuel mass per crank joule [kg/J], else None
        self.bsfc = None if self.electric or fuel.bsfc_g_per_kWh is None else \
            float(fuel.bsfc_g_per_kWh) / 1000.0 / J_PER_KWH
        self.fuel_type = fuel.type
        self.fuel_density = float(FUEL_DENSITY[fuel.type] if fuel.density_kg_per_L is None else
                                  fuel.density_kg_per_L)
        #: combustion with fuel.bsfc_map: (rpm (a,), load (b,), fuel mass per crank joule (a, b) [kg/J]), else None
        self.bsfc_map = None if self.electric or fuel.bsfc_map is None else \
            (np.asarray(fuel.bsfc_rpm, dtype=float), np.asarray(fuel.bsfc_load, dtype=float),
             np.asarray(fuel.bsfc_map, dtype=float) / 1000.0 / J_PER_KWH)
        #: the fuel per crank joule the fuel budget is counted at: the constant BSFC, or the map's least [kg/J]
        self.bsfc_ref = self.bsfc if self.bsfc_map is None else float(np.min(self.bsfc_map[2]))
        self.fuel_capacity_L = None if self.bsfc_ref is None else fuel.capacity_L
        from lapsim.vehicle.accumulator import motor_map_of, motor_thermal_of, pack_of, pack_thermal_of

        #: the drive-loss models (docs/physics-energy.md, "Drive losses"), each None unless its keys are given
        self.pack = pack_of(car) if self.electric else None
        self.pack_thermal = pack_thermal_of(car) if self.pack is not None else None
        self.motor_map = motor_map_of(car) if self.electric else None
        self.motor_thermal = motor_thermal_of(car) if self.motor_map is not None else None
        self.losses = self.pack is not None or self.motor_map is not None
        #: the car's own limit of the power drawn [W] (inf: none)
        self.power_limit = math.inf if car.powertrain.power_limit is None else float(car.powertrain.power_limit)

    @property
    def budget_J(self) -> float | None:
        """The energy an endurance may use, in the unit of ``channels``' ``energy_J`` (electric: drawn from the
        accumulator, (initial_soc − soc_min) · capacity_kWh; combustion with a fuel capacity: at the crank, the fuel
        mass over the BSFC — with the BSFC map over its least value, the run's fuel counted in the same unit,
        :meth:`fuel_energy`); None when nothing limits it (docs/physics-energy.md)."""
        if self.electric:
            if self.capacity_kWh is None:
                return None
            return (self.soc0 - self.soc_min) * self.capacity_kWh * J_PER_KWH
        if self.fuel_capacity_L is None:
            return None
        return float(self.fuel_capacity_L) * self.fuel_density / self.bsfc_ref

    def fuel_energy(self, fuel_kg: float) -> float:
        """A fuel mass [kg] in the budget's unit (:attr:`budget_J`): the crank energy it gives at the BSFC map's
        least value [J]."""
        return float(fuel_kg) / self.bsfc_ref

    def fuel_summary(self, energy_J: float, fuel_kg: float | None = None) -> dict:
        """``fuel_kg`` and ``fuel_L`` of a crank energy (combustion with a constant BSFC) or, with the BSFC map, of
        the channels' fuel ``fuel_kg`` (their ``fuel_kg``, summed over the laps); else nothing."""
        if self.bsfc_map is not None:
            kg = float(fuel_kg)
        elif self.bsfc is None:
            return {}
        else:
            kg = float(energy_J) * self.bsfc
        return {"fuel_kg": kg, "fuel_L": kg / self.fuel_density}

    def fuel_of(self, ch: dict, dt_int, v_mid, g_int):
        """Fuel mass per interval [kg] by the BSFC map (docs/physics-energy.md, "Fuel"): the map at the engine's
        rpm (held at the clutch rpm at launch) and load T/T_full(rpm), T = P_crank/(ω · engines) with the
        interval's crank power P_crank = E_crank/Δt, times its crank energy E_crank = max(F, 0) Δs/η."""
        from lapsim.numerics import bilinear

        pt = self.pt
        e_crank = np.where(ch["f_int"] > 0.0, ch["e_int"], 0.0)
        rpm = np.maximum(pt.motor_rpm(v_mid, g_int), pt.clutch_rpm)
        omega = rpm * 2.0 * math.pi / 60.0
        full = pt.motor_torque(rpm)
        with np.errstate(divide="ignore", invalid="ignore"):
            torque = np.where((dt_int > 0.0) & (omega > 0.0), e_crank / dt_int / (omega * pt.motors), 0.0)
            load = np.where(full > 0.0, torque / full, 1.0)
        rpm_tab, load_tab, bsfc = self.bsfc_map
        return bilinear(rpm_tab, load_tab, bsfc, rpm, load) * e_crank

    def energy_note(self) -> list:
        """The note of a combustion car without a fuel model."""
        if self.electric or self.bsfc is not None or self.bsfc_map is not None:
            return []
        return ["combustion car: energy_kWh is the energy delivered at the crank (no fuel model)"]

    def coast_coefficients(self, circuit, res):
        """Per interval of ``res`` on ``circuit``: ``(mass, kh, f0, ds)`` of the coast, the tractive force of
        "Energy" (docs/physics-lap.md) set to zero with the interval mean u_m = (u0 + u1)/2 and a = (u1 − u0)/(2 ds):
        mass (u1 − u0)/(2 ds) + kh (u0 + u1) + f0 = 0, i.e. u1 = (c − kh)/(c + kh) u0 − f0/(c + kh) with c =
        mass/(2 ds); mass = m + m_wheels + m_motor(g) + r_ax (the interval's best gear of ``res``; also the mass
        that turns a joule into (u1 − u0)/2), kh = (k_drag + r_v2)/2 and f0 = r0 + m g dz/ds
        (docs/physics-energy.md)."""
        from lapsim.events import lap_jit

        v = np.ascontiguousarray(res.v, dtype=float)
        n = v.size
        u = np.empty(n)
        ds, grade, a_int, u_mid, v_mid = (np.empty(n - 1) for _ in range(5))
        lap_jit.intervals(v, np.ascontiguousarray(res.s, dtype=float),
                          np.ascontiguousarray(circuit.elevation, dtype=float), G, u, ds, grade, a_int, u_mid, v_mid)
        g = np.argmax(self.pt.wheel_force(v_mid, None), axis=-1)
        mass = self.m + self.m_w + np.asarray(self.pt.motor_equivalent_mass(g), dtype=float) + self.r_ax
        return mass, 0.5 * float(self.k_drag + self.r_v2), self.r0 + self.m * grade, ds

    def channels(self, circuit, res, ggv, e0_J: float = 0.0) -> dict:
        """Per-node channels and per-interval energy (J) of a QSS result on ``circuit``.

        The arithmetic (drive and brake forces, regeneration, power, throttle, brake, energy; docs/physics-lap.md,
        "Energy") is the kernel :mod:`lapsim.events.lap_jit`, its one implementation; the powertrain look-ups are
        batched: one all-gears wheel-force call for the intervals and the nodes together gives the best gear (its
        argmax, as :meth:`Powertrain.best_gear`) and the node's largest drive force over the gears (its max).
        """
        from lapsim.events import lap_jit

        v = np.ascontiguousarray(res.v, dtype=float)
        n = v.size
        u, ax = np.empty(n), np.ascontiguousarray(res.ax, dtype=float)
        ds, grade, a_int, u_mid, v_mid = (np.empty(n - 1) for _ in range(5))
        lap_jit.intervals(v, np.ascontiguousarray(res.s, dtype=float),
                          np.ascontiguousarray(circuit.elevation, dtype=float), G, u, ds, grade, a_int, u_mid, v_mid)
        v_all = np.concatenate((v_mid, v))           # intervals, then nodes: elementwise look-ups in one call
        wf = self.pt.wheel_force(v_all, None)        # (n-1+n, gears): best_gear's argmax, the largest force
        g_all = np.argmax(wf, axis=-1)
        m_mot = np.asarray(self.pt.motor_equivalent_mass(g_all), dtype=float)
        if self.regen:
            cap = np.asarray(np.take_along_axis(wf, g_all[:, None], axis=-1)[:, 0] / (self.eta * self.eta_regen),
                             dtype=float)
        else:
            cap = m_mot  # not read
        gear = g_all[n - 1:]
        f_max = np.ascontiguousarray(np.max(wf[n - 1:], axis=-1), dtype=float)
        ax_min = np.asarray(ggv.ax_min(v, res.ay), dtype=float)
        f_int, b_int, e_int, er_int = (np.empty(n - 1) for _ in range(4))
        power, throttle, brake, energy = (np.empty(n) for _ in range(4))
        lap_jit.channels(u_mid, a_int, grade, ds, m_mot, cap, u, v, ax, np.ascontiguousarray(ax_min), f_max,
                         float(self.k_drag), float(self.r0), float(self.r_v2), float(self.r_ax), float(self.m),
                         float(self.m_w), float(self.eta), float(self.eta_regen), float(self.regen_share),
                         float(e0_J), self.electric,
                         self.regen, f_int, b_int, e_int, er_int, power, throttle, brake, energy)
        rpm = np.maximum(self.pt.motor_rpm(v, gear), self.pt.clutch_rpm)
        out = {"gear": gear + 1, "rpm": rpm, "throttle": throttle, "brake": brake, "power_W": power,
               "energy_J": energy, "e_int": e_int, "e_regen_J": float(np.sum(er_int)), "f_int": f_int,
               "b_int": b_int}
        if self.bsfc_map is not None:
            out["fuel_kg"] = float(np.sum(self.fuel_of(out, np.diff(res.t), v_mid, g_all[:n - 1])))
        if self.losses:
            out["dt_int"] = np.diff(res.t)
            out["q_motor_int"] = np.zeros(n - 1)
            out["eta_motor"] = np.ones(n)
        if self.motor_map is not None:
            self._through_motor(out, v_all, g_all, ds, er_int, e0_J)
        return out

    def _through_motor(self, ch, v_all, g_all, ds, er_int, e0_J) -> None:
        """``ch`` at the accumulator's terminals through the motor map (docs/physics-energy.md, "Drive losses"): per
        interval and node the shaft torque per motor T = P_shaft / (ω · motors) (ω = v N / r, P_shaft the
        channels' power at the shaft, F v / efficiency driving, regen_efficiency F_regen v regenerating), η_m =
        map(rpm, |T|), terminal power P_shaft / η_m (driving) or P_shaft · η_m (regenerating); the motor loss
        |P_terminal − P_shaft| per interval (``q_motor_int``, J)."""
        pt, n = self.pt, ch["power_W"].size
        omega = v_all * pt.ratios[g_all] / pt.radius                       # intervals, then nodes [rad/s]
        e_int = ch["e_int"]
        v_int = v_all[:n - 1]
        p_shaft = np.concatenate((e_int / ds * v_int, ch["power_W"]))      # the interval's at its mean speed
        with np.errstate(divide="ignore", invalid="ignore"):
            torque = np.where(omega > 0.0, p_shaft / (omega * pt.motors), 0.0)
        rpm = omega * 60.0 / (2.0 * math.pi)
        eta = self.motor_map.efficiency(rpm, torque)
        eta_int, eta_node = eta[:n - 1], eta[n - 1:]
        e_el = np.where(e_int > 0.0, e_int / eta_int, e_int * eta_int)
        ch["q_motor_int"] = np.abs(e_el - e_int)
        ch["e_int"] = e_el
        ch["power_W"] = np.where(ch["power_W"] > 0.0, ch["power_W"] / eta_node, ch["power_W"] * eta_node)
        ch["energy_J"] = e0_J + np.concatenate(([0.0], np.cumsum(e_el)))
        ch["e_regen_J"] = float(np.sum(er_int * eta_int))
        ch["eta_motor"] = eta_node

    def initial_state(self) -> "PackState":
        """The state at the start of a run: nothing drawn, the bodies at their initial temperatures."""
        tp = self.pack_thermal.t_initial if self.pack_thermal is not None else math.nan
        tm = self.motor_thermal.t_initial if self.motor_thermal is not None else math.nan
        return PackState(0.0, tp, tm)

    def lap_losses(self, ch: dict, state: "PackState") -> tuple[dict, "PackState"]:
        """One lap's channels (of :meth:`channels`, at the terminals) at the accumulator, from ``state``: the
        energy drawn from the cells with the I²R losses (``energy_J`` cumulative from ``state.energy_J``,
        ``power_W`` the cells' power), the trace columns of the pack and the temperatures
        (:func:`lapsim.events.lap_jit.pack_run`), and the state at the lap's end; ``undeliverable`` True when the
        pack cannot deliver a power of the profile (no root of P = (OCV − I R) I: such a lap is not a result,
        :mod:`lapsim.events.drive_limits` lowers the power limit until there is none)."""
        from lapsim.events import lap_jit

        n = ch["power_W"].size
        pack, tp, tm = self.pack, self.pack_thermal, self.motor_thermal
        if pack is not None:
            soc_tab, ocv_tab, r, cap = pack.soc, pack.ocv, pack.resistance, pack.capacity_J
        else:   # motor map only: no cells (R = 0 adds nothing; the current and voltage are not reported)
            soc_tab, ocv_tab, r, cap = np.array([0.0, 1.0]), np.array([1.0, 1.0]), 0.0, math.inf
        energy, current, volt, p_chem, temp_p, temp_m = (np.empty(n) for _ in range(6))
        loss, cut, q_m = (np.empty(n - 1) for _ in range(3))
        i_chg = pack.charge_current_max if pack is not None else math.inf
        bad = lap_jit.pack_run(ch["e_int"], ch["dt_int"], ch["power_W"], ch["q_motor_int"], soc_tab, ocv_tab,
                               float(r), float(cap), self.soc0, float(state.energy_J), float(i_chg),
                               tp.heat_capacity if tp else 0.0, tp.conductance if tp else 0.0,
                               tp.t_ambient if tp else 0.0, float(state.temp_pack_C),
                               tm.heat_capacity if tm else 0.0, tm.conductance if tm else 0.0,
                               tm.t_ambient if tm else 0.0, float(state.temp_motor_C),
                               energy, current, volt, p_chem, temp_p, temp_m, loss, cut, q_m)
        out = dict(ch, energy_J=energy, p_terminal_W=ch["power_W"], e_pack_loss_J=float(np.sum(loss)),
                   e_motor_loss_J=float(np.sum(q_m)), undeliverable=bool(bad >= 0))
        if pack is not None and math.isfinite(i_chg):   # regeneration the charge limit turned to the brakes
            out["e_regen_J"] = ch["e_regen_J"] - float(np.sum(cut))
        if pack is not None:
            out.update(power_W=p_chem, pack_current_A=current, pack_voltage_V=volt)
        if tp is not None:
            out["pack_temp_C"] = temp_p
        if tm is not None:
            out["motor_temp_C"] = temp_m
        return out, PackState(float(energy[-1]), float(temp_p[-1]), float(temp_m[-1]))

    def available_power(self, ch: dict, power_limit: float):
        """Per node of a lap at the accumulator (:meth:`lap_losses`): the power the pack may give at its
        terminals, min(``power_limit`` [W], :func:`lapsim.vehicle.accumulator.power_max` at the node's state of
        charge, held at soc_min) [W]."""
        if self.pack is None:
            return np.full(ch["power_W"].size, float(power_limit))
        from lapsim.vehicle.accumulator import power_max

        soc = np.maximum(self.soc0 - ch["energy_J"] / self.pack.capacity_J, self.soc_min)
        return np.minimum(power_max(self.pack, soc), float(power_limit))

    @classmethod
    def of(cls, car) -> "EnergyModel":
        """The model of ``car``, cached per ``car.sha256()`` (a few ms to build: the straight-line model)."""
        key = car.sha256()
        em = _ENERGY_CACHE.get(key)
        if em is None:
            if len(_ENERGY_CACHE) >= 32:
                _ENERGY_CACHE.pop(next(iter(_ENERGY_CACHE)))
            em = _ENERGY_CACHE[key] = cls(car)
        return em

    def soc(self, energy_J):
        if self.capacity_kWh is None:
            return None
        return self.soc0 - np.asarray(energy_J) / (self.capacity_kWh * J_PER_KWH)


@dataclass(frozen=True)
class PackState:
    """The accumulator between two laps: energy drawn from the cells so far [J], pack and motor temperatures
    [°C] (NaN without their model)."""

    energy_J: float
    temp_pack_C: float
    temp_motor_C: float


__all__ = ["EnergyModel", "PackState", "FUEL_DENSITY"]
