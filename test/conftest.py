"""
Shared fixtures: the package configs and seeded random states of the Section IV robot.

Every ROS process a test starts inherits this environment: DDS discovery stays on this
machine and the domain id is private to the test run.
"""

import os
from pathlib import Path

from arc_force_control.core.config.params import (ControllerConfig, GeometryConfig,
                                                  load_controller_config, load_plant_config)
import numpy as np
import pytest

DATA = Path(__file__).parent / 'data'


def _domain_id() -> int:
    """Return this process's private ROS_DOMAIN_ID: one per test run, one per xdist worker."""
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    index = int(worker[2:]) if worker.startswith('gw') else 0
    base = os.environ.get('ARC_TEST_ROS_DOMAIN_ID')
    if index > 2:
        raise RuntimeError(f'{worker}: at most 3 pytest-xdist workers get private ROS domains')
    run = os.getppid() if worker else os.getpid()   # the workers share their parent
    first = int(base) if base is not None else 1 + run % 30
    # 30 apart: a test's side-by-side runs take the ids after its own (run_many); 1 to 90,
    # never 0, the default domain
    return first + 30 * index


#: Modules that share the session's ``study`` fixture (six 10 s runs): with pytest-xdist
#: they run on one worker, so it is computed once.
STUDY_MODULES = {'test_claims', 'test_closed_loop', 'test_readme'}


def pytest_collection_modifyitems(config, items):
    """Group the tests for ``--dist loadgroup``: a module each, the study's users together."""
    for item in items:
        module = item.module.__name__.rpartition('.')[2]
        item.add_marker(pytest.mark.xdist_group('study' if module in STUDY_MODULES
                                                else module))


os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ['ROS_DOMAIN_ID'] = str(_domain_id())
# the package's discovery profile (config/fastdds_profile.xml: no 3 s waits for late joiners)
# for every ROS process a test starts and for this one, as arc-force-control run sets it
from arc_force_control.ros.runtime import dds_profile, DDS_PROFILE_VARIABLE  # noqa: E402,I100
if dds_profile() and not os.environ.get(DDS_PROFILE_VARIABLE):
    os.environ[DDS_PROFILE_VARIABLE] = dds_profile()


@pytest.fixture(autouse=True)
def no_process_left_behind():
    """Kill every node process a test started and did not stop (a failed test, say)."""
    yield
    from test_ros_nodes import NodeProcess
    while NodeProcess.started:
        proc = NodeProcess.started.pop()
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.fixture(scope='session')
def study():
    """Run the six 10 s offline runs of Section IV once: (results, truth, bounds, logs)."""
    from arc_force_control.analysis.study import run_study
    return run_study(10.0)


@pytest.fixture
def ros_node():
    """Give the test an rclpy node in this process (init and shutdown around it)."""
    import rclpy
    rclpy.init()
    node = rclpy.create_node('arc_test_client')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


@pytest.fixture
def geometry() -> GeometryConfig:
    return GeometryConfig()


@pytest.fixture
def controller_config() -> ControllerConfig:
    return load_controller_config()[1]


@pytest.fixture
def plant_s1():
    return load_plant_config('s1')


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261214)


def random_states(rng: np.random.Generator, n: int = 50):
    """(t, q, qd) away from singularities (elbow q2 in [0.4, 2.7] rad)."""
    for _ in range(n):
        t = rng.uniform(0.0, 10.0)
        q = np.array([rng.uniform(-1.5, 1.5), rng.uniform(0.4, 2.7)])
        qd = rng.uniform(-2.0, 2.0, size=2)
        yield t, q, qd
