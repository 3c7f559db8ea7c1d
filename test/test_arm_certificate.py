"""
Theorem 1 checked online on an arm: quiet while the assumptions hold, tripping when not.

The bound on the task inertia covers the whole parameter box (against sampled parameters).
"""

from arc_force_control.core.config.urdf_params import load_arm_config
from arc_force_control.core.law.certificate import law_certificate
from arc_force_control.core.law.urdf_setup import build_arm_law
from arc_force_control.core.law.vector_law import nominal_task_inertia
from arc_force_control.core.plant.mujoco_simulate import simulate_arm
import numpy as np
import pytest

#: Every set the law is told shrunk so that a1's plant lies outside: a payload of at most
#: 10 g (2 kg carried), mu <= 0.001 (0.2), k_e in [476, 526] N/m (2000), tiny disturbances.
FALSE_SETS = {'payload_mass_max': 0.01, 'payload_inertia_max': 1e-6,
              'payload_com_min': [-0.001, -0.001, -0.001], 'payload_com_max': [0.001, 0.001, 0.0],
              'disturbance_bound': [0.1, 0.1, 0.01, 0.01], 'mu_max': 0.001,
              'theta_min': 0.0019, 'theta_max': 0.0021}


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_the_inertia_bound_covers_the_whole_parameter_box(robot, rng):
    """k_r >= lambda_max(K_z^-1 M_r(beta)) for every sampled beta in Omega_beta, any posture."""
    arm, law = load_arm_config(robot)
    s = build_arm_law(arm, law)
    cert = law_certificate(s, 0.1)
    lo, hi = s.params.lower, s.params.upper
    worst = 0.0
    for _ in range(5):
        q = s.home + rng.normal(0.0, 0.15, len(s.home))
        bound = cert.bound_of(q)
        for _ in range(60):
            beta = lo + rng.random(len(lo)) * (hi - lo)
            m_r = nominal_task_inertia(s.task, s.dynamics, q, beta)
            eig = float(np.max(np.real(np.linalg.eigvals(np.linalg.solve(s.gains.k_z, m_r)))))
            assert eig <= bound * (1.0 + 1e-9), (eig, bound)
            worst = max(worst, eig / bound)
    print(f'{robot}: the largest sampled generalized eigenvalue is {worst:.3f} of the bound')


def test_quiet_when_the_assumptions_hold_tripping_when_they_do_not():
    held = simulate_arm('ur5e', 'a1', 'arc', 2.0)
    c = held.columns
    ok = np.isfinite(c['V_bound'])
    assert np.sum(c['certificate_exceeded']) == 0
    assert ok.sum() > 900 and np.all(c['V'][ok] <= c['V_bound'][ok] * (1 + 1e-3) + 1e-9)
    false = simulate_arm('ur5e', 'a1', 'arc', 0.5, overrides=FALSE_SETS).columns
    tripped = false['certificate_exceeded'] > 0
    first = float(false['t'][np.argmax(tripped)])
    print(f'true sets: 0 of {len(c["t"])} samples exceeded, V/B at most '
          f'{np.max(c["V"][ok] / np.maximum(c["V_bound"][ok], 1e-12)):.3f}; false sets: '
          'the first at '
          f'{first:.3f} s, {int(tripped.sum())} of {len(tripped)}')
    assert tripped.any() and first <= 0.15   # the first whole window (0.1 s) and a little
    ac = simulate_arm('ur5e', 'a1', 'ac', 0.2).columns
    assert np.all(np.isnan(ac['V_bound'])) and np.sum(ac['certificate_exceeded']) == 0


@pytest.mark.parametrize('robot, unknown', [('ur5e', 'payload'), ('panda', 'payload'),
                                            ('ur5e', 'base'), ('panda', 'base')])
def test_the_inertia_bound_is_weyls_sum_from_the_mass_matrix(robot, unknown, rng):
    """k_r equals Weyl's sum with M from pinocchio's joint-torque regressor (any P)."""
    import pinocchio as pin
    arm, law = load_arm_config(robot, overrides={'unknown': unknown})
    s = build_arm_law(arm, law)
    cert = law_certificate(s, 0.1)
    params, model = s.params, s.model.model
    data = model.createData()
    linv = np.linalg.inv(np.linalg.cholesky(np.diag(s.gains.k_z)
                                            if np.ndim(s.gains.k_z) == 1 else s.gains.k_z))

    def task_inertia(q, beta):
        # M e_j = (Y(q, 0, e_j) - Y(q, 0, 0)) pi: RNEA's regressor, not the bodies' Jacobians
        pi, n = params.pi_0 + params.P @ beta, len(q)
        g = pin.computeJointTorqueRegressor(model, data, q, np.zeros(n), np.zeros(n)) @ pi
        m = np.column_stack([pin.computeJointTorqueRegressor(model, data, q, np.zeros(n), e)
                             @ pi - g for e in np.eye(n)])
        jinv = np.linalg.inv(s.task.evaluate(0.0, q, np.zeros(n)).J)
        return linv @ jinv.T @ m @ jinv @ linv.T

    centre, half = 0.5 * (params.lower + params.upper), 0.5 * (params.upper - params.lower)
    for _ in range(3):
        q = s.home + rng.normal(0.0, 0.15, len(s.home))
        m_c = task_inertia(q, centre)
        spread = sum(w * np.linalg.norm(task_inertia(q, centre + np.eye(len(centre))[i]) - m_c)
                     for i, w in enumerate(half))
        expected = float(np.linalg.eigvalsh(0.5 * (m_c + m_c.T))[-1]) + spread
        assert cert.bound_of(q) == pytest.approx(expected, rel=1e-9)


def test_the_spatial_inertia_is_pinocchios():
    """Phi of a body's 10 parameters is pinocchio's Inertia matrix; linear in them."""
    import pinocchio as pin

    from arc_force_control.core.law.weyl_bound import spatial_inertia
    a = pin.Inertia(2.0, np.array([0.1, -0.2, 0.3]), np.array([[0.5, 0.01, -0.02],
                                                              [0.01, 0.4, 0.03],
                                                              [-0.02, 0.03, 0.3]]))
    b = pin.Inertia(0.5, np.array([-0.05, 0.0, 0.2]), np.diag([0.01, 0.02, 0.03]))
    pa, pb = a.toDynamicParameters(), b.toDynamicParameters()
    assert np.allclose(spatial_inertia(pa), a.matrix(), rtol=0, atol=1e-14)
    assert np.allclose(spatial_inertia(pa + 3.0 * pb), (a + b + b + b).matrix(), atol=1e-13)


def test_the_bound_after_a_law_sample_uses_that_samples_inverse():
    """After the law's step at q, k_r(q) reuses its J_r^-1 and equals a fresh computation."""
    arm, law = load_arm_config('ur5e')
    s = build_arm_law(arm, law)
    cert = law_certificate(s, 0.1)
    fresh = law_certificate(build_arm_law(arm, law), 0.1)
    state = s.law.initial_state(0.0, s.home, np.zeros(len(s.home)), -20.0)
    for k, dq in enumerate((0.0, 0.02, -0.05)):
        q = s.home + dq
        s.law.step(state, 0.002 * k, q, np.zeros(len(q)), -20.0)
        assert s.law.inverse_at(q) is s.law._jinv and not s.law._jinv.flags.writeable
        expected = np.linalg.inv(s.task.evaluate(0.0, q, np.zeros(len(q))).J)
        assert np.allclose(s.law.inverse_at(q), expected, rtol=1e-12, atol=1e-12)
        assert np.allclose(s.law.inverse_at(q + 1e-3), np.linalg.inv(
            s.task.evaluate(0.0, q + 1e-3, np.zeros(len(q))).J), rtol=1e-12, atol=1e-12)
        assert cert.bound_of(q) == pytest.approx(fresh.bound_of(q), rel=1e-12)
