"""The one-line notice a process prints when it has to compile kernels (and only then)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

pytest.importorskip("numba")

KERNEL = textwrap.dedent("""
    from lapsim.jit import njit

    @njit
    def twice(x):
        return 2.0 * x
    """)


def _run(tmp_path, env_extra=None):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), **(env_extra or {})}
    env.pop("LAPSIM_QUIET_COMPILE", None)
    env.update(env_extra or {})
    code = "import sys; sys.path.insert(0, %r); import kern; print(kern.twice(2.0) + kern.twice(3))" % str(tmp_path)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)


def test_notice_once_on_compile_silent_on_cache_hit_and_silenced(tmp_path):
    from lapsim.jit import COMPILE_NOTICE

    (tmp_path / "kern.py").write_text(KERNEL)
    quiet = _run(tmp_path, {"LAPSIM_QUIET_COMPILE": "1"})     # compiles (empty cache), silenced
    assert quiet.returncode == 0 and COMPILE_NOTICE.strip() not in quiet.stderr, quiet.stderr
    (tmp_path / "kern.py").write_text(KERNEL + "\n")          # a changed source: compiles again
    first = _run(tmp_path)
    assert first.returncode == 0, first.stderr
    assert first.stdout.split() == ["10.0"]
    # two signatures compiled (float, int), one line
    assert first.stderr.count(COMPILE_NOTICE.strip()) == 1, first.stderr
    second = _run(tmp_path)
    assert second.returncode == 0 and COMPILE_NOTICE.strip() not in second.stderr, second.stderr
