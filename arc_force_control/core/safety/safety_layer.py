"""
The safety layer's parts every guard uses: the output stage, the watchdog, contact, counters.

Pure logic (no ROS, no robot): :class:`SafetyLayer` saturates each joint torque to its limit
and calls a non-finite torque, or one beyond ``torque_fault_factor`` times its limit, a
fault; it also counts the samples without new inputs (the watchdog).
:class:`ContactMonitor` tells contact with hysteresis and a debounce: contact is lost after
``contact_debounce_samples`` samples with f_n >= ``contact_lost_force`` and regained after as
many with f_n <= ``contact_force``, so sensor noise near zero does not restart the law every
sample. :class:`SafetyCounters` is what the layer did in a run. The guard that puts them
together around the law is :class:`~arc_force_control.core.safety.guard.ArmGuard`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Sequence

__all__ = ['SafetyLayer', 'SafetyCounters', 'ContactMonitor', 'CEILING_FACTOR']

#: The force ceiling's default: this many times the largest |f_nd| the task asks for.
CEILING_FACTOR = 2.0


@dataclass
class SafetyCounters:
    """What the safety layer has done so far in a run."""

    samples: int = 0
    rejected_inputs: int = 0
    saturated: int = 0
    output_faults: int = 0
    watchdog_trips: int = 0
    stale_samples: int = 0
    contact_lost_samples: int = 0
    contact_losses: int = 0
    restarts: int = 0
    certificate_exceeded: int = 0
    stops: int = 0
    stop_samples: int = 0


class ContactMonitor:
    """
    Contact state with hysteresis in force and a debounce in samples.

    Starts in contact (Section IV starts pressing). :meth:`propose` computes the state after
    one more sample without changing anything; :meth:`accept` makes it current and counts.
    """

    def __init__(self, config, counters: SafetyCounters,
                 in_contact: bool = True) -> None:
        self.config = config
        self.counters = counters
        self.in_contact = in_contact
        self.run = 0

    def propose(self, f_n: float) -> tuple[bool, int, str]:
        """Return (in_contact, run, event) after a sample of f_n [N]; event: lost, regained, ''."""
        c = self.config
        if self.in_contact:
            run = self.run + 1 if f_n >= c.contact_lost_force else 0
        else:
            run = self.run + 1 if f_n <= c.contact_force else 0
        if run >= c.contact_debounce_samples:
            return (not self.in_contact, 0, 'lost' if self.in_contact else 'regained')
        return (self.in_contact, run, '')

    def accept(self, proposal: tuple[bool, int, str]) -> None:
        """Make a proposal of :meth:`propose` the current state."""
        self.in_contact, self.run, event = proposal
        if event == 'lost':
            self.counters.contact_losses += 1
        if not self.in_contact:
            self.counters.contact_lost_samples += 1

    def update(self, f_n: float) -> str:
        """Propose and accept in one call; returns the event."""
        proposal = self.propose(f_n)
        self.accept(proposal)
        return proposal[2]


@dataclass
class SafetyLayer:
    """
    Saturation, fault detection and watchdog of one controller.

    Parameters
    ----------
    torque_limits : (n,) [N m]
        Largest |torque| per joint (the SCARA's two, an arm's six or seven).
    timeout_samples : int
        Samples without a new input after which the watchdog trips.
    safe_command : str
        'zero' (zero torque) or 'hold' (the last command sent).
    fault_factor : float
        A torque beyond this many times its limit is a fault, like a non-finite one.

    """

    torque_limits: Sequence[float]
    timeout_samples: int = 5
    safe_command: str = 'zero'
    fault_factor: float = 3.0
    counters: SafetyCounters = field(default_factory=SafetyCounters)
    tripped: bool = False
    last_command: tuple = ()
    _since_input: int = 0

    def __post_init__(self) -> None:
        if not self.last_command:
            self.last_command = tuple(0.0 for _ in self.torque_limits)

    def fault(self, tau: Sequence[float]) -> str:
        """Return why ``tau`` must not be sent ('' if it may be, after saturation)."""
        for i, (v, lim) in enumerate(zip(tau, self.torque_limits)):
            if not math.isfinite(v):
                return f'non-finite torque tau{i + 1} = {v!r}'
            if abs(v) > self.fault_factor * lim:
                return (f'torque tau{i + 1} = {v:.6g} N m is beyond {self.fault_factor:g} x '
                        f'its limit {lim:g}')
        return ''

    def saturate(self, tau: Sequence[float], checked: bool = False
                 ) -> tuple[tuple[float, float], bool]:
        """
        Clip each joint torque to its limit; returns (torque, whether any was clipped).

        A fault (see :meth:`fault`) gives the safe command instead, counted as an output
        fault, and is reported as clipped; ``checked``: the caller already ruled one out.
        """
        if not checked and self.fault(tau):
            self.counters.output_faults += 1
            return self.safe(), True
        out, clipped = [], False
        for v, lim in zip(tau, self.torque_limits):
            if v > lim:
                v, clipped = lim, True
            elif v < -lim:
                v, clipped = -lim, True
            out.append(float(v))
        if clipped:
            self.counters.saturated += 1
        self.last_command = tuple(out)
        return self.last_command, clipped

    def safe(self) -> tuple:
        """Return the command to send while inputs are stale or the law's output unusable."""
        if self.safe_command == 'hold':
            return self.last_command
        return tuple(0.0 for _ in self.torque_limits)

    def expire(self) -> str:
        """
        Trip, or stay tripped: the inputs are older than the timeout (a watchdog on age).

        Returns 'trip' the first time, 'stale' while it stays tripped; counts both.
        """
        self.counters.stale_samples += 1
        if not self.tripped:
            self.tripped = True
            self.counters.watchdog_trips += 1
            return 'trip'
        return 'stale'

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
            return self.expire()
        return 'ok'
