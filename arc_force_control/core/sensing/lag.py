"""
A sensor's first-order lag, sampled: the continuous filter, not a recursion that leads it.

A sensor with bandwidth f_c filters its input continuously,

    dy/dt = (x - y) / tau,     tau = 1 / (2 pi f_c),

and is read at the samples t_k = k T. Its exact sampled response to an input that is linear
between samples (the first-order hold, exact for the ramps a force or a velocity makes over
2 ms) is, with e = exp(-T / tau),

    y_k = e y_{k-1} + (1 - e) x_{k-1} + (1 - tau (1 - e) / T) (x_k - x_{k-1})

(integrate the linear input against the impulse response exp(-s / tau) / tau over the
sample). On a ramp it lags by tau, as the continuous sensor does. The recursion
y_k = y_{k-1} + (1 - e) (x_k - y_{k-1}) is the exact response to an input that jumped to
x_k at t_{k-1} and lags by tau - T / 2 instead (0.18 instead of 0.80 ms at 200 Hz).
"""

from __future__ import annotations

from math import exp, pi
from typing import Sequence

__all__ = ['FirstOrderLag']


class FirstOrderLag:
    """
    The sampled first-order lag of the module docstring, on vectors.

    Parameters
    ----------
    cutoff : float [Hz]
        The bandwidth f_c (> 0).
    sample_period : float [s]

    """

    def __init__(self, cutoff: float, sample_period: float) -> None:
        tau = 1.0 / (2.0 * pi * cutoff)
        e = exp(-sample_period / tau)
        self._e, self._hold = e, 1.0 - tau * (1.0 - e) / sample_period

    def step(self, y: Sequence[float], x_prev: Sequence[float], x: Sequence[float]) -> tuple:
        """Return y_k from y_{k-1} and the inputs x_{k-1}, x_k (one value per component)."""
        e, h = self._e, self._hold
        return tuple(e * a + (1.0 - e) * b + h * (c - b) for a, b, c in zip(y, x_prev, x))
