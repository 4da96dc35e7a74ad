"""The transient model's vertical (ride and roll) dynamics: body heave, pitch and roll on springs, dampers and
anti-roll bars, four unsprung masses on the tires (equations: docs/physics-transient.md, "Vertical model").

Seed 000's vibrational model (§4.4, eq. 4.12–4.14: four sprung corner masses and four unsprung masses in heave,
a central chassis roll with front and rear torsional chassis springs, [M]z̈ + [C]ż + [K]z = Q) rewritten on the
quasi-steady load model's own structure (``lapsim.vehicle.loads``), so that a constant manoeuvre settles to the
quasi-steady loads: generalised coordinates q (m, rad), measured from the static equilibrium at rest,

* z -- heave of the sprung mass's CG (up +), θ -- pitch about its CG (nose down +; a DOF seed 000 does not have),
* φ_f, φ_r -- roll of the front and rear halves of the body (left side up +, ISO), coupled by the chassis
  torsional spring K_c (one roll DOF φ when the chassis is rigid, ``chassis_torsional_stiffness`` absent),
* z_u,i -- heave of the four unsprung masses (FL, FR, RL, RR).

Corner i of the body (at x_i = a_s or −b_s from the sprung CG, y_i = ±t/2) moves z_b,i = z − x_i θ + y_i φ; the
suspension compresses by s_i = z_u,i − z_b,i.  Springs (wheel rates k_w), anti-roll bars (wheel rate k_b on the
axle's travel difference: roll stiffness t²(k_w + 2k_b)/2, as ``lapsim.vehicle.suspension``) and linear dampers
(c at the wheel, compression = rebound, seed 000's low-speed model) push the body up and the unsprung mass down by
f_i = k_w s_i + c ṡ_i + k_b (s_i − s_j).  The tires carry F_z,i = max(0, F_z0,i − k_t z_u,i − c_t ż_u,i) (F_z0
the static load; 0 once the wheel lifts).  The loads the quasi-steady model transfers through the links act
directly: the roll-centre (geometric) share m_s,axle·a_y·z_rc/t and the unsprung masses' own inertia
(2 m_u a_y h_u / t laterally, Σ m_u h_u a_x / l longitudinally) on the unsprung masses; the sprung roll moments
m_s,axle·a_y·(h_s − z_rc), the pitch moment −m_s a_x h_s − D z_D (pitch centre at the ground: no anti-dive /
anti-squat) and the downforce at the axles on the body.  With M, C, K from these (M q̈ + C q̇ + K q = Q(a_x, a_y,
v) + tire forces), a steady state reproduces the quasi-steady loads exactly (the lateral CG shift in roll is
neglected by both).

All functions are vectorised over k columns: q (n, k), accelerations (k,).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lapsim.errors import InputError
from lapsim.vehicle.aero import drag_height
from lapsim.vehicle.loads import link_transfer, load_model
from lapsim.vehicle.mass import mass_properties
from lapsim.vehicle.suspension import axle_rates


@dataclass(frozen=True)
class VerticalModel:
    """The linear vertical model of one car (module docstring); arrays per wheel are (4, 1)."""

    n: int                  #: number of generalised coordinates (7 rigid chassis, 8 with torsion)
    names: tuple            #: their names ("z", "theta", "phi" | "phi_f", "phi_r", "zu_fl", ...)
    M_inv: np.ndarray       #: (n,) inverse masses / inertias (the mass matrix is diagonal)
    K: np.ndarray           #: (n, n) suspension + chassis stiffness (tires excluded: they may lift)
    C: np.ndarray           #: (n, n) damping (tires excluded)
    S: np.ndarray           #: (4, n) suspension compression s = S q
    E_u: np.ndarray         #: (4, n) selects the unsprung heaves z_u = E_u q
    k_w: np.ndarray         #: (4, 1) wheel rates, N/m
    k_b: np.ndarray         #: (4, 1) anti-roll-bar wheel rates, N/m
    c: np.ndarray           #: (4, 1) damper rates at the wheel, N·s/m
    k_t: np.ndarray         #: (4, 1) tire vertical stiffness, N/m
    c_t: np.ndarray         #: (4, 1) tire vertical damping, N·s/m
    fz0: np.ndarray         #: (4, 1) static loads, N
    roll_rows: tuple        #: (index of the front roll coordinate, index of the rear one)
    # generalised forces per unit input: columns for (a_x, a_y, v²)
    Q: np.ndarray           #: (n, 3) on the coordinates
    Qu: np.ndarray          #: (4, 3) the link-borne load transfer at each contact patch, N

    @staticmethod
    def inputs(ax, ay, v):
        """(3, k) input columns (a_x, a_y, v²) of accelerations (m/s²) and speed (m/s), each scalar or (k,)."""
        return np.stack(np.broadcast_arrays(np.asarray(ax, float), np.asarray(ay, float),
                                            np.asarray(v, float) ** 2)).reshape(3, -1)

    def loads(self, q, qd, u_link):
        """(tire loads F_z (4, k), the tires' deflection forces (4, k)) at coordinates q, rates qd (n, k): the
        deflection force fz0 − k_t z_u − c_t ż_u plus the link-borne transfer Qu·u_link, never below 0 (a lifted
        wheel carries nothing; its deflection force is then clipped too)."""
        link = self.Qu @ u_link
        f_t = np.maximum(self.fz0 - self.k_t * (self.E_u @ q) - self.c_t * (self.E_u @ qd), -link)
        return f_t + link, f_t

    def accelerations(self, q, qd, u_body, f_t):
        """q̈ (n, k) from the body inputs u_body (3, k) and the tires' deflection forces f_t (4, k)."""
        rhs = self.Q @ u_body - self.K @ q - self.C @ qd + self.E_u.T @ (f_t - self.fz0)
        return self.M_inv[:, None] * rhs

    def suspension(self, q, qd):
        """(compression s, its rate ṡ, damper force c·ṡ), each (4, k): m, m/s, N."""
        sd = self.S @ qd
        return self.S @ q, sd, self.c * sd

    def equilibrium(self, ax=0.0, ay=0.0, v=0.0):
        """Coordinates (n,) of the steady state at constant ax, ay, v (no wheel lifted: the linear solve)."""
        u = np.array([ax, ay, v * v], dtype=float)
        k_tot = self.K + self.E_u.T @ (self.k_t * self.E_u)
        return np.linalg.solve(k_tot, self.Q @ u)

    def roll(self, q):
        """(front, rear) body roll angles (rad, left side up +; (k,) each) of coordinates q (n, k)."""
        return q[self.roll_rows[0]], q[self.roll_rows[1]]

    def eigenvalues(self):
        """The 2n eigenvalues (1/s, complex) of the linearised model with the tires on the ground: an
        underdamped mode is the pair −ζω_n ± iω_n√(1 − ζ²)."""
        n = self.n
        k_tot = self.K + self.E_u.T @ (self.k_t * self.E_u)
        c_tot = self.C + self.E_u.T @ (self.c_t * self.E_u)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -self.M_inv[:, None] * k_tot
        A[n:, n:] = -self.M_inv[:, None] * c_tot
        return np.linalg.eigvals(A)


def has_dampers(car) -> bool:
    """The car file gives damper rates (the vertical model is then on by default)."""
    s = car.suspension
    return getattr(s, "damper_rate_front", None) is not None or getattr(s, "damper_rate_rear", None) is not None


def _need(value, key: str, why: str, car):
    if value is None:
        raise InputError(f"required by the transient model's vertical model ({why})",
                         file=str(car.source) if getattr(car, "source", None) else None, key=key)
    return float(value)


def vertical_model(car) -> VerticalModel:
    """Build the :class:`VerticalModel` of ``car``; :class:`InputError` (one line, the key) when a parameter it needs
    is missing: damper rates on both axles, spring rates with motion ratios (a roll stiffness alone gives no ride
    rate), unsprung masses > 0, the sprung mass's roll and pitch inertias, the tires' vertical stiffness."""
    s, geo, mass = car.suspension, car.geometry, car.mass
    mp = mass_properties(car)
    why = "suspension.damper_rate_* given"
    c_f = _need(s.damper_rate_front, "suspension.damper_rate_front", why, car)
    c_r = _need(s.damper_rate_rear, "suspension.damper_rate_rear", why, car)
    rates = {ax: axle_rates(car, ax) for ax in ("front", "rear")}
    for ax in ("front", "rear"):
        if rates[ax].wheel_rate is None:
            raise InputError("the vertical model needs wheel rates: give spring_rate_{0} and motion_ratio_{0} "
                             "instead of roll_stiffness_{0}".format(ax), key=f"suspension.roll_stiffness_{ax}")
        if float(getattr(mass, f"unsprung_{ax}")) <= 0.0:
            raise InputError("must be > 0 for the vertical model (a massless wheel has no heave dynamics)",
                             key=f"mass.unsprung_{ax}")
    ix = _need(getattr(mass, "roll_inertia", None), "mass.roll_inertia", why, car)
    iy = _need(getattr(mass, "pitch_inertia", None), "mass.pitch_inertia", why, car)
    kt = [_need(getattr(car, f"tires_{ax}").vertical_stiffness, f"tires.{ax}.vertical_stiffness", why, car)
          for ax in ("front", "rear")]
    ct = [float(getattr(getattr(car, f"tires_{ax}"), "vertical_damping", None) or 0.0) for ax in ("front", "rear")]

    rigid = s.chassis_torsional_stiffness is None
    names = ("z", "theta") + (("phi",) if rigid else ("phi_f", "phi_r")) + ("zu_fl", "zu_fr", "zu_rl", "zu_rr")
    n = len(names)
    i_rf, i_rr = (2, 2) if rigid else (2, 3)
    u0 = n - 4
    a_s, b_s = float(mp.a_s), float(mp.l - mp.a_s)
    tf, tr = float(geo.track_front), float(geo.track_rear)
    xw = np.array([a_s, a_s, -b_s, -b_s])
    yw = np.array([tf / 2, -tf / 2, tr / 2, -tr / 2])
    roll_row = np.array([i_rf, i_rf, i_rr, i_rr])
    J_b = np.zeros((4, n))
    E_u = np.zeros((4, n))
    for i in range(4):
        J_b[i, 0], J_b[i, 1], J_b[i, roll_row[i]] = 1.0, -xw[i], yw[i]
        E_u[i, u0 + i] = 1.0
    S = E_u - J_b
    k_w = np.array([rates["front"].wheel_rate] * 2 + [rates["rear"].wheel_rate] * 2, dtype=float)
    k_b = np.array([rates["front"].arb_wheel_rate] * 2 + [rates["rear"].arb_wheel_rate] * 2, dtype=float)
    c = np.array([c_f, c_f, c_r, c_r])
    # corner forces f = (diag(k_w) + A) s + diag(c) ṡ; generalised forces −Sᵀ f (virtual work)
    A = np.zeros((4, 4))
    for i, j in ((0, 1), (2, 3)):
        A[i, i] = A[j, j] = k_b[i]
        A[i, j] = A[j, i] = -k_b[i]
    K = S.T @ (np.diag(k_w) + A) @ S
    C = S.T @ np.diag(c) @ S
    if not rigid:
        kc = float(s.chassis_torsional_stiffness)
        K[i_rf, i_rf] += kc
        K[i_rr, i_rr] += kc
        K[i_rf, i_rr] -= kc
        K[i_rr, i_rf] -= kc
    m_s, h_s = float(mp.m_s), float(mp.h_s)
    m_sf, m_sr = float(mp.m_sf), float(mp.m_sr)
    zf, zr = float(s.roll_center_front), float(s.roll_center_rear)
    masses = np.empty(n)
    masses[0], masses[1] = m_s, iy
    if rigid:
        masses[2] = ix
    else:  # the roll inertia shared by the front and rear halves like the sprung mass
        masses[2], masses[3] = ix * m_sf / m_s, ix * m_sr / m_s
    masses[u0:] = [mass.unsprung_front] * 2 + [mass.unsprung_rear] * 2
    # generalised forces per (a_x, a_y, v²)
    q_air = 0.5 * car.aero.air_density
    lift_f = q_air * car.aero.cl_a * car.aero.balance_front
    lift_r = q_air * car.aero.cl_a * (1.0 - car.aero.balance_front)
    drag = q_air * car.aero.cd_a
    Q = np.zeros((n, 3))
    Q[0, 2] = -(lift_f + lift_r)                                      # downforce on the body
    Q[1, 2] = a_s * lift_f - b_s * lift_r - drag * drag_height(car)   # its pitch moment, the drag couple
    Q[1, 0] = -m_s * h_s                                              # inertia couple, pitch centre at the ground
    Q[i_rf, 1] += m_sf * (h_s - zf)                                   # sprung roll moments about the roll axis
    Q[i_rr, 1] += m_sr * (h_s - zr)
    Qu = np.zeros((4, 3))
    # the link-transmitted transfer per a_x (the unsprung masses' own pitch transfer, to the rear) and per a_y
    # (roll centres and unsprung masses: left unloaded, right loaded for a_y > 0)
    Qu[:, 0], Qu[:, 1] = link_transfer(car)
    fz0 = np.asarray(load_model(car).c0, dtype=float).reshape(4, 1)
    return VerticalModel(n=n, names=names, M_inv=1.0 / masses, K=K, C=C, S=S, E_u=E_u, k_w=k_w[:, None],
                         k_b=k_b[:, None], c=c[:, None], k_t=np.array([kt[0]] * 2 + [kt[1]] * 2)[:, None],
                         c_t=np.array([ct[0]] * 2 + [ct[1]] * 2)[:, None], fz0=fz0, roll_rows=(i_rf, i_rr),
                         Q=Q, Qu=Qu)
