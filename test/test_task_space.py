"""
Task map (69) and task-space model (4): golden values, derivatives, regressors.

Golden values, finite differences, Property 2, and every regressor against the expression it
parametrizes.
"""

import json

from arc_force_control.core.models import scara
from arc_force_control.core.models.surface import (normal_force, SurfaceAngle, task_map,
                                                   task_to_base)
from arc_force_control.core.models.task_space import f_mu, task_model, y_beta, y_mu, y_vartheta
from arc_force_control.core.plant.scara_plant import Plant
from conftest import DATA, random_states
import numpy as np

BETA = np.array([5.1023, 0.7502, 1.03685])


def r_of(t, q, geometry):
    return np.asarray(task_map(t, q, (0.0, 0.0), geometry).r)


def test_against_independent_golden_values(geometry):
    golden = json.loads((DATA / 'model_golden.json').read_text())
    assert golden['beta'] == list(BETA)
    for s in golden['states']:
        task = task_map(s['t'], s['q'], s['qd'], geometry)
        model = task_model(task, s['q'], s['qd'])
        assert abs(task.phi.phi - s['phi']) < 1e-14
        got = {'r': task.r, 'rdot': task.rdot, 'J': task.J, 'Jdot': task.Jdot,
               'h_t': task.h_t, 'hdot_t': task.hdot_t,
               'M_q': scara.mass_matrix(s['q'], BETA),
               'C_q': scara.coriolis_matrix(s['q'], s['qd'], BETA),
               'M_r': model.M_r(BETA), 'C_r': model.C_r(BETA), 'D_t': model.D_t(BETA)}
        for key, value in got.items():
            np.testing.assert_allclose(np.asarray(value), np.asarray(s[key]), rtol=1e-10,
                                       atol=1e-12, err_msg=key)


def test_surface_angle_derivatives(geometry):
    h = 1e-6
    for t in np.linspace(0, 4, 17):
        a = SurfaceAngle.at(t, geometry)
        lo, hi = SurfaceAngle.at(t - h, geometry), SurfaceAngle.at(t + h, geometry)
        assert abs(a.phi_dot - (hi.phi - lo.phi) / (2 * h)) < 1e-8
        assert abs(a.phi_ddot - (hi.phi_dot - lo.phi_dot) / (2 * h)) < 1e-8
    assert abs(SurfaceAngle.at(0.0, geometry).phi - np.pi / 4) < 1e-15


def test_jacobians_and_time_derivatives_against_finite_differences(rng, geometry):
    h = 1e-6
    for t, q, qd in random_states(rng):
        task = task_map(t, q, qd, geometry)
        j_fd = np.column_stack([(r_of(t, q + h * e, geometry) - r_of(t, q - h * e, geometry))
                                / (2 * h) for e in np.eye(2)])
        np.testing.assert_allclose(task.J, j_fd, atol=1e-8)
        h_fd = (r_of(t + h, q, geometry) - r_of(t - h, q, geometry)) / (2 * h)
        np.testing.assert_allclose(task.h_t, h_fd, atol=1e-8)
        # along the motion (q + qd s, t + s): rdot, Jdot (explicit time part included), hdot_t
        fwd = task_map(t + h, q + h * qd, qd, geometry)
        bwd = task_map(t - h, q - h * qd, qd, geometry)
        np.testing.assert_allclose(task.rdot, (np.asarray(fwd.r) - bwd.r) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(task.Jdot, (np.asarray(fwd.J) - bwd.J) / (2 * h),
                                   atol=1e-7)
        np.testing.assert_allclose(task.hdot_t, (np.asarray(fwd.h_t) - bwd.h_t) / (2 * h),
                                   atol=1e-7)


def test_dmr_dt_minus_2cr_skew_in_task_space(rng, geometry):
    h = 1e-6
    for t, q, qd in random_states(rng):
        model = task_model(task_map(t, q, qd, geometry), q, qd)
        fwd = task_model(task_map(t + h, q + h * qd, qd, geometry), q + h * qd, qd)
        bwd = task_model(task_map(t - h, q - h * qd, qd, geometry), q - h * qd, qd)
        m_dot = (np.asarray(fwd.M_r(BETA)) - np.asarray(bwd.M_r(BETA))) / (2 * h)
        n = m_dot - 2 * np.asarray(model.C_r(BETA))
        scale = np.max(np.abs(m_dot)) + 1.0
        assert np.max(np.abs(n + n.T)) < 1e-6 * scale


def test_mr_is_the_congruence_of_the_joint_inertia(rng, geometry):
    for t, q, qd in random_states(rng):
        model = task_model(task_map(t, q, qd, geometry), q, qd)
        jinv = np.linalg.inv(np.asarray(model.task.J))
        np.testing.assert_allclose(model.Jinv, jinv, rtol=1e-12)
        np.testing.assert_allclose(model.M_r(BETA),
                                   jinv.T @ np.asarray(scara.mass_matrix(q, BETA)) @ jinv,
                                   rtol=1e-12)


def test_y_beta_parametrizes_mr_zv_plus_cr_u1d_plus_dt(rng, geometry):
    for t, q, qd in random_states(rng):
        model = task_model(task_map(t, q, qd, geometry), q, qd)
        z_v, u_1d = rng.normal(size=2), rng.normal(size=2)
        expected = (np.asarray(model.M_r(BETA)) @ z_v + np.asarray(model.C_r(BETA)) @ u_1d
                    + np.asarray(model.D_t(BETA)))
        np.testing.assert_allclose(np.asarray(y_beta(model, z_v, u_1d)) @ BETA, expected,
                                   rtol=1e-10, atol=1e-10)


def test_f_mu_plus_y_mu_mu_is_lr_fn():
    mu = 0.3
    for f_n in (-40.0, -1e-3, 0.0):
        for v in (-0.2, 0.0, 0.5):
            expected = np.array([1.0, mu * np.sign(f_n) * np.sign(v)]) * f_n
            got = np.asarray(f_mu(f_n)) + mu * np.asarray(y_mu(f_n, v))
            np.testing.assert_allclose(got, expected, atol=0)


def test_y_vartheta_parametrizes_mr_y2_ke_rdotf(rng, geometry):
    k_e = 4000.0
    vartheta = k_e * BETA
    for t, q, qd in random_states(rng):
        model = task_model(task_map(t, q, qd, geometry), q, qd)
        y2, rdot_f = rng.normal(), rng.normal()
        expected = np.asarray(model.M_r(BETA)) @ np.array([y2 * k_e * rdot_f, 0.0])
        np.testing.assert_allclose(np.asarray(y_vartheta(model, y2, rdot_f)) @ vartheta,
                                   expected, rtol=1e-10)


def test_plant_joint_dynamics_satisfy_task_space_equation_4(rng, geometry, plant_s1):
    """M_r rddot + C_r rdot + D_t + f~ + F_r = u_r with tau = J^T u_r, at random states."""
    _, config = plant_s1
    plant = Plant(geometry, config.replace(w_e=3.0))
    for t, q, qd in random_states(rng):
        u_r, dist = rng.normal(scale=50.0, size=2), rng.normal(scale=10.0, size=2)
        task = task_map(t, q, qd, geometry)
        model = task_model(task, q, qd)
        tau = np.asarray(task.J).T @ u_r
        x_dot = plant.derivatives(t, (*q, *qd), (*tau, *dist))
        qdd = np.asarray(x_dot[2:])
        rddot = np.asarray(task.J) @ qdd + np.asarray(task.Jdot) @ qd + task.hdot_t
        y = plant.output(t, (*q, *qd))
        f_r = np.array([y.f_n, config.mu * np.sign(y.f_n) * np.sign(task.rdot[1]) * y.f_n])
        lhs = (np.asarray(model.M_r(BETA)) @ rddot + np.asarray(model.C_r(BETA)) @ task.rdot
               + np.asarray(model.D_t(BETA)) + dist + f_r)
        np.testing.assert_allclose(lhs, u_r, rtol=1e-9, atol=1e-8)


def test_wrench_round_trip_through_the_base_frame(rng):
    for _ in range(20):
        phi = rng.uniform(0, np.pi)
        f = rng.normal(size=2)
        base = task_to_base(f, phi)
        assert abs(normal_force(base, phi) - f[0]) < 1e-12
        assert abs(np.hypot(*base) - np.hypot(*f)) < 1e-12
