"""Production results pinned exactly: every golden case (tests/golden/golden_cases.py) computed now must equal
its stored record in tests/golden/data/ to the last bit.  Refresh with ``make golden`` in its own commit."""

from __future__ import annotations

import json

import pytest

from golden_cases import all_cases, compute, differences, dumps, stored

CASES = all_cases()


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_golden(case):
    old = stored(case)
    assert old is not None, f"no stored golden record for {case.id}: run `make golden`"
    new = json.loads(dumps(compute(case)))
    diff = differences(old, new)
    assert not diff, f"{case.id} moved (refresh with `make golden` in its own commit):\n  " + "\n  ".join(diff)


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
