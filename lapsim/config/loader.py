"""Load a car file: TOML -> ``--set`` overrides -> schema validation -> cross-checks -> :class:`Car`.

Everything that can be wrong with an input is caught here, before any solver runs, and reported as one
line (:class:`lapsim.errors.InputError`, exit code 2).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from pathlib import Path
from typing import Iterable

from lapsim.config import schema as S
from lapsim.config.toml import parse_value, read_toml
from lapsim.config.validate import fresh, validate_table
from lapsim.errors import InputError, did_you_mean


def load_car(ref: str | Path, overrides: Iterable[str] = ()) -> "Car":
    """Load, override (``KEY=VALUE`` strings) and validate a car file or bundled car name."""
    from lapsim.bundled import resolve

    path = resolve(ref, "cars")
    raw = read_toml(path)
    overrides = list(overrides)
    apply_overrides(raw, overrides, file=str(path))
    return car_from_dict(raw, source=path, changed=override_keys(overrides))


def override_keys(overrides: Iterable[str]) -> frozenset:
    """The dotted keys of ``--set KEY=VALUE`` strings (see :func:`lapsim.config.applicability.check_unused`)."""
    return frozenset(item.split("=", 1)[0].strip() for item in overrides if "=" in item)


def apply_overrides(raw: dict, overrides: Iterable[str], file: str | None = None) -> dict:
    """Apply ``--set`` overrides in place; each is ``dotted.key=VALUE`` with TOML value syntax."""
    for item in overrides:
        if "=" not in item:
            raise InputError(f"--set {item!r}: expected KEY=VALUE, e.g. aero.cl_a=3.2")
        key, text = item.split("=", 1)
        key = key.strip()
        set_key(raw, key, parse_value(text), file=file)
    return raw


def set_key(raw: dict, key: str, value, file: str | None = None) -> None:
    """Set a dotted ``key`` in the raw dict, creating optional tables; unknown keys are an error."""
    spec = S.lookup(key)
    if spec is None or isinstance(spec, dict):
        parts = key.split(".")
        node, known = S.SCHEMA, []
        for part in parts:
            if isinstance(node, dict) and part in node:
                node = node[part]
                known.append(part)
            else:
                break
        where = ".".join(known)
        options = node if isinstance(node, dict) else {}
        bad = parts[len(known)] if len(known) < len(parts) else parts[-1]
        what = "is a table, not a key" if isinstance(spec, dict) else \
            f"unknown key{did_you_mean(bad, options)}"
        raise InputError(f"--set: {what}" + (f" (known in [{where}]: {', '.join(sorted(options))})"
                                             if where and options else ""), file=file, key=key)
    node = raw
    parts = key.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise InputError("--set: the file has a value here, not a table", file=file, key=key)
    node[parts[-1]] = value


def car_from_dict(raw: dict, source: Path | None = None, memo: dict | None = None,
                  changed=frozenset()) -> "Car":
    """Validate a raw car dict (as parsed from TOML) and build the :class:`Car`.

    ``memo`` (kept by the caller across calls, see :func:`variant_builder`): tables that are the very objects of
    an earlier call are not validated again, nor is an unchanged [tires] table resolved again; the caller must
    not mutate them in between.  The car is the same as without it, its tables its own copies.

    A key given in ``raw`` that the car's model or layout does not use is refused
    (:mod:`lapsim.config.applicability`), unless ``changed`` -- the dotted keys set over the car file (``--set``, a
    sweep variant) -- changed the choice that makes it unused and not the key itself; it then takes its default."""
    from lapsim.vehicle.car import Car, sections_of

    file = str(source) if source else None
    raw = dict(raw)  # validation builds new tables; only this level is mutated (pop below)
    tires_raw = raw.pop("tires", {})
    if not isinstance(tires_raw, dict):
        raise InputError("expected a table [tires]", file=file, key="tires")
    params = validate_table(raw, S.SCHEMA, "", file, memo=memo)  # [tires] is filled below, per axle
    params["tires"] = fresh(_reuse(memo, ("tires", id(tires_raw)), tires_raw, lambda: _tire_tables(tires_raw, file)))

    from lapsim.config.crosscheck import cross_check

    pack = _pack_mass(params, file)
    derived = _derived(params, file)
    cross_check(params, file, source, derived)
    from lapsim.config.applicability import check_unused

    defaulted = check_unused({**raw, "tires": tires_raw}, params, file, frozenset(changed), derived)
    specs, resolved = _reuse(memo, ("tire_specs", id(tires_raw), source), tires_raw,
                             lambda: _tire_specs(params["tires"], file, source))
    params["tires"] = fresh(resolved)
    sections = sections_of(params)
    if derived:  # the values the hardpoints derive replace the typed ones (the params keep the file's, like mass)
        sections["suspension"].__dict__.update(derived)
    if pack:  # the cells' mass joins the car's (the resolved params keep the file's mass.total: a car rebuilt
        sections["mass"].__dict__["total"] = params["mass"]["total"] + pack  # from them gets the same mass)
    car = Car(name=params["name"], description=params["description"], sections=sections,
              tires_front=specs["front"], tires_rear=specs["rear"], params=params, source=source)
    if defaulted:  # tables whose params differ from their validated raw table (variant_builder's JSON cache)
        car.memo()["defaulted_tables"] = frozenset(defaulted)
    return car


def _derived(params: dict, file) -> dict:
    """{suspension key: value} derived from the [suspension.<axle>.hardpoints] tables (checked;
    :func:`lapsim.vehicle.kinematics.derived_suspension`), ``{}`` without them."""
    s = params["suspension"]
    if not (s.get("front") or s.get("rear")):
        return {}
    from lapsim.vehicle.kinematics import derived_suspension

    return derived_suspension(params, file)


def _pack_mass(params: dict, file) -> float:
    """accumulator.mass_per_kWh × capacity_kWh [kg] (0 without mass_per_kWh), added to mass.total."""
    acc = params["accumulator"]
    if acc["mass_per_kWh"] is None:
        return 0.0
    if acc["capacity_kWh"] is None:
        raise InputError("needs accumulator.capacity_kWh (the mass is per kWh of it)", file=file,
                         key="accumulator.mass_per_kWh")
    return float(acc["mass_per_kWh"]) * float(acc["capacity_kWh"])


def variant_builder(base: dict, source: Path | None = None, changed=frozenset()):
    """A function ``assignments -> Car``: the raw car dict ``base`` with the ``{dotted key: value}`` assignments
    applied (:func:`set_key`, values copied), then :func:`car_from_dict`.  The tables no assignment touches are
    validated (and the tires resolved) once per builder, and their part of the car's :meth:`~Car.sha256` text
    written once: it keeps its own copy of ``base`` and a memo.  ``changed``: the keys of ``base`` set over the car
    file (the sweep's ``--set``), which with each variant's assigned keys are :func:`car_from_dict`'s ``changed``."""
    from lapsim.vehicle.car import sha256_of

    base = copy.deepcopy(base)
    memo: dict = {}
    changed = frozenset(changed)

    def build(assignments: dict) -> "Car":
        raw = dict(base)  # copy only the tables on each key's path: the others stay base's, validated once
        for key in assignments:
            node = raw
            for part in key.split(".")[:-1]:
                child = node.get(part)
                if not isinstance(child, dict):
                    break
                node[part] = child = dict(child)
                node = child
        for key, value in assignments.items():
            set_key(raw, key, copy.deepcopy(value))
        # a key of the car file that a variant's choice makes unused (lsd_bias_ratio in the open-differential
        # variants of a sweep over powertrain.differential) is tolerated; an assigned key must apply
        car = car_from_dict(raw, source, memo, changed=changed.union(assignments))
        car.memo()["sha256"] = sha256_of(_canonical_json(car.params, raw, memo,
                                                          car.memo().get("defaulted_tables", ())))
        return car

    return build


def _canonical_json(params: dict, raw: dict, memo: dict, uncached=()) -> str:
    """:func:`~lapsim.vehicle.car.canonical_json` of ``params``, the car built from ``raw`` with ``memo``: each
    table's part is reused when its raw table (None: absent) is the very object of an earlier car (not for the
    ``uncached`` tables, whose params are not a function of their raw table alone)."""
    from lapsim.vehicle.car import canonical_json

    def item(key):
        return f"{canonical_json(key)}:{canonical_json(params[key])}"

    parts = []
    for key in sorted(params):
        if isinstance(params[key], dict) and key not in uncached:
            table = raw.get(key)
            parts.append(_reuse(memo, ("json", key, id(table)), table, lambda: item(key)))
        else:
            parts.append(item(key))
    return "{" + ",".join(parts) + "}"


def _reuse(memo: dict | None, key: tuple, keep, compute):
    """``compute()``, or with a ``memo`` its earlier result under ``key`` (shared: copy what may be mutated).  The
    entry holds ``keep``, the object whose id is in the key, so that the id cannot be reused while it is there;
    only successes are kept (a bad table raises again, with the same message)."""
    if memo is None:
        return compute()
    hit = memo.get(key)
    if hit is None:
        hit = memo[key] = (keep, compute())
    return hit[1]


#: the keys of [tires] and of its per-axle tables
_TIRE_SCHEMA = {k: v for k, v in S.SCHEMA["tires"].items() if not isinstance(v, dict)}


def _tire_tables(tires_raw: dict, file) -> dict:
    """The validated [tires] table of each axle: [tires] with the [tires.front]/[tires.rear] overrides."""
    base = {k: v for k, v in tires_raw.items() if k not in ("front", "rear")}
    base_params = validate_table(base, _TIRE_SCHEMA, "tires", file)
    tire_params = {}
    for axle in ("front", "rear"):
        override = validate_table(tires_raw.get(axle, {}), _TIRE_SCHEMA, f"tires.{axle}", file, fill=False)
        tire_params[axle] = {**base_params, **override}
    return tire_params


def _tire_specs(tire_params: dict, file, source) -> tuple[dict, dict]:
    """(axle -> TireSpec, the resolved [tires] tables as stored in the car's params) of the validated tables."""
    specs, resolved = {}, {}
    for axle in ("front", "rear"):
        spec = specs[axle] = _tire_spec(dict(tire_params[axle]), axle, file, source)
        resolved[axle] = {f.name: getattr(spec, f.name) for f in dataclasses.fields(spec)}
        if spec.tir is not None:
            resolved[axle]["tir"] = str(spec.tir)
    return specs, resolved


def _tire_spec(tp: dict, axle: str, file, source):
    """Resolve the tire file, build the tire once (so a bad .tir fails here) and default the radius."""
    from lapsim.vehicle.car import TireSpec

    model = tp["model"]
    key = f"tires.{axle}"
    if model == "magic_formula":
        if not tp.get("tir"):
            raise InputError('model = "magic_formula" needs a .tir file (tir = "...")', file=file,
                             key=f"{key}.tir")
        tp["tir"] = _resolve_tir(tp["tir"], source, file, f"{key}.tir")
    else:
        tp["tir"] = None
        needed = {"friction": ("mu_x", "mu_y"),
                  "fiala": ("cornering_stiffness", "longitudinal_stiffness", "mu_static"),
                  "linear": ("cornering_stiffness", "longitudinal_stiffness")}.get(model, ())
        for k in needed:
            if tp.get(k) is None:
                raise InputError(f'required for model = "{model}"', file=file, key=f"{key}.{k}")
        if tp.get("radius") is None:
            raise InputError(f'required for model = "{model}" (only .tir files carry a radius)', file=file,
                             key=f"{key}.radius")
    from lapsim.tires.factory import tire_from_spec

    spec = TireSpec(**tp)
    tire = tire_from_spec(spec)  # built once here, so a bad .tir fails before any solver runs (then cached)
    if spec.radius is None:
        radius = getattr(tire, "unloaded_radius", None)
        if not radius:
            raise InputError("the .tir file has no UNLOADED_RADIUS; set tires.radius", file=file,
                             key=f"{key}.radius")
        tp["radius"] = float(radius)
    if spec.vertical_stiffness is None and model == "magic_formula":
        k_t = getattr(tire, "vertical_stiffness", None)
        tp["vertical_stiffness"] = float(k_t) if k_t else None
    if spec.vertical_damping is None and model == "magic_formula":
        c_t = getattr(tire, "vertical_damping", None)
        tp["vertical_damping"] = float(c_t) if c_t else None
    return TireSpec(**tp)


def _find_tir(value: str, base: Path) -> Path | None:
    """The .tir file ``value``: a path (absolute or relative to ``base``), else -- for a bare name only (no
    directory, no suffix) -- the bundled tire of that name; None when there is none (a miss is not cached)."""
    try:
        return _find_tir_hit(value, base)
    except LookupError:
        return None


@functools.lru_cache(maxsize=256)
def _find_tir_hit(value: str, base: Path) -> Path:
    from lapsim.bundled import bundled_file, is_bare_name

    p = Path(value).expanduser()
    first = p if p.is_absolute() else base / p
    if first.is_file():
        return first.resolve()
    found = bundled_file(value, "tires") if is_bare_name(value) else None
    if found is None:
        raise LookupError(value)  # not cached: the file may appear later
    return found


def _resolve_tir(value: str, source: Path | None, file, key) -> Path:
    from lapsim.bundled import bundled_file, is_bare_name

    found = _find_tir(value, source.parent if source else Path.cwd())
    if found is None:
        stem = Path(value).stem
        if is_bare_name(value):
            where = "relative to the car file, and no bundled tire of that name"
        elif bundled_file(stem, "tires") is not None:
            where = (f"relative to the car file; a path never falls back to a bundled tire: for the bundled one "
                     f"write tir = \"{stem}\"")
        else:
            where = "relative to the car file"
        raise InputError(f"tire file not found: {value} ({where})", file=file, key=key)
    return found
