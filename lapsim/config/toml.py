"""TOML reading with one-line errors (stdlib ``tomllib`` on 3.11+, ``tomli`` before)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from lapsim.errors import InputError

TOMLDecodeError = tomllib.TOMLDecodeError


_BOM = b"\xef\xbb\xbf"


def read_text(path: Path, what: str = "file") -> str:
    """The text of an input file, which must be UTF-8; a leading UTF-8 byte-order mark is accepted and dropped.

    Every input reader (car, track, .tir, geometry CSV/YAML, driver inputs, study and scoring files) reads through
    this, so a binary or Latin-1 file, an unreadable or missing one is one :class:`InputError` line.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"no such {what}", file=str(path)) from None
    except IsADirectoryError:
        raise InputError(f"is a directory, expected a {what}", file=str(path)) from None
    except OSError as err:
        raise InputError(f"cannot read {what} ({err.strerror})", file=str(path)) from None
    if data.startswith(_BOM):
        data = data[len(_BOM):]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise InputError(f"not a UTF-8 text file (byte 0x{data[err.start]:02x} at offset {err.start} cannot be "
                         f"decoded); save it as UTF-8 (a byte-order mark is allowed)", file=str(path),
                         line=line) from None


def read_toml(path: Path) -> dict:
    """Parse a TOML file (UTF-8, see :func:`read_text`); syntax errors become :class:`InputError` with the line
    number."""
    text = read_text(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        msg = str(err)
        m = re.search(r"line (\d+)", msg)
        line = int(m.group(1)) if m else None
        msg = re.sub(r"\s*\(at line \d+, column \d+\)", "", msg)
        raise InputError(f"invalid TOML: {msg}", file=str(path), line=line) from None


def parse_value(text: str):
    """Parse a ``--set`` value with TOML value syntax; a bare word that is not TOML is taken as a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.\-/]*", text.strip()):
            return text.strip()
        raise InputError(f"cannot parse value {text!r} (TOML syntax: 1.5, \"text\", true, [1, 2])") from None
