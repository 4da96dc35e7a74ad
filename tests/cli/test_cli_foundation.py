"""CLI: exit codes, one-line errors, check/setup/cars/tracks/tires, --help speed-critical imports."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from lapsim.cli.main import cli, main

ROOT = Path(__file__).resolve().parents[2]

CAR_TOML = """
name = "clicar"
[mass]
total = 250.0
front_fraction = 0.47
cg_height = 0.3
[geometry]
wheelbase = 1.55
track_front = 1.2
track_rear = 1.2
[suspension]
roll_stiffness_front = 40000.0
roll_stiffness_rear = 30000.0
[tires]
model = "friction"
mu_x = 1.5
mu_y = 1.5
radius = 0.228
[powertrain]
rpm = [0.0, 10000.0]
torque = [100.0, 100.0]
"""



def _invoke(args):
    proc = subprocess.run([sys.executable, "-m", "lapsim.cli.main", *args], capture_output=True, text=True,
                          cwd=ROOT)
    return proc


@pytest.fixture
def car_file(tmp_path):
    p = tmp_path / "clicar.toml"
    p.write_text(CAR_TOML)
    return p


def test_check_prints_resolved(car_file):
    proc = _invoke(["check", str(car_file)])
    assert proc.returncode == 0, proc.stderr
    assert "mass.left_fraction = 0.5" in proc.stdout


def test_check_json(car_file):
    proc = _invoke(["check", str(car_file), "--json", "--set", "aero.cl_a=2.5"])
    assert proc.returncode == 0
    assert json.loads(proc.stdout)["aero"]["cl_a"] == 2.5


def test_bad_input_exit_2_one_line_no_traceback(car_file):
    proc = _invoke(["check", str(car_file), "--set", "aero.cl_aa=3"])
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert 'did you mean "cl_a"' in proc.stderr


def test_missing_car_file_exit_2():
    proc = _invoke(["check", "no-such-car"])
    assert proc.returncode == 2 and "no bundled car" in proc.stderr


def test_setup_json_state(car_file):
    proc = _invoke(["setup", str(car_file), "--ay-g", "1.0", "--speed-kph", "36", "--json"])
    assert proc.returncode == 0, proc.stderr
    s = json.loads(proc.stdout)
    total = s["fz_fl_N"] + s["fz_fr_N"] + s["fz_rl_N"] + s["fz_rr_N"]
    assert total == pytest.approx(250 * 9.80665)
    assert s["fz_fr_N"] > s["fz_fl_N"]  # left turn loads the right side
    assert s["state_speed_mps"] == pytest.approx(10.0)


def test_setup_speed_both_units_rejected(car_file):
    proc = _invoke(["setup", str(car_file), "--speed", "10", "--speed-kph", "36"])
    assert proc.returncode == 2


def test_bundled_listings():
    for kind in ("cars", "tracks"):
        proc = _invoke([kind])
        assert proc.returncode == 0 and proc.stdout.strip(), kind
    assert "fst05e" in _invoke(["cars"]).stdout


def test_unknown_event_exit_2(car_file):
    proc = _invoke(["run", "drag-race", str(car_file)])
    assert proc.returncode == 2


def test_help_does_not_import_numpy():
    code = ("import sys; from lapsim.cli.main import cli\n"
            "try:\n    cli.main(['--help'], standalone_mode=False)\nexcept SystemExit: pass\n"
            "print('numpy' in sys.modules, 'pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.split()[-2:]
    assert out == ["False", "False"]


def test_ctx_exit_code_is_kept(monkeypatch):
    """A command calling ctx.exit(1) exits 1 through the real entry point."""
    import click

    from lapsim.cli import main as main_mod

    @click.command("boom")
    @click.pass_context
    def boom(ctx):
        ctx.exit(1)

    monkeypatch.setitem(main_mod.COMMANDS, "boom", (__name__, "_BOOM", ""))
    monkeypatch.setattr(sys.modules[__name__], "_BOOM", boom, raising=False)
    with pytest.raises(SystemExit) as info:
        main_mod.main(["boom"])
    assert info.value.code == 1


@pytest.mark.parametrize("command", ["mmd", "handling"])
@pytest.mark.parametrize("given, which", [([], "neither given"), (["--radius", "10", "--speed", "10"], "both given")])
def test_speed_or_radius_says_which_was_wrong(command, given, which, capsys):
    """`lapsim mmd`/`handling` take exactly one of a speed and a radius; the one line says whether none or both
    came (it said "not both" when neither was given)."""
    with pytest.raises(SystemExit) as exc:
        main([command, "fst05e", *given])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1 and "exactly one of" in err[0] and which in err[0], err
