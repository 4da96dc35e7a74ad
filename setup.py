"""Build steps that pyproject.toml alone cannot express.

* The top-level cars/, tracks/ and tires/ folders are shipped inside the package as lapsim._bundled.<kind>
  (see lapsim/bundled.py).
* The compiled kernels (docs/kernels.md): every module under lapsim/ whose first line starts with ``# cython:`` is
  a Cython pure-Python-mode source, compiled here into an extension module of the same dotted name (the ``.py``
  stays the one source: ``LAPSIM_JIT=0`` runs it as plain Python).  Nothing else registers a kernel.  The
  modules share one copy of Cython's utility code (``lapsim._cyutility``), which roughly halves the C each module
  compiles, and are compiled in parallel.
"""

import os
from pathlib import Path

from setuptools import Extension, find_packages, setup
from setuptools.command.build_ext import build_ext as _build_ext

ROOT = Path(__file__).resolve().parent
BUNDLED = {f"lapsim._bundled.{kind}": kind for kind in ("cars", "tracks", "tires")}
MARKER = "# cython:"
SHARED = "lapsim._cyutility"
#: no debug information (halves gcc's time; nothing reads it), the C library's maths, no fast-math, no -march:
#: IEEE semantics and the same results on every x86-64 machine (docs/kernels.md, "Writing kernels").  -O2, not
#: Python's default -O3: a third less compile time (the install's critical path), the same numbers and the same
#: kernel speed within the benchmarks' noise; the shared utility module (memoryview and type plumbing) -O1
CFLAGS = ["-g0", "-O2"]
SHARED_CFLAGS = ["-g0", "-O1"]


def kernel_sources() -> list[str]:
    """The marked kernel modules, as paths relative to the project root (sorted: a reproducible build)."""
    out = []
    for path in sorted((ROOT / "lapsim").rglob("*.py")):
        with open(path, encoding="utf-8") as f:
            if f.readline().startswith(MARKER):
                out.append(path.relative_to(ROOT).as_posix())
    return out


def ext_modules() -> list:
    sources = kernel_sources()
    if not sources:
        return []
    from Cython.Build import cythonize
    from Cython.Compiler import Options

    # largest first: the parallel build's cores finish together
    sources = sorted(sources, key=lambda src: -(ROOT / src).stat().st_size)
    exts = [Extension(SHARED, [SHARED.replace(".", "/") + ".c"], extra_compile_args=SHARED_CFLAGS)]
    exts += [Extension(src[:-3].replace("/", "."), [src], extra_compile_args=CFLAGS) for src in sources]
    Options.docstrings = True
    exts = cythonize(exts, language_level=3, nthreads=min(len(sources), os.cpu_count() or 1), quiet=True,
                     shared_utility_qualified_name=SHARED, build_dir="build/cython")
    return exts


#: the C objects in a persistent directory (build/ is git-ignored): an editable install (`pip install -e .`, which
#: builds in a temporary directory otherwise), a rebuild after editing one kernel, and a wheel build after an
#: install recompile only what changed
BUILD_TEMP = ROOT / "build" / "temp.lapsim"


class build_ext(_build_ext):
    """setuptools' build_ext, reusing a built extension that is up to date.

    pip builds an editable install (and a wheel) in a temporary directory, so distutils would compile every kernel
    again on every install: ``make test`` after ``make run``, the test extras' install, the packaging test's wheel.
    Here an extension whose in-place copy in the source tree (where every install puts it) is newer than its C
    source and the Cython sources it was generated from is copied instead of compiled; C objects go to
    :data:`BUILD_TEMP`."""

    def run(self):
        self.build_temp = str(BUILD_TEMP)
        super().run()

    def build_extension(self, ext):
        target = self.get_ext_fullpath(ext.name)
        inplace = ROOT / self.get_ext_filename(ext.name)
        sources = [ROOT / p for p in ext.sources] + [ROOT / p for p in getattr(ext, "depends", [])]
        origin = ROOT / (ext.name.replace(".", "/") + ".py")
        sources += [origin, origin.with_suffix(".pxd")]
        newest = max(p.stat().st_mtime for p in sources if p.exists())
        if inplace.exists() and inplace.stat().st_mtime >= newest and Path(target).resolve() != inplace.resolve():
            os.makedirs(os.path.dirname(target), exist_ok=True)
            self.copy_file(str(inplace), target)
            return
        super().build_extension(ext)


setup(packages=find_packages(include=["lapsim", "lapsim.*"]) + list(BUNDLED), package_dir=BUNDLED,
      ext_modules=ext_modules(), cmdclass={"build_ext": build_ext},
      options={"build_ext": {"parallel": os.cpu_count() or 1}})
