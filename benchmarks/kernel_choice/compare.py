"""Compare the AOT ports of the MF 5.2 point kernel with the numba kernel (``lapsim.tires.mf52_jit``).

    python compare.py --cython-dir DIR [--pythran-dir DIR] [--numba-cache DIR] [--n 200000]

For the bundled tire and the "every optional term" tires of tests/test_tires_mf52_jit.py (FITTYP 6 and 61,
TYRESIDE LEFT / RIGHT / SYMMETRIC), on the inputs of that test file (in range, and with clipped loads, slips
and inclinations), combined and pure slip:

* agreement: the largest relative difference |a - b| / max(|b|, 1e-300) of fx, fy, mz against numba, the
  number of elements that differ at all (bit identity), and the clip counts;
* speed: the array kernel over n points (minimum of 7 runs after a warm-up) and one point called from Python;
* the same .py run uncompiled (plain Python; a subset of the points, as it is ~100x slower): same checks.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def best(f, reps=7):
    f()
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return min(ts)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cython-dir", required=True)
    ap.add_argument("--pythran-dir")
    ap.add_argument("--numba-cache", default="/tmp/lapsim-kernels/cmpcache")
    ap.add_argument("--n", type=int, default=200_000)
    ap.add_argument("--n-python", type=int, default=2_000)
    args = ap.parse_args()
    os.environ["NUMBA_CACHE_DIR"] = args.numba_cache
    sys.path.insert(0, os.path.join(ROOT, "tests"))
    import numpy as np
    from lapsim.tires import mf52_jit as J
    from lapsim.tires.mf52 import MagicFormula52
    from lapsim.tires.tir import read_tir
    import test_tires_mf52_jit as T

    impls = {"cython": load("mf52_cy", _ext(args.cython_dir, "mf52_cy")),
             "python": load("mf52_cy_plain", os.path.join(HERE, "mf52_cy.py"))}
    assert impls["cython"].__file__.endswith(".so"), impls["cython"].__file__
    assert impls["python"].__file__.endswith(".py")
    if args.pythran_dir:
        impls["pythran"] = load("mf52_pythran", _ext(args.pythran_dir, "mf52_pythran"))

    tires = {"bundled": MagicFormula52(read_tir(T.BUNDLED))}
    for fittyp in (6, 61):
        for side in ("LEFT", "RIGHT", "SYMMETRIC"):
            tires[f"all_terms_{fittyp}_{side.lower()}"] = MagicFormula52(dict(T._all_terms(0, fittyp, side)))
    rng = np.random.default_rng(16)
    report = {"agreement": {}, "speed": {}}
    worst = {k: 0.0 for k in impls}
    ndiff = {k: 0 for k in impls}
    ntot = {k: 0 for k in impls}
    for tname, tire in tires.items():
        P = J.pack(tire)
        for clipped in (False, True):
            X = np.ascontiguousarray(np.array(T._inputs(rng, args.n, clipped)))
            for combined in (True, False):
                ref = np.empty((3, args.n))
                cref = J.mf52_array(P, X, -1.0, combined, ref, 0, args.n)
                for k, mod in impls.items():
                    n = args.n_python if k == "python" else args.n
                    out = np.full((3, args.n), np.nan)
                    if k == "python":
                        c = J.mf52_array(P, X, -1.0, combined, np.empty((3, args.n)), 0, n)   # counts of the subset
                    else:
                        c = cref
                    got = mod.mf52_array(P, X, -1.0, combined, out, 0, n)
                    a, b = out[:, :n], ref[:, :n]
                    same = (a == b) | (np.isnan(a) & np.isnan(b))
                    rel = np.abs(a - b) / np.maximum(np.abs(b), 1e-300)
                    rel[same] = 0.0
                    worst[k] = max(worst[k], float(np.max(rel)))
                    ndiff[k] += int((~same).sum())
                    ntot[k] += a.size
                    assert tuple(int(x) for x in got) == tuple(int(x) for x in c), (k, tname, got, c)
        # speed on the bundled tire, in-range inputs, combined slip
        if tname == "bundled":
            X = np.ascontiguousarray(np.array(T._inputs(rng, args.n, False)))
            out = np.empty((3, args.n))
            t_nb = best(lambda: J.mf52_array(P, X, -1.0, True, out, 0, args.n))
            report["speed"]["numba array ns/point"] = t_nb / args.n * 1e9
            for k, mod in impls.items():
                n = args.n_python if k == "python" else args.n
                t = best(lambda: mod.mf52_array(P, X, -1.0, True, out, 0, n), reps=3 if k == "python" else 7)
                report["speed"][f"{k} array ns/point"] = t / n * 1e9
            counts = np.zeros(5, np.int64)
            pt = (P, 800.0, 0.05, 0.08, 0.01, 1.0, True, counts)
            f_nb = lambda: J.mf52_point(*pt)   # noqa: E731
            report["speed"]["numba point call from Python ns"] = best(lambda: [f_nb() for _ in range(10000)]) / 1e4 * 1e9
            for k, mod in impls.items():
                f = mod.mf52_point
                reps = 3 if k == "python" else 7
                report["speed"][f"{k} point call from Python ns"] = best(lambda: [f(*pt) for _ in range(1000)],
                                                                        reps) / 1e3 * 1e9
                assert f(*pt) == f_nb(), (k, f(*pt), f_nb())
    for k in impls:
        report["agreement"][k] = {"max_rel_diff": worst[k], "values_differing": ndiff[k], "values": ntot[k]}
    print(json.dumps(report, indent=1))


def _ext(d, name):
    for f in os.listdir(d):
        if f.startswith(name + ".") and f.endswith(".so"):
            return os.path.join(d, f)
    raise SystemExit(f"no built {name} in {d}")


if __name__ == "__main__":
    main()
