# make demo | make test | make bench.  Each target creates .venv on first use.
# make test-fast: the core and the pure tools (no ROS, nothing slow), a few minutes.
# make test-jazzy: the suite again on the versions a ROS 2 Jazzy user has (.venv-jazzy).
PYTHON ?= $(shell command -v python3.11 || command -v python3.12 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# Every process started here stays on loopback with its own domain (tests pick their own too).
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export ROS_DOMAIN_ID ?= 42
export MPLBACKEND ?= Agg

.PHONY: venv venv-jazzy demo test test-fast test-jazzy bench lint clean clean-jit reference-bags

venv: $(STAMP)

# interfaces/build.sh: tf2_msgs from its message definition (the PyPI ROS packages have none),
# so the robots publish /tf live.
INTERFACES := requirements-interfaces.txt interfaces/build.sh $(wildcard interfaces/*/*.txt \
	interfaces/*/*.xml interfaces/*/msg/*.msg)

$(STAMP): requirements.txt requirements-dev.txt setup.py $(INTERFACES)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements-dev.txt
	interfaces/build.sh $(VENV)
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m whole_body_control.tools.precompile
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/experiment thesis_comparison.yaml --output out/demo_$$(date +%Y%m%dT%H%M%S)

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not ros and not slow"

# Ubuntu 24.04's Python 3.12 with numpy 1.26, numba 0.59, scipy 1.11, matplotlib 3.8
# (requirements-jazzy.txt): a change that only works on the newest versions fails here.
# pyenv's 3.12 when there is one (its shim answers only where 3.12 is selected), else PATH's.
PYTHON_JAZZY ?= $(firstword $(wildcard $(shell pyenv root 2>/dev/null)/versions/3.12*/bin/python3.12) \
	$(shell command -v python3.12))
VENV_JAZZY := .venv-jazzy
STAMP_JAZZY := $(VENV_JAZZY)/.installed

venv-jazzy: $(STAMP_JAZZY)

$(STAMP_JAZZY): requirements-jazzy.txt setup.py $(INTERFACES)
	@test -n "$(PYTHON_JAZZY)" || { echo "make test-jazzy: no python3.12 on PATH"; exit 2; }
	$(PYTHON_JAZZY) -m venv $(VENV_JAZZY)
	$(VENV_JAZZY)/bin/python -m pip install --quiet --upgrade pip
	$(VENV_JAZZY)/bin/python -m pip install --quiet -r requirements-jazzy.txt
	interfaces/build.sh $(VENV_JAZZY)
	$(VENV_JAZZY)/bin/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(VENV_JAZZY)/bin/python -m whole_body_control.tools.precompile
	touch $(STAMP_JAZZY)

test-jazzy: $(STAMP_JAZZY)
	$(VENV_JAZZY)/bin/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check whole_body_control test bench launch
	$(BIN)/mypy

clean: clean-jit
	rm -rf $(VENV) $(VENV_JAZZY) build install log

# numba's cached kernels (whole_body_control/jit.py): stale after editing a kernel another calls.
clean-jit:
	find whole_body_control -name '*.nbi' -delete -o -name '*.nbc' -delete

bench: $(STAMP)
	$(BIN)/python bench/bench.py
	$(BIN)/python bench/realtime_jitter.py --rate 100
	$(BIN)/python bench/realtime_jitter.py --rate 500
	$(BIN)/python bench/goal_stream.py
	$(BIN)/python bench/recorder_throughput.py

# The committed reference bags (bags/): the thesis's three scenarios in lockstep, each run cut
# to its first seconds and recorded without the status and end-effector topics, to stay small.
# The test suite checks every one with `replay --verify`.
REF_TOPICS := base_pose joint_states goal_pose wheel_velocities arm_joint_velocities \
	controller_state
reference-bags: $(STAMP)
	rm -rf bags/thesis_comparison bags/thesis_gains bags/thesis_clamping bags/metrics.json
	$(BIN)/experiment thesis_comparison.yaml --output bags/tmp_comparison --max-time 10 \
		--topics $(REF_TOPICS) --no-report
	$(BIN)/experiment thesis_gains.yaml --output bags/tmp_gains --max-time 4 \
		--topics $(REF_TOPICS) --no-report
	$(BIN)/experiment thesis_clamping.yaml --output bags/tmp_clamping --max-time 21 \
		--topics $(REF_TOPICS) --no-report
	for d in comparison gains clamping; do mv bags/tmp_$$d/thesis_$$d bags/; \
		mv bags/tmp_$$d/metrics.json bags/thesis_$$d/metrics.json; rm -r bags/tmp_$$d; done
	du -sh bags
