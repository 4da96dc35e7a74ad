"""The simulation laid over a log: channels over distance, Δt, the logged g-g against the car's GGV, and the time
differences per sector and per corner.

**Alignment.**  The log's lap distance is ∫ v dt from the lap's start; it is scaled to the simulated lap's length
(the ratio, ``distance_scale``, is reported: a wheel-speed or GPS-speed scale error shows up here).  Both runs are
then interpolated on a common distance grid every :data:`GRID_M` metres: speed, ax, ay, and time; Δt(s) =
t_log(s) − t_sim(s) (positive: the driver is behind the model).

**Envelope use.**  For a logged sample (v, ax, ay) the use u is the fraction of the car's GGV in that direction:
the point λ·(ax, ay) with the largest λ still inside the envelope at speed v (|ay| ≤ ay_max(v),
ax_min(v, ay) ≤ ax ≤ ax_max(v, ay)) is found by bisection, and u = 1/λ (u = 1 on the boundary, > 1 outside: the
car did more than the model allows there).  Samples below :data:`V_MIN_USE` and with |a| < :data:`A_MIN_USE` are left
out (the direction of a tiny acceleration is noise).

**Sectors** are the track's (``sectors_m`` of the result's track), else three of equal length (said so in the
summary).  **Corners** are the runs of the simulated path where |κ| ≥ 1/:data:`CORNER_RADIUS_M` (gaps under 5 m
merged, runs under 3 m dropped), numbered along the lap; each gets its time in the log and in the simulation, the
minimum speeds and the envelope use of the logged samples in it (mean and 90th percentile).
"""

from __future__ import annotations

import numpy as np

from lapsim.constants import CORNERS
from lapsim.errors import InputError
from lapsim.logs.laps import lap_distance

GRID_M = 0.5
CORNER_RADIUS_M = 60.0
V_MIN_USE = 3.0
A_MIN_USE = 2.0


def envelope_use(ggv, v, ax, ay, iterations: int = 40):
    """u = |a| / |a on the envelope boundary in the same direction| at speed v (vectorised bisection)."""
    v = np.asarray(v, dtype=float)
    ax = np.asarray(ax, dtype=float)
    ay = np.abs(np.asarray(ay, dtype=float))   # the envelope is symmetric in ±ay
    v_c = np.clip(v, 0.0, ggv.v_top)

    def inside(lam):
        x, y = lam * ax, lam * ay
        aym = np.asarray(ggv.ay_max(v_c), dtype=float)
        yy = np.minimum(y, aym)
        return (y <= aym) & (x <= np.asarray(ggv.ax_max(v_c, yy), float)) & (x >= np.asarray(ggv.ax_min(v_c, yy),
                                                                                              float))

    lo = np.zeros_like(v)
    hi = np.ones_like(v)
    for _ in range(60):                      # grow hi until it is outside (at most 2^60)
        grow = inside(hi)
        if not grow.any():
            break
        lo = np.where(grow, hi, lo)
        hi = np.where(grow, 2 * hi, hi)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        ok = inside(mid)
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    lam = 0.5 * (lo + hi)
    return 1.0 / lam


def corners(s, curvature, radius: float = CORNER_RADIUS_M, merge_m: float = 5.0, min_m: float = 3.0):
    """[(start, end, direction)] of the runs where |κ| ≥ 1/radius."""
    from lapsim.logs.read import true_runs

    hot = np.abs(curvature) >= 1.0 / radius
    runs = [[s[a], s[min(b, s.size - 1)]] for a, b in true_runs(hot)]
    merged: list = []
    for a, b in runs:
        if merged and a - merged[-1][1] < merge_m:
            merged[-1][1] = b
        else:
            merged.append([a, b])
    out = []
    for a, b in merged:
        if b - a < min_m:
            continue
        m = (s >= a) & (s <= b)
        sign = np.sign(np.sum(curvature[m]))
        out.append((float(a), float(b), "left" if sign > 0 else "right"))
    return out


#: The four-wheel channels of a lap trace (:mod:`lapsim.events.wheels`) laid over the log's channel of the same
#: quantity when both have it: (trace column, log channel key).
WHEEL_CHANNELS = (("steering_wheel_deg", "steer"), ("beta_deg", "body_slip")) + tuple(
    (f"fz_{c}_N", f"wheel_load_{c}") for c in CORNERS) + tuple(
    (f"damper_travel_{c}_m", f"damper_{c}") for c in CORNERS)


def _sim_columns(trace):
    need = ("s_m", "t_s", "v_mps", "ax_mps2", "ay_mps2")
    missing = [c for c in need if c not in trace.columns]
    if missing:
        raise InputError(f"the result has no {', '.join(missing)}: overlay needs a lap or autocross result "
                         "(lapsim run lap|autocross)")
    cols = {c: trace[c].to_numpy(dtype=float) for c in need + tuple(w for w, _ in WHEEL_CHANNELS)
            if c in trace.columns}
    if "curvature_1pm" in trace.columns:
        cols["curvature_1pm"] = trace["curvature_1pm"].to_numpy(dtype=float)
    else:
        v = np.maximum(cols["v_mps"], 1.0)
        cols["curvature_1pm"] = cols["ay_mps2"] / v ** 2
    s = cols["s_m"]
    if np.any(np.diff(s) < 0):
        raise InputError("the result's distance decreases: overlay needs one lap or run (lap, autocross)")
    return cols


def overlay(trace, metadata, log, lap, ggv) -> dict:
    """Everything ``lapsim log overlay`` reports and draws: {"summary": {...}, "series": {...}}."""
    sim = _sim_columns(trace)
    log.require(("speed",), "an overlay needs the logged speed")
    L_sim = float(sim["s_m"][-1] - sim["s_m"][0])
    t_seg, s_log, scale = lap_distance(log, lap, L_sim)
    L_log = float(s_log[-1] / scale)

    def at(values):
        return np.interp(t_seg, log.t, values)

    t_log = t_seg - t_seg[0]
    s0 = sim["s_m"][0]
    n = max(int(np.ceil(L_sim / GRID_M)), 2)
    grid = np.linspace(0.0, L_sim, n + 1)
    keep = np.concatenate(([True], np.diff(s_log) > 1e-9))
    series = {"s_m": grid}
    ss = sim["s_m"] - s0
    keep_sim = np.concatenate(([True], np.diff(ss) > 1e-12))
    for name, col in (("v_mps", "speed"), ("ax_mps2", "ax"), ("ay_mps2", "ay")):
        series[f"sim_{name}"] = np.interp(grid, ss[keep_sim], sim[name][keep_sim])
        if log.has(col):
            series[f"log_{name}"] = np.interp(grid, s_log[keep], at(log.get(col))[keep])
    extra = {}   # the four-wheel channels both have: RMS of log − sim where the simulation has a value
    for name, col in WHEEL_CHANNELS:
        if name in sim and log.has(col):
            series[f"sim_{name}"] = np.interp(grid, ss[keep_sim], sim[name][keep_sim])  # NaN: no trim there
            series[f"log_{name}"] = np.interp(grid, s_log[keep], at(log.get(col))[keep])
            d = series[f"log_{name}"] - series[f"sim_{name}"]
            d = d[np.isfinite(d)]
            if d.size:
                base, unit = name.rsplit("_", 1)
                extra[f"{base}_rms_diff_{unit}"] = float(np.sqrt(np.mean(d * d)))
    t_sim = np.interp(grid, ss[keep_sim], sim["t_s"][keep_sim] - sim["t_s"][0])
    t_lg = np.interp(grid, s_log[keep], t_log[keep])
    series["sim_t_s"], series["log_t_s"], series["dt_s"] = t_sim, t_lg, t_lg - t_sim
    k_grid = np.interp(grid, ss[keep_sim], sim["curvature_1pm"][keep_sim])

    # envelope use of the logged samples (those with ax and ay)
    use = None
    if log.has("ax") and log.has("ay"):
        v, ax, ay = at(log.get("speed")), at(log.get("ax")), at(log.get("ay"))
        ok = (v >= V_MIN_USE) & (np.hypot(ax, ay) >= A_MIN_USE)
        use = np.full(t_seg.size, np.nan)
        if ok.any():
            use[ok] = envelope_use(ggv, v[ok], ax[ok], ay[ok])
        series["gg_ax_mps2"], series["gg_ay_mps2"], series["gg_v_mps"], series["gg_use"] = ax, ay, v, use
        series["gg_s_m"] = s_log

    def t_at(tt, x):
        return float(np.interp(x, grid, tt))

    def stats(a, b):
        out = {"time_sim_s": t_at(t_sim, b) - t_at(t_sim, a), "time_log_s": t_at(t_lg, b) - t_at(t_lg, a)}
        out["delta_s"] = out["time_log_s"] - out["time_sim_s"]
        m = (grid >= a) & (grid <= b)
        out["v_min_sim_mps"] = float(np.min(series["sim_v_mps"][m]))
        out["v_min_log_mps"] = float(np.min(series["log_v_mps"][m]))
        if use is not None:
            mu = (s_log >= a) & (s_log <= b) & np.isfinite(use)
            if mu.any():
                out["envelope_use_mean"] = float(np.mean(use[mu]))
                out["envelope_use_p90"] = float(np.percentile(use[mu], 90))
        return out

    sectors_m = [float(x) for x in ((metadata.get("track") or {}).get("sectors_m") or [])]
    sector_source = "track"
    if not sectors_m:
        sectors_m, sector_source = [L_sim / 3, 2 * L_sim / 3], "thirds"
    bounds = [0.0] + sectors_m + [L_sim]
    sectors = [{"sector": i + 1, "start_m": a, "end_m": b, **stats(a, b)}
               for i, (a, b) in enumerate(zip(bounds[:-1], bounds[1:]))]
    corner_list = []
    for i, (a, b, direction) in enumerate(corners(grid, k_grid)):
        m = (grid >= a) & (grid <= b)
        entry = {"corner": i + 1, "start_m": a, "end_m": b, "direction": direction,
                 "radius_min_m": float(1.0 / np.max(np.abs(k_grid[m]))), **stats(a, b)}
        if "log_steering_wheel_deg" in series:   # steering beyond the model's, towards the turn
            d = series["log_steering_wheel_deg"][m] - series["sim_steering_wheel_deg"][m]
            d = d[np.isfinite(d)]
            if d.size:
                entry["steering_wheel_excess_deg"] = float((1.0 if direction == "left" else -1.0) * np.mean(d))
        corner_list.append(entry)
    summary = {"lap": None if lap is None else lap.number, "time_sim_s": float(t_sim[-1]),
               "time_log_s": float(t_lg[-1]), "delta_s": float(t_lg[-1] - t_sim[-1]), "distance_sim_m": L_sim,
               "distance_log_m": L_log, "distance_scale": scale,
               "speed_rms_diff_mps": float(np.sqrt(np.mean((series["log_v_mps"] - series["sim_v_mps"]) ** 2))),
               **extra, "sectors_from": sector_source, "sectors": sectors, "corners": corner_list}
    if use is not None and np.isfinite(use).any():
        summary["envelope_use_mean"] = float(np.nanmean(use))
        summary["envelope_use_p90"] = float(np.nanpercentile(use, 90))
    return {"summary": summary, "series": series}


def plot_overlay(result: dict, ggv, path, title: str = ""):
    """Speed, ax, ay, Δt over distance (sim and log) and the logged g-g over the GGV; written atomically."""
    from lapsim.constants import G
    from lapsim.plots import style

    se, su = result["series"], result["summary"]
    wheel = [name for name, _ in WHEEL_CHANNELS if f"log_{name}" in se and not name.startswith("damper_")]
    damper = [name for name, _ in WHEEL_CHANNELS if f"log_{name}" in se and name.startswith("damper_")]
    rows = 2 + bool(wheel) + bool(damper)
    fig, axes = style.figure(rows, 3, figsize=(15.0, 8.0 + 3.5 * (rows - 2)))
    s = se["s_m"]
    panels = [(axes[0, 0], "v_mps", 3.6, "speed [km/h]"), (axes[0, 1], "ax_mps2", 1 / G, "ax [g]"),
              (axes[1, 0], "ay_mps2", 1 / G, "ay [g]")]
    for ax, key, f, ylabel in panels:
        ax.plot(s, se[f"sim_{key}"] * f, color=style.COLORS["a"], label="simulation", gid=f"sim:{key}")
        if f"log_{key}" in se:
            ax.plot(s, se[f"log_{key}"] * f, color=style.COLORS["b"], label="log", gid=f"log:{key}", lw=1.0)
        style.label(ax, "distance [m]", ylabel)
        ax.legend(loc="best")
    ax = axes[1, 1]
    ax.plot(s, se["dt_s"], color=style.COLORS["baseline"], gid="dt")
    ax.axhline(0.0, color="#999999", lw=0.8)
    for c in su["corners"]:
        ax.axvspan(c["start_m"], c["end_m"], color=style.COLORS["corner"], alpha=0.25, lw=0)
    style.label(ax, "distance [m]", "Δt = t_log − t_sim [s]", f"Δt {su['delta_s']:+.3f} s (corners shaded)")
    gg = axes[0, 2]
    if "gg_ax_mps2" in se:
        vmax = float(np.nanmax(se["gg_v_mps"]))
        for k, v in enumerate(np.linspace(max(V_MIN_USE, 0.3 * vmax), vmax, 4)):
            aym = float(np.asarray(ggv.ay_max(v)))
            ay = aym * np.linspace(0, 1, 41)
            axp, axn = ggv.ax_max(v, ay) * np.ones_like(ay), ggv.ax_min(v, ay) * np.ones_like(ay)
            xs = np.concatenate((ay, ay[::-1], -ay, -ay[::-1])) / G
            ys = np.concatenate((axp, axn[::-1], axn, axp[::-1])) / G
            gg.plot(xs, ys, color=style.CYCLE[k], lw=1.0, label=f"GGV {v * 3.6:.0f} km/h", gid=f"ggv:{v:.2f}")
        sc = gg.scatter(se["gg_ay_mps2"] / G, se["gg_ax_mps2"] / G, c=se["gg_v_mps"] * 3.6, s=3, cmap="viridis",
                        gid="gg")
        fig.colorbar(sc, ax=gg, label="speed [km/h]")
        gg.legend(loc="lower right")
        p90 = su.get("envelope_use_p90", float("nan"))
        style.label(gg, "ay [g]", "ax [g]", f"logged g-g; envelope use p90 {p90:.2f}")
    else:
        style.note(gg, "g-g: the log has no ax and ay")
    bar = axes[1, 2]
    names = [f"C{c['corner']}" for c in su["corners"]]
    if names:
        bar.bar(names, [c["delta_s"] for c in su["corners"]], color=style.COLORS["b"], gid="corner_dt")
        style.label(bar, "corner", "Δt in the corner [s]", "corner time differences (log − sim)")
        bar.tick_params(axis="x", labelrotation=90, labelsize=7)
    else:
        style.note(bar, "no corners (|κ| ≥ 1/60 m) on this track")
    if wheel:
        _wheel_panels(axes[2], se, wheel, style)
    if damper:
        _damper_panels(axes[rows - 1], se, damper, style)
    if title:
        fig.suptitle(title)
    style.save(fig, path)
    return fig


def _damper_panels(row, se, names, style):
    """The last row of :func:`plot_overlay` with logged damper pots: damper travel front and rear (mm, compression
    +; simulation solid, log dashed) and log − sim per wheel."""
    s = se["s_m"]
    for ax, axle, ylabel in ((row[0], ("fl", "fr"), "front damper travel [mm]"),
                             (row[1], ("rl", "rr"), "rear damper travel [mm]")):
        sel = [n for n in names if n.split("_")[2] in axle]
        if not sel:
            style.note(ax, f"{ylabel.split(' [')[0]}: not in the log")
            continue
        for k, name in enumerate(sel):
            tag = name.split("_")[2].upper()
            ax.plot(s, 1e3 * se[f"sim_{name}"], color=style.CYCLE[k], label=f"{tag} simulation", gid=f"sim:{name}")
            ax.plot(s, 1e3 * se[f"log_{name}"], color=style.CYCLE[k], lw=0.8, ls="--", label=f"{tag} log",
                    gid=f"log:{name}")
        style.label(ax, "distance [m]", ylabel)
        ax.legend(loc="best", ncol=2)
    ax = row[2]
    for k, name in enumerate(names):
        ax.plot(s, 1e3 * (se[f"log_{name}"] - se[f"sim_{name}"]), color=style.CYCLE[k], lw=0.8,
                label=name.split("_")[2].upper(), gid=f"diff:{name}")
    ax.axhline(0.0, color="#999999", lw=0.8)
    style.label(ax, "distance [m]", "log − sim [mm]", "damper travel difference")
    ax.legend(loc="best", ncol=4)


def _wheel_panels(row, se, wheel, style):
    """The third row of :func:`plot_overlay`: steering-wheel angle, body slip and the wheel loads the log has,
    simulation (solid; gaps where the trim does not exist) and log (thin)."""
    s = se["s_m"]
    panels = [(row[0], ["steering_wheel_deg"], "steering-wheel angle [deg]"),
              (row[1], ["beta_deg"], "body slip β [deg]"),
              (row[2], [f"fz_{c}_N" for c in CORNERS], "wheel load [N]")]
    for ax, names, ylabel in panels:
        names = [n for n in names if n in wheel]
        if not names:
            style.note(ax, f"{ylabel.split(' [')[0]}: not in the log")
            continue
        for k, name in enumerate(names):
            tag = name.split("_")[1].upper() + " " if name.startswith("fz_") else ""
            color = style.CYCLE[k] if len(names) > 1 else style.COLORS["a"]
            ax.plot(s, se[f"sim_{name}"], color=color, label=f"{tag}simulation", gid=f"sim:{name}")
            ax.plot(s, se[f"log_{name}"], color=color if len(names) > 1 else style.COLORS["b"], lw=0.8,
                    ls="--" if len(names) > 1 else "-", label=f"{tag}log", gid=f"log:{name}")
        style.label(ax, "distance [m]", ylabel)
        ax.legend(loc="best", ncol=2 if len(names) > 1 else 1)
