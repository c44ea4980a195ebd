# The README's two commands: `make run` (set up, grade the bundled examples) and `make test`.
# Both first install missing system packages (scripts/system-packages.sh: apt as root, else the
# exact command to run).
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
export PYOPENGL_PLATFORM ?= egl

.PHONY: system system-test system-host setup run test quick lint bench references clean

system:
	@PYTHON=$(PYTHON) scripts/system-packages.sh

system-test:
	@PYTHON=$(PYTHON) scripts/system-packages.sh --test

system-host:
	@PYTHON=$(PYTHON) scripts/system-packages.sh --host

$(BIN)/harness: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $@

setup: system $(BIN)/harness

# exit status 1 means some example fails its checks, which the examples are there to show
run: setup
	$(BIN)/harness grade shaders/examples --out reports/examples --jobs 2; rc=$$?; [ $$rc -le 1 ] || exit $$rc

# One process, one GL context for the whole session (tests/conftest.py). A command run in-process
# makes a context of its own; every entry point makes the harness's context current again
# (Renderer.make_current; tests/test_capture.py has the case that once broke later files).
#
# Then two passes that catch what this machine alone would hide:
# - the tests of the references made elsewhere (the bundle, `harness reference`) again with llvmpipe
#   at 128-bit vectors (it picks 256 where the CPU has AVX2), so that a bit-for-bit assumption about
#   values made on another machine fails here first, not on a user's machine;
# - as root, the tests marked `permissions` (tests/test_hostile.py and every test of an unreadable or
#   unwritable file) again without the capabilities that let root read and write anything
#   (setpriv, util-linux): root ignores permission bits, and so hides the bugs those tests look for.
CROSS_MACHINE := tests/test_bundle.py tests/test_reference_commands.py tests/test_references.py
# the two longest of those runs are about time, not files (a 200-hand-in kill and resume, stopped
# graders): the first pass is enough for them
NOT_PERMISSIONS := not two_hundred and not stopped
DROP_CAPS := setpriv --inh-caps=-dac_override,-dac_read_search --bounding-set=-dac_override,-dac_read_search
# The main and capability-less passes run in TEST_JOBS processes (pytest-xdist; `auto`: one per
# CPU), each test file in one process (its module fixtures, the hostile corpus batch, made once).
# On the 2-core CI machine one process took 14 min for the main pass. The `serial` test (a batch
# killed and resumed, compared row for row) runs alone after it: it judges wall-clock time
# against CPU time, which another process beside it turns into "the machine was too busy".
TEST_JOBS ?= auto
PARALLEL := -n $(TEST_JOBS) --dist loadfile
test: system-test setup lint
	$(BIN)/python -m pytest -q $(PARALLEL) -m "not serial" tests
	$(BIN)/python -m pytest -q -p no:cacheprovider -m serial tests
	LP_NATIVE_VECTOR_WIDTH=128 $(BIN)/python -m pytest -q -p no:cacheprovider $(CROSS_MACHINE)
	if [ "$$(id -u)" = 0 ]; then $(DROP_CAPS) $(BIN)/python -m pytest -q -p no:cacheprovider $(PARALLEL) -m "permissions and not serial" -k "$(NOT_PERMISSIONS)" tests; fi

# the inner loop: everything but the slow, browser and pyrender tests
quick: setup
	$(BIN)/python -m pytest -q -m "not slow and not browser and not pyrender"

lint: setup
	$(BIN)/ruff check harness tests benchmarks shaders/examples
	$(BIN)/ruff format --check harness tests benchmarks shaders/examples

bench: setup
	$(BIN)/python benchmarks/run.py

# the references shipped in the package (harness/data/references/): after changing the suite or
# the code that makes references; tests/test_bundle.py fails until then
references: setup
	$(BIN)/python -m harness.make_references

clean:
	rm -rf $(VENV) reports/examples .cache
