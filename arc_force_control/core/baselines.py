"""
Classic baselines a user would otherwise pick, in the same task coordinates as the ARC law.

Both run on the *nominal* model: the task-space model (4) with the initial estimates
beta_hat0, mu_hat0 held fixed (computed torque), the same filtered trajectories f_nr, r_pr
as ARC (so every law sees the same smooth reference and the same (57) start), the same
torque limits and safety layer. With a = [a_f, a_p] an acceleration command and r' = rdot::

    u_r = M_r(beta_hat0) a + C_r(beta_hat0) r' + D_t(beta_hat0) + [w_f, Y_mu mu_hat0]
    tau = J^T u_r

(M_r a + C_r r' + D_t is :func:`~arc_force_control.core.task_space.y_beta` times beta_hat0).
The motion along the surface is a PD loop, each baseline with its own gains::

    a_p = r_pr'' + k_d (r_pr' - r_p') + k_p (r_pr - r_p)
    (hybrid: motion_kp, motion_kd; admittance: admittance_kp, admittance_kd)

``hybrid``: explicit PI force control along the normal with feedforward of the desired
force, and velocity damping, on the operational-space computed-torque law above (the
directions split as in Raibert and Craig's hybrid position/force control, whose scheme had no
inverse dynamics)::

    w_f = f_nr - k_pf e_f - k_if I_f,   a_f = -k_vf r_f',   e_f = f_n - f_nr,  I_f = int e_f

``admittance``: the admittance rule of ros2_controllers' admittance_controller along the
normal, a virtual mass-damper-spring driven by the force error that moves a normal position
reference x_a, tracked by its computed-torque PD loop (ros2_controllers hands it to a
joint position loop instead; the wrench felt by the robot is -f_n, its reference -f_nr)::

    m_a x_a'' + d_a x_a' + k_a (x_a - x_a0) = -(f_n - f_nr)
    a_f = x_a'' + k_d (x_a' - r_f') + k_p (x_a - r_f),   w_f = 0

x_a, x_a' start at the measured r_f, r_f' (the analogue of (57)), integrated by
semi-implicit Euler at the sample period. Contact lost: the hybrid law holds I_f (no
wind-up), the admittance keeps moving toward the surface, which is how it finds it again.
No estimate adapts; the diagnostics report the nominal values, no robust term (u_fs =
u_rs = 0), and NaN for the ARC internals these laws do not have (xi_f, z_p, V, ...).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

from .arc import ArcDiagnostics, ArcLaw, ArcState
from .surface import task_map
from .task_space import task_model, y_beta, y_mu

__all__ = ['BaselineLaw', 'BASELINE_MODES']

BASELINE_MODES = ('hybrid', 'admittance')


@dataclass(frozen=True)
class BaselineLaw(ArcLaw):
    """The hybrid or admittance law (``config.mode``); see the module docstring."""

    def restart(self, state: ArcState, t: float, q: Sequence[float], qd: Sequence[float],
                f_n: float, desired: tuple | None = None) -> ArcState:
        """Start the filters by (57), I_f = 0, and the admittance at the measured r_f, r_f'."""
        out = super().restart(state, t, q, qd, f_n, desired)
        task = task_map(t, q, qd, self.geometry, full=False)
        return out._replace(x_a=task.r[0], v_a=task.rdot[0], x_a0=task.r[0])

    @staticmethod
    def hold(start: ArcState, new: ArcState) -> ArcState:
        """Keep I_f and the admittance state of ``start`` for a saturated sample (anti-windup)."""
        return new._replace(I_f=start.I_f, z_p=start.z_p, x_a=start.x_a, v_a=start.v_a)

    def step(self, state: ArcState, t: float, q: Sequence[float], qd: Sequence[float],
             f_n: float, freeze: bool = False, dt: float | None = None
             ) -> tuple[tuple[float, float], ArcState, ArcDiagnostics]:
        """Compute the joint torque at time t and advance the state (as :meth:`ArcLaw.step`)."""
        t, f_n = float(t), float(f_n)
        q, qd = (float(q[0]), float(q[1])), (float(qd[0]), float(qd[1]))
        c = self.config
        dt = c.sample_period if dt is None else dt
        task = task_map(t, q, qd, self.geometry)
        model = task_model(task, q, qd)
        (r_f, r_p), (rdot_f, rdot_p) = task.r, task.rdot
        f_nr, f_nr_d, _, f_nd = state.force_filter.evaluate_with_desired(t)
        r_pr, r_pr_d, r_pr_dd, r_pd = state.motion_filter.evaluate_with_desired(t)
        e_f, e_p = f_n - f_nr, r_p - r_pr
        kp, kd = ((c.motion_kp, c.motion_kd) if c.mode == 'hybrid'
                  else (c.admittance_kp, c.admittance_kd))
        a_p = r_pr_dd + kd * (r_pr_d - rdot_p) + kp * (r_pr - r_p)
        x_a, v_a, i_f = state.x_a, state.v_a, state.I_f
        if c.mode == 'hybrid':
            w_f = f_nr - c.hybrid_force_kp * e_f - c.hybrid_force_ki * i_f
            a_f = -c.hybrid_normal_damping * rdot_f
            acc_a = 0.0
            i_next = i_f if freeze else i_f + dt * e_f
            x_next, v_next = x_a, v_a
        else:
            acc_a = (-e_f - c.admittance_damping * v_a
                     - c.admittance_stiffness * (x_a - state.x_a0)) / c.admittance_mass
            w_f = 0.0
            a_f = acc_a + kd * (v_a - rdot_f) + kp * (x_a - r_f)
            v_next = v_a + dt * acc_a
            x_next = x_a + dt * v_next
            i_next = i_f if freeze else i_f + dt * e_f
        b = tuple(c.beta_hat0)
        yb = y_beta(model, (a_f, a_p), task.rdot)
        ym = y_mu(f_n, rdot_p)
        u_r = tuple(yb[i][0] * b[0] + yb[i][1] * b[1] + yb[i][2] * b[2] + ym[i] * c.mu_hat0
                    + (w_f if i == 0 else 0.0) for i in (0, 1))
        (j11, j12), (j21, j22) = task.J
        tau = (j11 * u_r[0] + j21 * u_r[1], j12 * u_r[0] + j22 * u_r[1])
        new_state = state._replace(I_f=i_next, x_a=x_next, v_a=v_next, t=t)
        v = tuple(c.vartheta_hat0)
        nan = math.nan  # the ARC law's internals that these laws do not have
        diag = ArcDiagnostics(
            t, r_f, r_p, rdot_f, rdot_p, f_n, r_pd, r_pr, f_nd, f_nr, e_p, e_f,
            nan, nan, i_f, nan, nan, 0.0, nan, nan, nan, nan, nan, 0.0, nan, nan, 0.0, 0.0,
            u_r[0], u_r[1], tau[0], tau[1], c.theta_hat0, b[0], b[1], b[2], c.mu_hat0,
            v[0], v[1], v[2], nan)
        return tau, new_state, diag
