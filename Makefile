# The two set-up commands of the README.  Each creates .venv if missing and installs the package with what it needs.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install test demo bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

test: install
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -n auto --dist worksteal  # pytest-xdist: one worker per core, idle ones take queued tests

demo: install
	$(BIN)/rotor-inflow sim accel_hover_to_100kt --out results/demo

clean:
	rm -rf $(VENV) build *.egg-info results

bench: install
	$(BIN)/python -m pip install --quiet -e '.[dev,peers]' || echo 'peers not installed: the bench runs without them'
	# the harness of the checkout (bench/, not installed): results/bench.json, bench.md, bench_scaling.png, and the
	# table into docs/performance.md between its <!-- bench:begin --> and <!-- bench:end --> lines
	$(BIN)/python -m bench --out results --doc docs/performance.md
	# paced against unpaced frames of the bridge, alternating in the same session: results/realtime.json and the
	# table between docs/performance.md's <!-- realtime:begin --> and <!-- realtime:end --> lines
	$(BIN)/python -m bench.realtime --out results --doc docs/performance.md
	# the blade-element rotor plus the inflow per 120 Hz frame in the bridge (summary.json: inflow_step_us)
	$(BIN)/rotor-inflow sim hover --rotor blade-element --odd 4 --even 2 --duration 30 --out results/bench_blade_element
