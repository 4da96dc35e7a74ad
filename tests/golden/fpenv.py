"""The floating-point environment the golden results are computed in, the same on every x86-64 machine.

The compiled kernels give the same bits on any x86-64 CPU (gcc -O2 for the baseline instruction set, glibc's
libm), but two libraries below numpy choose code paths by the CPU they run on: numpy's SIMD loops (the
``X86_V4``/AVX-512 groups where the CPU has them) and OpenBLAS's kernels (one per CPU family).  Their
results differ in the last bits, and the transient, MMD, handling and torque-vectoring paths amplify those bits
to ~1e-7 (an adaptive ODE step, an optimizer's iterate).  Records made on an AVX-512 machine therefore moved in
28 of 72 cases on an AVX2 machine with the same code and the same wheels (session 8).

So the golden runs, and only they, pin both choices to what an AVX2 (x86-64-v3) machine does by itself:
numpy's dispatch stops at ``X86_V3`` and OpenBLAS uses its Haswell kernels on one thread.  Production runs
are not pinned: on an AVX-512 machine a user's last bits may differ from the records (≤ ~1e-15 relative in
everything but those amplifying paths).  :func:`pin` must run before numpy is imported; ``tests/conftest.py``
and ``refresh.py`` call it first.
"""

from __future__ import annotations

import os
import platform
import sys

#: The pinned settings (each read by its library when it loads, i.e. at ``import numpy``).
PINNED = {
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    "OPENBLAS_CORETYPE": "Haswell",
    "OPENBLAS_NUM_THREADS": "1",
}


def pin() -> None:
    """Set :data:`PINNED` in this process's environment (inherited by its children); on x86-64 only (elsewhere
    the records cannot be reproduced bit for bit anyway: docs/developing.md)."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return
    if "numpy" in sys.modules and any(os.environ.get(k) != v for k, v in PINNED.items()):
        raise RuntimeError("tests/golden/fpenv.pin() must run before numpy is imported")
    os.environ.update(PINNED)
