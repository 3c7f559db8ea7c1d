# arc_force_control: the commands a new user runs (see README.md).
# Everything installs into .venv, created here from the machine's python3.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= runs/reproduce

# DDS stays on this machine (docs/design.md); the tests pick their own private domain id.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: install reproduce reproduce-arm test test-verbs soak faults bench docs clean sweep sweep-arm tune \
	arm-study arm-tune

$(STAMP): setup.py setup.cfg package.xml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[ros,analysis,test,sweep,arm]'
	touch $(STAMP)

install: $(STAMP)  ## create .venv and install the package with ROS wheels, plots and tests

reproduce: $(STAMP)  ## the main job: Section IV through the ROS nodes, recorded, analyzed
	$(BIN)/arc-force-control reproduce --out $(OUT)

reproduce-arm: $(STAMP)  ## a1, a2 x 5 laws on the UR5e and the Panda through the ROS nodes, recorded
	$(BIN)/arc-force-control reproduce --robot ur5e --out runs/reproduce_ur5e
	$(BIN)/arc-force-control reproduce --robot panda --out runs/reproduce_panda

# pytest-xdist workers (at most 3), each taking whole modules, the session's study fixture's
# users together (test/conftest.py), so fixtures are computed once; each worker's ROS
# processes have their own domain ids. Three on two cores: the node tests wait on their
# processes much of the time (on this VM, slowed: 248 s of pytest with 3, 346 s with 2)
TEST_WORKERS ?= 3

test: $(STAMP)  ## the test suite (what .ci/run calls)
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadgroup

test-verbs: $(STAMP)  ## every command for every robot (scara, ur5e, panda), as a user types it
	$(BIN)/python -m pytest test/test_cli_verbs.py -m "verbs or not verbs" -n $(TEST_WORKERS)

soak: $(STAMP)  ## the long runs: a 10-minute (simulated) lock-step soak through the nodes
	$(BIN)/python -m pytest -m soak -s

faults: $(STAMP)  ## every fault on the test cell, both arms, in real time: docs/bench/faults.md
	ARC_FAULTS_PAGE=docs/bench/faults.md ARC_FAULTS_KEEP=runs/faults \
		$(BIN)/python -m pytest test/test_arm_faults.py -m "faults or not faults" -s
	$(BIN)/python docs/update_blocks.py

sweep: $(STAMP)  ## the two robustness sweeps (600 + 480 cases): runs/sweep*/results.csv, report.md
	$(BIN)/arc-force-control sweep --out runs/sweep
	$(BIN)/arc-force-control sweep config/sweeps/inside.yaml --out runs/sweep_inside

sweep-arm: $(STAMP)  ## the arm's robustness sweep (160 cases on the UR5e): runs/sweep_arm/
	$(BIN)/arc-force-control sweep config/sweeps/arm.yaml --out runs/sweep_arm

tune: $(STAMP)  ## every law tuned by one procedure; writes docs/tuning.md and config/tuned/
	$(BIN)/arc-force-control tune --out runs/tune --markdown docs/tuning.md --write-gains

arm-study: $(STAMP)  ## the law on the UR5e and the Panda: docs/arm_study.md, docs/figures/arm
	$(BIN)/arc-force-control arm-study --out docs/arm_study.md --figures docs/figures/arm --check

arm-tune: $(STAMP)  ## ARC and the baselines tuned on each arm; docs/arm_tuning.md, config/arms/tuned/
	$(BIN)/arc-force-control arm-tune --out runs/arm_tune --markdown docs/arm_tuning.md \
		--write-gains

bench: $(STAMP)  ## performance figures into docs/bench/ and docs/performance.md (about 25 min)
	$(BIN)/python benchmarks/bench_core.py --markdown docs/bench/core.md
	$(BIN)/python benchmarks/bench_arm.py --markdown docs/bench/arm.md
	$(BIN)/python benchmarks/convergence.py --markdown docs/bench/convergence.md
	$(BIN)/python benchmarks/bench_ros.py --reproduce --markdown docs/bench/ros.md
	$(BIN)/python benchmarks/bench_sweep.py --cases 100 --markdown docs/bench/sweep.md
	$(BIN)/python docs/update_blocks.py

docs: $(STAMP)  ## regenerate docs/figures, the studies and sweeps, and the blocks of README and docs/
	$(BIN)/arc-force-control reproduce --out runs/docs
	cp runs/docs/*.png docs/figures/
	$(BIN)/arc-force-control study --out docs/study.md
	$(BIN)/arc-force-control demos --out docs/figures --markdown docs/demos.md
	$(BIN)/arc-force-control sweep --out runs/docs_sweep --fresh --quiet \
		--report docs/sweep.md --figures docs/figures
	$(BIN)/arc-force-control sweep config/sweeps/inside.yaml --out runs/docs_sweep_inside \
		--fresh --quiet --report docs/sweep_inside.md --figures docs/figures/inside
	$(BIN)/arc-force-control sweep config/sweeps/exact_sensor_gains.yaml \
		--out runs/docs_sweep_exact --fresh --quiet --report docs/sweep_exact_gains.md \
		--figures docs/figures/exact_gains
	$(BIN)/arc-force-control arm-study --out docs/arm_study.md --figures docs/figures/arm
	$(BIN)/python docs/update_blocks.py

clean:  ## remove run output and colcon's build, install and log folders
	rm -rf runs build install log
