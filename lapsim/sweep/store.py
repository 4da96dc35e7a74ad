"""Kept results of a sweep: every finished chunk written durably as it completes, so an interrupted sweep resumes.

A sweep with an output file ``OUT`` keeps its results in the folder ``OUT.parts/`` (format in
``docs/sweeps.md``)::

    OUT.parts/manifest.json                         the study's digest and description (written first)
    OUT.parts/part-000000000-000000063.jsonl        rows of variants 0..63 (first and last, inclusive)
    OUT.parts/part-000000064-000000127.jsonl        ...

A part is one JSON object per line, the worker's row as it came (``variant``, ``event``, ``summary`` -- the
event's summary keys in their order, absent for a failed row --, ``status``, ``error``); JSON keeps Python's
types (int, float, bool, text, null, lists) exactly, so the table assembled from parts is the table assembled from
the rows in memory.  Each part is written to a hidden temporary file, flushed to disk (``fsync``) and renamed
into place: a part either exists whole or not at all.  The file names alone say which variants are done.

:class:`MemoryStore` is the same interface without files (``--no-write``, or the library without ``parts``).
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

from lapsim.errors import InputError

MANIFEST = "manifest.json"
KIND = "lapsim-sweep-parts"
FORMAT = 1
SUFFIX = ".parts"
_PART = re.compile(r"part-(\d+)-(\d+)\.jsonl\Z")
_FAILED = b'"status":"failed"'


def parts_dir(out) -> Path:
    """The folder of kept results of the output file ``out``: ``sweep.parquet`` -> ``sweep.parquet.parts``."""
    out = Path(out)
    return out.with_name(out.name + SUFFIX)


def study_description(study, base_car, events, n_variants: int) -> dict:
    """What makes two sweeps the same study (hashed into the digest): the lapsim version, the base car's resolved
    parameters (``car_sha256``: car file with the fixed overrides), the overrides, the events (module, track and
    the track file's sha256 when it is a file, options -- a base car's solved line by its offsets' sha256), the
    design (axes, zipped axes, sampling), the number of variants and ``line_from``.  Not the study file's path, the
    job count, the chunking or the executor."""
    import hashlib

    from lapsim import __version__

    evs = []
    for name, module, track, options in events:
        track_sha = None
        if isinstance(track, str) and os.path.isfile(track):
            track_sha = hashlib.sha256(Path(track).read_bytes()).hexdigest()
        evs.append({"name": name, "module": module, "track": track, "track_sha256": track_sha,
                    "options": {k: _described(v) for k, v in options.items()}})
    meta = study.to_metadata()
    return {"lapsim_version": __version__, "car": base_car.name, "car_sha256": base_car.sha256(),
            "overrides": list(study.overrides), "events": evs, "axes": meta["axes"], "zip": meta["zip"],
            "sampling": meta["sampling"], "varied_keys": meta["varied_keys"], "n_variants": int(n_variants),
            "line_from": study.line_from}


def _described(value):
    """An event option as the digest sees it: a solved line (:class:`lapsim.line.FixedLine`) by its kind, source
    and offsets' sha256 (not its arrays)."""
    if hasattr(value, "to_metadata") and hasattr(value, "sha256"):
        meta = value.to_metadata()
        return {"kind": meta["kind"], "line_from": meta["line_from"], "sha256": meta["sha256"]}
    return value


def digest_of(description: dict) -> str:
    from lapsim.vehicle.car import canonical_json, sha256_of

    return sha256_of(canonical_json(description))


def _plain(value):
    """JSON for the numpy scalars and arrays an event's summary may hold (as their Python values)."""
    item = getattr(value, "tolist", None)
    if item is not None:
        return item()
    return str(value)


def encode_rows(rows: list[dict]) -> bytes:
    return "".join(json.dumps(r, separators=(",", ":"), default=_plain) + "\n" for r in rows).encode()


class MemoryStore:
    """Chunks' rows kept in memory (nothing to resume)."""

    path = None

    def __init__(self):
        self._parts: dict = {}   # first variant -> (last, rows)
        self.kept = 0            # variants found at the start (none)
        self.kept_failed = 0     # failed rows among them

    def done(self) -> list[tuple[int, int]]:
        """(first, last) of every part, in order."""
        return sorted((f, v[0]) for f, v in self._parts.items())

    def count(self) -> int:
        """Variants kept so far (at the start and since)."""
        return sum(last - first + 1 for first, last in self.done())

    def put(self, first: int, last: int, rows: list[dict]) -> None:
        self._parts[first] = (last, rows)

    def parts(self):
        """Each part's rows, in variant order (a part's rows are released once read)."""
        for first in sorted(self._parts):
            yield self._parts.pop(first)[1]


class PartStore(MemoryStore):
    """Parts as files in a folder (:func:`parts_dir`), with a manifest holding the study's digest."""

    def __init__(self, path, description: dict, resume: bool = False):
        """Open the folder ``path`` for the study ``description`` (:func:`study_description`).

        An existing folder of the same study is resumed (its parts count as done); one of another study, or a
        folder that is not a sweep's, is bad input (never mixed).  ``resume``: the folder must exist (``--resume``
        with nothing kept is bad input)."""
        self.path = Path(path)
        self.digest = digest_of(description)
        self._ranges: dict = {}
        self.kept = self.kept_failed = 0
        manifest = self.path / MANIFEST
        if self.path.exists() and not self.path.is_dir():
            raise InputError(f"{self.path} is a file, not a folder of kept sweep results; move it away")
        if self.path.is_dir() and manifest.exists():
            self._open(manifest, description)
        elif self.path.is_dir() and any(not n.startswith(".") for n in os.listdir(self.path)):
            raise InputError(f"{self.path} is not a folder of kept sweep results (no {MANIFEST}); move it away or "
                             "choose another --out")
        elif resume:
            raise InputError(f"nothing to resume: no kept results in {self.path} (the sweep finished, or never "
                             "started); run it without --resume")
        else:
            from lapsim.results.io import atomic_write

            text = json.dumps({"kind": KIND, "format": FORMAT, "digest": self.digest, "study": description},
                              indent=1, sort_keys=True, default=str) + "\n"
            atomic_write(manifest, lambda tmp: _write_synced(tmp, text.encode()))
        self._clean_temporaries()

    def _open(self, manifest: Path, description: dict) -> None:
        try:
            old = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise InputError(f"cannot read {manifest}: {err}; move {self.path} away or choose another --out") from None
        if not isinstance(old, dict) or old.get("kind") != KIND or old.get("format") != FORMAT:
            raise InputError(f"{manifest} is not a lapsim sweep manifest of format {FORMAT}; move {self.path} away")
        if old.get("digest") != self.digest:
            before = old.get("study") if isinstance(old.get("study"), dict) else {}
            differ = [k for k in description if before.get(k) != json.loads(json.dumps(description[k], default=str))]
            raise InputError(f"{self.path} keeps results of a different study (digest {str(old.get('digest'))[:12]}, "
                             f"this study {self.digest[:12]}; differs in: {', '.join(differ) or 'the digest'}); "
                             "delete the folder to start again, or choose another --out")
        n = description["n_variants"]
        for name in os.listdir(self.path):
            m = _PART.match(name)
            if m is None:
                continue
            first, last = int(m.group(1)), int(m.group(2))
            if not 0 <= first <= last < n:
                raise InputError(f"{self.path / name}: variants {first}..{last} are not in this study's 0..{n - 1}")
            self._ranges[first] = last
        prev = -1
        for first in sorted(self._ranges):
            if first <= prev:
                raise InputError(f"{self.path}: parts overlap at variant {first}; delete the folder to start again")
            prev = self._ranges[first]
            self.kept += prev - first + 1
            self.kept_failed += (self.path / _name(first, prev)).read_bytes().count(_FAILED)

    def _clean_temporaries(self) -> None:
        """Temporary files a killed sweep left behind (never a part: a part is renamed into place whole)."""
        for name in os.listdir(self.path):
            if name.startswith(".part-") and ".tmp" in name:
                try:
                    os.unlink(self.path / name)
                except OSError:
                    pass

    def done(self) -> list[tuple[int, int]]:
        return sorted(self._ranges.items())

    def put(self, first: int, last: int, rows: list[dict]) -> None:
        from lapsim.results.io import atomic_write

        data = encode_rows(rows)
        atomic_write(self.path / _name(first, last), lambda tmp: _write_synced(tmp, data))
        self._ranges[first] = last

    def parts(self):
        for first, last in self.done():
            path = self.path / _name(first, last)
            try:
                text = path.read_bytes()
                rows = [json.loads(line) for line in text.splitlines()]
            except (OSError, ValueError) as err:
                raise InputError(f"cannot read the kept part {path}: {err}; delete it and resume") from None
            yield rows


def _name(first: int, last: int) -> str:
    return f"part-{first:09d}-{last:09d}.jsonl"


def _write_synced(tmp, data: bytes) -> None:
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
