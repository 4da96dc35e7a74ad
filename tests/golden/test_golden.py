"""Production results pinned exactly: every golden case (tests/golden/golden_cases.py) computed now must equal
its stored record in tests/golden/data/ to the last bit.  Refresh with ``make golden`` in its own commit."""

from __future__ import annotations

import json
import warnings

import pytest

from golden_cases import all_cases, compute, differences, dumps, stored

CASES = all_cases()


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_golden(case):
    old = stored(case)
    assert old is not None, f"no stored golden record for {case.id}: run `make golden`"
    with warnings.catch_warnings(record=True) as caught:   # a warning would reach the user's stderr
        warnings.simplefilter("always")
        new = json.loads(dumps(compute(case)))
    diff = differences(old, new)
    assert not diff, f"{case.id} moved (refresh with `make golden` in its own commit):\n  " + "\n  ".join(diff)
    assert not caught, f"{case.id} printed warnings: " + "; ".join(
        f"{w.category.__name__}: {w.message} ({w.filename}:{w.lineno})" for w in caught)


def test_every_stored_record_has_a_case():
    from golden_cases import DATA

    ids = {c.id for c in CASES}
    orphans = sorted(p.stem for p in DATA.glob("*.json") if p.stem not in ids)
    assert not orphans, f"stored golden records without a case (delete them): {orphans}"


def test_differences_sees_a_last_bit_change():
    import math

    a = {"summary": {"time_s": 4.5}, "notes": []}
    b = {"summary": {"time_s": math.nextafter(4.5, 5.0)}, "notes": []}
    assert differences(a, b) and not differences(a, json.loads(json.dumps(a)))


#: issue 16's check that the kernel source is the model: the same cases run with ``LAPSIM_JIT=0`` (every kernel's
#: source interpreted as plain Python) give the stored, compiled summaries to 1e-9 relative (and the friction
#: tire's trim kernels, tires/tire_jit.py: its skid pad)
INTERPRETED = [c for c in CASES if c.kind == "event" and (
    (c.car in ("fst05e", "fsae-combustion", "losi-5t") and c.event in ("skidpad", "acceleration", "braking",
                                                                     "autocross"))
    or (c.car == "friction" and c.event == "skidpad"))]


_INTERPRETED_RUN: dict = {}


def start_interpreted_run():
    """Start the ``LAPSIM_JIT=0`` run of the :data:`INTERPRETED` cases as a child process (once); ``tests/conftest.py``
    starts it when collection ends, so it runs on the second core beside the rest of the suite (~1 min of CPU)."""
    if "proc" in _INTERPRETED_RUN:
        return _INTERPRETED_RUN["proc"]
    import os
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    here = Path(__file__).resolve().parent
    code = ("import json, sys; sys.path.insert(0, %r); import golden_cases as g; "
            "from lapsim import jit; assert jit.interpreted(); "
            "import lapsim.tires.mf52_jit as k; assert k.__file__.endswith('.py'), k.__file__; "
            "cases = {c.id: c for c in g.all_cases()}; "
            "print(json.dumps({i: g.compute_summary(cases[i]) for i in %r}))"
            % (str(here), [c.id for c in INTERPRETED]))
    env = {**os.environ, "LAPSIM_JIT": "0"}
    out, err = tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+")
    _INTERPRETED_RUN.update(proc=subprocess.Popen([sys.executable, "-c", code], stdout=out, stderr=err, text=True,
                                                  env=env), out=out, err=err)
    return _INTERPRETED_RUN["proc"]


def test_interpreted_kernels_give_the_compiled_numbers():
    import math

    start_interpreted_run()
    run = _INTERPRETED_RUN
    returncode = run["proc"].wait(timeout=900)
    run["out"].seek(0)
    run["err"].seek(0)
    stdout, stderr = run["out"].read(), run["err"].read()
    assert returncode == 0, stderr[-2000:]
    got = json.loads(stdout.strip().splitlines()[-1])
    bad = []
    for case in INTERPRETED:
        want = stored(case)["summary"]
        have = got[case.id]
        assert set(have) == set(want), case.id
        for key, w in want.items():
            h = have[key]
            if isinstance(w, float) and isinstance(h, float):
                if not math.isclose(h, w, rel_tol=1e-9, abs_tol=1e-300):
                    bad.append(f"{case.id} {key}: compiled {w!r}, interpreted {h!r}")
            elif h != w:
                bad.append(f"{case.id} {key}: compiled {w!r}, interpreted {h!r}")
    assert not bad, "\n".join(bad)
