"""Warm start-up of the CLI against the issue-16 baseline ``python -c "import numpy, click"``.

    python startup.py [--reps 7] [--numba-cache DIR]

Each command runs ``--reps`` times as a fresh process (after one warm-up run, so the numba cache and the OS
file cache are warm); prints the minimum and median wall time and the minimum CPU time (user+sys of the child,
``os.wait4``) of each, and the ratios to the baseline.  On a shared machine the CPU time is the steadier number.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

BIN = os.path.dirname(sys.executable)


def run(cmd, env):
    t = time.perf_counter()
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    err = p.stderr.read()
    p.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{cmd} failed: {err.decode()[-2000:]}")
    return wall, ru.ru_utime + ru.ru_stime


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--numba-cache")
    ap.add_argument("--only", nargs="*")
    args = ap.parse_args()
    env = dict(os.environ)
    if args.numba_cache:
        env["NUMBA_CACHE_DIR"] = args.numba_cache
    py, lapsim = os.path.join(BIN, "python"), os.path.join(BIN, "lapsim")
    cases = {
        "baseline: python -c 'import numpy, click'": ([py, "-c", "import numpy, click"], {}),
        "python -c 'import numba'": ([py, "-c", "import numba"], {}),
        "lapsim --help": ([lapsim, "--help"], {}),
        "lapsim run skidpad fst05e --no-write": ([lapsim, "run", "skidpad", "fst05e", "--no-write"], {}),
        "LAPSIM_JIT=0 lapsim run skidpad fst05e --no-write": ([lapsim, "run", "skidpad", "fst05e", "--no-write"],
                                                              {"LAPSIM_JIT": "0"}),
    }
    res = {}
    for name, (cmd, extra) in cases.items():
        if args.only and not any(o in name for o in args.only):
            continue
        e = dict(env, **extra)
        run(cmd, e)
        walls, cpus = zip(*(run(cmd, e) for _ in range(args.reps)))
        res[name] = {"wall_min_s": min(walls), "wall_median_s": statistics.median(walls), "cpu_min_s": min(cpus)}
    base = res.get("baseline: python -c 'import numpy, click'")
    print(f"{'command':55s} {'wall min':>9s} {'wall med':>9s} {'cpu min':>8s} {'x base (wall/cpu)':>18s}")
    for name, r in res.items():
        ratio = "" if base is None else f"{r['wall_min_s'] / base['wall_min_s']:.2f} / {r['cpu_min_s'] / base['cpu_min_s']:.2f}"
        print(f"{name:55s} {r['wall_min_s']:9.3f} {r['wall_median_s']:9.3f} {r['cpu_min_s']:8.3f} {ratio:>18s}")
    print(json.dumps(res), file=sys.stderr)


if __name__ == "__main__":
    main()
