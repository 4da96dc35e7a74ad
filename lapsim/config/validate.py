"""Validate a raw car-file dict against :mod:`lapsim.config.schema` and fill defaults.

Every problem raises :class:`lapsim.errors.InputError` naming the file and the dotted key path, what is
wrong and what is allowed.  Unknown keys (typos) get a "did you mean" hint.
"""

from __future__ import annotations

import math
from typing import Any

from lapsim.config.schema import REQUIRED, Key, OptionalTable
from lapsim.errors import InputError, did_you_mean

_TYPE_NAMES = {"float": "a number", "int": "an integer", "bool": "true or false", "str": "text",
               "path": "a file path (text)", "float_list": "an array of numbers",
               "float_table": "an array of arrays of numbers", "choice": "text",
               "point": "[x, y, z]"}


def check_value(key: Key, value: Any, path: str, file: str | None) -> Any:
    """Type- and range-check one value; returns it normalised (ints to float for float keys, ...)."""

    def fail(msg: str):
        raise InputError(msg, file=file, key=path)

    kind = key.kind
    if kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            fail(f"expected {_TYPE_NAMES[kind]}, got {_describe(value)}; allowed: {key.range_text()}")
        value = float(value)
        if not math.isfinite(value):
            fail(f"must be finite, got {value}")
        _check_range(key, value, fail)
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                fail(f"expected {_TYPE_NAMES[kind]}, got {_describe(value)}")
        _check_range(key, value, fail)
    elif kind == "bool":
        if not isinstance(value, bool):
            fail(f"expected true or false, got {_describe(value)}")
    elif kind in ("str", "path"):
        if not isinstance(value, str):
            fail(f"expected {_TYPE_NAMES[kind]}, got {_describe(value)}")
    elif kind == "choice":
        if value not in key.choices:
            hint = did_you_mean(str(value), key.choices) if isinstance(value, str) else ""
            fail(f"{_describe(value)} is not allowed{hint}; allowed: {key.range_text()}")
    elif kind == "float_list":
        if not isinstance(value, list) or not value:
            fail(f"expected a non-empty array of numbers, got {_describe(value)}")
        out = []
        for i, item in enumerate(value):
            if isinstance(item, bool) or not isinstance(item, (int, float)) or not math.isfinite(item):
                raise InputError(f"expected a finite number, got {_describe(item)}", file=file,
                                 key=f"{path}[{i}]")
            out.append(float(item))
        value = out
    elif kind == "float_table":
        if not isinstance(value, list) or not value or not all(isinstance(row, list) and row for row in value):
            fail(f"expected a non-empty array of non-empty arrays of numbers, got {_describe(value)}")
        if len({len(row) for row in value}) != 1:
            fail(f"rows of different lengths ({', '.join(str(len(row)) for row in value)}); every row must have "
                 "as many numbers")
        out = []
        for i, row in enumerate(value):
            out.append([])
            for j, item in enumerate(row):
                if isinstance(item, bool) or not isinstance(item, (int, float)) or not math.isfinite(item):
                    raise InputError(f"expected a finite number, got {_describe(item)}", file=file,
                                     key=f"{path}[{i}][{j}]")
                out[-1].append(float(item))
        value = out
    elif kind == "point":
        if (not isinstance(value, list) or len(value) != 3
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value)):
            fail(f"expected a point [x, y, z] (three finite numbers, {key.unit}), got {_describe(value)}")
        value = [float(v) for v in value]
    else:  # pragma: no cover - schema error
        raise AssertionError(kind)
    return value


def _check_range(key: Key, value: float, fail) -> None:
    bad = ((key.lo is not None and (value < key.lo or (key.lo_open and value == key.lo)))
           or (key.hi is not None and (value > key.hi or (key.hi_open and value == key.hi))))
    if bad:
        unit = f" {key.unit}" if key.unit and key.unit != "-" else ""
        fail(f"{value:g}{unit} is out of range; allowed: {key.range_text()}{unit}")


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return repr(value)


def validate_table(raw: dict, schema: dict, path: str, file: str | None, fill: bool = True,
                   memo: dict | None = None) -> dict:
    """Validate ``raw`` against ``schema`` recursively; returns a new dict.

    With ``fill`` (default) absent keys take their defaults (required ones raise) and absent sub-tables are
    filled too; without it only the keys present are returned.  ``memo``, a dict the caller keeps across calls,
    reuses a sub-table's result when the very same object was validated before (so the caller must not mutate
    the tables it passes in between; the tables returned are copies all the same).
    """
    if not isinstance(raw, dict):
        raise InputError(f"expected a table, got {_describe(raw)}", file=file, key=path or None)
    out: dict[str, Any] = {}
    for name, value in raw.items():
        sub = f"{path}.{name}" if path else name
        if name not in schema:
            raise InputError(f"unknown key{did_you_mean(name, schema)}; allowed here: "
                             f"{', '.join(sorted(schema))}", file=file, key=sub)
        spec = schema[name]
        if isinstance(spec, dict):
            if not isinstance(value, dict):
                raise InputError(f"expected a table [{sub}], got {_describe(value)}", file=file, key=sub)
            out[name] = _sub_table(value, spec, sub, file, fill, memo)
        else:
            out[name] = check_value(spec, value, sub, file)
    for name, spec in schema.items():
        if name in out or not fill or isinstance(spec, OptionalTable):
            continue
        sub = f"{path}.{name}" if path else name
        if isinstance(spec, dict):
            out[name] = _sub_table(None, spec, sub, file, True, memo)
        elif spec.default is REQUIRED:
            raise InputError(f"required key is missing ({spec.doc.split('.')[0].lower()}; unit "
                             f"{spec.unit or '-'})", file=file, key=sub)
        else:
            out[name] = list(spec.default) if isinstance(spec.default, list) else spec.default
    return out


def _sub_table(raw: dict | None, schema: dict, path: str, file: str | None, fill: bool, memo: dict | None) -> dict:
    """:func:`validate_table` of a sub-table (None: absent, all defaults), from ``memo`` when it has this very
    object's result (the memo holds the object, so its id cannot be reused while it is there)."""
    if memo is None:
        return validate_table({} if raw is None else raw, schema, path, file, fill)
    key = (id(raw), id(schema), fill)
    hit = memo.get(key)
    if hit is None:  # only successful validations are kept: a bad table raises again, with the same message
        hit = memo[key] = (raw, schema, validate_table({} if raw is None else raw, schema, path, file, fill, memo))
    return fresh(hit[2])


def fresh(table: dict) -> dict:
    """A copy of a validated table sharing nothing mutable with it (its sub-tables and arrays, plain dicts and
    lists, are copied too)."""
    out = dict(table)
    for k, v in table.items():
        if type(v) is dict:
            out[k] = fresh(v)
        elif type(v) is list:
            out[k] = v.copy()
    return out
