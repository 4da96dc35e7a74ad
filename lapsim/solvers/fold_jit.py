# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True, infer_types=True
"""Compiled fold search (Cython pure-Python mode): the steady-state cornering limit as the maximum of the searched parameter along the trim
branch, followed from the start trim (the kernels of :mod:`lapsim.solvers.fold`).

The limit of :mod:`lapsim.solvers.steady_state` is the end of the branch of trims R(x; p) = 0 followed from a low
speed (or curvature) upwards (docs/physics-cornering.md, **Limit**; R the normalised trim residuals, x = [δ, β,
κ_driven...], p = v at a fixed curvature or |c| at a fixed speed): the first point where p can grow no further, a
*turning point* (fold, limit point) of the branch.  At a smooth fold the Jacobian J = ∂R/∂x is singular
(J φ = 0), R_p ∉ range(J), the branch's tangent has no p component and p along the branch has a quadratic maximum
(Seydel, *Practical Bifurcation and Stability Analysis*, 3rd ed. 2010, §2.5 and §5.4; Keller 1977 for the
bordered pseudo-arclength system).  Instead of bracketing it by trims and failures (the multisection), this module
walks along the branch and drives the tangent's p component to zero:

* unknowns z = (x, u) with u = W·ln p (:data:`W` weighs a relative change of p against the unknowns, rad and slip
  ratio, in the arclength metric); A = [J, ∂R/∂u] (k × (k + 1)): for rigid models both analytic
  (:func:`lapsim.solvers.trim_jit.eval_jac`, one tire call with derivatives per wheel), for compliant ones J the
  forward difference of :func:`lapsim.solvers.trim_jit.eval_one` and ∂R/∂u one more residual evaluation at
  p·e^η (:data:`ETA`);
* tangent τ: [A; τ_prevᵀ] τ = [0; 1], normalised and oriented along τ_prev (initially +u) — Keller's bordered
  system, regular through the fold;
* corrector: the Newton correction orthogonal to τ, [A; τᵀ] d_N = [−R; 0] (pseudo-arclength);
* the fold condition g = τ_u = du/ds = 0: far from the fold a secant (or inverse quadratic interpolation) of g
  along the path's arclength, limited by the trust radius; once |g| < :data:`G_FINE` at a point on the branch,
  the same on the fixed coordinate σ = t_refᵀ z (t_ref the tangent there), safeguarded by the bracket of branch
  points with g > 0 and g < 0 (regula falsi, Illinois);
* a step z + d_N + a·τ + ½a²·κ (κ ≈ dτ/ds from the last two tangents: a second-order predictor) is accepted when
  the Newton correction at its end is at most :data:`DTOL` and :data:`THETA` × the step — the iterates stay within
  DTOL of the branch, and each accepted point's correction is applied with the next step, so the corrector
  converges quadratically as the steps shrink; else the step is halved.  The next trust radius follows from the
  correction (:data:`GROW`, :data:`EXPO`).

Converged (|a| ≤ :data:`A_TOL`, |g| ≤ :data:`G_TOL`, |R|∞ < :data:`TOL`, |d_N| ≤ :data:`DN_TOL`), the current
point is a trim within ≈ ½·|dg/ds|·a² (≲ 1e-11 relative) of the fold in u, approached with p growing (g > 0),
dg/ds < 0 there: the first maximum of p along the branch.  It is then checked (:func:`fold_search`'s STATUS):
the states PROBE either side along the tangent must lie on the same smooth piece of every non-smooth operation of
the model (:func:`_branch`), and a trim at p·(1 + :data:`V_REL`) must fail from the fold state
(:func:`lm_trims`, the corrector of steady_state._retry's verified brackets).

**The look past (issue 17: a branch with two humps).**  The first maximum need not be the highest: next to a
limited-slip clip, or where the inner rear wheel spins up, the branch can dip just past a fold and rise again to
a higher one (fsae-combustion at 14.57 m/s: a dip of 0.06 %, a second maximum 0.4 % higher; tests/solvers/
test_fold.py, ``HUMPS``).  So after each fold the walk goes on along the branch, p now falling (the first step
:data:`PAST_FIRST`, then steps ≤ :data:`PAST_STEP`, correction ≤ :data:`THETA_PAST` × the step): where g turns
positive again (a minimum passed) the search converges on the next maximum, certified as above, and the highest
fold is the result; the look past ends when p has fallen :data:`DIP` below the highest fold, after
:data:`S_PAST` of arclength beyond the last fold (the known dips turn within 0.015 of their fold) or
:data:`PAST_EVALS` evaluations, after :data:`MAX_FOLDS` folds — and after its first step from a smooth certified
fold whose branch falls there as the fold's curvature predicts.  That first step is the big one
(:data:`PAST_BIG`): to where the fold's curvature predicts p to have fallen DIP (≈ 0.09 of arclength on the
bundled cars), the branch there at least a third as far down as predicted; a branch that turns within that
distance and rises again does not pass (issue 17: the first step of 0.015 with g at :data:`PAST_SMOOTH` × the
prediction, the test before, passed fsae-combustion with a 2.4 m wheelbase at 33.73 m/s, whose branch turns
0.028 past its fold and rises 0.9 % higher, as it passes any smooth fold: g there is 0.85–0.88 × the prediction
on the fst05e).  A big step that is not accepted whole falls back to the first step of :data:`PAST_FIRST` and
the test of PAST_SMOOTH.  The caller (``steady_state.limit_search``) searches the elements whose look past ended
otherwise than by DIP, PAST_ASPREDICTED or MAX_FOLDS again with longer look pasts (``fold.LONG_LOOKS``).  A point above the highest
fold met while p falls
is a hump stepped over: the walk turns back and converges on it from that side.  Where the branch rose above the
highest fold and the search did not converge there, the result is not certified (:data:`PAST_HIGHER`), with a
trim just below the highest point met for the caller's fallback to start from — never the lower fold.  The
look past is a bounded check: a branch that dips deeper than DIP, or turns further than S_PAST past its fold,
and rises again is not seen.  In the final convergence a point whose g rises again before any point of g < 0
(:data:`G_RISE`: a kink beyond which the branch climbs) restarts it.

Cost on the bundled fst05e (30-speed lateral limit + the limit speed on R_MIN): ≈ 15 residual+Jacobian
evaluations per element for the search and ≈ 1 for the look past (with the forward-difference ∂R/∂u of
compliant models ≈ 14 residual-only ones more), ≈ 2 + 4 for the check; the multisection needs ≈ 134.

Per element: every element's iterates depend only on its own inputs (a batch equals the single solves bit for
bit).  :func:`fold_search` allocates its scratch once per call and runs its loop over elements without the GIL
(``lapsim.solvers.fold`` splits large batches over :mod:`lapsim.threads`); the per-element functions are C
functions that call the trim kernels (``trim_jit.pxd``) and ``tire_jit.tire_bits``.  ``LAPSIM_JIT=0`` runs
this source as Python (the same numbers).
"""

import math

import cython
import numpy as np
from cython.cimports.libc.math import exp, fabs, isfinite, log, log1p, pow, sqrt

from lapsim.tires import mf52_jit as _mf52
from lapsim.solvers.trim_jit import new_bufs

if cython.compiled:
    from cython.cimports.lapsim.numerics_jit import SOLVED, dense_solve, dense_solve_mv
    from cython.cimports.lapsim.solvers.trim_jit import M as M_CAR
    from cython.cimports.lapsim.solvers.trim_jit import (WR, cos_sin, eval_jac, eval_one, lm_solve, residuals,
                                                         state, wheel_inputs)
    from cython.cimports.lapsim.tires.tire_jit import tire_bits, tire_c1_bits
else:
    from lapsim.numerics_jit import SOLVED, dense_solve_mv
    from lapsim.solvers.trim_jit import M as M_CAR
    from lapsim.solvers.trim_jit import WR, cos_sin, eval_jac, eval_one, lm_solve, residuals, state, wheel_inputs
    from lapsim.tires.tire_jit import tire_bits, tire_c1_bits

_NAN = math.nan
_INF = math.inf

#: Weight of u = W·ln p in the arclength metric (a 10 % change of p counts like 0.03 rad or slip ratio).
W = 0.3
#: First trust radius (arclength) and its cap.
A_FIRST = 0.1
A_CAP = 1.0
#: A step is accepted when the Newton correction at its end is ≤ DTOL (rad, slip ratio: the iterates stay that
#: close to the branch, cf. steady_state._JUMP) and ≤ THETA × the step.
DTOL = 0.01
THETA = 0.8
#: Trust radius: after an accepted step of length a with the correction d at its end, the next radius is
#: a·(GROW·DTOL/d)^EXPO (between ½ and 3 × a; the predictor's error grows like a^(1/EXPO)).
GROW = 0.15
EXPO = 0.5
#: Compliant models: forward-difference step in ln p for ∂R/∂u, re-evaluated at every RU_EVERY-th accepted point
#: and at every point of the fold's final convergence (else the last one is used).  Rigid models: exact, always.
ETA = 1e-6
RU_EVERY = 2
#: Residual tolerance (steady_state.TOL) and the convergence of the fold: the secant step in arclength and the
#: Newton correction.
TOL = 1e-10
A_TOL = 1e-6
DN_TOL = 1e-8
#: ∂R/∂u is refreshed at every point once |g| < G_FINE (the final convergence).
G_FINE = 0.05
#: Converged only with |g| ≤ G_TOL (g = du/ds, a secant step ≤ A_TOL alone is not enough: at a kink the secant's
#: slope grows without bound while g does not vanish).
G_TOL = 1e-5
#: Only points within BR_TOL of the branch (their Newton correction) bracket the fold (g is the branch's there).
BR_TOL = 1e-4
MAX_IT = 100
MAX_HALVINGS = 30
#: The fold is certified only if the states ± PROBE (arclength) along the tangent lie on the same smooth piece of
#: the model as the fold (:func:`_branch`): no clip, clamp or differential switch within reach of the
#: multisection's candidates (steady_state._JUMP is 0.02) — a non-smooth fold, or a smooth one next to a kink
#: beyond which the branch may rise again, is left to the multisection.  The tires' C1 switches do not count
#: (:func:`_kink_mask`): the residuals' Jacobian, and so g, is continuous across them.
PROBE = 0.02
#: Certification: a trim at p·(1 + V_REL) must fail from the fold state, with the corrector of
#: steady_state._retry's verified brackets (steady_state._RETRY_ITER iterations, λ_fail 1e2, stall (4, 1e-2),
#: the default step cap 0.15 of steady_state._newton).
V_REL = 2e-5
V_ITER = 15
V_LAM = 1e2
V_STALL_N = 4
V_STALL_F = 1e-2
V_STEP = 0.15
#: An element that has not converged after this many evaluations with Jacobian is given up (the caller's fallback
#: solves it): a failing search costs at most about this much.
MAX_EVALS = 40
#: Past a fold the branch is followed on (the look past, module docstring): until p has fallen DIP below the
#: highest fold, the path has gone S_PAST (arclength) beyond the last fold, or PAST_EVALS evaluations with
#: Jacobian after it; the first step PAST_FIRST (a kink just past the fold, where the branch turns sharply,
#: would otherwise put the corrector on the side just come from), the others at most PAST_STEP (a hump narrower
#: than that may be stepped over; one stepped over is detected by p above the highest fold on the way down, and
#: converged on from the other side).  At most MAX_FOLDS folds are converged on per element.
DIP = 0.03
S_PAST = 0.04
PAST_STEP = 0.025
PAST_FIRST = 0.015
#: The look past a smooth fold (certified, the first) ends after its first step where g has fallen at least
#: PAST_SMOOTH × dg/ds·PAST_FIRST there (dg/ds of the fold): the branch bends on as at the fold, no turn within
#: reach.  The known turns show at that step: g at 0.5 and 0.3 × the prediction (fst05e and fsae-combustion with
#: a 3.6 m wheelbase); the others are next to kinks (KINK folds, looked past in full).
PAST_SMOOTH = 0.8
#: The first step past a smooth certified first fold, when PAST_BIG > 0: to where the fold's curvature predicts
#: p to have fallen DIP, a = √(2·W·DIP/|dg/ds|), at most PAST_BIG (arclength), instead of PAST_FIRST; the look
#: past ends there (PAST_ASPREDICTED) when that step is accepted whole, g < 0 there and u fell at least a third
#: of the ½·|dg/ds|·a² predicted — a branch that turned within a and rose (a second hump) falls less or rises;
#: else it goes on from there; a big step that is not accepted whole is replaced by PAST_FIRST (and the test of
#: PAST_SMOOTH after it) (issue 17: fsae-combustion with a 2.4 m wheelbase at 33.73 m/s turns 0.028 past
#: its fold, where g after PAST_FIRST is still 0.83 × the prediction, as on any smooth fold).
PAST_BIG = 0.15
#: Past a fold with a tire's C1 switch within PROBE (the friction tire's saturation, the Fiala tire's sliding
#: onset: :func:`_kink_mask`) the fold's curvature does not describe the branch beyond the switch, so neither
#: PAST_BIG nor PAST_SMOOTH ends its look past; once the branch falls and bends down (g < 0, dg/ds < 0) it takes
#: one step of LIN_OVER × the arclength at which its slope g predicts p to have fallen DIP (at most LIN_MAX),
#: and the look past closes there by DIP (PAST_DIP) or goes on, up to S_PAST_C1 of arclength past the fold (the
#: branch beyond a saturated tire falls about linearly, g ≈ −0.1 on the friction-tire fst05e: DIP is ≈ 0.09
#: away, past S_PAST).
LIN_OVER = 1.25
LIN_MAX = 0.1
S_PAST_C1 = 0.15
PAST_EVALS = 24
MAX_FOLDS = 3
#: In the look past a step is accepted only with a correction ≤ THETA_PAST × the step (near a fold the branch's
#: two sides lie close together: a looser corrector may land on the side just come from).
THETA_PAST = 0.25
#: In the final convergence (|g| < G_FINE) a point on the branch whose g is above G_RISE and above the last one's,
#: with no point of g < 0 yet, is past a kink beyond which the branch climbs again: the final convergence starts
#: afresh (its stale slope would creep up the rise in steps of g/|slope|).
G_RISE = 1e-3

#: The tunables above as the configuration vector of :func:`fold_search` (indices C_*), :func:`default_config`.
(C_W, C_A_FIRST, C_A_CAP, C_DTOL, C_THETA, C_GROW, C_ETA, C_RU_EVERY, C_TOL, C_A_TOL, C_DN_TOL, C_G_FINE, C_MAX_IT,
 C_MAX_HALVINGS, C_G_TOL, C_BR_TOL, C_MAX_EVALS, C_PROBE, C_EXPO, C_VERIFY, C_V_REL, C_V_ITER, C_V_LAM, C_V_STALL_N,
 C_V_STALL_F, C_V_STEP, C_DIP, C_S_PAST, C_PAST_STEP, C_PAST_EVALS, C_MAX_FOLDS, C_G_RISE, C_THETA_PAST,
 C_PAST_FIRST, C_PAST_SMOOTH, C_PAST_BIG, N_CONFIG) = range(37)


def default_config() -> np.ndarray:
    """The configuration vector with the module's values."""
    cfg = np.empty(N_CONFIG)
    cfg[C_W], cfg[C_A_FIRST], cfg[C_A_CAP], cfg[C_DTOL], cfg[C_THETA] = W, A_FIRST, A_CAP, DTOL, THETA
    cfg[C_GROW] = GROW
    cfg[C_ETA], cfg[C_RU_EVERY], cfg[C_TOL], cfg[C_A_TOL], cfg[C_DN_TOL] = ETA, RU_EVERY, TOL, A_TOL, DN_TOL
    cfg[C_G_FINE], cfg[C_MAX_IT], cfg[C_MAX_HALVINGS] = G_FINE, MAX_IT, MAX_HALVINGS
    cfg[C_G_TOL], cfg[C_BR_TOL], cfg[C_MAX_EVALS], cfg[C_PROBE] = G_TOL, BR_TOL, MAX_EVALS, PROBE
    cfg[C_EXPO] = EXPO
    cfg[C_VERIFY], cfg[C_V_REL], cfg[C_V_ITER], cfg[C_V_LAM] = 1.0, V_REL, V_ITER, V_LAM
    cfg[C_V_STALL_N], cfg[C_V_STALL_F], cfg[C_V_STEP] = V_STALL_N, V_STALL_F, V_STEP
    cfg[C_DIP], cfg[C_S_PAST], cfg[C_PAST_STEP], cfg[C_PAST_EVALS] = DIP, S_PAST, PAST_STEP, PAST_EVALS
    cfg[C_MAX_FOLDS], cfg[C_G_RISE], cfg[C_THETA_PAST], cfg[C_PAST_FIRST] = MAX_FOLDS, G_RISE, THETA_PAST, PAST_FIRST
    cfg[C_PAST_SMOOTH] = PAST_SMOOTH
    cfg[C_PAST_BIG] = PAST_BIG
    return cfg


#: Status codes (``STATUS`` of :func:`fold_search`).
FOLD = 0          #: converged to a fold with g > 0 before it (a maximum of p along the branch)
CAP = 1           #: the branch reached p_hi (the returned trim is at p_hi)
NO_START = -1     #: the start is not a trim (or not finite), or p_hi is not above it
STUCK = -2        #: no acceptable step (the trust radius fell below 1e-9)
NO_CONV = -3      #: no convergence within MAX_IT accepted steps
SINGULAR = -4     #: a bordered system was singular or not finite
CAP_FAIL = -5     #: p_hi was reached but the trim there did not converge
KINK = -6         #: a fold, but the model is not smooth within PROBE of it (:func:`_branch`)
TRIMS_ABOVE = -7  #: a fold, but the trim at p·(1 + V_REL) converged from it
PAST_HIGHER = -8  #: past a fold the branch rose above the highest fold, and the search did not converge there

#: How the look past the highest fold ended (``info[9]``).
PAST_NONE = 0     #: not run (no fold converged, or the branch reached p_hi)
PAST_DIP = 1      #: p fell DIP below the highest fold
PAST_ARC = 2      #: S_PAST of arclength beyond the last fold
PAST_BUDGET = 3   #: PAST_EVALS evaluations after the last fold
PAST_FAILED = 4   #: the branch could not be followed on (no acceptable step, a singular system)
PAST_FOLDS = 5    #: MAX_FOLDS folds converged on, or a hump converged on from its far side
PAST_ASPREDICTED = 6  #: a smooth fold, and g after the first step as its curvature predicts (PAST_SMOOTH)
if cython.compiled:     # the status codes and configuration indices are C variables there: export their values
    globals().update(FOLD=FOLD, CAP=CAP, NO_START=NO_START, STUCK=STUCK, NO_CONV=NO_CONV, SINGULAR=SINGULAR,
                     CAP_FAIL=CAP_FAIL, KINK=KINK, TRIMS_ABOVE=TRIMS_ABOVE, PAST_HIGHER=PAST_HIGHER,
                     PAST_NONE=PAST_NONE, PAST_DIP=PAST_DIP, PAST_ARC=PAST_ARC, PAST_BUDGET=PAST_BUDGET,
                     PAST_FAILED=PAST_FAILED, PAST_FOLDS=PAST_FOLDS, PAST_ASPREDICTED=PAST_ASPREDICTED,
                     C_PAST_SMOOTH=C_PAST_SMOOTH, C_PAST_BIG=C_PAST_BIG, C_DIP=C_DIP, C_S_PAST=C_S_PAST,
                     C_PAST_STEP=C_PAST_STEP, C_PAST_EVALS=C_PAST_EVALS, C_MAX_FOLDS=C_MAX_FOLDS,
                     C_G_RISE=C_G_RISE, C_THETA_PAST=C_THETA_PAST, C_PAST_FIRST=C_PAST_FIRST, C_W=C_W, C_A_FIRST=C_A_FIRST,
                     C_A_CAP=C_A_CAP, C_DTOL=C_DTOL, C_THETA=C_THETA, C_GROW=C_GROW, C_ETA=C_ETA,
                     C_RU_EVERY=C_RU_EVERY, C_TOL=C_TOL, C_A_TOL=C_A_TOL, C_DN_TOL=C_DN_TOL, C_G_FINE=C_G_FINE,
                     C_MAX_IT=C_MAX_IT, C_MAX_HALVINGS=C_MAX_HALVINGS, C_G_TOL=C_G_TOL, C_BR_TOL=C_BR_TOL,
                     C_MAX_EVALS=C_MAX_EVALS, C_PROBE=C_PROBE, C_EXPO=C_EXPO, C_VERIFY=C_VERIFY, C_V_REL=C_V_REL,
                     C_V_ITER=C_V_ITER, C_V_LAM=C_V_LAM, C_V_STALL_N=C_V_STALL_N, C_V_STALL_F=C_V_STALL_F,
                     C_V_STEP=C_V_STEP, N_CONFIG=N_CONFIG)


# ---- the smooth piece of the model a state lies on ------------------------------------------------------
#: Bits of ``tire_jit.tire_bits`` per wheel (shifted by N_TIRE_BITS × wheel): the tire equations' non-smooth
#: operations (the Magic Formula's ``mf52_jit.BRANCH_BITS``, the analytic tires' at most as many); then 2 bits per
#: limited-slip axle (:func:`_branch`).
N_TIRE_BITS = _mf52.N_BRANCH_BITS


def lm_scratch(k):
    """The scratch of :func:`lm_trims` for k unknowns: (4 + k, k) (rows f, f_trial, dx, x_trial, then the
    Jacobian)."""
    return np.empty((4 + k, k))


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _branch(x: cython.const[cython.double][::1], v: cython.double, c: cython.double, par: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1], n_drv: cython.Py_ssize_t,
            TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1], side: cython.const[cython.double][::1], compliant: cython.bint, dint: cython.const[cython.longlong][::1],
            dflt: cython.const[cython.double][::1], WB: cython.double[:, ::1], CS: cython.double[:, ::1], CNT: cython.longlong[:, ::1], f: cython.double[::1]) -> cython.longlong:
    """The smooth piece of the trim residuals a state lies on, as bits: per wheel ``tire_jit.tire_bits``, per
    limited-slip axle its clip state (locked, or slipping either way: the residual ΔT − clip(ΔT − C·s, ±ΔT_max)),
    per axle F_z ≤ 0 through the rolling resistance's max(F_z, 0) (in the tire bits).  Two states with equal bits
    are on the same smooth piece of every non-smooth operation listed.  Evaluates the state once (its residuals
    into ``f``), except for a rigid model without a limited-slip axle: there the bits need the tire inputs only
    (the wheel kinematics of ``trim_jit.state``, no tire forces), and ``f`` is left as it was."""
    fz: cython.double[::1] = WB[0]
    kap: cython.double[::1] = WB[1]
    th: cython.double[::1] = WB[2]
    gam: cython.double[::1] = WB[3]
    dw0: cython.double[::1] = WB[4]
    ux: cython.double[::1] = WB[5]
    uy: cython.double[::1] = WB[6]
    dw: cython.double[::1] = WB[7]
    alpha: cython.double[::1] = WB[8]
    gm: cython.double[::1] = WB[9]
    fx: cython.double[::1] = WB[10]
    fy: cython.double[::1] = WB[11]
    mz: cython.double[::1] = WB[12]
    u: cython.double[::1] = WB[13]
    cython.declare(arg=cython.double, cap=cython.double, cb=cython.double, d_t=cython.double, i=cython.Py_ssize_t)
    cython.declare(j=cython.Py_ssize_t, lsd=cython.bint, mgd=cython.double, rad=cython.double, s=cython.double)
    cython.declare(sb=cython.double, slot=cython.Py_ssize_t, st=cython.Py_ssize_t, tb=cython.Py_ssize_t, tbr=cython.double)
    cython.declare(v2=cython.double)
    lsd = dint[5] == 2 or dint[6] == 2
    if compliant or lsd:
        cb, sb, v2 = state(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, CNT, WB)
        cos_sin(dw, CS)
        residuals(v, c, par, dint, dflt, cb, sb, v2, WB, CS, f)
    else:
        # trim_jit._state's rigid branch up to the tire call: the same tire inputs bit for bit
        wheel_inputs(x, v, c, par, fz, kap, th, gam, dw0, ux, uy)
        for i in range(4):
            kap[i] = 0.0
        for j in range(n_drv):
            kap[kappa_idx[j]] = x[2 + j]
        for i in range(4):
            dw[i] = dw0[i] + 0.0
            alpha[i] = dw[i] - th[i]
            gm[i] = gam[i] + 0.0
    bits: cython.longlong = 0
    for i in range(4):
        if i < 2:
            tb = tire_bits(TFP, fz[i], kap[i], alpha[i], gm[i], side[i])
        else:
            tb = tire_bits(TRP, fz[i], kap[i], alpha[i], gm[i], side[i])
        bits |= cython.cast(cython.longlong, tb) << (N_TIRE_BITS * i)
    mgd = par[M_CAR] * dflt[3]
    for slot in range(2):
        if dint[5 + slot] != 2:
            continue
        i = 2 * slot
        j = i + 1
        rad = par[WR + i]
        d_t = (fx[i] - fx[j]) * rad
        s = ((1.0 + kap[i]) * u[i] - (1.0 + kap[j]) * u[j]) / max(v, 1e-6)
        tbr = dflt[0]
        cap = dflt[1] + (tbr - 1.0) / (tbr + 1.0) * fabs((fx[i] + fx[j]) * rad)
        arg = d_t - mgd * rad * s
        st = 0 if fabs(arg) <= cap else (1 if arg > cap else 2)
        bits |= cython.cast(cython.longlong, st) << (4 * N_TIRE_BITS + 2 * slot)
    return bits


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _kink_mask(TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1]) -> cython.longlong:
    """The bits of :func:`_branch` that mark a kink of the trim residuals: all but the tires' switches across
    which their forces stay continuously differentiable (``tire_jit.tire_c1_bits``: the friction tire's
    saturation and held peak, the Fiala tire's sliding onsets).  All bits for Magic Formula tires."""
    cython.declare(i=cython.Py_ssize_t, m=cython.longlong)
    m = ~cython.cast(cython.longlong, 0)
    for i in range(4):
        if i < 2:
            m &= ~(cython.cast(cython.longlong, tire_c1_bits(TFP)) << (N_TIRE_BITS * i))
        else:
            m &= ~(cython.cast(cython.longlong, tire_c1_bits(TRP)) << (N_TIRE_BITS * i))
    return m


def lm_trims(x0: cython.const[cython.double][::1], v: cython.double, c: cython.double, par: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1], n_drv: cython.Py_ssize_t,
             TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1], side: cython.const[cython.double][::1], compliant: cython.bint, dint: cython.const[cython.longlong][::1],
             dflt: cython.const[cython.double][::1], h: cython.double, tol: cython.double, max_iter: cython.int, step_max: cython.const[cython.double][::1],
             lam_fail: cython.double, stall_n: cython.int, stall_f: cython.double, counts: cython.longlong[:, ::1], WB: cython.double[:, ::1], CS: cython.double[:, ::1], XK: cython.double[:, ::1], JB: cython.double[:, :, ::1], D: cython.double[:, ::1],
             LS: cython.double[:, ::1], x: cython.double[::1]) -> tuple[cython.bint, cython.int, cython.int, cython.int]:
    """The damped Newton (Levenberg–Marquardt) iteration of ``trim_jit.trim_newton`` for one element (no blocks):
    ``trim_jit.lm_solve`` with a lazy Jacobian, the same decisions and iterates, but a trial point's Jacobian is
    evaluated only once it is accepted and another step follows (a rejected trial costs one residual evaluation).  ``x`` receives the last iterate.
    ``W``...``D``: ``trim_jit.new_bufs`` (``*bufs``), ``LS`` (4 + k, k): :func:`lm_scratch`.  Returns (converged
    and not failed, iterations, evaluations with Jacobian, residual-only evaluations).  A C function (``cpdef``,
    no GIL), callable from Python."""
    cython.declare(conv=cython.bint, fail=cython.bint, fail_at=cython.Py_ssize_t, iters=cython.Py_ssize_t)
    cython.declare(k=cython.Py_ssize_t, n_e=cython.Py_ssize_t, n_r=cython.Py_ssize_t, norm=cython.double)
    cython.declare(q=cython.Py_ssize_t)
    k = x0.shape[0]
    f: cython.double[::1] = LS[0]
    ft: cython.double[::1] = LS[1]
    dx: cython.double[::1] = LS[2]
    xt: cython.double[::1] = LS[3]
    jac: cython.double[:, ::1] = LS[4:4 + k, :]
    for q in range(k):
        x[q] = x0[q]
    conv, fail, fail_at, iters, norm, n_e, n_r = lm_solve(
        x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, tol, max_iter, step_max, lam_fail,
        stall_n, stall_f, max_iter + 1, True, counts, f, jac, ft, jac, dx, xt, WB, CS, XK, JB, D, x0,
        kappa_idx[0:0], kappa_idx[0:0], False, XK, XK)
    return conv and not fail, iters, n_e, n_r


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _solve(M: cython.double[:, ::1], b: cython.double[::1], out: cython.double[::1], n: cython.Py_ssize_t) -> cython.bint:
    """out = M⁻¹ b for the leading n × n block (:func:`lapsim.numerics_jit.dense_solve_mv`, M and b are
    overwritten).  Returns False when a pivot is zero or a pivot or solution component is not finite.  Compiled, it
    hands the C arrays to :func:`lapsim.numerics_jit.dense_solve` itself (a memoryview passed across modules costs
    reference counting on every call: ~1 % of a sweep variant's instructions)."""
    if cython.compiled:
        return dense_solve(cython.address(M[0, 0]), M.shape[1], cython.address(b[0]), cython.address(out[0]),
                           n) == SOLVED
    return dense_solve_mv(M, b, out, n) == SOLVED


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _bordered(A: cython.double[:, ::1], t: cython.double[::1], rhs_f: cython.double[::1], rhs_t: cython.double, out: cython.double[::1], M: cython.double[:, ::1], b: cython.double[::1],
              k: cython.Py_ssize_t) -> cython.bint:
    """Solve [A; tᵀ] out = [rhs_f; rhs_t] ((k + 1) × (k + 1)); ``M``, ``b`` work arrays."""
    cython.declare(i=cython.Py_ssize_t, j=cython.Py_ssize_t)
    for i in range(k):
        for j in range(k + 1):
            M[i, j] = A[i, j]
        b[i] = rhs_f[i]
    for j in range(k + 1):
        M[k, j] = t[j]
    b[k] = rhs_t
    return _solve(M, b, out, k + 1)


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _vc(p: cython.double, mv: cython.bint, vfix: cython.double, cfix: cython.double) -> tuple[cython.double, cython.double]:
    """Speed and curvature of parameter value p: v = p at curvature cfix (mv), else |c| = p at speed vfix."""
    if mv:
        return p, cfix
    return vfix, cfix * p


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _eval_a(z: cython.double[::1], k: cython.Py_ssize_t, mv: cython.bint, vfix: cython.double, cfix: cython.double, par: cython.const[cython.double][::1],
            kappa_idx: cython.const[cython.longlong][::1], n_drv: cython.Py_ssize_t, TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1],
            side: cython.const[cython.double][::1], compliant: cython.bint, dint: cython.const[cython.longlong][::1], dflt: cython.const[cython.double][::1], h: cython.double,
            counts: cython.longlong[:, ::1], WB: cython.double[:, ::1], CS: cython.double[:, ::1], XK: cython.double[:, ::1], JB: cython.double[:, :, ::1], D: cython.double[:, ::1], F: cython.double[::1], A: cython.double[:, ::1], J: cython.double[:, ::1], ru_old: cython.double[::1],
            fresh: cython.bint, fq: cython.double[::1], w: cython.double, eta: cython.double) -> cython.bint:
    """Residuals F and A = [J, ∂R/∂u] at z = (x, u).  Rigid models: J and ∂R/∂u analytic
    (``trim_jit.eval_jac``; ``fresh`` and ``ru_old`` unused).  Compliant models: the forward-difference J of
    ``trim_jit._eval_one`` and, with ``fresh``, ∂R/∂u by a forward difference in ln p (one more residual
    evaluation), else the column ``ru_old``.  Returns False on a non-finite value."""
    cython.declare(c=cython.double, c1=cython.double, du=cython.double, i=cython.Py_ssize_t, j=cython.Py_ssize_t)
    cython.declare(p=cython.double, p1=cython.double, v=cython.double, v1=cython.double)
    p = exp(z[k] / w)
    v, c = _vc(p, mv, vfix, cfix)
    x: cython.double[::1] = z[:k]
    rv: cython.double[::1] = XK[2]
    rc: cython.double[::1] = XK[3]
    if compliant:
        eval_one(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, F, J, True,
                  WB, CS, XK, JB, D)
    else:
        eval_jac(x, v, c, par, kappa_idx, n_drv, TFP, TRP, side, dint, dflt, counts, F, J, rv, rc, WB, CS, XK, JB, D)
    for i in range(k):
        for j in range(k):
            A[i, j] = J[i, j]
    if not compliant:
        for i in range(k):      # u = W ln p: ∂v/∂u = v/W (p = v), ∂c/∂u = c/W (|c| = p)
            A[i, k] = rv[i] * (v / w) if mv else rc[i] * (c / w)
    elif fresh:
        p1 = p * exp(eta)
        v1, c1 = _vc(p1, mv, vfix, cfix)
        eval_one(x, v1, c1, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts, fq, J,
                  False, WB, CS, XK, JB, D)
        du = w * (log(p1) - log(p))
        for i in range(k):
            A[i, k] = (fq[i] - F[i]) / du
    else:
        for i in range(k):
            A[i, k] = ru_old[i]
    for i in range(k):
        if not isfinite(F[i]):
            return False
        for j in range(k + 1):
            if not isfinite(A[i, j]):
                return False
    return True


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _absmax(v: cython.double[::1], n: cython.Py_ssize_t) -> cython.double:
    cython.declare(a=cython.double, i=cython.Py_ssize_t, m=cython.double)
    m = 0.0
    for i in range(n):
        a = fabs(v[i])
        if not (a <= m):
            m = a
    return m


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _absmax_diff(a: cython.double[::1], b: cython.double[::1], n: cython.Py_ssize_t) -> cython.double:
    """max_i |a_i − b_i| over the first n elements (NaN-propagating like :func:`_absmax`)."""
    cython.declare(d=cython.double, i=cython.Py_ssize_t, m=cython.double)
    m = 0.0
    for i in range(n):
        d = fabs(a[i] - b[i])
        if not (d <= m):
            m = d
    return m


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _newton_p(z: cython.double[::1], k: cython.Py_ssize_t, mv: cython.bint, vfix: cython.double, cfix: cython.double,
              par: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1],
              n_drv: cython.Py_ssize_t, TFP: cython.const[cython.double][::1],
              TRP: cython.const[cython.double][::1], side: cython.const[cython.double][::1], compliant: cython.bint,
              dint: cython.const[cython.longlong][::1], dflt: cython.const[cython.double][::1], h: cython.double,
              counts: cython.longlong[:, ::1], WB: cython.double[:, ::1], CS: cython.double[:, ::1],
              XK: cython.double[:, ::1], JB: cython.double[:, :, ::1], D: cython.double[:, ::1],
              F: cython.double[::1], A: cython.double[:, ::1], J: cython.double[:, ::1], ru: cython.double[::1],
              fq: cython.double[::1], M: cython.double[:, ::1], b: cython.double[::1], dx: cython.double[::1],
              w: cython.double, eta: cython.double, tol: cython.double) -> cython.Py_ssize_t:
    """Newton on J at fixed p from z (F, A evaluated there; updated in place with z): the trim at z's p, at most
    12 iterations.  Returns the evaluations made."""
    cython.declare(i=cython.Py_ssize_t, j=cython.Py_ssize_t, n=cython.Py_ssize_t, it=cython.Py_ssize_t,
                   ok=cython.bint)
    n = 0
    for it in range(12):
        if _absmax(F, k) < tol:
            break
        for i in range(k):
            for j in range(k):
                M[i, j] = A[i, j]
            b[i] = -F[i]
        if not _solve(M, b, dx, k):
            break
        for i in range(k):
            z[i] += dx[i]
        ok = _eval_a(z, k, mv, vfix, cfix, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h,
                     counts, WB, CS, XK, JB, D, F, A, J, ru, False, fq, w, eta)
        n += 1
        if not ok:
            break
    return n


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _seen_on_branch(z: cython.double[::1], t: cython.double[::1], k: cython.Py_ssize_t, mv: cython.bint,
                    vfix: cython.double, cfix: cython.double, par: cython.const[cython.double][::1],
                    kappa_idx: cython.const[cython.longlong][::1], n_drv: cython.Py_ssize_t,
                    TFP: cython.const[cython.double][::1], TRP: cython.const[cython.double][::1],
                    side: cython.const[cython.double][::1], compliant: cython.bint,
                    dint: cython.const[cython.longlong][::1], dflt: cython.const[cython.double][::1],
                    h: cython.double, counts: cython.longlong[:, ::1], WB: cython.double[:, ::1],
                    CS: cython.double[:, ::1], XK: cython.double[:, ::1], JB: cython.double[:, :, ::1],
                    D: cython.double[:, ::1], F: cython.double[::1], A: cython.double[:, ::1],
                    J: cython.double[:, ::1], ru: cython.double[::1], fq: cython.double[::1],
                    M: cython.double[:, ::1], b: cython.double[::1], d: cython.double[::1], w: cython.double,
                    eta: cython.double, tol: cython.double, dn_tol: cython.double,
                    u_est: cython.double) -> tuple[cython.double, cython.Py_ssize_t]:
    """u of the branch point that the pseudo-arclength corrector [A; tᵀ] d = [−R; 0] reaches from z (in place,
    at most 8 iterations; t the tangent there), or ``u_est`` (the one-step estimate) where it does not converge
    to a trim (|R|∞ < tol, |d| ≤ dn_tol) within 0.05 (rad, slip ratio) of z; and the evaluations made.  F, A, J,
    ru, fq, M, b, d: scratch."""
    cython.declare(i=cython.Py_ssize_t, it=cython.Py_ssize_t, moved=cython.double, n=cython.Py_ssize_t)
    moved = 0.0
    n = 0
    for it in range(8):
        n += 1
        if not _eval_a(z, k, mv, vfix, cfix, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h,
                       counts, WB, CS, XK, JB, D, F, A, J, ru, True, fq, w, eta):
            return u_est, n
        for i in range(k):
            fq[i] = -F[i]
        if not _bordered(A, t, fq, 0.0, d, M, b, k):
            return u_est, n
        if _absmax(F, k) < tol and _absmax(d, k + 1) <= dn_tol:
            return (z[k] if moved <= 0.05 else u_est), n
        for i in range(k + 1):
            z[i] += d[i]
        moved += _absmax(d, k)
    return u_est, n


@cython.cfunc
@cython.nogil
@cython.exceptval(check=False)
def _fold_one(x0: cython.const[cython.double][::1], p0: cython.double, p_hi: cython.double, mv: cython.bint, vfix: cython.double, cfix: cython.double,
              par: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1], n_drv: cython.Py_ssize_t, TFP: cython.const[cython.double][::1],
              TRP: cython.const[cython.double][::1], side: cython.const[cython.double][::1], compliant: cython.bint, dint: cython.const[cython.longlong][::1],
              dflt: cython.const[cython.double][::1], h: cython.double, counts: cython.longlong[:, ::1], WB: cython.double[:, ::1], CS: cython.double[:, ::1], XK: cython.double[:, ::1], JB: cython.double[:, :, ::1], D: cython.double[:, ::1], CNT: cython.longlong[:, ::1],
              LS: cython.double[:, ::1], SV: cython.double[:, ::1], SM: cython.double[:, :, ::1], x_out: cython.double[::1], info: cython.double[::1],
              trace: cython.double[:, ::1], cfg: cython.const[cython.double][::1]) -> tuple[cython.double, cython.longlong, cython.longlong, cython.longlong,
                                                       cython.longlong, cython.double]:
    """One element: the fold search from the trim x0 at p0 (module docstring).  Writes the trim at the result to
    ``x_out`` and returns (p, status, accepted steps, evaluations with Jacobian, residual-only evaluations,
    ∂g/∂s at the end).  ``info`` (11,), of the fold returned: p of the last point with g > 0, its g, p of the
    first with g < 0, its g (points on the branch in the final convergence), the :func:`_branch` bits at the
    fold, at −PROBE and +PROBE along the tangent (exact integers below 2**53), the certification's evaluations
    (with Jacobian, residual only; NaN where it did not run); then how the look past ended (PAST_*) and the
    number of folds converged on.  Scratch: CNT (2, 5), LS, SV (21, k + 1), SM of :func:`fold_search`."""
    cython.declare(A_CAP=cython.double, A_FIRST=cython.double, A_TOL=cython.double, BR_TOL=cython.double, DN_TOL=cython.double)
    cython.declare(DTOL=cython.double, ETA=cython.double, EXPO=cython.double, GROW=cython.double, G_FINE=cython.double)
    cython.declare(G_TOL=cython.double, MAX_EVALS=cython.Py_ssize_t, MAX_HALVINGS=cython.Py_ssize_t, MAX_IT=cython.Py_ssize_t)
    cython.declare(PROBE=cython.double, RU_EVERY=cython.Py_ssize_t, THETA=cython.double, TOL=cython.double)
    cython.declare(VERIFY=cython.bint, W=cython.double, _=cython.Py_ssize_t, a=cython.double, a_q=cython.double)
    cython.declare(acc=cython.Py_ssize_t, accepted=cython.bint, amax=cython.double, bits=cython.longlong, bt=cython.longlong)
    cython.declare(c=cython.double, c_good=cython.double, cc=cython.double, corr=cython.double, dot=cython.double)
    cython.declare(ds=cython.double, fac=cython.double, fine=cython.bint, fresh=cython.bint, g=cython.double)
    cython.declare(g0=cython.double, g1=cython.double, g2=cython.double, g_hi=cython.double, g_lo=cython.double)
    cython.declare(g_prev=cython.double, have_prev=cython.bint, hi=cython.double, i=cython.Py_ssize_t, isg=cython.Py_ssize_t)
    cython.declare(it=cython.Py_ssize_t, j=cython.Py_ssize_t, k=cython.Py_ssize_t, k1=cython.Py_ssize_t, lim=cython.double)
    cython.declare(lo=cython.double, n_e=cython.Py_ssize_t, n_hist=cython.Py_ssize_t, n_r=cython.Py_ssize_t)
    cython.declare(n_tr=cython.Py_ssize_t, near=cython.bint, nrm=cython.double, ok=cython.bint, p_best=cython.double)
    cython.declare(p_f=cython.double, p_v=cython.double, proj=cython.double, q=cython.Py_ssize_t, s=cython.double)
    cython.declare(s0=cython.double, s1=cython.double, s2=cython.double, s_hi=cython.double, s_lo=cython.double)
    cython.declare(same=cython.bint, sec=cython.double, sg=cython.double, side_kept=cython.Py_ssize_t, sig=cython.double)
    cython.declare(since=cython.Py_ssize_t, sq=cython.double, step=cython.double, target=cython.double, trims=cython.bint)
    cython.declare(u_hi=cython.double, v=cython.double, ve=cython.Py_ssize_t, vr=cython.Py_ssize_t)
    cython.declare(DIP=cython.double, S_PAST=cython.double, PAST_STEP=cython.double, PAST_EVALS=cython.Py_ssize_t)
    cython.declare(MAX_FOLDS=cython.Py_ssize_t, G_RISE=cython.double, THETA_PAST=cython.double,
                   PAST_FIRST=cython.double, PAST_SMOOTH=cython.double)
    cython.declare(n_folds=cython.Py_ssize_t, f_p=cython.double, f_st=cython.longlong, f_dg=cython.double,
                   past=cython.bint, flipped=cython.bint, u_ref=cython.double, s_past=cython.double,
                   budget=cython.Py_ssize_t, u_seen=cython.double, st=cython.longlong, st_f=cython.longlong,
                   rising=cython.bint, p_top=cython.double, p_q=cython.double, qv=cython.double,
                   iq=cython.Py_ssize_t, n_info=cython.Py_ssize_t, have_near=cython.bint,
                   PAST_BIG=cython.double, big=cython.bint, a_big=cython.double, kinks=cython.longlong,
                   c1_here=cython.bint, f_c1=cython.bint, lin_shot=cython.bint, lin_now=cython.bint, n_s=cython.Py_ssize_t)
    f_info = cython.declare(cython.double[16])
    W = cfg[C_W]
    A_FIRST, A_CAP, DTOL, THETA, GROW = cfg[C_A_FIRST], cfg[C_A_CAP], cfg[C_DTOL], cfg[C_THETA], cfg[C_GROW]
    ETA, RU_EVERY, TOL, A_TOL, DN_TOL = cfg[C_ETA], cython.cast(cython.Py_ssize_t, cfg[C_RU_EVERY]), cfg[C_TOL], cfg[C_A_TOL], cfg[C_DN_TOL]
    G_FINE, MAX_IT, MAX_HALVINGS = cfg[C_G_FINE], cython.cast(cython.Py_ssize_t, cfg[C_MAX_IT]), cython.cast(cython.Py_ssize_t, cfg[C_MAX_HALVINGS])
    G_TOL, BR_TOL, MAX_EVALS, PROBE = cfg[C_G_TOL], cfg[C_BR_TOL], cython.cast(cython.Py_ssize_t, cfg[C_MAX_EVALS]), cfg[C_PROBE]
    EXPO = cfg[C_EXPO]
    VERIFY = cfg[C_VERIFY] != 0.0
    DIP, S_PAST, PAST_STEP = cfg[C_DIP], cfg[C_S_PAST], cfg[C_PAST_STEP]
    PAST_EVALS = cython.cast(cython.Py_ssize_t, cfg[C_PAST_EVALS])
    MAX_FOLDS = cython.cast(cython.Py_ssize_t, cfg[C_MAX_FOLDS])
    G_RISE, THETA_PAST, PAST_FIRST = cfg[C_G_RISE], cfg[C_THETA_PAST], cfg[C_PAST_FIRST]
    PAST_SMOOTH = cfg[C_PAST_SMOOTH]
    PAST_BIG = cfg[C_PAST_BIG]
    big = False                 # the big first step of the look past is pending
    a_big = 0.0
    # the bits of _branch whose switch is a kink of the model (the tires' C1 switches excluded: the residuals
    # and their Jacobian are continuous across those, and so is g)
    kinks = _kink_mask(TFP, TRP)
    c1_here = False
    f_c1 = False                # the highest fold has a tire's C1 switch within PROBE
    lin_shot = False            # the look past's one step to the predicted DIP is pending
    lin_now = False             # ... and being taken
    k = x0.shape[0]
    k1 = k + 1
    z: cython.double[::1] = SV[0]
    zt: cython.double[::1] = SV[1]
    zp: cython.double[::1] = SV[2]
    for i in range(k):
        z[i] = x0[i]
    z[k] = W * log(p0)
    u_hi = W * log(p_hi)
    F: cython.double[::1] = SV[3, :k]
    Ft: cython.double[::1] = SV[4, :k]
    fq: cython.double[::1] = SV[5, :k]
    A: cython.double[:, ::1] = SM[0, :k, :]
    At: cython.double[:, ::1] = SM[1, :k, :]
    J: cython.double[:, ::1] = SM[2, :k, :k]
    ru: cython.double[::1] = SV[6, :k]
    zeros: cython.double[::1] = SV[7, :k]
    M: cython.double[:, ::1] = SM[3]
    b: cython.double[::1] = SV[8]
    tau: cython.double[::1] = SV[9]
    tp: cython.double[::1] = SV[10]
    tprev: cython.double[::1] = SV[11]
    kv: cython.double[::1] = SV[12]
    dN: cython.double[::1] = SV[13]
    dNt: cython.double[::1] = SV[14]
    t_ref: cython.double[::1] = SV[15]
    f_x: cython.double[::1] = SV[16, :k]       # the trim of the highest fold
    z_top: cython.double[::1] = SV[17]         # the highest accepted point (within DTOL of the branch)
    z_near: cython.double[::1] = SV[18]        # the highest Newton-corrected point within BR_TOL of the branch
    z_seen: cython.double[::1] = SV[19]        # the point of u_seen (before its correction) and its tangent
    t_seen: cython.double[::1] = SV[20]
    have_near = False
    for j in range(k1):         # (np.zeros in the numba kernel this replaced)
        tp[j] = 0.0
        tprev[j] = 0.0
        kv[j] = 0.0
        t_ref[j] = 0.0
    for i in range(k):
        zeros[i] = 0.0
    n_e = 0
    n_r = 0
    p_best = p0                 # the highest trim (|R| < TOL) met on the path: the result where the search fails
    n_info = info.shape[0]
    for i in range(n_info):
        info[i] = _NAN
    # the highest fold converged on (its p, status, ∂g/∂s, trim and info), the look past it
    n_folds = 0
    f_p = _NAN
    f_st = FOLD
    f_dg = _NAN
    for i in range(n_info):
        f_info[i] = _NAN
    past = False                # following the branch on past a fold (p falling)
    flipped = False             # a hump stepped over, converged on from its far side
    u_ref = 0.0                 # u of the highest fold
    s_past = 0.0                # arclength since the last fold
    budget = MAX_EVALS          # evaluations with Jacobian allowed so far
    u_seen = -_INF              # the highest Newton-corrected u met after the first fold
    for j in range(k1):
        z_top[j] = z[j]
    st = NO_CONV                # why the loop ended
    ok = _eval_a(z, k, mv, vfix, cfix, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts,
                 WB, CS, XK, JB, D, F, A, J, ru, True, fq, W, ETA)
    n_e += 1
    if compliant:               # (∂R/∂u by a forward difference)
        n_r += 1
    for i in range(k):
        x_out[i] = x0[i]
    if not ok or _absmax(F, k) >= TOL or not (p_hi > p0):
        return p0, NO_START, 0, n_e, n_r, _NAN
    for i in range(k):
        ru[i] = A[i, k]
    tp[k] = 1.0
    amax = A_FIRST
    since = 0                   # accepted points since ∂R/∂u was last evaluated
    have_prev = False
    g_prev = 0.0
    s = 0.0                     # arclength of the current point along the path
    s_hist = cython.declare(cython.double[3])
    g_hist = cython.declare(cython.double[3])
    for i in range(3):
        s_hist[i] = 0.0
        g_hist[i] = 0.0
    n_hist = 0
    s_lo = _NAN               # bracket of the fold in σ: g > 0 at s_lo, g < 0 at s_hi
    s_hi = _NAN
    fine = False
    g_lo = _NAN
    g_hi = _NAN
    side_kept = 0
    c_good = _NAN
    c = _NAN
    acc = 0
    n_tr = 0
    for it in range(MAX_IT):
        # tangent (bordered with the previous one) and the Newton correction orthogonal to it
        if not _bordered(A, tp, zeros, 1.0, tau, M, b, k):
            st = SINGULAR
            break
        nrm = 0.0
        for j in range(k1):
            nrm += tau[j] * tau[j]
        nrm = sqrt(nrm)
        dot = 0.0
        for j in range(k1):
            tau[j] /= nrm
            dot += tau[j] * tp[j]
        if dot < 0.0:
            for j in range(k1):
                tau[j] = -tau[j]
        for i in range(k):
            Ft[i] = -F[i]
        if not _bordered(A, tau, Ft, 0.0, dN, M, b, k):
            st = SINGULAR
            break
        if n_folds > 0 and z[k] + dN[k] > u_seen:
            u_seen = z[k] + dN[k]
            for j in range(k1):
                z_seen[j] = z[j]
                t_seen[j] = tau[j]
        if past and tau[k] < 0.0 and z[k] + dN[k] > u_ref + W * log1p(cfg[C_V_REL]):
            # falling, but above the highest fold (the point's Newton-corrected u: the points of the look past
            # lie within DTOL of the branch): a higher hump was stepped over; it is converged on from this side
            # (turning back along the branch, p rises towards it)
            for j in range(k1):
                tau[j] = -tau[j]
            past = False
            flipped = True
            have_prev = False
            n_hist = 0
            c_good = _NAN
        g = tau[k]
        if it == 0 and not (g > 0.0):
            return p0, NO_START, acc, n_e, n_r, c
        # the path's arclength, the curvature of the path and the secant of g along it
        c = _NAN
        for j in range(k1):
            kv[j] = 0.0
        if have_prev:
            ds = 0.0
            for j in range(k1):
                ds += tprev[j] * (z[j] - zp[j])
            s += ds
            if ds != 0.0:
                c = (g - g_prev) / ds
                for j in range(k1):
                    kv[j] = (tau[j] - tprev[j]) / ds
        if c < 0.0:
            c_good = c
        near = _absmax(dN, k1) <= BR_TOL        # on the branch: its g brackets the fold
        if near and (not have_near or z[k] + dN[k] > z_near[k]):
            for j in range(k1):
                z_near[j] = z[j] + dN[j]
            have_near = True
        if past and big:
            big = False
            if s_past == a_big and g < 0.0 and u_ref - z[k] >= (0.5 / 3.0) * fabs(f_dg) * a_big * a_big:
                # a smooth fold, and the branch has fallen to a_big past it about as the fold's curvature
                # predicts: no turn ahead
                f_info[9] = PAST_ASPREDICTED
                st = FOLD
                break
            s_past = 0.0                           # the look past goes on from here
        elif past and f_st == FOLD and not f_c1 and s_past == PAST_FIRST and n_folds == 1 \
                and g <= PAST_SMOOTH * f_dg * s_past:
            # a smooth fold, and the branch falls past it as the fold's own curvature predicts: no turn ahead
            f_info[9] = PAST_ASPREDICTED
            st = FOLD
            break
        if past and g > G_TOL:
            past = False                           # past a minimum: the search for the next maximum
            n_hist = 0
            c_good = _NAN
        rising = False
        if fine and near and n_hist > 0 and g > G_RISE and not isfinite(s_hi):
            sig = 0.0
            for j in range(k1):
                sig += t_ref[j] * z[j]
            rising = (g - g_hist[n_hist - 1]) * (sig - s_hist[n_hist - 1]) > 0.0
        if rising:
            # past a kink the branch climbs again: the final convergence starts afresh
            fine = False
            n_hist = 0
            c_good = _NAN
            s_lo = _NAN
            g_lo = _NAN
            side_kept = 0
        elif not past and not fine and near and fabs(g) < G_FINE:
            # the final convergence: from here on the fold coordinate is σ = t_refᵀ z (fixed; the path's
            # arclength of inexact points is not a function on the branch)
            fine = True
            for j in range(k1):
                t_ref[j] = tau[j]
            n_hist = 0
        a = _NAN
        if fine:
            sig = 0.0
            proj = 0.0
            for j in range(k1):
                sig += t_ref[j] * z[j]
                proj += t_ref[j] * tau[j]
            if n_hist > 0 and sig != s_hist[n_hist - 1]:
                c = (g - g_hist[n_hist - 1]) / (sig - s_hist[n_hist - 1])
                if c < 0.0:
                    c_good = c
            if not (c < 0.0):
                c = c_good                         # (the last slope of the right sign; NaN: none yet)
            if n_hist < 3:
                n_hist += 1
            else:
                for q in range(2):
                    s_hist[q] = s_hist[q + 1]
                    g_hist[q] = g_hist[q + 1]
            s_hist[n_hist - 1] = sig
            g_hist[n_hist - 1] = g
            if near and g > 0.0:
                if side_kept == 1:                 # Illinois: the other end kept twice, halve its g
                    g_hi *= 0.5
                s_lo = sig
                g_lo = g
                side_kept = 1
                info[0] = exp(z[k] / W)
                info[1] = g
            elif near and g < 0.0:
                if side_kept == -1:
                    g_lo *= 0.5
                s_hi = sig
                g_hi = g
                side_kept = -1
                if not isfinite(info[2]):
                    info[2] = exp(z[k] / W)
                    info[3] = g
            target = _NAN
            if c < 0.0:
                target = sig - g / c
                if n_hist == 3:                    # inverse quadratic interpolation through three points
                    g0, g1, g2 = g_hist[0], g_hist[1], g_hist[2]
                    s0, s1, s2 = s_hist[0], s_hist[1], s_hist[2]
                    if g0 != g1 and g0 != g2 and g1 != g2:
                        sq = (s0 * g1 * g2 / ((g0 - g1) * (g0 - g2)) + s1 * g0 * g2 / ((g1 - g0) * (g1 - g2))
                              + s2 * g0 * g1 / ((g2 - g0) * (g2 - g1)))
                        if (sq - sig) * (target - sig) > 0.0 and fabs(sq - sig) <= 3.0 * fabs(target - sig):
                            target = sq
            if isfinite(s_lo) and isfinite(s_hi):
                lo = min(s_lo, s_hi)
                hi = max(s_lo, s_hi)
                if hi - lo <= 1e-12 * (1.0 + fabs(lo)) and fabs(g) > G_TOL:
                    st = NO_CONV                   # the bracket closed on a jump of g
                    break
                if not (target > lo and target < hi):   # outside the bracket: regula falsi
                    target = s_lo + (s_hi - s_lo) * g_lo / (g_lo - g_hi)
            if isfinite(target) and proj > 0.5:
                a = (target - sig) / proj
        else:
            if n_hist < 3:
                n_hist += 1
            else:
                for q in range(2):
                    s_hist[q] = s_hist[q + 1]
                    g_hist[q] = g_hist[q + 1]
            s_hist[n_hist - 1] = s
            g_hist[n_hist - 1] = g
            if c < 0.0:
                a = -g / c
                if n_hist == 3:
                    g0, g1, g2 = g_hist[0], g_hist[1], g_hist[2]
                    s0, s1, s2 = s_hist[0], s_hist[1], s_hist[2]
                    if g0 > g1 and g1 > g2 and s0 < s1 and s1 < s2:
                        sq = (s0 * g1 * g2 / ((g0 - g1) * (g0 - g2)) + s1 * g0 * g2 / ((g1 - g0) * (g1 - g2))
                              + s2 * g0 * g1 / ((g2 - g0) * (g2 - g1)))
                        a_q = sq - s2
                        if a_q * a > 0.0 and fabs(a_q) <= 3.0 * fabs(a):
                            a = a_q
        if past:
            a = min(amax, PAST_STEP)               # on along the branch, p falling
            if lin_shot and s_past > 0.0 and g < 0.0 and c < 0.0:
                # past a fold next to a tire's C1 switch, the branch falling and bending down (g < 0, dg/ds < 0):
                # one step to where its slope predicts p to have fallen DIP below the highest fold (a concave
                # branch falls at least that far), at most PAST_BIG; the look past closes there by DIP
                lin_shot = False
                a_big = LIN_OVER * (z[k] - u_ref - W * log1p(-DIP)) / (-g)
                if a_big > a:
                    a = min(a_big, LIN_MAX)
                    amax = a
                    lin_now = True
        if not isfinite(a):
            a = amax if g >= 0.0 else -amax
        if a > amax:
            a = amax
        elif a < -amax:
            a = -amax
        # converged: a trim, the step and the correction negligible
        if not past and fabs(a) <= A_TOL and fabs(g) <= G_TOL and _absmax(F, k) < TOL and _absmax(dN, k1) <= DN_TOL:
            p_f = exp(z[k] / W)
            # the smooth piece at the fold and PROBE either side along the tangent
            v, cc = _vc(p_f, mv, vfix, cfix)
            bits = _branch(z[:k], v, cc, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, WB, CS, CNT, Ft)
            n_r += 1
            info[4] = bits
            same = True
            c1_here = False
            for isg in range(2):
                sg = -1.0 if isg == 0 else 1.0
                for j in range(k1):
                    zt[j] = z[j] + sg * PROBE * tau[j]
                v, cc = _vc(exp(zt[k] / W), mv, vfix, cfix)
                bt = _branch(zt[:k], v, cc, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, WB, CS,
                             CNT, Ft)
                n_r += 1
                info[5 if sg < 0.0 else 6] = bt
                if (bt ^ bits) & kinks:
                    same = False
                elif bt != bits:
                    c1_here = True          # a tire's C1 switch within PROBE
            st_f = FOLD
            if not same:
                st_f = KINK
            info[7] = 0.0
            info[8] = 0.0
            p_v = p_f * (1.0 + cfg[C_V_REL])
            if same and VERIFY and p_v <= p_hi:
                v, cc = _vc(p_v, mv, vfix, cfix)
                for j in range(k):
                    fq[j] = cfg[C_V_STEP]
                trims, _, ve, vr = lm_trims(z[:k], v, cc, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint,
                                            dflt, h, TOL, cython.cast(cython.Py_ssize_t, cfg[C_V_ITER]), fq, cfg[C_V_LAM],
                                            cython.cast(cython.Py_ssize_t, cfg[C_V_STALL_N]), cfg[C_V_STALL_F], counts, WB, CS, XK, JB, D, LS,
                                            zt[:k])
                info[7] = ve
                info[8] = vr
                if trims:
                    st_f = TRIMS_ABOVE
            if not same:
                info[7] = _NAN
                info[8] = _NAN
            n_folds += 1
            if n_folds == 1 or p_f > f_p:
                f_p = p_f
                f_st = st_f
                f_dg = c
                f_c1 = c1_here
                u_ref = z[k]
                for i in range(k):
                    f_x[i] = z[i]
                for i in range(n_info):
                    f_info[i] = info[i]
            if flipped or n_folds >= MAX_FOLDS:
                st = FOLD
                f_info[9] = PAST_FOLDS
                break
            # the look past: on along the branch from the fold (p falls), for the next maximum
            past = True
            s_past = 0.0
            budget = n_e + PAST_EVALS
            fine = False
            n_hist = 0
            c_good = _NAN
            s_lo = _NAN
            s_hi = _NAN
            g_lo = _NAN
            g_hi = _NAN
            side_kept = 0
            for i in range(4):
                info[i] = _NAN
            amax = PAST_FIRST
            a = PAST_FIRST
            lin_shot = f_st == FOLD and f_c1
            if PAST_BIG > 0.0 and n_folds == 1 and f_st == FOLD and f_dg < 0.0 and not f_c1:
                a_big = min(sqrt(2.0 * W * DIP / fabs(f_dg)), PAST_BIG)
                if a_big > PAST_FIRST:
                    big = True
                    amax = a_big
                    a = a_big
        # the trial point (halved until acceptable)
        fresh = since + 1 >= RU_EVERY or fabs(g) < G_FINE
        accepted = False
        for _ in range(MAX_HALVINGS):
            lim = 0.5 * fabs(a)
            for j in range(k1):
                sec = 0.0 if lin_now else 0.5 * a * a * kv[j]     # (κ from across the switch: not the branch's)
                if sec > lim:
                    sec = lim
                elif sec < -lim:
                    sec = -lim
                zt[j] = z[j] + dN[j] + a * tau[j] + sec
            if big:                     # (u along the branch past the fold: ½·dg/ds·a²)
                zt[k] = z[k] + dN[k] + a * tau[k] + 0.5 * f_dg * a * a
            if zt[k] > u_hi:            # never above p_hi
                zt[k] = u_hi
            ok = _eval_a(zt, k, mv, vfix, cfix, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt,
                         h, counts, WB, CS, XK, JB, D, Ft, At, J, ru, fresh, fq, W, ETA)
            n_e += 1
            if fresh and compliant:
                n_r += 1
            if ok:
                for i in range(k):
                    fq[i] = -Ft[i]
                ok = _bordered(At, tau, fq, 0.0, dNt, M, b, k)
            if n_tr < trace.shape[0]:
                trace[n_tr, 0] = it
                trace[n_tr, 1] = exp(z[k] / W)
                trace[n_tr, 2] = g
                trace[n_tr, 3] = a
                trace[n_tr, 4] = _absmax(F, k)
                trace[n_tr, 5] = _absmax(dNt, k1) if ok else _INF
                trace[n_tr, 6] = exp(zt[k] / W)
                trace[n_tr, 7] = c
                n_tr += 1
            if ok:
                step = 0.0
                for j in range(k1):
                    step = max(step, fabs(zt[j] - z[j]))
                corr = _absmax(dNt, k1)
                if _absmax(Ft, k) < TOL or (corr <= DTOL and corr <= (THETA_PAST if past else THETA) * step):
                    accepted = True
                    break
            if big:                     # the big step is not taken: the first step PAST_FIRST as without it
                big = False
                a = PAST_FIRST
            else:
                a *= 0.5
            amax = fabs(a)
            if amax < 1e-9:
                break
        lin_now = False
        if not accepted:
            st = STUCK
            break
        if n_e > budget:
            st = NO_CONV
            break
        acc += 1
        if past:
            s_past += fabs(a)
        if zt[k] > z_top[k]:
            for j in range(k1):
                z_top[j] = zt[j]
        since = 0 if fresh else since + 1
        # the trust radius from the correction: the predictor's error grows like |a|^(1/EXPO), the next radius
        # aims at GROW × DTOL (between ½ and 3 × the step)
        fac = pow(GROW * DTOL / max(corr, 1e-300), EXPO)
        fac = min(max(fac, 0.5), 3.0)
        if fac >= 1.0:
            amax = min(max(amax, fabs(a) * fac), A_CAP)
        else:
            amax = fabs(a) * fac
        for j in range(k1):
            zp[j] = z[j]
            tprev[j] = tau[j]
            tp[j] = tau[j]
            z[j] = zt[j]
        for i in range(k):
            F[i] = Ft[i]
            for j in range(k1):
                A[i, j] = At[i, j]
            ru[i] = At[i, k]
        g_prev = g
        have_prev = True
        if _absmax(F, k) < TOL and z[k] > W * log(p_best):
            p_best = exp(z[k] / W)
            for i in range(k):
                x_out[i] = z[i]
        if past and n_folds > 0:
            if z[k] < u_ref + W * log1p(-DIP):
                f_info[9] = PAST_DIP
                st = FOLD
                break
            if s_past > (max(S_PAST, S_PAST_C1) if f_c1 else S_PAST) and not big:
                f_info[9] = PAST_ARC
                st = FOLD
                break
        if z[k] >= u_hi:
            # at the cap: the trim at p_hi itself
            n_e += _newton_p(z, k, mv, vfix, cfix, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt,
                             h, counts, WB, CS, XK, JB, D, F, A, J, ru, fq, M, b, dNt, W, ETA, TOL)
            if _absmax(F, k) < TOL:
                for i in range(k):
                    x_out[i] = z[i]
                return p_hi, CAP, acc, n_e, n_r, c
            st = CAP_FAIL
            break
    if n_folds > 0 and u_seen > u_ref + W * log1p(cfg[C_V_REL]) and not (p_best > f_p * (1.0 + cfg[C_V_REL])):
        # the branch seen above the highest fold only by a point's one-step (Newton) estimate: the corrector
        # [A; τᵀ] d = [−R; 0] of that point iterated to the branch (the estimate was its first step) decides
        u_seen, n_s = _seen_on_branch(z_seen, t_seen, k, mv, vfix, cfix, par, kappa_idx, n_drv, TFP, TRP, side,
                                      compliant, dint, dflt, h, counts, WB, CS, XK, JB, D, F, A, J, ru, fq, M, b,
                                      dNt, W, ETA, TOL, DN_TOL, u_seen)
        n_e += n_s
        if compliant:
            n_r += n_s
    if (n_folds == 0 or p_best > f_p * (1.0 + cfg[C_V_REL]) or u_seen > u_ref + W * log1p(cfg[C_V_REL])) \
            and z_top[k] > W * log(p_best) + 1e-9:
        # a failed search: a trim just below the highest point met (the caller's fallback starts there; the
        # point itself lies within DTOL of the branch and may be above its maximum).  First the highest point
        # met within BR_TOL of the branch, corrected at its own p (issue 17: a search that circles a corner of
        # the branch at its maximum, where g jumps sign, gets within 1e-4 of it; the trims below z_top need
        # not converge from a point DTOL off the branch)
        if have_near and z_near[k] > W * log(p_best) + 1e-12:
            for j in range(k1):
                zt[j] = z_near[j]
            if _eval_a(zt, k, mv, vfix, cfix, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h,
                       counts, WB, CS, XK, JB, D, F, A, J, ru, False, fq, W, ETA):
                n_e += 1 + _newton_p(zt, k, mv, vfix, cfix, par, kappa_idx, n_drv, TFP, TRP, side, compliant,
                                     dint, dflt, h, counts, WB, CS, XK, JB, D, F, A, J, ru, fq, M, b, dNt, W, ETA,
                                     TOL)
                if _absmax(F, k) < TOL and _absmax_diff(zt, z_near, k) <= 0.05:
                    p_best = exp(zt[k] / W)
                    for i in range(k):
                        x_out[i] = zt[i]
        p_top = exp(z_top[k] / W)
        for iq in range(2):
            qv = 2e-3 if iq == 0 else 1e-2
            p_q = p_top * (1.0 - qv)
            if not (p_q > p_best):
                break
            v, cc = _vc(p_q, mv, vfix, cfix)
            for j in range(k):
                fq[j] = cfg[C_V_STEP]
            trims, _, ve, vr = lm_trims(z_top[:k], v, cc, par, kappa_idx, n_drv, TFP, TRP, side, compliant, dint,
                                        dflt, h, TOL, cython.cast(cython.Py_ssize_t, cfg[C_V_ITER]), fq, cfg[C_V_LAM],
                                        cython.cast(cython.Py_ssize_t, cfg[C_V_STALL_N]), cfg[C_V_STALL_F], counts,
                                        WB, CS, XK, JB, D, LS, zt[:k])
            n_e += ve
            n_r += vr
            if trims and _absmax_diff(zt, z_top, k) <= 0.05:
                p_best = p_q
                for i in range(k):
                    x_out[i] = zt[i]
                break
    if n_folds == 0:
        return p_best, st, acc, n_e, n_r, c
    if p_best > f_p * (1.0 + cfg[C_V_REL]) or u_seen > u_ref + W * log1p(cfg[C_V_REL]):
        # the branch rose above the highest fold past it, and the search did not converge on the higher maximum:
        # the highest trim met (x_out), not certified
        return p_best, PAST_HIGHER, acc, n_e, n_r, c
    if st != FOLD:              # the look past ended early: no acceptable step, a singular system, the budget
        f_info[9] = PAST_BUDGET if st == NO_CONV else PAST_FAILED
    f_info[10] = n_folds
    for i in range(n_info):
        info[i] = f_info[i]
    for i in range(k):
        x_out[i] = f_x[i]
    return f_p, f_st, acc, n_e, n_r, f_dg


def fold_search(X0: cython.const[cython.double][:, ::1], P0: cython.const[cython.double][::1], PHI: cython.const[cython.double][::1],
                MV: cython.const[cython.uchar][::1], VFIX: cython.const[cython.double][::1], CFIX: cython.const[cython.double][::1],
                CI: cython.const[cython.longlong][::1], PAR: cython.const[cython.double][:, ::1], TFP: cython.const[cython.double][::1],
                TRP: cython.const[cython.double][::1], side: cython.const[cython.double][::1], kappa_idx: cython.const[cython.longlong][::1],
                dint: cython.const[cython.longlong][::1], dflt: cython.const[cython.double][::1], compliant: cython.bint, h: cython.double,
                cfg: cython.const[cython.double][::1], P: cython.double[::1], X: cython.double[:, ::1],
                STATUS: cython.longlong[::1], ACC: cython.longlong[::1], NE: cython.longlong[::1],
                NR: cython.longlong[::1], DG: cython.double[::1], INFO: cython.double[:, ::1],
                TRACE: cython.double[:, :, ::1], counts: cython.longlong[:, ::1]):
    """:func:`_fold_one` for every element: start trims X0 (n, k) [δ, β (rad), κ...] at P0 (n,) (the searched
    parameter: v in m/s or |c| in 1/m), bounds PHI (n,), searches MV (n,) bool (v at curvature CFIX (n,), 1/m,
    else |c| at speed VFIX (n,), m/s), cars CI (n,) int64 (rows of PAR (ncar, N_PAR)); TFP, TRP, side, kappa_idx,
    dint, dflt, compliant, h as ``trim_jit.trim_eval``; cfg (N_CONFIG,) :func:`default_config`.  Outputs P (n,),
    X (n, k) (the trims at the results), STATUS, ACC (accepted steps), NE/NR (evaluations with Jacobian / residual
    only, the certification's not included), all (n,) int64, DG (n,) (∂g/∂s at the end), INFO (n, 11); TRACE
    (n, T, 8): the first T trial points (iteration, p, g, a, |R| before, correction after, p of the trial,
    ∂g/∂s), T = 0 for none; counts (2, 5) int64 the front/rear tire clip events.  The loop over elements runs
    without the GIL."""
    n = X0.shape[0]
    k = X0.shape[1]
    n_drv: cython.Py_ssize_t = dint[0]
    W_, CS_, XK_, JB_, D_ = new_bufs(k)
    WB: cython.double[:, ::1] = W_
    CS: cython.double[:, ::1] = CS_
    XK: cython.double[:, ::1] = XK_
    JB: cython.double[:, :, ::1] = JB_
    D: cython.double[:, ::1] = D_
    CNT: cython.longlong[:, ::1] = np.zeros((2, 5), dtype=np.int64)
    LS: cython.double[:, ::1] = lm_scratch(k)
    SV: cython.double[:, ::1] = np.empty((21, k + 1))
    SM: cython.double[:, :, ::1] = np.empty((4, k + 1, k + 1))
    e: cython.Py_ssize_t
    p: cython.double
    dg: cython.double
    st: cython.longlong
    acc: cython.longlong
    ne: cython.longlong
    nr: cython.longlong
    with cython.nogil:
        for e in range(n):
            p, st, acc, ne, nr, dg = _fold_one(X0[e], P0[e], PHI[e], MV[e] != 0, VFIX[e], CFIX[e], PAR[CI[e]],
                                               kappa_idx, n_drv, TFP, TRP, side, compliant, dint, dflt, h, counts,
                                               WB, CS, XK, JB, D, CNT, LS, SV, SM, X[e], INFO[e], TRACE[e], cfg)
            P[e] = p
            STATUS[e] = st
            ACC[e] = acc
            NE[e] = ne
            NR[e] = nr
            DG[e] = dg
