"""Fault injection from separate processes: malformed inputs, invalid parameters, watchdog."""

import math
import re
import signal
import time

from arc_force_control.cli import load_run
from arc_force_control.core.params import (ControllerConfig, ControllerNodeConfig,
                                           GeometryConfig, specs)
from arc_force_control.core.simulate import Simulator
import numpy as np
from test_ros_nodes import (CONTROLLER_FILES, FakeSim, node_file, NodeProcess,
                            parameter_client, SIM_FILES, wait_for_samples)

LIMITS = ControllerNodeConfig().torque_limits


def _connect(ros_node, *pubs, timeout=20.0):
    import rclpy
    deadline = time.monotonic() + timeout
    while any(p.get_subscription_count() == 0 for p in pubs):
        assert time.monotonic() < deadline, 'the controller did not subscribe'
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    time.sleep(0.3)


def test_malformed_inputs_never_reach_the_law_or_the_robot(tmp_path, ros_node):
    """
    1000+ malformed messages between valid samples, from another process.

    Every command is finite, within the limits and equal to that of a law that saw only the
    valid samples (so a rejected sample changed no state); the node stays up and counts them.
    """
    from arc_force_control.ros import conversions as cv
    from sensor_msgs.msg import JointState

    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    ctl.wait_for('timing lock_step')
    rng = np.random.default_rng(5)
    fake = FakeSim(ros_node)
    sim, pub_js, pub_w = fake.sim, fake.pub_js, fake.pub_w
    joints = ['joint1', 'joint2']
    bad = {'nan': math.nan, 'inf': math.inf, '-inf': -math.inf}
    kinds = ['js_nan_position', 'js_inf_velocity', 'js_missing_name', 'js_unknown_name',
             'js_repeated_name', 'js_short_position', 'js_long_velocity', 'wrench_nan',
             'wrench_inf_z', 'js_backwards', 'wrench_backwards']
    tried = dict.fromkeys(kinds, 0)
    stamp = sim.stamp_ns
    last_valid = None
    k = 0
    while sum(tried.values()) < 1000:
        y = sim.output()
        stamp = sim.stamp_ns
        for _ in range(rng.integers(3, 8)):  # malformed messages before the valid pair
            kind = kinds[rng.integers(len(kinds))]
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
                s = (last_valid or stamp) - 2_000_000 * int(rng.integers(1, 50))
            if kind.startswith('js'):
                msg = JointState()
                msg.header.stamp = cv.ns_to_stamp(max(s, 0) if kind != 'js_backwards' else s)
                msg.name, msg.position, msg.velocity = names, q, qd
                if kind == 'js_backwards' and last_valid is None:
                    tried[kind] -= 1
                    continue
                pub_js.publish(msg)
            else:
                w = cv.make_wrench(y.force_xy, 'base_link', s)
                if kind == 'wrench_nan':
                    w.wrench.force.x = bad['nan']
                elif kind == 'wrench_inf_z':
                    w.wrench.force.z = bad['inf']
                else:
                    if last_valid is None:
                        tried[kind] -= 1
                        continue
                    w.header.stamp = cv.ns_to_stamp(last_valid - 2_000_000)
                pub_w.publish(w)
        pub_w.publish(cv.make_wrench(y.force_xy, 'base_link', stamp))
        pub_js.publish(cv.make_joint_state(joints, y.q, y.qd, (0.0, 0.0), stamp))
        got = fake.wait_reply(k, ctl)
        expected = fake.expected()
        assert all(math.isfinite(v) for v in got)
        assert all(abs(v) <= lim for v, lim in zip(got, LIMITS))
        assert got == tuple(float(np.clip(e, -lim, lim)) for e, lim in zip(expected, LIMITS))
        last_valid = stamp
        sim.advance(got)
        k += 1
    assert ctl.proc.poll() is None, 'the controller died'
    n_bad = sum(tried.values())
    assert ctl.stop() == 0
    m = re.search(r'(\d+) samples computed in .*?, (\d+) inputs rejected', ctl.output())
    assert m and int(m.group(1)) == k and int(m.group(2)) == n_bad, ctl.output()
    assert 'Traceback' not in ctl.output()
    (tmp_path / 'figures.txt').write_text(f'tried {n_bad} malformed {tried}, rejected '
                                          f'{m.group(2)}, efforts published {k}\n')
    print(f'malformed messages: {n_bad} tried ({tried}), {m.group(2)} rejected, {k} '
          'efforts published, all finite and within limits')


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


def test_watchdog_trips_on_a_dead_sim_and_recovers(tmp_path, ros_node):
    """
    Real time: the inputs stop, zero torque is sent; when they return the law restarts.

    The restart is by (57), from the measured state.
    """
    import rclpy
    from arc_force_control.ros import conversions as cv
    from arc_force_control.ros.runtime import QOS
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    files = CONTROLLER_FILES + [node_file(tmp_path, 'arc_controller', timing='realtime')]
    ctl = NodeProcess('controller_node', files, tmp_path / 'c.log')
    ctl.wait_for('timing realtime')
    geometry, plant, _ = load_run('s1', 'arc')
    sim = Simulator(geometry, plant)
    commands, status = [], []
    pub_js = ros_node.create_publisher(JointState, '/joint_states', QOS)
    pub_w = ros_node.create_publisher(WrenchStamped, '/ft_sensor/wrench', QOS)
    ros_node.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                 lambda m: commands.append((time.monotonic(), tuple(m.data))),
                                 QOS)
    ros_node.create_subscription(DiagnosticArray, '/arc_controller/status',
                                 lambda m: status.append(m.status[0].message), QOS)
    _connect(ros_node, pub_js, pub_w)

    def feed(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            y = sim.output()
            pub_w.publish(cv.make_wrench(y.force_xy, 'base_link', sim.stamp_ns))
            pub_js.publish(cv.make_joint_state(['joint1', 'joint2'], y.q, y.qd, (0, 0),
                                               sim.stamp_ns))
            sim.k += 1  # the robot at rest, time moving on
            rclpy.spin_once(ros_node, timeout_sec=0.002)

    def idle(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(ros_node, timeout_sec=0.01)

    feed(0.5)
    t_stop = time.monotonic()
    idle(0.3)
    t_back = time.monotonic()
    feed(0.5)
    idle(0.2)
    assert ctl.stop() == 0
    during = [c for t, c in commands if t_stop + 0.05 < t < t_back]
    assert during and all(c == (0.0, 0.0) for c in during)
    after = [c for t, c in commands if t > t_back + 0.05]
    assert any(c != (0.0, 0.0) for c in after)
    assert any(s.startswith('watchdog') for s in status), status
    assert any('restarted by (57)' in s for s in status), status
    # the pause trips it; this test's own Python feeding loop may stall past 10 ms too
    trips = int(re.search(r'(\d+) watchdog trips', ctl.output()).group(1))
    assert trips >= 1


def test_sim_killed_in_real_time_trips_the_watchdog(tmp_path):
    files = CONTROLLER_FILES + [node_file(tmp_path, 'arc_controller', timing='realtime')]
    ctl = NodeProcess('controller_node', files, tmp_path / 'c.log')
    ctl.wait_for('timing realtime')
    sim_files = SIM_FILES + [node_file(tmp_path, 'scara_sim', timing='realtime',
                                       duration=60.0)]
    sim = NodeProcess('sim_node', sim_files, tmp_path / 's.log')
    sim.wait_for('controller connected: running', timeout=60)
    time.sleep(1.0)
    sim.proc.send_signal(signal.SIGKILL)
    sim.proc.wait()
    ctl.wait_for('watchdog: no new joint state and wrench', timeout=10)
    assert ctl.stop() == 0
    assert '1 watchdog trips' in ctl.output()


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
    A rest position swinging 5 cm away: contact is lost and regained.

    The status topic and the bag say so, adaptation is frozen meanwhile, and every command
    stays within the limits.
    """
    from arc_force_control.analysis.bag import read_bag
    from arc_force_control.ros.bringup import run, RunSpec
    bag = tmp_path / 'contact.mcap'
    result = run(RunSpec('s2', 'arc', 2.0, record=str(bag), log_dir=str(tmp_path),
                         sim_params={'phi_e_amplitude': 0.05}))
    cols = result.columns
    lost = np.asarray(cols['f_n']) >= 0.0
    assert lost.any() and not lost.all()
    # adaptation frozen while contact is lost: the estimate does not move over those samples
    theta = np.asarray(cols['theta_hat'])
    frozen = [i for i in range(1, len(theta)) if lost[i - 1]]
    assert frozen and all(theta[i] == theta[i - 1] for i in frozen)
    b = read_bag(bag, topics=['/arc_controller/status', '/effort_controller/commands'])
    messages = [m.status[0].message for _, m in b.messages['/arc_controller/status']]
    assert any(s.startswith('contact lost') for s in messages), messages
    assert any(s.startswith('contact regained') for s in messages), messages
    for _, cmd in b.messages['/effort_controller/commands']:
        assert all(abs(v) <= lim for v, lim in zip(cmd.data, LIMITS))
    assert re.search(r'[1-9]\d* contact losses', result.controller_log)
