"""Keys that the car's chosen model or layout does not use: given explicitly, they are refused.

A default is never an error; a key the car file (or ``--set``) *gives* but that the chosen tire model, differential,
drive, powertrain kind or suspension description ignores would silently change nothing, so it is bad input: one
line naming the key, why it is unused and which choice would use it (docs/car-file.md, "Keys that must apply").

The rules, all on the resolved params (after defaults) and the raw tables (what was given):

* ``[tires]`` / ``[tires.front]`` / ``[tires.rear]``: only the keys of the axle's ``model`` (:data:`TIRE_MODEL_KEYS`)
  and the keys every model uses (:data:`TIRE_COMMON_KEYS`).  A key of the shared ``[tires]`` table is refused only
  when neither axle's model uses it.
* ``powertrain.lsd_bias_ratio`` / ``lsd_preload``: only with ``differential = "limited_slip"`` and a differential
  (``layout`` not ``"per_wheel"``); ``powertrain.differential``: not with ``layout = "per_wheel"`` (one motor per
  wheel, no differential).
* ``powertrain.torque_split_front``: only with ``drive = "all"``.
* ``powertrain.regen``, the ``[accumulator]`` keys and the motor map/thermal keys (``powertrain.motor_*``): only
  with ``kind = "electric"``;
  ``powertrain.regen_efficiency`` only with ``regen = true`` too; the ``[fuel]`` keys only with ``kind = "combustion"``.
* ``powertrain.shift_time``: only with more than one gear.
* ``suspension.motion_ratio_<axle>`` / ``arb_motion_ratio_<axle>``: not with ``roll_stiffness_<axle>`` (the axle's
  roll stiffness is then given directly; spring and bar rates with it are refused by the cross-checks).
* ``suspension.roll_center_<axle>``, ``roll_camber_<axle>``, ``motion_ratio_<axle>``, ``arb_motion_ratio_<axle>``:
  not with a ``[suspension.<axle>.hardpoints]`` table that derives them (:func:`~lapsim.vehicle.kinematics.
  derived_suspension`); no override tolerates the pair.

A key at its default value is never refused.  A key of the car file made unused by an override of the choice (a
``--set`` or sweep assignment of ``powertrain.differential``, ``tires.model`` ...) is tolerated and takes its
default; a key the override itself sets must apply.
"""

from __future__ import annotations

from typing import Iterator

from lapsim.errors import InputError

#: tire keys every model uses
TIRE_COMMON_KEYS = frozenset({"model", "radius", "rolling_resistance", "wheel_inertia", "vertical_stiffness",
                              "relaxation_length", "relaxation_length_x", "vertical_damping"})
#: tire model -> the model's own keys (docs/tires.md)
TIRE_MODEL_KEYS = {
    "magic_formula": frozenset({"tir", "lambda_mu_x", "lambda_mu_y"}),
    "friction": frozenset({"mu_x", "mu_y", "load_sensitivity", "reference_load", "peak_slip_angle_deg",
                           "peak_slip_ratio"}),
    "fiala": frozenset({"cornering_stiffness", "longitudinal_stiffness", "mu_static", "mu_sliding"}),
    "linear": frozenset({"cornering_stiffness", "longitudinal_stiffness"}),
}


def _models_using(key: str) -> str:
    names = [m for m, keys in TIRE_MODEL_KEYS.items() if key in keys]
    return " or ".join(f'"{m}"' for m in names)


def _given(table: dict, key: str, schema: dict) -> bool:
    """``key`` is given in the raw ``table`` with a value other than its schema default (a default changes nothing,
    used or not: a car rebuilt from its resolved params, which hold every key, is not refused)."""
    if key not in table:
        return False
    spec = schema.get(key)
    return spec is None or isinstance(spec, dict) or table[key] != spec.default


def _table(raw: dict, name: str) -> dict:
    value = raw.get(name)
    return value if isinstance(value, dict) else {}


def unused_keys(raw: dict, params: dict, derived: dict | None = None) -> Iterator[tuple[str, str, frozenset]]:
    """(dotted key path, reason, selectors) of every key given in ``raw`` (not at its default) that the car
    described by ``params`` does not use; the selectors are the key paths whose choice makes it unused.
    ``derived``: the suspension values the hardpoints derive, which replace the typed keys."""
    from lapsim.config.schema import SCHEMA

    tires = _table(raw, "tires")
    tire_schema = SCHEMA["tires"]["front"]
    models = {axle: params["tires"][axle]["model"] for axle in ("front", "rear")}
    any_model = frozenset({"tires.model", "tires.front.model", "tires.rear.model"})
    for key in tires:
        if key in ("front", "rear") or key in TIRE_COMMON_KEYS or not _given(tires, key, tire_schema):
            continue
        if not any(key in TIRE_MODEL_KEYS[m] for m in models.values()):
            used = " / ".join(f'"{m}"' for m in sorted(set(models.values())))
            yield (f"tires.{key}", f"not used by tire model {used}; used by model = {_models_using(key)} (remove "
                                   "it or choose that model)", any_model)
    for axle in ("front", "rear"):
        table = _table(tires, axle)
        for key in table:
            if (key not in TIRE_COMMON_KEYS and key not in TIRE_MODEL_KEYS[models[axle]]
                    and _given(table, key, tire_schema)):
                yield (f"tires.{axle}.{key}", f'not used by the {axle} tire model "{models[axle]}"; used by model = '
                                              f"{_models_using(key)} (remove it or choose that model)",
                       frozenset({"tires.model", f"tires.{axle}.model"}))

    pt_raw, pt_schema = _table(raw, "powertrain"), SCHEMA["powertrain"]
    pt = params["powertrain"]
    per_wheel = pt["layout"] == "per_wheel"
    layout = frozenset({"powertrain.layout"})
    if per_wheel and _given(pt_raw, "differential", pt_schema):
        yield ("powertrain.differential", 'not used with layout = "per_wheel" (one motor per driven wheel, no '
                                          'differential); used with layout = "central" or "per_axle"', layout)
    for key in ("lsd_bias_ratio", "lsd_preload"):
        if not _given(pt_raw, key, pt_schema):
            continue
        if per_wheel:
            yield (f"powertrain.{key}", 'not used with layout = "per_wheel" (no differential); used with '
                                        'differential = "limited_slip" on a "central" or "per_axle" layout', layout)
        elif pt["differential"] != "limited_slip":
            yield (f"powertrain.{key}", f'not used with differential = "{pt["differential"]}"; used only with '
                                        'differential = "limited_slip"', frozenset({"powertrain.differential"}))
    if _given(pt_raw, "torque_split_front", pt_schema) and pt["drive"] != "all":
        yield ("powertrain.torque_split_front", f'not used with drive = "{pt["drive"]}" (one driven axle); used '
                                                'only with drive = "all"', frozenset({"powertrain.drive"}))
    if pt["kind"] != "electric":
        kind = frozenset({"powertrain.kind"})
        if _given(pt_raw, "regen", pt_schema):
            yield ("powertrain.regen", f'not used with kind = "{pt["kind"]}" (no motor to recover energy); used '
                                       'only with kind = "electric"', kind)
        for key in ("motor_efficiency_rpm", "motor_efficiency_torque", "motor_efficiency",
                    "motor_heat_capacity_J_per_K", "motor_cooling_W_per_K", "motor_temp_ambient_C",
                    "motor_temp_initial_C", "motor_temp_max_C"):
            if _given(pt_raw, key, pt_schema):
                yield (f"powertrain.{key}", f'not used with kind = "{pt["kind"]}" (no electric motor); used only '
                                            'with kind = "electric"', kind)
        acc = _table(raw, "accumulator")
        for key in acc:
            if _given(acc, key, SCHEMA["accumulator"]):
                yield (f"accumulator.{key}", f'not used with powertrain.kind = "{pt["kind"]}" (no accumulator); '
                                             'used only with kind = "electric"', kind)
    if _given(pt_raw, "regen_efficiency", pt_schema) and not (pt["kind"] == "electric" and pt["regen"]):
        yield ("powertrain.regen_efficiency", "not used without regeneration; used only with kind = \"electric\" "
                                              "and regen = true", frozenset({"powertrain.kind", "powertrain.regen"}))
    if pt["kind"] != "combustion":
        fuel = _table(raw, "fuel")
        for key in fuel:
            if _given(fuel, key, SCHEMA["fuel"]):
                yield (f"fuel.{key}", f'not used with powertrain.kind = "{pt["kind"]}" (no fuel); used only with '
                                      'kind = "combustion"', frozenset({"powertrain.kind"}))
    if _given(pt_raw, "shift_time", pt_schema) and len(pt["gear_ratios"]) < 2:
        yield ("powertrain.shift_time", "not used with a single gear (no upshift); used when gear_ratios has "
                                        "two or more gears", frozenset({"powertrain.gear_ratios"}))

    s_raw = _table(raw, "suspension")
    for axle in ("front", "rear"):
        if params["suspension"][f"roll_stiffness_{axle}"] is None:
            continue
        for key in (f"motion_ratio_{axle}", f"arb_motion_ratio_{axle}"):
            if _given(s_raw, key, SCHEMA["suspension"]):
                yield (f"suspension.{key}", f"not used with roll_stiffness_{axle} (the axle's roll stiffness is "
                                            f"given directly); used with spring_rate_{axle}/arb_rate_{axle}",
                       frozenset({f"suspension.roll_stiffness_{axle}"}))
    for key, value in (derived or {}).items():
        if _given(s_raw, key, SCHEMA["suspension"]):
            axle = key.rsplit("_", 1)[1]
            yield (f"suspension.{key}", f"given with [suspension.{axle}.hardpoints], which derive it ({value:.4g}; "
                                        "lapsim check shows it); give one or the other (remove the key or the "
                                        "table)", frozenset())


def check_unused(raw: dict, params: dict, file: str | None, changed=frozenset(), derived: dict | None = None) -> set:
    """Refuse (:class:`InputError`) the first key of :func:`unused_keys`, unless an override changed one of its
    selectors and not the key itself: ``changed`` holds the dotted keys set over the car file (``--set``, a sweep
    variant's assignments).  Such a tolerated key of the file takes its default in ``params`` (in place), so the
    resolved parameters show what the car uses.  Returns the top-level tables of ``params`` so changed."""
    from lapsim.config.schema import lookup

    defaulted = set()
    for key, why, selectors in unused_keys(raw, params, derived):
        if key in changed or not (selectors & changed):
            raise InputError(why, file=file, key=key)
        parts = key.split(".")
        defaulted.add(parts[0])
        default = lookup(key).default
        if parts[0] == "tires" and len(parts) == 2:
            for axle in ("front", "rear"):
                params["tires"][axle][parts[1]] = default
        elif parts[0] == "tires":
            params["tires"][parts[1]][parts[2]] = default
        else:
            params[parts[0]][parts[1]] = default
    return defaulted
