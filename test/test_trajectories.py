"""Desired and filtered trajectories: closed form against the ODE, and the choice (57)."""

from arc_force_control.core.law.trajectories import (desired_force, desired_motion,
                                                     FilteredTrajectory, Harmonic, SetpointMove)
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
    desired = Harmonic(-40.0, 20.0, 2 * np.pi)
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
    desired = Harmonic(-40.0, 20.0, 2 * np.pi)
    filt = FilteredTrajectory.start(desired, 10.0, 0.0, x_r0=-5.0, x_r_dot0=0.0)
    assert filt.evaluate(0.0)[:2] == pytest.approx((-5.0, 0.0), abs=1e-12)
    assert filt.evaluate(3.0)[0] == pytest.approx(desired.evaluate(3.0)[0], abs=1e-9)


def test_motion_filter_equals_desired_when_initial_values_agree():
    """Section IV: r_pr = r_pd since r_pr(0) = r_pd(0) (and the robot starts at rest)."""
    desired = Harmonic(0.14, -0.14, 2 * np.pi)
    filt = FilteredTrajectory.start(desired, 10.0, 0.0, 0.0, 0.0)
    for t in np.linspace(0, 2, 21):
        assert filt.evaluate(t) == pytest.approx(desired.evaluate(t), abs=1e-15)


def _numeric_derivatives(traj, t, h=1e-6):
    x_p, x_m = traj.evaluate(t + h), traj.evaluate(t - h)
    return (x_p[0] - x_m[0]) / (2 * h), (x_p[1] - x_m[1]) / (2 * h)


@pytest.mark.parametrize('rate, accel, fade', [(0.0, 0.0, 0.0), (0.7, -3.0, 0.5),
                                               (-0.2, 5.5, 0.3)])
def test_setpoint_move_derivatives_and_ends(rate, accel, fade):
    """Rate and acceleration against finite differences; the ends hand over C2."""
    move = SetpointMove(0.02, 0.05, 1.0, 1.2, rate, accel, fade)
    for t in np.linspace(1.01, 2.19, 23):
        x, xd, xdd = move.evaluate(t)
        fd1, fd2 = _numeric_derivatives(move, t)
        assert xd == pytest.approx(fd1, abs=1e-6)
        assert xdd == pytest.approx(fd2, abs=1e-5)
    assert move.evaluate(1.0) == pytest.approx((0.02, rate, accel), abs=1e-12)
    assert move.evaluate(2.2) == (0.05, 0.0, 0.0)
    assert move.evaluate(2.2 - 1e-9) == pytest.approx((0.05, 0.0, 0.0), abs=1e-6)
    if fade:
        # the fade term ends at rest too: just before and after t0 + fade
        before, after = move.evaluate(1.0 + fade - 1e-9), move.evaluate(1.0 + fade + 1e-9)
        assert before == pytest.approx(after, abs=1e-6)


def test_setpoint_move_peak_rate_and_the_fade_excursion_bound():
    """From rest the peak rate is the speed asked for; a fade stays within its stated bound."""
    move = SetpointMove.rate_limited((0.0, 0.0, 0.0), 0.05, 0.0, 0.005, 0.05, 0.5)
    assert move.duration == pytest.approx(15 / 8 * 0.05 / 0.05)
    rates = [move.evaluate(t)[1] for t in np.linspace(0, move.duration, 2001)]
    assert max(rates) == pytest.approx(0.05, rel=1e-5)
    assert SetpointMove.rate_limited((0.0, 0.0, 0.0), 0.004, 0.0, 0.005, 0.05, 0.5) \
        .evaluate(0.0) == (0.004, 0.0, 0.0)  # a small change from rest is a step
    for v0, a0 in ((0.88, 0.0), (0.0, 5.5), (-0.5, 3.0)):
        fade = SetpointMove(0.0, 0.0, 0.0, 0.0, v0, a0, 0.5)
        excursion = max(abs(fade.evaluate(t)[0]) for t in np.linspace(0, 0.5, 2001))
        bound = 16 / 81 * abs(v0) * 0.5 + 0.01728 * abs(a0) * 0.25
        assert excursion <= bound + 1e-12
        if v0 == 0.0 or a0 == 0.0:  # one term alone reaches its bound
            assert excursion == pytest.approx(bound, rel=1e-4)


def test_a_move_from_a_moving_trajectory_keeps_the_filtered_acceleration():
    """Retargeting the filter on the move at t0 leaves x_r, x_r' and x_r'' unchanged."""
    desired = Harmonic(0.14, -0.14, 2 * np.pi)
    filt = FilteredTrajectory.start(desired, 10.0, 0.0, 0.01, 0.0)
    t0 = 0.83
    move = SetpointMove.rate_limited(desired.evaluate(t0), 0.05, t0, 0.005, 0.05, 0.5)
    x_r, x_r_dot, x_r_ddot = filt.evaluate(t0)
    taken = FilteredTrajectory.start(move, 10.0, t0, x_r, x_r_dot)
    assert taken.evaluate(t0) == pytest.approx((x_r, x_r_dot, x_r_ddot), abs=1e-12)
    abrupt = FilteredTrajectory.start(SetpointMove(desired.evaluate(t0)[0], 0.05, t0, 1.875),
                                      10.0, t0, x_r, x_r_dot)
    assert abs(abrupt.evaluate(t0)[2] - x_r_ddot) > 1.0  # what the fade is for
