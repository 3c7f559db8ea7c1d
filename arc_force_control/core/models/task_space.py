"""
Task-space robot model of Eq. (4) and its regressors, Eqs. (6), (7), (43).

With r = r(q, t), rdot = J qd + h_t (h_t = dr/dt at fixed q), the joint dynamics
M_q qdd + C_q qd + J^T (F_r + f~) = J^T u_r become Eq. (4) (no gravity, G = 0)::

    M_r rddot + C_r rdot + D_t + f~ + F_r = u_r
    M_r = J^-T M_q J^-1
    C_r = J^-T (C_q - M_q J^-1 Jdot) J^-1        (Jdot includes d/dt through phi(t))
    D_t = -C_r h_t - M_r dh_t/dt

so that dM_r/dt - 2 C_r is skew-symmetric (Property 2). M_r, C_r are linear in beta:
M_r = sum_i beta_i M_r^(i), C_r = sum_i beta_i C_r^(i), the task-space images of the joint
matrices M^(i), C^(i) of :mod:`scara`.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

from .scara import coriolis_basis, mass_basis
from .surface import sign, TaskState

__all__ = ['TaskModel', 'task_model', 'y_beta', 'f_mu', 'y_mu', 'y_vartheta', 'mat_vec',
           'mat_mul', 'combine']


def mat_mul(a: tuple, b: tuple) -> tuple:
    """2x2 product a b."""
    (a11, a12), (a21, a22) = a
    (b11, b12), (b21, b22) = b
    return ((a11 * b11 + a12 * b21, a11 * b12 + a12 * b22),
            (a21 * b11 + a22 * b21, a21 * b12 + a22 * b22))


def mat_vec(a: tuple, x: Sequence[float]) -> tuple:
    """2x2 times (2,)."""
    return (a[0][0] * x[0] + a[0][1] * x[1], a[1][0] * x[0] + a[1][1] * x[1])


def _congruence(jinv: tuple, a: tuple) -> tuple:
    """J^-T a J^-1."""
    (i11, i12), (i21, i22) = jinv
    (a11, a12), (a21, a22) = a
    # b = a J^-1
    b11, b12 = a11 * i11 + a12 * i21, a11 * i12 + a12 * i22
    b21, b22 = a21 * i11 + a22 * i21, a21 * i12 + a22 * i22
    return ((i11 * b11 + i21 * b21, i11 * b12 + i21 * b22),
            (i12 * b11 + i22 * b21, i12 * b12 + i22 * b22))


def combine(basis: Sequence[tuple], weights: Sequence[float]) -> tuple:
    """sum_i weights_i basis_i for 2x2 matrices."""
    m11 = m12 = m21 = m22 = 0.0
    for (b1, b2), w in zip(basis, weights):
        m11 += w * b1[0]
        m12 += w * b1[1]
        m21 += w * b2[0]
        m22 += w * b2[1]
    return ((m11, m12), (m21, m22))


class TaskModel(NamedTuple):
    """
    The beta-basis of the task-space model at one state.

    Attributes
    ----------
    task : TaskState
    Jinv : 2x2 [rad/m]
    M_r_basis, C_r_basis : three 2x2 each
        M_r^(i) [kg], C_r^(i) [kg/s] for i = 1..3.

    """

    task: TaskState
    Jinv: tuple
    M_r_basis: tuple
    C_r_basis: tuple

    def M_r(self, beta: Sequence[float]) -> tuple:
        """Task-space inertia M_r [kg]."""
        return combine(self.M_r_basis, beta)

    def C_r(self, beta: Sequence[float]) -> tuple:
        """Task-space Coriolis matrix C_r [kg/s]."""
        return combine(self.C_r_basis, beta)

    def D_t(self, beta: Sequence[float]) -> tuple:
        """D_t = -C_r h_t - M_r dh_t/dt [N], the term due to the moving task frame."""
        a = mat_vec(self.C_r(beta), self.task.h_t)
        b = mat_vec(self.M_r(beta), self.task.hdot_t)
        return (-a[0] - b[0], -a[1] - b[1])


def task_model(task: TaskState, q: Sequence[float], qd: Sequence[float]) -> TaskModel:
    """
    Task-space images of the joint basis matrices at (q, qd) with kinematics ``task``.

    Raises
    ------
    ZeroDivisionError
        At a kinematic singularity (det J = 0).

    """
    (j11, j12), (j21, j22) = task.J
    det = j11 * j22 - j12 * j21
    jinv = ((j22 / det, -j12 / det), (-j21 / det, j11 / det))
    # C_r^(i) = J^-T (C^(i) - M^(i) J^-1 Jdot) J^-1 = J^-T C^(i) J^-1 - M_r^(i) Jdot J^-1;
    # C^(1) = C^(2) = 0 for this robot (coriolis_basis), so only C^(3) needs a congruence.
    ell = mat_mul(task.Jdot, jinv)
    m_r = tuple(_congruence(jinv, m) for m in mass_basis(q))
    c3 = _congruence(jinv, coriolis_basis(q, qd)[2])
    c_r = [_neg(mat_mul(m_r[0], ell)), _neg(mat_mul(m_r[1], ell))]
    (a11, a12), (a21, a22) = mat_mul(m_r[2], ell)
    c_r.append(((c3[0][0] - a11, c3[0][1] - a12), (c3[1][0] - a21, c3[1][1] - a22)))
    return TaskModel(task, jinv, m_r, tuple(c_r))


def _neg(a: tuple) -> tuple:
    return ((-a[0][0], -a[0][1]), (-a[1][0], -a[1][1]))


def y_beta(model: TaskModel, z_v: Sequence[float], u_1d: Sequence[float]) -> tuple:
    """
    Y_beta (2, 3) of Eq. (7): Y_beta beta = M_r (z_v - dh_t/dt) + C_r (u_1d - h_t).

    This is M_r z_v + C_r u_1d + D_t, linear in beta (f_beta = 0: no gravity).
    """
    h, hd = model.task.h_t, model.task.hdot_t
    a = (z_v[0] - hd[0], z_v[1] - hd[1])
    v = (u_1d[0] - h[0], u_1d[1] - h[1])
    cols = []
    for m, c in zip(model.M_r_basis, model.C_r_basis):
        cols.append((m[0][0] * a[0] + m[0][1] * a[1] + c[0][0] * v[0] + c[0][1] * v[1],
                     m[1][0] * a[0] + m[1][1] * a[1] + c[1][0] * v[0] + c[1][1] * v[1]))
    return ((cols[0][0], cols[1][0], cols[2][0]), (cols[0][1], cols[1][1], cols[2][1]))


def f_mu(f_n: float) -> tuple:
    """f_mu of Eq. (6): the mu-free part of L_r f_n, [f_n, 0] [N]."""
    return (f_n, 0.0)


def y_mu(f_n: float, rdot_p: float) -> tuple:
    """Y_mu (2,) of Eq. (6): L_r f_n = f_mu + Y_mu mu, Y_mu = [0, sign(f_n) sign(rdot_p) f_n]."""
    return (0.0, sign(f_n) * sign(rdot_p) * f_n)


def y_vartheta(model: TaskModel, y2: float, rdot_f: float) -> tuple:
    """
    Y_vartheta (2, 3) of Eq. (43) with Y_3 = 0 and vartheta = K_e beta.

    M_r [Y_2 K_e rdot_f, 0]^T = sum_i (K_e beta_i) Y_2 rdot_f M_r^(i)[:, 0].
    """
    g = y2 * rdot_f
    b = model.M_r_basis
    return ((g * b[0][0][0], g * b[1][0][0], g * b[2][0][0]),
            (g * b[0][1][0], g * b[1][1][0], g * b[2][1][0]))
