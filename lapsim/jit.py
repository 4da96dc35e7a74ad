"""Compiled kernels: the switch and the loader of the Cython kernels.

lapsim's hot inner loops (the Magic Formula per wheel, the steady-state trim residuals and their Jacobians, the
fold search, the straight-line drive state, the QSS passes) are small per-element computations called many times
on small batches; numpy's per-call overhead (a few µs per array operation, hundreds of operations per residual)
dominates them.  They are Cython pure-Python-mode modules (docs/kernels.md): a module under ``lapsim/`` whose
first line starts with ``# cython:`` is compiled when lapsim is installed (``setup.py``) into an extension module
of the same name, which Python's import system prefers.  Nothing compiles at run time.  The kernel source is the
model: :class:`_KernelFinder` (installed by ``import lapsim``) imports the ``.py`` source instead when

* ``LAPSIM_JIT=0`` -- the same source as plain Python (Cython's shadow module), the same numbers, for pdb and
  coverage; or
* any kernel's extension is missing, or (in a source checkout) older than its source -- an edited kernel that was
  not rebuilt.  Then every kernel runs from source (all or none: :func:`kernels_from_source`), and the process
  says so, once, on standard error (:data:`STALE_NOTICE`; ``LAPSIM_QUIET_COMPILE=1`` silences it).

* :func:`interpreted` -- ``LAPSIM_JIT=0``: the kernels run as plain Python.

(``enabled()``/``disabled()``, the switch to the numpy twins, went with the last twin, issue 16.)
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import os
import sys

_STATE = {"stale_noticed": False, "from_source": None}

#: the first line of a Cython kernel module starts with this (setup.py compiles exactly these modules)
KERNEL_MARKER = "# cython:"
#: the line printed (once per process) when a kernel runs as plain Python because its extension is not built
STALE_NOTICE = ("lapsim: compiled kernels not built (or older than their source: {path}); running them as plain "
                "Python, ~50x slower -- run `make install` (pip install -e .) to build them (~30 s)\n")
_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
#: a source checkout (setup.py beside the package): only there is an extension older than its source stale
_SOURCE_CHECKOUT = os.path.exists(os.path.join(os.path.dirname(_PACKAGE_DIR), "setup.py"))


def interpreted() -> bool:
    """``LAPSIM_JIT=0``: the kernels run as plain Python (their ``.py`` source instead of the extension)."""
    return os.environ.get("LAPSIM_JIT", "1").strip() == "0"


def available() -> bool:
    """The kernels can run: always (compiled, or their source as Python).  Kept for callers of the numba era."""
    return True


def is_kernel_source(path: str) -> bool:
    """``path`` is a Cython kernel module (its first line starts with :data:`KERNEL_MARKER`)."""
    try:
        with open(path, encoding="utf-8") as f:
            return f.readline().startswith(KERNEL_MARKER)
    except OSError:
        return False


def _extension_of(src: str) -> str | None:
    """The built extension beside the kernel source ``src`` (any of this interpreter's suffixes), or None."""
    stem = src[:-3]
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        if os.path.isfile(stem + suffix):
            return stem + suffix
    return None


def is_stale(src: str, checkout: bool | None = None) -> bool:
    """The kernel source ``src`` has no extension, or (in a source checkout) one older than itself."""
    ext = _extension_of(src)
    if ext is None:
        return True
    checkout = _SOURCE_CHECKOUT if checkout is None else checkout
    return checkout and os.path.getmtime(ext) < os.path.getmtime(src)


def first_stale(root: str) -> str | None:
    """The first kernel source under ``root`` (sorted) that :func:`is_stale`, or None when all are built."""
    for d, dirs, files in sorted(os.walk(root)):
        dirs.sort()
        for name in sorted(files):
            if name.endswith(".py"):
                src = os.path.join(d, name)
                if is_kernel_source(src) and is_stale(src):
                    return src
    return None


def kernels_from_source() -> bool:
    """All kernel modules of this process run from their ``.py`` source: ``LAPSIM_JIT=0``, or one of them is not
    built or stale (decided once, at the first kernel import).  All or none: a stale module run as source next to
    compiled ones would import names the compiled modules keep as C constants."""
    if interpreted():
        return True
    mode = _STATE.get("from_source")
    if mode is None:
        stale = first_stale(_PACKAGE_DIR)
        mode = _STATE["from_source"] = stale is not None
        if stale is not None:
            _notice_stale(os.path.relpath(stale, os.path.dirname(_PACKAGE_DIR)))
    return mode


class _KernelFinder:
    """A ``sys.meta_path`` finder for lapsim's Cython kernel modules (module docstring): returns the ``.py``
    source's spec where the kernels run from source (:func:`kernels_from_source`), else None (the normal import,
    which prefers the extension)."""

    @staticmethod
    def find_spec(fullname, path, target=None):
        if path is None or not fullname.startswith("lapsim."):
            return None
        tail = fullname.rpartition(".")[2]
        for d in path:
            src = os.path.join(d, tail + ".py")
            if not os.path.isfile(src):
                continue
            if not is_kernel_source(src) or not kernels_from_source():
                return None
            return importlib.util.spec_from_file_location(fullname, src)
        return None


def _notice_stale(path: str) -> None:
    if _STATE["stale_noticed"] or os.environ.get("LAPSIM_QUIET_COMPILE", "").strip() not in ("", "0"):
        return
    _STATE["stale_noticed"] = True
    try:
        os.write(2, STALE_NOTICE.format(path=path).encode())
    except OSError:
        pass


def install_kernel_finder() -> None:
    """Put :class:`_KernelFinder` first on ``sys.meta_path`` (idempotent; ``import lapsim`` calls it)."""
    if not any(f is _KernelFinder for f in sys.meta_path):
        sys.meta_path.insert(0, _KernelFinder)
