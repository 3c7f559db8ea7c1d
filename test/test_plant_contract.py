"""
A plant written from docs/plant_contract.md alone drives the controller node.

The stand-in below uses rclpy and the message types only (not the package's sim, its
conversions or its QoS): it stamps like a real driver (wall-clock epoch, the wrench 3 us
after the joint state), reports the force on the sensor in the sensor's own frame, holds the
arm at Section IV's start and runs the lock-step protocol by the reply's stamp label. Its
replies are checked against the package's core law fed the same numbers in this process.
"""

from math import cos, sin
from pathlib import Path
import time

from arc_force_control.core.config.params import CONTROLLER_NODE, load_node_config
from arc_force_control.core.safety.scara_guarded import GuardedController
import numpy as np
import pytest
from test_ros_nodes import CONTROLLER_FILES, NodeProcess

CONTRACT = Path(__file__).resolve().parents[1] / 'docs' / 'plant_contract.md'

# contract point 7: Section IV's start, and point 1: the sample period
Q0 = (-0.687349, 1.958424)
F_BASE = (3.535534, -3.535534)   # the force the tool exerts on the surface, base frame
T_NS = 2_000_000
EPOCH_NS = 1_700_000_000_000_000_000   # a driver's wall-clock stamps
WRENCH_LAG_NS = 3_000                  # the F/T driver's clock, 3 us after the encoders'
SENSOR_ANGLE = 0.3
FRAME_ID = 'tool_ft'


def sensor_wrench(q, sign: str) -> tuple:
    """Return the force on the sensor (or the surface), in the frame of link 2 turned 0.3."""
    psi = q[0] + q[1] + SENSOR_ANGLE
    c, s = cos(psi), sin(psi)
    f = (c * F_BASE[0] + s * F_BASE[1], -s * F_BASE[0] + c * F_BASE[1])  # R(psi)^T F
    return (-f[0], -f[1]) if sign == 'on_sensor' else f


class StandInPlant:
    """Publishes sample k, waits for the command labelled with its stamp, repeats."""

    def __init__(self, node, sign: str = 'on_sensor'):
        from geometry_msgs.msg import WrenchStamped
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray
        self.node, self.sign = node, sign
        qos = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_js = node.create_publisher(JointState, '/joint_states', qos)
        self.pub_w = node.create_publisher(WrenchStamped, '/ft_sensor/wrench', qos)
        self.replies: dict[int, tuple] = {}
        self.discarded = 0
        self.retransmits = 0

        def on_command(msg):
            label = msg.layout.dim[0].label if msg.layout.dim else ''
            if label.startswith('stamp_ns='):
                self.replies.setdefault(int(label[len('stamp_ns='):]), tuple(msg.data))
            else:
                self.discarded += 1
        self.sub = node.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                            on_command, qos)

    def spin(self, seconds: float = 0.02) -> None:
        import rclpy
        rclpy.spin_once(self.node, timeout_sec=seconds)

    def wait_for_controller(self, controller, timeout: float = 30.0) -> None:
        """Contract point 4: start when both inputs have a subscriber, commands a publisher."""
        deadline = time.monotonic() + timeout
        while (self.pub_js.get_subscription_count() == 0
               or self.pub_w.get_subscription_count() == 0
               or self.sub.get_publisher_count() == 0):
            assert time.monotonic() < deadline, controller.output()
            self.spin(0.05)

    @staticmethod
    def stamp(k: int) -> int:
        return EPOCH_NS + k * T_NS

    def publish(self, k: int) -> tuple:
        """Publish sample k (joint state, then the wrench 3 us later); return the wrench."""
        from geometry_msgs.msg import WrenchStamped
        from sensor_msgs.msg import JointState
        stamp = self.stamp(k)
        js = JointState()
        js.header.stamp.sec, js.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        js.header.frame_id = 'base_link'
        js.name = ['joint2', 'joint1']   # any order (point 1)
        js.position = [Q0[1], Q0[0]]
        js.velocity = [0.0, 0.0]
        js.effort = [0.0, 0.0]
        f = sensor_wrench(Q0, self.sign)
        w = WrenchStamped()
        w.header.stamp.sec, w.header.stamp.nanosec = divmod(stamp + WRENCH_LAG_NS,
                                                            1_000_000_000)
        w.header.frame_id = FRAME_ID
        w.wrench.force.x, w.wrench.force.y = f
        self.pub_js.publish(js)
        self.pub_w.publish(w)
        return f

    def exchange(self, k: int, controller, timeout: float = 60.0) -> tuple:
        """One lock-step sample: publish, wait for its own reply, publish again if late."""
        f = self.publish(k)
        start = sent = time.monotonic()
        while self.stamp(k) not in self.replies:
            assert controller.proc.poll() is None, controller.output()
            assert time.monotonic() - start < timeout, controller.output()
            if time.monotonic() - sent > 0.2:
                self.publish(k)
                self.retransmits += 1
                sent = time.monotonic()
            self.spin()
        return f, self.replies[self.stamp(k)]


#: The plant holds the arm still at q0 while the task moves it: a real cell's frozen joint
#: state, which the safety layer stops on after 25 samples; this stand-in is no such fault.
CONTROLLER_OVERRIDES = {'wrench_frame': 'sensor', 'wrench_frame_id': FRAME_ID,
                        'sensor_angle': SENSOR_ANGLE, 'wrench_sign': 'on_sensor',
                        'frozen_joint_samples': 0}


def start_controller(tmp_path, *more: str) -> NodeProcess:
    extra = ['-p', 'wrench_frame:=sensor', '-p', f'wrench_frame_id:={FRAME_ID}',
             '-p', f'sensor_angle:={SENSOR_ANGLE}', '-p', 'wrench_sign:=on_sensor',
             '-p', 'frozen_joint_samples:=0', *more]
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'controller.log',
                      extra=extra)
    ctl.wait_for('active')
    return ctl


def reference_law() -> GuardedController:
    """Return the package's core law behind its safety layer, configured as the node is."""
    loaded = load_node_config(CONTROLLER_NODE, CONTROLLER_FILES, CONTROLLER_OVERRIDES)
    sections = {type(s).__name__: s for s in loaded}
    return GuardedController(sections['GeometryConfig'], sections['ControllerConfig'],
                             sections['SafetyConfig'], sections['ForceSensorConfig'],
                             sections['TaskConfig'], sections['ApproachConfig'],
                             sections['ScaraLimitsConfig'])


def test_the_contract_states_the_start_this_plant_uses():
    contract = CONTRACT.read_text()
    assert contract.startswith('# The plant contract')
    assert 'q0 = (-0.687349, 1.958424) rad' in contract
    assert 'F = (3.535534, -3.535534) N in the base frame' in contract
    assert 'stamp_ns=' in contract and 'pair_tolerance' in contract
    for topic in ('/joint_states', '/ft_sensor/wrench', '/effort_controller/commands'):
        assert f'`{topic}`' in contract


def test_the_section_iv_start_is_a_preload_of_5_newtons_at_rest_on_the_surface(geometry):
    """The contract's numbers are Section IV's: r_p = 0, f_n = -5 N with k_e = 4000 N/m."""
    from arc_force_control.core.models.surface import normal_force, task_map
    task = task_map(0.0, Q0, (0.0, 0.0), geometry)
    assert task.r[1] == pytest.approx(0.0, abs=1e-6)                    # r_p
    assert 4000.0 * (task.r[0] - 0.0025) == pytest.approx(-5.0, abs=1e-2)  # k_e (r_f - Phi_e)
    assert normal_force(F_BASE, np.pi / 4) == pytest.approx(-5.0, abs=1e-5)
    assert geometry.phi_mean - geometry.phi_amplitude == pytest.approx(np.pi / 4)


def test_a_plant_from_the_contract_alone_drives_the_controller(tmp_path, ros_node):
    ctl = start_controller(tmp_path)
    plant = StandInPlant(ros_node)
    plant.wait_for_controller(ctl)
    law = reference_law()
    sent, expected = [], []
    for k in range(150):
        f, tau = plant.exchange(k, ctl)
        sent.append(tau)
        # the law's time counts from the first sample, whatever the stamps' epoch
        expected.append(law.step(k * T_NS * 1e-9, Q0, (0.0, 0.0), f).tau)
    assert ctl.stop() == 0
    sent, expected = np.array(sent), np.array(expected)
    # the arm is held still, so the law winds up until its torque is a fault: the stop,
    # whose servo holds the still arm with zero torque; the same in the node and in the core,
    # sample for sample
    acting = np.flatnonzero(np.all(sent == 0.0, axis=1))
    first_safe = acting[0] if acting.size else len(sent)
    print('first safe command at sample', first_safe)
    assert first_safe > 40 and np.ptp(sent[:first_safe, 0]) > 1.0  # a law at work
    np.testing.assert_allclose(sent, expected, rtol=1e-9, atol=1e-9)
    assert 'do not pair' not in ctl.output() and 'refused' not in ctl.output()


def test_a_wrench_of_the_wrong_sign_is_reported_and_the_controller_goes_safe(tmp_path, ros_node):
    """The plant reports the force on the surface; the node is told it is on the sensor."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    statuses = []
    ros_node.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: statuses.extend(m.status), 10)
    # the wrench check decides: the still arm's wound-up torque is no fault that stops first
    ctl = start_controller(tmp_path, '-p', 'torque_fault_factor:=100.0')
    plant = StandInPlant(ros_node, sign='on_surface')
    plant.wait_for_controller(ctl)
    sent = [plant.exchange(k, ctl)[1] for k in range(80)]
    deadline = time.monotonic() + 10
    while not any(s.level == DiagnosticStatus.ERROR and 'wrench_sign' in s.message
                  for s in statuses):
        assert time.monotonic() < deadline, [(s.level, s.message) for s in statuses]
        plant.spin(0.1)
    assert ctl.stop() == 0
    assert any(t != (0.0, 0.0) for t in sent[:10])   # it did act at first ...
    # ... and stops after the 5 N pull accumulated 50 N of evidence over the 4 N allowance:
    # the plant stands still at q0, so the hold servo on where it stopped gives zero torque
    assert all(t == (0.0, 0.0) for t in sent[60:])
    errors = [s.message for s in statuses if s.level == DiagnosticStatus.ERROR]
    print(errors[0], '...', errors[-1])
    assert 'wrench_sign' in errors[-1]   # latched: the last word is the wrong sign
    assert any(m.startswith('stop (hold)') for m in errors)  # the stop, not a zero command
