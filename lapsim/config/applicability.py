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
* ``powertrain.regen`` and the ``[accumulator]`` keys: only with ``kind = "electric"``.
* ``powertrain.shift_time``: only with more than one gear.
* ``suspension.motion_ratio_<axle>`` / ``arb_motion_ratio_<axle>``: not with ``roll_stiffness_<axle>`` (the axle's
  roll stiffness is then given directly; spring and bar rates with it are refused by the cross-checks).
"""

from __future__ import annotations

from typing import Iterator

from lapsim.errors import InputError

#: tire keys every model uses
TIRE_COMMON_KEYS = frozenset({"model", "radius", "rolling_resistance", "wheel_inertia", "vertical_stiffness"})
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


def unused_keys(raw: dict, params: dict) -> Iterator[tuple[str, str]]:
    """(dotted key path, reason) of every key given in ``raw`` that the car described by ``params`` does not use."""
    tires = raw.get("tires") if isinstance(raw.get("tires"), dict) else {}
    models = {axle: params["tires"][axle]["model"] for axle in ("front", "rear")}
    for key in tires:
        if key in ("front", "rear") or key in TIRE_COMMON_KEYS:
            continue
        if not any(key in TIRE_MODEL_KEYS[m] for m in models.values()):
            used = " / ".join(f'"{m}"' for m in sorted(set(models.values())))
            yield (f"tires.{key}", f"not used by tire model {used}; used by model = {_models_using(key)} (remove "
                                   "it or choose that model)")
    for axle in ("front", "rear"):
        table = tires.get(axle) if isinstance(tires.get(axle), dict) else {}
        for key in table:
            if key not in TIRE_COMMON_KEYS and key not in TIRE_MODEL_KEYS[models[axle]]:
                yield (f"tires.{axle}.{key}", f'not used by the {axle} tire model "{models[axle]}"; used by model = '
                                              f"{_models_using(key)} (remove it or choose that model)")

    pt_raw = raw.get("powertrain") if isinstance(raw.get("powertrain"), dict) else {}
    pt = params["powertrain"]
    per_wheel = pt["layout"] == "per_wheel"
    if per_wheel and "differential" in pt_raw:
        yield ("powertrain.differential", 'not used with layout = "per_wheel" (one motor per driven wheel, no '
                                          'differential); used with layout = "central" or "per_axle"')
    for key in ("lsd_bias_ratio", "lsd_preload"):
        if key not in pt_raw:
            continue
        if per_wheel:
            yield (f"powertrain.{key}", 'not used with layout = "per_wheel" (no differential); used with '
                                        'differential = "limited_slip" on a "central" or "per_axle" layout')
        elif pt["differential"] != "limited_slip":
            yield (f"powertrain.{key}", f'not used with differential = "{pt["differential"]}"; used only with '
                                        'differential = "limited_slip"')
    if "torque_split_front" in pt_raw and pt["drive"] != "all":
        yield ("powertrain.torque_split_front", f'not used with drive = "{pt["drive"]}" (one driven axle); used '
                                                'only with drive = "all"')
    if pt["kind"] != "electric":
        if "regen" in pt_raw:
            yield ("powertrain.regen", f'not used with kind = "{pt["kind"]}" (no motor to recover energy); used '
                                       'only with kind = "electric"')
        acc = raw.get("accumulator") if isinstance(raw.get("accumulator"), dict) else {}
        for key in acc:
            yield (f"accumulator.{key}", f'not used with powertrain.kind = "{pt["kind"]}" (no accumulator); used '
                                         'only with kind = "electric"')
    if "shift_time" in pt_raw and len(pt["gear_ratios"]) < 2:
        yield ("powertrain.shift_time", "not used with a single gear (no upshift); used when gear_ratios has "
                                        "two or more gears")

    s_raw = raw.get("suspension") if isinstance(raw.get("suspension"), dict) else {}
    for axle in ("front", "rear"):
        if params["suspension"][f"roll_stiffness_{axle}"] is None:
            continue
        for key in (f"motion_ratio_{axle}", f"arb_motion_ratio_{axle}"):
            if key in s_raw:
                yield (f"suspension.{key}", f"not used with roll_stiffness_{axle} (the axle's roll stiffness is "
                                            f"given directly); used with spring_rate_{axle}/arb_rate_{axle}")


def check_unused(raw: dict, params: dict, file: str | None, tolerate=frozenset()) -> None:
    """Raise :class:`InputError` for the first key of :func:`unused_keys` not in ``tolerate`` (dotted paths)."""
    for key, why in unused_keys(raw, params):
        if key not in tolerate:
            raise InputError(why, file=file, key=key)
