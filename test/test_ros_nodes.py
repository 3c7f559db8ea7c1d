"""
The ROS nodes as separate processes exchanging real messages (loopback-only DDS, private id).

conftest.py sets ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a test-private ROS_DOMAIN_ID in
this process's environment, which every node started here inherits.
"""

import os
from pathlib import Path
import re
import signal
import subprocess
import time

from arc_force_control.core.config.loading import load_run
from arc_force_control.core.config.params import config_dir
from arc_force_control.core.law.scara_setup import ArcDiagnostics
from arc_force_control.core.plant.scara_simulate import simulate, Simulator
from arc_force_control.ros.bringup import node_command, run, RunSpec
import numpy as np
import pytest
import yaml

CFG = config_dir()
CONTROLLER_FILES = [CFG / 'robot.yaml', CFG / 'controller.yaml']
SIM_FILES = [CFG / 'robot.yaml', CFG / 'sim.yaml', CFG / 'scenarios' / 's1.yaml']


class NodeProcess:
    """A node started as its own process, its output in a file; killed after its test."""

    #: Every process started, for the conftest fixture that kills what a test left behind.
    started: list = []

    def __init__(self, executable, files, log: Path, extra=(), command=None):
        assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
        self.log = log
        self.proc = subprocess.Popen(command or node_command(executable, files, extra),
                                     stdout=open(log, 'w'), stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL)
        NodeProcess.started.append(self.proc)

    def output(self) -> str:
        return self.log.read_text()

    def wait_for(self, text: str, timeout: float = 20.0) -> None:
        deadline = time.monotonic() + timeout
        while text not in self.output():
            assert self.proc.poll() is None, self.output()
            assert time.monotonic() < deadline, f'{text!r} not seen:\n{self.output()}'
            time.sleep(0.05)

    def stop(self, sig=signal.SIGINT, timeout: float = 10.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise AssertionError(f'no exit {timeout} s after {sig!r}:\n{self.output()}')


class FakeSim:
    """
    This test process as the sim of a lock-step controller, with the offline law beside it.

    Publishes joint states and wrenches of a Simulator, collects the commands by the sample
    stamp they carry, and keeps a GuardedController that sees only what the test calls
    valid, for the expected commands.
    """

    def __init__(self, ros_node, scenario: str = 's1', controller_params=None):
        import rclpy
        from arc_force_control.core.safety.scara_guarded import GuardedController
        from arc_force_control.ros import conversions as cv
        from arc_force_control.ros.runtime import QOS
        from geometry_msgs.msg import WrenchStamped
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        self.node = ros_node
        geometry, plant, ctrl = load_run(scenario, 'arc', overrides=controller_params)
        self.sim = Simulator(geometry, plant)
        self.reference = GuardedController(geometry, ctrl)
        self.replies = {}     # stamp -> command
        self.commands = []    # every command, in order of arrival: (stamp, tau)
        self.pub_js = ros_node.create_publisher(JointState, '/joint_states', QOS)
        self.pub_w = ros_node.create_publisher(WrenchStamped, '/ft_sensor/wrench', QOS)

        def on_command(m):
            stamp, tau = cv.command_stamp(m), tuple(m.data)
            self.commands.append((stamp, tau))
            self.replies.setdefault(stamp, tau)
        ros_node.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                     on_command, QOS)
        deadline = time.monotonic() + 20
        while self.pub_js.get_subscription_count() == 0 or \
                self.pub_w.get_subscription_count() == 0:
            assert time.monotonic() < deadline, 'the controller did not subscribe'
            rclpy.spin_once(ros_node, timeout_sec=0.05)

    def publish(self, q=None, stamp=None):
        """Publish the current sample (wrench first), with another q or stamp if given."""
        from arc_force_control.ros import conversions as cv
        y = self.sim.output()
        stamp = self.sim.stamp_ns if stamp is None else stamp
        self.pub_w.publish(cv.make_wrench(y.force_xy, 'base_link', stamp))
        self.pub_js.publish(cv.make_joint_state(['joint1', 'joint2'], y.q if q is None else q,
                                                y.qd, (0.0, 0.0), stamp))

    def wait_reply(self, stamp: int, controller, timeout: float = 60.0,
                   resend: bool = False) -> tuple:
        """
        Spin until the command answering ``stamp`` has come; returns it.

        ``resend``: without a reply for a second the sample (:meth:`publish`) is sent again,
        as the sim node does: the first messages after discovery can be lost (a reader
        matched after the writer), and the controller answers a retransmitted sample with
        the same command.
        """
        import rclpy
        deadline = time.monotonic() + timeout
        again = time.monotonic() + 1.0
        while stamp not in self.replies:
            now = time.monotonic()
            assert now < deadline and controller.proc.poll() is None, controller.output()
            if resend and now > again:
                self.publish()
                again = now + 1.0
            rclpy.spin_once(self.node, timeout_sec=0.05)
        return self.replies[stamp]

    def assert_silent(self, seconds: float = 0.5) -> None:
        """Advance the plant, publish its sample and check that no command answers it."""
        import rclpy
        n = len(self.commands)
        self.sim.advance((0.0, 0.0))
        self.publish()
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(self.node, timeout_sec=0.05)
        assert len(self.commands) == n, self.commands[n:]

    def expected(self) -> tuple:
        """Step the offline guarded law on the current sample; return its command."""
        y = self.sim.output()
        return self.reference.step(self.sim.t, y.q, y.qd, y.force_xy).tau

    def step(self, controller) -> tuple:
        """One lock-step sample: publish, wait for the reply, check it, advance the plant."""
        self.publish()
        got = self.wait_reply(self.sim.stamp_ns, controller, resend=True)
        assert got == self.expected(), self.sim.k
        self.sim.advance(got)
        return got


def parameter_client(ros_node, node_name: str = 'arc_controller'):
    """Return an AsyncParameterClient of ``node_name`` and a blocking ``call(future)``."""
    import rclpy
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(ros_node, node_name)
    assert client.wait_for_services(timeout_sec=20.0)
    # a service can be ready before its reply reaches this client (its response writer not
    # yet matched to this reader): the first request may go unanswered; ask until one is
    deadline = time.monotonic() + 20.0
    while True:
        probe = client.list_parameters(depth=1)
        rclpy.spin_until_future_complete(ros_node, probe, timeout_sec=1.0)
        if probe.done() or time.monotonic() > deadline:
            break

    def call(future):
        rclpy.spin_until_future_complete(ros_node, future, timeout_sec=10.0)
        assert future.done()
        return future.result()
    return client, call


def wait_for_samples(proc, n: int) -> str:
    """Read an `arc-force-control run` process's progress until it passes ``n`` samples."""
    import re
    out = ''
    while True:
        line = proc.stdout.readline()
        out += line
        m = re.search(r'\] (\d+) samples', line)
        if m and int(m.group(1)) > n:
            return out
        assert line or proc.poll() is None, out


def _plain(value):
    """Return a parameter value with arrays as lists, for comparisons."""
    return value if isinstance(value, (str, bool, int, float)) else list(value)


def node_file(tmp_path: Path, node: str, **params) -> Path:
    if node == 'arc_controller':   # the tests read the internals of every sample
        params.setdefault('internals_every', 1)
    path = tmp_path / f'{node}_test.yaml'
    path.write_text(yaml.safe_dump({node: {'ros__parameters': params}}))
    return path


@pytest.fixture
def controller(tmp_path):
    node = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'controller.log')
    node.wait_for('timing lock_step')
    yield node
    node.stop()


@pytest.mark.parametrize('pin', [True, False], ids=['one CPU', 'unpinned'])
def test_lock_step_run_equals_offline_simulate(tmp_path, pin):
    """
    Two processes, real messages: the internals of every sample equal offline simulate().

    S2 has the moving surface and the disturbance switches; the run is the same to 1e-9
    (in fact bit for bit: the same code on the same floats), wherever the processes run.
    """
    before = os.sched_getaffinity(0)
    result = run(RunSpec('s2', 'arc', duration=2.0, log_dir=str(tmp_path), pin=pin))
    assert os.sched_getaffinity(0) == before  # the monitor's pinning undone
    cpu = min(before)
    for log in (result.sim_log, result.controller_log):
        assert (f'pinned to CPU {cpu} (' in log) == pin, log
    geometry, plant, ctrl = load_run('s2', 'arc')
    offline = simulate(geometry, plant, ctrl, 2.0)
    assert result.samples == len(offline) == 1001
    np.testing.assert_allclose(result.columns['t'], offline['t'], rtol=0, atol=1e-12)
    for name in ArcDiagnostics._fields[1:]:
        diff = np.max(np.abs(np.asarray(result.columns[name]) - offline[name]))
        assert diff <= 1e-9, (name, diff)
    assert 'run complete: 1001 samples' in result.sim_log


def test_internals_every_nth_sample_are_those_samples_of_the_offline_run(tmp_path):
    """internals_every = 4: the first sample and every 4th after it, each the offline one's."""
    result = run(RunSpec('s1', 'arc', duration=0.4, log_dir=str(tmp_path), internals_every=4))
    geometry, plant, ctrl = load_run('s1', 'arc')
    offline = simulate(geometry, plant, ctrl, 0.4)
    assert 'run complete: 201 samples' in result.sim_log
    assert result.samples == 51                       # samples 0, 4, ..., 200
    np.testing.assert_allclose(result.columns['t'], offline['t'][::4], rtol=0, atol=1e-12)
    for name in ('e_f', 'theta_hat', 'u_rs1', 'V'):
        np.testing.assert_array_equal(result.columns[name], offline[name][::4])


def test_a_params_file_keyed_by_wildcard_loses_to_the_run_s_own_values(tmp_path):
    """A run's --params-file with a /** section: its values apply, but the run's (--set) win."""
    cell = tmp_path / 'cell.yaml'
    cell.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'timing': 'realtime', 'autostart': True, 'internals_every': 3, 'k_z': [300.0, 500.0],
        'duration': 99.0}}}))
    result = run(RunSpec('s1', 'arc', duration=0.2, params_files=[str(cell)],
                         controller_params={'k_z': [250.0, 450.0]}, log_dir=str(tmp_path),
                         internals_every=None))
    assert 'run complete: 101 samples' in result.sim_log   # the run's duration, lock-step
    assert result.internals_every == 3                      # the file's, the run set none
    merged = yaml.safe_load((tmp_path / 'run_overrides.yaml').read_text())
    ctrl = merged['/**/arc_controller']['ros__parameters']
    assert (ctrl['timing'], ctrl['autostart']) == ('lock_step', False)
    assert ctrl['k_z'] == [250.0, 450.0]
    assert merged['/**/arc_sim']['ros__parameters']['duration'] == 0.2


def test_joint_order_comes_from_joint_state_names(controller, ros_node):
    """Reversed names and arrays must give the command of the correctly ordered sample."""
    from arc_force_control.ros import conversions as cv

    fake = FakeSim(ros_node)
    sim = fake.sim
    for k, order in enumerate(((1, 0), (0, 1), (1, 0))):
        y = sim.output()
        names = [('joint1', 'joint2')[i] for i in order]
        js = cv.make_joint_state(names, [y.q[i] for i in order], [y.qd[i] for i in order],
                                 (0.0, 0.0), sim.stamp_ns)
        fake.pub_w.publish(cv.make_wrench(y.force_xy, 'base_link', sim.stamp_ns))
        fake.pub_js.publish(js)
        got = fake.wait_reply(sim.stamp_ns, controller)
        expected = fake.expected()
        assert got == expected, (k, order)
        sim.advance(expected)


def test_parameters_through_the_parameter_services(controller, ros_node, tmp_path):
    """List, get, describe, set and load from another process; rejections change nothing."""
    from rclpy.parameter import Parameter, parameter_value_to_python

    from arc_force_control.core.config.params import (ControllerConfig, ControllerNodeConfig,
                                                      GeometryConfig, SafetyConfig, specs)
    client, call = parameter_client(ros_node)

    def get(*names):
        values = call(client.get_parameters(list(names))).values
        return [_plain(parameter_value_to_python(v)) for v in values]

    names = set(call(client.list_parameters()).result.names)
    schema = set(specs(GeometryConfig)) | set(specs(ControllerConfig)) \
        | set(specs(ControllerNodeConfig)) | set(specs(SafetyConfig))
    assert schema <= names and 'use_sim_time' in names
    descs = {d.name: d for d in call(client.describe_parameters(
        ['k_z', 'r_pd_amplitude', 'mode', 'l1'])).descriptors}
    assert 'K_z = diag(k_z)' in descs['k_z'].description and descs['l1'].read_only
    rng = descs['r_pd_amplitude'].floating_point_range[0]
    assert (rng.from_value, rng.to_value) == (0.0, 1.0)
    assert "one of 'arc', 'drc', 'ac'" in descs['mode'].description

    ok = call(client.set_parameters([Parameter('k_z', value=[300.0, 500.0])])).results[0]
    assert ok.successful, ok.reason
    assert get('k_z') == [[300.0, 500.0]]
    before = get('theta_min', 'k_z', 'd1', 'l1', 'mode')
    for param, reason in (
            (Parameter('theta_min', value=0.005), 'must be < theta_max'),
            (Parameter('k_z', value=[1.0, 2.0, 3.0]), 'must have 2 elements'),
            (Parameter('d1', value=-1.0), 'out of range'),
            (Parameter('mode', value='pid'), "must be one of 'arc', 'drc', 'ac'"),
            (Parameter('l1', value=0.5), 'read-only')):
        res = call(client.set_parameters([param])).results[0]
        assert not res.successful and reason in res.reason, (param.name, res.reason)
    assert get('theta_min', 'k_z', 'd1', 'l1', 'mode') == before

    f = tmp_path / 'wild.yaml'
    f.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'gamma_mu': 0.5}}}))
    res = call(client.load_parameter_file(str(f), use_wildcard=True)).results
    assert all(r.successful for r in res)
    assert get('gamma_mu') == [0.5]
    controller.wait_for('parameters changed')


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_nodes_shut_down_cleanly_on_signals(tmp_path, sig):
    node = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    node.wait_for('timing lock_step')
    assert node.stop(sig) == 0
    assert 'Traceback' not in node.output()
    sim = NodeProcess('sim_node', SIM_FILES, tmp_path / 's.log')
    sim.wait_for('timing lock_step')
    assert sim.stop(sig) == 0
    assert 'Traceback' not in sim.output()


def test_sim_without_controller_ends_with_a_clear_error(tmp_path):
    files = SIM_FILES + [node_file(tmp_path, 'arc_sim', start_timeout=1.0)]
    sim = NodeProcess('sim_node', files, tmp_path / 's.log')
    assert sim.proc.wait(timeout=30) == 1
    assert 'no controller on /joint_states' in sim.output()


def test_a_controller_that_dies_ends_the_lock_step_run_with_an_error(tmp_path):
    """
    Killed mid-run, the controller's silence ends the run within reply_timeout.

    The kill lands after the first reply: before it, the sim would wait start_timeout (a
    controller starting up answers its first sample late), which is another test's matter.
    """
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    ctl.wait_for('timing lock_step')
    files = SIM_FILES + [node_file(tmp_path, 'arc_sim', duration=600.0, reply_timeout=1.0,
                                   start_timeout=5.0)]
    sim = NodeProcess('sim_node', files, tmp_path / 's.log')
    sim.wait_for('controller connected: running', timeout=60)
    time.sleep(0.5)  # well past the first reply (tens of ms here)
    ctl.proc.kill()
    assert sim.proc.wait(timeout=30) == 1, sim.output()
    assert 'no command for sample' in sim.output() and 'within 1 s' in sim.output()


def test_namespace_and_command_line_overrides(tmp_path):
    """-r __ns moves both nodes' topics together; -p beats the parameter files."""
    args = ['-r', '__ns:=/robot1']
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log',
                      args + ['-p', 'mode:=drc'])
    ctl.wait_for('mode drc, timing lock_step')
    sim = NodeProcess('sim_node', SIM_FILES, tmp_path / 's.log',
                      args + ['-p', 'duration:=0.2'])
    assert sim.proc.wait(timeout=60) == 0, sim.output()
    assert 'run complete: 101 samples' in sim.output()
    assert ctl.stop() == 0
    assert '101 samples computed' in ctl.output()


@pytest.mark.parametrize('pin', [False, True], ids=['unpinned', 'pinned'])
def test_runs_side_by_side_equal_runs_one_after_the_other(tmp_path, pin):
    """
    run_many on separate domain ids, two at a time: every internal as in sequential runs.

    Unpinned (the default, what ``reproduce`` does) and pinned (``--pin``), where the runs
    side by side are spread over the CPUs, one each.
    """
    from arc_force_control.ros.bringup import run_many
    specs = [RunSpec('s1', 'arc', 1.0, log_dir=str(tmp_path / 'a'), pin=pin),
             RunSpec('s2', 'ac', 1.0, log_dir=str(tmp_path / 'b'), pin=pin)]
    together = run_many(specs, jobs=2)
    alone = run_many(specs, jobs=1)
    for a, b in zip(together, alone):
        assert a.samples == b.samples == 501
        for name in ArcDiagnostics._fields[1:]:
            np.testing.assert_array_equal(a.columns[name], b.columns[name], err_msg=name)
    assert together[0].env['ROS_DOMAIN_ID'] != together[1].env['ROS_DOMAIN_ID']
    if not pin:
        assert not any('pinned to CPU' in r.sim_log for r in together)
    elif len(os.sched_getaffinity(0)) > 1:  # side by side, each run on a CPU of its own
        cpus = [re.search(r'pinned to CPU (\d+)', r.sim_log).group(1) for r in together]
        assert cpus[0] != cpus[1]
        assert all(re.search(r'pinned to CPU (\d+)', r.controller_log).group(1) == c
                   for r, c in zip(together, cpus))
