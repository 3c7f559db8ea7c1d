"""
The force loop of Section 3.3, Eqs. (15)-(25), (40), (58), (61), and P_xi_p of (32)-(33).

The scalar part of the law that is the same for every robot with one surface: the force
error e_f, its integral and xi_f, the force control function u_f (the rdot_f the motion
loop is asked for) and its partials, the adaptation rate of theta_hat, and Y_1, Y_2 of (40).
:class:`~arc_force_control.core.law.vector_law.VectorLaw` runs it every sample; the motion
compensator's Lyapunov matrix (33) is here too, as the certificate needs it.
"""

from __future__ import annotations

from math import sqrt, tanh
from typing import NamedTuple

import numpy as np

from .projection import continuous_projection

__all__ = ['ForceControl', 'ForceLoop', 'force_control', 'force_loop', 'y1_y2', 'lyapunov_p',
           'TANH_GAIN']

#: The factor of the smooth approximation of [14]: u_fs = -h_f tanh(0.2785 h_f xi_f / eps_f).
TANH_GAIN = 0.2785


class ForceControl(NamedTuple):
    """
    The force control function u_f of (20) and what (40) needs of it.

    u_f [m/s], its robust part u_fs [m/s], h_f of (56) [m/s], du_f/depsilon [m/N] and
    du_f/dxi_f [m/(N s)].
    """

    u_f: float
    u_fs: float
    h_f: float
    du_deps: float
    du_dxi: float


class ForceLoop(NamedTuple):
    """One sample of the force loop, Section 3.3: what the rest of the law takes from it."""

    e_f: float
    xi_f: float
    eps: float
    p_theta: float
    u_f: float
    u_fs: float
    h_f: float
    y1: float
    y2: float


def force_control(c, theta_tilde_max: float, eps: float, xi_f: float,
                  theta: float) -> ForceControl:
    """
    u_f of Eqs. (20)-(21) with u_fs of Section IV, and its partial derivatives.

    u_fa = theta_hat epsilon - D_2 xi_f; u_fs = -h_f tanh(0.2785 h_f xi_f / eps_f) with
    h_f = theta_tilde_max sqrt(epsilon^2 + eps0^2) + delta_e satisfying (56); AC has
    u_fs = 0. The partials are those (40) needs (du_f/dtheta_hat = epsilon, du_f/dt = 0).
    ``c``: the law's configuration (any object with the gains' names).
    """
    u_fa = theta * eps - c.d2 * xi_f
    if c.mode == 'ac':
        return ForceControl(u_fa, 0.0, 0.0, theta, -c.d2)
    root = sqrt(eps * eps + c.h_f_eps0 * c.h_f_eps0)
    h_f = theta_tilde_max * root + c.delta_e
    dh_f = theta_tilde_max * eps / root
    a = TANH_GAIN * h_f * xi_f / c.eps_f
    th = tanh(a)
    sech2 = 1.0 - th * th
    u_fs = -h_f * th
    return ForceControl(u_fa + u_fs, u_fs, h_f, theta - dh_f * (th + a * sech2),
                        -c.d2 - TANH_GAIN * h_f * h_f / c.eps_f * sech2)


def force_loop(c, theta_tilde_max: float, f_n: float, force_reference: tuple, I_f: float,
               theta: float, robust: bool, adapt: bool) -> ForceLoop:
    """
    Run the force loop of Section 3.3 for one sample: Eqs. (15)-(25), (40), (58), (61).

    ``force_reference``: f_nr, df_nr/dt, d2f_nr/dt2 [N, N/s, N/s^2]; ``c``: the law's
    configuration. The same arithmetic for the SCARA's law and the vector law.
    """
    f_nr, f_nr_d, f_nr_dd = force_reference
    # (15) e_f = f_n - f_nr, dI_f/dt = e_f
    e_f = f_n - f_nr
    # (16) xi_f = e_f + D_1 I_f
    xi_f = e_f + c.d1 * I_f
    # (18) epsilon = df_nr/dt - D_1 e_f
    eps = f_nr_d - c.d1 * e_f
    # (25) tau_f = w_f Y_theta xi_f, Y_theta = epsilon (Section IV)
    tau_f = c.w_f * eps * xi_f
    # (58), (61): P_theta, the theta_hat law in use
    if not adapt:
        p_theta = 0.0
    elif robust:
        p_theta = c.gamma_theta * continuous_projection(theta, -tau_f, c.theta_n, c.w_theta,
                                                        c.eps_theta)
    else:
        p_theta = -c.gamma_theta * tau_f
    # (20)-(21) u_f = u_fa + u_fs, u_fa = theta_hat epsilon - D_2 xi_f, u_fs per (56)
    u_f, u_fs, h_f, du_deps, du_dxi = force_control(c, theta_tilde_max, eps, xi_f, theta)
    y1, y2 = y1_y2(c.d1, du_deps, du_dxi, eps, f_nr_d, f_nr_dd, p_theta)
    return ForceLoop(e_f, xi_f, eps, p_theta, u_f, u_fs, h_f, y1, y2)


def y1_y2(d1: float, du_deps: float, du_dxi: float, eps: float, f_nr_d: float,
          f_nr_dd: float, p_theta: float) -> tuple[float, float]:
    """
    Return Y_1 and Y_2 of Eq. (40), the calculable parts of du_f/dt in (39).

    du_f/dt = Y_1 + Y_2 df_n/dt + du_f/dtheta_hat (dtheta_hat/dt - P_theta), with
    du_f/dtheta_hat = epsilon and du_f/dt = 0 (h_f has no explicit time dependence).
    """
    # (40) Y_1 = du_f/deps (f_nr'' + D_1 f_nr') - du_f/dxi eps + du_f/dtheta P_theta
    #      Y_2 = -du_f/deps D_1 + du_f/dxi
    return (du_deps * (f_nr_dd + d1 * f_nr_d) - du_dxi * eps + eps * p_theta,
            -du_deps * d1 + du_dxi)


def lyapunov_p(config) -> np.ndarray:
    """
    P_xi_p solving A_xi_p^T P + P A_xi_p = -Q_xi_p, Eqs. (32)-(33), (2, 2).

    With A_xi_p = [[a, b], [c, d]] = [[A_p, B_p], [-C_p, -D_p]] (scalar compensator) and
    Q_xi_p = q I, the symmetric P = [[p11, p12], [p12, p22]] solves three linear equations::

        2 a p11 + 2 c p12             = -q      (entry 1, 1)
        b p11 + (a + d) p12 + c p22   = 0       (entry 1, 2)
                  2 b p12 + 2 d p22   = -q      (entry 2, 2)

    solved directly (no scipy in the controller's process: it costs 25 MB there).
    """
    a, b, c, d = config.a_p, config.b_p, -config.c_p, -config.d_p
    q = config.q_xi_p
    m = np.array([[2.0 * a, 2.0 * c, 0.0], [b, a + d, c], [0.0, 2.0 * b, 2.0 * d]])
    p11, p12, p22 = np.linalg.solve(m, [-q, 0.0, -q])
    return np.array([[p11, p12], [p12, p22]])
