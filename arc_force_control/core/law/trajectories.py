"""
Desired trajectories and the filtered desired trajectories with initialization (57).

Section IV: r_pd(t) = 0.14 (1 - cos 2 pi t), f_nd(t) = -40 + 20 cos 2 pi t. Each filtered
trajectory x_r (r_pr, f_nr) comes from a critically damped second-order system of corner
frequency omega acting on the error (docs/design.md, section 2)::

    x_r = x_d + delta,   delta'' + 2 omega delta' + omega^2 delta = 0
    delta(tau) = (delta_0 + (delta_0' + omega delta_0) tau) exp(-omega tau),  tau = t - t_0

started from x_r(t_0), x_r'(t_0) chosen by Lemma 4, Eq. (57). So x_r = x_d exactly when the
initial values agree, and x_r -> x_d with no overshoot beyond that of delta's single crossing.
"""

from __future__ import annotations

from math import cos, exp, pi, sin
from typing import NamedTuple

from ..config.params import ControllerConfig

__all__ = ['Harmonic', 'SetpointMove', 'FilteredTrajectory',
           'desired_motion', 'desired_force']


class Harmonic(NamedTuple):
    """
    x_d(t) = offset + amplitude cos(omega (t - origin) + phase); origin: when the task began.

    The desired force and motion of Section IV (phase 0), and one axis of an arm's circle: a
    circle of radius R at speed v = R omega through its start point is (R sin, R (1 - cos)),
    i.e. Harmonic(0, R, omega, -pi/2) and Harmonic(R, -R, omega, 0).
    """

    offset: float
    amplitude: float
    omega: float
    phase: float = 0.0
    origin: float = 0.0

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """x_d, dx_d/dt, d2x_d/dt2 at time t [s]."""
        w = self.omega
        arg = w * (t - self.origin) + self.phase
        c, s = cos(arg), sin(arg)
        return (self.offset + self.amplitude * c, -self.amplitude * w * s,
                -self.amplitude * w * w * c)

    def shifted(self, origin: float) -> 'Harmonic':
        """Return the same trajectory, begun at ``origin``."""
        return self._replace(origin=origin)


class SetpointMove(NamedTuple):
    """
    A move from ``start`` to ``target`` over ``duration`` starting at t0, then held.

    Minimum jerk: start + (target - start) (10 s^3 - 15 s^4 + 6 s^5), s = (t - t0) / T, so
    its rate and acceleration are zero at both ends (the peak rate is 15/8 of the average).
    A duration of 0 is a step to the target.

    The trajectory it replaces may have been moving at t0 with rate ``start_rate`` and
    acceleration ``start_accel``. A fade term carries them on and brings them to zero over
    ``fade`` seconds: the quintic b with b(0) = 0, b' (0) = start_rate, b''(0) = start_accel
    and b = b' = b'' = 0 at t0 + fade. So the desired trajectory keeps its rate and
    acceleration through the change, and the filtered x_r (x_r = x_d + delta passes x_d'' on)
    does not jump in acceleration: the torque does not jump. The fade's excursion is at most
    (16/81) |start_rate| fade + 0.01728 |start_accel| fade^2 (the two terms' peaks).
    """

    start: float
    target: float
    t0: float
    duration: float
    start_rate: float = 0.0
    start_accel: float = 0.0
    fade: float = 0.0

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """x_d, dx_d/dt, d2x_d/dt2 at time t [s]."""
        x, xd, xdd = self._move(t)
        tau = t - self.t0
        Tb = self.fade
        if 0.0 <= tau < Tb:
            v0, a0 = self.start_rate, self.start_accel
            c3 = -(12.0 * v0 + 3.0 * a0 * Tb) / (2.0 * Tb ** 2)
            c4 = (16.0 * v0 + 3.0 * a0 * Tb) / (2.0 * Tb ** 3)
            c5 = -(6.0 * v0 + a0 * Tb) / (2.0 * Tb ** 4)
            x += tau * (v0 + tau * (0.5 * a0 + tau * (c3 + tau * (c4 + tau * c5))))
            xd += v0 + tau * (a0 + tau * (3.0 * c3 + tau * (4.0 * c4 + tau * 5.0 * c5)))
            xdd += a0 + tau * (6.0 * c3 + tau * (12.0 * c4 + tau * 20.0 * c5))
        return (x, xd, xdd)

    def _move(self, t: float) -> tuple[float, float, float]:
        T = self.duration
        if T <= 0.0 or t >= self.t0 + T:
            return (self.target, 0.0, 0.0)
        s = max(0.0, (t - self.t0) / T)
        d = self.target - self.start
        return (self.start + d * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
                d / T * 30.0 * s * s * (1.0 - s) * (1.0 - s),
                d / (T * T) * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s))

    def shifted(self, origin: float) -> 'SetpointMove':
        """Return this move unchanged: it is already placed in time."""
        return self

    @classmethod
    def rate_limited(cls, current: tuple[float, float, float], target: float, t0: float,
                     step: float, speed: float, fade: float) -> 'SetpointMove':
        """
        Leave ``current`` (x_d, x_d', x_d'' of the replaced trajectory at t0) for ``target``.

        A step if |target - x_d| <= step, else a move whose peak rate is ``speed``; the
        replaced trajectory's rate and acceleration fade out over ``fade`` seconds.
        """
        start, rate, accel = current
        d = abs(target - start)
        moving = rate != 0.0 or accel != 0.0
        return cls(start, target, t0, 0.0 if d <= step else 15.0 / 8.0 * d / speed,
                   rate if moving else 0.0, accel if moving else 0.0, fade if moving else 0.0)


def desired_motion(config: ControllerConfig) -> Harmonic:
    """r_pd(t) = a (1 - cos 2 pi f t) [m]."""
    a = config.r_pd_amplitude
    return Harmonic(a, -a, 2.0 * pi * config.r_pd_frequency)


def desired_force(config: ControllerConfig) -> Harmonic:
    """f_nd(t) = f0 + a cos 2 pi f t [N]."""
    return Harmonic(config.f_nd_offset, config.f_nd_amplitude, 2.0 * pi * config.f_nd_frequency)


class FilteredTrajectory(NamedTuple):
    """x_r = x_d + delta with delta critically damped, started at t0 (closed form, exact)."""

    desired: Harmonic
    omega: float
    t0: float
    delta0: float
    delta_dot0: float

    @classmethod
    def start(cls, desired: Harmonic, omega: float, t0: float, x_r0: float,
              x_r_dot0: float) -> 'FilteredTrajectory':
        """Start so that x_r(t0) = x_r0 and dx_r/dt(t0) = x_r_dot0 (the choice of Eq. 57)."""
        x_d, x_d_dot, _ = desired.evaluate(t0)
        return cls(desired, omega, t0, x_r0 - x_d, x_r_dot0 - x_d_dot)

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """x_r, dx_r/dt, d2x_r/dt2 at time t >= t0."""
        return self.evaluate_with_desired(t)[:3]

    def evaluate_with_desired(self, t: float) -> tuple[float, float, float, float]:
        """x_r, dx_r/dt, d2x_r/dt2 and x_d at time t >= t0."""
        w = self.omega
        tau = t - self.t0
        e = exp(-w * tau)
        b = self.delta_dot0 + w * self.delta0
        d0 = (self.delta0 + b * tau) * e
        d1 = (self.delta_dot0 - w * b * tau) * e
        d2 = (-w * (b + self.delta_dot0) + w * w * b * tau) * e
        x, xd, xdd = self.desired.evaluate(t)
        return (x + d0, xd + d1, xdd + d2, x)
