"""The accumulator's power limit and the temperature limits fed back into the speed profile (docs/physics-energy.md,
"Drive losses").

The lap solver's envelope knows one drive-power limit, ``powertrain.power_limit`` (the GGV: F ≤ P·efficiency/v).
With the cell model, the motor map or a thermal model (:class:`lapsim.events.energy_model.EnergyModel` ``losses``), an event is
solved, the power its profile draws at every node is compared with what the pack may give there
(:meth:`~lapsim.events.energy_model.EnergyModel.available_power`: min(power_limit, P_max(soc))), and while it exceeds it by
more than :data:`P_RTOL` anywhere (or a power has no current at all) the run is solved again with a lower uniform
limit — from an unlimited car P_avail·η_motor at the worst node (the limit at which it, power-limited, draws
exactly P_avail), then the secant step P·min(P_avail/P_drawn), then the Illinois method in the bracket — until the
worst node draws between 1/(1 + P_RTOL) and 1 + P_RTOL of what it may (or the car's own limit fits), so the
profile itself slows where the pack cannot follow; a car whose limits never bind keeps its profile bit for bit.
Then, when a body's peak temperature exceeds its limit, the run is derated: the highest uniform power limit whose
peak stays at or below the limit (within :data:`T_TOL` K), bracketed by halving the limit and found by the
Illinois method on log P.  The limit is uniform over the run (the lowest state of charge and the hottest lap set
it), not a per-lap schedule.
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.errors import SolverError
from lapsim.numerics import Illinois

#: the pack's power limit holds at every node to this relative tolerance (the channels' node force vs the envelope)
P_RTOL = 1e-3
#: a derated run's peak temperature lies within this of its limit, below it [K]
T_TOL = 0.05
#: rounds of the power-limit fixed point
MAX_ROUNDS = 12
#: steps of the derating search
MAX_STEPS = 40
#: lowest power limit the derating tries [W]
P_MIN = 1000.0


def solve(car, solve_once, ggv=None):
    """The event's result with the pack's power limit and the temperature limits in its profile.

    ``solve_once(car, ggv)`` solves the event once and returns ``(result, em, laps)``: its
    :class:`lapsim.results.Result`, the car's energy model and the run's laps at the accumulator (the
    :meth:`~lapsim.events.energy_model.EnergyModel.lap_losses` channels, in order).  Without a drive-loss model this is
    ``solve_once(car, ggv)``'s result.  The summary gets ``power_limit_W`` (when finite) and ``power_limited_by``."""
    from lapsim.events.energy_model import EnergyModel

    em = EnergyModel.of(car)
    if not em.losses:
        return solve_once(car, ggv)[0]
    run, p, by = _fit_power(car, solve_once, ggv, em.power_limit, "none", em.power_limit)
    over = _overheat(run[1], run[2])
    if over > 0.0:
        run, p, by = _derate(car, solve_once, run, p)
    result = run[0]
    if math.isfinite(p):
        result.summary["power_limit_W"] = float(p)
    result.summary["power_limited_by"] = by
    return result


def _capped(car, p: float):
    from lapsim.events.energy import with_power_limit

    return with_power_limit(car, p)


def _fit_power(car, solve_once, ggv, p: float, by: str, own_limit: float):
    """The run at the largest uniform power limit ≤ ``p`` whose profile the pack delivers within the car's own
    ``own_limit`` of the power drawn (module docstring): ``((result, em, laps), limit, by)``.

    The headroom r(P) = min over the nodes of P_avail/P_drawn falls as P rises (more power drawn, a lower state of
    charge at the end): from an unlimited car the first step is the worst node's P_avail·η_motor, then the secant
    P·r(P) until both sides of r = 1 are known, then the Illinois method on (log P, log r) in that bracket."""
    top = p
    own = p == own_limit
    variant, g = (car, ggv) if own else (_capped(car, p), None)
    ill = Illinois(math.nan, 0.0, math.nan, 0.0)    # (log P, log r) of the bracket's ends, once both are known
    feas = infeas = None          # the runs at the two ends (the feasible one with what binds)
    for _ in range(MAX_ROUNDS):
        run = solve_once(variant, g)
        ratio, cand, bad, binding = _headroom(run[1], run[2], own_limit)
        ok = not bad and ratio * (1.0 + P_RTOL) >= 1.0
        if ok and (p >= top or ratio <= 1.0 + P_RTOL):
            return run, p, by if p >= top else binding
        if not math.isfinite(p):
            q = cand
        else:
            y, f = math.log(p), (math.log(ratio) if not bad else math.log(0.99))
            if ok:
                feas = (run, binding)
                ill.feasible(y, f)
            else:
                infeas = run
                ill.infeasible(y, f)
            if feas is not None and infeas is not None:
                if ill.y_i - ill.y_f <= 1e-6:
                    break
                q = math.exp(ill.next())
            else:
                q = min(top, p * (ratio if not bad else 0.99) * (1.0 - 0.25 * P_RTOL))
        p = q
        if p < P_MIN:
            raise SolverError(f"the accumulator cannot deliver the profile even at a power limit of {P_MIN:g} W "
                              "(its voltage and current limits): give more cells or a higher state of charge")
        variant, g = _capped(car, p), None
    if feas is None:
        raise SolverError(f"the accumulator's power limit did not settle in {MAX_ROUNDS} rounds (last {p:.6g} W)")
    return feas[0], math.exp(ill.y_f), feas[1]


def _headroom(em, laps, own_limit: float):
    """``(min over the driving nodes of available/drawn power, the limit at which the worst node would draw what is
    available when power-limited (P_avail·η_motor), whether a power had no current, what binds at the worst node:
    "pack" (the cells' P_max) or "power_limit" (the car's own limit on the power drawn through the motor map))``
    of a run's ``laps``."""
    ratio, cand, bad, binding = math.inf, math.inf, False, "pack"
    for ch in laps:
        avail = em.available_power(ch, own_limit)
        drawn = ch["p_terminal_W"]
        bad = bad or ch["undeliverable"]
        on = drawn > 0.0
        if np.any(on):
            r = avail[on] / drawn[on]
            k = int(np.argmin(r))
            if r[k] < ratio:
                ratio, cand = float(r[k]), float(avail[on][k] * ch["eta_motor"][on][k])
                binding = "power_limit" if avail[on][k] >= own_limit else "pack"
    if bad and not ratio < 1.0:   # an interval's power without a current, no node over its limit: step down
        cand = 0.99 * max(float(np.max(ch["p_terminal_W"] * ch["eta_motor"])) for ch in laps)
        binding = "pack"
    return ratio, cand, bad, binding


def _overheat(em, laps) -> float:
    """max over the thermal bodies of (peak temperature − limit) over the run [K]; −inf without a limit."""
    worst = -math.inf
    for name, th in (("pack_temp_C", em.pack_thermal), ("motor_temp_C", em.motor_thermal)):
        if th is None or not math.isfinite(th.t_max):
            continue
        worst = max(worst, max(float(np.max(ch[name])) for ch in laps) - th.t_max)
    return worst


def _hot_body(em, laps) -> str:
    over = {}
    for name, th, tag in (("pack_temp_C", em.pack_thermal, "pack_temp"), ("motor_temp_C", em.motor_thermal,
                                                                          "motor_temp")):
        if th is not None and math.isfinite(th.t_max):
            over[tag] = max(float(np.max(ch[name])) for ch in laps) - th.t_max
    return max(over, key=over.get)


def _derate(car, solve_once, hot, p_hot: float):
    """The highest uniform power limit whose run keeps every body at or below its temperature limit: the hot run's
    limit (or its peak drawn power) halved until a run is cool (:class:`SolverError` below :data:`P_MIN`), then the
    Illinois method on log P between the two."""
    by = _hot_body(hot[1], hot[2])
    if not math.isfinite(p_hot):
        p_hot = max(float(np.max(ch["p_terminal_W"] * ch["eta_motor"])) for ch in hot[2])

    from lapsim.events.energy_model import EnergyModel

    own_limit = EnergyModel.of(car).power_limit

    def at(p):
        run, q, _ = _fit_power(car, solve_once, None, p, by, own_limit)
        return run, q, _overheat(run[1], run[2])

    y_h, f_h = math.log(p_hot), _overheat(hot[1], hot[2])
    q = p_hot
    while True:   # halve the limit until the run stays cool: the bracket's cool end
        q *= 0.5
        if q < P_MIN:
            raise SolverError(f"the run overheats even at a power limit of {P_MIN:g} W ({by.replace('_', ' ')} "
                              f"{f_h:.3g} K above its limit): give more cooling or heat capacity")
        cool, q_cool, f_cool = at(q)
        if f_cool <= 0.0:
            break
        y_h, f_h = math.log(q_cool), f_cool
    ill = Illinois(math.log(q_cool), f_cool, y_h, f_h)    # on log P: the cool end feasible
    for _ in range(MAX_STEPS):
        if -f_cool <= T_TOL or ill.y_i - ill.y_f <= 1e-7:
            break
        y = ill.next()
        run, q, f = at(math.exp(y))
        if f <= 0.0:
            cool, q_cool, f_cool = run, q, f
            ill.feasible(math.log(q), f)
        else:
            ill.infeasible(y, f)
    return cool, q_cool, by
