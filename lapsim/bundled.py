"""Bundled data files (cars, tracks, tires) and resolution of bare names.

The visible source of the bundled files is the repository's top-level ``cars/``, ``tracks/`` and
``tires/`` folders; ``pip install .`` ships them inside the package as ``lapsim._bundled.<kind>``
(see ``pyproject.toml``).  A reference that is an existing path is used as it is; otherwise a *bare name* --
no directory part and no suffix (``fst05e``) -- resolves to the bundled file of that kind.  Anything else (a path
such as ``cars/fst05e.toml``, or ``fst05e.toml``) never does: a file that does not exist is an error, so a
missing copy is never silently replaced by the bundled file of the same name.
"""

from __future__ import annotations

import functools
from pathlib import Path

from lapsim.errors import InputError, did_you_mean

#: kind -> file suffixes it holds
KINDS = {"cars": (".toml",), "tracks": (".toml",), "tires": (".tir",)}


@functools.lru_cache(maxsize=None)
def bundled_dir(kind: str) -> Path:
    """Folder holding the bundled files of ``kind`` ("cars", "tracks" or "tires")."""
    if kind not in KINDS:
        raise ValueError(f"unknown bundled kind {kind!r}")
    here = Path(__file__).resolve().parent
    installed = here / "_bundled" / kind
    if installed.is_dir():
        return installed
    try:  # editable installs map the package to the top-level folder
        from importlib.resources import files

        candidate = Path(str(files(f"lapsim._bundled.{kind}")))
        if candidate.is_dir():
            return candidate
    except (ModuleNotFoundError, TypeError, ValueError):
        pass
    return here.parent / kind  # source checkout


def list_bundled(kind: str) -> list[Path]:
    """Sorted bundled files of ``kind`` (main data files only, e.g. ``*.toml`` for cars)."""
    folder = bundled_dir(kind)
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.suffix in KINDS[kind] and p.is_file())


def is_bare_name(ref: str | Path) -> bool:
    """True for a bare name: no directory part (no ``/`` or ``\\``, not ``~`` or ``.``-relative) and no suffix."""
    text = str(ref)
    return (bool(text) and "/" not in text and "\\" not in text and not text.startswith(("~", "."))
            and Path(text).suffix == "")


def bundled_file(name: str, kind: str) -> Path | None:
    """The bundled file of ``kind`` whose stem is the bare ``name``, or None."""
    for candidate in list_bundled(kind):
        if candidate.stem == name:
            return candidate
    return None


def resolve(ref: str | Path, kind: str) -> Path:
    """Path of ``ref``: the file itself if it exists, else -- for a bare name only -- the bundled file of that name.

    Raises :class:`InputError` (exit code 2) when neither exists: for a bare name naming the bundled choices,
    for a path "no such file" (and the bare name to use when a bundled file has that name).
    """
    path = Path(ref).expanduser()
    if path.is_file():
        return path.resolve()
    if path.is_dir():
        raise InputError(f"is a directory, expected a {kind[:-1]} file", file=str(ref))
    stems = [c.stem for c in list_bundled(kind)]
    if not is_bare_name(ref):
        hint = (f" (a path never falls back to a bundled file; for the bundled {kind[:-1]} give the bare name "
                f"{path.stem})" if path.stem in stems else "")
        raise InputError(f"no such file{hint}", file=str(ref))
    found = bundled_file(str(ref), kind)
    if found is not None:
        return found
    hint = did_you_mean(str(ref), stems)
    raise InputError(
        f"no such file, and no bundled {kind[:-1]} of that name{hint}; bundled: {', '.join(stems) or 'none'}",
        file=str(ref))
