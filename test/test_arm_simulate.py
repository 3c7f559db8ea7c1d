"""
The law on the UR5e and the Panda in closed loop with the MuJoCo plant: the claims, checked.

a1 (Section IV's S1 on an arm: an unknown 2 kg payload, an unknown stiffness, friction, a
5 cm circle at 5 cm/s under a moving force): contact kept throughout, by the plant's truth;
over the final 2 s RMS path error <= 1 mm, orientation error <= 0.5 degree, force error
<= 1 N, and ARC's final errors at most a third of DRC's. a2 (S2 on an arm): ARC tracks best
of ARC, DRC and AC. These claims are Section IV's, on the law's own model of the arm: the
plant's joints are the URDF's (``ideal_joints``; test_arm_friction.py runs the joints as
built). A run repeats bit for bit. The configuration refuses what does not fit.
"""

from concurrent.futures import ProcessPoolExecutor
import os

from arc_force_control.core.config.params import ConfigError
from arc_force_control.core.config.urdf_params import (ArmConfig, ArmControllerConfig,
                                                       load_arm_config)
from arc_force_control.core.law.urdf_setup import build_arm_law
from arc_force_control.core.plant.mujoco_simulate import simulate_arm
import numpy as np
import pytest

#: The runs the claims need, (robot, scenario, law, duration, plant step), run once for the
#: module on every core: 10 s for the claims, 4 s for the baselines, 3 s for the plant step.
RUNS = ([(r, 'a1', m, 10.0, None) for r in ('ur5e', 'panda') for m in ('arc', 'drc')]
        + [(r, 'a2', m, 10.0, None) for r in ('ur5e', 'panda') for m in ('arc', 'drc', 'ac')]
        + [(r, 'a1', m, 4.0, None) for r in ('ur5e', 'panda') for m in ('hybrid', 'admittance')]
        + [('ur5e', 'a2', 'arc', 3.0, h) for h in (0.001, 0.0005)])
_LOGS: dict = {}


def _simulate(key: tuple):
    robot, scenario, law, duration, step = key
    return key, simulate_arm(robot, scenario, law, duration,
                             plant_overrides={'ideal_joints': True,
                                              **({'timestep': step} if step else {})})


def _run(robot: str, scenario: str, mode: str, duration: float = 10.0, step=None):
    """Return a run of RUNS (all of them are computed in parallel at the first call)."""
    if not _LOGS:
        with ProcessPoolExecutor(max_workers=min(len(RUNS), os.cpu_count() or 1)) as pool:
            _LOGS.update(pool.map(_simulate, RUNS))
    return _LOGS[robot, scenario, mode, duration, step]


def _final(log, start: float = 8.0) -> dict:
    """RMS path error [mm], orientation error [deg] and force error [N] over t >= start."""
    k = log['t'] >= start - 1e-9
    return {'path': 1e3 * float(np.sqrt(np.mean(log['path_error'][k] ** 2))),
            'orientation': float(np.degrees(np.sqrt(np.mean(log['orientation_error'][k] ** 2)))),
            'force': float(np.sqrt(np.mean(log['e_f'][k] ** 2)))}


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_a1_keeps_contact_and_tracks_within_the_targets(robot):
    arc, drc = _run(robot, 'a1', 'arc'), _run(robot, 'a1', 'drc')
    for log in (arc, drc):
        assert np.all(log['f_n'] < 0.0), 'contact lost (plant truth)'
        assert log.meta['counters']['saturated'] == 0
    a, d = _final(arc), _final(drc)
    print(robot, 'a1 final ARC', a, 'DRC', d)
    assert a['path'] <= 1.0 and a['orientation'] <= 0.5 and a['force'] <= 1.0
    # and within three times of what was measured (0.010 mm, 0.0034 deg, 0.17 N): a guard
    # against a regression the targets above would let through
    assert a['path'] <= 0.03 and a['orientation'] <= 0.011 and a['force'] <= 0.5
    for key in a:
        assert a[key] <= d[key] / 3.0, (key, a[key], d[key])
    # the estimates are exercised: theta_hat = 1 / k_e_hat has come at least 5 times closer
    # to the truth than it started, the payload mass estimate within 10 % of 2 kg
    theta = arc.meta['true_theta']
    assert abs(arc['theta_hat'][-1] - theta) < abs(arc['theta_hat'][0] - theta) / 5.0
    assert arc['beta_hat1'][-1] == pytest.approx(arc.meta['true_payload_parameters'][0],
                                                 rel=0.1)
    assert arc['mu_hat'][-1] == pytest.approx(arc.meta['true_mu'], rel=0.1)


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_a2_arc_tracks_best_of_arc_drc_and_ac(robot):
    runs = {m: _run(robot, 'a2', m) for m in ('arc', 'drc', 'ac')}
    finals = {m: _final(log) for m, log in runs.items()}
    stopped = {m: int(np.sum(log['stop'])) for m, log in runs.items()}
    print(robot, 'a2 final', finals, 'stopped samples', stopped,
          {m: log.meta['stop'] for m, log in runs.items()})
    for m in ('arc', 'drc'):   # the robust laws run through: contact kept, never stopped
        assert np.all(runs[m]['f_n'] < 0.0), (m, 'contact lost (plant truth)')
        assert stopped[m] == 0 and not np.any(runs[m]['fault']), m
    # AC, without the robust term, may be stopped by the safety layer (the Panda's wrist
    # passes its URDF velocity limit): then it tracked worse than any law that ran through
    through = [m for m in ('drc', 'ac') if stopped[m] == 0 and np.all(runs[m]['f_n'] < 0.0)]
    if stopped['ac']:
        assert 'max_joint_velocity' in runs['ac'].meta['stop'] or 'ceiling' in \
            runs['ac'].meta['stop'], runs['ac'].meta['stop']
    for key in ('path', 'orientation', 'force'):
        assert finals['arc'][key] <= min(finals[m][key] for m in through), key


def test_a_run_repeats_bit_for_bit():
    one, two = simulate_arm('ur5e', 'a2', 'arc', 0.5), simulate_arm('ur5e', 'a2', 'arc', 0.5)
    for name in one.columns:
        np.testing.assert_array_equal(one[name], two[name], err_msg=name)


def test_the_arm_configuration_refuses_what_does_not_fit():
    arm, law = load_arm_config('ur5e')
    with pytest.raises(ConfigError, match='home has 3 values, the arm has 6 joints'):
        build_arm_law(arm.replace(home=(0.0, 0.0, 0.0)), law)
    with pytest.raises(ConfigError, match='joint.*not in the URDF'):
        build_arm_law(arm.replace(joints=('shoulder_pan_joint', 'nope')), law)
    with pytest.raises(ConfigError, match="tool frame 'nope'"):
        build_arm_law(arm.replace(tool_frame='nope'), law)
    with pytest.raises(ConfigError, match='payload_mass_min'):
        ArmConfig(payload_mass_min=3.0, payload_mass_max=1.0)
    with pytest.raises(ConfigError, match='theta_hat0'):
        ArmControllerConfig(theta_hat0=0.01)
    with pytest.raises(ConfigError, match='unknown arm parameter'):
        load_arm_config('ur5e', overrides={'k_zz': 1.0})
    with pytest.raises(ConfigError, match="robot 'kuka'"):
        load_arm_config('kuka')
    with pytest.raises(ConfigError, match='arm.urdf'):
        arm.replace(urdf='/nonexistent.urdf').load_urdf()


def test_the_sensors_on_the_arm_and_the_command_delay():
    """Bias, noise, delay and the encoders act on the arm's run; it still repeats bit for bit."""
    sensor = {'force_bias': [0.5, -0.5, 1.0], 'force_noise': 0.5, 'seed': 7,
              'force_delay_samples': 1, 'joint_quantization': 1e-5,
              'velocity_source': 'differentiated', 'command_delay_samples': 1}
    one = simulate_arm('ur5e', 'a1', 'arc', 0.4, sensor=sensor)
    two = simulate_arm('ur5e', 'a1', 'arc', 0.4, sensor=sensor)
    for name in one.columns:
        np.testing.assert_array_equal(one[name], two[name], err_msg=name)
    exact = simulate_arm('ur5e', 'a1', 'arc', 0.4)
    np.testing.assert_array_equal(exact['f_n_measured'], exact['f_n'])
    # the measured normal force: the true one of the sample before, + bias along n (z), + noise
    residual = one['f_n_measured'][1:] - one['f_n'][:-1] - 1.0
    assert 0.3 < np.std(residual) < 0.7 and abs(np.mean(residual)) < 0.15
    # the first sample's command is not applied (held zero): the arm starts falling
    assert one['q2'][1] != exact['q2'][1]
    with pytest.raises(ConfigError, match='force_bias'):
        simulate_arm('ur5e', 'a1', 'arc', 0.01, sensor={'force_bias': [1.0, 2.0]})


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_tuned_baselines_keep_contact_on_a1(robot):
    """The hybrid and admittance laws with their tuned gains: contact kept, no saturation."""
    for law in ('hybrid', 'admittance'):
        log = _run(robot, 'a1', law, 4.0)
        assert log.meta['tuned'] and np.all(log['f_n'] < 0.0), law
        assert log.meta['counters']['saturated'] == 0, law
        print(robot, law, _final(log, 2.0))


def test_the_plant_step_is_converged():
    """The 1 ms MuJoCo step against 0.5 ms: the run's errors agree to 0.5 %."""
    from arc_force_control.analysis.metrics import run_metrics
    runs = [run_metrics(_run('ur5e', 'a2', 'arc', 3.0, h).columns, robot='ur5e')
            for h in (0.001, 0.0005)]
    for key in ('rms_path_mm_all', 'rms_orientation_deg_all', 'rms_e_f_all'):
        assert runs[0][key] == pytest.approx(runs[1][key], rel=5e-3), key


def test_the_safety_layer_on_the_arm():
    """
    Check the safety layer's output stage on the arm.

    Saturation holds the estimates (anti-windup); a torque fault sends the safe command and
    leaves the law's state as it was.
    """
    from arc_force_control.core.config.urdf_params import load_arm_plant_config
    from arc_force_control.core.config.params import SafetyConfig
    from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
    arm, law = load_arm_config('ur5e')
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1'), 'arc', None,
                        SafetyConfig(torque_limit_scale=0.1))
    held = 0
    for _ in range(300):
        before = sim.state
        tau, row = sim.sample()
        if row['saturated'] and before is not None:    # anti-windup: nothing moves
            for name in ('theta_hat', 'mu_hat', 'I_f'):
                assert getattr(sim.state, name) == getattr(before, name), name
            for name in ('beta_hat', 'vartheta_hat', 'z_p'):
                np.testing.assert_array_equal(getattr(sim.state, name),
                                              getattr(before, name), err_msg=name)
            held += 1
        assert np.all(np.abs(tau) <= sim.limits + 1e-12)
        sim.advance(tau)
    assert held > 0 and sim.counters.saturated >= held
    # a 200 N pull: the law asks for torques beyond 3 x the limits; the first such fault
    # latches the stop on that sample, the law's state as it was (the velocity limits
    # raised, or the overspeed would latch it first)
    plant = load_arm_plant_config('a2', {'disturbance_amplitude': 200.0})
    sim = ArmSimulation(arm, law, plant, 'arc', None, SafetyConfig(velocity_limit_scale=10.0))
    first = None
    for k in range(750):
        before = sim.state
        tau, row = sim.sample()
        if first is None and sim.counters.output_faults:
            first = k
            assert sim.state is before and row['stop'] == 1.0   # the law's state as it was
        if first is not None:
            assert row['stop'] == 1.0 and np.all(np.abs(tau) <= sim.limits + 1e-12)
        sim.advance(tau)
    print(f'the torque fault at sample {first}: {sim.faults["stop"]}')
    assert first is not None and sim.counters.output_faults == 1
    assert sim.counters.stops == 1
    assert "the law's output: torque" in sim.faults['stop']
    assert 'beyond 3 x its limit' in sim.faults['stop']


def test_contact_lost_freezes_and_regained_restarts_the_law():
    """
    Check the contact monitor's freeze and restart on the arm.

    A sensor that reads no force for 10 samples: after the debounce the estimates and the
    integrators freeze; when the force returns the law restarts by (57) and counts it.
    """
    from arc_force_control.core.config.urdf_params import load_arm_plant_config
    from arc_force_control.core.config.params import SafetyConfig
    from arc_force_control.core.plant.mujoco_simulate import ArmSimulation
    arm, law = load_arm_config('ur5e')
    # the law pushes hard to find the surface again (its wrist passes the URDF's velocity
    # limit, and a sensor reading nothing as the tool moves in is the wrench check's
    # evidence of a wrong wrench): clipped, not a fault, not stopped, in this test
    sim = ArmSimulation(arm, law, load_arm_plant_config('a1'), 'arc', None,
                        SafetyConfig(torque_fault_factor=100.0, velocity_limit_scale=10.0,
                                     max_contact_force=1000.0, wrong_sign_evidence=1e6))
    real = sim.force_sensor.measure
    for k in range(200):
        lifted = 100 <= k < 110
        sim.force_sensor.measure = (lambda f, q: (0.0, 0.0, 0.0)) if lifted else real
        before = sim.state
        tau, row = sim.sample()
        if lifted and k >= 100 + law_debounce(sim):
            assert row['contact'] == 0.0
            for name in ('theta_hat', 'mu_hat', 'I_f'):
                assert getattr(sim.state, name) == getattr(before, name), name
            for name in ('beta_hat', 'vartheta_hat', 'z_p'):
                np.testing.assert_array_equal(getattr(sim.state, name),
                                              getattr(before, name), err_msg=name)
        sim.advance(tau)
    assert sim.counters.contact_losses == 1 and sim.counters.restarts == 1
    assert sim.counters.output_faults == 0
    assert sim.state.force_filter.t0 == pytest.approx((110 + law_debounce(sim) - 1) * 0.002)


def law_debounce(sim) -> int:
    """Return the contact monitor's debounce [samples]."""
    return sim.safety.contact_debounce_samples
