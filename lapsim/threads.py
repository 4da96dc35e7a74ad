"""The thread budget of the compiled kernels and their shared thread pool.

Large evaluations (a Magic Formula call on ~10⁵ points and more, a fold search over many elements) are split into
contiguous chunks run on a thread pool: the kernels release the GIL, and every element's arithmetic is its own,
so the result is that of one call.  The budget is this process's share of the cores: a sweep's worker processes
set it to ``cores // jobs`` (:func:`set_budget`) so that ``jobs`` processes do not each start a thread per core.
"""

from __future__ import annotations

import os

_STATE = {"budget": max(1, min(4, os.cpu_count() or 1)), "pool": None, "pid": None, "size": 0}


def budget() -> int:
    """Threads a large evaluation may use (≥ 1)."""
    return _STATE["budget"]


def set_budget(threads: int) -> None:
    """Set the thread budget of this process (a sweep worker's share of the cores)."""
    if int(threads) < 1:
        raise ValueError(f"thread budget must be >= 1, got {threads}")
    _STATE["budget"] = int(threads)


def pool():
    """The shared thread pool (as many workers as the budget), re-created in a forked child (threads do not
    survive a fork) and when the budget changed."""
    p = _STATE["pool"]
    if p is None or _STATE["pid"] != os.getpid() or _STATE["size"] != _STATE["budget"]:
        from concurrent.futures import ThreadPoolExecutor

        p = _STATE["pool"] = ThreadPoolExecutor(max_workers=_STATE["budget"], thread_name_prefix="lapsim-kernel")
        _STATE["pid"], _STATE["size"] = os.getpid(), _STATE["budget"]
    return p


def map_chunks(run, n: int, chunk_min: int) -> list:
    """``[run(lo, hi) for each chunk]`` over contiguous chunks of ``range(n)`` of at least ``chunk_min``
    elements, on the pool when there are two chunks or more (else one call ``run(0, n)``)."""
    workers = min(budget(), n // chunk_min) if chunk_min > 0 else 1
    if workers < 2:
        return [run(0, n)]
    bounds = [n * j // workers for j in range(workers + 1)]
    return list(pool().map(lambda j: run(bounds[j], bounds[j + 1]), range(workers)))
