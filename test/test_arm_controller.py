"""
The arm controller node driven from another process: tare, extra joints, references, real time.

Each test starts the node as its own process and talks to it over topics and services, as a
driver, a planner and an operator would.
"""

import time

from arc_force_control.core.config.params import SafetyConfig
from arc_force_control.core.config.urdf_params import (arm_config_dir, ArmSensorConfig,
                                                       load_arm_config, load_arm_plant_config)
from arc_force_control.core.law.urdf_setup import build_arm_law
from arc_force_control.core.models.surface_path import blend_time, corner_cut
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
from arc_force_control.core.safety.guard import ArmGuard
from arc_force_control.core.sensing.tool_wrench import ToolWrench
from arc_force_control.robots import load_urdf
from arc_force_control.ros import conversions as cv
import numpy as np
import pytest
from test_fail_safe import _lifecycle
from test_ros_nodes import node_file, NodeProcess


def _files(tmp_path, robot='ur5e', **params):
    return [arm_config_dir() / 'law.yaml', arm_config_dir() / f'{robot}.yaml',
            node_file(tmp_path, 'arc_controller', **params)]


def _sim_tare(robot='ur5e'):
    """Return the sim's F/T reading in free air at the start posture (what ~/tare finds)."""
    arm, law = load_arm_config(robot)
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1'),
                        sensor=ArmSensorConfig(force_source='flange_tared'))
    return [float(v) for v in sim.sim.free_air_force()]


def _spin_until(ros_node, condition, what, timeout=20.0):
    import rclpy
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, what()
        rclpy.spin_once(ros_node, timeout_sec=0.02)


def _trigger(ros_node, service):
    import rclpy
    from std_srvs.srv import Trigger
    client = ros_node.create_client(Trigger, service)
    assert client.wait_for_service(timeout_sec=20.0)
    future = client.call_async(Trigger.Request())
    rclpy.spin_until_future_complete(ros_node, future, timeout_sec=10.0)
    return future.result()


def test_tare_extra_joints_and_repeated_names(tmp_path, ros_node):
    """
    ~/tare averages wrenches in free air; a JointState with more joints is read by name.

    The first command equals the law's own, computed here from the same inputs with the
    tare the node reported; a tare in contact and a joint named twice are refused.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from arc_force_control.ros.runtime import QOS
    arm, law = load_arm_config('ur5e')
    urdf = load_urdf('ur5e')
    commands, status = {}, []
    ros_node.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                 lambda m: commands.__setitem__(cv.command_stamp(m),
                                                                tuple(m.data)), QOS)
    ros_node.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: status.extend(s.message for s in m.status), QOS)
    pub_js = ros_node.create_publisher(JointState, '/joint_states', QOS)
    pub_w = ros_node.create_publisher(WrenchStamped, '/ft_sensor/wrench', QOS)
    ctl = NodeProcess('arm_controller_node',
                      _files(tmp_path, robot_description=urdf, autostart=False, tare_samples=20),
                      tmp_path / 'ctl.log')
    ctl.wait_for('mode arc')
    assert _lifecycle(ros_node, 'configure')
    _spin_until(ros_node, lambda: pub_w.get_subscription_count() > 0
                and pub_js.get_subscription_count() > 0, ctl.output)
    got = _trigger(ros_node, '/arc_controller/tare')
    assert got.success and 'averaging the next 20 wrenches' in got.message
    tare = (1.5, -2.0, 3.25)
    k = [0]

    def tared():   # inactive, in free air: the sensor reads the tool side's weight
        w = cv.make_wrench((0.0, 0.0), 'ft_sensor', 1000 * k[0])
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = tare
        pub_w.publish(w)   # one at a time: the input keeps the newest only
        k[0] += 1
        return any(s.startswith('tare done') for s in status)
    _spin_until(ros_node, tared, ctl.output)
    assert 'tare done: ft_tare = (1.5, -2, 3.25) N' in status
    assert _lifecycle(ros_node, 'activate')

    offline = ArmSimulation(arm, law, load_arm_plant_config('a1'))
    y = offline.sim.output()
    q, qd = offline.sim.measured_joints()
    names = list(offline.setup.model.joint_names)
    urdf_tool = ToolWrench(offline.setup.model, arm.ft_frame, urdf)
    # the sensor's reading of the contact force the plant has, plus the tared-out weight
    f_ft = urdf_tool.sensor_rotation(q).T @ (offline.setup.plane.normal * y.f_n) + tare

    def sample(stamp, joint_names, q_, qd_):
        w = cv.make_wrench((0.0, 0.0), 'ft_sensor', stamp)
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in f_ft)
        pub_w.publish(w)
        pub_js.publish(cv.make_joint_state(joint_names, q_, qd_, [0.0] * len(q_), stamp))
        _spin_until(ros_node, lambda: stamp in commands, ctl.output)
        return commands[stamp]

    # the driver's order, and a gripper joint the law does not know
    order = [4, 0, 5, 2, 1, 3]
    first = sample(0, [names[i] for i in order] + ['finger_joint'],
                   [q[i] for i in order] + [0.01], [qd[i] for i in order] + [0.0])
    setup = build_arm_law(arm, law, urdf)
    guard = ArmGuard(setup, SafetyConfig(), law.sample_period,
                     abs(law.f_nd_offset) + abs(law.f_nd_amplitude),
                     (arm.payload_mass_min, arm.payload_mass_max, arm.payload_inertia_max),
                     law.delta_e)
    tool = ToolWrench(setup.model, arm.ft_frame, urdf)
    force = tool.sensor_rotation(q) @ (f_ft - np.array(tare))
    np.testing.assert_array_equal(first, guard.step(0.0, q, qd, force).tau)
    for k in range(1, 6):   # in contact after the debounce
        sample(2_000_000 * k, names, q, qd)
    got = _trigger(ros_node, '/arc_controller/tare')
    assert not got.success and 'not holding off the surface (phase contact)' in got.message
    held = commands[2_000_000 * 5]
    assert sample(12_000_000, names + [names[0]], list(q) + [0.0], list(qd) + [0.0]) == held
    assert ctl.stop() == 0
    assert f"names joint(s) ['{names[0]}'] more than once" in ctl.output()


def test_a_path_and_a_force_through_the_nodes_one_refused(tmp_path, ros_node):
    """The arm sim and the controller in lock-step; a planner sends references on topics."""
    from geometry_msgs.msg import PoseStamped, WrenchStamped
    from nav_msgs.msg import Path
    from sensor_msgs.msg import JointState

    from arc_force_control.ros.runtime import QOS
    duration = 1.6
    internals = []
    sub = ros_node.create_subscription(JointState, '/arc_controller/internals',
                                       internals.append, QOS)
    ref_qos = 1
    pub_path = ros_node.create_publisher(Path, '/arc_controller/reference/path', ref_qos)
    pub_force = ros_node.create_publisher(WrenchStamped, '/arc_controller/reference/force',
                                          ref_qos)
    ctl = NodeProcess('arm_controller_node',
                      _files(tmp_path, autostart=True, path_radius=0.0, ft_tare=_sim_tare(),
                             force_lowpass=30.0),
                      tmp_path / 'ctl.log')
    sim = NodeProcess('sim_node',
                      [arm_config_dir() / 'ur5e.yaml', arm_config_dir() / 'scenarios' / 'a1.yaml',
                       node_file(tmp_path, 'arc_sim', duration=duration, min_subscribers=2)],
                      tmp_path / 'sim.log')

    def path(points, frame='surface'):
        msg = Path()
        msg.header.frame_id = frame
        for x, y, z in points:
            pose = PoseStamped()
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = x, y, z
            pose.pose.orientation.w = 1.0
            msg.poses.append(pose)
        return msg
    # the sim starts once this process, too, subscribes its joint states: after the
    # controller's internals and reference topics have matched here
    _spin_until(ros_node, lambda: sub.get_publisher_count() and pub_path.get_subscription_count()
                and pub_force.get_subscription_count(), ctl.output, timeout=60.0)
    ros_node.create_subscription(JointState, '/joint_states', lambda m: None, QOS)
    ros_node.create_subscription(WrenchStamped, '/ft_sensor/wrench', lambda m: None, QOS)
    _spin_until(ros_node, lambda: len(internals) > 50, lambda: sim.output() + ctl.output())
    pub_path.publish(path([(0.02, 0.0, 0.01)]))     # 1 cm above the surface: refused
    pub_path.publish(path([(0.02, 0.0, 0.0)], frame='base_link'))   # refused: its frame
    _spin_until(ros_node, lambda: 'base_link' in ctl.output(), ctl.output)
    pub_path.publish(path([(0.02, 0.0, 0.0), (0.0, 0.0, 0.0)]))
    force = cv.make_wrench((0.0, 0.0), 'surface', 0)
    force.wrench.force.z = -25.0
    pub_force.publish(force)
    _spin_until(ros_node, lambda: sim.proc.poll() is not None, lambda: sim.output(),
                timeout=120.0)
    assert sim.proc.returncode == 0, sim.output() + ctl.output()
    assert ctl.stop() == 0
    out = ctl.output()
    assert 'reference refused: path point 0 is +0.01 m off the surface' in out, out
    assert "reference refused: path in frame(s) ['base_link'], not 'surface'" in out, out
    assert 'path taken: 2 segments, 0.04 m at 0.05 m/s' in out, out
    assert 'force reference taken: f_nd -> -25 N' in out, out
    cols = cv.internals_to_columns(internals)
    r_pd, r_t1 = np.array(cols['r_pd1']), np.array(cols['r2'])
    k = int(np.argmax(r_pd))
    print(f'desired t1 peaks at {r_pd[k] * 1e3:.3f} mm; the tool follows it within '
          f'{np.abs(r_t1 - r_pd)[k - 200:].max() * 1e3:.3f} mm')
    # there and back: the reversal cut by 5 v h / 16
    cut = corner_cut(0.05, blend_time(0.05, 0.5))
    assert abs(r_pd[k] - (0.02 - cut)) < 1e-6 and abs(r_pd[-1]) < 1e-6
    assert np.abs(r_t1 - r_pd)[k - 200:].max() < 1.5e-3
    assert cols['f_nd'][-1] == -25.0


def test_real_time_through_both_nodes_with_the_watchdog(tmp_path):
    """Both in real time: the controller's watchdog trips only once the sim has stopped."""
    duration = 0.6
    ctl = NodeProcess('arm_controller_node',
                      _files(tmp_path, autostart=True, timing='realtime', ft_tare=_sim_tare(),
                             force_lowpass=30.0),
                      tmp_path / 'ctl.log')
    sim = NodeProcess('sim_node',
                      [arm_config_dir() / 'ur5e.yaml', arm_config_dir() / 'scenarios' / 'a1.yaml',
                       node_file(tmp_path, 'arc_sim', duration=duration, timing='realtime',
                                 realtime_priority=0)],
                      tmp_path / 'sim.log')
    assert sim.proc.wait(timeout=120) == 0, sim.output() + ctl.output()
    time.sleep(0.3)   # past the watchdog's 50 ms: it trips once the samples stop
    assert ctl.stop() == 0, ctl.output()
    out = ctl.output()
    samples = int(round(duration / 0.002)) + 1
    assert f'run complete: {samples} samples' in sim.output(), sim.output()
    answered = int(out.split(' samples answered')[0].rsplit(' ', 1)[1])
    line = [s for s in out.splitlines() if 'arrivals:' in s][0]
    print(f'{answered} of {samples} samples answered; {line}')
    assert answered >= 0.8 * samples, out
    assert '1 watchdog trips (0 with the inputs back after it, mid-run)' in line, out


def test_a_drive_that_compensates_gravity_and_a_sensor_that_reads_the_reaction(
        tmp_path, ros_node):
    """
    drive_gravity: arm takes g_0(q) of the URDF's links off; ft_sign: tool_on_robot negates.

    A law whose arm is unknown (unknown: base) refuses drive_gravity: arm.
    """
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from arc_force_control.ros.runtime import QOS
    arm, law = load_arm_config('ur5e')
    urdf = load_urdf('ur5e')
    commands = {}
    ros_node.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                 lambda m: commands.__setitem__(cv.command_stamp(m),
                                                                tuple(m.data)), QOS)
    pub_js = ros_node.create_publisher(JointState, '/joint_states', QOS)
    pub_w = ros_node.create_publisher(WrenchStamped, '/ft_sensor/wrench', QOS)
    ctl = NodeProcess('arm_controller_node',
                      _files(tmp_path, robot_description=urdf, autostart=True,
                             drive_gravity='arm', ft_sign='tool_on_robot'), tmp_path / 'ctl.log')
    _spin_until(ros_node, lambda: pub_w.get_subscription_count() > 0
                and pub_js.get_subscription_count() > 0, ctl.output)
    offline = ArmSimulation(arm, law, load_arm_plant_config('a1'))
    y = offline.sim.output()
    q, qd = offline.sim.measured_joints()
    setup = offline.setup
    tool = ToolWrench(setup.model, arm.ft_frame, urdf)
    force = setup.plane.normal * y.f_n
    w = cv.make_wrench((0.0, 0.0), 'ft_sensor', 0)
    w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (   # the reaction: negated
        -float(v) for v in tool.sensor_rotation(q).T @ force)
    pub_w.publish(w)
    pub_js.publish(cv.make_joint_state(list(setup.model.joint_names), q, qd, [0.0] * 6, 0))
    _spin_until(ros_node, lambda: 0 in commands, ctl.output)
    assert ctl.stop() == 0
    guard = ArmGuard(build_arm_law(arm, law, urdf), SafetyConfig(), law.sample_period,
                     abs(law.f_nd_offset) + abs(law.f_nd_amplitude),
                     (arm.payload_mass_min, arm.payload_mass_max, arm.payload_inertia_max),
                     law.delta_e)
    tau = guard.step(0.0, q, qd, tool.sensor_rotation(q) @ (tool.sensor_rotation(q).T @ force))
    zero = np.zeros(6)
    g0 = guard.setup.dynamics.regressor(q, zero, zero, zero)[1]
    assert np.linalg.norm(g0) > 10.0    # the links' gravity is tens of N m
    np.testing.assert_allclose(commands[0], tau.tau - g0, rtol=0.0, atol=1e-12)
    bad = NodeProcess('arm_controller_node',
                      _files(tmp_path, robot_description=urdf, autostart=True,
                             drive_gravity='arm'), tmp_path / 'bad.log',
                      extra=['-p', 'unknown:=base'])   # after the files: it wins
    assert bad.proc.wait(timeout=60) == 1
    assert 'drive_gravity = arm needs unknown = payload' in bad.output(), bad.output()


def _in_process_node(**params):
    """Return a configured, active ArmControllerNode in this process and its sent torques."""
    from rclpy.parameter import Parameter

    from arc_force_control.core.config.params import read_params_files
    from arc_force_control.ros.arm_controller_node import ArmControllerNode
    values = read_params_files([arm_config_dir() / 'law.yaml', arm_config_dir() / 'ur5e.yaml'],
                               'arc_controller')
    values.update(robot_description=load_urdf('ur5e'), **params)
    node = ArmControllerNode(parameter_overrides=[
        Parameter(k, value=list(v) if isinstance(v, tuple) else v) for k, v in values.items()])
    node.trigger_configure()
    node.trigger_activate()
    sent = []
    node.pub_cmd.publish = lambda msg: sent.append((cv.command_stamp(msg), tuple(msg.data)))
    return node, sent


def _sample(node, stamp, q, qd, force, frame='ft_sensor'):
    """Feed one sample (joint state and wrench records) to the node's pairing."""
    from arc_force_control.cdr import Header, JointStateRecord, Stamp, WrenchRecord
    header = Header(Stamp(stamp // 1_000_000_000, stamp % 1_000_000_000), '')
    names = list(node.joints)
    node._on_joint_state(JointStateRecord(header, names, tuple(q), tuple(qd), (0.0,) * 6))
    node._on_wrench(WrenchRecord(Header(header.stamp, frame), tuple(force)))


def test_drive_gravity_on_every_command_and_the_watchdog_takes_no_sample(ros_node):
    """
    In this process: the node's own logic, sample by sample.

    With drive_gravity: arm, a sample refused before any accepted one holds the posture read
    (its gravity with the nominal estimates, less the drive's g_0), the held command of a
    refused sample is the last one sent, and every computed one is the law's less g_0; the
    watchdog latches the stop, and its command's made-up stamp does not stop the real sample
    of that stamp from being answered (by the stop, from its joints).
    """
    node, sent = _in_process_node(drive_gravity='arm')
    try:
        offline = ArmSimulation(*load_arm_config('ur5e'), load_arm_plant_config('a1'))
        y = offline.sim.output()
        q, qd = offline.sim.measured_joints()
        tool = ToolWrench(offline.setup.model, 'ft_sensor', load_urdf('ur5e'))
        f_ft = tool.sensor_rotation(q).T @ (offline.setup.plane.normal * y.f_n)
        _sample(node, 0, q, qd, f_ft, frame='base_link')   # refused before any accepted one
        zero = np.zeros(6)
        g0 = node.setup.dynamics.regressor(q, zero, zero, zero)[1]
        assert sent[-1][0] == 0
        np.testing.assert_allclose(sent[-1][1], node.guard.gravity(q) - g0, atol=1e-12)
        _sample(node, 2_000_000, q, qd, f_ft)
        first = np.array(sent[-1][1])
        law = node.guard.layer.last_command
        np.testing.assert_allclose(first, np.array(law) - g0, atol=1e-12)
        _sample(node, 4_000_000, q, qd, f_ft, frame='base_link')   # refused: held
        np.testing.assert_allclose(sent[-1][1], first, atol=1e-12)
        node._watchdog_expired(0)   # the blind fallback, stamped 6 ms: it answers no sample
        assert sent[-1][0] == 6_000_000 and node.guard.stop.active
        assert 'watchdog: no joint state and wrench' in node.guard.stop.reason
        count = len(sent)
        _sample(node, 6_000_000, q, qd, f_ft)   # the real sample of that stamp is answered
        assert len(sent) == count + 1 and sent[-1][0] == 6_000_000
        assert node.computed == 1 and node.guard.counters.stop_samples >= 2
    finally:
        node.destroy_node()


def test_the_joint_selector_reads_by_name_and_checks_again_when_the_names_change():
    """Extra and reordered joints are read by name; a missing or repeated one is refused."""
    import re
    from types import SimpleNamespace as Msg

    import pytest

    from arc_force_control.ros.arm_controller_node import JointSelector
    read = JointSelector(['a', 'b'])
    q, qd = read(Msg(name=['x', 'b', 'a'], position=[9.0, 2.0, 1.0], velocity=[0.0, 4.0, 3.0]))
    assert q.tolist() == [1.0, 2.0] and qd.tolist() == [3.0, 4.0]
    q, _ = read(Msg(name=['a', 'b'], position=[5.0, 6.0], velocity=[0.0, 0.0]))   # reordered
    assert q.tolist() == [5.0, 6.0]
    for names, why in ((['a', 'x'], "lacks joint(s) ['b']"), (['a', 'b', 'b'], "['b'] more")):
        for _ in range(2):   # refused again: a refused name list is not remembered as good
            with pytest.raises(cv.InputError, match=re.escape(why)):
                read(Msg(name=names, position=[0.0] * len(names), velocity=[0.0] * len(names)))
    with pytest.raises(cv.InputError, match='do not match'):
        read(Msg(name=['a', 'b'], position=[0.0], velocity=[0.0, 0.0]))
    with pytest.raises(cv.InputError, match='not finite'):
        read(Msg(name=['a', 'b'], position=[0.0, float('nan')], velocity=[0.0, 0.0]))
    q, _ = read(Msg(name=['b', 'a'], position=[7.0, 8.0], velocity=[0.0, 0.0]))
    assert q.tolist() == [8.0, 7.0]   # a refused message left the selector working


def test_an_activation_no_sample_follows_is_said_once_and_sends_nothing(ros_node):
    """Real time, active, nothing comes for the input timeout: an error, once; no torque."""
    node, sent = _in_process_node(timing='realtime')
    statuses = []
    node.pub_status.publish = lambda msg: statuses.extend(s.message for s in msg.status)
    try:
        node._no_sample_yet()   # within the timeout: nothing to say
        assert statuses == []
        node._since -= 10 ** 9   # a second ago
        node._no_sample_yet()
        node._no_sample_yet()
        said = [s for s in statuses if 'no joint state and wrench since the activation' in s]
        assert len(said) == 1 and sent == [], (statuses, sent)
    finally:
        node.destroy_node()


def test_a_tare_taken_away_from_the_home_orientation_is_measured_for_a_warning(ros_node):
    """The sensor's rotation between the tare's posture and home: 0 at home, the wrist's."""
    from arc_force_control.cdr import Header, JointStateRecord, Stamp
    node, _ = _in_process_node()
    try:
        names = list(node.joints)

        def posture(q):
            node._tare_js = JointStateRecord(Header(Stamp(0, 0), ''), names, tuple(q),
                                             (0.0,) * 6, (0.0,) * 6)
            return node._tare_tilt()
        home = np.array(node.setup.home)
        assert posture(home) < 1e-9
        turned = home.copy()
        turned[4] += 0.1   # wrist 2 by 0.1 rad: the sensor's axes turn by as much
        assert posture(turned) == pytest.approx(0.1, abs=1e-9)
    finally:
        node.destroy_node()
