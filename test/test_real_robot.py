"""
What a real ROS 2 graph needs, through the core and through the nodes.

Sensor frames and bias, task time, pairing, the lifecycle, /diagnostics, QoS, a wrong sign
caught, approach and retract, live references.
"""

import time

from arc_force_control.analysis.demos import run_with_twin
from arc_force_control.core.config.loading import load_run
from arc_force_control.core.config.params import (ApproachConfig, ForceSensorConfig,
                                                  ScaraLimitsConfig, SensorConfig)
from arc_force_control.core.plant.scara_simulate import simulate
from arc_force_control.core.safety.supervisor import PHASE_CODES
from arc_force_control.core.sensing.ft_sensor import ForceFrontEnd, SensorModel
from arc_force_control.ros.bringup import run, RunSpec
import numpy as np
import pytest
from test_ros_nodes import CONTROLLER_FILES, FakeSim, NodeProcess

ZERO = (0.0, 0.0)


# ---------------------------------------------------------------- the force sensor
@pytest.mark.parametrize('frame, sign', [('base', 'on_surface'), ('sensor', 'on_surface'),
                                         ('sensor', 'on_sensor'), ('base', 'on_sensor')])
def test_the_front_end_undoes_the_sensor_model(rng, frame, sign):
    """Sim's sensor frame, sign and bias; the controller's front end configured alike."""
    angle = float(rng.uniform(-3, 3))
    model = SensorModel(SensorConfig(sensor_frame=frame, sensor_angle=angle, sensor_sign=sign,
                                     force_bias=(1.5, -2.5)))
    front = ForceFrontEnd(ForceSensorConfig(wrench_frame=frame, sensor_angle=angle,
                                            wrench_sign=sign), 0.002)
    front.bias = (1.5, -2.5)
    for _ in range(50):
        q = tuple(rng.uniform(-2, 2, size=2))
        f = tuple(rng.normal(scale=30, size=2))
        back = front.surface_force(model.measure(f, q), q)
        np.testing.assert_allclose(back, f, atol=1e-9)


def test_tare_averages_the_bias_and_the_low_pass_filters(rng):
    front = ForceFrontEnd(ForceSensorConfig(tare_samples=400, force_filter='second_order',
                                            force_filter_cutoff=20.0), 0.002)
    noisy = SensorModel(SensorConfig(force_bias=(0.7, -1.2), force_noise=0.5, seed=3))
    front.start_tare()
    done = [front.tare_sample(noisy.measure((0.0, 0.0), (0.0, 1.0))) for _ in range(400)]
    assert done[-1] and not any(done[:-1]) and not front.taring
    np.testing.assert_allclose(front.bias, (0.7, -1.2), atol=0.08)  # 0.5 / sqrt(400) x 3
    raw, out = [], []
    for _ in range(2000):
        f = front.surface_force(noisy.measure((0.0, -20.0), (0.0, 1.0)), (0.0, 1.0))
        y, state = front.filtered(f)
        front.commit(state)
        raw.append(f[1])
        out.append(y[1])
    assert np.std(out[500:]) < 0.35 * np.std(raw[500:])  # 20 Hz of a 250 Hz band
    assert abs(np.mean(out[500:]) + 20.0) < 0.1


def test_a_noisy_run_is_reproducible_and_differs_with_the_seed():
    geometry, plant, ctrl = load_run('s1', 'arc')
    a = simulate(geometry, plant, ctrl, 0.5, sensor=SensorConfig(force_noise=1.0, seed=7))
    b = simulate(geometry, plant, ctrl, 0.5, sensor=SensorConfig(force_noise=1.0, seed=7))
    c = simulate(geometry, plant, ctrl, 0.5, sensor=SensorConfig(force_noise=1.0, seed=8))
    np.testing.assert_array_equal(a['tau1'], b['tau1'])
    assert not np.array_equal(a['tau1'], c['tau1'])


def test_a_wrench_of_the_wrong_sign_is_caught_and_the_controller_goes_safe():
    """The sim reports the force on the sensor, the controller expects the one on the surface."""
    geometry, plant, ctrl = load_run('s1', 'arc')
    log = simulate(geometry, plant, ctrl, 1.0, sensor=SensorConfig(sensor_sign='on_sensor'))
    cmd = np.c_[log['cmd1'], log['cmd2']]
    assert log.meta['counters']['stops'] == 1
    stop = np.asarray(log['stop'])
    latched = int(np.argmax(stop > 0))
    assert 0 < latched < 50 and np.all(stop[latched:] == 1.0)  # until a new activation
    assert np.any(cmd[:latched] != 0.0)
    assert np.all(np.abs(cmd) <= np.asarray(ScaraLimitsConfig().torque_limits))
    qd = np.abs(np.c_[log['qd1'], log['qd2']])
    assert np.all(qd[latched + 250:] < 0.1)  # the stop holds the arm at rest


# ---------------------------------------------------------------- approach, contact, retract
def test_approach_contact_track_retract_hold_offline():
    geometry, plant, ctrl = load_run('s1', 'arc')
    plant = plant.replace(initial_gap=0.01)
    task = ApproachConfig(start_phase='approach', task_duration=3.0)
    log = simulate(geometry, plant, ctrl, 6.0, approach=task)
    phase = np.asarray(log['phase'])
    order = [p for i, p in enumerate(phase) if i == 0 or p != phase[i - 1]]
    assert order == [PHASE_CODES[p] for p in ('approach', 'contact', 'retract', 'hold')]
    contact = int(np.flatnonzero(phase == PHASE_CODES['contact'])[0])
    touch = int(np.flatnonzero(np.asarray(log['in_contact']) == 1.0)[0])
    # off the surface until the approach reaches it; the -1 N threshold, debounced, soon after
    assert 100 < touch <= contact <= touch + 20, (touch, contact)
    t = np.asarray(log['t'])
    track = (phase == PHASE_CODES['contact']) & (t > t[contact] + 2.0)
    assert np.sqrt(np.mean(np.asarray(log['e_f'])[track] ** 2)) < 1.5
    hold = phase == PHASE_CODES['hold']
    assert np.all(np.asarray(log['in_contact'])[hold] == 0.0)


def test_the_impact_peak_stays_under_its_limit_over_a_sweep_of_stiffness():
    """
    The approach's speed limit keeps the first-contact peak below max_impact_force.

    For every surface the law allows (k_e up to 1 / theta_min = 5000 N/m).
    """
    from arc_force_control.core.models.surface import normal_force, SurfaceAngle
    geometry, plant, ctrl = load_run('s1', 'arc')
    task = ApproachConfig(start_phase='approach', approach_speed=1.0, max_impact_force=10.0)
    peaks = {}
    for k_e in (1500.0, 4000.0, 5000.0):
        log = simulate(geometry, plant.replace(initial_gap=0.005, k_e=k_e), ctrl, 1.5,
                       approach=task)
        phase = np.asarray(log['phase'])
        touch = int(np.flatnonzero(np.asarray(log['in_contact']) == 1.0)[0])
        switch = int(np.flatnonzero(phase == PHASE_CODES['contact'])[0])
        f_n = [normal_force((fx, fy), SurfaceAngle.at(t, geometry).phi)
               for fx, fy, t in zip(log['fx'], log['fy'], log['t'])]
        # the impact: from the first touch until the law has acted for 10 ms
        peaks[k_e] = -min(f_n[touch:switch + 6])
    print('first-contact peak force by stiffness [N/m -> N]:', peaks)
    assert all(p <= task.max_impact_force for p in peaks.values()), peaks


# ---------------------------------------------------------------- through the nodes
def test_task_time_not_stamp_time_wall_clock_stamps_give_the_offline_run(tmp_path):
    """A plant stamping like a real driver (1.7e9 s): the law counts from its first sample."""
    result = run(RunSpec('s2', 'arc', 1.0, log_dir=str(tmp_path),
                         sim_params={'stamp_epoch': 1.7e9}))
    geometry, plant, ctrl = load_run('s2', 'arc')
    offline = simulate(geometry, plant, ctrl, 1.0)
    for name in ('tau1', 'tau2', 'theta_hat', 'e_f', 'r_f', 'task_time'):
        np.testing.assert_array_equal(result.columns[name], offline[name], err_msg=name)


def test_inputs_a_few_microseconds_apart_pair_within_the_tolerance(tmp_path, ros_node):
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    ctl.wait_for('active')
    fake = FakeSim(ros_node)
    from arc_force_control.ros import conversions as cv
    for _ in range(5):
        y, stamp = fake.sim.output(), fake.sim.stamp_ns
        fake.pub_w.publish(cv.make_wrench(fake.sim.measured_force(), 'base_link', stamp + 7000))
        fake.pub_js.publish(cv.make_joint_state(['joint1', 'joint2'], y.q, y.qd, ZERO, stamp))
        got = fake.wait_reply(stamp, ctl)  # the reply carries the joint state's stamp
        fake.sim.advance(got)
    assert ctl.stop() == 0
    ctl2 = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c2.log',
                       extra=['-p', 'pair_tolerance:=0.000001'])
    ctl2.wait_for('active')
    fake2 = FakeSim(ros_node)
    deadline, k = time.monotonic() + 20, 0
    while 'do not pair within pair_tolerance' not in ctl2.output():
        assert time.monotonic() < deadline, ctl2.output()
        y, stamp = fake2.sim.output(), fake2.sim.stamp_ns + 2_000_000 * k
        fake2.pub_w.publish(cv.make_wrench(fake2.sim.measured_force(), 'base_link',
                                           stamp + 7000))
        fake2.pub_js.publish(cv.make_joint_state(['joint1', 'joint2'], y.q, y.qd, ZERO,
                                                 stamp))
        k += 1
        import rclpy
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert ctl2.stop() == 0
    assert not fake2.replies


def test_every_lifecycle_transition_from_another_process(tmp_path, ros_node):
    """What is, and is not, published in each state of the managed node."""
    import rclpy
    from lifecycle_msgs.srv import GetState
    from test_fail_safe import _lifecycle
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log',
                      extra=['-p', 'autostart:=false'])
    ctl.wait_for('mode arc')
    getter = ros_node.create_client(GetState, '/arc_controller/get_state')
    assert getter.wait_for_service(timeout_sec=20)

    def state():
        future = getter.call_async(GetState.Request())
        rclpy.spin_until_future_complete(ros_node, future, timeout_sec=10)
        return future.result().current_state.label

    def publishers(topic):
        return [i.node_name for i in ros_node.get_publishers_info_by_topic(topic)]

    def settle(condition, timeout=10.0):
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, ctl.output()
            rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert state() == 'unconfigured'
    assert 'arc_controller' not in publishers('/effort_controller/commands')
    assert _lifecycle(ros_node, 'configure') and state() == 'inactive'
    settle(lambda: 'arc_controller' in publishers('/effort_controller/commands'))
    fake = FakeSim(ros_node)
    fake.publish()  # inactive: inputs are ignored, nothing is sent
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert fake.commands == []
    assert _lifecycle(ros_node, 'activate') and state() == 'active'
    fake.step(ctl)
    fake.step(ctl)
    assert _lifecycle(ros_node, 'deactivate') and state() == 'inactive'
    settle(lambda: fake.commands[-1][1] == ZERO)
    fake.assert_silent()   # inactive: inputs are ignored, nothing is sent
    assert _lifecycle(ros_node, 'cleanup') and state() == 'unconfigured'
    settle(lambda: 'arc_controller' not in publishers('/effort_controller/commands'))
    assert _lifecycle(ros_node, 'unconfigured_shutdown') and state() == 'finalized'
    assert ctl.stop() == 0


def test_diagnostics_name_the_hardware_and_follow_the_state(tmp_path):
    from arc_force_control.analysis.bag import read_bag
    bag = tmp_path / 'diag.mcap'
    run(RunSpec('s1', 'arc', 1.0, record=str(bag), log_dir=str(tmp_path),
                controller_params={'f_nd_offset': -8.0, 'f_nd_amplitude': 15.0}))
    msgs = [m.status[0] for _, m in read_bag(bag, topics=['/diagnostics']).messages[
        '/diagnostics']]
    assert msgs and all(s.hardware_id == 'scara' and s.name == 'arc_controller: control'
                        for s in msgs)
    level = {s.message: s.level for s in msgs}
    lost = [m for m in level if m.startswith('contact lost')]
    assert lost and all(level[m] == 1 for m in lost)  # WARN while contact is lost
    assert level.get('running: contact') == 0 and level.get('running: lost') == 1
    keys = {kv.key for kv in msgs[-1].values}
    assert {'phase', 'force_bias', 'samples', 'watchdog_trips'} <= keys


@pytest.mark.parametrize('input_qos, connects', [('reliable', False), ('best_effort', True)])
def test_a_best_effort_sensor_publisher_reaches_the_controller_if_allowed(
        tmp_path, ros_node, input_qos, connects):
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from rclpy.qos import qos_profile_sensor_data
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log',
                      extra=['-p', f'input_qos:={input_qos}'])
    ctl.wait_for('active')
    pub = ros_node.create_publisher(WrenchStamped, '/ft_sensor/wrench', qos_profile_sensor_data)
    deadline = time.monotonic() + (20 if connects else 3)
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert (pub.get_subscription_count() > 0) == connects
    if not connects:
        ctl.wait_for('incompatible QoS', timeout=10)
    assert ctl.stop() == 0


def test_approach_contact_retract_through_the_nodes_and_the_retract_service(tmp_path):
    from arc_force_control.analysis.bag import read_bag
    bag = tmp_path / 'approach.mcap'
    result = run(RunSpec('s1', 'arc', 5.0, record=str(bag), log_dir=str(tmp_path),
                         controller_params={'start_phase': 'approach', 'task_duration': 2.0},
                         sim_params={'initial_gap': 0.01}))
    geometry, plant, ctrl = load_run('s1', 'arc')
    offline = simulate(geometry, plant.replace(initial_gap=0.01), ctrl, 5.0,
                       approach=ApproachConfig(start_phase='approach', task_duration=2.0))
    for name in ('phase', 'cmd1', 'cmd2', 'tau1'):
        np.testing.assert_array_equal(result.columns[name], offline[name], err_msg=name)
    messages = [m.status[0].message for _, m in read_bag(bag, topics=['/diagnostics'])
                .messages['/diagnostics']]
    assert any(s.startswith('contact made') for s in messages), messages
    assert any(s.startswith('holding off the surface') for s in messages), messages


def test_live_references_are_bumpless_and_a_bad_one_is_refused(tmp_path, ros_node):
    """A force and a motion reference from topics; f_nd >= 0 is refused, the last kept."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    ctl.wait_for('active')
    fake = FakeSim(ros_node)
    pub_f = ros_node.create_publisher(WrenchStamped, '/arc_controller/reference/force', 1)
    pub_m = ros_node.create_publisher(JointTrajectory, '/arc_controller/reference/motion', 1)
    deadline = time.monotonic() + 20
    while pub_f.get_subscription_count() == 0 or pub_m.get_subscription_count() == 0:
        assert time.monotonic() < deadline
        rclpy.spin_once(ros_node, timeout_sec=0.05)

    def force_ref(value):
        msg = WrenchStamped()
        msg.header.frame_id = 'surface'
        msg.wrench.force.x = value
        pub_f.publish(msg)

    fake.reference = None  # the reference law below runs in the node only
    taus = []
    for k in range(400):
        if k == 150:
            force_ref(-30.0)
            motion = JointTrajectory(joint_names=['r_p'])
            motion.points = [JointTrajectoryPoint(positions=[0.05])]
            pub_m.publish(motion)
        if k == 300:
            force_ref(5.0)  # would leave contact
        fake.publish()
        got = fake.wait_reply(fake.sim.stamp_ns, ctl)
        taus.append(got)
        fake.sim.advance(got)
        rclpy.spin_once(ros_node, timeout_sec=0.0)
    ctl.wait_for('reference refused: f_nd = 5 N would leave contact')
    ctl.wait_for('force reference -30 taken')
    assert ctl.stop() == 0
    tau = np.asarray(taus)
    steps = np.abs(np.diff(tau, axis=0))
    normal = steps[50:150].max(axis=0)
    # no jump: a step in tau would show whole in its second difference at the change; the
    # move's fade of the old trajectory's rate only bends tau (a kink, not a step)
    kinks = np.abs(np.diff(tau, n=2, axis=0))
    assert np.all(kinks[146:160].max(axis=0) <= 2.0 * normal), (kinks[146:160], normal)
    assert steps[160:300].max() > 1.5 * normal.max()  # the reference was taken: tau bends


# ---------------------------------------------------------------- bumpless changes, offline
def _twin(scenario, t_change, change, duration=None):
    return run_with_twin(scenario, t_change, change, duration or t_change + 0.01)


@pytest.mark.parametrize('t_change', [3.0, 3.25, 3.4])
def test_a_live_reference_leaves_the_torque_at_its_sample_unchanged(t_change):
    """
    A reference beyond the step size, taken while the paper's references move, is bumpless.

    The move starts from the replaced trajectory's value, rate and acceleration, and the
    filters keep x_r, x_r' and the compensator state: the command at the change's sample is
    the one without the change, to rounding. At t = 3 s r_pd'' is at its largest, at 3.25 s
    r_pd' is.
    """
    def change(t, controller):
        assert 'taken' in controller.set_reference('force', -30.0, t)
        assert 'taken' in controller.set_reference('motion', 0.05, t)
    without, with_, log = _twin('s1', t_change, change, t_change + 1.5)
    assert with_.status == 'ok'
    assert with_.tau == pytest.approx(without.tau, rel=1e-9, abs=1e-9)
    assert log['f_nd'][-1] == -30.0  # taken: the move and the fade are over
    assert np.all(np.asarray(log['in_contact']) == 1.0)


def test_a_small_reference_step_jumps_the_filtered_acceleration_by_omega_squared():
    """
    Within reference_force_step, a change from rest is a step.

    x_r and x_r' stay, f_nr'' jumps by omega^2 times the step (the bound docs/real_robot.md
    states), and nothing else jumps.
    """
    geometry, plant, ctrl = load_run('s1', 'arc')
    seen = {}

    def hook(t, controller):
        law = controller
        if abs(t - 3.0) < 1e-9:
            controller.set_reference('force', -40.0, t)  # from the cosine to rest
        if abs(t - 4.0) < 1e-9:
            seen['before'] = law.state.force_filter.evaluate(t)
            assert 'taken' in controller.set_reference('force', -43.0, t)
        if abs(t - 4.002) < 1e-9:
            seen['after'] = law.state.force_filter.evaluate(4.0)
            seen['desired'] = law.state.force_filter.desired
    simulate(geometry, plant, ctrl, 4.01, before_sample=hook)
    before, after = seen['before'], seen['after']
    assert seen['desired'].duration == 0.0 and seen['desired'].fade == 0.0
    assert before[0] == pytest.approx(-40.0, abs=1e-3) and abs(before[1]) < 1e-3
    assert after[:2] == pytest.approx(before[:2], abs=1e-12)
    assert after[2] - before[2] == pytest.approx(-3.0 * ctrl.filter_omega ** 2, rel=1e-9)


def test_a_gain_change_moves_the_torque_by_exactly_the_gain_times_z2():
    """
    Doubling K_z and K_rs at run time changes u_r at that sample by -(dK_z + dK_rs) z_2 only.

    So |d tau| = |J^T (dK_z + dK_rs) z_2| at the change, the bound docs/nodes.md states.
    """
    geometry, plant, ctrl = load_run('s2', 'arc')
    stiffer = ctrl.replace(k_z=tuple(2 * v for v in ctrl.k_z),
                           k_rs=tuple(2 * v for v in ctrl.k_rs))
    without, with_, _ = _twin('s2', 5.0, lambda t, c: c.reconfigure(stiffer))
    d, z2 = with_.diag, (without.diag.z2_f, without.diag.z2_p)
    assert (d.z2_f, d.z2_p) == (without.diag.z2_f, without.diag.z2_p)
    for i, (u_new, u_old) in enumerate(((d.u_r1, without.diag.u_r1),
                                        (d.u_r2, without.diag.u_r2))):
        dk = (stiffer.k_z[i] - ctrl.k_z[i]) + (stiffer.k_rs[i] - ctrl.k_rs[i])
        assert u_new - u_old == pytest.approx(-dk * z2[i], rel=1e-9, abs=1e-12)
    assert abs(z2[0]) + abs(z2[1]) > 0.0


def test_a_reference_published_again_does_not_restart_its_move():
    """A periodic publisher repeats its target: the move under way goes on unchanged."""
    geometry, plant, ctrl = load_run('s1', 'arc')
    said = {}

    def hook(t, controller):
        if abs(t - 3.0) < 1e-9:
            said['first'] = controller.set_reference('force', -30.0, t)
            said['move'] = controller.state.force_filter.desired
        elif 3.0 < t < 3.3 and round(t / 0.002) % 50 == 0:  # 10 Hz, the same target
            said['again'] = controller.set_reference('force', -30.0, t)
            assert controller.state.force_filter.desired == said['move']
    log = simulate(geometry, plant, ctrl, 3.6, before_sample=hook)
    assert said['first'] == 'force reference -30 taken'
    assert said['again'] == 'force reference -30 already followed'
    assert log['f_nd'][-1] == -30.0
