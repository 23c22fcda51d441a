# One-command set-up: every target creates or refreshes the project-local .venv from the pinned
# requirement files, and reinstalls only when one of them (or the package metadata) changed.
# The demo and the bench need the runtime set only; the tests and lint add the test set (with
# PyTorch's CPU build for the surge networks' tests and training).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
RUNTIME := $(VENV)/.runtime-installed
STAMP := $(VENV)/.installed
PACKAGE_FILES := requirements/constraints.txt setup.py setup.cfg package.xml

.PHONY: demo test bench lint venv clean surge-model

# The main job on a simulated survey: every aiding mode through the same outage, a table and
# figures in demo/plots/ (see the README).
demo: $(RUNTIME)
	$(BIN)/model-aided-nav demo --out demo --force

# What the pipeline costs on this machine (about 20 minutes; see the README).
bench: $(RUNTIME)
	$(BIN)/model-aided-nav bench --json bench.json

# The shipped surge network (models/surge_default.npz): a CNN (Table 1; the best of the four in
# the paper's Tables 2-3) trained on the simulator's speed_steps mission (about 5 min with the
# simulation; needs the train extra, which the test set installs).
SURGE_BAG := build/surge/speed_steps
surge-model: $(STAMP)
	test -e $(SURGE_BAG) || $(BIN)/model-aided-nav simulate speed_steps --out $(SURGE_BAG)
	$(BIN)/model-aided-nav train-surge $(SURGE_BAG) --arch cnn --seed 0 \
		--out models/surge_default.npz --force

# The numpy tiers run on every core (pytest-xdist, one test file per worker at a time: module
# fixtures are built once), in the order given: the scenario files, the longest, first, and
# the short unit files fill in after. (xdist's default reorder puts the files with most tests
# first, so the scenario files, of a few long tests each, started last.) The tests over DDS
# run after them, four tests at a time (not file by file: three of the longest are in one
# file, and no module fixture there is costly): they replay at real time, mostly waiting
# (with three at a time the tier took a third of its time in CPU: four fill 1.3 of the 2
# cores), and each worker's nodes are on a DDS domain of their own (test/ros/conftest.py), so
# the replays do not mix. Beside the CPU-bound tiers a replay was once late at its start, so
# the tiers run one after the other. Both always run.
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -n auto --dist loadfile --no-loadscope-reorder \
		test/scenario test/unit; \
	numpy=$$?; $(BIN)/python -m pytest -n 4 --dist load test/ros; dds=$$?; \
	test $$numpy = 0 && test $$dds = 0

lint: $(STAMP)
	$(BIN)/ruff check .

venv: $(STAMP)

# Python 3.10-3.13, a venv, one pinned requirement set, the package itself (editable).
define install
	@$(PYTHON) -c 'import sys; v = sys.version_info[:2]; sys.exit(None if (3, 10) <= v <= (3, 13) else "model_aided_nav needs Python 3.10-3.13; $(PYTHON) is %d.%d (set PYTHON=...)" % v)'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check \
		-r $(1) -c requirements/constraints.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $@
endef

$(RUNTIME): requirements/runtime.txt $(PACKAGE_FILES)
	$(call install,requirements/runtime.txt)

$(STAMP): requirements/runtime.txt requirements/test.txt requirements/train.txt $(PACKAGE_FILES)
	$(call install,requirements/test.txt)
	touch $(RUNTIME)

clean:
	rm -rf $(VENV) build install log demo *.egg-info
