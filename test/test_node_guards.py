"""
The controller node's input guards driven from another process, as drivers send inputs.

A glitched pair of stamps must not lock the controller out; joint states with more joints
than it controls are read by name; the stamp skew of real-time pairs is on /diagnostics.
"""

import math
import time

from arc_force_control.core.config.params import ScaraLimitsConfig
from arc_force_control.ros import conversions as cv
import numpy as np
from test_faults import realtime_controller
from test_ros_nodes import CONTROLLER_FILES, FakeSim, NodeProcess

LIMITS = ScaraLimitsConfig().torque_limits


def _publish(fake, q, qd, force, stamp, names=('joint1', 'joint2')):
    fake.pub_w.publish(cv.make_wrench(force, 'base_link', stamp))
    fake.pub_js.publish(cv.make_joint_state(list(names), q, qd, [0.0] * len(q), stamp))


def _reply(fake, stamp, controller, timeout=1.0):
    """Return the command answering ``stamp``, or None if none came within ``timeout`` s."""
    import rclpy
    deadline = time.monotonic() + timeout
    while stamp not in fake.replies and time.monotonic() < deadline:
        assert controller.proc.poll() is None, controller.output()
        rclpy.spin_once(fake.node, timeout_sec=0.02)
    return fake.replies.get(stamp)


def _lock_step_controller(tmp_path, ros_node, samples: int):
    """Start a lock-step controller and run ``samples`` valid samples through it."""
    ctl = NodeProcess('controller_node', CONTROLLER_FILES, tmp_path / 'c.log')
    ctl.wait_for('active')
    fake = FakeSim(ros_node)
    for _ in range(samples):
        fake.step(ctl)
    return ctl, fake


def test_impossible_samples_and_a_jumped_pair_of_stamps_lock_nothing_out(tmp_path, ros_node):
    """
    20 valid samples, 8 impossible ones, then 50 valid: the controller answers on.

    Among the impossible ones, a joint state and a wrench both stamped 1e6 s ahead: taken
    as a clock jump it would make every later sample older than the last one computed.
    """
    ctl, fake = _lock_step_controller(tmp_path, ros_node, 20)
    sim = fake.sim
    y = sim.output()
    q, qd, f = list(y.q), list(y.qd), list(y.force_xy)
    s, T = sim.stamp_ns, 2_000_000
    impossible = [  # each on a sample of its own, stamped as the plant's next samples
        ('q2 = 0', (q[0], 0.0), qd, f, s),
        ('q1 + 1 rad', (q[0] + 1.0, q[1]), qd, f, s + T),
        ('1e3 rad/s', q, (1e3, qd[1]), f, s + 2 * T),
        ('+1e6 N', q, qd, (1e6, f[1]), s + 3 * T),
        ('-1e6 N', q, qd, (f[0], -1e6), s + 4 * T),
        ('1e300 rad', (1e300, q[1]), qd, f, s + 5 * T),
        ('stamps 1e6 s ahead', q, qd, f, s + 6 * T + 10**15),
        ('stamps 1e6 s ahead, the next', q, qd, f, s + 7 * T + 10**15),
    ]
    answered_bad = {}
    held = fake.reference.layer.last_command   # safe_command: hold, the last torque sent
    for name, qq, vv, ff, stamp in impossible:
        _publish(fake, qq, vv, ff, stamp)
        got = _reply(fake, stamp, ctl, timeout=0.5)
        answered_bad[name] = got
        # the safe command; none where both halves were refused (the stamps ahead)
        assert got == (None if 'ahead' in name else held), (name, got)
    # the plant held that torque over those 8 samples; the controller never saw them as valid
    for _ in range(8):
        sim.advance(held)
    answered, equal = 0, 0
    for _ in range(50):
        fake.publish()
        got = _reply(fake, sim.stamp_ns, ctl)
        expected = fake.expected()
        if got is not None:
            answered += 1
            assert all(abs(v) < lim for v, lim in zip(got, LIMITS)), got  # none saturated
            equal += got == expected
        sim.advance(got if got is not None else (0.0, 0.0))
    assert ctl.proc.poll() is None
    assert answered >= 45, (answered, ctl.output()[-3000:])
    assert equal == answered  # as a guarded law that saw only the valid samples
    assert ctl.stop() == 0
    assert 'Traceback' not in ctl.output()
    print(f'{answered} of 50 valid samples answered after 8 impossible ones, each equal to the '
          f'guarded law; the impossible ones answered {answered_bad}')


def test_a_confirmed_clock_jump_is_taken_and_the_task_time_goes_on(tmp_path, ros_node):
    """Five consecutive samples on a timeline 1000 s ahead, then back: taken, time goes on."""
    ctl, fake = _lock_step_controller(tmp_path, ros_node, 20)
    sim = fake.sim
    jump = 10**12
    replies, expected = [], []
    for k in range(8):
        y = sim.output()
        _publish(fake, y.q, y.qd, y.force_xy, sim.stamp_ns + jump)
        got = _reply(fake, sim.stamp_ns + jump, ctl)
        replies.append(got)
        # from the fifth on, the guarded law at the plant's own time: the task time went on
        expected.append(fake.expected() if k >= 4 else None)
        sim.advance(got if got is not None else (0.0, 0.0))
    # four refused (both halves of each: no reply in lock-step), the fifth confirms the
    # jump and is computed, and so are the samples after it
    assert replies[:4] == [None] * 4, replies
    assert replies[4:] == expected[4:] and all(r != (0.0, 0.0) for r in replies[4:])
    ctl.wait_for('the new timeline is taken')
    # and back to the old timeline, as a plant restarted on its own clock would be
    back = []
    for k in range(8):
        fake.publish()
        got = _reply(fake, sim.stamp_ns, ctl)
        back.append((got, fake.expected() if k >= 4 else None))
        sim.advance(got if got is not None else (0.0, 0.0))
    assert [g for g, _ in back[:4]] == [None] * 4, back
    assert all(g == e for g, e in back[4:]), back
    ctl.wait_for('s back, confirmed')
    assert ctl.stop() == 0


def test_extra_joints_are_ignored_and_a_missing_one_is_refused_by_name(tmp_path, ros_node):
    """A joint_state_broadcaster of a 4-axis SCARA with a gripper: only joint1, joint2 used."""
    ctl, fake = _lock_step_controller(tmp_path, ros_node, 0)
    sim = fake.sim
    names = ('gripper_finger', 'joint2', 'joint4', 'joint1', 'joint3')
    for _ in range(30):
        y = sim.output()
        q = (0.01, y.q[1], 0.3, y.q[0], -0.02)
        qd = (0.0, y.qd[1], 0.1, y.qd[0], 0.0)
        _publish(fake, q, qd, y.force_xy, sim.stamp_ns, names)
        got = _reply(fake, sim.stamp_ns, ctl, timeout=20.0)
        assert got == fake.expected(), sim.k
        sim.advance(got)
    y = sim.output()
    _publish(fake, (y.q[0], 0.3), (y.qd[0], 0.0), y.force_xy, sim.stamp_ns,
             ('joint1', 'joint3'))
    # refused: the safe command, the last torque held
    assert _reply(fake, sim.stamp_ns, ctl) == fake.reference.layer.last_command
    ctl.wait_for("lacks joint(s) ['joint2']")
    assert ctl.stop() == 0


def test_the_stamp_skew_of_real_time_pairs_is_on_diagnostics(tmp_path, ros_node):
    """A wrench 2.2 ms behind the joint states: paired, its skew published, WARN > 1 sample."""
    import rclpy
    ctl, sim, commands, status, pub_js, pub_w = realtime_controller(
        tmp_path, ros_node, lambda m: m.status[0])
    skew = 2_200_000
    for _ in range(300):
        y = sim.output()
        pub_w.publish(cv.make_wrench(y.force_xy, 'base_link', sim.stamp_ns - skew))
        pub_js.publish(cv.make_joint_state(['joint1', 'joint2'], y.q, y.qd, (0, 0),
                                           sim.stamp_ns))
        # the next sample waits for this one's reply: a controller lagging behind would
        # otherwise hold the next wrench too and rightly pair it, 0.2 ms from the joints
        sent, wait = len(commands), time.monotonic() + 1.0
        while len(commands) == sent and time.monotonic() < wait:
            rclpy.spin_once(ros_node, timeout_sec=0.002)
        sim.advance(commands[-1] if commands else (0.0, 0.0))
    deadline = time.monotonic() + 10.0
    while not any('stamp_skew_max_ms' in {v.key for v in s.values} for s in status):
        assert time.monotonic() < deadline, ctl.output()
        rclpy.spin_once(ros_node, timeout_sec=0.05)
    assert ctl.stop() == 0
    values = {v.key: v.value for s in status for v in s.values}
    print('skew on /diagnostics: median', values['stamp_skew_median_ms'], 'ms, max',
          values['stamp_skew_max_ms'], 'ms')
    # every wrench taken, though it precedes the joint state of the sample before
    assert math.isclose(float(values['stamp_skew_max_ms']), 2.2, abs_tol=0.011)
    assert math.isclose(float(values['stamp_skew_median_ms']), 2.2, abs_tol=0.011)
    warned = [s for s in status if 'more than one sample' in s.message]
    assert warned and warned[0].level == bytes([1])
    assert np.any(np.asarray(commands) != 0.0)
