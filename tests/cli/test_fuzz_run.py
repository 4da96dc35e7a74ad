"""Fuzz ``lapsim run`` (issue 17): random ``--set`` overrides of the bundled cars' keys (any TOML value: zero,
negative, huge, nan, inf, strings, arrays), random event option values, mutated track and .tir files and
non-UTF-8 bytes.  Whatever comes in, the command either exits 0 with one JSON line of finite numbers and a
complete result file, or exits 1/2 with exactly one line on stderr -- never a traceback, a NaN, or a temporary or
half-written file.
"""

from __future__ import annotations

import json
import math
import random
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from lapsim.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
_SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _flat_keys(car: str) -> list[str]:
    from lapsim.config.toml import read_toml

    out = []

    def walk(d, prefix):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}{k}.")
            elif k not in ("name", "description"):
                out.append(f"{prefix}{k}")

    walk(read_toml(ROOT / "cars" / f"{car}.toml"), "")
    return sorted(out)


KEYS = {car: _flat_keys(car) for car in ("fst05e", "fsae-combustion")}
_NUMBERS = st.one_of(st.sampled_from([0.0, -0.0, -1.0, 1e-12, 1e9, 1e300, 0.5, 2.0]),
                     st.floats(-1e4, 1e4, allow_nan=False), st.integers(-5, 10))
_TEXT_VALUES = st.sampled_from(["nan", "inf", "-inf", '"x"', "true", "[]", "[1.0, 2.0]", "[[1]]", "{a = 1}",
                                "1e999", "", "=", '"limited_slip"', '"all"', '"per_axle"', '"friction"'])


def _toml_number(x) -> str:
    return repr(float(x)) if isinstance(x, float) else str(x)


def _check_outcome(code, out, err, out_dir: Path, fuzz=True):
    if fuzz:
        event(f"exit {code}")  # --hypothesis-show-statistics: ~60 % refused, ~10-55 % solved, some exit 1
    leftovers = [p.name for p in out_dir.iterdir() if p.name.startswith(".") or p.suffix == ".tmp"]
    assert not leftovers, f"temporary files left: {leftovers}"
    if code == 0:
        lines = out.strip().splitlines()
        assert len(lines) == 1, out
        summary = json.loads(lines[0])
        for key, value in summary.items():
            assert not (isinstance(value, float) and not math.isfinite(value)), (key, value)
        written = [p for p in out_dir.iterdir() if p.suffix == ".parquet"]
        assert len(written) == 1
        from lapsim.results.io import read_result

        _, meta = read_result(written[0])
        assert meta["summary"] == summary
    else:
        assert code in (1, 2), (code, err)
        lines = [ln for ln in err.strip().splitlines() if not ln.startswith("note:")]
        assert len(lines) == 1 and lines[0].startswith("error:"), err
        assert "Traceback" not in err


def _run(capsys, argv):
    # warnings are recorded, not raised (they do not change what runs): outside pytest each would be printed to
    # the user's stderr beside the one line, so any is a failure of the contract
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            with pytest.raises(SystemExit) as exc:
                main(argv)
        except BaseException as err:  # a traceback would have reached the user
            raise AssertionError(f"lapsim {' '.join(argv)} raised {type(err).__name__}: {err}") from err
    out, err = capsys.readouterr()
    assert not caught, f"lapsim {' '.join(argv)} printed warnings: " + "; ".join(
        f"{w.category.__name__}: {w.message} ({w.filename}:{w.lineno})" for w in caught)
    return exc.value.code, out, err


@settings(max_examples=45, **_SETTINGS)
@given(car=st.sampled_from(sorted(KEYS)), event=st.sampled_from(["skidpad", "acceleration", "braking"]),
       picks=st.lists(st.tuples(st.integers(0, 10_000), st.one_of(_NUMBERS, _TEXT_VALUES)), min_size=1,
                      max_size=3),
       speed=st.one_of(st.none(), st.sampled_from(["-5", "0", "1e-9", "30", "1e9", "nan", "inf"])))
def test_fuzz_run_with_random_overrides(car, event, picks, speed, tmp_path_factory, capsys):
    out_dir = tmp_path_factory.mktemp("fuzz")
    keys = KEYS[car]
    argv = ["run", event, car, "--json", "--out", str(out_dir / "r.parquet")]
    for index, value in picks:
        text = value if isinstance(value, str) else _toml_number(value)
        argv += ["--set", f"{keys[index % len(keys)]}={text}"]
    if speed is not None and event == "braking":
        argv += ["--speed-kph", speed]
    code, out, err = _run(capsys, argv)
    _check_outcome(code, out, err, out_dir)


def _mutate(text: str, rng: random.Random) -> str:
    lines = text.splitlines()
    i = rng.randrange(len(lines))
    how = rng.choice(["drop", "number", "junk", "swap"])
    if how == "drop":
        del lines[i]
    elif how == "number" and "=" in lines[i]:
        key = lines[i].split("=", 1)[0]
        lines[i] = key + "= " + rng.choice(["-1.0", "0", "1e12", "nan", "-inf", '"a"', "[0.0]", "3"])
    elif how == "swap":
        j = rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    else:
        lines[i] = lines[i][: rng.randrange(len(lines[i]) + 1)] + rng.choice(["#", "]", "[", "\"", "=", "x"])
    return "\n".join(lines) + "\n"


@settings(max_examples=30, **_SETTINGS)
@given(seed=st.integers(0, 2**32 - 1), which=st.sampled_from(["track", "tir"]))
def test_fuzz_run_with_mutated_track_and_tire_files(seed, which, tmp_path_factory, capsys):
    rng = random.Random(seed)
    work = tmp_path_factory.mktemp("mut")
    out_dir = work / "out"
    out_dir.mkdir()
    if which == "track":
        track = work / "track.toml"
        track.write_text(_mutate((ROOT / "tracks" / "circle15.toml").read_text(encoding="utf-8"), rng),
                         encoding="utf-8")
        argv = ["run", "lap", "fst05e", "--track", str(track)]
    else:
        from lapsim.config.toml import read_toml

        tir = work / "t.tir"
        tir.write_text(_mutate((ROOT / "tires" / "fsae_10in_generic.tir").read_text(encoding="utf-8"), rng),
                       encoding="utf-8")
        car = read_toml(ROOT / "cars" / "fst05e.toml")
        car_file = work / "car.toml"
        car_file.write_text((ROOT / "cars" / "fst05e.toml").read_text(encoding="utf-8").replace(
            f'tir = "{car["tires"]["tir"]}"', f'tir = "{tir}"'), encoding="utf-8")
        argv = ["run", "skidpad", str(car_file)]
    code, out, err = _run(capsys, argv + ["--json", "--out", str(out_dir / "r.parquet")])
    _check_outcome(code, out, err, out_dir)


@pytest.mark.parametrize("blob", [b"\xff\xfe\x00n\x00a", b"name = \"caf\xe9\"\n", bytes(range(256)),
                                  b"\xef\xbb\xbf" + (ROOT / "cars" / "fst05e.toml").read_bytes()])
def test_run_with_non_utf8_or_bom_car_file(blob, tmp_path, capsys):
    car = tmp_path / "car.toml"
    car.write_bytes(blob.replace(b'"fsae_10in_generic"', f'"{ROOT / "tires" / "fsae_10in_generic.tir"}"'.encode()))
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    code, out, err = _run(capsys, ["run", "skidpad", str(car), "--json", "--out", str(out_dir / "r.parquet")])
    _check_outcome(code, out, err, out_dir, fuzz=False)
    assert (code == 0) == blob.startswith(b"\xef\xbb\xbf")     # only the byte-order-marked UTF-8 file is a car
