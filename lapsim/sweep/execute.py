"""Run a study: split the variants into chunks, run them locally or on Dask, keep each chunk's rows as it
finishes (:mod:`lapsim.sweep.store`), assemble the long table from the kept parts.

The table never depends on ``jobs``, chunk size, executor or on how often the sweep was interrupted and resumed:
rows are sorted by (variant number, event order) and the columns are fixed by the study and the summaries, so a
re-run writes identical bytes.

Faults: a chunk whose task fails (its worker died, on Dask more often than ``allowed-failures``; or the worker
function raised) is split into single-variant chunks and run again, so one poison variant costs one variant; a
single variant that fails that way becomes failed rows carrying the error.  Losing the executor itself (the
Dask scheduler, a local worker process killed) stops the sweep with :class:`SweepStopped`: what was done is kept.
"""

from __future__ import annotations

import math
import os
import threading
from collections import deque
from dataclasses import dataclass, replace
from itertools import islice

from lapsim.errors import InputError, LapsimError
from lapsim.sweep.study import Study
from lapsim.sweep.store import MemoryStore, PartStore, study_description
from lapsim.sweep.worker import Chunk, error_text, run_chunk

EXECUTORS = ("local", "dask")


@dataclass
class SweepResult:
    table: object        #: pandas.DataFrame, long format
    metadata: dict       #: stored under the Parquet schema-metadata key ``lapsim``
    n_variants: int
    n_failed_rows: int
    n_kept: int = 0      #: variants taken from kept parts (a resumed sweep), not solved by this run
    parts: object = None  #: the folder of kept parts (pathlib.Path) or None


class SweepStopped(LapsimError):
    """The executor was lost mid-sweep (the Dask scheduler, a local worker process): the finished chunks are kept
    in ``parts`` and a re-run (``--resume``) solves the rest.  Exit code 75 (EX_TEMPFAIL: try again)."""

    exit_code = 75

    def __init__(self, message: str, kept: int, total: int, parts=None):
        self.kept, self.total, self.parts = kept, total, parts
        super().__init__(message)

    @property
    def ok(self) -> bool:
        return self.n_failed_rows == 0


def default_jobs() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def chunks_of(items: list, size: int) -> list[list]:
    return [items[i:i + size] for i in range(0, len(items), size)]


def missing_ranges(n: int, done: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The ``[start, stop)`` ranges of variants ``0..n-1`` not covered by the ``(first, last)`` parts ``done``."""
    out, pos = [], 0
    for first, last in sorted(done):
        if first > pos:
            out.append((pos, first))
        pos = max(pos, last + 1)
    if pos < n:
        out.append((pos, n))
    return out


def plan_chunks(missing: list[tuple[int, int]], size: int, jobs: int = 1, taper: bool = False) -> list[tuple]:
    """``[start, stop)`` chunks of at most ``size`` variants covering ``missing`` (never across a gap).

    taper: the last ``jobs × size`` variants go in chunks of a quarter of ``size``: the workers then finish within
    a small chunk of each other instead of one idling for most of a full chunk (≈ 0.8 s at 64 variants of three
    events).  A small chunk costs a little more per variant (set-up), so only the tail is cut."""
    small = max(1, size // 4) if taper else size
    total = sum(b - a for a, b in missing)
    head = max(0, total - jobs * size) if small != size else total
    head -= head % size
    out, pos = [], 0     # pos: variants planned so far
    for a, b in missing:
        while a < b:
            take = min(size if pos < head else small, b - a)
            if pos < head:
                take = min(take, head - pos)
            out.append((a, a + take))
            a += take
            pos += take
    return out


def prepare(study: Study):
    """Load and check the base car, resolve event modules and tracks: every bad input fails here (exit 2)."""
    from lapsim.bundled import resolve
    from lapsim.config.loader import apply_overrides, car_from_dict, override_keys
    from lapsim.config.toml import read_toml
    from lapsim.events import EVENTS, event_module
    from lapsim.track import load_track

    path = resolve(study.car, "cars")
    raw = read_toml(path)
    apply_overrides(raw, study.overrides, file=str(path))
    base_car = car_from_dict(raw, source=path, changed=override_keys(study.overrides))
    events = []
    for e in study.events:
        module = event_module(e.name)  # InputError when unknown / not implemented
        track = e.track if e.track is not None else getattr(module, "DEFAULT_TRACK", None)
        if isinstance(track, str):
            load_track(track)  # a bad track is bad input, not 10 000 failed rows
        events.append((e.name, EVENTS[e.name], e.track, dict(e.options)))
    return raw, str(path), base_car, events


def base_lines(study: Study, base_car, events: list):
    """``events`` with each racing line replaced by the base car's line solved once (``study.line_from ==
    "base"``; the event module's ``line_of``: :func:`lapsim.events.lap.base_line`), and those lines' metadata
    ``{event: FixedLine.to_metadata()}``.  Unchanged events and ``{}`` for ``line_from = "variant"``.  Bad input
    (no event with a racing line) raises InputError; a line that does not converge, its solver's error (exit 1)."""
    if study.line_from != "base":
        return events, {}
    import importlib

    from lapsim.sweep.worker import event_track

    out, lines = [], {}
    for name, module_name, track_ref, options in events:
        module = importlib.import_module(module_name)
        line_of = getattr(module, "line_of", None)
        fixed = None if line_of is None else line_of(base_car, event_track(module, module_name, track_ref),
                                                     dict(options))
        if fixed is not None:
            options = {**options, "line": fixed}
            lines[name] = fixed.to_metadata()
        out.append((name, module_name, track_ref, options))
    if not lines:
        raise InputError("--line-from base (line_from = \"base\") needs an event on a racing line: give --line "
                         "min-curvature|min-time, or line = \"...\" in a lap/autocross/endurance [[event]]")
    return out, lines


def run_sweep(study: Study, jobs: int | None = None, chunk_size: int | None = None, executor: str = "local",
              scheduler=None, progress=None, mp_context: str | None = None, best=None,
              scoring=None, parts=None, resume: bool = False, efficiency=None) -> SweepResult:
    """Solve every variant × event of ``study``.

    jobs: worker processes (local; default all cores; 1 = in this process).  chunk_size: variants per task
    (default: about 4 tasks per worker, at most 64).  executor: ``"local"`` or ``"dask"`` with ``scheduler``
    an address (``tcp://host:8786``) or a ``distributed.Client``.  progress: called as ``progress(done,
    failed_rows)`` (variants done, kept ones included, and failed rows so far) once before the first solve and
    after every chunk.  mp_context: multiprocessing start method (default ``forkserver`` where available, else
    ``spawn``).  best/scoring: reference best times and a scoring table (:mod:`lapsim.scoring`) to add a
    ``points`` column; efficiency: the reference's ``[efficiency]`` table (``best_co2_kg``, ``distance_m``, optional
    ``best_factor``) to add ``efficiency_points`` to endurance rows.  parts: a folder (:func:`lapsim.sweep.store.parts_dir`; or a function of the base car's name
that gives it) where every finished chunk is kept;
    kept parts of the same study are not solved again (a different study's is bad input), and ``resume=True``
    requires them.  Without ``parts`` the rows are kept in memory.  The caller removes the parts
    (``result.parts``) once the table is written: :func:`finish`.
    """
    if executor not in EXECUTORS:
        raise InputError(f"unknown executor {executor!r}; allowed: {', '.join(EXECUTORS)}")
    raw, source, base_car, events = prepare(study)
    n_variants = study.n_variants()
    if not n_variants:
        raise InputError("the study has no variants")
    jobs = default_jobs() if jobs is None else jobs
    if jobs < 1:
        raise InputError(f"--jobs must be ≥ 1 (got {jobs})")
    auto = chunk_size is None
    if auto:
        chunk_size = max(1, min(64, math.ceil(n_variants / (4 * jobs))))
    if chunk_size < 1:
        raise InputError(f"--chunk-size must be ≥ 1 (got {chunk_size})")
    backend = _DaskBackend(scheduler) if executor == "dask" else None  # no scheduler: bad input before any file
    if callable(parts):
        parts = parts(base_car.name)
    try:
        events, lines = base_lines(study, base_car, events)  # solved once here, shipped to workers in the chunks
        store = (PartStore(parts, study_description(study, base_car, events, n_variants), resume=resume)
                 if parts is not None else MemoryStore())
    except BaseException:
        if backend is not None:
            backend.close()
        raise
    missing = missing_ranges(n_variants, store.done())
    plan = plan_chunks(missing, chunk_size, jobs, taper=auto and (jobs > 1 or executor == "dask"))
    from lapsim.config.loader import override_keys

    changed = override_keys(study.overrides)

    def chunks():
        """The planned chunks, built as they are submitted (the design is walked once, never held whole)."""
        it, pos = study.iter_variants(), 0
        for a, b in plan:
            if a > pos:
                next(islice(it, a - pos - 1, None), None)  # skip the kept variants
            part = list(zip(range(a, b), islice(it, b - a)))
            pos = b
            yield Chunk(raw, source, events, part, changed, study.line_from)

    tally = _Tally(store, progress)
    if backend is None:
        backend = (_SerialBackend() if jobs == 1 or len(plan) <= 1
                   else _PoolBackend(jobs, min(jobs, len(plan)), mp_context, events))
    try:
        if plan:
            _drive(backend, chunks(), tally)
    except _Lost as err:
        kept = store.count() if store.path else 0
        raise SweepStopped(f"{err}; {kept} of {n_variants} variants are kept"
                           + (f" in {store.path}" if store.path else " (nothing kept: no output file)"),
                           kept, n_variants, store.path) from None
    except KeyboardInterrupt:
        raise SweepInterrupted(store.count() if store.path else 0, n_variants, store.path) from None
    finally:
        backend.close()
    done = store.done()
    if missing_ranges(n_variants, done):  # pragma: no cover - every planned chunk was recorded or raised
        raise LapsimError(f"internal error: variants {missing_ranges(n_variants, done)[:3]} were not solved")
    res = assemble(study, base_car, store.parts(), n_variants, best=best, scoring=scoring, efficiency=efficiency,
                   lines=lines)
    res.n_kept, res.parts = store.kept, store.path
    return res


def finish(result: SweepResult) -> None:
    """Remove the kept parts of a sweep whose table has been written (nothing to resume any more)."""
    if result.parts is not None:
        import shutil

        shutil.rmtree(result.parts, ignore_errors=True)


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGINT) during a sweep: ``kept`` of ``total`` variants are kept in ``parts`` (None: nothing is
    kept, the sweep had no output file)."""

    def __init__(self, kept: int, total: int, parts=None):
        self.kept, self.total, self.parts = kept, total, parts
        super().__init__(f"interrupted: {kept} of {total} variants kept")


class _Lost(Exception):
    """The executor itself is gone (not one chunk's failure)."""


class _Tally:
    """Records finished chunks in the store and reports progress."""

    def __init__(self, store, progress):
        self.store, self.progress = store, progress
        self.solved = 0
        self.failed = store.kept_failed
        if progress:
            progress(store.kept, self.failed)

    def record(self, chunk: Chunk, rows: list[dict]) -> None:
        numbers = [n for n, _ in chunk.variants]
        self.store.put(numbers[0], numbers[-1], rows)
        self.solved += len(numbers)
        self.failed += sum(r["status"] != "ok" for r in rows)
        if self.progress:
            self.progress(self.store.kept + self.solved, self.failed)


def failed_rows(chunk: Chunk, text: str) -> list[dict]:
    """The rows of a chunk that could not be run at all (every variant × event failed with ``text``)."""
    return [{"variant": n, "event": name, "status": "failed", "error": text}
            for n, _ in chunk.variants for name, *_rest in chunk.events]


#: a task's outcomes (the backends' ``wait`` gives ``(handle, kind, value)``): ``OK`` (value: the rows); ``RAISED``
#: (the worker function raised: value the error text -- deterministic, not retried); ``DIED`` (its worker died
#: running it more often than the executor allows); ``AGAIN`` (its result was lost, not failed: run it again)
OK, RAISED, DIED, AGAIN = "ok", "raised", "died", "again"
MAX_AGAIN = 3


def _drive(backend, chunks, tally) -> None:
    """Keep at most ``backend.window`` chunks in flight (the parent's memory stays bounded); record each result.

    A chunk whose task failed is split into single variants (run first).  A single variant that raised is
    recorded as failed rows with the error.  One whose worker died is a suspect (a task queued on the same worker
    as a poison variant dies with it): suspects run again at the end, one at a time with nothing else in flight,
    and one that kills its worker then too is recorded as failed rows -- never retried forever."""
    pending: dict = {}
    retry: deque = deque()
    suspects: deque = deque()
    again: dict = {}
    chunks = iter(chunks)

    def refill():
        while len(pending) < backend.window:
            chunk = retry.popleft() if retry else next(chunks, None)
            if chunk is None:
                break
            pending[backend.submit(chunk)] = (chunk, False)
        if not pending and suspects:
            chunk = suspects.popleft()
            pending[backend.submit(chunk)] = (chunk, True)

    refill()
    while pending:
        for handle, kind, value in backend.wait(pending):
            chunk, alone = pending.pop(handle)
            key = (chunk.variants[0][0], len(chunk.variants))
            if kind == OK:
                tally.record(chunk, value)
            elif kind == AGAIN and again.get(key, 0) < MAX_AGAIN:
                again[key] = again.get(key, 0) + 1
                retry.append(chunk)
            elif len(chunk.variants) > 1:
                retry.extend(replace(chunk, variants=[v]) for v in chunk.variants)
            elif kind == DIED and not alone:
                suspects.append(chunk)
            else:
                tally.record(chunk, failed_rows(chunk, value))
        refill()


class _SerialBackend:
    """In this process, one chunk at a time."""

    window = 1

    def __init__(self):
        self._done: list = []

    def submit(self, chunk):
        try:
            result = (OK, run_chunk(chunk))
        except Exception as err:  # noqa: BLE001 - the chunk's failure, handled by _drive
            result = (RAISED, error_text(err))
        self._done.append(result)
        return len(self._done)

    def wait(self, pending):
        out = [(h, *self._done[h - 1]) for h in list(pending)]
        self._done = [None] * len(self._done)  # the rows are released once recorded
        return out

    def close(self):
        pass


def _worker_init(threads: int) -> None:
    """A worker process's set-up: its share of the cores for the kernels' thread pool (``jobs`` processes on
    as many cores would otherwise each start threads on every core)."""
    from lapsim import threads as budget

    budget.set_budget(threads)


def _import_table_libraries() -> None:
    try:
        import pandas  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except Exception:  # noqa: BLE001 - only a head start; assemble/write import them (and report errors) anyway
        pass


class _PoolBackend:
    """Local worker processes (``ProcessPoolExecutor``)."""

    def __init__(self, jobs: int, n_proc: int, mp_context: str | None, events: list):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        method = mp_context or ("forkserver" if "forkserver" in multiprocessing.get_all_start_methods()
                                else "spawn")
        ctx = multiprocessing.get_context(method)
        if method == "forkserver":
            # the workers inherit these imports (lapsim.sweep.preload: the solver and kernel modules) from the
            # forkserver
            modules = sorted({module for _name, module, _track, _opts in events})  # imported by prepare()
            ctx.set_forkserver_preload(["lapsim.sweep.worker", "numpy", "lapsim.sweep.preload", *modules])
        if method != "fork":
            # the table's libraries are imported while the workers solve (≈ 0.35 s that would otherwise be a
            # serial step after the last chunk, with the workers' cores idle; not with "fork": a worker forked
            # while the thread holds an import lock would inherit it held)
            threading.Thread(target=_import_table_libraries, daemon=True).start()
        threads = max(1, (os.cpu_count() or 1) // n_proc)
        self.window = 2 * n_proc + 2   # the pool's call queue holds n_proc + 1; the rest wait here
        self.pool = ProcessPoolExecutor(max_workers=n_proc, mp_context=ctx, initializer=_worker_init,
                                        initargs=(threads,))
        import queue

        self._finished = queue.SimpleQueue()   # futures as they finish (their done callbacks put them)

    def submit(self, chunk):
        fut = self.pool.submit(run_chunk, chunk)
        fut.add_done_callback(self._finished.put)
        return fut

    def wait(self, pending):
        # a C SimpleQueue, not concurrent.futures.wait: Ctrl-C inside wait() can leave a future's lock held (its
        # waiters take every future's lock in turn), and the pool's shutdown then hangs forever
        from concurrent.futures.process import BrokenProcessPool

        fut = self._finished.get()
        err = fut.exception()
        if isinstance(err, BrokenProcessPool):
            raise _Lost("a worker process died (killed, or out of memory)")
        if err is not None and not isinstance(err, Exception):
            # Ctrl-C reaches the workers too (one process group): never a failed row kept for resuming
            raise KeyboardInterrupt
        return [(fut, OK, fut.result()) if err is None else (fut, RAISED, error_text(err))]

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


class _DaskBackend:
    """Chunks as tasks on a Dask distributed cluster."""

    def __init__(self, scheduler):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - optional extra
            raise InputError("--executor dask needs the cluster extra: pip install 'lapsim[cluster]'") from None
        if scheduler is None:
            raise InputError("--executor dask needs --scheduler tcp://HOST:PORT")
        self.own = not isinstance(scheduler, Client)
        if self.own:
            try:
                self.client = Client(scheduler, timeout=30)
            except OSError as err:
                raise InputError(f"cannot reach the Dask scheduler {scheduler}: {err}") from None
        else:
            self.client = scheduler
        self.address = getattr(self.client.scheduler, "address", None) or str(scheduler)
        try:
            threads = sum(self.client.nthreads().values())
        except Exception:  # noqa: BLE001 - only sizes the window
            threads = 4
        self.window = max(8, 2 * threads)
        self._futures = None

    def submit(self, chunk):
        from distributed import as_completed

        fut = self.client.submit(run_chunk, chunk, pure=False)
        if self._futures is None:
            self._futures = as_completed([fut])
        else:
            self._futures.add(fut)
        return fut

    def wait(self, pending):
        fut = next(self._futures)
        status = fut.status
        if status == "finished":
            try:
                return [(fut, OK, fut.result())]
            except Exception as err:  # noqa: BLE001 - lost between its end and the gather: judged below
                lost = error_text(err)
        elif status == "error":
            err = fut.exception()
            if type(err).__name__ == "KilledWorker":
                return [(fut, DIED, "worker died: " + error_text(err))]
            return [(fut, RAISED, error_text(err))]
        else:
            lost = f"task {status}"
        if self.client.status != "running":
            raise _Lost(f"lost the Dask scheduler {self.address}")
        return [(fut, AGAIN, f"result lost ({lost})")]

    def close(self):
        if self._futures is not None:
            self._futures.clear()
        if self.own:
            try:
                self.client.close()
            except Exception:  # noqa: BLE001 - closing after the scheduler was lost
                pass


def _list_keys(study: Study, keys: list[str]) -> list[str]:
    """The varied keys some variant gives a list value (a column of their ``repr``)."""
    candidates = set()
    for ax in [*study.axes, *(a for g in study.zips for a in g)]:
        if any(isinstance(v, list) for v in ax.values):
            candidates.add(ax.key)
    for d in (study.sampling.dims if study.sampling else ()):
        if any(isinstance(v, list) for v in d.values):
            candidates.add(d.key)
    if not candidates:
        return []
    found = set()
    for var in study.iter_variants():
        found.update(k for k in candidates if isinstance(var[k], list))
        if found == candidates:
            break
    return [k for k in keys if k in found]


def _records_column(name: str, values: list):
    """A column as ``DataFrame.from_records`` of the whole table's rows makes it (its type inference works column by
    column, so building one column at a time gives the same column without ever holding the rows as records)."""
    import pandas as pd

    return pd.DataFrame.from_records(zip(values), columns=[name], nrows=len(values))[name]


def _number_or_none(v) -> bool:
    return v is None or isinstance(v, (int, float)) and not isinstance(v, bool)


class _Column:
    """One column's values in row order, compact: floats (most values of a sweep) packed 8 bytes each in an array
    with the few other values (None of a failed row, ...) kept aside by row; a column of many other values (text,
    bools, integers) becomes a plain list.  Iterating gives back exactly the values appended."""

    __slots__ = ("floats", "other", "items")

    def __init__(self, n_none: int = 0):
        from array import array

        self.floats, self.other, self.items = array("d"), {}, None
        for _ in range(n_none):
            self.append(None)

    def append(self, v) -> None:
        if self.items is not None:
            self.items.append(v)
        elif type(v) is float:
            self.floats.append(v)
        else:
            self.other[len(self.floats)] = v
            self.floats.append(0.0)
            if len(self.other) > 4096 and 4 * len(self.other) > len(self.floats):
                self.items = list(self)
                self.floats = self.other = None

    def __iter__(self):
        if self.items is not None:
            return iter(self.items)
        other = self.other
        return (other[i] if i in other else x for i, x in enumerate(self.floats))

    def series(self, name: str, numbers: bool = False):
        """The column as the table has it: ``DataFrame.from_records``' column, and with ``numbers`` a float64
        column (NaN for None) when every value is a number or None (not a bool)."""
        import numpy as np
        import pandas as pd

        if self.items is None and all(map(_number_or_none, self.other.values())) and (numbers or not self.other):
            # floats only (from_records makes float64), or numbers and None to be made float64 anyway: the same
            # values without building a Python object per value
            a = np.frombuffer(self.floats, dtype=np.float64)
            for i, v in self.other.items():
                a[i] = np.nan if v is None else float(v)
            return pd.Series(a, name=name)
        col = _records_column(name, self.items if self.items is not None else list(self))
        # a float or integer column holds numbers only (bools would make it bool or object), so only object columns
        # need the per-value test
        kind = col.dtype.kind
        if numbers and (kind in "fiu" or kind == "O" and col.map(_number_or_none).all()):
            col = col.astype("float64")
        return col


def _efficiency_points(row: dict, scoring, best: dict, ref: dict, fuel: str):
    """Efficiency points of an endurance row (FSAE D.13: its time and net energy or fuel, the reference's
    ``best_co2_kg``, ``distance_m`` and optional ``best_factor``), None for other rows or without the amounts."""
    from lapsim.scoring import efficiency_points

    if row["event"] != "endurance" or row.get("status", "ok") != "ok" or row.get("time_s") is None:
        return None
    amount, kind = (row.get("energy_kWh"), "electric") if row.get("fuel_L") is None else (row["fuel_L"], fuel)
    if amount is None or not ("best_co2_kg" in ref and "distance_m" in ref):
        return None
    return efficiency_points(scoring, row["time_s"], amount, kind, ref["distance_m"],
                             best.get("endurance", row["time_s"]), ref["best_co2_kg"], ref.get("best_factor"))


def assemble(study: Study, base_car, parts, n_variants: int, best=None, scoring=None,
             efficiency=None, lines=None) -> SweepResult:
    """The long table (one row per variant × event) and its metadata, from ``parts``: the chunks' rows (lists of
    worker rows) in variant order.  Columns are gathered part by part; a part's rows are dropped once read.
    lines: the base car's solved lines by event (:func:`base_lines`), for the metadata."""
    import pandas as pd

    from lapsim import __version__

    order = {e.name: i for i, e in enumerate(study.events)}
    keys = study.varied_keys
    lists = set(_list_keys(study, keys))
    texts: dict = {}   # one object per distinct text (a million rows of "ok" hold one string)
    from array import array

    numbers = array("q")
    events, status, errors = [], [], []
    varied = {k: _Column() for k in keys}
    summary: dict = {}   # summary key -> _Column (first seen order over the sorted rows)
    design, at, var = study.iter_variants(), -1, None
    n = 0
    for rows in parts:
        rows.sort(key=lambda r: (r["variant"], order[r["event"]]))
        for r in rows:
            number = r["variant"]
            while at < number:
                var, at = next(design), at + 1
            numbers.append(number)
            events.append(texts.setdefault(r["event"], r["event"]))
            for k in keys:
                v = var[k]
                varied[k].append(repr(v) if k in lists and isinstance(v, list) else v)
            s = r.get("summary")
            if s:
                for k in s:
                    if k not in summary:
                        summary[k] = _Column(n)
                for k, col in summary.items():
                    v = s.get(k)
                    col.append(texts.setdefault(v, v) if type(v) is str else v)
            else:
                for col in summary.values():
                    col.append(None)
            status.append(texts.setdefault(r["status"], r["status"]))
            errors.append(texts.setdefault(r["error"], r["error"]))
            n += 1
    summary_keys = [k for k in summary if k not in keys and k not in ("variant", "event", "status", "error")]
    import numpy as np

    series = {"variant": pd.Series(np.frombuffer(numbers, dtype=np.int64), name="variant"),
              "event": _records_column("event", events)}
    for k in keys:
        series[k] = varied.pop(k).series(k)
    if best is not None:
        from lapsim.scoring import event_points

        times = summary["time_s"] if "time_s" in summary_keys else [None] * n
        points = _Column()
        for ev, st, t in zip(events, status, times):
            points.append(event_points(scoring, ev, t, best.get(ev))
                          if st == "ok" and t is not None and ev in best and ev in scoring.events else None)
        eff = None
        if efficiency is not None and scoring.efficiency is not None and "endurance" in order:
            fuel = base_car.params.get("fuel", {}).get("type", "gasoline")
            cols = {k: (list(summary[k]) if k in summary_keys else [None] * n) for k in ("energy_kWh", "fuel_L")}
            eff = _Column()
            for j, (ev, st, t) in enumerate(zip(events, status, times)):
                row = {"event": ev, "status": st, "time_s": t, "energy_kWh": cols["energy_kWh"][j],
                       "fuel_L": cols["fuel_L"][j]}
                eff.append(_efficiency_points(row, scoring, best, efficiency, fuel))
    for k in summary_keys:
        series[k] = summary.pop(k).series(k, numbers=True)
    if best is not None:
        series["points"] = points.series("points", numbers=True)
        if eff is not None:
            series["efficiency_points"] = eff.series("efficiency_points", numbers=True)
    series["status"], series["error"] = _records_column("status", status), _records_column("error", errors)
    del summary, events, errors
    df = pd.DataFrame(series)
    del series
    n_failed = int((df["status"] != "ok").sum())
    meta = {
        "kind": "sweep",
        "lapsim_version": __version__,
        "car": base_car.name,
        "car_file": str(base_car.source) if base_car.source else None,
        "car_sha256": base_car.sha256(),
        "parameters": base_car.params,
        "study": study.to_metadata(),
        "events": [e.name for e in study.events],
        "varied_keys": keys,
        "summary_keys": summary_keys,
        "n_variants": n_variants,
        "n_rows": len(df),
        "n_failed_rows": n_failed,
        "line_from": study.line_from,
        "base_lines": dict(lines or {}),
    }
    if best is not None:
        meta["points"] = {"scoring": scoring.name, "best": dict(best)}
    return SweepResult(df, meta, n_variants, n_failed)
