"""
Is the wrench what the law takes it for? Evidence that its sign or frame is wrong.

A law that reads the contact force with the wrong sign pushes harder the harder it pushes; one
that reads it in a frame turned by 90 degrees takes friction for the normal force. Either way
the push grows until something stops it, so the check has to latch within a few samples of
the first real contact, including on a stiff surface where the tool bounces and a run of
samples never builds up. Three accumulated tests, each a one-sided CUSUM

    S_k = max(0, S_{k-1} + x_k - k_a)          (trip when S_k >= h)

with the allowance k_a = ``wrong_sign_force`` (above the sensor's noise) and the threshold
h = ``wrong_sign_evidence`` [N], so that evidence adds up over the pushes of a bouncing tool
and drains at k_a per sample while there is none:

* **pull**, x = f_n: a unilateral surface cannot pull (f_n > 0). A wrench of the wrong sign,
  or turned by 180 degrees, reads every push as a pull.
* **friction cone**, x = |f_t| - ``friction_cone_ratio`` max(-f_n, 0): the surface exerts its
  normal force and a friction force at most mu |f_n| along it (Eq. 70), so the tangential
  component stays inside the cone. Only where |F| is at least twice the allowance: in free
  space an untared bias and the noise point anywhere. A frame turned by 90 degrees reads
  the push as a tangential force with (almost) no normal one. The default ratio 1 is above
  any friction coefficient the law allows and any pad a force-controlled tool uses; a frame
  wrong by less than about 45 degrees stays inside the cone, and then misreads the force by
  at most 1 / cos(45 deg) = 1.41 times.
* **the contact model's sign**, from Eq. (3): f_n = k_e (r_f - Phi_e) with k_e > 0, so
  df_n/dt = k_e (dr_f/dt - dPhi_e/dt) has the sign of dr_f/dt whenever the tool moves faster
  than the surface can, |dr_f/dt| > delta_e (9). Over a window of W samples, with
  Delta r_f = r_f(t_k) - r_f(t_{k-W}) beyond twice what the surface can move in that time,
  2 delta_e (t_k - t_{k-W}),
  x = -sign(Delta r_f) Delta f_n: negative (no evidence) when the force grows into the
  surface as the tool moves into it, positive when it does the opposite. Samples that do not
  qualify add only -k_a.

The measurements are the sensor's, bias removed and in the base frame, before the law's
low-pass; every sample that reaches the law (approach, contact, retract alike) advances the
tests. The check never looks at the law's output, so it cannot be talked out of a trip by
what the law does.
"""

from __future__ import annotations

from collections import deque
from math import copysign, sqrt
from typing import NamedTuple

from ..config.params import ControllerConfig, SafetyConfig

__all__ = ['WrenchCheck', 'WrenchEvidence', 'SIGN_WINDOW']

#: Samples spanned by the contact-model sign test's differences (20 ms at 500 Hz).
SIGN_WINDOW = 10


class WrenchEvidence(NamedTuple):
    """The three CUSUM sums [N]: pull, friction cone, contact-model sign."""

    pull: float
    cone: float
    sign: float


class WrenchCheck:
    """
    The accumulated wrong-sign / wrong-frame tests of the module docstring.

    Parameters
    ----------
    safety : SafetyConfig
        ``wrong_sign_force`` (allowance), ``wrong_sign_evidence`` (threshold),
        ``friction_cone_ratio``.
    config : ControllerConfig or ArmControllerConfig
        ``delta_e`` (the bound on |dPhi_e/dt|) and ``sample_period``.

    """

    def __init__(self, safety: SafetyConfig, config: ControllerConfig) -> None:
        self.configure(safety, config)
        self.evidence = WrenchEvidence(0.0, 0.0, 0.0)
        self._window: deque = deque(maxlen=SIGN_WINDOW + 1)

    def configure(self, safety: SafetyConfig, config: ControllerConfig) -> None:
        """Use new thresholds from the next sample on (the sums are kept)."""
        self.allowance = safety.wrong_sign_force
        self.threshold = safety.wrong_sign_evidence
        self.cone_ratio = safety.friction_cone_ratio
        self.delta_e = config.delta_e  # the surface moves at most delta_e dt in dt

    def reset(self) -> None:
        """Forget all evidence (a new activation)."""
        self.evidence = WrenchEvidence(0.0, 0.0, 0.0)
        self._window.clear()

    def update(self, f_n: float, force_xy: tuple, r_f: float, t: float) -> str:
        """
        Add one sample; return why the wrench is wrong ('' while it may be right).

        Parameters
        ----------
        f_n : float [N]
            Normal component of ``force_xy`` (negative while pushing).
        force_xy : (2,) or (3,) [N]
            The base-frame force the tool exerts on the surface, as measured.
        r_f : float [m]
            The tool's normal coordinate (Eq. 69) at this sample.
        t : float [s]
            The sample's time.

        """
        k = self.allowance
        s = self.evidence
        pull = max(0.0, s.pull + f_n - k)
        square = force_xy[0] ** 2 + force_xy[1] ** 2
        if len(force_xy) == 3:   # an arm's force in space
            square += force_xy[2] ** 2
        tangential = sqrt(max(0.0, square - f_n * f_n))
        excess = tangential - self.cone_ratio * max(-f_n, 0.0) if square >= 4.0 * k * k else 0.0
        cone = max(0.0, s.cone + excess - k)
        window = self._window
        window.append((t, r_f, f_n))
        x = 0.0
        if len(window) == window.maxlen:
            t0, r0, f0 = window[0]
            travel = r_f - r0
            if abs(travel) > 2.0 * self.delta_e * (t - t0):
                x = -copysign(1.0, travel) * (f_n - f0)
        sign = max(0.0, s.sign + x - k)
        self.evidence = WrenchEvidence(pull, cone, sign)
        h = self.threshold
        if pull >= h:
            return (f'the measured normal force pulls (f_n = {f_n:.4g} N; the pull accumulated '
                    f'over the allowance {k:g} N reached {pull:.4g} N), which the surface '
                    'cannot do')
        if cone >= h:
            return (f'the measured force lies outside the friction cone (|f_t| = '
                    f'{tangential:.4g} N against f_n = {f_n:.4g} N, ratio limit '
                    f'{self.cone_ratio:g}; accumulated {cone:.4g} N)')
        if sign >= h:
            return ('the measured normal force falls as the tool moves into the surface and '
                    f'grows as it leaves, against Eq. (3) with k_e > 0 (accumulated {sign:.4g} '
                    'N)')
        return ''
