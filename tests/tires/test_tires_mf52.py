"""Magic Formula 5.2 / PAC2002: hand-computed reference values, symmetry, stiffness, peaks, combined slip,
mirroring, clipping, vectorisation, and the bundled generic FSAE tire."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.tires import clips
from lapsim.tires.mf52 import MagicFormula52
from lapsim.tires.tir import read_tir

ROOT = Path(__file__).resolve().parents[2]
BUNDLED = ROOT / "tires" / "fsae_10in_generic.tir"
NON_SI = ROOT / "tests" / "data" / "fsae_10in_generic_mm_kN_deg.tir"

#: shift / asymmetry coefficients; zeroing them makes Fx, Fy, Mz odd in their slips
SHIFT_KEYS = ("PHX1", "PHX2", "PVX1", "PVX2", "PEX4", "PHY1", "PHY2", "PHY3", "PVY1", "PVY2", "PVY3", "PVY4",
              "PEY3", "PEY4", "QHZ1", "QHZ2", "QHZ3", "QHZ4", "QDZ6", "QDZ7", "QDZ8", "QDZ9", "RHX1", "RHY1",
              "RHY2", "RVY1", "RVY2", "RVY3", "RBY3", "SSZ1", "SSZ2", "SSZ3", "SSZ4", "QEZ4", "QEZ5")


@pytest.fixture(scope="module")
def bundled():
    return MagicFormula52.from_tir(BUNDLED)


@pytest.fixture(scope="module")
def symmetric():
    coeffs = read_tir(BUNDLED)
    coeffs.update({k: 0.0 for k in SHIFT_KEYS})
    return MagicFormula52(coeffs)


# ---------------------------------------------------------------------------------------------------------
def test_hand_computed_reference_points(bundled):
    """Independent reference: the PAC2002 equations evaluated by hand, step by step, for the bundled file.

    No published implementation could be run here for the same coefficients, so the values below are worked
    out with scalar ``math`` (one line per PAC2002 equation, ISO-W), not with the vectorised model code, and
    the final numbers are also written out literally so a change in either shows up.
    """
    # --- pure lateral force, Fz = FNOMIN = 1000 N (dfz = 0), gamma = 0, lapsim alpha = +0.1 -> alpha_W = -0.1
    a = math.tan(-0.1)                               # alpha* = tan(alpha_W)
    ay = a + 0.001                                   # + S_Hy = PHY1
    cy, dy = 1.45, 1.60 * 1000.0                     # C_y = PCY1, D_y = PDY1 Fz
    kya = -40.0 * 1000.0 * (2 * 0.5 / (1 + 0.5**2))  # PKY1 Fz0 sin(2 atan(Fz/(PKY2 Fz0))), sin(2 atan x) = 2x/(1+x^2)
    by = kya / (cy * dy)                             # -13.7931
    ey = 0.4 * (1 - 0.02 * (-1.0))                   # PEY1 (1 - PEY3 sgn(alpha_y)), alpha_y < 0
    x = by * ay
    fy0 = dy * math.sin(cy * math.atan(x - ey * (x - math.atan(x)))) + 1000.0 * 0.02   # + S_Vy = PVY1 Fz
    assert fy0 == pytest.approx(1546.8118170436, rel=1e-12)
    # aligning moment, same point: trail and residual torque
    at = a + 0.0015                                  # alpha_t = alpha* + QHZ1
    bt, ct = 10.0, 1.2                               # QBZ1, QCZ1
    dt = 1000.0 * 0.09 * 0.228 / 1000.0              # Fz QDZ1 R0 / Fz0
    et = -1.0 * (1 + 0.2 * (2 / math.pi) * math.atan(bt * ct * at))   # QEZ1 (1 + QEZ4 (2/pi) atan(Bt Ct at))
    xt = bt * at
    cos_a = math.cos(-0.1)
    t0 = dt * math.cos(ct * math.atan(xt - et * (xt - math.atan(xt)))) * cos_a
    shf = 0.001 + 20.0 / kya                         # S_Hf = S_Hy + S_Vy / K_y
    br = 10.0                                        # QBZ9 (QBZ10 = 0)
    dr = 1000.0 * 0.228 * 0.002                      # Fz R0 QDZ6
    mzr = dr * math.cos(math.atan(br * (a + shf))) * cos_a
    mz0 = -t0 * fy0 + mzr
    fx, fy, mz = bundled.pure_forces(1000.0, 0.0, 0.1)
    assert fy == pytest.approx(fy0, rel=1e-12)
    assert mz == pytest.approx(mz0, rel=1e-12)
    assert fx == 0.0

    # --- pure longitudinal force, Fz = 600 N (dfz = -0.4), kappa = 0.08
    dfz, fz = -0.4, 600.0
    kxk = 35.0 * fz * math.exp(0.2 * dfz)            # PKX1 Fz exp(PKX3 dfz) = 19385.44
    dx = (1.55 - 0.2 * dfz) * fz                     # (PDX1 + PDX2 dfz) Fz
    bx = kxk / (1.6 * dx)
    ex = (0.3 - 0.1 * dfz) * (1 - 0.05)              # (PEX1 + PEX2 dfz)(1 - PEX4 sgn(kappa))
    u = bx * 0.08
    fx0 = dx * math.sin(1.6 * math.atan(u - ex * (u - math.atan(u))))
    assert fx0 == pytest.approx(908.9491194115, rel=1e-12)
    assert bundled.pure_forces(fz, 0.08, 0.0)[0] == pytest.approx(fx0, rel=1e-12)

    # --- combined: same, with lapsim alpha = 0.1: Fx = G_xa Fx0, G_xa = cos(RCX1 atan(B_xa alpha*))
    bxa = 12.0 / math.sqrt(1 + (10.0 * 0.08) ** 2)   # RBX1 cos(atan(RBX2 kappa))
    gxa = math.cos(math.atan(bxa * math.tan(-0.1)))  # RCX1 = 1, REX = 0, RHX1 = 0 -> G_xa0 = 1
    assert gxa * fx0 == pytest.approx(662.2264541457, rel=1e-12)
    assert bundled.forces(fz, 0.08, 0.1)[0] == pytest.approx(gxa * fx0, rel=1e-12)


def test_positive_alpha_gives_leftward_force_and_aligning_moment(bundled):
    fx, fy, mz = bundled.forces(800.0, 0.0, math.radians(5.0))
    assert fy > 0.0 and mz < 0.0          # self-aligning: turns the wheel back toward the velocity
    fx, fy, mz = bundled.forces(800.0, 0.1, 0.0)
    assert fx > 0.0
    assert bundled.forces(800.0, -0.1, 0.0)[0] < 0.0


def test_odd_symmetry_with_zero_shifts(symmetric):
    alpha = np.radians(np.linspace(-15, 15, 61))
    kappa = np.linspace(-0.3, 0.3, 61)
    for fz in (300.0, 1000.0, 1800.0):
        fx, fy, mz = symmetric.pure_forces(fz, 0.0, alpha)
        np.testing.assert_allclose(fy, -fy[::-1], atol=1e-9)
        np.testing.assert_allclose(mz, -mz[::-1], atol=1e-9)
        fx, _, _ = symmetric.pure_forces(fz, kappa, 0.0)
        np.testing.assert_allclose(fx, -fx[::-1], atol=1e-9)
        # combined: Fy odd in alpha and even in kappa, Fx odd in kappa and even in alpha
        k2, a2 = np.meshgrid(kappa, alpha)
        fx, fy, _ = symmetric.forces(fz, k2, a2)
        np.testing.assert_allclose(fy, -fy[::-1, :], atol=1e-9)
        np.testing.assert_allclose(fy, fy[:, ::-1], atol=1e-9)
        np.testing.assert_allclose(fx, -fx[:, ::-1], atol=1e-9)
        np.testing.assert_allclose(fx, fx[::-1, :], atol=1e-9)


def test_cornering_stiffness_is_bcd_and_finite_difference(symmetric):
    p = symmetric.p
    for fz in (400.0, 1000.0, 1700.0):
        dfz = (fz - p["FNOMIN"]) / p["FNOMIN"]
        cy = p["PCY1"]
        dy = (p["PDY1"] + p["PDY2"] * dfz) * fz
        kya = p["PKY1"] * p["FNOMIN"] * math.sin(2 * math.atan(fz / (p["PKY2"] * p["FNOMIN"])))
        by = kya / (cy * dy)
        assert symmetric.cornering_stiffness(fz) == pytest.approx(-by * cy * dy, rel=1e-12)
        h = 1e-6
        fd = (symmetric.forces(fz, 0.0, h)[1] - symmetric.forces(fz, 0.0, -h)[1]) / (2 * h)
        assert fd == pytest.approx(symmetric.cornering_stiffness(fz), rel=1e-7)
        fd = (symmetric.forces(fz, h, 0.0)[0] - symmetric.forces(fz, -h, 0.0)[0]) / (2 * h)
        assert fd == pytest.approx(symmetric.longitudinal_stiffness(fz), rel=1e-7)


def test_peak_is_mu_fz_at_closed_form_peak_slip(symmetric):
    fz = np.array([300.0, 700.0, 1000.0, 1600.0, 2200.0])
    for gamma in (0.0, 0.05):
        alpha_p = symmetric.peak_slip_angle(fz, gamma)
        fy = symmetric.pure_forces(fz, 0.0, alpha_p, gamma)[1]
        # gamma != 0 adds the camber shifts only in the non-symmetric file; here D = mu Fz exactly
        np.testing.assert_allclose(fy, symmetric.mu_y(fz, gamma) * fz, rtol=1e-9)
        kappa_p = symmetric.peak_slip_ratio(fz, gamma)
        fx = symmetric.pure_forces(fz, kappa_p, 0.0, gamma)[0]
        np.testing.assert_allclose(fx, symmetric.mu_x(fz, gamma) * fz, rtol=1e-9)
    # and the closed form is the arg-max of a dense sweep
    alpha = np.radians(np.linspace(0.0, 20.0, 40001))[:, None]
    fy = symmetric.pure_forces(fz[None, :], 0.0, alpha)[1]
    np.testing.assert_allclose(alpha[np.argmax(fy, axis=0), 0], symmetric.peak_slip_angle(fz), atol=2e-5)
    np.testing.assert_allclose(fy.max(axis=0), symmetric.mu_y(fz) * fz, rtol=1e-9)


def test_combined_reduces_to_pure(bundled):
    fz = np.array([250.0, 900.0, 2000.0])[:, None]
    alpha = np.radians(np.linspace(-15, 15, 31))[None, :]
    kappa = np.linspace(-0.4, 0.4, 31)[None, :]
    for gamma in (0.0, -0.03):
        np.testing.assert_allclose(bundled.forces(fz, 0.0, alpha, gamma)[1],
                                   bundled.pure_forces(fz, 0.0, alpha, gamma)[1], rtol=1e-13, atol=1e-10)
        np.testing.assert_allclose(bundled.forces(fz, kappa, 0.0, gamma)[0],
                                   bundled.pure_forces(fz, kappa, 0.0, gamma)[0], rtol=1e-13, atol=1e-10)


def test_combined_slip_reduces_forces(bundled):
    fx0 = bundled.pure_forces(1000.0, 0.1, 0.0)[0]
    fy0 = bundled.pure_forces(1000.0, 0.0, 0.12)[1]
    fx, fy, _ = bundled.forces(1000.0, 0.1, 0.12)
    assert 0 < fx < fx0 and 0 < fy < fy0


def test_mirrored_tire_left_equals_minus_right(bundled):
    rng = np.random.default_rng(3)
    fz = rng.uniform(100, 2500, 200)
    kappa = rng.uniform(-0.5, 0.5, 200)
    alpha = rng.uniform(-0.3, 0.3, 200)
    gamma = rng.uniform(-0.08, 0.08, 200)
    fxl, fyl, mzl = bundled.forces(fz, kappa, alpha, gamma, side=1)
    fxr, fyr, mzr = bundled.forces(fz, kappa, -alpha, -gamma, side=-1)
    np.testing.assert_allclose(fxl, fxr, rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(fyl, -fyr, rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(mzl, -mzr, rtol=1e-13, atol=1e-9)
    # the shifts are real: without mirroring, the right wheel would differ
    assert abs(bundled.forces(1000.0, 0.0, 0.0, 0.0, 1)[1]) > 10.0
    # a symmetric car running straight (both wheels the same static camber) has no net side force
    camber = math.radians(-1.5)        # negative camber: gamma = -camber on the left, +camber on the right
    left = bundled.forces(800.0, 0.0, 0.0, -camber, 1)[1]
    right = bundled.forces(800.0, 0.0, 0.0, camber, -1)[1]
    assert left + right == pytest.approx(0.0, abs=1e-9)


def test_right_measured_file_mirrors_for_left(tmp_path):
    coeffs = read_tir(BUNDLED)
    left = MagicFormula52(coeffs)
    right_file = dict(coeffs, TYRESIDE="RIGHT")
    right = MagicFormula52(right_file)
    f = (900.0, 0.05, 0.07, 0.02)
    np.testing.assert_allclose(right.forces(*f, side=-1), left.forces(*f, side=1), rtol=1e-14)
    np.testing.assert_allclose(right.forces(*f, side=1), left.forces(*f, side=-1), rtol=1e-14)


def test_unloaded_wheel_carries_nothing(bundled):
    fx, fy, mz = bundled.forces(np.array([-50.0, 0.0, 10.0]), 0.1, 0.1, 0.02)
    assert fx[0] == fy[0] == mz[0] == 0.0
    assert fx[1] == fy[1] == mz[1] == 0.0
    assert 0.0 < fx[2] < 20.0 and 0.0 < fy[2] < 20.0        # below FZMIN: scaled with Fz, mu held
    assert np.all(bundled.cornering_stiffness(np.array([-1.0, 0.0])) == 0.0)


def test_clipping_reported_in_its_block_and_no_sign_flip(bundled):
    with clips.recording() as log:
        alpha = np.radians(np.array([5.0, 30.0, 60.0, 89.0]))
        fy = bundled.forces(1000.0, 0.0, alpha)[1]
        assert np.all(fy > 0.0)
        alpha_max = -bundled.p["ALPMIN"]
        np.testing.assert_allclose(fy[1:], bundled.forces(1000.0, 0.0, alpha_max)[1], rtol=1e-12)
        fz = np.array([3000.0, 1e4, 1e5])
        fx = bundled.forces(fz, 0.2, 0.0)[0]
        mu = fx / fz
        assert np.all(mu > 0.5) and np.allclose(mu, mu[0])  # mu held at FZMAX, never negative
        fx = bundled.forces(1000.0, np.array([-5.0, 5.0]), 0.0, 0.5)[0]
        assert fx[0] < 0 < fx[1]
    msgs = log.notes([bundled, bundled])                    # each tire once
    text = " ".join(msgs)
    assert len(msgs) == 4
    assert "3 input(s) with slip angle outside" in text
    assert "3 input(s) with Fz above FZMAX" in text
    assert "2 input(s) with slip ratio" in text
    assert "inclination" in text


@settings(max_examples=60, deadline=None)
@given(fz=st.floats(-100, 5000), kappa=st.floats(-3, 3), alpha=st.floats(-1.5, 1.5),
       gamma=st.floats(-0.3, 0.3), side=st.sampled_from([1, -1]))
def test_finite_and_bounded_everywhere(bundled, fz, kappa, alpha, gamma, side):
    fx, fy, mz = bundled.forces(fz, kappa, alpha, gamma, side)
    assert np.isfinite(fx) and np.isfinite(fy) and np.isfinite(mz)
    bound = 2.0 * max(fz, 0.0) + 1e-9
    assert abs(fx) <= bound and abs(fy) <= bound
    if fz > 0 and kappa == 0 and abs(alpha) > 0.03 and abs(gamma) < 0.05:
        assert np.sign(fy) == np.sign(alpha)     # beyond the small shifts, side force follows slip


def test_vectorised_equals_scalar(bundled):
    rng = np.random.default_rng(7)
    fz = rng.uniform(50, 3000, (4, 5))
    kappa = rng.uniform(-0.3, 0.3, (4, 5))
    alpha = rng.uniform(-0.3, 0.3, (1, 5))
    gamma = rng.uniform(-0.05, 0.05, (4, 1))
    side = np.array([1, -1, 1, -1, 1])
    fx, fy, mz = bundled.forces(fz, kappa, alpha, gamma, side)
    assert fx.shape == (4, 5)
    for i in range(4):
        for j in range(5):
            one = bundled.forces(float(fz[i, j]), float(kappa[i, j]), float(alpha[0, j]), float(gamma[i, 0]),
                                 int(side[j]))
            np.testing.assert_allclose([fx[i, j], fy[i, j], mz[i, j]], one, rtol=1e-13, atol=1e-10)
    big = np.broadcast_to(fz[0, 0], (300_000,))        # large arrays go through the threaded path
    out = bundled.forces(big, kappa[0, 0], alpha[0, 0], gamma[0, 0], 1)
    one = bundled.forces(float(fz[0, 0]), float(kappa[0, 0]), float(alpha[0, 0]), float(gamma[0, 0]), 1)
    for arr, ref in zip(out, one):
        assert arr.shape == (300_000,) and np.all(arr == ref)
    assert bundled.mu_y(fz, gamma).shape == (4, 5)


def test_scaling_factors(bundled):
    scaled = MagicFormula52.from_tir(BUNDLED, LMUY=0.8, LMUX=0.9)
    np.testing.assert_allclose(scaled.mu_y([600.0, 1000.0]), 0.8 * bundled.mu_y([600.0, 1000.0]))
    np.testing.assert_allclose(scaled.mu_x(800.0), 0.9 * bundled.mu_x(800.0))
    assert scaled.cornering_stiffness(800.0) == pytest.approx(bundled.cornering_stiffness(800.0))
    stiff = MagicFormula52.from_tir(BUNDLED, LKY=1.2)
    assert stiff.cornering_stiffness(800.0) == pytest.approx(1.2 * bundled.cornering_stiffness(800.0))


def test_bundled_file_is_realistic(bundled):
    assert bundled.unloaded_radius == pytest.approx(0.228)
    assert bundled.nominal_load == 1000.0
    assert bundled.vertical_stiffness == 110000.0
    fz = np.array([600.0, 800.0, 1000.0])
    mu = bundled.mu_y(fz)
    assert np.all((mu >= 1.5) & (mu <= 1.8)) and np.all(np.diff(mu) < 0)
    assert np.all(np.diff(bundled.mu_x(fz)) < 0)
    alpha_p = np.degrees(bundled.peak_slip_angle(fz))
    assert np.all((alpha_p >= 8.0) & (alpha_p <= 12.0))
    kappa_p = bundled.peak_slip_ratio(fz)
    assert np.all((kappa_p >= 0.1) & (kappa_p <= 0.15))
    assert 20e3 <= bundled.cornering_stiffness(700.0) <= 30e3
    assert bundled.p["PHY1"] != 0.0 and bundled.p["PVY1"] != 0.0
    # camber: negative camber on a left wheel (gamma > 0) pushes the wheel toward the car's centre (right)
    with clips.recording() as log:
        assert bundled.forces(1000.0, 0.0, 0.0, math.radians(2.0), 1)[1] < bundled.forces(1000.0, 0.0, 0.0, 0.0,
                                                                                          1)[1]
    assert bundled.load_notes == () and log.notes([bundled]) == []


def test_mf61_subset_matches_pac2002_when_forms_coincide():
    coeffs = read_tir(BUNDLED)
    coeffs.update(PHY3=0.0, PEY3=0.0, QDZ3=0.0, QBZ4=0.0)
    pac = MagicFormula52(coeffs)
    mf61 = MagicFormula52(dict(coeffs, FITTYP=61, PKY4=2.0, PKY6=0.0, PKY7=0.0))
    grid = np.meshgrid([300.0, 1000.0, 2000.0], [-0.2, 0.0, 0.1], np.radians([-8.0, 0.0, 3.0, 12.0]))
    np.testing.assert_allclose(mf61.forces(*grid), pac.forces(*grid), rtol=1e-13, atol=1e-10)
    # with camber the MF 6.1 lateral shift comes from the camber stiffness PKY6/PKY7 instead of PHY3
    cam = MagicFormula52(dict(coeffs, FITTYP=61, PKY6=-0.8, PVY3=0.0, PVY4=0.0))
    fy = cam.forces(1000.0, 0.0, 0.0, 0.05)[1]
    assert fy == pytest.approx(-0.8 * 1000.0 * math.sin(0.05) + pac.forces(1000.0, 0.0, 0.0, 0.0)[1] - 0.0, rel=0.05)


def test_threaded_path_works_in_a_forked_child(bundled):
    import multiprocessing as mp

    if "fork" not in mp.get_all_start_methods():
        pytest.skip("no fork on this platform")
    fz = np.full(300_000, 900.0)
    expected = bundled.forces(fz, 0.05, 0.05)[1][0]      # creates the pool in the parent
    with mp.get_context("fork").Pool(1) as pool:
        got = pool.apply_async(_child_fy, (str(BUNDLED),)).get(timeout=60)
    assert got == pytest.approx(expected, rel=1e-14)


def _child_fy(path):
    from lapsim.tires.mf52 import MagicFormula52 as MF

    return float(MF.from_tir(path).forces(np.full(300_000, 900.0), 0.05, 0.05)[1][0])


def test_mu_cache_equals_the_formula_and_cannot_be_poisoned():
    """μx/μy are kept per input (bit for bit); a hit equals the formula on the broadcast inputs, as a new array."""
    tire = MagicFormula52.from_tir(BUNDLED)  # its own cache

    def formula(fz, gamma):
        _, fz_c, _, g_c, _ = tire._peak_inputs(fz, gamma)
        mux, muy = tire._mu_signed(fz_c, g_c)
        return np.abs(mux), np.abs(muy)

    cases = [(np.array([-50.0, 0.0, 10.0, 800.0, 5e4]), 0.0), (900.0, np.array([-0.5, 0.0, 0.02, 0.5])),
             (np.array([[300.0], [1200.0]]), np.array([-0.01, 0.01])), (700.0, 0.0)]
    for _ in range(2):  # the second round hits the cache
        for fz, gamma in cases:
            ref_x, ref_y = formula(fz, gamma)
            got_x, got_y = tire.mu_x(fz, gamma), tire.mu_y(fz, gamma)
            for got, ref in ((got_x, ref_x), (got_y, ref_y)):
                assert np.shape(got) == np.shape(ref) and np.asarray(got).tobytes() == np.asarray(ref).tobytes()
    fz = np.array([500.0, 1000.0])
    first = tire.mu_y(fz)
    first[:] = -1.0
    assert np.all(tire.mu_y(fz) > 0) and tire.mu_y(fz) is not tire.mu_y(fz)
    assert not np.shares_memory(tire.mu_x(fz), tire.mu_x(fz))
