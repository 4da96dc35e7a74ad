"""The car-file schema: every key, its type, unit, default and allowed range.

This table is the single source of truth for the car file.  The loader validates against it, the
dataclasses in :mod:`lapsim.vehicle.car` are built from it, and ``docs/car-file.md`` documents it (a test
checks that every key here is documented there).

``REQUIRED`` marks keys without a default.  ``None`` as a default means "absent", whose meaning each key's
doc states (for example "absent = rigid" or "absent = unlimited").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from lapsim.constants import ENERGY_STRATEGIES

REQUIRED = object()


@dataclass(frozen=True)
class Key:
    """One car-file key.

    kind: "float", "int", "bool", "str", "path", "float_list", "float_table" (an array of equal-length arrays of
    numbers), "choice" or "point" (three finite numbers).
    lo/hi: inclusive bounds; lo_open/hi_open make them exclusive.
    """

    kind: str
    default: Any = REQUIRED
    unit: str = ""
    doc: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = ()

    def range_text(self) -> str:
        """Human description of the allowed values."""
        if self.kind == "choice":
            return " | ".join(f'"{c}"' for c in self.choices)
        if self.kind == "bool":
            return "true | false"
        if self.lo is None and self.hi is None:
            return {"float_list": "array of numbers", "float_table": "array of arrays of numbers", "str": "text",
                    "path": "file path",
                    "point": "[x, y, z]"}.get(self.kind, "any number")
        lo = "" if self.lo is None else f"{self.lo:g} {'<' if self.lo_open else '≤'} "
        hi = "" if self.hi is None else f" {'<' if self.hi_open else '≤'} {self.hi:g}"
        return f"{lo}x{hi}"


def F(default=REQUIRED, unit="", doc="", lo=None, hi=None, lo_open=False, hi_open=False):
    return Key("float", default, unit, doc, lo, hi, lo_open, hi_open)


def C(default, choices, doc=""):
    return Key("choice", default, "", doc, choices=tuple(choices))


def P(doc, default=REQUIRED):
    """A hardpoint: [x, y, z] in mm, vehicle axes (ISO 8855)."""
    return Key("point", default, "mm", doc)


class OptionalTable(dict):
    """A sub-table that stays absent when the file does not give it (the validator fills no defaults into it, so
    a car without it resolves to the same parameters, and the same sha256, as before the table existed)."""


#: [suspension.front.hardpoints] / [suspension.rear.hardpoints]: the left corner of a double wishbone with a push-
#: or pull-rod, bellcrank and tie rod (lapsim.vehicle.kinematics, docs/kinematics.md).
_HARDPOINT_KEYS: dict[str, Key] = {
    "lower_front": P("Lower wishbone, front inboard pivot (on the chassis). All points: the LEFT corner, [x, y, z] "
                     "in mm, vehicle axes (ISO 8855: x forward, y left, z up), z = 0 the ground and the car at "
                     "static ride height, y = 0 the car's centre plane; the right corner is the mirror image."),
    "lower_rear": P("Lower wishbone, rear inboard pivot (on the chassis)."),
    "lower_outer": P("Lower ball joint (lower wishbone to upright)."),
    "upper_front": P("Upper wishbone, front inboard pivot (on the chassis)."),
    "upper_rear": P("Upper wishbone, rear inboard pivot (on the chassis)."),
    "upper_outer": P("Upper ball joint (upper wishbone to upright)."),
    "tie_rod_inner": P("Tie rod inner end: on the steering rack (front; it moves with the rack along y) or on the "
                       "chassis (a rear toe link)."),
    "tie_rod_outer": P("Tie rod outer end (on the upright's steering arm)."),
    "wheel_center": P("Wheel centre (on the spin axis, in the wheel's mid-plane); its height is the loaded radius. "
                      "The spin axis at static is set by camber_<axle>_deg and toe_<axle>_deg."),
    "rod_on": C("lower", ("lower", "upper", "upright"), 'The member that carries the push/pull rod\'s outer end: '
                '"lower" wishbone (a pushrod, usually), "upper" wishbone (a pullrod, usually) or the "upright".'),
    "rod_outer": P("Push/pull rod outer end (on the member rod_on names)."),
    "rod_inner": P("Push/pull rod inner end (on the bellcrank)."),
    "bellcrank_pivot": P("A point on the bellcrank's pivot axis (on the chassis)."),
    "bellcrank_axis": P("A second point on the bellcrank's pivot axis (any distance from bellcrank_pivot)."),
    "spring_bellcrank": P("Spring/damper end on the bellcrank."),
    "spring_chassis": P("Spring/damper end on the chassis."),
    "arb_bellcrank": P("Anti-roll-bar drop link's end on the bellcrank; with arb_arm (both or neither); absent = "
                       "the ARB motion ratio is not derived.", None),
    "arb_arm": P("Drop link's end on the anti-roll-bar arm (its static position).", None),
}


_TIRE_KEYS: dict[str, Key] = {
    "model": C("magic_formula", ("magic_formula", "friction", "fiala", "linear"), "Tire model (docs/tires.md; "
               "\"linear\": Fy = cornering_stiffness·α, Fx = longitudinal_stiffness·κ, docs/physics-transient.md)."),
    "tir": Key("path", None, "", "PAC2002 / MF 5.2 .tir file, relative to the car file, or the bare name "
               "(no directory, no suffix) of a bundled tire (\"fsae_10in_generic\"); required for model = "
               "\"magic_formula\"."),
    "radius": F(None, "m", "Effective rolling radius (torque ↔ force, wheel speed); absent = the .tir's "
                "UNLOADED_RADIUS (required for the other models).", lo=0.05, hi=1.0),
    "rolling_resistance": F(0.015, "-", "Rolling-resistance coefficient: resisting force = coefficient × Fz.",
                            lo=0.0, hi=0.2),
    "wheel_inertia": F(0.0, "kg·m²", "Spin inertia of one wheel (tire, rim, hub, rotor); 0 = massless.",
                       lo=0.0, hi=10.0),
    "vertical_stiffness": F(None, "N/m", "Tire vertical stiffness, in series with the suspension in roll and "
                            "ride; absent = the .tir's VERTICAL_STIFFNESS (magic_formula), else a rigid tire.", lo=0.0, lo_open=True),
    "relaxation_length": F(None, "m", "Lateral relaxation length σ_α of the transient model's slip lag "
                           "dα'/dt = (V/σ_α)(α − α'); absent = the .tir's PTY1/PTY2 (load-dependent, PAC2002) when "
                           "it has them, else 0; 0 = no lag (the slip follows the steer at once). Steady states "
                           "are unchanged (docs/physics-transient.md).", lo=0.0, hi=5.0),
    "relaxation_length_x": F(None, "m", "Longitudinal relaxation length σ_κ (slip-ratio lag, as "
                             "relaxation_length); absent = the .tir's PTX1–PTX3 when it has them, else 0.",
                             lo=0.0, hi=5.0),
    "vertical_damping": F(None, "N·s/m", "Tire vertical damping (the transient model's vertical model); absent = "
                          "the .tir's VERTICAL_DAMPING (magic_formula), else 0.", lo=0.0),
    "lambda_mu_x": F(1.0, "-", "Magic Formula LMUX scaling of the longitudinal friction (road/tire-temperature "
                     "correction of TTC-style data).", lo=0.0, lo_open=True, hi=3.0),
    "lambda_mu_y": F(1.0, "-", "Magic Formula LMUY scaling of the lateral friction.", lo=0.0, lo_open=True, hi=3.0),
    "mu_x": F(None, "-", "friction model: peak longitudinal friction coefficient at reference_load.",
              lo=0.0, lo_open=True, hi=4.0),
    "mu_y": F(None, "-", "friction model: peak lateral friction coefficient at reference_load.",
              lo=0.0, lo_open=True, hi=4.0),
    "load_sensitivity": F(0.0, "1/N", "friction model: dμ/dFz about reference_load (negative = μ falls with "
                          "load); the peak force μ·Fz is limited so it never decreases with load.", lo=-0.01, hi=0.0),
    "reference_load": F(1000.0, "N", "friction model: load at which mu_x, mu_y apply.", lo=0.0, lo_open=True),
    "peak_slip_angle_deg": F(8.0, "deg", "friction model: slip angle at which the side force reaches μ·Fz.",
                             lo=0.0, lo_open=True, hi=30.0),
    "peak_slip_ratio": F(0.12, "-", "friction model: slip ratio at which the longitudinal force reaches μ·Fz.",
                         lo=0.0, lo_open=True, hi=1.0),
    "cornering_stiffness": F(None, "N/rad", "fiala and linear models: cornering stiffness.", lo=0.0, lo_open=True),
    "longitudinal_stiffness": F(None, "N", "fiala and linear models: longitudinal slip stiffness.", lo=0.0,
                                lo_open=True),
    "mu_static": F(None, "-", "fiala model: static (peak) friction coefficient.", lo=0.0, lo_open=True, hi=4.0),
    "mu_sliding": F(None, "-", "fiala model: sliding friction coefficient; absent = mu_static.", lo=0.0, lo_open=True, hi=4.0),
}

#: table -> key -> Key.  Nested dicts are tables; "tires.front"/"tires.rear" repeat the tire keys.
SCHEMA: dict[str, Any] = {
    "name": Key("str", REQUIRED, "", "Car name, used in output file names and metadata."),
    "description": Key("str", "", "", "Free text: what the car is, where its numbers come from."),
    "mass": {
        "total": F(REQUIRED, "kg", "Total mass with driver.", lo=0.0, lo_open=True, hi=2000.0),
        "front_fraction": F(REQUIRED, "-", "Static share of the weight on the front axle.", lo=0.0, hi=1.0,
                            lo_open=True, hi_open=True),
        "left_fraction": F(0.5, "-", "Static share of the weight on the left wheels (corner-weight asymmetry); "
                           "applied to both axles.", lo=0.0, hi=1.0, lo_open=True, hi_open=True),
        "cg_height": F(REQUIRED, "m", "Height of the whole car's centre of gravity above the ground.",
                       lo=0.0, lo_open=True, hi=2.0),
        "yaw_inertia": F(None, "kg·m²", "Yaw moment of inertia about the CG (transient model); absent = "
                         "estimated as m·(a·b) (a uniform-rod approximation).", lo=0.0, lo_open=True),
        "roll_inertia": F(None, "kg·m²", "Roll moment of inertia of the sprung mass about the roll axis (the "
                          "transient model's vertical model; required when dampers are given).", lo=0.0,
                          lo_open=True),
        "pitch_inertia": F(None, "kg·m²", "Pitch moment of inertia of the sprung mass about its CG (the vertical "
                           "model's pitch degree of freedom; required when dampers are given).", lo=0.0,
                           lo_open=True),
        "unsprung_front": F(0.0, "kg", "Unsprung mass per front corner.", lo=0.0),
        "unsprung_rear": F(0.0, "kg", "Unsprung mass per rear corner.", lo=0.0),
        "unsprung_cg_height": F(None, "m", "CG height of the unsprung masses; absent = tires.radius (wheel "
                                "centre).", lo=0.0, hi=1.0),
    },
    "geometry": {
        "wheelbase": F(REQUIRED, "m", "Wheelbase l.", lo=0.3, hi=5.0),
        "track_front": F(REQUIRED, "m", "Front track width.", lo=0.2, hi=3.0),
        "track_rear": F(REQUIRED, "m", "Rear track width.", lo=0.2, hi=3.0),
    },
    "aero": {
        "cl_a": F(0.0, "m²", "Lift coefficient × area; positive = downforce. Downforce = ½ρ·cl_a·v².", lo=-5.0,
                  hi=20.0),
        "cd_a": F(0.0, "m²", "Drag coefficient × area. Drag = ½ρ·cd_a·v².", lo=0.0, hi=20.0),
        "balance_front": F(0.5, "-", "Share of the downforce on the front axle (speed-independent).", lo=-0.5,
                           hi=1.5),
        "drag_height": F(None, "m", "Height above the ground at which drag acts; absent = mass.cg_height.",
                         lo=0.0, hi=3.0),
        "air_density": F(1.225, "kg/m³", "Air density ρ.", lo=0.5, hi=1.6),
    },
    "suspension": {
        "roll_stiffness_front": F(None, "N·m/rad", "Front axle roll stiffness (springs + anti-roll bar, at the "
                                  "axle). Give either this or spring_rate_front/motion_ratio_front.", lo=0.0,
                                  lo_open=True),
        "roll_stiffness_rear": F(None, "N·m/rad", "Rear axle roll stiffness; see roll_stiffness_front.", lo=0.0,
                                 lo_open=True),
        "spring_rate_front": F(None, "N/m", "Front spring rate (at the spring); wheel rate = rate × motion "
                               "ratio² (seed 000 eq. 3.2–3.3).", lo=0.0, lo_open=True),
        "spring_rate_rear": F(None, "N/m", "Rear spring rate (at the spring).", lo=0.0, lo_open=True),
        "motion_ratio_front": F(None, "-", "Front spring travel / wheel travel; derived from "
                               "[suspension.front.hardpoints] when given (docs/kinematics.md; then not typed).", lo=0.0,
                               lo_open=True, hi=5.0),
        "motion_ratio_rear": F(None, "-", "Rear spring travel / wheel travel; derived from "
                              "[suspension.rear.hardpoints] when given.", lo=0.0, lo_open=True, hi=5.0),
        "arb_rate_front": F(0.0, "N/m", "Front anti-roll bar linear rate at its arm ends (k_ARB = K_φARB / "
                            "L_arm², seed 000 eq. 3.4); 0 = no bar.", lo=0.0),
        "arb_rate_rear": F(0.0, "N/m", "Rear anti-roll bar linear rate at its arm ends.", lo=0.0),
        "arb_motion_ratio_front": F(None, "-", "Front bar-arm travel / wheel travel (seed 000 eq. 3.5); absent "
                                    "= motion_ratio_front; derived from [suspension.front.hardpoints] when they give "
                                    "arb_bellcrank/arb_arm.", lo=0.0, lo_open=True, hi=5.0),
        "arb_motion_ratio_rear": F(None, "-", "Rear bar-arm travel / wheel travel; absent = motion_ratio_rear; derived "
                                   "from [suspension.rear.hardpoints] when they give arb_bellcrank/arb_arm.",
                                   lo=0.0, lo_open=True, hi=5.0),
        "chassis_torsional_stiffness": F(None, "N·m/rad", "Chassis torsional stiffness between the axles, in "
                                         "series between front and rear suspension; absent = rigid.", lo=0.0,
                                         lo_open=True),
        "damper_rate_front": F(None, "N·s/m", "Front damper rate at the wheel (force per wheel-travel velocity; "
                               "linear low-speed, compression = rebound, seed 000 §4.4). Given with "
                               "damper_rate_rear, the transient events run the vertical model (body heave, pitch, "
                               "roll and the unsprung masses, docs/physics-transient.md); absent = quasi-static "
                               "loads.", lo=0.0),
        "damper_rate_rear": F(None, "N·s/m", "Rear damper rate at the wheel; see damper_rate_front.", lo=0.0),
        "roll_center_front": F(0.0, "m", "Front roll-centre height above the ground; derived from "
                              "[suspension.front.hardpoints] when given (at static ride; then not typed).",
                              lo=-0.5, hi=1.0),
        "roll_center_rear": F(0.0, "m", "Rear roll-centre height above the ground; derived from "
                             "[suspension.rear.hardpoints] when given.", lo=-0.5, hi=1.0),
        "camber_front_deg": F(0.0, "deg", "Static front camber; negative = top of the wheel towards the car "
                              "(both sides).", lo=-10.0, hi=10.0),
        "camber_rear_deg": F(0.0, "deg", "Static rear camber; negative = top of the wheel towards the car.",
                             lo=-10.0, hi=10.0),
        "toe_front_deg": F(0.0, "deg", "Static front toe per wheel; negative = toe-out.", lo=-5.0, hi=5.0),
        "toe_rear_deg": F(0.0, "deg", "Static rear toe per wheel; negative = toe-out.", lo=-5.0, hi=5.0),
        "roll_camber_front": F(0.0, "deg/deg", "Change of the front wheels' inclination to the ground per degree "
                               "of body roll; positive = the wheel leans further out of the turn (1 = the wheel "
                               "rolls with the body, 0 = stays at its static inclination); derived from "
                               "[suspension.front.hardpoints] when given (then not typed).", lo=-2.0, hi=2.0),
        "roll_camber_rear": F(0.0, "deg/deg", "As roll_camber_front, rear wheels ([suspension.rear.hardpoints]).",
                              lo=-2.0, hi=2.0),
        "front": OptionalTable(hardpoints=OptionalTable(_HARDPOINT_KEYS)),
        "rear": OptionalTable(hardpoints=OptionalTable(_HARDPOINT_KEYS)),
    },
    "tires": dict(_TIRE_KEYS, front=dict(_TIRE_KEYS), rear=dict(_TIRE_KEYS)),
    "powertrain": {
        "kind": C("electric", ("electric", "combustion"), "Electric: power_limit is drawn from the accumulator; "
                  "combustion: produced at the crank."),
        "drive": C("rear", ("rear", "front", "all"), "Driven axles."),
        "layout": C("central", ("central", "per_axle", "per_wheel"), "\"central\": one unit through "
                    "differentials; \"per_axle\": one unit per driven axle; \"per_wheel\": one motor per driven "
                    "wheel (seed 000)."),
        "motors": Key("int", 1, "-", "Total number of motors/engines; the torque curve is per motor.", lo=1,
                      hi=8),
        "rpm": Key("float_list", REQUIRED, "rpm", "Motor/engine speeds of the torque curve, strictly "
                   "increasing; the last is the rev limit."),
        "torque": Key("float_list", REQUIRED, "N·m", "Torque per motor/engine at each rpm (≥ 0)."),
        "gear_ratios": Key("float_list", [1.0], "-", "Gearbox ratios, first gear first (a single-speed "
                           "reduction is [ratio] or final_drive)."),
        "final_drive": F(1.0, "-", "Final-drive ratio (multiplies every gear).", lo=0.0, lo_open=True, hi=50.0),
        "efficiency": F(1.0, "-", "Drivetrain efficiency (motor shaft/crank to wheel).", lo=0.0, lo_open=True,
                        hi=1.0),
        "shift_time": F(0.0, "s", "Drive-force interruption per upshift (only with two or more gears).", lo=0.0, hi=2.0),
        "motor_inertia": F(0.0, "kg·m²", "Rotating inertia per motor/engine at its shaft.", lo=0.0, hi=10.0),
        "power_limit": F(None, "W", "Power drawn from the accumulator (electric; FS rules 80 kW) or produced at "
                         "the crank (combustion); absent = unlimited.", lo=0.0, lo_open=True),
        "differential": C("open", ("open", "locked", "limited_slip"), "Differential of a central/per-axle unit (not with layout = \"per_wheel\")."),
        "lsd_bias_ratio": F(None, "-", "Limited slip: torque bias ratio (high/low wheel torque); only with differential = "
                           "\"limited_slip\" (refused with another differential).", lo=1.0),
        "lsd_preload": F(0.0, "N·m", "Limited slip: preload torque; only with differential = \"limited_slip\".", lo=0.0),
        "torque_split_front": F(None, "-", "All-wheel drive: fixed share of drive torque on the front axle; "
                                "absent = ideal allocation between the axles; only with drive = \"all\".", lo=0.0, hi=1.0),
        "torque_vectoring": Key("bool", False, "-", "Free per-wheel torque allocation (default false: equal "
                                "torque on the wheels of an axle)."),
        "regen": Key("bool", False, "-", "Electric only: the motors recover braking energy (energy accounting)."),
        "regen_efficiency": F(None, "-", "Electric with regen: efficiency from the wheel back to the accumulator "
                              "(recovered energy = this × regenerative brake work); absent = efficiency, the drive "
                              "path's own (docs/physics-lap.md, \"Energy\").", lo=0.0, lo_open=True, hi=1.0),
        "energy_strategy": C(None, ENERGY_STRATEGIES, "Endurance with too little "
                             "energy (accumulator.capacity_kWh, fuel.capacity_L): how the car finishes on it "
                             "(docs/physics-energy.md); absent = the track file's energy_strategy, else "
                             "\"optimal\". lapsim run --energy-strategy overrides both."),
        "motor_efficiency_rpm": Key("float_list", None, "rpm", "Electric: motor speeds of the motor_efficiency map, "
                                    "strictly increasing (docs/physics-energy.md, \"Drive losses\"). Absent = no "
                                    "motor map: efficiency alone turns wheel power into accumulator power."),
        "motor_efficiency_torque": Key("float_list", None, "N·m", "Electric: shaft torques per motor of the "
                                       "motor_efficiency map (≥ 0, strictly increasing; regeneration reads it at "
                                       "|torque|)."),
        "motor_efficiency": Key("float_table", None, "-", "Electric: motor + inverter efficiency, one row per "
                                "motor_efficiency_rpm and one column per motor_efficiency_torque (0 < η ≤ 1; "
                                "bilinear, held at the edges). Given, efficiency is the shaft-to-wheel path only: "
                                "accumulator power = wheel power / (efficiency · η_motor) when driving, × "
                                "regen_efficiency · η_motor when regenerating, and power_limit (the power drawn) "
                                "caps the drive through the map (docs/physics-energy.md)."),
        "motor_heat_capacity_J_per_K": F(None, "J/K", "Electric with motor_efficiency: heat capacity m·c of one "
                                         "motor (lumped), heated by its share of the motor losses; with "
                                         "motor_cooling_W_per_K. Absent = no motor thermal model.", lo=0.0,
                                         lo_open=True),
        "motor_cooling_W_per_K": F(None, "W/K", "Heat transfer h·A of one motor to its coolant/ambient at "
                                   "motor_temp_ambient_C (0 = adiabatic).", lo=0.0),
        "motor_temp_ambient_C": F(None, "°C", "Coolant/ambient temperature of the motor model; absent = 25.",
                                  lo=-40.0, hi=150.0),
        "motor_temp_initial_C": F(None, "°C", "Motor temperature at the start of a run; absent = "
                                  "motor_temp_ambient_C.", lo=-40.0, hi=250.0),
        "motor_temp_max_C": F(None, "°C", "Motor temperature limit: a run whose peak would exceed it is derated "
                              "(the highest uniform power limit that keeps it there, docs/physics-energy.md). "
                              "Absent = no motor limit (the peak is reported).", lo=0.0, hi=250.0),
        "launch_slip_ratio": F(None, "-", "Launch/traction-control target slip ratio of the driven wheels when "
                               "traction-limited; the drive force is the tire's Fx at this slip. Absent = the "
                               "tire's optimum (peak) slip, i.e. the peak μx (docs/physics-longitudinal.md).",
                               lo=0.0, lo_open=True, hi=1.0),
        "launch_rpm": F(None, "rpm", "Engine speed the driver holds with a slipping clutch at launch: until the "
                        "wheels drive the engine faster, it gives its torque at this speed and its inertia does "
                        "not load the car. Absent = the torque curve's first rpm (0 for an electric motor).",
                        lo=0.0),
    },
    "steering": {
        "ackermann": F(0.0, "-", "Ackermann share of the front steer geometry: 0 = parallel steer, 1 = full "
                       "Ackermann (both front wheels perpendicular to lines from the turn centre), negative = "
                       "anti-Ackermann.", lo=-1.0, hi=1.5),
        "ratio": F(5.0, "-", "Steering ratio: steering-wheel angle / mean front road-wheel angle (reporting "
                   "only).", lo=0.5, hi=30.0),
    },
    "compliance": {
        "toe_fy_front_deg_per_kN": F(0.0, "deg/kN", "Front toe compliance under the tire's side force; positive "
                                     "steers the wheel so that its slip angle falls (compliance understeer). "
                                     "All compliance keys 0 = rigid.", lo=-5.0, hi=5.0),
        "toe_fx_front_deg_per_kN": F(0.0, "deg/kN", "Front toe compliance under the tire's longitudinal force; "
                                     "positive toes the wheel out under a driving force (in under braking).",
                                     lo=-5.0, hi=5.0),
        "toe_mz_front_deg_per_kNm": F(0.0, "deg/(kN·m)", "Front toe compliance under the aligning moment; "
                                      "positive steers the wheel so that its slip angle falls.", lo=-50.0,
                                      hi=50.0),
        "camber_fy_front_deg_per_kN": F(0.0, "deg/kN", "Front camber compliance under the side force; positive "
                                        "leans the wheel out of the turn.", lo=-5.0, hi=5.0),
        "toe_fy_rear_deg_per_kN": F(0.0, "deg/kN", "As toe_fy_front_deg_per_kN, rear wheels.", lo=-5.0, hi=5.0),
        "toe_fx_rear_deg_per_kN": F(0.0, "deg/kN", "As toe_fx_front_deg_per_kN, rear wheels.", lo=-5.0, hi=5.0),
        "toe_mz_rear_deg_per_kNm": F(0.0, "deg/(kN·m)", "As toe_mz_front_deg_per_kNm, rear wheels.", lo=-50.0,
                                     hi=50.0),
        "camber_fy_rear_deg_per_kN": F(0.0, "deg/kN", "As camber_fy_front_deg_per_kN, rear wheels.", lo=-5.0,
                                       hi=5.0),
        "steering_column_deg_per_Nm": F(0.0, "deg/(N·m)", "Steering-column twist per N·m of column torque (the "
                                        "front aligning moments through the steering ratio); steady state: changes "
                                        "the steering-wheel angle, not the trim; transient: the road wheels steer "
                                        "less for a given steering-wheel angle.", lo=0.0, hi=5.0),
    },
    "accumulator": {
        "capacity_kWh": F(None, "kWh", "Usable accumulator energy (electric): the lap events report the state of "
                          "charge along the run and a note when it runs out (docs/physics-lap.md). Absent = not "
                          "tracked.", lo=0.0, lo_open=True, hi=1000.0),
        "initial_soc": F(1.0, "-", "State of charge at the start of a run (share of capacity_kWh).", lo=0.0,
                         hi=1.0),
        "mass_per_kWh": F(None, "kg/kWh", "Accumulator mass per kWh of capacity: the car's mass is then mass.total + "
                          "mass_per_kWh × capacity_kWh (mass.total without the cells; at the centre of gravity), so a "
                          "sweep over capacity_kWh trades energy against mass (docs/physics-energy.md). Needs "
                          "capacity_kWh. Absent = mass.total is the whole car.", lo=0.0, lo_open=True, hi=100.0),
        "cells_series": Key("int", None, "-", "Cells in series (the cell model, docs/physics-energy.md: pack "
                            "open-circuit voltage = cells_series × cell_ocv_V, resistance = cells_series × "
                            "cell_resistance_ohm / cells_parallel). Given with cell_soc, cell_ocv_V and "
                            "cell_resistance_ohm (and capacity_kWh), the accumulator energy counts the I²R losses "
                            "and the pack limits the drive power. Absent = no cell model.", lo=1, hi=2000),
        "cells_parallel": Key("int", None, "-", "Cells in parallel; absent = 1.", lo=1, hi=1000),
        "cell_soc": Key("float_list", None, "-", "States of charge of the cell_ocv_V table (share of capacity_kWh "
                        "left, 0 ≤ x ≤ 1, strictly increasing; the voltage is held beyond its ends)."),
        "cell_ocv_V": Key("float_list", None, "V", "Cell open-circuit voltage at each cell_soc (> 0, not "
                          "decreasing)."),
        "cell_resistance_ohm": F(None, "Ω", "Cell internal (DC) resistance: terminal voltage = OCV − I·R.", lo=0.0,
                                 lo_open=True, hi=10.0),
        "cell_current_max_A": F(None, "A", "Cell discharge current limit (the pack's is cells_parallel × this); "
                                "absent = none.", lo=0.0, lo_open=True),
        "cell_charge_current_max_A": F(None, "A", "Cell charging current limit (regeneration): beyond it the pack "
                                       "takes the limit's power and the friction brakes the rest; absent = none.",
                                       lo=0.0, lo_open=True),
        "cell_voltage_min_V": F(None, "V", "Lowest cell terminal voltage under load (the pack's power limit "
                                "holds it); absent = none.", lo=0.0, lo_open=True),
        "heat_capacity_J_per_K": F(None, "J/K", "With the cell model: heat capacity m·c of the pack (lumped), "
                                   "heated by the I²R losses; with cooling_W_per_K. Absent = no pack thermal "
                                   "model.", lo=0.0, lo_open=True),
        "cooling_W_per_K": F(None, "W/K", "Heat transfer h·A of the pack to the ambient at temp_ambient_C (0 = "
                             "adiabatic).", lo=0.0),
        "temp_ambient_C": F(None, "°C", "Ambient temperature of the pack model; absent = 25.", lo=-40.0, hi=80.0),
        "temp_initial_C": F(None, "°C", "Pack temperature at the start of a run; absent = temp_ambient_C.",
                            lo=-40.0, hi=100.0),
        "temp_max_C": F(None, "°C", "Cell temperature limit: a run whose peak would exceed it is derated (the "
                        "highest uniform power limit that keeps it there); absent = 60, the Formula Student "
                        "rules' maximum cell temperature.", lo=0.0, hi=100.0),
        "soc_min": F(0.0, "-", "Lowest state of charge the car may use (the usable window is initial_soc − "
                     "soc_min); an endurance that would go below it is energy-limited (docs/physics-energy.md).",
                     lo=0.0, hi=1.0, hi_open=True),
    },
    "fuel": {
        "bsfc_g_per_kWh": F(None, "g/kWh", "Combustion: brake-specific fuel consumption (constant), fuel mass per "
                            "crank energy; the lap events report fuel_kg and fuel_L. Absent = no fuel model.",
                            lo=100.0, hi=2000.0),
        "bsfc_rpm": Key("float_list", None, "rpm", "Combustion: engine speeds of the bsfc_map, strictly increasing "
                        "(instead of the constant bsfc_g_per_kWh; docs/physics-energy.md, \"Fuel\")."),
        "bsfc_load": Key("float_list", None, "-", "Combustion: engine loads of the bsfc_map, crank torque / the "
                         "torque curve's full-load torque at that rpm (0 ≤ x ≤ 1, strictly increasing)."),
        "bsfc_map": Key("float_table", None, "g/kWh", "Combustion: brake-specific fuel consumption, one row per "
                        "bsfc_rpm and one column per bsfc_load (100 ≤ x ≤ 2000; bilinear, held at the edges): the "
                        "fuel of each mesh interval is the map at its rpm and load × its crank energy. Not with "
                        "bsfc_g_per_kWh."),
        "type": C("gasoline", ("gasoline", "e85"), "Fuel, for its density default and the efficiency score's "
                  "CO₂ factor (lapsim/scoring)."),
        "density_kg_per_L": F(None, "kg/L", "Fuel density; absent = 0.745 (gasoline) or 0.781 (e85).", lo=0.5,
                              hi=1.2),
        "capacity_L": F(None, "L", "Fuel available for an endurance (needs bsfc_g_per_kWh or bsfc_map): a run "
                        "that would use more is fuel-limited like an electric car on accumulator.capacity_kWh. Absent = not "
                        "tracked.", lo=0.0, lo_open=True, hi=200.0),
    },
    "brakes": {
        "balance_front": F(None, "-", "Fixed share of the brake force on the front axle; absent = derived "
                           "from the hydraulic chain, or 0.6 when there is none. Given together with the chain "
                           "it must match the chain's balance within 0.005.", lo=0.0, hi=1.0),
        # Hydraulic chain, seed 000 eq. 4.39-4.46 (docs/physics-longitudinal.md).  Giving any of the geometry keys
        # (balance_bar_front ... rotor_radius_rear) requires all of them; they fix the balance.
        "pedal_ratio": F(None, "-", "Pedal lever ratio F_pushrod/F_pedal (seed 000 eq. 4.39-4.40: 1/sin τ); "
                         "needed with pedal_force_max.", lo=0.0, lo_open=True, hi=20.0),
        "pedal_force_max": F(None, "N", "Largest driver pedal force; with the chain it limits the brake torque "
                             "per axle. Absent = unlimited (the tires limit).", lo=0.0, lo_open=True, hi=5000.0),
        "balance_bar_front": F(None, "-", "Share of the pushrod force on the front master cylinder, "
                               "e_R/(e_F + e_R) (seed 000 eq. 4.41).", lo=0.0, hi=1.0, lo_open=True,
                               hi_open=True),
        "master_cylinder_diameter_front": F(None, "m", "Front master-cylinder bore (seed 000 eq. 4.42).",
                                            lo=0.005, hi=0.05),
        "master_cylinder_diameter_rear": F(None, "m", "Rear master-cylinder bore.", lo=0.005, hi=0.05),
        "caliper_piston_diameter_front": F(None, "m", "Diameter of one front caliper piston (seed 000 eq. 4.43).",
                                           lo=0.005, hi=0.1),
        "caliper_piston_diameter_rear": F(None, "m", "Diameter of one rear caliper piston.", lo=0.005, hi=0.1),
        "caliper_pistons_front": Key("int", 1, "-", "Pistons on each side of an opposed front caliper: clamp "
                                     "force = 2·p·n·A_piston (seed 000 eq. 4.44).", lo=1, hi=6),
        "caliper_pistons_rear": Key("int", 1, "-", "Pistons on each side of an opposed rear caliper.", lo=1,
                                    hi=6),
        "pad_mu_front": F(None, "-", "Front pad-rotor friction coefficient (seed 000 eq. 4.45).", lo=0.05,
                          hi=1.5),
        "pad_mu_rear": F(None, "-", "Rear pad-rotor friction coefficient.", lo=0.05, hi=1.5),
        "rotor_radius_front": F(None, "m", "Effective front rotor radius (pad centre of pressure; seed 000 eq. "
                                "4.46).", lo=0.02, hi=0.4),
        "rotor_radius_rear": F(None, "m", "Effective rear rotor radius.", lo=0.02, hi=0.4),
    },
}


def tables(schema: dict | None = None, prefix: str = "") -> dict[str, dict]:
    """Flatten the schema into {"mass": {...}, "tires.front": {...}, ...} (top-level keys under "")."""
    schema = SCHEMA if schema is None else schema
    out: dict[str, dict] = {prefix: {}}
    for name, value in schema.items():
        if isinstance(value, dict):
            out.update(tables(value, f"{prefix}.{name}" if prefix else name))
        else:
            out[prefix][name] = value
    return out


def lookup(path: str) -> Key | dict | None:
    """The schema entry at a dotted key path, or None."""
    node: Any = SCHEMA
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node
