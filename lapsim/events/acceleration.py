"""Acceleration event: a standing start over the straight (FS/FSAE D.9), integrated in time.

Model (docs/physics-longitudinal.md): the quasi-steady straight-line model of
:class:`lapsim.vehicle.powertrain.Longitudinal` gives the acceleration a(v, gear) — drive force from the
powertrain or the tires (μx at the current loads, quasi-steady longitudinal transfer solved consistently with
that acceleration), drag, downforce, rolling resistance, rotating inertia, front-wheel lift — and a(v) with the
drive cut during a shift.  Since it depends on (v, gear, shifting) only, it is evaluated once per car on a
uniform speed grid (``dv``, default 0.05 m/s, linear between the nodes) and the state (x, v, gear, shift timer)
is integrated in time by classical RK4 with a fixed step (``dt``, default 10 ms), with

* upshifts at the speed where the next gear gives more wheel force (or at the rev limit), located exactly inside
  the step by cubic Hermite interpolation of v(t) and the step cut there; the drive is off for ``shift_time``
  (the step is cut at the end of the shift);
* the start line (x = staging), the finish (x = staging + length) and 100 km/h located by Hermite interpolation.

The integrator is one kernel, :func:`lapsim.events.acceleration_jit.run` (one call per variant, each with its own
step cuts and events: no shared step control); :func:`solve_batch` builds the a(v, gear) tables of many cars at
once.  (The numpy twins ``simulate``/``simulate_one`` were removed, issue 16.)

``time_s`` runs from the start line to the finish line; ``time_0_100_s`` from the start of motion (t = 0, at
rest ``staging`` behind the line).  Trace distance ``s_m`` is from the start line (negative while staging),
``x_m`` from the rest position.
"""

from __future__ import annotations


import numpy as np

from lapsim.constants import G
from lapsim.errors import InputError, SolverError
from lapsim.numerics import linspace_rows
from lapsim.results import Result
from lapsim.tires import clips

DEFAULT_TRACK = "acceleration"

#: default integration step (s) and speed-grid spacing (m/s) of the a(v, gear) table
DT = 0.01
DV = 0.05
V_100 = 100.0 / 3.6
T_MAX = 300.0
#: a single car whose rev-limited top speed (×1.02) is below this (m/s) is tabulated up to it (no speed bound)
V_TABLE_DIRECT = 80.0


def _options(options):
    from lapsim.events import reject_options

    reject_options("acceleration", options, ("dt", "dv", "batched"))
    dt = float(options.get("dt", DT))
    dv = float(options.get("dv", DV))
    if not (0 < dt <= 0.05):
        raise InputError(f"dt must be in (0, 0.05] s, got {dt:g}")
    if not (0 < dv <= 1.0):
        raise InputError(f"dv must be in (0, 1] m/s, got {dv:g}")
    return dt, dv


def _track_params(track):
    length = float(getattr(track, "length", 75.0))
    staging = float(getattr(track, "staging", 0.3))
    if getattr(track, "kind", "acceleration") != "acceleration":
        raise InputError(f"the acceleration event needs an acceleration track (kind = \"acceleration\"), got "
                         f"kind = \"{track.kind}\"")
    return length, staging


def table_shift_speeds(v, force):
    """Upshift speed per gear from the tabulated powertrain force (slip included): the first v where gear g+1
    gives more force than gear g (which includes gear g reaching its rev limit); inf for the top gear."""
    ng = force.shape[0]
    out = np.full(ng, np.inf)
    for g in range(ng - 1):
        d = force[g + 1] - force[g]
        idx = np.nonzero((d > 1e-9 * (1.0 + np.abs(force[g]))) & (v > 0))[0]
        if idx.size:
            i = idx[0]
            d0, d1 = d[i - 1], d[i]
            out[g] = v[i - 1] + (v[i] - v[i - 1]) * (-d0) / (d1 - d0) if d1 != d0 else v[i]
    return np.maximum.accumulate(out)


def _group_tables(batch, dv, distance):
    """The a(v, gear) tables of one :class:`lapsim.vehicle.powertrain.DriveBatch`: a list of ((1 + G, nv) table,
    (G,) v_up) and the node channels of the fixed point (a dict of (n, G·nv) arrays, see
    DriveBatch.state(full=False)).  Row 0 of a table is the drive cut, row 1 + g gear g."""
    n = batch.n
    # speed extent of the table: the reachable-speed bound sqrt(2·a_hi·distance)·1.1 + 1, a_hi the largest
    # min(tire limit, powertrain force/m) on 16 speeds up to the rev-limited top speed, except for a single car
    # whose rev-limited top speed (×1.02) is below V_TABLE_DIRECT: tabulated up to that (cheaper for one car than
    # the bound's root).  Any upper bound of the reachable speed gives the same run, bit for bit: nodes beyond it
    # are never read, and every node is computed on its own.
    v_top = np.array([lon.pt.top_speed_rev() for lon in batch.lons])
    v_max = v_top * 1.02
    if n > 1 or np.any(v_max > V_TABLE_DIRECT):
        vc = linspace_rows(0.0, np.minimum(v_top, 150.0), 16)
        a_t = batch.traction_accel(vc)
        f_max = batch.max_drive_force(vc)
        a_hi = np.maximum(np.max(np.minimum(a_t, f_max / batch.m), axis=1), 0.5)
        v_max = np.minimum(v_max, np.sqrt(2.0 * a_hi * distance) * 1.1 + 1.0)
    nv_k = np.ceil(v_max / dv).astype(np.int64) + 2
    nv = int(nv_k.max())
    v = np.arange(nv) * dv
    ng = batch.g_max
    vb = np.broadcast_to(v, (n, nv))
    lift = batch.a_lift(vb)
    a_tr = batch.traction_accel(vb, lift=lift)
    # the drive cut (gear 0, shifting) and every gear at every node
    vv = np.tile(v, (n, ng + 1))
    gg = np.broadcast_to(np.r_[np.zeros(nv, dtype=np.int64), np.repeat(np.arange(ng), nv)], (n, (ng + 1) * nv))
    ss = np.broadcast_to(np.r_[np.ones(nv, dtype=bool), np.zeros(ng * nv, dtype=bool)], gg.shape)
    ch = batch.state(vv, gg, ss, a_traction=np.tile(a_tr, (1, ng + 1)), full=False, lift=np.tile(lift, (1, ng + 1)))
    ax, force = ch["ax"].reshape(n, ng + 1, nv), ch["M"].reshape(n, ng + 1, nv)
    out = []
    for k in range(n):
        gk, nk = int(batch.n_gears[k]), int(nv_k[k])
        table = ax[k, :gk + 1, :nk].copy()
        out.append((table, table_shift_speeds(v[:nk], force[k, 1:gk + 1, :nk])))
    return out, {key: x[:, nv:] for key, x in ch.items()}


def prepare_batch(cars, dv=DV, distance=75.3):
    """Straight-line models, a(v, gear) tables and upshift speeds of many cars at once.

    Returns (lons, batches, preps): ``lons[k]`` the :class:`Longitudinal` of car k, ``batches`` a list of
    (:class:`DriveBatch`, member indices, node channels) and ``preps[k]`` = (table (1 + G, nv), v_up (G,)).
    Grip tables are built together (each tire model evaluated once on the stacked load grids), the tables per
    batch signature with the parameters stacked on a leading variant axis.
    """
    from lapsim.vehicle.powertrain import DriveBatch, batch_signature, longitudinal_many

    lons = longitudinal_many(cars)
    groups: dict = {}
    for k, lon in enumerate(lons):
        groups.setdefault(batch_signature(lon), []).append(k)
    preps = [None] * len(cars)
    batches = []
    for members in groups.values():
        batch = DriveBatch([lons[k] for k in members])
        tabs, channels = _group_tables(batch, dv, distance)
        batches.append((batch, members, channels))
        for k, prep in zip(members, tabs):
            preps[k] = prep
    return lons, batches, preps


def solve_batch(cars, track, options=None):
    """Solve the acceleration event for several cars at once (one integration, per-variant events).

    A variant's result does not depend on the other cars of the batch: tables, step cuts, event location and
    the trace solve are per variant (and for one car this is :func:`solve`)."""
    options = dict(options or {})
    dt, dv = _options(options)
    length, staging = _track_params(track)
    cars = list(cars)
    for car in cars:  # (a batch that raises is solved car by car: only the linear-tire cars fail)
        car.require_finite_grip("the acceleration's traction limit")
    # the runs' tire clippings (the grip tables' are not the runs'; a batch's trace states are evaluated
    # together, so its cars share one log)
    with clips.recording() as log:
        lons, batches, preps = prepare_batch(cars, dv, staging + length)
        shift_time = np.array([lon.pt.shift_time for lon in lons])
        single = len(cars) == 1 and not options.get("batched")
        sim = _simulate(preps, shift_time, staging, length, dt, dv, single)
        return _results(cars, lons, batches, preps, sim, track, length, staging, dt, dv, log)


def _simulate(preps, shift_time, staging, length, dt, dv, single, v_mark=V_100, t_max=T_MAX):
    """The runs of the variants by :func:`lapsim.events.acceleration_jit.run` (one call per variant): a dict of
    per-variant arrays ``t_line``, ``t_finish``, ``v_finish``, ``t_mark`` (s, s, m/s, s), lists ``shifts``
    [(t, v, gear)], ``events`` [(t, x, v, gear, shifting)] and the step history ``hist_each`` (t, x, v, gear,
    shifting) per variant.

    preps: per variant (table (1 + G, Nv) of a(v, gear) with the shift row, m/s² on the ``dv`` grid; upshift speeds
    (G,), m/s); shift_time (n,), s; staging, length: m; dt: s."""
    from lapsim.events import acceleration_jit as kern

    n = len(preps)
    out = {"t_line": np.empty(n), "t_finish": np.empty(n), "v_finish": np.empty(n), "t_mark": np.empty(n),
           "shifts": [], "events": [], "hist_each": [], "steps": 0}
    bad = []
    for k, (table, vu) in enumerate(preps):
        ok, t_line, t_fin, v_fin, t_mark, steps, hist, ev, sh = kern.run(
            np.ascontiguousarray(table, dtype=float), float(dv), np.ascontiguousarray(vu, dtype=float),
            float(shift_time[k]), float(staging), float(length), float(dt), float(v_mark), float(t_max))
        if not ok:
            bad.append(k)
            continue
        out["t_line"][k], out["t_finish"][k], out["v_finish"][k], out["t_mark"][k] = t_line, t_fin, v_fin, t_mark
        out["steps"] = max(out["steps"], steps)
        out["shifts"].append([(float(a), float(b), int(c)) for a, b, c in sh])
        out["events"].append([(float(a), float(b), float(c), int(d), bool(e)) for a, b, c, d, e in ev])
        out["hist_each"].append((hist[:, 0], hist[:, 1], hist[:, 2], hist[:, 3].astype(np.int64), hist[:, 4] != 0.0))
    if bad:
        if single:
            raise SolverError(f"acceleration: did not reach the finish within {t_max:g} s (top speed too low or "
                              "no drive force)")
        raise SolverError(f"acceleration: variant(s) {bad} did not reach the finish within {t_max:g} s (top speed "
                          "too low or no drive force)")
    return out


def solve(car, track, options):
    """Acceleration event of one car (see the module docstring)."""
    return solve_batch([car], track, options)[0]


def _fraction_positive(m0, m1):
    """Share of a step on which a linearly interpolated margin is > 0, elementwise on 2-d arrays m0, m1 (the
    run's margins at the steps' two ends): :func:`lapsim.events.acceleration_jit.fraction_positive`."""
    from lapsim.events import acceleration_jit

    return acceleration_jit.fraction_positive(np.asarray(m0, dtype=float), np.asarray(m1, dtype=float))


def _trace_rows(sim, k):
    """(t, x, v, gear, shifting) arrays of variant k: the steps before the finish and the exact events, in time
    order (stable: the two rows of a shift boundary keep their order), exact repeats dropped."""
    ht, hx, hv, hg, hs = sim["hist_each"][k]
    t_fin = float(sim["t_finish"][k])
    keep = ht < t_fin - 1e-12
    ev = sim["events"][k]
    t = np.concatenate([ht[keep], [r[0] for r in ev]])
    x = np.concatenate([hx[keep], [r[1] for r in ev]])
    v = np.concatenate([hv[keep], [r[2] for r in ev]])
    g = np.concatenate([hg[keep], np.array([r[3] for r in ev], dtype=np.int64)]).astype(np.int64)
    s = np.concatenate([hs[keep], np.array([r[4] for r in ev], dtype=bool)]).astype(bool)
    order = np.argsort(t, kind="stable")
    t, x, v, g, s = t[order], x[order], v[order], g[order], s[order]
    keep = np.ones(len(t), dtype=bool)
    keep[1:] = (t[1:] - t[:-1] > 1e-12) | (s[1:] != s[:-1]) | (g[1:] != g[:-1])
    return t[keep], x[keep], np.maximum(v[keep], 0.0), g[keep], s[keep]


def _slip_check(rows, st, conv, v_up, dv):
    """The slip fixed point's unconverged elements of one run (LongState.converged, docs/physics-longitudinal.md
    §1): raise :class:`SolverError` if the run reads one — a trace point, a table node of a gear in the speed
    range driven in it (one node of margin for the Runge-Kutta stages), or a node the upshift speeds were
    found from (gears g and g+1 up to v_up[g]) — else return a note on the unread ones (or None).

    ``conv``: (G, nv) converged flags of the table nodes (row g = 0-based gear g), ``v_up`` (G,)."""
    _t, _x, v, gear, shifting = rows
    bad_trace = ~np.asarray(st.converged, dtype=bool)
    if bad_trace.any():
        i = np.flatnonzero(bad_trace)
        raise SolverError(f"acceleration: the driven-wheel slip did not converge at {len(i)} trace point(s) "
                          f"(first: gear {int(gear[i[0]]) + 1}, v = {float(v[i[0]]):.3f} m/s)")
    ng, nv = conv.shape
    bad = ~conv
    if not bad.any():
        return None
    read = np.zeros(conv.shape, dtype=bool)
    for g in range(ng):
        m = (gear == g) & ~shifting
        if m.any():
            i0 = int(np.floor(v[m].min() / dv))
            i1 = int(np.floor(v[m].max() / dv)) + 2
            read[g, max(i0, 0):min(i1, nv - 1) + 1] = True
        if g < ng - 1:  # the upshift speed of gear g compared gears g and g+1 up to it
            top = nv - 1 if not np.isfinite(v_up[g]) else min(int(np.floor(v_up[g] / dv)) + 1, nv - 1)
            read[g:g + 2, :top + 1] = True
    hit = bad & read
    if hit.any():
        g, i = (int(x[0]) for x in np.nonzero(hit))
        raise SolverError(f"acceleration: the driven-wheel slip did not converge at {int(hit.sum())} a(v, gear) "
                          f"table node(s) the run reads (first: gear {g + 1}, v = {i * dv:.3f} m/s)")
    g, i = (int(x[0]) for x in np.nonzero(bad))
    return (f"the driven-wheel slip did not converge at {int(bad.sum())} a(v, gear) table node(s) the run never "
            f"reads (first: gear {g + 1}, v = {i * dv:.3f} m/s); the result does not depend on them")


def _results(cars, lons, batches, preps, sim, track, length, staging, dt, dv, log):
    from lapsim.vehicle.powertrain import LongState

    rows = [_trace_rows(sim, k) for k in range(len(cars))]
    states = [None] * len(cars)
    slip_notes = [None] * len(cars)
    for batch, members, ch in batches:  # the trace channels: the quasi-steady state at the trace points
        kk = np.array([len(rows[k][0]) for k in members])
        K = int(kk.max())
        v = np.zeros((len(members), K))
        g = np.zeros((len(members), K), dtype=np.int64)
        s = np.zeros((len(members), K), dtype=bool)
        for i, k in enumerate(members):
            _, _, v[i, :kk[i]], g[i, :kk[i]], s[i, :kk[i]] = rows[k]
        st = batch.state(v, g, s)
        ng = batch.g_max
        conv = ch["converged"].reshape(len(members), ng, -1)
        for i, k in enumerate(members):
            states[k] = LongState(**{f: getattr(st, f)[i, :kk[i]] for f in LongState.__dataclass_fields__})
            table, v_up = preps[k]
            gk, nk = table.shape[0] - 1, table.shape[1]
            slip_notes[k] = _slip_check(rows[k], states[k], conv[i, :gk, :nk], v_up, dv)
    return [_result(car, lon, sim, k, rows[k], states[k], preps[k][0], track, length, staging, dt, log,
                    slip_notes[k]) for k, (car, lon) in enumerate(zip(cars, lons))]


def _result(car, lon, sim, k, rows, st, table, track, length, staging, dt, log, slip_note=None):
    t, x, v, gear, shifting = rows
    t_fin = float(sim["t_finish"][k])

    # time per limiting regime from margins interpolated along each step
    h = np.diff(t)
    big = 1e6  # stands in for an absent (infinite) limit so margins stay finite
    a_mo, a_tr, a_li = (np.minimum(a, big) for a in (st.a_motor, st.a_traction, st.a_lift))
    m_tr = a_mo - a_tr                                   # > 0: tires limit
    m_wh = np.minimum(a_mo, a_tr) - a_li + 1e-9          # ≥ 0: front lift limits (the roots are capped at it)
    m_pw = np.minimum(st.torque_force, big) - np.minimum(st.power_force, big)  # > 0: power limits
    drive = ~(shifting[:-1] & shifting[1:])  # a step with the drive cut has both ends shifting
    sh = ~drive
    m = np.stack((m_wh, m_tr, m_pw))
    fp_wh, fp_tr, fp_pw = _fraction_positive(m[:, :-1], m[:, 1:])  # elementwise: the three margins in one call
    f_wh = fp_wh * drive
    f_tr = fp_tr * drive * (1 - f_wh)
    f_mo = drive * (1 - f_wh) - f_tr
    f_pw = fp_pw * f_mo
    f_tq = f_mo - f_pw
    # from the start of motion to the finish
    trac_s, torq_s, pow_s, wh_s, sh_s = (float(np.sum(h * f)) for f in (f_tr, f_tq, f_pw, f_wh, sh))

    t_line = float(sim["t_line"][k])
    t_mark = sim["t_mark"][k]
    v_trap = float(sim["v_finish"][k])
    shifts = sim["shifts"][k]
    summary = {
        "time_s": t_fin - t_line,
        "trap_speed_mps": v_trap,
        "trap_speed_kph": v_trap * 3.6,
        "time_from_rest_s": t_fin,
        "time_to_line_s": t_line,
        "shifts": len(shifts),
        "gear_final": int(gear[-1]) + 1,
        "ax_peak_g": float(np.max(st.ax) / G),
        "ax_launch_g": float(table[1, 0] / G),  # first gear at rest (the table's first node)
        "traction_limited_s": trac_s,
        "torque_limited_s": torq_s,
        "power_limited_s": pow_s,
        "wheelie_limited_s": wh_s,
        "shifting_s": sh_s,
        "power_peak_W": float(np.max(st.power)),
        "length_m": length,
        "staging_m": staging,
        "dt_s": dt,
    }
    if np.isfinite(t_mark):  # absent when the car does not reach 100 km/h before the finish
        summary["time_0_100_s"] = float(t_mark)

    def trace():
        import pandas as pd

        from lapsim.constants import CORNERS
        from lapsim.vehicle.powertrain import MODE_NAMES

        fz = st.fz
        return pd.DataFrame({
            "t_s": t, "s_m": x - staging, "x_m": x, "v_mps": v, "ax_mps2": st.ax, "ax_g": st.ax / G,
            "gear": gear + 1, "shifting": shifting, "mode": np.array(MODE_NAMES, dtype=object)[st.mode],
            "rpm": st.rpm, "kappa": st.kappa, "drive_force_N": st.drive_force,
            "traction_limit_N": st.traction_limit, "powertrain_force_N": st.motor_force, "drag_N": st.drag,
            "rolling_resistance_N": st.rolling, **{f"fz_{c}_N": fz[:, i] for i, c in enumerate(CORNERS)},
            "power_W": st.power,
        })

    notes = [] if slip_note is None else [slip_note]
    if wh_s > 0:
        notes.append(f"front wheels unloaded (wheelie-limited) for {wh_s:.3f} s: the drive force was held at "
                     "the value that keeps the front load at 0")
    notes.extend(log.notes(getattr(lon, "tire_models", None) or car.tires()))
    meta = track.as_metadata() if hasattr(track, "as_metadata") else {"length_m": length, "staging_m": staging}
    return Result(event="acceleration", car=car, summary=summary, trace=trace, track=meta, notes=notes)
