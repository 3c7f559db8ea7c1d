"""
References from outside: a new desired normal force or position along the surface.

A new target is checked (:func:`check_force_target`, :func:`check_motion_target`); a refused
one leaves the last valid reference in place. An accepted one becomes a
:class:`~arc_force_control.core.law.trajectories.SetpointMove` from the current desired value to
the target: a step if small (``reference_*_step``), else a minimum-jerk move whose peak rate is
``reference_force_rate`` / ``reference_motion_speed``; a replaced trajectory that was moving
hands on its rate and acceleration, which fade out (so x_d stays twice differentiable). The law's
filtered trajectory then follows it with x_r, its rate and the compensator state kept
(:meth:`~arc_force_control.core.law.vector_law.VectorLaw.retarget`), so neither the filtered
trajectory nor the torque jumps.
"""

from __future__ import annotations

from math import sin

import numpy as np

from .trajectories import SetpointMove
from ..config.params import ControllerConfig, GeometryConfig, TaskConfig
from ..models.scara import inverse_kinematics
from ..models.surface import SurfaceAngle, task_to_base
from ..models.task_coordinates import ScaraTask

__all__ = ['ReferenceRefused', 'check_force_target', 'check_motion_target', 'setpoint_move']


class ReferenceRefused(ValueError):
    """A reference that would leave contact or the workspace; the text says why."""


def check_force_target(f_nd: float, law: ControllerConfig) -> None:
    """Check that a desired normal force pushes (f_nd < 0), within the law's range."""
    if not f_nd < 0.0:
        raise ReferenceRefused(f'f_nd = {f_nd:g} N would leave contact: a desired normal '
                               'force must be negative (pushing)')
    if f_nd < -1000.0:
        raise ReferenceRefused(f'f_nd = {f_nd:g} N is beyond -1000 N')


def check_motion_target(r_pd: float, t: float, geometry: GeometryConfig, limits,
                        max_condition: float, singularity_margin: float = 0.0) -> None:
    """
    Check that a desired r_p is reachable on the surface, inside the joint limits, regular.

    ``limits``: the joint limits the safety layer runs on (``joint_position_min`` and
    ``_max``); the posture there must stay ``singularity_margin`` [rad] off the elbow's
    singularity and below the law's largest cond_1(J_r), ``max_condition``.
    """
    phi = SurfaceAngle.at(t, geometry).phi
    x, y = task_to_base((0.0, r_pd), phi)
    try:
        q = inverse_kinematics(x + geometry.d, y, geometry.l1, geometry.l2)
    except ValueError as exc:
        raise ReferenceRefused(f'r_pd = {r_pd:g} m is out of reach on the surface: {exc}')
    for i in (0, 1):
        if not limits.joint_position_min[i] <= q[i] <= limits.joint_position_max[i]:
            raise ReferenceRefused(f'r_pd = {r_pd:g} m needs q{i + 1} = {q[i]:.4g} rad, outside '
                                   'the workspace')
    jac = ScaraTask(geometry).evaluate(t, q, (0.0, 0.0)).J
    if abs(sin(q[1])) < sin(singularity_margin) or not np.linalg.cond(jac, 1) < max_condition:
        raise ReferenceRefused(f'r_pd = {r_pd:g} m needs q2 = {q[1]:.4g} rad, too close to the '
                               'elbow singularity')


def setpoint_move(kind: str, current: tuple[float, float, float], target: float, t: float,
                  task: TaskConfig, law: ControllerConfig) -> SetpointMove:
    """
    Return the move to ``target`` ('force' [N], 'motion' [m]) from ``current``.

    ``current`` is (x_d, x_d', x_d'') of the desired trajectory being replaced, at t. Its rate
    and acceleration fade out over 5 / filter_omega, the time the filter's own transient
    takes to fall to 4 %.
    """
    fade = 5.0 / law.filter_omega
    if kind == 'force':
        return SetpointMove.rate_limited(current, target, t, task.reference_force_step,
                                         task.reference_force_rate, fade)
    return SetpointMove.rate_limited(current, target, t, task.reference_motion_step,
                                     task.reference_motion_speed, fade)
