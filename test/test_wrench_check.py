"""
A wrench of the wrong sign or frame latches the stop before the push hurts; no false trips.

Every figure is scored from the plant's true contact force, never from what the controller
measured. The largest desired force of the task is 60 N (f_nd = -40 + 20 cos 2 pi t): the
stop must latch before the true push exceeds twice that.
"""

import math

from arc_force_control.core.config.loading import load_run, load_safety, load_sensor
from arc_force_control.core.config.params import (ApproachConfig, ControllerConfig,
                                                  ForceSensorConfig, SafetyConfig,
                                                  ScaraLimitsConfig, SensorConfig)
from arc_force_control.core.models.surface import normal_force, SurfaceAngle
from arc_force_control.core.plant.scara_simulate import simulate
from arc_force_control.core.safety.wrench_check import SIGN_WINDOW, WrenchCheck
import numpy as np
import pytest

#: How the sim publishes the wrench and how the controller was told to read it.
FAULTS = {
    'sign flipped': (SensorConfig(sensor_sign='on_sensor'), ForceSensorConfig()),
    'frame +90 deg': (SensorConfig(sensor_frame='sensor'),
                      ForceSensorConfig(wrench_frame='sensor', sensor_angle=math.pi / 2)),
    'frame -90 deg': (SensorConfig(sensor_frame='sensor'),
                      ForceSensorConfig(wrench_frame='sensor', sensor_angle=-math.pi / 2)),
    'frame 180 deg': (SensorConfig(sensor_frame='sensor'),
                      ForceSensorConfig(wrench_frame='sensor', sensor_angle=math.pi)),
}
LARGEST_DESIRED = 60.0
#: The wrench check alone decides: the law's torque is clipped, never a fault that stops
#: first (DRC asks 5 x its limit on S2 with 3 N of noise, 30 x on a noisy sweep point).
WRENCH_ONLY = SafetyConfig(torque_fault_factor=100.0)


def _true_push(log, geometry):
    """Return the plant's true push on the surface, -f_n [N], per sample."""
    return -np.array([normal_force((x, y), SurfaceAngle.at(t, geometry).phi)
                      for t, x, y in zip(log['t'], log['fx'], log['fy'])])


@pytest.mark.parametrize('start', ['contact', 'approach'])
@pytest.mark.parametrize('k_e', [500.0, 4000.0, 50000.0])
@pytest.mark.parametrize('fault', list(FAULTS))
def test_a_wrong_wrench_latches_before_the_push_exceeds_twice_the_task_force(
        fault, k_e, start):
    geometry, plant, ctrl = load_run('s1', 'arc', overrides={'k_e': k_e})
    approach = ApproachConfig()
    duration = 1.0
    if start == 'approach':
        plant, approach, duration = plant.replace(initial_gap=0.01), \
            ApproachConfig(start_phase='approach'), 3.5   # first touch at 1.3-2.6 s
    sensor, front = FAULTS[fault]
    log = simulate(geometry, plant, ctrl, duration, sensor=sensor, force_sensor=front,
                   approach=approach)
    stop = np.asarray(log['stop'])
    assert stop.any(), 'the stop never latched'
    k = int(np.argmax(stop > 0))
    assert np.all(stop[k:] == 1.0)  # latched
    push = _true_push(log, geometry)
    assert push[:k + 1].max() < 2.0 * LARGEST_DESIRED, (k, push[:k + 1].max())
    cmd = np.abs(np.c_[log['cmd1'], log['cmd2']])
    assert np.all(cmd <= np.asarray(ScaraLimitsConfig().torque_limits))


def test_the_wrong_sign_is_named_and_the_reaction_is_the_stop():
    geometry, plant, ctrl = load_run('s1', 'arc', overrides={'k_e': 50000.0})
    sensor, front = FAULTS['sign flipped']
    from arc_force_control.core.safety.scara_guarded import GuardedController
    from arc_force_control.core.plant.scara_simulate import Simulator
    sim = Simulator(geometry, plant, sensor)
    ctl = GuardedController(geometry, ctrl, WRENCH_ONLY, front)
    for _ in range(100):
        q, qd = sim.measured_joints()
        cmd = ctl.step(sim.t, q, qd, sim.measured_force())
        if cmd.status == 'stop':
            break
        sim.advance(cmd.tau)
    assert cmd.status == 'stop' and cmd.event.startswith('stop (hold)')
    assert 'pulls' in cmd.reason and 'wrench_sign' in cmd.reason
    ctl.reset_faults()  # a new activation releases it
    assert not ctl.stop.active and ctl.layer_guard.wrench.evidence == (0.0, 0.0, 0.0)


@pytest.mark.parametrize('mode', ['arc', 'drc', 'ac', 'hybrid', 'admittance'])
@pytest.mark.parametrize('scenario', ['s1', 's2'])
def test_no_false_trip_on_section_iv_with_3_n_of_force_noise(scenario, mode):
    geometry, plant, ctrl = load_run(scenario, mode)
    log = simulate(geometry, plant, ctrl, 10.0, WRENCH_ONLY,
                   SensorConfig(force_noise=3.0, seed=3))
    assert log.meta['counters']['stops'] == 0 and not np.any(log['stop'])


def test_no_false_trip_in_the_approach_demo_with_force_noise():
    """Approach, contact, retract and hold, with 3 N of noise: the pull test sees f_n ~ 0."""
    geometry, plant, ctrl = load_run('s1', 'arc')
    plant = plant.replace(initial_gap=0.01)
    approach = ApproachConfig(start_phase='approach', task_duration=4.0)
    log = simulate(geometry, plant, ctrl, 8.0, sensor=SensorConfig(force_noise=3.0, seed=4),
                   approach=approach)
    assert log.meta['counters']['stops'] == 0
    assert {0.0, 1.0, 3.0, 4.0} <= set(np.unique(log['phase']))  # every phase was run


#: Noisy sweep points (force noise 2.7-2.9 N, with bias, delay, surface motion and
#: disturbances) and the laws that keep contact on them (ARC, DRC, AC: the paper's gains;
#: the baselines: the package's defaults).
NOISY_POINTS = (
    (('arc', 'drc', 'ac', 'hybrid'),
     {'k_e': 5467.797495435476, 'mu': 0.3489733713451234, 'w_e': 9.063511900513697,
      'phi_e_amplitude': 0.0012129467583751998, 'disturbance_amplitude': 38.65290360969381,
      'force_noise': 2.8773029668331787, 'force_bias': [1.90599120893092, 1.90599120893092],
      'force_delay_samples': 1, 'seed': 372676,
      'beta': [5.0370140404244825, 0.7406008923674514, 1.02358309151052]}),
    (('arc', 'ac', 'hybrid'),
     {'k_e': 1152.2239345677733, 'mu': 0.19799661880662708, 'w_e': 12.706789416720893,
      'phi_e_amplitude': 0.004831723961190055, 'disturbance_amplitude': 35.71533990724412,
      'force_noise': 2.7725567471051287,
      'force_bias': [0.8953192587307637, 0.8953192587307637], 'force_delay_samples': 2,
      'seed': 635273, 'beta': [5.4818912035831895, 0.8060119516547654, 1.1139875927395941]}),
    # DRC lost contact for 13 samples here once its torque spikes (30 x the limit) are
    # clipped, not zeroed as the SCARA's first safety layer did
    (('arc', 'ac'),
     {'k_e': 6100.222081053434, 'mu': 0.42109809248899255, 'w_e': 18.828299898303396,
      'phi_e_amplitude': 0.0023195760644589307, 'disturbance_amplitude': 30.873794809511,
      'force_noise': 2.8439279218566087,
      'force_bias': [1.0383624894949373, 1.0383624894949373], 'force_delay_samples': 2,
      'seed': 443974, 'beta': [6.080568987221137, 0.894036582367422, 1.2356462682320202]}),
    (('arc', 'drc', 'ac', 'hybrid', 'admittance'),
     {'k_e': 1522.8012059679227, 'mu': 0.4171546698004774, 'w_e': 13.963174149358233,
      'phi_e_amplitude': 0.0005954054766744348, 'disturbance_amplitude': 12.528851428039617,
      'force_noise': 2.6834256066221225,
      'force_bias': [-2.943758469202333, -2.943758469202333], 'force_delay_samples': 1,
      'seed': 369628, 'beta': [4.104965224329026, 0.6035601417579594, 0.8341793294877902]}),
)


def test_no_false_trip_on_noisy_sweep_points_whose_laws_keep_contact():
    for modes, over in NOISY_POINTS:
        for mode in modes:
            geometry, plant, ctrl = load_run('s1', mode, (), over)
            log = simulate(geometry, plant, ctrl, 4.0,
                           load_safety((), over).replace(torque_fault_factor=100.0),
                           load_sensor((), over))
            counters = log.meta['counters']
            assert counters['contact_lost_samples'] == 0, (mode, over['k_e'])
            assert counters['stops'] == 0, (mode, over['k_e'])


def test_each_cusum_against_its_definition():
    """The three sums of the module docstring, on hand-built samples."""
    safety = SafetyConfig(wrong_sign_force=5.0, wrong_sign_evidence=50.0)  # stated here
    check = WrenchCheck(safety, ControllerConfig())
    # a push inside the cone: nothing accumulates
    for _ in range(100):
        assert check.update(-20.0, (0.0, -20.0), 0.0, 0.0) == ''
    assert check.evidence == (0.0, 0.0, 0.0)
    # a steady 12 N pull: 7 N of evidence per sample trips at the 8th (56 >= 50)
    for k in range(1, 8):
        assert check.update(12.0, (0.0, 12.0), 0.0, 0.0) == ''
        assert check.evidence.pull == pytest.approx(7.0 * k)
    assert 'pulls' in check.update(12.0, (0.0, 12.0), 0.0, 0.0)
    # the pull's evidence drains by the allowance per sample without it
    check.reset()
    check.update(12.0, (0.0, 12.0), 0.0, 0.0)
    check.update(0.0, (0.0, 0.0), 0.0, 0.0)
    assert check.evidence.pull == pytest.approx(2.0)
    # outside the friction cone: |f_t| - ratio |f_n| - allowance
    check.reset()
    assert check.update(-2.0, (30.0, -2.0), 0.0, 0.0) == ''
    assert check.evidence.cone == pytest.approx(30.0 - 2.0 - 5.0)
    assert check.update(-2.0, (30.0, -2.0), 0.0, 0.0) == ''  # 46 N
    assert 'friction cone' in check.update(-2.0, (30.0, -2.0), 0.0, 0.0)  # 69 N


def test_the_contact_model_sign_test_needs_motion_faster_than_the_surface():
    """The force must grow into the surface as the tool moves into it (k_e > 0, Eq. 3)."""
    config = ControllerConfig()
    check = WrenchCheck(SafetyConfig(), config)
    T, n = config.sample_period, SIGN_WINDOW
    fast = 4.0 * config.delta_e  # twice what qualifies
    # moving in at `fast` on a 20000 N/m surface read with the wrong sign: the force falls
    for k in range(3 * n):
        r_f = -fast * k * T
        f_n = -500.0 - 20000.0 * r_f  # wrong sign: falls as it goes in, yet stays a push
        why = check.update(f_n, (0.0, f_n), r_f, k * T)
        if why:
            break
    assert 'falls as the tool moves into the surface' in why
    # the same motion read the right way, or slower than delta_e the wrong way: no evidence
    for speed, sign in ((fast, 1.0), (0.5 * config.delta_e, -1.0)):
        check.reset()
        for k in range(6 * n):
            r_f = -speed * k * T
            f_n = -500.0 + sign * 20000.0 * r_f
            assert check.update(f_n, (0.0, f_n), r_f, k * T) == ''
        assert check.evidence.sign == 0.0


def test_the_cone_test_ignores_free_space_where_a_bias_points_anywhere():
    """An untared 3 + 3 N bias with 3 N noise, off the surface: no evidence of a frame."""
    check = WrenchCheck(SafetyConfig(), ControllerConfig())
    rng = np.random.default_rng(1)
    for k in range(5000):
        f = (3.0 + rng.normal(0.0, 3.0), 3.0 + rng.normal(0.0, 3.0))
        f_n = -0.38 * f[0] + 0.92 * f[1]  # the normal component at phi(0) = pi / 8 + ...
        assert 'cone' not in check.update(min(f_n, 0.0), f, 0.05, k * 0.002)
    # the same bias under a real push turned 90 degrees: |F| is large, the cone counts
    check.reset()
    reasons = [check.update(-1.0, (60.0, 0.0), 0.0, k * 0.002) for k in range(5)]
    assert any('friction cone' in r for r in reasons)


def test_the_force_ceiling_follows_the_task_with_a_floor_and_a_cap(geometry):
    from arc_force_control.core.safety.scara_guarded import GuardedController
    from arc_force_control.core.law.trajectories import SetpointMove
    _, _, ctrl = load_run('s1', 'arc')
    g = GuardedController(geometry, ctrl)
    assert g.max_contact_force() == 120.0  # 2 x (40 + 20)
    light = GuardedController(geometry, ctrl.replace(f_nd_offset=-5.0, f_nd_amplitude=0.0))
    assert light.max_contact_force() == 25.0  # 5 N + 2 x max_impact_force, not 10 N
    heavy = GuardedController(geometry, ctrl, SafetyConfig(max_force=500.0))
    heavy._pending['force'] = -400.0  # a reference waiting for the law
    assert heavy.max_contact_force() == 500.0  # never above the sensor's range
    # a live reference from -60 N down to -10 N: its start counts until the move is done
    q, qd = (-0.6873491930542706, 1.9584236108728583), (0.0, 0.0)
    g.step(0.0, q, qd, (3.5355, -3.5355))
    move = SetpointMove(-60.0, -10.0, 1.0, 0.5)
    g.layer_guard.state = g.law.retarget(g.state, 0.002, force=move)
    g.step(0.002, q, qd, (3.5355, -3.5355))   # the law follows it from here
    assert g.state.force_filter.desired == move
    assert g.max_contact_force(1.2) == 120.0
    assert g.max_contact_force(1.6) == 30.0  # 10 N + 20 N: the floor
