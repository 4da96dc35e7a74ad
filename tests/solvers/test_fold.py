"""The fold search for the cornering limit (lapsim/solvers/fold.py, fold_jit.py) against the limit multisection.

Both searches of steady_state._limit_search: v on the 9.125 m skid pad in both directions, and |c| at 30 speeds
8..35 m/s with the limit speed on R_MIN (the elements of lateral_limit).  The reference is
steady_state._multisection from the same start trims, which stops within LIMIT_RTOL = 1e-5 below the limit: where
the fold search certifies its answer (ok) it must be at or above the multisection's and within 3e-5 of it.  The
share of certified elements per car is printed (pytest -s) and bounded from below as a regression guard.
"""

from __future__ import annotations

import numpy as np
import pytest

from cornering_cars import car as build_car
from cornering_cars import mf_dict
from lapsim.config.loader import load_car
from lapsim.constants import G
from lapsim.solvers import steady_state as ss


from lapsim.solvers import fold  # noqa: E402
from lapsim.solvers import fold_jit  # noqa: E402

CARS = {
    "fst05e": lambda: load_car("fst05e"),
    "fsae-combustion": lambda: load_car("fsae-combustion"),          # limited-slip differential
    "locked": lambda: build_car(mf_dict(powertrain={"layout": "central", "motors": 1, "differential": "locked"})),
    "compliant": lambda: build_car(mf_dict(compliance={"toe_fy_front_deg_per_kN": 0.25,
                                                       "camber_fy_rear_deg_per_kN": 0.3,
                                                       "toe_mz_front_deg_per_kNm": 5.0,
                                                       "toe_fx_rear_deg_per_kN": 0.1})),
    "awd": lambda: build_car(mf_dict(powertrain={"drive": "all", "layout": "per_wheel", "motors": 4})),
}
#: Lower bounds of the certified share (regression guards; the measured shares are printed).
MIN_OK_SHARE = {"fst05e": 1.0, "fsae-combustion": 0.85, "locked": 0.9, "compliant": 0.9, "awd": 0.9}
SPEEDS = np.linspace(8.0, 35.0, 30)


def skid_problem(model, radius=9.125):
    """The elements of limit_on_radius on the skid pad, both directions (steady_state.limit_search_on_radius)."""
    R = np.array([radius, radius])
    c = np.array([-1.0, 1.0]) / R
    v_hi, v_start = ss._radius_bounds(model, R)
    return np.zeros(2), c, np.ones(2, bool), v_start, v_hi


def lateral_problem(model, speeds=SPEEDS, sgn=1.0, r_min=ss.R_MIN):
    """The elements of lateral_limit (steady_state._lateral_limit): the limit speed on r_min, then |c| per speed."""
    v = np.asarray(speeds, dtype=float)
    c_cap = 1.0 / r_min
    mu = ss.mu_bound(model)
    v_hi0, v_start0 = ss._radius_bounds(model, np.array([r_min]))
    c_hi = np.minimum(1.5 * mu * (model.mg + model.q_cl * v * v) / (model.m * v * v), c_cap)
    c_lo0 = np.minimum(0.3 * mu * G / (v * v), 0.5 * c_cap)
    mv = np.r_[True, np.zeros(v.size, bool)]
    return (np.r_[0.0, v], np.r_[sgn * c_cap, np.full(v.size, sgn)], mv, np.r_[v_start0, c_lo0],
            np.r_[v_hi0, c_hi])


def start_trims(model, vfix, cfix, mv, p_start, ci=None):
    """steady_state._start as _limit_search calls it: (x_start, p_start)."""
    v_s, c_s, x_s = ss._start(model, np.where(mv, p_start, vfix), cfix * np.where(mv, 1.0, p_start), mode=mv,
                              ci=ci)
    return x_s, np.where(mv, v_s, np.abs(c_s))


def multisection(model, vfix, cfix, mv, x_s, p_lo, p_hi, ci=None):
    """steady_state._multisection through the internals of _limit_search."""
    def v_of(p, i):
        return np.where(mv[i], p, vfix[i])

    def c_of(p, i):
        return cfix[i] * np.where(mv[i], 1.0, p)

    return ss._multisection(model, v_of, c_of, p_lo.copy(), p_hi.copy(), x_s.copy(), ci=ci)


def residual(model, p, x, vfix, cfix, mv):
    v = np.where(mv, p, vfix)
    c = cfix * np.where(mv, 1.0, p)
    return np.abs(model.trim_residuals(x, v, c)).max(axis=1)


@pytest.fixture(scope="module")
def solved():
    """Per car: the model and, per search, (problem, start, multisection result, fold result)."""
    out = {}
    for name, make in CARS.items():
        model = ss.CorneringModel(make())
        runs = {}
        for kind, prob in (("skid", skid_problem(model)), ("lateral", lateral_problem(model))):
            vfix, cfix, mv, p_start, p_hi = prob
            x_s, p_lo = start_trims(model, vfix, cfix, mv, p_start)
            p_ms, x_ms = multisection(model, vfix, cfix, mv, x_s, p_lo, p_hi)
            r = fold.fold_search(model, vfix, cfix, mv, x_s, p_lo, p_hi)
            runs[kind] = (prob, (x_s, p_lo), (p_ms, x_ms), r)
        out[name] = (model, runs)
    return out


@pytest.mark.parametrize("name", sorted(CARS))
def test_certified_limits_agree_with_the_multisection(solved, name):
    model, runs = solved[name]
    n_ok = n = 0
    for kind, (prob, _start, (p_ms, _x_ms), r) in runs.items():
        vfix, cfix, mv, p_start, p_hi = prob
        ok = r.ok
        d = r.p / p_ms - 1.0
        # at or above the multisection (within LIMIT_RTOL below the limit) and within 3e-5 of it, except where the
        # fold search went past a first fold to a higher one (the multisection stops at the first:
        # test_the_higher_of_two_humps_is_the_limit)
        assert np.all(r.p[ok] >= p_ms[ok]), (kind, d[ok].min())
        hump = ok & (r.info[:, 10] >= 2) & (d > 3e-5)
        assert np.all(d[ok & ~hump] <= 3e-5), (kind, d[ok & ~hump].max())
        assert hump.sum() <= 2, (kind, hump.sum())
        assert np.all(r.p <= p_hi)
        # the returned states are trims at the returned p, certified or not (never a silent NaN)
        assert np.all(np.isfinite(r.p)) and np.all(np.isfinite(r.x))
        assert np.all(residual(model, r.p, r.x, vfix, cfix, mv) < ss.TOL)
        # not certified: a trim on the branch at or above the start, a lower bound of the limit
        assert np.all(r.p[~ok] >= _start[1][~ok])
        assert np.all(r.p[~ok] <= p_ms[~ok] * (1.0 + 3e-5))
        n_ok += int(ok.sum())
        n += ok.size
        print("%s %s: %d/%d certified, evaluations per element %.1f (+ %.1f residual-only), certification %.1f"
              % (name, kind, ok.sum(), ok.size, r.n_jac.mean(), r.n_res.mean(), r.n_verify.mean()))
    assert n_ok / n >= MIN_OK_SHARE[name]


@pytest.mark.parametrize("name", ["fst05e", "fsae-combustion"])
def test_batch_equals_single_solves_bit_for_bit(solved, name):
    model, runs = solved[name]
    (vfix, cfix, mv, p_start, p_hi), (x_s, p_lo), _, r = runs["lateral"]
    order = np.arange(vfix.size)[::-1]      # another batch: reversed, every element alone
    rr = fold.fold_search(model, vfix[order], cfix[order], mv[order], x_s[order], p_lo[order], p_hi[order])
    for a, b in ((r.p[order], rr.p), (r.x[order], rr.x), (r.ok[order], rr.ok), (r.status[order], rr.status),
                 (r.n_jac[order], rr.n_jac)):
        assert np.array_equal(a, b)
    for i in (0, 7, 19):
        s = fold.fold_search(model, vfix[i:i + 1], cfix[i:i + 1], mv[i:i + 1], x_s[i:i + 1], p_lo[i:i + 1],
                             p_hi[i:i + 1])
        assert np.array_equal(s.p, r.p[i:i + 1]) and np.array_equal(s.x, r.x[i:i + 1])
        assert np.array_equal(s.ok, r.ok[i:i + 1]) and np.array_equal(s.status, r.status[i:i + 1])


def test_stacked_model_equals_single_cars():
    cars = [load_car("fst05e", ["aero.cl_a=%.2f" % cl]) for cl in (2.5, 3.5)]
    models = [ss.CorneringModel(c) for c in cars]
    stacked = ss.CorneringModel.stacked(models)
    single = []
    for m in models:
        prob = lateral_problem(m, SPEEDS[::5])
        x_s, p_lo = start_trims(m, *prob[:4])
        single.append((prob, x_s, p_lo, fold.fold_search(m, *prob[:3], x_s, p_lo, prob[4])))
    cat = [np.concatenate([s[0][j] for s in single]) for j in range(5)]
    x_s = np.concatenate([s[1] for s in single])
    p_lo = np.concatenate([s[2] for s in single])
    ci = np.repeat(np.arange(2), [s[1].shape[0] for s in single])
    r = fold.fold_search(stacked, *cat[:3], x_s, p_lo, cat[4], ci=ci)
    assert np.array_equal(r.p, np.concatenate([s[3].p for s in single]))
    assert np.array_equal(r.x, np.concatenate([s[3].x for s in single]))
    assert np.array_equal(r.ok, np.concatenate([s[3].ok for s in single]))


def test_fold_limits_signature_and_drop_in(solved):
    model, runs = solved["fsae-combustion"]
    (vfix, cfix, mv, p_start, p_hi), (x_s, p_lo), (p_ms, _), r = runs["lateral"]
    p, x, ok = fold.fold_limits(model, vfix, cfix, mv, x_s, p_lo, p_hi)
    assert np.array_equal(p, r.p) and np.array_equal(x, r.x) and np.array_equal(ok, r.ok)
    assert p.shape == (vfix.size,) and x.shape == (vfix.size, model.n_unknowns) and ok.dtype == bool
    # the drop-in search: certified elements whose look past closed from the fold search; the open ones
    # (fold.look_open) search again with the long look past; the rest by the multisection from the highest trim
    # either search met (bit for bit)
    stats = {}
    pl, xl = ss.limit_search(model, vfix, cfix, mv, p_start, p_hi, stats=stats)
    closed = r.ok & ~fold.look_open(r)
    assert np.array_equal(pl[closed], r.p[closed])
    again = stats["again"][0]
    assert np.array_equal(again, np.nonzero(~closed & (r.status != fold_jit.NO_START) & fold.fold_met(r))[0])
    best_p, best_x = r.p.copy(), r.x.copy()
    answered = r.ok.copy()
    for el, r2 in zip(stats["again"], stats["fold_again"]):   # the tiers of fold.LONG_LOOKS
        answered[el] = r2.ok & (r2.p >= best_p[el])         # a certified fold, the highest point met
        up = r2.p > best_p[el]
        best_p[el[up]], best_x[el[up]] = r2.p[up], r2.x[up]
    done = np.nonzero(answered)[0]
    assert np.array_equal(pl[done], best_p[done])
    rest = stats["fallback"]
    assert np.array_equal(rest, np.nonzero(~answered)[0])
    if rest.size:
        p_hot, _ = multisection(model, vfix[rest], cfix[rest], mv[rest], best_x[rest], best_p[rest], p_hi[rest])
        assert np.array_equal(pl[rest], p_hot)
    assert np.all(pl >= p_ms * (1.0 - 3e-5))
    assert np.all(pl >= r.p)                      # never below a trim the fold search met on the branch


def test_fold_next_to_the_differential_clip_is_passed():
    """A limited-slip car whose branch peaks on the slipping piece 5e-6 before the clip, dips and rises again on
    the locked piece to a limit 0.6 % higher (which the multisection's candidates reach): the first maximum is a
    genuine smooth fold, but the states PROBE along the tangent are on another piece of the differential's clip,
    so it is not certified (KINK); the look past follows the branch on to the higher maximum, and certifies it."""
    model = ss.CorneringModel(build_car(mf_dict(powertrain={"layout": "central", "motors": 1,
                                                            "differential": "limited_slip", "lsd_bias_ratio": 2.0,
                                                            "lsd_preload": 10.0})))
    vfix, cfix, mv, p_start, p_hi = lateral_problem(model)
    i = slice(10, 11)
    x_s, p_lo = start_trims(model, vfix[i], cfix[i], mv[i], p_start[i])
    p_ms, _ = multisection(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])
    r = fold.fold_search(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])
    from lapsim.solvers import fold_jit

    assert r.status[0] == fold_jit.FOLD and r.ok[0] and r.info[0, 10] >= 2
    assert p_ms[0] <= r.p[0] <= p_ms[0] * (1.0 + 3e-5)
    # without the look past (MAX_FOLDS 1) the first maximum, next to the clip, is not certified
    cfg = fold_jit.default_config()
    cfg[fold_jit.C_MAX_FOLDS] = 1
    r1 = fold.fold_search(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i], config=cfg)
    assert r1.status[0] == fold_jit.KINK and not r1.ok[0]
    assert r1.p[0] < p_ms[0] * (1.0 - 1e-3)         # the first maximum, below the limit
    assert r1.info[0, 4] != r1.info[0, 6]            # the differential's state beyond the fold differs


def test_the_bound_is_the_limit_when_the_branch_reaches_it(solved):
    model, runs = solved["fst05e"]
    (vfix, cfix, mv, p_start, p_hi), (x_s, p_lo), (p_ms, _), _ = runs["lateral"]
    cap = 0.97 * p_ms
    r = fold.fold_search(model, vfix, cfix, mv, x_s, p_lo, cap)
    from lapsim.solvers import fold_jit

    assert np.all(r.ok) and np.all(r.status == fold_jit.CAP)
    assert np.array_equal(r.p, cap)
    assert np.all(residual(model, r.p, r.x, vfix, cfix, mv) < ss.TOL)


def test_lm_trims_is_the_trim_newton_iteration():
    """fold_jit.lm_trims (the certification's corrector, lazy Jacobians) takes the decisions and iterates of the
    trim kernel's damped Newton (steady_state._newton on the kernel path)."""
    from lapsim.solvers import fold_jit
    from lapsim.solvers import trim_jit

    model = ss.CorneringModel(load_car("fsae-combustion"))
    jt = model.jit_eval()
    rng = np.random.default_rng(1)
    n = 40
    v = rng.uniform(5.0, 25.0, n)
    c = rng.uniform(-0.12, 0.12, n)
    x0 = model.linear_guess(v, c) + rng.normal(0.0, 0.02, (n, model.n_unknowns))
    for stall in ((4, 1e-2), None):
        X, OK, NORM, ITERS, _, _ = ss._newton(model.trim_residuals, x0, [v, c], max_iter=15, lam_fail=1e2,
                                              stall=stall)
        bufs = trim_jit.new_bufs(model.n_unknowns)
        counts = np.zeros((2, 5), dtype=np.int64)
        step = np.full(model.n_unknowns, 0.15)
        for e in range(n):
            x = np.empty(model.n_unknowns)
            ok, iters, ne, nr = fold_jit.lm_trims(
                x0[e], v[e], c[e], jt.PAR[0], jt.kidx, jt.dint[0], jt.TFP, jt.TRP, jt.side, jt.compliant, jt.dint,
                jt.dflt, ss._FD_STEP, ss.TOL, 15, step, 1e2, -1 if stall is None else stall[0],
                0.0 if stall is None else stall[1], counts, *bufs, fold_jit.lm_scratch(model.n_unknowns), x)
            assert ok == OK[e] and iters == ITERS[e]
            assert np.array_equal(x, X[e])
            assert ne <= iters + 1 and nr == iters


def test_evaluations_per_element(solved):
    """Regression guard on the cost (deterministic counts; the multisection needs ≈ 134 per element here)."""
    _, runs = solved["fst05e"]
    r = runs["lateral"][3]
    per = (r.n_jac.sum() + r.n_verify.sum()) / r.p.size
    assert per <= 22.0, per


def test_thread_pool_split_changes_nothing(solved, monkeypatch):
    """Batches are split over the kernels' thread pool (fold.CHUNK_MIN, lapsim.threads); every element's result
    is the one of a single call."""
    from lapsim import threads

    model, runs = solved["fsae-combustion"]
    (vfix, cfix, mv, p_start, p_hi), (x_s, p_lo), _, _ = runs["lateral"]
    monkeypatch.setitem(threads._STATE, "budget", 1)
    one = fold.fold_search(model, vfix, cfix, mv, x_s, p_lo, p_hi)
    monkeypatch.setitem(threads._STATE, "budget", 3)
    monkeypatch.setattr(fold, "CHUNK_MIN", 2)
    split = fold.fold_search(model, vfix, cfix, mv, x_s, p_lo, p_hi)
    for a, b in ((one.p, split.p), (one.x, split.x), (one.ok, split.ok), (one.status, split.status),
                 (one.n_jac, split.n_jac), (one.n_res, split.n_res), (one.n_verify, split.n_verify)):
        assert np.array_equal(a, b)


def test_certified_fold_is_reached_by_continuation_where_the_multisection_stopped_early():
    """A limited-slip variant (a sweep's random draw) on which the multisection stopped at 0.0195 1/m at 24.8 m/s
    (54 % of the limit: its candidates and re-tries failed near the differential's clip; issue 17): the fold
    search follows the branch to its fold at 0.0360 1/m, and the multisection now reaches it too (resumed
    brackets growing after each false failure, the re-try continuing past it).  Independent check: natural-parameter continuation with the trim corrector (small steps,
    each from the last trim) trims all the way to 0.999 of the fold; the trim corrector does not converge 1e-4
    above it from the fold state."""
    ov = ["mass.total=226.3", "mass.front_fraction=0.473", "mass.cg_height=0.221", "aero.cl_a=4.62",
          "aero.balance_front=0.48", "suspension.arb_rate_front=5543", "suspension.arb_rate_rear=8214",
          "suspension.camber_front_deg=-0.51", "suspension.camber_rear_deg=-1.88", "steering.ackermann=0.16",
          "tires.lambda_mu_y=0.912", "tires.lambda_mu_x=1.138"]
    model = ss.CorneringModel(load_car("fsae-combustion", ov))
    vfix, cfix, mv, p_start, p_hi = lateral_problem(model)
    i = slice(19, 20)
    x_s, p_lo = start_trims(model, vfix[i], cfix[i], mv[i], p_start[i])
    r = fold.fold_search(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])
    assert r.ok[0]
    p_fold = r.p[0]
    assert 0.0355 < p_fold < 0.0365
    p_ms, _ = multisection(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])
    assert p_fold * (1 - 3e-5) <= p_ms[0] <= p_fold
    x = x_s.copy()
    v = vfix[i]
    for p in np.r_[np.geomspace(p_lo[0], 0.99 * p_fold, 60)[1:], np.linspace(0.99, 0.999, 10)[1:] * p_fold]:
        x, conv, _, _ = ss.solve_batch(model.trim_residuals, x, [v, cfix[i] * p])
        assert conv[0], p / p_fold
    # the certified fold is a trim, and just above it nothing trims from there
    _, conv, _, _ = ss.solve_batch(model.trim_residuals, r.x, [v, cfix[i] * p_fold * (1 + 1e-4)], max_iter=40)
    assert not conv[0]


def branch_walk(model, v, cfix, x0, p0, ds_far=0.02, ds_near=0.004, drop=0.03, max_steps=2000):
    """Reference for the limit at speed v: pseudo-arclength continuation of the trim branch from the start trim
    (x0, p0 = |c|) with small steps (numpy; forward-difference Jacobians of ``model.trim_residuals``, the fold
    kernel's metric u = W·ln p, corrector to 1e-11), until p has fallen ``drop`` below the highest point met.
    Returns p along the branch (steps ``ds_near`` once du/ds < 0.3)."""
    from lapsim.solvers.fold_jit import W

    k = x0.size

    def res(Z):
        p = np.exp(Z[:, k] / W)
        return model.trim_residuals(Z[:, :k], np.full(len(Z), v), cfix * p)

    def jac(z):
        h = 1e-7 * np.maximum(1.0, np.abs(z))
        Z = np.vstack([z, z + np.diag(h)])
        F = res(Z)
        return F[0], ((F[1:] - F[0]) / h[:, None]).T

    z = np.r_[x0, W * np.log(p0)]
    tau = np.r_[np.zeros(k), 1.0]
    out = [p0]
    for _ in range(max_steps):
        f, J = jac(z)
        t = np.linalg.solve(np.vstack([J, tau]), np.r_[np.zeros(k), 1.0])
        tau = t / np.linalg.norm(t)
        ds = ds_far if tau[k] > 0.3 else ds_near
        zn = z + ds * tau
        for _ in range(30):
            f, J = jac(zn)
            d = np.linalg.solve(np.vstack([J, tau]), np.r_[-f, tau @ (z + ds * tau - zn)])
            zn = zn + d
            if np.abs(d).max() < 1e-11:
                break
        assert np.abs(res(zn[None])).max() < 1e-9, "the reference walk lost the branch"
        z = zn
        out.append(np.exp(z[k] / W))
        if out[-1] < (1.0 - drop) * max(out):
            break
    return np.array(out)


def _peak(p, i):
    """The maximum of the parabola through the walk's points i − 1, i, i + 1 (equally spaced in arclength)."""
    a, b, c = p[i - 1], p[i], p[i + 1]
    den = a - 2.0 * b + c
    return b - 0.125 * (c - a) ** 2 / den if den < 0.0 else b


#: Branches with two humps (issue 17): fsae-combustion's limited-slip branch dips 0.06 % after its first maximum
#: and rises past the differential's clip to one 0.4 % higher (the +0.46 % step of its ay_max(v) at 14.58 m/s);
#: the fst05e with a 3.6 m wheelbase dips 7e-6 and rises 0.3 % higher as the inner rear wheel spins up (a
#: certified first fold, the +0.35 % step at 8.19 m/s); fsae-combustion with a 3.6 m wheelbase dips 0.02 % and
#: rises 0.75 % higher (the step near 21 m/s).
HUMPS = [("fsae-combustion", [], 14.57), ("fst05e", ["geometry.wheelbase=3.6"], 8.18),
         ("fsae-combustion", ["geometry.wheelbase=3.6"], 21.02)]


@pytest.mark.parametrize("name,ov,v", HUMPS)
def test_the_higher_of_two_humps_is_the_limit(name, ov, v):
    """The fold search follows the branch past its first fold (the look past) and certifies the higher maximum;
    the reference is a dense pseudo-arclength walk of the branch from the same start trim."""
    model = ss.CorneringModel(load_car(name, ov))
    vfix, cfix, mv, p_start, p_hi = lateral_problem(model, speeds=np.array([v]))
    i = slice(1, 2)
    x_s, p_lo = start_trims(model, vfix[i], cfix[i], mv[i], p_start[i])
    walk = branch_walk(model, v, cfix[1], x_s[0], p_lo[0])
    tops = [j for j in range(1, walk.size - 1) if walk[j] > walk[j - 1] and walk[j] >= walk[j + 1]]
    first, top = _peak(walk, tops[0]), max(_peak(walk, j) for j in tops)
    assert len(tops) >= 2 and top > first * (1.0 + 2e-3)            # two humps, the second higher
    r = fold.fold_search(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])
    assert r.ok[0] and r.info[0, 10] >= 2                             # certified, past a first fold
    assert abs(r.p[0] / top - 1.0) < 3e-5, (r.p[0], top, first)
    # the production limit is it
    ay = ss.lateral_limit(model.car, np.array([v]))[0]
    assert abs(ay / (r.p[0] * v * v) - 1.0) < 1e-5


#: Humps the first search's look past does not reach and the long look pasts of limit_search do (issue 17): the
#: first search ends on its first fold with its look past open (by its arclength or budget, or a step it could
#: not take), and the branch rises again past it (fsae-combustion at 6.14 m/s: 2.6 % higher, the lower hump it
#: reported from 6.1 to 7.4 m/s; at 6.97 m/s the long look past sees the branch rise above the fold and does not
#: converge there, and the multisection goes on from the highest point it met: 0.9 % higher; with a 2.4 m
#: wheelbase at 10.17 m/s 0.26 % higher, from 9.5 to 10.6 m/s), or the fold is next to a kink and the
#: multisection from the start stopped below it (3.6 m at 19.97 m/s, 0.15 %).
LONG_HUMPS = [("fsae-combustion", [], 6.14, 12.4724), ("fsae-combustion", [], 6.97, 12.7612),
              ("fsae-combustion", ["geometry.wheelbase=2.4"], 10.17, 13.5912),
              ("fsae-combustion", ["geometry.wheelbase=3.6"], 19.97, 16.1574)]


@pytest.mark.parametrize("name,ov,v,ay_top", LONG_HUMPS)
def test_the_long_look_past_reaches_the_higher_hump(name, ov, v, ay_top):
    """The production limit is the branch's highest maximum (the dense walk's, pinned as ay_top to 1e-4), higher
    than the first search's answer; the walk is the reference of the pinned value."""
    model = ss.CorneringModel(load_car(name, ov))
    vfix, cfix, mv, p_start, p_hi = lateral_problem(model, speeds=np.array([v]))
    i = slice(1, 2)
    x_s, p_lo = start_trims(model, vfix[i], cfix[i], mv[i], p_start[i])
    first = fold.fold_search(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])
    # the answer before the long look pasts: the first search's, where certified, else the multisection's from
    # the start trim
    old = first.p[0] if first.ok[0] else multisection(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])[0][0]
    ay = ss.lateral_limit(model.car, np.array([v]))[0]
    assert ay > old * v * v * (1.0 + 1e-3) and ay >= first.p[0] * v * v
    assert abs(ay / ay_top - 1.0) < 1e-4, ay


#: Searches that circle a corner of the branch at its maximum (g jumps sign there) and stop without a fold
#: (NO_CONV, STUCK): their highest point within BR_TOL of the branch, corrected at its own p, is the
#: multisection's start (issue 17; from the start trim the multisection stopped 0.66 % and 0.83 % low).
CORNERS = [("fsae-combustion", ["geometry.wheelbase=3.6"], 21.11), ("fsae-combustion", ["geometry.wheelbase=3.6"], 11.61)]


@pytest.mark.parametrize("name,ov,v", CORNERS)
def test_a_search_stopped_at_a_corner_starts_the_multisection_there(name, ov, v):
    model = ss.CorneringModel(load_car(name, ov))
    vfix, cfix, mv, p_start, p_hi = lateral_problem(model, speeds=np.array([v]))
    i = slice(1, 2)
    x_s, p_lo = start_trims(model, vfix[i], cfix[i], mv[i], p_start[i])
    r = fold.fold_search(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])
    assert not r.ok[0] and r.status[0] in (fold_jit.NO_CONV, fold_jit.STUCK)
    # the returned state is a trim near the top (the start before)
    assert residual(model, r.p, r.x, vfix[i], cfix[i], mv[i])[0] < ss.TOL and r.p[0] > 1.5 * p_lo[0]
    walk = branch_walk(model, v, cfix[1], x_s[0], p_lo[0])
    ay = ss.lateral_limit(model.car, np.array([v]))[0]
    p_ms, _ = multisection(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])
    assert ay > p_ms[0] * v * v * (1.0 + 3e-3)                        # the multisection from the start: low
    assert abs(ay / (walk.max() * v * v) - 1.0) < 3e-4, (ay, walk.max() * v * v)


# ---- tires that saturate through a C1 switch (issue 16 item 6) --------------------------------------------------
def _fst05e_with_tires(tires):
    from pathlib import Path

    from lapsim.config.loader import car_from_dict
    from lapsim.config.toml import read_toml

    path = Path(__file__).resolve().parents[2] / "cars" / "fst05e.toml"
    raw = read_toml(path)
    raw["tires"] = {**tires, "radius": 0.229, "rolling_resistance": 0.015, "wheel_inertia": 0.2}
    return car_from_dict(raw, source=path)


#: The golden config-friction and config-fiala tires on the fst05e.
ANALYTIC = {
    "friction": lambda: _fst05e_with_tires({"model": "friction", "mu_x": 1.45, "mu_y": 1.55,
                                            "load_sensitivity": -1.5e-4, "reference_load": 700.0,
                                            "peak_slip_angle_deg": 7.0, "peak_slip_ratio": 0.1}),
    "fiala": lambda: _fst05e_with_tires({"model": "fiala", "cornering_stiffness": 45000.0,
                                         "longitudinal_stiffness": 60000.0, "mu_static": 1.6, "mu_sliding": 1.4}),
}


def _switch(P, bit, a, b):
    """Bisect the segment a → b (points (fz, κ, α)) of tire row P to where tire_bits' ``bit`` switches: the two
    ends, 1e-13 of the segment apart."""
    from lapsim.tires import tire_jit

    a, b = np.asarray(a, float), np.asarray(b, float)
    on = lambda q: bool(tire_jit.tire_bits(P, q[0], q[1], q[2], 0.0, 1.0) & bit)  # noqa: E731
    assert on(a) != on(b)
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if on(a + mid * (b - a)) == on(a):
            lo = mid
        else:
            hi = mid
    return a + lo * (b - a), a + hi * (b - a)


def _forces_d(P, q):
    from lapsim.tires import tire_jit

    D = np.zeros((3, 4))
    f = tire_jit.tire_point_d(P, q[0], q[1], q[2], 0.0, 1.0, np.zeros(5, np.int64), D)
    return np.array(f), D


#: (tire, bit of tire_bits, segment through the switch (fz N, κ, α rad), C1 or a kink of the forces)
SWITCHES = [("friction", 1, (900.0, 0.02, 0.05), (900.0, 0.12, 0.16), True),          # ρ = 1 (saturation)
            ("friction", 4, (3000.0, 0.0, 0.2), (8000.0, 0.0, 0.2), True),            # Fz* (held peak force)
            ("fiala", 1, (900.0, 0.01, 0.0), (900.0, 0.2, 0.0), True),                # Fx sliding onset
            ("fiala", 2, (900.0, 0.0, 0.01), (900.0, 0.0, 0.3), True),                # Fy sliding onset
            ("fiala", 4, (900.0, 0.5, 0.6), (900.0, 0.5, 1.2), False)]                # S clamped at 1: a kink


@pytest.mark.parametrize("name,bit,a,b,c1", SWITCHES)
def test_the_tires_c1_switches_keep_forces_and_partials_continuous(name, bit, a, b, c1):
    """tire_jit.tire_c1_bits names exactly the switches across which the forces and their partials
    (tire_point_d) are continuous: the fold search treats states either side of those as on one smooth piece."""
    from lapsim.tires import tire_jit

    car = ANALYTIC[name]() if name == "fiala" else _fst05e_with_tires(
        {"model": "friction", "mu_x": 1.45, "mu_y": 1.55, "load_sensitivity": -1.5e-4, "reference_load": 700.0,
         "peak_slip_angle_deg": 7.0, "peak_slip_ratio": 0.1})
    P = tire_jit.pack(car.tires()[0])
    lo, hi = _switch(P, bit, a, b)
    (f0, d0), (f1, d1) = _forces_d(P, lo), _forces_d(P, hi)
    assert np.abs(f1 - f0).max() < 1e-6
    jump = np.abs(d1 - d0).max() / np.abs(d0).max()
    assert bool(tire_jit.tire_c1_bits(P) & bit) == c1
    if c1:
        assert jump < 1e-6, (d0, d1)
    else:
        assert jump > 1e-3, (d0, d1)


@pytest.fixture(scope="module")
def analytic_solved():
    out = {}
    for name, make in ANALYTIC.items():
        model = ss.CorneringModel(make())
        runs = {}
        for kind, prob in (("skid", skid_problem(model)),
                           ("lateral", lateral_problem(model, speeds=np.array([8.0, 12.0, 16.0, 20.0, 25.0, 30.0])))):
            vfix, cfix, mv, p_start, p_hi = prob
            x_s, p_lo = start_trims(model, vfix, cfix, mv, p_start)
            p_ms, _ = multisection(model, vfix, cfix, mv, x_s, p_lo, p_hi)
            r = fold.fold_search(model, vfix, cfix, mv, x_s, p_lo, p_hi)
            runs[kind] = (prob, (x_s, p_lo), p_ms, r)
        out[name] = (model, runs)
    return out


@pytest.mark.parametrize("name", list(ANALYTIC))
def test_folds_next_to_a_c1_switch_are_certified_at_the_multisection(analytic_solved, name):
    """Every element of the skid pad and the lateral limit is certified (the friction tire's folds all lie within
    PROBE of a wheel's saturation: KINK and the multisection before), at or above the multisection from the same
    start and within 3e-5 of it (LIMIT_RTOL below the limit), and their look past closes (p falls DIP below)
    where the friction tire's branch falls on straight past the saturation."""
    model, runs = analytic_solved[name]
    for kind, (prob, _, p_ms, r) in runs.items():
        assert r.ok.all(), (kind, r.status)
        assert np.all(r.p >= p_ms * (1.0 - 1e-12)) and np.all(r.p <= p_ms * (1.0 + 3e-5)), (kind, r.p / p_ms - 1)
    if name == "friction":
        r = runs["lateral"][3]
        assert np.all(r.info[:, 9] == fold_jit.PAST_DIP), r.info[:, 9]


@pytest.mark.parametrize("name,v", [("friction", 8.0), ("friction", 16.0), ("friction", 30.0), ("fiala", 12.0)])
def test_certified_c1_folds_are_the_top_of_a_dense_walk(analytic_solved, name, v):
    """No trim of a dense pseudo-arclength walk of the branch (steps of 0.002, 0.0005 near the top: g turns from
    0.6 to −0.1 within 0.02 of arclength at the saturation; corrector to 1e-11) lies above the certified fold, and
    the walk's top is within 1e-5 of it (the walk's resolution)."""
    model, runs = analytic_solved[name]
    prob, (x_s, p_lo), _, r = runs["lateral"]
    vfix, cfix = prob[0], prob[1]
    e = int(np.nonzero(vfix == v)[0][0])
    walk = branch_walk(model, v, cfix[e], x_s[e], p_lo[e], ds_far=0.002, ds_near=0.0005, max_steps=4000)
    assert walk.max() <= r.p[e] * (1.0 + 1e-9) and walk.max() >= r.p[e] * (1.0 - 1e-5), (walk.max(), r.p[e])


def test_a_second_hump_past_a_c1_fold_is_the_limit():
    """The friction-tire fst05e at 34.75 m/s: the branch dips past its first fold (at a wheel's saturation) and
    rises 0.9 % higher 0.3 of arclength on; the first search's look past stays open, the long look past converges
    on the higher fold (its one-step estimate of a point above it corrected to the branch: not a false
    PAST_HIGHER), and that is the production limit, the top of the dense walk."""
    model = ss.CorneringModel(ANALYTIC["friction"]())
    v = 34.75
    vfix, cfix, mv, p_start, p_hi = lateral_problem(model, speeds=np.array([v]))
    i = slice(1, 2)
    x_s, p_lo = start_trims(model, vfix[i], cfix[i], mv[i], p_start[i])
    walk = branch_walk(model, v, cfix[1], x_s[0], p_lo[0], ds_far=0.002, ds_near=0.0005, max_steps=4000)
    first = fold.fold_search(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i])
    again = fold.fold_search(model, vfix[i], cfix[i], mv[i], x_s, p_lo, p_hi[i], config=fold.long_config(0))
    assert first.ok[0] and fold.look_open(first)[0] and walk.max() > first.p[0] * 1.005
    assert again.ok[0] and again.status[0] == fold_jit.FOLD and again.info[0, 10] >= 2
    ay = ss.lateral_limit(model.car, np.array([v]))[0]
    assert walk.max() * v * v <= ay * (1.0 + 1e-9) and abs(ay / (walk.max() * v * v) - 1.0) < 1e-5
