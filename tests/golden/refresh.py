"""Rewrite the golden results (``make golden``) and print which numbers moved.

    python tests/golden/refresh.py              # every case
    python tests/golden/refresh.py fst05e.      # the cases whose id starts with one of the given prefixes
    python tests/golden/refresh.py --check      # compare only (what the test does), write nothing

A refresh is its own commit whose message says which numbers moved and why (docs/developing.md).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fpenv  # noqa: E402

fpenv.pin()  # before numpy (fpenv.py)

from golden_cases import all_cases, compute, differences, dumps, path_of, stored  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("prefixes", nargs="*", help="only cases whose id starts with one of these")
    parser.add_argument("--check", action="store_true", help="compare only; exit 1 if anything moved")
    args = parser.parse_args(argv)
    cases = [c for c in all_cases() if not args.prefixes or c.id.startswith(tuple(args.prefixes))]
    if not cases:
        print("no case matches", file=sys.stderr)
        return 2
    path_of(cases[0]).parent.mkdir(parents=True, exist_ok=True)
    moved = 0
    for case in cases:
        t0 = time.perf_counter()
        new = json.loads(dumps(compute(case)))
        old = stored(case)
        dt = time.perf_counter() - t0
        if old is None:
            print(f"{case.id}: new ({dt:.2f} s)")
        else:
            diff = differences(old, new)
            if diff:
                moved += 1
                print(f"{case.id}: MOVED ({dt:.2f} s)")
                for line in diff:
                    print(f"    {line}")
            else:
                print(f"{case.id}: same ({dt:.2f} s)")
        if not args.check and old != new:
            path = path_of(case)
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_text(dumps(new), encoding="utf-8")
            tmp.replace(path)
    print(f"{len(cases)} cases, {moved} moved")
    return 1 if args.check and moved else 0


if __name__ == "__main__":
    sys.exit(main())
