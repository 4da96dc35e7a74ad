"""The drive-loss table of docs/physics-energy.md ("On fst05e: the example pack"):
``.venv/bin/python validation/drive_losses_study.py``.

The bundled endurance on fst05e with the example pack's models added one at a time (the ``--set`` values of the
doc's commented block): time, energy, losses, peaks, what limited the power, and the in-process run time, the
fastest of 3: "warm" after a first run (the capped cars' GGVs then come from the cache), "cold" with the GGV cache
cleared before each run (a CLI run's cost: each round of the power limit builds its GGV); a markdown table on stdout.
"""

from __future__ import annotations

import time

CELLS = ["accumulator.cells_series=140", "accumulator.cells_parallel=4",
         "accumulator.cell_soc=[0.0, 0.1, 0.2, 0.5, 0.8, 0.9, 1.0]",
         "accumulator.cell_ocv_V=[3.0, 3.45, 3.55, 3.7, 3.95, 4.05, 4.2]", "accumulator.cell_resistance_ohm=0.012"]
MAP = ["powertrain.motor_efficiency_rpm=[0.0, 5000.0, 15000.0, 25000.0, 40000.0]",
       "powertrain.motor_efficiency_torque=[0.0, 6.0, 12.0, 24.0]",
       "powertrain.motor_efficiency=[[0.70, 0.80, 0.82, 0.80], [0.80, 0.90, 0.91, 0.89], [0.85, 0.94, 0.95, 0.93], "
       "[0.84, 0.94, 0.95, 0.93], [0.80, 0.91, 0.92, 0.90]]"]
I45 = ["accumulator.cell_current_max_A=45.0"]
THERMAL = ["accumulator.heat_capacity_J_per_K=40000.0", "accumulator.cooling_W_per_K=30.0",
           "powertrain.motor_heat_capacity_J_per_K=2500.0", "powertrain.motor_cooling_W_per_K=30.0",
           "powertrain.motor_temp_ambient_C=40.0", "powertrain.motor_temp_max_C=120.0"]
C10, C84 = ["accumulator.capacity_kWh=10.0"], ["accumulator.capacity_kWh=8.4"]
ROWS = [("none (today)", []), ("cells, 10 kWh", C10 + CELLS), ("+ motor map", C10 + CELLS + MAP),
        ("+ 45 A per cell", C10 + CELLS + MAP + I45), ("+ pack and motor thermal", C10 + CELLS + MAP + I45 + THERMAL),
        ("the same on 8.4 kWh", C84 + CELLS + MAP + I45 + THERMAL), ("8.4 kWh, no thermal", C84 + CELLS + MAP + I45)]


def main() -> None:
    from lapsim.config.loader import load_car
    from lapsim.events import run_event
    from lapsim.solvers.ggv import clear_cache
    from lapsim.track import load_track

    track = load_track("endurance")
    print("| models | time s | energy kWh | pack loss kWh | motor loss kWh | I max A | V min V | pack °C | "
          "motor °C | limited by | limit W | energy-limited | run warm | run cold |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for label, overrides in ROWS:
        car = load_car("fst05e", overrides)
        run_event("endurance", car, track)
        best, cold = float("inf"), float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            r = run_event("endurance", car, track)
            best = min(best, time.perf_counter() - t0)
        for _ in range(3):
            clear_cache()
            t0 = time.perf_counter()
            run_event("endurance", car, track)
            cold = min(cold, time.perf_counter() - t0)
        s = r.summary

        def get(key, fmt="{:.3f}"):
            return fmt.format(s[key]) if key in s else "–"

        print(f"| {label} | {s['time_s']:.3f} | {s['energy_kWh']:.3f} | {get('pack_loss_kWh')} | "
              f"{get('motor_loss_kWh')} | {get('pack_current_max_A', '{:.0f}')} | {get('pack_voltage_min_V', '{:.0f}')} | "
              f"{get('pack_temp_max_C', '{:.1f}')} | {get('motor_temp_max_C', '{:.1f}')} | "
              f"{s.get('power_limited_by', '–')} | {get('power_limit_W', '{:.0f}')} | "
              f"{'yes' if s.get('energy_limited') else 'no'} | {best * 1e3:.0f} ms | {cold * 1e3:.0f} ms |")


if __name__ == "__main__":
    main()
