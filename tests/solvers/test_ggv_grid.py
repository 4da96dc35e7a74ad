"""The GGV's speed grid interpolates ay_max to 0.3 % of the direct trim between its nodes (issue 17), and
`lapsim run` takes --mesh and the GGV grid options of `lapsim ggv`.

The old grid (30 evenly spaced speeds) interpolated 10.46 m/s² against the model's 11.33 at 10 m/s on a
long-wheelbase car (−7.7 %); docs/physics-lap.md, "Refinement", has the measurements."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from lapsim.config.loader import load_car
from lapsim.solvers import ggv as ggv_mod
from lapsim.solvers.ggv import build_ggv, refine_speeds, trimmed_lateral_limit

ROOT = Path(__file__).resolve().parents[2]


def _between(speed):
    """Three points inside every interval of the grid (quarter, middle, three quarters)."""
    lo, hi = speed[:-1], speed[1:]
    return np.concatenate([lo + q * (hi - lo) for q in (0.25, 0.5, 0.75)])


@pytest.mark.parametrize("name,ov", [("fst05e", []), ("fst05e", ["geometry.wheelbase=3.6"]),
                                     ("fst05e", ["geometry.wheelbase=2.4"]), ("fsae-combustion", []),
                                     ("fsae-combustion", ["geometry.wheelbase=2.4"]),
                                     ("fsae-combustion", ["geometry.wheelbase=3.6"]),
                                     ("losi-5t", []), ("losi-5t", ["geometry.wheelbase=3.6"])])
def test_interpolated_ay_max_within_0p3_percent_of_the_trim(name, ov):
    """Three points in every interval against the direct trim, but for the intervals of the steps of ay_max(v)
    the check passes bisected (at most AY_STEP_H wide: no interpolation follows a step; the GGV notes them)."""
    car = load_car(name, ov)
    g = build_ggv(car)
    steps = ggv_mod.grid_steps(g.speed, g.ay_max_table)
    assert all(b - a <= ggv_mod.AY_STEP_H for a, b, _ in steps)
    keep = ~np.isin(g.speed[:-1], [a for a, _, _ in steps])
    lo, hi = g.speed[:-1][keep], g.speed[1:][keep]
    v = np.concatenate([lo + q * (hi - lo) for q in (0.25, 0.5, 0.75)])
    ay = trimmed_lateral_limit(car, v)
    err = np.abs(g.ay_max(v) / ay - 1.0)
    assert err.max() <= 3e-3, (v[np.argmax(err)], err.max())


def test_a_step_of_ay_max_is_bisected_and_noted():
    """fsae-combustion with a 3.6 m wheelbase: ay_max(v) steps by 0.76 % at 20.985 m/s (the branch from the start
    trim gains its second hump there: docs/physics-cornering.md, "Branches with two humps", case (c)).  The old
    grid had nodes 20.87 and 22.86 m/s either side (−0.58 % between them); the check passes put nodes within
    AY_STEP_H either side of the step, and the GGV says so in its notes."""
    car = load_car("fsae-combustion", ["geometry.wheelbase=3.6"])
    g = build_ggv(car)
    steps = ggv_mod.grid_steps(g.speed, g.ay_max_table)
    assert len(steps) == 1
    a, b, rel = steps[0]
    assert 20.97 < a < b < 21.0 and 6e-3 < rel < 9e-3
    lo, hi = trimmed_lateral_limit(car, np.array([a, b]))
    assert hi / lo - 1.0 > 6e-3          # the trims themselves step: not an artefact of the grid
    assert any("steps at 1 speed(s)" in n and "20.98" in n for n in g.notes)


def test_the_kink_at_the_minimum_radius_is_a_node():
    """Below the limit speed on R_MIN = 3 m ay_max is constant (the 3 m state), above it it rises: that speed
    is a grid node, so the constant part is exact and the rise starts at a node."""
    from lapsim.solvers.steady_state import lateral_limit

    car = load_car("fst05e", ["geometry.wheelbase=3.6"])
    g = build_ggv(car)
    _, v_min = lateral_limit(car, g.speed[:2], limit_speed=True)
    assert np.any(g.speed == v_min)
    k = int(np.nonzero(g.speed == v_min)[0][0])
    assert np.all(g.ay_max_table[:k + 1] == g.ay_max_table[0]) and g.ay_max_table[k + 1] > g.ay_max_table[k]


@settings(max_examples=40, deadline=None)
@given(vk=st.floats(4.0, 12.0), curv=st.floats(0.05, 3.0), decay=st.floats(0.5, 6.0),
       slope=st.floats(0.0, 0.4), n=st.integers(8, 30))
def test_refinement_reaches_its_tolerance_on_smooth_curves_with_a_kink(vk, curv, decay, slope, n):
    """A synthetic ay_max(v): constant up to vk, then a steep rise that flattens (the shape of the trimmed limit);
    the refined grid interpolates it within 3 × AY_REFINE_RTOL everywhere (the estimate is second-order), for
    rises at least half a base spacing wide (a narrower feature between base nodes is invisible to any estimate
    from the nodes; the trimmed limits' rise is 2–6 base spacings wide)."""
    assume(decay >= 0.5 * 33.0 / (n - 1))
    a0 = 10.0

    def f(v):
        u = np.maximum(v - vk, 0.0)
        return a0 + curv * decay * (1.0 - np.exp(-u / decay)) * 3.0 + slope * u

    def solve(lists):
        return [None if s is None else (f(s), [vk]) for s in lists]

    base = np.linspace(3.0, 36.0, n)
    (speeds, ay), = refine_speeds([base], solve)
    assert np.all(np.diff(speeds) > 0) and np.any(speeds == vk)
    dense = np.linspace(3.0, 36.0, 4000)
    err = np.abs(np.interp(dense, speeds, ay) / f(dense) - 1.0)
    assert err.max() <= 3 * ggv_mod.AY_REFINE_RTOL


@settings(max_examples=40, deadline=None)
@given(vs=st.floats(6.5, 35.0), jump=st.floats(2.5e-3, 3e-2), up=st.booleans(), n=st.integers(8, 30))
def test_check_passes_bisect_a_step_and_cost_nothing_on_smooth_curves(vs, jump, up, n):
    """A synthetic ay_max(v) with a step of 0.25–3 % at vs (either sign, anywhere above the kink, also between
    base nodes where the second differences see it only as a slope change): the interpolation is within 0.3 % on
    a dense grid but for the step grid_steps names (nodes within AY_STEP_H either side of it), and a step the
    interpolation would miss by more than 0.3 % is named.  The same
    curve without the step needs no check solve at all (the cost of a sweep variant)."""
    a0 = 10.0
    vk = 6.0
    sign = 1.0 if up else -1.0

    def smooth(v):
        u = np.maximum(v - vk, 0.0)
        return a0 + 6.0 * (1.0 - np.exp(-u / 4.0)) + 0.1 * u

    def stepped(v):
        return smooth(v) * np.where(v >= vs, 1.0 + sign * jump, 1.0)

    calls = []

    def solver(f):
        def solve(lists):
            calls.append(sum(0 if s is None else s.size for s in lists))
            return [None if s is None else (f(s), [vk]) for s in lists]
        return solve

    assume(vs > vk + 0.5)     # (below the kink ay_max is the R_MIN state: constant, no step)
    base = np.linspace(3.0, 36.0, n)
    (speeds, ay), = refine_speeds([base], solver(stepped))
    steps = ggv_mod.grid_steps(speeds, ay)
    assert len(steps) <= 1 and (steps or jump < 6e-3)      # a step the interpolation would miss by > 0.3 %
    dense = np.linspace(3.0, 36.0, 6000)
    for lo, hi, rel in steps:
        assert lo < vs <= hi and hi - lo <= ggv_mod.AY_STEP_H and rel * sign > 0
        dense = dense[(dense < lo) | (dense > hi)]
    err = np.abs(np.interp(dense, speeds, ay) / stepped(dense) - 1.0)
    assert err.max() <= 3e-3
    calls.clear()
    refine_speeds([base], solver(smooth))
    assert len(calls) <= 1 + ggv_mod.AY_REFINE_PASSES      # the estimate's passes only


def test_a_given_speed_grid_is_used_as_it_is():
    car = load_car("fst05e")
    sp = np.array([4.0, 11.0, 20.0, 30.0])
    assert np.array_equal(build_ggv(car, speeds=sp).speed, sp)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "lapsim.cli.main", *args], capture_output=True, text=True,
                          cwd=ROOT)


def test_run_takes_mesh_and_the_ggv_grid_options():
    import json

    base = _cli("run", "lap", "fst05e", "--track", "endurance", "--no-write", "--json")
    other = _cli("run", "lap", "fst05e", "--track", "endurance", "--mesh", "2", "--speeds", "12", "--levels", "11",
                 "--v-min", "4", "--no-write", "--json")
    assert base.returncode == 0 and other.returncode == 0, other.stderr
    t0, t1 = json.loads(base.stdout)["time_s"], json.loads(other.stdout)["time_s"]
    assert t0 != t1 and abs(t1 / t0 - 1.0) < 5e-3
    # options an event does not use are refused (exit 2, one line)
    for args, word in ((("--mesh", "1"), "--mesh"), (("--speeds", "12"), "--speeds")):
        p = _cli("run", "skidpad", "fst05e", *args, "--no-write")
        lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
        assert p.returncode == 2 and len(lines) == 1 and word in lines[0], p.stderr
    p = _cli("run", "lap", "fst05e", "--track", "endurance", "--v-min", "0", "--no-write")
    assert p.returncode == 2 and "--v-min" in p.stderr


def test_run_and_ggv_share_the_grid_option_decorator():
    from lapsim.cli.ggv import ggv
    from lapsim.cli.run import run

    def opts(cmd):
        return {o.name: (o.opts, o.type.name, o.default) for o in cmd.params if o.name in ("n_speeds", "n_levels",
                                                                                           "v_min")}

    assert opts(run) == opts(ggv) and len(opts(run)) == 3


def test_an_edge_point_at_the_top_of_the_drive_curve_is_the_steady_state():
    """A 10 000-variant sweep variant whose grid node 34.83 m/s lies where the edge ay = ay_pm(v) puts the driven
    wheels at the top of Fx(κ): the slip fixed point does not settle there (dFx/dκ = 0) and the build failed.
    The edge is the steady state by the definition of ay_pm: ax_max there is 0 (to the root tolerance), the
    envelope builds, and inside the edge the fixed point converges as before."""
    import numpy as np

    from lapsim.config.loader import load_car
    from lapsim.solvers import ggv as G

    car = load_car("fst05e", ["aero.cl_a=3.6818181818181817", "mass.front_fraction=0.4383838383838384"])
    env, speeds = G._prepare(car, None, G.DEFAULT_N_SPEEDS, G.DEFAULT_V_MIN, None)
    v = speeds[18:19]
    edge_ay = env.ay_pm(v)
    ax, ok = env._ax_conv(v, edge_ay)
    assert not ok.any() and abs(ax[0, 0]) < 1e-5          # the case: unconverged, at ax = 0 to the tolerance
    inside = env._ax_conv(v, edge_ay * (1 - 1e-6))[1]
    assert inside.all()
    grid = G.build_ggv(car)
    assert np.all(grid.ax_max_table[:, -1] >= 0.0) and np.all(grid.ax_max_table[:, -1] < 1e-4)


def test_a_speed_whose_limit_may_be_a_lower_hump_is_noted():
    """Issue 17: a branch with two humps reports the higher one or says it could not.  fsae-combustion with a
    2.4 m wheelbase has GGV speeds where a fold was met and no look past could follow the branch until p fell 3 %
    below it (fold.look_open after every tier): the GGV names them in its notes, and the lap events and
    ``lapsim ggv`` pass them on; the bundled cars' own GGVs need no such note."""
    g = build_ggv(load_car("fsae-combustion", ["geometry.wheelbase=2.4"]))
    humps = [n for n in g.notes if "Branches with two humps" in n]
    assert len(humps) == 1 and "m/s" in humps[0]
    shown = humps[0].split("of the GGV (")[1].split(" m/s")[0].split(", ")     # the nodes, not the check speeds
    assert all(np.min(np.abs(g.speed - float(x))) < 5e-3 for x in shown if x != "...")
    for name in ("fst05e", "fsae-combustion"):
        assert build_ggv(load_car(name)).notes == ()
    p = _cli("ggv", "fsae-combustion", "--set", "geometry.wheelbase=2.4", "--no-write", "--json")
    assert p.returncode == 0 and "note: ay_max at" in p.stderr


def test_hump_note_tells_its_speeds_apart():
    """The nodes either side of a bisected step lie mm/s apart: the note shows as many decimals as tell them apart
    (it printed "34.30, 34.30")."""
    from lapsim.solvers.ggv import hump_notes

    assert "(34.30, 34.53 m/s)" in hump_notes([34.53, 34.30])[0]
    assert "(34.296, 34.299, 34.530 m/s)" in hump_notes([34.2961, 34.2989, 34.53])[0]
    assert hump_notes([]) == ()
