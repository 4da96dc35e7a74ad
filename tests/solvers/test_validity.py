"""A steady-state limit outside the model's validity is a solver failure, never a result (issue 17).

Bounds (lapsim.solvers.steady_state.validity_errors, docs/physics-cornering.md "Validity of the limit state"):
body slip within BETA_VALID of the kinematic one, every loaded wheel's slip angle within ALPHA_VALID and its
tire's fitted range (ALPMIN/ALPMAX), slip ratio within KAPPA_VALID and KPUMIN/KPUMAX, and (the GGV's lateral
limit) no lifted wheel."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.errors import SolverError
from lapsim.events import run_event
from lapsim.solvers import steady_state as ss

ROOT = Path(__file__).resolve().parents[2]


def test_sideways_trim_on_a_gripless_tire_is_a_solver_error():
    """With lambda_mu_y = 1e-4 the only 'trim' left is the car sliding sideways on its longitudinal forces
    (β ≈ 92°, α ≈ −95°: 8.836 s before); that is not a state of the model."""
    car = load_car("fst05e", ["tires.lambda_mu_y=0.0001"])
    with pytest.raises(SolverError, match="outside the model's validity.*body slip"):
        run_event("skidpad", car)


def test_cli_reports_the_invalid_state_in_one_line_exit_1():
    proc = subprocess.run([sys.executable, "-m", "lapsim.cli.main", "run", "skidpad", "fst05e", "--set",
                           "tires.lambda_mu_y=0.0001", "--no-write"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 1
    err = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("error:") and "slip angle α_fl" in err[0], proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""


def _model():
    return ss.CorneringModel(load_car("fst05e"))


def test_bounds_of_each_kind():
    m = _model()
    v, c = np.array([10.0]), np.array([1 / 9.125])
    k = m.n_unknowns
    fz = np.full((1, 4), 600.0)
    ok = {"alpha": np.radians([[5.0, 5.0, 4.0, 4.0]]), "fz": fz}
    x = np.zeros((1, k))
    x[0, 1] = math.asin(m.b / 9.125)          # the kinematic body slip: valid however large
    assert ss.validity_errors(m, v, c, x, ch=ok) == [None]
    # body slip 30° beyond the kinematic one
    xb = x.copy()
    xb[0, 1] += math.radians(30.0)
    assert "body slip" in ss.validity_errors(m, v, c, xb, ch=ok)[0]
    # a slip angle beyond the .tir's ALPMAX = 0.35 rad (20.05°), below the physical 25°
    a_max = m.tire_f.slip_range()[0]
    assert a_max == pytest.approx(0.35)
    bad = {"alpha": np.array([[a_max * 1.01, 0.0, 0.0, 0.0]]), "fz": fz}
    assert "slip angle α_fl" in ss.validity_errors(m, v, c, x, ch=bad)[0]
    edge = {"alpha": np.array([[a_max, 0.0, 0.0, 0.0]]), "fz": fz}
    assert ss.validity_errors(m, v, c, x, ch=edge) == [None]
    # an unloaded wheel's slip angle does not count; its lift does (unless allowed)
    lift = {"alpha": np.array([[1.0, 0.0, 0.0, 0.0]]), "fz": np.array([[-5.0, 600.0, 600.0, 600.0]])}
    why = ss.validity_errors(m, v, c, x, ch=lift)[0]
    assert "FL has lifted" in why and "α_fl" not in why
    assert ss.validity_errors(m, v, c, x, ch=lift, allow_lift=True) == [None]
    # a driven wheel's slip ratio beyond KPUMAX = 1
    xk = x.copy()
    xk[0, 2] = 1.2
    assert "slip ratio κ_rl" in ss.validity_errors(m, v, c, xk, ch=ok)[0]


def test_physical_bound_applies_to_tires_without_a_fitted_range():
    from cornering_cars import car, closed_form_dict

    m = ss.CorneringModel(car(closed_form_dict()))
    assert m.tire_f.slip_range()[0] == math.inf
    v, c = np.array([10.0]), np.array([0.1])
    x = np.zeros((1, m.n_unknowns))
    x[0, 1] = math.asin(m.b * 0.1)
    fz = np.full((1, 4), 600.0)
    inside = {"alpha": np.radians([[24.0, 0.0, 0.0, 0.0]]), "fz": fz}
    outside = {"alpha": np.radians([[0.0, 0.0, 0.0, -26.0]]), "fz": fz}
    assert ss.validity_errors(m, v, c, x, ch=inside) == [None]
    assert "α_rr = -26.0°" in ss.validity_errors(m, v, c, x, ch=outside)[0]


@pytest.mark.parametrize("name", ["fst05e", "fsae-combustion", "losi-5t"])
def test_bundled_limits_are_well_inside_the_bounds(name):
    """Margins: every bundled car's skid-pad and GGV limit states (R ≥ 3 m, the long-wheelbase variant too)."""
    for ov in ([], ["geometry.wheelbase=3.6"]):
        m = ss.CorneringModel(load_car(name, ov))
        r = ss.lateral_limit(m, np.linspace(4.0, 30.0, 12), detail=True)
        beta_kin = np.arcsin(np.clip(r.c * m.b, -1, 1))
        assert np.max(np.abs(r.x[:, 1] - beta_kin)) < 0.5 * ss.BETA_VALID
        assert np.max(np.abs(r.channels["alpha"])) < 0.7 * ss.ALPHA_VALID
        assert np.min(r.channels["fz"]) > 0
