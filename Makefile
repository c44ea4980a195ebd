# The README's two commands: `make run` (set up, grade the bundled examples) and `make test`.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
export PYOPENGL_PLATFORM ?= egl

.PHONY: setup run test bench clean

$(BIN)/harness: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $@

setup: $(BIN)/harness

# exit status 1 means some example fails its checks, which the examples are there to show
run: setup
	$(BIN)/harness grade shaders/examples --out reports/examples --jobs 2; rc=$$?; [ $$rc -le 1 ] || exit $$rc

test: setup
	$(BIN)/python -m pytest -q

bench: setup
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) reports/examples .cache
