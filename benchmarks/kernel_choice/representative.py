"""The representative kernel of issue 16 item 6 under numba: the MF 5.2 point evaluation
(``lapsim.tires.mf52_jit.mf52_point``) and the trim Newton (``lapsim.solvers.trim_jit.trim_newton``, which
calls the tire kernel and its derivative kernel ``mf52_d_jit.mf52_point_d`` per wheel).

    python representative.py capture DIR     # run the fst05e skid pad once, pickle the first trim_newton call's
                                             # inputs and one tire's packed parameters to DIR/inputs.pkl
    python representative.py cold-mf DIR     # fresh empty numba cache: compile mf52_point alone (from Python)
    python representative.py cold-trim DIR   # fresh empty numba cache: compile trim_newton (+ all it calls)
    python representative.py warm-trim DIR   # the cache from cold-trim: import + cache load + one call

Each mode runs in its own process (the caller repeats them; take minima).  Prints one JSON line: wall and CPU
(user+sys, ``resource.getrusage``) of each phase.
"""

from __future__ import annotations

import copy
import json
import os
import pickle
import resource
import shutil
import sys
import time


def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


class Clock:
    def __init__(self):
        self.out = {}

    def __call__(self, name):
        clock = self

        class _C:
            def __enter__(self):
                self.t, self.c = time.perf_counter(), cpu()

            def __exit__(self, *exc):
                clock.out[name] = {"wall_s": time.perf_counter() - self.t, "cpu_s": cpu() - self.c}
        return _C()


def capture(d):
    from lapsim.solvers import trim_jit
    from lapsim.tires import mf52_jit
    orig = trim_jit.trim_newton
    saved = {}

    def spy(*args):
        if "trim_newton" not in saved:
            saved["trim_newton"] = copy.deepcopy(args)
        return orig(*args)

    trim_jit.trim_newton = spy
    from lapsim.cli.main import main as lapsim_main
    try:
        lapsim_main(["run", "skidpad", "fst05e", "--no-write"])
    except SystemExit as e:
        assert e.code in (0, None), e.code
    saved["P_front"] = saved["trim_newton"][5]       # TFP: the front tire's packed MF parameters
    with open(os.path.join(d, "inputs.pkl"), "wb") as fh:
        pickle.dump(saved, fh)
    print(f"captured trim_newton call with {saved['trim_newton'][0].shape[0]} rows", file=sys.stderr)


def fresh_cache(d, name):
    cache = os.path.join(d, name)
    shutil.rmtree(cache, ignore_errors=True)
    os.makedirs(cache)
    return cache


def main():
    mode, d = sys.argv[1], sys.argv[2]
    os.makedirs(d, exist_ok=True)
    if mode == "capture":
        return capture(d)
    if mode in ("cold-mf", "cold-trim"):
        os.environ["NUMBA_CACHE_DIR"] = fresh_cache(d, "cache-" + mode)
    elif mode == "warm-trim":
        os.environ["NUMBA_CACHE_DIR"] = os.path.join(d, "cache-cold-trim")
    clk = Clock()
    with open(os.path.join(d, "inputs.pkl"), "rb") as fh:
        saved = pickle.load(fh)
    import numpy as np
    with clk("import numba"):
        import numba  # noqa: F401
    with clk("import kernel modules"):
        from lapsim.solvers import trim_jit
        from lapsim.tires import mf52_jit
    if mode == "cold-mf":
        P = saved["P_front"]
        counts = np.zeros(5, np.int64)
        with clk("first call (compile)"):
            mf52_jit.mf52_point(P, 800.0, 0.05, 0.08, 0.01, 1.0, True, counts)
        with clk("second call"):
            mf52_jit.mf52_point(P, 800.0, 0.05, 0.08, 0.01, 1.0, True, counts)
        info = {k: len(v.signatures) for k, v in vars(mf52_jit).items() if isinstance(v, numba.core.registry.CPUDispatcher)}
    else:
        args = copy.deepcopy(saved["trim_newton"])
        with clk("first call (compile or cache load)"):
            trim_jit.trim_newton(*args)
        args = copy.deepcopy(saved["trim_newton"])
        with clk("second call"):
            trim_jit.trim_newton(*args)
        info = {"rows": int(args[0].shape[0])}
    print(json.dumps({"mode": mode, "phases": clk.out, "info": info}))


if __name__ == "__main__":
    main()
