"""The path on the surface: its closed form against an independent convolution, its bounds."""

from arc_force_control.core.law.trajectories import SetpointMove
from arc_force_control.core.models.surface_path import blend_time, corner_cut, PathRow, SurfacePath
import numpy as np
import pytest

SQUARE = [(0.05, 0.0), (0.05, 0.05), (0.0, 0.05), (0.0, 0.0)]


def polyline(path, t):
    """p_lin(t): the constant-speed polyline, computed from the waypoints alone."""
    w = path.waypoints
    s = path.speed * (t - path.times[0])   # arc length travelled
    if s <= 0.0:
        return w[0].copy()
    for a, b in zip(w[:-1], w[1:]):
        d = np.linalg.norm(b - a)
        if s <= d:
            return a + (b - a) * s / d
        s -= d
    return w[-1].copy()


def convolved(path, t, n=4001):
    """p_d(t) by numerical quadrature of K * p_lin (the module's definition)."""
    h = path.h
    u = np.linspace(-h, h, n)
    s = (u + h) / (2 * h)
    k = 30 * s ** 2 * (1 - s) ** 2 / (2 * h)
    vals = np.array([polyline(path, t - x) for x in u])
    return np.trapezoid(k[:, None] * vals, u, axis=0)


def test_the_closed_form_is_the_average_of_the_polyline():
    path = SurfacePath((0.0, 0.0), SQUARE, 1.0, 0.05, 0.2)
    for t in np.linspace(0.7, path.end_time + 0.3, 37):
        assert np.allclose(path.evaluate(float(t))[0], convolved(path, float(t)), atol=1e-8)


def test_rate_and_acceleration_are_the_derivatives():
    path = SurfacePath((0.01, -0.02), SQUARE + [(0.03, 0.01)], 0.5, 0.08, 0.1)
    dt = 1e-6
    for t in np.linspace(0.4, path.end_time + 0.1, 53):
        t = float(t)
        lo, mid, hi = (path.evaluate(t - dt), path.evaluate(t), path.evaluate(t + dt))
        assert np.allclose((hi[0] - lo[0]) / (2 * dt), mid[1], atol=1e-7)
        assert np.allclose((hi[1] - lo[1]) / (2 * dt), mid[2], atol=1e-5)


def test_continuous_through_every_segment_boundary():
    path = SurfacePath((0.0, 0.0), SQUARE, 0.0, 0.05, 0.15)
    for c in list(path.times) + [c + s * path.h for c in path.times for s in (-1, 1)]:
        a, b = path.evaluate(float(c) - 1e-9), path.evaluate(float(c) + 1e-9)
        assert np.allclose(a, b, atol=1e-6)


def test_starts_and_ends_at_rest_and_runs_at_speed():
    v, a_max = 0.05, 0.5
    h = blend_time(v, a_max)
    path = SurfacePath((0.0, 0.0), [(0.2, 0.0)], 2.0, v, h)
    start, end = path.evaluate(2.0), path.evaluate(path.end_time)
    assert np.allclose(start[0], (0, 0)) and np.allclose(start[1:], 0.0)
    assert np.allclose(end[0], (0.2, 0.0)) and np.allclose(end[1:], 0.0, atol=1e-12)
    assert path.evaluate(2.0 + 2.0)[1][0] == pytest.approx(v)
    assert path.evaluate(2.0 - 1e-3)[0] == pytest.approx((0.0, 0.0), abs=1e-15)     # mid-segment
    ts = np.linspace(2.0, 2.0 + 2 * h, 2001)
    peak = max(abs(path.evaluate(float(t))[2][0]) for t in ts)
    assert peak == pytest.approx(a_max, rel=1e-4)


def test_a_reversal_is_cut_by_at_most_corner_cut_and_stays_in_the_hull():
    v, h = 0.1, 0.2
    path = SurfacePath((0.0, 0.0), [(0.1, 0.0), (0.0, 0.0)], 0.0, v, h)
    tip = path.evaluate(float(path.times[1]))[0][0]
    assert 0.1 - tip == pytest.approx(corner_cut(v, h), rel=1e-9)
    square = SurfacePath((0.0, 0.0), SQUARE, 0.0, 0.05, 0.3)
    pts = np.array([square.evaluate(float(t))[0]
                    for t in np.linspace(-1, square.end_time + 1, 500)])
    assert pts.min() >= -1e-12 and pts.max() <= 0.05 + 1e-12


def test_no_blend_follows_the_polyline():
    path = SurfacePath((0.0, 0.0), SQUARE, 0.0, 0.05, 0.0)
    for t in np.linspace(-0.5, path.end_time + 0.5, 41):
        assert np.allclose(path.evaluate(float(t))[0], polyline(path, float(t)), atol=1e-12)


def test_a_row_with_a_fade_keeps_the_replaced_rate_and_acceleration():
    path = SurfacePath((0.0, 0.0), [(0.1, 0.0)], 1.0, 0.05, 0.1)
    fade = SetpointMove(0.0, 0.0, 1.0, 0.0, 0.03, -0.2, 0.5)
    x, xd, xdd = PathRow(path, 0, fade).evaluate(1.0)
    assert (x, xd, xdd) == pytest.approx((0.0, 0.03, -0.2))
    assert PathRow(path, 0, fade).evaluate(1.6) == pytest.approx(PathRow(path, 0).evaluate(1.6))


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match='speed'):
        SurfacePath((0, 0), SQUARE, 0.0, 0.0, 0.1)
    with pytest.raises(ValueError, match='blend'):
        SurfacePath((0, 0), SQUARE, 0.0, 0.1, -1.0)
