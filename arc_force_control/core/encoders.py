"""
The sim's joint encoders: what a robot driver publishes as joint positions and velocities.

Positions are rounded to the encoder resolution ``joint_quantization`` [rad]. The velocity is
either the true one (``velocity_source: measured``, a tachometer or a driver's observer) or,
as many drivers do, the backward difference of the published positions low-passed by a
first-order filter at ``velocity_cutoff`` [Hz]:

    v_raw,k = (q_k - q_{k-1}) / T,     v_k = v_{k-1} + a (v_raw,k - v_{k-1}),
    a = 1 - exp(-2 pi f_c T)

which lags the true velocity by about 1 / (2 pi f_c) + T / 2 and turns one count of
quantization into a velocity step of a q_res / T. With the defaults the measurement is exact.
"""

from __future__ import annotations

from math import exp, pi
from typing import Sequence

from .ft_sensor import quantize
from .params import SensorConfig

__all__ = ['EncoderModel']


class EncoderModel:
    """
    Joint positions and velocities as published, from the plant's true ones.

    Call :meth:`measure` once per sample, in order (the differentiator has state).
    """

    def __init__(self, config: SensorConfig, sample_period: float) -> None:
        self.config = config
        self.T = sample_period
        self._a = 1.0 - exp(-2.0 * pi * config.velocity_cutoff * sample_period)
        self._q_prev: tuple | None = None
        self._v: tuple | None = None

    @property
    def exact(self) -> bool:
        """Whether the published joint state is the true one."""
        c = self.config
        return c.joint_quantization == 0.0 and c.velocity_source == 'measured'

    def measure(self, q: Sequence[float], qd: Sequence[float]) -> tuple[tuple, tuple]:
        """Return the published (q [rad], qd [rad/s]) of this sample."""
        c = self.config
        if self.exact:
            return q, qd
        if c.joint_quantization > 0.0:
            q = (quantize(q[0], c.joint_quantization), quantize(q[1], c.joint_quantization))
        else:
            q = (q[0], q[1])
        if c.velocity_source == 'differentiated':
            if self._q_prev is None:  # the driver starts with the arm at its true velocity
                v = (qd[0], qd[1])
            else:
                raw = ((q[0] - self._q_prev[0]) / self.T, (q[1] - self._q_prev[1]) / self.T)
                a, p = self._a, self._v
                v = (p[0] + a * (raw[0] - p[0]), p[1] + a * (raw[1] - p[1]))
            self._q_prev, self._v = q, v
            qd = v
        return q, qd
