"""Fiala tire equations, and the .tir reader: syntax, UNITS conversion, errors with file and line."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from lapsim.errors import InputError
from lapsim.tires import FialaTire
from lapsim.tires.mf52 import MagicFormula52
from lapsim.tires.tir import read_tir

ROOT = Path(__file__).resolve().parents[2]
BUNDLED = ROOT / "tires" / "fsae_10in_generic.tir"
NON_SI = ROOT / "tests" / "data" / "fsae_10in_generic_mm_kN_deg.tir"


# ---------------------------------------------------------------------------------------------- Fiala
def test_fiala_hand_values():
    tire = FialaTire(cornering_stiffness=30000.0, longitudinal_stiffness=40000.0, mu_static=1.6, mu_sliding=1.6)
    fz = 1000.0
    # lateral, elastic region: H = 1 - C_a tan(a) / (3 mu Fz)
    a = math.radians(4.0)
    h = 1 - 30000.0 * math.tan(a) / (3 * 1.6 * fz)
    assert tire.forces(fz, 0.0, a)[1] == pytest.approx(1.6 * fz * (1 - h**3), rel=1e-12)
    assert tire.forces(fz, 0.0, -a)[1] == pytest.approx(-1.6 * fz * (1 - h**3), rel=1e-12)
    # sliding beyond alpha_c = atan(3 mu Fz / C_a)
    assert tire.forces(fz, 0.0, math.radians(20.0))[1] == pytest.approx(1.6 * fz)
    assert tire.peak_slip_angle(fz) == pytest.approx(math.atan(3 * 1.6 * fz / 30000.0))
    assert tire.mu_y(fz) == pytest.approx(1.6)
    # longitudinal: elastic below kappa_c = mu Fz / (2 C_k) = 0.02
    assert tire.forces(fz, 0.01, 0.0)[0] == pytest.approx(400.0)
    k = 0.1
    assert tire.forces(fz, k, 0.0)[0] == pytest.approx(1600.0 - 1600.0**2 / (4 * k * 40000.0))
    assert tire.forces(fz, -k, 0.0)[0] == pytest.approx(-(1600.0 - 1600.0**2 / (4 * k * 40000.0)))
    assert tire.cornering_stiffness(fz) == 30000.0
    h_ = 1e-7
    fd = (tire.forces(fz, 0.0, h_)[1] - tire.forces(fz, 0.0, -h_)[1]) / (2 * h_)
    assert fd == pytest.approx(30000.0, rel=1e-5)


def test_fiala_mu_blends_with_combined_slip():
    tire = FialaTire(30000.0, 40000.0, mu_static=1.6, mu_sliding=1.2)
    fz = 1000.0
    # fully sliding lateral at S = tan(alpha): mu = mu_s - (mu_s - mu_k) S
    a = math.radians(15.0)
    s = math.tan(a)
    assert tire.forces(fz, 0.0, a)[1] == pytest.approx((1.6 - 0.4 * s) * fz)
    # adding longitudinal slip lowers mu for both directions
    assert tire.forces(fz, 0.3, a)[1] < tire.forces(fz, 0.0, a)[1]
    assert tire.forces(fz, 2.0, 0.0)[0] == pytest.approx(1.2 * fz - (1.2 * fz) ** 2 / (8 * 40000.0))
    # peaks from the fixed grid agree with a dense sweep
    alpha = np.radians(np.linspace(0, 60, 60001))
    fy = tire.forces(fz, 0.0, alpha)[1]
    assert tire.mu_y(fz) == pytest.approx(fy.max() / fz, rel=1e-5)
    assert tire.peak_slip_angle(fz) == pytest.approx(alpha[np.argmax(fy)], abs=2e-3)
    kappa = np.linspace(0, 1, 100001)
    fx = tire.forces(fz, kappa, 0.0)[0]
    assert tire.mu_x(fz) == pytest.approx(fx.max() / fz, rel=1e-5)
    assert tire.mu_y(np.array([[500.0, 1500.0]])).shape == (1, 2)


def test_fiala_unloaded_and_symmetric():
    tire = FialaTire(30000.0, 40000.0, 1.5, 1.3, width=0.2)
    fx, fy, mz = tire.forces(np.array([0.0, -10.0]), 0.1, 0.1)
    assert np.all(fx == 0) and np.all(fy == 0) and np.all(mz == 0)
    fx, fy, mz = tire.forces(800.0, 0.05, 0.03)
    assert fy > 0 and mz < 0
    assert tire.forces(800.0, 0.05, -0.03, 0.0, -1)[1] == pytest.approx(-fy)
    with pytest.raises(InputError):
        FialaTire(-1.0, 1.0, 1.0)


# ---------------------------------------------------------------------------------------------- .tir
def test_unit_conversion_non_si_file_equals_si():
    si, non_si = read_tir(BUNDLED), read_tir(NON_SI)
    for key in ("UNLOADED_RADIUS", "FNOMIN", "FZMIN", "FZMAX", "ALPMAX", "CAMMIN", "VERTICAL_STIFFNESS",
                "VERTICAL_DAMPING", "LONGVL", "WIDTH"):
        assert non_si[key] == pytest.approx(si[key], rel=1e-12), key
    a, b = MagicFormula52(si), MagicFormula52(non_si)
    grid = np.meshgrid([150.0, 1000.0, 3000.0], [-0.2, 0.1], np.radians([-25.0, 3.0, 9.0]), [0.0, 0.2])
    np.testing.assert_allclose(b.forces(*grid), a.forces(*grid), rtol=1e-12)


def test_loaded_tir_equals_inline_coefficients(tmp_path):
    inline = {"FNOMIN": 900.0, "UNLOADED_RADIUS": 0.25, "PCX1": 1.5, "PDX1": 1.4, "PDX2": -0.1, "PKX1": 30.0,
              "PEX1": 0.2, "PCY1": 1.4, "PDY1": 1.5, "PDY2": -0.2, "PKY1": -35.0, "PKY2": 1.8, "PEY1": -0.3,
              "PHY1": 0.003, "PVY1": 0.01, "QBZ1": 9.0, "QCZ1": 1.1, "QDZ1": 0.1, "RBX1": 10.0, "RCX1": 1.0,
              "RBY1": 9.0, "RCY1": 1.0, "FZMAX": 2000.0, "TYRESIDE": "LEFT", "FITTYP": 6.0}
    text = ["[MDI_HEADER]", "FILE_TYPE = 'tir'", "[MODEL]", "FITTYP = 6", "TYRESIDE = 'LEFT'", "[DIMENSION]",
            "UNLOADED_RADIUS = 250 $ mm", "[VERTICAL]", "FNOMIN = 0.9", "[UNITS]", "LENGTH = 'mm'", "FORCE = 'kN'",
            "[VERTICAL_FORCE_RANGE]", "FZMAX = 2.0", "[LONGITUDINAL_COEFFICIENTS]"]
    text += [f"{k} = {v}" for k, v in inline.items() if k[0] in "PQR"]  # all coefficients in one section
    path = tmp_path / "inline.tir"
    path.write_text("\n".join(text) + "\n")
    loaded = MagicFormula52.from_tir(path)
    direct = MagicFormula52.from_dict(inline)
    grid = np.meshgrid([300.0, 900.0, 2500.0], [-0.3, 0.0, 0.12], np.radians([-10.0, 0.0, 6.0]))
    np.testing.assert_allclose(loaded.forces(*grid), direct.forces(*grid), rtol=1e-14)
    assert loaded.unloaded_radius == pytest.approx(0.25)


def test_syntax_comments_quotes_and_unknown_keys(tmp_path):
    path = tmp_path / "t.tir"
    path.write_text(
        "! a comment line\n$ another\n[MDI_HEADER]\nFILE_TYPE = 'tir'  $ quoted\n"
        "[MODEL]\nPROPERTY_FILE_FORMAT = \"PAC2002\"\nTYRESIDE = RIGHT\n"
        "[SHAPE]\n{radial width}\n 1.0 0.0\n 1.0 0.4\n"
        "[DIMENSION]\nUNLOADED_RADIUS = 0.23\n[VERTICAL]\nFNOMIN = 1.0D+03 $ Fortran exponent\n"
        "[LATERAL_COEFFICIENTS]\nPCY1 = 1.3\nPDY1 = 1.5\nPKY1 = -30\nPKY2 = 2\nFOO_BAR = 3\n"
        "[LONGITUDINAL_COEFFICIENTS]\nPCX1 = 1.6\nPDX1 = 1.4\nPKX1 = 25\n")
    values = read_tir(path)
    assert values["FNOMIN"] == 1000.0 and values["FILE_TYPE"] == "tir" and values["TYRESIDE"] == "RIGHT"
    tire = MagicFormula52.from_tir(path)
    assert tire.tyreside == "RIGHT"
    assert any("FOO_BAR" in w for w in tire.load_notes)


def _write(tmp_path, body):
    path = tmp_path / "bad.tir"
    path.write_text(body)
    return path


def test_missing_fnomin_names_file_and_line(tmp_path):
    path = _write(tmp_path, "[MDI_HEADER]\nFILE_TYPE = 'tir'\n[VERTICAL]\nVERTICAL_STIFFNESS = 1e5\n"
                            "[DIMENSION]\nUNLOADED_RADIUS = 0.2\n")
    with pytest.raises(InputError) as err:
        MagicFormula52.from_tir(path)
    assert "FNOMIN" in str(err.value) and f"{path}:3" in str(err.value) and "\n" not in str(err.value)
    assert err.value.exit_code == 2


def test_non_numeric_value_names_line(tmp_path):
    path = _write(tmp_path, "[VERTICAL]\nFNOMIN = 1000\n[LATERAL_COEFFICIENTS]\nPCY1 = 1.3\nPDY1 = abc\n")
    with pytest.raises(InputError) as err:
        read_tir(path)
    assert str(err.value).startswith(f"{path}:5: ") and "PDY1" in str(err.value)


@pytest.mark.parametrize("raw", ["nan", "NaN", "inf", "-Infinity", "1e999"])
def test_non_finite_value_refused_with_its_line(tmp_path, raw):
    """A .tir number must be finite: a NaN or infinite coefficient would reach the model (and the result's
    metadata, which is strict JSON) instead of a one-line error."""
    path = _write(tmp_path, f"[VERTICAL]\nFNOMIN = 1000\nVERTICAL_DAMPING = {raw}\n")
    with pytest.raises(InputError) as err:
        read_tir(path)
    assert str(err.value).startswith(f"{path}:3: ") and "VERTICAL_DAMPING" in str(err.value)
    assert "finite" in str(err.value) and "\n" not in str(err.value)


def test_missing_file_and_unknown_unit(tmp_path):
    with pytest.raises(InputError, match="no such"):
        read_tir(tmp_path / "nope.tir")
    path = _write(tmp_path, "[UNITS]\nLENGTH = 'furlong'\n[VERTICAL]\nFNOMIN = 1000\n")
    with pytest.raises(InputError) as err:
        read_tir(path)
    assert f"{path}:2" in str(err.value) and "furlong" in str(err.value)


def test_unsupported_fittyp(tmp_path):
    coeffs = read_tir(BUNDLED)
    coeffs["FITTYP"] = 2.0
    with pytest.raises(InputError, match="FITTYP 2"):
        MagicFormula52(coeffs)
