"""
Theorem 1 checked online: the rates and constants of (47), and the bound (63) on real runs.

The bound holds on S1 and S2 with the true V (offline, the plant known) and with the law's
own V; it trips when the disturbance exceeds what the law assumes; no guarantee is claimed
for the laws without one.
"""

import math
from types import SimpleNamespace

from arc_force_control.analysis.demos import known_robot
from arc_force_control.core.config.loading import load_run
from arc_force_control.core.law.certificate import (a_priori_bound, check_log, law_certificate,
                                                    rates)
from arc_force_control.core.law.force_loop import lyapunov_p
from arc_force_control.core.law.scara_setup import scara_setup
from arc_force_control.core.models.scara import mass_bound, mass_matrix
from arc_force_control.core.models.surface import task_map
from arc_force_control.core.models.task_space import task_model
from arc_force_control.core.plant.scara_simulate import simulate
from closed_form_law import ArcLaw
from conftest import random_states
import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov


def _certificate(geometry, config):
    """Return the check of Theorem 1 on the SCARA's law of ``config``."""
    return law_certificate(scara_setup(geometry, config), config.certificate_window)


def test_the_rates_of_lemmas_1_and_2(controller_config):
    c = controller_config
    lam_vf, lam_vp = rates(c)
    assert lam_vf == pytest.approx(2 * c.d2 / c.theta_max)
    a = np.array([[c.a_p, c.b_p], [-c.c_p, -c.d_p]])
    p = solve_continuous_lyapunov(a.T, -c.q_xi_p * np.eye(2))
    np.testing.assert_allclose(lyapunov_p(c), p, rtol=1e-10)
    assert lam_vp == pytest.approx(c.q_xi_p / np.linalg.eigvalsh(p).max())
    lam, eps = a_priori_bound(c, k_r_star=10.0)
    assert lam == pytest.approx(min(lam_vf, lam_vp, 2 * min(c.k_z) / 10.0))
    assert eps == pytest.approx(c.w_f * c.eps_f + c.phi_z)
    print('lambda_Vf', lam_vf, 'lambda_Vp', lam_vp, 'eps', eps)


def test_the_mass_bound_covers_the_task_inertia_over_the_parameter_box(
        rng, geometry, controller_config):
    c = controller_config
    box = (c.beta_min, c.beta_max)
    for t, q, qd in random_states(rng, 40):
        k_r = mass_bound(q, geometry, box)
        model = task_model(task_map(t, q, qd, geometry), q, qd)
        for _ in range(5):
            beta = rng.uniform(c.beta_min, c.beta_max)
            assert np.linalg.eigvalsh(np.array(model.M_r(beta))).max() <= k_r * (1 + 1e-12)
        # and at the vertex that makes M_q largest the bound is that of J^-T M_q J^-1
        m = max(np.linalg.eigvalsh(np.array(mass_matrix(q, v))).max() for v in
                [(a, b, d) for a in box[0][:1] + box[1][:1] for b in (box[0][1], box[1][1])
                 for d in (box[0][2], box[1][2])])
        sigma = np.linalg.svd(np.array(task_map(t, q, qd, geometry).J), compute_uv=False)
        assert k_r == pytest.approx(m / sigma.min() ** 2, rel=1e-9)


def test_eps_never_exceeds_the_design_constants(rng, geometry, controller_config):
    """eps(t) <= w_f eps_f + phi_z for every xi_f, h_f, z_2, h_z (the robust terms' choice)."""
    c = controller_config
    law = ArcLaw(geometry, c)
    cert = _certificate(geometry, c)
    worst = 0.0
    for _ in range(2000):
        xi, eps_in, h_z = rng.normal() * 10 ** rng.uniform(-3, 2), rng.normal() * 100, \
            10 ** rng.uniform(0, 4)
        fc = law.force_control(eps_in, xi, c.theta_hat0)
        z2 = tuple(rng.normal(size=2) * 10 ** rng.uniform(-4, 1))
        u_rs = law._u_rs(z2, h_z)
        d = SimpleNamespace(h_f=fc.h_f, xi_f=xi, u_fs=fc.u_fs, z2=np.array(z2), h_z=h_z,
                            u_rs=np.array(u_rs))
        worst = max(worst, cert.epsilon(d))
    assert 0.0 < worst <= c.w_f * c.eps_f + c.phi_z


@pytest.mark.parametrize('scenario', ['s1', 's2'])
def test_the_bound_holds_on_section_iv_with_the_true_and_the_estimated_v(scenario):
    geometry, plant, ctrl = load_run(scenario, 'arc')
    log = simulate(geometry, plant, ctrl, 10.0)
    assert log.meta['counters']['certificate_exceeded'] == 0   # the law's own V
    assert np.all(log['certificate'] == 1.0)
    true = check_log(log, geometry, ctrl, 1.0 / plant.k_e, plant.beta)
    assert not true['exceeded'].any()
    assert np.all(true['V_true'] <= true['bound'] * (1 + 1e-9))
    assert np.nanmin(true['slack']) >= 0.0
    # V is not trivially small against the bound: the check is not vacuous
    ratio = np.nanmin(true['bound'][1:] / true['V_true'][1:])
    print(scenario, 'max V true', true['V_true'].max(), 'law', log['V'].max(),
          'min bound / V', ratio)
    assert np.nanmax(true['V_true']) > 0.1 and ratio < 50


def test_the_check_trips_when_the_disturbance_exceeds_its_assumed_bound():
    geometry, plant, ctrl = load_run('s2', 'arc', overrides={
        **known_robot(0.02, 5.0), 'disturbance_amplitude': 60.0})
    log = simulate(geometry, plant, ctrl, 2.0)
    assert log.meta['counters']['certificate_exceeded'] > 100
    true = check_log(log, geometry, ctrl, 1.0 / plant.k_e, plant.beta)
    assert true['exceeded'].sum() > 100
    first = log['t'][np.flatnonzero(log['certificate'] == 0.0)[0]]
    # the same law, the disturbance within what it assumes: no trip
    geometry, plant, ctrl = load_run('s2', 'arc', overrides={
        **known_robot(0.02, 5.0), 'disturbance_amplitude': 3.0})
    within = simulate(geometry, plant, ctrl, 2.0)
    assert within.meta['counters']['certificate_exceeded'] == 0
    print('tripped first at', first)


@pytest.mark.parametrize('mode', ['ac', 'hybrid', 'admittance'])
def test_no_guarantee_is_claimed_for_the_laws_without_one(mode):
    geometry, plant, ctrl = load_run('s1', mode)
    log = simulate(geometry, plant, ctrl, 0.2)
    assert np.all(np.isnan(log['V_bound'])) and np.all(np.isnan(log['certificate']))


def test_the_node_reports_a_trip_on_diagnostics_and_records_the_check(tmp_path):
    from arc_force_control.analysis.bag import read_bag
    from arc_force_control.ros.bringup import run, RunSpec
    bag = tmp_path / 'run.mcap'
    params = known_robot()
    result = run(RunSpec('s2', 'arc', 1.0, record=str(bag), log_dir=str(tmp_path),
                         controller_params=params,
                         sim_params={'disturbance_amplitude': 60.0}))
    geometry, plant, ctrl = load_run('s2', 'arc',
                                     overrides={**params, 'disturbance_amplitude': 60.0})
    offline = simulate(geometry, plant, ctrl, 1.0)
    for name in ('V_bound', 'V_margin', 'certificate'):
        np.testing.assert_array_equal(result.columns[name], offline[name], err_msg=name)
    assert np.sum(result.columns['certificate'] == 0.0) > 20   # from 0.29 s on
    statuses = [m.status[0] for _, m in read_bag(bag, topics=['/diagnostics'])
                .messages['/diagnostics']]
    warned = [s for s in statuses if 'bound (63)' in s.message]
    assert warned and all(s.level in (1, b'\x01') for s in warned)   # WARN
    keys = {kv.key: kv.value for kv in warned[-1].values}
    assert int(keys['certificate_exceeded_samples']) > 0


def test_a_burst_beyond_the_assumed_bound_trips_the_check_soon_after_it_starts():
    """The law told the robot within 2 % and |f~| <= 5 N; 60 N from t = 2 s on."""
    over = {**known_robot(0.02, 5.0), 'disturbance_amplitude': 60.0, 'disturbance_start': 2.0}
    geometry, plant, ctrl = load_run('s2', 'arc', overrides=over)
    log = simulate(geometry, plant, ctrl, 3.0)
    tripped = log['t'][log['certificate'] == 0.0]
    assert tripped.size > 0 and tripped.min() >= 2.0   # nothing before the burst
    print('first trip', tripped.min() - 2.0, 's after the burst began')
    assert tripped.min() < 2.6


def _sample(z_p=0.0):
    """Internals with eps = 0 and D = q_xi_p z_p^2 / 2 (no force or backstepping error)."""
    return SimpleNamespace(h_f=0.0, xi_f=0.0, u_fs=0.0, z2=np.zeros(2), h_z=0.0,
                           u_rs=np.zeros(2), z_p=np.array([z_p]), e_p=np.zeros(1))


def test_credit_built_while_v_falls_cannot_hide_a_later_rise(geometry, controller_config):
    """(53) with eps = D = 0 says V may not rise: V falls for 1 s, rests, then rises."""
    cert = _certificate(geometry, controller_config)
    q, T = (0.5, 1.5), controller_config.sample_period
    trips, t = [], 0.0
    for k in range(500):                  # V falls from 100 to 0: a large credit
        t = k * T
        trips.append(cert.update(t, q, _sample(), 100.0 * (1 - k / 499), k == 0, True))
    for k in range(100):                  # then 0.2 s at rest
        t += T
        trips.append(cert.update(t, q, _sample(), 0.0, False, True))
    assert not any(s.exceeded for s in trips)
    rise = [cert.update(t + (k + 1) * T, q, _sample(), 0.01 * (k + 1), False, True)
            for k in range(10)]
    assert all(s.exceeded for s in rise)
    assert all(s.bound > s.margin for s in rise)   # V stays far under B: only (53) sees it


def test_gaps_and_saturated_samples_do_not_reset_the_check(geometry, controller_config):
    cert = _certificate(geometry, controller_config)
    q, T = (0.5, 1.5), controller_config.sample_period
    for k in range(60):                   # 0.12 s: a whole window
        cert.update(k * T, q, _sample(), 1.0, k == 0, True)
    for k in range(60, 65):               # refused samples: a gap shorter than the window
        assert not cert.update(k * T, q, None, math.nan, False, False).exceeded
    after = cert.update(65 * T, q, _sample(), 2.0, False, True)
    assert after.exceeded                 # V rose across the gap with nothing to allow it
    # a gap longer than the window starts the check again: nothing to compare across
    late = 65 * T + controller_config.certificate_window + T
    assert not cert.update(late, q, _sample(), 5.0, False, True).exceeded
    # in a closed loop, saturated samples are checked (the theorem assumes no saturation)
    from arc_force_control.core.config.params import SafetyConfig, ScaraLimitsConfig
    geometry, plant, ctrl = load_run('s1', 'arc')
    log = simulate(geometry, plant, ctrl, 2.0, SafetyConfig(torque_fault_factor=100.0),
                   limits=ScaraLimitsConfig(torque_limits=(100.0, 20.0)))
    saturated = log['saturated'] == 1.0
    assert saturated.sum() > 20 and np.all(np.isfinite(log['certificate'][saturated]))


def test_the_window_holds_the_last_w_seconds_through_restarts_and_gaps(
        rng, geometry, controller_config):
    cert = _certificate(geometry, controller_config)
    q, T = (0.5, 1.5), controller_config.sample_period
    t = 0.0
    for k in range(3000):
        t += T * (1 if rng.random() < 0.9 else rng.integers(2, 80))
        valid = rng.random() < 0.95
        v = float(rng.uniform(0.0, 10.0))
        cert.update(t, q, _sample(float(rng.uniform(0, 1))), v, rng.random() < 0.01, valid)
        samples = list(cert._samples)
        assert len(cert._increments) == max(0, len(samples) - 1)
        if valid:
            # the window ends at this sample and starts at the last one at or before t - W
            # (a longer gap started it again: then at the first one after the gap)
            w = controller_config.certificate_window
            assert samples[-1][0] == t
            assert len(samples) == 1 or samples[1][0] > t - w + 1e-9
            assert all(b[0] - a[0] <= w + 1e-9 for a, b in zip(samples, samples[1:]))


def test_a_restart_lends_no_credit_from_before_it(geometry, controller_config):
    """
    V = 50 before a (57) start, 0 at it: a slow rise after it trips as if nothing came before.

    After the start eps = 5 and D = 2500 (h_f = 10, xi_f = 1, z_p = 1): (53) asks V to fall
    at about 2500 1/s, while B may grow at 5 1/s, so only (53) sees the rise of 0.5 1/s.
    """
    q, T = (0.5, 1.5), controller_config.sample_period
    w = int(round(controller_config.certificate_window / T))
    after = SimpleNamespace(**{**vars(_sample(z_p=1.0)), 'h_f': 10.0, 'xi_f': 1.0})

    def rise_after(prefix):
        cert = _certificate(geometry, controller_config)
        t = 0.0
        for k, v in enumerate(prefix):
            cert.update(k * T, q, _sample(), v, k == 0, True)
            t = k * T
        cert.update(t + T, q, _sample(), 0.0, True, True)   # the (57) start
        out = [cert.update(t + (k + 2) * T, q, after, 1e-3 * (k + 1), False, True)
               for k in range(2 * w)]
        assert not any(s.bound < 1e-3 * (k + 1) for k, s in enumerate(out))
        return [s.exceeded for s in out]
    fresh = rise_after([])
    assert any(fresh[w:])
    assert rise_after([50.0] * (w // 2)) == fresh


@pytest.mark.parametrize('scenario', ['s1', 's2'])
def test_no_trip_under_sensor_noise_alone(scenario):
    """
    3 N of force noise is not a violated assumption the check may report as one.

    Noise trips came at the second sample after a start (seeds 25 and 36 among these, with
    the tuned gains): 20 seeds over the first second, both gains, and one seed over 10 s.
    """
    from arc_force_control.analysis.laws import law_gains
    from arc_force_control.core.config.loading import load_sensor
    for gains in ({}, law_gains('arc')):
        for seed in range(20, 40):
            over = {**gains, 'force_noise': 3.0, 'seed': seed}
            geometry, plant, ctrl = load_run(scenario, 'arc', overrides=over)
            log = simulate(geometry, plant, ctrl, 1.0, None, load_sensor((), over))
            assert log.meta['counters']['certificate_exceeded'] == 0, (seed, gains)
    over = {'force_noise': 3.0, 'seed': 0}
    geometry, plant, ctrl = load_run(scenario, 'arc', overrides=over)
    log = simulate(geometry, plant, ctrl, 10.0, None, load_sensor((), over))
    assert log.meta['counters']['certificate_exceeded'] == 0


def test_the_check_answers_at_the_elbow_singularity_without_raising(geometry, controller_config):
    """q2 = 0: no finite mass bound, lambda = 0; B grows by eps dt and nothing divides by 0."""
    cert = _certificate(geometry, controller_config)
    d = SimpleNamespace(**{**vars(_sample()), 'h_f': 10.0, 'xi_f': 1.0})
    first = cert.update(0.0, (0.5, 0.0), d, 1.0, True, True)
    second = cert.update(0.002, (0.5, 0.0), d, 1.0, False, True)
    assert cert.rate((0.5, 0.0)) == 0.0 and first.bound == 1.0
    assert second.bound == pytest.approx(1.0 + cert.epsilon(d) * 0.002)


def test_the_offline_check_finds_every_restart_of_the_law():
    """The law's V at a (57) start is 0 up to rounding, not exactly: check_log must see it."""
    from arc_force_control.core.config.loading import load_safety
    from arc_force_control.core.law.certificate import RESTART_V
    over = {'f_nd_offset': -8.0, 'f_nd_amplitude': 15.0, 'max_contact_force': 200.0}
    geometry, plant, ctrl = load_run('s1', 'arc', overrides=over)
    log = simulate(geometry, plant, ctrl, 2.0, load_safety((), over))
    starts = np.abs(log['V']) < RESTART_V
    assert log.meta['counters']['restarts'] >= 1
    assert starts.sum() == log.meta['counters']['restarts'] + 1   # and the first start
    assert np.any(log['V'][starts] != 0.0)   # rounding: == 0 would have missed some
    assert np.nanmin(np.abs(log['V'][~starts])) > 1e6 * RESTART_V
