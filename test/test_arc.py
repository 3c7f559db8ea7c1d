"""
The ARC law on the SCARA: its force loop, Lemma 4, modes, purity and the identity (53).

The partials of u_f (40), (22), the decomposition (39), (33), Lemma 4, the modes, purity, and
the Lyapunov identity (53) of the law the package runs.

The force-loop checks run through the closed-form oracle (``closed_form_law.py``), whose force
loop is the package's own (``core/law/force_loop.py``).
"""

from arc_force_control.core.law.force_loop import lyapunov_p
from arc_force_control.core.law.scara_setup import flat_diagnostics, make_law
from arc_force_control.core.models import scara
from arc_force_control.core.plant.scara_plant import Plant
from arc_force_control.core.safety.scara_guarded import GuardedController
from closed_form_law import ArcLaw
import numpy as np
import pytest


@pytest.fixture(params=['arc', 'ac'])
def law(request, geometry, controller_config):
    return ArcLaw(geometry, controller_config.replace(mode=request.param))


def test_force_control_partials_against_finite_differences(law, rng):
    h = 1e-6
    for _ in range(200):
        eps, xi, theta = rng.normal(scale=30.0), rng.normal(scale=20.0), rng.uniform(2e-4, 4e-3)
        fc = law.force_control(eps, xi, theta)
        d_eps = (law.force_control(eps + h, xi, theta).u_f
                 - law.force_control(eps - h, xi, theta).u_f) / (2 * h)
        d_xi = (law.force_control(eps, xi + h, theta).u_f
                - law.force_control(eps, xi - h, theta).u_f) / (2 * h)
        d_theta = (law.force_control(eps, xi, theta + 1e-9).u_f
                   - law.force_control(eps, xi, theta - 1e-9).u_f) / 2e-9
        assert fc.du_deps == pytest.approx(d_eps, rel=1e-6, abs=1e-9)
        assert fc.du_dxi == pytest.approx(d_xi, rel=1e-6, abs=1e-9)
        assert eps == pytest.approx(d_theta, rel=1e-6, abs=1e-9)


def test_u_fs_satisfies_the_conditions_of_22(geometry, controller_config, rng):
    """i: xi_f u_fs <= 0; ii: xi_f (Y_theta theta~ + Delta~_1) + xi_f u_fs <= eps_f."""
    law = ArcLaw(geometry, controller_config)
    c = controller_config
    for _ in range(2000):
        eps, xi = rng.normal(scale=50.0), rng.normal(scale=50.0)
        theta_hat = rng.uniform(*law._theta_bounds)
        theta = rng.uniform(c.theta_min, c.theta_max)
        d1 = rng.uniform(-c.delta_e, c.delta_e)  # Delta~_1 = -dPhi_e/dt with K_e constant
        fc = law.force_control(eps, xi, theta_hat)
        assert xi * fc.u_fs <= 0.0
        assert xi * (eps * (theta_hat - theta) + d1) + xi * fc.u_fs <= c.eps_f + 1e-9


def test_decomposition_39_along_a_smooth_trajectory(law):
    """
    du_f/dt = Y1 + Y2 df_n/dt + du_f/dtheta (dtheta_hat/dt - P_theta), for any P_theta.

    Smooth signals with dI_f/dt = e_f exactly: f_n = -30 + 5 sin 3t, f_nr = -25 + 4 cos 2t,
    so I_f = int (f_n - f_nr) = -5 t - (5/3) cos 3t - 2 sin 2t.
    """
    c = law.config

    def signals(t):
        f_n, f_n_dot = -30 + 5 * np.sin(3 * t), 15 * np.cos(3 * t)
        f_nr, f_nr_d, f_nr_dd = -25 + 4 * np.cos(2 * t), -8 * np.sin(2 * t), -16 * np.cos(2 * t)
        i_f = -5 * t - 5 / 3 * np.cos(3 * t) - 2 * np.sin(2 * t)
        theta, theta_dot = 2e-3 + 1e-4 * np.sin(5 * t), 5e-4 * np.cos(5 * t)
        e_f = f_n - f_nr
        return f_n_dot, f_nr_d, f_nr_dd, f_nr_d - c.d1 * e_f, e_f + c.d1 * i_f, theta, theta_dot

    def u_f(t):
        _, _, _, eps, xi, theta, _ = signals(t)
        return law.force_control(eps, xi, theta).u_f

    h = 1e-6
    for t in np.linspace(0.1, 2.0, 20):
        f_n_dot, f_nr_d, f_nr_dd, eps, xi, theta, theta_dot = signals(t)
        fc = law.force_control(eps, xi, theta)
        for p_theta in (0.0, 1e-4, -3e-3):
            y1, y2 = law.y1_y2(fc.du_deps, fc.du_dxi, eps, f_nr_d, f_nr_dd, p_theta)
            expected = y1 + y2 * f_n_dot + eps * (theta_dot - p_theta)
            du_fd = (u_f(t + h) - u_f(t - h)) / (2 * h)
            assert du_fd == pytest.approx(expected, rel=1e-6, abs=1e-8)


def test_lyapunov_solution_of_33(controller_config):
    p = lyapunov_p(controller_config)
    a = np.array([[0.0, 1.0], [-100.0, -20.0]])
    np.testing.assert_allclose(a.T @ p + p @ a, -5000.0 * np.eye(2), atol=1e-9)
    assert np.allclose(p, p.T)
    assert np.all(np.linalg.eigvalsh(p) > 0)


def test_lyapunov_solution_against_scipy_for_other_compensators(controller_config, rng):
    """The direct 3 x 3 solve equals scipy's Bartels-Stewart for random Hurwitz A_xi_p."""
    from scipy.linalg import solve_continuous_lyapunov
    n = 0
    while n < 20:
        a_p, b_p = rng.uniform(-50, 5), rng.uniform(0.1, 10)
        c_p, d_p, q = rng.uniform(-10, 500), rng.uniform(1, 80), rng.uniform(10, 1e4)
        tr, det = a_p - d_p, -a_p * d_p + b_p * c_p
        if not (tr < 0 and det > 0):
            continue
        config = controller_config.replace(a_p=a_p, b_p=b_p, c_p=c_p, d_p=d_p, q_xi_p=q)
        a = np.array([[a_p, b_p], [-c_p, -d_p]])
        expected = solve_continuous_lyapunov(a.T, -q * np.eye(2))
        np.testing.assert_allclose(lyapunov_p(config), expected, rtol=1e-9, atol=1e-9)
        n += 1


def _first_sample(geometry, plant_config, config):
    plant = Plant(geometry, plant_config)
    y = plant.output(0.0, plant.initial_state())
    ctl = GuardedController(geometry, config)
    return ctl, y


def _step(ctl, t, q, qd, force):
    """Return (torque, flat internals) of one sample behind the safety layer."""
    cmd = ctl.step(t, q, qd, force)
    assert cmd.status == 'ok', cmd.reason
    return cmd.tau, cmd.diag


def test_lemma_4_initialization_gives_v0_zero(geometry, plant_s1, controller_config):
    for mode in ('arc', 'drc', 'ac'):
        ctl, y = _first_sample(geometry, plant_s1[1], controller_config.replace(mode=mode))
        _, diag = _step(ctl, 0.0, y.q, y.qd, y.force_xy)
        assert diag.f_nr == pytest.approx(y.f_n, abs=1e-12)
        assert diag.r_pr == pytest.approx(y.r[1], abs=1e-15)
        assert abs(diag.e_f) < 1e-12 and abs(diag.xi_f) < 1e-12 and diag.z_p == 0.0
        assert abs(diag.z2_f) < 1e-12 and abs(diag.z2_p) < 1e-12
        assert abs(diag.V) < 1e-20
        assert abs(diag.u_fs) < 1e-12


def test_step_is_pure_and_deterministic(geometry, plant_s1, controller_config):
    ctl, y = _first_sample(geometry, plant_s1[1], controller_config)
    state = ctl.law.initial_state(0.0, y.q, y.qd, y.f_n)
    before = _copy(state)
    out1 = ctl.law.step(state, 0.0, y.q, y.qd, y.f_n + 1.0)
    out2 = ctl.law.step(state, 0.0, y.q, y.qd, y.f_n + 1.0)
    assert _same(state, before)   # not changed, not even an array in place
    assert _same(out1[0], out2[0]) and _same(out1[1], out2[1]) and _same(out1[2], out2[2])


def _copy(x):
    """Return a deep copy of a law's state or result, arrays copied."""
    if isinstance(x, np.ndarray):
        return x.copy()
    if isinstance(x, tuple):
        return type(x)(*map(_copy, x)) if hasattr(x, '_fields') else tuple(map(_copy, x))
    return x


def _same(a, b) -> bool:
    """Return whether a and b hold the same values bit for bit (arrays entry by entry)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b, equal_nan=True)
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b or (a != a and b != b)


def test_modes(geometry, plant_s1, controller_config):
    from arc_force_control.core.plant.scara_simulate import simulate
    g, p = geometry, plant_s1[1]
    drc = simulate(g, p, controller_config.replace(mode='drc'), 0.5)
    for name, value in (('theta_hat', 0.002), ('mu_hat', 0.0), ('beta_hat1', 1.8),
                        ('vartheta_hat1', 900.0)):
        assert np.all(drc[name] == value), name
    ac = simulate(g, p, controller_config.replace(mode='ac'), 0.5)
    assert np.all(ac['u_fs'] == 0) and np.all(ac['u_rs1'] == 0) and np.all(ac['u_rs2'] == 0)
    assert np.ptp(ac['beta_hat1']) > 0
    arc = simulate(g, p, controller_config, 0.5)
    assert np.any(arc['u_fs'] != 0) and np.any(arc['u_rs1'] != 0)


def test_u_rs_is_continuous_at_the_boundary_layer_and_opposes_z2(
        geometry, controller_config, rng):
    law = ArcLaw(geometry, controller_config)
    h_z = 50.0
    delta_b = controller_config.phi_z / (h_z + 1.0)
    for _ in range(200):
        d = rng.normal(size=2)
        d /= np.linalg.norm(d)
        inside = np.asarray(law._u_rs(tuple(d * delta_b * (1 - 1e-12)), h_z))
        outside = np.asarray(law._u_rs(tuple(d * delta_b * (1 + 1e-12)), h_z))
        np.testing.assert_allclose(inside, outside, rtol=1e-9)
        z = rng.normal(scale=delta_b, size=2) * 3
        assert z @ np.asarray(law._u_rs(tuple(z), h_z)) <= 0.0


def test_lyapunov_derivative_identity_53_with_exact_estimates(geometry, plant_s1, rng):
    """
    With exact estimates and no uncertain nonlinearity, Eq. (53) holds with equality.

    dV/dt = -w_f D_2 xi_f^2 + w_f xi_f u_fs - 1/2 x^T Q x - z_2^T K_z z_2 + z_2^T u_rs,
    every other term cancelling. dV/dt is taken by finite differences along the true plant
    dynamics under the law's torque, at random states in contact: this checks every term of
    the law (44), u_r^l included, against the model it compensates.
    """
    from arc_force_control.core.config.params import load_controller_config
    from arc_force_control.core.models.surface import SurfaceAngle, task_to_base
    from arc_force_control.core.law.trajectories import FilteredTrajectory
    plant_cfg = plant_s1[1]
    k_e, beta = plant_cfg.k_e, plant_cfg.beta
    cfg = load_controller_config()[1].replace(
        mode='drc', theta_hat0=1 / k_e, beta_hat0=beta, mu_hat0=plant_cfg.mu,
        vartheta_hat0=tuple(k_e * b for b in beta))
    law = make_law(geometry, cfg)
    plant = Plant(geometry, plant_cfg)
    q_xi = cfg.q_xi_p
    checked = 0
    for _ in range(60):
        t = rng.uniform(0.5, 3.0)
        phi = SurfaceAngle.at(t, geometry).phi
        r = (0.0025 + rng.uniform(-0.01, -0.002), rng.uniform(-0.05, 0.25))
        x_b, y_b = task_to_base(r, phi)
        q = scara.inverse_kinematics(x_b + geometry.d, y_b, geometry.l1, geometry.l2)
        qd = tuple(rng.normal(scale=0.3, size=2))
        x = (*q, *qd)
        state0 = law.initial_state(t - rng.uniform(0.0, 0.3), q, qd, -20.0)
        state0 = state0._replace(
            I_f=rng.normal(scale=0.2), z_p=rng.normal(scale=1e-4, size=1),
            force_filter=FilteredTrajectory.start(state0.force_filter.desired, 10.0, state0.t,
                                                  rng.uniform(-40, -10), rng.normal(scale=50)),
            motion_filters=(FilteredTrajectory.start(state0.motion_filters[0].desired, 10.0,
                                                     state0.t, rng.normal(scale=0.05),
                                                     rng.normal(scale=0.1)),))

        def v_at(s, xs, i_f, z_p):
            ys = plant.output(s, xs)
            st = state0._replace(I_f=i_f, z_p=z_p)
            tau, new, diag = law.step(st, s, np.array(xs[:2]), np.array(xs[2:]), ys.f_n)
            return tau, new, flat_diagnostics(diag)

        y = plant.output(t, x)
        if y.f_n >= -1.0:
            continue
        tau, _, d = v_at(t, x, state0.I_f, state0.z_p)
        x_dot = plant.derivatives(t, x, (*tau, 0.0, 0.0))
        z_p_dot = cfg.a_p * d.z_p + cfg.b_p * d.e_p
        h = 1e-7
        v = [v_at(t + s * h, tuple(a + s * h * b for a, b in zip(x, x_dot)),
                  state0.I_f + s * h * d.e_f, state0.z_p + s * h * z_p_dot)[2].V
             for s in (-1, 1)]
        v_dot = (v[1] - v[0]) / (2 * h)
        z2 = np.array([d.z2_f, d.z2_p])
        x_xi = np.array([d.z_p, d.e_p])
        expected = (-cfg.w_f * cfg.d2 * d.xi_f ** 2 + cfg.w_f * d.xi_f * d.u_fs
                    - 0.5 * q_xi * x_xi @ x_xi - z2 @ (np.asarray(cfg.k_z) * z2)
                    + z2 @ np.array([d.u_rs1, d.u_rs2]))
        scale = abs(expected) + cfg.w_f * cfg.d2 * d.xi_f ** 2 + 1e-6
        assert v_dot == pytest.approx(expected, rel=1e-4, abs=1e-4 * scale)
        checked += 1
    assert checked >= 40


def test_reconfigure_keeps_estimates_and_retargets_filters_on_trajectory_change(
        geometry, plant_s1, controller_config):
    import copy
    from arc_force_control.core.plant.scara_simulate import Simulator
    sim = Simulator(geometry, plant_s1[1])
    ctl = GuardedController(geometry, controller_config)
    for _ in range(200):
        y = sim.output()
        tau, diag = _step(ctl, sim.t, y.q, y.qd, y.force_xy)
        sim.advance(tau)
    before = ctl.state
    ctl.reconfigure(controller_config.replace(mode='drc', k_z=(300.0, 500.0)))
    y = sim.output()
    _, diag = _step(ctl, sim.t, y.q, y.qd, y.force_xy)
    assert diag.theta_hat == before.theta_hat and ctl.state.theta_hat == before.theta_hat
    assert ctl.state.force_filter is before.force_filter  # no restart for a gain change
    twin = copy.deepcopy(ctl)
    ctl.reconfigure(ctl.config.replace(f_nd_offset=-30.0))
    sim.advance((0.0, 0.0))
    y = sim.output()
    _, diag = _step(ctl, sim.t, y.q, y.qd, y.force_xy)
    _, same = _step(twin, sim.t, y.q, y.qd, y.force_xy)
    # a new desired force: the filter keeps f_nr and its rate, I_f is kept (no jump)
    assert diag.f_nr == pytest.approx(same.f_nr, abs=1e-12)
    assert diag.I_f == pytest.approx(same.I_f, abs=1e-12) and diag.I_f != 0.0
    assert diag.f_nr != pytest.approx(y.f_n, abs=1e-3)
    assert ctl.state.force_filter.desired.offset == -30.0
    ctl.reconfigure(ctl.config.replace(filter_omega=12.0))  # new filter dynamics: (57)
    sim.advance((0.0, 0.0))
    y = sim.output()
    _, diag = _step(ctl, sim.t, y.q, y.qd, y.force_xy)
    assert diag.f_nr == pytest.approx(y.f_n, abs=1e-12) and diag.I_f == 0.0
    with pytest.raises(ValueError, match='sample_period cannot change'):
        ctl.reconfigure(ctl.config.replace(sample_period=0.001))


def test_a_reference_and_reconfigures_of_one_sample_all_count(geometry, plant_s1,
                                                              controller_config):
    """
    A reference after a reconfigure starts from the reconfigured trajectory and stays.

    And two reconfigures in a row, the second restarting by (57) (a new filter corner), end
    on the newest trajectories, not on the first's.
    """
    from arc_force_control.core.plant.scara_simulate import Simulator

    def run(actions, n=1500):
        sim = Simulator(geometry, plant_s1[1])
        ctl = GuardedController(geometry, controller_config)
        for k in range(n):
            if k in actions:
                actions[k](ctl, sim.t)
            q, qd = sim.measured_joints()
            cmd = ctl.step(sim.t, q, qd, sim.measured_force())
            sim.advance(cmd.tau)
        return cmd.diag.f_nd

    def move_and_push(ctl, t):
        ctl.reconfigure(ctl.config.replace(r_pd_amplitude=0.1))
        assert 'taken' in ctl.set_reference('force', -30.0, t)
    assert run({500: move_and_push}) == -30.0
    assert run({500: lambda ctl, t: ctl.reconfigure(ctl.config.replace(
                    f_nd_offset=-30.0, f_nd_amplitude=0.0)),
                501: lambda ctl, t: ctl.reconfigure(ctl.config.replace(
                    f_nd_offset=-50.0, filter_omega=12.0))}) == -50.0

    def both_before_one_sample(ctl, t):
        ctl.reconfigure(ctl.config.replace(f_nd_offset=-30.0, f_nd_amplitude=0.0))
        ctl.reconfigure(ctl.config.replace(f_nd_offset=-50.0, filter_omega=12.0))
    assert run({500: both_before_one_sample}) == -50.0

    def push_then_move(ctl, t):   # a change of the motion's parameters keeps the force's
        assert 'taken' in ctl.set_reference('force', -30.0, t)
    assert run({400: push_then_move, 500: lambda ctl, t: ctl.reconfigure(
        ctl.config.replace(r_pd_amplitude=0.1))}) == -30.0
