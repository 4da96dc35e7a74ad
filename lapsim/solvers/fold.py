"""The steady-state cornering limit as the fold of the trim branch: a fast, certified alternative to the limit
multisection of :mod:`lapsim.solvers.steady_state`.

The limit searched by ``steady_state._limit_search`` — the largest speed v on a curvature c (the skid pad), or
the largest |c| at a speed v (the GGV's lateral limit) — is the end of the branch of trims R(x; v, c) = 0
followed upwards from a low-slip start trim (docs/physics-cornering.md, **Limit**).  At a smooth end the trim
Jacobian J = ∂R/∂x is singular and the searched parameter p has a quadratic maximum along the branch: a turning
point (fold).  :func:`fold_limits` follows the branch with pseudo-arclength steps and converges on that maximum
(the compiled kernel :func:`lapsim.solvers.fold_jit.fold_search`; method and equations in its docstring:
Keller's bordered tangent/corrector system, the fold condition du/ds = 0 of Seydel, *Practical Bifurcation and
Stability Analysis*, 3rd ed. 2010, §5.4, solved by a safeguarded secant), then certifies the answer per element:

1. the search converged to a fold approached with p growing (du/ds > 0 before it, du/ds → 0 with
   d²u/ds² < 0 there: a maximum), at a trim (|R|∞ < steady_state.TOL) — or the branch reached p_hi with a trim
   there (the limit is the caller's bound);
2. the model is smooth around it: the states ±PROBE along the tangent lie on the same piece of every non-smooth
   operation of the model as the fold (tire clipping at the validity range, the Magic Formula's E ≤ 1 and G ≥ 0
   clamps and sign switches, a lifted wheel, the limited-slip differential's clip: ``fold_jit._branch``) — the
   tires' switches across which their forces stay continuously differentiable excepted (the friction tire's
   saturation and held peak, the Fiala tire's sliding onsets: ``tire_jit.tire_c1_bits``, ``fold_jit._kink_mask``;
   g = du/ds is continuous across them);
3. (``verify``) a trim at p·(1 + 2e-5) fails from the fold state, with the corrector of ``steady_state._retry``'s
   verified brackets (the damped Newton of ``trim_jit.trim_newton``: 15 iterations, λ_fail 1e2, stall (4, 1e-2);
   ``fold_jit.lm_trims``, the same iterates with a trial point's Jacobian only evaluated when a step follows).

The search then looks past the fold (``fold_jit``'s module docstring, "The look past"): it follows the branch on
while p falls, and where the branch rises again converges on the next maximum; the highest fold met is the
result, certified by 1–3.  Where the branch rose above it past a fold and the search did not converge there, the
element is not certified (``higher``).  :func:`look_open` names the elements whose look past ended before p had
fallen ``fold_jit.DIP`` below the highest fold; ``steady_state.limit_search`` searches those again with the longer
look pasts of :data:`LONG_LOOKS` (:func:`long_config`) and records where none closed (:func:`fold_met`: the
answer may be a lower hump, said in the callers' notes).

Elements that fail any of these are returned with ``ok`` False (and the highest trim the search met, a valid lower
bound and warm start); :func:`limit_search` solves those with the existing multisection, from that trim where
``higher``.  Every element's result
depends only on its own inputs: a batch equals the single solves bit for bit (batches of 2 × :data:`CHUNK_MIN`
elements or more run in chunks on the tire module's thread pool, which changes no element).

Cost (fst05e, the 30-speed lateral limit, 31 elements; tests/solvers/test_fold.py): ≈ 16 residual+Jacobian evaluations
and ≈ 14 residual-only ones per element for the search, 2 + 4 for the certification, against ≈ 134 for the
multisection (plus ≈ 4 for the start trims in both).  Wall time on the shared 2-core machine (min of 9 runs),
``_limit_search`` → :func:`limit_search`: 30-speed lateral limit 50.2 → 6.9 ms (10.8 ms on one thread), the
skid-pad pair 8.3 → 1.8 ms, 8 stacked cars × 31 elements 357 → 45 ms (79 ms on one thread).

Against the multisection on random sweep variants (fst05e and fsae-combustion, 12 parameters drawn per car, 110
cars, 3630 elements): where certified, the fold search is never below the multisection; it is above it by more
than 3e-5 on 96 elements (by up to 2.8×, mostly limited-slip variants), and there pseudo-arclength continuation
of the branch from the start with small steps (0.004, corrector to 1e-12) reaches the fold search's value
(within 2e-5): the multisection stopped early (a false failure near the differential's clip, or an acceptance
on a near-singular Jacobian before the fold).  On one of them (the limit speed on R_MIN of a limited-slip
variant) the branch descends 1.1 % after that first maximum and rises again past a kink to a second one 4 %
higher, which neither search reported before the look past (issue 17, "a branch with two humps"); the fold
search now does.  Certified shares: 99.7 % (fst05e variants), 85.6 % (fsae-combustion).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lapsim.solvers.trim_settings import FD_STEP, RETRY_ITER, TOL

#: Batches of at least 2 × CHUNK_MIN elements are split over the tire module's thread pool (:mod:`lapsim.threads`).
CHUNK_MIN = 8

#: The long look pasts (:func:`long_config`): the tunables of ``fold_jit`` they change.  No end after the first
#: step of a smooth fold, up to 0.3 of arclength past each fold and 6 folds, so that the look past normally ends
#: where p has fallen ``fold_jit.DIP`` (3 %) below the highest fold met; steps of at most 0.01 (arclength), then,
#: for the elements still open, 0.004 (the step of tests/solvers/test_fold.py's reference walk near a fold).
LONG_LOOKS = ({"C_PAST_SMOOTH": float("inf"), "C_PAST_BIG": 0.0, "C_PAST_STEP": 0.01, "C_S_PAST": 0.3, "C_PAST_EVALS": 120.0,
               "C_MAX_IT": 400.0, "C_MAX_FOLDS": 6.0},
              {"C_PAST_SMOOTH": float("inf"), "C_PAST_BIG": 0.0, "C_PAST_STEP": 0.004, "C_PAST_FIRST": 0.004, "C_S_PAST": 0.3,
               "C_PAST_EVALS": 300.0, "C_MAX_IT": 1000.0, "C_MAX_FOLDS": 6.0})


@dataclass
class FoldResult:
    """Per element: the limit ``p``, the trim ``x`` there, ``ok`` (certified), and the diagnostics."""

    p: np.ndarray
    x: np.ndarray
    ok: np.ndarray
    status: np.ndarray      #: fold_jit status code (FOLD, CAP, or the reason of a failure)
    verified: np.ndarray    #: the trim at p·(1 + fold_jit.V_REL) failed (True where it did not run)
    n_jac: np.ndarray       #: residual + Jacobian evaluations of the search (as counted for steady_state._newton)
    n_res: np.ndarray       #: residual-only evaluations (∂R/∂u, the smoothness probes)
    n_verify: np.ndarray    #: residual + Jacobian evaluations of the certification's failing trim
    n_verify_res: np.ndarray  #: its residual-only evaluations (trial points; a Jacobian only where a step follows)
    dg: np.ndarray          #: d(du/ds)/ds at the end (< 0 at a maximum)
    info: np.ndarray        #: fold_jit._fold_one's ``info`` (n, 11)
    #: the highest trim met is the better start of the multisection: past a fold the branch rose above it
    #: (fold_jit.PAST_HIGHER), or the search did not converge after walking up the branch (NO_CONV: e.g. a
    #: corner of the branch at its maximum, where g = du/ds jumps sign)
    higher: np.ndarray | None = None
    accepted: np.ndarray | None = None  #: accepted steps of the search
    trace: np.ndarray | None = None     #: the first trial points (``fold_search(trace=...)``), (n, T, 8)

    @property
    def evaluations(self) -> int:
        """All residual + Jacobian evaluations (search and certification)."""
        return int(self.n_jac.sum() + self.n_verify.sum())


def _vc(p, mv, vfix, cfix):
    return np.where(mv, p, vfix), cfix * np.where(mv, 1.0, p)


def fold_search(model, vfix, cfix, mv, x_start, p_start, p_hi, ci=None, verify=True, trace=0,
                config=None) -> FoldResult:
    """:func:`fold_limits` with its diagnostics (a :class:`FoldResult`).  ``trace`` > 0
    records the first ``trace`` trial points per element in ``result.trace`` (n, trace, 8); ``config``: a
    ``fold_jit.default_config()`` vector with changed tunables."""
    jt = model.jit_eval()
    from lapsim.solvers import fold_jit

    x0 = np.ascontiguousarray(np.asarray(x_start, dtype=float).reshape(-1, model.n_unknowns))
    n, k = x0.shape
    b = [np.ascontiguousarray(np.broadcast_to(np.asarray(a, dtype=float), (n,))) for a in (vfix, cfix, p_start, p_hi)]
    vfix, cfix, p0, phi = b
    mv = np.ascontiguousarray(np.broadcast_to(np.asarray(mv, dtype=bool), (n,)))
    cars = np.zeros(n, dtype=np.int64) if ci is None else np.ascontiguousarray(np.asarray(ci).astype(np.int64))
    cfg = fold_jit.default_config() if config is None else np.array(config, dtype=float)
    cfg[fold_jit.C_VERIFY] = 1.0 if verify else 0.0
    cfg[fold_jit.C_V_ITER] = RETRY_ITER      # steady_state._retry's corrector
    cfg[fold_jit.C_TOL] = TOL
    P = np.empty(n)
    X = np.empty((n, k))
    status = np.empty(n, dtype=np.int64)
    acc = np.empty(n, dtype=np.int64)
    ne = np.empty(n, dtype=np.int64)
    nr = np.empty(n, dtype=np.int64)
    dg = np.empty(n)
    info = np.empty((n, 11))
    tr = np.full((n, int(trace), 8), np.nan)
    args = (x0, p0, phi, mv, vfix, cfix, cars)
    outs = (P, X, status, acc, ne, nr, dg, info, tr)
    consts = (jt.PAR, jt.TFP, jt.TRP, jt.side, jt.kidx, jt.dint, jt.dflt, jt.compliant, FD_STEP, cfg)

    def run(lo, hi):
        counts = np.zeros((2, 5), dtype=np.int64)
        fold_jit.fold_search(*(a[lo:hi] for a in args), *consts, *(o[lo:hi] for o in outs), counts)
        return counts

    from lapsim import threads

    # contiguous chunks of elements on the kernels' thread pool (the kernel releases the GIL); every element's
    # arithmetic is its own, so the results are those of one call
    counts = sum(threads.map_chunks(run, n, CHUNK_MIN))
    jt._merge(counts)
    finite = np.isfinite(P) & np.all(np.isfinite(X), axis=1)
    fold = (status == fold_jit.FOLD) & (dg < 0.0)
    ok = finite & (fold | (status == fold_jit.CAP)) & (P <= phi)
    ran = (status == fold_jit.FOLD) | (status == fold_jit.TRIMS_ABOVE)
    verified = np.where(ran, status == fold_jit.FOLD, True)
    n_verify = np.where(ran, np.nan_to_num(info[:, 7]), 0).astype(np.int64)
    n_verify_res = np.where(ran, np.nan_to_num(info[:, 8]), 0).astype(np.int64)
    # where not certified: the highest trim met (the start at worst), never NaN
    bad = ~finite
    P = np.where(bad, p0, P)
    X = np.where(bad[:, None], x0, X)
    return FoldResult(p=P, x=X, ok=ok, status=status, verified=verified, n_jac=ne, n_res=nr, n_verify=n_verify,
                      n_verify_res=n_verify_res, dg=dg, info=info,
                      higher=(status == fold_jit.PAST_HIGHER) | (status == fold_jit.NO_CONV),
                      accepted=acc, trace=tr)


def long_config(tier: int = 0) -> np.ndarray:
    """``fold_jit.default_config()`` with the long look past ``LONG_LOOKS[tier]``."""
    from lapsim.solvers import fold_jit

    cfg = fold_jit.default_config()
    for name, value in LONG_LOOKS[tier].items():
        cfg[getattr(fold_jit, name)] = value
    return cfg


def look_open(r: FoldResult) -> np.ndarray:
    """Elements of ``r`` whose search is open to a higher hump: not certified (other than a bad start), or
    certified with a look past that ended before p had fallen ``fold_jit.DIP`` below the highest fold — by its
    arclength (``PAST_ARC``), its budget (``PAST_BUDGET``) or a failed step (``PAST_FAILED``).  The look pasts
    that end after a smooth fold's first step (``PAST_ASPREDICTED``) count as closed (docs/physics-cornering.md,
    "Branches with two humps", lists what that misses).  Boolean (n,)."""
    from lapsim.solvers import fold_jit

    past = r.info[:, 9]
    open_past = (past == fold_jit.PAST_ARC) | (past == fold_jit.PAST_BUDGET) | (past == fold_jit.PAST_FAILED)
    return (~r.ok & (r.status != fold_jit.NO_START)) | (r.ok & (r.status == fold_jit.FOLD) & open_past)


def finer_may_help(r: FoldResult) -> np.ndarray:
    """Elements of ``r`` for which a look past with smaller steps may close what this one left open: all but those
    whose look past ran its whole arclength (``PAST_ARC``: smaller steps do not reach further).  Boolean (n,)."""
    from lapsim.solvers import fold_jit

    return r.info[:, 9] != fold_jit.PAST_ARC


def fold_met(r: FoldResult) -> np.ndarray:
    """Elements of ``r`` whose search converged on at least one fold or saw the branch rise above one past it
    (``fold_jit.PAST_HIGHER``): where such an element is not certified, the answer may be the lower of two humps.
    Boolean (n,)."""
    from lapsim.solvers import fold_jit

    return (np.nan_to_num(r.info[:, 10]) >= 1) | (r.status == fold_jit.PAST_HIGHER)


def fold_limits(model, vfix, cfix, mv, x_start, p_start, p_hi, ci=None, verify=True):
    """The limit per element by the fold search, certified: ``(p, x, ok)``.

    Arguments as the internals of ``steady_state._limit_search``: per element either ``mv`` True (search v at
    curvature ``cfix``) or False (search |c| = p at speed ``vfix``, curvature ``cfix``·p with ``cfix`` = ±1), from
    the converged start trim ``x_start`` (n, k) at ``p_start`` (what ``steady_state._start`` returns), never above
    ``p_hi``; ``ci`` the car of each element of a stacked model.  Returns the limit p, the trim x there and ``ok``:
    False where the answer is not certified (module docstring) — there p, x are the highest trim the search met on
    the branch (at least the start), a lower bound of the limit; the caller solves those elements by the
    multisection (:func:`lapsim.solvers.steady_state.limit_search`).  ``verify``: run certification step 3 (≈ 2 evaluations
    with Jacobian and 4 residual-only ones per element)."""
    r = fold_search(model, vfix, cfix, mv, x_start, p_start, p_hi, ci=ci, verify=verify)
    return r.p, r.x, r.ok
