"""Issue 17, input side: every input either does what it says or is refused with one line, exit code 2.

* a path never resolves to a bundled file (only a bare name: no directory, no suffix);
* keys the chosen model / layout does not use are refused (defaults are fine);
* non-UTF-8 input files are refused, a UTF-8 byte-order mark is accepted;
* physically impossible inputs (steer, tire load, rising gear ratios, wheel lift in the setup report, roll centres
  above the CG) are refused;
* no bundled file cites a path that exists only on a development machine.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import car_dict, make_car
from lapsim.config.applicability import TIRE_COMMON_KEYS, TIRE_MODEL_KEYS
from lapsim.config.loader import car_from_dict, load_car
from lapsim.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
FST05E = (ROOT / "cars" / "fst05e.toml").read_text()


def _main(argv, capsys):
    from lapsim.cli.main import main

    try:
        main(argv)
        code = 0
    except SystemExit as err:
        code = err.code or 0
    return code, capsys.readouterr()


def _refused(argv, capsys, *needles):
    """The command exits 2 with exactly one stderr line containing every needle, and no traceback."""
    code, out = _main(argv, capsys)
    assert code == 2, (code, out.err)
    assert out.err.count("\n") == 1 and "Traceback" not in out.err, out.err
    for needle in needles:
        assert needle in out.err, (needle, out.err)
    return out.err


def _own_car(tmp_path, name="mycar.toml", text=FST05E, tir='"fsae_10in_generic"'):
    path = tmp_path / name
    path.write_text(re.sub(r'(?m)^tir = .*$', f"tir = {tir}", text), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- 1. a path never means a bundled file


@pytest.mark.parametrize("argv", [
    ["run", "skidpad", "cars/fst05e.toml", "--no-write"],
    ["check", "cars/fst05e.toml"],
    ["check", "fst05e.toml"],
    ["run", "skidpad", "fst05e", "--track", "mytracks/skidpad.toml", "--no-write"],
    ["run", "lap", "fst05e", "--track", "endurance.toml", "--no-write"],
    ["tire", "mytires/fsae_10in_generic.tir"],
    ["tire", "fsae_10in_generic.tir"],
], ids=lambda a: " ".join(a[:3]))
def test_a_missing_path_is_no_such_file_never_the_bundled_file(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # no cars/, tracks/, tires/ here
    missing = next(a for a in argv[1:] if "/" in a or a.endswith((".toml", ".tir")))
    err = _refused(argv, capsys, "no such file", missing)
    assert "give the bare name" in err  # each of these has a bundled namesake: say how to get it


def test_a_bare_name_resolves_to_the_bundled_file_from_anywhere(tmp_path, monkeypatch, capsys):
    from lapsim.bundled import bundled_file, is_bare_name, resolve

    monkeypatch.chdir(tmp_path)
    assert resolve("fst05e", "cars") == bundled_file("fst05e", "cars")
    assert resolve("skidpad", "tracks").name == "skidpad.toml"
    assert [is_bare_name(r) for r in ("fst05e", "fst05e.toml", "cars/fst05e", "./fst05e", "~/x", "a\\b")] == \
        [True, False, False, False, False, False]
    code, out = _main(["check", "fst05e"], capsys)
    assert code == 0 and out.out.startswith("ok: ")
    # an existing file of the same name is the file itself, not the bundled one
    own = _own_car(tmp_path, "fst05e.toml", FST05E.replace("total = 268.0", "total = 300.0"))
    assert load_car("fst05e.toml").mass.total == 300.0 and load_car(own).mass.total == 300.0
    assert load_car("fst05e").mass.total == 268.0


def test_tir_key_path_never_falls_back_to_the_bundled_tire(tmp_path):
    assert load_car(_own_car(tmp_path)).tires_front.tir.name == "fsae_10in_generic.tir"  # bare name: bundled
    for value in ('"fsae_10in_generic.tir"', '"tires/fsae_10in_generic.tir"'):
        with pytest.raises(InputError, match=r"tires\.front\.tir: tire file not found.*a path never falls back.*"
                                             r'tir = "fsae_10in_generic"'):
            load_car(_own_car(tmp_path, tir=value))
    (tmp_path / "fsae_10in_generic.tir").write_bytes((ROOT / "tires" / "fsae_10in_generic.tir").read_bytes())
    car = load_car(_own_car(tmp_path, tir='"fsae_10in_generic.tir"'))  # now it exists next to the car: used
    assert car.tires_front.tir == (tmp_path / "fsae_10in_generic.tir").resolve()


# --------------------------------------------------------------------------- 2. keys the model does not use


@pytest.mark.parametrize("car, override, key, needle", [
    ("fst05e", "tires.mu_y=0.5", "tires.mu_y", 'not used by tire model "magic_formula"'),
    ("fst05e", "tires.front.cornering_stiffness=3e4", "tires.front.cornering_stiffness", '"fiala" or "linear"'),
    ("fst05e", "powertrain.lsd_bias_ratio=2", "powertrain.lsd_bias_ratio", 'layout = "per_wheel"'),
    ("fst05e", 'powertrain.differential="locked"', "powertrain.differential", 'layout = "per_wheel"'),
    ("fst05e", "powertrain.shift_time=0.1", "powertrain.shift_time", "single gear"),
    ("fsae-combustion", "powertrain.lsd_preload=5", "powertrain.lsd_preload", None),  # used: accepted
    ("losi-5t", "powertrain.torque_split_front=0.3", "powertrain.torque_split_front", None),  # drive = "all"
    ("fsae-combustion", "powertrain.torque_split_front=0.3", "powertrain.torque_split_front", 'drive = "rear"'),
    ("fsae-combustion", "powertrain.regen=true", "powertrain.regen", 'kind = "combustion"'),
    ("fsae-combustion", "accumulator.capacity_kWh=6", "accumulator.capacity_kWh", 'kind = "electric"'),
])
def test_keys_the_car_does_not_use_are_refused(car, override, key, needle, capsys):
    if needle is None:
        code, out = _main(["check", car, "--set", override], capsys)
        assert code == 0 and f"{key} = {override.split('=')[1]}" in out.out
        return
    err = _refused(["check", car, "--set", override], capsys, f"{key}: not used", needle)
    assert re.search(r"; used (by|with|only|when)", err)  # ... and which choice would use it


def test_unused_keys_in_the_file_are_refused(tmp_path, capsys):
    text = (ROOT / "cars" / "fsae-combustion.toml").read_text().replace('differential = "limited_slip"',
                                                                         'differential = "open"')
    path = _own_car(tmp_path, text=text)
    _refused(["check", str(path)], capsys, str(path), 'powertrain.lsd_bias_ratio: not used with differential = "open"')


@pytest.mark.parametrize("car, override, key", [
    ("fsae-combustion", 'powertrain.differential="open"', "powertrain.lsd_bias_ratio"),
    ("losi-5t", 'powertrain.drive="rear"', "powertrain.torque_split_front"),
    ("fst05e", 'tires.model="friction"', "tires.front.tir"),
])
def test_a_key_of_the_file_made_unused_by_an_override_takes_its_default(car, override, key, capsys):
    """--set of the choice (differential, drive, tire model) is what the user asked for: the file's keys it makes
    unused are not errors, and the resolved parameters show them at their defaults (not used)."""
    extra = ["--set", "tires.mu_x=1.5", "--set", "tires.mu_y=1.5", "--set", "tires.radius=0.23"] \
        if "tires" in override else []
    code, out = _main(["check", car, "--set", override, *extra], capsys)
    assert code == 0, out.err
    assert f"  {key} = null" in out.out


def test_tolerated_keys_and_the_sweep_digest():
    """A sweep variant whose choice makes a file key unused has the same parameters and digest as the car built
    directly with that choice (the variant builder's JSON cache does not keep the file's value)."""
    from lapsim.config.loader import variant_builder
    from lapsim.config.toml import read_toml

    raw = read_toml(ROOT / "cars" / "fsae-combustion.toml")
    build = variant_builder(raw, ROOT / "cars" / "fsae-combustion.toml")
    build({})
    lsd = build({"powertrain.differential": "open"})
    direct = load_car("fsae-combustion", ['powertrain.differential="open"'])
    assert lsd.params == direct.params and lsd.sha256() == direct.sha256()
    assert lsd.params["powertrain"]["lsd_bias_ratio"] is None
    raw["accumulator"] = {"initial_soc": 0.5}
    raw["powertrain"]["kind"] = "electric"
    build = variant_builder(raw, ROOT / "cars" / "fsae-combustion.toml")
    assert build({}).params["accumulator"]["initial_soc"] == 0.5
    comb = build({"powertrain.kind": "combustion"})
    assert comb.params["accumulator"]["initial_soc"] == 1.0
    assert comb.sha256() == car_from_dict({**raw, "powertrain": {**raw["powertrain"], "kind": "combustion"},
                                           "accumulator": {}}, ROOT / "cars" / "fsae-combustion.toml").sha256()


def test_check_does_not_list_an_unused_tire_key_as_resolved(capsys):
    code, out = _main(["check", "fst05e", "--set", "tires.mu_y=0.5"], capsys)
    assert code == 2 and "mu_y = 0.5" not in out.out


def test_roll_stiffness_makes_motion_ratios_unused():
    with pytest.raises(InputError, match=r"suspension\.motion_ratio_front: not used with roll_stiffness_front"):
        make_car(suspension={"motion_ratio_front": 1.0})


def test_defaults_and_used_keys_are_fine():
    """The bundled cars load (losi-5t: torque_split_front with drive = "all"); a key given to a model that uses it,
    or given on the [tires] table and used by one axle's model, is fine."""
    for name in ("fst05e", "fsae-combustion", "losi-5t"):
        load_car(name)
    car = make_car(tires={"load_sensitivity": -1e-4, "rear": {"model": "fiala", "cornering_stiffness": 3e4,
                                                              "longitudinal_stiffness": 4e4, "mu_static": 1.5}})
    assert car.tires_rear.model == "fiala" and car.tires_front.load_sensitivity == -1e-4
    with pytest.raises(InputError, match=r'tires\.rear\.load_sensitivity: not used by the rear tire model "fiala"'):
        make_car(tires={"rear": {"model": "fiala", "cornering_stiffness": 3e4, "longitudinal_stiffness": 4e4,
                                 "mu_static": 1.5, "load_sensitivity": -1e-4}})


_TIRE_VALUES = {"tir": "x.tir", "cornering_stiffness": 3e4, "longitudinal_stiffness": 4e4, "mu_static": 1.4,
                "mu_sliding": 1.2, "lambda_mu_x": 0.9, "lambda_mu_y": 0.9, "mu_x": 1.4, "mu_y": 1.4,
                "load_sensitivity": -1e-4, "reference_load": 900.0, "peak_slip_angle_deg": 7.0,
                "peak_slip_ratio": 0.1}


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(sorted(_TIRE_VALUES)), where=st.sampled_from(["", "front.", "rear."]))
def test_property_a_tire_key_of_another_model_is_one_line_naming_it(key, where):
    """Property: on the friction-tire test car every tire key that the friction model does not use, given on any
    tire table, is refused with one line naming its key path; a key it uses loads."""
    d = car_dict()
    table = d["tires"] if not where else d["tires"].setdefault(where[:-1], {})
    table[key] = _TIRE_VALUES[key]
    if key in TIRE_MODEL_KEYS["friction"] | TIRE_COMMON_KEYS:
        car_from_dict(d)
        return
    with pytest.raises(InputError) as info:
        car_from_dict(d)
    text = str(info.value)
    assert "\n" not in text and text.startswith(f"tires.{where}{key}: not used by")


@settings(max_examples=40, deadline=None)
@given(table=st.sampled_from(["mass", "aero", "powertrain", "tires", "suspension", "steering"]),
       key=st.from_regex(r"[a-z][a-z_]{2,14}", fullmatch=True))
def test_property_unknown_keys_are_one_line(table, key):
    from lapsim.config.schema import SCHEMA

    if key in SCHEMA[table]:
        return
    d = car_dict()
    d.setdefault(table, {})[key] = 1.0
    with pytest.raises(InputError) as info:
        car_from_dict(d)
    text = str(info.value)
    assert "\n" not in text and f"{table}.{key}" in text and "unknown key" in text


# --------------------------------------------------------------------------- 3. UTF-8 only, BOM accepted


LATIN1 = "# Café Ø\n".encode("latin-1")
BINARY = bytes(range(128, 256)) * 3
BOM = b"\xef\xbb\xbf"


@pytest.mark.parametrize("content", [LATIN1, BINARY], ids=["latin-1", "binary"])
@pytest.mark.parametrize("kind", ["car", "track", "tir", "csv", "yaml", "inputs"])
def test_non_utf8_input_files_are_one_line(kind, content, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    name = {"car": "car.toml", "track": "t.toml", "tir": "t.tir", "csv": "c.csv", "yaml": "c.yaml",
            "inputs": "in.toml"}[kind]
    body = {"car": FST05E, "track": 'kind = "skidpad"\n', "tir": "[MODEL]\n", "csv": "# x_m,y_m\n0,0\n",
            "yaml": "cones_left: []\n", "inputs": "t_s = [0.0, 1.0]\n"}[kind].encode()
    (tmp_path / name).write_bytes(content + body)
    argv = {"car": ["check", name], "track": ["run", "skidpad", "fst05e", "--track", name, "--no-write"],
            "tir": ["tire", name], "csv": ["run", "lap", "fst05e", "--track", name, "--no-write"],
            "yaml": ["run", "lap", "fst05e", "--track", name, "--no-write"],
            "inputs": ["run", "manoeuvre", "fst05e", "--inputs", name, "--no-write"]}[kind]
    _refused(argv, capsys, name, "not a UTF-8 text file")


def test_a_byte_order_mark_is_accepted(tmp_path):
    from lapsim.config.toml import read_text
    from lapsim.tires.tir import read_tir
    from lapsim.track import load_track
    from lapsim.track.formats import read_centreline_csv

    car = tmp_path / "bom.toml"
    car.write_bytes(BOM + _own_car(tmp_path).read_bytes())
    assert load_car(car).params == load_car("fst05e").params | {"name": "fst05e"}
    track = tmp_path / "bom-track.toml"
    track.write_bytes(BOM + b'kind = "skidpad"\nradius = 9.0\n')
    assert load_track(track).radius == 9.0
    tir = tmp_path / "bom.tir"
    tir.write_bytes(BOM + (ROOT / "tires" / "fsae_10in_generic.tir").read_bytes())
    assert read_tir(tir)["FNOMIN"] == read_tir(ROOT / "tires" / "fsae_10in_generic.tir")["FNOMIN"]
    csv = tmp_path / "bom.csv"
    csv.write_bytes(BOM + (ROOT / "tracks" / "endurance-centreline.csv").read_bytes())
    np.testing.assert_array_equal(read_centreline_csv(csv).x,
                                  read_centreline_csv(ROOT / "tracks" / "endurance-centreline.csv").x)
    assert read_text(csv).startswith("#")


# --------------------------------------------------------------------------- 4. physically impossible inputs


def test_steer_beyond_the_road_wheel_bound_is_refused(capsys):
    from lapsim.transient.manoeuvres import MAX_ROAD_WHEEL_DEG, check_road_wheel

    ratio = load_car("fst05e").steering.ratio
    _refused(["run", "step-steer", "fst05e", "--speed-kph", "30", "--steer-deg", "1000", "--no-write"], capsys,
             "--steer-deg 1000", f"{1000 / ratio:.4g}°", f"|--steer-deg| ≤ {MAX_ROAD_WHEEL_DEG * ratio:g}")
    _refused(["run", "step-steer", "fst05e", "--speed-kph", "30", "--road-wheel-deg", "-46", "--no-write"], capsys,
             "--road-wheel-deg -46", "≤ 45")
    _refused(["mmd", "fst05e", "--speed-kph", "50", "--steer-deg=-4:100:2", "--no-write"], capsys,
             "--steer-deg 100", "≤ 45° (mean front road-wheel angle)")  # the MMD grid is road-wheel steer
    check_road_wheel(MAX_ROAD_WHEEL_DEG * ratio, False, ratio, "--steer-deg")  # the bound itself is allowed
    check_road_wheel(-MAX_ROAD_WHEEL_DEG, True, ratio, "--road-wheel-deg")
    with pytest.raises(InputError):
        check_road_wheel(math.nextafter(MAX_ROAD_WHEEL_DEG * ratio, math.inf), False, ratio, "--steer-deg")


def test_input_table_steer_beyond_the_bound_is_refused(tmp_path, capsys):
    f = tmp_path / "in.toml"
    f.write_text("t_s = [0.0, 1.0, 2.0]\nsteer_deg = [0.0, 400.0, 0.0]\n")
    _refused(["run", "manoeuvre", "fst05e", "--inputs", str(f), "--no-write"], capsys, str(f), "steer_deg 400")


@pytest.mark.parametrize("load", ["-100", "0", "500,-1"])
def test_tire_loads_must_be_positive(load, capsys):
    _refused(["tire", "fsae_10in_generic", "--load", load], capsys, "--load", "allowed: loads > 0 N")


def test_gear_ratios_must_strictly_decrease():
    for ratios in ([2.0, 3.0], [3.0, 2.0, 2.0]):
        with pytest.raises(InputError, match=r"powertrain\.gear_ratios\[\d\]: .*strictly decrease"):
            make_car(powertrain={"gear_ratios": ratios})
    assert make_car(powertrain={"gear_ratios": [3.0, 2.0, 1.5]}).powertrain.gear_ratios == [3.0, 2.0, 1.5]


def test_roll_centre_above_the_cg_is_refused():
    with pytest.raises(InputError, match=r"suspension\.roll_center_rear: 0\.31 m is above the centre of gravity"):
        make_car(suspension={"roll_center_rear": 0.31})
    make_car(suspension={"roll_center_rear": 0.30})  # at the CG height: no roll moment, allowed


def test_setup_refuses_negative_wheel_loads_and_names_the_lift_ay(capsys):
    from lapsim.constants import G
    from lapsim.vehicle.loads import load_model
    from lapsim.vehicle.setup_report import lift_ay, setup_report

    car = load_car("fst05e")
    lm = load_model(car)
    for speed, ax, sign in ((0.0, 0.0, 1.0), (20.0, -5.0, -1.0)):
        lift = lift_ay(lm, speed, ax, sign)
        fz = lm.loads(speed, ax, sign * lift)
        assert fz.min() == pytest.approx(0.0, abs=1e-9 * fz.max()) and (lm.loads(speed, ax, 0.0) > 0).all()
        setup_report(car, speed, ax, sign * lift * (1 - 1e-9))  # just below: a report
        with pytest.raises(InputError, match=f"lift at \\|ay\\| = {lift:.4g} m/s²"):
            setup_report(car, speed, ax, sign * lift * 1.01)
    _refused(["setup", "fst05e", "--ay-g", "50"], capsys, "< 0", f"{lift_ay(lm, 0.0, 0.0, 1.0) / G:.4g} g")


# --------------------------------------------------------------------------- 5. no development-machine paths


def test_bundled_files_cite_no_absolute_paths():
    files = [p for d in ("cars", "tracks", "tires", "lapsim/scoring") for p in (ROOT / d).iterdir()
             if p.suffix in (".toml", ".tir", ".csv", ".yaml")]
    assert len(files) >= 10
    for p in files:
        text = p.read_text(encoding="utf-8")
        assert not re.search(r"(?<![\w.])/(work|home|Users|tmp|mnt|opt)/", text), p


# --------------------------------------------------------------------------- 6. geometry files as --track FILE


def _ellipse_csv(path, header="# x_m,y_m,w_tr_right_m,w_tr_left_m", widths=True):
    t = np.linspace(0.0, 2.0 * np.pi, 120, endpoint=False)
    rows = [f"{40 * math.cos(a):.3f},{25 * math.sin(a):.3f}" + (",2.5,2.5" if widths else "") for a in t]
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def _same_geometry(a, b):
    assert a.closed == b.closed
    for name in ("s", "x", "y", "curvature_node", "width_left", "width_right"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_tum_racetrack_csv_is_a_track_by_itself(tmp_path, capsys):
    """A TUM racetrack CSV given as --track is the closed track a TOML file with `file = ...` makes of it, and the
    lap runs (instead of "not valid TOML")."""
    from lapsim.track import load_track

    csv = _ellipse_csv(tmp_path / "ellipse.csv")
    toml = tmp_path / "ellipse.toml"
    toml.write_text('kind = "closed"\nfile = "ellipse.csv"\n')
    direct = load_track(csv)
    assert direct.closed and direct.name == "ellipse"
    _same_geometry(direct, load_track(toml))
    times = []
    for track in (csv, toml):
        code, out = _main(["run", "lap", "fst05e", "--track", str(track), "--no-write", "--json"], capsys)
        assert code == 0, out.err
        times.append(__import__("json").loads(out.out)["time_s"])
    assert math.isfinite(times[0]) and times[0] == times[1]


def test_open_centreline_csv_is_an_open_track(tmp_path):
    from lapsim.track import load_track

    csv = tmp_path / "open.csv"
    csv.write_text("x_m,y_m\n" + "".join(f"{s:.3f},{10 * math.sin(s / 30):.3f}\n" for s in np.arange(0, 200, 2.0)))
    toml = tmp_path / "open.toml"
    toml.write_text('kind = "open"\nfile = "open.csv"\n')
    direct = load_track(csv)
    assert not direct.closed
    _same_geometry(direct, load_track(toml))


def test_cone_map_yaml_and_cone_csv_are_tracks_by_themselves(tmp_path):
    from lapsim.track import load_track
    from lapsim.track.formats import read_cones_yaml

    yaml_map = ROOT / "tracks" / "conemap-example.yaml"
    direct = load_track(yaml_map)
    _same_geometry(direct, load_track(ROOT / "tracks" / "conemap-example.toml"))  # the bundled TOML of that map
    cmap = read_cones_yaml(yaml_map)
    cone_csv = tmp_path / "cones.csv"
    cone_csv.write_text("tag,x,y\n" + "".join(f"{tag},{x},{y}\n" for tag, rows in
                                              (("blue", cmap.left), ("yellow", cmap.right),
                                               ("big_orange", cmap.big_orange)) for x, y in rows))
    assert load_track(cone_csv).closed
    # a straight lane of cones does not close: an open track
    lane = tmp_path / "lane.yaml"
    lane.write_text("cones_left: [" + ", ".join(f"[{x}, 1.5]" for x in range(0, 80, 5)) + "]\n"
                    "cones_right: [" + ", ".join(f"[{x}, -1.5]" for x in range(0, 80, 5)) + "]\n")
    track = load_track(lane)
    assert not track.closed and track.s[-1] == pytest.approx(75.0, abs=0.5)


def test_a_geometry_file_of_unknown_content_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("garbage,1,2\n")
    _refused(["run", "lap", "fst05e", "--track", str(bad), "--no-write"], capsys, "cannot tell the format",
             "centreline CSV")


# --------------------------------------------------------------------------- fuzz: mutated bundled car files

_LINES = FST05E.splitlines()
_VALUE_LINES = [i for i, line in enumerate(_LINES) if re.match(r"^[a-z_]+\s*=", line)]
_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),  # nan / inf are TOML too
    st.integers(-10**6, 10**6).map(str), st.booleans().map(lambda b: "true" if b else "false"),
    st.text(alphabet="abc_\"' .", max_size=8).map(lambda s: '"' + s.replace('"', "").replace("\\", "") + '"'),
    st.lists(st.floats(-1e4, 1e4), max_size=4).map(lambda v: "[" + ", ".join(map(repr, v)) + "]"),
    st.sampled_from(["{}", "[]", "{ a = 1 }", "", "=", "1e999", "-0.0", '"fst05e"', "[[1]]"]))


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(line=st.sampled_from(_VALUE_LINES), value=_VALUES, junk=st.binary(max_size=6),
       where=st.integers(0, len(FST05E.encode())), how=st.sampled_from(["value", "bytes", "drop"]))
def test_fuzz_mutated_car_file_is_ok_or_one_line(line, value, junk, where, how, tmp_path, capsys):
    """A mutated copy of the bundled fst05e (one value replaced by a random TOML value, random bytes inserted, or a
    line dropped) checks fine or is refused with one line, exit 2 -- never a traceback."""
    if how == "value":
        lines = list(_LINES)
        lines[line] = lines[line].split("=", 1)[0] + "= " + value
        data = "\n".join(lines).encode()
    elif how == "bytes":
        raw = FST05E.encode()
        data = raw[:where] + junk + raw[where:]
    else:
        data = "\n".join(_LINES[:line] + _LINES[line + 1:]).encode()
    f = tmp_path / "fuzz.toml"
    f.write_bytes(data)  # tir = "fsae_10in_generic": a bare name, the bundled tire from anywhere
    code, out = _main(["check", str(f)], capsys)
    assert code in (0, 2), out.err
    if code == 2:
        assert out.err.count("\n") == 1 and out.err.startswith("error: "), out.err
    else:
        assert out.out.startswith("ok: ") and " = NaN" not in out.out and "Infinity" not in out.out


def test_braking_refuses_a_track_it_would_ignore(capsys):
    _refused(["run", "braking", "fst05e", "--track", "skidpad", "--no-write"], capsys, "takes no --track")


@pytest.mark.parametrize("name, overrides", [("fst05e", []), ("fsae-combustion", []), ("losi-5t", []),
                                             ("fsae-combustion", ['powertrain.differential="open"'])])
def test_a_car_rebuilt_from_its_resolved_params_loads(name, overrides):
    """A result file's metadata holds every resolved key (defaults filled in); rebuilding the car from them (as
    `lapsim plot` does) is not refused as unused keys: a key at its default value is never an error."""
    car = load_car(name, overrides)
    params = {k: ({kk: vv for kk, vv in v.items() if vv is not None} if isinstance(v, dict) and k != "tires" else v)
              for k, v in car.params.items()}
    params["tires"] = {axle: {k: v for k, v in t.items() if v is not None} for axle, t in car.params["tires"].items()}
    again = car_from_dict(params, source=car.source)
    assert again.params == car.params and again.sha256() == car.sha256()


# ---- a limit of a tire with unlimited friction -------------------------------------------------------------
@pytest.mark.parametrize("argv", [["run", "skidpad"], ["run", "acceleration"], ["run", "braking"],
                                  ["run", "autocross"], ["run", "endurance"],
                                  ["run", "lap", "--track", str(ROOT / "tracks" / "endurance.toml")], ["ggv"]])
@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_limits_of_the_linear_tire_are_refused_not_made_up(argv, tmp_path, capsys):
    """The linear tire has no friction limit: a limit event is one line naming tires.model, exit 2 (it was a
    misleading "no trimmed state" / "not finite" solver failure), refused before any table is computed from its
    unlimited μ (the lap events printed two numpy warnings first)."""
    from lapsim.cli.main import main

    car = tmp_path / "lin.toml"
    text = (ROOT / "cars" / "fst05e.toml").read_text(encoding="utf-8")
    head, _, tail = text.partition("[tires]")
    tires = ('[tires]\nmodel = "linear"\nradius = 0.229\ncornering_stiffness = 45000.0\n'
             'longitudinal_stiffness = 60000.0\n\n')
    car.write_text(head + tires + tail[tail.index("[powertrain]"):], encoding="utf-8")
    with pytest.raises(SystemExit) as exc:
        main([*argv, str(car), "--no-write"])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1, err
    assert "tires.model" in err[0] and "unlimited friction" in err[0]
    with pytest.raises(SystemExit) as exc:                       # the transient events still run on it
        main(["run", "step-steer", str(car), "--speed-kph", "30", "--steer-deg", "8", "--no-write"])
    assert exc.value.code == 0
