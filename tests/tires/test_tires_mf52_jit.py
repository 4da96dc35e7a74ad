"""Properties of the Magic Formula kernel (``lapsim.tires.mf52_jit``), the one implementation of the equations.

The equations themselves are checked independently in ``tests/tires/test_tires_mf52.py`` (hand-computed reference
points, closed-form stiffness and peaks, symmetry) and ``tests/tires/test_mf52_derivatives.py`` (central differences).
Here: the packed parameters and their flags, that a vectorised call of any shape, layout or dtype gives each
element bit for bit what that element gives alone, the clip counts against an independent count, non-finite
inputs, results independent of chunking and threads, and ``mf52_point`` called from another kernel.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.tires import clips
from lapsim.tires import mf52 as mf
from lapsim.tires import mf52_jit as J
from lapsim.tires.mf52 import COEFFICIENT_DEFAULTS, SCALING_KEYS, MagicFormula52
from lapsim.tires.tir import read_tir

ROOT = Path(__file__).resolve().parents[2]
BUNDLED = ROOT / "tires" / "fsae_10in_generic.tir"


# ---- helpers --------------------------------------------------------------------------------------------------
_METHODS = {"forces": ("forces", {}), "pure_forces": ("pure_forces", {}),
            "iso_w": ("forces_iso_w", {"combined": True}), "iso_w_pure": ("forces_iso_w", {"combined": False})}


def _call(tire, method, args):
    name, kwargs = _METHODS[method]
    with np.errstate(all="ignore"):
        return getattr(tire, name)(*args, **kwargs)


def _expected_counts(tire, args, method):
    """The clip counts, counted here from the inputs: loads (loaded wheels only) against FZMIN/FZMAX, the slip
    ratio, and the mirrored ISO-W slip angle and inclination against their ranges."""
    fz, kappa, alpha, gamma, side = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
    p = tire.p
    m = np.ones(fz.shape) if tire.tyreside == "SYMMETRIC" else \
        np.where(side >= 0, 1.0, -1.0) * (-1.0 if tire.tyreside == "RIGHT" else 1.0)
    alpha_w = alpha * m * (1.0 if method.startswith("iso_w") else -1.0)
    loaded = fz > 0.0
    counts = {"fz_low": loaded & (fz < p["FZMIN"]), "fz_high": loaded & (fz > p["FZMAX"]),
              "kappa": (kappa < p["KPUMIN"]) | (kappa > p["KPUMAX"]),
              "alpha": (alpha_w < p["ALPMIN"]) | (alpha_w > p["ALPMAX"]),
              "gamma": (gamma * m < p["CAMMIN"]) | (gamma * m > p["CAMMAX"])}
    return {k: int(np.count_nonzero(v)) for k, v in counts.items() if np.count_nonzero(v)}


def _counts_of(tire, log):
    """``{kind: n}`` from the tire's notes in a clip log."""
    words = {"below FZMIN": "fz_low", "above FZMAX": "fz_high", "slip ratio": "kappa", "slip angle": "alpha",
             "inclination": "gamma"}
    out = {}
    for w in log.notes([tire]):
        n = int(w.split(": ")[-1].split(" input(s)")[0])
        out.update({kind: n for text, kind in words.items() if text in w})
    return out


def _check(tire, args, where, methods=tuple(_METHODS), sample=48, seed=0):
    """Each method: outputs of the broadcast shape as float64 (numpy scalars for 0-d inputs), each sampled element
    bit for bit what it gives alone, NaN only where an input is NaN (or the load absurd), and the clip counts of the inputs."""
    full = tuple(args) + (0.0, 1.0)[len(args) - 3:] if len(args) < 5 else tuple(args)   # gamma, side defaults
    shape = np.broadcast_shapes(*(np.shape(a) for a in full))
    flat = [np.broadcast_to(np.asarray(a, dtype=float), shape).reshape(-1) for a in full]
    n = int(np.prod(shape))
    rng = np.random.default_rng(seed)
    picks = rng.choice(n, min(n, sample), replace=False) if n else []
    for method in methods:
        with clips.recording() as log:
            got = _call(tire, method, args)
        counts = _counts_of(tire, log)
        assert len(got) == 3
        for g in got:
            if shape == ():
                assert type(g) is np.float64, (where, method, type(g))
            else:
                assert isinstance(g, np.ndarray) and g.shape == shape and g.dtype == np.float64, (where, method)
        nan_in = np.zeros(n, bool)
        for x in flat[:4]:
            nan_in |= np.isnan(x)
        for g in got:
            g = np.asarray(g).reshape(-1)
            # (loads past ~1e12 N overflow the formula's products: not a state of any tire)
            physical = np.abs(flat[0]) < 1e12
            assert not np.any(np.isnan(g) & ~nan_in & physical), (where, method, "NaN from finite")
        if np.all(np.isfinite(flat[4])):
            assert counts == _expected_counts(tire, full, method), (where, method, counts)
        for j in picks:
            alone = _call(tire, method, tuple(float(x[j]) for x in flat))
            for i in range(3):
                assert np.array_equal(np.asarray(got[i]).reshape(-1)[j], alone[i], equal_nan=True), \
                    (where, method, int(j), i)


def _fresh(coeffs, **overrides):
    return MagicFormula52(dict(coeffs), **overrides)


#: magnitudes of small values for the optional coefficients that keep the curves sane (default 0.02)
_SCALE = dict(PEX3=0.05, PEX4=0.05, PKX2=0.3, PKX3=0.2, PHX1=0.002, PHX2=0.001, PVX1=0.01, PVX2=0.005, RBX3=5.0,
              REX1=0.2, REX2=0.1, RHX1=0.01, PEY3=0.05, PEY4=0.1, PEY5=0.5, PKY3=0.5, PKY5=0.4, PKY6=0.7,
              PKY7=0.1, PHY1=0.002, PHY2=0.001, PHY3=0.05, PVY1=0.02, PVY2=0.005, PVY3=0.5, PVY4=0.1, RBY3=0.02,
              RBY4=3.0, REY1=0.1, REY2=0.05, RHY1=0.01, RHY2=0.005, RVY1=0.01, RVY2=0.005, RVY3=0.1, QBZ3=0.3,
              QBZ4=0.5, QBZ5=0.4, QBZ6=0.2, QBZ10=0.3, QDZ3=0.3, QDZ4=2.0, QDZ6=0.002, QDZ7=0.001, QDZ8=0.1,
              QDZ9=0.02, QDZ10=0.1, QDZ11=0.05, QEZ2=0.1, QEZ3=0.05, QEZ4=0.2, QEZ5=0.3, QHZ1=0.002, QHZ2=0.001,
              QHZ3=0.05, QHZ4=0.02, SSZ1=0.01, SSZ2=0.02, SSZ3=0.1, SSZ4=0.05, PDX3=2.0, PDY3=2.0)

#: asymmetric validity ranges, so clipping after the mirror is told apart from clipping before it
_RANGES = dict(FZMIN=120.0, FZMAX=2400.0, KPUMIN=-0.8, KPUMAX=1.0, ALPMIN=-0.3, ALPMAX=0.4, CAMMIN=-0.06,
               CAMMAX=0.1)


def _all_terms(seed, fittyp, tyreside):
    """The bundled file with every optional coefficient non-zero (small random values where it has zeros, each
    scaling factor away from 1, the weighting-function shape factors away from 1)."""
    rng = np.random.default_rng(seed)
    coeffs = read_tir(BUNDLED)
    for key, default in COEFFICIENT_DEFAULTS.items():
        if key in SCALING_KEYS:
            coeffs[key] = float(rng.uniform(0.85, 1.15))
        elif float(coeffs.get(key, default)) == 0.0:
            coeffs[key] = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 1.0) * _SCALE.get(key, 0.02))
    coeffs.update(RCX1=float(rng.uniform(1.05, 1.2)), RCY1=float(rng.uniform(0.85, 0.95)),
                  PKY4=float(rng.uniform(1.8, 2.2)), QCZ1=float(rng.uniform(1.1, 1.3)), FITTYP=fittyp,
                  TYRESIDE=tyreside, **_RANGES)
    coeffs.pop("PROPERTY_FILE_FORMAT", None)
    return coeffs


def _inputs(rng, n, clipped=True):
    """fz, kappa, alpha, gamma, side: in range, or (``clipped``) with loads <= 0, below FZMIN, above FZMAX and
    slips/inclinations outside the ranges, plus exact (signed) zeros."""
    def vals(lo, hi, specials):
        x = rng.uniform(lo, hi, n)
        pick = rng.uniform(size=n) < 0.15
        x[pick] = rng.choice(specials, int(pick.sum()))
        return x

    if clipped:
        fz = vals(-300.0, 3500.0, [0.0, -0.0, -50.0, 50.0, 100.0, 120.0, 2400.0, 2500.0, 4000.0, 1e-9])
        kappa = vals(-1.6, 1.6, [0.0, -0.0, 1.0, -1.0, -0.8, 3.0])
        alpha = vals(-0.7, 0.7, [0.0, -0.0, 0.35, -0.35, 0.3, -0.4, 1.2])
        gamma = vals(-0.2, 0.2, [0.0, -0.0, 0.1047, -0.1047, 0.06, -0.1, 0.5])
    else:
        fz = vals(150.0, 2300.0, [1000.0, 150.0, 2300.0])
        kappa = vals(-0.3, 0.3, [0.0, -0.0])
        alpha = vals(-0.25, 0.25, [0.0, -0.0])
        gamma = vals(-0.05, 0.05, [0.0, -0.0])
    side = rng.choice([1.0, -1.0], n)
    return fz, kappa, alpha, gamma, side


@pytest.fixture(scope="module")
def bundled():
    return _fresh(read_tir(BUNDLED))


# ---- the interface ----------------------------------------------------------------------------------------------
def test_pack_layout_and_cache(bundled):
    assert len(J.LAYOUT) == len(set(J.LAYOUT)) == J.N_PARAMS
    for i, name in enumerate(J.LAYOUT):
        assert getattr(J, name) == i, name
    P = J.pack(bundled)
    assert P.dtype == np.float64 and P.shape == (J.N_PARAMS,) and P.flags.c_contiguous
    assert J.pack(bundled) is P and bundled._jit_params is P
    assert P[J.FNOMIN] == 1000.0 and P[J.MEASURED] == 1.0 and P[J.SYMMETRIC] == 0.0 and P[J.MF61] == 0.0
    assert J.COUNT_KINDS == ("fz_low", "fz_high", "kappa", "alpha", "gamma")


# ---- the bundled tire over generated inputs ---------------------------------------------------------------------
_fz = st.one_of(st.floats(100.0, 2500.0), st.floats(-500.0, 4000.0),
                st.sampled_from([0.0, -0.0, -1.0, 1e-9, 99.0, 100.0, 2500.0, 2501.0]))
_kappa = st.one_of(st.floats(-1.0, 1.0), st.floats(-3.0, 3.0), st.sampled_from([0.0, -0.0, 1.0, -1.0]))
_alpha = st.one_of(st.floats(-0.35, 0.35), st.floats(-1.5, 1.5), st.sampled_from([0.0, -0.0, 0.35, -0.35]))
_gamma = st.one_of(st.floats(-0.1047, 0.1047), st.floats(-0.6, 0.6), st.sampled_from([0.0, -0.0, 0.1047]))
_rows = st.lists(st.tuples(_fz, _kappa, _alpha, _gamma, st.sampled_from([1.0, -1.0])), min_size=1, max_size=24)


@given(rows=_rows)
@settings(max_examples=300, deadline=None)
def test_bundled_tire_rows_and_scalars(bundled, rows):
    fz, kappa, alpha, gamma, side = (np.array(c) for c in zip(*rows))
    _check(bundled, (fz, kappa, alpha, gamma, side), "rows")
    _check(bundled, (fz[0], kappa[0], alpha[0], gamma[0], side[0]), "first row, scalars")


# ---- every optional term, both forms, every TYRESIDE ------------------------------------------------------------
_SYNTHETIC = [(seed, fittyp, side) for seed in (0, 1, 2) for fittyp in (6, 61) for side in
              ("LEFT", "RIGHT", "SYMMETRIC")]


@pytest.mark.parametrize("seed,fittyp,tyreside", _SYNTHETIC,
                         ids=[f"seed{s}-fittyp{f}-{t.lower()}" for s, f, t in _SYNTHETIC])
def test_every_optional_term(seed, fittyp, tyreside):
    coeffs = _all_terms(seed, fittyp, tyreside)
    tire = MagicFormula52(dict(coeffs))
    assert not [w for w in tire.load_notes if "changes sign" in w]
    assert all(tire.p[key] != 0.0 for key in COEFFICIENT_DEFAULTS), [k for k in COEFFICIENT_DEFAULTS
                                                                       if tire.p[k] == 0.0]
    P = J.pack(tire)
    assert P[J.MF61] == (fittyp == 61)
    for flag in ("SHXA_ON", "SHYK_ON", "SVYK_ON", "BT_CAM", "DT_CAM", "ET_G", "EY_SIGN"):
        assert P[getattr(J, flag)] == 1.0, flag                     # the optional terms are all evaluated
    for flag in ("CT_ONE", "RCX_ONE", "RCY_ONE", "EXA_CONST", "EYK_CONST", "ET_ZERO", "EXA_ZERO", "EYK_ZERO"):
        assert P[getattr(J, flag)] == 0.0, flag                     # ... in their general forms
    for name in J.LAYOUT:
        if name.endswith(("_1", "_2")):
            assert P[getattr(J, name)] != 0.0, name                 # no polynomial term skipped
    rng = np.random.default_rng(100 + seed)
    for clipped in (False, True):
        fz, kappa, alpha, gamma, side = _inputs(rng, 2000, clipped)
        _check(tire, (fz, kappa, alpha, gamma, side), (seed, fittyp, tyreside, clipped))
        _check(tire, (fz.reshape(-1, 4), kappa.reshape(-1, 4), alpha.reshape(-1, 4), gamma.reshape(-1, 4),
                      np.array([1.0, -1.0, 1.0, -1.0])), (seed, fittyp, tyreside, clipped, "(n, 4)"))
        _check(tire, (fz, kappa, alpha, gamma, -1), (seed, fittyp, tyreside, clipped, "right"), ("forces",))


@pytest.mark.parametrize("variant", ["few_terms", "minimal", "scaled", "c_one", "e_clip", "g_clip",
                                     "tiny_denominators", "tiny_stiffness_neg", "tiny_stiffness_pos"])
def test_special_branches(variant):
    """Coefficient sets where the kernel takes the short forms (zero terms skipped, E = 0, C = 1), where the
    curvature factors reach their limit E <= 1, where the combined-slip weights reach G >= 0, and where the
    guarded denominators (C D of B = K/(C D); K_ya of S_Hy in MF 6.1) are below 1e-12, of either sign."""
    base = read_tir(BUNDLED)
    if variant == "minimal":
        coeffs = {k: base[k] for k in mf.REQUIRED_KEYS}
    elif variant == "few_terms":
        coeffs = dict(base, **{k: 0.0 for k in ("PEX4", "PKX3", "PEY3", "PHY3", "QEZ4", "QHZ3", "RVY1", "PVY3",
                                                "PVY4", "PDX3", "PDY3", "PKY3", "QDZ8", "PHY1", "PHY2", "PVY1",
                                                "PVY2", "PDX2", "PDY2", "PEX2", "PEY2", "QBZ2", "QDZ2", "RBX2",
                                                "RBY2")})
    elif variant == "scaled":
        coeffs = dict(base, LMUX=0.9, LMUY=0.85, LKY=1.1, LFZO=1.05, FITTYP=61)
    elif variant == "c_one":
        coeffs = dict(base, QCZ1=1.0, QEZ1=0.0, QEZ4=0.0, REX1=0.3, REY1=-0.2)
    elif variant == "e_clip":
        coeffs = dict(base, PEX1=0.95, PEX2=0.4, PEX3=0.1, PEY1=0.9, PEY2=0.5, QEZ1=0.9, QEZ2=0.5, REX1=0.9,
                      REX2=0.5, REY1=0.9, REY2=0.5)
    elif variant == "g_clip":
        coeffs = dict(base, RCX1=1.25, RCY1=1.25, RVY1=0.0, RBY1=14.0)
    elif variant == "tiny_denominators":
        coeffs = dict(base, PDX1=1e-17, PDX2=0.0, PDX3=0.0, PDY1=-1e-17, PDY2=0.0, PDY3=0.0, QBZ10=0.3)
    else:
        coeffs = dict(base, FITTYP=61, PKY1=1e-19 if variant.endswith("pos") else -1e-19, PKY6=-0.7, PKY7=0.1)
    tire = _fresh(coeffs)
    rng = np.random.default_rng(7)
    for clipped in (False, True):
        _check(tire, _inputs(rng, 1000, clipped), (variant, clipped))


# ---- clip counts ----------------------------------------------------------------------------------------------
def test_clip_counts_of_every_kind_accumulate_in_their_block():
    tire = _fresh(_all_terms(3, 6, "RIGHT"))
    rng = np.random.default_rng(11)
    args = _inputs(rng, 5000, clipped=True)
    want = _expected_counts(tire, args, "forces")
    assert len(want) == 5                                         # every kind occurs
    with clips.recording() as log:
        tire.forces(*args)
    assert _counts_of(tire, log) == want                          # the mirrored slip angle (asymmetric ranges)
    with clips.recording() as log:
        for _ in range(3):
            tire.forces(*args)
        with clips.recording() as inner:                          # a nested block keeps its own
            tire.forces(*args)
        J.add_counts(tire, np.zeros(5, np.int64))                 # nothing to add
    assert _counts_of(tire, log) == {k: 3 * v for k, v in want.items()}
    assert _counts_of(tire, inner) == want
    tire.forces(*args)                                            # no block open: kept nowhere
    with clips.recording() as log:
        pass
    assert not log and log.notes([tire]) == []


# ---- non-finite inputs ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("variant", ["bundled", "all_terms_mf61_right", "minimal"])
def test_non_finite_inputs(variant):
    base = read_tir(BUNDLED)
    coeffs = {"bundled": base, "all_terms_mf61_right": _all_terms(4, 61, "RIGHT"),
              "minimal": {k: base[k] for k in mf.REQUIRED_KEYS}}[variant]
    tire = _fresh(coeffs)
    vals = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 500.0])
    grid = np.meshgrid(vals, vals * 1e-3, vals * 1e-3, vals * 1e-4, indexing="ij")
    _check(tire, (*grid, 1), variant)
    _check(tire, (*grid, -1), variant)
    _check(tire, (*grid, np.array([1.0, -1.0, np.nan, 0.0, -0.0, 1.0])), variant)
    assert all(np.isnan(x) for x in tire.forces(800.0, np.nan, 0.1))     # NaN in, NaN out
    assert all(np.isnan(x) for x in tire.forces(np.array([800.0]), 0.1, np.nan, 0.0, -1))
    assert tire.forces(np.nan, 0.1, 0.1) == (0.0, 0.0, 0.0)              # a NaN load is not a load
    fz = np.array([np.inf, 1e308, 800.0, np.nan])                 # FZMAX = inf: an infinite load is "in range"
    _check(tire, (fz, 0.1, 0.1, 0.0, 1), (variant, "fz inf"))


# ---- shapes, types and layouts --------------------------------------------------------------------------------
def _layouts(rng):
    out = []
    for n in (0, 1, 2, 4, 7, 40, 400):
        if n:
            out.append((*_inputs(rng, n)[:4], rng.choice([1.0, -1.0], n)))
        out.append((*_inputs(rng, n)[:4], 1))
        out.append((*_inputs(rng, n)[:4], -1.0))
    for rows in (1, 5, 50):
        x = [v.reshape(rows, 4) for v in _inputs(rng, rows * 4)[:4]]
        out.append((*x, np.array([1.0, -1.0, 1.0, -1.0])))
        out.append((*(v.T for v in x), np.array([[1.0], [-1.0], [1.0], [-1.0]])))
        wide = [v.reshape(rows, 12) for v in _inputs(rng, rows * 12)[:4]]
        out.append((*(v[:, ::3] for v in wide), np.array([1.0, -1.0, 1.0, -1.0])))     # strided views
        out.append((*(v[:, 1::6] for v in wide), np.array([-1.0, 1.0])))
        out.append((*(np.asfortranarray(v[:, :4]) for v in wide), [1, -1, 1, -1]))
    fz, kappa, alpha, gamma = (v.reshape(6, 5) for v in _inputs(rng, 30)[:4])
    out.append((fz[:, :1], kappa[:1, :], alpha[0, 0], gamma[0], rng.choice([1.0, -1.0], 5)))   # broadcasting
    out.append((fz, kappa[0], float(alpha[0, 0]), 0.0, np.array([1, -1, 1, -1, 1])))
    out.append((float(fz[0, 0]), kappa, alpha, gamma[:, :1], 1))
    out.append((fz[0, 0], kappa[0, 0], alpha[0, 0], gamma[0, 0], -1.0))                        # numpy scalars
    out.append((np.array(fz[0, 0]), np.array(kappa[0, 0]), alpha[0, 0], 0.0, np.array(1.0)))   # 0-d arrays
    out.append((float(fz[1, 1]), float(kappa[1, 1]), float(alpha[1, 1]), float(gamma[1, 1]), 1))
    out.append((list(fz[0]), list(kappa[0]), list(alpha[0]), list(gamma[0]), [1, -1, 1, -1, 1]))
    out.append((fz.astype(np.float32), kappa.astype(np.float32), alpha, gamma, np.int64(-1)))
    out.append((np.rint(fz).astype(int), kappa, alpha, gamma, np.array([1, -1, 1, -1, 1])))
    out.append((fz[:, :1], kappa, alpha, gamma, np.ones((6, 1))))                            # side of full rank
    out.append((np.broadcast_to(fz[0, :1], (6, 5)), kappa, alpha, gamma, 1))                  # stride 0, read-only
    frozen = fz.copy()
    frozen.setflags(write=False)
    out.append((frozen, kappa, alpha, gamma, np.ones(5)))
    out.append((fz.reshape(2, 3, 5), kappa.reshape(2, 3, 5), alpha[0], 0.0, np.array([1.0, -1.0, 1.0, 1.0, -1.0])))
    return out


@pytest.mark.parametrize("variant", ["bundled", "all_terms_symmetric"])
def test_shapes_types_and_layouts(variant):
    coeffs = read_tir(BUNDLED) if variant == "bundled" else _all_terms(5, 6, "SYMMETRIC")
    tire = _fresh(coeffs)
    rng = np.random.default_rng(5)
    for i, args in enumerate(_layouts(rng)):
        before = [np.array(a, copy=True) if isinstance(a, np.ndarray) else a for a in args]
        _check(tire, args, (variant, i))
        for a, b in zip(args, before):
            if isinstance(a, np.ndarray):
                assert np.array_equal(a, b, equal_nan=True), "an input array was modified"
    _check(tire, (800.0, 0.05, 0.1), "defaults")
    assert tire.forces(fz=800.0, kappa=0.05, alpha=0.1, gamma=0.02, side=-1) == tire.forces(800.0, 0.05, 0.1,
                                                                                               0.02, -1)
    with pytest.raises(ValueError):
        tire.forces(np.ones(3), np.ones(4), 0.1)


# ---- chunking and threads -------------------------------------------------------------------------------------
def test_results_independent_of_chunking_and_threads(bundled, monkeypatch):
    """A call large enough for the thread pool gives, element by element and bit for bit, what the same element
    gives alone, in small calls, or with one thread; so do the clip counts."""
    from lapsim import threads

    rng = np.random.default_rng(9)
    n = 2 * J.CHUNK_MIN + 7
    fz, kappa, alpha, gamma, side = _inputs(rng, n, clipped=True)
    monkeypatch.setitem(threads._STATE, "budget", 3)
    with clips.recording() as log:
        big = bundled.forces(fz, kappa, alpha, gamma, side)
    big_w = log.notes([bundled])
    assert big_w
    with clips.recording() as log:
        parts = [bundled.forces(fz[lo:lo + 4099], kappa[lo:lo + 4099], alpha[lo:lo + 4099], gamma[lo:lo + 4099],
                                side[lo:lo + 4099]) for lo in range(0, n, 4099)]
    assert log.notes([bundled]) == big_w
    for i in range(3):
        assert np.array_equal(big[i], np.concatenate([p[i] for p in parts]), equal_nan=True)
    for j in rng.integers(0, n, 60):
        alone = bundled.forces(float(fz[j]), float(kappa[j]), float(alpha[j]), float(gamma[j]), float(side[j]))
        assert all(np.array_equal(big[i][j], alone[i], equal_nan=True) for i in range(3)), j
    monkeypatch.setitem(threads._STATE, "budget", 1)
    with clips.recording() as log:
        one = bundled.forces(fz, kappa, alpha, gamma, side)
    assert log.notes([bundled]) == big_w
    assert all(np.array_equal(big[i], one[i], equal_nan=True) for i in range(3))


def test_threaded_path_small_chunks(bundled, monkeypatch):
    """The threaded path with a small chunk threshold (a call of 3001 points is split), element by element."""
    from lapsim import threads

    monkeypatch.setattr(J, "CHUNK_MIN", 300)
    monkeypatch.setitem(threads._STATE, "budget", 4)
    rng = np.random.default_rng(10)
    args = _inputs(rng, 3001, clipped=True)
    _check(bundled, args, "chunks", ("forces",), sample=100)


# ---- mf52_point, the C function other kernels call (here through its Python wrapper) ---------------------------
def _wheels(P, fz, kappa, alpha, gamma, side, combined, out, counts):
    """As the trim kernel calls it: one mf52_point call per wheel."""
    for i in range(fz.size):
        out[0, i], out[1, i], out[2, i] = J.mf52_point(P, fz[i], kappa[i], alpha[i], gamma[i], side[i], combined,
                                                       counts)


@pytest.mark.parametrize("variant", ["bundled", "all_terms_mf61_left", "all_terms_right"])
def test_mf52_point_from_another_kernel(variant):
    coeffs = {"bundled": read_tir(BUNDLED), "all_terms_mf61_left": _all_terms(6, 61, "LEFT"),
              "all_terms_right": _all_terms(7, 6, "RIGHT")}[variant]
    tire = _fresh(coeffs)
    P = J.pack(tire)
    rng = np.random.default_rng(12)
    fz, kappa, alpha, gamma, side = _inputs(rng, 1500, clipped=True)
    for combined, method in ((True, "forces"), (False, "pure_forces")):
        out = np.empty((3, fz.size))
        counts = np.zeros(5, np.int64)
        _wheels(P, fz, kappa, alpha, gamma, side, combined, out, counts)
        assert counts.sum() > 0
        with clips.recording() as log:
            J.add_counts(tire, counts)
        point_w = log.notes([tire])
        with clips.recording() as log:
            got = getattr(tire, method)(fz, kappa, alpha, gamma, side)
        assert log.notes([tire]) == point_w
        for i in range(3):                                  # the same compiled code: bit for bit
            assert np.array_equal(out[i], got[i], equal_nan=True), (variant, method, i)
