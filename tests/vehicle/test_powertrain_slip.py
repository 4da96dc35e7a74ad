"""The driven-wheel slip fixed point (issue 5): it converges, or says so.

Before the bracketed fallback the plain iteration κ ← Φ(κ) stopped at its cap of 8 passes with elements still
cycling (a 2-cycle where the rev limit or the launch clutch's rpm is reached through the slip; slow oscillation on
a falling torque curve near the traction limit), and the tables, the upshift speed and the run time then depended
on the parity of the cap: fsae-combustion's first upshift 17.00 m/s (8 passes) or 18.25 m/s (9), 75 m in 4.2011 or
4.1921 s; losi-5t held at 8.5 m/s (8 passes, 9.43 s) or not (9 passes, 8.03 s)."""

import numpy as np
import pytest

from lapsim.config.loader import load_car
from lapsim.errors import SolverError
from lapsim.events.acceleration import solve, solve_batch
from lapsim.track import AccelerationTrack
from lapsim.vehicle.powertrain import DriveBatch, Longitudinal, longitudinal

FROM_REST = AccelerationTrack("from rest", 75.0, 0.0)
CARS = ["fst05e", "fsae-combustion", "losi-5t"]


def _grid(lon, dv=0.05):
    v = np.arange(0.0, min(lon.pt.top_speed_rev() * 1.02, 45.0), dv)
    nv = v.size
    ng = lon.pt.n_gears
    return np.tile(v, ng), np.repeat(np.arange(ng), nv)


def _cap(monkeypatch, n):
    monkeypatch.setattr(Longitudinal, "KAPPA_ITER", n)
    monkeypatch.setattr(DriveBatch, "KAPPA_ITER", n)


@pytest.mark.parametrize("name", CARS)
def test_run_independent_of_the_iteration_cap(name, monkeypatch):
    car = load_car(name)
    out = []
    for n in (8, 9, 20):
        _cap(monkeypatch, n)
        out.append(solve(car, FROM_REST, {}).summary)
    for s in out[1:]:
        for key in ("time_s", "trap_speed_mps", "time_from_rest_s"):
            assert s[key] == pytest.approx(out[0][key], rel=1e-9), key
        assert s["shifts"] == out[0]["shifts"]


@pytest.mark.parametrize("name", CARS)
def test_every_table_element_is_a_fixed_point_or_a_sliding_state(name):
    lon = longitudinal(load_car(name))
    v, g = _grid(lon)
    st = lon.state(v, g)
    assert st.converged.all()
    res = np.abs(lon.slip_residual(v, g, st.kappa))
    # a fixed point, or the engine held at the rev limit / the clutch rpm by the slip (the sliding state)
    held = np.isclose(st.rpm, lon.pt.rev_limit, rtol=1e-9) | np.isclose(st.rpm, lon.pt.clutch_rpm, rtol=1e-9)
    assert np.all((res < 1e-9) | held)
    i = np.flatnonzero(res >= 1e-9)
    assert np.all(np.isfinite(st.ax[i])) and np.all(st.motor_force[i] <= st.torque_force[i] * (1 + 1e-12))
    if name == "fsae-combustion":  # clutch at 9000 rpm in first gear, rev limit 13000 rpm in every gear
        assert np.any(np.isclose(st.rpm[i], 9000.0)) and np.any(np.isclose(st.rpm[i], 13000.0))
    if name == "losi-5t":  # the rev limit through the slip: 14000 rpm from 9.3 m/s, no longer a wall at 8.5 m/s
        assert np.all(np.isclose(st.rpm[i], 14000.0))
        assert solve(load_car(name), FROM_REST, {}).summary["trap_speed_mps"] > 10.0


def test_sliding_state_is_continuous_across_the_rev_limit():
    # fsae-combustion first gear: the rev limit reached through the slip near 17 m/s; ax(v) continuous, no 2-cycle
    lon = longitudinal(load_car("fsae-combustion"))
    v = np.linspace(16.5, 18.5, 401)
    st = lon.state(v, np.zeros(v.size, dtype=np.int64))
    assert st.converged.all()
    assert np.max(np.abs(np.diff(st.ax))) < 0.1   # was a jump of ~6 m/s² between the two phases of the cycle
    assert np.all(np.diff(st.ax) <= 1e-9)          # falling through the window


@pytest.mark.parametrize("name", CARS)
def test_ggv_rows_independent_of_the_iteration_cap(name, monkeypatch):
    from lapsim.vehicle.combined import CombinedEnvelope

    env = CombinedEnvelope(load_car(name))
    V, AY = np.meshgrid(np.linspace(0.0, 40.0, 41), np.linspace(0.0, 15.0, 11))
    out = []
    for n in (8, 9):
        monkeypatch.setattr(Longitudinal, "KAPPA_ITER", n)
        out.append(env.ax_max(V, AY))
        assert env.state(V, AY)[0].converged.all()
    # to the plain iteration's own tolerance (|Δκ| < 1e-9 on a slowly contracting element leaves ~1e-8 in ax);
    # before the fix the rows differed by O(1) (losi-5t: Σ ax 1051.8 with 8 passes, 1462.3 with 9)
    np.testing.assert_allclose(out[1], out[0], rtol=1e-6, atol=1e-6)


def test_batched_fallback_rows_independent_of_the_batch():
    cars = [load_car("losi-5t"), load_car("fsae-combustion"), load_car("fst05e")]
    full = solve_batch(cars, FROM_REST, {})
    for i, car in enumerate(cars):
        one = solve_batch([car], FROM_REST, {"batched": True})[0]
        assert one.summary == full[i].summary and one.trace.equals(full[i].trace)


def _flag(monkeypatch, where):
    """DriveBatch.state flags the elements at speeds ``where(v)`` unconverged (as the kernel does for an element
    with neither a fixed point nor a sliding state)."""
    import dataclasses

    orig = DriveBatch.state

    def fake(self, v, gear, shifting, a_traction=None, full=True, lift=None):
        out = orig(self, v, gear, shifting, a_traction, full, lift)
        bad = where(np.asarray(v))
        if full:
            return dataclasses.replace(out, converged=out.converged & ~bad)
        out["converged"] = out["converged"] & ~bad
        return out

    monkeypatch.setattr(DriveBatch, "state", fake)


def test_unconverged_node_read_by_the_run_raises(monkeypatch):
    _flag(monkeypatch, lambda v: v < 12.0)  # fsae-combustion's clutch window at 11.4-11.55 m/s, first gear
    with pytest.raises(SolverError, match="slip did not converge"):
        solve(load_car("fsae-combustion"), FROM_REST, {})


def test_unconverged_node_never_read_is_a_note(monkeypatch):
    # above the 29.2 m/s trap speed and the last upshift speed compared (gear 5 -> 6 at 35.1 m/s)
    _flag(monkeypatch, lambda v: v > 36.0)
    r = solve(load_car("fsae-combustion"), FROM_REST, {})
    assert any("never reads" in n for n in r.notes)
    monkeypatch.undo()
    assert r.summary == solve(load_car("fsae-combustion"), FROM_REST, {}).summary
