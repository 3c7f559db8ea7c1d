"""
The classic baselines: hybrid PI-force / PD-motion and admittance, on the nominal model.

Their torque against the joint-space dynamics it claims to invert; noise-free runs against
their analytic expectations (exact model: no motion error; integral force action: the force
error goes to zero); the same laws through the ROS node.
"""

from arc_force_control.core.config.loading import load_run
from arc_force_control.core.law.scara_setup import make_law
from arc_force_control.core.models.scara import coriolis_matrix, mass_matrix
from arc_force_control.core.models.surface import normal_force, SurfaceAngle, task_map
from arc_force_control.core.models.task_space import task_model
from arc_force_control.core.plant.scara_simulate import simulate
from arc_force_control.core.safety.scara_guarded import GuardedController
from arc_force_control.ros.bringup import run, RunSpec
from conftest import random_states
import numpy as np
import pytest


def _f_n(geometry, t, force):
    """Return f_n [N] of a planar base-frame force at t: its part on n(phi(t))."""
    return normal_force(force, SurfaceAngle.at(t, geometry).phi)


@pytest.mark.parametrize('mode', ['hybrid', 'admittance'])
def test_the_torque_inverts_the_nominal_joint_dynamics(mode, rng, geometry, controller_config):
    """
    Check tau = M_q(b0) qdd_cmd + C_q(b0) qd + J^T [w_f, Y_mu mu0] for the commanded a.

    qdd_cmd = J^-1 (a - Jdot qd - hdot_t) is the joint acceleration that gives r'' = a; the
    second sample of a run, so that every error, integral and the admittance state act.
    """
    config = controller_config.replace(mode=mode, mu_hat0=0.1, admittance_stiffness=50.0)
    b0, c = config.beta_hat0, config
    for t, q, qd in random_states(rng, 20):
        law = make_law(geometry, config)   # the law alone: a random state is no real arm's
        s = law.initial_state(t, q, qd, _f_n(geometry, t, (-14.0, -15.0)))
        _, s, _ = law.step(s, t, q, qd, _f_n(geometry, t, (-14.0, -15.0)))
        t2 = t + c.sample_period
        q2, qd2 = q + rng.normal(size=2) * 1e-3, qd + rng.normal(size=2) * 0.1
        tau, _, d = law.step(s, t2, q2, qd2, _f_n(geometry, t2, (-40.0, 10.0)))
        task = task_map(t2, q2, qd2, geometry)
        (r_f, r_p), (rdot_f, rdot_p) = task.r, task.rdot
        r_pr, r_pr_d, r_pr_dd = s.motion_filters[0].evaluate(t2)
        kp, kd = ((c.motion_kp, c.motion_kd) if mode == 'hybrid'
                  else (c.admittance_kp, c.admittance_kd))   # each law's own PD loop
        a_p = r_pr_dd + kd * (r_pr_d - rdot_p) + kp * (r_pr - r_p)
        if mode == 'hybrid':
            a_f = -c.hybrid_normal_damping * rdot_f
            w_f = d.f_nr - c.hybrid_force_kp * d.e_f - c.hybrid_force_ki * s.I_f
        else:
            acc = (-d.e_f - c.admittance_damping * s.v_a
                   - c.admittance_stiffness * (s.x_a - s.x_a0)) / c.admittance_mass
            a_f = acc + kd * (s.v_a - rdot_f) + kp * (s.x_a - r_f)
            w_f = 0.0
        J, Jd = np.array(task.J), np.array(task.Jdot)
        qdd = np.linalg.solve(J, np.array([a_f, a_p]) - Jd @ qd2 - np.array(task.hdot_t))
        friction = np.sign(d.f_n) * np.sign(rdot_p) * d.f_n * c.mu_hat0
        expected = (np.array(mass_matrix(q2, b0)) @ qdd
                    + np.array(coriolis_matrix(q2, qd2, b0)) @ qd2
                    + J.T @ np.array([w_f, friction]))
        assert abs(d.e_f) > 0.1 and abs(a_p - r_pr_dd) > 1e-3   # the feedback acts
        np.testing.assert_allclose(tau, expected, rtol=1e-9, atol=1e-9)


def _nominal_plant(scenario, mode, **overrides):
    """Return a plant equal to the nominal model: beta = beta_hat0, mu = mu_hat0 = 0."""
    geometry, plant, ctrl = load_run(scenario, mode, overrides=overrides)
    return geometry, plant.replace(beta=tuple(ctrl.beta_hat0), mu=0.0), ctrl


GAINS = {'motion_kp': 10000.0, 'motion_kd': 200.0, 'admittance_kp': 10000.0,
         'admittance_kd': 200.0}


@pytest.mark.parametrize('mode', ['hybrid', 'admittance'])
def test_integral_action_takes_a_constant_force_error_to_zero(mode):
    """A still surface, no motion, constant f_nd: hybrid's I_f, the admittance's free x_a."""
    geometry, plant, ctrl = _nominal_plant('s1', mode, f_nd_amplitude=0.0,
                                           r_pd_amplitude=0.0, **GAINS)
    geometry = geometry.replace(phi_amplitude=0.0)
    log = simulate(geometry, plant, ctrl, 3.0)
    final = log['t'] > 2.5
    assert log.meta['counters']['contact_lost_samples'] == 0
    assert np.max(np.abs(log['e_f'][:50])) > 1.0        # the desired force differs at first
    assert np.max(np.abs(log['e_f'][final])) < 1e-3


@pytest.mark.parametrize('mode', ['hybrid', 'admittance'])
def test_an_exact_model_leaves_only_the_motion_error_the_normal_force_drives(mode):
    """
    Check the motion error against the ODE the computed torque leaves.

    On a plant equal to the nominal model, e_p'' + k_d e_p' + k_p e_p = d with
    d = [M_r^-1 (w_f - f_n, 0)]_2 (e_p = r_p - r_pr): the normal loop's force mismatch,
    through the inertia's coupling, is the only motion disturbance. With a still surface
    and constant f_nd, the logged e_p is that ODE's response to the d computed from the
    logged state. Hybrid feeds the desired force forward (w_f -> f_n: e_p -> 0); the
    admittance's position loop does not (w_f = 0: the contact force deflects it by about
    -[M_r^-1]_21 f_n / k_p), as a position-controlled arm under an admittance loop does.
    """
    overrides = dict(GAINS, f_nd_amplitude=0.0)
    geometry, plant, ctrl = _nominal_plant('s1', mode, **overrides)
    geometry = geometry.replace(phi_amplitude=0.0)
    log = simulate(geometry, plant, ctrl, 3.0)
    e_p = log['r_p'] - log['r_pr']
    d = np.empty(len(log))
    for k in range(len(log)):
        q, qd = (log['q1'][k], log['q2'][k]), (log['qd1'][k], log['qd2'][k])
        m_r = np.array(task_model(task_map(log['t'][k], q, qd, geometry), q, qd)
                       .M_r(ctrl.beta_hat0))
        w_f = 0.0 if mode == 'admittance' else (
            log['f_nr'][k] - ctrl.hybrid_force_kp * log['e_f_r'][k]
            - ctrl.hybrid_force_ki * log['I_f'][k])
        d[k] = np.linalg.solve(m_r, [w_f - log['f_n'][k], 0.0])[1]
    # the ODE, d held over each sample (as the torque is), by RK4 in 10 substeps
    kp, kd = ((ctrl.motion_kp, ctrl.motion_kd) if mode == 'hybrid'
              else (ctrl.admittance_kp, ctrl.admittance_kd))
    h = ctrl.sample_period / 10
    x, predicted = np.zeros(2), [0.0]
    for k in range(len(log) - 1):
        def f(y, dk=d[k]):
            return np.array([y[1], dk - kd * y[1] - kp * y[0]])
        for _ in range(10):
            a = f(x)
            b = f(x + 0.5 * h * a)
            c = f(x + 0.5 * h * b)
            x = x + h / 6 * (a + 2 * b + 2 * c + f(x + h * c))
        predicted.append(x[0])
    final = log['t'] > 2.5
    print(mode, 'final e_p', np.abs(e_p[final]).max(), 'predicted',
          np.abs(np.array(predicted)[final]).max())
    # atol: the law sees the state only at the samples (up to 10 um at 0.9 m/s)
    np.testing.assert_allclose(e_p[final], np.array(predicted)[final], rtol=0.05, atol=1e-5)


def test_switching_to_a_baseline_at_run_time_restarts_by_57(geometry, plant_s1):
    from arc_force_control.core.plant.scara_simulate import Simulator
    _, _, ctrl = load_run('s1', 'arc')
    sim = Simulator(geometry, plant_s1[1])
    ctl = GuardedController(geometry, ctrl)
    for _ in range(100):
        q, qd = sim.measured_joints()
        sim.advance(ctl.step(sim.t, q, qd, sim.measured_force()).tau)
    ctl.reconfigure(ctrl.replace(mode='admittance'))
    q, qd = sim.measured_joints()
    d = ctl.step(sim.t, q, qd, sim.measured_force()).diag
    assert d.f_nr == pytest.approx(d.f_n, abs=1e-12) and d.I_f == 0.0
    task = task_map(sim.t, q, qd, geometry)
    assert ctl.state.x_a == pytest.approx(task.r[0] + 0.002 * ctl.state.v_a, abs=1e-12)


@pytest.mark.parametrize('mode', ['hybrid', 'admittance'])
def test_a_baseline_through_the_nodes_equals_the_offline_run(mode, tmp_path):
    result = run(RunSpec('s2', mode, 0.5, log_dir=str(tmp_path)))
    geometry, plant, ctrl = load_run('s2', mode)
    offline = simulate(geometry, plant, ctrl, 0.5)
    for name in ('tau1', 'tau2', 'e_f', 'e_p', 'I_f'):
        np.testing.assert_array_equal(result.columns[name], offline[name], err_msg=name)
