"""Imported once by the forkserver of a local sweep (``set_forkserver_preload``), before it forks the workers.

Every worker would otherwise pay the same start-up on its first chunk: importing numba and initialising its CPU
target (≈ 0.7 s of the ≈ 1.2 s a cold worker spends before its first solve; the rest is loading each kernel from
numba's on-disk cache).  Done here, the workers inherit it through ``fork``: once per sweep instead of once per
worker.  Only initialisation runs here -- no kernel is called and no thread pool is started, so forking after it
is safe.  Never raises (the forkserver would die on anything but an ImportError).
"""

from __future__ import annotations


def _preload() -> None:
    try:
        from lapsim import jit

        if jit.enabled():
            from numba.core.registry import cpu_target

            cpu_target.target_context.refresh()  # loads numba's typing and lowering registries
    except Exception:  # noqa: BLE001 - an optimisation only; the worker does it itself on its first kernel call
        pass


_preload()
