"""
Horizontal two-link direct-drive SCARA: kinematics, dynamics and regressor.

Model (Section IV, dynamics of [12]); no gravity, beta = [p1, p2, p3]::

    M(q) = [[p1 + 2 p3 c2, p2 + p3 c2],
            [p2 + p3 c2,   p2        ]]
    C(q, qd) = p3 s2 [[-qd2, -(qd1 + qd2)],
                      [ qd1,  0         ]]

M is linear in beta (Property 3): M = sum_i beta_i M^(i) and likewise C, so that
M(q) a + C(q, qd) v = Y(q, qd, v, a) beta. dM/dt - 2 C is skew-symmetric (Property 2).

Shapes: q, qd, v, a are (2,) [rad, rad/s, rad/s, rad/s^2]; 2x2 matrices are row tuples.
"""

from __future__ import annotations

from math import cos, sin
from typing import Sequence

__all__ = ['forward_kinematics', 'jacobian', 'jacobian_dot', 'mass_matrix', 'coriolis_matrix',
           'mass_basis', 'coriolis_basis', 'regressor', 'inverse_kinematics']

Vec = tuple  # (2,) of float
Mat = tuple  # ((a, b), (c, d))


def forward_kinematics(q: Sequence[float], l1: float, l2: float) -> Vec:
    """End-effector position (x, y) [m] in the base frame."""
    q12 = q[0] + q[1]
    return (l1 * cos(q[0]) + l2 * cos(q12), l1 * sin(q[0]) + l2 * sin(q12))


def jacobian(q: Sequence[float], l1: float, l2: float) -> Mat:
    """J_x = d(x, y)/dq [m/rad]."""
    q12 = q[0] + q[1]
    s1, c1, s12, c12 = sin(q[0]), cos(q[0]), sin(q12), cos(q12)
    return ((-l1 * s1 - l2 * s12, -l2 * s12), (l1 * c1 + l2 * c12, l2 * c12))


def jacobian_dot(q: Sequence[float], qd: Sequence[float], l1: float, l2: float) -> Mat:
    """dJ_x/dt along the motion qd [m/(rad s)]."""
    q12 = q[0] + q[1]
    w12 = qd[0] + qd[1]
    s1, c1, s12, c12 = sin(q[0]), cos(q[0]), sin(q12), cos(q12)
    return ((-l1 * c1 * qd[0] - l2 * c12 * w12, -l2 * c12 * w12),
            (-l1 * s1 * qd[0] - l2 * s12 * w12, -l2 * s12 * w12))


def mass_basis(q: Sequence[float]) -> tuple[Mat, Mat, Mat]:
    """M^(i), i = 1..3, with M(q) = sum_i beta_i M^(i)."""
    c2 = cos(q[1])
    return (((1.0, 0.0), (0.0, 0.0)),
            ((0.0, 1.0), (1.0, 1.0)),
            ((2.0 * c2, c2), (c2, 0.0)))


def coriolis_basis(q: Sequence[float], qd: Sequence[float]) -> tuple[Mat, Mat, Mat]:
    """
    C^(i), i = 1..3, with C(q, qd) = sum_i beta_i C^(i); only p3 contributes.

    :func:`arc_force_control.core.task_space.task_model` relies on C^(1) = C^(2) = 0.
    """
    s2 = sin(q[1])
    zero = ((0.0, 0.0), (0.0, 0.0))
    return (zero, zero, ((-s2 * qd[1], -s2 * (qd[0] + qd[1])), (s2 * qd[0], 0.0)))


def mass_matrix(q: Sequence[float], beta: Sequence[float]) -> Mat:
    """Joint-space inertia M(q) [kg m^2]."""
    c2 = cos(q[1])
    p1, p2, p3 = beta
    m12 = p2 + p3 * c2
    return ((p1 + 2.0 * p3 * c2, m12), (m12, p2))


def coriolis_matrix(q: Sequence[float], qd: Sequence[float], beta: Sequence[float]) -> Mat:
    """Coriolis and centrifugal matrix C(q, qd) [kg m^2/s]."""
    h = beta[2] * sin(q[1])
    return ((-h * qd[1], -h * (qd[0] + qd[1])), (h * qd[0], 0.0))


def regressor(q: Sequence[float], qd: Sequence[float], v: Sequence[float],
              a: Sequence[float]) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Y(q, qd, v, a), (2, 3), with Y beta = M(q) a + C(q, qd) v (Property 3)."""
    s2, c2 = sin(q[1]), cos(q[1])
    return ((a[0], a[1], 2.0 * c2 * a[0] + c2 * a[1] - s2 * qd[1] * v[0]
             - s2 * (qd[0] + qd[1]) * v[1]),
            (0.0, a[0] + a[1], c2 * a[0] + s2 * qd[0] * v[0]))


def inverse_kinematics(x: float, y: float, l1: float, l2: float) -> Vec:
    """
    Joint angles reaching (x, y) [m] on the elbow branch q2 > 0.

    Raises
    ------
    ValueError
        If (x, y) is outside the annulus |l1 - l2| <= r <= l1 + l2.

    """
    from math import acos, atan2, hypot
    r2 = x * x + y * y
    c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        raise ValueError(f'point ({x!r}, {y!r}) is out of reach of links {l1!r}, {l2!r}: '
                         f'distance {hypot(x, y)!r}')
    q2 = acos(c2)
    q1 = atan2(y, x) - atan2(l2 * sin(q2), l1 + l2 * c2)
    return (q1, q2)
