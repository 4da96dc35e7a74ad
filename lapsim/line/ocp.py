"""Minimum-time racing line as an optimal-control problem: the point mass on the car's own GGV, solved by IPOPT.

The unknowns are the line and its speed profile together: the lateral offset ``n_i`` of the line from the
centreline at every mesh node (the curvilinear coordinate of the line, left positive) and the speed ``v_i`` there.
The heading error and the path curvature are not separate unknowns: on the fixed centreline mesh they follow from
the offsets of neighbouring nodes (the offset path P_i = C_i + n_i N_i of :mod:`lapsim.line.geometry`), so the
transcription is the direct collocation of the curvilinear model (states n, heading error, v; controls ax, ay) with
the heading error eliminated.  This is what makes the solution consistent with the QSS: the OCP's curvature,
interval lengths, accelerations and time are the ones :func:`lapsim.line.types.line_to_circuit` and
:func:`lapsim.solvers.qss.solve_qss` compute on the same line.  Per interval j between nodes j and j+1::

    kappa_i   three-point (Menger) curvature of P at node i;  kappa_j = (kappa_j + kappa_{j+1}) / 2 per interval
    Delta_j   = c_j (1 + kappa_j^2 c_j^2 / 24),  c_j = |P_{j+1} - P_j|        (arc through the chord)
    ax_j      = (v_{j+1}^2 - v_j^2) / (2 Delta_j)                               (uniform acceleration)
    ay_j      = u_j kappa_j cos(bank_j) - g sin(bank_j),  u_j = (v_j^2 + v_{j+1}^2) / 2
    time      = sum_j 2 Delta_j / (v_j + v_{j+1})                               (the objective)

subject to the envelope at the interval's mean speed sqrt(u_j) (grip factor and grade as in the QSS)::

    grip_j ax_min(v, ay_j/grip_j) <= ax_j + g grade_j <= grip_j ax_max(v, ay_j/grip_j)

the cornering limit at each node for both adjacent intervals, |v_i^2 kappa_j cos b - g sin b| <= grip ay_max(v_i)
(the QSS's node limit), lower_i <= n_i <= upper_i (the corridor of :func:`lapsim.line.mincurv.offset_bounds`),
v <= v_top, and the start: an open track from rest (v_0 = 0) or flying (v_0 free); a closed track is the
periodic flying lap (line and speeds periodic), whose line a standing-start lap is then timed on.

The envelope is the one the QSS reads, made twice differentiable for a Newton-type solver: the QSS interpolates a
:class:`GGVGrid` linearly in r = |ay|/ay_max(v), so at each speed it is the polygon through the table's levels, and
a concave ax_max (convex ax_min) is the minimum (maximum) of its chords c_k + d_k |r|, with c_k(v), d_k(v) and
ay_max(v) cubic B-splines (CasADi ``interpolant``) through the QSS's envelope sampled every SPEED_STEP.  Each
interval carries lifted variables for them -- a_j = ax_j / grip_j and w_j = sqrt(u_j) (equalities), the level
q_j >= |r_j| (q >= r, q >= -r) -- and each chord is the one constraint a_j <= c_k(w_j) + d_k(w_j) q_j (d_k <= 0;
the ax_min side's slopes are >= 0, so a larger q only tightens and q = |r| wherever a chord binds).  The node
curvatures and the interval lengths are lifted too (equalities with the Menger curvature and the arc length).  A
:class:`ConstantGGV` is its exact friction ellipse (ax/ax0)^2 + (ay/ay0)^2 <= 1 (and the drive cap ax <= ax_drive),
smooth as it stands.

Solved by IPOPT (exact Hessian from CasADi's algorithmic differentiation of an MX graph of vector operations,
MUMPS), warm-started from the minimum-curvature line and the QSS speed profile on it.  Needs the optional extra
``lapsim[ocp]`` (CasADi).
Formulations this follows in spirit: Lipp & Boyd, *Minimum-time speed optimisation over a fixed path* (IJC 2014:
v^2 and a fixed-path time integral); Christ et al., *Time-optimal trajectory planning for a race car considering
variable tyre-road friction coefficients* (VSD 2019: curvilinear coordinates, IPOPT through CasADi); Perantoni &
Limebeer, *Optimal control for a Formula One car with variable parameters* (VSD 2014).  Method and measurements:
``docs/racing-line.md``.
"""

from __future__ import annotations

import time as _time

import numpy as np

from lapsim.constants import G
from lapsim.errors import InputError, SolverError
from lapsim.line import geometry
from lapsim.line.mincurv import DEFAULT_MARGIN, DEFAULT_REGULARISATION, min_curvature_line, offset_bounds
from lapsim.line.types import RacingLine, full_offsets, line_to_circuit
from lapsim.solvers.envelope import DEFAULT_V_TOP, ConstantGGV, GGVGrid

#: The message when CasADi is not installed (an InputError: exit 2).
MISSING_EXTRA = ("--line min-time needs the optional extra 'ocp' (CasADi with IPOPT), which is not installed: "
                 "pip install 'lapsim[ocp]'")
#: IPOPT's convergence tolerance (scaled NLP error) and iteration limit.  1e-6 against 1e-8: 57 instead of 66
#: iterations on the bundled autocross, 76 instead of 84 on the endurance track, the QSS time of the line within
#: 0.0005 % (the consistency the issue asks for is 0.1 %).
DEFAULT_TOL = 1e-6
DEFAULT_MAX_ITER = 3000
#: The smooth envelope interpolates the tabulated one on a speed grid of this step [m/s] ...
SPEED_STEP = 1.0
#: Neighbouring chords of the tabulated envelope are merged while the merged polygon stays within this of the
#: table at every speed [m/s^2] (inside it where the table is concave in |ay|: a conservative envelope; fst05e's
#: ax_max is slightly convex at a few low-speed points, where it passes <= 0.001 m/s^2 outside).  fst05e: 9 + 14
#: chords instead of 20 + 20; on the bundled autocross the QSS time of the line moves by +0.003 % against
#: 0.02 m/s^2 (18 + 20 chords), and IPOPT needs 66 iterations instead of 110 (13 s of CPU instead of 28 s).
CHORD_TOL = 0.1
#: IPOPT's initial barrier parameter and bound push: the warm start lies on the corridor edges and the envelope,
#: and the default push (1e-2) would move offsets node by node by 1 cm, i.e. the curvature by 2 * 0.01 / ds^2.
MU_INIT = 0.1
BOUND_PUSH = 1e-6
#: IPOPT refines a linear solve only when its residual asks for it (the default, one step always, doubles the
#: back-solve time and changed no solution tried).
MIN_REFINEMENT_STEPS = 0
#: Lowest interval length of the line [m] (a bound of the interval-length variables: keeps ax and the time finite).
DELTA_FLOOR = 1e-3
#: Lowest speed at the nodes after the start [m/s] (keeps 2 Delta / (v0 + v1) finite).
V_FLOOR = 0.05


def casadi_module():
    """The ``casadi`` module, or an :class:`InputError` naming the extra (exit 2) when it is not installed."""
    try:
        import casadi
    except ImportError:
        raise InputError(MISSING_EXTRA) from None
    return casadi


# --------------------------------------------------------------------------------------------------------------
# The envelope as smooth CasADi expressions
# --------------------------------------------------------------------------------------------------------------
class SmoothEnvelope:
    """The QSS's envelope as twice-differentiable CasADi expressions (module docstring).

    ``lateral(v)`` -> ay_max(v); ``constraints(v, q, ax)`` -> the tabulated envelope's chord constraints at the
    level q >= |ay| / ay_max(v) (``sides`` holds each side's name and chord interpolant); for the exact
    friction ellipse of a :class:`ConstantGGV`, ``ellipse`` holds (ax0, ay0, ax_drive).
    """

    def __init__(self, ggv):
        ca = casadi_module()
        self.v_top = float(getattr(ggv, "v_top", DEFAULT_V_TOP))
        self.ellipse = None
        if type(ggv) is ConstantGGV:
            ax0 = (ggv.mu if ggv.mu_x is None else ggv.mu_x) * ggv.g
            self.ellipse = (float(ax0), float(ggv.mu * ggv.g),
                            None if ggv.ax_drive is None else float(ggv.ax_drive))
            return
        grid = ggv if isinstance(ggv, GGVGrid) else GGVGrid.from_ggv(ggv, np.linspace(0.0, self.v_top, 41))
        # the speed dependence: cubic B-splines through the QSS's own (bilinear) envelope sampled every SPEED_STEP
        v_hi = max(float(grid.speed[-1]), self.v_top)
        speed = np.linspace(0.0, v_hi, max(2, int(np.ceil(v_hi / SPEED_STEP))) + 1)
        levels = np.asarray(grid.levels, dtype=float)
        aym = np.asarray(grid.ay_max(speed), dtype=float)
        vv = np.repeat(speed[:, None], levels.size, axis=1)
        ay = aym[:, None] * levels[None, :]
        axmax, axmin = np.asarray(grid.ax_max(vv, ay)), np.asarray(grid.ax_min(vv, ay))
        # the lateral dependence: the QSS interpolates linearly between the levels, so at each speed the envelope
        # is the polygon through the table's points; its chords k (levels l_k .. l_k+1) are the lines
        # c_k(v) + d_k(v) |r|, r = ay / ay_max(v), and a concave ax_max (a convex ax_min) is their minimum
        # (maximum): ax <= c_k + d_k |r| for every k, and with d_k <= 0 that is ax <= c_k +- d_k r, smooth in ay;
        # chords of nearly collinear neighbours are merged (CHORD_TOL), which keeps the constraint count down
        sp = speed.tolist()
        # CasADi's B-spline is 0 outside its grid: arguments are clamped to it (``_clamp``), since the mean speed
        # sqrt(u + 1e-9) of an interval at the top speed lies just above v_hi (a car at its top speed over a
        # straight, as the 1/5-scale car on the autocross, got ay_max = 0 there and an infinite level)
        self._v_hi = v_hi
        self._aym = ca.interpolant("ay_max", "bspline", [sp], aym.tolist())
        self.sides = []
        for name, table in (("ax_max", axmax), ("ax_min", axmin)):
            keep = chord_breakpoints(table, levels, CHORD_TOL)
            lv, tb = levels[keep], table[:, keep]
            slope = np.diff(tb, axis=1) / np.diff(lv)
            offset = tb[:, :-1] - slope * lv[:-1]
            # a vector-valued 1-d interpolant: the data of output k at speed i is element i * 2K + k
            every = ca.interpolant(f"{name}_chords", "bspline", [sp], np.hstack((offset, slope)).ravel().tolist())
            self.sides.append((name, every))

    def _clamp(self, v):
        return casadi_module().fmin(v, self._v_hi)

    def lateral(self, v):
        if self.ellipse is not None:
            return self.ellipse[1] + 0.0 * v
        return self._aym(self._clamp(v).T).T   # a row of arguments evaluates the interpolant at each

    def constraints(self, v, q, ax):
        """Constraint expressions (g, lb, ub) of ``ax`` at speeds ``v`` and levels ``q`` >= |r| (columns of equal
        length N): ax <= c_k(v) + d_k(v) q for every chord k of ax_max, ax >= e_k(v) + f_k(v) q of ax_min."""
        ca = casadi_module()
        out = []
        for side, (_, every) in enumerate(self.sides):
            cd = every(self._clamp(v).T)        # (2 K, N)
            k = cd.shape[0] // 2
            n = cd.shape[1]
            expr = ca.vec(ca.repmat(ax.T, k, 1) - (cd[:k, :] + cd[k:, :] * ca.repmat(q.T, k, 1)))
            out.append((expr, np.full(k * n, -np.inf if side == 0 else 0.0),
                        np.full(k * n, 0.0 if side == 0 else np.inf)))
        return out


def chord_breakpoints(table, levels, tol: float) -> np.ndarray:
    """Indices of the levels kept as polygon vertices: greedily drop the interior level whose removal moves the
    polygon least, while the largest deviation from the full table (over all speeds and levels) stays <= tol.

    ``table``: (n_speeds, n_levels) ax_max or ax_min [m/s^2] at the normalised levels ``levels`` (n_levels,),
    0 .. 1; ``tol`` [m/s^2].  The first and last level are always kept."""
    keep = list(range(levels.size))

    def error(idx):
        lv = levels[idx]
        approx = np.array([np.interp(levels, lv, row[idx]) for row in table])
        return float(np.max(np.abs(approx - table)))

    while len(keep) > 2:
        trials = [(error(keep[:i] + keep[i + 1:]), i) for i in range(1, len(keep) - 1)]
        err, i = min(trials)
        if err > tol:
            break
        keep.pop(i)
    return np.asarray(keep)


# --------------------------------------------------------------------------------------------------------------
# The problem
# --------------------------------------------------------------------------------------------------------------
def _line_geometry(ca, circuit, n, kappa=None):
    """CasADi expressions of the offset path's three-point curvature (at the nodes that have two neighbours), node
    curvature, interval curvature and interval length (module docstring) for the offsets ``n`` at the distinct
    nodes (an MX column); with ``kappa`` (a column like the first result) the others are built on it instead."""
    closed = circuit.closed
    m = geometry.distinct(circuit)
    nx, ny = geometry.normals(circuit)
    px = ca.DM(circuit.x[:m]) + n * ca.DM(nx[:m])
    py = ca.DM(circuit.y[:m]) + n * ca.DM(ny[:m])
    ip, ic, inx = geometry.triples(m, closed)
    take = lambda e, idx: e[idx.tolist()]  # noqa: E731
    ax_, ay_ = take(px, ic) - take(px, ip), take(py, ic) - take(py, ip)
    bx, by = take(px, inx) - take(px, ic), take(py, inx) - take(py, ic)
    la = ca.sqrt(ax_ * ax_ + ay_ * ay_)
    lb = ca.sqrt(bx * bx + by * by)
    cx, cy = ax_ + bx, ay_ + by
    lc = ca.sqrt(cx * cx + cy * cy)
    kap3 = 2.0 * (ax_ * by - ay_ * bx) / (la * lb * lc)
    kap = kap3 if kappa is None else kappa
    if closed:
        k_node = ca.vertcat(kap, kap[0])
        px, py = ca.vertcat(px, px[0]), ca.vertcat(py, py[0])
    else:
        k_node = ca.vertcat(kap[0], kap, kap[kap.shape[0] - 1])
    nn = k_node.shape[0]
    dx = px[1:nn] - px[0:nn - 1]
    dy = py[1:nn] - py[0:nn - 1]
    chord = ca.sqrt(dx * dx + dy * dy)
    k_int = 0.5 * (k_node[1:nn] + k_node[0:nn - 1])
    delta = chord * (1.0 + (k_int * chord) ** 2 / 24.0)
    return kap3, k_node, k_int, delta


def _bounds(circuit, half_car_width, margin):
    lo_full, hi_full, pinched = offset_bounds(circuit, half_car_width, margin)
    m = geometry.distinct(circuit)
    lo, hi = lo_full[:m].copy(), hi_full[:m].copy()
    if circuit.closed:  # the closing node is the first node (as min_curvature_line)
        lo[0], hi[0] = max(lo_full[0], lo_full[-1]), min(hi_full[0], hi_full[-1])
        if lo[0] > hi[0]:
            lo[0] = hi[0] = 0.5 * (lo[0] + hi[0])
    return lo_full, hi_full, lo, hi, pinched


def ocp_line(circuit, ggv, half_car_width: float, margin: float = DEFAULT_MARGIN, *,
             standing_start: bool | None = None, start: RacingLine | None = None,
             regularisation: float = DEFAULT_REGULARISATION, tol: float = DEFAULT_TOL,
             max_iter: int = DEFAULT_MAX_ITER) -> RacingLine:
    """Minimum-time line of ``circuit`` for the point mass on envelope ``ggv`` (module docstring).

    Parameters
    ----------
    circuit : :class:`lapsim.track.Circuit` with widths, open or closed.
    ggv : the envelope the QSS solves with (:class:`GGVGrid`, :class:`ConstantGGV`, or any GGV object).
    half_car_width, margin : the corridor, as for :func:`lapsim.line.mincurv.min_curvature_line`.
    standing_start : start from rest (default ``circuit.standing_start``): on an open track the OCP starts from
        rest (else the start speed is free); a closed track's line is always the periodic flying lap's, and a
        standing-start lap is then the QSS's lap from rest on it (``time_s``; ``time_ocp_s`` is the flying lap's).
    start : the warm start (default: the minimum-curvature line with ``regularisation``).
    tol, max_iter : IPOPT's tolerance and iteration limit.

    Returns a :class:`RacingLine` of kind ``"min-time"``; ``info`` adds ``time_ocp_s`` (the OCP's own lap time),
    ``time_s`` (the QSS on the line), ``time_start_s`` (the QSS on the warm start), ``solver`` ("ipopt"),
    ``solver_status``, ``solver_iterations``, ``solve_time_s`` (wall clock, warm start included), ``solve_cpu_s`` (this
    process's CPU time) and ``standing_start``.  Raises
    :class:`SolverError` when IPOPT does not converge, :class:`InputError` when CasADi is not installed.
    """
    from lapsim.solvers.qss import solve_qss

    ca = casadi_module()
    standing = bool(circuit.standing_start if standing_start is None else standing_start)
    t0, c0 = _time.perf_counter(), _time.process_time()
    if start is None:
        start = min_curvature_line(circuit, half_car_width, margin, regularisation=regularisation)
    # a closed track's line is the periodic flying lap's (the racing line of the circuit); a standing-start lap is
    # timed on it by the QSS (optimising the standing lap alone would trade the flying lap's speed at the line,
    # at which the QSS ends it, for the standing lap's time)
    periodic = circuit.closed
    warm = solve_qss(start.circuit, ggv, standing_start=not periodic and standing)
    t_start = solve_qss(start.circuit, ggv, standing_start=True).time if periodic and standing else warm.time
    lo_full, hi_full, lo, hi, pinched = _bounds(circuit, half_car_width, margin)
    m = lo.size
    env = SmoothEnvelope(ggv)

    nvar = ca.MX.sym("n", m)
    nv = m if periodic else circuit.n
    vvar = ca.MX.sym("v", nv)
    # the curvature at the nodes and the interval lengths are variables of their own (equality constraints): each
    # constraint then reads a few variables, and the geometry's second derivatives are those of one equation each
    kap_expr = _line_geometry(ca, circuit, nvar)[0]
    kvar = ca.MX.sym("kappa", kap_expr.shape[0])
    _, k_node, k_int, delta_expr = _line_geometry(ca, circuit, nvar, kvar)
    dvar = ca.MX.sym("delta", delta_expr.shape[0])
    delta = dvar
    if periodic:
        v0, v1 = vvar, ca.vertcat(vvar[1:nv], vvar[0])
    else:
        v0, v1 = vvar[0:nv - 1], vvar[1:nv]
    # track channels per interval (mean of the two nodes, as the QSS) and per node
    bank = 0.5 * (np.asarray(circuit.banking)[1:] + np.asarray(circuit.banking)[:-1])
    grip = 0.5 * (np.asarray(circuit.grip)[1:] + np.asarray(circuit.grip)[:-1])
    dz = np.diff(np.asarray(circuit.elevation, dtype=float))
    cos_b, g_sin_b = ca.DM(np.cos(bank)), ca.DM(G * np.sin(bank))
    grip_dm = ca.DM(grip)

    u_mid = 0.5 * (v0 * v0 + v1 * v1)
    ax = (v1 * v1 - v0 * v0) / (2.0 * delta) + G * ca.DM(dz) / delta   # acceleration the tires deliver
    ay = u_mid * k_int * cos_b - g_sin_b
    vm = ca.sqrt(u_mid + 1e-9)
    ay_g, ax_g = ay / grip_dm, ax / grip_dm
    nk, nd = kap_expr.shape[0], delta_expr.shape[0]
    g, glb, gub = [kvar - kap_expr, dvar - delta_expr], [np.zeros(nk), np.zeros(nd)], [np.zeros(nk), np.zeros(nd)]
    if env.ellipse is not None:
        ax0, ay0, drive = env.ellipse
        g.append((ax / (grip_dm * ax0)) ** 2 + (ay / (grip_dm * ay0)) ** 2)
        glb.append(-np.inf * np.ones(delta.shape[0]))
        gub.append(np.ones(delta.shape[0]))
        if drive is not None:
            g.append(ax_g)
            glb.append(-np.inf * np.ones(delta.shape[0]))
            gub.append(drive * np.ones(delta.shape[0]))
    # cornering limit at each node, for both adjacent intervals (the QSS node limit), and with the node's own
    # curvature: the interval means alone would let a zig-zag (node curvatures of alternating sign, interval means
    # near zero) pass as straight
    vnodes = ca.vertcat(vvar, vvar[0]) if periodic else vvar
    aym_nodes = env.lateral(vnodes)
    nn = vnodes.shape[0]
    for vn, aym_n in ((vnodes[0:nn - 1], aym_nodes[0:nn - 1]), (vnodes[1:nn], aym_nodes[1:nn])):
        g.append((vn * vn * k_int * cos_b - g_sin_b) / (grip_dm * aym_n))
        glb.append(-np.ones(delta.shape[0]))
        gub.append(np.ones(delta.shape[0]))
    bank_n, grip_n = np.asarray(circuit.banking, dtype=float), np.asarray(circuit.grip, dtype=float)
    g.append((vnodes * vnodes * k_node * ca.DM(np.cos(bank_n)) - ca.DM(G * np.sin(bank_n)))
             / (ca.DM(grip_n) * aym_nodes))
    glb.append(-np.ones(circuit.n))
    gub.append(np.ones(circuit.n))
    objective = ca.sum1(2.0 * delta / (v0 + v1))
    xvar = ca.vertcat(nvar, vvar, kvar, dvar)

    v_lb = np.full(nv, V_FLOOR)
    v_ub = np.full(nv, env.v_top)
    v_guess = np.asarray(warm.v, dtype=float)[:nv].copy()
    if standing and not periodic:
        v_lb[0] = v_ub[0] = 0.0
        v_guess[0] = 0.0
    v_guess = np.clip(v_guess, np.where(np.arange(nv) == 0, v_lb, np.maximum(v_lb, 0.5)), v_ub)
    n_guess = np.clip(full_offsets(circuit, start.offset)[:m], lo, hi)
    k0 = np.asarray(ca.Function("kappa", [nvar], [kap_expr])(n_guess), dtype=float).ravel()
    d0 = np.asarray(ca.Function("delta", [nvar, kvar], [delta_expr])(n_guess, k0), dtype=float).ravel()
    x0 = np.concatenate((n_guess, v_guess, k0, d0))
    lbx = np.concatenate((lo, v_lb, np.full(nk, -np.inf), np.full(nd, DELTA_FLOOR)))
    ubx = np.concatenate((hi, v_ub, np.full(nk, np.inf), np.full(nd, np.inf)))
    if env.ellipse is None:
        # the tabulated envelope's chords, on variables of their own per interval (a sparse Jacobian, and each
        # chord's second derivatives in two variables): the acceleration a_j = ax_j / grip_j and the mean speed
        # w_j = sqrt(u_j) (equality constraints), and the level q_j >= |r_j|, r_j = ay_j / (grip_j ay_max(w_j))
        # (the chords decrease the ax_max side's bound and increase the ax_min side's with q, so q = |r| wherever
        # one binds)
        nint = delta.shape[0]
        avar, wvar, qvar = ca.MX.sym("a", nint), ca.MX.sym("w", nint), ca.MX.sym("q", nint)
        r = ay_g / env.lateral(wvar)
        g += [avar - ax_g, wvar - vm, qvar - r, qvar + r]
        glb += [np.zeros(nint), np.zeros(nint), np.zeros(nint), np.zeros(nint)]
        gub += [np.zeros(nint), np.zeros(nint), np.full(nint, np.inf), np.full(nint, np.inf)]
        for expr, lo_g, hi_g in env.constraints(wvar, qvar, avar):
            g.append(expr)
            glb.append(lo_g)
            gub.append(hi_g)
        a0, w0, r0 = (np.asarray(e, dtype=float).ravel()
                      for e in ca.Function("lifted", [xvar], [ax_g, vm, ay_g / env.lateral(vm)])(x0))
        xvar = ca.vertcat(xvar, avar, wvar, qvar)
        x0 = np.concatenate((x0, a0, w0, np.abs(r0)))
        inf = np.full(nint, np.inf)
        lbx = np.concatenate((lbx, -inf, np.zeros(nint), np.zeros(nint)))
        ubx = np.concatenate((ubx, inf, inf, inf))
    ipopt = {"tol": tol, "max_iter": int(max_iter), "print_level": 0, "sb": "yes", "linear_solver": "mumps",
             "mu_init": MU_INIT, "bound_push": BOUND_PUSH, "bound_frac": BOUND_PUSH,
             "min_refinement_steps": MIN_REFINEMENT_STEPS}
    g_all = ca.vertcat(*g)
    solver = ca.nlpsol("min_time_line", "ipopt", {"x": xvar, "f": objective, "g": g_all},
                       {"ipopt": ipopt, "print_time": False})
    t_build = _time.perf_counter()
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=np.concatenate(glb), ubg=np.concatenate(gub))
    t_done, c_done = _time.perf_counter(), _time.process_time()
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    iters = int(stats.get("iter_count", -1))
    if not stats.get("success", False):
        raise SolverError(f"the min-time line (optimal control, IPOPT) did not converge: {status} after {iters} "
                          f"iterations on {circuit.name!r}")
    x = np.asarray(sol["x"], dtype=float).ravel()
    n_opt = np.clip(x[:m], lo, hi)
    v_opt = x[m:m + nv]
    n_full = full_offsets(circuit, n_opt)
    line = line_to_circuit(circuit, n_full, kind="min-time")
    qss = solve_qss(line, ggv, standing_start=standing)
    t_ocp = float(sol["f"])
    t_flying = solve_qss(line, ggv, standing_start=False).time if periodic else qss.time
    info = dict(start.info)
    info.update(kind="min-time", method="optimal control (point mass, direct collocation, IPOPT)",
                time_ocp_s=t_ocp, time_s=qss.time, time_start_s=t_start, time_flying_s=t_flying,
                gain_s=float(t_start - qss.time), gain_percent=float(100.0 * (t_start - qss.time) / t_start),
                consistency_percent=float(100.0 * (t_flying - t_ocp) / t_ocp),
                solver="ipopt", solver_status=status, solver_iterations=iters,
                solve_time_s=float(t_done - t0), solve_cpu_s=float(c_done - c0),
                ipopt_time_s=float(t_done - t_build), constraints=int(g_all.shape[0]), nodes=int(circuit.n),
                standing_start=standing, periodic=bool(periodic), length_m=line.length,
                max_abs_offset_m=float(np.max(np.abs(n_full))), pinched_nodes=pinched,
                half_car_width_m=float(half_car_width), margin_m=float(margin),
                speed_max_ocp_mps=float(np.max(v_opt)))
    for key in ("final_step_m", "qp_iterations", "qp_converged", "iterations", "converged"):
        info.pop(key, None)
    return RacingLine(kind="min-time", circuit=line, centreline=circuit, offset=n_full, lower=lo_full,
                      upper=hi_full, iterations=iters, converged=True, info=info)
