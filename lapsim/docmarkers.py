"""Generated sections of the docs: text between two marker comments is rewritten from the code.

Used by ``python -m lapsim.config.docgen`` (car-file keys) and ``python -m lapsim.cli.docgen`` (commands); the
tests compare each page with its regenerated text, so a stale page fails the suite.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable


def replace_between(text: str, begin: str, end: str, body: str) -> str:
    """``text`` with everything between the ``begin`` and ``end`` markers replaced by ``body``."""
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{begin}\n{body}{end}{tail}"


def regenerate(doc: Path, render: Callable[[str], str], argv=None) -> int:
    """Rewrite ``doc`` with ``render``; with ``--check`` only report (exit 1) whether it is stale."""
    argv = sys.argv[1:] if argv is None else argv
    text = doc.read_text(encoding="utf-8")
    new = render(text)
    if "--check" in argv:
        return 0 if new == text else 1
    from lapsim.results.io import atomic_write

    atomic_write(doc, lambda tmp: Path(tmp).write_text(new, encoding="utf-8"))
    return 0
