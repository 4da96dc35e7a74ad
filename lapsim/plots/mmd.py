"""Draw a Milliken moment diagram (constant-β and constant-δ lines, Cn vs Ay), like seed 001 figures 12–13.

A grid point that did not converge is not a state: each constant-β / constant-δ line is drawn as separate
segments between such points (never a line across the gap; a lone converged point is a dot).  gids:
``beta:<β>`` and ``delta:<δ>`` per segment, ``note`` for the count of unconverged points.
"""

from __future__ import annotations

import numpy as np

from lapsim.plots import style


def _segments(ay, cn, ok):
    """(start, stop) runs of consecutive converged, finite points along one grid line."""
    return style.runs(np.asarray(ok, bool) & np.isfinite(ay) & np.isfinite(cn))


def _draw(ax, ay, cn, ok, gid, **kw):
    for a, b in _segments(ay, cn, ok):
        ax.plot(ay[a:b], cn[a:b], gid=gid, marker="." if b - a == 1 else None, ms=3, **kw)


def mmd_figure(res, title=None):
    """The MMD Figure of an :class:`lapsim.solvers.mmd.MMDResult`."""
    fig, axes = style.figure(1, 1, figsize=(7.0, 5.5))
    ax = axes[0, 0]
    ok = np.asarray(res.converged, bool)
    for i, b in enumerate(res.beta_deg):
        _draw(ax, res.ay_g[i, :], res.cn[i, :], ok[i, :], f"beta:{b:g}", color="tab:blue", lw=0.9)
        j = np.where(ok[i, :] & np.isfinite(res.ay_g[i, :]))[0]
        if j.size:
            ax.annotate(f"β={b:g}°", (res.ay_g[i, j[-1]], res.cn[i, j[-1]]), fontsize=6, color="tab:blue")
    for j, d in enumerate(res.delta_deg):
        _draw(ax, res.ay_g[:, j], res.cn[:, j], ok[:, j], f"delta:{d:g}", color="tab:red", lw=0.9, ls="--")
        i = np.where(ok[:, j] & np.isfinite(res.ay_g[:, j]))[0]
        if i.size:
            ax.annotate(f"δ={d:g}°", (res.ay_g[i[0], j], res.cn[i[0], j]), fontsize=6, color="tab:red")
    n_bad = int(np.sum(~ok))
    if n_bad:
        ax.text(0.01, 0.01, f"{n_bad} of {ok.size} grid points did not converge (gaps)", transform=ax.transAxes,
                fontsize=7, color="#666666", gid="note")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("Ay (g)")
    ax.set_ylabel("Cn = Mz / (m·g·l)")
    what = f"R = {res.value:g} m" if res.mode == "radius" else f"V = {res.value:g} m/s"
    if getattr(res, "free_rolling", False):
        what += ", free rolling"
    ax.set_title(title or f"Milliken moment diagram, {what} (blue: constant β, red dashed: constant δ)", fontsize=9)
    return fig


def plot_mmd(res, path, title=None):
    """Draw the MMD to ``path`` (.png or .svg, atomically); returns the path."""
    style.save(mmd_figure(res, title), path)
    return path
