"""
The robot never keeps a stale or wrong torque: the nodes' fail-safe paths.

* the controller node's input handling, in this process, message by message (exact counts);
* the last command is zero whatever ends the controller (signals, an unhandled exception, a
  deactivation), seen from another process;
* the sim stops applying a stale command; the control path keeps the newest sample only;
* lock-step pairing by stamp: a retransmitted reply or a second publisher does not shift the
  run, and the recorder logs every command at its own sample;
* a lock-step run equals the offline simulate() also when the limits bind and contact is lost.
"""

import math
import re
import signal
import subprocess
import sys
import time

from arc_force_control.core.config.loading import load_run
from arc_force_control.core.config.params import SafetyConfig, ScaraLimitsConfig
from arc_force_control.core.plant.scara_simulate import simulate, Simulator
from arc_force_control.core.safety.scara_guarded import GuardedController
from arc_force_control.ros.bringup import node_command, run, RunSpec
import numpy as np
import pytest
from test_ros_nodes import CONTROLLER_FILES, FakeSim, node_file, NodeProcess, SIM_FILES

ZERO = (0.0, 0.0)


# ---------------------------------------------------------------- in this process
@pytest.fixture
def node_in_process():
    """Give a lock-step ControllerNode in this process, its commands captured, not sent."""
    import rclpy
    from arc_force_control.ros import conversions as cv
    from arc_force_control.ros.controller_node import ControllerNode
    rclpy.init()
    node = ControllerNode()
    node.trigger_configure()
    node.trigger_activate()
    sent = []
    node.pub_cmd.publish = lambda m: sent.append((cv.command_stamp(m), tuple(m.data)))
    yield node, sent
    node.destroy_node()
    rclpy.try_shutdown()


def test_a_run_of_refused_samples_latches_the_stop_through_the_node(node_in_process):
    """
    Lock-step: wrenches in another frame, each beside a valid joint state of its stamp.

    Each such sample is answered with the safe command (the last torque held); the layer
    counts them, and the 25th in a row latches the stop, which then runs on the joint
    states. Without the count the held torque would go on for as long as they come.
    """
    from arc_force_control.ros import conversions as cv
    node, sent = node_in_process
    geometry, plant, _ = load_run('s1', 'arc')
    sim = Simulator(geometry, plant)
    for _ in range(20):   # valid samples first: the law runs
        y, stamp = sim.output(), sim.stamp_ns
        node._on_wrench(cv.make_wrench(y.force_xy, 'base_link', stamp))
        node._on_joint_state(cv.make_joint_state(['joint1', 'joint2'], y.q, y.qd, ZERO, stamp))
        sim.advance([tau for s, tau in sent if s == stamp][-1])
    held = sent[-1][1]
    statuses = []
    for k in range(30):
        y, stamp = sim.output(), sim.stamp_ns
        node._on_wrench(cv.make_wrench(y.force_xy, 'tool0', stamp))   # the wrong frame
        node._on_joint_state(cv.make_joint_state(['joint1', 'joint2'], y.q, y.qd, ZERO, stamp))
        answer = [tau for s, tau in sent if s == stamp]
        assert len(answer) == 1, k
        statuses.append('stop' if node.guarded.stop.active else 'safe')
        if k < 24:
            assert answer[0] == held, k
        sim.advance(answer[0])
    assert statuses == ['safe'] * 24 + ['stop'] * 6, statuses
    assert '25 consecutive samples refused' in node.guarded.stop.reason


def test_the_node_refuses_each_bad_message_and_answers_refused_samples(node_in_process):
    """
    Message by message, no transport in between: exact counts.

    Every malformed or impossible message is counted as rejected and changes nothing: the
    commands of the valid samples equal those of a guarded law that never saw the bad ones.
    A sample whose joint state is impossible but whose wrench is valid is answered with the
    safe command at its stamp; a message stamped 1000 s ahead locks nothing out.
    """
    from arc_force_control.ros import conversions as cv
    node, sent = node_in_process
    geometry, plant, ctrl = load_run('s1', 'arc')
    sim = Simulator(geometry, plant)
    reference = GuardedController(geometry, ctrl)
    joints = ['joint1', 'joint2']

    def js(q, qd, stamp, names=joints):
        return cv.make_joint_state(names, q, qd, ZERO, stamp)

    bad_kinds = {
        'nan position': lambda y, s: ('js', js((math.nan, y.q[1]), y.qd, s + 1)),
        'unknown name': lambda y, s: ('js', js(y.q, y.qd, s + 1, ['joint1', 'elbow'])),
        'singular': lambda y, s: ('js', js((y.q[0], 0.0), y.qd, s + 1)),
        'too fast': lambda y, s: ('js', js(y.q, (40.0, 0.0), s + 1)),
        'outside': lambda y, s: ('js', js((4.0, y.q[1]), y.qd, s + 1)),
        'future': lambda y, s: ('js', js(y.q, y.qd, s + 10**12)),
        'backwards': lambda y, s: ('js', js(y.q, y.qd, s - 4_000_000)),
        'nan force': lambda y, s: ('w', cv.make_wrench((math.nan, 0.0), 'base_link', s + 1)),
        'huge force': lambda y, s: ('w', cv.make_wrench((0.0, -5e3), 'base_link', s + 1)),
        'wrench backwards': lambda y, s: ('w', cv.make_wrench(y.force_xy, 'base_link',
                                                              s - 4_000_000)),
    }
    rejected = 0
    for k in range(60):
        y, stamp = sim.output(), sim.stamp_ns
        if k >= 3:
            for kind, make in bad_kinds.items():
                topic, msg = make(y, stamp)
                (node._on_joint_state if topic == 'js' else node._on_wrench)(msg)
                rejected += 1
                assert node.rejected == rejected, kind
        impossible = k % 10 == 7
        q = (y.q[0], 0.0) if impossible else y.q
        node._on_wrench(cv.make_wrench(y.force_xy, 'base_link', stamp))
        node._on_joint_state(js(q, y.qd, stamp))
        if impossible:
            rejected += 1
        got = [tau for s, tau in sent if s == stamp]
        assert len(got) == 1, (k, sent[-3:])
        expected = reference.step(sim.t, q, y.qd, y.force_xy)
        assert got[0] == expected.tau, k
        assert (expected.status == 'safe') == impossible
        sim.advance(got[0])
    assert node.rejected == rejected
    assert node.guarded.counters.samples == reference.counters.samples == 60 - 6


# ---------------------------------------------------------------- the last command
def _lifecycle(ros_node, transition: str, node: str = '/arc_controller',
               timeout: float = 20.0) -> bool:
    """Ask a lifecycle node for a transition through its service; return its success."""
    import rclpy
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    client = ros_node.create_client(ChangeState, f'{node}/change_state')
    assert client.wait_for_service(timeout_sec=timeout)
    request = ChangeState.Request()
    request.transition.id = getattr(Transition, f'TRANSITION_{transition.upper()}')
    future = client.call_async(request)
    rclpy.spin_until_future_complete(ros_node, future, timeout_sec=timeout)
    return future.result().success


#: A controller whose node code fails after 20 commands: an unhandled exception.
FAULTY = """
import sys
from arc_force_control.ros import controller_node as cn
publish = cn.ControllerNode._publish
calls = [0]
def failing(self, *args):
    calls[0] += 1
    if calls[0] > 20:
        raise RuntimeError('a fault injected into the node')
    return publish(self, *args)
cn.ControllerNode._publish = failing
sys.exit(cn.main(sys.argv))
"""


@pytest.mark.parametrize('ending', ['SIGINT', 'SIGTERM', 'exception', 'deactivate'])
def test_the_last_command_is_zero_whatever_ends_the_controller(tmp_path, ros_node, ending):
    """
    A forward command controller holds the last command forever: it must be zero torque.

    This process plays the sim; the controller runs in its own process.
    """
    import rclpy
    log = tmp_path / 'c.log'
    if ending == 'exception':
        ctl = NodeProcess(None, (), log, command=[
            sys.executable, '-c', FAULTY, *node_command('controller_node',
                                                        CONTROLLER_FILES)[3:]])
    else:
        ctl = NodeProcess('controller_node', CONTROLLER_FILES, log)
    ctl.wait_for('active')
    fake = FakeSim(ros_node)
    for _ in range(15):
        fake.step(ctl)
    assert any(tau != ZERO for _, tau in fake.commands)
    if ending == 'exception':
        fake.publish()  # more samples until the fault ends the node
        while ctl.proc.poll() is None and len(fake.commands) < 40:
            rclpy.spin_once(ros_node, timeout_sec=0.05)
            if fake.sim.stamp_ns in fake.replies:
                fake.sim.advance(fake.replies[fake.sim.stamp_ns])
                fake.publish()
        assert ctl.proc.wait(timeout=20) == 1
        assert 'a fault injected into the node' in ctl.output()
    elif ending == 'deactivate':
        assert _lifecycle(ros_node, 'deactivate')
    else:
        ctl.proc.send_signal(getattr(signal, ending))
        assert ctl.proc.wait(timeout=20) == 0
    # the zero command was acknowledged by this process before the node went on or away
    deadline = time.monotonic() + 10
    while fake.commands[-1][1] != ZERO and time.monotonic() < deadline:
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert fake.commands[-1][1] == ZERO, fake.commands[-3:]
    why = 'deactivated' if ending == 'deactivate' else 'exit'
    # the end sequence (the SCARA's end_reaction: zero): zero torque at once
    assert f'{why}, then zero torque sent' in ctl.output(), ctl.output()[-600:]
    if ending == 'deactivate':
        fake.assert_silent()   # inactive: inputs are ignored, nothing more is sent
        assert ctl.stop() == 0
    assert 'Traceback' not in ctl.output() or ending == 'exception'


# ---------------------------------------------------------------- the sim
def test_the_sim_stops_applying_a_stale_command(tmp_path, ros_node):
    """
    Real time: commands stop coming.

    Once the last is older than command_timeout the sim applies zero torque (the effort it
    publishes in /joint_states) and says so.
    """
    import rclpy
    from arc_force_control.ros import conversions as cv
    from arc_force_control.ros.runtime import QOS
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    efforts = []
    ros_node.create_subscription(JointState, '/joint_states',
                                 lambda m: efforts.append(tuple(m.effort)), QOS)
    ros_node.create_subscription(WrenchStamped, '/ft_sensor/wrench', lambda m: None, QOS)
    pub = ros_node.create_publisher(Float64MultiArray, '/effort_controller/commands', QOS)
    files = SIM_FILES + [node_file(tmp_path, 'arc_sim', timing='realtime', duration=60.0,
                                   command_timeout=0.05)]
    sim = NodeProcess('sim_node', files, tmp_path / 's.log')
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() == 0 or not efforts:
        assert time.monotonic() < deadline, sim.output()
        rclpy.spin_once(ros_node, timeout_sec=0.01)
        pub.publish(cv.make_effort_command((1.5, -0.5)))
    for _ in range(100):  # commands at about the sample rate
        pub.publish(cv.make_effort_command((1.5, -0.5)))
        rclpy.spin_once(ros_node, timeout_sec=0.002)
    n_applied = len(efforts)
    assert (1.5, -0.5) in efforts
    sim.wait_for('applying zero torque', timeout=10)  # no more commands from here on
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        rclpy.spin_once(ros_node, timeout_sec=0.01)
    assert sim.stop() == 0
    later = efforts[n_applied:]
    assert later[-1] == ZERO and ZERO in later
    # once zero, zero: a stale command is never applied again
    first_zero = later.index(ZERO)
    assert all(e == ZERO for e in later[first_zero:])
    assert re.search(r'the last command is 0\.\d+ s old \(command_timeout 0\.05 s\)',
                     sim.output())


def test_the_control_path_qos(node_in_process):
    """Inputs reliable keep-last 1; the command publisher keeps 1000 for the recorder."""
    from rclpy.qos import HistoryPolicy, ReliabilityPolicy
    node, _ = node_in_process
    for sub in node._subs:
        qos = sub.qos_profile
        assert (qos.history, qos.depth, qos.reliability) == \
            (HistoryPolicy.KEEP_LAST, 1, ReliabilityPolicy.RELIABLE), sub.topic_name
    assert node.pub_cmd.qos_profile.depth == 1000


def test_a_backlog_of_stale_samples_is_never_worked_through(tmp_path, ros_node):
    """
    The controller frozen (SIGSTOP) while 50 samples queue up, then let go (SIGCONT).

    With keep-last 1 inputs it finds little more than the newest joint state and wrench: it
    answers the last sample, and far from all 50 (a deep queue would answer each in turn).
    """
    import rclpy
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    ctl.wait_for('active')
    fake = FakeSim(ros_node)
    for _ in range(5):
        fake.step(ctl)
    n = len(fake.commands)
    ctl.proc.send_signal(signal.SIGSTOP)
    try:
        stamps = []
        for k in range(50):
            fake.sim.k += 1  # the robot at rest, time moving on
            fake.publish()
            stamps.append(fake.sim.stamp_ns)
    finally:
        ctl.proc.send_signal(signal.SIGCONT)
    fake.wait_reply(stamps[-1], ctl)
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    answered = [s for s, _ in fake.commands[n:]]
    assert stamps[-1] in answered and len(answered) < 10, answered
    assert ctl.stop() == 0


# ---------------------------------------------------------------- pairing and recording
#: Another publisher on the command topic: unstamped torques at about 500 Hz, and two
#: copies of every command the controller sends (retransmitted replies).
INTRUDER = """
import time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from arc_force_control.ros.runtime import QOS
rclpy.init()
node = rclpy.create_node('intruder')
# subscribers the sim counts before it starts, so the intruder is there from sample 0
node.create_subscription(JointState, '/joint_states', lambda m: None, QOS)
node.create_subscription(WrenchStamped, '/ft_sensor/wrench', lambda m: None, QOS)
pub = node.create_publisher(Float64MultiArray, '/effort_controller/commands', QOS)
seen, echoed = [], set()
def echo(msg):
    label = msg.layout.dim[0].label if msg.layout.dim else None
    if label is not None and label not in echoed:  # not its own copies again
        echoed.add(label)
        seen.append(msg)
node.create_subscription(Float64MultiArray, '/effort_controller/commands', echo, QOS)
junk = Float64MultiArray(data=[77.0, -33.0])
print('intruding', flush=True)
while rclpy.ok():
    rclpy.spin_once(node, timeout_sec=0.002)
    pub.publish(junk)
    while seen:
        msg = seen.pop()
        pub.publish(msg)
        pub.publish(msg)
"""


def test_a_second_publisher_and_retransmissions_do_not_shift_the_run(tmp_path):
    """
    The lock-step run still equals simulate() bit for bit.

    The bag logs every command at the stamp it carries, and the controller's own commands
    at every sample.
    """
    from arc_force_control.analysis.bag import read_bag
    from arc_force_control.ros import conversions as cv
    log = open(tmp_path / 'intruder.log', 'w')
    intruder = subprocess.Popen([sys.executable, '-c', INTRUDER], stdout=subprocess.PIPE,
                                stderr=log, text=True)
    try:
        assert intruder.stdout.readline().strip() == 'intruding'
        bag = tmp_path / 'run.mcap'
        # the sim waits for the controller, the recorder and the intruder (discovery may
        # take seconds here; a run that started without the intruder would test nothing)
        result = run(RunSpec('s2', 'arc', 1.0, record=str(bag), log_dir=str(tmp_path),
                             sim_params={'min_subscribers': 3}))
    finally:
        intruder.send_signal(signal.SIGINT)
        intruder.wait(timeout=10)
    geometry, plant, ctrl = load_run('s2', 'arc')
    offline = simulate(geometry, plant, ctrl, 1.0)
    assert result.samples == len(offline) == 501
    for name in ('tau1', 'tau2', 'cmd1', 'theta_hat', 'e_f', 'V'):
        np.testing.assert_array_equal(result.columns[name], offline[name], err_msg=name)
    m = re.search(r'(\d+) commands discarded', result.sim_log)
    assert m and int(m.group(1)) > 100, result.sim_log
    b = read_bag(bag, topics=['/effort_controller/commands'])
    stamped = [(t, cv.command_stamp(msg)) for t, msg in b.messages['/effort_controller/commands']]
    assert all(t == s for t, s in stamped if s is not None)
    own = {s for _, s in stamped if s is not None}
    assert own == {2_000_000 * k for k in range(501)}


def test_lock_step_equals_offline_when_limits_bind_and_contact_is_lost(tmp_path):
    """
    The same safety layer on both sides: saturation, anti-windup and contact loss too.

    The ceiling is raised: the impact of each contact regained under these torque limits
    reaches twice the largest desired force (46 N), which would latch the stop at the first.
    """
    params = {'torque_limits': [100.0, 12.0], 'torque_fault_factor': 100.0,
              'f_nd_offset': -8.0, 'f_nd_amplitude': 15.0, 'max_contact_force': 200.0}
    result = run(RunSpec('s1', 'arc', 2.0, log_dir=str(tmp_path), controller_params=params))
    geometry, plant, ctrl = load_run('s1', 'arc', overrides=params)
    safety = SafetyConfig(torque_fault_factor=100.0, max_contact_force=200.0)
    offline = simulate(geometry, plant, ctrl, 2.0, safety,
                       limits=ScaraLimitsConfig(torque_limits=(100.0, 12.0)))
    cols = {k: np.asarray(v) for k, v in result.columns.items()}
    assert (cols['saturated'] == 1).sum() > 50 and (cols['contact'] == 0).sum() > 50
    from arc_force_control.core.safety.scara_guarded import INTERNAL_NAMES
    for name in INTERNAL_NAMES:
        np.testing.assert_array_equal(cols[name], offline[name], err_msg=name)
