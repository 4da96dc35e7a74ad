"""Car-file loading: defaults, overrides, and one-line errors for bad input."""

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import car_dict, make_car
from lapsim.config.loader import apply_overrides, car_from_dict, load_car
from lapsim.config.schema import SCHEMA, tables
from lapsim.errors import InputError

ROOT = Path(__file__).resolve().parents[2]


def _error(**changes) -> str:
    with pytest.raises(InputError) as info:
        make_car(**changes)
    text = str(info.value)
    assert "\n" not in text
    return text


def test_defaults_are_filled():
    car = make_car()
    assert car.mass.left_fraction == 0.5
    assert car.aero.air_density == 1.225
    assert car.powertrain.efficiency == 1.0
    assert car.tires_front.rolling_resistance == 0.015
    assert car.params["mass"]["left_fraction"] == 0.5


def test_unknown_key_did_you_mean():
    msg = _error(aero={"cl_aa": 3.0})
    assert "aero.cl_aa" in msg and 'did you mean "cl_a"' in msg


def test_unknown_table():
    msg = _error(aerodynamics={"cl_a": 3.0})
    assert "aerodynamics" in msg and 'did you mean "aero"' in msg


def test_wrong_type_names_key_and_allowed():
    msg = _error(aero={"cl_a": "3,2"})
    assert msg.startswith("aero.cl_a: expected a number")


@pytest.mark.parametrize("changes, key", [
    ({"mass": {"total": -5.0}}, "mass.total"),
    ({"mass": {"cg_height": 300.0}}, "mass.cg_height"),   # mm/m mix-up
    ({"mass": {"front_fraction": 1.0}}, "mass.front_fraction"),
    ({"mass": {"front_fraction": 0.0}}, "mass.front_fraction"),
    ({"powertrain": {"rpm": [0.0, 5000.0, 4000.0], "torque": [1.0, 1.0, 1.0]}}, "powertrain.rpm[2]"),
    ({"powertrain": {"rpm": [0.0, 5000.0], "torque": [1.0]}}, "powertrain.torque"),
    ({"powertrain": {"torque": [10.0, -1.0]}}, "powertrain.torque[1]"),
    ({"tires": {"model": "magic_formula", "tir": "does-not-exist.tir"}}, "tires.front.tir"),
    ({"tires": {"model": "frictoin"}}, "tires.model"),
    ({"tires": {"model": "friction", "radius": 0.2}}, "tires.front.mu_x"),
    ({"suspension": {"spring_rate_front": 30000.0}}, "suspension.roll_stiffness_front"),
    ({"mass": {"unsprung_front": 150.0}}, "mass.unsprung_front"),
])
def test_bad_values_rejected_with_key_path(changes, key):
    base = car_dict()
    for table, values in changes.items():
        base[table] = values if table == "tires" and "model" in values and values.get("model") != "friction" \
            else {**base[table], **values}
    if changes.get("tires", {}).get("model") == "friction":
        base["tires"] = changes["tires"]
    with pytest.raises(InputError) as info:
        car_from_dict(base)
    assert key in str(info.value)


def test_keys_of_other_layouts_are_refused_but_a_sweep_tolerates_the_base_cars():
    """lsd / split keys the layout does not use are refused (issue 17); a sweep over powertrain.differential /
    drive does not trip over the base car's keys (variant_builder), but an assigned key must apply."""
    from lapsim.config.loader import variant_builder

    with pytest.raises(InputError, match=r'powertrain\.lsd_bias_ratio: not used with differential = "open"'):
        make_car(powertrain={"differential": "open", "lsd_bias_ratio": 2.0})
    with pytest.raises(InputError, match=r'powertrain\.torque_split_front: not used with drive = "rear"'):
        make_car(powertrain={"torque_split_front": 0.3})
    base = car_dict(powertrain={"layout": "central", "differential": "limited_slip", "lsd_bias_ratio": 2.0,
                                "drive": "all", "torque_split_front": 0.3})
    build = variant_builder(base)
    car = build({"powertrain.differential": "open", "powertrain.drive": "rear"})
    assert car.powertrain.differential == "open" and car.powertrain.drive == "rear"
    with pytest.raises(InputError, match=r"powertrain\.lsd_preload: not used"):
        build({"powertrain.differential": "open", "powertrain.lsd_preload": 5.0})


def test_missing_required_key():
    d = car_dict()
    del d["mass"]["total"]
    with pytest.raises(InputError, match=r"mass\.total: required key is missing"):
        car_from_dict(d)


def test_file_name_in_error(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('name = "x"\n[mass]\ntotal = "heavy"\n')
    with pytest.raises(InputError) as info:
        load_car(f)
    assert str(info.value).startswith(f"{f}: mass.total: expected a number")


def test_toml_syntax_error_has_line(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('name = "x"\n[mass\ntotal = 3\n')
    with pytest.raises(InputError) as info:
        load_car(f)
    assert f"{f}:2" in str(info.value)


def test_axle_tire_overrides():
    car = make_car(tires={"model": "friction", "mu_x": 1.5, "mu_y": 1.5, "radius": 0.228,
                          "rear": {"mu_y": 1.6}})
    assert car.tires_front.mu_y == 1.5 and car.tires_rear.mu_y == 1.6
    assert car.tires_rear.mu_x == 1.5


def test_axle_override_typo():
    with pytest.raises(InputError, match=r'tires\.rear\.mu_yy: unknown key \(did you mean "mu_y"\?\)'):
        make_car(tires={"model": "friction", "mu_x": 1.5, "mu_y": 1.5, "radius": 0.228, "rear": {"mu_yy": 1}})


def test_set_overrides_any_key_including_absent_tables():
    d = car_dict()
    apply_overrides(d, ["aero.cl_a=4.5", "tires.front.mu_y=1.4", "powertrain.gear_ratios=[2.5, 2.0]",
                        "powertrain.differential=locked"])
    car = car_from_dict(d)
    assert car.aero.cl_a == 4.5 and car.tires_front.mu_y == 1.4 and car.tires_rear.mu_y == 1.5
    assert car.powertrain.gear_ratios == [2.5, 2.0] and car.powertrain.differential == "locked"


def test_set_unknown_key_and_bad_value():
    with pytest.raises(InputError, match='did you mean "cl_a"'):
        apply_overrides(car_dict(), ["aero.cla=3"])
    with pytest.raises(InputError, match="expected KEY=VALUE"):
        apply_overrides(car_dict(), ["aero.cl_a"])
    d = apply_overrides(car_dict(), ["aero.cl_a=true"])
    with pytest.raises(InputError, match="aero.cl_a: expected a number"):
        car_from_dict(d)


@given(st.floats(allow_nan=False, allow_infinity=False, width=64))
@settings(max_examples=80, deadline=None)
def test_property_front_fraction_accepted_iff_in_open_unit_interval(x):
    d = car_dict(mass={"front_fraction": x})
    if 0.0 < x < 1.0:
        assert car_from_dict(d).mass.front_fraction == x
    else:
        with pytest.raises(InputError, match="mass.front_fraction"):
            car_from_dict(d)


@given(st.dictionaries(st.sampled_from(sorted(SCHEMA["aero"])),
                       st.one_of(st.floats(allow_nan=True), st.text(max_size=3), st.booleans(), st.integers()),
                       max_size=4))
@settings(max_examples=100, deadline=None)
def test_property_loader_never_raises_anything_but_input_error(aero):
    try:
        car = car_from_dict(car_dict(aero=aero))
    except InputError as err:
        assert "\n" not in str(err)
    else:
        assert all(math.isfinite(getattr(car.aero, k)) for k in ("cl_a", "cd_a", "balance_front"))


def test_sha256_identifies_parameters():
    assert make_car().sha256() == make_car().sha256()
    assert make_car().sha256() != make_car(aero={"cl_a": 3.1}).sha256()


def test_every_schema_key_documented():
    doc = (ROOT / "docs" / "car-file.md").read_text()
    from lapsim.config import docgen

    assert docgen.render(doc) == doc, "docs/car-file.md is stale: run python -m lapsim.config.docgen"
    for table, keys in tables().items():
        for name in keys:
            assert f"`{name}`" in doc, f"{table}.{name} not documented"


@pytest.mark.parametrize("path", sorted((ROOT / "cars").glob("*.toml")), ids=lambda p: p.stem)
def test_bundled_cars_load(path):
    car = load_car(path)
    assert car.name == path.stem
    assert load_car(path.stem).params == car.params  # bare name resolves to the bundled file


def test_tables_are_attributes_and_survive_pickling():
    import pickle

    car = make_car()
    assert car.mass is car.sections["mass"] and car.aero is car.sections["aero"]
    again = pickle.loads(pickle.dumps(car))
    assert again == car and again.mass == car.mass and again.mass is again.sections["mass"]
    with pytest.raises(AttributeError):
        car.no_such_table
