"""The sweep's variant builder: the same cars and errors as car_from_dict, with validation reused per builder."""

import copy
import hashlib
import json

import pytest

from conftest import car_dict
from lapsim.bundled import resolve
from lapsim.config.loader import car_from_dict, set_key, variant_builder
from lapsim.config.schema import SCHEMA
from lapsim.config.toml import read_toml
from lapsim.config.validate import validate_table
from lapsim.errors import InputError

VARIANTS = [
    {"mass.front_fraction": 0.45, "aero.cl_a": 3.0},
    {"mass.front_fraction": 0.52},
    {"tires.front.radius": 0.21, "powertrain.gear_ratios": [2.0, 1.5], "powertrain.final_drive": 3.5},
    {"compliance.toe_fy_front_deg_per_kN": 0.1, "name": "renamed"},
    {},
]


def _fst05e():
    path = resolve("fst05e", "cars")
    return read_toml(path), path


def _reference(base, assignments, source):
    raw = copy.deepcopy(base)
    for key, value in assignments.items():
        set_key(raw, key, copy.deepcopy(value))
    return car_from_dict(raw, source)


def _digest(params):
    return hashlib.sha256(json.dumps(params, sort_keys=True, separators=(",", ":"), default=str)
                          .encode()).hexdigest()


def _error(call):
    try:
        call()
    except InputError as err:
        return str(err)
    return None


@pytest.mark.parametrize("which", ["fst05e", "conftest"])
def test_cars_equal_car_from_dict(which):
    base, source = _fst05e() if which == "fst05e" else (car_dict(), None)
    original = copy.deepcopy(base)
    build = variant_builder(base, source)
    for assignments in VARIANTS * 2:  # the second round reuses every table
        car, ref = build(assignments), _reference(base, assignments, source)
        assert car.params == ref.params and list(car.params) == list(ref.params)
        assert car.sections == ref.sections
        assert (car.tires_front, car.tires_rear) == (ref.tires_front, ref.tires_rear)
        assert car.sha256() == ref.sha256() == _digest(car.params)
        if which == "fst05e":  # Magic Formula tires: the factory's cached objects
            assert car.tires()[0] is ref.tires()[0] and car.tires()[1] is ref.tires()[1]
    assert base == original


def test_errors_equal_car_from_dict_and_do_not_stick():
    base = car_dict()
    build = variant_builder(base)
    bad = [{"mass.front_fraction": 1.5}, {"aero.cl_a": "x"}, {"mass.totl": 200.0}, {"mass": 3.0},
           {"mass.front_fraction": 1.5, "aero.cl_a": "x"}, {"tires.model": "frictoin"},
           {"mass.unsprung_front": 500.0}]
    for assignments in bad + bad:
        expected = _error(lambda: _reference(base, assignments, None))
        assert expected is not None and _error(lambda: build(assignments)) == expected
    good = build({"mass.front_fraction": 0.5})
    assert good.params == _reference(base, {"mass.front_fraction": 0.5}, None).params


def test_a_variant_can_fix_a_bad_base():
    base = car_dict(mass={"front_fraction": 1.5})
    build = variant_builder(base)
    expected = _error(lambda: car_from_dict(base))
    assert expected is not None and _error(lambda: build({})) == expected
    assert build({"mass.front_fraction": 0.5}).mass.front_fraction == 0.5
    assert _error(lambda: build({"aero.cl_a": 3.0})) == expected


def test_mutating_a_car_does_not_poison_the_next():
    base, source = _fst05e()
    build = variant_builder(base, source)
    first = build({"aero.cl_a": 3.0})
    first.params["geometry"]["wheelbase"] = 9.0
    first.params["tires"]["front"]["radius"] = 9.0
    first.params["powertrain"]["rpm"].append(1e6)
    first.powertrain.torque.append(1e6)
    second = build({"aero.cl_a": 3.0})
    ref = _reference(base, {"aero.cl_a": 3.0}, source)
    assert second.params == ref.params and second.powertrain == ref.powertrain
    assert second.sha256() == ref.sha256()


def test_validate_table_memo():
    raw = {k: v for k, v in car_dict().items() if k != "tires"}
    memo = {}
    plain = validate_table(raw, SCHEMA, "", None)
    first = validate_table(raw, SCHEMA, "", None, memo=memo)
    first["powertrain"]["rpm"].append(1.0)
    first["mass"]["total"] = 1.0
    assert validate_table(raw, SCHEMA, "", None, memo=memo) == plain
    assert memo  # the tables were kept
