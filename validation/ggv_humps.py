"""The GGV's ay_max interpolation against the direct trim, and dense scans of ay_max(v) for steps (issue 17):
``.venv/bin/python validation/ggv_humps.py [--scan] [--classify] [--cars fst05e,...] [--wheelbases file,2.4,3.6]``.

1. For every bundled car × wheelbase (the file's, 2.4 m, 3.6 m by ``--set geometry.wheelbase``): ``build_ggv``
   (its process time and nodes), then the GGV's interpolated ay_max at three points in every grid interval
   (quarter, middle, three quarters) against the direct trim there (``trimmed_lateral_limit``): the largest
   |interpolated / trim − 1| and its speed, leaving out the intervals of the steps of ay_max(v) the GGV's check
   passes bisected (``grid_steps``: at most ``AY_STEP_H`` wide, listed, and named in the GGV's notes).
2. ``--scan``: ay_max(v) every 0.01 m/s from 3 m/s to the top speed (one batched ``trimmed_lateral_limit``): the
   GGV's largest interpolation error on it (outside the step intervals and the scan's dips: speeds whose trim
   lies more than 0.1 % below both neighbours' mean, listed).  A step is a change between neighbours that
   differs from the local trend (the median of the 9 changes around it) by more than 0.1 % of ay_max: ay_max(v)
   is continuous along a branch, so a step is a speed where the search reported a different maximum than at its
   neighbour (the lower side of a step is the lower hump).
3. ``--classify`` (with ``--scan``, slow: a numpy walk per step): at the lower side of each step, the highest
   maximum of the branch followed from the start trim by a dense pseudo-arclength walk
   (``tests/solvers/test_fold.py::branch_walk``, until p has fallen 3 % below its highest point) and the fold
   search warm-started from the higher side's limit state: "miss" (the walk's maximum is higher than reported:
   the search stopped below the branch's highest hump), "other branch" (the walk ends at the reported value, the
   higher state at this speed is on a part of the trim branch that is connected to the start trim only through
   other speeds), or "ok".

Prints markdown tables (the numbers of docs/physics-lap.md, "Refinement", and docs/physics-cornering.md,
"Branches with two humps").
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

CARS = ("fst05e", "fsae-combustion", "losi-5t", "fst05e-hardpoints", "fsae-combustion-hardpoints")
SCAN_STEP = 0.01
STEP_TOL = 1e-3


def _overrides(wb):
    return [] if wb == "file" else [f"geometry.wheelbase={wb}"]


def between(speed):
    """Three points inside every interval of the grid (quarter, middle, three quarters)."""
    lo, hi = speed[:-1], speed[1:]
    return np.concatenate([lo + q * (hi - lo) for q in (0.25, 0.5, 0.75)])


def outside_steps(g, v):
    """The speeds of ``v`` outside the intervals of the steps the GGV's check passes bisected (at most
    ``AY_STEP_H`` wide, named in its notes: no interpolation follows a step)."""
    from lapsim.solvers.ggv import grid_steps

    keep = np.ones(v.size, dtype=bool)
    for a, b, _ in grid_steps(g.speed, g.ay_max_table):
        keep &= (v < a) | (v > b)
    return v[keep]


def interpolation(car):
    from lapsim.solvers.ggv import build_ggv, grid_steps, trimmed_lateral_limit

    t = time.process_time()
    g = build_ggv(car)
    dt = time.process_time() - t
    v = outside_steps(g, between(g.speed))
    ay = trimmed_lateral_limit(car, v)
    err = g.ay_max(v) / ay - 1.0
    i = int(np.argmax(np.abs(err)))
    return g, dt, float(err[i]), float(v[i]), grid_steps(g.speed, g.ay_max_table)


def dips(v, ay):
    """The indices of the scan's dips: speeds whose trim lies more than STEP_TOL below both neighbours, or both
    second neighbours (a dip of two speeds): an isolated lower hump, where the search stopped below the top at
    one or two speeds alone (the lower side of a step is none)."""
    lo = np.full(ay.size, -np.inf)
    lo[1:-1] = np.minimum(ay[:-2], ay[2:])
    lo2 = np.full(ay.size, -np.inf)
    lo2[2:-2] = np.minimum(ay[:-4], ay[4:])
    return np.nonzero(ay < np.maximum(lo, lo2) * (1.0 - STEP_TOL))[0]


def dense_error(g, v, ay):
    """Largest |interpolated / trim − 1| on the scan outside the GGV's step intervals and the scan's dips."""
    keep = np.isin(v, outside_steps(g, v))
    keep[dips(v, ay)] = False
    err = g.ay_max(v[keep]) / ay[keep] - 1.0
    i = int(np.argmax(np.abs(err)))
    return float(err[i]), float(v[keep][i])


def scan(car):
    from lapsim.solvers.ggv import top_speed, trimmed_lateral_limit

    v = np.arange(3.0, top_speed(car), SCAN_STEP)
    return v, trimmed_lateral_limit(car, v)


def steps(v, ay):
    """Indices i of the steps between v[i] and v[i + 1] and their size (relative, signed)."""
    d = np.diff(ay) / ay[:-1]
    pad = np.pad(d, 4, mode="edge")
    med = np.median(np.lib.stride_tricks.sliding_window_view(pad, 9), axis=1)
    dev = d - med
    idx = np.nonzero(np.abs(dev) > STEP_TOL)[0]
    return idx, dev[idx]


def classify(car, v_low, v_high):
    """At v_low (the lower side of a step): the reported ay_max, the branch walk's highest maximum and the fold
    search warm-started from the limit state at v_high."""
    sys.path.insert(0, str(ROOT / "tests"))
    sys.path.insert(0, str(ROOT / "tests" / "solvers"))
    from test_fold import branch_walk, lateral_problem, start_trims

    from lapsim.solvers import fold
    from lapsim.solvers import steady_state as ss

    model = ss.CorneringModel(car)

    def problem(v):
        vfix, cfix, mv, p_start, p_hi = lateral_problem(model, speeds=np.array([v]))
        return vfix[1:], cfix[1:], mv[1:], p_start[1:], p_hi[1:]

    vfix, cfix, mv, p_start, p_hi = problem(v_low)
    x_s, p_lo = start_trims(model, vfix, cfix, mv, p_start)
    try:
        walk = branch_walk(model, v_low, cfix[0], x_s[0], p_lo[0])
    except (AssertionError, np.linalg.LinAlgError):     # the reference walk lost the branch
        walk = np.array([np.nan])
    rep = float(ss.lateral_limit(car, np.array([v_low]))[0])
    hv = problem(v_high)
    xh, ph = start_trims(model, *hv[:3], hv[3])
    rh = fold.fold_search(model, *hv[:3], xh, ph, hv[4])
    seeded = np.nan
    c = rh.p[0] * (1.0 - 5e-3)
    xs, conv, _, _ = ss.solve_batch(model.trim_residuals, rh.x.copy(), ss._pp(np.array([v_low]), np.array([c]),
                                                                               None))
    if conv[0]:
        rs = fold.fold_search(model, vfix, cfix, mv, xs, np.array([c]), p_hi)
        if rs.ok[0]:
            seeded = float(rs.p[0] * v_low ** 2)
    return rep, float(walk.max() * v_low ** 2), seeded


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cars", default=",".join(CARS))
    ap.add_argument("--wheelbases", default="file,2.4,3.6")
    ap.add_argument("--scan", action="store_true")
    ap.add_argument("--classify", action="store_true")
    a = ap.parse_args(argv)
    from lapsim.config.loader import load_car

    rows, found = [], []
    for name in a.cars.split(","):
        for wb in a.wheelbases.split(","):
            car = load_car(name, _overrides(wb))
            g, dt, err, at, gsteps = interpolation(car)
            row = (f"| {name} | {wb} | {g.speed.size} | {dt * 1e3:.1f} | {err * 100:+.2f} % at {at:.2f} m/s | "
                   + (", ".join(f"{100 * r:+.2f} % at {0.5 * (lo + hi):.3f}" for lo, hi, r in gsteps) or "none")
                   + " |")
            if a.scan:
                v, ay = scan(car)
                derr, dat = dense_error(g, v, ay)
                dd = dips(v, ay)
                row += (f" {derr * 100:+.2f} % at {dat:.2f} m/s | "
                        + (", ".join(f"{v[k]:.2f} ({100 * (1 - ay[k] / max(ay[k - 1], ay[k + 1])):.2f} %)"
                                     for k in dd) or "none") + " |")
            rows.append(row)
            if a.scan:
                idx, dev = steps(v, ay)
                for i, d in zip(idx, dev):
                    lo, hi = (i, i + 1) if d > 0 else (i + 1, i)
                    found.append((name, wb, car, v[lo], v[hi], d))
            print(rows[-1], flush=True)
    hdr = "| car | wheelbase (m) | nodes | build_ggv (ms) | largest interpolation error | steps of the grid |"
    if a.scan:
        hdr += f" dense ({SCAN_STEP} m/s) | dips of the direct trim |"
    print("\n" + hdr + "\n|" + "---|" * (hdr.count("|") - 1))
    print("\n".join(rows))
    if a.scan:
        print(f"\nsteps of ay_max(v) (scan every {SCAN_STEP} m/s, > {STEP_TOL * 100:.1f} % off the local trend)")
        hdr = "| car | wheelbase | lower side (m/s) | higher side | step |"
        if a.classify:
            hdr += " reported | branch walk | warm from the higher side | |"
        print(hdr + "\n|" + "---|" * (hdr.count("|") - 1))
        for name, wb, car, vl, vh, d in found:
            line = f"| {name} | {wb} | {vl:.2f} | {vh:.2f} | {abs(d) * 100:.2f} % |"
            if a.classify:
                rep, walk, seeded = classify(car, vl, vh)
                kind = ("miss" if walk > rep * (1 + 2e-4) else
                        "other branch" if seeded > rep * (1 + 2e-4) else "ok")
                line += f" {rep:.4f} | {walk:.4f} | {seeded:.4f} | {kind} |"
            print(line, flush=True)
        print(f"{len(found)} steps")


if __name__ == "__main__":
    main()
