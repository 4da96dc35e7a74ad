"""The point-mass combined-slip envelope of a car: longitudinal limits at a lateral acceleration.

The model behind the combined states of the GGV (:mod:`lapsim.solvers.ggv`, equations and sources in
``docs/physics-lap.md``): a point mass whose lateral force m·ay is shared by the axles per the static moment
balance (front b/l, rear a/l), within an axle in proportion to the wheels' lateral capacity (equal utilisation);
quasi-steady loads from :mod:`lapsim.vehicle.loads` with ax and ay; each tire's longitudinal capacity reduced by
the friction ellipse with the tire model's own peaks at its load, P_x·sqrt(1 − ρ²), ρ = axle lateral force /
Σ μy·Fz.  Driving follows :class:`lapsim.vehicle.powertrain.Longitudinal`, braking
:class:`lapsim.vehicle.brakes.BrakeModel` at the car's balance; the roots are the compiled kernels of
:mod:`lapsim.vehicle.combined_jit`.

Public API::

    CombinedLongitudinal(car)    Longitudinal with a lateral acceleration .ay (the combined drive state)
    CombinedEnvelope(car)        .ax_max(v, ay), .ax_min(v, ay), .ay_pm(v), .state(v, ay)
    combined_envelope(car) -> CombinedEnvelope
"""

from __future__ import annotations

import math

import numpy as np

from lapsim.tires import clips
from lapsim.vehicle.brakes import BrakeModel
from lapsim.vehicle.powertrain import Longitudinal, all_gears

#: Secant iterations of the braking limit before a stalled element is handed to the bracketed Illinois root.
SECANT_ITER = 12


class CombinedLongitudinal(Longitudinal):
    """:class:`Longitudinal` with a lateral acceleration ``self.ay`` (broadcast to the states' shape): the drive
    state of the compiled kernel with the combined model's inputs (:func:`lapsim.vehicle.powertrain_jit.lon_state`
    with ``comb``).

    Loads include the lateral transfer; the driven tires' capacities are reduced by the friction ellipse
    P_x·sqrt(1 − ρ²), ρ = m·|ay|·share / Σ μy·Fz of the axle.  With ``ay`` = 0 everywhere it *is* the
    straight-line model.  The lateral capacity μy·Fz is tabulated on the grip table's load grid (value and slope
    per cell, the last cell's slope extrapolating above the table); the lateral demand per axle m·|ay|·(b/l, a/l)
    and the lateral load transfer are computed once when ``ay`` is set.
    """

    def __init__(self, car, grip=None):
        super().__init__(car, grip)
        from lapsim.vehicle.mass import mass_properties

        self.c_ay = np.asarray(self.lm.c_ay, dtype=float)
        mp = mass_properties(car)
        self.share = np.array([mp.b / mp.l, mp.a / mp.l])  # static moment balance: front, rear
        tf, tr = car.tires()
        cam_f = math.radians(car.suspension.camber_front_deg)
        cam_r = math.radians(car.suspension.camber_rear_deg)
        fz = self.grip.fz
        # μy·Fz per corner, each tire object evaluated once on its corners' stacked rows (elementwise: the same
        # numbers as one call per corner)
        corners = ((tf, -cam_f), (tf, cam_f), (tr, -cam_r), (tr, cam_r))
        rows = {}
        for tire, gamma in corners:
            rows.setdefault(id(tire), (tire, []))[1].append(gamma)
        lat_of = {}
        for tid, (tire, gammas) in rows.items():
            gam = sorted(set(gammas))
            with clips.recording():  # the table's clippings are not a run's
                mu = np.asarray(tire.mu_y(np.stack([fz] * len(gam)), np.array(gam)[:, None]), dtype=float)
            out = (mu if mu.shape == (len(gam), fz.size) else np.broadcast_to(mu, (len(gam), fz.size))) * fz
            for g, row in zip(gam, out):
                lat_of[(tid, g)] = row
        self.lat_table = np.array([lat_of[(id(tire), gamma)] for tire, gamma in corners])
        n = fz.size
        # the grip table's layout: value and slope per cell, corner-major; the last cell's slope extrapolates
        # μy·Fz above the table (the longitudinal tables are clamped there)
        lat_s = np.diff(self.lat_table, axis=1, append=self.lat_table[:, -1:])
        lat_s[:, -1] = lat_s[:, -2]
        self.lat_flat = (self.lat_table.ravel(), lat_s.reshape(4 * n))
        self.ay = np.zeros(())

    # -- the lateral acceleration and what depends on it only -------------------------------------------------
    @property
    def ay(self):
        return self._ay

    @ay.setter
    def ay(self, value):
        a = np.asarray(value, dtype=float)
        self._ay = a
        self._ay_zero = not a.any()
        if not self._ay_zero:
            self._need = self.m * np.abs(a)[..., None] * self.share       # (..., 2) lateral force per axle
            self._fz_ay = self.c_ay * a[..., None]                        # (..., 4) lateral load transfer

    def _jit_lateral(self, shape):
        """The per-element lateral inputs of the compiled drive state (:meth:`Longitudinal._jit_lateral`): |ay|,
        the lateral force per axle and the lateral load transfer, broadcast to the call's ``shape``."""
        if self._ay_zero:
            return super()._jit_lateral(shape)
        shape = tuple(shape)
        a = self._ay

        def flat(x, m):  # broadcast to shape + m (unless it has that shape), contiguous, flattened to (E,) + m
            x = x if x.shape == shape + m else np.broadcast_to(x, shape + m)
            return np.ascontiguousarray(x).reshape((-1,) + m)

        return True, flat(np.abs(a), ()), flat(self._need, (2,)), flat(self._fz_ay, (4,))

    def _lateral_shape(self):
        return self._ay.shape


class CombinedEnvelope:
    """The point-mass combined-slip envelope of a car (module docstring).  All methods vectorised.

    ``ax_max(v, ay)``, ``ax_min(v, ay)``: at the *point-mass* lateral acceleration ``ay`` (not normalised to the
    trimmed limit); ``ay_pm(v)``: its steady lateral limit.  ``state(v, ay)`` returns the straight-line
    :class:`lapsim.vehicle.powertrain.LongState` channels of the best gear.
    """

    def __init__(self, car):
        self.car = car
        self.lon = CombinedLongitudinal(car)
        self.brakes = BrakeModel(car, lon=self.lon)  # the braking parameters (balance, rotating masses, B_max)
        self.pt = self.lon.pt

    # -- the point-mass steady lateral limit ----------------------------------------------------------------
    def ay_pm(self, v):
        """Largest steady lateral acceleration of the point-mass model at speeds v (m/s²), by bisection."""
        v = np.atleast_1d(np.asarray(v, dtype=float))
        lon = self.lon
        mu = float(max(np.max(lon.lat_table[:, 1:] / lon.grip.fz[1:]), np.max(lon.grip.brake[:, 1:] /
                                                                              lon.grip.fz[1:])))
        fz_tot = np.sum(lon.c0) + np.sum(lon.cv2) * v * v
        lo = np.zeros_like(v)
        hi = 1.5 * mu * fz_tot / lon.m + 1.0
        kern, (F, I, _R, (_cx, _cy, TB)) = _envelope_kernels(lon)
        out = np.empty(v.size)
        kern.ay_pm(F, I, TB, np.ascontiguousarray(v.ravel()), np.ascontiguousarray(lo.ravel()),
                   np.ascontiguousarray(hi.ravel()), 1e-9 * lon.m, out)
        return out.reshape(v.shape)

    # -- the combined limits -------------------------------------------------------------------------------
    def state(self, v, ay):
        """Best-gear driving state at (v, ay) (LongState fields with the gear axis removed) and the gear."""
        v, ay = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(ay, dtype=float))
        ng = self.pt.n_gears
        vv = np.broadcast_to(v[..., None], v.shape + (ng,))
        gg = np.broadcast_to(np.arange(ng), vv.shape)
        self.lon.ay = np.broadcast_to(ay[..., None], vv.shape)
        try:
            st = self.lon.state(vv, gg)
        finally:
            self.lon.ay = np.zeros(())
        best = np.argmax(st.ax, axis=-1)
        pick = lambda a: np.take_along_axis(np.asarray(a), best[..., None], axis=-1)[..., 0]  # noqa: E731
        return st, best, pick

    def _ax_conv(self, v, ay):
        """(ax, converged) per gear at (v, ay) as :meth:`state` gives them (the kernel's channels only, without
        assembling the other ones)."""
        v, ay = np.asarray(v, dtype=float), np.asarray(ay, dtype=float)
        if v.shape != ay.shape:
            v, ay = np.broadcast_arrays(v, ay)
        vv, gg = all_gears(v, self.pt.n_gears)
        self.lon.ay = ay[..., None] if vv.shape == ay.shape + (1,) else np.broadcast_to(ay[..., None], vv.shape)
        try:
            return self.lon.ax_conv(vv, gg)
        finally:
            self.lon.ay = np.zeros(())

    def ax_max(self, v, ay, edge=None):
        """Largest longitudinal acceleration (m/s²) at speed v and point-mass lateral acceleration ay.

        ``edge`` (bool array of the broadcast shape, optional): the points on the envelope's edge ay = ay_pm(v),
        where the car just holds its speed (ax = 0 by the definition of ay_pm).  There the driven wheels sit at
        the top of their Fx(κ) curve, where the slip fixed point may not settle within its tolerance
        (dFx/dκ = 0): an unconverged edge point is the steady state, 0, instead of an error."""
        ax, conv = self._ax_conv(v, ay)
        if ax.shape[-1] == 1:  # one gear: it is the best
            ax, ok = ax[..., 0].copy(), conv[..., 0]
        else:
            best = np.argmax(ax, axis=-1)[..., None]
            ax, ok = (np.take_along_axis(x, best, axis=-1)[..., 0] for x in (ax, conv))
        if edge is not None:
            ax = np.where(ok | ~edge, ax, 0.0)
            ok = ok | edge
        if not ok.all():  # the drive state's slip fixed point must have a solution where it is used
            from lapsim.errors import SolverError

            bad = np.argwhere(~np.asarray(ok))[0]
            vb, ab = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(ay, dtype=float))
            raise SolverError(f"GGV: the driven wheels' slip did not converge at v = {vb[tuple(bad)]:.2f} m/s, "
                              f"ay = {ab[tuple(bad)]:.2f} m/s² (docs/physics-longitudinal.md, slip fixed point)")
        return ax

    def ax_min(self, v, ay):
        """Most negative longitudinal acceleration (≤ 0, m/s²) at v and point-mass ay, at the car's balance."""
        v, ay = np.broadcast_arrays(np.asarray(v, dtype=float), np.asarray(ay, dtype=float))
        return -np.maximum(self._decel(v, ay), 0.0)

    def _decel(self, v, ay):
        """:meth:`BrakeModel.decel` on the combined loads (the ellipse-reduced brake capacities), by
        :func:`lapsim.vehicle.combined_jit.decel`.

        The same limits (front β·B ≤ P_f + m_wf·d, rear, hydraulic B ≤ B_max, rear lift) and the same secant
        iteration from the cap as the straight-line braking roots, each element stopping when its own step is
        below the tolerance.  An element the secant does not converge within its iteration cap (it can stall on
        the ellipse's kink) is finished by a bracketed Illinois root on [0, cap] (its residual is ≤ 0 at d = 0).
        """
        br, lon = self.brakes, self.lon
        shape = v.shape
        v = v.ravel()
        ay = ay.ravel()
        beta = float(br.beta)
        m_tot = br.m + br.m_wf + br.m_wr
        kinds = [k for k, on in ((0, beta > 0.0), (1, beta < 1.0), (2, bool(np.isfinite(br.b_max)))) if on]
        kern, (F, I, _R, (_cx, _cy, TB)) = _envelope_kernels(lon)
        out = np.empty(v.size)
        kern.decel(F, I, TB, np.ascontiguousarray(v), np.ascontiguousarray(ay), bool(np.any(ay)),
                   np.array(kinds, dtype=np.int64), beta, m_tot, br.m_wf, br.m_wr,
                   float(br.b_max) if np.isfinite(br.b_max) else 0.0, br.TOL, SECANT_ITER, out)
        return out.reshape(shape)


def _envelope_kernels(lon):
    """(lapsim.vehicle.combined_jit, the straight-line model's packed rows)."""
    from lapsim.vehicle import combined_jit

    return combined_jit, lon._jit_pack()[1]


def combined_envelope(car) -> CombinedEnvelope:
    """The point-mass combined-slip model of ``car`` (see :class:`CombinedEnvelope`)."""
    return CombinedEnvelope(car)


__all__ = ["CombinedLongitudinal", "CombinedEnvelope", "combined_envelope", "SECANT_ITER"]
