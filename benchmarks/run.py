"""Benchmark harness: ``make bench`` (or ``python benchmarks/run.py [--json OUT] [--repeat N] [FILTER]``).

Imports every ``benchmarks/bench_*.py``; each has ``cases()`` returning ``[(name, callable), ...]``.  Each
callable is run once to warm up, then ``--repeat`` times; the table shows the median and the minimum.  A case of
tens of seconds is ``(name, callable, runs)``: no warm-up, ``min(runs, --repeat)`` timed runs.  Each row also has
the median CPU time of this process (``cpu_median_s``), the number to read on a shared machine.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import platform
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def load_cases(pattern: str | None):
    for path in sorted(HERE.glob("bench_*.py")):
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        for name, fn, *runs in module.cases():
            full = f"{path.stem[6:]}.{name}"
            if pattern is None or pattern in full:
                yield full, fn, (runs[0] if runs else None)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("filter", nargs="?", default=None)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", default=None, help="write the results as JSON to this file")
    args = ap.parse_args(argv)
    rows = []
    print(f"{'case':<48} {'median':>12} {'min':>12}  runs")
    for name, fn, runs in load_cases(args.filter):
        if runs is None:
            fn()  # warm-up (imports, caches)
        times, cpu = [], []
        for _ in range(args.repeat if runs is None else min(runs, args.repeat)):
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        med, best = statistics.median(times), min(times)
        rows.append({"case": name, "median_s": med, "min_s": best, "runs": len(times),
                     "cpu_median_s": statistics.median(cpu)})
        print(f"{name:<48} {_fmt(med):>12} {_fmt(best):>12}  {len(times)}", flush=True)
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        meta = {"python": sys.version.split()[0], "machine": platform.machine(), "platform": platform.platform(),
                "processor": platform.processor()}
        from lapsim.results.io import atomic_write

        text = json.dumps({"machine": meta, "results": rows}, indent=1) + "\n"
        atomic_write(out, lambda tmp: Path(tmp).write_text(text))
        print(f"wrote {out}")
    return 0


def _fmt(seconds: float) -> str:
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} µs"
    if seconds < 1.0:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.3f} s"


if __name__ == "__main__":
    raise SystemExit(main())
