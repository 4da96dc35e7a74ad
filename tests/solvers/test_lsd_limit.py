"""The cornering limit of locked and limited-slip differentials on stiff tires (issue 17).

The repro: an 880 kg FE-like car with friction tires of tiny peak slips (0.5°, κ 0.005), a limited-slip
differential with bias ratio 100: `lapsim ggv` gave ay_max 5.40 m/s² at 60 m/s against 20.48 with `open`, reported
as converged.  Trims exist far above it (natural continuation from low ay reaches 20.1 m/s²): near the
differential's clip the forward-difference Jacobian mixed the locked and the slipping rule, the capped Newton
stalled 0.05 % above a trim, and that failure was taken as a verified bound (docs/physics-cornering.md,
"The limit search on limited-slip cars").

Bounds asserted, per speed, against the open differential's limit ay_o (the same car):

* ay_lsd ≥ ay_o − F_drive/m, F_drive the drive force at the open limit (drag, rolling resistance and induced
  drag).  The limited-slip differential only redistributes that force between the driven wheels
  (|ΔT| ≤ (TBR − 1)/(TBR + 1)·|T_L + T_R|); at worst one wheel carries all of it, and on a friction ellipse a
  wheel's lateral force falls by at most the longitudinal force it takes on (√(C² − F_x²) ≥ C − F_x), so the
  lateral force lost is at most F_drive (measured: 0.7–2.2 of that margin is used);
* ay_lsd ≤ ay_o where the open differential is not traction-limited (its inner driven wheel below half its peak
  slip): then the locked part of the LSD only adds a yaw moment out of the turn that the tires must overcome
  (docs/physics-cornering.md, seed 001), never grip.  At 60 m/s the open car's inner rear is at its peak slip
  (the open rule 2·min(T_L, T_R) caps the drive force), and there the LSD may — and does — corner harder.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.errors import SolverError
from lapsim.solvers import steady_state as ss

REPRO = Path(__file__).resolve().parents[1] / "data" / "fe-880kg-friction.toml"
LSD = ['powertrain.differential="limited_slip"', "powertrain.lsd_bias_ratio=100"]
SPEEDS = np.array([20.0, 40.0, 60.0])


@pytest.fixture(scope="module")
def limits():
    out = {}
    for name, ov in (("open", []), ("lsd", LSD), ("locked", ['powertrain.differential="locked"'])):
        model = ss.CorneringModel(load_car(str(REPRO), ov))
        out[name] = (model, ss.lateral_limit(model, SPEEDS, detail=True))
    return out


def _ay(r):
    return np.abs(r.v * r.v * r.c)


def test_the_limited_slip_limit_no_longer_collapses(limits):
    model, lsd = limits["lsd"]
    om, op = limits["open"]
    ay_o, ay_l = _ay(op), _ay(lsd)
    f_drive = op.channels["fx"][:, 2:].sum(axis=1)
    assert np.all(f_drive > 0)
    assert np.all(ay_l >= ay_o - f_drive / om.m), (ay_l, ay_o)
    assert ay_l[2] > 19.5        # was 5.40 m/s²


@pytest.mark.parametrize("name,j", [("locked", 0), ("lsd", 2)])
def test_the_limit_is_where_natural_continuation_ends(limits, name, j):
    """Independent of the search: small steps from a low-ay trim, each from the last trim, reach 0.999 × the
    reported limit, and nothing trims 0.1 % above it from there.  (A locked differential on these stiff tires
    costs far more than the limited slip's bound: at 20 m/s, R ≈ 36 m, the rear wheels' geometric speed
    difference t/R ≈ 3.6 % is 7 × the peak slip ratio, so the locked axle drives the inner wheel past its peak
    and brakes the outer one — 11.07 against 12.80 m/s² open, a real limit, not an early stop.)"""
    model, r = limits[name]
    v, c = r.v[j:j + 1], r.c[j:j + 1]
    x = ss.trim(model, v, 1.0 / np.abs(0.15 * c), direction=np.sign(c)).x
    for q in np.r_[np.geomspace(0.15, 0.99, 40)[1:], np.linspace(0.99, 0.999, 4)[1:]]:
        x, conv, _, _ = ss.solve_batch(model.trim_residuals, x, [v, c * q])
        assert conv[0], q
    _, conv, _, _ = ss.solve_batch(model.trim_residuals, r.x[j:j + 1], [v, c * 1.001])
    assert not conv[0]


def test_limited_slip_below_open_where_open_is_not_traction_limited(limits):
    om, op = limits["open"]
    _, lsd = limits["lsd"]
    kappa = op.channels["kappa"][:, 2:]
    kp = om.tire_r.peak_slip_ratio(np.array([1000.0]))[0]
    free = np.max(np.abs(kappa), axis=1) < 0.5 * kp      # the inner driven wheel slips most (equal torques)
    assert free[:2].all() and not free[2]
    assert np.all(_ay(lsd)[free] <= _ay(op)[free] * (1 + ss.LIMIT_RTOL))


def test_the_reported_limit_is_a_trim_at_the_branch_end(limits):
    """The limit's own state trims (to the tolerance) and lies inside the validity bounds; 0.1 % below it trims
    from there."""
    model, lsd = limits["lsd"]
    x, conv, _, _ = ss.solve_batch(model.trim_residuals, lsd.x, [lsd.v, lsd.c])
    assert conv.all()
    assert all(w is None for w in ss.validity_errors(model, lsd.v, lsd.c, lsd.x))
    _, conv, _, _ = ss.solve_batch(model.trim_residuals, lsd.x, [lsd.v, lsd.c * 0.999])
    assert conv.all()


def test_a_search_without_a_verified_bracket_is_a_solver_error():
    """The multisection never reports an unverified bracket as the limit: cut to two rounds, it raises."""
    model = ss.CorneringModel(load_car(str(REPRO), LSD))
    v = np.array([60.0])
    c_lo = np.array([4.0 / 3600.0])
    v_s, c_s, x_s = ss._start(model, v, c_lo, mode=np.array([False]))

    def v_of(p, i):
        return v[i]

    def c_of(p, i):
        return p

    with pytest.raises(SolverError, match="no verified bracket"):
        ss._multisection(model, v_of, c_of, np.abs(c_s), np.array([40.0 / 3600.0]), x_s, max_rounds=2)


def test_a_speed_with_an_invalid_limit_state_does_not_move_its_batch_mates():
    """The limited-slip repro car at ~3 m/s: at 3.013 m/s its limit state on the 3 m minimum radius has a slip
    angle beyond the model's validity (about 29°).  That speed alone goes down the minimum-radius ladder; its batch
    mates keep their own limits -- exactly the single-speed calls.  (The whole batch used to move to the 12 m
    radius, and the GGV reported 11.5 m/s² at every low speed, 3.8x the 3 m radius's v²/R.)"""
    from lapsim.solvers.ggv import cornering_model
    from lapsim.solvers.steady_state import lateral_limit

    car = load_car(str(REPRO), ['powertrain.differential="limited_slip"', "powertrain.lsd_bias_ratio=100"])
    model = cornering_model(car)
    speeds = np.array([3.0, 3.0033, 3.013, 3.2, 4.0, 8.0])
    batch = lateral_limit(model, speeds)
    for k, v in enumerate(speeds):
        assert batch[k] == lateral_limit(model, np.array([v]))[0], v
    valid = np.array([0, 1, 3, 4])
    np.testing.assert_allclose(batch[valid], speeds[valid] ** 2 / 3.0, rtol=1e-4)   # at the 3 m radius there


def test_the_ggv_leaves_out_a_speed_without_a_valid_limit_state_and_says_so():
    """`invalid="nan"` (the GGV's mode): the speed whose limit state is invalid is NaN, not the 12 m radius's
    held value; the GGV drops it from its grid, interpolates across it and notes it."""
    from lapsim.solvers.ggv import build_ggv, cornering_model
    from lapsim.solvers.steady_state import lateral_limit

    car = load_car(str(REPRO), ['powertrain.differential="limited_slip"', "powertrain.lsd_bias_ratio=100"])
    speeds = np.array([3.0, 3.013, 3.2, 4.0, 8.0, 20.0])
    ay = lateral_limit(cornering_model(car), speeds, invalid="nan")
    assert np.isnan(ay[1]) and np.all(np.isfinite(np.delete(ay, 1)))
    grid = build_ggv(car, speeds=speeds, n_levels=5)
    assert 3.013 not in grid.speed.tolist() and grid.speed.size == 5
    assert any("no limit state inside the model's validity at 1 speed(s) (3.013 m/s)" in n for n in grid.notes)
    assert float(grid.ay_max(3.013)) < 1.1 * float(grid.ay_max(3.2))
