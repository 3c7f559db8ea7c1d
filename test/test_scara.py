"""SCARA model: M SPD, dM/dt - 2C skew, Jacobians and regressor against what they parametrize."""

from arc_force_control.core.models import scara
from conftest import random_states
import numpy as np
import pytest

BETA = (5.1023, 0.7502, 1.03685)
L1, L2 = 0.36, 0.24


def test_mass_matrix_symmetric_positive_definite(rng):
    for _, q, _ in random_states(rng):
        m = np.asarray(scara.mass_matrix(q, BETA))
        assert np.allclose(m, m.T, atol=0)
        assert np.all(np.linalg.eigvalsh(m) > 0)


def test_dm_dt_minus_2c_skew_in_joint_space(rng):
    h = 1e-6
    for _, q, qd in random_states(rng):
        m_dot = (np.asarray(scara.mass_matrix(q + h * qd, BETA))
                 - np.asarray(scara.mass_matrix(q - h * qd, BETA))) / (2 * h)
        n = m_dot - 2 * np.asarray(scara.coriolis_matrix(q, qd, BETA))
        assert np.allclose(n, -n.T, atol=1e-8)


def test_jacobian_and_its_derivative_against_finite_differences(rng):
    h = 1e-6
    for _, q, qd in random_states(rng):
        j = np.asarray(scara.jacobian(q, L1, L2))
        fd = np.column_stack([
            (np.asarray(scara.forward_kinematics(q + h * e, L1, L2))
             - np.asarray(scara.forward_kinematics(q - h * e, L1, L2))) / (2 * h)
            for e in np.eye(2)])
        assert np.allclose(j, fd, atol=1e-8)
        j_dot = (np.asarray(scara.jacobian(q + h * qd, L1, L2))
                 - np.asarray(scara.jacobian(q - h * qd, L1, L2))) / (2 * h)
        assert np.allclose(np.asarray(scara.jacobian_dot(q, qd, L1, L2)), j_dot, atol=1e-8)


def test_regressor_times_beta_is_m_a_plus_c_v(rng):
    for _, q, qd in random_states(rng):
        v, a = rng.normal(size=2), rng.normal(size=2)
        y = np.asarray(scara.regressor(q, qd, v, a))
        expected = (np.asarray(scara.mass_matrix(q, BETA)) @ a
                    + np.asarray(scara.coriolis_matrix(q, qd, BETA)) @ v)
        assert y.shape == (2, 3)
        assert np.allclose(y @ BETA, expected, atol=1e-12)


def test_basis_matrices_sum_to_the_model(rng):
    for _, q, qd in random_states(rng):
        m = sum(b * np.asarray(mi) for b, mi in zip(BETA, scara.mass_basis(q)))
        c = sum(b * np.asarray(ci) for b, ci in zip(BETA, scara.coriolis_basis(q, qd)))
        assert np.allclose(m, scara.mass_matrix(q, BETA), atol=1e-14)
        assert np.allclose(c, scara.coriolis_matrix(q, qd, BETA), atol=1e-14)


def test_inverse_kinematics_round_trip_on_the_elbow_branch(rng):
    for _, q, _ in random_states(rng):
        x, y = scara.forward_kinematics(q, L1, L2)
        q_ik = scara.inverse_kinematics(x, y, L1, L2)
        assert q_ik[1] > 0
        assert np.allclose(scara.forward_kinematics(q_ik, L1, L2), (x, y), atol=1e-12)
        assert np.allclose(np.angle(np.exp(1j * (np.asarray(q_ik) - q))), 0, atol=1e-9)


def test_inverse_kinematics_rejects_unreachable_points():
    with pytest.raises(ValueError, match='out of reach'):
        scara.inverse_kinematics(0.7, 0.0, L1, L2)
