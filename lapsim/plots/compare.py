"""Comparison of two results: overlaid traces and the delta time vs distance.

Δt(s) = t_B(s) − t_A(s) on a common distance grid (both t(s) linearly interpolated; positive = B is behind),
the plot engineers use most.  gids: ``v:A`` / ``v:B`` (km/h), ``ax:A`` …, ``ay:A`` …, ``dt`` (s),
``gear:A`` …; skid-pad results (no trace over distance): ``fz:<direction>:A`` bars …
"""

from __future__ import annotations

import numpy as np

from lapsim.constants import G
from lapsim.plots import style

#: Points of the common distance grid.
GRID_POINTS = 2001


def monotone_distance(trace):
    """(s, t) with s strictly increasing (distance travelled), or None when the trace has no s_m/t_s.

    A trace whose s_m decreases (braking results of lapsim before issue 17 held the distance to the stop there) is
    flipped to distance travelled; samples that do not advance (standing still, shift rows) are dropped so t(s)
    is a function.
    """
    s, t = style.col(trace, "s_m"), style.col(trace, "t_s")
    if s is None or t is None or s.size < 2:
        return None
    if s[-1] < s[0]:
        s = s[0] - s
    keep = np.concatenate(([True], np.diff(np.maximum.accumulate(s)) > 0))
    # a repeated distance keeps its first time: when the car reached that point
    s_k, t_k = s[keep], t[keep]
    return s_k, t_k


def delta_time(trace_a, trace_b, n: int = GRID_POINTS):
    """(s_grid, t_A, t_B, Δt = t_B − t_A) on the overlap of the two distance ranges."""
    a, b = monotone_distance(trace_a), monotone_distance(trace_b)
    if a is None or b is None:
        raise ValueError("both traces need s_m and t_s for a delta-time comparison")
    lo, hi = max(a[0][0], b[0][0]), min(a[0][-1], b[0][-1])
    if not hi > lo:
        raise ValueError("the two traces cover no common distance")
    grid = np.linspace(lo, hi, n)
    ta, tb = np.interp(grid, *a), np.interp(grid, *b)
    return grid, ta, tb, tb - ta


def _label(meta, fallback):
    ev, car = meta.get("event") or meta.get("kind") or "", meta.get("car") or ""
    time = (meta.get("summary") or {}).get("time_s")
    text = f"{fallback}: {car} {ev}".strip()
    return text + (f" ({time:.3f} s)" if isinstance(time, (int, float)) else "")


def plot_compare(trace_a, meta_a, trace_b, meta_b, labels=("A", "B")):
    """Overlay two results; returns the Figure."""
    la, lb = _label(meta_a, labels[0]), _label(meta_b, labels[1])
    if monotone_distance(trace_a) is not None and monotone_distance(trace_b) is not None:
        return _compare_distance(trace_a, meta_a, trace_b, meta_b, la, lb)
    if style.col(trace_a, "t_s") is not None and style.col(trace_b, "t_s") is not None:
        return _compare_time(trace_a, trace_b, la, lb)
    return _compare_wheels(trace_a, trace_b, la, lb)


def _xs(trace):
    """Distance axis matching :func:`monotone_distance`'s orientation, full length (for overlaying)."""
    s = style.col(trace, "s_m")
    return s[0] - s if s[-1] < s[0] else s


def _compare_distance(ta, ma, tb, mb, la, lb):
    has_ay = style.col(ta, "ay_mps2") is not None or style.col(tb, "ay_mps2") is not None
    has_gear = style.col(ta, "gear") is not None or style.col(tb, "gear") is not None
    rows = ["v", "acc"] + (["gear"] if has_gear else []) + ["dt"]
    fig, axes = style.figure(len(rows), 1, figsize=(12.0, 2.6 * len(rows) + 1.0), sharex=True)
    ax = dict(zip(rows, axes[:, 0]))
    for trace, tag, lab, color in ((ta, "A", la, style.COLORS["a"]), (tb, "B", lb, style.COLORS["b"])):
        s = _xs(trace)
        v = style.col(trace, "v_mps")
        if v is not None:
            ax["v"].plot(s, v * 3.6, color=color, gid=f"v:{tag}", label=lab)
        axv = style.col(trace, "ax_mps2")
        if axv is not None:
            ax["acc"].plot(s, axv / G, color=color, gid=f"ax:{tag}", label=f"ax {tag}")
        ayv = style.col(trace, "ay_mps2")
        if ayv is not None:
            ax["acc"].plot(s, ayv / G, color=color, ls="--", lw=1.0, gid=f"ay:{tag}", label=f"ay {tag}")
        if has_gear:
            g = style.col(trace, "gear")
            if g is not None:
                ax["gear"].step(s, g, where="post", color=color, gid=f"gear:{tag}", label=tag)
    ax["v"].legend(loc="best")
    style.label(ax["v"], "", "speed [km/h]", "Speed")
    ax["acc"].legend(loc="best", ncol=4)
    style.label(ax["acc"], "", "acceleration [g]", "ax (solid), ay (dashed)" if has_ay else "ax")
    if has_gear:
        from matplotlib.ticker import MaxNLocator

        ax["gear"].yaxis.set_major_locator(MaxNLocator(integer=True))
        ax["gear"].legend(loc="best")
        style.label(ax["gear"], "", "gear [-]")
    grid, t_a, t_b, dt = delta_time(ta, tb)
    ax["dt"].plot(grid, dt, color="k", gid="dt")
    ax["dt"].axhline(0.0, color="#888888", lw=0.7)
    ax["dt"].fill_between(grid, dt, 0.0, where=dt >= 0, color=style.COLORS["b"], alpha=0.2, lw=0)
    ax["dt"].fill_between(grid, dt, 0.0, where=dt < 0, color=style.COLORS["a"], alpha=0.2, lw=0)
    ax["dt"].text(0.01, 0.95, f"Δt at {grid[-1]:.1f} m: {dt[-1]:+.3f} s", transform=ax["dt"].transAxes,
                  va="top", fontsize=8)
    s_label = "distance travelled [m]" if style.col(ta, "s_m")[-1] < style.col(ta, "s_m")[0] else "distance s [m]"
    style.label(ax["dt"], s_label, "Δt = t_B − t_A [s]", "Delta time (positive: B behind A)")
    fig.suptitle(f"{la}  vs  {lb}", fontsize=11, x=0.01, ha="left")
    return fig


def _compare_time(ta, tb, la, lb):
    fig, axes = style.figure(3, 1, figsize=(11.0, 8.5), sharex=True)
    for trace, tag, lab, color in ((ta, "A", la, style.COLORS["a"]), (tb, "B", lb, style.COLORS["b"])):
        t = style.col(trace, "t_s")
        for a, (name, scale, gid) in zip(axes[:, 0], (("v_mps", 3.6, "v"), ("ay_mps2", 1 / G, "ay"),
                                                     ("yaw_rate_radps", 180 / np.pi, "yaw"))):
            arr = style.col(trace, name)
            if arr is not None:
                a.plot(t, arr * scale, color=color, gid=f"{gid}:{tag}", label=lab)
    for a, ylab in zip(axes[:, 0], ("speed [km/h]", "lateral acceleration ay [g]", "yaw rate [deg/s]")):
        style.label(a, "", ylab)
        if a.lines:
            a.legend(loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title("no distance channel in one of the results: overlaid against time (no Δt)", loc="left",
                         fontsize=9)
    fig.suptitle(f"{la}  vs  {lb}", fontsize=11, x=0.01, ha="left")
    return fig


def _compare_wheels(ta, tb, la, lb):
    from lapsim.plots.skidpad import WHEELS

    n = max(min(len(ta), len(tb)), 1)
    fig, axes = style.figure(n, 2, figsize=(11.0, 3.6 * n + 0.6))
    width = 0.38
    xi = np.arange(len(WHEELS))
    for i in range(min(len(ta), len(tb))):
        ra, rb = ta.iloc[i], tb.iloc[i]
        direction = str(ra.get("direction", f"row {i}"))
        for j, (prefix, unit, ylab) in enumerate((("fz", "N", "vertical load Fz [N]"),
                                                  ("alpha", "deg", "slip angle α [deg]"))):
            a = axes[i, j]
            names = [f"{prefix}_{w}_{unit}" for w in WHEELS]
            if not all(c in ta.columns and c in tb.columns for c in names):
                style.note(a, f"no {prefix}_*_{unit} channels in both results")
                continue
            for k, (row, tag, lab, color) in enumerate(((ra, "A", la, style.COLORS["a"]),
                                                        (rb, "B", lb, style.COLORS["b"]))):
                bars = a.bar(xi + (k - 0.5) * width, [float(row[c]) for c in names], width, color=color,
                             label=lab)
                for patch in bars:
                    patch.set_gid(f"{prefix}:{direction}:{tag}")
            a.set_xticks(xi, WHEELS)
            a.axhline(0.0, color="k", lw=0.6)
            a.legend(loc="best", fontsize=7)
            style.label(a, "wheel [-]", ylab, direction)
    fig.suptitle(f"{la}  vs  {lb}", fontsize=11, x=0.01, ha="left")
    return fig
