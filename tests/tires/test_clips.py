"""Tire clip notes belong to the block that produced them (lapsim.tires.clips), not to the tire objects."""

from __future__ import annotations

import threading
from pathlib import Path

from lapsim.events import run_event
from lapsim.tires import clips
from lapsim.tires.mf52 import MagicFormula52

ROOT = Path(__file__).resolve().parents[2]
BUNDLED = ROOT / "tires" / "fsae_10in_generic.tir"


def test_blocks_nest_and_threads_keep_their_own():
    a, b = MagicFormula52.from_tir(BUNDLED), MagicFormula52.from_tir(BUNDLED)
    with clips.recording() as outer:
        clips.add(b, (0, 0, 0, 2, 0))
        with clips.recording() as inner:
            clips.add(a, (1, 0, 0, 0, 0))
        worker = threading.Thread(target=clips.add, args=(a, (0, 5, 0, 0, 0)))  # no block open there: dropped
        worker.start()
        worker.join()
        clips.add(a, (0, 0, 3, 0, 0))
    clips.add(a, (7, 7, 7, 7, 7))                       # no block open: kept nowhere
    assert inner.of(a) == {"fz_low": 1} and inner.of(b) == {}
    assert outer.of(a) == {"kappa": 3} and outer.of(b) == {"alpha": 2}
    notes = outer.notes([b, a, b])                      # in the order given, each tire once
    assert len(notes) == 2 and "2 input(s) with slip angle" in notes[0] and "3 input(s) with slip ratio" in notes[1]
    with clips.recording(inner):                        # a log continued
        clips.add(a, (1, 0, 0, 0, 0))
    assert inner.of(a) == {"fz_low": 2}


def test_a_result_notes_its_own_clippings_only():
    """The skid pad's notes are those of its final states, whatever the shared tire objects did before."""
    from lapsim.config.loader import load_car

    car = load_car(ROOT / "cars" / "fst05e.toml")
    first = run_event("skidpad", car, None, {}).notes
    tire = car.tires()[0]
    with clips.recording() as other:                    # another computation clips on the same tire object
        tire.forces(1e6, 5.0, 1.5)
    assert other.of(tire)
    assert run_event("skidpad", car, None, {}).notes == first
