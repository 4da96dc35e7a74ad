"""Fresh-process cost of getting the MF 5.2 array kernel ready to call, CPU (process_time) and wall, minimum of
``--reps`` processes:

* cython: ``import mf52_cy`` (the built extension) + the first call;
* numba: ``import numba`` + ``import lapsim.tires.mf52_jit`` + the first ``mf52_array`` call (a cache load;
  run once before so the cache is warm).

    python import_cost.py --cython-dir DIR [--numba-cache DIR] [--reps 7]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

CHILD = r'''
import sys, time, json
t0, c0 = time.perf_counter(), time.process_time()
import numpy as np
t1, c1 = time.perf_counter(), time.process_time()
MODE = sys.argv[1]
if MODE == "cython":
    sys.path.insert(0, sys.argv[2])
    import mf52_cy as K
    f = K.mf52_array
else:
    import numba
    from lapsim.tires import mf52_jit as K
    f = K.mf52_array
t2, c2 = time.perf_counter(), time.process_time()
P = np.load(sys.argv[3])
X = np.ascontiguousarray(np.tile(np.array([[800.0], [0.05], [0.08], [0.01], [1.0]]), (1, 4)))
out = np.empty((3, 4))
f(P, X, -1.0, True, out, 0, 4)
t3, c3 = time.perf_counter(), time.process_time()
print(json.dumps({"import numpy": [t1 - t0, c1 - c0], "import kernel": [t2 - t1, c2 - c1],
                  "first call": [t3 - t2, c3 - c2], "total after numpy": [t3 - t1, c3 - c1]}))
'''


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cython-dir", required=True)
    ap.add_argument("--numba-cache", default="/tmp/lapsim-kernels/cmpcache")
    ap.add_argument("--reps", type=int, default=7)
    args = ap.parse_args()
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                                    "tests"))
    import numpy as np
    from lapsim.tires import mf52_jit as J
    from lapsim.tires.mf52 import MagicFormula52
    from lapsim.tires.tir import read_tir
    import test_tires_mf52_jit as T
    pfile = os.path.join(args.cython_dir, "P.npy")
    np.save(pfile, J.pack(MagicFormula52(read_tir(T.BUNDLED))))
    env = dict(os.environ, NUMBA_CACHE_DIR=args.numba_cache)
    res = {}
    for mode in ("cython", "numba"):
        cmd = [sys.executable, "-c", CHILD, mode, args.cython_dir, pfile]
        subprocess.run(cmd, env=env, check=True, capture_output=True)       # warm-up (fills the numba cache)
        runs = [json.loads(subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout)
                for _ in range(args.reps)]
        res[mode] = {k: {"wall_min_s": min(r[k][0] for r in runs), "cpu_min_s": min(r[k][1] for r in runs)}
                     for k in runs[0]}
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
