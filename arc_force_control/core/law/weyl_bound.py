"""
Theorem 1's k_r on a URDF arm: the Weyl bound of the task inertia over the parameter box.

The check itself is :mod:`~arc_force_control.core.law.certificate`'s, the same for every robot
(the sliding window of the dissipation inequality (53), and V <= B with B' = -lambda(t) B +
eps(t) from each (57) start); what is the arm's is k_r of its rate. (lambda_Vf and lambda_Vp
are as on the SCARA: the motion compensators' V_p = x^T (P kron S) x / 2 loses
x^T (q I kron S) x / 2, S the motion metric, so that ratio is q / lambda_max(P) whatever S
is.)

Backstepping: z_2^T M_r z_2 / 2 loses z_2^T K_z z_2, so its rate is 2 / k_r with
k_r >= lambda_max(K_z^-1/2 M_r K_z^-1/2) for every beta in Omega_beta. M_r is affine in
beta, M_r = A(q) + sum_i beta_i B_i(q), and by Weyl's inequality

      k_r(q) = lambda_max(L^-1 (A + sum_i c_i B_i) L^-T) + sum_i w_i ||L^-1 B_i L^-T||_F

(K_z = L L^T, c_i and w_i the centre and half width of beta_i's range, the Frobenius norm
above the spectral one): a bound over the whole box from one eigenvalue and p norms. The
matrices come from the bodies' Jacobians: M = sum_b J_b^T Phi(pi_b) J_b (J_b the joint
frame's LOCAL Jacobian, Phi the 6 x 6 spatial inertia, linear in the body's 10 parameters
pi_b), so with G_b = J_b J_r^-1 L^-T every term is sum_b G_b^T Phi G_b: one kinematics pass
and small products a sample, no inertia regressor. (The robust term's bound h_z holds the
uncertainty in the dual norm of the metric Lambda, so |z_2^T d| <= h_z ||z_2||_Lambda: eps
takes ||z_2||_Lambda.)
"""

from __future__ import annotations

from math import inf
from typing import Sequence

import numpy as np
import pinocchio as pin

__all__ = ['WeylBound', 'spatial_inertia']


def spatial_inertia(pi: Sequence[float]) -> np.ndarray:
    """
    Return Phi (6, 6): the spatial inertia of the 10 parameters pi, (v, omega) ordering.

    pi = (m, m c, I_o) in pinocchio's order (m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz,
    I_zz), I_o about the frame's origin; Phi = [[m 1, -[h]x], [[h]x, I_o]], linear in pi (so
    any vector, a body's or one parameter's direction, has one).
    """
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = (float(v) for v in pi)
    return np.array([[m, 0.0, 0.0, 0.0, hz, -hy],
                     [0.0, m, 0.0, -hz, 0.0, hx],
                     [0.0, 0.0, m, hy, -hx, 0.0],
                     [0.0, -hz, hy, ixx, ixy, ixz],
                     [hz, 0.0, -hx, ixy, iyy, iyz],
                     [-hy, hx, 0.0, ixz, iyz, izz]])


class WeylBound:
    """k_r(q) of the module docstring for the law of an arm's ``setup`` [s]: a callable."""

    def __init__(self, setup) -> None:
        self.setup = setup
        kz = np.asarray(setup.gains.k_z, dtype=float)
        self._linv = np.linalg.inv(np.linalg.cholesky(np.diag(kz) if kz.ndim == 1 else kz))
        params = setup.params
        self._centre = 0.5 * (params.lower + params.upper)
        self._half = 0.5 * (params.upper - params.lower)
        self._e = np.eye(setup.model.n)
        # Phi of every body at the box's centre (nb, 6, 6), and per parameter of the bodies
        # the parameters move (p, 6, 6) each: pi = pi_0 + P beta, 10 per body
        nb = setup.model.model.njoints - 1
        pi_c = (params.pi_0 + params.P @ self._centre).reshape(nb, 10)
        self._phi_centre = np.stack([spatial_inertia(pi_b) for pi_b in pi_c])
        rows = params.P.reshape(nb, 10, params.size)
        self._moved = []   # (body b, the parameters i that move it, Phi(P_b e_i) for those)
        for b in range(nb):
            idx = np.flatnonzero(np.any(rows[b] != 0.0, axis=0))
            if idx.size:
                self._moved.append((b, idx, np.stack([spatial_inertia(rows[b, :, i])
                                                      for i in idx])))
        self._pin = setup.model.model
        self._pin_data = self._pin.createData()

    def __call__(self, q: Sequence[float]) -> float:
        """k_r(q) of the module docstring [the units of M_r K_z^-1: s]."""
        q = np.asarray(q, dtype=float)
        jinv = self.setup.law.inverse_at(q)   # the law's own at its sample
        if not np.isfinite(jinv).all():
            return inf    # singular J_r: no bound, the rate is 0
        left_t = jinv @ self._linv.T          # (L^-1 J_r^-T)^T = J_r^-1 L^-T
        model, data = self._pin, self._pin_data
        pin.computeJointJacobians(model, data, q)
        jac = np.stack([pin.getJointJacobian(model, data, j, pin.LOCAL)
                        for j in range(1, model.njoints)])
        g = jac @ left_t                                 # G_b (nb, 6, n)
        g_t = g.transpose(0, 2, 1)
        centre = (g_t @ self._phi_centre @ g).sum(axis=0)   # L^-1 M_r(c) L^-T
        centre = 0.5 * (centre + centre.T)
        b = np.zeros((len(self._half),) + centre.shape)   # L^-1 B_i L^-T (p, n, n)
        for j, idx, phi in self._moved:
            b[idx] += g_t[j] @ phi @ g[j]
        spread = float(self._half @ np.sqrt(np.square(b).sum(axis=(1, 2))))
        return float(np.linalg.eigvalsh(centre)[-1]) + spread
