"""Process start-up: a warm ``lapsim run skidpad fst05e --no-write`` against ``python -c "import numpy, click"``.

Issue 16's start-up target is a ratio on the same machine and venv: the warm skid pad ≤ 2.5× the baseline
(``benchmarks/report.py`` shows it in the targets table).  Each case is one fresh process, so a shell loop's
per-run cost is what is measured; the harness's warm-up run makes the OS file cache warm.  The extension
modules are compiled at install, so "warm" and "first run after install" differ only by the file cache.
"""

from __future__ import annotations

import os
import subprocess
import sys

_BIN = os.path.dirname(sys.executable)
_ENV = dict(os.environ, LAPSIM_QUIET_COMPILE="1")


def _run(argv):
    def go():
        subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True, env=_ENV,
                       cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    return go


def cases():
    py, lapsim = os.path.join(_BIN, "python"), os.path.join(_BIN, "lapsim")
    return [
        ("baseline_import_numpy_click", _run([py, "-c", "import numpy, click"])),
        ("lapsim_help", _run([lapsim, "--help"])),
        ("skidpad_fst05e_no_write", _run([lapsim, "run", "skidpad", "fst05e", "--no-write"])),
    ]
