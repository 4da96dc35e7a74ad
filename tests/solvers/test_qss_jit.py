"""The QSS kernels (lapsim.solvers.qss_jit): closed forms through each kernel path, the envelope look-ups'
interpolation properties, numpy's interp rule, the periodic iteration's reporting, and one source run both ways
(``LAPSIM_JIT=0`` interprets the same ``.py`` and gives the same bits).

Closed forms here exercise the paths test_qss.py does not: banking (the numpy sin/cos branch), a grade, a grip
factor, non-uniform grids (bisection instead of direct indexing), and the cornering root with bank and grip.
"""

import hashlib
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.constants import G
from lapsim.solvers import qss, qss_jit
from lapsim.solvers.envelope import kernel_envelope
from lapsim.solvers.qss import ConstantGGV, GGVGrid, cornering_limit, solve_qss
from lapsim.track import load_track
from test_qss import AeroCar, aero_grid
from track_helpers import segments

FIELDS = ("s", "v", "ax", "ay", "t", "limit", "v_max")


def same(a, b) -> bool:
    """Bit-for-bit equality of two arrays (NaN == NaN, and -0.0 != 0.0)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype or not np.array_equal(a, b, equal_nan=a.dtype.kind == "f"):
        return False
    return a.dtype.kind != "f" or np.array_equal(np.signbit(a), np.signbit(b))


def assert_same_result(a, b):
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.periodic, a.converged, a.rounds) == (b.periodic, b.converged, b.rounds)


# ---- envelopes ---------------------------------------------------------------------------------------------
def nonuniform_grid():
    """A grid with uneven speeds and levels (the look-ups bisect instead of indexing directly)."""
    src = AeroCar()
    sp = np.concatenate(([0.0, 2.0, 3.5], np.linspace(5.0, 40.0, 17)))
    lev = np.array([0.0, 0.1, 0.3, 0.5, 0.6, 0.8, 0.9, 0.97, 1.0])
    aym = src.ay_max(sp)
    ay = aym[:, None] * lev[None, :]
    vv = np.broadcast_to(sp[:, None], ay.shape)
    return GGVGrid(speed=sp, ay_max_table=aym, ax_max_table=src.ax_max(vv, ay),
                   ax_min_table=np.minimum(src.ax_min(vv, ay), 0.0), levels=lev)


class Plain:
    """Not a GGVGrid or ConstantGGV: the solver tabulates it (envelope.kernel_form)."""

    v_top = 60.0

    def ay_max(self, v):
        return np.full_like(np.asarray(v, dtype=float), 12.0)

    def ax_max(self, v, ay):
        return 8.0 * np.sqrt(1 - np.minimum(np.abs(ay) / 12.0, 1) ** 2)

    def ax_min(self, v, ay):
        return -12.0 * np.sqrt(1 - np.minimum(np.abs(ay) / 12.0, 1) ** 2)


ENVELOPES = {
    "constant": lambda: ConstantGGV(1.5),
    "ellipse_drive_cap": lambda: ConstantGGV(1.4, mu_x=1.2, ax_drive=8.0),
    "grid": aero_grid,
    "grid_nonuniform": nonuniform_grid,
    "sampled": Plain,
}


# ---- tracks ------------------------------------------------------------------------------------------------
TRACKS = {
    "straight_hairpin": lambda: segments("open", 60.0, (5.0, 180.0, "left"), 60.0, mesh=0.5),
    "hilly_open": lambda: segments("open", 40.0, (10.0, 90.0, "right"), 80.0, (15.0, 120.0, "left"), 30.0,
                                   elevation={"s": [0.0, 100.0, 190.0], "value": [0.0, 4.0, -2.0]}),
    "hilly_closed_banked": lambda: segments(
        "closed", 50.0, (20.0, 180.0, "left"), 50.0, (20.0, 180.0, "left"),
        elevation={"s": [0.0, 60.0, 120.0, 200.0], "value": [0.0, 3.0, 1.0, 0.0]},
        banking_deg={"s": [0.0, 100.0], "value": [0.0, 5.0]}, grip={"s": [0.0, 150.0], "value": [1.0, 0.9]}),
    "autocross": lambda: load_track("autocross", mesh=0.5),
    "endurance": lambda: load_track("endurance", mesh=0.5),
    "conemap": lambda: load_track("conemap-example"),
}

_CACHE: dict = {}


def track(name):
    """A test track, loaded once."""
    if name not in _CACHE:
        _CACHE[name] = TRACKS[name]()
    return _CACHE[name]


# ---- closed forms through the kernel paths ------------------------------------------------------------------
def test_banked_circle_closed_form():
    """A closed circle of radius R banked by theta, constant mu: the model's lateral demand is
    v^2 kappa cos(theta) - g sin(theta) = mu g, so v^2 = g (mu + sin theta) / (kappa cos theta) everywhere and the
    lap takes 2 pi R / v (the banked branch of track_intervals; every node corner-limited)."""
    radius, mu, theta = 40.0, 1.2, math.radians(8.0)
    c = segments("closed", (radius, 360.0, "left"), banking_deg=8.0)
    r = solve_qss(c, ConstantGGV(mu))
    v = math.sqrt(G * (mu + math.sin(theta)) / (math.cos(theta) / radius))
    assert r.periodic and np.all(r.limit == 2)
    assert np.allclose(r.v, v, rtol=1e-9)
    assert math.isclose(r.time, c.length / v, rel_tol=1e-9)
    mirrored = solve_qss(c.mirrored(), ConstantGGV(mu))       # a right turn on a negative bank: the same lap
    assert math.isclose(mirrored.time, r.time, rel_tol=1e-12)


@pytest.mark.parametrize("grip", [1.0, 0.8])
def test_constant_force_up_a_grade_closed_form(grip):
    """From rest up a straight of constant slope with a drive cap a and a grip factor: constant acceleration
    grip a - g dz/ds, so t = sqrt(2 L / (grip a - g slope)) (the midpoint step is exact at constant acceleration)."""
    length, rise, a = 80.0, 2.0, 6.0
    c = segments("open", length, elevation={"s": [0.0, length], "value": [0.0, rise]}, grip=grip)
    r = solve_qss(c, ConstantGGV(1.5, ax_drive=a))
    acc = grip * a - G * rise / length
    assert math.isclose(r.time, math.sqrt(2 * length / acc), rel_tol=1e-9)
    assert np.allclose(r.ax, acc, rtol=1e-9) and np.all(r.limit[1:] == 0)


@settings(max_examples=40, deadline=None)
@given(kappa=st.floats(0.002, 0.5), sign=st.sampled_from([1.0, -1.0]), g_lat=st.floats(-3.0, 3.0),
       grip=st.floats(0.6, 1.3), mu=st.floats(0.8, 1.8))
def test_cornering_root_with_bank_and_grip_closed_form(kappa, sign, g_lat, grip, mu):
    """ConstantGGV: |v^2 kappa - g_lat| = grip mu g has the first root v^2 = (grip mu g + sign(kappa) g_lat) /
    |kappa| (the demand at v = 0, |g_lat|, is below the grip here), unless that exceeds v_top."""
    v = cornering_limit(ConstantGGV(mu, v_top=90.0), np.array([sign * kappa]), g_lat=sign * g_lat, grip=grip,
                        v_top=90.0)[0]
    want = math.sqrt((grip * mu * G + g_lat) / kappa)
    assert math.isclose(v, min(want, 90.0), rel_tol=1e-10)


def test_start_and_end_speeds_are_honoured():
    for ggv in (aero_grid(), nonuniform_grid(), ConstantGGV(1.5, ax_drive=8.0)):
        c = track("hilly_open")
        r = solve_qss(c, ggv, v_start=5.0, v_end=3.0)
        assert r.v[0] == 5.0 and r.v[-1] == 3.0 and not r.periodic
        assert np.all(r.v <= r.v_max * (1 + 1e-12))
        stop = solve_qss(c, ggv, v_end=0.5)
        assert stop.v[-1] == 0.5 and stop.v[0] == 0.0


@pytest.mark.parametrize("env", ["grid", "grid_nonuniform", "sampled", "constant"])
def test_bundled_tracks_stay_within_the_envelope(env):
    """Every interval's acceleration (u_i+1 - u_i) / (2 ds) lies within the envelope at the interval's two ends
    (the midpoint step evaluates it in between; a small slack for that), speeds within the cornering limit."""
    ggv = ENVELOPES[env]()
    for name in ("autocross", "endurance", "conemap"):
        c = track(name)
        r = solve_qss(c, ggv)
        assert np.all(r.v <= r.v_max * (1 + 1e-12)) and np.all(np.diff(r.t) > 0)
        a = np.diff(r.v ** 2) / (2 * np.diff(r.s))
        lo = np.minimum(ggv.ax_min(r.v[:-1], r.ay[:-1]), ggv.ax_min(r.v[1:], r.ay[1:]))
        hi = np.maximum(ggv.ax_max(r.v[:-1], r.ay[:-1]), ggv.ax_max(r.v[1:], r.ay[1:]))
        slack = 0.05 * np.maximum(np.abs(lo), np.abs(hi)) + 1e-9
        assert np.all(a <= hi + slack) and np.all(a >= lo - slack), (name, env)


# ---- the envelope look-ups -------------------------------------------------------------------------------------
@pytest.mark.parametrize("env", ["grid", "grid_nonuniform", "constant", "ellipse_drive_cap"])
def test_vectorised_lookup_is_the_passes_lookup(env):
    """The envelope's vectorised ax_max / ax_min are the passes' own look-up (qss_jit.ax_max / ax_min), bit for
    bit: one formula of the bilinear interpolation."""
    ggv = ENVELOPES[env]()
    e = kernel_envelope(ggv)
    rng = np.random.default_rng(2)
    v = np.concatenate((rng.uniform(-5.0, 50.0, 500), [0.0, 40.0, 1e9]))
    ay = np.concatenate((rng.uniform(-1.3, 1.3, 500), [0.0, -1.0, 2.0])) * ggv.ay_max(v)
    for scalar, vector in ((qss_jit.ax_max, ggv.ax_max), (qss_jit.ax_min, ggv.ax_min)):
        assert same(np.array([scalar(float(a), float(b), e) for a, b in zip(v, ay)]), vector(v, ay))


@settings(max_examples=60, deadline=None)
@given(v=st.floats(-10.0, 60.0), r=st.floats(-1.5, 1.5), which=st.sampled_from(["grid", "grid_nonuniform"]))
def test_grid_lookup_is_a_convex_combination_of_its_cell(v, r, which):
    """Bilinear interpolation: the value lies between the smallest and largest of the four table entries of
    its cell (speed clipped to the grid, level to [0, 1]; to rounding where the level sits on a cell edge)."""
    grid = ENVELOPES[which]()
    sp, lev = grid.speed, grid.levels
    ay = r * float(grid.ay_max(v))
    x = min(max(v, sp[0]), sp[-1])
    i = min(max(np.searchsorted(sp, x, side="right") - 1, 0), sp.size - 2)
    q = min(abs(r), 1.0)
    j = min(max(np.searchsorted(lev, q, side="right") - 1, 0), lev.size - 2)
    for table, f in ((grid.ax_max_table, grid.ax_max), (grid.ax_min_table, grid.ax_min)):
        cell = table[i:i + 2, j:j + 2]
        val = float(f(v, ay))
        assert cell.min() - 1e-12 <= val <= cell.max() + 1e-12


def test_lookups_keep_shapes_and_nan():
    grid, const = aero_grid(), ConstantGGV(1.5)
    for ggv in (grid, const):
        assert np.ndim(ggv.ax_max(3.0, 1.0)) == 0 and np.ndim(ggv.ay_max(3.0)) == 0
        assert ggv.ax_min(np.zeros((4, 1)), np.zeros((1, 3))).shape == (4, 3)
        assert np.isnan(ggv.ax_max(np.nan, 1.0)) and np.isnan(ggv.ax_min(1.0, np.nan)) and np.isnan(ggv.ay_max(np.nan))
    ro = np.linspace(0.0, 30.0, 5)
    ro.setflags(write=False)                      # read-only inputs are fine (const memoryviews)
    assert np.all(np.isfinite(grid.ax_max(ro, ro)))


@pytest.mark.parametrize("env", ["grid", "constant", "sampled"])
@pytest.mark.parametrize("name", ["endurance", "conemap", "hilly_closed_banked"])
def test_solve_qss_laps_equals_two_solves(name, env):
    c, ggv = track(name), ENVELOPES[env]()
    flying, standing = qss.solve_qss_laps(c, ggv)
    assert_same_result(flying, solve_qss(c, ggv, standing_start=False))
    assert_same_result(standing, solve_qss(c, ggv, standing_start=True))
    with pytest.raises(ValueError):
        qss.solve_qss_laps(track("autocross"), ggv)


def test_interp_matches_numpy():
    grid = nonuniform_grid()
    e = kernel_envelope(grid)
    nv = grid.speed.size
    xs = np.concatenate((grid.speed, np.linspace(-3.0, 45.0, 997), [np.nan, np.inf, -np.inf, -0.0]))
    nl = grid.levels.size
    H = qss_jit.LAYOUT["HEADER"]
    slopes = H + 3 * nv - 1 + nl + 2 * nv * nl
    for x in xs:
        ref = np.interp(x, grid.speed, grid.ay_max_table)
        for where in (-1, slopes):       # slopes computed inline / precomputed in the pack
            assert same(qss_jit._interp(float(x), e, H, H + nv, nv, where), ref), x


def test_periodic_non_convergence_is_reported(monkeypatch):
    """A periodic lap that runs out of rounds says so (converged False, a note in the event), in both paths."""
    c = track("conemap")                       # needs two rounds
    ggv = aero_grid()
    assert solve_qss(c, ggv).rounds == 2
    monkeypatch.setattr(qss, "_PERIODIC_MAX_ITER", 1)
    fast = solve_qss(c, ggv)
    assert not fast.converged and fast.rounds == 1
    assert np.all(np.isfinite(fast.v)) and math.isfinite(fast.time)
    assert "did not converge in 1 rounds" in fast.convergence_note()
    assert not solve_qss(c, ggv, standing_start=True).converged

    from lapsim.config.loader import load_car
    from lapsim.events import endurance
    from lapsim.events.lap import solve_circuit

    car = load_car("fst05e")
    const = ConstantGGV(1.5, ax_drive=10.0, v_top=35.0)
    assert not solve_qss(c, const).converged
    for result in (solve_circuit(car, c, "lap", ggv=const), endurance.solve(car, c, {}, ggv=const)):
        assert sum("did not converge" in n for n in result.notes) == 1
    monkeypatch.setattr(qss, "_PERIODIC_MAX_ITER", 20)
    for result in (solve_circuit(car, c, "lap", ggv=const), endurance.solve(car, c, {}, ggv=const)):
        assert not any("did not converge" in n for n in result.notes)


def test_lapsim_jit_0_runs_the_same_source_to_the_same_bits():
    """``LAPSIM_JIT=0`` imports the kernel's ``.py`` (not the extension) and runs it as plain Python: the same
    speed traces, bit for bit, on a grid (uniform and not) and the ellipse, periodic and standing laps."""
    here = os.path.dirname(os.path.abspath(__file__))
    code = ("import sys, hashlib; sys.path[:0] = [%r, %r]; from test_qss_jit import ENVELOPES, track;"
            "from lapsim.solvers.qss import solve_qss;"
            "print(sys.modules['lapsim.solvers.qss_jit'].__file__.endswith('qss_jit.py'));"
            "[print(hashlib.sha256(solve_qss(track(t), ENVELOPES[e]()).v.tobytes()).hexdigest())"
            " for t in ('endurance', 'hilly_open') for e in ('grid', 'grid_nonuniform', 'constant')]"
            % (here, os.path.dirname(here)))
    env = dict(os.environ, LAPSIM_JIT="0")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    lines = out.stdout.split()
    assert lines[0] == "True"
    compiled = [hashlib.sha256(solve_qss(track(t), ENVELOPES[e]()).v.tobytes()).hexdigest()
                for t in ("endurance", "hilly_open") for e in ("grid", "grid_nonuniform", "constant")]
    assert lines[1:] == compiled


def test_grid_kernel_pack_is_cached_and_consistent():
    grid = aero_grid()
    e1 = kernel_envelope(grid)
    assert kernel_envelope(grid) is e1
    L = qss_jit.LAYOUT
    assert e1.size == L["HEADER"] + 4 * grid.speed.size - 2 + grid.levels.size + 2 * grid.ax_max_table.size
    assert e1[L["UNIFORM_V"]] == 1.0 and e1[L["UNIFORM_L"]] == 1.0
    e2 = kernel_envelope(nonuniform_grid())
    assert e2[L["UNIFORM_V"]] == 0.0 and e2[L["UNIFORM_L"]] == 0.0


# ---- the lap events around the solve ------------------------------------------------------------------------
CARS = {"fst05e-regen": ["powertrain.regen=true", "accumulator.capacity_kWh=6.0"]}   # endurance: energy-limited
_CARS: dict = {}


def car_and_ggv(name):
    if name not in _CARS:
        from lapsim.config.loader import load_car
        from lapsim.solvers.ggv import car_ggv

        car = load_car(name.replace("-regen", ""), CARS[name])
        _CARS[name] = (car, car_ggv(car))
    return _CARS[name]


def test_energy_channels_with_regen_are_consistent():
    """The energy kernel's bookkeeping with regeneration (its numpy twin is gone): the energy trace starts at e0 and
    accumulates the per-interval energies; recovered energy is counted back, never more than the braking work;
    throttle and brake are shares in [0, 1], never both at a node; power is negative only while braking."""
    from lapsim.events.energy_model import EnergyModel

    car, ggv = car_and_ggv("fst05e-regen")
    em = EnergyModel.of(car)
    assert em.regen and em.electric
    for name in ("autocross", "hilly_open", "hilly_closed_banked"):
        c = track(name)
        res = solve_qss(c, ggv)
        ch = em.channels(c, res, ggv, e0_J=1234.5)
        e = ch["energy_J"]
        assert e[0] == 1234.5
        np.testing.assert_allclose(np.diff(e), ch["e_int"], rtol=1e-12, atol=1e-9)
        ds = np.diff(res.s)
        assert 0.0 < ch["e_regen_J"] <= float(np.sum(ch["b_int"] * ds)) + 1e-9
        th, br = ch["throttle"], ch["brake"]
        assert np.all((0.0 <= th) & (th <= 1.0) & (0.0 <= br) & (br <= 1.0))
        assert not np.any((th > 0.0) & (br > 0.0))
        assert np.all(br[ch["power_W"] < 0.0] > 0.0)


def test_trace_limit_column_fast_path_equals_inference(monkeypatch):
    """The limit column built from the codes equals pandas' own inference from the names (and the object path)."""
    import pandas as pd

    from lapsim.events import lap
    from lapsim.solvers.qss import LIMIT_NAMES

    codes = solve_qss(track("autocross"), aero_grid()).limit
    inferred = pd.DataFrame({"limit": np.asarray(LIMIT_NAMES, dtype=object)[codes]})
    fast = lap.make_frame({"limit": codes})
    assert fast.dtypes.equals(inferred.dtypes) and fast.equals(inferred)
    monkeypatch.setitem(lap._LIMIT_COLUMN, "mode", ("object",))
    plain = lap.make_frame({"limit": codes})
    assert plain.dtypes.equals(inferred.dtypes) and plain.equals(inferred)


def test_a_grid_subclass_is_tabulated_through_its_own_methods():
    """A GGVGrid subclass may override its look-ups: the solver tabulates it (kernel_form) instead of reading its
    tables, while its inherited methods still use the kernel look-ups of its tables."""

    class Halved(GGVGrid):
        def ax_max(self, v, ay):
            return 0.5 * super().ax_max(v, ay)

    base = aero_grid()
    half = Halved(speed=base.speed, ay_max_table=base.ay_max_table, ax_max_table=base.ax_max_table,
                  ax_min_table=base.ax_min_table, levels=base.levels)
    assert half.ax_min(10.0, 3.0) == base.ax_min(10.0, 3.0)
    c = track("autocross")
    assert solve_qss(c, half).time > solve_qss(c, base).time * 1.05
