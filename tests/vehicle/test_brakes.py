"""Brake hydraulic chain (seed 000 eq. 4.39–4.46), its implied balance and the car-file cross-checks."""

import math

import pytest

from lapsim.config.loader import car_from_dict
from lapsim.errors import InputError
from lapsim.vehicle.brakes import balance_front, hydraulic
from longitudinal_cars import closed_raw

CHAIN = {"pedal_ratio": 4.0, "balance_bar_front": 0.55, "master_cylinder_diameter_front": 0.0159,
         "master_cylinder_diameter_rear": 0.0175, "caliper_piston_diameter_front": 0.025,
         "caliper_piston_diameter_rear": 0.022, "caliper_pistons_front": 2, "pad_mu_front": 0.45,
         "pad_mu_rear": 0.42, "rotor_radius_front": 0.095, "rotor_radius_rear": 0.085}


def _area(d):
    return math.pi * d * d / 4


def test_chain_hand_calculation():
    h = hydraulic({**CHAIN, "pedal_force_max": 500.0}, 0.25, 0.25)
    fb = 500.0 * 4.0                                   # (4.39–4.40)
    pf = fb * 0.55 / _area(0.0159)                     # (4.41–4.42)
    pr = fb * 0.45 / _area(0.0175)
    tf = 2 * 0.45 * (2 * pf * 2 * _area(0.025)) * 0.095  # (4.43–4.46), two wheels, two pistons per side
    tr = 2 * 0.42 * (2 * pr * 1 * _area(0.022)) * 0.085
    assert h.torque_max_front == pytest.approx(tf, rel=1e-12)
    assert h.torque_max_rear == pytest.approx(tr, rel=1e-12)
    assert h.balance_front == pytest.approx(tf / (tf + tr), rel=1e-12)


def test_balance_derived_from_chain_and_default():
    car = car_from_dict(closed_raw(brakes=CHAIN))
    assert balance_front(car) == pytest.approx(hydraulic(CHAIN, 0.25, 0.25).balance_front)
    assert balance_front(car_from_dict(closed_raw())) == 0.6


def test_contradicting_balance_is_an_error():
    beta = hydraulic(CHAIN, 0.25, 0.25).balance_front
    car_from_dict(closed_raw(brakes={**CHAIN, "balance_front": round(beta, 3)}))  # agrees: fine
    with pytest.raises(InputError, match="brakes.balance_front.*contradicts"):
        car_from_dict(closed_raw(brakes={**CHAIN, "balance_front": beta + 0.05}))


def test_incomplete_chain_is_an_error():
    bad = dict(CHAIN)
    del bad["pad_mu_rear"]
    with pytest.raises(InputError, match="brakes.pad_mu_rear"):
        car_from_dict(closed_raw(brakes=bad))
    with pytest.raises(InputError, match="brakes.pedal_force_max"):
        car_from_dict(closed_raw(brakes={"pedal_force_max": 400.0}))
    nopr = {k: v for k, v in CHAIN.items() if k != "pedal_ratio"}
    with pytest.raises(InputError, match="brakes.pedal_ratio"):
        car_from_dict(closed_raw(brakes={**nopr, "pedal_force_max": 400.0}))


def test_launch_rpm_above_rev_limit_is_an_error():
    with pytest.raises(InputError, match="powertrain.launch_rpm"):
        car_from_dict(closed_raw(launch_rpm=2e5))
