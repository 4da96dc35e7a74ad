"""Where a warm ``lapsim run skidpad fst05e --no-write`` spends its time (one process, the numba cache warm).

    python warm_profile.py [--numba-cache DIR]

Prints CPU time (``time.process_time``) of the phases: interpreter + ``import numpy, click`` (measured in the
same process before anything else), ``import numba`` (with what it pulls in: llvmlite, scipy.linalg, yaml),
the lapsim imports of the run command, numba's CPU target initialisation, the cache loads per kernel
(``Cache.load_overload``) and the rest of the run; with ``--cprofile``, the top of a
cProfile (CPU clock) of the run.
"""

from __future__ import annotations

import time

T0 = time.process_time()
import numpy  # noqa: E402,F401
import click  # noqa: E402,F401
T_BASE = time.process_time() - T0

import argparse  # noqa: E402
import collections  # noqa: E402
import cProfile  # noqa: E402
import io  # noqa: E402
import os  # noqa: E402
import pstats  # noqa: E402
import sys  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--numba-cache")
    ap.add_argument("--top", type=int, default=35)
    ap.add_argument("--cprofile", action="store_true", help="also profile the run (inflates the times)")
    args = ap.parse_args()
    if args.numba_cache:
        os.environ["NUMBA_CACHE_DIR"] = args.numba_cache
    ph = {}
    t = time.process_time()
    import numba  # noqa: F401
    ph["import numba (+ llvmlite, scipy.linalg, yaml)"] = time.process_time() - t
    from numba.core import caching
    loads = collections.defaultdict(lambda: [0, 0.0])
    orig = caching.Cache.load_overload

    def timed(self, sig, ctx):
        t = time.process_time()
        try:
            return orig(self, sig, ctx)
        finally:
            r = loads[self._name]
            r[0] += 1
            r[1] += time.process_time() - t

    caching.Cache.load_overload = timed
    t = time.process_time()
    from numba.core.registry import cpu_target
    # lazy in numba: the typing and target contexts register every implementation module (numba.np.arraymath,
    # numba.np.linalg, ...: imports) on their first refresh, which the first compile or cache load triggers
    cpu_target.typing_context.refresh()
    cpu_target.target_context.refresh()
    ph["numba CPU target init"] = time.process_time() - t
    t = time.process_time()
    import lapsim.cli.run  # noqa: F401
    ph["import lapsim.cli.run"] = time.process_time() - t
    from lapsim.cli.main import main as lapsim_main
    prof = cProfile.Profile(time.process_time)
    t = time.process_time()
    if args.cprofile:
        prof.enable()
    try:
        lapsim_main(["run", "skidpad", "fst05e", "--no-write"])
    except SystemExit as e:
        assert e.code in (0, None)
    prof.disable()
    ph["the run (incl. its imports, cache loads)"] = time.process_time() - t
    cl = sum(v[1] for v in loads.values())
    print(f"\n\nCPU seconds (process_time); the interpreter start before T0 is not included", file=sys.stderr)
    print(f"  import numpy, click                            {T_BASE:7.3f}", file=sys.stderr)
    for k, v in ph.items():
        print(f"  {k:46s} {v:7.3f}", file=sys.stderr)
    print(f"    of which cache loads ({sum(v[0] for v in loads.values())} overloads)     {cl:7.3f}",
          file=sys.stderr)
    for k, (n, s) in sorted(loads.items(), key=lambda kv: -kv[1][1]):
        print(f"      {k:50s} {n:2d} {s * 1e3:7.1f} ms", file=sys.stderr)
    if not args.cprofile:
        return
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats("cumulative").print_stats(args.top)
    print(s.getvalue(), file=sys.stderr)


if __name__ == "__main__":
    main()
