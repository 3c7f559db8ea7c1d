# arc_force_control: the commands a new user runs (see README.md).
# Everything installs into .venv, created here from the machine's python3.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= runs/study

# DDS stays on this machine (DESIGN.md section 6); the tests pick their own private domain id.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: install reproduce test bench docs clean

$(STAMP): setup.py setup.cfg package.xml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[ros,analysis,test]'
	touch $(STAMP)

install: $(STAMP)  ## create .venv and install the package with ROS wheels, plots and tests

reproduce: $(STAMP)  ## the main job: the paper's Section IV study, tables, claims and figures
	$(BIN)/arc-force-control study --out $(OUT)/report.md --figures $(OUT)

test: $(STAMP)  ## the test suite (what .ci/run calls)
	$(BIN)/python -m pytest

bench: $(STAMP)  ## performance figures and the plant-step convergence study
	$(BIN)/python benchmarks/bench_core.py
	$(BIN)/python benchmarks/convergence.py
	$(BIN)/python benchmarks/bench_ros.py

docs: $(STAMP)  ## regenerate docs/figures and the results block of README.md
	$(BIN)/arc-force-control study --out docs/study.md --figures docs/figures
	$(BIN)/python docs/update_readme.py

clean:
	rm -rf runs build install log
