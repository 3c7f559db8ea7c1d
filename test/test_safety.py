"""
The one safety layer on the SCARA (no ROS): guards, saturation and faults, contact, windup.

Each test drives the pure core: what the SCARA's controller node and the offline simulate()
both run, the layer every robot runs (its arm-side tests are test_arm_guard.py and
test_arm_stop.py); the SCARA is data to it, its limits those of ScaraLimitsConfig.
"""

import copy
import math

from arc_force_control.core.config.params import SafetyConfig, ScaraLimitsConfig
from arc_force_control.core.law.projection import outer_bounds
from arc_force_control.core.law.scara_setup import make_law
from arc_force_control.core.law.vector_law import VectorLaw
from arc_force_control.core.plant.scara_simulate import Simulator
from arc_force_control.core.safety.input_guard import Measurement, RejectedInput
from arc_force_control.core.safety.safety_layer import ContactMonitor, SafetyCounters, SafetyLayer
from arc_force_control.core.safety.scara_guarded import GuardedController
import numpy as np
import pytest

ESTIMATES = ('theta_hat', 'beta_hat', 'mu_hat', 'vartheta_hat')


def _state_key(state):
    """Everything the law carries, comparable with == (arrays as tuples)."""
    return tuple(tuple(v.tolist()) if isinstance(v, np.ndarray) else v for v in state)


def _same(after, before, names) -> bool:
    """Whether the states agree on every field in ``names`` (arrays entry by entry)."""
    return all(np.array_equal(getattr(after, n), getattr(before, n)) for n in names)


def _run(geometry, plant, ctl, n):
    """Step a GuardedController ``ctl`` closed loop on a Simulator for n samples."""
    sim = Simulator(geometry, plant)
    for _ in range(n):
        y = sim.output()
        cmd = ctl.step(sim.t, y.q, y.qd, y.force_xy)
        sim.advance(cmd.tau)
    return sim


def test_saturation_clips_each_joint_and_counts():
    s = SafetyLayer((300.0, 100.0))
    assert s.saturate((10.0, -20.0)) == ((10.0, -20.0), False)
    assert s.saturate((400.0, -150.0)) == ((300.0, -100.0), True)
    assert s.saturate((-301.0, 0.0)) == ((-300.0, 0.0), True)
    assert s.counters.saturated == 2 and s.counters.output_faults == 0


@pytest.mark.parametrize('bad', [(math.nan, 1.0), (1.0, math.inf), (-math.inf, 0.0),
                                 (1000.0, 0.0), (0.0, -301.0)])
def test_a_non_finite_or_absurd_torque_gives_the_safe_command(bad):
    """NaN, inf and torques beyond 3 x the limit never pass, neither clipped nor as they are."""
    s = SafetyLayer((300.0, 100.0), fault_factor=3.0)
    assert s.fault(bad)
    assert s.saturate(bad) == ((0.0, 0.0), True)
    assert s.counters.output_faults == 1 and s.counters.saturated == 0
    hold = SafetyLayer((300.0, 100.0), safe_command='hold')
    hold.saturate((12.0, 3.0))
    assert hold.saturate(bad) == ((12.0, 3.0), True)  # the last good command, never NaN


def test_watchdog_trips_once_holds_the_safe_command_and_recovers():
    s = SafetyLayer((300.0, 100.0), timeout_samples=5, safe_command='zero')
    s.saturate((12.0, 3.0))
    states = [s.input_tick(False) for _ in range(8)]
    assert states == ['ok'] * 4 + ['trip'] + ['stale'] * 3
    assert s.safe() == (0.0, 0.0) and s.tripped
    assert s.input_tick(True) == 'recover' and not s.tripped
    assert s.input_tick(True) == 'ok'
    assert s.counters.watchdog_trips == 1 and s.counters.stale_samples == 4


def test_contact_has_hysteresis_and_a_debounce():
    c = ContactMonitor(SafetyConfig(contact_lost_force=0.0, contact_force=-0.5,
                                    contact_debounce_samples=3), SafetyCounters())
    # noise around zero: never three in a row at or above 0
    noise = [0.1, -0.1, 0.2, 0.05, -0.02, 0.3, 0.1, -0.3]
    assert [c.update(f) for f in noise] == [''] * len(noise) and c.in_contact
    assert [c.update(f) for f in (0.1, 0.0, 0.2)] == ['', '', 'lost'] and not c.in_contact
    # inside the hysteresis band (-0.5, 0): still lost
    assert [c.update(f) for f in (-0.3, -0.4, -0.45, -0.2)] == [''] * 4 and not c.in_contact
    assert [c.update(f) for f in (-0.6, -1.0, -2.0)] == ['', '', 'regained'] and c.in_contact
    assert c.counters.contact_losses == 1 and c.counters.contact_lost_samples == 7
    proposal = c.propose(1.0)
    assert c.in_contact and c.run == 0 and proposal == (True, 1, '')  # propose changes nothing


def _guard(geometry, controller_config, **safety):
    """Return the input guard the SCARA's safety layer runs (its limits derived)."""
    return GuardedController(geometry, controller_config, SafetyConfig(**safety)).guard


@pytest.mark.parametrize('q, qd, force, reason', [
    ((math.nan, 1.0), (0.0, 0.0), (0.0, -5.0, 0.0), 'not finite'),
    ((0.1, 1.0), (0.0, math.inf), (0.0, -5.0, 0.0), 'not finite'),
    ((0.1, 1.0), (0.0, 0.0), (math.nan, -5.0, 0.0), 'not finite'),
])
def test_the_guard_refuses_impossible_measurements(geometry, controller_config, q, qd, force,
                                                   reason):
    guard = _guard(geometry, controller_config)
    with pytest.raises(RejectedInput, match=reason):
        guard.check(Measurement(0.0, q, qd, force), None)


@pytest.mark.parametrize('q, qd, reason', [
    ((0.1, 0.0), (0.0, 0.0), 'elbow singularity'),   # the SCARA model's own test
    ((0.1, -0.03), (0.0, 0.0), 'elbow singularity'),
    ((3.0, 1.0), (0.0, 0.0), 'outside'),
    ((0.1, 1.0), (0.0, 25.0), 'max_joint_velocity'),
    ((2.5, 1.0), (8.0, 0.0), 'would stop at'),     # 2.5 + 64 / 80 is past 2.75
    ((0.1, -2.5), (0.0, -5.0), 'would stop at'),   # -2.5 - 25 / 80 is within 0.05 of -2.8
])
def test_the_guard_names_possible_but_dangerous_states(geometry, controller_config, q, qd,
                                                       reason):
    guard = _guard(geometry, controller_config)
    assert guard.config.stop_deceleration == (40.0, 40.0)   # the SCARA's torque gives it
    m = Measurement(0.0, q, qd, (0.0, -5.0, 0.0))
    guard.check(m, None)  # nothing impossible in it
    assert reason in guard.danger(m, 0.0), guard.danger(m, 0.0)
    beyond = Measurement(0.0, (0.1, 1.0), (0.0, 0.0), (2000.0, 0.0, 0.0))
    guard.check(beyond, None)
    assert 'max_force' in guard.danger(beyond, 0.0)  # a sensor at its range: a collision
    safe = Measurement(0.0, (2.5, 1.0), (2.0, 0.0), (0.0, -5.0, 0.0))  # stops at 2.55
    assert guard.danger(safe, 0.0) == ''


def test_the_guard_refuses_jumps_the_dynamics_do_not_allow(geometry, controller_config):
    guard = _guard(geometry, controller_config)
    a1, a2 = guard.config.max_joint_acceleration   # from the efforts, as on an arm
    tol = guard.config.jump_tolerance_velocity
    q0 = (-0.6873491930542706, 1.9584236108728583)
    prev = Measurement(1.0, q0, (0.5, -0.5), (3.0, -4.0, 0.0))
    dt = 0.002
    guard.check(Measurement(1.0 + dt, (q0[0] + 0.012, q0[1]), (0.5 + 0.9 * a1 * dt, -0.5),
                            (10.0, -20.0, 0.0)), prev)  # within the bounds
    for m, reason in (
            (Measurement(1.0 + dt, (q0[0] + 0.1, q0[1]), (0.5, -0.5), (3.0, -4.0, 0.0)),
             'q1 jumped'),
            (Measurement(1.0 + dt, q0, (0.5, -0.5 + 1.1 * a2 * dt + tol), (3.0, -4.0, 0.0)),
             'qd2 jumped'),
            (Measurement(1.0 + dt, q0, (0.5, -0.5), (3.0, -300.0, 0.0)), 'F jumped'),
            (Measurement(1.0, q0, (0.5, -0.5), (3.0, -4.0, 0.0)), 'does not follow')):
        with pytest.raises(RejectedInput, match=reason):
            guard.check(m, prev)
    # after a long gap the bounds grow with the time step
    guard.check(Measurement(2.0, (q0[0] + 0.1, q0[1]), (0.5, 6.0), (3.0, -300.0, 0.0)), prev)
    # a position may move as fast as the measured velocities say, not faster
    fast = Measurement(1.0, q0, (15.0, -0.5), (3.0, -4.0, 0.0))
    guard.check(Measurement(1.0 + dt, (q0[0] + 0.03, q0[1]), (15.0, -0.5), (3.0, -4.0, 0.0)),
                fast)
    with pytest.raises(RejectedInput, match='q1 jumped'):
        guard.check(Measurement(1.0 + dt, (q0[0] + 0.06 + 0.5 * a1 * dt * dt, q0[1]),
                                (15.0, -0.5), (3.0, -4.0, 0.0)), fast)
    far = Measurement(1.0 + dt, (0.0, 0.9), (0.0, 0.0), (0.0, 0.0, 0.0))  # r_f = -0.075 m
    assert _guard(geometry, controller_config, max_surface_distance=0.08).danger(
        far, -0.075) == ''
    assert 'max_surface_distance' in _guard(
        geometry, controller_config, max_surface_distance=0.07).danger(far, -0.075)


def _guarded(geometry, plant_s1, controller_config, n=50, limits=None, **safety):
    ctl = GuardedController(geometry, controller_config, SafetyConfig(**safety),
                            limits=limits)
    sim = _run(geometry, plant_s1[1], ctl, n)
    return ctl, sim


def test_the_singular_sample_of_the_review_is_refused_and_changes_nothing(
        geometry, plant_s1, controller_config):
    """
    q2 = 0 used to give 1e34 N m torques (clipped and sent) and estimates at their bounds.

    From q2 = 1.9 rad a sample earlier it is a jump no arm makes: refused alone, a glitch;
    the last torque is held (``safe_command: hold``) and the next sample is the law's as if
    the glitch had not come.
    """
    ctl, sim = _guarded(geometry, plant_s1, controller_config)
    twin = copy.deepcopy(ctl)
    before, last, held = _state_key(ctl.state), ctl.last, ctl.layer.last_command
    y = sim.output()
    cmd = ctl.step(sim.t, (y.q[0], 0.0), y.qd, y.force_xy)
    assert cmd.status == 'safe' and cmd.tau == held and 'q2 jumped' in cmd.reason
    assert _state_key(ctl.state) == before and ctl.last is last
    assert ctl.counters.rejected_inputs == 1
    cmd = ctl.step(sim.t, y.q, y.qd, y.force_xy)
    assert cmd.status == 'ok' and cmd.tau == twin.step(sim.t, y.q, y.qd, y.force_xy).tau


def test_a_singular_posture_reached_plausibly_latches_the_stop(geometry, plant_s1,
                                                               controller_config):
    """The law refuses J_r beyond max_condition as singular: the stop holds the arm there."""
    ctl, sim = _guarded(geometry, plant_s1, controller_config.replace(max_condition=2.0))
    assert ctl.stop.active and 'singular' in ctl.stop.reason, ctl.stop.reason
    assert ctl.counters.stops == 1 and ctl.counters.output_faults == 0


@pytest.mark.parametrize('error', [ZeroDivisionError('float division by zero'),
                                   OverflowError('(34, Numerical result out of range)'),
                                   RuntimeError('anything else')])
def test_any_exception_in_the_law_latches_the_stop_and_keeps_the_state(
        geometry, plant_s1, controller_config, monkeypatch, error):
    """A law that fails is not run again this activation: the stop holds the SCARA."""
    ctl, sim = _guarded(geometry, plant_s1, controller_config)
    before = _state_key(ctl.state)
    counts = dict(vars(ctl.counters))

    def boom(*args, **kwargs):
        raise error
    monkeypatch.setattr(VectorLaw, 'step', boom)
    y = sim.output()
    cmd = ctl.step(sim.t, y.q, y.qd, y.force_xy)
    assert cmd.status == 'stop' and type(error).__name__ in cmd.reason
    assert all(math.isfinite(v) and abs(v) <= lim for v, lim in zip(cmd.tau, (300.0, 100.0)))
    assert _state_key(ctl.state) == before
    assert ctl.counters.output_faults == counts['output_faults'] + 1
    assert ctl.counters.stops == counts['stops'] + 1
    sim.advance(cmd.tau)
    y = sim.output()
    assert ctl.step(sim.t, y.q, y.qd, y.force_xy).status == 'stop'   # latched


def test_a_real_overflow_in_the_projection_is_caught(geometry, plant_s1, controller_config):
    """An estimate blown up to 1e200 makes (60) raise OverflowError: the stop."""
    ctl, sim = _guarded(geometry, plant_s1, controller_config)
    ctl.layer_guard.state = ctl.state._replace(theta_hat=1e200)
    before = _state_key(ctl.state)
    y = sim.output()
    cmd = ctl.step(sim.t, y.q, y.qd, y.force_xy)
    assert cmd.status == 'stop' and 'OverflowError' in cmd.reason
    assert _state_key(ctl.state) == before


def _law_run(geometry, plant_s1, config, n):
    """Run the bare law closed loop for n samples; return (law, state, simulator)."""
    from arc_force_control.core.models.surface import normal_force, SurfaceAngle
    law = make_law(geometry, config)
    sim = Simulator(geometry, plant_s1[1])
    state = None
    for _ in range(n):
        y = sim.output()
        f_n = normal_force(y.force_xy, SurfaceAngle.at(sim.t, geometry).phi)
        state = state or law.initial_state(sim.t, y.q, y.qd, f_n)
        tau, state, _ = law.step(state, sim.t, y.q, y.qd, f_n)
        sim.advance(tuple(tau.tolist()))
    return law, state, sim


@pytest.mark.parametrize('theta_hat', [0.0, -0.00024, 1e-30])
def test_the_restart_57_divides_by_a_compliance_in_omega2(geometry, plant_s1, controller_config,
                                                          theta_hat):
    """The unprojected theta_hat of AC may be 0 or negative: (57) clips it to Omega''."""
    from arc_force_control.core.models.surface import normal_force, SurfaceAngle
    ac = controller_config.replace(mode='ac')
    law, state, sim = _law_run(geometry, plant_s1, ac, 20)
    state = state._replace(theta_hat=theta_hat)
    y = sim.output()
    f_n = normal_force(y.force_xy, SurfaceAngle.at(sim.t, geometry).phi)
    state = law.restart(state, sim.t, y.q, y.qd, f_n)
    tau, state, diag = law.step(state, sim.t, y.q, y.qd, f_n)
    lo, _ = outer_bounds(ac.theta_n, ac.w_theta, ac.eps_theta)
    _, f_nr_dot, _ = state.force_filter.evaluate(sim.t)
    assert f_nr_dot == pytest.approx(float(diag.rdot[0]) / lo, rel=1e-12)
    assert all(math.isfinite(v) for v in tau)
    assert state.theta_hat == theta_hat  # the estimate itself is left to the law


def test_freeze_holds_the_estimates_and_the_integrators(geometry, plant_s1, controller_config):
    from arc_force_control.core.models.surface import normal_force, SurfaceAngle
    law, before, sim = _law_run(geometry, plant_s1, controller_config, 50)
    y = sim.output()
    f_n = normal_force(y.force_xy, SurfaceAngle.at(sim.t, geometry).phi)
    _, after, diag = law.step(before, sim.t, y.q, y.qd, f_n, freeze=True)
    assert diag.P_theta == 0.0
    assert _same(after, before, ESTIMATES + ('I_f', 'z_p'))
    _, again, _ = law.step(after, sim.t + 0.002, y.q, y.qd, f_n)
    assert again.I_f != after.I_f  # and not frozen otherwise


def test_saturated_samples_freeze_adaptation_and_integrators(geometry, plant_s1,
                                                             controller_config):
    """Anti-windup: with limits that bind, a saturated sample moves no estimate."""
    ctl = GuardedController(geometry, controller_config, SafetyConfig(torque_fault_factor=100.0),
                            limits=ScaraLimitsConfig(torque_limits=(100.0, 12.0)))
    sim = Simulator(geometry, plant_s1[1])
    saturated = free = 0
    for _ in range(1000):
        before = ctl.state
        y = sim.output()
        cmd = ctl.step(sim.t, y.q, y.qd, y.force_xy)
        after = ctl.state
        if before is not None and cmd.status == 'saturated':
            saturated += 1
            assert cmd.frozen
            assert all(abs(v) <= lim for v, lim in zip(cmd.tau, (100.0, 12.0)))
            assert _same(after, before, ESTIMATES + ('I_f', 'z_p'))
        elif before is not None and cmd.status == 'ok' and cmd.contact:
            free += after.I_f != before.I_f
        sim.advance(cmd.tau)
    assert saturated > 20 and free > 20, (saturated, free)
    assert ctl.counters.saturated == saturated


def test_contact_loss_freezes_and_regain_restarts(geometry, plant_s1, controller_config):
    """A desired force f_nd = -8 + 15 cos(2 pi t) that crosses zero pulls the tool off."""
    ctl = GuardedController(geometry, controller_config.replace(f_nd_offset=-8.0,
                                                                f_nd_amplitude=15.0),
                            SafetyConfig(frozen_zero_exempt=True))   # the sim's exact sensor
    sim = Simulator(geometry, plant_s1[1])
    events, frozen_ok = [], True
    for _ in range(1500):
        before = ctl.state
        y = sim.output()
        cmd = ctl.step(sim.t, y.q, y.qd, y.force_xy)
        if cmd.event:
            events.append(cmd.event)
        if before is not None and not cmd.contact and cmd.status != 'safe':
            after = ctl.state
            frozen_ok &= _same(after, before, ESTIMATES + ('I_f', 'z_p'))
        sim.advance(cmd.tau)
    assert 'contact lost' in events and 'contact regained' in events, events
    assert frozen_ok and ctl.counters.contact_losses >= 1
    assert ctl.counters.restarts >= 1 and ctl.counters.stops == 0


def test_simulate_runs_the_same_safety_layer(geometry, plant_s1, controller_config):
    from arc_force_control.core.plant.scara_simulate import simulate
    log = simulate(geometry, plant_s1[1], controller_config, 0.5,
                   SafetyConfig(torque_fault_factor=100.0),
                   limits=ScaraLimitsConfig(torque_limits=(40.0, 8.0)))
    assert np.max(np.abs(log['cmd1'])) <= 40.0 and np.max(np.abs(log['cmd2'])) <= 8.0
    sat = np.asarray(log['saturated']) == 1.0
    assert sat.any() and log.meta['counters']['saturated'] == int(sat.sum())
    theta = np.asarray(log['theta_hat'])
    # the estimate logged at sample k is the one used there; a saturated sample k leaves
    # sample k + 1 with the same estimate
    idx = np.flatnonzero(sat[:-1])
    assert np.all(theta[idx + 1] == theta[idx])


def test_the_law_integrates_over_the_time_between_accepted_samples(geometry, plant_s1,
                                                                   controller_config):
    """Missed samples: I_f, z_p and the estimates advance by the stamps' dt, not by T."""
    T = controller_config.sample_period
    ctl, sim = _guarded(geometry, plant_s1, controller_config, n=50)
    g = ctl.layer_guard
    assert g.integration_step(sim.t) == T  # 2 ms after the last, to the nanosecond
    assert g.integration_step(ctl.last.t + T + 4e-10) == T
    assert g.integration_step(ctl.last.t + 3 * T) == pytest.approx(3 * T)
    assert g.integration_step(ctl.last.t + 1.0) == pytest.approx(5 * T)  # the bound
    sim.advance(ctl.layer.last_command)  # one sample missed: the next comes 4 ms later
    y = sim.output()
    before = ctl.state
    cmd = ctl.step(sim.t, y.q, y.qd, y.force_xy)
    assert cmd.status == 'ok'
    after, d = ctl.state, cmd.diag
    assert after.I_f == pytest.approx(before.I_f + 2 * T * d.e_f, rel=1e-12)
    assert d.P_theta != 0.0 and after.theta_hat == pytest.approx(
        before.theta_hat + 2 * T * d.P_theta, rel=1e-12)  # inside its set: not projected


def test_the_admittance_state_integrates_over_the_stamps_dt(geometry, plant_s1):
    from arc_force_control.core.config.loading import load_run
    from arc_force_control.core.models.surface import normal_force, SurfaceAngle
    _, _, ctrl = load_run('s1', 'admittance')
    law, state, sim = _law_run(geometry, plant_s1, ctrl, 50)
    y = sim.output()
    f_n = normal_force(y.force_xy, SurfaceAngle.at(sim.t, geometry).phi)
    _, one, _ = law.step(state, sim.t, y.q, y.qd, f_n)
    _, two, _ = law.step(state, sim.t, y.q, y.qd, f_n, dt=2 * ctrl.sample_period)
    assert two.v_a - state.v_a == pytest.approx(2.0 * (one.v_a - state.v_a), rel=1e-12)
    assert two.I_f - state.I_f == pytest.approx(2.0 * (one.I_f - state.I_f), rel=1e-12)


def test_a_lone_clock_jump_is_refused_and_a_confirmed_one_taken():
    from arc_force_control.core.safety.timeline import StampTimeline
    T = 2_000_000
    line = StampTimeline(lead_ns=1_000_000_000, confirm=3)
    last = 100 * T
    assert line.check(last + T, last) is None
    jump = last + 10**15  # 1e6 s ahead
    for stamp in (jump, jump):  # the joint state and the wrench of the jumped sample
        with pytest.raises(RejectedInput, match=r'clock jump .* \(1 so far\)'):
            line.check(stamp, last)
    assert line.check(last + T, last) is None  # the old timeline goes on: the jump is dropped
    with pytest.raises(RejectedInput, match=r'\(1 so far\)'):
        line.check(jump + T, last + T)
    with pytest.raises(RejectedInput, match=r'\(2 so far\)'):
        line.check(jump + 2 * T, last + T)
    assert line.check(jump + 3 * T, last + T) == jump + T  # confirmed: its first stamp
    # and back: a sim restarted on its old time, 1e6 s behind the timeline taken
    now = jump + 3 * T
    for k in range(1, 3):
        with pytest.raises(RejectedInput, match=rf'behind .* \({k} so far\)'):
            line.check(last + k * T, now)
    assert line.check(last + 3 * T, now) == last + T
    assert line.check(now - 100 * T, now) is None  # 0.2 s behind: on the timeline (older)


def test_a_gap_longer_than_the_watchdog_restarts_the_law_by_57(geometry, plant_s1,
                                                               controller_config):
    """Lock-step has no watchdog: samples missing for over 25 periods restart the law."""
    ctl, sim = _guarded(geometry, plant_s1, controller_config, n=50)
    for _ in range(24):   # 24 samples missed: integrated over, no restart
        sim.advance(ctl.layer.last_command)
    y = sim.output()
    cmd = ctl.step(sim.t, y.q, y.qd, y.force_xy)
    assert cmd.status == 'ok' and not cmd.restarted
    for _ in range(26):   # 26 missed: a gap
        sim.advance(ctl.layer.last_command)
    y = sim.output()
    cmd = ctl.step(sim.t, y.q, y.qd, y.force_xy)
    assert cmd.status == 'ok' and cmd.restarted and cmd.event == 'restart after a gap'
    assert cmd.diag.f_nr == pytest.approx(cmd.diag.f_n, abs=1e-12)   # (57): from the state
