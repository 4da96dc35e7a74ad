"""FrictionTire: closed-form peaks, load-sensitivity limit, monotonic slip curve, friction ellipse, factory."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.errors import InputError
from lapsim.tires import FrictionTire, tire_from_spec


def test_peaks_exact_without_load_sensitivity():
    tire = FrictionTire(mu_x=1.4, mu_y=1.6, peak_slip_angle_deg=8.0, peak_slip_ratio=0.1)
    fz = np.array([200.0, 700.0, 1500.0])
    fx, fy, mz = tire.forces(fz, 0.1, 0.0)
    np.testing.assert_array_equal(fx, 1.4 * fz)
    np.testing.assert_array_equal(fy, 0.0)
    np.testing.assert_array_equal(mz, 0.0)
    fx, fy, _ = tire.forces(fz, 0.0, math.radians(8.0))
    np.testing.assert_allclose(fy, 1.6 * fz, rtol=1e-15)
    np.testing.assert_array_equal(tire.mu_x(fz), 1.4)
    np.testing.assert_array_equal(tire.mu_y(fz), 1.6)
    # beyond the peak it stays at the peak
    fx, fy, _ = tire.forces(fz, -0.5, math.radians(-30))
    np.testing.assert_allclose(np.hypot(fx / (1.4 * fz), fy / (1.6 * fz)), 1.0, rtol=1e-14)
    fx, _, _ = tire.forces(fz, 0.7, 0.0)
    np.testing.assert_array_equal(fx, 1.4 * fz)


def test_peak_slips_and_stiffness():
    tire = FrictionTire(mu_x=1.5, mu_y=1.5, peak_slip_angle_deg=10.0, peak_slip_ratio=0.12)
    assert tire.peak_slip_angle(800.0) == pytest.approx(math.radians(10.0))
    assert tire.peak_slip_ratio(800.0) == pytest.approx(0.12)
    # stiffness = f'(0) * mu Fz / slip_p with f'(0) = 1.5, and equals a central difference
    cy = tire.cornering_stiffness(800.0)
    assert cy == pytest.approx(1.5 * 1.5 * 800.0 / math.radians(10.0))
    h = 1e-6
    fd = (tire.forces(800.0, 0.0, h)[1] - tire.forces(800.0, 0.0, -h)[1]) / (2 * h)
    assert fd == pytest.approx(cy, rel=1e-9)
    cx = tire.longitudinal_stiffness(800.0)
    fd = (tire.forces(800.0, h, 0.0)[0] - tire.forces(800.0, -h, 0.0)[0]) / (2 * h)
    assert fd == pytest.approx(cx, rel=1e-9)


def test_load_sensitivity_linear_then_held():
    mu0, k, fz0 = 1.7, -2.0e-4, 1000.0
    tire = FrictionTire(mu_x=mu0, mu_y=mu0, load_sensitivity=k, reference_load=fz0)
    fz_star = (k * fz0 - mu0) / (2 * k)  # 4750 N
    assert fz_star == pytest.approx(4750.0)
    below = np.array([100.0, 600.0, 1000.0, 3000.0, fz_star])
    np.testing.assert_allclose(tire.mu_y(below), mu0 + k * (below - fz0))
    p_star = (mu0 + k * (fz_star - fz0)) * fz_star
    above = np.array([5000.0, 1e4, 1e6])
    np.testing.assert_allclose(tire.mu_y(above) * above, p_star)
    assert np.all(tire.mu_y(above) > 0)


@settings(max_examples=60, deadline=None)
@given(mu0=st.floats(0.3, 2.5), k=st.floats(-1e-3, 1e-3), fz0=st.floats(200, 3000))
def test_peak_force_never_decreases_and_mu_never_negative(mu0, k, fz0):
    tire = FrictionTire(mu_x=mu0, mu_y=mu0, load_sensitivity=k, reference_load=fz0)
    fz = np.linspace(0.0, 2e4, 4001)
    mu = tire.mu_x(fz)
    assert np.all(mu >= 0.0)
    peak = mu * fz
    assert np.all(np.diff(peak) >= -1e-9 * np.max(peak))


@settings(max_examples=50, deadline=None)
@given(mu=st.floats(0.5, 2.0), slip_p=st.floats(0.02, 0.3))
def test_slip_curve_monotonic_and_continuous(mu, slip_p):
    tire = FrictionTire(mu_x=mu, mu_y=mu, peak_slip_ratio=slip_p)
    kappa = np.linspace(-1.0, 1.0, 2001)
    fx = tire.forces(1000.0, kappa, 0.0)[0]
    assert np.all(np.diff(fx) >= 0.0)
    assert np.max(np.abs(fx)) == pytest.approx(mu * 1000.0, rel=1e-12)
    np.testing.assert_allclose(fx, -fx[::-1], atol=1e-9)  # odd


def test_friction_ellipse_and_pure_slip_recovered():
    tire = FrictionTire(mu_x=1.3, mu_y=1.6, peak_slip_angle_deg=9.0, peak_slip_ratio=0.11)
    fz = 900.0
    # pure slip from the combined call
    kappa = np.linspace(-0.3, 0.3, 61)
    s = kappa / 0.11
    f = np.where(np.abs(s) <= 1, 1.5 * s - 0.5 * s**3, np.sign(s))
    np.testing.assert_allclose(tire.forces(fz, kappa, 0.0)[0], 1.3 * fz * f, rtol=1e-13, atol=1e-10)
    # on the limit: ellipse
    theta = np.linspace(0, 2 * np.pi, 37)
    fx, fy, _ = tire.forces(fz, 0.2 * np.cos(theta), math.radians(20) * np.sin(theta))
    np.testing.assert_allclose((fx / (1.3 * fz)) ** 2 + (fy / (1.6 * fz)) ** 2, 1.0, rtol=1e-12)
    # inside the limit: strictly inside
    fx, fy, _ = tire.forces(fz, 0.05, math.radians(4.0))
    assert (fx / (1.3 * fz)) ** 2 + (fy / (1.6 * fz)) ** 2 < 1.0
    assert fx > 0 and fy > 0


def test_unloaded_and_broadcasting():
    tire = FrictionTire(mu_x=1.5, mu_y=1.5, load_sensitivity=-1e-4)
    fx, fy, mz = tire.forces(np.array([-100.0, 0.0]), 0.1, 0.1)
    np.testing.assert_array_equal(fx, 0.0)
    np.testing.assert_array_equal(fy, 0.0)
    fz = np.linspace(100, 2000, 5)[:, None]
    alpha = np.linspace(-0.2, 0.2, 7)[None, :]
    fx, fy, mz = tire.forces(fz, 0.02, alpha, 0.01, -1)
    assert fx.shape == fy.shape == mz.shape == (5, 7)
    for i in range(5):
        for j in range(7):
            one = tire.forces(float(fz[i, 0]), 0.02, float(alpha[0, j]))
            assert one[1] == pytest.approx(fy[i, j], rel=1e-14, abs=1e-12)
    assert tire.mu_y(fz, np.zeros((1, 3))).shape == (5, 3)
    assert tire.cornering_stiffness(fz).shape == (5, 1)


def test_bad_parameters():
    with pytest.raises(InputError, match="mu_x"):
        FrictionTire(mu_x=-1.0, mu_y=1.0)
    with pytest.raises(InputError, match="peak_slip_ratio"):
        FrictionTire(mu_x=1.0, mu_y=1.0, peak_slip_ratio=0.0)


@dataclass
class Spec:
    model: str = "friction"
    tir: Path | None = None
    radius: float | None = 0.2
    rolling_resistance: float | None = 0.015
    wheel_inertia: float | None = 0.3
    vertical_stiffness: float | None = None
    mu_x: float | None = 1.5
    mu_y: float | None = 1.6
    load_sensitivity: float | None = 0.0
    reference_load: float | None = 1000.0
    peak_slip_angle_deg: float | None = 9.0
    peak_slip_ratio: float | None = 0.12
    cornering_stiffness: float | None = None
    longitudinal_stiffness: float | None = None
    mu_static: float | None = None
    mu_sliding: float | None = None
    lambda_mu_x: float = 1.0
    lambda_mu_y: float = 1.0


def test_factory_friction():
    tire = tire_from_spec(Spec())
    assert isinstance(tire, FrictionTire)
    assert tire.unloaded_radius == 0.2
    assert tire.wheel_inertia == 0.3
    assert tire.rolling_resistance == 0.015
    assert tire.vertical_stiffness is None
    assert tire.mu_y(500.0) == 1.6
    assert tire.peak_slip_angle(500.0) == pytest.approx(math.radians(9.0))


def test_factory_errors():
    with pytest.raises(InputError, match="unknown tire model"):
        tire_from_spec(Spec(model="pacejka"))
    with pytest.raises(InputError, match="mu_x"):
        tire_from_spec(Spec(mu_x=None))
    with pytest.raises(InputError, match="fiala"):
        tire_from_spec(Spec(model="fiala"))


def test_factory_fiala_and_magic_formula_cache():
    from lapsim.tires import FialaTire, MagicFormula52
    from lapsim.tires.factory import clear_cache

    fiala = tire_from_spec(Spec(model="fiala", cornering_stiffness=3e4, longitudinal_stiffness=4e4,
                                mu_static=1.5, mu_sliding=1.3))
    assert isinstance(fiala, FialaTire) and fiala.mu_k == 1.3 and fiala.unloaded_radius == 0.2
    tir = Path(__file__).resolve().parents[2] / "tires" / "fsae_10in_generic.tir"
    clear_cache()
    a = tire_from_spec(Spec(model="magic_formula", tir=tir, radius=None))
    b = tire_from_spec(Spec(model="magic_formula", tir=tir, radius=None))
    c = tire_from_spec(Spec(model="magic_formula", tir=tir, radius=None, lambda_mu_y=0.9))
    assert isinstance(a, MagicFormula52) and a is b and c is not a
    assert a.unloaded_radius == 0.228 and a.vertical_stiffness == 110000.0
    assert c.mu_y(1000.0) == pytest.approx(0.9 * a.mu_y(1000.0))
    with pytest.raises(InputError, match="no such"):
        tire_from_spec(Spec(model="magic_formula", tir=tir.with_name("missing.tir")))


def test_factory_magic_formula_cache_by_file(tmp_path):
    """The cache identifies the file (a link and a relative spelling share the tire; a copy or an edit does not)."""
    import os
    import shutil

    from lapsim.tires.factory import clear_cache

    tir = Path(__file__).resolve().parents[2] / "tires" / "fsae_10in_generic.tir"
    copy = tmp_path / "copy.tir"
    shutil.copyfile(tir, copy)
    link = tmp_path / "link.tir"
    link.symlink_to(copy)
    clear_cache()
    a = tire_from_spec(Spec(model="magic_formula", tir=copy, radius=None))
    assert tire_from_spec(Spec(model="magic_formula", tir=link, radius=None)) is a
    assert tire_from_spec(Spec(model="magic_formula", tir=Path(os.path.relpath(copy)), radius=None)) is a
    assert tire_from_spec(Spec(model="magic_formula", tir=tir, radius=None)) is not a
    st = copy.stat()
    os.utime(copy, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))
    b = tire_from_spec(Spec(model="magic_formula", tir=link, radius=None))
    assert b is not a and b.mu_y(1000.0) == a.mu_y(1000.0)
