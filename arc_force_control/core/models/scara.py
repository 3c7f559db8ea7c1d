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

from math import cos, sin, sqrt
from typing import Sequence

import numpy as np

from .robot_model import JointLimits

__all__ = ['forward_kinematics', 'jacobian', 'jacobian_dot', 'mass_matrix', 'coriolis_matrix',
           'mass_basis', 'coriolis_basis', 'regressor', 'inverse_kinematics', 'ScaraModel',
           'mass_bound', 'vertex_bound']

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

    :func:`arc_force_control.core.models.task_space.task_model` relies on C^(1) = C^(2) = 0.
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


def _lambda_max_2x2(a: float, b: float, d: float) -> float:
    """Largest eigenvalue of the symmetric [[a, b], [b, d]]."""
    return 0.5 * (a + d) + sqrt(0.25 * (a - d) ** 2 + b * b)


def mass_bound(q: Sequence[float], geometry, beta_box: Sequence[Sequence[float]]) -> float:
    """
    k_r(q) >= lambda_max(M_r) for every beta in the box: lambda_max(M_q) / sigma_min(J)^2.

    M_r = J^-T M_q J^-1 and the task frame's rotation does not change norms, so the SCARA's
    own Jacobian serves; both factors depend on q2 only. lambda_max is convex in beta (M_q
    is linear in it), so the box's vertices give the maximum, and it grows with beta_1
    (d lambda_max / d beta_1 = v_1^2 >= 0): the four vertices with beta_1 at its top suffice.
    ``geometry``: anything with the link lengths l1, l2 (a GeometryConfig, a ScaraModel).
    """
    l1, l2 = geometry.l1, geometry.l2
    c2, s2 = cos(q[1]), sin(q[1])
    # J^T J of the SCARA: [[l1^2 + l2^2 + 2 l1 l2 c2, l2^2 + l1 l2 c2], [., l2^2]]
    det = l1 * l2 * s2
    s_min2 = det * det / _lambda_max_2x2(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * c2,
                                         l2 * l2 + l1 * l2 * c2, l2 * l2)
    if s_min2 == 0.0:   # at the singularity no finite bound holds (the safety layer stops first)
        return float('inf')
    (_, b2_lo, b3_lo), (p1, b2_hi, b3_hi) = beta_box
    m = max(_lambda_max_2x2(p1 + 2.0 * p3 * c2, p2 + p3 * c2, p2)
            for p2 in (b2_lo, b2_hi) for p3 in (b3_lo, b3_hi))
    return m / s_min2


def vertex_bound(geometry, beta_box, k_z):
    """
    Return k_r(q) >= lambda_max(K_z^-1/2 M_r K_z^-1/2) over the box (a callable).

    :func:`mass_bound` over lambda_min(K_z): lambda_max(K_z^-1/2 M_r K_z^-1/2) <=
    lambda_max(M_r) / lambda_min(K_z), so the rate 2 / k_r is Lemma 3's
    2 lambda_min(K_z) / lambda_max(M_r) (docs/certificate.md).
    ``geometry``: anything with l1, l2; ``k_z``: diagonal (2,) or a matrix (2, 2).
    """
    box = (tuple(beta_box[0]), tuple(beta_box[1]))
    kz = np.asarray(k_z, dtype=float)
    kz_min = float(kz.min()) if kz.ndim == 1 else float(np.linalg.eigvalsh(kz)[0])
    return lambda q: mass_bound(q, geometry, box) / kz_min


class ScaraModel:
    """
    The SCARA as a robot model (:class:`~arc_force_control.core.models.robot_model.RobotModel`).

    The closed form of this module with the link lengths ``l1``, ``l2`` [m], the parameters
    ``beta`` (p1, p2, p3) and the joints' ``limits``; the tool at the second link's end, in
    the base's x-y plane, turned by q1 + q2 about z. Its peer for a URDF is
    :class:`~arc_force_control.core.models.urdf_model.ArmModel`.
    """

    n = 2
    joint_names = ('joint1', 'joint2')
    #: direct drive: no reflected rotor inertia beyond the links' own (in beta)
    armature = np.zeros(2)

    def __init__(self, l1: float, l2: float, beta: Sequence[float], limits: JointLimits,
                 singularity_margin: float = 0.0) -> None:
        self.l1, self.l2 = float(l1), float(l2)
        self.beta = tuple(float(b) for b in beta)
        self._limits = JointLimits(*(np.array(v, dtype=float) for v in limits))
        self.singularity_margin = float(singularity_margin)
        self._sin_margin = sin(self.singularity_margin)

    def singularity(self, q: Sequence[float]) -> str:
        """
        Return why the posture is too near the elbow's singularity, or ''.

        det J = l1 l2 sin q2: q2 within ``singularity_margin`` of 0 or +-pi. The safety layer
        stops on it in every phase (the law's own J_r test comes later, at cond_1 above
        ``max_condition``).
        """
        if abs(sin(q[1])) < self._sin_margin:
            return (f'q2 = {q[1]:.6g} rad is within singularity_margin '
                    f'{self.singularity_margin:g} rad of the elbow singularity')
        return ''

    def forward(self, q: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Return the tool's position (x, y, 0) [m] and rotation about z by q1 + q2."""
        x, y = forward_kinematics(q, self.l1, self.l2)
        a = float(q[0]) + float(q[1])
        c, s = cos(a), sin(a)
        return np.array([x, y, 0.0]), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def jacobian(self, q: Sequence[float]) -> np.ndarray:
        """Return J (6, 2): J_x on the rows x, y; 1, 1 on the rotation about z."""
        out = np.zeros((6, 2))
        out[:2] = jacobian(q, self.l1, self.l2)
        out[5] = 1.0, 1.0
        return out

    def jacobian_dot(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Return dJ/dt (6, 2) along the motion qd."""
        out = np.zeros((6, 2))
        out[:2] = jacobian_dot(q, qd, self.l1, self.l2)
        return out

    def jacobian_dot_times(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Return dJ/dt qd (6,)."""
        return self.jacobian_dot(q, qd) @ np.asarray(qd, dtype=float)

    def kinematics(self, q: Sequence[float], qd: Sequence[float]) -> tuple:
        """Return p (3,), R (3, 3), J (6, 2) and dJ/dt (6, 2)."""
        p, rot = self.forward(q)
        return p, rot, self.jacobian(q), self.jacobian_dot(q, qd)

    def mass(self, q: Sequence[float]) -> np.ndarray:
        """Return M(q) (2, 2) with this model's beta."""
        return np.array(mass_matrix(q, self.beta))

    def coriolis(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Return C(q, qd) (2, 2) with this model's beta (the Christoffel one)."""
        return np.array(coriolis_matrix(q, qd, self.beta))

    def gravity(self, q: Sequence[float]) -> np.ndarray:
        """Return g(q) = 0 (2,): the SCARA moves in a horizontal plane."""
        return np.zeros(2)

    def limits(self) -> JointLimits:
        """Return the joints' limits, copied."""
        return JointLimits(*(v.copy() for v in self._limits))

    def inertia_bound(self, setup):
        """
        Return k_r(q) of Theorem 1's rate for the law of ``setup`` [s].

        :func:`vertex_bound` over the box of ``setup.params`` (lower, upper).
        """
        return vertex_bound(self, (setup.params.lower, setup.params.upper), setup.gains.k_z)
