"""Compiled per-node arithmetic of the lap events' drive and energy channels (:class:`lapsim.events.lap.EnergyModel`).

The equations are those of ``docs/physics-lap.md`` ("Energy"), the one implementation of them (the numpy twin
``EnergyModel._channels_numpy`` was removed, issue 16); one pass over the intervals and one over the nodes:

* per interval j (constant acceleration, u = v^2 linear in s): a = (u_j+1 - u_j) / (2 ds), u_m = (u_j + u_j+1) / 2,
  grade g dz/ds;
* forces: resist = k_drag u + r0 + r_v2 u + r_ax a + m g_grade, F_drive = (m + m_w + m_mot) a + resist,
  F_brake = max(-((m + m_w [+ m_mot if electric]) a + resist), 0) where F_drive <= 0;
* regeneration: min(share F_brake, wheel force / eta^2) (electric with regen);
* energy per interval E = max(F_drive, 0)/eta ds - eta F_regen ds, cumulative from e0 (np.cumsum's order);
* per node: power = F v / eta (driving) - eta F_regen v, throttle = clip(F / F_max, 0, 1), brake =
  clip(F_brake / F_brake,max, 0, 1) with F_brake,max = m_b (-ax_min) - resist(ax_min).

``np.maximum`` / ``np.minimum`` / ``np.clip`` / ``np.where`` are reproduced with numpy's NaN and tie rules, so the
channels are bit for bit the numpy path's (``tests/solvers/test_qss_jit.py``).  The powertrain look-ups (best gear, wheel
force, rpm) and the envelope's ax_min stay the vehicle model's own calls.  Only imported when
:func:`lapsim.jit.enabled`.
"""

from __future__ import annotations

import math

from lapsim.jit import njit


@njit
def _maximum(a, b):
    """``np.maximum(a, b)`` of two floats: NaN propagates, a tie (+-0.0) gives b."""
    if math.isnan(a):
        return a
    if math.isnan(b):
        return b
    return a if a > b else b


@njit
def _minimum(a, b):
    """``np.minimum(a, b)`` of two floats: NaN propagates, a tie (+-0.0) gives b."""
    if math.isnan(a):
        return a
    if math.isnan(b):
        return b
    return a if a < b else b


@njit
def _clip01(x):
    """``np.clip(x, 0.0, 1.0)``: ties and NaN keep x."""
    if x < 0.0:
        x = 0.0
    if x > 1.0:
        x = 1.0
    return x


@njit
def intervals(v, s, z, g, u, ds, grade, a_int, u_mid, v_mid):
    """u = v^2 per node; per interval ds, grade = g dz / ds, a = (u_j+1 - u_j) / (2 ds), u_m and v_m (means)."""
    n = v.size
    for i in range(n):
        u[i] = v[i] * v[i]
    for j in range(n - 1):
        d = s[j + 1] - s[j]
        ds[j] = d
        grade[j] = g * (z[j + 1] - z[j]) / d
        a_int[j] = (u[j + 1] - u[j]) / (2.0 * d)
        u_mid[j] = 0.5 * (u[j + 1] + u[j])
        v_mid[j] = 0.5 * (v[j + 1] + v[j])


@njit
def channels(u_mid, a_int, grade, ds, m_mot, cap, u, v, ax, ax_min, f_max, k_drag, r0, r_v2, r_ax, m, m_w, eta,
             regen_share, e0, electric, regen, f_int, b_int, e_int, er_int, power, throttle, brake, energy):
    """Forces, energy and the per-node channels (module docstring).  ``m_mot`` and ``cap`` hold the intervals'
    values then the nodes' (n - 1 + n); ``er_int`` = eta F_regen ds per interval (summed by numpy for the total)."""
    n = u.size
    mm = m + m_w
    acc = 0.0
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
        e = w * d - eta * rg * d
        e_int[j] = e
        er_int[j] = eta * rg * d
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
        power[i] = (f * vi / eta if f > 0.0 else 0.0) - eta * rg * vi
        fm = f_max[i]
        throttle[i] = _clip01(f / (fm if fm > 0 else 1.0) if f > 0.0 else 0.0)
        am = ax_min[i]
        resist_b = k_drag * uu + r0 + r_v2 * uu + r_ax * am + m * gn
        b_max = mb * (-am) - resist_b
        brake[i] = _clip01(b / (b_max if b_max > 0 else 1.0) if b_max > 0.0 else 0.0)
