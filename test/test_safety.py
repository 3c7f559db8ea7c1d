"""The safety layer alone: saturation, the watchdog's states, contact loss; the law's guard."""

from arc_force_control.core.arc import ArcController
from arc_force_control.core.safety import SafetyLayer
from arc_force_control.core.simulate import Simulator
import pytest


def test_saturation_clips_each_joint_and_counts():
    s = SafetyLayer((300.0, 100.0))
    assert s.saturate((10.0, -20.0)) == ((10.0, -20.0), False)
    assert s.saturate((400.0, -150.0)) == ((300.0, -100.0), True)
    assert s.saturate((-301.0, 0.0)) == ((-300.0, 0.0), True)
    assert s.counters.saturated == 2


def test_watchdog_trips_once_holds_the_safe_command_and_recovers():
    s = SafetyLayer((300.0, 100.0), timeout_samples=5, safe_command='zero')
    s.saturate((12.0, 3.0))
    states = [s.input_tick(False) for _ in range(8)]
    assert states == ['ok'] * 4 + ['trip'] + ['stale'] * 3
    assert s.safe() == (0.0, 0.0) and s.tripped
    assert s.input_tick(True) == 'recover' and not s.tripped
    assert s.input_tick(True) == 'ok'
    assert s.counters.watchdog_trips == 1 and s.counters.stale_samples == 4
    hold = SafetyLayer((300.0, 100.0), safe_command='hold')
    hold.saturate((12.0, 3.0))
    assert hold.safe() == (12.0, 3.0)


def test_contact_loss_and_return():
    s = SafetyLayer((300.0, 100.0))
    assert [s.contact(f) for f in (-5.0, 0.0, 0.0, -1.0, -2.0)] == \
        ['ok', 'lost', 'off', 'regained', 'ok']
    assert s.counters.contact_losses == 1 and s.counters.contact_lost_samples == 2


def test_frozen_adaptation_and_non_finite_output_leave_the_state(geometry, plant_s1,
                                                                 controller_config):
    sim = Simulator(geometry, plant_s1[1])
    ctl = ArcController(geometry, controller_config)
    for _ in range(50):
        y = sim.output()
        tau, _ = ctl.step(sim.t, y.q, y.qd, y.force_xy)
        sim.advance(tau)
    before = ctl.state
    y = sim.output()
    ctl.step(sim.t, y.q, y.qd, y.force_xy, freeze=True)
    after = ctl.state
    assert (after.theta_hat, after.beta_hat, after.mu_hat, after.vartheta_hat) == \
        (before.theta_hat, before.beta_hat, before.mu_hat, before.vartheta_hat)
    state = ctl.state
    with pytest.raises(ValueError, match='non-finite torque'):
        ctl.step(sim.t + 0.002, (float('nan'), y.q[1]), y.qd, y.force_xy)
    assert ctl.state is state
