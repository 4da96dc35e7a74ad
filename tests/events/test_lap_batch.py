"""solve_batch of the lap events (sweep chunks): every variant's row equals its single solve, whatever the chunk."""

import math

import pytest

from lapsim.config.loader import load_car
from lapsim.events import autocross, endurance, lap
from lapsim.solvers.ggv import clear_cache
from lapsim.track import load_track


def _variants():
    return [load_car("fst05e", [f"aero.cl_a={cl}", f"mass.front_fraction={f}"])
            for cl, f in ((3.0, 0.45), (3.5, 0.47), (4.0, 0.50))]


def _same(a, b):
    assert set(a.summary) == set(b.summary)
    for key, value in a.summary.items():
        if isinstance(value, float) and not math.isnan(value):
            assert b.summary[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
        else:
            assert b.summary[key] == value, key
    assert a.trace.shape == b.trace.shape
    assert (a.trace["v_mps"].to_numpy() == b.trace["v_mps"].to_numpy()).all()


@pytest.mark.parametrize("module,track", [(autocross, "autocross"), (lap, "conemap-example")])
def test_batch_rows_equal_single_solves(module, track):
    cars = _variants()
    t = load_track(track)
    clear_cache()
    single = [module.solve(c, t, {}) for c in cars]
    clear_cache()
    batch = module.solve_batch(cars, t, {})
    assert len(batch) == len(cars)
    for s, b in zip(single, batch):
        _same(s, b)
    # another chunk composition (order, a duplicate, a subset), cache cleared: the same rows
    clear_cache()
    other = module.solve_batch([cars[2], cars[0], cars[2]], t, {}) + module.solve_batch([cars[1]], t, {})
    for s, b in zip([single[2], single[0], single[2], single[1]], other):
        _same(s, b)


def test_batch_failed_variant_is_its_exception(monkeypatch):
    from lapsim.solvers import ggv as ggv_mod

    good, bad = _variants()[:2]
    real = ggv_mod.car_ggv

    def failing(car, **grid):
        if car.sha256() == bad.sha256():
            raise RuntimeError("no envelope")
        return real(car, **grid)

    monkeypatch.setattr(ggv_mod, "car_ggv", failing)
    out = autocross.solve_batch([good, bad, good], load_track("autocross"), {})
    assert len(out) == 3 and isinstance(out[1], RuntimeError)
    assert out[0].summary["time_s"] == out[2].summary["time_s"]


def test_endurance_batch_equals_single():
    cars = _variants()[:2]
    t = load_track("endurance")
    single = [endurance.solve(c, t, {}) for c in cars]
    for s, b in zip(single, endurance.solve_batch(cars[::-1], t, {})[::-1]):
        _same(s, b)
