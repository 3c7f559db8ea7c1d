"""
Theorem 1 checked online on an arm: the SCARA's bound (63) with the vector law's terms.

The check of :mod:`~arc_force_control.core.certificate` (the sliding window of the
dissipation inequality (53), and V <= B with B' = -lambda(t) B + eps(t) from each (57) start)
with the pieces of (47) the vector law has (docs/certificate.md derives the SCARA's):

* lambda_Vf = 2 D_2 / theta_max, lambda_Vp = q_xi_p / lambda_max(P): as on the SCARA. The
  motion compensators' V_p = x^T (P kron S) x / 2 loses x^T (q I kron S) x / 2, S the motion
  metric, so the ratio is q / lambda_max(P) whatever S is;
* backstepping: z_2^T M_r z_2 / 2 loses z_2^T K_z z_2, so its rate is 2 / k_r with
  k_r >= lambda_max(K_z^-1/2 M_r K_z^-1/2) for every beta in Omega_beta. M_r is affine in
  beta, M_r = A(q) + sum_i beta_i B_i(q), and by Weyl's inequality

      k_r(q) = lambda_max(L^-1 (A + sum_i c_i B_i) L^-T) + sum_i w_i ||L^-1 B_i L^-T||_F

  (K_z = L L^T, c_i and w_i the centre and half width of beta_i's range, the Frobenius norm
  above the spectral one): a bound over the whole box from one eigenvalue and p norms. The
  matrices come from the bodies' Jacobians: M = sum_b J_b^T Phi(pi_b) J_b (J_b the joint
  frame's LOCAL Jacobian, Phi the 6 x 6 spatial inertia, linear in the body's 10
  parameters pi_b), so with G_b = J_b J_r^-1 L^-T every term is sum_b G_b^T Phi G_b: one
  kinematics pass and small products a sample, no inertia regressor;
* eps(t) = w_f (h_f |xi_f| + xi_f u_fs) + (h_z ||z_2||_Lambda + z_2^T u_rs): the robust
  term's bound h_z holds the uncertainty in the dual norm of the metric Lambda, so
  |z_2^T d| <= h_z ||z_2||_Lambda;
* D(t) = w_f D_2 xi_f^2 + q_xi_p x^T (I kron S) x / 2 + z_2^T K_z z_2.

It applies to ARC and DRC (AC's estimates leave their sets; the baselines have no V).
"""

from __future__ import annotations

from math import inf, sqrt
from typing import Sequence

import numpy as np
import pinocchio as pin

from .certificate import Certificate
from .force_loop import lyapunov_p

__all__ = ['ArmCertificate', 'spatial_inertia']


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


class ArmCertificate(Certificate):
    """The online bound B(t) >= V(t) on an arm; see the module docstring."""

    def __init__(self, setup, window: float) -> None:
        self.setup = setup
        g = setup.gains
        self.applies = g.mode in ('arc', 'drc') and window > 0.0
        self.window = window
        p = lyapunov_p(g)
        self._lam_vf = 2.0 * g.d2 / g.theta_max
        self._lam_vp = g.q_xi_p / float(np.linalg.eigvalsh(p)[-1])
        kz = np.asarray(g.k_z, dtype=float)
        self._kz = np.diag(kz) if kz.ndim == 1 else kz
        self._linv = np.linalg.inv(np.linalg.cholesky(self._kz))
        lam = g.robust_metric
        self._metric = None if lam is None else np.asarray(lam, dtype=float)
        mm = g.motion_metric
        self._S = None if mm is None else np.asarray(mm, dtype=float)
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
        self.reset()

    def configure(self, config) -> None:
        """Start the check again at the next sample (the gains are the setup's)."""
        self.reset()

    def task_inertia_bound(self, q: Sequence[float]) -> float:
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

    def rate(self, q: Sequence[float]) -> float:
        """lambda(t) [1/s] at the configuration q."""
        return min(self._lam_vf, self._lam_vp, 2.0 / self.task_inertia_bound(q))

    def epsilon(self, d) -> float:
        """eps(t) from the vector law's internals ``d`` (VectorDiagnostics)."""
        g = self.setup.gains
        eps_f = d.h_f * abs(d.xi_f) + d.xi_f * d.u_fs
        z = np.asarray(d.z2, dtype=float)
        norm = sqrt(float(z @ z)) if self._metric is None else sqrt(float(z @ self._metric @ z))
        eps_z = d.h_z * norm + float(z @ np.asarray(d.u_rs, dtype=float))
        return g.w_f * max(eps_f, 0.0) + max(eps_z, 0.0)

    def dissipation(self, d) -> float:
        """D(t) of the module docstring."""
        g = self.setup.gains
        z = np.asarray(d.z2, dtype=float)
        zp, ep = np.asarray(d.z_p, dtype=float), np.asarray(d.e_p, dtype=float)
        if self._S is None:
            v_p = float(zp @ zp + ep @ ep)
        else:
            v_p = float(zp @ self._S @ zp + ep @ self._S @ ep)
        return g.w_f * g.d2 * d.xi_f * d.xi_f + 0.5 * g.q_xi_p * v_p + float(z @ self._kz @ z)
