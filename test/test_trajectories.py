"""Desired and filtered trajectories: closed form against the ODE, and the choice (57)."""

from arc_force_control.core.trajectories import (CosineTrajectory, desired_force,
                                                 desired_motion, FilteredTrajectory)
import numpy as np
import pytest
from scipy.integrate import solve_ivp


def test_desired_trajectories_of_section_iv(controller_config):
    rd, fd = desired_motion(controller_config), desired_force(controller_config)
    for t in np.linspace(0, 3, 31):
        assert rd.evaluate(t)[0] == pytest.approx(0.14 * (1 - np.cos(2 * np.pi * t)), abs=1e-15)
        assert fd.evaluate(t)[0] == pytest.approx(-40 + 20 * np.cos(2 * np.pi * t), abs=1e-12)
    h = 1e-6
    for traj in (rd, fd):
        for t in np.linspace(0, 2, 9):
            x, xd, xdd = traj.evaluate(t)
            assert xd == pytest.approx((traj.evaluate(t + h)[0] - traj.evaluate(t - h)[0])
                                       / (2 * h), rel=1e-6, abs=1e-6)
            assert xdd == pytest.approx((traj.evaluate(t + h)[1] - traj.evaluate(t - h)[1])
                                        / (2 * h), rel=1e-6, abs=1e-5)


def test_filter_closed_form_against_the_critically_damped_ode():
    """x_r = x_d + delta, delta'' + 2 w delta' + w^2 delta = 0, integrated by scipy."""
    desired = CosineTrajectory(-40.0, 20.0, 2 * np.pi)
    w, t0 = 10.0, 0.3
    filt = FilteredTrajectory.start(desired, w, t0, x_r0=-5.0, x_r_dot0=12.0)
    x_d0, x_dd0, _ = desired.evaluate(t0)
    sol = solve_ivp(lambda t, d: [d[1], -2 * w * d[1] - w * w * d[0]], (t0, t0 + 2.0),
                    [-5.0 - x_d0, 12.0 - x_dd0], rtol=1e-11, atol=1e-12, dense_output=True)
    for t in np.linspace(t0, t0 + 2.0, 41):
        delta, delta_dot = sol.sol(t)
        x_r, x_r_dot, x_r_ddot = filt.evaluate(t)
        x_d, x_d_dot, x_d_ddot = desired.evaluate(t)
        assert x_r == pytest.approx(x_d + delta, abs=1e-8)
        assert x_r_dot == pytest.approx(x_d_dot + delta_dot, abs=1e-7)
        assert x_r_ddot == pytest.approx(x_d_ddot - 2 * w * delta_dot - w * w * delta, abs=1e-6)


def test_initial_values_57_and_convergence():
    desired = CosineTrajectory(-40.0, 20.0, 2 * np.pi)
    filt = FilteredTrajectory.start(desired, 10.0, 0.0, x_r0=-5.0, x_r_dot0=0.0)
    assert filt.evaluate(0.0)[:2] == pytest.approx((-5.0, 0.0), abs=1e-12)
    assert filt.evaluate(3.0)[0] == pytest.approx(desired.evaluate(3.0)[0], abs=1e-9)


def test_motion_filter_equals_desired_when_initial_values_agree():
    """Section IV: r_pr = r_pd since r_pr(0) = r_pd(0) (and the robot starts at rest)."""
    desired = CosineTrajectory(0.14, -0.14, 2 * np.pi)
    filt = FilteredTrajectory.start(desired, 10.0, 0.0, 0.0, 0.0)
    for t in np.linspace(0, 2, 21):
        assert filt.evaluate(t) == pytest.approx(desired.evaluate(t), abs=1e-15)
