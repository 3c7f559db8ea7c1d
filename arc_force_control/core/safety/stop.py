"""
The stop: what the controller commands once a state is plausible but dangerous.

A measurement that cannot be true (a value that jumped further than the dynamics allow since the
last accepted sample) is refused for that sample alone and the safe command goes out
(:mod:`~arc_force_control.core.safety.scara_guarded`). A state that can be true but must not go on
(a joint faster than ``max_joint_velocity``, a joint at or heading past its limit faster than it
can stop, the elbow at its singularity, a force above the ceiling, a wrench of the wrong sign)
needs the arm stopped, and zero torque does not stop it: the arm coasts on, and a compressed
surface gives back its stored energy. The stop is latched until the controller is activated again,
and ``safe_reaction`` says how:

* ``hold`` (the default): a controlled stop to standstill, then the position held (stop
  category 2 of IEC 60204-1). Each joint follows a reference that starts where the joint is,
  at its velocity, and decelerates at ``stop_deceleration`` (more if that would end within
  twice ``stop_margin`` of the joint's limit, so the arm can run again from there) to rest:

      v_ref(s) = v0 - sign(v0) a s,   q_ref(s) = q0 + v0 s - sign(v0) a s^2 / 2,  s <= |v0| / a

  then stays at its end point; the torque is a joint servo on it,
  tau = K (q_ref - q) + D (v_ref - qd) (the limits' ``hold_stiffness`` and
  ``brake_damping``, or the gains of the posture: below), clipped to ``torque_limits``. The
  arm stops within |v0| / a whatever pushes on it (a disturbance, a person), ends inside
  its limits, and stays there: an external force moves it only by force / K. It does not
  yield to the force it reads (a wrist sensor reads a push on the tool as contact force);
  held against a surface that moves into it, it relieves along the surface's normal alone
  (:mod:`~arc_force_control.core.safety.guard`, :meth:`StopReaction.shift`), with gains of its
  posture (``servo``: matrices that couple the joints as the robot's inertia does). Where
  the surface itself moves into the stopped robot (Section IV's rotating line), the stop
  yields instead (``stop_yields``): the damping alone while |F| is above the force ceiling,
  holding again from where it is below 0.9 times it. After
  samples the stop did not command (refused ones, stale inputs), it starts afresh from the
  state then: a stale reference would pull the arm back.
* ``brake``: joint damping alone, tau_i = -D_i qd_i clipped, kept on. Passive in
  continuous time (on the SCARA, which gravity does not load): the power it puts in,
  qd^T tau, is never positive, so it cannot add energy whatever the model error, the fault
  or the contact, as long as D T stays well below the joint's inertia (sampled, a damper
  too stiff for its inertia oscillates); but an external force keeps the arm moving at
  force / D (a compressed surface pushes it back slowly). For a drive whose own brakes
  engage at standstill. On an arm the gravity torque of the model is added
  (:mod:`~arc_force_control.core.safety.guard`): no longer passive, a gravity error moves it.
* ``zero``: zero torque at once: the arm coasts (stop category 0 only where the drive cuts
  the power itself).

The default is ``hold`` because it is the one that ends with the arm at rest inside its limits
in a bounded time under any external force, within the torque limits and without a model of
the arm.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..config.params import SAFE_REACTIONS

__all__ = ['StopReaction', 'SAFE_REACTIONS']


def _clip(v: float, lim: float) -> float:
    """Return v within +-lim; 0 for a NaN (min/max would make it -lim: full torque)."""
    return 0.0 if math.isnan(v) else float(min(lim, max(-lim, v)))


class StopReaction:
    """
    The latched stop of the module docstring.

    ``config``: the robot's limits and the stop's settings
    (:class:`~arc_force_control.core.safety.guard.ArmLimits`). ``start(reason)`` latches it,
    ``command(t, q, qd)`` gives each sample's torque (the first call after ``start`` anchors
    the stopping reference), ``reset()`` (a new activation) releases it.
    """

    def __init__(self, config, sample_period: float = 0.002,
                 servo=None) -> None:
        self.config = config
        self.sample_period = sample_period
        self.reason = ''
        self.anchor: tuple | None = None   # (t0, q0, v0, a): where the reference starts
        self.last_t = -math.inf            # the last sample the stop commanded
        # servo(q) -> (K, D) at the posture the stop anchors at (an arm's inertia changes
        # with it): per joint, or n x n matrices; None: the config's hold_stiffness and
        # brake_damping
        self.servo = servo
        self.gains = (tuple(config.hold_stiffness), tuple(config.brake_damping))
        self.offset = (0.0,) * len(config.torque_limits)   # shift()s since the anchor

    @property
    def active(self) -> bool:
        """Whether the stop is latched."""
        return bool(self.reason)

    def start(self, reason: str) -> None:
        """Latch the stop (a later reason does not replace the first)."""
        if not self.reason:
            self.reason = reason
            self.anchor, self.last_t = None, -math.inf

    def reset(self) -> None:
        """Release the stop (on a new activation)."""
        self.reason = ''
        self.anchor, self.last_t = None, -math.inf

    def shift(self, dq: Sequence[float]) -> None:
        """Move the reference's end point by ``dq`` [rad] (a relief: the arm follows it)."""
        if self.anchor is not None:
            self.offset = tuple(o + d for o, d in zip(self.offset, dq))

    def _deceleration(self, i: int, q0: float, v0: float) -> float:
        """
        Return stop_deceleration, or more if it would stop within 2 stop_margin of the limit.

        Twice the margin that starts the stop, so an arm stopped at a limit can run again.
        """
        c = self.config
        a = c.stop_deceleration[i]
        room = (c.joint_position_max[i] - q0) if v0 > 0.0 else (q0 - c.joint_position_min[i])
        return max(a, v0 * v0 / (2.0 * max(room - 2.0 * c.stop_margin, 1e-3)))

    def reference(self, t: float, i: int) -> tuple[float, float]:
        """Return (q_ref, v_ref) of joint i at time t [rad, rad/s] (after the first command)."""
        t0, q0, v0, a = self.anchor
        v, acc = v0[i], a[i]
        s = min(t - t0, abs(v) / acc)
        sign = 1.0 if v > 0.0 else -1.0
        return (q0[i] + v * s - sign * 0.5 * acc * s * s + self.offset[i],
                v - sign * acc * s)

    def command(self, t: float, q: Sequence[float], qd: Sequence[float],
                bias: Sequence[float] | None = None, yield_: bool = False) -> tuple:
        """
        Return the torque [N m] of the sample at time t [s], within the torque limits.

        ``bias`` [N m]: added to the hold and brake torques before the limits, the gravity
        torque of an arm that gravity pulls along its joints (none on the SCARA).
        ``yield_``: the contact force is above its ceiling and the stop gives way
        (``stop_yields``): this sample is the damping alone (and the bias), and holding
        starts afresh (a new reference from the state then) at the first that does not.
        """
        c = self.config
        n = len(c.torque_limits)
        if c.safe_reaction == 'zero':
            return (0.0,) * n
        if self.anchor is not None and t - self.last_t > 2.5 * self.sample_period:
            self.anchor = None  # samples it did not command: stop afresh from where it is
        self.last_t = t
        if yield_:
            self.anchor = None
            tau = [-d * v for d, v in zip(c.brake_damping, qd)]   # per joint
            if bias is not None:
                tau = [v + b for v, b in zip(tau, bias)]
            return tuple(_clip(v, lim) for v, lim in zip(tau, c.torque_limits))
        if self.anchor is None:
            self.anchor = (t, tuple(q), tuple(qd),
                           tuple(self._deceleration(i, q[i], qd[i]) for i in range(n)))
            self.offset = (0.0,) * n
            if self.servo is not None:
                self.gains = self.servo(q)
        stiffness, damping = self.gains
        if getattr(stiffness, 'ndim', 1) == 2:   # matrix gains: the servo couples the joints
            return self._coupled(t, q, qd, bias)
        tau = []
        for i in range(n):
            if c.safe_reaction == 'hold':
                q_ref, v_ref = self.reference(t, i)
                v = stiffness[i] * (q_ref - q[i]) + damping[i] * (v_ref - qd[i])
            else:
                v = -damping[i] * qd[i]
            if bias is not None:
                v += bias[i]
            tau.append(_clip(v, c.torque_limits[i]))
        return tuple(tau)

    def _coupled(self, t: float, q, qd, bias) -> tuple:
        """Return the torque with matrix gains, K (q_ref - q) + D (v_ref - qd) + bias, clipped."""
        c = self.config
        n = len(c.torque_limits)
        stiffness, damping = self.gains
        qd = np.asarray(qd, dtype=float)
        if c.safe_reaction == 'hold':
            ref = np.array([self.reference(t, i) for i in range(n)])
            error = ref[:, 0] - np.asarray(q, dtype=float)
            tau = stiffness @ error + damping @ (ref[:, 1] - qd)
        else:
            tau = -(damping @ qd)
        if bias is not None:
            tau = tau + np.asarray(bias, dtype=float)
        limits = np.asarray(c.torque_limits, dtype=float)
        return tuple(np.clip(np.where(np.isnan(tau), 0.0, tau), -limits, limits).tolist())
