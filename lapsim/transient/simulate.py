"""Integrate the transient model: ``simulate(vehicle, driver, y0, t_end)`` -> :class:`Run`.

Integrator: :func:`scipy.integrate.solve_ivp` with the stiff BDF method (variable order 1–5) and
``vectorized=True``, so the finite-difference Jacobian is one call of the vectorised right-hand side.  The
problem is stiff: a wheel's spin mode has the time constant τ ≈ I·max(v, VXLOW)/(C_κ·R²) (≈ 2 ms at 12 m/s for
fst05e, 0.2 ms at VXLOW), the load-transfer lag is 20 ms, while the body modes are ~0.1–1 s.  Tolerances
(defaults): ``rtol = 1e-5`` and an absolute tolerance per state, :data:`ATOL` (m/s, rad/s, rad, m, m/s², ...);
tests/events/test_transient.py::test_tolerance_convergence shows them converged (tightening both 1000×/100× changes the
step-steer metrics by < 0.1 %).
Outputs are sampled from the dense output on a uniform grid (``dt_out``, default 0.005 s) plus the end time, and
every channel is recomputed there from the model (one vectorised call).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lapsim.errors import SolverError
from lapsim.tires import clips
from lapsim.transient.model import Layout, Vehicle, evaluate

#: absolute tolerance per state group
ATOL = {"v": 1e-5, "r": 1e-6, "psi": 1e-7, "pos": 1e-4, "omega": 1e-4, "acc": 1e-4, "ei": 1e-5,
        "slip": 1e-7, "comp": 1e-8, "vq": 1e-7, "vqd": 1e-6}
RTOL = 1e-5


def atol_vector(L: Layout, scale: float = 1.0) -> np.ndarray:
    a = np.empty(L.n)
    a[[L.VX, L.VY]] = ATOL["v"]
    a[L.R] = ATOL["r"]
    a[L.PSI] = ATOL["psi"]
    a[[L.X, L.Y]] = ATOL["pos"]
    a[L.OMEGA] = ATOL["omega"]
    a[[L.AXF, L.AYF]] = ATOL["acc"]
    a[L.EI] = ATOL["ei"]
    if L.relax:
        a[L.ALPHA] = a[L.KAPPA] = ATOL["slip"]
    if L.compliance:
        a[L.DSTEER] = a[L.DGAMMA] = ATOL["comp"]
    if L.vertical:
        a[L.Q], a[L.QD] = ATOL["vq"], ATOL["vqd"]
    return a * scale


@dataclass
class Run:
    """A finished transient run: sample times, states and channels (dict of arrays, per-wheel (4, n))."""

    t: np.ndarray
    y: np.ndarray
    ch: dict
    t_event: float | None = None
    nfev: int = 0
    njev: int = 0
    n_steps: int = 0
    notes: list = field(default_factory=list)
    sol: object = None


def initial_state(veh: Vehicle, speed: float, driver=None) -> np.ndarray:
    """Straight running at ``speed`` (m/s): ω = v/R, loads at rest, and the speed controller's integral preset to
    the throttle that balances drag and rolling resistance (so a constant-speed test starts in trim)."""
    L = veh.layout
    y0 = np.zeros(L.n)
    y0[L.VX] = speed
    y0[L.OMEGA] = speed / veh.radius[:, 0]
    if L.vertical:  # the body settled on its springs under the downforce of the initial speed
        y0[L.Q] = veh.vert.equilibrium(0.0, 0.0, speed)
    if driver is not None and driver.speed_target is not None and driver.ki > 0:
        fz = veh.lm.loads(speed, 0.0, 0.0)
        resist = veh.q_cd * speed ** 2 + float(np.sum(veh.crr[:, 0] * fz))
        t_av = veh.act.available_drive(y0[L.OMEGA][:, None])[:, 0]
        f_av = float(np.sum(t_av / veh.radius[:, 0]))
        u = min(1.0, resist / f_av) if f_av > 0 else 0.0
        y0[L.EI] = (u - float(driver.throttle(0.0))) / driver.ki
    return y0


def accel_per_throttle(veh: Vehicle, speed: float) -> float:
    """dv/dt per unit throttle at ``speed`` (full-throttle drive force / m), for the PI gains."""
    w = np.full((4, 1), max(speed, 0.1)) / veh.radius
    t_av = veh.act.available_drive(w)[:, 0]
    return float(np.sum(t_av / veh.radius[:, 0])) / veh.m


def simulate(veh: Vehicle, driver, y0, t_end: float, events=(), rtol: float = RTOL, atol_scale: float = 1.0,
             dt_out: float = 0.005, method: str = "BDF", max_step: float = np.inf, first_step=None) -> Run:
    """Integrate from t = 0 to ``t_end`` (or the first terminal event).  ``events``: callables
    ``f(t, y)`` with attributes ``terminal``/``direction`` as in solve_ivp."""
    from scipy.integrate import solve_ivp

    L = veh.layout
    driver.ratio = veh.steer.ratio

    def fun(t, y):
        return evaluate(veh, driver, t, y)

    with clips.recording() as log:  # the run's own clippings (not those of earlier trim searches)
        sol = solve_ivp(fun, (0.0, float(t_end)), np.asarray(y0, float), method=method, vectorized=True,
                        rtol=rtol, atol=atol_vector(L, atol_scale), dense_output=True,
                        events=list(events) or None, max_step=max_step, first_step=first_step)
    if sol.status < 0:
        raise SolverError(f"transient integration failed at t = {sol.t[-1]:.3f} s: {sol.message}")
    t_stop = float(sol.t[-1])
    t_event = None
    if sol.t_events is not None:
        for te in sol.t_events:
            if len(te):
                t_event = float(te[0]) if t_event is None else min(t_event, float(te[0]))
    ts = np.arange(0.0, t_stop, dt_out)
    ts = np.append(ts, t_stop) if (ts.size == 0 or t_stop - ts[-1] > 1e-9) else ts
    ys = sol.sol(ts)
    with clips.recording(log):  # (and the output channels')
        _, ch = evaluate(veh, driver, ts, ys, full=True)
    if not np.all(np.isfinite(ys)):
        raise SolverError("transient integration produced non-finite states")
    notes = log.notes((veh.tire_f, veh.tire_r))
    if np.any(ch["fz"] <= 0):
        notes.append("wheel lift: a tire load reached 0 during the run")
    return Run(t=ts, y=ys, ch=ch, t_event=t_event, nfev=int(sol.nfev), njev=int(sol.njev),
               n_steps=int(sol.t.size - 1), notes=notes, sol=sol)
