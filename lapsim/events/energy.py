"""Endurance on a limited energy: the strategies that finish within ``accumulator.capacity_kWh`` / ``fuel.capacity_L``.

When the unconstrained endurance (every lap at the envelope's limit) would draw more than the usable energy
(:attr:`lapsim.events.energy_model.EnergyModel.budget_J`), :func:`limit_energy` finds the profile of the chosen strategy
whose energy over all laps equals the budget (within :data:`E_RTOL` below it).  Every strategy changes both lap
kinds of the endurance (the flying lap and a stint's standing lap) with one parameter, so the laps share it:

* ``power-cap`` -- the smallest uniform accumulator (crank) power limit P that fits: the car with
  ``powertrain.power_limit = min(P, its own)`` and its GGV (the envelope already knows a power limit);
* ``lift-and-coast`` -- the car lifts d metres before each point where the unconstrained lap starts to brake and
  coasts (no drive, no brake) until it meets the braking curve; d found to fit;
* ``optimal`` (default) -- the minimum of T + λ·E over the drive force at every mesh point (Pontryagin: full
  drive, a cruise at v*(λ) = (η / (2 λ (k_drag + r_v2)))^(1/3) where the lap is long enough to reach it, a coast
  before each braking zone starting where the marginal time saved per joule falls to λ, then the brakes), with λ
  found so that E = budget; dT/dE = −λ at the solution (``dtime_denergy_s_per_kWh``).

The per-point work stays in the existing kernels: the QSS passes (:mod:`lapsim.solvers.qss`, with a speed cap on
the node limits for the cruise), the drive and energy channels (:meth:`~lapsim.events.energy_model.EnergyModel.channels`,
which count the energy of every profile, regeneration included); the coast is the channels' own force equation
solved for zero force (:meth:`~lapsim.events.energy_model.EnergyModel.coast_coefficients`).  Equations, sources and
measurements: ``docs/physics-energy.md``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from lapsim.constants import ENERGY_STRATEGIES, J_PER_KWH
from lapsim.errors import InputError, SolverError
from lapsim.numerics import Illinois

#: The strategies hit the budget from below within this relative tolerance.
E_RTOL = 5e-4
#: Lowest cruise speed of ``optimal`` [m/s] (the GGV's lowest grid speed): below it the car "cannot finish".
V_CRUISE_MIN = 3.0
#: Lowest power limit of ``power-cap`` [W].
P_CAP_MIN = 1000.0
#: Bracket search steps (each one evaluation of both laps).
MAX_STEPS = 40


def strategy_of(car, circuit, options) -> str:
    """The strategy: ``options["energy_strategy"]`` (``lapsim run --energy-strategy``), else the car file's
    ``powertrain.energy_strategy``, else the track file's ``energy_strategy``, else "optimal"."""
    name = options.get("energy_strategy") or car.powertrain.energy_strategy or \
        getattr(circuit, "extras", {}).get("energy_strategy") or ENERGY_STRATEGIES[0]
    if name not in ENERGY_STRATEGIES:
        raise InputError(f"energy strategy {name!r} is not allowed; allowed: {', '.join(ENERGY_STRATEGIES)}")
    return name


class Schedule(tuple):
    """``(standing laps, flying laps)`` of an endurance, with ``kinds`` the order of its laps ("standing" /
    "flying"), which the accumulator's losses need (the state of charge and the temperatures carry over)."""

    def __new__(cls, kinds):
        self = super().__new__(cls, (list(kinds).count("standing"), list(kinds).count("flying")))
        self.kinds = tuple(kinds)
        return self


@dataclasses.dataclass
class Laps:
    """One evaluation: the flying and standing laps, their channels, and the run's totals over ``counts``;
    ``at_pack`` every lap's channels at the accumulator in order (:meth:`~lapsim.events.energy_model.EnergyModel.lap_losses`;
    None without a drive-loss model)."""

    flying: object
    standing: object
    ch_f: dict
    ch_s: dict
    em: object
    ggv: object
    energy_J: float
    time_s: float
    parameter: float = math.nan
    at_pack: list | None = None


def evaluate(flying, standing, ch_f, ch_s, em, ggv, counts, parameter=math.nan) -> Laps:
    """:class:`Laps` of the two lap results with their channels; ``counts`` = (standing laps, flying laps), a
    :class:`Schedule` with a drive-loss model (the energy is then the cells', lap after lap)."""
    n_s, n_f = counts
    at_pack = None
    if em.losses:
        at_pack, state = [], em.initial_state()
        for kind in counts.kinds:
            ch, state = em.lap_losses(ch_s if kind == "standing" else ch_f, state)
            at_pack.append(ch)
        e = state.energy_J
    elif em.bsfc_map is not None:   # the fuel of the laps, in the budget's unit
        e = em.fuel_energy(n_s * ch_s["fuel_kg"] + n_f * ch_f["fuel_kg"])
    else:
        e = n_s * float(ch_s["energy_J"][-1]) + n_f * float(ch_f["energy_J"][-1])
    return Laps(flying, standing, ch_f, ch_s, em, ggv, e, n_s * standing.time + n_f * flying.time, parameter,
                at_pack)


@dataclasses.dataclass
class Plan:
    """The energy-limited solution: its laps, the strategy, its parameter and the marginal time per energy."""

    laps: Laps
    strategy: str
    parameter_name: str
    parameter: float
    dtime_denergy: float   # s/J (negative: more energy, less time)


def limit_energy(car, circuit, ggv, em, base: Laps, counts, strategy: str, grid=None) -> Plan | None:
    """The strategy's profile when ``base`` (the unconstrained laps) needs more than ``em.budget_J``; None when it
    fits (the unconstrained result stands unchanged).  :class:`SolverError` when the strategy cannot finish on the
    budget (its least energy is printed)."""
    budget = em.budget_J
    if budget is None or base.energy_J <= budget:
        return None
    if strategy == "power-cap":
        return _power_cap(car, circuit, em, base, counts, budget, grid)
    if strategy == "lift-and-coast":
        coast = _Coasting(circuit, ggv, em, base)
        return _bracket(lambda d: coast.lift_and_coast(d, counts), 0.0, coast.d_max, budget, base,
                        "lift-and-coast", "coast_distance_m", increasing=False)
    return _optimal(circuit, ggv, em, base, counts, budget)


# ----------------------------------------------------------------------------------------------------------------
# The one-parameter search
# ----------------------------------------------------------------------------------------------------------------
def _bracket(evaluate_at, lo, hi, budget, base: Laps, strategy, pname, increasing: bool, log=False) -> Plan:
    """:func:`_search` on [lo, hi] (energy decreasing in the parameter unless ``increasing``), the unconstrained run
    ``base`` standing for the bound that uses most; :class:`SolverError` when even the bound that saves most
    exceeds the budget."""
    save, spend = (lo, hi) if increasing else (hi, lo)
    least = evaluate_at(save)
    if least.energy_J > budget:
        raise SolverError(_cannot_finish(strategy, least, budget, pname, save))
    return _search(evaluate_at, (save, least), (spend, base), budget, strategy, pname, log)


def _search(evaluate_at, feasible, infeasible, budget, strategy, pname, log=False) -> Plan:
    """The parameter between a ``feasible`` and an ``infeasible`` end (each ``(x, Laps)``, energy ≤ / > budget) whose
    run uses the budget: the bracket narrowed by the Illinois method (on log x with ``log``) until its feasible end
    is within :data:`E_RTOL` of the budget (or the bracket is closed).  Returns that end; ``dtime_denergy`` from the
    bracket's two ends."""
    f = math.log if log else (lambda x: x)
    finv = math.exp if log else (lambda y: y)
    (x_f, feas), (x_i, infeas) = feasible, infeasible
    ill = Illinois(f(x_f), feas.energy_J - budget, f(x_i), infeas.energy_J - budget)
    for _ in range(MAX_STEPS):
        if -ill.w_f <= E_RTOL * budget or abs(ill.y_f - ill.y_i) <= 1e-7 * max(1.0, abs(ill.y_f)):
            break
        y = ill.next()
        laps = evaluate_at(finv(y))
        r = laps.energy_J - budget
        if r <= 0.0:
            feas = laps
            ill.feasible(y, r)
        else:
            infeas = laps
            ill.infeasible(y, r)
    de = infeas.energy_J - feas.energy_J
    slope = (infeas.time_s - feas.time_s) / de if de > 0.0 else 0.0
    return Plan(feas, strategy, pname, float(finv(ill.y_f)), slope)


def _cannot_finish(strategy, least: Laps, budget, pname, bound) -> str:
    em = least.em
    if getattr(em, "bsfc_map", None) is not None:   # the budget counts fuel: say it in litres
        per_l = em.fuel_density / em.bsfc_ref
        return (f"the endurance cannot finish on {budget / per_l:.4g} L of fuel with the {strategy} strategy: "
                f"it needs at least {least.energy_J / per_l:.4g} L ({pname} = {bound:.4g}); give more fuel "
                "(fuel.capacity_L) or another --energy-strategy")
    return (f"the endurance cannot finish on {budget / J_PER_KWH:.4g} kWh usable with the {strategy} strategy: "
            f"its least energy is {least.energy_J / J_PER_KWH:.4g} kWh ({pname} = {bound:.4g}); give more capacity "
            "or another --energy-strategy")


# ----------------------------------------------------------------------------------------------------------------
# power-cap: a uniform power limit through the car's own envelope
# ----------------------------------------------------------------------------------------------------------------
def _power_cap(car, circuit, em, base: Laps, counts, budget, grid) -> Plan:
    from lapsim.events.energy_model import EnergyModel
    from lapsim.solvers.ggv import car_ggv
    from lapsim.solvers.qss import solve_qss_laps

    p_top = float(max(np.max(base.ch_f["power_W"]), np.max(base.ch_s["power_W"])))
    if car.powertrain.power_limit is not None:
        p_top = min(p_top, float(car.powertrain.power_limit))

    def at(p):
        variant = with_power_limit(car, p)
        g = car_ggv(variant, **(grid or {}))
        fl, st = solve_qss_laps(circuit, g)
        e = EnergyModel.of(variant)
        return evaluate(fl, st, e.channels(circuit, fl, g), e.channels(circuit, st, g), e, g, counts, p)

    return _bracket(at, P_CAP_MIN, p_top, budget, base, "power-cap", "power_cap_W", increasing=True, log=True)


def with_power_limit(car, power_W: float):
    """``car`` with ``powertrain.power_limit = power_W`` (its resolved parameters, validated again)."""
    import copy

    from lapsim.config.loader import car_from_dict

    def drop_none(d):
        return {k: drop_none(v) if isinstance(v, dict) else v for k, v in d.items() if v is not None}

    raw = drop_none(copy.deepcopy(car.params))
    raw["powertrain"]["power_limit"] = float(power_W)
    return car_from_dict(raw, source=car.source, changed=frozenset({"powertrain.power_limit"}))


# ----------------------------------------------------------------------------------------------------------------
# Coasting: lift-and-coast and the optimal profile
# ----------------------------------------------------------------------------------------------------------------
class _Lap:
    """One lap's profile as a sequence of nodes that starts at a speed minimum (a periodic lap is rolled so that no
    coast crosses the sequence's ends), with the coasting recurrence's prefix products."""

    def __init__(self, circuit, em, res, periodic: bool):
        from lapsim.solvers.qss import BRAKE

        n = res.v.size
        mass, self.kh, f0, ds = em.coast_coefficients(circuit, res)
        if periodic:
            r = int(np.argmin(res.v[:-1]))
            self.nodes = (r + np.arange(n)) % (n - 1)     # sequence index -> node
            ints = (r + np.arange(n - 1)) % (n - 1)       # sequence interval -> interval
        else:
            self.nodes, ints = np.arange(n), np.arange(n - 1)
        self.periodic = periodic
        self.ds, self.mass, self.f0 = ds[ints], mass[ints], f0[ints]
        alpha, beta = self.step(np.arange(n - 1), self.ds)
        # u_k = P_k (u_i / P_i - (C_k - C_i)) along a coast from node i (P_0 = 1, C_0 = 0)
        self.P = np.concatenate(([1.0], np.cumprod(alpha)))
        self.C = np.concatenate(([0.0], np.cumsum(beta / self.P[1:])))
        self.s = np.concatenate(([0.0], np.cumsum(self.ds)))
        self.brake = res.limit[self.nodes] == BRAKE

    def step(self, j, dist):
        """(alpha, beta) of a coast over ``dist`` metres of interval(s) ``j``: u1 = alpha u0 − beta."""
        c = self.mass[j] / (2.0 * dist)
        return (c - self.kh) / (c + self.kh), self.f0[j] / (c + self.kh)

    def lift_at(self, u, i, theta):
        """(j, u_j) of a lift at s_i + theta ds_i: the next node and the coast's u there (u linear in s within an
        interval, then the coast over the interval's rest)."""
        if theta <= 0.0:
            return i, u[i]
        a, b = self.step(i, (1.0 - theta) * self.ds[i])
        return i + 1, a * (u[i] + theta * (u[i + 1] - u[i])) - b

    def coast_row(self, u, j, uj, e):
        """The coast from u_j at node j over the nodes [j, e] and the first node k > j at which it reaches the
        profile ``u`` (e + 1 when it does not by e)."""
        P = self.P[j:e + 1]
        row = P * ((uj / P[0] + self.C[j]) - self.C[j:e + 1])
        reach = np.flatnonzero(row[1:] >= u[j + 1:e + 1])
        return row, (j + 1 + int(reach[0])) if reach.size else e + 1

    def zones(self, brake):
        """(start, peak, end) of each braking zone in sequence indices: the last node before the brakes, the end of
        the braking run (first node not braking), the start being the previous zone's end (0 for the first)."""
        b = brake.astype(np.int8)
        on = np.flatnonzero(np.diff(b) == 1)        # k: not braking at k, braking at k + 1
        out, start = [], 0
        for p in on:
            rest = np.flatnonzero(~brake[p + 1:])
            end = p + 1 + (int(rest[0]) if rest.size else brake.size - 1 - p - 1)
            out.append((start, int(p), int(end)))
            start = int(end)
        return out

    def to_nodes(self, seq):
        out = np.empty(seq.size)
        out[self.nodes[:-1]] = seq[:-1]
        out[-1] = out[0] if self.periodic else seq[-1]
        return out


class _Zone:
    """The lift candidates of one braking zone (start i0, peak p, end e): the earliest lift node whose coast still
    meets the braking curve by e, and the value of a joule drawn at a lift node (computed when asked, kept)."""

    def __init__(self, q, u, i0, p, e, eta):
        self.q, self.u, self.p, self.e, self.eta = q, u, p, e, eta
        ii = np.arange(i0, p + 1)
        # the coast from each candidate evaluated at the zone's end: at or above the profile there = it met it
        at_e = q.P[e] * (u[ii] / q.P[ii] + q.C[ii] - q.C[e])
        ok = np.flatnonzero(at_e >= u[e])
        self.i_min = None if ok.size == 0 else i0 + int(ok[0])
        self._val: dict = {}
        self.meet: dict = {}
        self._last = None

    def value(self, i: int) -> float:
        """η · 2/M · Σ_k (P_k/P_i) w_k over the coast from node i (k = i ... meet − 1), w_k = |dt/du_k| of the
        profile with that coast (t = Σ 2 ds/(v_j + v_j+1): w_k = (1/v_k) Σ_adjacent ds/(v_j + v_j+1)²): the marginal
        time saved per joule drawn at the lift node, the coast carrying the extra u along as P_k/P_i
        (docs/physics-energy.md) [s/J]."""
        hit = self._val.get(i)
        if hit is not None:
            return hit
        q, u = self.q, self.u
        row, meet = q.coast_row(u, i, u[i], self.e)
        self.meet[i] = meet
        n = meet - i
        lft = 1 if i > 0 else 0
        v = np.empty(n + lft + (1 if meet < u.size else 0))
        np.sqrt(np.maximum(row[:n], 0.0), out=v[lft:lft + n])
        if lft:
            v[0] = math.sqrt(u[i - 1])
        if v.size > n + lft:
            v[-1] = math.sqrt(u[meet])
        vs = v[:-1] + v[1:]
        vs[vs <= 0.0] = np.inf
        j0 = i - lft
        q_int = q.ds[j0:j0 + vs.size] / (vs * vs)
        w = q_int[lft:lft + n].copy() if lft + n <= q_int.size else np.append(q_int[lft:], 0.0)
        if lft:
            w += q_int[:n]
        else:
            w[1:] += q_int[:n - 1]
        vk = v[lft:lft + n]
        w /= np.where(vk > 0.0, vk, np.inf)
        val = self.eta * 2.0 / q.mass[max(i - 1, 0)] * float(np.dot(q.P[i:meet], w)) / q.P[i]
        self._val[i] = val
        return val

    def lift(self, lam: float):
        """(i, theta) of the lift at price ``lam``: the first point where the value (decreasing along the zone,
        linear between the nodes) falls to λ; the earliest lift when it is below λ there, none (the peak) when
        it stays above.  The search gallops out from the previous call's lift (the prices of a search converge)."""
        lo, hi = self.i_min, self.p
        if lo is None:
            return None
        if self.value(lo) <= lam:
            return lo, 0.0
        if self.value(hi) > lam:
            return hi, 0.0
        g = self._last
        if g is not None and lo < g < hi:       # narrow [lo, hi] around the last lift: steps 1, 2, 4, ...
            step = 1
            if self.value(g) > lam:
                while g + step < hi and self.value(g + step) > lam:
                    step *= 2
                lo, hi = g + step // 2 if step > 1 else g, min(g + step, hi)
            else:
                while g - step > lo and self.value(g - step) <= lam:
                    step *= 2
                lo, hi = max(g - step, lo), g - step // 2 if step > 1 else g
        while hi - lo > 1:        # value(lo) > lam >= value(hi)
            mid = (lo + hi) // 2
            if self.value(mid) > lam:
                lo = mid
            else:
                hi = mid
        self._last = lo
        a, b = self.value(lo), self.value(hi)
        return lo, float((a - lam) / (a - b)) if a > b else 0.0


class _Coasting:
    """The coast transformations of the base laps (lift-and-coast) and of the optimal strategy's capped laps."""

    def __init__(self, circuit, ggv, em, base: Laps):
        from lapsim.solvers.qss import prepare_qss

        self.circuit, self.ggv, self.em, self.base = circuit, ggv, em, base
        self.p = prepare_qss(circuit, ggv)
        self.v_peak = float(max(np.max(base.flying.v), np.max(base.standing.v)))
        self.eta = float(em.eta)
        self._laps, self._zones = {}, {}
        seqs = [self._lap(base.flying, True), self._lap(base.standing, False)]
        self._base_keys = ((id(base.flying), True), (id(base.standing), False))
        self.d_max = max([float(q.s[p] - q.s[a]) for q in seqs for a, p, _e in q.zones(q.brake)] or [0.0])

    def _lap(self, res, periodic):
        key = (id(res), periodic)
        if key not in self._laps:
            self._laps[key] = (_Lap(self.circuit, self.em, res, periodic), res)
        return self._laps[key][0]

    def _zone(self, q, u, i0, p, e) -> "_Zone":
        """The zone's lift candidates (cached for the base laps, whose profiles do not change)."""
        key = (id(q), i0, p, e)
        z = self._zones.get(key)
        if z is None:
            z = _Zone(q, u, i0, p, e, self.eta)
            if any(q is self._laps[k][0] for k in self._base_keys):
                self._zones[key] = z
        return z

    def saving_model(self, counts):
        """A cheap estimate of the energy the optimal coasts save at a price λ (no cruise): per zone, the base
        lap's drive energy on the intervals the coast from the lift replaces (exact without regeneration for a
        lift at a node; linear between two nodes), times the lap's count.  Guides the search of λ
        (:func:`_optimal`); every result is the exact evaluation."""
        parts, by_peak = [], {}
        u_fly = self.base.flying.v ** 2
        for key, count in zip(self._base_keys, (counts[1], counts[0])):
            q, res = self._laps[key]
            ch = self.base.ch_f if key[1] else self.base.ch_s
            drive = np.where(ch["f_int"] > 0.0, ch["e_int"], 0.0)
            ints = q.nodes[:-1] if key[1] else np.arange(q.nodes.size - 1)
            D = np.concatenate(([0.0], np.cumsum(drive[ints])))
            u = res.v[q.nodes] ** 2
            for a, p, e in q.zones(q.brake):
                if not key[1] and int(q.nodes[p]) in by_peak and np.array_equal(u[a:e + 1], u_fly[a:e + 1]):
                    parts[by_peak[int(q.nodes[p])]][0] += count   # the standing lap's zone is the flying lap's
                    continue
                if key[1]:
                    by_peak[int(q.nodes[p])] = len(parts)
                parts.append([count, D, self._zone(q, u, a, p, e)])
        parts = [(c, D, z) for c, D, z in parts if z.i_min is not None]
        self.model_zones = [z for _c, _D, z in parts]

        def saved(lam):
            tot = 0.0
            for count, D, z in parts:
                i, th = z.lift(lam)
                if i >= z.p:
                    continue
                z.value(i)
                s0 = D[z.meet[i] - 1] - D[i]
                if th > 0.0:
                    z.value(i + 1)
                    s1 = D[z.meet[i + 1] - 1] - D[i + 1] if i + 1 < z.p else 0.0
                    s0 += th * (s1 - s0)
                tot += count * s0
            return tot

        return saved

    def lift_and_coast(self, d, counts) -> Laps:
        """Both laps with a coast from d metres before each braking point (clipped to the earliest lift that still
        meets the braking curve in its zone)."""
        def lift(q, u, i0, p, e):
            i_min = self._zone(q, u, i0, p, e).i_min
            if i_min is None:
                return None
            s_l = max(q.s[p] - d, q.s[i_min])
            i = min(max(int(np.searchsorted(q.s, s_l, side="right")) - 1, i_min), p)
            return i, (s_l - q.s[i]) / q.ds[i] if i < p else 0.0

        return self._apply(self.base.flying, self.base.standing, lift, counts, d)

    def optimal_at(self, lam, counts) -> Laps:
        """Both laps of ``optimal`` at the energy price ``lam`` [s/J]: the cruise cap v*(λ), then a coast from the
        point of each zone's acceleration where the marginal time saved per joule falls to λ."""
        from lapsim.solvers.qss import capped_qss, solve_prepared_laps

        v_cap = cruise_speed(self.em, lam)
        if v_cap < self.v_peak:
            fl, st = solve_prepared_laps(self.circuit, capped_qss(self.p, v_cap))
        else:
            fl, st, v_cap = self.base.flying, self.base.standing, None

        def lift(q, u, i0, p, e):
            return self._zone(q, u, i0, p, e).lift(lam)

        return self._apply(fl, st, lift, counts, lam, v_cap=v_cap)

    def _apply(self, fl, st, lift, counts, parameter, v_cap=None) -> Laps:
        from lapsim.solvers.qss import BRAKE, COAST, CORNER, CRUISE, result_of_speeds

        out = []
        u_f = None
        for res, periodic in ((fl, True), (st, False)):
            q = self._lap(res, periodic) if res is self.base.flying or res is self.base.standing else \
                _Lap(self.circuit, self.em, res, periodic)
            u = res.v[q.nodes] ** 2
            brake = res.limit[q.nodes] == BRAKE
            new = u.copy()
            coast = np.zeros(u.size, dtype=bool)
            same = None if periodic else (u == res_f.v[q.nodes] ** 2)   # where the standing lap is the flying one
            for a, p, e in q.zones(brake):
                if same is not None and same[a:e + 1].all():
                    continue   # its coast is the flying lap's: taken by the minimum with the flying lap below
                got = lift(q, u, a, p, e)
                if got is None or got[0] >= p:
                    continue
                j, uj = q.lift_at(u, *got)
                row, meet = q.coast_row(u, j, uj, e)
                if meet > e or meet <= j + (0 if j > got[0] else 1):
                    continue
                k = np.arange(j if j > got[0] else j + 1, meet)
                new[k] = np.minimum(row[k - j], u[k])
                coast[k] = True
            u_nodes = q.to_nodes(new)
            coast_nodes = np.zeros(u_nodes.size, dtype=bool)
            coast_nodes[q.nodes[coast]] = True
            if not periodic:
                # the standing lap hands over to the flying lap at s = length: never faster than it
                lower = u_nodes > u_f
                u_nodes = np.minimum(u_nodes, u_f)
                coast_nodes |= lower & coast_f
            else:
                u_f, coast_f, res_f = u_nodes, coast_nodes, res
            r = result_of_speeds(self.circuit, self.p, u_nodes, u_nodes, periodic, res.converged, res.rounds)
            limit = res.limit.copy()
            limit[coast_nodes] = COAST
            if v_cap is not None:
                cruise = (u_nodes >= v_cap * v_cap * (1 - 1e-12)) & (limit == CORNER) & \
                    (u_nodes < self.p.ulim * (1 - 1e-12))
                limit[cruise] = CRUISE
            out.append(dataclasses.replace(r, limit=limit))
        fl2, st2 = out
        em, g = self.em, self.ggv
        return evaluate(fl2, st2, em.channels(self.circuit, fl2, g), em.channels(self.circuit, st2, g), em, g,
                        counts, parameter)


def cruise_speed(em, lam: float) -> float:
    """v*(λ) = (η / (2 λ (k_drag + r_v2)))^(1/3): the singular arc of min ∫ (1/v + λ F/η) ds (docs/physics-energy.md)
    [m/s]; infinite for λ = 0 or no speed-dependent resistance."""
    k = float(em.k_drag + em.r_v2)
    if lam <= 0.0 or k <= 0.0:
        return math.inf
    return (float(em.eta) / (2.0 * lam * k)) ** (1.0 / 3.0)


def _optimal(circuit, ggv, em, base: Laps, counts, budget) -> Plan:
    """λ bracketed first by the coasts alone (from the smallest value at which any zone starts to coast, where
    the run is the unconstrained one, to the largest, where every zone coasts from its earliest lift), then, if
    that does not save enough, by the cruise down to :data:`V_CRUISE_MIN`."""
    coast = _Coasting(circuit, ggv, em, base)

    def at(lam):
        return coast.optimal_at(lam, counts)

    k = float(em.k_drag + em.r_v2)
    lam_hi = float(em.eta) / (2.0 * k * V_CRUISE_MIN ** 3) if k > 0.0 else 1.0
    saved = coast.saving_model(counts)
    zones = coast.model_zones
    lam_cruise = float(em.eta) / (2.0 * k * coast.v_peak ** 3) if k > 0.0 else lam_hi  # v*(λ) = the peak speed
    lam_lo = min([z.value(z.p) for z in zones] + [lam_cruise]) * (1.0 - 1e-9)
    lam_mid = min(max([z.value(z.i_min) for z in zones] or [lam_lo]) * (1.0 + 1e-9), lam_hi)
    lam_model = min(lam_mid, lam_cruise)   # the model holds without the cruise
    if zones and lam_model > lam_lo and base.energy_J - saved(lam_model) <= budget:
        plan = _guided(at, saved, lam_lo, lam_model, base, budget)
    else:
        mid = at(lam_mid) if lam_mid > lam_lo else base
        if mid.energy_J <= budget:
            plan = _search(at, (lam_mid, mid), (lam_lo, base), budget, "optimal", "lambda_s_per_J", log=True)
            plan.dtime_denergy = _marginal(at, plan.parameter, em)
            return plan
        least = at(lam_hi)
        if least.energy_J > budget:
            raise SolverError(_cannot_finish("optimal", least, budget, "cruise speed (m/s)", V_CRUISE_MIN))
        plan = _search(at, (lam_hi, least), (lam_mid, mid), budget, "optimal", "lambda_s_per_J", log=True)
    plan.dtime_denergy = _marginal(at, plan.parameter, em)
    return plan


#: relative step of λ in the finite difference of dT/dE with the drive-loss models
LAMBDA_STEP = 0.02


def _marginal(at, lam: float, em) -> float:
    """dT/dE at the optimum [s/J]: −λ (the price the optimum equalises, per joule of the channels' energy); with the
    drive-loss models, whose budget is the cells' energy (the I²R of a joule more is not in λ), the central
    difference of the run's time and energy at λ(1 ± :data:`LAMBDA_STEP`) (docs/physics-energy.md)."""
    if not em.losses:
        return -lam
    lo, hi = at(lam * (1.0 - LAMBDA_STEP)), at(lam * (1.0 + LAMBDA_STEP))
    de = hi.energy_J - lo.energy_J
    return (hi.time_s - lo.time_s) / de if de != 0.0 else -lam


def _guided(at, saved, lam_lo, lam_mid, base: Laps, budget) -> Plan:
    """λ where the exact energy meets the budget, the cheap saving model (:meth:`_Coasting.saving_model`) placing
    each exact evaluation: the model's root for the budget corrected by the last evaluation's model error, up to
    four times, then the Illinois search on the tightest bracket found."""
    y_lo, y_hi = math.log(lam_lo), math.log(lam_mid)

    f_lo, f_hi = base.energy_J - saved(lam_lo), base.energy_J - saved(lam_mid)

    def model_root(target):
        """The Illinois method on the model's energy in log λ (decreasing), to 1e-6 of the budget."""
        ill = Illinois(y_hi, f_hi - target, y_lo, f_lo - target)    # feasible: at or below the target
        for _ in range(60):
            if ill.w_f <= 0.0 and -ill.w_f <= 1e-6 * budget:
                break
            m = ill.next()
            fm = base.energy_J - saved(math.exp(m)) - target
            if fm > 0.0:
                ill.infeasible(m, fm)
            else:
                ill.feasible(m, fm)
            if abs(ill.y_f - ill.y_i) < 1e-12:
                break
        return math.exp(ill.y_f)

    feas, infeas = None, (lam_lo, base)
    target = budget * (1.0 - 2e-5)
    for _ in range(4):
        lam = model_root(target)
        laps = at(lam)
        if laps.energy_J <= budget:
            if feas is None or lam < feas[0]:
                feas = (lam, laps)
            if budget - laps.energy_J <= E_RTOL * budget:
                break
        elif lam > infeas[0]:
            infeas = (lam, laps)
        # the model's error at λ, assumed the same near it: aim the model below the budget by it
        target = budget * (1.0 - 2e-5) - (laps.energy_J - (base.energy_J - saved(lam)))
    if feas is None:
        feas = (lam_mid, at(lam_mid))
    return _search(at, feas, infeas, budget, "optimal", "lambda_s_per_J", log=True)
