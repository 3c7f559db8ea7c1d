"""
The safety layer between the law and the robot: torque limits, watchdog, contact loss.

Pure logic (no ROS) so it can be tested alone; the controller node feeds it and publishes
what it decides.

* Torque limits: each joint's command is saturated to +-limit and the saturated samples are
  counted.
* Watchdog: when no new joint state or wrench has come for ``timeout_samples`` samples the
  command becomes the safe command (zero torque, or the last command held) and the trip is
  reported once; when fresh inputs return the law restarts by (57) from the measured state,
  so no stale filter or integrator state makes a jump.
* Contact loss (f_n >= 0): reported; the policy is to freeze adaptation while contact is lost
  (the contact model (3) the estimates rest on does not hold then) and to restart by (57)
  when contact returns. The law keeps running, which pushes the tool back to the surface.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Sequence

__all__ = ['SafetyLayer', 'SafetyCounters', 'finite']


def finite(values: Sequence[float]) -> bool:
    """Return whether every value is a finite float."""
    return all(math.isfinite(v) for v in values)


@dataclass
class SafetyCounters:
    """What the safety layer has done so far in a run."""

    saturated: int = 0
    watchdog_trips: int = 0
    stale_samples: int = 0
    contact_lost_samples: int = 0
    contact_losses: int = 0
    non_finite_outputs: int = 0


@dataclass
class SafetyLayer:
    """
    Saturation, watchdog and contact-loss state of one controller.

    Parameters
    ----------
    torque_limits : (2,) [N m]
        Largest |torque| per joint.
    timeout_samples : int
        Samples without a new input after which the watchdog trips.
    safe_command : str
        'zero' (zero torque) or 'hold' (the last command sent).

    """

    torque_limits: Sequence[float]
    timeout_samples: int = 5
    safe_command: str = 'zero'
    counters: SafetyCounters = field(default_factory=SafetyCounters)
    tripped: bool = False
    in_contact: bool = True
    last_command: tuple = (0.0, 0.0)
    _since_input: int = 0

    def saturate(self, tau: Sequence[float]) -> tuple[tuple[float, float], bool]:
        """Clip each joint torque to its limit; returns (torque, whether any was clipped)."""
        out, clipped = [], False
        for v, lim in zip(tau, self.torque_limits):
            if v > lim:
                v, clipped = lim, True
            elif v < -lim:
                v, clipped = -lim, True
            out.append(float(v))
        if clipped:
            self.counters.saturated += 1
        self.last_command = (out[0], out[1])
        return self.last_command, clipped

    def safe(self) -> tuple[float, float]:
        """Return the command to send while inputs are stale or the law's output unusable."""
        if self.safe_command == 'hold':
            return self.last_command
        return (0.0, 0.0)

    def input_tick(self, fresh: bool) -> str:
        """
        Advance the watchdog by one sample; ``fresh`` says whether a new input came.

        Returns 'ok', 'trip' (just tripped), 'stale' (still tripped) or 'recover' (fresh
        inputs after a trip: restart the law by (57)).
        """
        if fresh:
            self._since_input = 0
            if self.tripped:
                self.tripped = False
                return 'recover'
            return 'ok'
        self._since_input += 1
        if self._since_input >= self.timeout_samples:
            self.counters.stale_samples += 1
            if not self.tripped:
                self.tripped = True
                self.counters.watchdog_trips += 1
                return 'trip'
            return 'stale'
        return 'ok'

    def contact(self, f_n: float) -> str:
        """Track contact from f_n [N]: 'ok', 'lost' (just lost), 'off', or 'regained'."""
        now = f_n < 0.0
        was = self.in_contact
        self.in_contact = now
        if not now:
            self.counters.contact_lost_samples += 1
        if was and not now:
            self.counters.contact_losses += 1
            return 'lost'
        if not was and now:
            return 'regained'
        return 'ok' if now else 'off'
