"""Per-wheel lap channels (lapsim.events.wheels): loads from the load model at each node's (v, ax, ay), steering,
body slip and slip angles from the car's trim table (the steady-state trim tabulated once per car).

Physics checked: Σ Fz = m·g + ½ρ·ClA·v² at every node; the lateral and longitudinal transfers are the closed
forms of docs/physics.md ("Wheel loads"); each node's trim channels are within the stated tolerance of the exact
steady-state trim at that node's v and κ (or, at the cornering limit, the limit trim at its speed within the GGV's
tolerance), and exact at the table's own points; mirroring the track mirrors the channels, an asymmetric car's
right turns are solved, not mirrored; a state beyond the limit gets no numbers, but a flag and a reason."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lapsim.config.loader import load_car
from lapsim.constants import CORNERS, G
from lapsim.events import run_event
from lapsim.events.wheels import COLUMNS, LIMIT_AY_RTOL, build_trim_table, trim_along, trim_table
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
        assert tr["trim_valid"].dtype == bool
        trim_cols = ["steering_wheel_deg", "beta_deg"] + [f"alpha_{c}_deg" for c in CORNERS]
        rest = [c for c in COLUMNS if c != "trim_valid" and c not in trim_cols]
        assert np.isfinite(tr[rest].to_numpy()).all()
        # NaN exactly where trim_valid is false, and a note says how many and why: on these laps only nodes of
        # combined braking into a corner beyond the four-wheel model's combined limit (the point-mass GGV's
        # combined corner is wider there), at most 12 % of the cone lap's nodes, 1 % of the autocross's
        assert (np.isfinite(tr[trim_cols].to_numpy()).all(axis=1) == ok).all()
        assert (~ok).mean() < (0.01 if res.event == "autocross" else 0.12)
        note = [n for n in res.notes if n.startswith("per-wheel channels")]
        assert len(note) == 1 and f"{int((~ok).sum())} of {ok.size} nodes" in note[0]
        assert "path acceleration" in note[0]
        assert (tr["ax_mps2"].to_numpy()[~ok] < 0).all()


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


#: The trim table's interpolation error against the exact per-node trims on the bundled autocross, deg (measured
#: maxima over the three bundled cars: steering wheel 0.62 (fsae-combustion, at r = 0.97 where δ_sw rises by 6° per
#: 0.025 of r), β 0.009, slip angles 0.13; docs/physics-lap.md, "Per-wheel channels").
TOL_SW_DEG, TOL_BETA_DEG, TOL_ALPHA_DEG = 1.0, 0.05, 0.25


def exact_trims(car, v, k):
    """The exact constant-speed trims at the nodes (v, κ) as the per-node solve gave them: the steady-state trim by
    continuation from rest, and where that does not converge (the cornering limit) the lateral-limit trim at the
    node's speed, which must be within the GGV's tolerance of the node's curvature.  Returns (δ_sw, β, α) rad and
    whether each node came from the limit."""
    model = cornering_model(car)
    R = np.divide(1.0, np.abs(k), out=np.full(k.shape, np.inf), where=k != 0)
    res = trim(model, v, R, np.where(k < 0, -1.0, 1.0))
    sw, beta, alpha = res.channels["steering_wheel"].copy(), res.beta.copy(), res.channels["alpha"].copy()
    conv = res.converged
    for sg in (-1.0, 1.0):
        sel = ~conv & (np.where(k < 0, -1.0, 1.0) == sg)
        if sel.any():
            lim = lateral_limit(model, v[sel], direction=sg, detail=True)
            assert np.all(np.abs(k[sel]) / np.abs(lim.c) - 1 <= 2 * LIMIT_AY_RTOL)
            sw[sel], beta[sel], alpha[sel] = lim.channels["steering_wheel"], lim.beta, lim.channels["alpha"]
    return sw, beta, alpha, ~conv


@pytest.mark.parametrize("name", ["fst05e", "fsae-combustion", "losi-5t"])
def test_table_is_the_exact_trim_within_its_tolerance(name):
    """Every 2nd node of the bundled autocross: the table's constant-speed level (ax = 0) at the node's v and κ
    gives steering, β and α within TOL_*_DEG of the exact
    trim at the node's v and κ (at the cornering limit: the lateral-limit trim at its speed), both kinds of node
    checked (the 1:5 losi-5t reaches the limit nowhere here, its top speed ≈ 10 m/s); the table is the car's,
    built once and kept with its GGV."""
    car = load_car(name)
    tr = run_event("autocross", car, load_track("autocross"), {}).trace.iloc[::2]
    v, k = tr["v_mps"].to_numpy(), tr["curvature_1pm"].to_numpy()
    tab = trim_table(car, car_ggv(car))
    # the table's level a = 0 at the nodes' (v, κ): the constant-speed trims
    t_sw, t_beta, t_alpha, ok, why = trim_along(tab, v, k)
    assert ok.all()
    sw, beta, alpha, at_limit = exact_trims(car, v, k)
    assert at_limit.sum() < 0.6 * v.size and (at_limit.any() or name == "losi-5t")   # (the 1:5 car: top speed)
    deg = np.degrees
    assert np.abs(deg(t_sw - sw)).max() <= TOL_SW_DEG
    assert np.abs(deg(t_beta - beta)).max() <= TOL_BETA_DEG
    assert np.abs(deg(t_alpha - alpha)).max() <= TOL_ALPHA_DEG
    assert trim_table(car, car_ggv(car)) is tab
    # the trace at the nodes' own ax: where ax = 0 the constant-speed channels bit for bit
    flat = tr["ax_mps2"].to_numpy() == 0.0
    assert flat.sum() > 10
    assert np.array_equal(tr["steering_wheel_deg"].to_numpy()[flat], deg(t_sw)[flat])


def test_table_points_are_the_trims():
    """At the table's own points (its speeds × levels r = 1 − (1 − u)² up to 0.9) the look-up returns the trim by
    continuation from rest exactly (the continuation in r keeps the low-slip branch; the kinematic part is added back
    as it was taken off), on the car whose branch has two humps near the limit (fsae-combustion)."""
    car = load_car("fsae-combustion")
    tab = trim_table(car, car_ggv(car))
    r = 1.0 - (1.0 - tab.u) ** 2
    sp = tab.speed[1:]
    V, Rl = np.meshgrid(sp, r[(r > 0) & (r <= 0.9)], indexing="ij")
    ref = tab.ay_ref[1, tab.i0, 1:]
    K = (Rl * ref[:, None] / sp[:, None] ** 2).ravel()
    V = V.ravel()
    sw, beta, alpha, ok, why = trim_along(tab, V, K)
    assert ok.all()
    ex = trim(cornering_model(car), V, 1.0 / K, 1.0)
    assert ex.converged.all()
    assert sw == pytest.approx(ex.channels["steering_wheel"], abs=1e-9)
    assert beta == pytest.approx(ex.beta, abs=1e-9)
    assert alpha == pytest.approx(ex.channels["alpha"], abs=1e-9)


def exact_accelerated_trims(car, v, k, ax, steps=10):
    """The exact quasi-steady trims at (v, κ, ax): the car's model accelerated to the path acceleration ax
    (steady_state.accelerated; the brake model where the straight-line force is negative), by continuation in κ
    from the straight at the node's speed; NaN where the continuation does not converge (near the combined limit)."""
    from lapsim.solvers.steady_state import CorneringModel, accelerated, state_channels, braking_drive, solve_batch

    m0 = cornering_model(car)
    mb = CorneringModel(car, drive=braking_drive(car))
    out = np.full((v.size, 6), np.nan)
    for i in range(v.size):
        fz = np.maximum(m0.lm.c0 + m0.lm.c_v2 * v[i] ** 2, 0.0)
        brake = m0.m * ax[i] + m0.q_cd * v[i] ** 2 + (fz * m0.crr).sum() < 0
        m = accelerated(mb if brake else m0, ax[i])
        vv = np.array([v[i]])
        x = m.linear_guess(vv, np.zeros(1))
        for j in range(1, steps + 1):
            c = np.array([k[i] * j / steps])
            x, conv, _, _ = solve_batch(m.trim_residuals, x, [vv, c])
            if not conv[0]:
                break
        else:
            ch = state_channels(m, vv, c, x, utilisation=False)
            out[i] = np.r_[ch["steering_wheel"], x[:, 1], ch["alpha"][0]]
    return out


@pytest.mark.parametrize("name", ["fst05e", "fsae-combustion"])
def test_accelerating_and_braking_nodes_are_the_combined_trims(name):
    """Nodes of the autocross with |ax| > 1 m/s² in a corner: the trace's channels are the exact quasi-steady trim
    at the node's (v, ax, κ) within 2° of steering wheel, 0.8° of β and 1° of slip angle (near the combined limit,
    where the state is ill-conditioned; measured 1.5° / 0.63° / 0.84°), every such node where that trim exists."""
    car = load_car(name)
    tr = run_event("autocross", car, load_track("autocross"), {}).trace
    tr = tr[tr["trim_valid"] & (tr["ax_mps2"].abs() > 1.0) & (tr["curvature_1pm"].abs() > 0.005)].iloc[::2]
    v, k, ax = (tr[c].to_numpy() for c in ("v_mps", "curvature_1pm", "ax_mps2"))
    ex = np.degrees(exact_accelerated_trims(car, v, k, ax))
    got = tr[["steering_wheel_deg", "beta_deg"] + [f"alpha_{c}_deg" for c in CORNERS]].to_numpy()
    good = np.isfinite(ex).all(axis=1)
    # (fsae-combustion's corner exits run at its combined traction limit: no continuation reaches them)
    assert good.sum() >= 10 and (ax[good] < 0).any() and ((ax[good] > 0).any() or name == "fsae-combustion")
    d = np.abs(got[good] - ex[good])
    assert d[:, 0].max() <= 2.0 and d[:, 1].max() <= 0.8 and d[:, 2:].max() <= 1.0


def test_braking_and_traction_in_a_corner_move_the_trim_as_the_load_transfer_implies(fst05e):
    """At 15 m/s on R = 30 m: braking (ax = −8 m/s², the brakes at their balance) moves load to the front: the
    front tires need less slip angle and the rears more for the same lateral force, so the car understeers less
    (less steering-wheel angle, β towards the outside); traction (+5 m/s², rear-wheel drive) moves load to the
    rear: the reverse.  The trim at ax = 0 is the constant-speed one; the channels are the exact combined trims."""
    tab = trim_table(fst05e, car_ggv(fst05e))
    v, k, ax = np.full(3, 15.0), np.full(3, 1 / 30.0), np.array([0.0, -8.0, 5.0])
    sw, beta, alpha, ok, why = trim_along(tab, v, k, ax=ax)
    assert ok.all(), why
    af, ar = alpha[:, :2].mean(axis=1), alpha[:, 2:].mean(axis=1)
    assert sw[1] < sw[0] < sw[2] and beta[1] < beta[0]
    assert af[1] < af[0] < af[2] and ar[2] < ar[0] < ar[1]
    const = trim(cornering_model(fst05e), v[:1], np.array([30.0]), 1.0)
    assert sw[0] == pytest.approx(float(const.channels["steering_wheel"][0]), abs=math.radians(TOL_SW_DEG))
    ex = exact_accelerated_trims(fst05e, v, k, ax)
    assert np.degrees(np.abs(sw - ex[:, 0])).max() <= 0.3 and np.degrees(np.abs(alpha - ex[:, 2:])).max() <= 0.1


def test_asymmetric_car_solves_both_directions():
    """A car with its CG off the centreline is not mirrored: the right-turn half is solved, and its right turns at
    the table's points are the exact right-turn trims (not the left turns mirrored, which differ)."""
    car = load_car("fst05e", ["mass.left_fraction=0.47"])
    ggv = car_ggv(car)
    tab = build_trim_table(car, ggv.speed)
    assert not tab.mirrored
    i = tab.speed.size // 2
    v = np.full(2, tab.speed[i])
    r = 1.0 - (1.0 - tab.u[[5, 10]]) ** 2
    k = -r * tab.ay_ref[0, tab.i0, i] / v ** 2
    sw, beta, alpha, ok, why = trim_along(tab, v, k)
    assert ok.all()
    ex = trim(cornering_model(car), v, 1.0 / np.abs(k), -1.0)
    assert beta == pytest.approx(ex.beta, abs=1e-9) and sw == pytest.approx(ex.channels["steering_wheel"], abs=1e-9)
    left = trim(cornering_model(car), v, 1.0 / np.abs(k), 1.0)
    assert np.abs(left.beta + ex.beta).max() > 1e-4          # the mirror would have been wrong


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
        assert mir[col].to_numpy() == pytest.approx(sign * tr[other].to_numpy(), abs=1e-6, nan_ok=True)
    assert (mir["trim_valid"] == tr["trim_valid"]).all()


def test_low_speed_steer_is_the_kinematic_one(fst05e):
    """At walking pace the trim is the kinematic (Ackermann) state (Gillespie eq. 6.15 with ay → 0): the rear axle
    rolls along its circle of radius √(R² − b²), so β = asin(b/R) and the road-wheel angle
    atan(l/√(R² − b²)), the steering wheel the ratio times it (the rest, ≤ 0.4 % here: the fronts' partial Ackermann scrub)."""
    l, b = mass_properties(fst05e).l, mass_properties(fst05e).b
    R = np.array([20.0, 50.0, 200.0])
    sw, beta, alpha, ok, why = trim_along(trim_table(fst05e, car_ggv(fst05e)), np.full(3, 0.5), 1 / R)
    assert ok.all() and why == [None] * 3
    assert sw == pytest.approx(fst05e.steering.ratio * np.arctan(l / np.sqrt(R * R - b * b)), rel=4e-3)
    assert beta == pytest.approx(np.arcsin(b / R), rel=2e-3)
    assert np.abs(alpha).max() < math.radians(0.1)


def test_beyond_the_limit_is_flagged_not_invented(fst05e):
    """A state 5 % above the four-wheel lateral limit at its speed gets NaN channels, ok False and the reason; a
    state within the GGV's tolerance above it gets the limit trim at its speed (within the table's tolerance)."""
    v0 = 17.0
    lim = lateral_limit(cornering_model(fst05e), np.array([v0]), direction=1.0, detail=True)
    c_lim = float(lim.c[0])
    v = np.array([v0, v0, 10.0])
    k = np.array([1.05 * c_lim, (1 + LIMIT_AY_RTOL / 3) * c_lim, 1 / 15.0])
    sw, beta, alpha, ok, why = trim_along(trim_table(fst05e, car_ggv(fst05e)), v, k)
    assert ok.tolist() == [False, True, True]
    assert np.isnan(sw[0]) and np.isnan(beta[0]) and np.isnan(alpha[0]).all()
    assert "above the four-wheel lateral limit" in why[0] and why[1:] == [None, None]
    assert math.degrees(abs(beta[1] - float(lim.beta[0]))) <= TOL_BETA_DEG
    assert math.degrees(abs(sw[1] - float(lim.channels["steering_wheel"][0]))) <= TOL_SW_DEG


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
    assert (~ok)[bank != 0].all()
    # the only others: where the speed changes at the bank's ends on the limit (ax ≠ 0 at ay_max: beyond the
    # four-wheel combined limit), a handful
    other = ~ok & (bank == 0)
    assert other.sum() <= 4 and (tr["ax_mps2"].to_numpy()[other] != 0).all()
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
    ok = res.trace["trim_valid"].to_numpy()
    ax = res.trace["ax_mps2"].to_numpy()
    peak = curvature_peak(track) > 1.0 + LIMIT_AY_RTOL
    assert peak.sum() > 10 and ok[peak & (np.abs(ax) < 1.0)].all()
    # (the others flagged: combined states beyond the four-wheel combined limit -- mostly hard braking with a
    # little lateral acceleration, where the point-mass GGV allows more than the four-wheel trim -- never one at
    # constant speed)
    assert (ax[~ok] != 0).all() and (ax[~ok] < 0).mean() > 0.95


@settings(max_examples=25, deadline=None)
@given(v=st.floats(1.0, 28.0), r=st.floats(0.0, 0.95), a=st.floats(-0.9, 0.9))
def test_trims_exist_below_the_limit_and_mirror(fst05e, v, r, a):
    """Any state below 95 % of the envelope's ay_max(v) (on radii ≥ 3.5 m) trims at constant speed, and the
    opposite turn is its mirror image (the symmetric car): δ_sw and β change sign, slip angles swap sides with the
    sign; so does a state at a path acceleration a·ax_lim(v) (ay → −ay mirrors at any ax)."""
    ggv = car_ggv(fst05e)
    tab = trim_table(fst05e, ggv)
    k = min(r * float(ggv.ay_max(v)) / (v * v), 1 / 3.5)
    sw, beta, alpha, ok, why = trim_along(tab, np.array([v, v]), np.array([k, -k]))
    assert ok.all(), why
    assert sw[1] == pytest.approx(-sw[0], abs=1e-7) and beta[1] == pytest.approx(-beta[0], abs=1e-7)
    assert alpha[1] == pytest.approx(-alpha[0][[1, 0, 3, 2]], abs=1e-7)
    ax = a * float(ggv.ax_max(v, 0.0) if a > 0 else -ggv.ax_min(v, 0.0))
    sw, beta, alpha, ok, why = trim_along(tab, np.array([v, v]), np.array([k, -k]), ax=np.array([ax, ax]))
    assert ok[0] == ok[1]
    if not ok[0]:
        return
    assert sw[1] == pytest.approx(-sw[0], abs=1e-7) and beta[1] == pytest.approx(-beta[0], abs=1e-7)
    assert alpha[1] == pytest.approx(-alpha[0][[1, 0, 3, 2]], abs=1e-7)


def test_torque_vectoring_limit_row_is_flagged(fst05e):
    """A torque-vectoring car's trim uses equal drive torques while its envelope's limit optimises the allocation:
    the table takes ay_ref from the GGV's ay_max (no second limit search), below the limit it trims, at the limit
    the node is flagged with the torque-vectoring reason (no number)."""
    tv = load_car("fst05e", ["powertrain.torque_vectoring=true"])
    ggv = car_ggv(fst05e)   # (the TV car's own GGV costs seconds per speed: the plain car's ay_max stands in)
    tab = build_trim_table(tv, ggv.speed, ay_max=ggv.ay_max_table)
    assert tab.w.tolist() == [0.0]           # (no longitudinal levels: its trims hold the speed)
    assert tab.ay_ref[1, 0, 1:] == pytest.approx(np.minimum(ggv.ay_max_table, ggv.speed ** 2 / 3.0), rel=1e-12)
    i = tab.speed.size // 2
    v = np.full(3, tab.speed[i])
    k = np.array([0.5, 0.9, 1.0]) * tab.ay_ref[1, 0, i] / v ** 2
    sw, beta, alpha, ok, why = trim_along(tab, v, k)
    assert ok.tolist() == [True, True, False] and np.isnan(sw[2])
    assert "torque vectoring" in why[2]
    ex = trim(cornering_model(tv), v[:2], 1.0 / k[:2], 1.0)
    assert np.degrees(np.abs(beta[:2] - ex.beta)).max() <= TOL_BETA_DEG     # (r = 0.5, 0.9: between table levels)


# ---- suspension travel (damper-pot channels) ---------------------------------------------------------------------
TRAVEL = [f"susp_travel_{c}_m" for c in CORNERS]
DAMPER = [f"damper_travel_{c}_m" for c in CORNERS]


def test_travel_roll_closed_form(fst05e):
    """Pure steady ay: each axle's elastic roll transfer K_axle·φ_axle/t (the load model's roll angles with the
    chassis torsion) moves its wheels ∓ΔF/(k_w + 2·k_b), the bar seeing the difference; the elastic roll moments of
    the two axles sum to the sprung roll moment; no heave; left/right antisymmetric."""
    from lapsim.events.wheels import travel_along
    from lapsim.vehicle.loads import load_model
    from lapsim.vehicle.suspension import axle_rates

    ay = 12.0
    s, d = travel_along(fst05e, np.array([0.0]), np.array([0.0]), np.array([ay]))
    s, d = s[0], d[0]
    lm, mp, susp = load_model(fst05e), mass_properties(fst05e), fst05e.suspension
    moments = 0.0
    for i, axle, t, phi in ((0, "front", fst05e.geometry.track_front, lm.roll_front_per_ay),
                            (2, "rear", fst05e.geometry.track_rear, lm.roll_rear_per_ay)):
        r = axle_rates(fst05e, axle)
        d_f = r.roll_stiffness * phi * ay / t          # elastic transfer per wheel, N
        assert s[i + 1] == pytest.approx(d_f / (r.wheel_rate + 2.0 * r.arb_wheel_rate), rel=1e-12)
        assert s[i] == pytest.approx(-s[i + 1], rel=1e-12)
        # the wheel travel is the suspension roll angle times t/2: the spring and bar moment t²(k_w + 2k_b)/2·φ_s
        phi_s = 2.0 * s[i + 1] / t
        moments += r.roll_stiffness_susp * phi_s
        mr = getattr(susp, f"motion_ratio_{axle}")
        assert d[i:i + 2] == pytest.approx(s[i:i + 2] * mr, rel=1e-15)
    m_roll = (mp.m_sf * (mp.h_s - susp.roll_center_front) + mp.m_sr * (mp.h_s - susp.roll_center_rear)) * ay
    assert moments == pytest.approx(m_roll, rel=1e-12)
    # mirror: ay -> -ay swaps left and right (the outer wheel compresses either way)
    m, _ = travel_along(fst05e, np.array([0.0]), np.array([0.0]), np.array([-ay]))
    assert m[0] == pytest.approx(s[[1, 0, 3, 2]], rel=1e-12)


def test_travel_heave_is_downforce_over_wheel_rate():
    """Pure downforce (no drag couple: cd_a = 0): each wheel compresses by its share of ½ρ·ClA·v² over the wheel
    rate; the bar does not resist a symmetric travel."""
    from lapsim.events.wheels import travel_along
    from lapsim.vehicle.suspension import axle_rates

    car = load_car("fst05e", overrides=["aero.cd_a=0"])
    v = 25.0
    s, _ = travel_along(car, np.array([v]), np.array([0.0]), np.array([0.0]))
    q = 0.5 * car.aero.air_density * car.aero.cl_a * v * v
    bf = car.aero.balance_front
    kf, kr = axle_rates(car, "front").wheel_rate, axle_rates(car, "rear").wheel_rate
    assert s[0] == pytest.approx([q * bf / 2 / kf] * 2 + [q * (1 - bf) / 2 / kr] * 2, rel=1e-12)


def test_travel_is_the_vertical_models_equilibrium():
    """The quasi-steady travel is the transient vertical model's steady state (S·q at constant ax, ay, v),
    with the chassis torsion, the tires in series and the unsprung masses."""
    from lapsim.events.wheels import travel_along
    from lapsim.transient.vertical import vertical_model

    for name in ("fst05e", "fsae-combustion-hardpoints"):
        car = load_car(name, overrides=["suspension.damper_rate_front=1500", "suspension.damper_rate_rear=1500",
                                        "mass.roll_inertia=20", "mass.pitch_inertia=80"])
        vm = vertical_model(car)
        for ax, ay, v in ((0.0, 10.0, 0.0), (6.0, 0.0, 10.0), (-14.0, 9.0, 21.0)):
            s, _ = travel_along(car, np.array([v]), np.array([ax]), np.array([ay]))
            assert np.abs(s[0] - vm.S @ vm.equilibrium(ax, ay, v)).max() < 1e-12


def test_trace_travel_columns(fst05e, autocross):
    """The trace's travel columns are the travel model at each node's (v, ax, ay); a car that gives a roll
    stiffness instead of wheel rates gets NaN travel and a note."""
    from lapsim.events.wheels import travel_along

    tr = autocross.trace
    v, ax, ay = (tr[c].to_numpy(float) for c in ("v_mps", "ax_mps2", "ay_mps2"))
    s, d = travel_along(fst05e, v, ax, ay)
    assert np.array_equal(tr[TRAVEL].to_numpy(), s) and np.array_equal(tr[DAMPER].to_numpy(), d)
    # under braking the fronts compress (bump +) and the rears extend
    brk = ax < -10.0
    assert (s[brk, 0] > 0).all() and (s[brk, 2] < s[brk, 0]).all()
    from tests.conftest import make_car

    car = make_car()       # roll stiffnesses given, no spring rates
    assert travel_along(car, v, ax, ay) is None
    res = run_event("lap", car, load_track("conemap-example"), {})
    assert res.trace[TRAVEL + DAMPER].isna().all().all()
    assert any("susp_travel_*_m" in n for n in res.notes)
