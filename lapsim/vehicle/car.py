"""Car parameters as plain frozen dataclasses, one per car-file table.

The field names are exactly the car-file keys of :data:`lapsim.config.schema.SCHEMA` (the dataclasses are
generated from it, so the file, the docs and the code cannot drift apart).  Units are SI; angles keep the
file's degrees in ``*_deg`` fields — convert with :func:`math.radians` where used.

Fields may also hold numpy arrays of equal shape (a batch of variants): the physics functions broadcast.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lapsim.config.schema import SCHEMA


def _section_class(name: str, table: dict) -> type:
    fields = [(key, Any, field(default=None)) for key, spec in table.items() if not isinstance(spec, dict)]
    cls = dataclasses.make_dataclass(name, fields, frozen=True)
    cls.__doc__ = f"Parameters of the car file's [{name.lower()}] table (see docs/car-file.md)."
    cls.__module__ = __name__
    return cls


def _class_name(table: str) -> str:
    return "".join(part.capitalize() for part in table.split("_"))


#: table name -> dataclass, for every top-level table of the schema except [tires]
SECTIONS: dict[str, type] = {t: _section_class(_class_name(t), spec) for t, spec in SCHEMA.items()
                             if isinstance(spec, dict) and t != "tires"}
TireSpec = _section_class("TireSpec", {k: v for k, v in SCHEMA["tires"].items() if not isinstance(v, dict)})
TireSpec.__doc__ = "Resolved per-axle tire parameters ([tires] with [tires.front]/[tires.rear] overrides)."
globals().update({cls.__name__: cls for cls in SECTIONS.values()})


#: ``json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)``, built once
_CANONICAL = json.JSONEncoder(sort_keys=True, separators=(",", ":"), default=str)


def canonical_json(value) -> str:
    """The JSON text :meth:`Car.sha256` hashes: sorted keys, no spaces, anything not JSON as its ``str``."""
    return _CANONICAL.encode(value)


def sha256_of(text: str) -> str:
    """Hex sha256 of ``text`` (UTF-8)."""
    return hashlib.sha256(text.encode()).hexdigest()


def sections_of(params: dict) -> dict:
    """Table name -> section dataclass of the validated ``params`` (every key of each table present).  Each is
    filled in as its generated frozen ``__init__`` would (no defaults to apply, nothing to check), at a fifth of
    the cost: a sweep builds one car per variant."""
    out = {}
    for name, cls in SECTIONS.items():
        section = out[name] = object.__new__(cls)
        section.__dict__.update(params[name])
    return out


@dataclass(frozen=True)
class Car:
    """A validated car: the tables as dataclasses (attributes ``car.mass`` ..., and in ``sections``), plus where
    it came from.

    ``params`` is the resolved nested dict (every key with its value or default), used for metadata and
    :meth:`sha256`; ``source`` the car file (None for cars built in Python).
    """

    name: str
    description: str
    sections: dict
    tires_front: Any
    tires_rear: Any
    params: dict
    source: Path | None = None

    def __post_init__(self):
        self.__dict__.update(self.sections)  # car.mass, car.aero ...: plain attribute lookups (solvers read them often)

    def sha256(self) -> str:
        """sha256 of the resolved parameters (:func:`canonical_json`), identifying the car in results (computed
        once per car object, a car being immutable; a sweep's variant builder stores it when it builds the car)."""
        memo = self.memo()
        digest = memo.get("sha256")
        if digest is None:
            digest = memo["sha256"] = sha256_of(canonical_json(self.params))
        return digest

    def tires(self):
        """(front, rear) :class:`lapsim.tires.base.Tire` objects (cached by the tire factory, and on the car:
        the file is looked up once per car object)."""
        memo = self.memo()
        pair = memo.get("tires")
        if pair is None:
            from lapsim.tires.factory import tire_from_spec

            pair = memo["tires"] = (tire_from_spec(self.tires_front), tire_from_spec(self.tires_rear))
        return pair

    def tire_notes(self) -> list:
        """The messages of reading the car's tire files (ignored unknown .tir keys, a pressure the model does not
        use, coefficients whose friction changes sign), front then rear, without repeats: every event's result
        carries them as notes (:func:`lapsim.events.run_event`), and ``lapsim check`` prints them."""
        front, rear = self.tires()
        return list(dict.fromkeys([*front.load_notes, *rear.load_notes]))

    def require_finite_grip(self, what: str) -> None:
        """Raise :class:`~lapsim.errors.InputError` when a tire has unlimited friction (``tires.model =
        "linear"``): a limit ``what`` (the skid pad's cornering limit, the acceleration's traction limit, the
        GGV ...) does not exist for it, and any number would be made up."""
        from lapsim.errors import InputError

        for axle, spec in (("front", self.params["tires"]["front"]), ("rear", self.params["tires"]["rear"])):
            if spec.get("model") == "linear":
                raise InputError(f'the "linear" tire ({axle} axle) has unlimited friction (Fy = Cα·α), so {what} '
                                 "does not exist; the linear tire is for the transient events and the handling "
                                 'diagram below the limit; allowed for limits: "magic_formula", "friction", "fiala"',
                                 file=str(self.source) if self.source else None, key="tires.model")

    def memo(self) -> dict:
        """A cache for values derived from this car object (digest, tires, load model, models, tables), owned
        by the object so they go with it (a module-level cache keyed by id() would keep them — and, through
        them, the car — alive); never pickled."""
        d = self.__dict__.get("_memo")
        if d is None:
            d = {}
            object.__setattr__(self, "_memo", d)
        return d

    def __getstate__(self):
        # the per-object cache stays behind (a pickled car re-resolves its tires where it is unpickled); the table
        # attributes go along (pickle stores each section once)
        return {k: v for k, v in self.__dict__.items() if k != "_memo"}

    def __setstate__(self, state):
        self.__dict__.update(state)
