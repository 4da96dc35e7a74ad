"""The compiled longitudinal kernels (lapsim/vehicle/powertrain_jit.py, lapsim/vehicle/brakes_jit.py,
lapsim/solvers/ggv_jit.py) against the numpy implementations they replace (``lapsim.jit.disabled()``).

The kernels follow numpy's operation order and stopping rules, so the two agree to rounding (numpy's SIMD sin /
arcsin vs libm's): every channel, event time and GGV table to 1e-12 relative (in practice bit for bit)."""

from __future__ import annotations

import numpy as np
import pytest

from lapsim import jit
from lapsim.config.loader import load_car
from longitudinal_cars import closed_car


RTOL = 1e-12
BUNDLED = ["fst05e", "fsae-combustion", "losi-5t"]

_BASE = dict(rpm=[0.0, 6000.0, 12000.0], torque=[260.0, 240.0, 120.0], gear_ratios=[3.0, 2.0, 1.5],
             final_drive=3.0, power_limit=50000.0, tires={"load_sensitivity": -1.2e-4, "wheel_inertia": 0.3},
             motor_inertia=0.01, aero={"cl_a": 3.0, "cd_a": 1.2}, motors=1)
#: layouts the kernels follow numpy's stopping rules in (the mixed one: test_mixed_layout_is_compiled)
LAYOUTS = {
    "rear": dict(drive="rear"),
    "front": dict(drive="front"),
    "awd-ideal": dict(drive="all"),
    "awd-split": dict(drive="all", torque_split_front=0.35),
    "awd-split-per-axle": dict(drive="all", torque_split_front=0.4, layout="per_axle", motors=2),
    "awd-split-rear-only": dict(drive="all", torque_split_front=0.0),
    "locked-asym": dict(drive="rear", differential="locked", mass={"left_fraction": 0.46}),
    "lsd-asym": dict(drive="rear", differential="limited_slip", lsd_bias_ratio=2.0, lsd_preload=20.0,
                     mass={"left_fraction": 0.45}),
    "launch-slip": dict(drive="rear", launch_slip_ratio=0.08),
    "per-wheel-tv": dict(drive="rear", layout="per_wheel", motors=2, torque_vectoring=True),
    "clutch": dict(drive="rear", launch_rpm=4000.0),
}


def _car(name):
    if name in BUNDLED:
        return load_car(name)
    kw = {**_BASE, **LAYOUTS[name]}
    if name == "per-wheel-tv":
        kw.pop("power_limit")  # no power limit
    return closed_car(**kw)


def _close(a, b, what="", tol=RTOL):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, what
    if a.dtype.kind in "fc":
        np.testing.assert_allclose(a, b, rtol=tol, atol=max(tol, 1e-12), err_msg=what)
    else:
        np.testing.assert_array_equal(a, b, err_msg=what)


def _same_state(st, ref):
    for f in ref.__dataclass_fields__:
        if getattr(ref, f) is not None:
            _close(getattr(st, f), getattr(ref, f), f)


def _grid(lon, vmax=None):
    vmax = min(lon.pt.top_speed_rev() * 1.05, 60.0) if vmax is None else vmax
    v = np.linspace(0.0, vmax, 201)
    ng = lon.pt.n_gears
    vv = np.tile(v, ng)
    gg = np.repeat(np.arange(ng), v.size)
    ss = np.zeros(vv.shape, dtype=bool)
    ss[::11] = True
    return vv, gg, ss


@pytest.mark.parametrize("name", BUNDLED + list(LAYOUTS))
def test_longitudinal_state(name):
    from lapsim.vehicle.powertrain import longitudinal

    lon = longitudinal(_car(name))
    assert lon._jit_pack() is not None  # compiled
    vv, gg, ss = _grid(lon)
    st = lon.state(vv, gg, ss)
    with jit.disabled():
        ref = lon.state(vv, gg, ss)
    _same_state(st, ref)
    # the best-gear envelope, a (speeds, gears) call whose tire-only roots the kernel solves once per speed
    v = np.linspace(0.5, 40.0, 64)
    ax = lon.ax_max(v)
    with jit.disabled():
        _close(ax, lon.ax_max(v))


@pytest.mark.parametrize("name", BUNDLED)
def test_slip_elements(name):
    from lapsim.vehicle.powertrain import longitudinal

    lon = longitudinal(_car(name))
    vv, gg, _ = _grid(lon)
    a_t = lon.traction_accel(vv)
    kref = np.full(vv.shape, 0.1)
    q = lon.slip_elements(vv, gg, a_t, kref)
    with jit.disabled():
        ref = lon.slip_elements(vv, gg, a_t, kref)
    for key in ref:
        _close(q[key], ref[key], key)


def test_mixed_layout_is_compiled():
    """Ideal all-wheel drive with a unit per axle (mixed tire/motor combinations): compiled too; each element's
    mixed roots stop on their own (numpy's stop together), so the two agree to the roots' tolerances."""
    from lapsim.vehicle.powertrain import DriveBatch, longitudinal, longitudinal_many

    car = closed_car(**{**_BASE, "drive": "all", "layout": "per_axle", "motors": 2})
    lon = longitudinal(car)
    assert lon._jit_pack() is not None
    vv, gg, ss = _grid(lon)
    st = lon.state(vv, gg, ss)
    with jit.disabled():
        ref = lon.state(vv, gg, ss)
    for f in ("ax", "kappa", "fz", "a_traction", "motor_force"):  # (in a drive cut a_traction is the tires' own)
        a, b = getattr(st, f), getattr(ref, f)
        if f == "a_traction":
            a, b = a[~ss], b[~ss]
        np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-8, err_msg=f)
    batch = DriveBatch(longitudinal_many([car]))
    sb = batch.state(vv[None], gg[None], ss[None], np.ones((1, vv.size), dtype=bool))
    for f in ("ax", "kappa", "a_traction", "motor_force"):  # the slip (and the motor speed) to the fixed point's
        loose = f in ("kappa", "motor_force")                 # tolerance
        np.testing.assert_allclose(getattr(sb, f)[0], getattr(st, f), rtol=1e-8 if loose else 1e-12,
                                   atol=1e-8 if loose else 1e-12, err_msg=f)


@pytest.mark.parametrize("name", ["rear", "awd-split-per-axle", "lsd-asym", "launch-slip", "clutch"])
def test_drive_batch_state(name):
    from lapsim.vehicle.powertrain import DriveBatch, longitudinal_many

    base = {**_BASE, **LAYOUTS[name]}
    cars = [closed_car(**base), closed_car(**{**base, "final_drive": 3.6, "torque": [250.0, 250.0, 100.0]})]
    batch = DriveBatch(longitudinal_many(cars))
    assert batch._jit_pack() is not None
    v = np.linspace(0.0, 45.0, 91)
    vv = np.tile(v, (2, 3))
    gg = np.tile(np.repeat(np.arange(3), v.size), (2, 1))
    ss = np.zeros(vv.shape, dtype=bool)
    ss[:, ::7] = True
    valid = np.ones(vv.shape, dtype=bool)
    st = batch.state(vv, gg, ss, valid)
    with jit.disabled():
        ref = batch.state(vv, gg, ss, valid)
    _same_state(st, ref)


@pytest.mark.parametrize("name", BUNDLED)
def test_acceleration_event(name):
    from lapsim.events.acceleration import solve
    from lapsim.track import AccelerationTrack

    track = AccelerationTrack("fs", 75.0, 0.3)
    car = _car(name)
    r = solve(car, track, {})
    with jit.disabled():
        ref = solve(car, track, {})
    assert set(r.summary) == set(ref.summary)
    for key, val in ref.summary.items():
        if isinstance(val, float):
            assert r.summary[key] == pytest.approx(val, rel=RTOL, abs=1e-12), key
        else:
            assert r.summary[key] == val, key
    assert r.notes == ref.notes
    for col in ref.trace.columns:
        if ref.trace[col].dtype == object:
            assert (r.trace[col] == ref.trace[col]).all(), col
        else:
            _close(r.trace[col].to_numpy(), ref.trace[col].to_numpy(), col)


def test_acceleration_batch():
    from lapsim.events.acceleration import solve_batch
    from lapsim.track import AccelerationTrack

    track = AccelerationTrack("fs", 75.0, 0.3)
    cars = [load_car("fsae-combustion", [f"powertrain.final_drive={2.0 + 0.3 * k:.2f}"]) for k in range(4)]
    cars += [load_car("fst05e", [f"aero.cl_a={2.5 + 0.5 * k}"]) for k in range(3)]
    out = solve_batch(cars, track, {})
    with jit.disabled():
        ref = solve_batch(cars, track, {})
    for r, q in zip(out, ref):
        for key in ("time_s", "trap_speed_mps", "time_0_100_s", "traction_limited_s", "power_peak_W"):
            assert r.summary[key] == pytest.approx(q.summary[key], rel=RTOL, abs=1e-12), key
        assert r.summary["shifts"] == q.summary["shifts"]


CHAIN = {"pedal_ratio": 4.0, "balance_bar_front": 0.5, "master_cylinder_diameter_front": 0.0159,
         "master_cylinder_diameter_rear": 0.0191, "caliper_piston_diameter_front": 0.025,
         "caliper_piston_diameter_rear": 0.025, "pad_mu_front": 0.45, "pad_mu_rear": 0.45,
         "rotor_radius_front": 0.09, "rotor_radius_rear": 0.08, "pedal_force_max": 300.0}


@pytest.mark.parametrize("name", BUNDLED + ["hydraulic", "front-only", "rear-only"])
def test_braking_event(name):
    from lapsim.events.braking import solve

    cars = {"hydraulic": lambda: closed_car(brakes=CHAIN, aero={"cl_a": 3.0, "cd_a": 1.2}),
            "front-only": lambda: closed_car(brakes={"balance_front": 1.0}),
            "rear-only": lambda: closed_car(brakes={"balance_front": 0.0})}
    car = cars[name]() if name in cars else _car(name)
    r = solve(car, None, {})
    with jit.disabled():
        ref = solve(car, None, {})
    for key, val in ref.summary.items():
        if isinstance(val, float):
            assert r.summary[key] == pytest.approx(val, rel=RTOL, abs=1e-12), key
        else:
            assert r.summary[key] == val, key
    for col in ref.trace.columns:
        if ref.trace[col].dtype == object:
            assert (r.trace[col] == ref.trace[col]).all(), col
        else:
            _close(r.trace[col].to_numpy(), ref.trace[col].to_numpy(), col)


def _envelope_tables(env, car):
    from lapsim.solvers import ggv

    vt = ggv.top_speed(car, env.lon)
    sp = np.linspace(ggv.DEFAULT_V_MIN, vt, 12)
    ay_pm = env.ay_pm(sp)
    ay = ay_pm[:, None] * np.linspace(0.0, 1.0, 9)[None, :]
    vv = np.broadcast_to(sp[:, None], ay.shape)
    st, best, _pick = env.state(vv, ay)
    return {"v_top": np.array(vt), "ay_pm": ay_pm, "ax_max": env.ax_max(vv, ay), "ax_min": env.ax_min(vv, ay),
            "ax_max_neg_ay": env.ax_max(vv, -ay), "best": best, "kappa": st.kappa, "fz": st.fz}


@pytest.mark.parametrize("name", BUNDLED + ["front", "awd-split", "awd-ideal", "lsd-asym", "hydraulic",
                                            "awd-ideal-per-axle"])
def test_combined_envelope(name):
    """The GGV's point-mass envelope: top speed, ay_pm, the combined ax_max/ax_min tables, the drive state."""
    from lapsim.solvers.ggv import CombinedEnvelope

    if name == "hydraulic":
        car = closed_car(brakes=CHAIN, aero={"cl_a": 3.0, "cd_a": 1.2})
    elif name == "awd-ideal-per-axle":  # a mixed layout: its roots stop element by element (numpy's together)
        car = closed_car(**{**_BASE, "drive": "all", "layout": "per_axle", "motors": 2})
    else:
        car = _car(name)
    env = CombinedEnvelope(car)
    got = _envelope_tables(env, car)
    with jit.disabled():
        ref = _envelope_tables(CombinedEnvelope(car), car)
    for key in ref:
        _close(got[key], ref[key], key, 1e-8 if name == "awd-ideal-per-axle" else RTOL)


def test_ggv_build_without_the_trim():
    """build_ggv's tables given the trimmed lateral limit (the part compiled here)."""
    from lapsim.solvers import ggv

    car = load_car("fst05e")
    ay_max = np.linspace(15.0, 20.0, 30)
    env, speeds = ggv._prepare(car, None, 30, 3.0, None)
    grid = ggv._finish(car, env, speeds, 21, ay_max)
    with jit.disabled():
        env0, speeds0 = ggv._prepare(car, None, 30, 3.0, None)
        ref = ggv._finish(car, env0, speeds0, 21, ay_max)
    _close(speeds, speeds0)
    for f in ("ax_max_table", "ax_min_table"):
        _close(getattr(grid, f), getattr(ref, f), f)


def test_acceleration_tables():
    """The a(v, gear) tables and upshift speeds of a batch (DriveBatch.state with tiles, the node channels)."""
    from lapsim.events.acceleration import prepare_batch

    cars = [load_car("fsae-combustion", ["powertrain.final_drive=2.6"]), load_car("fsae-combustion"),
            load_car("fst05e", ["powertrain.power_limit=40000"]), _car("clutch"), _car("awd-split-per-axle")]
    _l, batches, preps = prepare_batch(cars)
    with jit.disabled():
        _l0, batches0, preps0 = prepare_batch(cars)
    for (tab, vu), (tab0, vu0) in zip(preps, preps0):
        _close(tab, tab0, "table")
        _close(vu, vu0, "v_up")
    for (_b, members, ch), (_b0, members0, ch0) in zip(batches, batches0):
        assert members == members0
        for key in ch0:
            _close(ch[key], ch0[key], key)


def test_integrator_reports_a_run_that_never_finishes():
    """A car that cannot reach the finish is a SolverError on both paths (single and batched)."""
    from lapsim.errors import SolverError
    from lapsim.events.acceleration import solve, solve_batch
    from lapsim.track import AccelerationTrack

    track = AccelerationTrack("fs", 75.0, 0.3)
    weak = closed_car(**{**_BASE, "torque": [0.0, 0.0, 100.0]})  # no torque at rest: never moves
    for path in (jit.disabled, _nullcontext):
        with path():
            with pytest.raises(SolverError, match="did not reach the finish"):
                solve(weak, track, {})
            with pytest.raises(SolverError, match=r"variant\(s\) \[1\]"):
                solve_batch([_car("rear"), weak], track, {})


class _nullcontext:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False
