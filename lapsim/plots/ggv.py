"""Draw a GGV envelope: ax–ay slices at several speeds (left) and the limits against speed (right)."""

from __future__ import annotations

import numpy as np


def plot_ggv(grid, path, title=None, n_slices: int = 6):
    """Figure of a :class:`lapsim.solvers.envelope.GGVGrid` to ``path`` (.png / .svg), matplotlib Agg."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.8))
    idx = np.unique(np.linspace(0, grid.speed.size - 1, n_slices).round().astype(int))
    cmap = plt.get_cmap("viridis")
    for k, i in enumerate(idx):
        ay = grid.ay_max_table[i] * grid.levels
        c = cmap(k / max(len(idx) - 1, 1))
        ys = np.concatenate((-ay[::-1], ay))
        up = np.concatenate((grid.ax_max_table[i, ::-1], grid.ax_max_table[i]))
        dn = np.concatenate((grid.ax_min_table[i, ::-1], grid.ax_min_table[i]))
        ax1.plot(ys / 9.80665, up / 9.80665, color=c, lw=1.2, label=f"{grid.speed[i]:.1f} m/s")
        ax1.plot(ys / 9.80665, dn / 9.80665, color=c, lw=1.2)
    ax1.axhline(0.0, color="k", lw=0.5)
    ax1.axvline(0.0, color="k", lw=0.5)
    ax1.set_xlabel("ay (g)")
    ax1.set_ylabel("ax (g)")
    ax1.legend(fontsize=7)
    ax1.grid(alpha=0.3)
    ax1.set_title("g-g slices", fontsize=9)
    ax2.plot(grid.speed, grid.ay_max_table / 9.80665, label="ay_max (trimmed)")
    ax2.plot(grid.speed, grid.ax_max_table[:, 0] / 9.80665, label="ax_max at ay = 0")
    ax2.plot(grid.speed, -grid.ax_min_table[:, 0] / 9.80665, label="−ax_min at ay = 0")
    ax2.set_xlabel("speed (m/s)")
    ax2.set_ylabel("g")
    ax2.legend(fontsize=7)
    ax2.grid(alpha=0.3)
    ax2.set_title("limits vs speed", fontsize=9)
    fig.suptitle(title or "GGV envelope", fontsize=10)
    fig.tight_layout()
    from lapsim.plots.style import save

    save(fig, path)  # atomic, PNG or SVG by extension
    plt.close(fig)
