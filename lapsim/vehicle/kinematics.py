"""Suspension kinematics of a double-wishbone corner from its hardpoints (docs/kinematics.md).

The corner: two wishbones pivoting on chassis axes, an upright on their ball joints, a tie rod fixing the upright's
rotation about the kingpin axis, and a push/pull rod driving a bellcrank that works the spring (and an anti-roll-bar
drop link).  All in the body frame (vehicle axes, ISO 8855: x forward, y left, z up; SI metres inside, the car
file's mm at the interface), z = 0 the ground at static ride height.

The solve is closed form for a given lower-wishbone angle θ_L, vectorised over the points:

1. the lower ball joint turns with θ_L about the lower pivot axis;
2. the upper ball joint is where the upper wishbone's circle meets the sphere of radius |UBJ − LBJ| about the
   lower ball joint (:func:`circle_sphere`: A·cos θ + B·sin θ = K, two roots, the one nearer the static pose);
3. the upright turns about the new kingpin axis (LBJ–UBJ) until the tie-rod outer point is at the tie rod's length
   from the tie-rod inner point (the same circle–sphere problem);
4. the bellcrank turns until the rod has its length (again).

A wheel travel (wheel-centre rise z relative to the body) is reached by Newton iteration on θ_L.  Derivatives with
respect to travel are central differences in θ_L divided by dz/dθ_L, so no derivative needs a second solve.

From the poses (Milliken & Milliken, *Race Car Vehicle Dynamics*, 1995, ch. 17; Gillespie, *Fundamentals of
Vehicle Dynamics*, 1992, ch. 7):

* camber γ = asin(−a_z) and toe τ = atan2(a_x, s·a_y) of the outboard spin axis a (s = +1 left, −1 right;
  negative camber = top of the wheel towards the car, positive toe = toe-in);
* the contact point C: the lowest point of the wheel circle, W + R·unit(−ẑ + a_z·a) (R the static loaded radius);
* roll centre (front-view instant centre construction): the line through C perpendicular to C's velocity
  relative to the body passes through the front-view instant centre; with the mirrored right corner the two lines
  meet on the centre plane at z_RC = C_z + C_y·v_y/v_z, height above the ground h_RC = z_RC − C_z;
* side-view instant centre: tan θ = v_x/v_z of C; anti-dive (front, outboard brakes) = tan θ_F·(l/h)·β_front,
  anti-squat (rear drive through half-shafts: the wheel centre W's path) = −(v_x/v_z)_W·(l/h);
* motion ratio MR = −dL_spring/dz (spring travel per wheel travel), the bar's −dL_link/dz likewise;
* kingpin inclination atan2(−s·k_y, k_z), caster atan2(−k_x, k_z) of the kingpin unit vector k (LBJ → UBJ); scrub
  radius s·(C_y − K_y) and mechanical trail K_x − C_x, with K the kingpin axis's ground point;
* roll centre in body roll (:func:`roll_centre_in_roll`): equal and opposite travels putting the ground at the roll
  angle, the two n-lines (through each contact point, perpendicular to its velocity) meeting at the roll centre;
* roll camber (the car file's roll_camber_<axle>, the wheel's inclination to the ground per unit body roll, positive
  leaning out of the turn): k = 1 + (dγ/dz)·t/2, the outer wheel rising t·φ/2 while the body leans it out by φ.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from lapsim.errors import InputError, SolverError

MM = 1e-3
_H = 1e-6        # rad: central-difference step in θ_L
_TOL = 1e-10     # m: travel residual of the Newton iteration


@dataclass(frozen=True)
class Corner:
    """One corner's geometry in metres (body frame), its side and static alignment."""

    points: dict          #: name -> np.ndarray (3,), m
    rod_on: str           #: "lower" | "upper" | "upright"
    side: int             #: +1 left, −1 right
    camber_rad: float     #: static camber (negative = top towards the car)
    toe_rad: float        #: static toe (positive = toe-in)

    def mirrored(self) -> "Corner":
        """The other side's corner: every point with y → −y."""
        flip = np.array([1.0, -1.0, 1.0])
        return Corner({k: v * flip for k, v in self.points.items()}, self.rod_on, -self.side, self.camber_rad,
                      self.toe_rad)


def corner_from_table(hp: dict, camber_deg: float, toe_deg: float, key: str = "suspension.front.hardpoints",
                      file: str | None = None) -> Corner:
    """The left :class:`Corner` of a validated hardpoints table (mm); degenerate geometry is an InputError naming
    the key."""
    pts = {k: np.asarray(v, float) * MM for k, v in hp.items() if k != "rod_on" and v is not None}
    if ("arb_bellcrank" in pts) != ("arb_arm" in pts):
        missing = "arb_arm" if "arb_bellcrank" in pts else "arb_bellcrank"
        raise InputError("arb_bellcrank and arb_arm go together (the drop link); give both or neither", file=file,
                         key=f"{key}.{missing}")
    if pts["wheel_center"][1] <= 0.0 or pts["wheel_center"][2] <= 0.0:
        raise InputError("the left corner's wheel centre needs y > 0 (left of the centre plane) and z > 0 (above "
                         "the ground)", file=file, key=f"{key}.wheel_center")
    for a, b in (("lower_front", "lower_rear"), ("upper_front", "upper_rear"), ("bellcrank_pivot", "bellcrank_axis"),
                 ("lower_outer", "upper_outer"), ("tie_rod_inner", "tie_rod_outer"), ("rod_inner", "rod_outer"),
                 ("spring_bellcrank", "spring_chassis")):
        if np.linalg.norm(pts[a] - pts[b]) < 1e-3:
            raise InputError(f"{a} and {b} are less than 1 mm apart: the axis or link is undefined", file=file,
                             key=f"{key}.{b}")
    for name, (a, b) in {"lower_outer": ("lower_front", "lower_rear"), "upper_outer": ("upper_front", "upper_rear"),
                         "rod_inner": ("bellcrank_pivot", "bellcrank_axis")}.items():
        if _circle(pts[a], pts[b], pts[name])[2] < 1e-3:
            raise InputError(f"{name} lies on the {a}–{b} axis: it cannot swing", file=file, key=f"{key}.{name}")
    return Corner(pts, hp["rod_on"], 1, math.radians(camber_deg), math.radians(toe_deg))


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _circle(a, b, p):
    """The circle ``p`` sweeps turning about the axis through ``a`` and ``b``: (centre, unit axis n, radius,
    unit radial u)."""
    n = _unit(b - a)
    c = a + n * _dot(p - a, n)[..., None]
    r = np.linalg.norm(p - c, axis=-1)
    return c, n, r, (p - c) / r[..., None]


def _on_circle(c, n, r, u, theta):
    """The point at angle θ on the circle (c, n, r, u): c + r·(u cos θ + (n × u) sin θ)."""
    v = np.cross(n, u)
    th = np.asarray(theta)[..., None]
    return c + np.asarray(r)[..., None] * (u * np.cos(th) + v * np.sin(th))


def circle_sphere(c, n, r, u, q, d):
    """The angle θ (nearest 0) at which the circle point c + r(u cos θ + v sin θ), v = n × u, is at distance ``d``
    from ``q``.  |P − q|² = d² reads A cos θ + B sin θ = K with A = 2r(c − q)·u, B = 2r(c − q)·v,
    K = d² − |c − q|² − r²; θ = atan2(B, A) ± acos(K/√(A² + B²)).  NaN where the circle does not
    reach."""
    v = np.cross(n, u)
    w = c - q
    a = 2.0 * r * _dot(w, u)
    b = 2.0 * r * _dot(w, v)
    k = d ** 2 - _dot(w, w) - r ** 2
    rho = np.hypot(a, b)
    with np.errstate(invalid="ignore"):
        phi, half = np.arctan2(b, a), np.arccos(k / rho)
    t1 = np.angle(np.exp(1j * (phi + half)))
    t2 = np.angle(np.exp(1j * (phi - half)))
    return np.where(np.abs(t1) <= np.abs(t2), t1, t2)


def _rotation_between(e, f):
    """Rotation matrices (..., 3, 3) taking unit vectors e to f by the shortest arc (Rodrigues)."""
    k = np.cross(e, f)
    s = np.linalg.norm(k, axis=-1)
    c = _dot(e, f)
    kx = np.zeros(k.shape[:-1] + (3, 3))
    kx[..., 0, 1], kx[..., 0, 2], kx[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    kx[..., 1, 0], kx[..., 2, 0], kx[..., 2, 1] = k[..., 2], -k[..., 1], k[..., 0]
    scale = np.where(s > 1e-15, (1.0 - c) / np.where(s > 1e-15, s ** 2, 1.0), 0.5)
    return np.eye(3) + kx + (kx @ kx) * scale[..., None, None]


class _Statics:
    """What the pose function needs from the static geometry, computed once per corner."""

    def __init__(self, corner: Corner):
        p = corner.points
        self.corner = corner
        self.lower = _circle(p["lower_front"], p["lower_rear"], p["lower_outer"])
        self.upper = _circle(p["upper_front"], p["upper_rear"], p["upper_outer"])
        self.d_kingpin = np.linalg.norm(p["upper_outer"] - p["lower_outer"])
        self.l_tie = np.linalg.norm(p["tie_rod_outer"] - p["tie_rod_inner"])
        self.l_rod = np.linalg.norm(p["rod_outer"] - p["rod_inner"])
        e1 = _unit(p["upper_outer"] - p["lower_outer"])
        rel = p["tie_rod_outer"] - p["lower_outer"]
        self.tie_axial = _dot(rel, e1)
        perp = rel - e1 * self.tie_axial
        self.tie_radius = np.linalg.norm(perp)
        e2 = perp / self.tie_radius
        self.frame0 = np.stack([e1, e2, np.cross(e1, e2)], axis=-1)  # columns e1, e2, e3
        s, g, t = corner.side, corner.camber_rad, corner.toe_rad
        self.spin0 = np.array([math.sin(t) * math.cos(g), s * math.cos(t) * math.cos(g), -math.sin(g)])
        self.radius = p["wheel_center"][2] / -_down(self.spin0)[2]  # loaded radius: C_z = 0 at static
        self.bellcrank = _circle(p["bellcrank_pivot"], p["bellcrank_axis"], p["rod_inner"])


def _down(a):
    """The unit vector in the wheel plane (normal a) pointing most downwards: unit(−ẑ + a_z·a)."""
    return _unit(np.array([0.0, 0.0, -1.0]) + a * a[..., 2:3])


def _rotate_about(c, n, p, theta):
    """Point p (fixed) turned by θ about the axis through c along unit n (Rodrigues)."""
    w = p - c
    th = np.asarray(theta)[..., None]
    return c + w * np.cos(th) + np.cross(n, w) * np.sin(th) + n * _dot(w, n) * (1.0 - np.cos(th))


def _pose(st: _Statics, theta_l, rack):
    """The corner's moving points at lower-wishbone angles ``theta_l`` (rad) and rack travel ``rack`` (m, +y moves
    the tie-rod inner point left), arrays of one shape; NaN where the geometry does not close."""
    p = st.corner.points
    lbj = _on_circle(*st.lower, theta_l)
    theta_u = circle_sphere(*st.upper, lbj, st.d_kingpin)
    ubj = _on_circle(*st.upper, theta_u)
    e1 = _unit(ubj - lbj)
    r1 = _rotation_between(np.broadcast_to(st.frame0[:, 0], e1.shape), e1)
    u = np.einsum("...ij,j->...i", r1, st.frame0[:, 1])
    tri = p["tie_rod_inner"] + np.asarray(rack)[..., None] * np.array([0.0, 1.0, 0.0])
    centre = lbj + e1 * st.tie_axial
    radius = np.full(np.shape(theta_l), st.tie_radius)
    psi = circle_sphere(centre, e1, radius, u, tri, st.l_tie)
    e2 = u * np.cos(psi)[..., None] + np.cross(e1, u) * np.sin(psi)[..., None]
    frame = np.stack([e1, e2, np.cross(e1, e2)], axis=-1)
    rot = frame @ st.frame0.T  # upright rotation from the static pose

    def upright(name):
        return lbj + np.einsum("...ij,j->...i", rot, p[name] - p["lower_outer"])

    out = {"lower_outer": lbj, "upper_outer": ubj, "tie_rod_outer": upright("tie_rod_outer"),
           "wheel_center": upright("wheel_center"), "spin": np.einsum("...ij,j->...i", rot, st.spin0),
           "rot": rot, "theta_l": np.asarray(theta_l, float)}
    if st.corner.rod_on == "lower":
        c, n = st.lower[0], st.lower[1]
        out["rod_outer"] = _rotate_about(c, n, p["rod_outer"], theta_l)
    elif st.corner.rod_on == "upper":
        out["rod_outer"] = _rotate_about(st.upper[0], st.upper[1], p["rod_outer"], theta_u)
    else:
        out["rod_outer"] = upright("rod_outer")
    beta = circle_sphere(*st.bellcrank, out["rod_outer"], st.l_rod)
    c, n = st.bellcrank[0], st.bellcrank[1]
    out["spring_bellcrank"] = _rotate_about(c, n, p["spring_bellcrank"], beta)
    if "arb_bellcrank" in p:
        out["arb_bellcrank"] = _rotate_about(c, n, p["arb_bellcrank"], beta)
    out["contact"] = out["wheel_center"] + st.radius * _down(out["spin"])
    return out


def _solve_theta(st: _Statics, travel, rack):
    """Lower-wishbone angles giving wheel-centre rises ``travel`` (m) at ``rack`` (m): Newton iteration."""
    z0 = st.corner.points["wheel_center"][2]
    travel = np.asarray(travel, float)
    theta = np.zeros(travel.shape)
    for _ in range(40):
        zp = _pose(st, theta + _H, rack)["wheel_center"][..., 2]
        zm = _pose(st, theta - _H, rack)["wheel_center"][..., 2]
        z = _pose(st, theta, rack)["wheel_center"][..., 2]
        f = z - z0 - travel
        if np.all(np.abs(f) < _TOL):
            return theta
        theta = theta - f * (2.0 * _H) / (zp - zm)
    i = np.argmax(np.ravel(~(np.abs(f) < _TOL)))
    raise SolverError(f"the suspension geometry does not reach a wheel travel of {np.ravel(travel)[i] / MM:g} mm "
                      f"at a rack travel of {np.ravel(np.broadcast_to(rack, travel.shape))[i] / MM:g} mm: a link or "
                      "wishbone cannot close there")


@dataclass(frozen=True)
class CornerCurves:
    """Kinematic curves of one corner against wheel travel (arrays of the travel's shape; SI, angles in rad)."""

    travel: np.ndarray        #: wheel-centre rise relative to the body, m
    rack: np.ndarray          #: rack travel, m
    camber: np.ndarray        #: rad, negative = top of the wheel towards the car
    toe: np.ndarray           #: rad, positive = toe-in
    contact: np.ndarray       #: (..., 3) contact point, m (body frame)
    v_contact: np.ndarray     #: (..., 3) d(contact material point)/d travel
    v_wheel: np.ndarray       #: (..., 3) d(wheel centre)/d travel
    spring_length: np.ndarray  #: m
    motion_ratio: np.ndarray  #: spring travel / wheel travel
    arb_motion_ratio: np.ndarray | None  #: drop-link travel / wheel travel (None without the ARB points)
    kingpin_inclination: np.ndarray  #: rad, top inboard positive
    caster: np.ndarray        #: rad, top rearward positive
    scrub_radius: np.ndarray  #: m, positive = kingpin ground point inboard of the contact point
    trail: np.ndarray         #: m, mechanical trail, positive = kingpin ground point ahead of the contact point
    camber_gain: np.ndarray   #: dγ/dz, rad/m


def poses(corner: Corner, travel, rack=0.0) -> dict:
    """The moving points (m) of ``corner`` at wheel travels ``travel`` and rack travels ``rack`` (m, broadcast):
    lower_outer, upper_outer, tie_rod_outer, wheel_center, rod_outer, spring_bellcrank (arb_bellcrank), contact,
    the spin axis ``spin`` and the upright's rotation ``rot`` from the static pose."""
    st = _Statics(corner)
    travel, rack = np.broadcast_arrays(np.asarray(travel, float), np.asarray(rack, float))
    return _pose(st, _solve_theta(st, travel, rack), rack)


def solve_corner(corner: Corner, travel, rack=0.0) -> CornerCurves:
    """The kinematic curves of ``corner`` at wheel travels ``travel`` (m) and rack travels ``rack`` (m), broadcast
    together.  A travel the geometry cannot reach raises :class:`~lapsim.errors.SolverError`."""
    st = _Statics(corner)
    travel, rack = np.broadcast_arrays(np.asarray(travel, float), np.asarray(rack, float))
    theta = _solve_theta(st, travel, rack)
    mid, plus, minus = _pose(st, theta, rack), _pose(st, theta + _H, rack), _pose(st, theta - _H, rack)
    dz = plus["wheel_center"][..., 2] - minus["wheel_center"][..., 2]
    s = corner.side

    def rate(x_plus, x_minus):
        return (x_plus - x_minus) / (dz if np.ndim(x_plus) == np.ndim(dz) else dz[..., None])

    # the upright's material point at the contact point, carried to the neighbouring poses
    local = np.einsum("...ji,...j->...i", mid["rot"], mid["contact"] - mid["lower_outer"])

    def carried(pose):
        return pose["lower_outer"] + np.einsum("...ij,...j->...i", pose["rot"], local)

    def camber(pose):
        return np.arcsin(-pose["spin"][..., 2])

    def length(pose, a, b):
        return np.linalg.norm(pose[a] - corner.points[b], axis=-1) if b in corner.points else None

    spring = length(mid, "spring_bellcrank", "spring_chassis")
    mr = -rate(length(plus, "spring_bellcrank", "spring_chassis"), length(minus, "spring_bellcrank", "spring_chassis"))
    arb = None
    if "arb_bellcrank" in corner.points:
        arb = -rate(length(plus, "arb_bellcrank", "arb_arm"), length(minus, "arb_bellcrank", "arb_arm"))
    k = _unit(mid["upper_outer"] - mid["lower_outer"])
    c = mid["contact"]
    t = (c[..., 2] - mid["lower_outer"][..., 2]) / k[..., 2]
    ground = mid["lower_outer"] + k * t[..., None]
    a = mid["spin"]
    return CornerCurves(
        travel=travel, rack=rack, camber=camber(mid), toe=np.arctan2(a[..., 0], s * a[..., 1]), contact=c,
        v_contact=rate(carried(plus), carried(minus)), v_wheel=rate(plus["wheel_center"], minus["wheel_center"]),
        spring_length=spring, motion_ratio=mr, arb_motion_ratio=arb,
        kingpin_inclination=np.arctan2(-s * k[..., 1], k[..., 2]), caster=np.arctan2(-k[..., 0], k[..., 2]),
        scrub_radius=s * (c[..., 1] - ground[..., 1]), trail=ground[..., 0] - c[..., 0],
        camber_gain=rate(camber(plus), camber(minus)))


def roll_center_height(curves: CornerCurves) -> np.ndarray:
    """Roll-centre height above the ground (m) in symmetric heave, the corner and its mirror image: the line
    through the contact point C perpendicular to C's front-view velocity (it passes through the front-view instant
    centre) meets the centre plane y = 0 at z = C_z + C_y·v_y/v_z (Milliken ch. 17); minus the ground's C_z."""
    c, v = curves.contact, curves.v_contact
    return c[..., 1] * v[..., 1] / v[..., 2]


@dataclass(frozen=True)
class RollCentre:
    """The kinematic roll centre of an axle in body roll (arrays of the roll's shape; SI)."""

    roll: np.ndarray      #: body roll φ, rad (ISO: > 0 rolled to the right, as in a left turn)
    travel: np.ndarray    #: the right wheel's travel (bump > 0; the left wheel's is its negative), m
    height: np.ndarray    #: roll-centre height above the ground (perpendicular to it), m; NaN: parallel n-lines
    lateral: np.ndarray   #: its offset along the ground from the contact points' midpoint, m, left > 0; NaN: ditto


def roll_centre_in_roll(corner: Corner, roll) -> RollCentre:
    """The kinematic roll centre of ``corner``'s axle (it and its mirror image) at body roll ``roll`` (rad), the
    body rolled on the ground with equal and opposite wheel travels (no heave: the K&C rig's roll test).

    The right wheel's travel z solves tan φ = (C_R,z − C_L,z)/(C_L,y − C_R,y) for the contact points C_L at −z and
    C_R at +z (fixed-point iteration, slope ≈ 2/t).  Each wheel's n-line runs through its contact point
    perpendicular to the contact point's front-view velocity v (through that side's instant centre); the roll
    centre is where the two meet, P = C_L + a·d_L with d = (v_z, −v_y) and a = ((C_R − C_L) × d_R)/(d_L × d_R)
    (Milliken ch. 17), its height the distance from P to the ground line C_L–C_R.  Parallel n-lines (parallel
    equal wishbones in roll) have no roll centre: NaN."""
    roll = np.asarray(roll, float)
    track = static_track(corner)
    tan_phi = np.tan(roll)
    z = tan_phi * track / 2.0
    flip = np.array([-1.0, 1.0])  # the mirror image in the front view: y → −y
    for _ in range(60):
        left, right = solve_corner(corner, -z), solve_corner(corner, z)
        cl, cr = left.contact[..., 1:], right.contact[..., 1:] * flip
        f = (cr[..., 1] - cl[..., 1]) / (cl[..., 0] - cr[..., 0]) - tan_phi
        if np.all(np.abs(f) < 1e-13):
            break
        z = z - f * track / 2.0
    else:
        raise SolverError("the roll solve of the suspension did not converge (the wheel travels for the roll angle)")
    vl, vr = left.v_contact[..., 1:], right.v_contact[..., 1:] * flip
    dl, dr = np.stack([vl[..., 1], -vl[..., 0]], -1), np.stack([vr[..., 1], -vr[..., 0]], -1)

    def cross(a, b):
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

    den = cross(dl, dr)
    parallel = np.abs(den) < 1e-9 * np.linalg.norm(dl, axis=-1) * np.linalg.norm(dr, axis=-1)
    a = np.where(parallel, np.nan, cross(cr - cl, dr) / np.where(parallel, 1.0, den))
    p = cl + a[..., None] * dl
    e = (cl - cr) / np.linalg.norm(cl - cr, axis=-1, keepdims=True)  # along the ground, to the left
    n = np.stack([-e[..., 1], e[..., 0]], -1)                        # the ground's normal, up
    return RollCentre(roll=roll, travel=z, height=_dot(p - cl, n), lateral=_dot(p - 0.5 * (cl + cr), e))


def side_view_tan(curves: CornerCurves, point: str = "contact") -> np.ndarray:
    """tan θ of the side-view line from the contact point (or the wheel centre) to the side-view instant centre:
    dx/dz of that point's path (positive = the point moves forward in bump)."""
    v = curves.v_contact if point == "contact" else curves.v_wheel
    return v[..., 0] / v[..., 2]


def roll_camber(curves: CornerCurves) -> np.ndarray:
    """The car file's roll_camber (deg/deg): 1 + (dγ/dz)·t/2 with t = 2·|C_y| the track."""
    return 1.0 + curves.camber_gain * np.abs(curves.contact[..., 1])


def axle_corner(car, axle: str) -> Corner | None:
    """The left :class:`Corner` of ``car``'s [suspension.<axle>.hardpoints], or None when the file has none."""
    hp = car.params["suspension"].get(axle, {}).get("hardpoints")
    if hp is None:
        return None
    s = car.suspension
    return corner_from_table(hp, getattr(s, f"camber_{axle}_deg"), getattr(s, f"toe_{axle}_deg"),
                             key=f"suspension.{axle}.hardpoints", file=str(car.source) if car.source else None)


def static_track(corner: Corner) -> float:
    """The track (m) the hardpoints imply: twice the static contact point's |y|."""
    st = _Statics(corner)
    return 2.0 * abs(float((corner.points["wheel_center"] + st.radius * _down(st.spin0))[1]))


#: typed car-file key (per axle, ``suspension.<key>_<axle>``) -> the :func:`car_kinematics` static value that the
#: hardpoints derive for it; the derived value replaces the typed one in the vehicle model (docs/kinematics.md)
DERIVED_KEYS = {"roll_center": "roll_center_m", "roll_camber": "roll_camber_deg_per_deg",
                "motion_ratio": "motion_ratio", "arb_motion_ratio": "arb_motion_ratio"}


def static_derived(curves: CornerCurves) -> dict:
    """The :data:`DERIVED_KEYS` values (their :func:`car_kinematics` names) of a corner's curves at static (travel
    0 first): roll-centre height (m), roll camber (deg/deg), spring and (with the drop-link points) ARB motion
    ratios."""
    out = {"roll_center_m": float(roll_center_height(curves)[0]),
           "roll_camber_deg_per_deg": float(roll_camber(curves)[0]), "motion_ratio": float(curves.motion_ratio[0])}
    if curves.arb_motion_ratio is not None:
        out["arb_motion_ratio"] = float(curves.arb_motion_ratio[0])
    return out


def derived_suspension(params: dict, file: str | None = None) -> dict:
    """{suspension key: value} that the [suspension.<axle>.hardpoints] tables of the validated ``params`` derive
    (``roll_center_front`` ...: :data:`DERIVED_KEYS`, at static ride; ``{}`` without hardpoints), after the
    load-time checks: a corner that can be built (:func:`corner_from_table`), a spring compressed in bump (motion
    ratio > 0) and a track within 2 % of geometry.track_<axle>.  No motion ratios for an axle whose roll stiffness
    is typed (roll_stiffness_<axle>: no spring or bar rate to scale).  The loader puts these values into the car's
    :class:`Suspension` in place of the typed ones; the params keep the file's."""
    s = params["suspension"]
    out = {}
    for axle in ("front", "rear"):
        hp = s.get(axle, {}).get("hardpoints")
        if hp is None:
            continue
        items = tuple((k, v if isinstance(v, str) or v is None else tuple(v)) for k, v in sorted(hp.items()))
        values = _axle_derived(items, float(s[f"camber_{axle}_deg"]), float(s[f"toe_{axle}_deg"]),
                               float(params["geometry"][f"track_{axle}"]), axle, file)
        given_roll = s[f"roll_stiffness_{axle}"] is not None  # then no spring or bar rate for a motion ratio
        out.update({f"{key}_{axle}": values[name] for key, name in DERIVED_KEYS.items()
                    if name in values and not (given_roll and key.endswith("motion_ratio"))})
    return out


@functools.lru_cache(maxsize=256)
def _axle_derived(items: tuple, camber_deg: float, toe_deg: float, track: float, axle: str, file) -> dict:
    """:func:`derived_suspension` of one axle (cached: a sweep builds the same corner once per variant; a failed
    check raises again)."""
    key = f"suspension.{axle}.hardpoints"
    hp = {k: list(v) if isinstance(v, tuple) else v for k, v in items}
    corner = corner_from_table(hp, camber_deg, toe_deg, key=key, file=file)
    values = static_derived(solve_corner(corner, np.zeros(1)))
    mr = values["motion_ratio"]
    if not mr > 0.0:
        raise InputError(f"the spring extends in bump (motion ratio {mr:.3g} at static): the bellcrank works it "
                         "the wrong way; check the rod, bellcrank and spring points", file=file,
                         key=f"{key}.spring_bellcrank")
    got = static_track(corner)
    if abs(got - track) > 0.02 * track:
        raise InputError(f"the hardpoints put the contact point at a track of {got:.4g} m, but "
                         f"geometry.track_{axle} is {track:g} m; allowed: within 2 %", file=file,
                         key=f"{key}.wheel_center")
    return values


def derived_rows(car) -> list[tuple[str, float]]:
    """(dotted key, value from the hardpoints) of every value the hardpoints derive for ``car``'s vehicle model, in
    place of the typed key: what ``lapsim check`` marks "from hardpoints"."""
    derived = derived_suspension(car.params, str(car.source) if car.source else None)
    return [(f"suspension.{k}", v) for k, v in derived.items()]


def _deg(x):
    return np.degrees(x)


def car_kinematics(car, travel, rack=None, roll=None) -> dict:
    """The ``lapsim kinematics`` summary of ``car``: per axle with hardpoints, the static values and the curves at
    wheel travels ``travel`` (m, both wheels of the axle together), with ``rack`` (m) the road-wheel steer angles
    against rack travel at zero wheel travel (front), with ``roll`` (rad) the roll centre in body roll
    (:func:`roll_centre_in_roll`).  No hardpoints at all is an InputError."""
    from lapsim.vehicle.brakes import balance_front

    corners = {axle: axle_corner(car, axle) for axle in ("front", "rear")}
    if all(c is None for c in corners.values()):
        raise InputError("lapsim kinematics: the car has no [suspension.front.hardpoints] or "
                         "[suspension.rear.hardpoints] table (docs/kinematics.md)",
                         file=str(car.source) if car.source else None, key="suspension")
    travel = np.asarray(travel, float)
    l, h = car.geometry.wheelbase, car.mass.cg_height
    out: dict = {"event": "kinematics", "car": car.name, "travel_mm": [round(float(z) / MM, 9) for z in travel]}
    for axle, corner in corners.items():
        if corner is None:
            continue
        both = solve_corner(corner, np.concatenate([[0.0], travel]))
        rc = roll_center_height(both)

        def at0(x):
            return float(x[0])

        def curve(x, scale=1.0):
            return [float(v) for v in np.asarray(x)[1:] * scale]

        derived = static_derived(both)  # what the vehicle model uses in place of the typed keys
        static = {"track_m": 2.0 * abs(at0(both.contact[:, 1])), "roll_center_m": derived["roll_center_m"]}
        dh = solve_corner(corner, np.array([-1e-4, 1e-4]))  # central differences about the static pose
        rc_pm = roll_center_height(dh)
        static["roll_center_migration_mm_per_mm"] = float((rc_pm[1] - rc_pm[0]) / 2e-4)
        static["camber_gain_deg_per_mm"] = float(_deg(both.camber_gain[0]) * MM)
        static["roll_camber_deg_per_deg"] = derived["roll_camber_deg_per_deg"]
        static["bump_steer_deg_per_mm"] = float(_deg(dh.toe[1] - dh.toe[0]) / 0.2)
        static["motion_ratio"] = derived["motion_ratio"]
        if "arb_motion_ratio" in derived:
            static["arb_motion_ratio"] = derived["arb_motion_ratio"]
        static.update(kingpin_inclination_deg=at0(_deg(both.kingpin_inclination)), caster_deg=at0(_deg(both.caster)),
                      scrub_radius_mm=at0(both.scrub_radius) / MM, trail_mm=at0(both.trail) / MM)
        if axle == "front":
            static["anti_dive_pct"] = at0(side_view_tan(both)) * l / h * balance_front(car) * 100.0
        else:
            static["anti_squat_pct"] = -at0(side_view_tan(both, "wheel")) * l / h * 100.0
        curves = {"camber_deg": curve(_deg(both.camber)), "toe_deg": curve(_deg(both.toe)),
                  "roll_center_mm": curve(rc, 1 / MM), "motion_ratio": curve(both.motion_ratio)}
        if both.arb_motion_ratio is not None:
            curves["arb_motion_ratio"] = curve(both.arb_motion_ratio)
        curves.update(kingpin_inclination_deg=curve(_deg(both.kingpin_inclination)),
                      caster_deg=curve(_deg(both.caster)), scrub_radius_mm=curve(both.scrub_radius, 1 / MM),
                      track_mm=curve(2 * np.abs(both.contact[:, 1]), 1 / MM))
        out[axle] = {"static": static, "curves": curves}
        if rack is not None and axle == "front":
            rack = np.asarray(rack, float)
            left = solve_corner(corner, 0.0, rack)
            right = solve_corner(corner, 0.0, -rack)  # the mirror image of the left corner at the opposite rack
            out[axle]["steer"] = {"rack_mm": [float(r) / MM for r in rack],
                                  "steer_left_deg": [float(v) for v in -_deg(left.toe - corner.toe_rad)],
                                  "steer_right_deg": [float(v) for v in _deg(right.toe - corner.toe_rad)]}
        if roll is not None:
            rc_roll = roll_centre_in_roll(corner, np.asarray(roll, float))

            def mm(x):  # NaN (no roll centre: parallel n-lines) -> None (JSON null)
                return [None if not math.isfinite(v) else float(v) / MM for v in x]

            out[axle]["roll"] = {"roll_deg": [float(v) for v in _deg(rc_roll.roll)], "travel_mm": mm(rc_roll.travel),
                                 "roll_center_mm": mm(rc_roll.height), "roll_center_lateral_mm": mm(rc_roll.lateral)}
    return out
