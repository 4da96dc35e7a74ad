"""Issue 17 conventions: printed units of `_per_` keys, braking distance increasing, MMD/handling unconverged
points reported, the straight-ahead MMD point without a radius."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize("key, unit", [
    ("yaw_rate_gain_per_s", "1/s"), ("yaw_rate_gain_sw_per_s", "1/s"),  # printed "s" before
    ("cn_per_deg_steer", "1/deg"), ("cn_per_deg_beta", "1/deg"),
    ("ay_gain_g_per_deg", "g/deg"), ("ay_gain_sw_g_per_deg", "g/deg"), ("steer_rate_deg_per_s", "deg/s"),
    ("understeer_gradient_deg_per_g", "deg/g"), ("roll_stiffness_front_Nm_per_deg", "N·m/deg"),
    ("wheel_rate_front_N_per_m", "N/m"), ("steering_column_deg_per_Nm", "deg/N·m"),
    ("toe_fy_front_deg_per_kN", "deg/kN"), ("toe_mz_front_deg_per_kNm", "deg/kN·m"),
    ("co2_limit_kg_per_100km", "kg/100 km"),
    ("torque_per_pedal_front", ""), ("co2_kg_per_unit", ""),          # no unit denominator: no unit
    ("time_s", "s"), ("ax_mps2", "m/s²"), ("v_mps", "m/s"), ("distance_to_stop_m", "m"), ("cn", ""),
])
def test_unit_of(key, unit):
    from lapsim.cli.common import unit_of

    assert unit_of(key) == unit


def test_step_steer_gain_printed_per_second(capsys):
    from lapsim.cli.common import print_summary

    print_summary({"yaw_rate_gain_per_s": 3.25}, as_json=False)
    assert capsys.readouterr().out.split() == ["yaw_rate_gain_per_s", "3.25", "1/s"]


def test_braking_distance_increases_and_distance_to_stop_is_its_own_column():
    """Constant deceleration (no aero, load-insensitive μ, ideal balance): s(t) = v0·t − a·t²/2 increasing from 0
    to the stopping distance; distance_to_stop_m = distance_m − s_m (before issue 17 s_m held the latter)."""
    import numpy as np

    from lapsim.constants import G
    from lapsim.events.braking import solve
    from longitudinal_cars import F, H, L, MU, closed_car

    v0 = 20.0
    r = solve(closed_car(brakes={"balance_front": F + MU * H / L}), None, {"speed_mps": v0})
    tr, s = r.trace, r.summary
    t, x = tr["t_s"].to_numpy(), tr["s_m"].to_numpy()
    assert x[0] == 0.0 and np.all(np.diff(x) > 0) and x[-1] == pytest.approx(s["distance_m"], rel=1e-12)
    a = MU * G
    np.testing.assert_allclose(x, v0 * t - 0.5 * a * t * t, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(tr["distance_to_stop_m"], s["distance_m"] - x, rtol=0, atol=1e-12)
    assert tr["distance_to_stop_m"].iloc[-1] == 0.0


def _mmd_speed(**kw):
    import numpy as np

    from lapsim.config.loader import load_car
    from lapsim.solvers.mmd import mmd

    # at 50 km/h the fst05e grid has points with no consistent state (large |β| with steer the other way)
    return mmd(load_car("fst05e"), speed=50 / 3.6, beta_deg=np.array([-6.0, -3.0, 0.0]),
               delta_deg=np.array([-4.0, 0.0, 4.0, 20.0]), **kw)


@pytest.mark.parametrize("free_rolling", [False, True])
def test_mmd_reports_unconverged_points_and_straight_point_has_no_radius(free_rolling):
    """Free rolling, the straight-ahead point's curvature is exactly 0: radius_m was 1/0 = inf with numpy's
    divide-by-zero warning (driven, 1/7e-25 m)."""
    import warnings

    import numpy as np

    with warnings.catch_warnings():
        warnings.simplefilter("error")        # no numpy warning from the solve or the table
        r = _mmd_speed(free_rolling=free_rolling)
        t = r.table()
    ok = r.converged.ravel()
    n_bad = int(np.sum(~ok))
    assert n_bad < ok.size and (free_rolling or n_bad > 0)   # driven: this grid has unconverged points
    assert r.summary["unconverged_points"] == n_bad and r.summary["grid_points"] == ok.size
    assert any(f"{n_bad} of {ok.size} grid points did not converge" in n for n in r.notes) == (n_bad > 0)
    # an unconverged point is not a state: no number of it in the table but the fixed speed
    bad = t[~t["converged"]]
    for col in ("ay_g", "cn", "radius_m", "curvature_1pm", "fz_fl_N", "alpha_rr_deg", "kappa_rl"):
        assert bad[col].isna().all(), col
    assert (bad["v_mps"] == 50 / 3.6).all()
    good = t[t["converged"]]
    assert np.isfinite(good[["ay_g", "cn", "curvature_1pm", "fz_fl_N"]].to_numpy()).all()
    # the path's curvature is Ay/V² (same sign as Ay); straight ahead (β = δ = 0) there is no radius
    np.testing.assert_allclose(good["curvature_1pm"], good["ay_g"] * 9.80665 / (50 / 3.6) ** 2, atol=1e-9)
    straight = t[(t["beta_deg"] == 0) & (t["delta_deg"] == 0)].iloc[0]
    assert straight["converged"] and abs(straight["curvature_1pm"]) < 1e-9 and np.isnan(straight["radius_m"])
    turning = good[good["curvature_1pm"].abs() > 1e-6]
    np.testing.assert_allclose(turning["radius_m"], 1 / turning["curvature_1pm"].abs())
    assert np.isfinite(list(v for v in r.summary.values() if isinstance(v, float))).all()


def test_mmd_plot_has_no_line_across_an_unconverged_gap():
    """A grid line with a gap (converged, not, converged) is drawn as two segments, never bridged."""
    import numpy as np

    from lapsim.plots.mmd import mmd_figure

    r = _mmd_speed()
    # knock out an interior point of the β = 0 line (it converges at δ = −4, 0, 4) as an unconverged one
    r.converged[2, 1] = False
    r.ay_g[2, 1] = r.cn[2, 1] = np.nan
    fig = mmd_figure(r)
    lines = [ln for ln in fig.axes[0].lines if ln.get_gid() and ":" in ln.get_gid()]
    beta0 = [ln for ln in lines if ln.get_gid() == "beta:0"]
    assert len(beta0) == 2                       # δ = −4 alone (a dot), δ = 4 alone: no segment across δ = 0
    ok_points = {(round(a, 12), round(c, 12)) for a, c in zip(r.ay_g[r.converged], r.cn[r.converged])}
    for ln in lines:
        xy = ln.get_xydata()
        assert np.isfinite(xy).all()
        assert all((round(a, 12), round(c, 12)) in ok_points for a, c in xy)
    assert any(t.get_gid() == "note" for t in fig.axes[0].texts)


def test_mmd_cli_notes_and_no_inf(tmp_path, capsys):
    """lapsim mmd fst05e --speed-kph 50: the note on stderr, no warning, no infinite radius in the file."""
    import numpy as np

    from lapsim.cli.main import main
    from lapsim.results.io import read_result

    out = tmp_path / "m.parquet"
    with pytest.raises(SystemExit) as exc:
        main(["mmd", "fst05e", "--speed-kph", "50", "--beta-deg", "-6,-3,0", "--steer-deg", "-4,0,4,20",
              "--out", str(out)])
    assert exc.value.code == 0
    cap = capsys.readouterr()
    assert "note: " in cap.err and "did not converge" in cap.err and "Warning" not in cap.err
    assert "inf" not in cap.out and "unconverged_points" in cap.out
    df, meta = read_result(out)
    assert not np.isinf(df.select_dtypes("number").to_numpy()).any()
    assert meta["summary"]["unconverged_points"] > 0 and meta["notes"]


def test_handling_reports_unconverged_points(monkeypatch):
    """A point below the limit that does not trim: counted, noted, NaN in its row, left out of the fit."""
    import numpy as np

    from lapsim.config.loader import load_car
    from lapsim.solvers import handling as H

    car = load_car("fst05e")
    ref = H.handling(car, radius=15.0, n=12)
    assert ref.summary["unconverged_points"] == 0 and not ref.notes and ref.table["converged"].all()
    calls = {"n": 0}
    real = H.solve_batch

    def flaky(*args, **kw):          # the solver reports the 6th point (ay above the linear fit range) unconverged
        x, conv, *rest = real(*args, **kw)
        calls["n"] += 1
        if calls["n"] == 6:
            conv = np.zeros_like(conv)
        return (x, conv, *rest)

    monkeypatch.setattr(H, "solve_batch", flaky)
    r = H.handling(car, radius=15.0, n=12)
    assert r.summary["unconverged_points"] == 1 and "1 of 11 point(s) below the limit did not trim" in r.notes[0]
    row = r.table.iloc[5]
    assert not row["converged"] and np.isnan(row["steer_deg"]) and np.isnan(row["fz_fl_N"])
    assert row["ay_g"] == pytest.approx(ref.table["ay_g"].iloc[5])
    ok = r.table["converged"].to_numpy()
    np.testing.assert_allclose(r.table[ok].drop(columns="converged").to_numpy(),
                               ref.table[ok].drop(columns="converged").to_numpy(), rtol=1e-9, atol=1e-12)
    assert r.summary["understeer_gradient_deg_per_g"] == pytest.approx(ref.summary["understeer_gradient_deg_per_g"],
                                                                       rel=1e-6)
