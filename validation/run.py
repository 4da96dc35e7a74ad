"""Regenerate docs/validation.md and its figures (docs/img/validation-*.png): ``make validate``.

Every number is computed here, through the library, at run time: the closed-form cases (derivations from the event
engineers' tests and docs/physics-*.md), the mesh-convergence study, and the seeds' published figures next to
lapsim's numbers for the bundled seed cars.  Tuned parameters are listed separately from predictions.

A section whose event or solver is not in this version prints "not available in this version" instead of failing;
a section that fails for another reason is reported as failed (with the error) and the script exits 1 at the end.
"""

from __future__ import annotations

import math
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
IMG = DOCS / "img"
sys.path.insert(0, str(ROOT / "tests"))          # the tests' car builders (closed-form cars)

import numpy as np  # noqa: E402

from lapsim.constants import G  # noqa: E402

SECTIONS = []
FAILED = []


class NotAvailable(Exception):
    """A section's event/solver is not in this version."""


def section(title):
    def deco(fn):
        SECTIONS.append((title, fn))
        return fn
    return deco


def need(module: str):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise NotAvailable(f"{module} ({err})") from None


def err_pct(sim, ref):
    return f"{(sim / ref - 1) * 100:+.3f} %"


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def fig_path(name):
    return IMG / f"validation-{name}.png"


def img(name, caption):
    return [f"![{caption}](img/validation-{name}.png)", ""]


def new_fig(nrows=1, ncols=1, figsize=(7.5, 4.2)):
    from lapsim.plots.style import figure

    return figure(nrows, ncols, figsize=figsize)


def save(fig, name):
    from lapsim.plots import save as _save

    _save(fig, fig_path(name))


# ==============================================================================================================
# Tuned parameters
# ==============================================================================================================

def tuned_keys():
    """(car, dotted key, value, comment) of every line marked ``# TUNED`` in the bundled car files."""
    import re

    out = []
    for path in sorted((ROOT / "cars").glob("*.toml")):
        table = ""
        for line in path.read_text(encoding="utf-8").splitlines():
            head = re.match(r"^\s*\[([^\]]+)\]", line)
            if head:
                table = head.group(1).strip()
                continue
            m = re.match(r"^\s*([A-Za-z0-9_]+)\s*=\s*([^#]+?)\s*#\s*TUNED\b[^:]*:?\s*(.*)$", line)
            if m:
                key = f"{table}.{m.group(1)}" if table else m.group(1)
                out.append((path.stem, key, m.group(2), m.group(3).strip()))
    return out


def _param(car, key):
    node = car.params
    for part in key.split("."):
        node = node.get(part) if isinstance(node, dict) else None
    return node


@section("Tuned parameters (not predictions)")
def tuned():
    rows = [(f"`{car}`", f"`{key}`", value, comment) for car, key, value, comment in tuned_keys()]
    return (["Every line marked `# TUNED` in the bundled car files (read from the files by this script): one "
             "scalar per published target. All other seed numbers below are predictions with these values fixed.",
             ""]
            + table(["car", "key", "value", "tuned to"], rows))


# ==============================================================================================================
# Closed forms
# ==============================================================================================================

@section("Closed forms: straight line")
def closed_longitudinal():
    from longitudinal_cars import F, H, L, MU, closed_car

    from lapsim.events.acceleration import solve
    from lapsim.track import AccelerationTrack

    track = AccelerationTrack("from rest", 75.0, 0.0)
    rows = []
    awd = solve(closed_car(drive="all"), track, {}).summary["time_s"]
    ref = math.sqrt(2 * 75.0 / (MU * G))
    rows.append(("AWD, ideal split: t = √(2L/(μg))", f"{ref:.6f} s", f"{awd:.6f} s", f"{abs(awd - ref):.1e} s"))
    rwd = solve(closed_car(drive="rear"), track, {}).summary["time_s"]
    a = MU * G * (1 - F) / (1 - MU * H / L)
    ref = math.sqrt(2 * 75.0 / a)
    rows.append(("RWD: a = μg(1 − f)/(1 − μh/l), t = √(2L/a)", f"{ref:.6f} s", f"{rwd:.6f} s",
                 f"{abs(rwd - ref):.1e} s"))
    fwd = solve(closed_car(drive="front"), track, {}).summary["time_s"]
    a = MU * G * F / (1 + MU * H / L)
    ref = math.sqrt(2 * 75.0 / a)
    rows.append(("FWD: a = μgf/(1 + μh/l)", f"{ref:.6f} s", f"{fwd:.6f} s", f"{abs(fwd - ref):.1e} s"))
    return (["Friction tires without load sensitivity, no aero, rolling resistance, inertia or power limit, a torque "
             f"curve that never limits; μ = {MU}, f = {F}, h = {H} m, l = {L} m, 75 m from rest "
             "(tests/longitudinal_cars.py, docs/physics-longitudinal.md §6).", ""]
            + table(["case", "closed form", "lapsim", "error"], rows))


@section("Closed forms: steady-state cornering")
def closed_cornering():
    from cornering_cars import car, closed_form_dict

    from lapsim.solvers.steady_state import limit_on_radius

    mu, m, rho, R = 1.4, 250.0, 1.225, 60.0
    rows = []
    r = limit_on_radius(car(closed_form_dict()), np.array([R]), np.array([1.0]))
    ratio = abs(float(r.ay[0])) / (mu * G)
    rows.append(("R = 60 m, no aero: Ay/(μg)", "1", f"{ratio:.5f}", err_pct(ratio, 1.0)))
    r = limit_on_radius(car(closed_form_dict(cl_a=1.0)), np.array([R]), np.array([1.0]))
    v_cf = math.sqrt(mu * m * G * R / (m - mu * rho * 1.0 * R / 2))
    rows.append(("R = 60 m, ClA = 1 m²: v = √(μmgR/(m − μρClA·R/2))", f"{v_cf:.4f} m/s", f"{float(r.v[0]):.4f} m/s",
                 err_pct(float(r.v[0]), v_cf)))
    return (["The closed-form car of tests/cornering_cars.py (no load transfer, friction tires, 0.3° peak slip). "
             "The 9.125 m four-wheel loss derivation is in docs/physics-cornering.md.", ""]
            + table(["case", "closed form", "lapsim", "error"], rows))


@section("Closed forms: point-mass lap solver")
def closed_qss():
    from lapsim.solvers.qss import ConstantGGV, solve_qss
    from lapsim.track import load_track, track_from_dict

    rows = []
    radius, mu = 60.0, 1.2
    c = track_from_dict({"kind": "closed", "mesh": 0.5,
                         "segment": [{"type": "arc", "radius": radius, "angle_deg": 360.0, "direction": "left"}]},
                        "circle60.toml")
    t = solve_qss(c, ConstantGGV(mu)).time
    ref = 2 * math.pi * radius / math.sqrt(mu * G * radius)
    rows.append(("R = 60 m circle, μ = 1.2: 2πR/√(μgR)", f"{ref:.5f} s", f"{t:.5f} s", err_pct(t, ref)))
    t = solve_qss(load_track("circle15"), ConstantGGV(1.0)).time
    ref = 2 * math.pi * 15 / math.sqrt(G * 15)
    rows.append(("circle15, μ = 1", f"{ref:.5f} s", f"{t:.5f} s", err_pct(t, ref)))
    l1, rr, l2, mu, a = 60.0, 5.0, 60.0, 1.4, 0.8 * G
    b = mu * G
    c = track_from_dict({"kind": "open", "mesh": 0.1, "segment": [
        {"type": "straight", "length": l1}, {"type": "arc", "radius": rr, "angle_deg": 180.0, "direction": "left"},
        {"type": "straight", "length": l2}]}, "shs.toml")
    t = solve_qss(c, ConstantGGV(mu, ax_drive=a)).time
    vh = math.sqrt(mu * G * rr)
    vp = math.sqrt((l1 + vh * vh / (2 * b)) / (1 / (2 * a) + 1 / (2 * b)))
    ref = vp / a + (vp - vh) / b + math.pi * rr / vh + (math.sqrt(vh * vh + 2 * a * l2) - vh) / a
    rows.append(("straight 60 m – hairpin R 5 m – straight 60 m, drive 0.8 g, μ 1.4 (hand integration)",
                 f"{ref:.5f} s", f"{t:.5f} s", err_pct(t, ref)))
    return table(["case", "closed form", "lapsim", "error"], rows)


@section("Mesh convergence")
def mesh_convergence():
    from lapsim.solvers.qss import ConstantGGV, solve_qss
    from lapsim.track import load_track

    meshes = [1.0, 0.5, 0.25, 0.1]
    rows = []
    fig, axes = new_fig()
    ax = axes[0, 0]
    ggvs = [("μ = 1.5", ConstantGGV(1.5))]
    try:
        from lapsim.config.loader import load_car
        from lapsim.solvers.ggv import car_ggv

        ggvs.append(("fst05e GGV", car_ggv(load_car("fst05e"))))
    except ImportError:
        pass
    k = 0
    for name in ("autocross", "endurance", "conemap-example", "endurance-centreline"):
        for label, ggv in ggvs:
            times = [solve_qss(load_track(name, mesh=h), ggv).time for h in meshes]
            ref = times[-1]
            rows.append((name, label, *[f"{t:.4f}" for t in times],
                         f"{(times[1] / ref - 1) * 100:+.3f} %"))
            errs = [abs(t / ref - 1) for t in times[:-1]]
            ax.loglog(meshes[:-1], np.maximum(errs, 1e-9), "o-", label=f"{name}, {label}")
            k += 1
    ax.set_xlabel("mesh spacing [m]")
    ax.set_ylabel("|t(h)/t(0.1 m) − 1| [-]")
    ax.legend(fontsize=6)
    ax.set_title("Lap time vs mesh (reference 0.1 m)", loc="left")
    save(fig, "mesh")
    return (["Point-mass QSS lap time on the bundled tracks at four mesh spacings, with a constant friction circle "
             "and with the fst05e GGV (lapsim.solvers.ggv). Target: 0.5 m within 0.2 % of 0.1 m.", ""]
            + table(["track", "envelope", *[f"t at {h} m [s]" for h in meshes], "0.5 m vs 0.1 m"], rows)
            + [""] + img("mesh", "mesh convergence"))


# ==============================================================================================================
# Seeds
# ==============================================================================================================

@section("Seed 000 (FST 05e, cars/fst05e.toml)")
def seed000():
    from lapsim.config.loader import load_car
    from lapsim.events.acceleration import solve
    from lapsim.track import AccelerationTrack

    car = load_car("fst05e")
    res = solve(car, AccelerationTrack("from rest", 75.0, 0.0), {})
    s = res.summary
    rows = [("75 m from rest (staging 0)", "4.073 s", f"{s['time_s']:.4f} s", err_pct(s["time_s"], 4.073),
             "**tuned** (`tires.lambda_mu_x`)"),
            ("0–100 km/h", "2.94 s", f"{s['time_0_100_s']:.3f} s", err_pct(s["time_0_100_s"], 2.94), "prediction")]
    from lapsim.solvers.steady_state import limit_on_radius

    R = 12.5 ** 2 / (1.796 * G)
    lim = limit_on_radius(car, np.array([R]), np.array([1.0]))
    ay = abs(float(lim.ay[0])) / G
    rows.append((f"steady cornering, R = v²/ay = {R:.2f} m", "1.796 g at 45 km/h",
                 f"{ay:.3f} g at {float(lim.v[0]) * 3.6:.2f} km/h", err_pct(ay, 1.796),
                 "**tuned** (`tires.lambda_mu_y`)"))
    try:
        from lapsim.events import run_event

        sk = run_event("skidpad", car).summary
        rows.append(("skid pad event, R = 9.125 m (FS)", "4.722 s (one transient circle)",
                     f"{sk['time_s']:.3f} s, {sk['ay_g']:.3f} g, {sk['speed_mps'] * 3.6:.1f} km/h", "—",
                     "prediction; steady state, not the same procedure"))
    except Exception as err:  # pragma: no cover
        rows.append(("skid pad event", "", f"failed: {err}", "", ""))
    tr = res.trace
    fig, axes = new_fig(1, 2, figsize=(10.0, 3.8))
    axes[0, 0].plot(tr["t_s"], tr["v_mps"] * 3.6)
    axes[0, 0].axhline(100, color="k", lw=0.6, ls=":")
    axes[0, 0].axvline(2.94, color="#d1495b", ls="--", lw=0.9, label="seed 000: 0–100 in 2.94 s")
    axes[0, 0].axvline(s["time_0_100_s"], color="#1f5fa8", ls="--", lw=0.9, label="lapsim")
    axes[0, 0].legend(fontsize=7)
    axes[0, 0].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("speed [km/h]")
    axes[0, 1].plot(tr["s_m"], tr["t_s"])
    axes[0, 1].plot([75.0], [4.073], "*", color="#d1495b", ms=10, label="seed 000: 4.073 s")
    axes[0, 1].legend(fontsize=7)
    axes[0, 1].set_xlabel("distance [m]")
    axes[0, 1].set_ylabel("time [s]")
    save(fig, "seed000")
    return table(["quantity", "seed 000", "lapsim", "difference", "status"], rows) + [""] + img("seed000", "seed 000")


def _combustion(**set_):
    from lapsim.config.loader import load_car

    return load_car("fsae-combustion", [f"{k}={v}" for k, v in set_.items()])


@section("Seed 001: Milliken moment diagram on R = 10 m (cars/fsae-combustion.toml)")
def seed001_trim():
    mmd_mod = need("lapsim.solvers.mmd")
    beta, steer = np.linspace(-8, 8, 17), np.linspace(-4, 20, 25)
    rows, rows_d = [], []
    res = {}
    for rear, ref in ((53, (1.62, 0.01, 1.60)), (30, (1.61, -0.03, 1.55))):
        ff = round(1 - rear / 100, 2)
        car = _combustion(**{"mass.front_fraction": ff})
        f = mmd_mod.mmd(car, radius=10.0, beta_deg=beta, delta_deg=steer, free_rolling=True).summary
        d = mmd_mod.mmd(car, radius=10.0, beta_deg=beta, delta_deg=steer).summary
        res[rear] = f
        rows.append((f"{rear} % rear", f"{ref[0]:.2f} g / {f['ay_max_g']:.3f} g ({err_pct(f['ay_max_g'], ref[0])})",
                     f"{ref[1]:+.2f} / {f['cn_at_ay_max']:+.3f}",
                     f"{ref[2]:.2f} g / {f['ay_trim_g']:.3f} g ({err_pct(f['ay_trim_g'], ref[2])})",
                     f"{f['ax_at_ay_max_g']:+.3f} g"))
        br = d.get("ay_cn0_branch_g")
        rows_d.append((f"{rear} % rear", f"{d['ay_max_g']:.3f} g", f"{d['cn_at_ay_max']:+.3f}",
                       f"{d['ay_trim_g']:.3f} g", "—" if br is None else f"{br:.3f} g"))
    order = (res[30]["cn_at_ay_max"] < res[53]["cn_at_ay_max"] and res[30]["ay_trim_g"] < res[53]["ay_trim_g"])
    return (["Free-rolling MMD (`lapsim mmd fsae-combustion --radius 10 --free-rolling`): all wheels at κ = 0, no "
             "drive, the along-path force imbalance reported (`ax_g`), not balanced — the classic Milliken "
             "construction of the paper's bicycle-plus-roll model. Grid β −8…8°, δ −4…20°, 1° steps. Nothing in the "
             "car file is tuned to these figures (the re-estimates of its balance that were tried could not make the "
             "four-wheel car neutral, see docs/physics-cornering.md): all values are predictions.", ""]
            + table(["weight", "max Ay seed / lapsim", "Cn at max Ay seed / lapsim", "Ay at Cn = 0 seed / lapsim",
                     "ax at max Ay (free rolling)"], rows)
            + ["", f"Ordering (30 % rear more understeering, lower trimmed Ay): **{'agrees' if order else 'DISAGREES'}**.",
               "", "Driven (rear-wheel drive with the limited-slip differential, constant speed balanced by the drive): "
               "`ay_trim_g` from the trim solver's `limit_on_radius`, and the maximum Ay along the Cn = 0 line solved "
               "exactly on a 0.05° steer grid (an independent check; the limit search once stopped early on a false "
               "Newton failure, fixed: docs/physics-cornering.md, limit-search defect).", ""]
            + table(["weight", "max Ay", "Cn at max Ay", "trim solver Ay", "Cn = 0 branch Ay"], rows_d))


@section("Seed 001: acceleration batch trends")
def seed001_accel():
    from lapsim.events.acceleration import solve_batch
    from lapsim.track import AccelerationTrack

    fs = AccelerationTrack("fs", 75.0, 0.3)
    studies = [("powertrain.final_drive", [2.0, 2.4, 2.7, 3.0, 3.4, 3.9, 4.4], "final drive [-]", "fig. 5: interior optimum"),
               ("geometry.wheelbase", [1.3, 1.4, 1.5, 1.6, 1.7, 1.8], "wheelbase [m]", "fig. 17: shorter is faster"),
               ("mass.front_fraction", [0.30, 0.35, 0.40, 0.45, 0.50, 0.55, 0.60, 0.65], "rear weight [%]",
                "fig. 18: more rear weight is faster, diminishing returns")]
    base = _combustion()
    fig, axes = new_fig(1, 3, figsize=(12.0, 3.8))
    rows = []
    for j, (key, values, xlabel, expect) in enumerate(studies):
        t = np.array([r.summary["time_s"] for r in solve_batch([_combustion(**{key: v}) for v in values], fs, {})])
        x = np.array(values) if key != "mass.front_fraction" else (1 - np.array(values)) * 100
        a = axes[0, j]
        a.plot(x, t, "o-")
        bv = _param(base, key)
        if bv is not None:
            a.axvline(bv if key != "mass.front_fraction" else (1 - bv) * 100, color="k", ls="--", lw=0.8,
                      label="base car")
            a.legend(fontsize=7)
        a.set_xlabel(xlabel)
        a.set_ylabel("acceleration time, 75 m [s]")
        i = int(np.argmin(t))
        if key == "powertrain.final_drive":
            ok = 0 < i < len(t) - 1
            seen = f"minimum {t[i]:.3f} s at {values[i]}; {t[0]:.3f} s at {values[0]}, {t[-1]:.3f} s at {values[-1]}"
        elif key == "geometry.wheelbase":
            ok = bool(np.all(np.diff(t) > 0))
            seen = f"{t[0]:.3f} s at {values[0]} m … {t[-1]:.3f} s at {values[-1]} m"
        else:
            d = np.diff(t[::-1])      # with increasing rear weight
            ok = bool(np.all(d < 0))
            seen = f"{t[-1]:.3f} s at 35 % rear … {t[0]:.3f} s at 70 % rear"
        rows.append((f"`{key}`", expect, seen, "agrees" if ok else "**DISAGREES**"))
    save(fig, "seed001-accel")
    return (["Everything else in the car file held fixed; FS staging 0.3 m; `lapsim.events.acceleration.solve_batch`.",
             ""] + table(["varied", "seed 001", "lapsim", "trend"], rows) + [""] + img("seed001-accel", "trends"))


@section("Seed 001: 15 m circle vs rear weight and chassis stiffness")
def seed001_circle():
    from lapsim.solvers.steady_state import limit_on_radius

    R = 15.0
    ffs = [0.70, 0.65, 0.60, 0.55, 0.50, 0.45, 0.40, 0.35]
    ks = [5e3, 1e4, 2e4, 5e4, 1e5, 3e5, 1e6]

    from lapsim.solvers.mmd import mmd

    def lap(car):
        r = limit_on_radius(car, np.array([R]), np.array([1.0]))
        lim = np.asarray(r.limit).ravel()[0] if getattr(r, "limit", None) is not None else ""
        br = mmd(car, radius=R, beta_deg=np.linspace(-6, 6, 13), delta_deg=np.linspace(0, 24, 25)).summary
        b = br.get("ay_cn0_branch_g", float("nan"))
        return abs(float(r.ay[0])) / G, 2 * math.pi * R / float(r.v[0]), str(lim), b, 2 * math.pi * R / math.sqrt(b * G * R)

    w = [lap(_combustion(**{"mass.front_fraction": f})) for f in ffs]
    k = [lap(_combustion(**{"suspension.chassis_torsional_stiffness": kc})) for kc in ks]
    rigid = lap(_combustion())
    fig, axes = new_fig(1, 2, figsize=(10.0, 3.8))
    axes[0, 0].plot((1 - np.array(ffs)) * 100, [a[0] for a in w], "o-")
    axes[0, 0].set_xlabel("rear weight [%]")
    axes[0, 0].set_ylabel("steady Ay on R = 15 m [g]")
    axes[0, 1].semilogx(ks, [a[0] for a in k], "o-", label="finite chassis stiffness")
    axes[0, 1].axhline(rigid[0], color="k", ls="--", lw=0.8, label="car file (rigid if absent)")
    axes[0, 1].legend(fontsize=7)
    axes[0, 1].set_xlabel("chassis torsional stiffness [N·m/rad]")
    axes[0, 1].set_ylabel("steady Ay on R = 15 m [g]")
    save(fig, "seed001-circle")
    rows = [(f"{(1 - f) * 100:.0f} % rear", f"{a:.3f} g", f"{t:.3f} s", lim, f"{b:.3f} g", f"{tb:.3f} s")
            for f, (a, t, lim, b, tb) in zip(ffs, w)]
    rows2 = [(f"{kc:.0e}", f"{a:.3f} g", f"{t:.3f} s", lim, f"{b:.3f} g", f"{tb:.3f} s")
             for kc, (a, t, lim, b, tb) in zip(ks, k)]
    gap = [abs(a[0] - rigid[0]) for a in k]
    mono = all(b <= a + 1e-4 for a, b in zip(gap, gap[1:]))
    direction = "softer chassis → higher Ay" if k[0][0] > rigid[0] else "softer chassis → lower Ay"
    return (["Limit speed on the 15 m circle (`limit_on_radius`), lap time 2πR/v. Chassis stiffness enters the "
             "lateral load transfer in series with the suspensions (seed 001 eq. 3–4).", ""]
            + ["The last two columns are the maximum Ay along the driven Cn = 0 line solved exactly on a 0.05° steer "
               "grid (`lapsim.solvers.mmd`, `ay_cn0_branch_g`) and its lap: an independent check of the trim solver's "
               "limit search (which once stopped early on false Newton failures; fixed, docs/physics-cornering.md). A branch "
               "value far below the search (30–35 % rear) means the grid's Cn = 0 crossing lies on a lower branch.", ""]
            + table(["rear weight", "Ay", "lap", "limit", "Cn = 0 branch Ay", "branch lap"], rows) + [""]
            + table(["chassis stiffness [N·m/rad]", "Ay", "lap", "limit", "Cn = 0 branch Ay", "branch lap"], rows2)
            + ["", f"Stiffer chassis → Ay converges monotonically to the rigid-chassis value {rigid[0]:.3f} g (the car file's 1.7e5 N·m/rad): "
               f"**{'yes' if mono else 'no'}** ({direction} on this car: the chassis compliance moves lateral load "
               "transfer between the axles: the front axle is the roll-stiffer one, 22.5 vs 19.5 kN·m/rad, so a stiffer chassis "
               "shares the sprung roll moment by roll stiffness and moves load transfer onto the front — the axle "
               "that limits this understeering car; a soft chassis lets each axle react its own roll moment, "
               "moving transfer to the rear. The seed's 'stiffer is faster' needs the limiting axle to be the "
               "roll-softer one). These are lapsim predictions for the estimated car; the seed's "
               "figures are trends of its own car, so only directions are comparable.", ""]
            + img("seed001-circle", "15 m circle"))


@section("Seed 002 orderings (cars/losi-5t.toml)")
def seed002():
    hmod = need("lapsim.solvers.handling")
    from lapsim.config.loader import load_car

    v = 8.33
    cases = {"base": [], "front spring ×2 (3634 N/m)": ["suspension.spring_rate_front=3634"],
             "no anti-roll bars": ["suspension.arb_rate_front=0", "suspension.arb_rate_rear=0"]}
    out = {k: hmod.handling(load_car("losi-5t", o), speed=v, n=10).summary for k, o in cases.items()}
    rows = [(k, f"{s['understeer_gradient_deg_per_g']:.3f}", f"{s['roll_gradient_deg_per_g']:.3f}",
             f"{s['ay_max_g']:.3f}") for k, s in out.items()]
    b, st, na = out["base"], out["front spring ×2 (3634 N/m)"], out["no anti-roll bars"]
    checks = [("stiffer front spring: more understeer", st["understeer_gradient_deg_per_g"] >
               b["understeer_gradient_deg_per_g"]),
              ("stiffer front spring: lower max Ay", st["ay_max_g"] < b["ay_max_g"]),
              ("no ARB: more roll (seed: 'almost double')",
               na["roll_gradient_deg_per_g"] > b["roll_gradient_deg_per_g"])]
    ratio = na["roll_gradient_deg_per_g"] / b["roll_gradient_deg_per_g"]
    return (["Seed 002 publishes orderings, no numbers. Handling diagram at 30 km/h.", ""]
            + table(["configuration", "understeer gradient [deg/g]", "roll gradient [deg/g]", "max Ay [g]"], rows)
            + [""] + table(["ordering", "lapsim"], [(c, "agrees" if ok else "**DISAGREES**") for c, ok in checks])
            + ["", f"Roll with no bars / with the car file's estimated bars: ×{ratio:.2f} (the bar rate is not "
               "published; ×2 needs bars as stiff as the springs in roll)."])


@section("Lap events (fst05e)")
def lap_events():
    from lapsim.config.loader import load_car
    from lapsim.events import event_module, run_event
    from lapsim.errors import InputError

    rows = []
    car = load_car("fst05e")
    for ev in ("autocross", "endurance"):
        try:
            event_module(ev)
        except InputError:
            rows.append((ev, "not available in this version"))
            continue
        s = run_event(ev, car).summary
        rows.append((ev, f"{s['time_s']:.3f} s"))
    return (["No seed publishes a lap time for these tracks; listed as predictions for reference.", ""]
            + table(["event", "lapsim"], rows))


@section("Racing lines on the bundled tracks (fst05e)")
def racing_lines():
    """Issue 21: on every bundled open/closed track the min-time line (optimal control) is no slower than the
    min-curvature line, and the QSS re-run on it gives the OCP's own time within 0.1 %."""
    need("casadi")
    from lapsim.config.loader import load_car
    from lapsim.events.lap import solve_circuit
    from lapsim.solvers.ggv import car_ggv
    from lapsim.track import load_track

    car = load_car("fst05e")
    ggv = car_ggv(car)
    rows, bad = [], []
    files = sorted(p for p in (ROOT / "tracks").iterdir() if p.suffix in (".toml", ".yaml", ".csv"))
    for path in files:
        track = load_track(path)
        if type(track).__name__ != "Circuit" or not np.all(np.isfinite(track.width_left)):
            continue   # acceleration and skid-pad files, and a track without widths, have no racing line
        times = {}
        for kind in ("centreline", "min-curvature", "min-time"):
            c0 = time.process_time()
            res = solve_circuit(car, track, "lap", line=kind, ggv=ggv)
            times[kind] = res.summary["time_s"]
        cpu = time.process_time() - c0
        info = res.track["line"]
        ok = times["min-time"] <= times["min-curvature"] and abs(info["consistency_percent"]) < 0.1
        if not ok:
            bad.append(path.name)
        rows.append((f"`{path.name}`", f"{track.length:.0f} m", "closed" if track.closed else "open",
                     f"{times['centreline']:.3f} s", f"{times['min-curvature']:.3f} s", f"{times['min-time']:.3f} s",
                     f"{100 * (times['min-time'] / times['min-curvature'] - 1):+.2f} %",
                     f"{info['consistency_percent']:+.4f} %", info["solver_iterations"], f"{cpu:.1f} s",
                     "yes" if ok else "**NO**"))
    if bad:
        raise AssertionError(f"min-time slower than min-curvature, or QSS and OCP apart by >= 0.1 %: {bad}")
    return (["Lap (standing start on open tracks, flying lap on closed ones) on each bundled track file with widths, "
             "0.5 m mesh, margin 0.2 m: the min-time line must be no slower than the min-curvature line and its "
             "QSS time within 0.1 % of the OCP's own (`consistency`, flying lap).  CPU: the min-time run (warm "
             "start, OCP, QSS), this process.", ""]
            + table(["track", "length", "kind", "centreline", "min-curvature", "min-time", "vs min-curvature",
                     "QSS − OCP", "IPOPT iterations", "CPU", "ok"], rows))


# ==============================================================================================================

def main() -> int:
    from lapsim import __version__

    IMG.mkdir(parents=True, exist_ok=True)
    lines = ["# Validation", "",
             "Generated by `make validate` (`validation/run.py`); do not edit by hand — every number and figure "
             f"below is recomputed by the script through the library (lapsim {__version__}).", "",
             "Tuned parameters are listed first and separately; everything else is a prediction or a closed-form "
             "check. Differences are lapsim relative to the reference.", ""]
    for title, fn in SECTIONS:
        t0 = time.perf_counter()
        try:
            body = fn()
            status = "ok"
        except NotAvailable as err:
            body = [f"*Not available in this version* ({err})."]
            status = "not available in this version"
        except Exception as err:
            body = [f"*Failed*: `{type(err).__name__}: {err}`"]
            status = "FAILED"
            FAILED.append(title)
            traceback.print_exc()
        print(f"{title}: {status} ({time.perf_counter() - t0:.1f} s)", file=sys.stderr)
        lines += [f"## {title}", ""] + list(body) + [""]
    from lapsim.results.io import atomic_write

    text = "\n".join(lines).rstrip() + "\n"
    atomic_write(DOCS / "validation.md", lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
    print(f"wrote {DOCS / 'validation.md'}", file=sys.stderr)
    return 1 if FAILED else 0


if __name__ == "__main__":
    sys.exit(main())
