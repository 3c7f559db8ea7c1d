"""
The vector-form law against the closed-form SCARA law and against independent dynamics.

* On Section IV's SCARA, fed the very measurements the closed-form law (the oracle of
  ``closed_form_law.py``) sees in closed loop, the vector law gives its torque and its
  internals on every sample of S1 and S2, in every mode: with the closed-form model, with a
  URDF of the SCARA through pinocchio, and behind the safety layer every robot runs (the
  path simulate() and the nodes take), where every sample is the law's.
* Its task-space regressor (7) against J_r^-T (M qr_dd + C qr_d + g) formed from pinocchio's
  own M (crba), C (computeCoriolisMatrix) and g, for the payload and the base parameters.
* The parameter sets: the base parameters reproduce Y pi; a random physical payload lies in
  its box; a fitted set reproduces its target.
"""

from arc_force_control.core.config.loading import load_safety
from arc_force_control.core.config.params import load_controller_config, load_plant_config
from arc_force_control.core.law.scara_setup import ArcDiagnostics, flat_diagnostics
from arc_force_control.core.law.trajectories import desired_force, desired_motion
from arc_force_control.core.law.vector_law import task_regressors, VectorGains, VectorLaw
from arc_force_control.core.models import scara
from arc_force_control.core.models.joint_dynamics import ArmDynamics, ScaraDynamics
from arc_force_control.core.models.parameter_sets import (base_parameters, base_set, fitted_set,
                                                          payload_set)
from arc_force_control.core.models.surface import normal_force, SurfaceAngle
from arc_force_control.core.models.task_coordinates import Plane, PlaneTask, ScaraTask
from arc_force_control.core.models.urdf_model import ArmModel
from arc_force_control.core.plant.scara_simulate import Simulator
from arc_force_control.core.safety.scara_guarded import GuardedController
from closed_form_law import ArcLaw, BASELINE_MODES, BaselineLaw
import numpy as np
import pinocchio as pin
import pytest
from test_arm_model import _scara_urdf


def _scara_urdf_dynamics(config):
    arm = ArmModel.from_urdf(_scara_urdf(), 'tool')
    params = fitted_set(arm, scara.regressor, ('p1', 'p2', 'p3'), config.beta_min,
                        config.beta_max, config.beta_hat0)
    return ArmDynamics(arm, params)


#: Every side-by-side run of the SCARA, computed once for the module on every core:
#: ARC over 10 s with both models; every other mode over 2 s on the URDF; and every mode on
#: S1 and S2 behind the safety layer, the path the SCARA's nodes and simulate() run.
MODES = ('arc', 'drc', 'ac', 'hybrid', 'admittance')
SIDE_BY_SIDE = ([(s, 'arc', 10.0, u) for s in ('s1', 's2') for u in (False, True)]
                + [('s2', m, 2.0, True) for m in MODES[1:]]
                + [(s, m, 2.0, 'controller') for s in ('s1', 's2') for m in MODES])
_WORST: dict = {}


def _side_by_side(key: tuple) -> tuple:
    return key, _run_side_by_side(*key)


def _worst(scenario: str, mode: str, duration: float, urdf) -> float:
    """Return :func:`_run_side_by_side`'s result (all of SIDE_BY_SIDE run at the first call)."""
    if not _WORST:
        from concurrent.futures import ProcessPoolExecutor
        import os
        with ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            _WORST.update(pool.map(_side_by_side, SIDE_BY_SIDE))
    return _WORST[scenario, mode, duration, urdf]


def _run_side_by_side(scenario: str, mode: str, duration: float, urdf) -> float:
    """
    Largest relative difference of the vector law from the oracle over a closed-loop run.

    ``urdf``: True, the vector law on a URDF of the SCARA; False, on the closed-form model;
    'controller', the SCARA's GuardedController: the closed-form model behind the one safety
    layer, the measured force in, the flat internals out; every sample must be the law's.

    The torque |tau_vector - tau_closed| / max(1, |tau_closed|), and every internal of
    ArcDiagnostics the same way (NaN where the oracle has NaN), the worst of them.
    """
    geometry, plant = load_plant_config(scenario)
    _, config = load_controller_config(overrides={'mode': mode})
    sim = Simulator(geometry, plant)
    closed = (BaselineLaw if mode in BASELINE_MODES else ArcLaw)(geometry, config)
    controller = (GuardedController(geometry, config, load_safety())
                  if urdf == 'controller' else None)
    dynamics = _scara_urdf_dynamics(config) if urdf is True else ScaraDynamics()
    law = VectorLaw(ScaraTask(geometry), dynamics, VectorGains.from_controller(config),
                    desired_force(config), (desired_motion(config),))
    state = closed_state = None
    worst = 0.0
    for _ in range(int(round(duration / config.sample_period)) + 1):
        y, t = sim.output(), sim.t
        f_n = normal_force(y.force_xy, SurfaceAngle.at(t, geometry).phi)
        if closed_state is None:
            state = law.initial_state(t, y.q, y.qd, f_n)
            closed_state = closed.initial_state(t, y.q, y.qd, f_n)
        tau, closed_state, closed_diag = closed.step(closed_state, t, y.q, y.qd, f_n)
        if controller is None:
            tau_v, state, diag = law.step(state, t, y.q, y.qd, f_n)
            flat = flat_diagnostics(diag)
        else:   # what the nodes and simulate() run: the measured force in, the flat internals
            cmd = controller.step(t, y.q, y.qd, y.force_xy)
            assert cmd.status == 'ok', (t, cmd.status, cmd.reason)
            tau_v, flat, state = cmd.tau, cmd.diag, controller.state
        worst = max(worst, float(np.abs(np.array(tau) - tau_v).max()
                                 / max(1.0, np.abs(tau).max())))
        for name, a, b in zip(ArcDiagnostics._fields, closed_diag, flat):
            assert np.isnan(a) == np.isnan(b), (name, a, b)
            if not np.isnan(a):
                worst = max(worst, abs(a - b) / max(1.0, abs(a)))
        sim.advance(tau)
    assert np.allclose(state.beta_hat, closed_state.beta_hat, rtol=1e-9, atol=1e-12)
    return worst


@pytest.mark.parametrize('scenario', ['s1', 's2'])
@pytest.mark.parametrize('urdf', [False, True], ids=['closed_form', 'urdf'])
def test_the_vector_law_gives_the_closed_form_torque_on_every_sample(scenario, urdf):
    worst = _worst(scenario, 'arc', 10.0, urdf)
    print(scenario, 'urdf' if urdf else 'closed form', 'largest relative torque difference',
          worst)
    assert worst < 1e-12   # the acceptance asks 1e-9; round-off gives about 6e-15


@pytest.mark.parametrize('mode', ['drc', 'ac', 'hybrid', 'admittance'])
def test_every_mode_carries_over(mode):
    worst = _worst('s2', mode, 2.0, True)
    print(mode, worst)
    assert worst < 1e-12


@pytest.mark.parametrize('scenario', ['s1', 's2'])
@pytest.mark.parametrize('mode', MODES)
def test_the_scara_s_controller_gives_the_oracle_s_torque_and_internals(scenario, mode):
    """Behind the safety layer, every mode: the path the SCARA really runs."""
    worst = _worst(scenario, mode, 2.0, 'controller')
    print(scenario, mode, worst)
    # f_n here is the plane's normal on the 3-D force: round-off apart from the oracle's
    # planar n(phi); measured 1.7e-12 at most (the admittance baseline, S2)
    assert worst < 1e-11


# ---------------------------------------------------------------- against pinocchio's matrices
@pytest.fixture(scope='module')
def arm():
    return ArmModel(pin.buildSampleModelManipulator(), 'effector_body')


def _task_regressor_check(arm, dynamics, beta, pi, rng, states=50):
    """
    Return the largest relative error of (7) against crba, C and g formed directly.

    ``pi``: the inertial parameters of the robot that ``beta`` describes.
    """
    plane = Plane.make((0.0, 0.3, 1.0), (0.2, 0.1, 0.3))
    task = PlaneTask(arm, plane)
    worst = 0.0
    for _ in range(states):
        q = rng.uniform(-1.5, 1.5, arm.n)
        qd = rng.normal(size=arm.n)
        task.set_reference(q + rng.normal(size=arm.n) * 0.1)
        k = task.evaluate(0.0, q, qd)
        u, z = rng.normal(size=arm.n), rng.normal(size=arm.n)
        yb, fb = task_regressors(dynamics, np.linalg.inv(k.J), k, q, qd, u, z)
        model = ArmModel(arm.model.copy(), arm.tool_frame)
        for j in range(1, model.model.njoints):
            model.model.inertias[j] = pin.Inertia.FromDynamicParameters(pi[10 * (j - 1):10 * j])
        qr_d = np.linalg.solve(k.J, u)
        qr_dd = np.linalg.solve(k.J, z - k.Jdot @ qr_d)
        tau = model.mass(q) @ qr_dd + model.coriolis(q, qd) @ qr_d + model.gravity(q)
        expected = np.linalg.solve(k.J.T, tau)
        got = yb @ beta + fb
        error = np.abs(got - expected).max() / np.abs(expected).max()
        assert np.isfinite(error)
        worst = max(worst, error)
    return worst


def test_the_task_regressor_is_pinocchio_s_task_space_dynamics_payload(arm, rng):
    params = payload_set(arm, (0.5, 3.0), (-0.05, -0.05, 0.0), (0.05, 0.05, 0.1), 0.02)
    beta = np.array([2.0, 0.02, -0.03, 0.1, 0.02, 0.001, 0.03, -0.002, 0.001, 0.015])
    worst = _task_regressor_check(arm, ArmDynamics(arm, params), beta, params.full(beta), rng)
    print('payload: largest relative error of (7)', worst)
    assert worst < 1e-10


def test_the_task_regressor_is_pinocchio_s_task_space_dynamics_base(arm, rng):
    params = base_set(arm)
    worst = _task_regressor_check(arm, ArmDynamics(arm, params), params.nominal,
                                  arm.parameters(), rng)
    print('base: largest relative error of (7)', worst, len(params.names), 'parameters')
    assert worst < 1e-10


def test_the_kinetic_energy_regressor_is_half_a_m_a(arm, rng):
    """The kinetic energy's regressor: y beta + k = a^T M a / 2 with crba's M, both dynamics."""
    from arc_force_control.core.models.joint_dynamics import ScaraDynamics
    params = payload_set(arm, (0.5, 3.0), (-0.05, -0.05, 0.0), (0.05, 0.05, 0.1), 0.02)
    beta = np.array([2.0, 0.02, -0.03, 0.1, 0.02, 0.001, 0.03, -0.002, 0.001, 0.015])
    full = ArmModel(arm.model.copy(), arm.tool_frame)
    pi = params.full(beta)
    for j in range(1, full.model.njoints):
        full.model.inertias[j] = pin.Inertia.FromDynamicParameters(pi[10 * (j - 1):10 * j])
    for dynamics, b, model in ((ArmDynamics(arm, params), beta, full),
                               (ArmDynamics(arm, base_set(arm)), base_set(arm).nominal, arm)):
        for _ in range(20):
            q, a = rng.uniform(-1.5, 1.5, arm.n), rng.normal(size=arm.n)
            y, known = dynamics.kinetic(q, a)
            expected = 0.5 * a @ model.mass(q) @ a
            assert y @ b + known == pytest.approx(expected, rel=1e-12)
    beta = np.array(load_controller_config()[1].beta_hat0)
    for _ in range(20):
        q, a = rng.uniform(-2.0, 2.0, 2), rng.normal(size=2)
        y, known = ScaraDynamics().kinetic(q, a)
        m = np.array(scara.mass_matrix(q, beta))
        assert y @ beta + known == pytest.approx(0.5 * a @ m @ a, rel=1e-12)


def test_base_parameters_reproduce_the_full_model(arm, rng):
    b, d, K = base_parameters(arm)
    pi = arm.parameters()
    beta = pi[b] + K @ pi[d]
    for _ in range(50):
        args = (rng.uniform(-np.pi, np.pi, arm.n), rng.normal(size=arm.n),
                rng.normal(size=arm.n), rng.normal(size=arm.n))
        y = arm.regressor(*args)
        np.testing.assert_allclose(y[:, b] @ beta, y @ pi, rtol=1e-12,
                                   atol=1e-12 * np.abs(y @ pi).max())
    # fewer base parameters than inertial ones, and the box holds the URDF's values
    params = base_set(arm)
    assert len(b) < len(pi)
    assert params.contains(params.nominal)


def test_a_physical_payload_lies_in_its_box(arm, rng):
    params = payload_set(arm, (0.5, 3.0), (-0.05, -0.05, 0.0), (0.05, 0.05, 0.1), 0.02)
    rot, pos = arm.tool_placement()
    for _ in range(200):
        m = rng.uniform(0.5, 3.0)
        c_tool = rng.uniform((-0.05, -0.05, 0.0), (0.05, 0.05, 0.1))
        a = rng.normal(size=(3, 3))
        ql, _ = np.linalg.qr(a)
        ic = ql @ np.diag(rng.uniform(0.0, 0.02, 3)) @ ql.T
        # the payload in the last body's frame: its centre and its inertia rotated
        inertia = pin.Inertia(m, rot @ c_tool + pos, rot @ ic @ rot.T)
        assert params.contains(inertia.toDynamicParameters())
    with pytest.raises(ValueError, match='mass range'):
        payload_set(arm, (2.0, 1.0), (0, 0, 0), (0, 0, 0), 0.0)


def test_a_fitted_set_refuses_a_target_outside_the_model(arm):
    with pytest.raises(ValueError, match='not a linear image'):
        fitted_set(arm, lambda q, qd, w, a: np.column_stack([np.sin(q) ** 3]), ('x',), [0],
                   [1], [0.5])


# ---------------------------------------------------------------- the arm-only pieces
@pytest.fixture(scope='module')
def panda():
    """Build the law on the Panda as configured: payload set (a known part), null-space row."""
    from arc_force_control.core.config.urdf_params import load_arm_config
    from arc_force_control.core.law.urdf_setup import build_arm_law
    arm, config = load_arm_config('panda')
    return build_arm_law(arm, config)


def _pin_model_with(arm_model, pi):
    model = arm_model.model.copy()
    for j in range(1, model.njoints):
        model.inertias[j] = pin.Inertia.FromDynamicParameters(pi[10 * (j - 1):10 * j])
    return ArmModel(model, arm_model.tool_frame)


def test_the_vartheta_columns_are_m_r_e1_per_parameter(panda, rng):
    """Y_vartheta's columns against M_r e_1 of crba, by linearity in each parameter."""
    s = panda
    pi0 = s.params.pi_0
    base = _pin_model_with(s.model, pi0)
    for _ in range(5):
        q = s.home + rng.normal(size=7) * 0.1
        k = s.task.evaluate(0.0, q, rng.normal(size=7))
        jinv = np.linalg.inv(k.J)
        m1, m1_known = s.law._inertia_image(jinv, q, s.law._e1)

        def m_r_e1(model):
            return jinv.T @ model.mass(q) @ jinv[:, 0]
        np.testing.assert_allclose(m1_known, m_r_e1(base), rtol=1e-10, atol=1e-12)
        # a small physical step along each payload parameter: M is linear in pi
        step = np.array([1.0, 0.01, 0.01, 0.01, 0.01, 0.001, 0.01, 0.001, 0.001, 0.01]) * 1e-3
        for i in range(10):
            d = np.zeros(10)
            d[i] = step[i]
            pi = pi0.copy()
            pi[-10:] += d
            pi[-10:] += np.array([1.0, 0, 0, 0, 0.01, 0, 0.01, 0, 0, 0.01]) * 1e-2  # physical
            ref = pi0.copy()
            ref[-10:] += np.array([1.0, 0, 0, 0, 0.01, 0, 0.01, 0, 0, 0.01]) * 1e-2
            column = (m_r_e1(_pin_model_with(s.model, pi))
                      - m_r_e1(_pin_model_with(s.model, ref))) / step[i]
            np.testing.assert_allclose(m1[:, i], column, rtol=1e-6,
                                       atol=1e-6 * np.abs(m1).max())


def test_the_friction_column_is_the_plane_s_coulomb_force(panda, rng):
    """Y_mu mu = mu |f_n| along the sliding direction on the plane, zero off it."""
    law = panda.law
    rdot = rng.normal(size=7)
    d = law._friction_direction(rdot)
    v = rdot[[1, 2]]
    np.testing.assert_allclose(d[[1, 2]], v / np.linalg.norm(v), rtol=1e-15)
    assert np.all(d[[0, 3, 4, 5, 6]] == 0.0)
    assert np.all(law._friction_direction(np.zeros(7)) == 0.0)


def test_the_robust_term_in_its_metric(panda, rng):
    """
    Check u_rs of (44) in the metric M_r0 at random states.

    z2^T u_rs <= 0 and, for |Delta_i| <= r_i, z2^T (u_rs + Delta) <= phi_z: the property
    Theorem 1 needs.
    """
    law, g = panda.law, panda.law.gains
    lam, lam_inv = law._metric, law._metric_inv_abs
    worst = -np.inf
    for _ in range(300):
        z2 = rng.normal(size=7) * 10.0 ** rng.uniform(-4, 1)
        rows = np.abs(rng.normal(size=7)) * 10.0 ** rng.uniform(-1, 2)
        h_z = np.sqrt(rows @ lam_inv @ rows)
        u_rs = -law._apply(law._krs, z2)
        lz = lam @ z2
        norm = np.sqrt(z2 @ lz)
        delta_b = g.phi_z / (h_z + 1.0)
        if norm > delta_b:
            u_rs = u_rs - h_z * (1.0 - delta_b / norm) / norm * lz
        assert z2 @ u_rs <= 0.0
        for _ in range(5):    # the worst Delta in the box is at a vertex
            delta = rows * np.sign(rng.normal(size=7))
            worst = max(worst, z2 @ (u_rs + delta) - g.phi_z)
    assert worst <= 1e-9, worst


def test_the_null_space_row_holds_the_posture(panda):
    """
    With null_gain the Panda's self-motion stays smaller than without (a2, 4 s).

    On the law's own model of the joints (``ideal_joints``): the joints' armature and
    friction damp the self-motion too (there the gain takes it from 0.37 to 0.30 rad).
    """
    from arc_force_control.core.plant.mujoco_simulate import simulate_arm
    drift = {}
    for gain in (0.0, 2.0):
        log = simulate_arm('panda', 'a2', 'arc', 4.0, overrides={'null_gain': gain},
                           plant_overrides={'ideal_joints': True})
        q = np.column_stack([log[f'q{i}'] for i in range(1, 8)])
        drift[gain] = max(abs(panda.task.evaluate(0.0, qk, np.zeros(7)).J[6] @ (qk - panda.home))
                          for qk in q[::25])
    print('largest |z^T (q - q0)| [rad] without and with the posture gain', drift)
    assert drift[2.0] < 0.7 * drift[0.0]


def test_the_law_refuses_bad_input_and_a_singular_posture(rng):
    from arc_force_control.core.law.vector_law import SingularPosture
    from arc_force_control.core.config.urdf_params import load_arm_config
    from arc_force_control.core.law.urdf_setup import build_arm_law
    s = build_arm_law(*load_arm_config('ur5e'))
    q, qd = s.home.copy(), np.zeros(6)
    state = s.law.initial_state(0.0, q, qd, -20.0)
    before = state
    for bad in ((np.nan, qd, -20.0), (q, qd, np.inf), (q[:5], qd, -20.0)):
        with pytest.raises(ValueError):
            s.law.step(state, 0.002, *bad)
    assert state is before and np.all(np.isfinite(state.beta_hat))
    wrist = q.copy()
    wrist[4] = 0.0       # the UR5e's wrist singularity: joints 4 and 6 aligned
    with pytest.raises(SingularPosture, match='max_condition'):
        s.law.step(state, 0.002, wrist, qd, -20.0)


def test_the_motion_filters_in_arrays_equal_the_scalar_ones(panda):
    law = panda.law
    state = law.initial_state(0.0, panda.home, np.full(7, 0.01), -20.0)
    for t in (0.0, 0.01, 0.77, 3.3):
        fast = law._filtered_motion(state.motion_filters, t)
        rows = np.array([m.evaluate_with_desired(t) for m in state.motion_filters])
        for i in range(4):
            np.testing.assert_allclose(fast[i], rows[:, i], rtol=1e-14, atol=1e-15)


def test_base_parameters_hold_a_payload(rng):
    """
    Check that the true base parameters of arm and payload lie in Omega_beta.

    With the payload's ranges added to the last body's (Assumption 1), for random payloads in
    their box.
    """
    from arc_force_control.core.config.urdf_params import load_arm_config
    from arc_force_control.core.law.urdf_setup import build_arm_law
    arm, config = load_arm_config('ur5e', overrides={'unknown': 'base'})
    s = build_arm_law(arm, config)
    b, d, K = base_parameters(s.model)
    rot, pos = s.model.tool_placement()
    for _ in range(50):
        pi = s.model.parameters()
        inertia = pin.Inertia(rng.uniform(0.0, 4.0),
                              rot @ rng.uniform((-0.05, -0.05, -0.1), (0.05, 0.05, 0.0)) + pos,
                              rot @ np.diag(rng.uniform(0.0, 0.02, 3)) @ rot.T)
        pi[-10:] += inertia.toDynamicParameters()
        assert s.params.contains(pi[b] + K @ pi[d])
