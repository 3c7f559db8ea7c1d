"""
The sim's joint encoders: what a robot driver publishes as joint positions and velocities.

Positions are rounded to the encoder resolution ``joint_quantization`` [rad]. The velocity is
either the true one (``velocity_source: measured``, a tachometer or a driver's observer) or,
as many drivers do, the backward difference of the published positions low-passed by a
first-order filter at ``velocity_cutoff`` [Hz]:

    v_raw,k = (q_k - q_{k-1}) / T,     v = the first-order lag of v_raw at f_c

The difference is the mean velocity over the last sample, the true one T / 2 before; the
filter is the continuous lag of :mod:`~arc_force_control.core.sensing.lag` on it. So the published
velocity lags the true one by 1 / (2 pi f_c) + T / 2, and one count of quantization becomes
a velocity step of q_res / T through the filter. With the defaults the measurement is
exact.
"""

from __future__ import annotations

from typing import Sequence

from .ft_sensor import quantize
from .lag import FirstOrderLag
from ..config.params import SensorConfig

__all__ = ['EncoderModel']


class EncoderModel:
    """
    Joint positions and velocities as published, from the plant's true ones.

    Call :meth:`measure` once per sample, in order (the differentiator has state).
    """

    def __init__(self, config: SensorConfig, sample_period: float) -> None:
        self.config = config
        self.T = sample_period
        self._lag = FirstOrderLag(config.velocity_cutoff, sample_period)
        self._q_prev: tuple | None = None
        self._v: tuple | None = None
        self._raw: tuple | None = None   # the last backward difference, the filter's input

    @property
    def exact(self) -> bool:
        """Whether the published joint state is the true one."""
        c = self.config
        return c.joint_quantization == 0.0 and c.velocity_source == 'measured'

    def measure(self, q: Sequence[float], qd: Sequence[float]) -> tuple[tuple, tuple]:
        """Return the published (q [rad], qd [rad/s]) of this sample (any number of joints)."""
        c = self.config
        if self.exact:
            return q, qd
        if c.joint_quantization > 0.0:
            q = tuple(quantize(x, c.joint_quantization) for x in q)
        else:
            q = tuple(q)
        if c.velocity_source == 'differentiated':
            if self._q_prev is None:  # the driver starts with the arm at its true velocity
                v = raw = tuple(qd)
            else:
                raw = tuple((a - b) / self.T for a, b in zip(q, self._q_prev))
                v = self._lag.step(self._v, self._raw, raw)
            self._q_prev, self._v, self._raw = q, v, raw
            qd = v
        return q, qd
