"""
Theorem 1 checked online: the rates and constants of (47), and the bound (63) on real runs.

The bound holds on S1 and S2 with the true V (offline, the plant known) and with the law's
own V; it trips when the disturbance exceeds what the law assumes; no guarantee is claimed
for the laws without one.
"""

from types import SimpleNamespace

from arc_force_control.analysis.demos import known_robot
from arc_force_control.cli import load_run
from arc_force_control.core.arc import ArcLaw, lyapunov_p
from arc_force_control.core.certificate import (a_priori_bound, Certificate, check_log,
                                                mass_bound, rates)
from arc_force_control.core.scara import mass_matrix
from arc_force_control.core.simulate import simulate
from arc_force_control.core.surface import task_map
from arc_force_control.core.task_space import task_model
from conftest import random_states
import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov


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
    cert = Certificate(geometry, c)
    worst = 0.0
    for _ in range(2000):
        xi, eps_in, h_z = rng.normal() * 10 ** rng.uniform(-3, 2), rng.normal() * 100, \
            10 ** rng.uniform(0, 4)
        fc = law.force_control(eps_in, xi, c.theta_hat0)
        z2 = tuple(rng.normal(size=2) * 10 ** rng.uniform(-4, 1))
        u_rs = law._u_rs(z2, h_z)
        d = SimpleNamespace(h_f=fc.h_f, xi_f=xi, u_fs=fc.u_fs, z2_f=z2[0], z2_p=z2[1],
                            h_z=h_z, u_rs1=u_rs[0], u_rs2=u_rs[1])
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
