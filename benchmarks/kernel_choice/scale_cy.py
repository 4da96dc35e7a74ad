"""How the Cython build cost grows with the amount of kernel code: N renamed copies of mf52_cy.py's kernel
(each ~200 lines of kernel code, the size of ``mf52_jit``'s) in ONE extension module, built like build.py
(cython -3, gcc -O2).  N = 19 is about the size of all of lapsim's kernels (3 723 lines in ``@njit`` bodies).

    python scale_cy.py OUTDIR N [N ...]
"""

from __future__ import annotations

import json
import os
import re
import resource
import subprocess
import sys
import sysconfig
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def module_source(n):
    src = open(os.path.join(HERE, "mf52_cy.py")).read()
    head, _, kernel = src.partition("# ---- the kernel")
    names = re.findall(r"^def (\w+)\(", kernel, flags=re.M)
    copies = []
    for k in range(n):
        body = kernel
        for name in sorted(names, key=len, reverse=True):
            body = re.sub(rf"\b{name}\(", f"{name}_{k}(", body)
        copies.append("# ---- the kernel" + body)
    return head + "\n\n".join(copies)


def main():
    outdir = os.path.abspath(sys.argv[1])
    os.makedirs(outdir, exist_ok=True)
    bindir = os.path.dirname(sys.executable)
    for n in map(int, sys.argv[2:]):
        name = f"mf52_cy_x{n}"
        py = os.path.join(outdir, name + ".py")
        with open(py, "w") as fh:
            fh.write(module_source(n))
        c = os.path.join(outdir, name + ".c")
        so = os.path.join(outdir, name + sysconfig.get_config_var("EXT_SUFFIX"))
        res = {"copies": n}
        for step, cmd in (("cython", [os.path.join(bindir, "cython"), "-3", py, "-o", c]),
                          ("gcc -O2", ["gcc", "-O2", "-fPIC", "-shared", "-fwrapv", "-fno-strict-aliasing",
                                       "-I" + sysconfig.get_paths()["include"], c, "-o", so])):
            t, cc = time.perf_counter(), child_cpu()
            subprocess.run(cmd, check=True)
            res[step] = {"wall_s": time.perf_counter() - t, "cpu_s": child_cpu() - cc}
        res["c_lines"] = sum(1 for _ in open(c))
        print(json.dumps(res))


if __name__ == "__main__":
    main()
