"""
A path on the surface followed at a given speed: the arm's desired motion from a list of points.

The points w_1 .. w_m are plane coordinates (t1, t2) [m] of the law's plane; the path starts at
the desired point w_0 the law follows when it is taken. Along the polyline w_0, w_1, .., w_m
at constant speed v, the point p_lin(t) is continuous but turns and starts with velocity
jumps. The desired point is its average over a window of +- h in time,

    p_d(t) = integral K(u) p_lin(t - u) du,      K(u) = 30 s^2 (1 - s)^2 / (2 h),
                                                  s = (u + h) / (2 h),  |u| <= h,

K the derivative of the minimum-jerk step (a probability density, zero with its slope at
+- h). Each segment k (displacement D_k, duration T_k = |D_k| / v, from c_(k-1) to c_k)
contributes D_k (Psi(t - c_(k-1)) - Psi(t - c_k)) / T_k, Psi the twice integrated K, so
p_d and its first three derivatives are closed-form and continuous: the speed rises from
rest to v in 2 h at a peak acceleration of (15 / 16) v / h, turns blend over 2 h (a
reversal at most twice that acceleration), and the path ends at rest on w_m.

Being an average of points of the polyline within +- h, p_d stays in the convex hull of the
waypoints it spans: on the plane by construction (the plane coordinates have no normal part),
and cutting each corner by at most 5 v h / 16 (:func:`corner_cut`). The acceleration bound gives
h = 15 v / (16 a_max) (:func:`blend_time`).
"""

from __future__ import annotations

import bisect
import math
from typing import NamedTuple, Sequence

import numpy as np

__all__ = ['SurfacePath', 'PathRow', 'blend_time', 'corner_cut']


def blend_time(speed: float, acceleration: float) -> float:
    """Return h [s]: the half window whose start from rest peaks at ``acceleration``."""
    return 15.0 * speed / (16.0 * acceleration)


def corner_cut(speed: float, h: float) -> float:
    """Return the most the path cuts a corner by [m] (a reversal: 5 v h / 16)."""
    # at a reversal at time c, p_d(c) = v (integral |u| K(u) du) = 5 v h / 16 short of the tip
    return 5.0 / 16.0 * speed * h


def _phi(x: float, h: float) -> tuple[float, float, float]:
    """Return Psi, Phi, K at x: the kernel's twice and once integrated values and itself."""
    if x <= -h:
        return 0.0, 0.0, 0.0
    if x >= h:
        return x, 1.0, 0.0
    w = 2.0 * h
    s = (x + h) / w
    s2 = s * s
    s3 = s2 * s
    psi = w * s2 * s2 * (2.5 - 3.0 * s + s2)        # 2h (5/2 s^4 - 3 s^5 + s^6)
    phi = s3 * (10.0 - 15.0 * s + 6.0 * s2)         # the minimum-jerk step
    k = 30.0 * s2 * (1.0 - s) * (1.0 - s) / w
    return psi, phi, k


class SurfacePath:
    """
    The smoothed polyline of the module docstring, begun at time ``t0`` from ``start``.

    Parameters
    ----------
    start : (2,)
        w_0, the desired point (t1, t2) [m] when the path is taken.
    points : (m, 2)
        w_1 .. w_m [m]. Consecutive points closer than 1 um are one.
    t0 : float
        The time [s] p_d leaves w_0 (the polyline leaves it h later).
    speed : float
        v [m/s] along the polyline.
    h : float
        The half window of the average [s] (:func:`blend_time`); 0 follows the polyline.

    """

    def __init__(self, start: Sequence[float], points, t0: float, speed: float,
                 h: float) -> None:
        if not speed > 0.0:
            raise ValueError(f'the path speed must be > 0, not {speed!r}')
        if not h >= 0.0:
            raise ValueError(f'the blend half window must be >= 0, not {h!r}')
        way = [np.asarray(start, dtype=float)]
        for p in np.asarray(points, dtype=float).reshape(-1, 2):
            if np.linalg.norm(p - way[-1]) > 1e-6:
                way.append(p)
        self.waypoints = np.array(way)
        self.speed, self.h, self.t0 = float(speed), float(h), float(t0)
        seg = np.diff(self.waypoints, axis=0)
        self.lengths = np.linalg.norm(seg, axis=1)
        durations = self.lengths / self.speed
        self.times = self.t0 + self.h + np.concatenate(([0.0], np.cumsum(durations)))  # c_0 .. c_m
        self.rates = seg / durations[:, None] if len(seg) else np.zeros((0, 2))  # D_k / T_k
        self._memo = (None, None)

    @property
    def length(self) -> float:
        """Return the polyline's length [m]."""
        return float(self.lengths.sum())

    @property
    def end_time(self) -> float:
        """Return the time [s] from which p_d rests at the last point."""
        return float(self.times[-1]) + self.h

    def evaluate(self, t: float) -> np.ndarray:
        """Return (3, 2): p_d, dp_d/dt, d2p_d/dt2 at t [s] ((t1, t2) columns)."""
        if self._memo[0] == t:
            return self._memo[1]
        out = np.zeros((3, 2))
        out[0] = self.waypoints[0]
        h, c = self.h, self.times
        if h == 0.0:
            out[0] = self._linear(t)
            k = bisect.bisect_right(c, t) - 1
            if 0 <= k < len(self.rates) and t < c[-1]:
                out[1] = self.rates[k]
        else:
            # segments wholly past (c_k <= t - h) contribute D_k; future ones nothing
            first = bisect.bisect_right(c, t - h) - 1
            done = max(first, 0)
            out[0] = self.waypoints[done]
            last = min(bisect.bisect_left(c, t + h), len(c) - 1)
            for k in range(max(done, 0), last):   # segment k: from c_k to c_(k+1)
                a = _phi(t - c[k], h)
                b = _phi(t - c[k + 1], h)
                r = self.rates[k]
                out[0] += r * (a[0] - b[0])
                out[1] += r * (a[1] - b[1])
                out[2] += r * (a[2] - b[2])
        self._memo = (t, out)
        return out

    def _linear(self, t: float) -> np.ndarray:
        c = self.times
        if t <= c[0]:
            return self.waypoints[0].copy()
        if t >= c[-1]:
            return self.waypoints[-1].copy()
        k = bisect.bisect_right(c, t) - 1
        return self.waypoints[k] + self.rates[k] * (t - c[k])

    def samples(self, step: float) -> np.ndarray:
        """Return p_d at most ``step`` metres apart (at most v dt: p_d's speed is <= v)."""
        count = max(2, int(math.ceil((self.end_time - self.t0) * self.speed / step)) + 1)
        ts = np.linspace(self.t0, self.end_time, count)
        return np.array([self.evaluate(float(t))[0] for t in ts])


class PathRow(NamedTuple):
    """
    One task row of a :class:`SurfacePath` plus a fade: a desired trajectory of the law.

    ``axis`` 0 or 1 (t1, t2). ``fade`` (a :class:`~.trajectories.SetpointMove` to 0 with
    the replaced trajectory's rate and acceleration) carries those on and out, so x_d keeps
    its rate and acceleration when the path is taken.
    """

    path: SurfacePath
    axis: int
    fade: object = None

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """x_d, dx_d/dt, d2x_d/dt2 at time t [s]."""
        v = self.path.evaluate(t)[:, self.axis]
        if self.fade is None:
            return (float(v[0]), float(v[1]), float(v[2]))
        f = self.fade.evaluate(t)
        return (float(v[0]) + f[0], float(v[1]) + f[1], float(v[2]) + f[2])

    def shifted(self, origin: float) -> 'PathRow':
        """Return this row unchanged: it is already placed in time."""
        return self
