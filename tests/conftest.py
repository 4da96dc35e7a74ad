"""Shared test fixtures: small car dicts built in Python (no files), and a CLI runner."""

from __future__ import annotations

import copy
import importlib.util
from pathlib import Path


def _pin_fp_environment():
    """The golden results' floating-point environment (tests/golden/fpenv.py), set before anything imports numpy."""
    spec = importlib.util.spec_from_file_location("_golden_fpenv", Path(__file__).resolve().parent / "golden" / "fpenv.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.pin()


_pin_fp_environment()

import pytest  # noqa: E402

BASE_CAR = {
    "name": "testcar",
    "mass": {"total": 250.0, "front_fraction": 0.47, "cg_height": 0.30,
             "unsprung_front": 8.0, "unsprung_rear": 9.0, "unsprung_cg_height": 0.23},
    "geometry": {"wheelbase": 1.55, "track_front": 1.22, "track_rear": 1.18},
    "aero": {"cl_a": 3.0, "cd_a": 1.2, "balance_front": 0.45, "drag_height": 0.45},
    "suspension": {"roll_stiffness_front": 40000.0, "roll_stiffness_rear": 30000.0,
                   "roll_center_front": 0.03, "roll_center_rear": 0.05},
    "tires": {"model": "friction", "mu_x": 1.5, "mu_y": 1.5, "radius": 0.228},
    "powertrain": {"drive": "rear", "rpm": [0.0, 10000.0], "torque": [100.0, 100.0], "final_drive": 4.0},
}


def car_dict(**changes):
    """A deep copy of BASE_CAR with ``table={...}`` updates merged in (``table=None`` removes the table,
    ``key: None`` removes the key)."""
    d = copy.deepcopy(BASE_CAR)
    for table, values in changes.items():
        if values is None:
            d.pop(table, None)
        elif isinstance(values, dict) and isinstance(d.get(table), dict):
            d[table].update(values)
            for key in [k for k, v in values.items() if v is None]:
                del d[table][key]
        else:
            d[table] = values
    return d


def make_car(**changes):
    from lapsim.config.loader import car_from_dict

    return car_from_dict(car_dict(**changes))


@pytest.fixture
def runner():
    from click.testing import CliRunner

    return CliRunner()


_CHILDREN: list = []


def pytest_collection_finish(session):
    """The golden LAPSIM_JIT=0 run (a child process, ~1 min of CPU) starts as soon as it is selected, so it runs
    on the second core beside the rest of the suite; its test collects the result."""
    for item in session.items:
        if item.name == "test_interpreted_kernels_give_the_compiled_numbers":
            _CHILDREN.append(item.module.start_interpreted_run())
            break


def pytest_sessionfinish(session):
    """An interrupted session leaves no LAPSIM_JIT=0 child running."""
    for proc in _CHILDREN:
        if proc.poll() is None:
            proc.kill()
