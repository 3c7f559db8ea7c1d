"""
The arm's safety layer: what it refuses, when it stops the arm, and how the stop behaves.

Closed-loop cases run the UR5e on a1 through :class:`ArmSimulation` and judge by the plant's
truth; the refusals feed :class:`ArmGuard` directly and compare its state before and after.
"""

import math

from arc_force_control.core.config.params import SafetyConfig
from arc_force_control.core.config.urdf_params import load_arm_config, load_arm_plant_config
from arc_force_control.core.law.urdf_setup import build_arm_law
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
from arc_force_control.core.safety.guard import arm_limits, ArmGuard
import numpy as np
import pytest

pytest.importorskip('pinocchio')
pytest.importorskip('mujoco')


def _run(safety: dict, samples: int, robot: str = 'ur5e', scenario: str = 'a1',
         plant: dict | None = None):
    """Run ``samples`` samples; return (sim, rows)."""
    arm, law = load_arm_config(robot)
    sim = ArmSimulation(arm, law, load_arm_plant_config(scenario, plant, robot), 'arc', None,
                        SafetyConfig.from_params(safety))
    rows = []
    for _ in range(samples):
        tau, row = sim.sample()
        rows.append(row)
        sim.advance(tau)
    return sim, rows


def _guard(robot='ur5e', **safety):
    arm, law = load_arm_config(robot)
    setup = build_arm_law(arm, law)
    guard = ArmGuard(setup, SafetyConfig.from_params(safety), law.sample_period, 40.0,
                     (arm.payload_mass_min, arm.payload_mass_max, arm.payload_inertia_max))
    return guard, setup


def _contact_force(setup, f_n: float) -> np.ndarray:
    return f_n * setup.plane.normal


def test_the_limits_come_from_the_urdf_and_the_inertia():
    """
    Position, velocity, effort limits are the URDF's; the servo and the jump bound the M's.

    Recomputed independently from pinocchio's crba and a sampled-time model of each joint.
    """
    import pinocchio as pin
    guard, setup = _guard(velocity_limit_scale=0.5, torque_limit_scale=0.8)
    m = setup.model.model
    lim = guard.limits
    np.testing.assert_array_equal(lim.joint_position_min, m.lowerPositionLimit)
    np.testing.assert_array_equal(lim.joint_position_max, m.upperPositionLimit)
    np.testing.assert_allclose(lim.max_joint_velocity, 0.5 * m.velocityLimit, rtol=1e-15)
    np.testing.assert_allclose(lim.torque_limits, 0.8 * m.effortLimit, rtol=1e-15)
    arm, _ = load_arm_config('ur5e')
    mass = pin.crba(m, m.createData(), setup.home)
    mass = np.triu(mass) + np.triu(mass, 1).T
    jv = setup.model.jacobian(setup.home)[:3]
    # the jump bound: the effort limits and 1000 N in the worst direction, through M^-1,
    # each reached by a sampled search over signs and directions, never above the bound
    inv = np.linalg.inv(mass)
    rng = np.random.default_rng(5)
    for _ in range(2000):
        tau = np.asarray(m.effortLimit) * rng.choice([-1.0, 1.0], 6)
        f = rng.normal(size=3)
        f *= 1000.0 / np.linalg.norm(f)
        acc = np.abs(inv @ (tau + jv.T @ f))
        assert np.all(acc <= np.asarray(lim.max_joint_acceleration) / 2.0 * (1 + 1e-12))
    # the stop's servo at home: K = w^2 M-, D = 2 w M- with M- the lightest arm's inertia
    # (crba, no armature here, the lightest payload at the tool), w the bandwidth (stable
    # with two samples of command delay at this w: test_arm_stop.py checks the coupled
    # sampled servo); its diagonal is what the limits report
    w = SafetyConfig().stop_bandwidth
    light = mass + arm.payload_mass_min * (jv.T @ jv)
    stiffness, damping = lim.servo.gains(setup.home)
    np.testing.assert_allclose(stiffness, w * w * light, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(damping, 2.0 * w * light, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(lim.hold_stiffness, np.diag(stiffness), rtol=1e-12)
    np.testing.assert_allclose(lim.brake_damping, np.diag(damping), rtol=1e-12)
    assert lim.hold_stiffness[5] < 5.0 and lim.brake_damping[5] < 0.1   # the light wrist


def test_a_glitch_is_refused_and_changes_nothing():
    """A jump, a NaN, a wrong shape: the safe command, the law's state and counters kept."""
    guard, setup = _guard()
    q, qd = setup.home.copy(), np.zeros(setup.model.n)
    force = _contact_force(setup, -30.0)
    first = guard.step(0.0, q, qd, force)
    assert first.status == 'ok'
    state, last, samples = guard.state, guard.last, guard.counters.samples
    jumped = q.copy()
    jumped[1] += 0.2    # 0.2 rad in one sample at rest
    glitches = [(jumped, qd, force), (q, np.full(6, np.nan), force),
                (q, qd, force + np.array([0.0, 0.0, 2000.0])), (q[:5], qd, force),
                (q, qd, force[:2])]
    for k, (gq, gqd, gf) in enumerate(glitches, start=1):
        cmd = guard.step(0.002 * k, gq, gqd, gf)
        assert cmd.status == 'safe' and cmd.reason.startswith('input refused'), cmd.reason
        np.testing.assert_array_equal(cmd.tau, first.tau)     # hold: the last one sent
        assert guard.state is state and guard.last is last
    assert guard.counters.rejected_inputs == len(glitches)
    assert guard.counters.samples == samples
    # the next plausible sample goes on, integrated over the time since the last accepted,
    # at most 5 samples
    assert guard.integration_step(0.008) == pytest.approx(0.008)
    assert guard.integration_step(0.012) == pytest.approx(0.010)
    assert guard.step(0.012, q, qd, force).status in ('ok', 'saturated')
    assert guard.state is not state


def test_a_first_sample_in_danger_is_refused_then_a_plausible_one_stops():
    """Nothing before a first sample tells a glitch from a state: refused; confirmed, stop."""
    guard, setup = _guard()
    q = setup.home.copy()
    q[0] = 7.0   # outside the UR5e's +-2 pi
    force = _contact_force(setup, -30.0)
    zero = np.zeros(6)
    cmd = guard.step(0.0, q, zero, force)
    assert cmd.status == 'safe' and 'outside the workspace' in cmd.reason
    assert guard.state is None and not guard.stop.active
    cmd = guard.step(0.002, q, zero, force)
    assert cmd.status == 'stop' and 'outside the workspace' in cmd.reason
    assert guard.counters.stops == 1


def test_a_singular_posture_latches_the_stop():
    """The law refuses an ill-conditioned J_r: on an arm that is a state to stop in."""
    arm, law = load_arm_config('ur5e', overrides={'max_condition': 1.0})
    setup = build_arm_law(arm, law)
    guard = ArmGuard(setup, SafetyConfig(), law.sample_period, 40.0)
    cmd = guard.step(0.0, setup.home, np.zeros(6), _contact_force(setup, -30.0))
    assert cmd.status == 'stop' and 'max_condition' in cmd.reason
    assert guard.stop.active and guard.state is None


@pytest.mark.parametrize('payload', [2.0, 0.0])
def test_overspeed_stops_the_arm_and_holds_it_against_gravity(payload):
    """
    A velocity limit the path exceeds: the stop latches, the arm comes to rest and stays.

    The path's joint rates are about 0.1 rad/s; a limit at 1 % of the URDF's (0.031 rad/s)
    trips early. Then, by the plant's truth: every joint at rest 1 s later, and held there
    (gravity compensated with the estimates) to 2 mrad; with the 2 kg payload and with none
    (the wrist's own inertia, a hundredth of what it carries: its servo must stay stable).
    """
    sim, rows = _run({'velocity_limit_scale': 0.01}, 1500, plant={'payload_mass': payload})
    assert 'max_joint_velocity' in sim.faults['stop'], sim.faults
    stopped = [r for r in rows if r['stop']]
    first = next(i for i, r in enumerate(rows) if r['stop'])
    assert len(stopped) == len(rows) - first    # latched for the rest of the run
    assert sim.counters.stops == 1 and sim.counters.output_faults == 0
    # the arm at rest 1 s after the stop began, and still 2 s later: judged by the true
    # positions (the plant's sampled velocity of a tip stuck in Coulomb friction, sign(v),
    # is not the rate of its position: RK4 stages straddle the sign change)
    late = rows[first + 500:]
    rate = max(float(np.max(np.abs(b['q'] - a['q']))) / 0.002 for a, b in zip(late, late[1:]))
    assert rate < 2.5e-3, rate   # measured: 1.6e-3, 1.8e-3 rad/s
    drift = np.max(np.abs(late[-1]['q'] - late[0]['q']))
    print(f'stopped at t = {rows[first]["t"]:.3f} s; drift over the last '
          f'{late[-1]["t"] - late[0]["t"]:.1f} s: {drift:.2e} rad')
    assert drift < 2e-3
    # the torques of the stop stay within the limits
    assert all(np.all(np.abs(r['tau']) <= sim.limits + 1e-12) for r in stopped)


def test_the_force_ceiling_stops_and_the_stop_yields_above_it():
    """
    A ceiling below the task's force: the stop latches and keeps |F| bounded near it.

    f_nd reaches -40 N; a 33 N ceiling trips as the force rises to it. Held against the
    surface (an arm's stop does not yield), it relieves along the normal, so the contact
    force the plant reports stays within 15 % of the ceiling.
    """
    sim, rows = _run({'max_contact_force': 33.0}, 1200)
    assert 'force ceiling' in sim.faults['stop'], sim.faults
    first = next(i for i, r in enumerate(rows) if r['stop'])
    peak = max(abs(r['f_n']) for r in rows[first:])
    print(f'stop at t = {rows[first]["t"]:.3f} s, |f_n| then at most {peak:.2f} N')
    assert peak <= 1.15 * 33.0
    assert all(np.all(np.abs(r['tau']) <= sim.limits + 1e-12) for r in rows)


def test_the_ceiling_defaults_to_twice_the_largest_desired_force():
    guard, _ = _guard()
    assert guard.ceiling == 80.0
    guard, _ = _guard(max_force=60.0)
    assert guard.ceiling == 60.0
    guard, _ = _guard(max_contact_force=50.0)
    assert guard.ceiling == 50.0


def test_the_stop_modes():
    """brake: damping and gravity, never more than the limits; zero: no torque at all."""
    guard, setup = _guard(safe_reaction='brake')
    force = _contact_force(setup, -30.0)
    q = setup.home.copy()
    qd = np.full(6, 0.5)
    qd_fast = qd.copy()
    qd_fast[0] = 4.0    # above the UR5e's pi rad/s
    assert guard.step(0.0, q, qd, force).status in ('ok', 'saturated')
    cmd = guard.step(0.002, q + 0.001, qd_fast, force)
    assert cmd.status == 'stop' and 'max_joint_velocity' in cmd.reason
    lim = guard.limits
    damping = lim.servo.gains(q + 0.001)[1]   # the servo at the posture the stop began at
    expected = np.clip(-damping @ qd_fast + guard.gravity(q + 0.001),
                       -np.asarray(lim.torque_limits), lim.torque_limits)
    np.testing.assert_allclose(cmd.tau, expected, rtol=1e-12, atol=1e-12)
    guard, setup = _guard(safe_reaction='zero')
    guard.step(0.0, q, qd, force)
    cmd = guard.step(0.002, q + 0.001, qd_fast, force)
    assert cmd.status == 'stop' and np.all(cmd.tau == 0.0)


def test_the_gravity_of_the_stop_is_the_models_with_the_estimates():
    """g(q) with the law's estimates is pinocchio's gravity of the URDF with that payload."""
    import pinocchio as pin
    guard, setup = _guard()
    rng = np.random.default_rng(3)
    for _ in range(5):   # before the law ran: the nominal parameters (no payload)
        q = setup.home + rng.uniform(-0.5, 0.5, 6)
        np.testing.assert_allclose(guard.gravity(q), setup.model.gravity(q), rtol=1e-10,
                                   atol=1e-10)
    guard.step(0.0, setup.home, np.zeros(6), _contact_force(setup, -30.0))
    beta = np.array([2.0, 0.02, -0.04, -0.1, 0.01, 0.0, 0.01, 0.0, 0.0, 0.005])
    guard.state = guard.state._replace(beta_hat=beta)
    model = setup.model.model.copy()
    last = model.njoints - 1
    model.inertias[last] = model.inertias[last] + pin.Inertia.FromDynamicParameters(
        setup.params.full(beta)[-10:] - setup.params.pi_0[-10:])
    for _ in range(5):
        q = setup.home + rng.uniform(-0.5, 0.5, 6)
        expected = pin.computeGeneralizedGravity(model, model.createData(), q)
        np.testing.assert_allclose(guard.gravity(q), expected, rtol=1e-10, atol=1e-10)
        assert np.max(np.abs(guard.gravity(q) - setup.model.gravity(q))) > 1.0   # 2 kg shows


def test_a_run_of_refused_samples_latches_the_stop():
    """25 refused samples in a row latch the stop; the next plausible one is stopped."""
    guard, setup = _guard()
    q, zero = setup.home.copy(), np.zeros(6)
    force = _contact_force(setup, -30.0)
    first = guard.step(0.0, q, zero, force)
    bad = np.full(3, np.nan)
    for k in range(1, 25):
        cmd = guard.step(0.002 * k, q, zero, bad)
        assert cmd.status == 'safe', k
        np.testing.assert_array_equal(cmd.tau, first.tau)
    cmd = guard.step(0.05, q, zero, bad)
    assert cmd.status == 'stop' and '25 consecutive samples refused' in cmd.reason
    assert guard.counters.stops == 1 and guard.counters.rejected_inputs == 25
    cmd = guard.step(0.052, q, zero, force)
    assert cmd.status == 'stop' and guard.stop.active


def test_limits_of_a_panda_hold_its_home_inside():
    arm, law = load_arm_config('panda')
    setup = build_arm_law(arm, law)
    lim = arm_limits(setup.model, setup.home, SafetyConfig(), 0.002,
                     (arm.payload_mass_min, arm.payload_mass_max, arm.payload_inertia_max))
    margin = SafetyConfig().stop_margin
    assert np.all(setup.home > np.asarray(lim.joint_position_min) + margin)
    assert np.all(setup.home < np.asarray(lim.joint_position_max) - margin)
    assert all(math.isfinite(a) and a > 0 for a in lim.max_joint_acceleration)


def test_a_wrench_of_the_wrong_sign_latches_the_stop():
    """A pull the surface cannot exert: the SCARA's wrench check, on the arm's 3-D force."""
    guard, setup = _guard()
    q, zero = setup.home.copy(), np.zeros(6)
    cmd = None
    for k in range(10):
        cmd = guard.step(0.002 * k, q, zero, _contact_force(setup, 30.0))   # a 30 N pull
        if cmd.status == 'stop':
            break
    assert cmd.status == 'stop' and 'wrong sign or frame' in cmd.reason, cmd
    assert k <= 3 and guard.wrench.evidence.pull >= 50.0
    # in closed loop: the sensor's sign flipped, the stop latches before the force runs away
    arm, law = load_arm_config('ur5e')
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1'), 'arc')
    real = sim.force_sensor.measure
    sim.force_sensor.measure = lambda f, q: -np.asarray(real(f, q))
    peak = 0.0
    for _ in range(400):
        tau, row = sim.sample()
        peak = max(peak, abs(row['f_n']))
        sim.advance(tau)
    print('flipped wrench:', sim.faults.get('stop', ''), f'|f_n| at most {peak:.1f} N')
    assert 'wrong sign or frame' in sim.faults['stop']
    assert peak < 40.0


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_no_false_trip_under_the_tuning_s_worst_sensing(robot):
    """
    The tuned ARC under the tuning's hardest case: no guard refuses, no stop, no fault.

    a2 with the force two samples late, the command one sample late, 1 N of noise and a 1 N
    bias per axis (:data:`~arc_force_control.analysis.tuning.ARM_PROFILE`), 4 s.
    """
    from arc_force_control.analysis.tuning import ARM_PROFILE, profile_sensor
    from arc_force_control.core.plant.mujoco_simulate import simulate_arm
    j = ARM_PROFILE.index(('a2', 2, 1))
    log = simulate_arm(robot, 'a2', 'arc', 4.0, tuned=True, sensor=profile_sensor(j, robot))
    c = log.meta['counters']
    assert (c['rejected_inputs'], c['stops'], c['output_faults']) == (0, 0, 0), log.meta['stop']
    assert np.all(log['f_n'] < 0.0)


def test_a_requested_restart_restarts_the_law_by_57_with_its_estimates():
    """A new activation: the next sample restarts the law, one period, the estimates kept."""
    guard, setup = _guard()
    q, zero = setup.home.copy(), np.zeros(6)
    force = _contact_force(setup, -30.0)
    for k in range(3):
        guard.step(0.002 * k, q, zero, force)
    beta = guard.state.beta_hat.copy()
    guard.request_restart()
    cmd = guard.step(1.0, q, zero, force)      # long after: no gap integrated
    assert cmd.restarted and guard.counters.restarts == 1
    assert guard.state.force_filter.t0 == 1.0
    assert guard.integration_step(1.002) == pytest.approx(0.002)
    # the estimates carried on from where they were (one adaptation step of one period)
    assert np.max(np.abs(guard.state.beta_hat - beta)) < 0.1
    assert not guard.step(1.002, q, zero, force).restarted


def test_a_callers_refusals_count_and_latch_the_stop():
    guard, setup = _guard()
    q, zero = setup.home.copy(), np.zeros(6)
    guard.step(0.0, q, zero, _contact_force(setup, -30.0))
    for k in range(24):
        assert guard.refuse('the message does not parse').status == 'safe'
    cmd = guard.refuse('the message does not parse')
    assert cmd.status == 'stop' and guard.counters.rejected_inputs == 25
