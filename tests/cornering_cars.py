"""Test cars for the steady-state cornering tests, built in Python with ``car_from_dict``."""

from __future__ import annotations

import copy

from lapsim.config.loader import car_from_dict


def closed_form_dict(mu=1.4, cl_a=0.0, drive="rear", layout="per_wheel", motors=None, **extra) -> dict:
    """The issue's closed-form car: no load transfer (cg 0.01 m, unsprung 0), friction tires with no load
    sensitivity and a 0.3° peak slip, no aero drag, no rolling resistance."""
    n_driven = 4 if drive == "all" else 2
    if motors is None:
        motors = {"per_wheel": n_driven, "per_axle": n_driven // 2, "central": 1}[layout]
    d = {
        "name": "closed-form",
        "mass": {"total": 250.0, "front_fraction": 0.47, "cg_height": 0.01},
        "geometry": {"wheelbase": 1.55, "track_front": 1.2, "track_rear": 1.2},
        "aero": {"cl_a": cl_a, "cd_a": 0.0, "balance_front": 0.47},
        "suspension": {"roll_stiffness_front": 3.0e4, "roll_stiffness_rear": 3.0e4},
        "tires": {"model": "friction", "mu_x": mu, "mu_y": mu, "load_sensitivity": 0.0, "radius": 0.23,
                  "peak_slip_angle_deg": 0.3, "peak_slip_ratio": 0.02, "rolling_resistance": 0.0},
        "powertrain": {"kind": "electric", "drive": drive, "layout": layout, "motors": motors,
                       "rpm": [0.0, 20000.0], "torque": [30.0, 30.0], "final_drive": 12.0},
    }
    return merge(d, extra)


def realistic_dict(**extra) -> dict:
    """A realistic FS car with friction tires (load-sensitive) and real CG height."""
    d = closed_form_dict()
    d["name"] = "realistic"
    d["mass"] = {"total": 280.0, "front_fraction": 0.47, "cg_height": 0.28, "unsprung_front": 9.0,
                 "unsprung_rear": 10.0}
    d["tires"].update(load_sensitivity=-0.0002, reference_load=700.0, peak_slip_angle_deg=7.0,
                      peak_slip_ratio=0.1, rolling_resistance=0.015)
    d["aero"] = {"cl_a": 2.5, "cd_a": 1.2, "balance_front": 0.45}
    d["suspension"] = {"roll_stiffness_front": 3.0e4, "roll_stiffness_rear": 2.6e4, "roll_center_front": 0.03,
                       "roll_center_rear": 0.05}
    return merge(d, extra)


def mf_dict(**extra) -> dict:
    """A symmetric FS car on the bundled generic MF 5.2 tire."""
    d = realistic_dict()
    d["name"] = "mf-car"
    d["tires"] = {"model": "magic_formula", "tir": "fsae_10in_generic", "rolling_resistance": 0.015}
    d["suspension"].update(camber_front_deg=-1.5, camber_rear_deg=-1.0)
    return merge(d, extra)


def merge(base: dict, extra: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in extra.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


def car(d: dict):
    return car_from_dict(d)
