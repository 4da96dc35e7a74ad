"""One lap (or one run of an open course) on a given track: point-mass map tracking with the car's GGV.

``lapsim run lap CAR --track T`` (no default track).  The speed profile is :func:`lapsim.solvers.qss.solve_qss`
on the car's envelope :func:`lapsim.solvers.ggv.car_ggv` (cached per car); open tracks start from rest, closed
tracks give the periodic flying lap, or a first lap from rest with the ``standing_start`` option.  Physics and
energy accounting: ``docs/physics-lap.md``.

Summary: ``time_s`` (lap time), ``distance_m``, ``speed_mean_mps`` (distance/time), ``speed_max_mps``,
``speed_min_mps``, ``full_throttle_pct`` / ``braking_pct`` / ``cornering_pct`` (share of the distance where the
forward pass, the backward pass or the cornering limit binds), ``energy_kWh`` (electric: drawn from the
accumulator net of regeneration; combustion: delivered at the crank), ``energy_regen_kWh`` (electric with
``powertrain.regen``), with ``[accumulator] capacity_kWh`` also ``soc_end`` and ``soc_min``; ``fuel_kg`` and
``fuel_L`` (combustion with ``fuel.bsfc_g_per_kWh`` or ``fuel.bsfc_map``); with the drive-loss models
(docs/physics-energy.md, "Drive losses"; ``energy_kWh`` then drawn from the cells) ``pack_loss_kWh``, ``pack_current_max_A``,
``pack_voltage_min_V``, ``motor_loss_kWh``, ``pack_temp_max_C``, ``motor_temp_max_C``, ``power_limited_by`` and
``power_limit_W``; ``sector_1_s`` ... when the track has sectors; ``v_top_mps`` (the envelope's top speed).

Trace (one row per mesh node): ``s_m``, ``x_m``, ``y_m``, ``curvature_1pm``, ``v_mps``, ``ax_mps2``, ``ay_mps2``,
``t_s``, ``gear`` (1-based), ``rpm``, ``limit`` ("accel", "brake", "corner"; an energy-limited endurance also
"coast" and "cruise"), ``throttle`` and ``brake`` (0..1),
``power_W`` (accumulator/crank power, negative when regenerating; with the cell model the cells' power OCV·I),
``energy_kWh`` (cumulative), ``soc`` (with a capacity), ``pack_voltage_V`` and ``pack_current_A`` (terminal voltage
and current, with the cell model), ``pack_temp_C`` and ``motor_temp_C`` (with the thermal models), ``v_max_mps``
(cornering limit), the per-wheel channels ``fz_fl_N`` ... ``fz_rr_N``, ``steering_wheel_deg``, ``beta_deg``,
``alpha_fl_deg`` ... ``alpha_rr_deg`` and ``trim_valid`` (:mod:`lapsim.events.wheels`); on a racing line (``line``
option) also ``line_offset_m`` and the corridor
``x_centre_m``, ``y_centre_m``, ``x_left_m``, ``y_left_m``, ``x_right_m``, ``y_right_m`` (docs/racing-line.md); the
corridor also on the centreline of a cone map, so its track map draws the edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lapsim.constants import G, J_PER_KWH
from lapsim.errors import InputError

DEFAULT_TRACK = None
OPTIONS = ("standing_start", "line", "ggv")
#: fuel density by ``fuel.type`` when ``fuel.density_kg_per_L`` is absent [kg/L] (EN 228 gasoline 0.720-0.775,
#: EN 15293 E85 0.760-0.800: the middles)
FUEL_DENSITY = {"gasoline": 0.745, "e85": 0.781}
_ENERGY_CACHE: dict = {}


def require_circuit(event: str, track, closed: bool | None = None):
    """The track as a :class:`lapsim.track.Circuit`, or a clear :class:`InputError`."""
    from lapsim.track.types import Circuit

    if track is None:
        raise InputError(f"lapsim run {event} needs a track: give --track FILE or a bundled track name "
                         "(lapsim tracks lists them)")
    if not isinstance(track, Circuit):
        raise InputError(f"lapsim run {event} needs an open or closed track (kind = \"open\" / \"closed\"), got "
                         f"kind {getattr(track, 'kind', type(track).__name__)!r}")
    if closed is True and not track.closed:
        raise InputError(f"lapsim run {event} needs a closed track (kind = \"closed\"), got the open track "
                         f"{track.name!r}")
    return track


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
            cap = np.asarray(self.pt.wheel_force(v_all, g_all) / (self.eta * self.eta_regen), dtype=float)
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


#: the drive-loss trace columns (:meth:`EnergyModel.lap_losses`), in the trace's order, when the model gives them
LOSS_COLUMNS = ("pack_voltage_V", "pack_current_A", "pack_temp_C", "motor_temp_C")


def trace_columns(circuit, res, ch, soc=None, s_offset=0.0, t_offset=0.0, wheels=None) -> dict:
    """The trace columns of one lap as numpy arrays, in the trace's order; ``limit`` as its int8 codes
    (:data:`lapsim.solvers.qss.LIMIT_NAMES`; :func:`make_frame` turns them into the names); ``wheels``: the
    per-wheel columns of :func:`lapsim.events.wheels.wheel_columns`, last."""
    cols = {"s_m": res.s + s_offset, "x_m": circuit.x, "y_m": circuit.y,
            "curvature_1pm": circuit.curvature_node, "v_mps": res.v, "ax_mps2": res.ax, "ay_mps2": res.ay,
            "t_s": res.t + t_offset, "gear": ch["gear"].astype(np.int64), "rpm": ch["rpm"],
            "limit": res.limit, "throttle": ch["throttle"],
            "brake": ch["brake"], "power_W": ch["power_W"], "energy_kWh": ch["energy_J"] / J_PER_KWH}
    if soc is not None:
        cols["soc"] = soc
    for name in LOSS_COLUMNS:
        if name in ch:
            cols[name] = ch[name]
    cols["v_max_mps"] = res.v_max
    if wheels:
        cols.update(wheels)
    return cols


def trace_frame(circuit, res, ch, soc=None, s_offset=0.0, t_offset=0.0, extra=None, wheels=None):
    """The trace table of one lap (pandas DataFrame); ``extra`` columns first, ``wheels`` (the per-wheel
    columns) last."""
    cols = trace_columns(circuit, res, ch, soc, s_offset, t_offset, wheels)
    if extra:
        cols = {**extra, **cols}
    return make_frame(cols)


def make_frame(cols: dict):
    """DataFrame of trace columns whose ``limit`` holds int8 codes: the codes become the limit names with the
    dtype pandas gives an object array of those strings (built from the codes directly when that dtype is
    pandas' pyarrow string: the same values and dtype as inferring it from Python strings, ~4x faster)."""
    import pandas as pd

    cols = dict(cols, limit=_limit_names(np.asarray(cols["limit"])))
    return pd.DataFrame(cols)


_LIMIT_COLUMN: dict = {}


def _limit_names(codes):
    """The limit names of ``codes`` as the trace's column (see :func:`make_frame`)."""
    from lapsim.solvers.qss import LIMIT_NAMES

    mode = _LIMIT_COLUMN.get("mode")
    if mode is None:
        mode = _LIMIT_COLUMN["mode"] = _limit_mode(LIMIT_NAMES)
    if mode[0] == "arrow":
        _, pa, names, dtype = mode
        import pandas as pd

        return pd.array(names.take(pa.array(codes)), dtype=dtype)
    return np.asarray(LIMIT_NAMES, dtype=object)[codes]


def _limit_mode(names_list) -> tuple:
    """("arrow", pyarrow, the names, dtype) when pandas stores strings as pyarrow strings and the direct build
    reproduces its inference exactly (checked once); else ("object",)."""
    import pandas as pd

    probe = np.array([0, 1, 2, 2, 1, 0], dtype=np.int8)
    inferred = pd.Series(np.asarray(names_list, dtype=object)[probe])
    dtype = inferred.dtype
    if not (isinstance(dtype, pd.StringDtype) and dtype.storage == "pyarrow"):
        return ("object",)
    try:
        import pyarrow as pa

        names = pa.array(list(names_list), type=pa.large_string())
        built = pd.Series(pd.array(names.take(pa.array(probe)), dtype=dtype))
    except Exception:  # noqa: BLE001 - any mismatch of versions: the plain path
        return ("object",)
    if built.dtype != dtype or not built.equals(inferred):
        return ("object",)
    return ("arrow", pa, names, dtype)


def profile_summary(circuit, res, distance=None) -> dict:
    fr = res.fractions()
    dist = circuit.length if distance is None else distance
    return {"time_s": res.time, "distance_m": dist, "speed_mean_mps": dist / res.time,
            "speed_max_mps": float(np.max(res.v)), "speed_min_mps": float(np.min(res.v)),
            "full_throttle_pct": 100.0 * fr["accel"], "braking_pct": 100.0 * fr["brake"],
            "cornering_pct": 100.0 * fr["corner"]}


def track_notes(circuit) -> list:
    """The notes the track loader left (``Circuit.extras["notes"]``: e.g. cone colours against the direction)."""
    return list(getattr(circuit, "extras", {}).get("notes", ()))


def soc_note(em: EnergyModel, soc, s, label="") -> list:
    if soc is None or np.min(soc) > 0.0:
        return []
    i = int(np.argmax(soc <= 0.0))
    return [f"accumulator empty{label} at s = {s[i]:.1f} m ({em.capacity_kWh:g} kWh usable, initial SOC "
            f"{em.soc0:g}); the run continues as if it had not run out"]


def on_line(car, circuit, ggv, kind, standing_start=None):
    """The circuit to solve on for racing line ``kind`` (None: the track file's ``[line]``, else the centreline),
    its metadata, and the trace columns the line adds (docs/racing-line.md); ``standing_start`` the start the
    min-time line is optimised for (None: the circuit's).  ``kind`` may be a :class:`lapsim.line.FixedLine` (a
    sweep's ``--line-from base``): that line as it is, no line solved; its info gets ``line_from`` and this
    envelope's ``time_centreline_s`` and ``time_line_s``."""
    if kind is not None and not isinstance(kind, str):
        from lapsim.line import KINDS, FixedLine, line_times

        if not isinstance(kind, FixedLine):
            raise InputError(f"line: expected a kind ({', '.join(KINDS)}) or a solved line (FixedLine), got "
                             f"{type(kind).__name__}")
        if not kind.fits(circuit):
            raise InputError(f"the {kind.kind} line given was not solved on the track {circuit.name!r}")
        check_corridor(kind, circuit, car)
        path = kind.circuit
        info = dict(kind.info, line_from=kind.source, line_sha256=kind.sha256)
        info.update(line_times(circuit, path, ggv, standing_start))
        extra = {"line_offset_m": kind.offset}
        if circuit.n == path.n:
            extra.update(_corridor(circuit))
        return path, info, extra
    if kind == "centreline" or (kind is None and "line" not in getattr(circuit, "extras", {})):
        # apply_line's centreline answer, without importing the line optimisers (scipy.sparse: ~0.3 s cold)
        path, info = circuit, {"kind": "centreline", "length_m": circuit.length}
        extra = {}
        if "line_offset" in path.extras:
            extra["line_offset_m"] = np.asarray(path.extras["line_offset"], dtype=float)
        if "cones_left" in circuit.extras:  # a cone map's edges for the track map, as a racing-line run has
            extra.update(_corridor(circuit))
        return path, info, extra
    from lapsim.line import apply_line

    try:
        path, info = apply_line(circuit, kind, car, ggv, standing_start=standing_start)
    except ValueError as err:  # an unknown kind reaches here only from Python callers
        raise InputError(str(err)) from None
    extra = {}
    if "line_offset" in path.extras:
        extra["line_offset_m"] = np.asarray(path.extras["line_offset"], dtype=float)
        if circuit.n == path.n:  # the line keeps the centreline's nodes: the corridor for the track map
            extra.update(_corridor(circuit))
    return path, info, extra


def check_corridor(fixed, circuit, car, tol: float = 1e-6) -> None:
    """InputError when the solved line ``fixed`` leaves ``car``'s corridor on ``circuit`` by more than ``tol`` [m]
    anywhere: the offset bounds of :func:`lapsim.line.offset_bounds` for the car's half track and the line's margin
    (a car wider than the one the line was solved for may not fit it)."""
    from lapsim.line import DEFAULT_MARGIN, half_track, offset_bounds

    h = half_track(car)
    lo, hi, _ = offset_bounds(circuit, h, float(fixed.info.get("margin_m", DEFAULT_MARGIN)))
    off = fixed.offset
    over = np.maximum(lo - off, off - hi)
    i = int(np.argmax(over))
    if over[i] > tol:
        raise InputError(f"the {fixed.source} car's {fixed.kind} line leaves this car's corridor by {over[i]:.3f} m "
                         f"at s = {circuit.s[i]:.1f} m (half track {h:.3f} m, the {fixed.source} car's "
                         f"{fixed.info.get('half_car_width_m', float('nan')):.3f} m): use --line-from variant")


def base_line(car, circuit, line, standing_start=None, grid=None):
    """The racing line ``line`` (a kind, or None for the track file's ``[line]``) of ``car`` on ``circuit``, solved
    once for the start ``standing_start`` on the envelope the event builds (:func:`lapsim.solvers.ggv.car_ggv` on
    ``grid``), as a :class:`lapsim.line.FixedLine`; None on the centreline.  A sweep's ``--line-from base`` solves
    it for the base car and times every variant on it (:func:`on_line`)."""
    from lapsim.line import fixed_line, line_settings
    from lapsim.solvers.ggv import car_ggv

    kind = line_settings(circuit).kind if line is None else line
    if kind == "centreline":
        return None
    require_line_solver(circuit, kind)
    try:
        return fixed_line(circuit, kind, car, car_ggv(car, **(grid or {})), standing_start=standing_start)
    except ValueError as err:
        raise InputError(str(err)) from None


def require_line_solver(circuit, kind) -> None:
    """Fail before the GGV is built when the min-time line is asked for (``kind`` or the track file's ``[line]``)
    and its optional extra is missing (:func:`lapsim.line.ocp.casadi_module`: an InputError naming it)."""
    extras = getattr(circuit, "extras", {})
    if kind == "min-time" or (kind is None and getattr(extras.get("line"), "kind", None) == "min-time"):
        from lapsim.line.ocp import casadi_module

        casadi_module()


def _corridor(circuit) -> dict:
    """Trace columns of the centreline and the two track edges at the circuit's nodes (m; left normal, ISO)."""
    nx, ny = -np.sin(circuit.heading), np.cos(circuit.heading)
    return dict(x_centre_m=circuit.x, y_centre_m=circuit.y,
                x_left_m=circuit.x + nx * circuit.width_left, y_left_m=circuit.y + ny * circuit.width_left,
                x_right_m=circuit.x - nx * circuit.width_right, y_right_m=circuit.y - ny * circuit.width_right)


def line_summary(info: dict) -> dict:
    """Summary keys of the racing line: its kind and, off the centreline, the centreline time for comparison."""
    out = {"line": info["kind"]}
    if info["kind"] != "centreline" and "time_centreline_s" in info:
        out["time_centreline_s"] = float(info["time_centreline_s"])
    return out


def solve_circuit(car, circuit, event: str, standing_start=None, line=None, ggv=None, v_end=None, grid=None):
    """Solve one lap/run and build the Result (shared by ``lap`` and ``autocross``); ``ggv``: the car's
    :func:`lapsim.solvers.ggv.car_ggv` if already built, else built on ``grid`` (the ``ggv`` option:
    :func:`lapsim.solvers.ggv.grid_options`, default grid when None); ``standing_start`` and ``v_end`` as in
    :func:`lapsim.solvers.qss.solve_qss`.  With a drive-loss model the pack's power and temperature limits feed
    back into the profile (:func:`lapsim.events.drive_limits.solve`)."""
    from lapsim.events.drive_limits import solve as with_drive_limits

    require_line_solver(circuit, line)
    return with_drive_limits(car, lambda c, g: _solve_circuit(c, circuit, event, standing_start, line, g, v_end,
                                                              grid), ggv)


def _solve_circuit(car, circuit, event, standing_start, line, ggv, v_end, grid):
    """:func:`solve_circuit` once: ``(result, energy model, [the lap at the accumulator])`` (the list empty without
    a drive-loss model; :func:`lapsim.events.drive_limits.solve`)."""
    from lapsim.results import Result
    from lapsim.solvers.ggv import car_ggv
    from lapsim.solvers.qss import sector_times, solve_qss

    ggv = car_ggv(car, **(grid or {})) if ggv is None else ggv
    centreline = circuit
    circuit, line_info, line_cols = on_line(car, centreline, ggv, line, standing_start=standing_start)
    res = solve_qss(circuit, ggv, standing_start=standing_start, v_end=v_end)
    em = EnergyModel.of(car)
    ch = em.channels(circuit, res, ggv)
    laps = []
    if em.losses:
        ch, _ = em.lap_losses(ch, em.initial_state())
        laps.append(ch)
    soc = em.soc(ch["energy_J"])
    summary = profile_summary(circuit, res)
    summary["energy_kWh"] = float(ch["energy_J"][-1] / J_PER_KWH)
    summary.update(em.fuel_summary(ch["energy_J"][-1], ch.get("fuel_kg")))
    if em.regen:
        summary["energy_regen_kWh"] = ch["e_regen_J"] / J_PER_KWH
    summary.update(loss_summary(em, laps))
    if soc is not None:
        summary["soc_end"] = float(soc[-1])
        summary["soc_min"] = float(np.min(soc))
    if circuit.sectors:
        for k, t in enumerate(sector_times(res, circuit.sectors), start=1):
            summary[f"sector_{k}_s"] = float(t)
    summary["standing_start"] = bool(res.v[0] == 0.0)
    summary["v_top_mps"] = ggv.v_top
    summary.update(line_summary(line_info))
    notes = track_notes(centreline) + list(getattr(ggv, "notes", ())) + soc_note(em, soc, res.s)
    if not res.converged:
        notes.append(res.convergence_note())
    notes += em.energy_note()
    wheels = lap_wheels(car, circuit, res, ggv)

    def trace():
        frame = trace_frame(circuit, res, ch, soc, wheels=wheels()[0])
        for name, col in line_cols.items():
            frame[name] = col
        return frame

    meta = dict(centreline.as_metadata(), line=line_info)
    cones = cone_positions(centreline)
    if cones:
        meta["cones"] = cones
    return (Result(event=event, car=car, summary=summary, trace=trace, track=meta,
                   notes=lambda: notes + wheels()[1]), em, laps)


def lap_wheels(car, circuit, res, ggv=None, label=""):
    """A function giving ``(columns, notes)`` of :func:`lapsim.events.wheels.wheel_columns` for the lap ``res``,
    computed when first called (the trace and the notes share them; a sweep reading only the summary never
    solves the trims)."""
    memo: list = []

    def get():
        if not memo:
            from lapsim.events.wheels import wheel_columns

            memo.append(wheel_columns(car, circuit, res, ggv, label))
        return memo[0]

    return get


def loss_summary(em: EnergyModel, laps) -> dict:
    """The drive-loss summary keys of a run's laps at the accumulator (:meth:`EnergyModel.lap_losses`, in order):
    ``pack_loss_kWh``, ``pack_current_max_A``, ``pack_voltage_min_V`` (cell model), ``motor_loss_kWh`` (motor
    map), ``pack_temp_max_C``, ``motor_temp_max_C`` (thermal models); empty without them."""
    if not laps:
        return {}
    out = {}
    if em.pack is not None:
        out["pack_loss_kWh"] = sum(ch["e_pack_loss_J"] for ch in laps) / J_PER_KWH
        out["pack_current_max_A"] = max(float(np.max(ch["pack_current_A"])) for ch in laps)
        out["pack_voltage_min_V"] = min(float(np.min(ch["pack_voltage_V"])) for ch in laps)
    if em.motor_map is not None:
        out["motor_loss_kWh"] = sum(ch["e_motor_loss_J"] for ch in laps) / J_PER_KWH
    if em.pack_thermal is not None:
        out["pack_temp_max_C"] = max(float(np.max(ch["pack_temp_C"])) for ch in laps)
    if em.motor_thermal is not None:
        out["motor_temp_max_C"] = max(float(np.max(ch["motor_temp_C"])) for ch in laps)
    return out


def cone_positions(circuit) -> dict:
    """``{"left": [[x, y], ...], "right": ..., "orange": ..., "big_orange": ...}`` (m) of a cone-map circuit, for
    the result metadata (the track map draws them); empty for other tracks."""
    extras = getattr(circuit, "extras", {})
    return {kind: np.asarray(extras[f"cones_{kind}"], dtype=float).tolist()
            for kind in ("left", "right", "orange", "big_orange")
            if f"cones_{kind}" in extras and len(extras[f"cones_{kind}"])}


def solve(car, track, options):
    """Lap event (see the module docstring)."""
    from lapsim.events import reject_options

    reject_options("lap", options, OPTIONS)
    circuit = require_circuit("lap", track)
    return solve_circuit(car, circuit, "lap", standing_start=options.get("standing_start"), line=options.get("line"),
                         grid=options.get("ggv"))


def line_of(car, track, options):
    """The lap's racing line for ``car`` solved once (:func:`base_line`; None on the centreline)."""
    from lapsim.events import reject_options

    reject_options("lap", options, OPTIONS)
    circuit = require_circuit("lap", track)
    return base_line(car, circuit, options.get("line"), standing_start=options.get("standing_start"),
                     grid=options.get("ggv"))


def solve_many(solve_one, cars, grid=None) -> list:
    """Results (or exceptions) of ``solve_one(car, ggv)`` for the variants of a sweep chunk.

    The chunk's GGVs come from :func:`lapsim.solvers.ggv.ggv_batch` (identical variants built once, through the
    cache); the track object is shared; each variant then runs the same per-variant code as its single solve
    (the QSS recurrence is sequential per variant), so its row equals ``solve`` exactly, whatever the chunk.
    A variant that fails gets its exception in its place.
    """
    from lapsim.solvers.ggv import ggv_batch

    out = []
    for car, ggv in zip(cars, ggv_batch(cars, errors=True, **(grid or {}))):
        if isinstance(ggv, BaseException):
            out.append(ggv)
            continue
        try:
            out.append(solve_one(car, ggv))
        except Exception as err:  # noqa: BLE001 - a failed variant is a row, not a crash
            out.append(err)
    return out


def solve_batch(cars, track, options):
    """:func:`solve` for the variants of a sweep chunk (``lapsim.sweep.worker`` calls it): see :func:`solve_many`."""
    from lapsim.events import reject_options

    reject_options("lap", options, OPTIONS)
    circuit = require_circuit("lap", track)
    return solve_many(lambda car, ggv: solve_circuit(car, circuit, "lap", standing_start=options.get("standing_start"),
                                                     line=options.get("line"), ggv=ggv), cars, options.get("ggv"))
