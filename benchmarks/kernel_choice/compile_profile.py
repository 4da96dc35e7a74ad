"""Cold-compile profile of lapsim's numba kernels, per dispatcher and per module.

Runs ``lapsim run <event> fst05e --no-write`` for the given events in ONE process with an empty numba cache
(``NUMBA_CACHE_DIR`` set to a fresh directory before numba is imported, so the worktree's ``__pycache__`` is
neither read nor written) and records numba's ``numba:compile`` events (one per signature compiled; nested when
a kernel's typing compiles the kernels it calls).  For each dispatcher: signatures compiled, inclusive CPU time
and self CPU time (inclusive minus the nested compiles of its callees; ``time.thread_time``: numba compiles in
the calling thread, so on a loaded machine this is the work done, not the wait).  Also the wall and CPU (user+sys) time of
each event's run.  With ``--warm`` the cache directory is reused (run once cold first) and the time spent in
numba's cache loads (``FunctionCache.load_overload``) is reported instead.

    python benchmarks/kernel_choice/compile_profile.py --cache-dir /tmp/x/cache skidpad acceleration autocross
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import resource
import sys
import time


def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("events", nargs="+")
    ap.add_argument("--car", default="fst05e")
    ap.add_argument("--cache-dir", required=True)
    ap.add_argument("--warm", action="store_true", help="reuse the cache dir (measure cache loads)")
    ap.add_argument("--json", help="write the raw numbers here")
    ap.add_argument("--no-inline", action="store_true",
                    help='experiment: drop inline="always" from every lapsim kernel (numba inlines at the IR level, '
                         'so each call site re-types and re-optimises the callee; without it each is compiled once '
                         'and LLVM may still inline it)')
    args = ap.parse_args()
    if not args.warm and os.path.isdir(args.cache_dir) and os.listdir(args.cache_dir):
        sys.exit(f"{args.cache_dir} is not empty (cold compile needs an empty cache; or pass --warm)")
    os.makedirs(args.cache_dir, exist_ok=True)
    os.environ["NUMBA_CACHE_DIR"] = args.cache_dir

    t0, c0 = time.perf_counter(), cpu()
    import numba  # noqa: F401
    from numba.core import event as ev
    from numba.core import caching
    import_numba = (time.perf_counter() - t0, cpu() - c0)

    stack = []        # [dispatcher name, start, child time]
    incl = collections.defaultdict(float)
    self_t = collections.defaultdict(float)
    nsig = collections.defaultdict(int)
    sigs = collections.defaultdict(list)
    toplevel = collections.defaultdict(float)

    def name_of(d):
        f = d.py_func
        return f"{f.__module__}.{f.__qualname__}"

    class L(ev.Listener):
        def on_start(self, event):
            stack.append([name_of(event.data["dispatcher"]), time.thread_time(), 0.0])

        def on_end(self, event):
            name, start, child = stack.pop()
            dt = time.thread_time() - start
            incl[name] += dt
            self_t[name] += dt - child
            nsig[name] += 1
            sigs[name].append(str(tuple(event.data["args"])))
            if stack:
                stack[-1][2] += dt
            else:
                toplevel[name] += dt

    loads = collections.defaultdict(lambda: [0, 0.0])
    orig_load = caching.Cache.load_overload

    def timed_load(self, sig, target_context):
        t = time.perf_counter()
        try:
            return orig_load(self, sig, target_context)
        finally:
            rec = loads[self._name]
            rec[0] += 1
            rec[1] += time.perf_counter() - t

    caching.Cache.load_overload = timed_load
    ev.register("numba:compile", L())

    if args.no_inline:
        import lapsim.jit
        orig_njit = lapsim.jit.njit

        def njit_no_inline(*a, **kw):
            kw.pop("inline", None)
            return orig_njit(*a, **kw)

        lapsim.jit.njit = njit_no_inline
    from lapsim.cli.main import main as lapsim_main

    runs = []
    for name in args.events:
        t, c = time.perf_counter(), cpu()
        try:
            lapsim_main(["run", name, args.car, "--no-write"])
        except SystemExit as e:
            if e.code not in (0, None):
                raise
        runs.append((name, time.perf_counter() - t, cpu() - c))

    print(f"\nimport numba: wall {import_numba[0]:.3f} s, cpu {import_numba[1]:.3f} s", file=sys.stderr)
    for name, w, c in runs:
        print(f"run {name}: wall {w:.2f} s, cpu (user+sys) {c:.2f} s", file=sys.stderr)
    if not args.warm:
        bymod = collections.defaultdict(lambda: [0, 0, 0.0])
        for k in self_t:
            mod = k.rsplit(".", 1)[0]
            bymod[mod][0] += 1
            bymod[mod][1] += nsig[k]
            bymod[mod][2] += self_t[k]
        total = sum(self_t.values())
        print(f"\ncompile self time total {total:.1f} s over {sum(nsig.values())} signatures", file=sys.stderr)
        print(f"{'module':40s} {'kernels':>7s} {'sigs':>5s} {'self cpu s':>10s}", file=sys.stderr)
        for mod, (nk, ns, t) in sorted(bymod.items(), key=lambda kv: -kv[1][2]):
            print(f"{mod:40s} {nk:7d} {ns:5d} {t:7.2f}", file=sys.stderr)
        print(f"\n{'dispatcher':60s} {'sigs':>4s} {'self cpu s':>10s} {'incl cpu s':>10s}", file=sys.stderr)
        for k in sorted(self_t, key=lambda k: -self_t[k])[:40]:
            print(f"{k:60s} {nsig[k]:4d} {self_t[k]:7.2f} {incl[k]:7.2f}", file=sys.stderr)
    else:
        tl = sum(v[1] for v in loads.values())
        print(f"\ncache loads: {sum(v[0] for v in loads.values())} calls, {tl:.3f} s", file=sys.stderr)
        for k, (n, t) in sorted(loads.items(), key=lambda kv: -kv[1][1])[:20]:
            print(f"  {k:60s} {n:3d} {t*1e3:8.1f} ms", file=sys.stderr)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"import_numba": import_numba, "runs": runs,
                       "compiles": {k: {"sigs": nsig[k], "self_s": self_t[k], "incl_s": incl[k],
                                        "signatures": sigs[k]} for k in self_t},
                       "loads": {k: v for k, v in loads.items()}}, fh, indent=1)


if __name__ == "__main__":
    main()
