"""Endurance (FSAE D.12): ``laps`` laps of a closed track in ``stints`` driver stints, scored per D.12.13.1.

Each stint's first lap starts from rest (:func:`lapsim.solvers.qss.solve_qss` with ``standing_start=True``; it ends
capped at the flying lap's speed at s = 0, so it hands over consistently); every other lap is the periodic flying
lap (both from one :func:`lapsim.solvers.qss.solve_qss_laps`).  Stint k (0-based) starts at lap ``k·laps//stints + 1`` (the track loader's default for ``excluded_laps``).
Scored time ``time_s`` = the total time of all laps minus the laps in the track's ``excluded_laps`` (D.12.13.1:
the driver-change lap); the driver change itself (its minutes at rest) is not timed.  Energy: the sum over the laps
(``energy_kWh``), with ``[accumulator] capacity_kWh`` the state of charge along the whole run.  The usable energy
(``accumulator`` capacity_kWh, initial_soc − soc_min; combustion: ``fuel.capacity_L`` with a BSFC) is a
constraint: a run that would need more is solved by the energy strategy (:mod:`lapsim.events.energy`, option
``energy_strategy``).  Physics: ``docs/physics-lap.md``, ``docs/physics-energy.md``.

Summary: ``time_s``, ``time_total_s``, ``laps``, ``stints``, ``excluded_laps`` (text, e.g. "12"), ``lap_time_s``
(flying), ``lap_time_standing_s``, ``distance_m`` (all laps), speed and limit shares of the flying lap,
``energy_kWh`` (total), ``energy_lap_kWh`` (flying lap), ``energy_lap_standing_kWh``, ``soc_end`` /
``soc_min``, sector times of the flying lap; with a budget ``energy_limited``, ``energy_strategy``,
``dtime_denergy_s_per_kWh`` and, when limited, the strategy's parameter; ``fuel_kg``/``fuel_L`` with a BSFC; the
drive-loss keys of :func:`lapsim.events.lap.loss_summary` and ``power_limited_by``/``power_limit_W`` with those
models (the cells' state of charge and the temperatures carried from lap to lap; ``energy_lap_kWh`` /
``energy_lap_standing_kWh`` then the first lap of each kind).  Trace: every lap in order (``lap`` column, 1-based; ``s_m`` and
``t_s`` cumulative over the run, ``s_lap_m`` within the lap), the channels of :mod:`lapsim.events.lap`.
"""

from __future__ import annotations

import numpy as np

from lapsim.events.energy_model import EnergyModel
from lapsim.events.lap import (J_PER_KWH, base_line, lap_wheels, line_summary, loss_summary, make_frame, on_line,
                               profile_summary, require_circuit, require_line_solver, soc_note, trace_columns,
                               track_notes)

DEFAULT_TRACK = "endurance"
OPTIONS = ("line", "ggv", "energy_strategy")


def stint_starts(laps: int, stints: int) -> list:
    """1-based first lap of each stint."""
    return [k * laps // stints + 1 for k in range(stints)]


def scored_time(lap_times, excluded) -> float:
    """Total of the lap times minus the excluded (1-based) laps."""
    total = float(np.sum(lap_times))
    return total - float(sum(lap_times[i - 1] for i in excluded))


def solve(car, track, options, ggv=None):
    """Endurance event (see the module docstring); ``ggv``: the car's GGV if already built.  With a drive-loss
    model the pack's power and temperature limits feed back into the profile
    (:func:`lapsim.events.drive_limits.solve`)."""
    from lapsim.events import reject_options
    from lapsim.events.drive_limits import solve as with_drive_limits
    from lapsim.events.energy import strategy_of

    reject_options("endurance", options, OPTIONS)
    centreline = require_circuit("endurance", track, closed=True)
    strategy = strategy_of(car, centreline, options)
    require_line_solver(centreline, options.get("line"))
    return with_drive_limits(car, lambda c, g: _solve(c, centreline, options, strategy, g), ggv)


def line_of(car, track, options):
    """The endurance's racing line for ``car`` solved once, for the flying laps it is driven on (None on the
    centreline; :func:`lapsim.events.lap.base_line`)."""
    from lapsim.events import reject_options

    reject_options("endurance", options, OPTIONS)
    centreline = require_circuit("endurance", track, closed=True)
    return base_line(car, centreline, options.get("line"), standing_start=False, grid=options.get("ggv"))


def _solve(car, centreline, options, strategy, ggv):
    """:func:`solve` once: ``(result, energy model, every lap at the accumulator)`` (empty without a drive-loss
    model)."""
    from lapsim.results import Result
    from lapsim.solvers.ggv import car_ggv
    from lapsim.solvers.qss import sector_times, solve_qss_laps

    from lapsim.events.energy import Schedule, evaluate, limit_energy

    ggv = car_ggv(car, **(options.get("ggv") or {})) if ggv is None else ggv
    # the line of the flying laps, which are all but the first of each stint
    circuit, line_info, line_cols = on_line(car, centreline, ggv, options.get("line"), standing_start=False)
    flying, standing = solve_qss_laps(circuit, ggv)  # = solve_qss(standing_start=False / True), prepared once
    em = EnergyModel.of(car)
    ch_f = em.channels(circuit, flying, ggv)
    ch_s = em.channels(circuit, standing, ggv)
    laps, stints = circuit.laps, circuit.stints
    starts = set(stint_starts(laps, stints))
    kinds = ["standing" if k in starts else "flying" for k in range(1, laps + 1)]
    counts = Schedule(kinds)
    plan = None
    at_pack = None
    if em.budget_J is not None or em.losses:
        base = evaluate(flying, standing, ch_f, ch_s, em, ggv, counts)
        at_pack = base.at_pack
    if em.budget_J is not None:
        plan = limit_energy(car, circuit, ggv, em, base, counts, strategy, options.get("ggv"))
        if plan is not None:  # the energy-limited laps (power-cap: the capped car's envelope and channels)
            flying, standing, ch_f, ch_s = plan.laps.flying, plan.laps.standing, plan.laps.ch_f, plan.laps.ch_s
            em, ggv, at_pack = plan.laps.em, plan.laps.ggv, plan.laps.at_pack
    lap_times = [standing.time if k == "standing" else flying.time for k in kinds]
    excluded = list(circuit.excluded_laps)
    e_lap_s = float(ch_s["energy_J"][-1])
    e_lap_f = float(ch_f["energy_J"][-1])
    if at_pack is not None:   # the cells' energy of the run's first lap of each kind (each lap its own state)
        first = {}
        for ch, kind in zip(at_pack, kinds):
            first.setdefault(kind, float(ch["energy_J"][-1] - ch["energy_J"][0]))
        e_lap_s, e_lap_f = first.get("standing", e_lap_s), first.get("flying", e_lap_f)
    e0, t0 = 0.0, 0.0
    notes = []
    soc_all = []
    per_lap = []
    for k, kind in enumerate(kinds, start=1):
        res, ch = (standing, ch_s) if kind == "standing" else (flying, ch_f)
        ch = at_pack[k - 1] if at_pack is not None else dict(ch, energy_J=ch["energy_J"] + e0)
        soc = em.soc(ch["energy_J"])
        if soc is not None:
            soc_all.append(soc)
        per_lap.append((k, kind, res, ch, soc, t0))
        if soc is not None and not notes:
            notes.extend(soc_note(em, soc, res.s, label=f" during lap {k}"))
        e0 = float(ch["energy_J"][-1])
        t0 += res.time
    # the per-wheel channels of the two distinct laps, solved when the trace or the notes are first read
    wheels = {"flying": lap_wheels(car, circuit, flying, ggv, " (flying laps)"),
              "standing": lap_wheels(car, circuit, standing, ggv, " (standing-start laps)")}

    def trace():
        cols: dict = {}
        for k, kind, res, ch, soc, t_start in per_lap:
            lap_cols = {"lap": np.full(res.s.size, k, dtype=np.int64), "s_lap_m": res.s, **line_cols,
                        **trace_columns(circuit, res, ch, soc, s_offset=(k - 1) * circuit.length, t_offset=t_start,
                                        wheels=wheels[kind]()[0])}
            for name, col in lap_cols.items():
                cols.setdefault(name, []).append(col)
        return make_frame({name: np.concatenate(parts) for name, parts in cols.items()})  # one frame, all laps

    def wheel_notes():
        return [n for kind in ("flying", "standing") if kind in kinds for n in wheels[kind]()[1]]
    summary = {"time_s": scored_time(lap_times, excluded), "time_total_s": float(np.sum(lap_times)),
               "laps": laps, "stints": stints, "excluded_laps": ",".join(str(x) for x in excluded),
               "lap_time_s": flying.time, "lap_time_standing_s": standing.time}
    prof = profile_summary(circuit, flying)
    prof.pop("time_s")
    prof["distance_m"] = laps * circuit.length
    prof["speed_mean_mps"] = circuit.length / flying.time
    summary.update(prof)
    summary["energy_kWh"] = e0 / J_PER_KWH
    summary["energy_lap_kWh"] = e_lap_f / J_PER_KWH
    summary["energy_lap_standing_kWh"] = e_lap_s / J_PER_KWH
    n_s = kinds.count("standing")
    summary.update(em.fuel_summary(e0, None if em.bsfc_map is None else
                                   n_s * ch_s["fuel_kg"] + (laps - n_s) * ch_f["fuel_kg"]))
    if em.budget_J is not None:
        summary.update(energy_summary(plan, strategy))
    if em.regen:
        n_s = kinds.count("standing")
        summary["energy_regen_kWh"] = (sum(ch["e_regen_J"] for ch in at_pack) if at_pack is not None else
                                       n_s * ch_s["e_regen_J"] + (laps - n_s) * ch_f["e_regen_J"]) / J_PER_KWH
    summary.update(loss_summary(em, at_pack or []))
    if soc_all:
        allsoc = np.concatenate(soc_all)
        summary["soc_end"] = float(allsoc[-1])
        summary["soc_min"] = float(np.min(allsoc))
    if circuit.sectors:
        for k, t in enumerate(sector_times(flying, circuit.sectors), start=1):
            summary[f"sector_{k}_s"] = float(t)
    summary["v_top_mps"] = ggv.v_top
    summary.update(line_summary(line_info))
    if not flying.converged:  # the standing lap's hand-over speed comes from the same flying lap
        notes.append(flying.convergence_note())
    notes += em.energy_note()
    if plan is not None:
        notes.append(plan_note(plan, em))
    meta = dict(centreline.as_metadata(), line=line_info)
    notes = track_notes(centreline) + list(getattr(ggv, "notes", ())) + notes
    return Result(event="endurance", car=car, summary=summary, trace=trace, track=meta,
                  notes=lambda: notes + wheel_notes()), em, at_pack or []


def energy_summary(plan, strategy: str) -> dict:
    """``energy_limited``, ``energy_strategy``, ``dtime_denergy_s_per_kWh`` (0 when the energy does not limit) and
    the strategy's parameter (``power_cap_W``, ``coast_distance_m``, ``lambda_s_per_J``) when it does."""
    if plan is None:
        return {"energy_limited": False, "energy_strategy": strategy, "dtime_denergy_s_per_kWh": 0.0}
    return {"energy_limited": True, "energy_strategy": plan.strategy,
            "dtime_denergy_s_per_kWh": plan.dtime_denergy * J_PER_KWH, plan.parameter_name: plan.parameter}


def plan_note(plan, em) -> str:
    if em.bsfc_map is not None:
        return (f"fuel-limited: the unconstrained run needs more fuel than the {em.fuel_capacity_L:.4g} L usable; "
                f"the {plan.strategy} strategy finishes on it ({plan.parameter_name} = {plan.parameter:.6g})")
    what = "fuel" if not em.electric else "accumulator energy"
    return (f"energy-limited: the unconstrained run needs more {what} than is usable "
            f"({em.budget_J / J_PER_KWH:.4g} kWh{' at the crank' if not em.electric else ''}); the {plan.strategy} "
            f"strategy finishes on it ({plan.parameter_name} = {plan.parameter:.6g})")


def solve_batch(cars, track, options):
    """:func:`solve` for the variants of a sweep chunk (GGVs of the chunk together, the track shared; each row
    equals its single solve: :func:`lapsim.events.lap.solve_many`)."""
    from lapsim.events import reject_options
    from lapsim.events.lap import solve_many

    reject_options("endurance", options, OPTIONS)
    require_circuit("endurance", track, closed=True)
    return solve_many(lambda car, ggv: solve(car, track, options, ggv=ggv), cars, options.get("ggv"))
