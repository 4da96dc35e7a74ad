# lapsim — two commands on a fresh machine:
#   make run    create .venv, install lapsim, run the main job on a bundled car
#   make test   install what the tests need and run them
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# the test and cluster extras (pytest, hypothesis, dask) only for the targets that need them: `make run` on a
# fresh clone does not pay for them (9 s of a ~45 s install)
TSTAMP := $(VENV)/.installed-test

.PHONY: run test bench validate docs golden install clean

# the build tools in the venv itself, and installs without pip's build isolation: the kernels' C objects stay in
# build/ between installs, so a re-install recompiles only the kernels that changed (an isolated build environment
# has a new Cython, and so new .pxd file times, every time: every kernel would be recompiled)
# the venv's own pip (not upgraded: upgrading it took ~6 s of a fresh install), without its version check
export PIP_DISABLE_PIP_VERSION_CHECK := 1
$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet "setuptools>=77" "Cython>=3.1"

# the Cython kernels (docs/kernels.md): a kernel source (.py or .pxd) newer than the install rebuilds its extension
KERNELS := $(shell awk 'FNR == 1 && /^\# cython:/ {print FILENAME}' $$(find lapsim -name '*.py')) \
           $(wildcard lapsim/*.pxd lapsim/*/*.pxd)

# the kernels compile (setup.py, both cores) while pip installs the run-time dependencies (one core, mostly
# unpacking and byte-compiling; not --no-compile, which saves 16 s of CPU here but leaves every later process
# compiling numpy & co. from source where PYTHONDONTWRITEBYTECODE is set, as in many containers); the editable install then finds them built and only links the package in (Python < 3.11, without
# tomllib: the editable install installs the dependencies itself)
DEPS = $(BIN)/python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))"

$(STAMP): $(BIN)/python pyproject.toml setup.py $(KERNELS)
	@mkdir -p build
	$(BIN)/python setup.py -q build_ext --inplace > build/kernels.log 2>&1 & build=$$!; \
	{ $(DEPS) > build/requirements.txt 2>/dev/null || : > build/requirements.txt; }; \
	$(BIN)/python -m pip install --quiet -r build/requirements.txt; deps=$$?; \
	wait $$build || { cat build/kernels.log; exit 1; }; test $$deps = 0
	$(BIN)/python -m pip install --quiet --no-build-isolation -e .
	touch $(STAMP)

$(TSTAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet --no-build-isolation -e '.[test,cluster,ocp]'
	touch $(TSTAMP)

install: $(TSTAMP)

run: $(STAMP)
	$(BIN)/lapsim run skidpad cars/fst05e.toml --out out/fst05e-skidpad.parquet

test: $(TSTAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py --json out/bench.json

golden: $(STAMP)
	$(BIN)/python tests/golden/refresh.py

validate: $(STAMP)
	$(BIN)/python validation/run.py

docs: $(STAMP)
	$(BIN)/python -m lapsim.config.docgen

clean:
	rm -rf $(VENV) out build *.egg-info
