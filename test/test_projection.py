"""Projections: the discontinuous clip and the continuous projection (60) with property (62)."""

from arc_force_control.core.law.projection import (clip, clip_vector, continuous_projection,
                                                   outer_bounds)
import numpy as np

THETA_N, W, EPS = 0.0021, 1 / 0.0019, 0.05
THETA_MIN, THETA_MAX = 0.0002, 0.004


def proj(theta_hat, y):
    return continuous_projection(theta_hat, y, THETA_N, W, EPS)


def test_identity_inside_omega_prime_and_when_pointing_inward(rng):
    for _ in range(2000):
        y = rng.normal(scale=10.0)
        inside = rng.uniform(THETA_N - 1 / W, THETA_N + 1 / W)
        assert proj(inside, y) == y
        outside = THETA_N + np.sign(rng.normal()) * rng.uniform(1 / W, 2 / W)
        if (outside - THETA_N) * y <= 0:
            assert proj(outside, y) == y


def test_property_62_ii_theta_tilde_times_l_theta_nonnegative(rng):
    """
    theta_tilde l_theta >= 0 for every true theta in Omega_theta.

    l_theta = y - Proj(theta_hat, y) with y = -tau_f: the condition (59-ii) (67) rests on.
    """
    lo, hi = outer_bounds(THETA_N, W, EPS)
    for _ in range(5000):
        theta_hat = rng.uniform(lo - 1e-4, hi + 1e-4)
        theta = rng.uniform(THETA_MIN, THETA_MAX)
        y = rng.normal(scale=100.0)
        l_theta = y - proj(theta_hat, y)
        assert (theta_hat - theta) * l_theta >= -1e-18


def test_property_62_i_no_outward_rate_on_the_boundary_of_omega_second(rng):
    lo, hi = outer_bounds(THETA_N, W, EPS)
    for _ in range(1000):
        y = rng.normal(scale=100.0)
        assert proj(hi, y) <= 1e-12 * abs(y)
        assert proj(lo, y) >= -1e-12 * abs(y)


def test_continuity_in_theta_hat(rng):
    edge = THETA_N + 1 / W
    for _ in range(200):
        y = abs(rng.normal(scale=10.0))
        assert abs(proj(edge * (1 + 1e-12), y) - proj(edge * (1 - 1e-12), y)) < 1e-6 * y


def test_adaptation_law_61_keeps_theta_hat_in_omega_second(rng):
    """Integrate theta_hat' = sigma Proj(theta_hat, y(t)) with a hostile random y(t)."""
    lo, hi = outer_bounds(THETA_N, W, EPS)
    dt, sigma = 1e-4, 1e-5
    for _ in range(20):
        theta = rng.uniform(THETA_MIN, THETA_MAX)
        push = rng.normal(scale=1e4)
        for _ in range(5000):
            theta += dt * sigma * proj(theta, push + rng.normal(scale=1e3))
            assert lo - 1e-9 <= theta <= hi + 1e-9


def test_clip():
    assert clip(5.0, 0.0, 1.0) == 1.0 and clip(-1.0, 0.0, 1.0) == 0.0
    assert clip(0.5, 0.0, 1.0) == 0.5
    assert clip_vector((0.0, 2.0, 7.0), (1, 1, 1), (5, 5, 5)) == (1, 2.0, 5)


def test_outer_bounds_and_theta_tilde_max(controller_config):
    lo, hi = outer_bounds(THETA_N, W, EPS)
    assert np.isclose(lo, 0.0021 - 1.05 * 0.0019) and np.isclose(hi, 0.0021 + 1.05 * 0.0019)
    # docs/design.md, section 3: 0.003895 = largest |theta_hat - theta| over Omega'' x Omega_theta
    assert np.isclose(controller_config.theta_tilde_max, 0.003895)
