# lapsim — two commands on a fresh machine:
#   make run    create .venv, install lapsim, run the main job on a bundled car
#   make test   install what the tests need and run them
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test bench validate docs golden install clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip "setuptools>=77" wheel

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test,cluster]'
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/lapsim run skidpad cars/fst05e.toml --out out/fst05e-skidpad.parquet

test: $(STAMP)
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
