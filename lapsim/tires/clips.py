"""Tire clip notes, kept with the computation that produced them (not on the shared tire objects).

A Magic Formula tire clips inputs outside its file's validity range (load, slip ratio, slip angle, inclination)
and counts every clipping (:mod:`lapsim.tires.mf52`).  Those counts belong to a computation, not to the tire: a
tire object is shared by every car made from the same file and cached across runs.  So the counts go to the
:class:`ClipLog` of the innermost :func:`recording` block of the running thread (none open: they are not kept),
and the code that makes a result turns its own log into that result's notes::

    with clips.recording() as log:
        ...                                   # evaluate the tires
    notes += log.notes((tire_f, tire_r))      # "<file>: 12 input(s) with slip angle outside ..."

A block's counts are its own: a nested block keeps what happens inside it from the enclosing one (a search
whose clippings are not the result's runs in a block whose log is dropped).  The log lives in a
:class:`contextvars.ContextVar`, so threads (each starts with no block open) and sweep workers never mix their
counts.  The kernels' worker threads only return counts; their caller adds them (:func:`add`).
"""

from __future__ import annotations

import contextlib
import contextvars
import functools

#: The clip-event kinds, in the order of the kernels' ``counts`` arrays (:data:`lapsim.tires.mf52_jit.COUNT_KINDS`).
KINDS = ("fz_low", "fz_high", "kappa", "alpha", "gamma")

_ACTIVE: contextvars.ContextVar = contextvars.ContextVar("lapsim_tire_clip_log", default=None)


class ClipLog:
    """Clip counts per tire object (``{kind: n}``, kinds of :data:`KINDS`) of one :func:`recording` block."""

    def __init__(self):
        self.counts: dict = {}      # id(tire) -> (tire, {kind: n})

    def add(self, tire, counts) -> None:
        """Add a ``counts`` sequence (clip events in the order :data:`KINDS`) for ``tire``."""
        entry = None
        for kind, n in zip(KINDS, counts):
            n = int(n)
            if n:
                if entry is None:
                    entry = self.counts.setdefault(id(tire), (tire, {}))[1]
                entry[kind] = entry.get(kind, 0) + n

    def of(self, tire) -> dict:
        """``{kind: n}`` of ``tire`` (empty if it clipped nothing)."""
        entry = self.counts.get(id(tire))
        return {} if entry is None else dict(entry[1])

    def notes(self, tires) -> list[str]:
        """The notes of ``tires`` (each tire object once, in the order given; the tire's own wording,
        :meth:`lapsim.tires.base.Tire.clip_notes`)."""
        out, seen = [], set()
        for tire in tires:
            if id(tire) in seen:
                continue
            seen.add(id(tire))
            counts = self.of(tire)
            if counts:
                out.extend(tire.clip_notes(counts))
        return out

    def __bool__(self) -> bool:
        return bool(self.counts)


@contextlib.contextmanager
def recording(log: ClipLog | None = None):
    """A block whose tire clip counts go to the :class:`ClipLog` it yields (and nowhere else): a new one, or
    ``log`` continued."""
    log = ClipLog() if log is None else log
    token = _ACTIVE.set(log)
    try:
        yield log
    finally:
        _ACTIVE.reset(token)


def ignoring(func):
    """Decorator: ``func`` runs in a :func:`recording` block of its own whose counts are dropped (a search or a
    table build whose clippings are not its caller's result)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with recording():
            return func(*args, **kwargs)

    return wrapper


def add(tire, counts) -> None:
    """Add ``counts`` (order :data:`KINDS`) for ``tire`` to the innermost open block's log (none open: dropped)."""
    log = _ACTIVE.get()
    if log is not None:
        log.add(tire, counts)


__all__ = ["KINDS", "ClipLog", "recording", "ignoring", "add"]
