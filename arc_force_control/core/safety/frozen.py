"""
Is a sensor stream stuck? Readings that stop changing while the arm moves.

A driver whose sensor has stalled often goes on publishing: the last reading again, with a
new stamp. A live sensor's reading changes from one sample to the next (its noise, the
quantization of a quantity that moves, the dynamics themselves), so a reading that stays the
same, to within a tolerance, for many samples in a row while the arm moves comes from a
frozen sensor; the law would act on a value that is no longer true (a frozen wrench while the
law presses harder: a force that grows unseen until something else trips).

:class:`FrozenRun` counts the samples in a row whose reading did not change. The arm's
safety layer (:mod:`~arc_force_control.core.safety.guard`) decides with it, for:

* the wrench's force as the sensor reports it (its own frame, before the tare, the sign and
  the rotation into the base frame, which change with the posture): frozen after
  ``frozen_wrench_samples`` unchanged readings while the tool moved farther than
  ``frozen_travel`` since the reading last changed. In contact, motion changes the force
  (the surface's stiffness, the friction's direction); in free air a wrist sensor still
  reads the tool's weight and inertia, which change with the motion. A reading of exactly
  zero on every axis is not counted: it is what an exact simulated sensor at the tool tip
  reads in free air (a real sensor's noise and the tool's weight never give it).
* the joint state (every position and velocity): frozen after ``frozen_joint_samples``
  identical readings while a velocity reads nonzero (the positions cannot then stay the
  same) or the task moves the tool. An arm at rest with a quantized encoder may read the
  same state again; an arm the law moves cannot.

Parameters in :class:`~arc_force_control.core.config.urdf_params.SafetyConfig`.
"""

from __future__ import annotations

from typing import Sequence

__all__ = ['FrozenRun']


class FrozenRun:
    """
    How many samples in a row a reading has not changed by more than ``tolerance``.

    :meth:`update` takes each accepted sample's reading and returns the length of the run
    of unchanged readings that ends with it (0 when it changed, or for the first one).
    """

    def __init__(self, tolerance: float = 0.0) -> None:
        self.tolerance = tolerance
        self.last: tuple | None = None
        self.run = 0

    def reset(self) -> None:
        """Forget the readings (a new activation, a gap in the inputs)."""
        self.last = None
        self.run = 0

    def update(self, values: Sequence[float]) -> int:
        """Return the run of unchanged readings ending with ``values``."""
        values = tuple(values)
        last, self.last = self.last, values
        if last is None or len(last) != len(values):
            self.run = 0
        elif all(abs(a - b) <= self.tolerance for a, b in zip(values, last)):
            self.run += 1
        else:
            self.run = 0
        return self.run
