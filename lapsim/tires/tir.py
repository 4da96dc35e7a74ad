"""Reader for tire property files (.tir, TNO / ADAMS "Tiem Orbit" format).

Accepted syntax::

    [SECTION]                       section header (case-insensitive name)
    KEY = value  $ comment          numeric value (Fortran ``1.0D+03`` exponents accepted)
    KEY = 'text' $ comment          quoted string (single or double quotes)
    ! comment line                  also lines starting with ``$`` or ``#``
    {a b c} / bare number rows      table rows of sections such as [SHAPE]: skipped

Values of the UNITS section (LENGTH, FORCE, ANGLE, MASS, TIME) convert the *dimensional* parameters of the
file to SI (m, N, rad, kg, s): dimensions, stiffness/damping, loads, ranges, speeds.  The Magic Formula
coefficients (PCX1, PKY1, QBZ1, ...) are dimensionless or defined on SI slips/angles and are never converted,
as in MF-Tyre and ADAMS.

:func:`read_tir` returns a flat ``{KEY: value}`` dict (upper-case keys; floats, or str for text), plus
``"_warnings"`` (list of str) and ``"_file"``.  Errors raise :class:`lapsim.errors.InputError` with the file and
line number (exit code 2).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from lapsim.errors import InputError

#: unit name (lower case) -> factor to SI
LENGTH_UNITS = {"meter": 1.0, "metre": 1.0, "m": 1.0, "mm": 1e-3, "millimeter": 1e-3, "millimetre": 1e-3,
                "cm": 1e-2, "centimeter": 1e-2, "km": 1e3, "inch": 0.0254, "in": 0.0254, "foot": 0.3048,
                "ft": 0.3048}
FORCE_UNITS = {"newton": 1.0, "n": 1.0, "kn": 1e3, "kilonewton": 1e3, "lbf": 4.4482216152605,
               "pound_force": 4.4482216152605, "kgf": 9.80665, "kilogram_force": 9.80665}
ANGLE_UNITS = {"radian": 1.0, "radians": 1.0, "rad": 1.0, "degree": 0.017453292519943295,
               "degrees": 0.017453292519943295, "deg": 0.017453292519943295}
MASS_UNITS = {"kg": 1.0, "kilogram": 1.0, "gram": 1e-3, "g": 1e-3, "tonne": 1e3, "lbm": 0.45359237,
              "pound_mass": 0.45359237, "slug": 14.593902937}
TIME_UNITS = {"second": 1.0, "sec": 1.0, "s": 1.0, "millisecond": 1e-3, "ms": 1e-3, "minute": 60.0,
              "min": 60.0, "hour": 3600.0}
PRESSURE_UNITS = {"pascal": 1.0, "pa": 1.0, "kpa": 1e3, "bar": 1e5, "psi": 6894.757293168}
_UNIT_TABLES = {"LENGTH": LENGTH_UNITS, "FORCE": FORCE_UNITS, "ANGLE": ANGLE_UNITS, "MASS": MASS_UNITS,
                "TIME": TIME_UNITS, "PRESSURE": PRESSURE_UNITS}

#: dimensional keys -> exponents of (length, force, angle, mass, time, pressure)
DIMENSIONAL_KEYS: dict[str, tuple[int, int, int, int, int, int]] = {
    **{k: (1, 0, 0, 0, 0, 0) for k in ("UNLOADED_RADIUS", "WIDTH", "RIM_RADIUS", "RIM_WIDTH",
                                       "BOTTOM_OFFST", "BELT_WIDTH")},
    **{k: (0, 1, 0, 0, 0, 0) for k in ("FNOMIN", "FZMIN", "FZMAX")},
    **{k: (0, 0, 1, 0, 0, 0) for k in ("ALPMIN", "ALPMAX", "CAMMIN", "CAMMAX")},
    **{k: (1, 0, 0, 0, -1, 0) for k in ("LONGVL", "VXLOW")},
    **{k: (-1, 1, 0, 0, 0, 0) for k in ("VERTICAL_STIFFNESS", "BOTTOM_STIFF")},
    "VERTICAL_DAMPING": (-1, 1, 0, 0, 1, 0),
    "TIRE_MASS": (0, 0, 0, 1, 0, 0),
    **{k: (0, 0, 0, 0, 0, 1) for k in ("INFLPRES", "NOMPRES", "PRESMIN", "PRESMAX")},
}

#: keys whose value is text even when written without quotes
TEXT_KEYS = {"FILE_TYPE", "FILE_FORMAT", "PROPERTY_FILE_FORMAT", "TYRESIDE", "FUNCTION_NAME", "LENGTH",
             "FORCE", "ANGLE", "MASS", "TIME", "PRESSURE", "CONTACT_MODEL", "TIRE_VERSION"}

_SECTION = re.compile(r"^\[\s*([A-Za-z0-9_]+)\s*\]\s*(?:[$!].*)?$")
_ASSIGN = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*)$")


def _strip_comment(value: str) -> str:
    """Cut a trailing ``$ comment`` (outside quotes)."""
    quote = None
    for i, ch in enumerate(value):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch in "$!":
            return value[:i].strip()
    return value.strip()


def _parse_value(key: str, raw: str, file: str, lineno: int):
    raw = _strip_comment(raw)
    if len(raw) >= 2 and raw[0] == raw[-1] and raw[0] in "'\"":
        return raw[1:-1].strip()
    if not raw:
        raise InputError(f"{key} has no value", file=file, line=lineno)
    try:
        value = float(raw.replace("D", "e").replace("d", "e"))
    except ValueError:
        value = None
    if value is not None:
        if not math.isfinite(value):
            raise InputError(f"{key}: {raw!r} is not a finite number (allowed: a finite number)", file=file,
                             line=lineno)
        return value
    if key in TEXT_KEYS and re.fullmatch(r"[A-Za-z0-9_.\-]+", raw):
        return raw
    raise InputError(f"{key}: non-numeric value {raw!r} (expected a number, or text in quotes)",
                     file=file, line=lineno)


def _unit_factor(units: dict, name: str, file: str, lines: dict) -> float:
    value = units.get(name)
    if value is None:
        return 1.0
    table = _UNIT_TABLES[name]
    factor = table.get(str(value).strip().lower())
    if factor is None:
        raise InputError(f"unknown {name} unit {value!r}; known: {', '.join(sorted(table))}",
                         file=file, line=lines.get(name))
    return factor


def parse_tir_text(text: str, file: str = "<string>") -> dict:
    """Parse .tir text (see the module docstring); ``file`` is used in messages."""
    values: dict[str, object] = {}
    lines: dict[str, int] = {}
    units: dict[str, object] = {}
    warnings: list[str] = []
    section = None
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped[0] in "!$#":
            continue
        match = _SECTION.match(stripped)
        if match:
            section = match.group(1).upper()
            lines.setdefault(f"[{section}]", lineno)
            continue
        match = _ASSIGN.match(stripped)
        if not match:
            if stripped.startswith("{") or re.match(r"^[-+0-9.eEdD\s]+$", stripped):
                continue  # table rows ([SHAPE], [DEFLECTION_LOAD_CURVE], ...)
            raise InputError(f"cannot read line {stripped[:40]!r} (expected [SECTION], KEY = value or "
                             "a comment)", file=file, line=lineno)
        key = match.group(1).upper()
        value = _parse_value(key, match.group(2), file, lineno)
        if section == "UNITS":
            units[key] = value
            lines[key] = lineno
            continue
        if key in values:
            warnings.append(f"{file}:{lineno}: {key} given twice; the later value is used")
        values[key] = value
        lines[key] = lineno

    factors = {name: _unit_factor(units, name, file, lines) for name in _UNIT_TABLES}
    order = ("LENGTH", "FORCE", "ANGLE", "MASS", "TIME", "PRESSURE")
    for key, exps in DIMENSIONAL_KEYS.items():
        if key in values:
            if not isinstance(values[key], float):
                raise InputError(f"{key} must be a number, got {values[key]!r}", file=file, line=lines[key])
            scale = 1.0
            for name, exp in zip(order, exps):
                if exp:
                    scale *= factors[name] ** exp
            values[key] = values[key] * scale
    values["_units"] = dict(units)
    values["_warnings"] = warnings
    values["_file"] = file
    values["_lines"] = lines
    return values


def read_tir(path) -> dict:
    """Read a .tir file into a flat dict of SI values (see the module docstring)."""
    from lapsim.config.toml import read_text

    path = Path(path)
    return parse_tir_text(read_text(path, ".tir file"), file=str(path))
