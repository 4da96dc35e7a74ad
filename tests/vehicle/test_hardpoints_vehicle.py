"""The values the hardpoints derive replace the typed constants in the vehicle model (docs/kinematics.md, "In the
vehicle model"): load transfer, steady state, the transient model; the refusal of a typed key beside the hardpoints
that derive it; the bundled hardpoint sets against their base cars' typed constants."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.config.loader import load_car
from lapsim.config.toml import read_toml
from lapsim.errors import InputError
from lapsim.vehicle.kinematics import car_kinematics
from lapsim.vehicle.loads import load_model
from lapsim.vehicle.mass import mass_properties
from lapsim.vehicle.suspension import axle_rates

REPO = Path(__file__).resolve().parents[2]
HARDPOINTS = REPO / "tests" / "data" / "hardpoints-fs.toml"
DERIVED = ("roll_center", "roll_camber", "motion_ratio", "arb_motion_ratio")


def _fst05e_lines(drop_axles=("front", "rear")):
    """fst05e's lines less the typed keys that hardpoints of ``drop_axles`` derive."""
    return [ln for ln in (REPO / "cars" / "fst05e.toml").read_text().splitlines()
            if not any(ln.startswith(f"{k}_{a}") for k in DERIVED for a in drop_axles)]


def _write(tmp_path, lines, extra="", name="car.toml") -> Path:
    i = lines.index("[tires]")
    path = tmp_path / name
    path.write_text("\n".join(lines[:i] + [extra] + lines[i:]) + "\n")
    return path


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """(fst05e with the FS-like hardpoints of tests/data, its typed twin: the derived values typed, no hardpoints)."""
    tmp = tmp_path_factory.mktemp("hp")
    car = load_car(_write(tmp, _fst05e_lines(), HARDPOINTS.read_text()))
    static = car_kinematics(car, np.zeros(0))
    typed = [f"roll_center_{a} = {static[a]['static']['roll_center_m']!r}" for a in ("front", "rear")]
    typed += [f"roll_camber_{a} = {static[a]['static']['roll_camber_deg_per_deg']!r}" for a in ("front", "rear")]
    typed += [f"motion_ratio_{a} = {static[a]['static']['motion_ratio']!r}" for a in ("front", "rear")]
    typed += [f"arb_motion_ratio_front = {static['front']['static']['arb_motion_ratio']!r}"]
    lines = _fst05e_lines()
    i = lines.index("[suspension]") + 1
    twin = load_car(_write(tmp, lines[:i] + typed + lines[i:], name="twin.toml"))
    return car, twin, static


def test_the_derived_values_are_the_vehicle_models(pair):
    car, twin, static = pair
    s = car.suspension
    for axle in ("front", "rear"):
        st = static[axle]["static"]
        assert getattr(s, f"roll_center_{axle}") == st["roll_center_m"]
        assert getattr(s, f"roll_camber_{axle}") == st["roll_camber_deg_per_deg"]
        assert getattr(s, f"motion_ratio_{axle}") == st["motion_ratio"]
        # the derived values differ from fst05e's typed ones, so the test can tell them apart
        assert abs(st["roll_center_m"] - load_car("fst05e").suspension.__dict__[f"roll_center_{axle}"]) > 1e-3
    assert s.arb_motion_ratio_front == static["front"]["static"]["arb_motion_ratio"]
    assert s.arb_motion_ratio_rear is None  # the rear table has no drop link: the bar takes the spring's ratio
    # the resolved parameters keep the file's (the typed defaults; a car rebuilt from them is the same car)
    assert car.params["suspension"]["roll_center_front"] == 0.0
    assert car.params["suspension"]["motion_ratio_front"] is None
    for axle in ("front", "rear"):
        a, b = axle_rates(car, axle), axle_rates(twin, axle)
        assert a.wheel_rate == pytest.approx(b.wheel_rate, rel=1e-15)
        assert a.arb_wheel_rate == pytest.approx(b.arb_wheel_rate, rel=1e-15)


def test_load_transfer_uses_the_derived_roll_centres(pair):
    """ΔF_f·t_f + ΔF_r·t_r = m·ay·h (closure), and the geometric part of each axle's transfer is m_s,axle·ay·z_RC
    with the derived roll-centre height z_RC: ΔF_f·t_f − K_f·φ_f − 2·m_uf·ay·h_uf = m_sf·ay·z_f."""
    car, twin, static = pair
    lm, mp = load_model(car), mass_properties(car)
    dff, dfr = lm.c_ay[1], lm.c_ay[3]  # right wheels' gain per unit ay (left turn)
    tf, tr = car.geometry.track_front, car.geometry.track_rear
    assert dff * tf + dfr * tr == pytest.approx(mp.m * mp.h, rel=1e-12)
    zf, zr = (static[a]["static"]["roll_center_m"] for a in ("front", "rear"))
    kf, kr = axle_rates(car, "front").roll_stiffness, axle_rates(car, "rear").roll_stiffness
    geo_f = dff * tf - kf * lm.roll_front_per_ay - 2 * mp.m_uf * mp.h_uf
    geo_r = dfr * tr - kr * lm.roll_rear_per_ay - 2 * mp.m_ur * mp.h_ur
    assert geo_f == pytest.approx(mp.m_sf * zf, rel=1e-9)
    assert geo_r == pytest.approx(mp.m_sr * zr, rel=1e-9)
    # and the moment about the derived roll axis drives the roll: (K_f + K_r)·φ = m_sf(h_s − z_f) + m_sr(h_s − z_r)
    # (the chassis spring in series shares it between the axles)
    assert kf * lm.roll_front_per_ay + kr * lm.roll_rear_per_ay == pytest.approx(
        mp.m_sf * (mp.h_s - zf) + mp.m_sr * (mp.h_s - zr), rel=1e-12)
    tw = load_model(twin)
    for a, b in ((lm.c_ay, tw.c_ay), (lm.c0, tw.c0), (lm.c_v2, tw.c_v2), (lm.c_ax, tw.c_ax)):
        assert np.allclose(a, b, rtol=1e-14, atol=0)


def test_steady_state_and_transient_models_take_the_derived_values(pair):
    from lapsim.solvers.steady_state import trim
    from lapsim.transient.model import build_vehicle

    car, twin, static = pair
    a = trim(car, np.array([10.0, 10.0]), 15.0, direction=np.array([1, -1]))
    b = trim(twin, 10.0, 15.0)
    assert a.converged.all() and b.converged.all()
    fz_a, fz_b = a.channels["fz"], b.channels["fz"]
    assert np.allclose(fz_a[0], fz_b, rtol=1e-9)
    # left/right symmetric hardpoints: the right turn is the mirror image of the left (FL ↔ FR, RL ↔ RR)
    assert np.allclose(fz_a[1], fz_a[0][[1, 0, 3, 2]], rtol=1e-9)
    assert a.delta[1] == pytest.approx(-a.delta[0], rel=1e-9)
    assert a.beta[1] == pytest.approx(-a.beta[0], rel=1e-9)
    rc = build_vehicle(car).roll_camber.ravel()
    k = [static[ax]["static"]["roll_camber_deg_per_deg"] for ax in ("front", "rear")]
    assert np.allclose(rc, [k[0], k[0], k[1], k[1]], rtol=1e-15)


def test_a_typed_key_beside_the_hardpoints_that_derive_it_is_refused(tmp_path, capsys):
    from lapsim.cli.main import main

    lines = _fst05e_lines(drop_axles=("rear",))  # fst05e's roll_center_front = 0.03 and motion_ratio_front stay
    path = _write(tmp_path, lines, HARDPOINTS.read_text())
    with pytest.raises(InputError) as err:
        load_car(path)
    text = str(err.value)
    assert "suspension.roll_center_front" in text and "[suspension.front.hardpoints]" in text and "\n" not in text
    with pytest.raises(SystemExit) as exc:
        main(["check", str(path)])
    out = capsys.readouterr()
    assert exc.value.code == 2 and out.err.count("\n") == 1 and "suspension.roll_center_front" in out.err
    # an override of a derived key is refused the same way
    ok = _write(tmp_path, _fst05e_lines(), HARDPOINTS.read_text())
    with pytest.raises(InputError, match=r"suspension\.roll_camber_rear: given with \[suspension\.rear\.hardpoints\]"):
        load_car(ok, ["suspension.roll_camber_rear=0.5"])
    # a typed key the hardpoints do not derive stays: no drop link at the rear, arb_motion_ratio_rear applies
    car = load_car(ok, ["suspension.arb_motion_ratio_rear=0.9"])
    assert car.suspension.arb_motion_ratio_rear == 0.9


def test_check_marks_the_derived_values(tmp_path, capsys, pair):
    from lapsim.cli.main import main

    car, _, static = pair
    path = _write(tmp_path, _fst05e_lines(), HARDPOINTS.read_text())
    with pytest.raises(SystemExit) as exc:
        main(["check", str(path)])
    out = capsys.readouterr().out
    assert exc.value.code == 0
    marked = [ln.split("=")[0].strip() for ln in out.splitlines() if ln.endswith("from hardpoints")]
    assert sorted(marked) == sorted(f"suspension.{k}_{a}" for a in ("front", "rear") for k in DERIVED
                                    if not (a == "rear" and k == "arb_motion_ratio"))  # no rear drop link
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("suspension.roll_center_front ="))
    assert float(line.split("=")[1].split()[0]) == pytest.approx(static["front"]["static"]["roll_center_m"],
                                                                 rel=1e-5)
    with pytest.raises(SystemExit):
        main(["check", "fst05e"])
    assert "from hardpoints" not in capsys.readouterr().out


# ---- the bundled hardpoint sets (validation/fit_hardpoints.py) -----------------------------------------------

#: stated tolerances of the bundled sets' derived values against the base cars' typed ones (the fit is exact to
#: 1e-9; the points are written to 1 µm)
TOL = {"roll_center": 1e-5, "roll_camber": 1e-4, "motion_ratio": 1e-4, "arb_motion_ratio": 1e-4}  # m, -, -, -


@pytest.mark.parametrize("name", ["fst05e", "fsae-combustion"])
def test_bundled_hardpoint_sets_reproduce_the_typed_constants(name):
    base, hp = load_car(name), load_car(f"{name}-hardpoints")
    for axle in ("front", "rear"):
        for key, tol in TOL.items():
            typed = getattr(base.suspension, f"{key}_{axle}")
            if key == "arb_motion_ratio" and typed is None:
                typed = getattr(base.suspension, f"motion_ratio_{axle}")
            assert getattr(hp.suspension, f"{key}_{axle}") == pytest.approx(typed, abs=tol), (axle, key)
    # the same car otherwise: the raw files agree but for the name, description and the replaced lines/tables
    a, b = read_toml(REPO / "cars" / f"{name}.toml"), read_toml(REPO / "cars" / f"{name}-hardpoints.toml")
    for raw in (a, b):
        raw.pop("name"), raw.pop("description")
        s = raw["suspension"]
        for key in [k for k in s if k in ("front", "rear") or k.rsplit("_", 1)[0] in DERIVED]:
            del s[key]
    assert a == b, f"cars/{name}-hardpoints.toml has drifted from cars/{name}.toml: rerun validation/fit_hardpoints.py"
    la, lb = load_model(base), load_model(hp)
    assert np.allclose(la.c_ay, lb.c_ay, rtol=1e-5) and np.array_equal(la.c0, lb.c0)
    assert "ESTIMATED" in (REPO / "cars" / f"{name}-hardpoints.toml").read_text()


def test_sweep_variants_of_a_hardpoint_car(tmp_path):
    """A sweep's variant builder: a variant that leaves the hardpoints alone gets the same derived values (cached
    solve); one that moves a hardpoint gets its own; one that assigns a derived key is refused."""
    from lapsim.config.loader import variant_builder

    path = _write(tmp_path, _fst05e_lines(), HARDPOINTS.read_text())
    base = load_car(path)
    build = variant_builder(read_toml(path), source=path)
    a = build({"aero.cl_a": 3.0})
    assert a.suspension.roll_center_front == base.suspension.roll_center_front
    assert a.suspension.motion_ratio_rear == base.suspension.motion_ratio_rear
    b = build({"suspension.front.hardpoints.upper_front": [150.0, 250.0, 300.0]})
    assert b.suspension.roll_center_front != base.suspension.roll_center_front
    assert b.suspension.roll_center_rear == base.suspension.roll_center_rear
    assert b.sha256() != base.sha256()
    with pytest.raises(InputError, match=r"suspension\.roll_center_front: given with"):
        build({"suspension.roll_center_front": 0.04})


@settings(max_examples=12, deadline=None)
@given(dz=st.lists(st.floats(-15.0, 15.0), min_size=4, max_size=4))
def test_perturbed_hardpoints_close_the_load_transfer(tmp_path_factory, dz):
    """Any geometry near the FS-like one: the car's roll centres are the kinematic ones and the lateral transfer
    closes, ΔF_f·t_f + ΔF_r·t_r = m·ay·h, with the geometric part m_s,axle·z_RC per axle."""
    raw = read_toml(_write(tmp_path_factory.mktemp("p"), _fst05e_lines(), HARDPOINTS.read_text()))
    hp = raw["suspension"]["front"]["hardpoints"]
    for key, d in zip(("lower_front", "lower_rear", "upper_front", "upper_rear"), dz):
        hp[key] = [hp[key][0], hp[key][1], hp[key][2] + d]
    from lapsim.config.loader import car_from_dict

    car = car_from_dict(raw)
    static = car_kinematics(car, np.zeros(0))["front"]["static"]
    assert car.suspension.roll_center_front == static["roll_center_m"]
    lm, mp = load_model(car), mass_properties(car)
    tf, tr = car.geometry.track_front, car.geometry.track_rear
    assert lm.c_ay[1] * tf + lm.c_ay[3] * tr == pytest.approx(mp.m * mp.h, rel=1e-12)
    kf = axle_rates(car, "front").roll_stiffness
    geo_f = lm.c_ay[1] * tf - kf * lm.roll_front_per_ay - 2 * mp.m_uf * mp.h_uf
    assert geo_f == pytest.approx(mp.m_sf * static["roll_center_m"], rel=1e-9, abs=1e-9)
