"""Atomic, byte-reproducible result files.

* Parquet: the trace table, with the metadata JSON under the schema-metadata key ``lapsim``.
* CSV: the trace table, with the metadata in a sidecar ``OUT.json`` (both written, or neither).

Writes go to a temporary file in the target folder and are renamed into place (``os.replace``), so a
crash never leaves a half-written result.  Same input -> byte-identical file (no timestamps; sorted JSON).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

FORMATS = ("parquet", "csv")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


def _reason(err: OSError, path: Path) -> str:
    """The cause of a failed write, in words (no traceback)."""
    import errno

    blocker = _file_in_the_way(path)
    if blocker is not None:
        return f"{blocker} is a file, not a folder"
    if err.errno == errno.ENOSPC:
        return "no space left on the device (ENOSPC)"
    if err.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    if err.errno == errno.EROFS:
        return "read-only file system"
    if err.errno == errno.EISDIR or path.is_dir():
        return "it is a folder"
    name = errno.errorcode.get(err.errno or 0)
    text = (err.strerror or str(err)).rstrip(".")
    return f"{text} ({name})" if name else text


def output_error(path, err: OSError):
    """The :class:`lapsim.errors.InputError` (exit 2, one line) for an output file that could not be written."""
    from lapsim.errors import InputError

    path = Path(path)
    return InputError(f"cannot write {path}: {_reason(err, path)}; nothing was written")


def _file_in_the_way(path: Path) -> Path | None:
    """The nearest existing ancestor of ``path`` when it is a regular file (a folder is needed there), else
    None."""
    for parent in path.parents:
        if parent.exists():
            return None if parent.is_dir() else parent
    return None


def check_output_path(path) -> None:
    """Refuse early (before any work) an output path under a regular file or an existing folder."""
    path = Path(path)
    blocker = _file_in_the_way(path)
    if blocker is not None:
        from lapsim.errors import InputError

        raise InputError(f"cannot write {path}: {blocker} is a file, not a folder")
    if path.is_dir():
        from lapsim.errors import InputError

        raise InputError(f"cannot write {path}: it is a folder")


def _unlink(path) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def _backup(path: Path):
    """A hard link (else a copy) of an existing ``path`` under a temporary name, or None if there is no file."""
    if not path.exists():
        return None
    fd, bak = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".bak", dir=path.parent)
    os.close(fd)
    os.unlink(bak)
    try:
        os.link(path, bak)
    except OSError:
        import shutil

        shutil.copy2(path, bak)
    return bak


def atomic_write_many(items) -> None:
    """Write several files all or none: ``items`` is ``[(path, write), ...]``; each ``write(tmp_path)`` writes a
    temporary file beside its ``path``, and only when every one succeeded are they renamed into place (the last
    item last).  If a rename fails, the files already renamed are restored (or removed), so the set is either
    the old one or the new one.  An ``OSError`` (full disk, read-only folder, a file where a folder is needed)
    becomes an :class:`lapsim.errors.InputError`: one line, exit code 2, no temporary file left behind.

    Temporary names are ``.NAME.XXXX.tmp.SUFFIX`` (hidden, and with the target's suffix, for writers such as
    matplotlib that choose the format from it).
    """
    items = [(Path(p), w) for p, w in items]
    tmps: list = []
    done: list = []   # (path, backup or None) of the files renamed into place
    path = items[0][0] if items else Path(".")
    try:
        for path, write in items:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}", dir=path.parent)
            os.close(fd)
            tmps.append(tmp)
            write(tmp)
            os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp creates 0600; give the file the usual permissions
        for (path, _), tmp in zip(items, tmps):
            bak = _backup(path) if len(items) > 1 else None
            try:
                os.replace(tmp, path)
            except BaseException:
                if bak:
                    _unlink(bak)
                raise
            done.append((path, bak))
    except BaseException as err:
        for p, bak in reversed(done):
            try:
                if bak:
                    os.replace(bak, p)
                else:
                    _unlink(p)
            except OSError:
                pass
        for tmp in tmps:
            try:
                _unlink(tmp)
            except OSError:
                pass
        if isinstance(err, OSError):
            raise output_error(path, err) from None
        raise
    for _, bak in done:
        if bak:
            _unlink(bak)


def atomic_write(path: Path, write) -> None:
    """Call ``write(tmp_path)`` for a temporary file beside ``path``, then rename it into place (atomic).

    Failures to write (``OSError``) become a one-line :class:`lapsim.errors.InputError`; see
    :func:`atomic_write_many`.
    """
    atomic_write_many([(path, write)])


def meta_json(metadata: dict) -> str:
    """The metadata as one line of canonical JSON (sorted keys, no NaN): the Parquet key and the sidecar."""
    return json.dumps(metadata, sort_keys=True, separators=(",", ":"), default=str, allow_nan=False)


def write_table(df, metadata: dict, path, fmt: str = "parquet") -> Path:
    """Write a DataFrame and its metadata atomically as Parquet or CSV (+ ``.json`` sidecar)."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}; allowed: {', '.join(FORMATS)}")
    path = Path(path)
    meta = meta_json(metadata)
    if df is None:
        df = pd.DataFrame()
    if fmt == "parquet":
        table = pa.Table.from_pandas(df, preserve_index=False)
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"lapsim": meta.encode()})
        atomic_write(path, lambda tmp: pq.write_table(table, tmp, compression="zstd"))
    else:
        # the table and its sidecar: both or neither (the sidecar first, so a new table never has an old sidecar)
        atomic_write_many([(sidecar_path(path), lambda tmp: Path(tmp).write_text(meta + "\n", encoding="utf-8")),
                           (path, lambda tmp: df.to_csv(tmp, index=False, float_format="%.10g",
                                                        lineterminator="\n"))])
    return path


def sidecar_path(path) -> Path:
    """The metadata sidecar of a CSV file: ``OUT.csv`` -> ``OUT.csv.json``."""
    path = Path(path)
    return path.with_name(path.name + ".json")


def write_result(result, path, fmt: str = "parquet") -> Path:
    """Write a :class:`lapsim.results.Result` (trace + metadata)."""
    return write_table(result.trace, result.metadata(), path, fmt)


def read_result(path):
    """Read a result file: returns ``(trace DataFrame, metadata dict)``."""
    import pyarrow.parquet as pq

    path = Path(path)
    if path.suffix.lower() == ".csv":
        import pandas as pd

        meta_path = sidecar_path(path)
        meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
        return pd.read_csv(path), meta
    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(b"lapsim")
    meta = json.loads(raw) if raw else {}
    return table.to_pandas(), meta

