"""
Realistic sensing in the sim: force bandwidth, delay, quantization, encoders, command delay.

Each stage against its analytic behaviour; off by default (Section IV unchanged); a seeded
run with all of it on is reproducible bit for bit, and the same through the ROS nodes.
"""

from math import exp, pi

from arc_force_control.cli import load_run
from arc_force_control.core.encoders import EncoderModel
from arc_force_control.core.ft_sensor import SensorModel
from arc_force_control.core.params import SensorConfig
from arc_force_control.core.simulate import simulate, Simulator
from arc_force_control.ros.bringup import run, RunSpec
import numpy as np
import pytest

T = 0.002
REALISM = {'force_noise': 0.5, 'force_bias': (0.3, -0.2), 'force_bandwidth': 200.0,
           'force_quantization': 0.05, 'force_delay_samples': 2, 'joint_quantization': 1e-5,
           'velocity_source': 'differentiated', 'velocity_cutoff': 150.0, 'seed': 11}


def test_the_force_bandwidth_is_a_first_order_lag():
    fc = 40.0
    sensor = SensorModel(SensorConfig(force_bandwidth=fc), T)
    sensor.measure((0.0, 0.0), (0.0, 0.0))           # settled at zero
    steps = [sensor.measure((10.0, -4.0), (0.0, 0.0)) for _ in range(50)]
    for k, f in enumerate(steps, start=1):
        expected = 1.0 - exp(-2.0 * pi * fc * k * T)  # the sampled step response
        assert f[0] == pytest.approx(10.0 * expected, rel=1e-12)
        assert f[1] == pytest.approx(-4.0 * expected, rel=1e-12)


def test_a_delay_reports_the_force_of_d_samples_ago(rng):
    d = 3
    exact, late = SensorModel(SensorConfig(), T), SensorModel(SensorConfig(
        force_delay_samples=d), T)
    truth = [tuple(rng.normal(size=2) * 10) for _ in range(40)]
    a = [exact.measure(f, (0.1, 1.0)) for f in truth]
    b = [late.measure(f, (0.1, 1.0)) for f in truth]
    assert b[:d + 1] == [a[0]] * (d + 1)   # before the run the sensor read the first force
    assert b[d:] == a[:-d]


def test_quantization_rounds_to_the_resolution(rng):
    sensor = SensorModel(SensorConfig(force_quantization=0.25), T)
    enc = EncoderModel(SensorConfig(joint_quantization=1e-4), T)
    for _ in range(100):
        f = tuple(rng.normal(size=2) * 30)
        m = sensor.measure(f, (0.0, 0.0))
        q, qd = enc.measure(tuple(rng.normal(size=2)), (0.3, -0.2))
        for x, true in zip(m, f):
            assert abs(x - true) <= 0.125 + 1e-12 and x / 0.25 == pytest.approx(round(x / 0.25))
        for x in q:
            assert x / 1e-4 == pytest.approx(round(x / 1e-4), abs=1e-6)
        assert qd == (0.3, -0.2)   # the velocity is measured, not quantized


def test_the_differentiated_velocity_is_the_low_passed_backward_difference():
    """A joint ramp q = v t seen from rest: v_k = v (1 - (1 - a)^k), a = 1 - exp(-2 pi f T)."""
    fc, v = 100.0, 0.8
    enc = EncoderModel(SensorConfig(velocity_source='differentiated', velocity_cutoff=fc), T)
    a = 1.0 - exp(-2.0 * pi * fc * T)
    _, qd0 = enc.measure((0.0, 0.0), (0.0, 0.0))   # the driver starts at rest
    assert qd0 == (0.0, 0.0)
    for k in range(1, 60):
        _, qd = enc.measure((v * k * T, -v * k * T), (v, -v))
        assert qd[0] == pytest.approx(v * (1.0 - (1.0 - a) ** k), rel=1e-9)
        assert qd[1] == pytest.approx(-qd[0], rel=1e-12)


def test_a_command_delay_applies_the_command_of_the_sample_before(geometry, plant_s1):
    rng = np.random.default_rng(3)
    taus = [tuple(rng.normal(size=2) * 20) for _ in range(30)]
    late = Simulator(geometry, plant_s1[1], SensorConfig(command_delay_samples=1))
    now = Simulator(geometry, plant_s1[1])
    for k, tau in enumerate(taus):
        late.advance(tau)
        now.advance(taus[k - 1] if k else (0.0, 0.0))
        assert tuple(late.x) == tuple(now.x)


def test_realism_off_leaves_section_iv_bit_for_bit():
    geometry, plant, ctrl = load_run('s2', 'arc')
    default = simulate(geometry, plant, ctrl, 1.0)
    off = simulate(geometry, plant, ctrl, 1.0, sensor=SensorConfig(
        force_bandwidth=0.0, force_delay_samples=0, velocity_source='measured'))
    for name in ('tau1', 'tau2', 'f_n', 'theta_hat', 'V'):
        np.testing.assert_array_equal(default[name], off[name], err_msg=name)


def test_a_seeded_realistic_run_is_reproducible_and_each_stage_acts():
    geometry, plant, ctrl = load_run('s1', 'arc')
    a = simulate(geometry, plant, ctrl, 0.6, sensor=SensorConfig(**REALISM))
    b = simulate(geometry, plant, ctrl, 0.6, sensor=SensorConfig(**REALISM))
    c = simulate(geometry, plant, ctrl, 0.6, sensor=SensorConfig(**{**REALISM, 'seed': 12}))
    for name in ('tau1', 'tau2', 'fmx', 'q1', 'qd1'):
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert not np.array_equal(a['tau1'], c['tau1'])
    exact = simulate(geometry, plant, ctrl, 0.6)
    assert not np.array_equal(a['tau1'], exact['tau1'])


def test_realistic_sensing_through_the_nodes_equals_the_offline_run(tmp_path):
    params = {**REALISM, 'force_bias': list(REALISM['force_bias'])}
    result = run(RunSpec('s1', 'arc', 0.5, log_dir=str(tmp_path),
                         sim_params={**params, 'command_delay_samples': 1}))
    geometry, plant, ctrl = load_run('s1', 'arc')
    offline = simulate(geometry, plant, ctrl, 0.5,
                       sensor=SensorConfig(**REALISM, command_delay_samples=1))
    for name in ('tau1', 'tau2', 'theta_hat', 'e_f', 'r_f'):
        np.testing.assert_array_equal(result.columns[name], offline[name], err_msg=name)
