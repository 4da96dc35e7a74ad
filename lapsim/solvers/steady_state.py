"""Four-wheel steady-state cornering: trim, cornering limit and the lateral limit for the GGV.

Equations, sign conventions and sources: ``docs/physics-cornering.md``.  In short (ISO 8855 vehicle axes, x forward,
y left, z up; wheel order FL, FR, RL, RR; path curvature ``c`` = 1/R signed, left turn positive):

* CG velocity (v cos β, v sin β), yaw rate r = v·c; wheel-point velocities (seed 000 eq. 4.55)
  v_xi = v cos β − r·y_i, v_yi = v sin β + r·x_i; slip angles α_i = δ_i − atan(v_yi/v_xi) (eq. 4.52–4.54 with the
  lapsim sign: α > 0 gives Fy > 0, :mod:`lapsim.tires.base`).  At constant radius v_yi/v_xi depends on β and R
  only.
* δ_i from the reference steer δ with ``steering.ackermann`` A: δ_i = δ + A·(δ_i,Ackermann − δ), plus static toe
  and the compliance steer.
* Loads from :func:`lapsim.vehicle.loads.load_model` at ay = v·r·cos β, ax = −v·r·sin β; inclination = static
  camber + roll × ``suspension.roll_camber_*`` (+ compliance camber).
* Tire forces to vehicle axes (eq. 4.63), yaw moment (eq. 4.70) with the tires' aligning moments; rolling
  resistance −C_rr·Fz along each wheel; aero drag along −velocity.
* Trim residuals: Σ F·n = m·v²·c (n the left normal of the velocity), Σ F·t = 0, Σ M_z = 0, plus the drive
  distribution (:mod:`lapsim.vehicle.drive`).  Unknowns δ, β and the driven wheels' slip ratios.

The equations are evaluated by one compiled kernel, :mod:`lapsim.solvers.trim_jit` (residuals, analytic
Jacobians, every output channel; any tire model through :mod:`lapsim.tires.tire_jit`); ``LAPSIM_JIT=0`` runs the
same source interpreted.  The solver is its batched Levenberg–Marquardt/Newton iteration on stacked states (any
number of speeds, radii and directions at once) with per-element damping and convergence: every element's
iterates depend only on its own inputs, never on the rest of the batch.

The limit on a radius (or at a speed) is searched on v (or on the curvature) by vectorised multisection: each
round solves K candidate values per element in one batch, warm-started from the highest value known to trim, and
keeps the first failure as the new upper bracket.  A candidate "fails" only when the damped Newton iteration cannot
drive the residual to zero; the upper bracket starts from a bound no trim can exceed (the sum of the tires'
peak forces), never from a tire-peak estimate of the answer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lapsim.constants import CORNERS, G
from lapsim.errors import SolverError
from lapsim.solvers.trim_settings import FD_STEP as _FD_STEP
from lapsim.solvers.trim_settings import RETRY_ITER as _RETRY_ITER
from lapsim.solvers.trim_settings import TOL
from lapsim.vehicle.drive import AXLES, DriveConfig, drive_config
from lapsim.vehicle.loads import load_model
from lapsim.vehicle.mass import mass_properties

#: Smallest path radius the limit searches consider (m): below it the kinematics leave the FS envelope.
R_MIN = 3.0
#: Relative tolerance of the limit search on the searched parameter.
LIMIT_RTOL = 1e-5
#: An axle counts as saturated at the limit when its slip stiffness has fallen below this share of the initial one.
SAT_STIFFNESS = 0.15

#: Validity of a steady-state limit state (:func:`validity_errors`): a trim beyond these bounds is not a state
#: of the model (a car sliding sideways on its tires' longitudinal forces, a tire far outside any data) and the
#: limit search raises :class:`SolverError` instead of reporting it.  A real FS car at the limit runs a body slip
#: of a few degrees beyond the kinematic one and slip angles below ~15°; the bounds leave a wide margin above
#: every bundled car (≤ 13.2° slip angle, ≤ 2° body slip beyond the kinematic one on R ≥ 3 m, wheelbase
#: 1.2–3.6 m) and the drift branch of docs/physics-cornering.md (rear slip angles 12–13.6°).
#: Body slip: |β − β_kin| ≤ BETA_VALID, β_kin = asin(c·b) the body slip with the rear axle rolling along the path
#: (b the CG-to-rear-axle distance; 34° for a 3.6 m wheelbase on R = 3 m, so |β| itself is no measure).
BETA_VALID = math.radians(25.0)
#: Slip angle of every loaded wheel: |α| ≤ ALPHA_VALID, and within the tire's own fitted range
#: (:meth:`lapsim.tires.base.Tire.slip_range`, the .tir file's ALPMIN/ALPMAX).
ALPHA_VALID = math.radians(25.0)
#: Slip ratio of every loaded wheel: |κ| ≤ KAPPA_VALID (the wheel spinning at twice its ground speed, or locked),
#: and within the tire's fitted range (KPUMIN/KPUMAX).
KAPPA_VALID = 1.0

# --------------------------------------------------------------------------------------------------------------
# The vehicle model
# --------------------------------------------------------------------------------------------------------------
class _Single:
    """Parameters of a single-car model (the attributes themselves)."""

    __slots__ = ("m", "l", "a", "b", "mg", "steer_ratio", "q_cl", "k_column", "gamma0", "wr", "lm_c0", "lm_c_v2",
                 "a_t", "q_cd")

    def __init__(self, model):
        # scalars as 0-d float arrays: the same float64 arithmetic, without a Python-float conversion per
        # operation (the per-call cost of the small batches of the limit searches)
        for name in self.__slots__:
            value = model._param(name)
            setattr(self, name, np.asarray(value, dtype=float) if np.ndim(value) == 0 else value)


class _Gathered:
    """Parameters gathered per element from a stacked model, on first use: scalars become (N,), wheel arrays
    (N, 4)."""

    def __init__(self, stack, ci):
        self._stack, self._ci = stack, ci

    def __getattr__(self, name):
        value = self._stack[name][self._ci]
        setattr(self, name, value)
        return value


class _JitTrim:
    """The compiled trim kernels (:mod:`lapsim.solvers.trim_jit`) bound to one (possibly stacked) model's packed
    parameters: calling it evaluates residuals (and Jacobians), :meth:`detail` every channel of states,
    :meth:`newton` the damped Newton iteration of :func:`_newton`."""

    def __init__(self, model):
        from lapsim.solvers import trim_jit
        from lapsim.tires import mf52_jit, tire_jit

        models = model.models if model.ncar is not None else [model]
        self.PAR = np.ascontiguousarray(np.stack([trim_jit.pack_car(m) for m in models]))
        self.TFP, self.TRP = tire_jit.pack(model.tire_f), tire_jit.pack(model.tire_r)
        self.side = np.ascontiguousarray(model.side, dtype=float)
        self.kidx = np.array(model.drive.driven, dtype=np.int64)
        self.dint, self.dflt = trim_jit.pack_drive(model.drive, G)
        self.compliant = bool(model.compliant)
        self.k = model.n_unknowns
        self.tires = (model.tire_f, model.tire_r)
        self._zeros = np.zeros(0, dtype=np.int64)
        self._all4 = np.arange(4, dtype=np.int64)
        self._mod = trim_jit
        self._add_counts = mf52_jit.add_counts

    def _cars(self, ps, n):
        if len(ps) > 2:
            return np.asarray(ps[2]).astype(np.int64)
        if self._zeros.size < n:
            self._zeros = np.zeros(max(n, 2 * self._zeros.size), dtype=np.int64)
        return self._zeros[:n]

    def _merge(self, counts):
        if counts.any():    # (only a Magic Formula tire clips: the others' counts stay 0)
            for tire, row in zip(self.tires, counts):
                if row.any():
                    self._add_counts(tire, row)

    def __call__(self, x, ps, want_jac=True):
        x = np.ascontiguousarray(x, dtype=float)
        n, k = x.shape[0], self.k
        v = np.ascontiguousarray(ps[0], dtype=float)
        c = np.ascontiguousarray(ps[1], dtype=float)
        F = np.empty((n, k))
        J = np.empty((n, k, k) if want_jac else (0, k, k))
        counts = np.zeros((2, 5), dtype=np.int64)
        self._mod.trim_eval(x, v, c, self._cars(ps, n), self.PAR, self.TFP, self.TRP, self.side, self.kidx,
                            self.dint, self.dflt, self.compliant, _FD_STEP, want_jac, F, J, counts)
        self._merge(counts)
        return F, (J if want_jac else None)

    def detail(self, x4, v, c, ci=None):
        """:func:`lapsim.solvers.trim_jit.trim_detail` of the states x4 (n, 6) [δ, β, κ per wheel FL..RR] at
        speeds v (n,), curvatures c (n,) (cars ci): (residuals (n, k), per-wheel channels (n, N_DETAIL_W, 4),
        scalar channels (n, N_DETAIL_S))."""
        x4 = np.ascontiguousarray(x4, dtype=float)
        n = x4.shape[0]
        mod = self._mod
        R = np.empty((n, self.k))
        DW = np.empty((n, len(mod.DETAIL_W), 4))
        DS = np.empty((n, len(mod.DETAIL_S)))
        counts = np.zeros((2, 5), dtype=np.int64)
        ps = [v, c] if ci is None else [v, c, ci]
        mod.trim_detail(x4, np.ascontiguousarray(v, dtype=float), np.ascontiguousarray(c, dtype=float),
                        self._cars(ps, n), self.PAR, self.TFP, self.TRP, self.side, self._all4, self.dint,
                        self.dflt, self.compliant, R, DW, DS, counts)
        self._merge(counts)
        return R, DW, DS

    def newton(self, x0, params, tol, max_iter, step_max, lam_fail, stall, groups, chain=False, reduced=None):
        """:func:`lapsim.solvers.trim_jit.trim_newton` from the starts x0 (n, k) at params [v, c(, ci)] (each (n,)
        or scalar); ``reduced`` = (base (n, k_trim + 2), sel (m,), rsel (m,), absv): the reduced system of
        :func:`solve_reduced` instead (params then [ci] or empty)."""
        x0 = np.ascontiguousarray(x0, dtype=float)
        n, k = x0.shape
        if reduced is None:
            base, sel, rsel, absv = np.zeros((0, 2)), self._zeros[:0], self._zeros[:0], False
        else:
            base, sel, rsel, absv = reduced
            base = np.ascontiguousarray(base, dtype=float)
            sel, rsel = (np.ascontiguousarray(a, dtype=np.int64) for a in (sel, rsel))
            params = [np.zeros(n), np.zeros(n), *params]
        ps = [np.ascontiguousarray(np.broadcast_to(np.asarray(p, dtype=float), (n,))) for p in params]
        X = np.empty((n, k))
        OK = np.empty(n, dtype=np.bool_)
        NORM = np.empty(n)
        ITERS = np.empty(n, dtype=np.int64)
        F = np.empty((n, k))
        J = np.empty((n, k, k))
        counts = np.zeros((2, 5), dtype=np.int64)
        step = np.ascontiguousarray(np.broadcast_to(np.asarray(step_max, dtype=float), (k,)))
        sn, sf = (-1, 0.0) if stall is None else (int(stall[0]), float(stall[1]))
        self._mod.trim_newton(x0, ps[0], ps[1], self._cars(ps, n), self.PAR, self.TFP, self.TRP, self.side,
                              self.kidx, self.dint, self.dflt, self.compliant, _FD_STEP, float(tol), int(max_iter),
                              step, float(lam_fail), sn, sf, 0 if groups is None else int(groups), bool(chain),
                              base, sel, rsel, bool(absv), X, OK, NORM, ITERS, F, J, counts)
        self._merge(counts)
        return X, OK, NORM, ITERS, F, J


class CorneringModel:
    """A car reduced to what the steady-state cornering equations need (arrays of shape (4,) per wheel)."""

    def __init__(self, car, drive: DriveConfig | None = None, compliance: bool = True):
        self.car = car
        mp = mass_properties(car)
        self.lm = load_model(car)
        self.m, self.l, self.a, self.b = float(mp.m), float(mp.l), float(mp.a), float(mp.b)
        self.mg = self.m * G
        geo, susp, st = car.geometry, car.suspension, car.steering
        self.tf, self.tr = float(geo.track_front), float(geo.track_rear)
        self.xw = np.array([self.a, self.a, -self.b, -self.b])
        self.yw = np.array([self.tf / 2, -self.tf / 2, self.tr / 2, -self.tr / 2])
        self.side = np.array([1.0, -1.0, 1.0, -1.0])
        tfd, trd = math.radians(susp.toe_front_deg), math.radians(susp.toe_rear_deg)
        self.toe = np.array([-tfd, tfd, -trd, trd])  # toe-in (positive) steers the left wheel right
        cf, cr = math.radians(susp.camber_front_deg), math.radians(susp.camber_rear_deg)
        self.gamma0 = np.array([-cf, cf, -cr, cr])  # ISO inclination: negative camber = + on the left
        self.roll_camber = np.array([susp.roll_camber_front] * 2 + [susp.roll_camber_rear] * 2, dtype=float)
        self.ackermann = float(st.ackermann)
        self.steer_ratio = float(st.ratio)
        self.q_cd = 0.5 * car.aero.air_density * car.aero.cd_a
        self.q_cl = 0.5 * car.aero.air_density * car.aero.cl_a
        self.tire_f, self.tire_r = car.tires()
        self.same_tire = self.tire_f is self.tire_r
        crr_f = getattr(self.tire_f, "rolling_resistance", None)
        crr_r = getattr(self.tire_r, "rolling_resistance", None)
        crr_f = car.tires_front.rolling_resistance if crr_f is None else crr_f
        crr_r = car.tires_rear.rolling_resistance if crr_r is None else crr_r
        self.crr = np.array([crr_f, crr_f, crr_r, crr_r], dtype=float)
        self.drive = drive_config(car) if drive is None else drive
        cp = car.compliance
        self.compliant = compliance and any(float(getattr(cp, k) or 0.0) != 0.0 for k in (
            "toe_fy_front_deg_per_kN", "toe_fx_front_deg_per_kN", "toe_mz_front_deg_per_kNm",
            "camber_fy_front_deg_per_kN", "toe_fy_rear_deg_per_kN", "toe_fx_rear_deg_per_kN",
            "toe_mz_rear_deg_per_kNm", "camber_fy_rear_deg_per_kN"))
        d = math.radians(1.0) / 1000.0  # deg per kN -> rad per N
        self.k_toe_fy = np.array([cp.toe_fy_front_deg_per_kN] * 2 + [cp.toe_fy_rear_deg_per_kN] * 2) * d
        self.k_toe_fx = np.array([cp.toe_fx_front_deg_per_kN] * 2 + [cp.toe_fx_rear_deg_per_kN] * 2) * d
        self.k_toe_mz = np.array([cp.toe_mz_front_deg_per_kNm] * 2 + [cp.toe_mz_rear_deg_per_kNm] * 2) * d
        self.k_cam_fy = np.array([cp.camber_fy_front_deg_per_kN] * 2 + [cp.camber_fy_rear_deg_per_kN] * 2) * d
        self.k_column = float(cp.steering_column_deg_per_Nm)
        self.wr = np.asarray(self.drive.radius, dtype=float)
        self.ncar = None  # a single car; see :meth:`stacked`
        self._open_humps: list = []
        #: path-tangential acceleration the trim holds, m/s² (0: the steady state; :func:`accelerated`)
        self.a_t = 0.0

    def take_open_humps(self, kind: str) -> list:
        """The limit searches of this car since the last call whose answer may be the lower of two humps of the
        trim branch (:func:`limit_search`: a fold was met, and no look past could follow the branch until p
        had fallen ``fold_jit.DIP`` below it), of ``kind`` "v" (the curvature limit at a speed: the speeds, m/s)
        or "R" (the speed limit on a radius: the radii, m); those are then forgotten."""
        out = [val for k, val in self._open_humps if k == kind]
        self._open_humps = [(k, val) for k, val in self._open_humps if k != kind]
        return out

    # -- several cars sharing the tires and the drivetrain structure, one batch -------------------------------
    #: per-car parameters :meth:`stacked` gathers per element for the Python side (the guesses, the bounds and
    #: the channels; the kernels take each car's packed row, ``trim_jit.pack_car``)
    _PER_CAR = _Single.__slots__

    def group_key(self):
        """Cars with equal keys can be solved in one stacked batch (same tire objects and drive structure)."""
        d = self.drive
        return (id(self.tire_f), id(self.tire_r), d.driven, tuple(sorted(d.axle_mode.items())), d.lsd_bias_ratio,
                d.lsd_preload, d.split_front, d.torque_vectoring, self.compliant)

    @classmethod
    def stacked(cls, models):
        """One model for several cars (equal :meth:`group_key`); evaluate it with ``ci`` = the car index of every
        element.  Each element's arithmetic is the single car's: results equal the per-car solves."""
        base = models[0]
        if any(m.group_key() != base.group_key() for m in models):
            raise ValueError("stacked: the cars differ in tires or drivetrain structure")
        out = cls.__new__(cls)
        out.car, out.models, out.ncar = None, list(models), len(models)
        out._open_humps = []
        for name in ("tire_f", "tire_r", "same_tire", "side", "drive", "compliant"):
            setattr(out, name, getattr(base, name))
        # one np.array of the cars' values per parameter (the same float64 rows as np.stack of np.asarray each,
        # without a 0-d array per car and parameter)
        lm = cls._LM_KEYS
        out._stack = {name: np.array([getattr(m.lm, lm[name]) for m in models] if name in lm else
                                     [getattr(m, name) for m in models], dtype=float)
                      for name in cls._PER_CAR}
        return out

    #: the load model's attribute of each ``lm_`` parameter
    _LM_KEYS = {"lm_c0": "c0", "lm_c_v2": "c_v2", "lm_c_ax": "c_ax", "lm_c_ay": "c_ay",
                "lm_roll_f": "roll_front_per_ay", "lm_roll_r": "roll_rear_per_ay"}

    def _param(self, name):
        key = self._LM_KEYS.get(name)
        return getattr(self, name) if key is None else getattr(self.lm, key)

    def params(self, ci=None):
        """Per-element parameters: the model itself for one car, else the gathered values of cars ``ci``."""
        if self.ncar is None:
            single = self.__dict__.get("_single")
            if single is None:
                single = self._single = _Single(self)
            return single
        last = self.__dict__.get("_last")
        if last is not None and last[0] is ci:  # evaluate, steer_angles, the residuals: one gather per call
            return last[1]
        g = _Gathered(self._stack, np.asarray(ci).astype(np.intp))
        self._last = (ci, g)
        return g

    # -- tires ------------------------------------------------------------------------------------------------
    def slip_stiffness(self, fz, kappa, alpha, gamma):
        """(∂F_x/∂κ, ∂F_y/∂α) per wheel (..., 4) at the tire inputs: the tire kernels' analytic partial derivatives
        (:func:`lapsim.tires.tire_jit.slip_stiffness`)."""
        from lapsim.tires.tire_jit import slip_stiffness

        if self.same_tire:
            return slip_stiffness(self.tire_f, fz, kappa, alpha, gamma, self.side)
        f = slip_stiffness(self.tire_f, fz[..., :2], kappa[..., :2], alpha[..., :2], gamma[..., :2], self.side[:2])
        r = slip_stiffness(self.tire_r, fz[..., 2:], kappa[..., 2:], alpha[..., 2:], gamma[..., 2:], self.side[2:])
        return tuple(np.concatenate([a, b], axis=-1) for a, b in zip(f, r))

    def peak_slips(self, fz, gamma):
        """(alpha_peak, kappa_peak) per wheel (..., 4)."""
        fz = np.maximum(fz, 1.0)
        ap = np.concatenate([self.tire_f.peak_slip_angle(fz[..., :2], gamma[..., :2]),
                             self.tire_r.peak_slip_angle(fz[..., 2:], gamma[..., 2:])], axis=-1)
        kp = np.concatenate([self.tire_f.peak_slip_ratio(fz[..., :2], gamma[..., :2]),
                             self.tire_r.peak_slip_ratio(fz[..., 2:], gamma[..., 2:])], axis=-1)
        return np.abs(ap), np.abs(kp)

    # -- the state --------------------------------------------------------------------------------------------
    def evaluate(self, v, c, beta, delta, kappa, ci=None):
        """Every channel of the states (v, c, β, δ, κ (..., 4)); arrays broadcast over leading axes (``ci``: the
        car of each element, stacked models).  Evaluated by the trim kernel (:func:`lapsim.solvers.trim_jit.
        trim_detail`, the one implementation of the equations, docs/physics-cornering.md).

        Returns a dict of arrays: per wheel (..., 4) ``fz``, ``kappa``, ``fx``, ``fy`` (N), ``mz`` (N·m), ``alpha``,
        ``gamma``, ``steer`` (the road-wheel angle), ``d_steer``, ``d_gamma`` (the compliance steer and camber,
        rad), ``u`` (the wheel's ground speed along its heading, m/s); per state ``f_t``, ``f_n`` (N along and
        normal to the path, drag included), ``m_z`` (N·m), ``drag`` (N), ``ay``, ``ax`` (m/s²), ``roll_f``,
        ``roll_r`` (rad) and ``residuals`` (..., k): the trim residuals of the drive's equations with these slip
        ratios (:meth:`trim_residuals` where the undriven wheels' κ are 0)."""
        from lapsim.solvers import trim_jit

        v, c, beta, delta, kappa = (np.asarray(a, dtype=float) for a in (v, c, beta, delta, kappa))
        shape = np.broadcast_shapes(v.shape, c.shape, beta.shape, delta.shape, kappa.shape[:-1],
                                    () if ci is None else np.shape(ci))
        x4 = np.empty(shape + (6,))
        x4[..., 0] = delta
        x4[..., 1] = beta
        x4[..., 2:] = kappa

        def flat(a):
            return np.ascontiguousarray(np.broadcast_to(a, shape)).ravel()

        R, DW, DS = self.jit_eval().detail(x4.reshape(-1, 6), flat(v), flat(c),
                                           None if ci is None else flat(np.asarray(ci)).astype(np.int64))
        out = {name: DS[:, j].reshape(shape) for j, name in enumerate(trim_jit.DETAIL_S)}
        out.update({name: DW[:, j].reshape(shape + (4,)) for j, name in enumerate(trim_jit.DETAIL_W)})
        out["residuals"] = R.reshape(shape + (self.n_unknowns,))
        return out

    # -- the compiled trim kernel (lapsim.solvers.trim_jit) --------------------------------------------------
    def jit_eval(self):
        """The compiled trim kernels bound to this model (a :class:`_JitTrim`, built once): ``(x (n, k), [v, c(,
        ci)], want_jac) -> (F (n, k), J (n, k, k) or None)`` evaluates the trim residuals and their Jacobians."""
        fn = self.__dict__.get("_jit_fn")
        if fn is None:
            fn = self._jit_fn = _JitTrim(self)
        return fn

    # -- unknown vector <-> kappa ----------------------------------------------------------------------------
    @property
    def n_unknowns(self) -> int:
        return 2 + self.drive.n_driven

    def kappa_of(self, x):
        kappa = np.zeros(x.shape[:-1] + (4,))
        idx = self.__dict__.get("_driven_idx")
        if idx is None:
            d = list(self.drive.driven)
            # consecutive driven wheels (RWD (2, 3), AWD (0..3)): a slice assignment, the same values
            idx = slice(d[0], d[-1] + 1) if d and d == list(range(d[0], d[-1] + 1)) else d
            self._driven_idx = idx
        kappa[..., idx] = x[..., 2:]
        return kappa

    def trim_residuals(self, x, v, c, ci=None):
        """Trim residuals (..., k) of unknowns x = [δ, β, κ_driven...] at speed v and curvature c (``ci``: the
        car of each element, stacked models only), by the compiled kernel (:func:`lapsim.solvers.trim_jit.
        trim_eval`): the normal and tangential force balance, the yaw moment and the drive distribution
        (docs/physics-cornering.md), each normalised (by m·g, m·g·l)."""
        x = np.asarray(x, dtype=float)
        shape = np.broadcast_shapes(x.shape[:-1], np.shape(v), np.shape(c), np.shape(ci) if ci is not None
                                    else ())
        ps = [np.broadcast_to(np.asarray(v, float), shape).ravel(),
              np.broadcast_to(np.asarray(c, float), shape).ravel()]
        if ci is not None:
            ps.append(np.broadcast_to(np.asarray(ci), shape).ravel())
        xf = np.broadcast_to(x, shape + x.shape[-1:]).reshape(-1, x.shape[-1])
        return self.jit_eval()(xf, ps, False)[0].reshape(shape + (self.n_unknowns,))

    # -- guesses ----------------------------------------------------------------------------------------------
    def linear_guess(self, v, c, ci=None):
        """Bicycle-model trim with linear tires (cornering stiffness at the static loads), slips clipped."""
        P = self.params(ci)
        v, c = np.broadcast_arrays(np.asarray(v, float), np.asarray(c, float))
        fz0 = P.lm_c0 + P.lm_c_v2 * (v * v)[..., None]
        fz0 = np.maximum(fz0, 1.0)
        g0 = np.broadcast_to(P.gamma0, fz0.shape)
        cs = np.concatenate([self.tire_f.cornering_stiffness(fz0[..., :2], g0[..., :2]),
                             self.tire_r.cornering_stiffness(fz0[..., 2:], g0[..., 2:])], axis=-1)
        # only a warm start: the clip uses the peak slip angle of the left wheel of each axle
        ap_f = np.abs(self.tire_f.peak_slip_angle(fz0[..., 0], g0[..., 0]))
        ap_r = np.abs(self.tire_r.peak_slip_angle(fz0[..., 2], g0[..., 2]))
        ay = v * v * c
        a_f = np.clip(P.m * P.b / P.l * ay / (cs[..., 0] + cs[..., 1]), -0.7 * ap_f, 0.7 * ap_f)
        a_r = np.clip(P.m * P.a / P.l * ay / (cs[..., 2] + cs[..., 3]), -0.7 * ap_r, 0.7 * ap_r)
        beta = np.arctan(P.b * c) - a_r
        delta = np.arctan(P.l * c) + a_f - a_r
        x = np.zeros(v.shape + (self.n_unknowns,))
        x[..., 0] = delta
        x[..., 1] = beta
        a_t = np.asarray(P.a_t, dtype=float)
        if np.any(a_t != 0.0):   # an accelerated trim (:func:`accelerated`): the force m·a_t + drag on the driven
            d = list(self.drive.driven)          # (or braked) wheels by their slip stiffness, clipped
            g0 = np.broadcast_to(P.gamma0, fz0.shape)
            ck = np.concatenate([self.tire_f.longitudinal_stiffness(fz0[..., :2], g0[..., :2]),
                                 self.tire_r.longitudinal_stiffness(fz0[..., 2:], g0[..., 2:])], axis=-1)
            kp = self.__dict__.get("_kp_static")
            if kp is None:   # the peak slip ratios at the static loads, per car (a warm start's clip only)
                f0 = np.maximum(np.asarray(self._stack["lm_c0"] if self.ncar is not None else P.lm_c0, float), 1.0)
                gs = np.broadcast_to(self._stack["gamma0"] if self.ncar is not None else P.gamma0, f0.shape)
                kp = self._kp_static = np.concatenate([self.tire_f.peak_slip_ratio(f0[..., :2], gs[..., :2]),
                                                       self.tire_r.peak_slip_ratio(f0[..., 2:], gs[..., 2:])],
                                                      axis=-1)
            if self.ncar is not None:
                kp = kp[np.asarray(ci).astype(np.intp)]
            force = P.m * a_t + P.q_cd * v * v
            kap = force[..., None] / np.maximum(ck[..., d].sum(axis=-1, keepdims=True), 1.0)
            x[..., 2:] = np.clip(kap, -0.7 * np.abs(kp[..., d]), 0.7 * np.abs(kp[..., d]))
        return x


def braking_drive(car) -> DriveConfig:
    """The brakes as a :class:`DriveConfig` for the trim: every wheel carries a longitudinal force, equal left and
    right on an axle (one pressure per axle: the "equal" residual), the axles' share of the *tire* force fixed by
    the brake balance as :class:`lapsim.vehicle.brakes.BrakeModel` has it: the front brake force β·B less the
    front wheels' inertia m_wf·d, B = (m + m_wf + m_wr)·d at deceleration d (drag and rolling resistance left out
    of the share), so the front share of the tire force is s = (β·(m + m_wf + m_wr) − m_wf)/m, the same at every
    deceleration; as a torque split s·r_f / (s·r_f + (1 − s)·r_r)."""
    from lapsim.vehicle.brakes import brake_model

    bm = brake_model(car)
    s = (bm.beta * (bm.m + bm.m_wf + bm.m_wr) - bm.m_wf) / bm.m
    rf, rr = float(car.tires_front.radius), float(car.tires_rear.radius)
    return DriveConfig(driven=(0, 1, 2, 3), axle_mode={"front": "equal", "rear": "equal"}, lsd_bias_ratio=None,
                       lsd_preload=0.0, split_front=s * rf / (s * rf + (1.0 - s) * rr),
                       torque_vectoring=False, radius=(rf, rf, rr, rr))


def accelerated(model: "CorneringModel", a_t: float) -> "CorneringModel":
    """A copy of the single-car ``model`` whose trims hold the path-tangential acceleration ``a_t`` (m/s²): the
    tangential force balance Σ F·t = m·a_t (drag and rolling resistance in Σ F·t) and the loads at the vehicle-axis
    accelerations a_x = a_t cos β − v²c sin β, a_y = a_t sin β + v²c cos β (docs/physics-cornering.md); the
    drive (or, with a ``model`` on :func:`braking_drive`, the brakes) shares the force.  Quasi-steady: no yaw
    acceleration.  Stack copies at several a_t with :meth:`CorneringModel.stacked` (one row each)."""
    import copy

    if model.ncar is not None:
        raise ValueError("accelerated: a single-car model")
    out = copy.copy(model)
    out.__dict__ = {k: v for k, v in model.__dict__.items() if k not in ("_jit_row", "_jit_fn", "_single")}
    out.a_t = float(a_t)
    out._open_humps = []
    return out


# --------------------------------------------------------------------------------------------------------------
# Batched damped Newton (Levenberg-Marquardt): the trim kernel's
# --------------------------------------------------------------------------------------------------------------
def solve_batch(fun, x0, params, tol=TOL, max_iter=40, step_max=None, lam_fail=1e4, stall=None):
    """Solve fun(x, *params) = 0 for every element of a batch: fun a model's :meth:`CorneringModel.trim_residuals`
    (the trim kernel's iteration, :func:`_newton`).

    x0: (N, k); params: arrays (N,) broadcast to the elements ([v, c] or [v, c, ci]).
    Returns (x, converged (N,), residual norm (N,), iterations (N,)).  Each element has its own damping and
    convergence test, so its iterates never depend on the rest of the batch.
    """
    x, ok, norm, iters, _f, _jac = _newton(fun, x0, params, tol, max_iter, step_max, lam_fail, stall)
    return x, ok, norm, iters


def _newton(fun, x0, params, tol=TOL, max_iter=40, step_max=None, lam_fail=1e4, stall=None, groups=None,
            chain=False):
    """:func:`solve_batch`, also returning the last residuals and Jacobians: the compiled iteration
    (:func:`lapsim.solvers.trim_jit.trim_newton`, analytic Jacobians) on a model's
    :meth:`CorneringModel.trim_residuals`, with its options ``groups`` = K (the rows are consecutive blocks of K
    candidates of one search element in increasing order of the searched parameter; after a block's first failure
    its later candidates are dropped) and ``chain`` (a block's candidates solved in order, each warm-started from
    its predecessor's trim)."""
    if getattr(fun, "__func__", None) is not CorneringModel.trim_residuals:
        raise TypeError("_newton: the iteration is the trim kernel's; pass a CorneringModel's trim_residuals")
    x = np.array(x0, dtype=float)
    N, k = x.shape
    params = [np.broadcast_to(np.asarray(p, dtype=float), (N,)).copy() for p in params]
    step_max = np.full(k, 0.15) if step_max is None else np.asarray(step_max, dtype=float)
    return fun.__self__.jit_eval().newton(x, params, tol, max_iter, step_max, lam_fail, stall, groups, chain)


def solve_reduced(model, z0, base, sel, rsel, absv=False, tol=TOL, max_iter=40, step_max=None, lam_fail=1e4):
    """A reduced system of the trim equations solved by the trim kernel's damped Newton (the MMD's constant-radius,
    constant-speed and Cn = 0 systems, :mod:`lapsim.solvers.mmd`).

    The extended state of every element is base (N, k + 2) [δ, β, κ_driven..., v, c] (k = model.n_unknowns) with
    the components ``sel`` (m,) unknown, started from z0 (N, m) (the speed v = |s_v| with ``absv``); the
    residuals are the rows ``rsel`` (m,) of :meth:`CorneringModel.trim_residuals` (normal force, tangential force,
    yaw moment, drive distribution...), their Jacobian the analytic one (forward differences for compliant
    models).  Returns (z, converged (N,), residual norm (N,), iterations (N,))."""
    z = np.array(z0, dtype=float)
    N, m = z.shape
    step_max = np.full(m, 0.15) if step_max is None else np.asarray(step_max, dtype=float)
    X, OK, NORM, ITERS, _f, _j = model.jit_eval().newton(z, [], tol, max_iter, step_max, lam_fail, None, None,
                                                          reduced=(base, sel, rsel, absv))
    return X, OK, NORM, ITERS


# --------------------------------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------------------------------
@dataclass
class TrimResult:
    """Trimmed states (arrays over the batch; per-wheel arrays (..., 4) in the order FL, FR, RL, RR)."""

    v: Any
    c: Any                 #: path curvature 1/R, signed (left turn +), 1/m
    x: Any                 #: unknowns [δ, β, κ_driven...]
    converged: Any
    channels: dict = field(default_factory=dict)
    limit: Any = None      #: per element: limiting factor text (limit searches only)

    @property
    def radius(self):
        return 1.0 / np.abs(self.c)

    @property
    def ay(self):
        """Acceleration along the path normal v²/R, m/s² (signed, left +)."""
        return self.v * self.v * self.c

    @property
    def delta(self):
        return self.x[..., 0]

    @property
    def beta(self):
        return self.x[..., 1]


def state_channels(model: CorneringModel, v, c, x, ci=None, utilisation=True) -> dict:
    """Every output channel of the trimmed states (v, c, x) of ``model`` (car ``ci`` of a stacked model):
    :meth:`CorneringModel.evaluate` plus slip ratio, combined slip ρ (``utilisation``), wheel torque and
    steering-wheel angle."""
    P = model.params(ci)
    e = model.evaluate(v, c, x[..., 1], x[..., 0], model.kappa_of(x), ci=ci)
    e["kappa"] = model.kappa_of(x)
    if utilisation:       # (the tires' peak slips: their cost dominates for some tire models)
        ap, kp = model.peak_slips(e["fz"], e["gamma"])
        e["rho"] = np.hypot(e["alpha"] / ap, e["kappa"] / kp)
    e["torque"] = e["fx"] * P.wr * np.isin(np.arange(4), model.drive.driven)
    # steering-wheel angle: ratio × mean road-wheel angle, plus the column twist under the front aligning moments
    col_torque = -(e["mz"][..., 0] + e["mz"][..., 1]) / P.steer_ratio
    e["steering_wheel"] = P.steer_ratio * x[..., 0] + math.radians(1.0) * P.k_column * col_torque
    return e


def validity_errors(model: CorneringModel, v, c, x, ci=None, ch=None, allow_lift=False) -> list:
    """Per element of the trims (v, c, x): None where the state lies inside the model's validity, else the reason
    (one line) -- a body slip beyond :data:`BETA_VALID` from the kinematic one, a loaded wheel's slip angle or slip
    ratio beyond the physical bounds :data:`ALPHA_VALID`, :data:`KAPPA_VALID` or its tire's fitted range
    (:meth:`lapsim.tires.base.Tire.slip_range`), or a lifted wheel (Fz ≤ 0: the linear load transfer no longer
    holds and the tire carries nothing, docs/physics.md).  ``ch``: the states' :func:`state_channels` if already
    computed.  The steady-state limits (:func:`limit_on_radius`, :func:`lateral_limit`) raise
    :class:`SolverError` with it rather than report such a state."""
    v = np.atleast_1d(np.asarray(v, dtype=float))
    c = np.atleast_1d(np.asarray(c, dtype=float))
    x = np.asarray(x, dtype=float).reshape(v.size, -1)
    if ch is None:
        ch = model.evaluate(v, c, x[:, 1], x[:, 0], model.kappa_of(x), ci=ci)
    alpha = np.asarray(ch["alpha"]).reshape(v.size, 4)
    fz = np.asarray(ch["fz"]).reshape(v.size, 4)
    kappa = model.kappa_of(x)
    b = np.broadcast_to(model.params(ci).b, v.shape)
    beta = x[:, 1]
    beta_kin = np.arcsin(np.clip(c * b, -1.0, 1.0))
    lims = []
    for tire in (model.tire_f, model.tire_r):
        a_max, k_lo, k_hi = tire.slip_range()
        lims += [(min(ALPHA_VALID, a_max), max(-KAPPA_VALID, k_lo), min(KAPPA_VALID, k_hi))] * 2
    a_lim = np.array([q[0] for q in lims])
    k_lo = np.array([q[1] for q in lims])
    k_hi = np.array([q[2] for q in lims])
    loaded = fz > 0.0
    bad_a = loaded & ~(np.abs(alpha) <= a_lim)
    bad_k = loaded & ~((kappa >= k_lo) & (kappa <= k_hi))
    bad_b = ~(np.abs(beta - beta_kin) <= BETA_VALID)
    lifted = ~loaded & (not allow_lift)
    out = []
    deg = math.degrees
    for i in np.nonzero(bad_a.any(axis=1) | bad_k.any(axis=1) | bad_b | lifted.any(axis=1))[0]:
        why = []
        if bad_b[i]:
            why.append(f"body slip β = {deg(beta[i]):.1f}° is more than {deg(BETA_VALID):.0f}° from the kinematic "
                       f"{deg(beta_kin[i]):.1f}°")
        for w, corner in enumerate(CORNERS):
            if lifted[i, w]:
                why.append(f"wheel {corner.upper()} has lifted (Fz = {fz[i, w]:.0f} N)")
            if bad_a[i, w]:
                why.append(f"slip angle α_{corner} = {deg(alpha[i, w]):.1f}° is beyond ±{deg(a_lim[w]):.1f}°")
            if bad_k[i, w]:
                why.append(f"slip ratio κ_{corner} = {kappa[i, w]:.3f} is outside {k_lo[w]:g}..{k_hi[w]:g}")
        out.append((int(i), "; ".join(why)))
    res = [None] * v.size
    for i, why in out:
        turn = "left" if c[i] > 0 else "right"
        res[i] = (f"the trim at the limit ({turn} turn, v = {v[i]:.3g} m/s, R = {1.0 / abs(c[i]):.4g} m) is outside "
                  f"the model's validity: {why} (slip angles ≤ the tire's fitted range and "
                  f"{deg(ALPHA_VALID):.0f}°, body slip within {deg(BETA_VALID):.0f}° of the kinematic one; "
                  + ("" if allow_lift else "all wheels loaded; ") + "docs/physics-cornering.md)")
    return res


def check_validity(model: CorneringModel, v, c, x, ci=None, ch=None, what="steady-state limit",
                   allow_lift=False) -> None:
    """Raise :class:`SolverError` with the first reason of :func:`validity_errors`, if any."""
    for why in validity_errors(model, v, c, x, ci=ci, ch=ch, allow_lift=allow_lift):
        if why is not None:
            raise SolverError(f"{what}: {why}")


def classify_limit(model: CorneringModel, ch: dict):
    """Limiting factor per element at a limit state, from the tires' remaining slip stiffness there.

    An axle is *laterally saturated* when its side force no longer grows with slip angle
    (ΣdFy/dα < SAT_STIFFNESS × its cornering stiffness), a driven axle is *traction-saturated* when one of its
    driven wheels' Fx no longer grows with slip ratio (the slopes: the tire kernels' analytic partial derivatives,
    :meth:`CorneringModel.slip_stiffness`).  Both axles saturated: "total grip"; only the front:
    "front axle" (limit understeer); only the rear: "rear axle" (limit oversteer or rear traction); neither:
    "yaw balance" (the yaw moment cannot be trimmed although both axles still have grip).
    """
    fz, kappa, alpha, gamma = ch["fz"], ch["kappa"], ch["alpha"], ch["gamma"]
    dfx, dfy = model.slip_stiffness(fz, kappa, alpha, gamma)
    fzc = np.maximum(fz, 1.0)
    c0y = np.concatenate([model.tire_f.cornering_stiffness(fzc[..., :2], gamma[..., :2]),
                          model.tire_r.cornering_stiffness(fzc[..., 2:], gamma[..., 2:])], axis=-1)
    c0x = np.concatenate([model.tire_f.longitudinal_stiffness(fzc[..., :2], gamma[..., :2]),
                          model.tire_r.longitudinal_stiffness(fzc[..., 2:], gamma[..., 2:])], axis=-1)
    sat = []
    for axle, (i, j) in AXLES.items():
        lat = (dfy[..., i] + dfy[..., j]) < SAT_STIFFNESS * (c0y[..., i] + c0y[..., j])
        if i in model.drive.driven:
            trac = np.minimum(dfx[..., i] / c0x[..., i], dfx[..., j] / c0x[..., j]) < SAT_STIFFNESS
            lat = lat | trac
        sat.append(lat)
    sf, sr = sat
    return np.where(sf & sr, "total grip", np.where(sf, "front axle", np.where(sr, "rear axle", "yaw balance")))


# --------------------------------------------------------------------------------------------------------------
# Trim at given speed and radius
# --------------------------------------------------------------------------------------------------------------
def as_model(car_or_model, compliance=True):
    """``car_or_model`` itself if it is a :class:`CorneringModel`, else ``CorneringModel(car, compliance)``."""
    return car_or_model if isinstance(car_or_model, CorneringModel) else CorneringModel(car_or_model,
                                                                                      compliance=compliance)


def trim(car, v, radius, direction=1, x0=None, ladder=6) -> TrimResult:
    """Minimum-slip trim at speeds ``v`` (m/s) on radii ``radius`` (m), ``direction`` +1 left / −1 right.

    All broadcast to one batch.  Solved by continuation from low speed (``ladder`` steps on v², each warm-started
    from the last) so the iteration follows the low-slip branch.  Elements without a trim are flagged in
    ``converged`` (never silently returned as a solution).
    """
    model = as_model(car)
    v, radius, direction = np.broadcast_arrays(np.asarray(v, float), np.asarray(radius, float),
                                               np.asarray(direction, float))
    shape = v.shape
    v, radius, direction = v.ravel(), radius.ravel(), direction.ravel()
    c = np.sign(direction) / radius
    if x0 is not None:
        x, conv, _, _ = solve_batch(model.trim_residuals, np.asarray(x0, float).reshape(-1, model.n_unknowns),
                                    [v, c])
    else:
        x = None
        for j in range(1, ladder + 1):
            vj = v * math.sqrt(j / ladder)
            guess = model.linear_guess(vj, c) if x is None else x
            x, conv, _, _ = solve_batch(model.trim_residuals, guess, [vj, c])
    res = TrimResult(v=v.reshape(shape), c=c.reshape(shape), x=x.reshape(shape + (model.n_unknowns,)),
                     converged=conv.reshape(shape))
    res.channels = state_channels(model, res.v, res.c, res.x)
    return res


# --------------------------------------------------------------------------------------------------------------
# Limit searches
# --------------------------------------------------------------------------------------------------------------
def mu_bound(model: CorneringModel) -> float:
    """An upper bound of any tire's friction coefficient over the loads of a cornering car (bracketing only)."""
    if model.ncar is not None:
        todo = [m for m in model.models if "_mu_bound" not in m.__dict__]
        if len(todo) > 1:   # the stacked cars share the tires: one call per tire and direction for all of them
            for m, b in zip(todo, _mu_bounds(todo[0].tire_f, todo[0].tire_r, [m.lm.c0 for m in todo])):
                m._mu_bound = b
        return np.array([mu_bound(m) for m in model.models])
    bound = model.__dict__.get("_mu_bound")
    if bound is None:   # (depends on the car only: computed once per model)
        bound = model._mu_bound = _mu_bounds(model.tire_f, model.tire_r, [model.lm.c0])[0]
    return bound


def _mu_bounds(tire_f, tire_r, c0s) -> list:
    """:func:`mu_bound` of cars with static wheel loads ``c0s`` (one (4,) array per car) on these tires: the
    largest μx, μy of either tire at 0.1, 0.5, 1 and 2 × each static load (elementwise, so one row per car gives
    each car's own numbers)."""
    fz = np.maximum(np.asarray(c0s, dtype=float), 1.0)
    loads = np.concatenate([fz * 0.1, fz * 0.5, fz, fz * 2.0], axis=1)
    mu = np.concatenate([tire_f.mu_x(loads), tire_f.mu_y(loads), tire_r.mu_x(loads), tire_r.mu_y(loads)], axis=1)
    return [float(b) for b in np.max(mu, axis=1)]


def _pp(v, c, ci):
    """Parameters of :meth:`CorneringModel.trim_residuals` for solve_batch."""
    return [v, c] if ci is None else [v, c, ci]


def _sub(ci, idx):
    return None if ci is None else ci[idx]


def _det(jac):
    """Determinant of each element's trim Jacobian (k × k), the fold indicator of the limit search."""
    return np.linalg.det(jac) if jac.shape[0] else np.zeros(0)


def _fold_gap(p1, d1, p2, d2):
    """p* − p2 where the Jacobian determinant, extrapolated linearly through (p1, d1) and (p2, d2) (p1 < p2),
    vanishes; inf where |det| does not fall towards 0.

    Close to a fold det ∝ (p* − p)^q with q < 1 (q = ½ for a quadratic fold; on the fst05e, where the inner
    rear wheel spins up, q falls from ≈ 1 at 1 % below the limit to ≈ 0.55 at 1e-5 below it): there the linear
    extrapolation over-estimates the gap (by 2–3× at 1e-4 on the fst05e), so accepting a trim once it is below
    the tolerance is on the safe side.  A few per cent below the limit q > 1 and it under-estimates the gap:
    used there only to place candidates, never to accept."""
    ok = (np.isfinite(p1) & np.isfinite(d1) & np.isfinite(d2) & (d1 * d2 > 0) & (np.abs(d2) < np.abs(d1))
          & (p2 > p1))
    den = np.where(ok, d1 - d2, 1.0)
    return np.where(ok, (p2 - np.where(ok, p1, 0.0)) * d2 / den, np.inf)


#: A fast candidate that converged further than this from its warm start (rad, slip ratio) may have jumped to
#: another branch: it is re-tried by continuation (:func:`_retry`) instead of being accepted.
_JUMP_FAST = 0.1


def _multisection(model, v_of, c_of, p_lo, p_hi, x_lo, n_cand=5, rtol=LIMIT_RTOL, max_rounds=40,
                  max_iter=10, ci=None, d_lo=None, extrapolate=True):
    """Largest p in [p_lo, p_hi] reached by the trimmed branch from p_lo, per element (vectorised
    multisection with verified brackets).

    ``extrapolate=False``: the plain multisection (uniform candidates, linear-model warm starts, bracket test
    only), used for torque-vectoring cars whose SLSQP / trust-constr refinement starts from the equal-torque limit.

    Each round solves ``n_cand`` candidates per element in one batch (a fast, capped Newton iteration),
    warm-started along the secant of the two highest trims known (else from the highest, shifted by the linear
    model).  The Jacobian determinants of the two highest trims, extrapolated to zero (:func:`_fold_gap`),
    narrow the next round's candidates to the part of the bracket below the extrapolated fold (×1.25), and an
    element is done once that extrapolated fold lies within ``rtol`` above its highest trim, from two trims less
    than 1 % apart.

    A failed candidate is only *tentatively* "no trim": the capped iteration from a distant warm start can miss
    a trim that exists (a false failure).  The first failure of a block is re-tried at once by continuation
    from the nearest converged trim below it (:func:`_retry`: tangent predictor, steps halved on failure, a
    generous iteration cap); only a point that still fails from a converged trim closer than ``_VERIFY`` × p is
    a verified upper bracket.  An element whose bracket has closed to ``rtol`` is done only on a verified
    bracket (else its upper end is re-tried from the trim just below, and the search resumes above it if that
    trims).  Everything is per element: no element's candidates or iterates depend on the rest of the batch.
    """
    n, k = x_lo.shape
    p_max = p_hi.copy()
    p_lo, p_hi, x_lo = p_lo.copy(), p_hi.copy(), x_lo.copy()
    d_lo = np.full(n, np.nan) if d_lo is None else d_lo.copy()
    p_pr, d_pr, x_pr = np.full(n, np.nan), np.full(n, np.nan), np.full((n, k), np.nan)
    tent = np.zeros(n, bool)       # p_hi is an unverified failure
    done = np.zeros(n, bool)
    n_false = np.zeros(n)          # consecutive false failures (the resumed bracket doubles each time)
    p_cap = p_max.copy()           # the bound of the search, or a verified failure (_retry) below it
    wide = np.zeros(n, bool)       # the det-extrapolated fold was passed: next round over the whole bracket
    frac_in = np.arange(1, n_cand + 1) / (n_cand + 1)      # strictly inside (p_lo, p_hi)
    frac_top = np.arange(1, n_cand + 1) / n_cand            # up to the extrapolated fold (inclusive)

    def accept(e, p_new, x_new, d_new):
        """Trims (p_new, x_new) above p_lo become the highest (the old highest the previous)."""
        p_pr[e], d_pr[e], x_pr[e] = p_lo[e], d_lo[e], x_lo[e]
        p_lo[e], x_lo[e], d_lo[e] = p_new, x_new, d_new

    for _ in range(max_rounds):
        # a closed bracket on an unverified failure: re-try its upper end from the trim just below
        ver = np.nonzero(~done & tent & ((p_hi - p_lo) <= _VERIFY * p_hi))[0]
        if ver.size:
            # the continuation goes on past the tentative failure, to 3 % above it (twice as far after each
            # further false failure in a row: a long stretch of the branch where the fast candidates fail, e.g.
            # along a limited-slip differential's clip, costs log(length) cycles), never past a verified bound
            target = np.minimum(p_cap[ver], p_hi[ver] * (1.0 + _RESUME * 2.0 ** n_false[ver]))
            ok, pa, xa, da, pf = _retry(model, v_of, c_of, ver, p_lo[ver], x_lo[ver], target, ci,
                                        p_prev=p_pr[ver], x_prev=x_pr[ver])
            up = pa > p_lo[ver]
            accept(ver[up], pa[up], xa[up], da[up])
            # it trims: a false failure; the search resumes above it (a tentative bracket 3 % higher); else pf
            # failed from a trim within _VERIFY below it: a verified bound
            p_hi[ver] = np.where(ok, np.minimum(p_cap[ver], pa * (1.0 + _RESUME)), pf)
            p_cap[ver] = np.where(ok, p_cap[ver], pf)
            n_false[ver] = np.where(ok, n_false[ver] + 1.0, 0.0)
            tent[ver] = ok & (p_hi[ver] < p_cap[ver])
        act = np.nonzero(~done & ((p_hi - p_lo) > rtol * p_hi))[0]
        if act.size == 0:
            break
        lo, hi = p_lo[act], p_hi[act]
        gap = _fold_gap(p_pr[act], d_pr[act], lo, d_lo[act])
        top = lo + 1.25 * gap
        narrow = (top < hi) & extrapolate & ~wide[act]
        P = np.where(narrow[:, None], lo[:, None] + (np.where(narrow, top, hi) - lo)[:, None] * frac_top,
                     lo[:, None] + (hi - lo)[:, None] * frac_in)                     # (na, K)
        idx = np.repeat(act, n_cand)
        pf = P.ravel()
        vv, cc = v_of(pf, idx), c_of(pf, idx)
        sec = np.isfinite(p_pr[act]) & extrapolate
        X0 = np.repeat(x_lo[act], n_cand, axis=0)
        if np.any(sec):  # secant of the two highest trims
            slope = ((x_lo[act] - np.where(sec[:, None], x_pr[act], 0.0))
                     / np.where(sec, lo - np.where(sec, p_pr[act], 0.0), 1.0)[:, None])
            X0 = X0 + np.where(np.repeat(sec, n_cand)[:, None],
                               (pf - np.repeat(lo, n_cand))[:, None] * np.repeat(slope, n_cand, axis=0), 0.0)
        if not np.all(sec):  # shift by the linear model's change between p_lo and the candidate
            lin_lo = model.linear_guess(v_of(lo, act), c_of(lo, act), _sub(ci, act))
            shift = model.linear_guess(vv, cc, _sub(ci, idx)) - np.repeat(lin_lo, n_cand, axis=0)
            X0 = X0 + np.where(np.repeat(sec, n_cand)[:, None], 0.0, shift)
        X, conv, _, _, _, J = _newton(model.trim_residuals, X0, _pp(vv, cc, _sub(ci, idx)), max_iter=max_iter,
                                      lam_fail=1e2, stall=(4, 1e-3), groups=n_cand, chain=True)
        conv = (conv & (np.max(np.abs(X - X0), axis=1) <= _JUMP_FAST)).reshape(-1, n_cand)
        X = X.reshape(-1, n_cand, k)
        D = _det(J).reshape(-1, n_cand)
        n_ok = np.cumprod(conv, axis=1).sum(axis=1)
        # every candidate up to 1.25 x the extrapolated fold trimmed: det J is falling without a fold ahead
        # (e.g. along a limited-slip clip); the next round spreads its candidates over the whole bracket
        wide[act] = narrow & (n_ok == n_cand)
        rows = np.nonzero(n_ok > 0)[0]
        e = act[rows]
        two = n_ok[rows] >= 2
        j1 = np.maximum(n_ok[rows] - 2, 0)
        p_pr[e] = np.where(two, P[rows, j1], p_lo[e])
        d_pr[e] = np.where(two, D[rows, j1], d_lo[e])
        x_pr[e] = np.where(two[:, None], X[rows, j1], x_lo[e])
        p_lo[e] = P[rows, n_ok[rows] - 1]
        x_lo[e] = X[rows, n_ok[rows] - 1]
        d_lo[e] = D[rows, n_ok[rows] - 1]
        rows = np.nonzero(n_ok < n_cand)[0]
        pfail = P[rows, n_ok[rows]]
        p_hi[act[rows]] = pfail
        # a failure from a warm start further than _VERIFY below it is only tentative (re-tried once the bracket
        # has closed to _VERIFY); one from a closer converged trim is a verified bound
        tent[act[rows]] = (pfail - lo[rows]) > _VERIFY * pfail
        g = _fold_gap(p_pr[act], d_pr[act], p_lo[act], d_lo[act])
        close = (p_lo[act] - p_pr[act]) < 0.01 * p_lo[act]
        done[act] |= close & (g <= rtol * p_lo[act]) & extrapolate
    else:
        # a search that stopped early is never reported as the limit: an unverified bracket (the failure above
        # may be a false one) or one still wider than 1 % is a failure of the search
        left = ~done & (tent | ((p_hi - p_lo) > 1e3 * rtol * p_hi))
        if np.any(left):
            raise SolverError("steady-state limit search: no verified bracket of the limit after %d rounds "
                              "(highest trim %.6g, unverified bound %.6g)"
                              % (max_rounds, p_lo[left][0], p_hi[left][0]))
    return p_lo, x_lo


#: A failed trial point bounds the limit search only if it fails from a converged trim closer than this share
#: of the searched parameter (secant or tangent predictor, :data:`_RETRY_ITER` iterations).
_VERIFY = 2e-3
#: Largest continuation step of a re-try (share of p).
_STEP_MAX = 0.02
#: After a false failure the search resumes below a tentative bracket this share higher.
_RESUME = 0.03
#: Branch following: a converged point counts as the continuation of a trim only if the corrector moved it less
#: than this (rad, slip ratio) plus half the predicted change from the trim; a larger jump lands on another
#: branch (e.g. the drift branch of a car whose rear slides at 8–13° slip angle).
_JUMP = 0.02


def _on_branch(x, x_pred, x_from):
    """Per row: x (converged) is close enough to the predictor x_pred made from the trim x_from."""
    corr = np.max(np.abs(x - x_pred), axis=-1)
    pred = np.max(np.abs(x_pred - x_from), axis=-1)
    return corr <= _JUMP + 0.5 * np.minimum(pred, 0.05)


def _retry(model, v_of, c_of, e, pa, xa, pf, ci=None, p_prev=None, x_prev=None):
    """Continuation from the converged trims (pa, xa) of elements ``e`` towards the failed points pf.

    Natural-parameter continuation: predictor along the secant of the last two trims (``p_prev``/``x_prev``
    where finite, else the tangent dx/dp = −J⁻¹ ∂F/∂p by forward differences), corrector the damped Newton
    iteration with :data:`_RETRY_ITER` iterations, the corrected point accepted only on the branch
    (:func:`_on_branch`); steps at most :data:`_STEP_MAX` × p, halved on failure, doubled on success.  Returns
    (reached, p_a, x_a, det_a, p_fail): ``reached`` where pf trims; else p_a/x_a the highest trim reached and
    p_fail a point within :data:`_VERIFY` × p above it that fails from there (a verified bound).  Per element:
    the steps of one element never depend on the others."""
    n = pa.size
    pa, xa, pf = pa.astype(float).copy(), xa.copy(), pf.astype(float).copy()
    pp_ = np.full(n, np.nan) if p_prev is None else p_prev.astype(float).copy()
    xp_ = np.full(xa.shape, np.nan) if x_prev is None else x_prev.copy()
    da = np.full(n, np.nan)
    h = np.minimum(pf - pa, _STEP_MAX * np.abs(pa))
    reached = np.zeros(n, bool)
    fin = np.zeros(n, bool)
    for _ in range(60):
        a = np.nonzero(~fin)[0]
        if a.size == 0:
            break
        ea = e[a]
        sec = np.isfinite(pp_[a]) & (pp_[a] < pa[a]) & np.all(np.isfinite(xp_[a]), axis=1)
        tan = np.where(sec[:, None], (xa[a] - np.where(sec[:, None], xp_[a], 0.0))
                       / np.where(sec, pa[a] - np.where(sec, pp_[a], 0.0), 1.0)[:, None], 0.0)
        t = np.nonzero(~sec)[0]
        if t.size:  # tangent at the trim
            et = ea[t]
            hp = 1e-6 * np.maximum(np.abs(pa[a][t]), 1e-9)
            f0, jac = _newton(model.trim_residuals, xa[a][t], _pp(v_of(pa[a][t], et), c_of(pa[a][t], et),
                                                                  _sub(ci, et)), max_iter=0)[4:]
            f1 = model.trim_residuals(xa[a][t], *_pp(v_of(pa[a][t] + hp, et), c_of(pa[a][t] + hp, et),
                                                     _sub(ci, et)))
            fp = (f1 - f0) / hp[:, None]
            try:
                tt = -np.linalg.solve(jac, fp[..., None])[..., 0]
            except np.linalg.LinAlgError:
                tt = -np.einsum("nij,nj->ni", np.linalg.pinv(jac), fp)
            tan[t] = np.where(np.isfinite(tt), tt, 0.0)
        pt = pa[a] + h[a]
        x0 = xa[a] + h[a][:, None] * tan
        vt, ct = v_of(pt, ea), c_of(pt, ea)
        X, conv, _, _, _, J = _newton(model.trim_residuals, x0, _pp(vt, ct, _sub(ci, ea)), max_iter=_RETRY_ITER,
                                      lam_fail=1e2, stall=(4, 1e-2))
        conv &= _on_branch(X, x0, xa[a])
        g = a[conv]
        pp_[g], xp_[g] = pa[g], xa[g]
        pa[g], xa[g], da[g] = pt[conv], X[conv], _det(J[conv])
        at_end = g[pa[g] >= pf[g]]
        reached[at_end] = fin[at_end] = True
        h[g] = np.minimum(np.minimum(2.0 * h[g], pf[g] - pa[g]), _STEP_MAX * np.abs(pa[g]))
        b = a[~conv]
        small = h[b] <= _VERIFY * np.abs(pt[~conv])
        pf[b[small]] = pt[~conv][small]
        fin[b[small]] = True
        h[b] = 0.5 * h[b]
    pf = np.where(fin, pf, pa + h)   # (not settled within the step budget: the last step tried is the bound)
    return reached, pa, xa, da, pf


def _start(model, v, c, mode="v", tries=6, ci=None):
    """A converged low-slip trim to start a limit search from: lower v (mode "v") or |c| until it trims.

    ``mode`` may be a boolean array per element (True: lower v, False: lower |c|)."""
    v, c = v.copy(), c.copy()
    mv = np.broadcast_to(np.asarray(mode == "v" if isinstance(mode, str) else mode, bool), v.shape)
    x = np.zeros(v.shape + (model.n_unknowns,))
    todo = np.arange(v.size)
    for _ in range(tries):
        guess = model.linear_guess(v[todo], c[todo], _sub(ci, todo))
        xs, conv, _, _ = solve_batch(model.trim_residuals, guess, _pp(v[todo], c[todo], _sub(ci, todo)))
        x[todo] = xs
        for j in (0, 1):
            # parallel (or partial) Ackermann on a tight radius: the front wheels' geometric slip angles differ
            # by ≈ l·t·c²·(1 − A), more than small peak slips, and from the bicycle guess both fronts sit on
            # their flat saturated branches pulling against each other (a plateau Newton cannot leave); retry
            # with front wheel j at the axle's mean slip angle (the other one past its peak)
            b = np.nonzero(~conv)[0]
            if b.size == 0:
                break
            tb = todo[b]
            g = guess[b].copy()
            al = model.evaluate(v[tb], c[tb], g[:, 1], g[:, 0], model.kappa_of(g), ci=_sub(ci, tb))["alpha"]
            g[:, 0] += 0.5 * (al[:, 0] + al[:, 1]) - al[:, j]
            xs2, c2, _, _ = solve_batch(model.trim_residuals, g, _pp(v[tb], c[tb], _sub(ci, tb)))
            x[tb[c2]] = xs2[c2]
            conv[b[c2]] = True
        bad = todo[~conv]
        if bad.size == 0:
            return v, c, x
        v[bad] = np.where(mv[bad], 0.6 * v[bad], v[bad])
        c[bad] = np.where(mv[bad], c[bad], 0.6 * c[bad])
        todo = bad
    raise SolverError("steady-state cornering: no trimmed state even at low lateral acceleration "
                      "(check the tire data and the drivetrain)")


def limit_search(model, vfix, cfix, mv, p_start, p_hi, ci=None, verify=True, stats=None):
    """The limit p per element: v (``mv``, at curvature ``cfix``) or |c| (at speed ``vfix``, curvature
    ``cfix``·p with ``cfix`` = ±1), from a start trim at ``p_start``, below the bound ``p_hi``: ``(p, x)``.

    Except for torque-vectoring cars the fold search (:func:`lapsim.solvers.fold.fold_search`, every tire model)
    runs first and the multisection solves only the elements whose fold it could not certify, from the highest trim
    the fold search met on the branch.  Elements whose look past stayed open (:func:`lapsim.solvers.fold.look_open`)
    search again with the long look past first.  ``verify``: the fold's certification step 3; ``stats`` (a dict,
    optional) receives the :class:`~lapsim.solvers.fold.FoldResult` (``"fold"``), the fallback's elements
    (``"fallback"``) and, where they ran, the long look pasts' elements and results (lists ``"again"``,
    ``"fold_again"``, one per tier).  Torque-vectoring models take the plain multisection (their refinement starts
    from it)."""
    vfix, cfix, p_start, p_hi = (np.asarray(a, dtype=float) for a in (vfix, cfix, p_start, p_hi))
    mv = np.asarray(mv, dtype=bool)
    v_s = np.where(mv, p_start, vfix)
    c_s = cfix * np.where(mv, 1.0, p_start)
    v_s, c_s, x_s = _start(model, v_s, c_s, mode=mv, ci=ci)
    p_lo = np.where(mv, v_s, np.abs(c_s))
    tv = model.drive.torque_vectoring
    r = None
    if not tv:
        from lapsim.solvers import fold

        r = fold.fold_search(model, vfix, cfix, mv, x_s, p_lo, p_hi, ci=ci, verify=verify)
    p, x, ok = p_lo.copy(), x_s.copy(), np.zeros(p_lo.size, dtype=bool)
    uncertain = np.zeros(p_lo.size, dtype=bool)
    if r is not None:
        p, x, ok = r.p.copy(), r.x.copy(), r.ok.copy()
        # a branch with two humps (issue 17): the elements whose look past ended before p had fallen DIP below
        # the highest fold, certified or not, search again with the long look pasts (fold.LONG_LOOKS)
        # from the same start; the higher of the two results is kept, certified only where the long look past
        # closed (else it is the multisection's start: a lower fold is never certified past an open look)
        again = np.nonzero(fold.look_open(r) & fold.fold_met(r))[0]
        for tier in range(len(fold.LONG_LOOKS)):
            if not again.size:
                break
            r2 = fold.fold_search(model, vfix[again], cfix[again], mv[again], x_s[again], p_lo[again],
                                  p_hi[again], ci=None if ci is None else np.asarray(ci)[again], verify=verify,
                                  config=fold.long_config(tier))
            closed = r2.ok & ~fold.look_open(r2)
            top = r2.ok & (r2.p >= p[again])       # a certified fold, the highest point met
            take = r2.p > p[again]
            idx = again[take]
            p[idx], x[idx] = r2.p[take], r2.x[take]
            # the answer where the long look past closed (p fell DIP below its highest fold); a certified fold
            # whose look past stayed open is the answer too (the multisection would stop at it) but noted; the
            # open ones go on to the next tier (smaller steps: not where the look past ran its whole arclength),
            # the rest to the multisection from the highest trim any search met
            ok[again] = top
            uncertain[again] = (top & ~closed) | (~top & fold.fold_met(r2))
            if stats is not None:
                stats.setdefault("again", []).append(again)
                stats.setdefault("fold_again", []).append(r2)
            again = again[~closed & fold.finer_may_help(r2)]
    rest = np.nonzero(~ok)[0]
    if stats is not None:
        stats["fold"] = r
        stats["fallback"] = rest
    if rest.size:
        sub = None if ci is None else np.asarray(ci)[rest]

        def v_of(q, i):
            return np.where(mv[rest][i], q, vfix[rest][i])

        def c_of(q, i):
            return cfix[rest][i] * np.where(mv[rest][i], 1.0, q)

        # from the highest trim the fold searches met on the branch (at least the start): a fold next to a kink
        # (KINK), past a fold (PAST_HIGHER), a search that stopped on its way up (NO_CONV, STUCK) — from the
        # start the multisection can stop below it (issue 17: fsae-combustion with a 3.6 m wheelbase at
        # 19.97 m/s, 0.15 % low, KINK)
        lo = p[rest]
        xlo = x[rest]
        kw = dict(n_cand=11, extrapolate=False) if tv else {}
        pm, xm = _multisection(model, v_of, c_of, lo.copy(), p_hi[rest].copy(), xlo.copy(), ci=sub, **kw)
        p[rest], x[rest] = pm, xm
    # the multisection follows the branch only to its first maximum: where a fold was met and no look past
    # closed, the answer may be a lower hump (issue 17: said, never silent; the callers' notes)
    for e in np.nonzero(uncertain)[0]:
        owner = model if model.ncar is None else model.models[int(np.asarray(ci)[e])]
        owner._open_humps.append(("R", float(1.0 / abs(cfix[e]))) if mv[e] else ("v", float(vfix[e])))
    if stats is not None:
        stats["uncertain"] = uncertain
    return p, x


_limit_search = limit_search


def _radius_bounds(model, R, ci=None):
    mu = mu_bound(model)
    if ci is not None:
        mu = mu[ci]
    P = model.params(ci)
    den = P.m - 1.5 * mu * P.q_cl * R
    v_hi = np.where(den > 0, np.sqrt(1.5 * mu * P.mg * R / np.maximum(den, 1e-9)), 120.0)
    return np.minimum(v_hi, 120.0), 0.3 * np.sqrt(mu * G * R)


def limit_search_on_radius(model, R, c, ci=None) -> TrimResult:
    """The limit search of :func:`limit_on_radius` on a model: radii ``R`` (m, 1-D), signed curvatures ``c``
    (1/m), car ``ci`` of a stacked model; the trims at the limit, without torque-vectoring refinement, channels
    or validity checks (the caller's)."""
    v_hi, v_start = _radius_bounds(model, R, ci)
    mv = np.ones(R.shape, bool)
    v_lim, x_lim = _limit_search(model, np.zeros_like(R), c, mv, v_start, v_hi, ci=ci)
    return TrimResult(v=v_lim, c=c, x=x_lim, converged=np.ones(R.shape, bool))


def limit_on_radius(car, radius, direction=1) -> TrimResult:
    """Maximum speed on radius ``radius`` (m) in ``direction`` (+1 left, −1 right), batched over both.

    Returns the trim at the limit (within :data:`LIMIT_RTOL` below it) with the limiting factor in ``limit``.
    """
    model = as_model(car)
    radius, direction = np.broadcast_arrays(np.asarray(radius, float), np.asarray(direction, float))
    shape = radius.shape
    R = radius.ravel()
    c = np.sign(direction.ravel()) / R
    r = limit_search_on_radius(model, R, c)
    res = TrimResult(v=r.v.reshape(shape), c=c.reshape(shape), x=r.x.reshape(shape + (model.n_unknowns,)),
                     converged=np.ones(shape, bool))
    if model.drive.torque_vectoring:
        res = _tv_refine(model, res, mode="v")
    res.channels = state_channels(model, res.v, res.c, res.x)
    check_validity(model, res.v.ravel(), res.c.ravel(), res.x.reshape(-1, model.n_unknowns),
                   ch={k: res.channels[k] for k in ("alpha", "fz")}, what="steady-state limit on the radius",
                   allow_lift=True)
    res.limit = classify_limit(model, res.channels)
    return res


#: Larger minimum radii :func:`lateral_limit` retries when a car finds no trim on the requested one.
R_MIN_LADDER = (6.0, 12.0, 25.0)


def lateral_limit(car, speeds, direction=1, r_min=R_MIN, detail=False, errors=False, limit_speed=False,
                  invalid="ladder"):
    """Maximum acceleration along the path normal ay_max(v) (m/s²) at each speed, at R = v²/ay (batched).

    For the GGV.  Below the speed at which the limit radius would fall under ``r_min`` the value at ``r_min`` is
    returned (documented: the kinematics of tighter circles are outside the FS envelope).  A car that finds no
    trim at all on ``r_min`` (e.g. very small peak slips with parallel steer, where the fronts' geometric slip
    difference ≈ l·t/R² exceeds them on the tightest circles) is retried on the larger minimum radii
    :data:`R_MIN_LADDER` (6, 12, 25 m); the :class:`SolverError` of the last one is raised if none trims.
    ``detail=True`` returns the :class:`TrimResult` instead.

    Two batched searches: the limit speed v_min on ``r_min``, then the curvature limits at the speeds above v_min
    (:func:`_lateral_elements`).

    **Several cars at once**: ``car`` may be a stacked model (:meth:`CorneringModel.stacked`, cars sharing the
    tire objects and the drivetrain structure; not torque vectoring).  ``speeds`` is then a sequence of one speed
    array per car (or a 2-D array, one row per car), ``direction`` a sign per car (or one for all), and the
    result a list with one entry per car (the array, or the :class:`TrimResult` with ``detail``).  All cars ×
    speeds are one batched search with per-element convergence, every element's arithmetic its own car's, so each
    entry equals the single-car call.  A group whose search raises is split in halves (recursively); a single
    car goes through the single-car call with its :data:`R_MIN_LADDER`.  ``errors=True``: a car that fails gets
    its exception in its place instead of raising.

    ``limit_speed=True`` (with ``detail`` False): each result is ``(ay_max, v_min)``, v_min the limit speed on
    the minimum radius used (below it ay_max is constant: the kink of ay_max(v) the GGV grid puts a node at).

    Every speed's result is its own: where the batch raises, its speeds are split in halves (recursively) and a
    single speed that finds no valid limit state on ``r_min`` while others of the car do is, by ``invalid``:
    ``"ladder"`` -- retried alone on :data:`R_MIN_LADDER` (its ay_max then held from a larger radius's kink, a
    value no state at that speed has); ``"nan"`` (with ``detail`` False) -- NaN, for the GGV, which leaves such
    speeds out of its grid and says so.  A car whose every speed fails goes down the ladder either way.
    """
    model = as_model(car)
    if model.ncar is not None:
        return _lateral_limit_stacked(model, speeds, direction, float(r_min), detail, errors, limit_speed, invalid)
    v = np.atleast_1d(np.asarray(speeds, dtype=float)).ravel()
    if np.any(~np.isfinite(v)) or np.any(v <= 0):
        raise SolverError("lateral_limit: speeds must be finite and > 0")
    sgn = float(np.sign(direction)) or 1.0
    if invalid not in ("ladder", "nan") or (invalid == "nan" and detail):
        raise ValueError(f"lateral_limit: invalid={invalid!r}; allowed: 'ladder', or 'nan' without detail")
    if invalid == "ladder":
        return _lateral_limit_split(model, v, sgn, float(r_min), detail, limit_speed)
    ay, v_min = _lateral_limit_split(model, v, sgn, float(r_min), False, True, lone_nan=True)
    if np.all(np.isnan(ay)):   # no speed trims validly on r_min: the whole car goes down the ladder
        return _lateral_limit_split(model, v, sgn, float(r_min), False, limit_speed)
    return (ay, v_min) if limit_speed else ay


def _lateral_limit_split(model, v, sgn, r_min, detail, limit_speed, lone_nan=False):
    """:func:`_lateral_limit` of speeds ``v`` on ``r_min``; where that raises (a limit state outside the model's
    validity, no trim), the speeds are split in halves (recursively) and a single speed goes down
    :data:`R_MIN_LADDER` alone (``lone_nan``, without ``detail``: is NaN instead, its v_min None) -- so every
    speed's result is its own: one speed whose limit state is invalid no longer moved every speed of the batch to
    a larger minimum radius (a limited-slip car with one such speed near 3 m/s reported the 12 m radius's ay_max,
    11.5 m/s², at every low speed of its GGV)."""
    try:
        return _lateral_limit(model, v, sgn, r_min, detail, limit_speed)
    except SolverError as e:
        if v.size == 1 and lone_nan:
            return (np.full(1, np.nan), None) if limit_speed else np.full(1, np.nan)
        if v.size == 1:
            err = e
            for rm in tuple(r for r in R_MIN_LADDER if r > r_min):
                try:
                    return _lateral_limit(model, v, sgn, rm, detail, limit_speed)
                except SolverError as e2:
                    err = e2
            raise err from None
    half = v.size // 2
    parts = [_lateral_limit_split(model, v[:half], sgn, r_min, detail, limit_speed, lone_nan),
             _lateral_limit_split(model, v[half:], sgn, r_min, detail, limit_speed, lone_nan)]
    if detail:
        return _concat_trims(parts)
    if limit_speed:   # the kink of ay_max(v): the lowest limit speed of the radii used (None: no part has one)
        mins = [p[1] for p in parts if p[1] is not None]
        return np.concatenate([p[0] for p in parts]), (min(mins) if mins else None)
    return np.concatenate(parts)


def _concat_trims(parts) -> "TrimResult":
    """One :class:`TrimResult` of consecutive batches ``parts`` (their elements in order)."""
    first = parts[0]
    return TrimResult(v=np.concatenate([p.v for p in parts]), c=np.concatenate([p.c for p in parts]),
                      x=np.concatenate([p.x for p in parts]),
                      converged=np.concatenate([p.converged for p in parts]),
                      channels={k: np.concatenate([np.asarray(p.channels[k]) for p in parts]) for k in first.channels},
                      limit=None if first.limit is None else np.concatenate([np.asarray(p.limit) for p in parts]))


def _speed_grid_result(p, x, v, sgn, c_cap) -> "TrimResult":
    """The trims of a speed grid from one limit search: element 0 is the limit speed v_min on r_min, elements 1..
    the curvature limits at the grid speeds; speeds at or below v_min take the r_min state."""
    v_min = float(p[0])
    hi_mask = v > v_min
    c_out = np.where(hi_mask, sgn * p[1:], sgn * c_cap)
    v_out = np.where(hi_mask, v, v_min)
    x_out = np.where(hi_mask[:, None], x[1:], x[:1])
    return TrimResult(v=v_out, c=c_out, x=x_out, converged=np.ones(v.shape, bool))


def _lateral_limit(model, v, sgn, r_min, detail, limit_speed=False):
    (p, x), = _lateral_elements(model, [v], np.array([sgn]), r_min)
    res = _speed_grid_result(p, x, v, sgn, 1.0 / r_min)
    if model.drive.torque_vectoring:
        res = _tv_refine(model, res, mode="c")
    if detail:
        res.channels = state_channels(model, res.v, res.c, res.x)
    check_validity(model, res.v, res.c, res.x, ch=res.channels if detail else None, what="lateral limit")
    if detail:
        res.limit = classify_limit(model, res.channels)
        return res
    ay = np.abs(res.v * res.v * res.c)
    return (ay, float(p[0])) if limit_speed else ay


def _lateral_elements(model, vs, sg, r_min):
    """The limit searches of :func:`lateral_limit` for the cars of ``model`` (one car, or each car of a stacked
    model): per car j with speeds ``vs[j]`` and direction ``sg[j]``, element 0 -- the limit speed v_min on r_min
    -- and the limit |c| at each of its speeds above v_min.  Returns per car (p, x) as :func:`_speed_grid_result`
    takes them: element 0, then one entry per speed (the speeds at or below v_min are not solved, their entries
    are placeholders the result does not use).

    Two passes of :func:`_limit_search`: the elements 0 of all cars, then the speeds above each car's v_min (the
    ones at or below it would be solved only to be discarded: 10–15 % of the elements of a GGV's default grid,
    and the ones that walk the whole branch to the curvature cap).  Every element's search depends only on its
    own inputs, so the results are those of one search over all elements, and a stacked call equals the single
    ones."""
    n = len(vs)
    ci = None if model.ncar is None else np.arange(n)
    c_cap = 1.0 / r_min
    sg = np.asarray(sg, dtype=float)
    v_hi0, v_start0 = _radius_bounds(model, np.full(n, r_min), ci)
    p0, x0 = _limit_search(model, np.zeros(n), sg * c_cap, np.ones(n, bool), v_start0, v_hi0, ci=ci)
    rows = [np.nonzero(vj > p0[j])[0] for j, vj in enumerate(vs)]   # the speeds above v_min
    sizes = np.array([r.size for r in rows])
    car_of = np.repeat(np.arange(n), sizes)
    v = np.concatenate([vs[j][r] for j, r in enumerate(rows)])
    out = [(np.r_[p0[j], np.full(vj.size, c_cap)], np.repeat(x0[j:j + 1], vj.size + 1, axis=0))
           for j, vj in enumerate(vs)]
    if v.size == 0:
        return out
    cie = None if ci is None else car_of
    mu = mu_bound(model)
    if ci is not None:
        mu = mu[car_of]
    P = model.params(cie)
    c_hi = np.minimum(1.5 * mu * (P.mg + P.q_cl * v * v) / (P.m * v * v), c_cap)
    c_lo0 = np.minimum(0.3 * mu * G / (v * v), 0.5 * c_cap)
    p, x = _limit_search(model, v, sg[car_of], np.zeros(v.size, bool), c_lo0, c_hi, ci=cie)
    off = 0
    for j, r in enumerate(rows):
        out[j][0][1 + r] = p[off:off + r.size]
        out[j][1][1 + r] = x[off:off + r.size]
        off += r.size
    return out


def _lateral_limit_stacked(model, speeds, direction, r_min, detail, errors, limit_speed=False, invalid="ladder"):
    """:func:`lateral_limit` of a stacked model (see there): a list with one result (or exception) per car."""
    n = model.ncar
    if model.drive.torque_vectoring:
        raise ValueError("lateral_limit: a stacked model cannot be torque vectoring (solve those cars singly)")
    vs = [np.atleast_1d(np.asarray(s, dtype=float)).ravel() for s in speeds]
    if len(vs) != n:
        raise ValueError("lateral_limit: a stacked model needs one speed array per car (%d), got %d"
                         % (n, len(vs)))
    sg = np.sign(np.broadcast_to(np.asarray(direction, dtype=float), (n,)))
    sg = np.where(sg == 0, 1.0, sg)
    out: list = [None] * n

    def single(i):
        try:
            out[i] = lateral_limit(model.models[i], vs[i], sg[i], r_min, detail, limit_speed=limit_speed,
                                   invalid=invalid)
        except Exception as err:  # noqa: BLE001
            if not errors:
                raise
            out[i] = err

    def run(idx):
        if len(idx) == 1:
            single(idx[0])
            return
        sub = model if len(idx) == n else CorneringModel.stacked([model.models[i] for i in idx])
        sub_vs = [vs[i] for i in idx]
        if any(np.any(~np.isfinite(v)) or np.any(v <= 0) or v.size == 0 for v in sub_vs):
            for i in idx:
                single(i)
            return
        try:
            res = _lateral_limit_stacked_core(sub, sub_vs, sg[idx], r_min, detail, limit_speed)
        except Exception:  # noqa: BLE001 - one car without a trim on r_min: split the group
            h = len(idx) // 2
            run(idx[:h])
            run(idx[h:])
            return
        for i, r in zip(idx, res):
            out[i] = r

    run(list(range(n)))
    return out


def _lateral_limit_stacked_core(model, vs, sg, r_min, detail, limit_speed=False):
    """:func:`_lateral_limit` for the cars of a stacked model, one batch (:func:`_lateral_elements`)."""
    n = model.ncar
    sizes = np.array([v.size for v in vs])
    c_cap = 1.0 / r_min
    sgn = np.asarray(sg, dtype=float)   # (signs, 0 mapped to +1 by _lateral_limit_stacked)
    elems = _lateral_elements(model, vs, sgn, r_min)
    res_all = [_speed_grid_result(p, x, vs[j], float(sgn[j]), c_cap) for j, (p, x) in enumerate(elems)]
    ci = np.repeat(np.arange(n), sizes)
    vv = np.concatenate([r.v for r in res_all])
    cc = np.concatenate([r.c for r in res_all])
    xx = np.concatenate([r.x for r in res_all])
    ch = state_channels(model, vv, cc, xx, ci) if detail else None
    # (a car outside the validity raises: lateral_limit splits the group and solves that car alone)
    check_validity(model, vv, cc, xx, ci=ci, ch=ch, what="lateral limit")
    out = [res if detail else np.abs(res.v * res.v * res.c) for res in res_all]
    if limit_speed and not detail:
        out = [(ay, float(p[0])) for ay, (p, _x) in zip(out, elems)]
    if detail:
        limit = classify_limit(model, ch)
        bounds = np.concatenate([[0], np.cumsum(sizes)])
        for j, r in enumerate(out):
            sl = slice(bounds[j], bounds[j + 1])
            r.channels = {k: (val[sl] if np.ndim(val) and np.shape(val)[0] == vv.size else val)
                          for k, val in ch.items()}
            r.limit = limit[sl]
    return out


# --------------------------------------------------------------------------------------------------------------
# Torque vectoring: free per-wheel allocation (the limit is the maximum over allocations)
# --------------------------------------------------------------------------------------------------------------
def _tv_refine(model: CorneringModel, res: TrimResult, mode: str) -> TrimResult:
    """Raise each limit by optimising the free per-wheel drive allocation (scipy SLSQP, then trust-constr where
    SLSQP does not converge; per element).

    The equal-torque limit found by the batched search is a feasible start; the optimiser maximises v (mode "v") or |c|
    (mode "c") subject to the three equilibrium equations with the driven slips free.
    """
    from scipy.optimize import Bounds, NonlinearConstraint, minimize

    v, c, x = res.v.ravel().copy(), res.c.ravel().copy(), res.x.reshape(-1, model.n_unknowns).copy()
    k = model.n_unknowns
    for i in range(v.size):
        p0 = v[i] if mode == "v" else abs(c[i])
        sgn = np.sign(c[i])

        def unpack(z):
            p = z[0] * p0
            return (p, c[i]) if mode == "v" else (v[i], sgn * p)

        def cons(z):
            vv, cc = unpack(z)
            r = model.trim_residuals(z[None, 1:], np.array([vv]), np.array([cc]))[0]
            return r[:3] * 1e3

        z0 = np.concatenate([[1.0], x[i]])
        bounds = [(0.8, 1.5), (-0.8, 0.8), (-0.6, 0.6)] + [(-0.6, 0.6)] * (k - 2)
        lo, hi = [b[0] for b in bounds], [b[1] for b in bounds]

        def polish(zs):
            """The equilibrium at fixed p polished by minimum-norm Gauss-Newton (3 equations, k unknowns) from
            an optimiser's end point, backing p off towards the start while that does not converge: the plateaus
            of saturated tires slow the optimisers, which may stop at their iteration limit slightly off the
            constraints.  Any feasible point that raises the limit is a trimmed state with a free allocation."""
            z = zs.copy()
            for _ in range(4):
                for _ in range(12):
                    r0 = cons(z)
                    if np.max(np.abs(r0)) < 1e-8:
                        break
                    jz = np.empty((3, k))
                    for j in range(k):
                        zp = z.copy()
                        zp[1 + j] += _FD_STEP
                        jz[:, j] = (cons(zp) - r0) / _FD_STEP
                    z[1:] = z[1:] - np.linalg.pinv(jz) @ r0
                if np.max(np.abs(cons(z))) < 1e-8:
                    break
                z = np.concatenate([[1.0 + 0.5 * (z[0] - 1.0)], zs[1:]])
            return z if np.max(np.abs(cons(z))) < 1e-7 and z[0] > 1.0 else None

        sol = minimize(lambda z: -z[0], z0, jac=lambda z: np.r_[-1.0, np.zeros(k)], method="SLSQP",
                       constraints=[{"type": "eq", "fun": cons}], bounds=bounds,
                       options={"ftol": 1e-12, "maxiter": 300})
        best = polish(sol.x)
        if not sol.success:
            # scipy >= 1.16's SLSQP (the C translation) can stall on the plateaus and end at its iteration
            # limit off the constraints (the polish then backs the gain off to ~1e-5 of the limit): the
            # interior-point trust region from the same start, and the better of the two feasible ends
            # (the objective is linear: its Hessian is exactly zero, given, where the default BFGS approximation
            # of it has nothing to learn and scipy warns "delta_grad == 0.0" on the user's stderr)
            alt = minimize(lambda z: -z[0], z0, jac=lambda z: np.r_[-1.0, np.zeros(k)],
                           hess=lambda z: np.zeros((k + 1, k + 1)), method="trust-constr",
                           constraints=[NonlinearConstraint(cons, 0.0, 0.0)], bounds=Bounds(lo, hi),
                           options={"maxiter": 300, "gtol": 1e-10, "xtol": 1e-12})
            other = polish(alt.x)
            if other is not None and (best is None or other[0] > best[0]):
                best = other
        if best is not None:
            vv, cc = unpack(best)
            if mode == "v":
                v[i] = vv
            else:
                c[i] = cc
            x[i] = best[1:]
    return TrimResult(v=v.reshape(res.v.shape), c=c.reshape(res.c.shape), x=x.reshape(res.x.shape),
                      converged=res.converged)


__all__ = ["CorneringModel", "TrimResult", "trim", "limit_on_radius", "lateral_limit", "solve_batch",
           "solve_reduced", "classify_limit", "state_channels", "as_model", "limit_search_on_radius", "mu_bound",
           "CORNERS", "AXLES"]
