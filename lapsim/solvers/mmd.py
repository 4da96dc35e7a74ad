"""Milliken moment diagram (MMD): yaw moment Cn vs lateral acceleration Ay over a body-slip × steer grid.

Milliken & Milliken, *Race Car Vehicle Dynamics* (1995) ch. 8; seed 001 §2.2.2 (10 m radius).  At every grid
point (β, δ) the four-wheel model of :mod:`lapsim.solvers.steady_state` is evaluated with

* constant radius R: the speed v is solved so that the normal force is consistent, Σ F·n = m·v²/R;
* constant speed V: the curvature c = 1/R is solved so that Σ F·n = m·V²·c (r = Ay/V made consistent);

and in both cases the driven wheels' slips so that Σ F·t = 0 (the drive balances drag and induced drag, shared by
the drivetrain as in the trim).  Ay = Σ F·n/(m·g), Cn = Σ M_z/(m·g·l).  A point with Cn = 0 is a trimmed state.
At constant radius, points whose normal force points out of the turn have no speed and are left out (NaN).

A grid point whose solve does not converge is not a state: its Ay, Cn and every solved quantity are NaN in the
table (``converged`` False), the summary counts them (``unconverged_points`` of ``grid_points``) and a note says
so; the plot leaves a gap there.  At constant speed the straight-ahead point (β = δ = 0 on a symmetric car) has
zero curvature and so no radius: ``radius_m`` is NaN where |c| ≤ :data:`STRAIGHT_CURVATURE` (the signed
``curvature_1pm`` is always given).

``free_rolling=True`` is the classic Milliken construction (RCVD ch. 8, seed 001): every wheel at κ = 0, no drive,
and the longitudinal balance is *not* imposed.  Only the normal-force consistency is solved; the remaining
along-path force Σ F·t (drag, rolling resistance, tire-induced drag) is reported as ``ax_g`` = Σ F·t/(m·g)
(negative: the car would decelerate).  The loads still use the kinematic ax = −v·r·sin β of the steady path, not
the imbalance.

Ay at Cn = 0: ``ay_cn0_grid_g`` interpolates the grid; ``ay_cn0_branch_g`` is the maximum Ay along the Cn = 0 line
solved exactly, parametrised by δ (at each δ: speed or curvature, β and, driven, the drive slips), started from the
grid's crossings.  In free-rolling mode that is the trim limit ``ay_trim_g``; driven, ``ay_trim_g`` is the trim
solver's ``limit_on_radius``/``lateral_limit`` and the branch value is an independent check of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lapsim.constants import CORNERS, G
from lapsim.errors import InputError, SolverError
from lapsim.solvers.steady_state import as_model, lateral_limit, limit_on_radius, solve_reduced

#: |curvature| (1/m) at or below which a point drives straight ahead (no radius; 1e9 m is rounding, not a path).
STRAIGHT_CURVATURE = 1e-9


@dataclass
class MMDResult:
    mode: str             #: "radius" or "speed"
    free_rolling: bool    #: True: all κ = 0, longitudinal balance not imposed (``ax_g`` reports it)
    value: float          #: R (m) or V (m/s)
    beta_deg: np.ndarray  #: (nb,)
    delta_deg: np.ndarray  #: (nd,)
    ay_g: np.ndarray      #: (nb, nd), NaN where no consistent point
    cn: np.ndarray        #: (nb, nd)
    v: np.ndarray         #: (nb, nd) speed, m/s
    c: np.ndarray         #: (nb, nd) curvature, 1/m
    converged: np.ndarray
    fz: np.ndarray        #: (nb, nd, 4)
    alpha: np.ndarray     #: (nb, nd, 4) rad
    ax_g: np.ndarray = None  #: (nb, nd) Σ F·t/(m·g): 0 when driven (balanced); free rolling: the imbalance
    kappa: np.ndarray = None  #: (nb, nd, 4) slip ratios (0 in free-rolling mode)
    summary: dict = field(default_factory=dict)
    direction: float = 1.0   #: +1 left turn, −1 right turn (the sign of ``c`` in a turn)
    notes: list = field(default_factory=list)  #: what the user must know (unconverged points …)

    def table(self):
        """One row per grid point; at a point that did not converge every solved quantity is NaN (the fixed
        radius or speed stays), and ``radius_m`` is NaN on a straight path (``curvature_1pm`` ≈ 0)."""
        import pandas as pd

        B, D = np.meshgrid(self.beta_deg, self.delta_deg, indexing="ij")
        ok = self.converged.ravel()

        def solved(a):
            return np.where(ok, np.asarray(a, float).ravel(), np.nan)

        c = self.c.ravel()
        if self.mode == "radius":
            v, curv = solved(self.v), self.direction * c
        else:
            v, curv = self.v.ravel(), solved(self.direction * c)
        radius = np.full(curv.shape, np.nan)
        np.divide(1.0, np.abs(curv), out=radius, where=np.abs(curv) > STRAIGHT_CURVATURE)
        cols = {"beta_deg": B.ravel(), "delta_deg": D.ravel(), "ay_g": self.ay_g.ravel(), "cn": self.cn.ravel(),
                "v_mps": v, "radius_m": radius, "curvature_1pm": curv, "converged": ok}
        if self.ax_g is not None:
            cols["ax_g"] = self.ax_g.ravel()
        for w, corner in enumerate(CORNERS):
            cols[f"fz_{corner}_N"] = solved(self.fz[..., w])
        for w, corner in enumerate(CORNERS):
            cols[f"alpha_{corner}_deg"] = solved(np.degrees(self.alpha[..., w]))
        if self.kappa is not None:
            for w, corner in enumerate(CORNERS):
                cols[f"kappa_{corner}"] = solved(self.kappa[..., w])
        return pd.DataFrame(cols)


def _kappa(model, y, free_rolling, first=1):
    """Slip ratios (..., 4) from the unknowns y[..., first:] (the driven slips); zeros when free rolling."""
    if free_rolling:
        return np.zeros(y.shape[:-1] + (4,))
    return model.kappa_of(np.concatenate([np.zeros(y.shape[:-1] + (2,)), y[..., first:]], axis=-1))


def _system(model, mode, free_rolling, branch=False):
    """The reduced trim system (:func:`lapsim.solvers.steady_state.solve_reduced`) of the grid points or, with
    ``branch``, of the Cn = 0 line: (sel, rsel), the unknowns' and residuals' indices in the extended state
    [δ, β, κ_driven..., v, c] and in the trim residuals [normal, tangential, yaw, drive...].  Grid point at given
    (β, δ): y = [v or c, κ_driven...], residuals normal, tangential, drive; Cn = 0 at given δ: z = [v or c, β,
    κ_driven...], residuals normal, yaw, tangential, drive.  Free rolling: no κ and no tangential or drive
    equation."""
    k = model.n_unknowns
    sel = [k if mode == "radius" else k + 1] + ([1] if branch else [])
    rows = [0] + ([2] if branch else [])
    if not free_rolling:
        sel += list(range(2, k))
        rows += [1] + list(range(3, k))
    return np.array(sel), np.array(rows)


def _base(model, beta, delta, v, c):
    """Extended states (n, k + 2) [δ, β, κ = 0..., v, c] of the points (arrays broadcast to (n,))."""
    k = model.n_unknowns
    out = np.zeros((np.broadcast(beta, delta, v, c).size, k + 2))
    out[:, 0], out[:, 1], out[:, k], out[:, k + 1] = delta, beta, v, c
    return out


def _solve_points(model, mode, fixed, beta, delta, free_rolling=False, return_y=False):
    """Consistent points at arrays beta, delta (rad, flat)."""
    n = beta.size
    k = 1 if free_rolling else 1 + model.drive.n_driven
    fixed_arr = np.full(n, float(fixed))
    y = np.zeros((n, k))
    kap0 = np.zeros((n, 4))
    if mode == "radius":
        c = fixed_arr
        v = np.full(n, 5.0)
        for _ in range(6):  # fixed point on v for the initial guess
            e = model.evaluate(v, c, beta, delta, kap0)
            v = np.sqrt(np.clip(e["f_n"] / (model.m * c), 0.25, 60.0 ** 2))
        y[:, 0] = v
        step = np.r_[3.0, np.full(k - 1, 0.05)]
    else:
        v = fixed_arr
        c = np.zeros(n)
        for _ in range(6):
            e = model.evaluate(v, c, beta, delta, kap0)
            c = np.clip(e["f_n"] / (model.m * v * v), -1 / 3.0, 1 / 3.0)
        y[:, 0] = c
        step = np.r_[0.02, np.full(k - 1, 0.05)]
    sel, rsel = _system(model, mode, free_rolling)
    base = _base(model, beta, delta, fixed_arr if mode == "speed" else 0.0, fixed_arr if mode == "radius" else 0.0)
    y, conv, _, _ = solve_reduced(model, y, base, sel, rsel, absv=mode == "radius", max_iter=40, step_max=step)
    if mode == "radius":
        v, c = np.abs(y[:, 0]), fixed_arr
        conv = conv & (y[:, 0] > 0.3)
    else:
        v, c = fixed_arr, y[:, 0]
    kappa = _kappa(model, y, free_rolling)
    e = model.evaluate(v, c, beta, delta, kappa)
    e["kappa"] = kappa
    if return_y:
        return v, c, e, conv, y
    return v, c, e, conv


def mmd(car, radius=None, speed=None, beta_deg=None, delta_deg=None, direction=1.0,
        free_rolling=False) -> MMDResult:
    """The MMD at constant ``radius`` (m) or constant ``speed`` (m/s), left turn (``direction`` = 1) by default.

    ``free_rolling=True``: all wheels at κ = 0 and no longitudinal balance (the classic Milliken/seed-001
    construction); the along-path force imbalance is returned in ``ax_g``."""
    if (radius is None) == (speed is None):
        raise InputError("mmd: give a radius or a speed, not both")
    model = as_model(car)
    sgn = 1.0 if direction >= 0 else -1.0
    beta_deg = np.linspace(-6.0, 6.0, 13) if beta_deg is None else np.asarray(beta_deg, float)
    delta_deg = np.linspace(-4.0, 20.0, 13) if delta_deg is None else np.asarray(delta_deg, float)
    mode = "radius" if radius is not None else "speed"
    if mode == "radius":
        if not radius > 0:
            raise InputError("mmd: --radius must be > 0")
        fixed = sgn / float(radius)
    else:
        if not speed > 0:
            raise InputError("mmd: --speed must be > 0")
        fixed = float(speed)
    B, D = np.meshgrid(np.radians(beta_deg) * sgn, np.radians(delta_deg) * sgn, indexing="ij")
    free_rolling = bool(free_rolling)
    v, c, e, conv, y = _solve_points(model, mode, fixed, B.ravel(), D.ravel(), free_rolling, return_y=True)
    shape = B.shape
    ay = np.where(conv, sgn * e["f_n"] / model.mg, np.nan).reshape(shape)
    cn = np.where(conv, sgn * e["m_z"] / (model.mg * model.l), np.nan).reshape(shape)
    ax = np.where(conv, e["f_t"] / model.mg, np.nan).reshape(shape)
    res = MMDResult(mode=mode, free_rolling=free_rolling, value=float(radius if mode == "radius" else speed),
                    beta_deg=beta_deg, delta_deg=delta_deg, ay_g=ay, cn=cn, v=v.reshape(shape), c=c.reshape(shape),
                    converged=conv.reshape(shape), fz=e["fz"].reshape(shape + (4,)),
                    alpha=e["alpha"].reshape(shape + (4,)), ax_g=ax, kappa=e["kappa"].reshape(shape + (4,)),
                    direction=sgn)
    if not conv.any():
        raise SolverError("mmd: no consistent point on the grid (check the grid ranges)")
    res.summary = _summary(model, res, mode, fixed, sgn, y.reshape(shape + (y.shape[-1],)))
    n_bad = int(np.sum(~conv))
    res.summary["grid_points"] = int(conv.size)
    res.summary["unconverged_points"] = n_bad
    if n_bad:
        res.notes.append(f"{n_bad} of {conv.size} grid points did not converge (no consistent state found at that "
                         "β, δ): left out of the summary, NaN in the table (converged = false), gaps in the plot")
    return res


def _cn0_crossings(res: MMDResult, y):
    """Cn = 0 crossings along the constant-δ lines: list of (j, t-weighted β (rad), y, Ay) per crossing."""
    ay, cn = res.ay_g, res.cn
    out = []
    beta = np.radians(res.beta_deg)
    for j in range(ay.shape[1]):
        for k in range(ay.shape[0] - 1):
            c0, c1 = cn[k, j], cn[k + 1, j]
            if np.isfinite(c0) and np.isfinite(c1) and c0 * c1 <= 0 and c0 != c1:
                t = c0 / (c0 - c1)
                out.append((j, beta[k] + t * (beta[k + 1] - beta[k]), y[k, j] + t * (y[k + 1, j] - y[k, j]),
                            ay[k, j] + t * (ay[k + 1, j] - ay[k, j])))
    return out


def cn0_branch(model, res: MMDResult, y, fixed, sgn, step_deg=0.05):
    """The Cn = 0 line solved exactly on a fine δ grid spanning the grid's crossings (vectorised; each δ started
    from the crossing interpolated between the grid columns on its sides).  Returns (δ (deg), Ay (g), β (deg),
    converged) arrays, δ and β in the left-turn convention of ``res``."""
    cross = _cn0_crossings(res, y)
    if not cross:
        return None
    # the best crossing per column (highest Ay), then a fine δ grid between the columns that have one
    best = {}
    for j, b, yy, a in cross:
        if j not in best or a > best[j][2]:
            best[j] = (b, yy, a)
    cols = sorted(best)
    dgrid = np.radians(res.delta_deg[cols])
    fine = np.radians(np.arange(res.delta_deg[cols[0]], res.delta_deg[cols[-1]] + 1e-9, step_deg))
    z0 = np.empty((fine.size, 1 + y.shape[-1]))
    bcol = np.array([best[j][0] for j in cols])
    ycol = np.array([best[j][1] for j in cols])
    z0[:, 1] = np.interp(fine, dgrid, bcol)
    z0[:, 0] = np.interp(fine, dgrid, ycol[:, 0])
    for q in range(1, ycol.shape[1]):
        z0[:, 1 + q] = np.interp(fine, dgrid, ycol[:, q])
    z0[:, 1] *= sgn
    step = np.r_[3.0 if res.mode == "radius" else 0.02, 0.02, np.full(z0.shape[1] - 2, 0.05)]
    fixed_arr = np.full(fine.size, float(fixed))
    sel, rsel = _system(model, res.mode, res.free_rolling, branch=True)
    base = _base(model, 0.0, fine * sgn, fixed_arr if res.mode == "speed" else 0.0,
                 fixed_arr if res.mode == "radius" else 0.0)
    z, conv, _, _ = solve_reduced(model, z0, base, sel, rsel, absv=res.mode == "radius", max_iter=60,
                                  step_max=step)
    if res.mode == "radius":
        conv = conv & (z[:, 0] > 0.3)
        ay = z[:, 0] ** 2 * abs(fixed) / G
    else:
        ay = fixed * fixed * z[:, 0] * sgn / G
    return np.degrees(fine), np.where(conv, ay, np.nan), np.degrees(z[:, 1] * sgn), conv


def _summary(model, res: MMDResult, mode, fixed, sgn, y) -> dict:
    ay, cn = res.ay_g, res.cn
    i = np.nanargmax(ay)
    s = {"mode": mode, "radius_m" if mode == "radius" else "speed_mps": res.value,
         "free_rolling": res.free_rolling,
         "ay_max_g": float(ay.flat[i]), "cn_at_ay_max": float(cn.flat[i]),
         "beta_at_ay_max_deg": float(np.broadcast_to(res.beta_deg[:, None], ay.shape).flat[i]),
         "steer_at_ay_max_deg": float(np.broadcast_to(res.delta_deg[None, :], ay.shape).flat[i])}
    if res.free_rolling:
        s["ax_at_ay_max_g"] = float(res.ax_g.flat[i])
    # Ay at Cn = 0 on the grid: zero crossings of Cn along the constant-δ lines (linear interpolation in β)
    best = -np.inf
    for j in range(ay.shape[1]):
        for k in range(ay.shape[0] - 1):
            c0, c1 = cn[k, j], cn[k + 1, j]
            if np.isfinite(c0) and np.isfinite(c1) and c0 * c1 <= 0 and c0 != c1:
                t = c0 / (c0 - c1)
                best = max(best, ay[k, j] + t * (ay[k + 1, j] - ay[k, j]))
    if np.isfinite(best):
        s["ay_cn0_grid_g"] = float(best)
    # the Cn = 0 line solved exactly along δ (free rolling: the trim limit; driven: a check of the trim solver)
    br = cn0_branch(model, res, y, fixed, sgn)
    if br is not None:
        n_bad = int(np.sum(~br[3]))
        s["unconverged_branch_points"] = n_bad
        if n_bad:
            res.notes.append(f"{n_bad} of {br[3].size} points of the Cn = 0 line did not converge: the line's "
                             "maximum Ay is taken over the others")
    if br is not None and np.any(br[3]):
        k = int(np.nanargmax(br[1]))
        s["ay_cn0_branch_g"] = float(br[1][k])
        s["steer_at_cn0_branch_deg"] = float(br[0][k])
        s["beta_at_cn0_branch_deg"] = float(br[2][k])
    # exact trim limit: free rolling, the Cn = 0 branch; driven, the trim solver
    if res.free_rolling:
        if "ay_cn0_branch_g" in s:
            s["ay_trim_g"] = s["ay_cn0_branch_g"]
    elif mode == "radius":
        lim = limit_on_radius(model, np.array([res.value]), np.array([sgn]))
        s["ay_trim_g"] = float(abs(lim.ay[0]) / G)
    else:
        s["ay_trim_g"] = float(lateral_limit(model, np.array([res.value]), direction=sgn)[0] / G)
    # control and stability derivatives at the origin (per degree): Milliken's N_δ, N_β — partial derivatives at
    # the origin point's speed and curvature (yaw rate held), normalised like Cn: the trim kernel's Jacobian of
    # the yaw residual M_z/(m·g·l) in δ and β (all κ = 0; the turn's sign cancels: Cn and the angles flip together)
    v0, c0, e0, conv0 = _solve_points(model, mode, fixed, np.zeros(1), np.zeros(1), res.free_rolling)
    if conv0[0]:
        _, jac = model.jit_eval()(np.zeros((1, model.n_unknowns)), [v0, c0], True)
        s["cn_per_deg_steer"] = float(jac[0, 2, 0] * math.radians(1.0))
        s["cn_per_deg_beta"] = float(jac[0, 2, 1] * math.radians(1.0))
    return s
