"""
The arm through ROS: the arm sim node and the arm controller node, each its own process.

The controller takes its URDF from the sim's latched /robot_description, the contact force
from the tared wrist F/T wrench; in lock-step every command it sends equals, bit for bit,
the offline loop's with the same force path (tared flange, 30 Hz low-pass). A frame that
is not in the URDF fails its configure with the reason.
"""

import time

from arc_force_control.core.config.urdf_params import (arm_config_dir, ArmSensorConfig,
                                                       load_arm_config, load_arm_plant_config)
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
from arc_force_control.ros import conversions as cv
import numpy as np
import pytest
from test_ros_nodes import node_file, NodeProcess

DURATION = 0.5


def _controller_files(tmp_path, robot, **params):
    return [arm_config_dir() / 'law.yaml', arm_config_dir() / f'{robot}.yaml',
            node_file(tmp_path, 'arc_controller', autostart=True, **params)]


NOISY = {'force_noise': 0.5, 'force_bias': [0.3, -0.2, 0.1], 'seed': 7}


@pytest.mark.parametrize('robot, approach, sensing', [
    ('ur5e', False, {}), ('panda', False, {}), ('ur5e', True, {}), ('panda', False, NOISY)])
def test_lock_step_through_both_nodes_equals_offline(tmp_path, ros_node, robot, approach,
                                                     sensing):
    """
    Pressing from the start; or 1 cm above the table, approaching, the law from contact.

    With a noisy, biased F/T sensor (the sim's stages on its own reading, seeded), too.
    """
    import rclpy
    from std_msgs.msg import Float64MultiArray

    from arc_force_control.core.config.params import ApproachConfig
    from arc_force_control.ros.runtime import QOS
    arm, law = load_arm_config(robot)
    gap = 0.01 if approach else 0.0
    duration = 1.9 if approach else DURATION   # first contact at 1.62 s
    phases = {'start_phase': 'approach'} if approach else {}
    offline = ArmSimulation(arm, law, load_arm_plant_config('a1'), 'arc',
                            ArmSensorConfig.from_params({'force_source': 'flange_tared',
                                                         **sensing}),
                            approach=ApproachConfig(**phases), initial_gap=gap,
                            force_lowpass=30.0)
    tare = [float(v) for v in offline.sim.free_air_force()]
    commands = {}
    sub = ros_node.create_subscription(
        Float64MultiArray, '/effort_controller/commands',
        lambda m: commands.__setitem__(cv.command_stamp(m), tuple(m.data)), QOS)
    # the sim waits for two subscribers of its joint states: the controller and this
    # process, which subscribes only once it hears the controller's commands
    sim = NodeProcess('sim_node',
                      [arm_config_dir() / f'{robot}.yaml',
                       arm_config_dir() / 'scenarios' / 'a1.yaml',
                       node_file(tmp_path, 'arc_sim', duration=duration, min_subscribers=2,
                                 initial_gap=gap, **sensing)],
                      tmp_path / 'sim.log')
    ctl = NodeProcess('arm_controller_node',
                      _controller_files(tmp_path, robot, ft_tare=tare, force_lowpass=30.0,
                                        **phases),
                      tmp_path / 'ctl.log')
    deadline = time.monotonic() + 60.0
    while sub.get_publisher_count() == 0:
        assert ctl.proc.poll() is None and time.monotonic() < deadline, ctl.output()
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    end = time.monotonic() + 0.5   # the controller's side of the match, too
    while time.monotonic() < end:
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    ros_node.create_subscription(JointState, '/joint_states', lambda m: None, QOS)
    ros_node.create_subscription(WrenchStamped, '/ft_sensor/wrench', lambda m: None, QOS)
    deadline = time.monotonic() + 120.0
    while sim.proc.poll() is None:
        assert time.monotonic() < deadline, sim.output() + ctl.output()
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert sim.proc.returncode == 0, sim.output() + ctl.output()
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert ctl.stop() == 0, ctl.output()
    # the exit: the stop, without joint states (the sim is gone) the gravity torque of the
    # last posture, then zero torque (unstamped: they answer no sample), acknowledged
    zero = (0.0,) * len(arm.home)
    end = time.monotonic() + 2.0
    while commands.get(None) != zero and time.monotonic() < end:
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert commands.get(None) == zero, ctl.output()
    assert 'exit: the stop for 0.3 s (0 samples on joint states, ' in ctl.output(), ctl.output()
    assert 'the URDF from /robot_description' in ctl.output()
    n = int(round(duration / 0.002))
    # what arrives is every command from a sample at the very start on (a listener matched
    # a moment after the controller's publisher matched it misses the first ones)
    stamped = [k for k in commands if k is not None]
    first = min(stamped) // 2_000_000
    assert first < 10 and len(stamped) == n + 1 - first, (first, len(stamped))
    for k in range(n + 1):
        stamp = offline.sim.stamp_ns
        tau, row = offline.sample()
        if k >= first:
            np.testing.assert_array_equal(commands[stamp], tau, err_msg=f'sample {k}')
        if k < n:
            offline.advance(tau)
    assert offline.counters.stops == 0 and np.all(offline.sim.output().f_n < 0.0)
    assert offline.guard.supervisor.phase == 'contact'
    if approach:
        assert 'contact made: the law starts by (57)' in ctl.output(), ctl.output()
    print(f'{robot}: {len(commands)} commands through the nodes equal the offline ones')


def test_a_frame_not_in_the_urdf_fails_configure_with_the_reason(tmp_path):
    from arc_force_control.robots import load_urdf
    ctl = NodeProcess('arm_controller_node',
                      _controller_files(tmp_path, 'ur5e', robot_description=load_urdf('ur5e')),
                      tmp_path / 'ctl.log', extra=['-p', 'ft_frame:=no_such_sensor'])
    assert ctl.proc.wait(timeout=60) == 1
    out = ctl.output()
    assert "configure failed: robot_description: the F/T frame 'no_such_sensor' is not in " \
        'the URDF' in out, out


def test_a_wrench_in_another_frame_or_a_nan_gets_the_safe_command(tmp_path, ros_node):
    """
    The controller refuses what it cannot trust, answers a sample seen again the same.

    A refused sample gets the held torque; 25 in a row latch the stop, which without a
    usable joint state holds the last posture's gravity for blind_hold, then sends zero.
    """
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from arc_force_control.robots import load_urdf
    from arc_force_control.ros.runtime import QOS
    arm, law = load_arm_config('ur5e')
    offline = ArmSimulation(arm, law, load_arm_plant_config('a1'), 'arc')
    commands, received = {}, []

    def on_command(m):
        received.append(m)
        commands[cv.command_stamp(m)] = tuple(m.data)
    sub = ros_node.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                       on_command, QOS)
    pub_js = ros_node.create_publisher(JointState, '/joint_states', QOS)
    pub_w = ros_node.create_publisher(WrenchStamped, '/ft_sensor/wrench', QOS)
    ctl = NodeProcess('arm_controller_node',
                      _controller_files(tmp_path, 'ur5e', robot_description=load_urdf('ur5e')),
                      tmp_path / 'ctl.log')
    deadline = time.monotonic() + 60.0
    while sub.get_publisher_count() == 0 or pub_js.get_subscription_count() == 0 \
            or pub_w.get_subscription_count() == 0:
        assert ctl.proc.poll() is None and time.monotonic() < deadline, ctl.output()
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    y = offline.sim.output()
    q, qd = offline.sim.measured_joints()
    names = list(offline.setup.model.joint_names)

    def sample(stamp, frame='ft_sensor', position=q):
        w = cv.make_wrench((0.0, 0.0), frame, stamp)
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in y.ft_force)
        pub_w.publish(w)
        pub_js.publish(cv.make_joint_state(names, position, qd, [0.0] * 6, stamp))
        end = time.monotonic() + 20.0
        while stamp not in commands:
            assert time.monotonic() < end, ctl.output()
            rclpy.spin_once(ros_node, timeout_sec=0.02)
        return commands[stamp]

    first = sample(0)
    assert any(v != 0.0 for v in first)
    # a sample seen again (the sim retransmits a late reply's) gets the same answer again
    count = len(received)
    del commands[0]
    assert sample(0) == first and len(received) == count + 1
    assert sample(2_000_000, frame='base_link') == first    # refused: the held torque
    bad = list(q)
    bad[2] = float('nan')
    for k in range(2, 25):   # refused: the held torque, at most 24 times in a row
        assert sample(2_000_000 * k, position=bad) == first
    # the 25th latches the stop; without a joint state to stop from, the gravity torque
    # of the last accepted posture for blind_hold (50 ms), then zero for the drive to hold
    gravity = offline.guard.gravity(np.array(q))
    blind = [sample(2_000_000 * k, position=bad) for k in range(25, 52)]
    np.testing.assert_allclose(blind[0], gravity, rtol=1e-9, atol=1e-9)
    assert blind[0] != first and all(b == blind[0] for b in blind[:25])
    assert blind[25] == blind[26] == (0.0,) * 6
    assert ctl.stop() == 0
    out = ctl.output()
    assert '25 consecutive samples refused' in out, out
    # (refusals are logged once a second: the NaN's goes unsaid right after the first)
    assert "the wrench is in frame 'base_link', not the F/T sensor's 'ft_sensor'" in out, out
