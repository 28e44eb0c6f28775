# glider_ros — `make demo` flies a mission, `make test` runs the whole suite.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
# `make test` on 2 worker processes, the tests of a module on one (its fixtures run once);
# `make test XDIST=` runs it in this process alone
XDIST  ?= -n 2 --dist loadscope

.PHONY: setup test test-fast lint bench demo doctor clean check-foxglove foxglove-deps

# bootstrap.py also writes the synthetic current file of the gridded_3d scenario (no download).
setup:
	@$(PYTHON) scripts/bootstrap.py --venv $(VENV)

# The whole suite, the Foxglove decode check included when Node.js is present.
# pytest's exit 5 (no test collected) fails like any other non-zero exit.
test: setup foxglove-deps
	@$(BIN)/python -m pytest $(XDIST) $(PYTEST_ARGS); code=$$?; \
	  if [ $$code -eq 5 ]; then echo "make test: pytest collected no test" >&2; fi; exit $$code

# Model, bag and conversion tests only: no node process, no DDS, no colcon (about a minute).
test-fast: setup
	@$(BIN)/python -m pytest -m 'not graph and not colcon' $(PYTEST_ARGS); code=$$?; \
	  if [ $$code -eq 5 ]; then echo "make test-fast: pytest collected no test" >&2; fi; exit $$code

lint: setup
	$(BIN)/ruff check .

bench: setup
	@set -e; for b in bench/bench_*.py; do echo "== $$b"; $(BIN)/python $$b; done

demo: setup
	$(BIN)/glider-mission

doctor: setup
	$(BIN)/glider-doctor

# Decode every message of a bag with Foxglove's own libraries (needs Node.js and npm; the
# first run installs the pinned packages of tools/foxglove).
FOXGLOVE := tools/foxglove
check-foxglove:
	@test -n "$(BAG)" || { echo 'usage: make check-foxglove BAG=<bag directory>' >&2; exit 2; }
	@test -d $(FOXGLOVE)/node_modules || npm ci --prefix $(FOXGLOVE) --no-audit --no-fund
	node $(FOXGLOVE)/foxglove_decode.mjs $(BAG)

# The pinned decoders of test/test_bag_foxglove.py, when Node.js and npm are there (without
# them, or if npm fails, that test is skipped with its reason).
foxglove-deps:
	@if command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 \
	    && [ ! -d $(FOXGLOVE)/node_modules ]; then \
	  npm ci --prefix $(FOXGLOVE) --no-audit --no-fund \
	    || echo "make test: npm ci failed: the Foxglove check will be skipped" >&2; \
	fi

clean:
	rm -rf $(VENV)/.glider_build $(VENV)/.glider_stamps build install log
