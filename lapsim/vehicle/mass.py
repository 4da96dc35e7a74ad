"""Mass properties derived from the [mass] and [geometry] tables.

Longitudinal positions are measured rearwards from the front axle; heights above the ground.
The unsprung masses sit on the axle lines at ``unsprung_cg_height`` (default: the tire radius).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from lapsim.constants import G


@dataclass(frozen=True)
class MassProperties:
    """Whole-car, sprung and unsprung mass properties (SI; arrays allowed for batches)."""

    m: Any          #: total mass, kg
    weight: Any     #: m·g, N
    l: Any          #: wheelbase, m
    a: Any          #: CG to front axle, m  (= (1 - front_fraction)·l)
    b: Any          #: CG to rear axle, m   (= front_fraction·l)
    h: Any          #: CG height, m
    m_uf: Any       #: unsprung mass per front corner, kg
    m_ur: Any       #: unsprung mass per rear corner, kg
    h_uf: Any       #: front unsprung CG height, m
    h_ur: Any       #: rear unsprung CG height, m
    m_s: Any        #: sprung mass, kg
    a_s: Any        #: sprung CG to front axle, m
    h_s: Any        #: sprung CG height, m
    yaw_inertia: Any  #: Izz, kg·m²

    @property
    def m_sf(self):
        """Sprung mass carried by the front axle, kg: m_s·(l − a_s)/l."""
        return self.m_s * (self.l - self.a_s) / self.l

    @property
    def m_sr(self):
        """Sprung mass carried by the rear axle, kg: m_s·a_s/l."""
        return self.m_s * self.a_s / self.l


def mass_properties(car) -> MassProperties:
    """Derive :class:`MassProperties` from a car.

    a_s = (m·a − 2·m_ur·l)/m_s and h_s = (m·h − 2·m_uf·h_uf − 2·m_ur·h_ur)/m_s (moment balance of the
    sprung and unsprung parts about the front contact line and the ground).

    Computed once per :class:`lapsim.vehicle.car.Car` object (a car is immutable, and so is the frozen result
    when the car's fields are numbers; kept in its ``memo()``): a sweep variant's models ask for it ~5 times.
    """
    from lapsim.vehicle.car import Car

    if type(car) is Car:
        memo = car.memo()
        mp = memo.get("mass_properties")
        if mp is None:
            mp = _mass_properties(car)
            if all(type(x) is float for x in (mp.m, mp.l, mp.a, mp.b, mp.h, mp.yaw_inertia)):
                memo["mass_properties"] = mp  # arrays (a batch in one car) could be written to: not kept
        return mp
    return _mass_properties(car)


def _mass_properties(car) -> MassProperties:
    """:func:`mass_properties` computed (no cache)."""
    mass, geo = car.mass, car.geometry
    m = mass.total
    l = geo.wheelbase
    a = (1.0 - mass.front_fraction) * l
    b = mass.front_fraction * l
    h = mass.cg_height
    h_uf = car.tires_front.radius if mass.unsprung_cg_height is None else mass.unsprung_cg_height
    h_ur = car.tires_rear.radius if mass.unsprung_cg_height is None else mass.unsprung_cg_height
    m_uf, m_ur = mass.unsprung_front, mass.unsprung_rear
    m_s = m - 2.0 * (m_uf + m_ur)
    a_s = (m * a - 2.0 * m_ur * l) / m_s
    h_s = (m * h - 2.0 * m_uf * h_uf - 2.0 * m_ur * h_ur) / m_s
    izz = m * a * b if mass.yaw_inertia is None else mass.yaw_inertia
    return MassProperties(m=m, weight=m * G, l=l, a=a, b=b, h=h, m_uf=m_uf, m_ur=m_ur, h_uf=h_uf, h_ur=h_ur,
                          m_s=m_s, a_s=a_s, h_s=h_s, yaw_inertia=izz)
