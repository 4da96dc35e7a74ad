"""Build the experiment's ahead-of-time variants of the MF 5.2 point kernel and time each step.

    python build.py cython  OUTDIR   # cython -3 mf52_cy.py -> C, then gcc -O2 -> mf52_cy.<abi>.so
    python build.py cython-empty OUTDIR  # the same for empty_cy.py (the fixed cost of such a module)
    python build.py pythran OUTDIR   # pythran -O2 mf52_pythran.py -> mf52_pythran.<abi>.so

Each step's wall time and CPU time (user+sys of the child processes) is printed as one JSON line.
The compiler flags are those of a normal build (-O2, no -ffast-math, no -march: the same portable code a
wheel would carry).
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
import sysconfig
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def step(name, cmd, out):
    t, c = time.perf_counter(), child_cpu()
    subprocess.run(cmd, check=True)
    out[name] = {"wall_s": time.perf_counter() - t, "cpu_s": child_cpu() - c, "cmd": " ".join(cmd)}


def main():
    which, outdir = sys.argv[1], os.path.abspath(sys.argv[2])
    os.makedirs(outdir, exist_ok=True)
    bindir = os.path.dirname(sys.executable)
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    out = {}
    if which in ("cython", "cython-empty"):
        name = "mf52_cy" if which == "cython" else "empty_cy"
        src = shutil.copy(os.path.join(HERE, name + ".py"), outdir)
        c = os.path.join(outdir, name + ".c")
        so = os.path.join(outdir, name + suffix)
        step("cython", [os.path.join(bindir, "cython"), "-3", src, "-o", c], out)
        step("gcc -O2", ["gcc", "-O2", "-fPIC", "-shared", "-fwrapv", "-fno-strict-aliasing",
                         "-I" + sysconfig.get_paths()["include"], c, "-o", so], out)
    elif which == "pythran":
        src = shutil.copy(os.path.join(HERE, "mf52_pythran.py"), outdir)
        so = os.path.join(outdir, "mf52_pythran" + suffix)
        # pythran's default -std=c++17 fails on this kernel with gcc 12 ("lambda-expression in unevaluated
        # context only available with -std=c++20"); its own flags otherwise (pythran-linux.cfg)
        rc = os.path.join(outdir, "pythranrc")
        with open(rc, "w") as fh:
            fh.write("[compiler]\ncflags=-std=c++20 -fno-math-errno -fvisibility=hidden -fno-wrapv "
                     "-Wno-unused-function -Wno-int-in-bool-context -Wno-unknown-warning-option\n")
        os.environ["PYTHRANRC"] = rc
        step("pythran -O2", [os.path.join(bindir, "pythran"), "-O2", src, "-o", so], out)
    else:
        sys.exit("build.py cython|cython-empty|pythran OUTDIR")
    out["so_bytes"] = os.path.getsize(so)
    print(json.dumps({"build": which, "steps": out}))


if __name__ == "__main__":
    main()
