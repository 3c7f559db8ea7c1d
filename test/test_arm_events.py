"""
No event sequence kills the arm controller: every stop path, transition and service in a row.

The plain ``arm_controller_node`` executable, started with ``--ros-args`` from this process,
which plays the robot in lock-step (the MuJoCo arm of the offline loop, answering each
command with the next sample) and the operator (lifecycle, parameter and task services). In
one run: an approach whose first contact trips a low force ceiling (the stop, logged as an
error after the contact's warning: the sequence that once killed the node), a retract and a
tare refused while stopped, a deactivation that runs the stop to its end command while the
robot keeps sending samples, an activation, a fault drill, another deactivation and
activation, a tare refused in contact, and a shutdown from active. The node is alive after
each step and ends with status 0.
"""

from pathlib import Path
import sys
import time

from arc_force_control.core.config.params import ApproachConfig
from arc_force_control.core.config.urdf_params import (arm_config_dir, ArmSensorConfig,
                                                       load_arm_config, load_arm_plant_config)
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
from arc_force_control.ros import conversions as cv
import numpy as np
import pytest
from test_ros_nodes import node_file, NodeProcess

pytest.importorskip('pinocchio')
pytest.importorskip('mujoco')

EXECUTABLE = Path(sys.executable).parent / 'arm_controller_node'


class LockStepArm:
    """This process as the arm: each stamped command advances the plant and sends a sample."""

    def __init__(self, ros_node, gap: float):
        from geometry_msgs.msg import WrenchStamped
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        from arc_force_control.ros.runtime import QOS
        arm, law = load_arm_config('ur5e')
        self.offline = ArmSimulation(arm, law, load_arm_plant_config('a1', robot='ur5e'), 'arc',
                                     ArmSensorConfig(force_source='flange_tared'),
                                     approach=ApproachConfig(start_phase='approach'),
                                     initial_gap=gap)
        self.sim = self.offline.sim
        self.names = list(self.offline.setup.model.joint_names)
        self.tare = [float(v) for v in self.sim.free_air_force()]
        self.node = ros_node
        self.pub_js = ros_node.create_publisher(JointState, '/joint_states', QOS)
        self.pub_w = ros_node.create_publisher(WrenchStamped, '/ft_sensor/wrench', QOS)
        self.commands = []      # (stamp, torque) in order of arrival
        self.answered = set()
        self.running = True     # False: the commands are taken, the plant not advanced
        ros_node.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                     self._on_command, QOS)

    def publish(self):
        """Send the current sample: its wrench in the sensor's frame, its joint state."""
        stamp = self.sim.stamp_ns
        f_ft, _ = self.sim.measured_wrench()
        w = cv.make_wrench((0.0, 0.0), 'ft_sensor', stamp)
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in f_ft)
        q, qd = self.sim.measured_joints()
        self.pub_w.publish(w)
        self.pub_js.publish(cv.make_joint_state(self.names, q, qd, [0.0] * len(q), stamp))

    def _on_command(self, msg):
        stamp = cv.command_stamp(msg)
        self.commands.append((stamp, tuple(msg.data)))
        if stamp is None or stamp != self.sim.stamp_ns or stamp in self.answered:
            return
        self.answered.add(stamp)
        if self.running:
            self.sim.advance(np.array(msg.data))
            self.publish()

    def spin(self, seconds: float, ctl=None, until=None):
        import rclpy
        end = time.monotonic() + seconds
        while time.monotonic() < end and not (until and until()):
            if ctl is not None:
                assert ctl.proc.poll() is None, ctl.output()
            rclpy.spin_once(self.node, timeout_sec=0.01)


def _call(ros_node, client, request, arm, ctl, timeout=20.0):
    """Call a service while this process goes on playing the arm; return the response."""
    assert client.wait_for_service(timeout_sec=timeout), ctl.output()
    future = client.call_async(request)
    arm.spin(timeout, ctl, until=future.done)
    assert future.done(), ctl.output()
    return future.result()


def test_every_stop_path_transition_and_service_in_one_run(tmp_path, ros_node):
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from std_srvs.srv import Trigger
    arm = LockStepArm(ros_node, gap=0.005)
    cell = node_file(tmp_path, 'arc_controller', autostart=True, start_phase='approach',
                     ft_tare=arm.tare, force_lowpass=30.0,
                     robot_description=arm.offline.arm.load_urdf())
    files = [arm_config_dir() / 'law.yaml', arm_config_dir() / 'ur5e.yaml', cell]
    args = [a for f in files for a in ('--params-file', str(f))]
    command = [str(EXECUTABLE), '--ros-args', *args]
    ctl = NodeProcess('arm_controller_node', [], tmp_path / 'ctl.log', command=command)
    change = ros_node.create_client(ChangeState, '/arc_controller/change_state')
    params = ros_node.create_client(SetParameters, '/arc_controller/set_parameters')
    retract = ros_node.create_client(Trigger, '/arc_controller/retract')
    tare = ros_node.create_client(Trigger, '/arc_controller/tare')

    def transition(name):
        request = ChangeState.Request()
        request.transition.id = getattr(Transition, f'TRANSITION_{name.upper()}')
        return _call(ros_node, change, request, arm, ctl).success

    def drill(value):
        request = SetParameters.Request()
        request.parameters = [Parameter(name='fault_drill', value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value=value))]
        return _call(ros_node, params, request, arm, ctl).results[0].successful

    def trigger(client):
        return _call(ros_node, client, Trigger.Request(), arm, ctl).success

    def run_until(text, seconds=60.0):
        end = time.monotonic() + seconds
        while text not in ctl.output():
            if not arm.commands or arm.commands[-1][0] != arm.sim.stamp_ns:
                arm.publish()   # the first sample, or one whose reply was lost: again
            arm.spin(0.5, ctl, until=lambda: text in ctl.output())
            assert time.monotonic() < end, ctl.output()

    deadline = time.monotonic() + 60.0
    while arm.pub_js.get_subscription_count() == 0 or arm.pub_w.get_subscription_count() == 0:
        assert ctl.proc.poll() is None and time.monotonic() < deadline, ctl.output()
        arm.spin(0.05)
    ctl.wait_for('active: sending torque', 60.0)
    # 1. the approach to first contact (a warning), then a fault drill: the stop (an error
    #    after the warning: the sequence that once killed the node)
    run_until('contact made')
    arm.spin(0.2, ctl)
    assert drill('law_exception')
    run_until('stop (hold): the law failed: RuntimeError: a fault drill')
    assert drill('none')
    # 2. stopped: a retract is refused
    assert not trigger(retract)
    # 3. deactivated while the arm keeps sending samples: the stop answers them, then zero
    answered = len(arm.answered)
    assert transition('deactivate')
    # the stop answers the samples of its 0.3 s hold: about 55 on a quiet machine (a 5 ms
    # gap and the round trip each), 48 seen under load; a node that sent zero at once would
    # answer none
    assert len(arm.answered) > answered + 25, (len(arm.answered), answered)
    assert arm.commands[-1] == (None, (0.0,) * 6), arm.commands[-3:]
    ctl.wait_for('deactivated: the stop for 0.3 s (')
    # 4. inactive: the tare may be taken; no wrench comes before the activation, which
    #    abandons it (the law may press from then on)
    assert trigger(tare)
    # 5. active again, the stop released, the law in contact: the tare refused, a retract
    #    taken, out to the hold
    assert transition('activate')
    assert 'tare abandoned: activated before it was done' in ctl.output()
    arm.publish()
    arm.spin(0.3, ctl)
    assert not trigger(tare)
    assert trigger(retract)
    run_until('holding off the surface')
    # 6. a lifecycle cycle and a shutdown from active, the arm sending samples throughout
    assert transition('deactivate') and transition('activate')
    arm.publish()
    arm.spin(0.3, ctl)
    assert transition('active_shutdown')
    arm.spin(0.2, ctl)
    assert ctl.stop() == 0, ctl.output()
    out = ctl.output()
    assert 'Traceback' not in out and 'died' not in out, out
    assert out.count('shut down: the stop for 0.3 s') == 1, out
    print(out[-1500:])


def test_a_stop_at_first_contact_through_both_nodes(tmp_path):
    """An approach from 5 mm with a 15 N ceiling: the ceiling's stop, and both nodes end well."""
    from arc_force_control.ros.bringup import run, RunSpec
    result = run(RunSpec('a1', 'arc', duration=2.0, robot='ur5e',
                         controller_params={'start_phase': 'approach', 'max_contact_force': 15.0},
                         sim_params={'initial_gap': 0.005}, log_dir=str(tmp_path)))
    log = result.controller_log
    assert 'contact made' in log and 'exceeds the force ceiling 15 N' in log, log
    assert log.index('contact made') < log.index('exceeds the force ceiling'), log
    assert 'Traceback' not in log, log
