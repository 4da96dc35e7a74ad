"""The GGV as the two vehicle-dynamics files of TUM's tools (TUMFTM global_racetrajectory_optimization,
laptime-simulation, trajectory_planning_helpers ``import_veh_dyn_info`` / ``calc_vel_profile``).

TUM reads (``np.loadtxt(..., comments="#", delimiter=",")``):

* ``ggv.csv`` -- ``# v_mps, ax_max_mps2, ay_max_mps2``: the **tire** limits at each speed, both ≥ 0.  The same
  ``ax_max`` is used for accelerating and for braking (a friction ellipse with ay_max), and aero drag is added by
  TUM itself (``ax_drag = -v² · drag_coeff / m_veh``, which helps braking and costs acceleration).
* ``ax_max_machines.csv`` -- ``# v_mps, ax_max_machines_mps2``: the **machine** (powertrain) limit of the forward
  acceleration, "handed in without considering drag resistance"; TUM accelerates with
  min(tire ellipse, machines) + ax_drag.

What lapsim writes, at each speed of the GGV grid (straight line, ay = 0):

* ``ax_max_mps2`` = the braking limit |ax_min(v, 0)| minus the aero drag deceleration k_drag·v²/m: the
  four-wheel tire (and brake-system) limit without drag;
* ``ay_max_mps2`` = the trimmed lateral limit ay_max(v) (which already carries the drag at constant speed);
* ``ax_max_machines_mps2`` = the drive limit ax_max(v, 0) (best gear, torque/power, traction of the driven
  wheels, rolling resistance) plus k_drag·v²/m.

With TUM's ``drag_coeff`` = k_drag = ½·ρ·cd_a and ``m_veh`` = m (both written in a comment line of each file),
TUM's straight-line accelerations are lapsim's.  Rolling resistance stays inside the numbers (TUM has no term
for it).  The metadata (car, parameters, summary) goes to ``GGV.json`` as for the other CSV outputs.
"""

from __future__ import annotations

from pathlib import Path

#: Column header lines (TUM's own spelling; they are comments to np.loadtxt).
GGV_HEADER = "# v_mps, ax_max_mps2, ay_max_mps2"
MACHINES_HEADER = "# v_mps, ax_max_machines_mps2"
#: The machine file beside ``ggv.csv`` is ``ax_max_machines.csv`` (TUM's names); beside another ``NAME.csv``
#: it is ``NAME.ax_max_machines.csv``.
MACHINES_NAME = "ax_max_machines.csv"


def machines_path(path) -> Path:
    """The ``ax_max_machines`` file written with the ggv file ``path``."""
    path = Path(path)
    if path.name.lower() == "ggv.csv":
        return path.with_name(MACHINES_NAME)
    return path.with_name(f"{path.stem}.{MACHINES_NAME}")


def drag_terms(car) -> tuple[float, float]:
    """(k_drag = ½·ρ·cd_a in kg/m, m in kg): TUM's ``drag_coeff`` and ``m_veh`` for this car."""
    from lapsim.vehicle.mass import mass_properties

    return 0.5 * float(car.aero.air_density) * float(car.aero.cd_a), float(mass_properties(car).m)


def tum_tables(grid, k_drag: float, mass: float):
    """(v, ax_max tires, ay_max, ax_max machines) arrays, TUM's meaning (module docstring)."""
    import numpy as np

    v = np.asarray(grid.speed, dtype=float)
    a_drag = k_drag * v * v / mass
    ax_tires = np.maximum(-np.asarray(grid.ax_min_table)[:, 0] - a_drag, 0.0)
    ax_machines = np.maximum(np.asarray(grid.ax_max_table)[:, 0] + a_drag, 0.0)
    return v, ax_tires, np.asarray(grid.ay_max_table, dtype=float), ax_machines


def tum_texts(grid, k_drag: float, mass: float, source: str = "") -> tuple[str, str]:
    """The contents of ``ggv.csv`` and ``ax_max_machines.csv``."""
    v, ax_t, ay, ax_m = tum_tables(grid, k_drag, mass)
    note = (f"# lapsim{(' ' + source) if source else ''}: without aero drag; use drag_coeff = {k_drag:.10g} kg/m "
            f"and m_veh = {mass:.10g} kg")
    ggv = [GGV_HEADER, "# ax_max: four-wheel braking (tire) limit at ay = 0; ay_max: the lateral limit", note]
    ggv += [f"{a:.10g}, {b:.10g}, {c:.10g}" for a, b, c in zip(v, ax_t, ay)]
    mach = [MACHINES_HEADER, "# ax_max_machines: the drive (powertrain and traction) limit at ay = 0", note]
    mach += [f"{a:.10g}, {b:.10g}" for a, b in zip(v, ax_m)]
    return "\n".join(ggv) + "\n", "\n".join(mach) + "\n"


def write_tum_ggv(grid, car, path, metadata: dict) -> list[Path]:
    """Write ``path`` (ggv), its ``ax_max_machines`` file and ``path.json`` (metadata) together: all three or none
    (:func:`lapsim.results.io.atomic_write_many`).  Returns the paths written."""
    from lapsim.results.io import atomic_write_many, meta_json, sidecar_path

    path = Path(path)
    k_drag, mass = drag_terms(car)
    ggv, mach = tum_texts(grid, k_drag, mass, source=f"ggv of {metadata.get('car', '')}".strip())
    meta = dict(metadata, tum={"drag_coeff": k_drag, "m_veh": mass, "ax_max_machines_file": machines_path(path).name})
    paths = [sidecar_path(path), machines_path(path), path]
    texts = [meta_json(meta) + "\n", mach, ggv]
    atomic_write_many([(p, lambda tmp, t=t: Path(tmp).write_text(t, encoding="utf-8", newline="\n"))
                       for p, t in zip(paths, texts)])
    return [path, paths[1], paths[0]]
