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

from .params import ControllerConfig

__all__ = ['CosineTrajectory', 'FilteredTrajectory', 'desired_motion', 'desired_force']


class CosineTrajectory(NamedTuple):
    """x_d(t) = offset + amplitude cos(omega t)."""

    offset: float
    amplitude: float
    omega: float

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """x_d, dx_d/dt, d2x_d/dt2 at time t [s]."""
        w = self.omega
        c, s = cos(w * t), sin(w * t)
        return (self.offset + self.amplitude * c, -self.amplitude * w * s,
                -self.amplitude * w * w * c)


def desired_motion(config: ControllerConfig) -> CosineTrajectory:
    """r_pd(t) = a (1 - cos 2 pi f t) [m]."""
    a = config.r_pd_amplitude
    return CosineTrajectory(a, -a, 2.0 * pi * config.r_pd_frequency)


def desired_force(config: ControllerConfig) -> CosineTrajectory:
    """f_nd(t) = f0 + a cos 2 pi f t [N]."""
    return CosineTrajectory(config.f_nd_offset, config.f_nd_amplitude,
                            2.0 * pi * config.f_nd_frequency)


class FilteredTrajectory(NamedTuple):
    """x_r = x_d + delta with delta critically damped, started at t0 (closed form, exact)."""

    desired: CosineTrajectory
    omega: float
    t0: float
    delta0: float
    delta_dot0: float

    @classmethod
    def start(cls, desired: CosineTrajectory, omega: float, t0: float, x_r0: float,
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
