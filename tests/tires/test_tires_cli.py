"""``lapsim tire``: grid evaluation in ISO-W axes, JSON lines, range syntax, output file, plot, exit codes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from lapsim.cli.main import cli
from lapsim.tires.mf52 import MagicFormula52

ROOT = Path(__file__).resolve().parents[2]
BUNDLED = ROOT / "tires" / "fsae_10in_generic.tir"


def _run(*args):
    return CliRunner().invoke(cli, ["tire", *args])


def test_json_lines_full_factorial_in_iso_w():
    res = _run(str(BUNDLED), "--load", "500,1000", "--slip-angle-deg", "-4:4:4", "--slip-ratio", "0:0.1:0.05",
               "--json")
    assert res.exit_code == 0, res.output
    rows = [json.loads(line) for line in res.stdout.splitlines()]
    assert len(rows) == 2 * 3 * 3
    tire = MagicFormula52.from_tir(BUNDLED)
    for row in rows:
        # ISO-W: the CLI's slip angle is alpha_W = -alpha (lapsim); Fx, Fy, Mz are the same numbers
        ref = tire.forces(row["fz_N"], row["kappa"], -math.radians(row["alpha_deg"]))
        assert [row["fx_N"], row["fy_N"], row["mz_Nm"]] == pytest.approx(list(map(float, ref)), rel=1e-12)
    pos = [r for r in rows if r["alpha_deg"] == 4.0 and r["kappa"] == 0.0]
    assert all(r["fy_N"] < 0 for r in pos)            # ISO-W: positive slip angle, negative Fy
    assert {r["kappa"] for r in rows} == {0.0, 0.05, 0.1}


def test_table_bundled_name_and_right_side():
    res = _run("fsae_10in_generic", "--load", "800", "--slip-angle-deg", "5", "--camber-deg", "1", "--side", "right")
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert "ISO-W" in lines[0] and "fy_N" in lines[1] and len(lines) == 3
    left = _run("fsae_10in_generic", "--load", "800", "--slip-angle-deg", "-5", "--camber-deg", "-1", "--json")
    row_l = json.loads(left.stdout)
    fy_right = float(lines[2].split()[6])
    assert fy_right == pytest.approx(-row_l["fy_N"], rel=1e-5)


def test_out_csv_and_plot(tmp_path):
    out = tmp_path / "t.csv"
    png = tmp_path / "t.png"
    res = _run(str(BUNDLED), "--load", "400:1200:400", "--slip-ratio", "0.1", "--out", str(out), "--format",
               "csv", "--plot", str(png), "--json")
    assert res.exit_code == 0, res.output
    assert f"wrote {out}" in res.stderr                   # the written file is named, as by every command
    assert all(line.startswith("{") for line in res.stdout.splitlines())   # stdout stays JSON lines
    import pandas as pd

    df = pd.read_csv(out)
    assert list(df.columns)[:3] == ["fz_N", "kappa", "alpha_deg"] and len(df) == 3
    assert np.all(df["fx_N"] > 0)
    assert png.stat().st_size > 1000
    res = _run(str(BUNDLED), "--out", str(tmp_path / "no.csv"), "--format", "csv", "--no-write")
    assert res.exit_code == 0 and not (tmp_path / "no.csv").exists()


@pytest.mark.parametrize("args", [["no_such_tire"], [str(BUNDLED), "--load", "abc"],
                                  [str(BUNDLED), "--slip-ratio", "0:1:0"], [str(BUNDLED), "--side", "up"]])
def test_bad_input_exit_code_2(args):
    res = _run(*args)
    assert res.exit_code == 2
    assert "Traceback" not in res.output


def test_bad_tir_file_exit_code_2_with_line(tmp_path):
    bad = tmp_path / "bad.tir"
    bad.write_text("[VERTICAL]\nFNOMIN = oops\n")
    res = _run(str(bad))
    assert res.exit_code == 2 and f"{bad}:2" in res.output


def test_clipping_warning_on_stderr():
    res = _run(str(BUNDLED), "--slip-angle-deg", "40", "--json")
    assert res.exit_code == 0
    assert "slip angle outside" in res.stderr


def test_an_unknown_tir_key_is_a_note_of_every_event_and_of_check(tmp_path, capsys):
    """A key the Magic Formula does not know (a typo: PCYY1) is ignored -- and said: with a "did you mean" hint,
    in `lapsim check` and as a note of every event on the car (it used to reach only `lapsim tire`)."""
    from lapsim.cli.main import main

    text = BUNDLED.read_text(encoding="utf-8")
    tir = tmp_path / "typo.tir"
    tir.write_text(text.replace("\nPCY1 ", "\nPCYY1 = 1.0\nPCY1 ", 1), encoding="utf-8")
    car_text = (ROOT / "cars" / "fst05e.toml").read_text(encoding="utf-8")
    car = tmp_path / "car.toml"
    car.write_text("\n".join(f'tir = "{tir}"' if line.startswith("tir =") else line
                             for line in car_text.splitlines()) + "\n", encoding="utf-8")
    expected = f"note: {tir}: ignored unknown keys: PCYY1 (did you mean PCY1?)"
    for argv in (["check", str(car)], ["run", "skidpad", str(car), "--no-write"],
                 ["run", "acceleration", str(car), "--no-write"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        err = capsys.readouterr().err.splitlines()
        assert exc.value.code == 0 and err.count(expected) == 1, (argv, err)
    # the bundled file has none
    with pytest.raises(SystemExit):
        main(["run", "skidpad", "fst05e", "--no-write"])
    assert "ignored unknown keys" not in capsys.readouterr().err
