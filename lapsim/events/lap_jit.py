# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""Compiled per-node arithmetic of the lap events' drive and energy channels (:class:`lapsim.events.energy_model.EnergyModel`).

The equations are those of ``docs/physics-lap.md`` ("Energy"), the one implementation of them; one pass over the
intervals and one over the nodes:

* per interval j (constant acceleration, u = v^2 linear in s): a = (u_j+1 - u_j) / (2 ds), u_m = (u_j + u_j+1) / 2,
  grade g dz/ds;
* forces: resist = k_drag u + r0 + r_v2 u + r_ax a + m g_grade, F_drive = (m + m_w + m_mot) a + resist,
  F_brake = max(-((m + m_w [+ m_mot if electric]) a + resist), 0) where F_drive <= 0;
* regeneration: min(share F_brake, cap) with cap = wheel force / (eta eta_regen) from the caller (electric with
  regen; eta_regen = powertrain.regen_efficiency, default eta);
* energy per interval E = max(F_drive, 0)/eta ds - eta_regen F_regen ds, cumulative from e0;
* per node: power = F v / eta (driving) - eta_regen F_regen v, throttle = clip(F / F_max, 0, 1), brake =
  clip(F_brake / F_brake,max, 0, 1) with F_brake,max = m_b (-ax_min) - resist(ax_min).

``np.maximum`` / ``np.minimum`` / ``np.clip`` are reproduced with numpy's NaN and tie rules.  The powertrain
look-ups (best gear, wheel force, rpm) and the envelope's ax_min stay the vehicle model's own calls.

A Cython pure-Python-mode module (docs/kernels.md): compiled at install into an extension of the same name; under
``LAPSIM_JIT=0`` this source runs as plain Python, with the same numbers.  Arrays are 1-D float64 (any stride);
n = number of nodes, the interval arrays have n - 1 elements.
"""

import cython
from cython.cimports.libc.math import exp, isnan, sqrt

ro = cython.typedef(cython.const[cython.double])  #: a read-only float64 element (inputs may be read-only arrays)


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _maximum(a: cython.double, b: cython.double) -> cython.double:
    """``np.maximum(a, b)`` of two floats: NaN propagates, a tie (+-0.0) gives b."""
    if isnan(a):
        return a
    if isnan(b):
        return b
    return a if a > b else b


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _minimum(a: cython.double, b: cython.double) -> cython.double:
    """``np.minimum(a, b)`` of two floats: NaN propagates, a tie (+-0.0) gives b."""
    if isnan(a):
        return a
    if isnan(b):
        return b
    return a if a < b else b


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _clip01(x: cython.double) -> cython.double:
    """``np.clip(x, 0.0, 1.0)``: ties and NaN keep x."""
    if x < 0.0:
        x = 0.0
    if x > 1.0:
        x = 1.0
    return x


def intervals(v: ro[:], s: ro[:], z: ro[:], g: cython.double,
              u: cython.double[:], ds: cython.double[:], grade: cython.double[:], a_int: cython.double[:],
              u_mid: cython.double[:], v_mid: cython.double[:]) -> None:
    """u = v^2 per node; per interval ds, grade = g dz / ds, a = (u_j+1 - u_j) / (2 ds), u_m and v_m (means).

    v (n,) m/s, s (n,) m, z (n,) m elevation, g m/s^2; outputs u (n,) m^2/s^2, ds (n-1,) m, grade (n-1,) m/s^2,
    a_int (n-1,) m/s^2, u_mid (n-1,) m^2/s^2, v_mid (n-1,) m/s.  s must increase strictly."""
    n: cython.Py_ssize_t = v.shape[0]
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    d: cython.double
    with cython.nogil:
        for i in range(n):
            u[i] = v[i] * v[i]
        for j in range(n - 1):
            d = s[j + 1] - s[j]
            ds[j] = d
            grade[j] = g * (z[j + 1] - z[j]) / d
            a_int[j] = (u[j + 1] - u[j]) / (2.0 * d)
            u_mid[j] = 0.5 * (u[j + 1] + u[j])
            v_mid[j] = 0.5 * (v[j + 1] + v[j])


def channels(u_mid: ro[:], a_int: ro[:], grade: ro[:], ds: ro[:], m_mot: ro[:], cap: ro[:], u: ro[:], v: ro[:],
             ax: ro[:], ax_min: ro[:], f_max: ro[:], k_drag: cython.double,
             r0: cython.double, r_v2: cython.double, r_ax: cython.double, m: cython.double, m_w: cython.double,
             eta: cython.double, eta_regen: cython.double, regen_share: cython.double, e0: cython.double,
             electric: cython.bint,
             regen: cython.bint, f_int: cython.double[:], b_int: cython.double[:], e_int: cython.double[:],
             er_int: cython.double[:], power: cython.double[:], throttle: cython.double[:],
             brake: cython.double[:], energy: cython.double[:]) -> None:
    """Forces, energy and the per-node channels (module docstring).

    Inputs per interval (n-1,): u_mid m^2/s^2, a_int m/s^2, grade m/s^2, ds m; per node (n,): u m^2/s^2, v m/s,
    ax m/s^2, ax_min m/s^2 (the envelope's braking limit), f_max N (largest drive force); ``m_mot`` kg and
    ``cap`` N (the regeneration cap) hold the intervals' values then the nodes' (n - 1 + n,).  Scalars: k_drag
    N s^2/m^2, r0 N, r_v2 N s^2/m^2, r_ax kg, m and m_w kg, eta (-, drive), eta_regen (-, wheel to accumulator),
    regen_share (-), e0 J.  Outputs per interval (n-1,): f_int and b_int N, e_int J, er_int = eta_regen F_regen
    ds J; per node (n,): power W, throttle and
    brake (0..1), energy J (cumulative from e0)."""
    n: cython.Py_ssize_t = u.shape[0]
    i: cython.Py_ssize_t
    j: cython.Py_ssize_t
    mm: cython.double = m + m_w
    acc: cython.double = 0.0
    mmot: cython.double
    a: cython.double
    um: cython.double
    resist: cython.double
    fd: cython.double
    mb: cython.double
    b: cython.double
    rg: cython.double
    d: cython.double
    w: cython.double
    e: cython.double
    gn: cython.double
    uu: cython.double
    f: cython.double
    vi: cython.double
    fm: cython.double
    am: cython.double
    resist_b: cython.double
    b_max: cython.double
    with cython.nogil:
        energy[0] = e0 + 0.0
        for j in range(n - 1):
            mmot = m_mot[j]
            a = a_int[j]
            um = u_mid[j]
            resist = k_drag * um + r0 + r_v2 * um + r_ax * a + m * grade[j]
            fd = (mm + mmot) * a + resist
            mb = mm + (mmot if electric else 0.0)
            b = _maximum(-(mb * a + resist), 0.0)
            if fd > 0.0:
                b = 0.0
            f_int[j] = fd
            b_int[j] = b
            rg = _minimum(regen_share * b, cap[j]) if regen else 0.0
            d = ds[j]
            w = fd / eta if fd > 0.0 else 0.0
            e = w * d - eta_regen * rg * d
            e_int[j] = e
            er_int[j] = eta_regen * rg * d
            acc = e if j == 0 else acc + e
            energy[j + 1] = e0 + acc
        for i in range(n):
            if i == 0:
                gn = grade[0]
            elif i == n - 1:
                gn = grade[n - 2]
            else:
                gn = 0.5 * (grade[i] + grade[i - 1])
            mmot = m_mot[n - 1 + i]
            uu = u[i]
            a = ax[i]
            resist = k_drag * uu + r0 + r_v2 * uu + r_ax * a + m * gn
            f = (mm + mmot) * a + resist
            mb = mm + (mmot if electric else 0.0)
            b = _maximum(-(mb * a + resist), 0.0)
            if f > 0.0:
                b = 0.0
            rg = _minimum(regen_share * b, cap[n - 1 + i]) if regen else 0.0
            vi = v[i]
            power[i] = (f * vi / eta if f > 0.0 else 0.0) - eta_regen * rg * vi
            fm = f_max[i]
            throttle[i] = _clip01(f / (fm if fm > 0 else 1.0) if f > 0.0 else 0.0)
            am = ax_min[i]
            resist_b = k_drag * uu + r0 + r_v2 * uu + r_ax * am + m * gn
            b_max = mb * (-am) - resist_b
            brake[i] = _clip01(b / (b_max if b_max > 0 else 1.0) if b_max > 0.0 else 0.0)


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _heat(t: cython.double, q: cython.double, dt: cython.double, c: cython.double, g: cython.double,
          t_amb: cython.double) -> cython.double:
    """The lumped body's temperature after dt at the constant loss power q: the exact solution of
    c dT/dt = q − g (T − T_amb), T(dt) = T_amb + q/g + (T − T_amb − q/g) exp(−dt g/c) (g = 0: T + q dt/c)."""
    if g <= 0.0:
        return t + q * dt / c
    return t_amb + q / g + (t - t_amb - q / g) * exp(-dt * g / c)


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _ocv(x: cython.double, soc_tab: ro[:], ocv_tab: ro[:], k: cython.Py_ssize_t) -> tuple[cython.double,
                                                                                           cython.Py_ssize_t]:
    """(OCV(x), segment): ``np.interp(x, soc_tab, ocv_tab)`` (linear in the table, held beyond its ends), the
    table's segment walked from ``k`` to the state of charge x (it moves little from one call to the next)."""
    m: cython.Py_ssize_t = soc_tab.shape[0]
    v: cython.double
    while k > 0 and x < soc_tab[k]:
        k -= 1
    while k < m - 2 and x >= soc_tab[k + 1]:
        k += 1
    if x <= soc_tab[0]:
        v = ocv_tab[0]
    elif x >= soc_tab[m - 1]:
        v = ocv_tab[m - 1]
    else:
        v = ocv_tab[k] + (ocv_tab[k + 1] - ocv_tab[k]) * (x - soc_tab[k]) / (soc_tab[k + 1] - soc_tab[k])
    return v, k


@cython.cfunc
@cython.inline
@cython.nogil
@cython.exceptval(check=False)
def _current(p: cython.double, v: cython.double, r: cython.double) -> tuple[cython.double, cython.bint]:
    """(I, deliverable): the current of terminal power p (W) at open-circuit voltage v (V) and resistance r (Ω),
    P = (V − I R) I, I = 2P / (V + sqrt(V² − 4 R P)); where V² < 4 R P (the pack cannot deliver P) the current of
    the largest power, V/(2R), and False."""
    d = v * v - 4.0 * r * p
    ok: cython.bint = not (d < 0.0)
    if not ok:
        d = 0.0
    return 2.0 * p / (v + sqrt(d)), ok


def pack_run(e_el: ro[:], dt: ro[:], p_node: ro[:], q_mot: ro[:], soc_tab: ro[:], ocv_tab: ro[:],
             r: cython.double, cap_J: cython.double, soc0: cython.double, e0: cython.double, i_chg: cython.double,
             c_p: cython.double, g_p: cython.double, ta_p: cython.double, tp0: cython.double,
             c_m: cython.double, g_m: cython.double, ta_m: cython.double, tm0: cython.double,
             energy: cython.double[:], current: cython.double[:], volt: cython.double[:],
             p_chem: cython.double[:], temp_p: cython.double[:], temp_m: cython.double[:],
             loss: cython.double[:], cut: cython.double[:], q_m: cython.double[:]) -> cython.Py_ssize_t:
    """The accumulator along one lap: per interval j the terminal power P = e_el_j / dt_j at the open-circuit
    voltage V = OCV(soc_j) (linear in the table, held at its ends) of the state of charge at its start,
    soc_j = soc0 − E_j / cap_J; the current from P = (V − I R) I, I = 2P / (V + sqrt(V² − 4 R P)) (the root that
    goes to P/V as R → 0; none when V² < 4 R P: the pack cannot deliver P); the I²R loss I² R dt;
    E_j+1 = E_j + e_el_j + I² R dt (the energy drawn from the cells, OCV·I dt); the pack's and the motor's temperatures after each interval (:func:`_heat`, the
    pack heated by I² R, the motor by q_mot_j / dt_j; c = 0 skips a body).  Per node i the same at node i's state:
    current, terminal voltage V − I R and the cells' power p_node + I² R.  A charging current beyond the pack's
    limit i_chg (A, inf: none) is held at −i_chg: the terminals take (V + i_chg R)(−i_chg) and the rest of the
    regenerative braking goes to the friction brakes (``cut``, J, per interval; the motor's regeneration loss is
    scaled by the same share).

    Inputs per interval (n-1,): e_el J (terminal energy, negative when charging), dt s, q_mot J (motor losses);
    per node (n,): p_node W (terminal power); the OCV table soc_tab (-) / ocv_tab V (pack); r Ω (pack), cap_J J,
    soc0 (-), e0 J (energy drawn before the lap), i_chg A; thermal: c J/K, g W/K, ambient and start °C of pack (_p)
    and motor (_m).  Outputs per node (n,): energy J (cumulative from e0), current A, volt V, p_chem W, temp_p and
    temp_m °C; per interval (n-1,): loss J (I²R), cut J (regeneration the pack refused), q_m J (motor losses).
    Returns −1, or the first interval (j) or node (n − 1 + i) whose power
    the pack cannot deliver (there the current is the one of the largest power, V/(2R): the caller must not report
    such a lap, only lower its power limit)."""
    n: cython.Py_ssize_t = p_node.shape[0]
    m: cython.Py_ssize_t = soc_tab.shape[0]
    j: cython.Py_ssize_t
    i: cython.Py_ssize_t
    k: cython.Py_ssize_t = m - 2
    bad: cython.Py_ssize_t = -1
    e: cython.double = e0
    tp: cython.double = tp0
    tm: cython.double = tm0
    v: cython.double
    p: cython.double
    cur: cython.double
    q: cython.double
    qm: cython.double
    ee: cython.double
    pc: cython.double
    ok: cython.bint
    with cython.nogil:
        energy[0] = e0
        temp_p[0] = tp0
        temp_m[0] = tm0
        for j in range(n - 1):
            v, k = _ocv(soc0 - e / cap_J, soc_tab, ocv_tab, k)
            p = e_el[j] / dt[j] if dt[j] > 0.0 else 0.0
            cur, ok = _current(p, v, r)
            if not ok and bad < 0:
                bad = j
            if cur < -i_chg:     # charging beyond the limit: the cells take what the limit lets through
                cur = -i_chg
                pc = (v - cur * r) * cur
                cut[j] = (pc - p) * dt[j]
                qm = q_mot[j] * (pc / p)
                ee = pc * dt[j]
            else:
                cut[j] = 0.0
                qm = q_mot[j]
                ee = e_el[j]
            q_m[j] = qm
            q = cur * cur * r * dt[j]
            loss[j] = q
            e = e + ee + q
            energy[j + 1] = e
            if c_p > 0.0:
                tp = _heat(tp, cur * cur * r, dt[j], c_p, g_p, ta_p)
            temp_p[j + 1] = tp
            if c_m > 0.0 and dt[j] > 0.0:
                tm = _heat(tm, qm / dt[j], dt[j], c_m, g_m, ta_m)
            temp_m[j + 1] = tm
        for i in range(n):
            v, k = _ocv(soc0 - energy[i] / cap_J, soc_tab, ocv_tab, k)
            p = p_node[i]
            cur, ok = _current(p, v, r)
            if not ok and bad < 0:
                bad = n - 1 + i
            if cur < -i_chg:
                cur = -i_chg
                p = (v - cur * r) * cur
            current[i] = cur
            volt[i] = v - cur * r
            p_chem[i] = p + cur * cur * r
    return bad
