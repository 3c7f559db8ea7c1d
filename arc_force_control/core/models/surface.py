"""
The rotating compliant surface of Section IV and its task space, Eqs. (3), (5), (68)-(70).

The undeformed surface S rotates about the Z-axis at (d, 0) of the base frame (Eq. 68)::

    -x sin(phi) + y cos(phi) = Phi_e(t),   phi(t) = phi_mean - phi_amplitude cos(phi_rate t)

with (x, y) = FK(q) - (d, 0). The task coordinates of Eq. (69) are r = R(phi) (x, y) with::

    R(phi) = [[-sin phi, cos phi],      r_f: along the outer normal n = (-sin phi, cos phi)
              [ cos phi, sin phi]]      r_p: along the surface     t = ( cos phi, sin phi)

R is symmetric and R R = I, so (x, y) = R r and a task-space force F_r maps to the base frame
as R F_r. The contact is Eq. (3) with K_e scalar, unilateral: f_n = k_e (r_f - Phi_e) <= 0
while the robot pushes, 0 once contact is lost. Friction is Eq. (70):
L_r = [1, mu sign(f_n) sign(rdot_p)], F_r = L_r f_n (Eq. 5 with L~_r = 0).
"""

from __future__ import annotations

from math import cos, sin
from typing import NamedTuple, Sequence

from ..config.params import GeometryConfig

__all__ = ['SurfaceAngle', 'TaskState', 'task_map', 'normal_coordinate', 'rest_position',
           'contact_force', 'interaction_force', 'sign', 'task_to_base', 'normal_force']


def sign(x: float) -> float:
    """Return -1, 0 or 1 as x is negative, zero or positive (the sign of Eq. 70)."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


class SurfaceAngle(NamedTuple):
    """phi(t) of Eq. (68) and its first two time derivatives [rad, rad/s, rad/s^2]."""

    phi: float
    phi_dot: float
    phi_ddot: float

    @classmethod
    def at(cls, t: float, geometry: GeometryConfig) -> 'SurfaceAngle':
        """Evaluate at time ``t`` [s]."""
        w, a = geometry.phi_rate, geometry.phi_amplitude
        c, s = cos(w * t), sin(w * t)
        return cls(geometry.phi_mean - a * c, a * w * s, a * w * w * c)


class TaskState(NamedTuple):
    """
    Task-space kinematics at (t, q, qd), Eq. (69).

    Attributes
    ----------
    r, rdot : (2,) [m, m/s]
        [r_f, r_p] and its total time derivative rdot = J qd + h_t.
    J : 2x2 [m/rad]
        dr/dq at fixed t.
    Jdot : 2x2 [m/(rad s)]
        dJ/dt along the motion, including the explicit time derivative through phi(t).
    h_t : (2,) [m/s]
        dr/dt at fixed q.
    hdot_t : (2,) [m/s^2]
        dh_t/dt along the motion.
    phi : SurfaceAngle

    """

    r: tuple
    rdot: tuple
    J: tuple
    Jdot: tuple
    h_t: tuple
    hdot_t: tuple
    phi: SurfaceAngle


def task_map(t: float, q: Sequence[float], qd: Sequence[float], geometry: GeometryConfig,
             full: bool = True) -> TaskState:
    """
    Task coordinates (69) and every derivative the task-space model (4) needs.

    With ``full=False`` only r, rdot, J, h_t are computed (Jdot, hdot_t are None): what the
    plant needs, at a third less cost. The SCARA kinematics of :mod:`scara` are inlined here
    so that FK, J_x and dJ_x/dt share their sines (this runs several times per sample).
    """
    w_phi, a_phi = geometry.phi_rate, geometry.phi_amplitude
    cw, sw = cos(w_phi * t), sin(w_phi * t)
    ang = SurfaceAngle(geometry.phi_mean - a_phi * cw, a_phi * w_phi * sw,
                       a_phi * w_phi * w_phi * cw)
    s, c = sin(ang.phi), cos(ang.phi)
    l1, l2 = geometry.l1, geometry.l2
    q12 = q[0] + q[1]
    s1, c1, s12, c12 = sin(q[0]), cos(q[0]), sin(q12), cos(q12)
    # forward_kinematics and jacobian of scara.py
    px, py = l1 * c1 + l2 * c12 - geometry.d, l1 * s1 + l2 * s12
    a12, a22 = -l2 * s12, l2 * c12
    a11, a21 = -l1 * s1 + a12, l1 * c1 + a22
    vx, vy = a11 * qd[0] + a12 * qd[1], a21 * qd[0] + a22 * qd[1]
    # r = R p;  dR/dphi = Rp = [[-c, -s], [-s, c]];  d2R/dphi2 = -R.
    r = (-s * px + c * py, c * px + s * py)
    rp_p = (-c * px - s * py, -s * px + c * py)
    w = ang.phi_dot
    h_t = (w * rp_p[0], w * rp_p[1])
    rdot = (-s * vx + c * vy + h_t[0], c * vx + s * vy + h_t[1])
    J = ((-s * a11 + c * a21, -s * a12 + c * a22), (c * a11 + s * a21, c * a12 + s * a22))
    if not full:
        return TaskState(r, rdot, J, None, h_t, None, ang)
    # jacobian_dot of scara.py: dJ_x/dt = [[-vy, -l2 c12 w12], [vx, -l2 s12 w12]] columns
    w12 = qd[0] + qd[1]
    b12, b22 = -l2 * c12 * w12, -l2 * s12 * w12
    b11, b21 = -l1 * c1 * qd[0] + b12, -l1 * s1 * qd[0] + b22
    # Jdot = phi_dot Rp J_x + R Jdot_x
    Jdot = ((w * (-c * a11 - s * a21) - s * b11 + c * b21,
             w * (-c * a12 - s * a22) - s * b12 + c * b22),
            (w * (-s * a11 + c * a21) + c * b11 + s * b21,
             w * (-s * a12 + c * a22) + c * b12 + s * b22))
    # dh_t/dt = phi_ddot Rp p - phi_dot^2 R p + phi_dot Rp v
    hdot_t = (ang.phi_ddot * rp_p[0] - w * w * r[0] + w * (-c * vx - s * vy),
              ang.phi_ddot * rp_p[1] - w * w * r[1] + w * (-s * vx + c * vy))
    return TaskState(r, rdot, J, Jdot, h_t, hdot_t, ang)


def normal_coordinate(t: float, q: Sequence[float], geometry: GeometryConfig) -> float:
    """r_f of Eq. (69) alone: the distance of the tool from the surface line [m]."""
    phi = geometry.phi_mean - geometry.phi_amplitude * cos(geometry.phi_rate * t)
    px = geometry.l1 * cos(q[0]) + geometry.l2 * cos(q[0] + q[1]) - geometry.d
    py = geometry.l1 * sin(q[0]) + geometry.l2 * sin(q[0] + q[1])
    return -sin(phi) * px + cos(phi) * py


def rest_position(t: float, amplitude: float, w_e: float) -> tuple[float, float]:
    """Phi_e(t) = a cos(w_e t) [m] and its derivative [m/s] (unknown to the controller)."""
    return amplitude * cos(w_e * t), -amplitude * w_e * sin(w_e * t)


def contact_force(r_f: float, phi_e: float, k_e: float) -> float:
    """Return the unilateral normal force of Eq. (3): k_e (r_f - Phi_e) if negative, else 0."""
    f = k_e * (r_f - phi_e)
    return f if f < 0.0 else 0.0


def interaction_force(f_n: float, rdot_p: float, mu: float) -> tuple[float, float]:
    """F_r = L_r f_n of Eqs. (5), (70): [f_n, mu sign(f_n) sign(rdot_p) f_n] [N]."""
    return (f_n, mu * sign(f_n) * sign(rdot_p) * f_n)


def task_to_base(f_task: Sequence[float], phi: float) -> tuple[float, float]:
    """Map a task-space force [f_f, f_p] to the base frame: R(phi) f (R is its own inverse)."""
    s, c = sin(phi), cos(phi)
    return (-s * f_task[0] + c * f_task[1], c * f_task[0] + s * f_task[1])


def normal_force(force_xy: Sequence[float], phi: float) -> float:
    """Return f_n, the component of a base-frame force on the outer normal n(phi) [N]."""
    return -sin(phi) * force_xy[0] + cos(phi) * force_xy[1]
