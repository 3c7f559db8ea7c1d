"""
Realistic sensing in the sim: force bandwidth, delay, quantization, encoders, command delay.

Each stage against its analytic behaviour; off by default (Section IV unchanged); a seeded
run with all of it on is reproducible bit for bit, and the same through the ROS nodes.
"""

from math import pi

from arc_force_control.core.config.loading import load_run
from arc_force_control.core.config.params import SensorConfig
from arc_force_control.core.plant.scara_simulate import simulate, Simulator
from arc_force_control.core.sensing.encoders import EncoderModel
from arc_force_control.core.sensing.ft_sensor import SensorModel
from arc_force_control.ros.bringup import run, RunSpec
import numpy as np
import pytest

T = 0.002
REALISM = {'force_noise': 0.5, 'force_bias': (0.3, -0.2), 'force_bandwidth': 200.0,
           'force_quantization': 0.05, 'force_delay_samples': 2, 'joint_quantization': 1e-5,
           'velocity_source': 'differentiated', 'velocity_cutoff': 150.0, 'seed': 11}


def _continuous_lag(fc: float, t: np.ndarray, x: np.ndarray, y0: float) -> np.ndarray:
    """Return the continuous first-order sensor y' = (x - y) / tau on a fine grid (scipy)."""
    from scipy import signal
    tau = 1.0 / (2.0 * pi * fc)
    system = signal.lti([1.0], [tau, 1.0])
    return signal.lsim(system, x, t, X0=[y0 * tau])[1]


@pytest.mark.parametrize('fc', [40.0, 100.0, 200.0])
def test_the_force_bandwidth_is_the_continuous_first_order_sensor(fc):
    """
    Sampled, the sensor reads what the continuous lag gives at each sample.

    Against scipy's continuous response on a 20 us grid to a force that ramps up fast, holds
    and ramps down (linear between samples, as a plant's force is over 2 ms). On a ramp the
    reading lags by tau = 1 / (2 pi f_c), not the tau - T / 2 of the plain recursion.
    """
    fine = 100
    t = np.arange(0, 60 * fine + 1) * (T / fine)
    x = np.interp(t, [0.0, 0.01, 0.04, 0.05, 0.12], [0.0, 30.0, 30.0, 12.0, 12.0])
    y = _continuous_lag(fc, t, x, 0.0)
    sensor = SensorModel(SensorConfig(force_bandwidth=fc), T)
    for k in range(61):
        f = sensor.measure((x[k * fine], -0.5 * x[k * fine]), (0.0, 0.0))
        assert f[0] == pytest.approx(y[k * fine], abs=1e-6), k
        assert f[1] == pytest.approx(-0.5 * y[k * fine], abs=1e-6), k
    ramp = SensorModel(SensorConfig(force_bandwidth=fc), T)
    readings = [ramp.measure((1000.0 * k * T, 0.0), (0.0, 0.0))[0] for k in range(400)]
    lag = (1000.0 * 399 * T - readings[-1]) / 1000.0
    assert lag == pytest.approx(1.0 / (2.0 * pi * fc), rel=1e-6)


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


@pytest.mark.parametrize('fc', [100.0, 150.0])
def test_the_differentiated_velocity_lags_by_the_filter_and_half_a_sample(fc):
    """
    The backward difference is the true velocity T / 2 before; then the continuous lag.

    A joint accelerating from rest, q = r t^2 / 2: the published velocity is scipy's
    continuous first-order response to r (t - T / 2) at each sample, and on the ramp it lags
    the true velocity by 1 / (2 pi f_c) + T / 2.
    """
    r, fine = 3.0, 100
    enc = EncoderModel(SensorConfig(velocity_source='differentiated', velocity_cutoff=fc), T)
    t = np.arange(0, 400 * fine + 1) * (T / fine)
    delayed = np.where(t >= 0.5 * T, r * (t - 0.5 * T), 0.0)
    y = _continuous_lag(fc, t, delayed, 0.0)
    published = []
    for k in range(401):
        tk = k * T
        _, qd = enc.measure((0.5 * r * tk * tk, -0.25 * r * tk * tk), (r * tk, -0.5 * r * tk))
        published.append(qd)
        assert qd[1] == pytest.approx(-0.5 * qd[0], rel=1e-12, abs=1e-15)
    steady = range(200, 401)  # after the start's transient (tau <= 1.6 ms) has died out
    for k in steady:
        assert published[k][0] == pytest.approx(y[k * fine], abs=1e-6), k
    lag = (r * 400 * T - published[-1][0]) / r
    assert lag == pytest.approx(1.0 / (2.0 * pi * fc) + 0.5 * T, rel=1e-6)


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
