"""Per-wheel lap channels (lapsim.events.wheels): loads from the load model at each node's (v, ax, ay), steering,
body slip and slip angles from the steady-state trim at each node's (v, κ).

Physics checked: Σ Fz = m·g + ½ρ·ClA·v² at every node; the lateral and longitudinal transfers are the closed
forms of docs/physics.md ("Wheel loads"); each node's trim channels are the steady-state trim at that node's v and
κ (or, at the cornering limit, the limit trim on its radius within the GGV's tolerance); mirroring the track mirrors
the channels; a state beyond the limit gets no numbers, but a flag and a reason."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.config.loader import load_car
from lapsim.constants import CORNERS, G
from lapsim.events import run_event
from lapsim.events.wheels import COLUMNS, LIMIT_AY_RTOL, trim_along
from lapsim.solvers.ggv import car_ggv, cornering_model
from lapsim.solvers.steady_state import lateral_limit, trim
from lapsim.track import load_track
from lapsim.vehicle.aero import drag_height
from lapsim.vehicle.mass import mass_properties

FZ = [f"fz_{c}_N" for c in CORNERS]


@pytest.fixture(scope="module")
def fst05e():
    return load_car("fst05e")


@pytest.fixture(scope="module")
def cone_lap(fst05e):
    return run_event("lap", fst05e, load_track("conemap-example"), {})


@pytest.fixture(scope="module")
def autocross(fst05e):
    return run_event("autocross", fst05e, load_track("autocross"), {})


def test_columns_and_no_silent_nan(autocross, cone_lap):
    for res in (autocross, cone_lap):
        tr = res.trace
        cols = list(tr.columns)
        i = cols.index("v_max_mps") + 1
        assert cols[i:i + len(COLUMNS)] == list(COLUMNS)     # after the lap's channels, before a line's
        ok = tr["trim_valid"].to_numpy()
        assert tr["trim_valid"].dtype == bool and ok.all()       # the bundled laps trim everywhere
        assert np.isfinite(tr[list(COLUMNS[:-1])].to_numpy()).all()
        assert not any("per-wheel" in n for n in res.notes)


def test_loads_sum_to_weight_plus_downforce(fst05e, autocross, cone_lap):
    m = mass_properties(fst05e).m
    q = 0.5 * fst05e.aero.air_density * fst05e.aero.cl_a
    for res in (autocross, cone_lap):
        tr = res.trace
        v = tr["v_mps"].to_numpy()
        total = tr[FZ].to_numpy().sum(axis=1)
        assert total == pytest.approx(m * G + q * v * v, rel=1e-12, abs=1e-9)
        assert np.ptp(v) > 15.0   # a real lap: the downforce term matters


def test_load_transfers_are_the_closed_forms(fst05e, autocross):
    """ΔF_f·t_f + ΔF_r·t_r = m·ay·h (roll moment over the axles, whatever the roll-stiffness split) and the rear
    axle's gain (m·ax·h + D·z_D)/l (drag D = ½ρ·CdA·v² at the drag height)."""
    tr = autocross.trace
    mp = mass_properties(fst05e)
    geo, aero = fst05e.geometry, fst05e.aero
    v, ax, ay = (tr[c].to_numpy() for c in ("v_mps", "ax_mps2", "ay_mps2"))
    fz = tr[FZ].to_numpy()
    ff, lf = fst05e.mass.front_fraction, fst05e.mass.left_fraction
    W = mp.m * G
    s0 = np.array([W * ff * lf, W * ff * (1 - lf), W * (1 - ff) * lf, W * (1 - ff) * (1 - lf)])
    d = fz - s0 - 0.5 * aero.air_density * aero.cl_a * v[:, None] ** 2 * np.array(
        [aero.balance_front / 2] * 2 + [(1 - aero.balance_front) / 2] * 2)
    roll = (d[:, 1] - d[:, 0]) / 2 * geo.track_front + (d[:, 3] - d[:, 2]) / 2 * geo.track_rear
    assert roll == pytest.approx(mp.m * ay * mp.h, rel=1e-9, abs=1e-6)
    rear_gain = (d[:, 2] + d[:, 3] - d[:, 0] - d[:, 1]) / 2
    drag = 0.5 * aero.air_density * aero.cd_a * v * v
    assert rear_gain == pytest.approx((mp.m * ax * mp.h + drag * drag_height(fst05e)) / mp.l, rel=1e-9, abs=1e-6)


def test_trim_channels_are_the_trim_at_each_node(fst05e, autocross):
    """Every 7th node: the trace's steering, β and α equal a direct steady-state trim at the node's v and κ; a node
    whose trim there does not converge (the cornering limit: the constant-radius arcs, run at the GGV's v_max)
    equals the lateral-limit trim at its speed, within the GGV's tolerance of the node's lateral acceleration."""
    tr = autocross.trace.iloc[::7]
    v, k = tr["v_mps"].to_numpy(), tr["curvature_1pm"].to_numpy()
    model = cornering_model(fst05e)
    R = np.divide(1.0, np.abs(k), out=np.full(k.shape, np.inf), where=k != 0)
    res = trim(model, v, R, np.sign(k))
    conv = res.converged
    assert 0.5 * conv.size < conv.sum() < conv.size      # both kinds of node are checked
    deg = np.degrees
    assert tr["steering_wheel_deg"].to_numpy()[conv] == pytest.approx(deg(res.channels["steering_wheel"][conv]),
                                                                      abs=1e-6)
    assert tr["beta_deg"].to_numpy()[conv] == pytest.approx(deg(res.beta[conv]), abs=1e-6)
    for w, c in enumerate(CORNERS):
        assert tr[f"alpha_{c}_deg"].to_numpy()[conv] == pytest.approx(deg(res.channels["alpha"][conv, w]), abs=1e-6)
    for sg in (-1.0, 1.0):
        sel = ~conv & (np.sign(k) == sg)
        lim = lateral_limit(model, v[sel], direction=sg, detail=True)
        assert np.all(np.abs(k[sel]) / np.abs(lim.c) - 1 <= LIMIT_AY_RTOL)
        assert tr["beta_deg"].to_numpy()[sel] == pytest.approx(deg(lim.beta), abs=1e-6)
        assert tr["steering_wheel_deg"].to_numpy()[sel] == pytest.approx(deg(lim.channels["steering_wheel"]),
                                                                         abs=1e-6)
        assert set(tr["limit"].to_numpy()[sel]) == {"corner"}


def test_straights_and_mirror(fst05e, autocross):
    """On a straight the symmetric car runs straight ahead (δ_sw = β = 0, equal slip angles left and right with
    opposite signs: toe only); the mirrored course mirrors every channel."""
    tr = autocross.trace
    straight = tr["curvature_1pm"].to_numpy() == 0.0
    assert straight.sum() > 100 and fst05e.mass.left_fraction == 0.5
    st = tr[straight]
    assert np.abs(st["steering_wheel_deg"]).max() < 1e-9 and np.abs(st["beta_deg"]).max() < 1e-9
    assert st["alpha_fl_deg"].to_numpy() == pytest.approx(-st["alpha_fr_deg"].to_numpy(), abs=1e-9)
    mir = run_event("autocross", fst05e, load_track("autocross").mirrored(), {}).trace
    for col, other, sign in (("steering_wheel_deg", "steering_wheel_deg", -1), ("beta_deg", "beta_deg", -1),
                             ("fz_fl_N", "fz_fr_N", 1), ("fz_rl_N", "fz_rr_N", 1),
                             ("alpha_fl_deg", "alpha_fr_deg", -1), ("alpha_rr_deg", "alpha_rl_deg", -1)):
        assert mir[col].to_numpy() == pytest.approx(sign * tr[other].to_numpy(), abs=1e-6)


def test_low_speed_steer_is_the_kinematic_one(fst05e):
    """At walking pace the trim is the kinematic (Ackermann) state (Gillespie eq. 6.15 with ay → 0): the rear axle
    rolls along its circle of radius √(R² − b²), so β = asin(b/R) and the road-wheel angle
    atan(l/√(R² − b²)), the steering wheel the ratio times it (the rest, ≤ 0.4 % here: the fronts' partial Ackermann scrub)."""
    l, b = mass_properties(fst05e).l, mass_properties(fst05e).b
    R = np.array([20.0, 50.0, 200.0])
    sw, beta, alpha, ok, why = trim_along(fst05e, np.full(3, 0.5), 1 / R)
    assert ok.all() and why == [None] * 3
    assert sw == pytest.approx(fst05e.steering.ratio * np.arctan(l / np.sqrt(R * R - b * b)), rel=4e-3)
    assert beta == pytest.approx(np.arcsin(b / R), rel=2e-3)
    assert np.abs(alpha).max() < math.radians(0.1)


def test_beyond_the_limit_is_flagged_not_invented(fst05e):
    """A state 5 % above the four-wheel lateral limit at its speed gets NaN channels, ok False and the reason; a
    state within the GGV's tolerance above it gets the limit trim at its speed."""
    v0 = 17.0
    lim = lateral_limit(cornering_model(fst05e), np.array([v0]), direction=1.0, detail=True)
    c_lim = float(lim.c[0])
    v = np.array([v0, v0, 10.0])
    k = np.array([1.05 * c_lim, (1 + LIMIT_AY_RTOL / 3) * c_lim, 1 / 15.0])
    sw, beta, alpha, ok, why = trim_along(fst05e, v, k, ay_max=car_ggv(fst05e).ay_max(v))
    assert ok.tolist() == [False, True, True]
    assert np.isnan(sw[0]) and np.isnan(beta[0]) and np.isnan(alpha[0]).all()
    assert "above the four-wheel lateral limit" in why[0] and why[1:] == [None, None]
    assert beta[1] == pytest.approx(float(lim.beta[0]), abs=1e-9)


def test_linear_start_keeps_the_continuation_branch(fst05e):
    """The nodes far from the limit start from the linear guess (one solve); the result equals the continuation
    from rest for every node (the low-slip branch), on a lap that visits the limit often."""
    tr = run_event("lap", load_car("fsae-combustion"), load_track("conemap-example"), {}).trace
    car = load_car("fsae-combustion")
    v, k = tr["v_mps"].to_numpy(), tr["curvature_1pm"].to_numpy()
    a = trim_along(car, v, k)
    b = trim_along(car, v, k, ay_max=car_ggv(car).ay_max(v))
    assert a[3].all() and b[3].all()
    assert b[0] == pytest.approx(a[0], abs=1e-8) and b[1] == pytest.approx(a[1], abs=1e-8)


def test_banked_and_grip_scaled_nodes_are_flagged(fst05e):
    """The trim has no bank and no grip factor: such nodes are marked (NaN, trim_valid false, a note), the
    loads (the load model at the node's v, ax, ay) are still there."""
    from lapsim.track.types import make_circuit

    base = load_track("circle15")
    n = base.n
    bank = np.where(np.arange(n) < n // 4, 0.05, 0.0)
    circ = make_circuit("banked circle", True, base.mesh, base.s, base.x, base.y, base.heading, base.curvature_node,
                        base.curvature_interval, banking=bank)
    res = run_event("lap", fst05e, circ, {})
    tr = res.trace
    ok = tr["trim_valid"].to_numpy()
    assert (~ok).tolist() == (bank != 0).tolist()
    assert tr["beta_deg"][~ok].isna().all() and tr["beta_deg"][ok].notna().all()
    assert np.isfinite(tr[FZ].to_numpy()).all()
    note = [x for x in res.notes if x.startswith("per-wheel channels")]
    assert len(note) == 1 and f"{int((~ok).sum())} of {n} nodes" in note[0] and "banked" in note[0]


def test_endurance_trace_has_the_channels_per_lap(fst05e):
    res = run_event("endurance", fst05e, load_track("endurance"), {})
    tr = res.trace
    laps = tr["lap"].to_numpy()
    assert tr["trim_valid"].all()
    first, second = tr[laps == 1], tr[laps == 2]
    lap = run_event("lap", fst05e, load_track("endurance"), {}).trace   # the flying lap
    assert second["fz_fl_N"].to_numpy() == pytest.approx(lap["fz_fl_N"].to_numpy(), rel=1e-12)
    assert second["beta_deg"].to_numpy() == pytest.approx(lap["beta_deg"].to_numpy(), abs=1e-9)
    assert first["v_mps"].iloc[0] == 0.0 and first["trim_valid"].all()


def test_curvature_peaks_of_a_measured_track_trim(fst05e):
    """On the measured endurance centreline some nodes sit at a curvature peak above both of their intervals' κ
    (the QSS limits the speed on the intervals): the limit trim there is accepted within that peak, so every node
    trims."""
    from lapsim.events.wheels import curvature_peak

    track = load_track("endurance-centreline")
    assert curvature_peak(track).max() > 1.0 + LIMIT_AY_RTOL
    res = run_event("lap", fst05e, track, {})
    assert res.trace["trim_valid"].all() and not any("per-wheel" in n for n in res.notes)


@settings(max_examples=25, deadline=None)
@given(v=st.floats(1.0, 28.0), r=st.floats(0.0, 0.95))
def test_trims_exist_below_the_limit_and_mirror(fst05e, v, r):
    """Any state below 95 % of the envelope's ay_max(v) (on radii ≥ 3.5 m) trims, and the opposite turn is its
    mirror image (the symmetric car): δ_sw and β change sign, slip angles swap sides with the sign."""
    ggv = car_ggv(fst05e)
    k = min(r * float(ggv.ay_max(v)) / (v * v), 1 / 3.5)
    sw, beta, alpha, ok, why = trim_along(fst05e, np.array([v, v]), np.array([k, -k]),
                                          ay_max=np.full(2, float(ggv.ay_max(v))))
    assert ok.all(), why
    assert sw[1] == pytest.approx(-sw[0], abs=1e-7) and beta[1] == pytest.approx(-beta[0], abs=1e-7)
    assert alpha[1] == pytest.approx(-alpha[0][[1, 0, 3, 2]], abs=1e-7)
