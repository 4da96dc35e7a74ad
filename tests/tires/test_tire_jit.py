"""The tire kernels' dispatch (lapsim/tires/tire_jit.py): the analytic tires' partial derivatives against central
differences of their own values, the rows' model ids, and the tire classes evaluating through the kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lapsim.tires import tire_jit as T
from lapsim.tires.fiala import FialaTire
from lapsim.tires.friction import FrictionTire
from lapsim.tires.linear import LinearTire

TIRES = {
    "friction-falling-mu": lambda: FrictionTire(1.45, 1.55, -1.5e-4, 700.0, 7.0, 0.1),
    "friction-rising-mu": lambda: FrictionTire(1.45, 1.55, 2e-4, 700.0, 7.0, 0.1),
    "friction-constant-mu": lambda: FrictionTire(1.3, 1.4),
    "fiala-width": lambda: FialaTire(45000.0, 60000.0, 1.6, 1.4, 0.2),
    "fiala": lambda: FialaTire(45000.0, 60000.0, 1.6, 1.4),
    "fiala-equal-mu": lambda: FialaTire(45000.0, 60000.0, 1.5),
    "linear": lambda: LinearTire(45000.0, 60000.0),
}


@pytest.mark.parametrize("name", sorted(TIRES))
def test_partial_derivatives_match_central_differences(name):
    """D[r, q] of tire_point_d against (f(x + h) - f(x - h)) / 2h where x ± h lie on the same smooth piece
    (equal tire_bits), relative to the row's largest partial (the differences' rounding is ~1e-10 of it)."""
    P = T.pack(TIRES[name]())
    rng = np.random.default_rng(7)
    counts = np.zeros(5, np.int64)
    D = np.zeros((3, 4))
    steps = (1e-2, 1e-7, 1e-7, 1e-7)
    checked = 0
    for _ in range(400):
        x = [rng.uniform(50.0, 6000.0), rng.uniform(-0.3, 0.3), rng.uniform(-0.4, 0.4), rng.uniform(-0.05, 0.05)]
        side = float(rng.choice([-1.0, 1.0]))
        f0 = T.tire_point_d(P, *x, side, counts, D)
        assert f0 == T.tire_point(P, *x, side, counts)     # the values bit for bit
        for q, h in enumerate(steps):
            xp, xm = list(x), list(x)
            xp[q] += h
            xm[q] -= h
            if T.tire_bits(P, *xp, side) != T.tire_bits(P, *xm, side):
                continue
            fd = (np.array(T.tire_point(P, *xp, side, counts)) - T.tire_point(P, *xm, side, counts)) / (2 * h)
            scale = max(1.0, np.abs(fd).max(), np.abs(D[:, q]).max())
            assert np.abs(fd - D[:, q]).max() < 2e-6 * scale, (x, q, fd, D[:, q])
            checked += 1
    assert checked > 1000
    assert not counts.any()             # the analytic tires never clip


@pytest.mark.parametrize("name", sorted(TIRES))
def test_classes_evaluate_through_the_kernel(name):
    tire = TIRES[name]()
    P = T.pack(tire)
    assert P[T.MODEL] in (T.TIRE_FRICTION, T.TIRE_FIALA, T.TIRE_LINEAR)
    fz, kappa, alpha = np.array([0.0, -5.0, 800.0, 3000.0]), np.array([0.0, 0.1, -0.05, 0.2]), \
        np.array([0.1, 0.0, 0.07, -0.2])
    fx, fy, mz = tire.forces(fz, kappa, alpha, 0.0, np.array([1.0, -1.0, 1.0, -1.0]))
    counts = np.zeros(5, np.int64)
    for i in range(4):
        assert (fx[i], fy[i], mz[i]) == T.tire_point(P, fz[i], kappa[i], alpha[i], 0.0, 1.0, counts)
    assert fx[0] == fy[0] == mz[0] == 0.0 and fx[1] == fy[1] == 0.0   # an unloaded wheel carries nothing


def test_friction_tire_peaks_in_closed_form():
    """mu(Fz) Fz is the pure-slip peak, reached at the peak slips: Fy(alpha_p) = mu_y Fz; held above Fz*."""
    tire = TIRES["friction-falling-mu"]()
    fz = np.array([300.0, 700.0, 2000.0, 9000.0])
    mu_y = tire.mu_y(fz)
    k, fz0, mu0 = -1.5e-4, 700.0, 1.55
    fz_star = (k * fz0 - mu0) / (2 * k)
    expect = np.where(fz > fz_star, (mu0 + k * (fz_star - fz0)) * fz_star / fz, mu0 + k * (fz - fz0))
    np.testing.assert_allclose(mu_y, expect, rtol=1e-15)
    _, fy, _ = tire.forces(fz, 0.0, math.radians(7.0))
    np.testing.assert_allclose(fy, mu_y * fz, rtol=1e-14)


def test_unknown_tire_has_no_kernel():
    with pytest.raises(TypeError, match="no tire kernel"):
        T.pack(object())


from hypothesis import assume, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_finite = dict(allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(fz=st.floats(-100.0, 2e4, **_finite), kappa=st.floats(-2.0, 2.0, **_finite),
       alpha=st.floats(-1.5, 1.5, **_finite), k=st.sampled_from([-3e-4, -1.5e-4, 0.0, 1e-4]))
def test_friction_forces_stay_inside_the_ellipse(fz, kappa, alpha, k):
    """(Fx/(mu_x Fz))² + (Fy/(mu_y Fz))² <= 1 for any slips; odd in each slip; zero without load."""
    assume(fz <= 0.0 or fz >= 1e-6)        # (subnormal loads: the test's own quotients underflow)
    tire = FrictionTire(1.45, 1.55, k, 700.0, 7.0, 0.1)
    fx, fy, mz = (float(a) for a in tire.forces(fz, kappa, alpha))
    if fz <= 0.0:
        assert fx == fy == mz == 0.0
        return
    mux, muy = float(tire.mu_x(fz)), float(tire.mu_y(fz))
    assert (fx / (mux * fz)) ** 2 + (fy / (muy * fz)) ** 2 <= 1.0 + 1e-12
    fx2, fy2, _ = (float(a) for a in tire.forces(fz, -kappa, -alpha))
    assert fx2 == -fx and fy2 == -fy


@settings(max_examples=300, deadline=None)
@given(fz=st.floats(1.0, 2e4, **_finite), kappa=st.floats(-2.0, 2.0, **_finite),
       alpha=st.floats(-1.6, 1.6, **_finite))
def test_fiala_forces_bounded_by_the_friction(fz, kappa, alpha):
    """|Fx|, |Fy| <= mu_s Fz (the friction of the blend at its highest), Fy has the sign of alpha, Mz restoring."""
    tire = FialaTire(45000.0, 60000.0, 1.6, 1.4, 0.2)
    fx, fy, mz = (float(a) for a in tire.forces(fz, kappa, alpha))
    assert abs(fx) <= 1.6 * fz * (1 + 1e-12) and abs(fy) <= 1.6 * fz * (1 + 1e-12)
    assert fy * alpha >= 0.0 and mz * alpha <= 0.0


def test_slip_stiffness_is_the_kernels_partials():
    """tire_jit.slip_stiffness (classify_limit's slopes): the linear tire's stiffnesses in closed form, and for
    every model the entries ∂F_x/∂κ, ∂F_y/∂α of tire_point_d, broadcast over the inputs' shape."""
    lin = LinearTire(45000.0, 60000.0)
    dfx, dfy = T.slip_stiffness(lin, np.full((2, 3), 1500.0), 0.01, np.linspace(-0.02, 0.02, 3), 0.0, 1.0)
    assert dfx.shape == dfy.shape == (2, 3)
    np.testing.assert_allclose(np.abs(dfy), 45000.0, rtol=1e-12)
    np.testing.assert_allclose(np.abs(dfx), 60000.0, rtol=1e-12)
    counts, D = np.zeros(5, np.int64), np.zeros((3, 4))
    for name in sorted(TIRES):
        tire = TIRES[name]()
        fz, kap, al = np.array([300.0, 1500.0]), np.array([0.02, -0.1]), np.array([0.05, -0.2])
        dfx, dfy = T.slip_stiffness(tire, fz, kap, al, 0.01, np.array([1.0, -1.0]))
        for i, side in enumerate((1.0, -1.0)):
            T.tire_point_d(T.pack(tire), fz[i], kap[i], al[i], 0.01, side, counts, D)
            assert (dfx[i], dfy[i]) == (D[0, 1], D[1, 2])


@pytest.mark.parametrize("name", sorted(TIRES))
def test_partials_at_zero_slip_angle_are_the_limits(name):
    """At α = 0 exactly (sign(α) = 0: the straight-ahead state, the MMD's origin) the partials equal the central
    difference across it; the Fiala tire's ∂F_y/∂α is C_α and its ∂M_z/∂α −(2/3)·w·C_α there (F_y ≈ C_α tan α,
    M_z ≈ −(2/3) w C_α tan α for small α)."""
    tire = TIRES[name]()
    P, counts, D = T.pack(tire), np.zeros(5, np.int64), np.zeros((3, 4))
    h = 1e-7
    for fz, kappa in ((1000.0, 0.0), (2500.0, 0.01)):
        T.tire_point_d(P, fz, kappa, 0.0, 0.0, 1.0, counts, D)
        fd = (np.array(T.tire_point(P, fz, kappa, h, 0.0, 1.0, counts))
              - T.tire_point(P, fz, kappa, -h, 0.0, 1.0, counts)) / (2 * h)
        np.testing.assert_allclose(D[:, 2], fd, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(fd).max()))
    if isinstance(tire, FialaTire):
        T.tire_point_d(P, 1000.0, 0.0, 0.0, 0.0, 1.0, counts, D)
        assert D[1, 2] == pytest.approx(45000.0, rel=1e-15)
        w = 0.2 if name == "fiala-width" else 0.0
        assert D[2, 2] == pytest.approx(-2.0 / 3.0 * w * 45000.0, rel=1e-15, abs=1e-12)
