# make demo | make test | make bench.  Each target creates .venv on first use.
PYTHON ?= $(shell command -v python3.11 || command -v python3.12 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# Every process started here stays on loopback with its own domain (tests pick their own too).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_DOMAIN_ID ?= 42
export MPLBACKEND ?= Agg

.PHONY: venv demo test bench lint clean

venv: $(STAMP)

$(STAMP): requirements.txt requirements-dev.txt setup.py
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements-dev.txt
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/experiment thesis_comparison.yaml --output out/demo_$$(date +%Y%m%dT%H%M%S)

test: $(STAMP)
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check whole_body_control test

clean:
	rm -rf $(VENV) build install log

bench: $(STAMP)
	$(BIN)/python bench/bench.py
	$(BIN)/python bench/realtime_jitter.py --rate 50
	$(BIN)/python bench/realtime_jitter.py --rate 100
	$(BIN)/python bench/realtime_jitter.py --rate 500
