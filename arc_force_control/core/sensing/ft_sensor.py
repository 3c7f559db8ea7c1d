"""
The force/torque sensor: what the controller makes of a wrench, and what the sim reports.

Frames (planar): the base frame of the robot; the sensor frame, fixed on link 2 with its x
axis turned by ``sensor_angle`` from the link, so its orientation in the base frame is

    psi(q) = q1 + q2 + sensor_angle,     F_base = R(psi) F_sensor,   R(a) = [[c, -s], [s, c]]

(the SCARA's forward kinematics gives link 2 the angle q1 + q2). A pure rotation maps forces;
the sensor's offset along the link would only matter for the torque about z, unused here.

Sign: the law wants the force the tool exerts on the surface (f_n < 0 while pushing). A
sensor between flange and tool, as ros2_control's force_torque_sensor_broadcaster publishes
it, reports the force on the sensor, which is the surface's reaction: the negative.

:class:`ForceFrontEnd` (controller): measured wrench -> bias removed (in the measurement's own
frame, where a sensor's bias lives) -> base frame -> sign -> optional low-pass.
:class:`SensorModel` (sim): the true base-frame force on the surface -> the configured frame
and sign -> bias -> seeded white noise.
"""

from __future__ import annotations

from collections import deque
from math import cos, exp, pi, sin
import random
from typing import NamedTuple, Sequence

from .lag import FirstOrderLag
from ..config.params import ForceSensorConfig, SensorConfig

__all__ = ['ForceFrontEnd', 'FrontEndState', 'SensorModel', 'quantize', 'rotate',
           'sensor_angle_in_base']


def rotate(v: Sequence[float], angle: float) -> tuple[float, float]:
    """R(angle) v for a planar vector."""
    c, s = cos(angle), sin(angle)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def sensor_angle_in_base(q: Sequence[float], sensor_angle: float) -> float:
    """psi(q) = q1 + q2 + sensor_angle: the sensor frame's orientation in the base frame."""
    return q[0] + q[1] + sensor_angle


class FrontEndState(NamedTuple):
    """The low-pass filter's two stages [N] (None before the first sample)."""

    stage1: tuple | None
    stage2: tuple | None


class ForceFrontEnd:
    """
    The controller's view of its force sensor; see the module docstring.

    Parameters
    ----------
    config : ForceSensorConfig
    sample_period : float [s]

    """

    def __init__(self, config: ForceSensorConfig, sample_period: float) -> None:
        self.config = config
        self.sample_period = sample_period
        self.bias = (0.0, 0.0)
        self.state = FrontEndState(None, None)
        # first-order stage y += a (u - y), a = 1 - exp(-2 pi fc T): exact for a held input
        self._alpha = 1.0 - exp(-2.0 * pi * config.force_filter_cutoff * sample_period)
        self._tare: list | None = None

    def reconfigure(self, config: ForceSensorConfig) -> None:
        """Use new settings from the next sample on; the bias and filter state are kept."""
        self.config = config
        self._alpha = 1.0 - exp(-2.0 * pi * config.force_filter_cutoff * self.sample_period)

    def surface_force(self, measured: Sequence[float], q: Sequence[float]) -> tuple:
        """Return the base-frame force the tool exerts on the surface, unfiltered [N]."""
        c = self.config
        f = (measured[0] - self.bias[0], measured[1] - self.bias[1])
        if c.wrench_frame == 'sensor':
            f = rotate(f, sensor_angle_in_base(q, c.sensor_angle))
        if c.wrench_sign == 'on_sensor':
            f = (-f[0], -f[1])
        return f

    def filtered(self, force: Sequence[float]) -> tuple[tuple, FrontEndState]:
        """Return the force after the low-pass, and the filter's next state (not kept)."""
        mode = self.config.force_filter
        if mode == 'off':
            return (force[0], force[1]), self.state
        a = self._alpha
        s1, s2 = self.state
        s1 = (force[0], force[1]) if s1 is None else \
            (s1[0] + a * (force[0] - s1[0]), s1[1] + a * (force[1] - s1[1]))
        if mode == 'first_order':
            return s1, FrontEndState(s1, None)
        s2 = s1 if s2 is None else (s2[0] + a * (s1[0] - s2[0]), s2[1] + a * (s1[1] - s2[1]))
        return s2, FrontEndState(s1, s2)

    def commit(self, state: FrontEndState) -> None:
        """Keep the filter state of an accepted sample."""
        self.state = state

    # ------------------------------------------------------------------ tare
    def start_tare(self) -> None:
        """Average the next ``tare_samples`` raw measurements into the bias."""
        self._tare = []

    @property
    def taring(self) -> bool:
        """Whether a tare is collecting samples."""
        return self._tare is not None

    def tare_sample(self, measured: Sequence[float]) -> bool:
        """Feed one raw measurement to a running tare; True once the bias is set."""
        if self._tare is None:
            return False
        self._tare.append((measured[0], measured[1]))
        if len(self._tare) < self.config.tare_samples:
            return False
        n = len(self._tare)
        self.bias = (sum(f[0] for f in self._tare) / n, sum(f[1] for f in self._tare) / n)
        self._tare = None
        self.state = FrontEndState(None, None)
        return True


class SensorModel:
    """
    The sim's force sensor; see the module docstring.

    Per sample, in order: the true base-frame force on the surface -> the sensor's
    first-order bandwidth (the continuous lag, :mod:`~arc_force_control.core.sensing.lag`) -> the
    configured frame and sign -> bias -> a delay of whole
    samples -> seeded white noise -> quantization. Deterministic: the noise comes from its own
    generator seeded by ``seed``, drawn once per sample in order, so a noisy run is
    reproducible bit for bit (offline and through ROS). Every stage is skipped when off, so
    the default sensor is exact.
    """

    def __init__(self, config: SensorConfig, sample_period: float = 0.002) -> None:
        self.config = config
        self._rng = random.Random(config.seed)
        # the sensor's bandwidth: the continuous first-order lag at the samples
        # (core/sensing/lag.py)
        self._lag = (FirstOrderLag(config.force_bandwidth, sample_period)
                     if config.force_bandwidth > 0.0 else None)
        self._lagged: tuple | None = None   # (y_{k-1}, x_{k-1}) of the lag
        self._delay: deque = deque(maxlen=config.force_delay_samples + 1)

    def measure(self, force_on_surface: Sequence[float], q: Sequence[float]) -> tuple:
        """
        Return the published force, from the true base-frame force on the surface.

        Any number of components (the SCARA's two, an arm's three); the sensor frame is the
        SCARA's planar one, so a force of another size must be published in the base frame.
        """
        c = self.config
        f = tuple(force_on_surface)
        if self._lag is not None:
            x = f
            if self._lagged is not None:  # the first sample: the sensor has settled
                f = self._lag.step(self._lagged[0], self._lagged[1], x)
            self._lagged = (f, x)
        if c.sensor_sign == 'on_sensor':
            f = tuple(-x for x in f)
        if c.sensor_frame == 'sensor':
            if len(f) != 2:
                raise ValueError("the sensor frame model is the planar SCARA's: publish an "
                                 "arm's force in the base frame")
            f = rotate(f, -sensor_angle_in_base(q, c.sensor_angle))
        f = tuple(x + b for x, b in zip(f, c.force_bias))
        if c.force_delay_samples:
            if not self._delay:  # before the run: the sensor read the first force
                self._delay.extend([f] * c.force_delay_samples)
            self._delay.append(f)
            f = self._delay[0]
        if c.force_noise > 0.0:
            g = self._rng.gauss
            f = tuple(x + g(0.0, c.force_noise) for x in f)
        if c.force_quantization > 0.0:
            f = tuple(quantize(x, c.force_quantization) for x in f)
        return f


def quantize(x: float, step: float) -> float:
    """Round x to the nearest multiple of ``step`` (a sensor's resolution)."""
    return round(x / step) * step
