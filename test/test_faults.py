"""Fault injection from separate processes: malformed inputs, invalid parameters, watchdog."""

import math
import re
import signal
import time

from arc_force_control.core.config.loading import load_run
from arc_force_control.core.config.params import (ControllerConfig, GeometryConfig,
                                                  ScaraLimitsConfig, specs)
from arc_force_control.core.plant.scara_simulate import Simulator
import numpy as np
import pytest
from test_ros_nodes import (CONTROLLER_FILES, FakeSim, node_file, NodeProcess,
                            parameter_client, SIM_FILES, wait_for_samples)

LIMITS = ScaraLimitsConfig().torque_limits


def _connect(ros_node, pubs=(), subs=(), timeout=20.0):
    """Spin until every publisher has a subscriber and every subscription a publisher."""
    import rclpy
    deadline = time.monotonic() + timeout
    while any(p.get_subscription_count() == 0 for p in pubs) or \
            any(s.get_publisher_count() == 0 for s in subs):
        assert time.monotonic() < deadline, 'the controller did not connect'
        rclpy.spin_once(ros_node, timeout_sec=0.05)


def realtime_controller(tmp_path, ros_node, keep):
    """
    Start a real-time controller and play its plant from this process.

    Returns (controller, Simulator, commands received, statuses kept by ``keep`` from each
    /diagnostics message, the joint state and wrench publishers), once all are connected.
    """
    from arc_force_control.ros.runtime import QOS
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    files = CONTROLLER_FILES + [node_file(tmp_path, 'arc_controller', timing='realtime')]
    ctl = NodeProcess('controller_node', files, tmp_path / 'c.log')
    ctl.wait_for('active')
    geometry, plant, _ = load_run('s1', 'arc')
    commands, status = [], []
    pub_js = ros_node.create_publisher(JointState, '/joint_states', QOS)
    pub_w = ros_node.create_publisher(WrenchStamped, '/ft_sensor/wrench', QOS)
    sub_cmd = ros_node.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                           lambda m: commands.append(tuple(m.data)), QOS)
    sub_status = ros_node.create_subscription(DiagnosticArray, '/diagnostics',
                                              lambda m: status.append(keep(m)), QOS)
    _connect(ros_node, (pub_js, pub_w), (sub_cmd, sub_status))
    return ctl, Simulator(geometry, plant), commands, status, pub_js, pub_w


def _longest_zero_run(commands):
    """(start, length) of the longest run of consecutive zero commands."""
    best, start, run = (0, 0), 0, 0
    for i, c in enumerate(commands):
        if c == (0.0, 0.0):
            start, run = (i, 1) if run == 0 else (start, run + 1)
            best = max(best, (run, start))
        else:
            run = 0
    return best[1], best[0]


def test_malformed_inputs_never_reach_the_law_or_the_robot(tmp_path, ros_node):
    """
    1000+ malformed or impossible messages between valid samples, from another process.

    Every command is finite, within the limits and equal to that of a guarded law that saw
    only the valid samples (so a rejected message changed no state); a sample whose joint
    state is impossible (q2 at the elbow singularity) is answered with the safe command; a
    message stamped far in the future locks nothing out; the node stays up. The controller's
    inputs keep only the newest message, so some malformed ones are overwritten before the
    controller takes them: each is either rejected or never seen, never used.
    """
    from arc_force_control.ros import conversions as cv
    from sensor_msgs.msg import JointState

    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    ctl.wait_for('active')
    rng = np.random.default_rng(5)
    fake = FakeSim(ros_node)
    sim, pub_js, pub_w = fake.sim, fake.pub_js, fake.pub_w
    joints = ['joint1', 'joint2']
    bad = {'nan': math.nan, 'inf': math.inf, '-inf': -math.inf}
    kinds = ['js_nan_position', 'js_inf_velocity', 'js_missing_name', 'js_unknown_name',
             'js_repeated_name', 'js_short_position', 'js_long_velocity', 'wrench_nan',
             'wrench_inf_z', 'js_backwards', 'wrench_backwards', 'js_singular', 'js_too_fast',
             'js_outside', 'wrench_too_large', 'js_future']
    tried = dict.fromkeys(kinds, 0)
    last_valid = None
    previous = (0.0, 0.0)   # the last command received
    k = safe_replies = 0
    while sum(tried.values()) < 1000:
        y = sim.output()
        stamp = sim.stamp_ns
        for _ in range(rng.integers(3, 8)):  # malformed messages before the valid pair
            kind = kinds[rng.integers(len(kinds))]
            if kind.endswith('backwards') and last_valid is None:
                continue
            if kind in ('js_singular', 'js_too_fast', 'js_outside') and last_valid is None:
                # before any accepted sample a dangerous joint state is a state, not a glitch
                # (nothing to compare it with): the layer's to refuse and then stop on
                # (test_stop.py), not malformed
                continue
            tried[kind] += 1
            q, qd = list(y.q), list(y.qd)
            names = list(joints)
            s = stamp + 1  # a stamp the valid pair will not use
            if kind == 'js_nan_position':
                q[rng.integers(2)] = bad['nan']
            elif kind == 'js_inf_velocity':
                qd[rng.integers(2)] = bad[('inf', '-inf')[rng.integers(2)]]
            elif kind == 'js_missing_name':
                names, q, qd = names[:1], q[:1], qd[:1]
            elif kind == 'js_unknown_name':
                names[rng.integers(2)] = 'elbow'
            elif kind == 'js_repeated_name':
                names = ['joint1', 'joint1']
            elif kind == 'js_short_position':
                q = q[:1]
            elif kind == 'js_long_velocity':
                qd = qd + [0.0]
            elif kind == 'js_backwards':
                s = last_valid - 2_000_000 * int(rng.integers(1, 50))
            elif kind == 'js_singular':
                q[1] = 0.0
            elif kind == 'js_too_fast':
                qd[rng.integers(2)] = 50.0
            elif kind == 'js_outside':
                q[0] = 4.0
            elif kind == 'js_future':
                s = stamp + 10**12  # 1000 s ahead
            if kind.startswith('js'):
                msg = JointState()
                msg.header.stamp = cv.ns_to_stamp(s)
                msg.name, msg.position, msg.velocity = names, q, qd
                pub_js.publish(msg)
                time.sleep(0.0005)  # let the controller take it (overwritten otherwise)
            else:
                w = cv.make_wrench(y.force_xy, 'base_link', s)
                if kind == 'wrench_nan':
                    w.wrench.force.x = bad['nan']
                elif kind == 'wrench_inf_z':
                    w.wrench.force.z = bad['inf']
                elif kind == 'wrench_too_large':
                    w.wrench.force.y = -5000.0
                else:
                    w.header.stamp = cv.ns_to_stamp(last_valid - 2_000_000)
                pub_w.publish(w)
                time.sleep(0.0005)
        singular = rng.random() < 0.05  # now and then the sample itself is impossible
        q = (y.q[0], 0.0) if singular else None
        fake.publish(q=q)
        got = fake.wait_reply(stamp, ctl)
        expected = fake.reference.step(sim.t, q or y.q, y.qd, y.force_xy).tau
        assert all(math.isfinite(v) for v in got)
        assert all(abs(v) <= lim for v, lim in zip(got, LIMITS))
        assert got == expected, k
        if singular:   # the safe command: the last torque sent held, a glitch
            assert got == previous, (got, previous)
            safe_replies += 1
        previous = got
        last_valid = stamp
        sim.advance(got)
        k += 1
    assert ctl.proc.poll() is None, 'the controller died'
    n_bad = sum(tried.values())
    assert ctl.stop() == 0
    m = re.search(r'(\d+) samples computed in .*?, (\d+) inputs rejected', ctl.output())
    computed, rejected = int(m.group(1)), int(m.group(2))
    assert computed == k - safe_replies, ctl.output()
    assert safe_replies <= rejected <= n_bad + safe_replies, ctl.output()
    assert 'Traceback' not in ctl.output()
    print(f'malformed messages: {n_bad} tried ({tried}); {rejected} rejected (the rest '
          f'overwritten unread in the keep-last-1 inputs); {k} efforts published, all finite, '
          f'within limits and equal to the guarded law; {safe_replies} impossible samples '
          'answered with the last torque held')


def _invalid_values(rng, n):
    """Seeded invalid parameter changes: (name, value, why)."""
    ctrl = specs(ControllerConfig)
    floats = [n for n, s in ctrl.items() if isinstance(getattr(ControllerConfig, n), float)]
    arrays = [n for n, s in ctrl.items() if isinstance(getattr(ControllerConfig, n), tuple)]
    read_only = list(specs(GeometryConfig)) + ['sample_period', 'joints', 'timing',
                                               'theta_hat0', 'beta_hat0']
    out = []
    while len(out) < n:
        kind = rng.integers(7)
        if kind == 0:  # below the lower bound
            name = floats[rng.integers(len(floats))]
            s = ctrl[name]
            if s.lo is None:
                continue
            out.append((name, s.lo - 1.0 - rng.random() * 10, 'range'))
        elif kind == 1:  # above the upper bound
            name = floats[rng.integers(len(floats))]
            s = ctrl[name]
            if s.hi is None:
                continue
            out.append((name, s.hi + 1.0 + rng.random() * 10, 'range'))
        elif kind == 2:  # wrong length
            name = arrays[rng.integers(len(arrays))]
            length = ctrl[name].length
            out.append((name, [1.0] * int(rng.choice([1, length + 1, length + 3])), 'length'))
        elif kind == 3:  # inconsistent bounds
            out.append(('theta_min', 0.004 + rng.random() * 0.01, 'theta_max'))
        elif kind == 4:  # not finite
            name = floats[rng.integers(len(floats))]
            out.append((name, float(rng.choice([math.nan, math.inf, -math.inf])), 'finite'))
        elif kind == 5:  # read-only while running
            name = read_only[rng.integers(len(read_only))]
            value = {'joints': ['a', 'b'], 'timing': 'realtime'}.get(name, 0.123)
            if name in ('beta_hat0',):
                value = [2.0, 0.2, 0.2]
            out.append((name, value, 'read-only'))
        else:  # wrong choice / wrong type
            out.append(('mode', str(rng.choice(['pid', 'ARC', ''])), 'choice'))
    return out


def test_invalid_parameters_are_refused_and_change_nothing(tmp_path, ros_node):
    from rclpy.parameter import Parameter, parameter_value_to_python
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    try:
        ctl.wait_for('timing lock_step')
        client, call = parameter_client(ros_node)
        names = sorted(call(client.list_parameters()).result.names)

        def snapshot():
            values = call(client.get_parameters(names)).values
            return {n: repr(parameter_value_to_python(v)) for n, v in zip(names, values)}

        before = snapshot()
        rng = np.random.default_rng(11)
        changes = _invalid_values(rng, 200)
        reasons = {}
        for name, value, why in changes:
            res = call(client.set_parameters([Parameter(name, value=value)])).results[0]
            assert not res.successful, (name, value)
            assert res.reason, (name, value)
            reasons.setdefault(why, res.reason)
        assert snapshot() == before
        assert ctl.proc.poll() is None
        print(f'{len(changes)} invalid parameter sets refused; e.g. ' + '; '.join(
            f'{k}: {v}' for k, v in reasons.items()))
    finally:
        ctl.stop()


def test_watchdog_trips_on_a_dead_sim_and_the_stop_goes_on_when_it_returns(tmp_path, ros_node):
    """
    Real time: the inputs stop, the stop latches blind; when they return it goes on.

    Blind, zero torque on the SCARA (gravity does not load it); with the inputs back, the
    stop's joint servo holds the arm where it is until the controller is activated again.
    """
    import rclpy
    from arc_force_control.ros import conversions as cv
    ctl, sim, commands, status, pub_js, pub_w = realtime_controller(
        tmp_path, ros_node, lambda m: m.status[0].message)

    def feed(samples):
        """Play the real-time plant: publish, take the commands, apply the newest."""
        for _ in range(samples):
            y = sim.output()
            pub_w.publish(cv.make_wrench(y.force_xy, 'base_link', sim.stamp_ns))
            pub_js.publish(cv.make_joint_state(['joint1', 'joint2'], y.q, y.qd, (0, 0),
                                               sim.stamp_ns))
            rclpy.spin_once(ros_node, timeout_sec=0.002)
            sim.advance(commands[-1] if commands else (0.0, 0.0))

    def spin_until(done, timeout=20.0):
        deadline = time.monotonic() + timeout
        while not done():
            assert time.monotonic() < deadline, (status, ctl.output())
            rclpy.spin_once(ros_node, timeout_sec=0.01)

    feed(250)
    spin_until(lambda: any(c != (0.0, 0.0) for c in commands))
    spin_until(lambda: any(s.startswith('watchdog') for s in status))  # inputs stopped
    n_paused = len(commands)  # the status may overtake a few commands sent before the trip
    spin_until(lambda: len(commands) >= n_paused + 150)  # the safe command, each sample
    feed(250)
    spin_until(lambda: any('the stop goes on from them' in s for s in status))
    spin_until(lambda: any(c != (0.0, 0.0) for c in commands[n_paused + 150:]))
    assert ctl.stop() == 0
    start, length = _longest_zero_run(commands)
    # commands come in order from one writer: nonzero torque, the pause's zero torque (at
    # least the 100 ticks waited for above), then the stop's servo on the joints back
    assert length >= 100, (start, length)
    assert any(c != (0.0, 0.0) for c in commands[:start])
    assert any(c != (0.0, 0.0) for c in commands[start + length:])
    trips = int(re.search(r'(\d+) watchdog trips', ctl.output()).group(1))
    assert trips >= 1


def test_a_silent_wrench_stream_stops_the_scara_on_its_joints(tmp_path, ros_node):
    """
    Real time: the F/T stream stops while the joint states go on.

    No watchdog trip and no blind zero torque: the stop latches ("the F/T sensor is
    silent") and its joint servo answers every joint state that still comes, within the
    torque limits. Whether it can hold the arm depends on the surface: the rotating one of
    S1 pushes a held tool away, and a servo gives way at its limits (the stop's holding is
    tested on its own, test_arm_stop.py).
    """
    import rclpy
    from arc_force_control.ros import conversions as cv
    ctl, sim, commands, status, pub_js, pub_w = realtime_controller(
        tmp_path, ros_node, lambda m: m.status[0].message)

    def feed(samples, wrench=True):
        for _ in range(samples):
            y = sim.output()
            if wrench:
                pub_w.publish(cv.make_wrench(y.force_xy, 'base_link', sim.stamp_ns))
            pub_js.publish(cv.make_joint_state(['joint1', 'joint2'], y.q, y.qd, (0, 0),
                                               sim.stamp_ns))
            rclpy.spin_once(ros_node, timeout_sec=0.002)
            sim.advance(commands[-1] if commands else (0.0, 0.0))

    feed(250)
    assert any(c != (0.0, 0.0) for c in commands), ctl.output()
    n_before = len(commands)
    feed(400, wrench=False)
    assert any('F/T sensor is silent' in s for s in status), (status, ctl.output())
    assert not any(s.startswith('watchdog') for s in status), status
    after = commands[n_before:]
    assert len(after) > 300, len(after)   # the joint states are answered, one by one
    start, length = _longest_zero_run(after)
    assert length < 5, (start, length)   # the servo's torque, not the blind fallback's zero
    limits = LIMITS   # the stop's torque, within its limits
    assert all(abs(c[i]) <= limits[i] for c in after for i in range(2)), max(after)
    assert len(set(after)) > 200, len(set(after))   # computed each sample, not one re-sent
    assert ctl.stop() == 0
    out = ctl.output()
    assert '0 watchdog trips' in out, out


@pytest.mark.parametrize('bad', ['nan', 'stuck'])
def test_joint_states_refused_or_stuck_still_trip_the_watchdog(tmp_path, ros_node, bad):
    """
    Real time: joint states keep coming but are refused (a NaN), or repeat one stamp.

    They are no feedback: the watchdog trips and the blind fallback goes out each period;
    the last torque is never left standing.
    """
    import rclpy
    from arc_force_control.ros import conversions as cv
    ctl, sim, commands, status, pub_js, pub_w = realtime_controller(
        tmp_path, ros_node, lambda m: m.status[0].message)

    def feed(samples, mode=None):
        stuck = sim.stamp_ns
        for _ in range(samples):
            y = sim.output()
            stamp = stuck if mode == 'stuck' else sim.stamp_ns
            q = (math.nan, y.q[1]) if mode == 'nan' else y.q
            pub_w.publish(cv.make_wrench(y.force_xy, 'base_link', stamp))
            pub_js.publish(cv.make_joint_state(['joint1', 'joint2'], q, y.qd, (0, 0), stamp))
            end = time.monotonic() + 0.002
            while time.monotonic() < end:
                rclpy.spin_once(ros_node, timeout_sec=0.0005)
            sim.advance(commands[-1] if commands else (0.0, 0.0))

    feed(250)
    n_before = len(commands)
    feed(400, bad)
    after = commands[n_before:]
    assert len(after) > 200, (len(after), ctl.output())   # the blind fallback, each period
    assert ctl.stop() == 0
    trips = int(re.search(r'(\d+) watchdog trips', ctl.output()).group(1))
    assert trips >= 1, ctl.output()


def test_sim_killed_in_real_time_trips_the_watchdog(tmp_path, ros_node):
    """The plant dies mid-run: the controller's watchdog sends the safe command."""
    import rclpy
    from arc_force_control.ros.runtime import QOS
    from std_msgs.msg import Float64MultiArray
    files = CONTROLLER_FILES + [node_file(tmp_path, 'arc_controller', timing='realtime')]
    ctl = NodeProcess('controller_node', files, tmp_path / 'c.log')
    ctl.wait_for('active')
    commands = []
    ros_node.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                 commands.append, QOS)
    sim_files = SIM_FILES + [node_file(tmp_path, 'arc_sim', timing='realtime',
                                       duration=60.0)]
    sim = NodeProcess('sim_node', sim_files, tmp_path / 's.log')
    deadline = time.monotonic() + 60
    while len(commands) < 100:  # the loop is running: the controller answers samples
        assert time.monotonic() < deadline and sim.proc.poll() is None, sim.output()
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    sim.proc.send_signal(signal.SIGKILL)
    sim.proc.wait()
    ctl.wait_for('watchdog: no new joint state and wrench', timeout=10)
    assert ctl.stop() == 0
    assert int(re.search(r'(\d+) watchdog trips', ctl.output()).group(1)) >= 1


def test_controller_death_in_a_recorded_lock_step_run(tmp_path):
    """The run ends with a clear error naming the controller, and the bag is finalized."""
    import subprocess
    import sys

    from arc_force_control.analysis.bag import read_bag
    bag = tmp_path / 'died.mcap'
    proc = subprocess.Popen([sys.executable, '-m', 'arc_force_control.cli', 'run', '--duration',
                             '120', '--record', str(bag), '--log-dir', str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = wait_for_samples(proc, 500)
    # only the controller this run started: a child of the run process
    pids = subprocess.run(['pgrep', '-P', str(proc.pid), '-f',
                           'arc_force_control.ros.controller_node'],
                          capture_output=True, text=True).stdout.split()
    assert len(pids) == 1, pids
    for pid in pids:
        subprocess.run(['kill', '-9', pid])
    rest, _ = proc.communicate(timeout=60)
    out += rest
    assert proc.returncode == 1, out
    assert 'controller_node died' in out or 'no command for sample' in out, out
    b = read_bag(bag)
    assert not b.truncated and b.count('/arc_controller/internals') > 500


def test_contact_loss_is_detected_reported_and_recorded(tmp_path):
    """
    A desired force f_nd = -8 + 15 cos(2 pi t) crossing zero: contact is lost and regained.

    The status topic and the bag say so, adaptation and the integrators are frozen meanwhile,
    and every command stays within the limits.
    """
    from arc_force_control.analysis.bag import read_bag
    from arc_force_control.ros.bringup import run, RunSpec
    bag = tmp_path / 'contact.mcap'
    result = run(RunSpec('s1', 'arc', 2.0, record=str(bag), log_dir=str(tmp_path),
                         controller_params={'f_nd_offset': -8.0, 'f_nd_amplitude': 15.0}))
    cols = {k: np.asarray(v) for k, v in result.columns.items()}
    off = cols['contact'] == 0.0
    assert off.any() and not off.all()
    assert np.all(cols['frozen'][off] == 1.0)
    # frozen while contact is lost: nothing moves from one such sample to the next
    idx = np.flatnonzero(off[:-1] & off[1:])
    assert idx.size > 50
    for name in ('theta_hat', 'mu_hat', 'beta_hat1', 'vartheta_hat1', 'I_f', 'z_p'):
        assert np.all(cols[name][idx + 1] == cols[name][idx]), name
    b = read_bag(bag, topics=['/diagnostics', '/effort_controller/commands'])
    messages = [m.status[0].message for _, m in b.messages['/diagnostics']]
    assert any(s.startswith('contact lost') for s in messages), messages
    assert any(s.startswith('contact regained') for s in messages), messages
    for _, cmd in b.messages['/effort_controller/commands']:
        assert all(abs(v) <= lim for v, lim in zip(cmd.data, LIMITS))
    assert re.search(r'[1-9]\d* contact losses', result.controller_log)
