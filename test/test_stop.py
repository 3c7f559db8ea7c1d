"""
A plausible but dangerous state gets a stop, not a coast; a glitch is refused alone.

The one safety layer on the SCARA, scored from the plant's truth: its joint positions and
velocities, and the torque sent.
"""

from arc_force_control.core.config.loading import load_run, load_safety, load_sensor
from arc_force_control.core.config.params import SafetyConfig, ScaraLimitsConfig
from arc_force_control.core.plant.scara_simulate import simulate, Simulator
from arc_force_control.core.safety.scara_guarded import GuardedController
from arc_force_control.core.safety.stop import StopReaction
import numpy as np
import pytest

JOINTS = ScaraLimitsConfig()
LIMITS = np.asarray(JOINTS.torque_limits)
Q_MAX = np.asarray(JOINTS.joint_position_max)
Q_MIN = np.asarray(JOINTS.joint_position_min)


def _limits(geometry, controller_config, **changes):
    """Return the SCARA's limits as the safety layer derives them, with ``changes``."""
    limits = GuardedController(geometry, controller_config).layer_guard.limits
    return limits._replace(servo=None, **changes)


def _standstill_after(qd: np.ndarray, k: int, T: float) -> float:
    """Return the seconds from sample k until every |qd| < 0.1 rad/s for 0.1 s on end."""
    slow = np.all(np.abs(qd) < 0.1, axis=1)
    for j in range(k, len(slow) - 50):
        if slow[j:j + 50].all():
            return (j - k) * T
    return np.inf


#: A sweep case that once spun joint 1 to 11.8 rad with zero torque (ARC, the paper's gains).
SPUN = {'k_e': 793.3094960739784, 'mu': 0.07007297877932128, 'w_e': 14.524816820512187,
        'phi_e_amplitude': 0.00196421132132658, 'disturbance_amplitude': 13.145346009770154,
        'force_noise': 0.2335865706579478, 'force_bias': [2.53780670410267, 2.53780670410267],
        'force_delay_samples': 1, 'seed': 742072,
        'beta': [5.567442465190245, 0.8185907017199542, 1.131372659395274]}


def test_the_sweep_case_that_spun_joint_1_to_11_8_rad_now_stops_inside_its_limits():
    """ARC on 793 N/m, 4 s of S1: q2 overspeeds at 10.1 rad/s at t = 0.43 s."""
    over = SPUN
    geometry, plant, ctrl = load_run('s1', 'arc', (), over)
    log = simulate(geometry, plant, ctrl, 4.0, load_safety((), over), load_sensor((), over))
    q = np.c_[log['q1'], log['q2']]
    qd = np.c_[log['qd1'], log['qd2']]
    assert np.all((Q_MIN <= q) & (q <= Q_MAX)), (q.min(axis=0), q.max(axis=0))
    assert np.all(np.abs(np.c_[log['cmd1'], log['cmd2']]) <= LIMITS)
    stop = np.asarray(log['stop'])
    k = int(np.argmax(stop > 0))
    assert stop[k] == 1.0 and np.all(stop[k:] == 1.0)
    assert np.abs(qd[k]).max() > JOINTS.max_joint_velocity[1]  # it was a real overspeed
    assert _standstill_after(qd, k, ctrl.sample_period) <= 0.5
    assert log.meta['counters']['stops'] == 1


def _runaway(reaction: str, joint: int = 0, torque: float = 300.0, n: int = 1500):
    """
    Drive ``joint`` with ``torque`` (a runaway) until the stop latches, then the controller.

    The surface is soft (100 N/m) and the force ceiling out of the way: where the runaway
    drives the tool into the surface, the joint limits are still the test.
    The controller sees every sample; its command is applied once it has latched the stop.
    Returns (q, qd, applied torque, the latch sample, the controller).
    """
    geometry, plant, ctrl = load_run('s1', 'arc', overrides={'k_e': 100.0})
    sim = Simulator(geometry, plant)
    safety = SafetyConfig(safe_reaction=reaction, max_contact_force=1e5,
                          torque_fault_factor=100.0, max_surface_distance=10.0)
    guarded = GuardedController(geometry, ctrl, safety)
    qs, qds, taus, latch = [], [], [], None
    for k in range(n):
        q, qd = sim.measured_joints()
        cmd = guarded.step(sim.t, q, qd, sim.measured_force())
        if latch is None and cmd.status == 'stop':
            latch = k
        tau = cmd.tau if latch is not None else tuple(
            torque if i == joint else 0.0 for i in range(2))
        qs.append(q), qds.append(qd), taus.append(tau)
        sim.advance(tau)
    return np.array(qs), np.array(qds), np.array(taus), latch, guarded


@pytest.mark.parametrize('joint, torque', [(0, 300.0), (0, -300.0), (1, 100.0), (1, -100.0)])
def test_a_joint_driven_toward_its_limit_is_stopped_inside_it(joint, torque):
    q, qd, tau, k, guarded = _runaway('hold', joint, torque)
    assert k is not None, 'never stopped'
    assert 'would stop at' in guarded.stop.reason or 'max_joint_velocity' in \
        guarded.stop.reason, guarded.stop.reason
    assert abs(qd[k, joint]) > 2.0  # it was moving fast towards the limit
    assert np.all((Q_MIN <= q) & (q <= Q_MAX)), (q.min(axis=0), q.max(axis=0))
    assert np.all(np.abs(tau) <= LIMITS)
    # the ramp alone takes |qd| / 40 rad/s^2 = 0.26 s from 10.4 rad/s; measured 0.34-0.51 s
    assert _standstill_after(qd, k, 0.002) <= 0.6


def test_zero_coasts_brake_is_passive_hold_stands_still():
    # zero: nothing but zero torque after the latch; the arm keeps its speed
    _, qd, tau, k, _ = _runaway('zero')
    assert np.all(tau[k:] == 0.0) and np.abs(qd[-1]).max() > 1.0
    # brake: the power qd . tau it puts in is never positive
    _, qd, tau, k, _ = _runaway('brake')
    assert np.all(np.sum(qd[k:] * tau[k:], axis=1) <= 1e-12)
    assert np.abs(qd[-1]).max() < 0.1
    # hold: at rest inside the limits, and it stays where it stopped
    q, qd, tau, k, _ = _runaway('hold')
    assert np.abs(qd[-200:]).max() < 0.01 and np.ptp(q[-200:], axis=0).max() < 0.005


def test_the_stop_reference_decelerates_at_the_stated_rate_and_ends_inside_the_limits(
        geometry, controller_config):
    config = _limits(geometry, controller_config, stop_deceleration=(25.0, 40.0),
                     stop_margin=0.05)  # stated here
    stop = StopReaction(config)
    stop.start('test')
    stop.command(1.0, (2.0, -2.0), (10.0, -4.0))
    # joint 1: 10 rad/s at 25 rad/s^2 would stop at 2 + 2 = 4 rad: it decelerates harder,
    # ending twice stop_margin inside 2.8 (so the arm may run again from there: the stop
    # starts within one margin); joint 2: -2 - 16 / 80 = -2.2, at the stated 40 rad/s^2
    end1, v1 = stop.reference(10.0, 0)
    end2, v2 = stop.reference(10.0, 1)
    assert v1 == 0.0 and v2 == 0.0
    assert end1 == pytest.approx(2.8 - 0.1) and end2 == pytest.approx(-2.2)
    q_mid, v_mid = stop.reference(1.05, 1)
    assert v_mid == pytest.approx(-4.0 + 40.0 * 0.05)
    assert q_mid == pytest.approx(-2.0 - 4.0 * 0.05 + 0.5 * 40.0 * 0.05 ** 2)


def test_a_lone_glitch_is_refused_and_the_law_goes_on_a_real_overspeed_stops(
        geometry, controller_config):
    _, plant, _ = load_run('s1', 'arc')
    sim = Simulator(geometry, plant)
    # the law's torque for the made-up velocities below is no fault: the guard is the test
    guarded = GuardedController(geometry, controller_config,
                                SafetyConfig(torque_fault_factor=100.0))
    for _ in range(50):
        q, qd = sim.measured_joints()
        sim.advance(guarded.step(sim.t, q, qd, sim.measured_force()).tau)
    q, qd = sim.measured_joints()
    glitch = guarded.step(sim.t, (q[0] + 1.0, q[1]), qd, sim.measured_force())
    assert glitch.status == 'safe' and 'q1 jumped' in glitch.reason
    assert not guarded.stop.active
    cmd = guarded.step(sim.t, q, qd, sim.measured_force())
    assert cmd.status == 'ok'
    # +11 rad/s on q2 reached within what the dynamics allow from sample to sample
    sim.advance(cmd.tau)
    q, qd = sim.measured_joints()
    last = guarded.last.qd
    fast = (last[0], last[1] + 4.0)  # +4 rad/s in 2 ms is within the 7750 rad/s^2 + 0.5
    cmd = guarded.step(sim.t, q, fast, sim.measured_force())
    assert cmd.status in ('ok', 'saturated'), cmd.reason
    for _ in range(3):
        sim.advance(cmd.tau)
        q, _ = sim.measured_joints()
        fast = (fast[0], fast[1] + 3.5)
        cmd = guarded.step(sim.t, q, fast, sim.measured_force())
    assert cmd.status == 'stop' and ('would stop at' in cmd.reason or
                                     'max_joint_velocity' in cmd.reason)  # too fast


def test_a_force_above_the_ceiling_latches_the_stop_which_relieves_along_the_normal(
        geometry, controller_config):
    """
    Above the ceiling (120 N) the stop latches; it holds and moves out along the normal.

    While the tool presses harder than the task's largest |f_nd| (60 N), the stop's
    reference moves out at stop_relief_speed (10 mm/s), stop_relief_travel (10 mm) at most;
    below it, it stays (the surface that moves into a held SCARA is let off, no further).
    """
    guarded = GuardedController(geometry, controller_config)
    q, qd = (-0.6873491930542706, 1.9584236108728583), (0.5, -0.5)
    T = controller_config.sample_period
    # pressing along the normal (n at 45 deg): 92, 91, 88, 85, 57, 35 N
    forces = [(0.0, f) for f in (-130.0, -128.0, -125.0, -120.0, -80.0, -50.0)]
    status, relieved = [], []
    for k, f in enumerate(forces):
        status.append(guarded.step(k * T, q, qd, f).status)
        relieved.append(guarded.layer_guard._relieved)
    # a first sample in danger is refused (nothing tells a glitch from a state); the next,
    # which follows it, latches the stop
    assert status == ['safe'] + ['stop'] * 5
    assert guarded.stop.active and 'force ceiling' in guarded.stop.reason
    step = guarded.safety.stop_relief_speed * T
    # the latch anchors the stop; each sample pressing above 60 N after it moves it out
    assert relieved == pytest.approx([0.0, 0.0, step, 2 * step, 2 * step, 2 * step])


def test_the_stop_starts_afresh_after_samples_it_did_not_command(geometry, controller_config):
    """A stale reference would pull the arm back to where it was stopped long ago."""
    stop = StopReaction(_limits(geometry, controller_config), 0.002)
    stop.start('test')
    stop.command(0.0, (0.0, 1.0), (1.0, 0.0))
    stop.command(0.002, (0.002, 1.0), (1.0, 0.0))
    assert stop.anchor[0] == 0.0
    stop.command(0.010, (0.3, 1.0), (0.5, 0.0))  # 3 samples missed: from here, at 0.5 rad/s
    assert stop.anchor[0] == 0.010 and stop.anchor[1] == (0.3, 1.0)


def test_an_arm_started_in_a_dangerous_state_is_refused_once_then_held(geometry,
                                                                       controller_config):
    """The first sample cannot tell a glitch from a state; a second that follows it can."""
    guarded = GuardedController(geometry, controller_config)
    q, T = (0.2, 2.78), controller_config.sample_period  # within stop_margin of q2's limit
    first = guarded.step(0.0, q, (0.0, 0.0), (0.0, 0.0))
    assert first.status == 'safe' and 'would stop at' in first.reason
    glitch = guarded.step(T, (q[0] + 1.0, q[1]), (0.0, 0.0), (0.0, 0.0))
    assert glitch.status == 'safe'  # not plausible after the first: refused again
    second = guarded.step(2 * T, q, (0.0, 0.0), (0.0, 0.0))
    assert second.status == 'safe'  # compared with the glitch it followed: refused
    third = guarded.step(3 * T, q, (0.0, 0.0), (0.0, 0.0))
    assert third.status == 'stop' and guarded.stop.active


def test_a_force_beyond_the_sensor_range_that_builds_up_latches_the_stop(geometry,
                                                                         controller_config):
    guarded = GuardedController(geometry, controller_config,
                                SafetyConfig(max_contact_force=1e6, torque_fault_factor=100.0))
    q, qd, T = (-0.6873491930542706, 1.9584236108728583), (0.0, 0.0), 0.002
    status = [guarded.step(k * T, q, qd, (0.0, -900.0 - 60.0 * k)).status for k in range(5)]
    assert 'stop' not in status[:2] and status[2:] == ['stop'] * 3, status  # 1020 N on
    assert 'max_force' in guarded.stop.reason
    jump = GuardedController(geometry, controller_config)
    jump.step(0.0, q, qd, (0.0, -5.0))
    assert jump.step(T, q, qd, (0.0, -5000.0)).status == 'safe'  # a jump: refused alone
    assert not jump.stop.active


def test_the_scara_s_stop_gives_way_to_its_rotating_surface():
    """
    The stop latched at 0.5 s of S1 (a law fault); the surface line keeps rotating into it.

    With the SCARA's files (``stop_yields: true``) the stop gives way above the 120 N
    ceiling: the true |F| peaks at 136 N (measured). Held instead, with the relief's 10 mm
    along the normal alone, it reaches 485 N: the negative control.
    """
    geometry, plant, ctrl = load_run('s1', 'arc')

    def fault(t, controller):
        if abs(t - 0.5) < 1e-9:
            controller.layer_guard.drill = 'law_exception'
    peaks = {}
    for yields in (True, False):
        log = simulate(geometry, plant, ctrl, 4.0, load_safety().replace(stop_yields=yields),
                       before_sample=fault)
        stop = np.asarray(log['stop'])
        k = int(np.argmax(stop > 0))
        assert log['t'][k] == pytest.approx(0.5) and np.all(stop[k:] == 1.0)
        peaks[yields] = float(np.hypot(log['fx'], log['fy'])[k:].max())
    print('peak |F| after the stop [N], yielding / holding:', peaks)
    assert peaks[True] < 1.2 * 120.0 and peaks[False] > 2.0 * 120.0, peaks


def test_a_force_spike_is_judged_as_it_came_not_through_the_low_pass(geometry,
                                                                     controller_config):
    """
    A 135 N spike, the 30 Hz second-order low-pass on: the ceiling latches at once.

    The ceiling (120 N) judges the raw force; the law takes the filtered one, which would
    reach the ceiling samples later.
    """
    from arc_force_control.core.config.params import ForceSensorConfig
    _, plant, _ = load_run('s1', 'arc')
    sim = Simulator(geometry, plant)
    guarded = GuardedController(geometry, controller_config, SafetyConfig(),
                                ForceSensorConfig(force_filter='second_order'))
    for _ in range(100):
        q, qd = sim.measured_joints()
        sim.advance(guarded.step(sim.t, q, qd, sim.measured_force()).tau)
    status = []
    for k in range(3):
        q, qd = sim.measured_joints()
        fx, fy = sim.measured_force()
        scale = 135.0 / float(np.hypot(fx, fy))
        cmd = guarded.step(sim.t, q, qd, (fx * scale, fy * scale))
        status.append(cmd.status)
        sim.advance(cmd.tau)
    assert status[0] == 'stop' and 'force ceiling' in guarded.stop.reason, status
