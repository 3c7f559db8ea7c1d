"""
Every way computing ends on an arm ends in a stop that holds it: the safety layer offline.

The UR5e on a1 through :class:`ArmSimulation`, judged by the plant's truth, with the faults a
node sees fed to :class:`ArmGuard` as the node feeds them: the wrench gone (the joint states
go on), the joint states gone, a law that raises or asks for an absurd torque, readings that
freeze, refusals in a row. The nodes' side of the same faults, in real time on a cell that is
not the controller's model, is test_arm_faults.py.
"""

import math

from arc_force_control.core.config.params import SafetyConfig
from arc_force_control.core.config.urdf_params import load_arm_config, load_arm_plant_config
from arc_force_control.core.law.urdf_setup import build_arm_law
from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
from arc_force_control.core.safety.guard import ArmGuard, unchecked_joints, workspace_postures
import numpy as np
import pytest

pytest.importorskip('pinocchio')
pytest.importorskip('mujoco')

T = 0.002
TIMEOUT = 25          # input_timeout_samples, refusal_stop_samples: the defaults
FAULT_AT = 250        # the fault's sample (0.5 s into a1, the law running)


#: The rotor inertia the stop counts on where a test says the arm's is known: half of the
#: 0.1 kg m^2 the plant as built has on every joint.
KNOWN_ARMATURE = {'armature_min': [0.05]}


def _sim(robot='ur5e', scenario='a1', sensor=None, force_lowpass=0.0, arm_overrides=None,
         plant=None, **safety):
    """a1 on the plant with the joints as built (armature, friction: not the law's model)."""
    arm, law = load_arm_config(robot, overrides=arm_overrides)
    return ArmSimulation(arm, law, load_arm_plant_config(scenario, plant, robot=robot), 'arc',
                         sensor, SafetyConfig.from_params(safety),
                         force_lowpass=force_lowpass)


def _faulted(fault, samples=FAULT_AT + 500, robot='ur5e', sensor=None, force_lowpass=0.0,
             arm_overrides=None, plant=None, delay=0, **safety):
    """
    Run a1 with ``fault`` from sample FAULT_AT, as a node would meet it; return the truth.

    ``fault(sim, k, last)`` returns the torque the plant gets at sample k >= FAULT_AT
    (``last``: the torque it held before); from the fault on, the plant applies each
    command ``delay`` samples late. Returns (sim, truth rows (t, tip, qd, f_n), the
    commands from the fault on).
    """
    sim = _sim(robot, sensor=sensor, force_lowpass=force_lowpass,
               arm_overrides=arm_overrides, plant=plant, **safety)
    last = np.zeros(sim.setup.model.n)
    truth, commands, queue = [], [], []
    for k in range(samples):
        y = sim.sim.output()
        truth.append((sim.sim.t, y.p_tip.copy(), y.qd.copy(), y.f_n))
        if k < FAULT_AT:
            tau, _ = sim.sample()
        else:
            tau = fault(sim, k, last)
            commands.append(tau)
            queue.append(np.asarray(tau, dtype=float))
            tau = queue.pop(0) if len(queue) > delay else last
        last = np.asarray(tau, dtype=float)
        sim.advance(tau)
    return sim, truth, commands


def _score(truth, limits):
    """Tip motion [mm], largest |f_n| [N], largest |qd| / limit, time to rest [s]."""
    t0, tip0 = truth[FAULT_AT][0], truth[FAULT_AT][1]
    after = truth[FAULT_AT:]
    motion = max(np.linalg.norm(tip - tip0) for _, tip, _, _ in after) * 1e3
    force = max(abs(f) for *_, f in after)
    speed = max(np.max(np.abs(qd) / np.asarray(limits.max_joint_velocity))
                for _, _, qd, _ in after)
    moving = [t for t, _, qd, _ in after if np.max(np.abs(qd)) >= 0.01]
    rest = (moving[-1] - t0 + T) if moving else 0.0
    return motion, force, speed, rest


def _held(sim, truth, commands, name, motion_mm, rest_s):
    motion, force, speed, rest = _score(truth, sim.guard.limits)
    print(f'{name}: tip motion {motion:.2f} mm, largest |f_n| {force:.1f} N, '
          f'largest |qd| {speed:.3f} of its limit, at rest after {rest:.3f} s; '
          f'stop: {sim.guard.stop.reason}')
    assert sim.guard.stop.active
    assert motion <= motion_mm and speed < 1.0 and rest <= rest_s
    assert force <= 2 * 40.0 + 10.0
    limits = np.asarray(sim.guard.limits.torque_limits)
    assert all(np.all(np.abs(c) <= limits + 1e-12) for c in commands)
    return motion, force, speed, rest


def test_the_wrench_gone_the_stop_holds_the_arm_on_its_joints():
    """The driver holds the last torque for the timeout; then the stop, on the joints."""
    def fault(sim, k, last):
        if k < FAULT_AT + TIMEOUT:
            return last
        q, qd = sim.sim.measured_joints()
        return sim.guard.step_joints(sim.sim.t, q, qd, 'no wrench').tau
    sim, truth, commands = _faulted(fault)
    # measured: 4.0 mm (most of it in the 50 ms of the last torque), at rest in 0.08 s
    _held(sim, truth, commands, 'wrench gone', 5.0, 0.15)
    assert sim.guard.stop.reason == 'no wrench' and sim.guard.counters.stops == 1


def test_the_joint_states_gone_the_last_postures_gravity_then_zero():
    """No feedback: gravity of the last posture for blind_hold, then zero (the drive's)."""
    sim = _sim()
    for _ in range(FAULT_AT):
        sim.advance(sim.sample()[0])
    q_last = np.array(sim.guard.last.q)
    gravity = sim.guard.gravity(q_last)
    t = sim.sim.t + (TIMEOUT - 1) * T   # the watchdog trips after the timeout
    first = sim.guard.blind(t, 'watchdog')
    assert first.status == 'stop' and sim.guard.stop.reason == 'watchdog'
    assert first.event == 'stop (hold): watchdog'
    np.testing.assert_allclose(first.tau, gravity, rtol=1e-12)
    taus = [sim.guard.blind(t + i * T).tau for i in range(1, 30)]
    held = 1 + sum(1 for tau in taus if np.array_equal(tau, first.tau))
    assert held == round(sim.safety.blind_hold / T)     # 25 periods: 50 ms
    assert all(np.all(tau == 0.0) for tau in taus[held - 1:])
    assert sim.guard.counters.stops == 1
    # the joint states back: the stop goes on from them (the arm held, not let go)
    q, qd = sim.sim.measured_joints()
    cmd = sim.guard.step(t + 31 * T, q, qd, sim.sim.measured_force())
    assert cmd.status == 'stop' and np.any(cmd.tau != 0.0)


@pytest.mark.parametrize('drill, reason', [('law_exception', 'the law failed'),
                                           ('torque', "the law's output")])
def test_a_law_fault_latches_the_stop_at_once(drill, reason):
    """A fault drill: the law raises, or asks for 10 x the limits; the stop, on that sample."""
    def fault(sim, k, last):
        sim.guard.drill = drill
        return sim.sample()[0]
    sim, truth, commands = _faulted(fault)
    assert reason in sim.guard.stop.reason, sim.guard.stop.reason
    assert sim.guard.counters.output_faults == 1 and sim.guard.counters.stops == 1
    _held(sim, truth, commands, drill, 1.5, 0.06)   # measured: 0.9 mm, 0.03 s


def test_refused_joints_latch_the_stop_then_it_is_blind():
    """A NaN joint position: the held torque for 24 samples, the stop, then blind."""
    def fault(sim, k, last):
        q, qd = sim.sim.measured_joints()
        q = q.copy()
        q[2] = math.nan
        return sim.guard.step(sim.sim.t, q, qd, sim.sim.measured_force()).tau
    sim, truth, commands = _faulted(fault, FAULT_AT + 60)
    np.testing.assert_array_equal(commands[0], commands[TIMEOUT - 2])   # the held torque
    assert '25 consecutive samples refused' in sim.guard.stop.reason
    assert not np.array_equal(commands[TIMEOUT - 1], commands[0])       # the gravity hold
    assert np.all(commands[-1] == 0.0)                                  # then zero


def test_a_refused_wrench_latches_the_stop_which_goes_on_from_the_joints():
    """A NaN force: after 25 refusals the stop runs on the joints (a real servo torque)."""
    def fault(sim, k, last):
        q, qd = sim.sim.measured_joints()
        return sim.guard.step(sim.sim.t, q, qd, np.full(3, math.nan)).tau
    sim, truth, commands = _faulted(fault)
    assert '25 consecutive samples refused' in sim.guard.stop.reason
    assert sim.guard.counters.stop_samples == len(commands) - (TIMEOUT - 1)
    _held(sim, truth, commands, 'wrench refused', 5.0, 0.15)   # measured: 3.8 mm, 0.08 s


def test_a_frozen_wrench_latches_the_stop():
    """The last reading again and again while the tool moves along the circle: frozen."""
    frozen = {}

    def fault(sim, k, last):
        q, qd = sim.sim.measured_joints()
        if 'force' not in frozen:
            frozen['force'] = sim.sim.measured_force().copy()
        tau = sim.guard.step(sim.sim.t, q, qd, frozen['force']).tau
        if sim.guard.stop.active:
            frozen.setdefault('stopped', k - FAULT_AT)
        return tau
    sim, truth, commands = _faulted(fault)
    assert 'a frozen sensor' in sim.guard.stop.reason, sim.guard.stop.reason
    print(f'frozen wrench: {sim.guard.stop.reason}, {frozen["stopped"]} samples in')
    assert 'not changed for 25 samples' in sim.guard.stop.reason
    assert frozen['stopped'] == 25   # the first sample the run reaches 25 unchanged ones
    _held(sim, truth, commands, 'frozen wrench', 5.0, 0.15)   # measured: 3.4 mm, 0.09 s


def test_a_frozen_joint_state_latches_the_stop():
    frozen = {}

    def fault(sim, k, last):
        if 'q' not in frozen:
            frozen['q'] = tuple(np.array(v) for v in sim.sim.measured_joints())
        return sim.guard.step(sim.sim.t, *frozen['q'], sim.sim.measured_force()).tau
    sim, truth, commands = _faulted(fault, FAULT_AT + 60)
    assert 'a frozen joint state' in sim.guard.stop.reason, sim.guard.stop.reason
    assert sim.guard.counters.stops == 1


def test_a_steady_exact_reading_is_no_frozen_sensor():
    """
    Exact zeros in free air (the simulated tip sensor: exempt), and an arm at rest.

    A reading that does not change while the tool does not move is no frozen sensor; a
    joint state that does not change while no velocity reads and the task holds still
    neither. Each the same while the tool moves (or a velocity reads) is.
    """
    guard = _sim().guard
    assert guard.safety.frozen_zero_exempt   # the offline loop's exact tip sensor
    q = guard.setup.home
    tip = guard.setup.model.forward(q)[0]
    guard.supervisor.phase = 'hold'   # the task holds the tool still
    still = _measurement(q)
    for k in range(100):
        assert guard._frozen(still._replace(force_xy=(0.0, 0.0, 0.0)), (0.0, 0.0, 0.0),
                             tip) == ''
    for k in range(100):   # a steady nonzero reading, the tool still: no travel, fine
        assert guard._frozen(still, still.force_xy, tip) == ''
    # the same reading while the tool moves 1 mm: frozen
    moved = tip + np.array([0.001, 0.0, 0.0])
    assert 'a frozen sensor' in guard._frozen(still, still.force_xy, moved)
    # a joint state identical for 25 samples with a velocity that reads nonzero: frozen
    guard.frozen_joints.reset()
    spinning = still._replace(qd=(0.1,) + (0.0,) * (len(q) - 1), force_xy=(1.0, 2.0, 3.0))
    whys = [guard._frozen(spinning._replace(force_xy=(1.0, 2.0, 3.0 + k)), None, tip)
            for k in range(30)]
    assert whys[24] == '' and 'a frozen joint state' in whys[25]


def _measurement(q):
    from arc_force_control.core.safety.input_guard import Measurement
    return Measurement(0.0, tuple(q), (0.0,) * len(q), (0.0, 0.0, -20.0))


def test_before_the_first_sample_the_safe_command_holds_the_posture_read():
    """A first sample refused (its force not finite): gravity at its joints, not zero."""
    sim = _sim()
    q, qd = sim.sim.measured_joints()
    cmd = sim.guard.step(0.0, q, qd, np.full(3, math.nan))
    assert cmd.status == 'safe'
    np.testing.assert_allclose(cmd.tau, sim.guard.gravity(q), rtol=1e-12)
    assert np.linalg.norm(cmd.tau) > 10.0   # the UR5e's shoulder and elbow carry the arm


@pytest.mark.parametrize('reaction', ['stop_then_zero', 'stop_then_gravity'])
def test_the_end_of_an_activation_stops_then_sends_its_end_command(reaction):
    def fault(sim, k, last):
        if k == FAULT_AT:
            sim.guard.begin_end('deactivated')
        q, qd = sim.sim.measured_joints()
        return sim.guard.step_joints(sim.sim.t, q, qd, sim.guard.stop.reason).tau
    sim, truth, commands = _faulted(fault, FAULT_AT + 150, end_reaction=reaction)
    assert sim.guard.counters.stops == 0   # not a fault
    end = sim.guard.end_command()
    if reaction == 'stop_then_zero':
        assert np.all(end == 0.0)
    else:
        np.testing.assert_allclose(end, sim.guard.gravity(np.array(sim.guard.last.q)))
    motion, *_ = _score(truth, sim.guard.limits)
    assert motion <= 3.0


def test_the_velocity_jump_bound_holds_over_the_workspace():
    """
    No posture inside the limits lets a joint accelerate faster than the bound allows.

    Fresh postures (not those the bound was computed on), the effort limits and the
    sensor's largest force in random signs and directions, gravity: M qdd = tau - g - J^T F.
    """
    import pinocchio as pin
    for robot in ('ur5e', 'panda'):
        arm, law = load_arm_config(robot)
        setup = build_arm_law(arm, law)
        guard = ArmGuard(setup, SafetyConfig(), T, 40.0)
        bound = np.asarray(guard.limits.max_joint_acceleration)
        m = setup.model.model
        rng = np.random.default_rng(11)
        worst = np.zeros(setup.model.n)
        for q in workspace_postures(setup.model, setup.home, 300, seed=99):
            mass = pin.crba(m, m.createData(), q)
            mass = np.triu(mass) + np.triu(mass, 1).T
            g = pin.computeGeneralizedGravity(m, m.createData(), q)
            jv = setup.model.jacobian(q)[:3]
            for _ in range(10):
                tau = np.asarray(m.effortLimit) * rng.choice([-1.0, 1.0], setup.model.n)
                f = rng.normal(size=3)
                f *= 1000.0 / np.linalg.norm(f)
                worst = np.maximum(worst, np.abs(np.linalg.solve(mass, tau - g - jv.T @ f)))
        print(f'{robot}: largest acceleration / bound {np.round(worst / bound, 3)}; '
              f'unchecked joints {unchecked_joints(guard.limits, T)}')
        assert np.all(worst <= bound)
        assert np.all(worst >= 0.2 * bound)   # and not loose beyond the factor 2 and sampling


#: (robot, push [N], direction on the plane, tip motion bound [mm], measured): pushes the arm's
#: joints can hold. The Panda's wrist (12 N m) holds at most about 58 N along the table at the
#: probe's tip (0.2 m out), so its push there is 50 N; 100 N into the table it holds.
PUSHES = [('ur5e', 100.0, 't1', 17.0, 14.1), ('ur5e', 100.0, 't2', 20.0, 16.4),
          ('panda', 50.0, 't1', 7.0, 5.6), ('panda', -100.0, 'normal', 16.0, 12.8)]


@pytest.mark.parametrize('robot, push, direction, bound, measured', PUSHES)
def test_a_push_on_the_tool_is_held_not_given_way_to(robot, push, direction, bound, measured):
    """
    A push on the tool for 0.5 s, seen by the wrist sensor: the stop, which holds.

    The hold shares the push with the surface by their stiffnesses and keeps the tool near
    where the stop began; it does not yield to the force it reads (that would hand the arm
    to whoever pushes). Through the tared wrist sensor with the nodes' 30 Hz low-pass.
    """
    from arc_force_control.core.config.urdf_params import ArmSensorConfig

    def fault(sim, k, last):
        t0 = FAULT_AT * T
        d = push * getattr(sim.setup.plane, direction)
        sim.plant.disturbance = lambda t: -d if t0 <= t < t0 + 0.5 else np.zeros(3)
        return sim.sample()[0]
    sim, truth, commands = _faulted(fault, FAULT_AT + 750, robot,
                                    ArmSensorConfig(force_source='flange_tared'), 30.0,
                                    arm_overrides=KNOWN_ARMATURE)
    motion, *_ = _held(sim, truth, commands, f'{robot} {push:g} N along {direction}', bound,
                       0.7)
    assert motion >= 0.5 * measured   # the push does move it: the threshold can fail


def test_the_stop_holds_every_joint_under_the_tasks_largest_force():
    """
    The stop's hold against gravity, the heaviest payload and the largest task force.

    The task's force at the tool tip: 40 N along the normal (a1's largest |f_nd|) with the
    friction the law allows on the plane (mu_max = 0.4), in every direction of that cone,
    with the payload the set allows at its heaviest: every joint's torque within its limit,
    and the servo's static deflection at the tip within 8 mm (UR5e) and 10.5 mm (Panda), with
    no rotor inertia counted on (the package's armature_min). (In
    any direction 40 N is more than the Panda's 12 N m wrist holds at the probe's tip.)
    """
    for robot, bound in (('ur5e', 8.0), ('panda', 10.5)):   # measured: 7.2, 9.5 mm
        arm, law = load_arm_config(robot)
        setup = build_arm_law(arm, law)
        guard = ArmGuard(setup, SafetyConfig(), T, 40.0,
                         (arm.payload_mass_min, arm.payload_mass_max, arm.payload_inertia_max),
                         armature=arm.armature_min)
        lim = guard.limits
        stiffness = lim.servo.gains(setup.home)[0]
        jv = setup.model.jacobian(setup.home)[:3]
        payload = arm.payload_mass_max * 9.81 * np.abs(jv[2])
        gravity = np.abs(setup.model.gravity(setup.home)) + payload
        worst_tau, worst_tip = 0.0, 0.0
        plane = setup.plane
        for angle in np.linspace(0.0, 2.0 * np.pi, 72, endpoint=False):
            f = 40.0 * (-plane.normal + law.mu_max * (np.cos(angle) * plane.t1
                                                      + np.sin(angle) * plane.t2))
            tau = jv.T @ f
            worst_tau = max(worst_tau, np.max((np.abs(tau) + gravity)
                                              / np.asarray(lim.torque_limits)))
            tip = jv @ np.linalg.solve(stiffness, tau)
            worst_tip = max(worst_tip, np.linalg.norm(tip) * 1e3)
        print(f'{robot}: largest share of a torque limit {worst_tau:.2f}, static deflection '
              f'at most {worst_tip:.2f} mm')
        assert worst_tau < 1.0 and worst_tip <= bound


def plant_of(armature: float) -> dict:
    """Return a plant with ``armature`` and no payload (none: the ideal joints, frictionless)."""
    if armature:
        return {'joint_armature': [armature], 'payload_mass': 0.0}
    return {'ideal_joints': True, 'payload_mass': 0.0}   # the friction needs an armature


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
@pytest.mark.parametrize('armature', [0.0, 0.05])
def test_the_stop_is_stable_on_an_arm_with_no_more_inertia_than_it_counts_on(robot, armature):
    """
    The stop's worst case: the arm no heavier than the stop counts on, commands late.

    The plant's rotor inertia exactly armature_min, no payload, and every command two
    samples late (stop_delay_samples): at rest, no joint near its limit.
    """
    def fault(sim, k, last):
        sim.guard.drill = 'law_exception'
        return sim.sample()[0]
    sim, truth, commands = _faulted(fault, FAULT_AT + 500, robot,
                                    arm_overrides={'armature_min': [armature]},
                                    plant=plant_of(armature),
                                    delay=2)
    motion, force, speed, rest = _score(truth, sim.guard.limits)
    # at rest by the joints' positions over the last 0.2 s (on the ideal joints the tip's
    # exact Coulomb friction flips its sign each step: a sampled velocity that chatters)
    late = [row[1] for row in truth[-100:]]
    drift = max(np.linalg.norm(b - a) for a, b in zip(late, late[1:])) / T
    print(f'{robot}, armature {armature} on both sides, no payload, 2 samples late: tip '
          f'{motion:.2f} mm, |qd| at most {speed:.3f} of its limit; over the last 0.2 s the '
          f'tip moves at most {drift * 1e3:.3f} mm/s')
    assert 'the law failed' in sim.guard.stop.reason
    assert speed < 0.1 and motion <= 3.0 and drift < 1e-3


def _coupled_radius(stiffness, damping, mass, period, delay):
    """Return the spectral radius of the n-joint sampled servo, ``delay`` samples late."""
    n = len(mass)
    minv = np.linalg.inv(mass)
    b1, b2 = 0.5 * period * period * minv, period * minv
    size = (2 + delay) * n
    a = np.zeros((size, size))
    eye = np.eye(n)
    a[:n, :n], a[:n, n:2 * n] = eye, period * eye
    a[n:2 * n, n:2 * n] = eye
    if delay == 0:
        a[:n, :n] -= b1 @ stiffness
        a[:n, n:2 * n] -= b1 @ damping
        a[n:2 * n, :n] -= b2 @ stiffness
        a[n:2 * n, n:2 * n] -= b2 @ damping
        a = a[:2 * n, :2 * n]
    else:
        last = slice((1 + delay) * n, (2 + delay) * n)   # the command of `delay` ago acts
        a[:n, last], a[n:2 * n, last] = b1, b2
        a[2 * n:3 * n, :n], a[2 * n:3 * n, n:2 * n] = -stiffness, -damping
        for i in range(1, delay):
            a[(2 + i) * n:(3 + i) * n, (1 + i) * n:(2 + i) * n] = eye
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def test_the_coupled_servo_is_stable_on_every_arm_heavier_than_the_lightest():
    """
    The whole sampled servo, every joint coupled through the arm's inertia, two samples late.

    At postures drawn inside the limits: on the lightest arm (the URDF, armature_min, no
    payload) its spectral radius is within STOP_RADIUS; on arms heavier than it (a payload
    at the tool up to 4 kg, rotor inertia up to 1 kg m^2 beyond armature_min on each joint,
    random) it stays below 1. An oracle of its own: the coupled matrices, not the modal
    argument the design rests on.
    """
    rng = np.random.default_rng(8)
    worst_light, worst_heavy, checked = 0.0, 0.0, 0
    for robot in ('ur5e', 'panda'):
        arm, law = load_arm_config(robot)
        setup = build_arm_law(arm, law)
        for armature in (0.0, 0.05):
            guard = ArmGuard(setup, SafetyConfig(), T, 40.0, (0.0, 4.0, 0.02),
                             armature=[armature])
            servo = guard.limits.servo
            for q in workspace_postures(setup.model, setup.home, 12, seed=3):
                k, d = servo.gains(q)
                light = servo.inertia(q)
                worst_light = max(worst_light, _coupled_radius(k, d, light, T, 2))
                jv = setup.model.jacobian(q)[:3]
                for _ in range(4):
                    heavy = (light + rng.uniform(0.0, 4.0) * (jv.T @ jv)
                             + np.diag(rng.uniform(0.0, 1.0, setup.model.n)))
                    worst_heavy = max(worst_heavy, _coupled_radius(k, d, heavy, T, 2))
                    checked += 1
    print(f'{checked} heavier arms: spectral radius at most {worst_heavy:.4f}; on the '
          f'lightest at most {worst_light:.4f}')
    assert worst_light <= 0.98 + 1e-6 and worst_heavy < 1.0


def _approach(sensor, gap=0.005, samples=2500, dead_from=None):
    """Run an approach from ``gap`` [m]; from sample ``dead_from`` the sensor reads zeros."""
    from arc_force_control.core.config.urdf_params import ArmSensorConfig
    from arc_force_control.core.config.params import ApproachConfig
    arm, law = load_arm_config('ur5e')
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1', robot='ur5e'), 'arc',
                        ArmSensorConfig(force_source=sensor),
                        approach=ApproachConfig(start_phase='approach'), initial_gap=gap,
                        force_lowpass=20.0 if sensor != 'tip' else 0.0)
    if sensor == 'flange_tared':   # its tare, as a user takes it in free air
        sim.sim._tare = sim.sim.free_air_force()
    peak = 0.0
    for k in range(samples):
        if dead_from is not None and k == dead_from:   # the driver publishes zeros now
            zeros = np.zeros(3)
            sim.sim.measured_wrench = lambda: (zeros, zeros)
            sim.sim.measured_force = lambda payload=None: zeros
        tau, _ = sim.sample()
        peak = max(peak, -sim.sim.output().f_n)
        sim.advance(tau)
        if sim.guard.stop.active:
            break
    return sim, peak


def test_a_dead_sensor_reading_zeros_stops_the_approach():
    """
    A wrist sensor that dies in the approach and reads exactly zero: the frozen check.

    An exact simulated tip sensor reads zero in free air (exempt from that check): a dead one
    there is caught by approach_max_travel before the tool presses hard (20 mm past its
    start at 2000 N/m: at most 30 N).
    """
    sim, peak = _approach('flange_tared', dead_from=200)
    print(f'dead wrist sensor: {sim.guard.stop.reason}; the true force at most {peak:.1f} N')
    assert 'a frozen sensor' in sim.guard.stop.reason and peak < 1.0
    sim, peak = _approach('tip', dead_from=0)
    print(f'dead tip sensor: {sim.guard.stop.reason}; the true force at most {peak:.1f} N')
    assert 'the approach moved 20.' in sim.guard.stop.reason and peak < 31.0


def test_a_stop_pressing_on_the_surface_relieves_the_clamp_along_the_normal():
    """
    The force ceiling trips; the stop then eases the tool out along the normal.

    Until it presses no harder than stop_relief_force, at most stop_relief_travel, along
    the normal alone.
    """
    sim = _sim(max_contact_force=33.0, stop_relief_force=20.0)
    rows = []
    for k in range(1500):
        tau, row = sim.sample()
        rows.append((sim.sim.t, sim.sim.output().f_n, sim.sim.output().p_tip.copy(),
                     row['stop']))
        sim.advance(tau)
    first = next(i for i, r in enumerate(rows) if r[3])
    tip0 = rows[first][2]
    final_force = -rows[-1][1]
    normal = sim.setup.plane.normal
    out = float(normal @ (rows[-1][2] - tip0))
    along = np.linalg.norm((rows[-1][2] - tip0) - out * normal)
    print(f'stopped at {-rows[first][1]:.1f} N; after {rows[-1][0] - rows[first][0]:.2f} s '
          f'pressing {final_force:.1f} N, the tool {out * 1e3:.2f} mm out along the normal, '
          f'{along * 1e3:.2f} mm along the surface')
    assert 'force ceiling' in sim.guard.stop.reason
    assert final_force <= 21.0 and 0.0 < out <= 0.0101 and along < 2e-3
