"""
Is a measurement plausible? The input guard between the robot's sensors and the law.

:class:`InputGuard` checks each sample against the robot and surface models, in two kinds.
What cannot be true (a glitch) is refused alone, with :class:`RejectedInput`: a non-finite
value, or a jump from the last accepted sample larger than the dynamics allow (velocity,
acceleration and force-rate bounds times the time step, plus a noise allowance). What can
be true but must not go on is returned as a reason, and the safety layer stops the arm:
joint positions outside their limits, |q_dot| or |F| beyond their bounds, the tool farther
than ``max_surface_distance`` from the surface, a joint whose stopping point lies within
``stop_margin`` of its limit (:func:`joint_limits_danger`). A singular posture is the law's
to refuse (its J_r test). Any robot: the bounds are its limits
(:class:`~arc_force_control.core.safety.guard.ArmLimits`, from its description and
:class:`~arc_force_control.core.config.params.SafetyConfig`). Pure logic, no ROS.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

__all__ = ['RejectedInput', 'finite', 'Measurement', 'InputGuard', 'joint_limits_danger']


class RejectedInput(ValueError):
    """A measurement that must not reach the law; the text says why."""


def finite(values: Sequence[float]) -> bool:
    """Return whether every value is a finite float."""
    return all(math.isfinite(v) for v in values)


class Measurement(NamedTuple):
    """One sample of the robot's sensors: time [s], q [rad], qd [rad/s], base-frame F [N]."""

    t: float
    q: tuple
    qd: tuple
    force_xy: tuple


class InputGuard:
    """
    Plausibility checks of measurements, in two kinds.

    :meth:`check` finds what cannot be true (a glitch): a non-finite value, or a jump from
    the last accepted sample that the dynamics cannot make. It raises :class:`RejectedInput`;
    the sample is refused alone. :meth:`danger` finds what can be true but must not go on: it
    returns the reason, and the stop follows (:mod:`~arc_force_control.core.safety.stop`).

    ``limits``: the robot's limits and the guards' scalars
    (:class:`~arc_force_control.core.safety.guard.ArmLimits`); ``singularity``: the robot
    model's test of a posture near a singular one (q -> the reason, '' if none), where it
    has one (the SCARA's elbow).
    """

    def __init__(self, limits, singularity=None) -> None:
        self.config = limits
        self.singularity = singularity

    def check_joints(self, q: Sequence[float], qd: Sequence[float]) -> None:
        """Every position and velocity finite (a message's own check)."""
        for i, (p, v) in enumerate(zip(q, qd)):
            if not math.isfinite(p):
                raise RejectedInput(f'position[{i}] = {p!r} is not finite')
            if not math.isfinite(v):
                raise RejectedInput(f'velocity[{i}] = {v!r} is not finite')

    def check_force(self, force_xy: Sequence[float]) -> None:
        """Every force component finite (a message's own check)."""
        for i, f in enumerate(force_xy):
            if not math.isfinite(f):
                raise RejectedInput(f'force[{i}] = {f!r} is not finite')

    def check(self, m: Measurement, previous: Measurement | None,
              contents_checked: bool = False) -> None:
        """
        Refuse what cannot be true: the message checks, then the jumps from ``previous``.

        A position may move by what the measured velocities allow over the time step, a
        velocity by ``max_joint_acceleration`` times it, the force by ``max_force_rate``
        times it, each plus its noise allowance. ``contents_checked``: :meth:`check_joints`
        and :meth:`check_force` already passed (the node runs them on each message).
        """
        if not contents_checked:
            self.check_joints(m.q, m.qd)
            self.check_force(m.force_xy)
        if previous is None:
            return
        self.check_joint_jumps(m.t, m.q, m.qd, previous)
        self.check_force_jump(m.t, m.force_xy, previous)

    def follows(self, m: Measurement, suspect: Measurement | None) -> bool:
        """Return whether ``m`` follows ``suspect`` plausibly (False without a suspect)."""
        if suspect is None:
            return False
        try:
            self.check(m, suspect, contents_checked=True)
        except RejectedInput:
            return False
        return True

    @staticmethod
    def _step(t: float, previous: Measurement) -> float:
        dt = t - previous.t
        if dt <= 0.0:
            raise RejectedInput(f'time {t:.9f} s does not follow the last accepted sample '
                                f'{previous.t:.9f} s')
        return dt

    def check_joint_jumps(self, t: float, q: Sequence[float], qd: Sequence[float],
                          previous: Measurement) -> None:
        """Refuse joint positions or velocities at time t that jumped since ``previous``."""
        c = self.config
        dt = self._step(t, previous)
        tol_q, tol_v = c.jump_tolerance_position, c.jump_tolerance_velocity
        for i, (p, v, p0, v0, a) in enumerate(zip(q, qd, previous.q, previous.qd,
                                                  c.max_joint_acceleration)):
            dv = abs(v - v0)
            if dv > a * dt + tol_v:
                raise RejectedInput(f'qd{i + 1} jumped {dv:.6g} rad/s in {dt:.6g} s (at most '
                                    f'{a * dt + tol_v:.6g})')
            # a position moves by what the measured velocities allow, plus the acceleration's
            bound = max(abs(v), abs(v0)) * dt + 0.5 * a * dt * dt + tol_q
            if abs(p - p0) > bound:
                raise RejectedInput(f'q{i + 1} jumped {abs(p - p0):.6g} rad in {dt:.6g} s (at '
                                    f'most {bound:.6g} at the measured velocities)')

    def check_force_jump(self, t: float, force_xy: Sequence[float],
                         previous: Measurement) -> None:
        """
        Refuse a force at time t that jumped since ``previous``.

        Over abs(t - previous.t): a wrench may lag the joint state it pairs with (real time,
        up to ``max_stamp_skew``), so its stamp may precede the last sample's.
        """
        c = self.config
        dt = abs(t - previous.t)
        df = math.hypot(*(f - f0 for f, f0 in zip(force_xy, previous.force_xy)))
        bound = c.max_force_rate * dt + c.jump_tolerance_force
        if df > bound:
            raise RejectedInput(f'F jumped {df:.6g} N in {dt:.6g} s (at most {bound:.6g})')

    def danger(self, m: Measurement, r_f: float) -> str:
        """
        Return why a possible state must not go on ('' if it may).

        A joint outside the workspace, faster than ``max_joint_velocity``, or heading to its
        limit faster than the stop's ``stop_deceleration`` can stop it ``stop_margin`` before
        the limit; a force beyond the sensor's range ``max_force`` that did not jump there (a
        collision); the tool farther than ``max_surface_distance`` from the surface
        (``r_f``).
        """
        c = self.config
        why = self.joint_danger(m.q, m.qd)
        if why:
            return why
        norm = math.hypot(*m.force_xy)
        if norm > c.max_force:
            return f'|F| = {norm:.6g} N exceeds the sensor range max_force {c.max_force:g} N'
        if abs(r_f) > c.max_surface_distance:
            return (f'|r_f| = {abs(r_f):.6g} m: the tool is farther than '
                    f'max_surface_distance {c.max_surface_distance:g} m from the surface')
        return ''

    def joint_danger(self, q_: Sequence[float], qd_: Sequence[float]) -> str:
        """Return why the joint state alone must not go on ('' if it may): see danger."""
        why = joint_limits_danger(self.config, q_, qd_)
        if why or self.singularity is None:
            return why
        return self.singularity(q_)


def joint_limits_danger(c, q_: Sequence[float], qd_: Sequence[float]) -> str:
    """
    Return why a joint state must not go on ('' if it may): any number of joints.

    A joint outside [``joint_position_min``, ``joint_position_max``], faster than
    ``max_joint_velocity``, or whose stopping point qd |qd| / (2 ``stop_deceleration``) lies
    within ``stop_margin`` of its limit or past it. ``c`` has these per-joint fields (a
    SafetyConfig, or the arm's limits).
    """
    for i in range(len(q_)):
        q, qd = q_[i], qd_[i]
        lo, hi = c.joint_position_min[i], c.joint_position_max[i]
        if not lo <= q <= hi:
            return f'q{i + 1} = {q:.6g} rad is outside the workspace [{lo:g}, {hi:g}]'
        if abs(qd) > c.max_joint_velocity[i]:
            return (f'|qd{i + 1}| = {abs(qd):.6g} rad/s exceeds max_joint_velocity '
                    f'{c.max_joint_velocity[i]:g}')
        reach = q + qd * abs(qd) / (2.0 * c.stop_deceleration[i])
        if not lo + c.stop_margin <= reach <= hi - c.stop_margin:
            return (f'q{i + 1} = {q:.6g} rad at {qd:.6g} rad/s would stop at {reach:.6g} '
                    f'rad, within stop_margin {c.stop_margin:g} of its limit or past it, '
                    f'at stop_deceleration {c.stop_deceleration[i]:g} rad/s^2')
    return ''
