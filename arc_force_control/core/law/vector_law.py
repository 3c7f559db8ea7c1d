"""
The ARC law of Section III in vector form, for every robot: n task coordinates, m = 1 surface.

Every motion quantity is a vector and the model comes through two interfaces, so the one law
runs on any arm and on Section IV's SCARA alike:

* the task coordinates (:mod:`~arc_force_control.core.models.task_coordinates`): r, rdot = J_r qd +
  h_t, dJ_r/dt, dh_t/dt, and which rows are velocities only (a 7-joint arm's null-space row);
* the joint dynamics (:mod:`~arc_force_control.core.models.joint_dynamics`): the Slotine-Li
  regressor Y and the known part k, M qr_dd + C qr_d + g = Y beta + k.

Symbols (Section III): e_f = f_n - f_nr, I_f = int e_f, xi_f = e_f + D_1 I_f (16),
epsilon = df_nr/dt - D_1 e_f (18), u_f = u_fa + u_fs (20)-(21) the force control function for
rdot_f (:mod:`~arc_force_control.core.law.force_loop`); e_p = r_p - r_pr, z_p the compensator
state (29), u_p = dr_pr/dt - y_p (34); u_1d = [u_f, u_p], z_2 = rdot - u_1d; u_r = u_ra +
u_rs (44) the task-space input; tau = J_r^T u_r the joint torque. theta = K_f = 1/K_e, beta
the robot parameters, mu the surface friction, vartheta = K_e beta (43).

The task-space terms of (44) are never formed as M_r, C_r: with the joint references::

    qr_d  = J_r^-1 (u_1d - h_t)
    qr_dd = J_r^-1 (z_v - dh_t/dt - dJ_r/dt qr_d)

    Y_beta beta + f_beta = M_r (z_v - dh_t/dt) + C_r (u_1d - h_t) + G_r
                         = J_r^-T (Y(q, qd, qr_d, qr_dd) beta + k)             (7)

and M_r [Y_2 K_e rdot_f, 0]^T = J_r^-T (Y_M(q, a_1) beta + k_M(q, a_1)) K_e Y_2 rdot_f with
a_1 = J_r^-1 e_1, so Y_vartheta vartheta of (43) has vartheta = K_e beta and, when part of
the model is known (k != 0), one more component K_e (last). Friction (6): the tangential rows
of L_r f_n are mu |f_n| along the sliding direction, Y_mu = sign(f_n) f_n d with d the unit
tangential velocity (sign(rdot_p) for the SCARA).

Per motion row the compensator (29) is the scalar one of the configuration (the same A_p,
B_p, C_p, D_p on every position row); a velocity-only row has no compensator and
u_p = -k_null nu-error: the null-space row pulls the arm toward its posture at the start,
u_n = -k_null z^T (q - q_0), with du_n/dt = -k_null (dz/dt^T (q - q_0) + z^T qd).

Modes (Section IV): ``arc``, the full law, discontinuous projection for beta, mu, vartheta
and the continuous projection (61) for theta; ``drc``, the same law with every estimate
frozen at its initial value (P_theta = 0); ``ac``, u_fs = u_rs = 0, no projection and no
modification (P_theta = -Gamma_theta tau_f). And two classic baselines a user would
otherwise pick, on the *nominal* model (beta_hat0, mu_hat0 held fixed: computed torque), with
the same filtered trajectories, (57) start, limits and safety layer as ARC, a an acceleration
command in task coordinates::

    u_r = J_r^-T (Y(q, qd, rdot, a) beta_hat0 + k) + [w_f, Y_mu mu_hat0]
    a_p = r_pr'' + k_d (r_pr' - r_p') + k_p (r_pr - r_p)    (each law its own k_p, k_d)

``hybrid``: explicit PI force control along the normal with feedforward of the desired
force, and velocity damping (the directions split as in Raibert and Craig's hybrid
position/force control, whose scheme had no inverse dynamics)::

    w_f = f_nr - k_pf e_f - k_if I_f,   a_f = -k_vf r_f'

``admittance``: the admittance rule of ros2_controllers' admittance_controller along the
normal, a virtual mass-damper-spring driven by the force error that moves a normal position
reference x_a, tracked by the computed-torque PD loop (ros2_controllers hands it to a joint
position loop instead; the wrench felt by the robot is -f_n, its reference -f_nr)::

    m_a x_a'' + d_a x_a' + k_a (x_a - x_a0) = -(f_n - f_nr)
    a_f = x_a'' + k_d (x_a' - r_f') + k_p (x_a - r_f),   w_f = 0

x_a, x_a' start at the measured r_f, r_f' (the analogue of (57)), integrated by semi-implicit
Euler. Contact lost: the hybrid law holds I_f (no wind-up), the admittance keeps moving
toward the surface, which is how it finds it again. No estimate adapts; the diagnostics
report the nominal values, no robust term, and NaN for the ARC internals these laws do not
have (xi_f, z_p, V, ...).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from math import sqrt
from typing import NamedTuple

import numpy as np

from . import small_linalg
from .force_loop import force_control, force_loop, lyapunov_p
from .projection import clip, outer_bounds
from .trajectories import desired_force, desired_motion, FilteredTrajectory, Harmonic

__all__ = ['VectorGains', 'VectorState', 'VectorDiagnostics', 'VectorLaw', 'LAW_MODES',
           'task_regressors', 'nominal_task_inertia', 'SingularPosture']

LAW_MODES = ('arc', 'drc', 'ac', 'hybrid', 'admittance')


class SingularPosture(ValueError):
    """The task Jacobian J_r is too ill-conditioned for the law to run (near a singularity)."""


def task_regressors(dynamics, jinv: np.ndarray, k, q: np.ndarray, qd: np.ndarray,
                    u_1d: np.ndarray, z_v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return Y_beta (n, p) and f_beta (n,) of (7) at the joint references.

    qr_d = J_r^-1 (u_1d - h_t), qr_dd = J_r^-1 (z_v - dh_t/dt - dJ_r/dt qr_d), then
    Y_beta beta + f_beta = J_r^-T (Y(q, qd, qr_d, qr_dd) beta + k): M_r (z_v - dh_t/dt) +
    C_r (u_1d - h_t) + G_r without forming M_r or C_r. ``k``: TaskKinematics, ``jinv`` its
    J_r^-1.
    """
    if k.h_t is None:   # a fixed surface: h_t = dh_t/dt = 0
        qr_d = jinv @ u_1d
        qr_dd = jinv @ (z_v - k.Jdot @ qr_d)
    else:
        qr_d = jinv @ (u_1d - k.h_t)
        qr_dd = jinv @ (z_v - k.hdot_t - k.Jdot @ qr_d)
    y, known = dynamics.regressor(q, qd, qr_d, qr_dd)
    jt = jinv.T
    return jt @ y, (jt @ known if dynamics.has_known_part else known)


def nominal_task_inertia(task, dynamics, q: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """
    Return M_r = J_r^-T M(q) J_r^-1 (n, n) with the parameters pi_0 + P beta, symmetrized.

    Any robot: ``task`` its task coordinates, ``dynamics`` its joint dynamics' regressors.
    """
    jinv = np.linalg.inv(task.evaluate(0.0, q, np.zeros(len(q))).J)
    cols = []
    for a in jinv.T:     # M J_r^-1, column by column: M a = Y_M(a) beta + k_M(a)
        y, known = dynamics.inertia(q, a)
        cols.append(y @ beta + known)
    m_r = jinv.T @ np.column_stack(cols)
    return 0.5 * (m_r + m_r.T)


def _array(x, n=None) -> np.ndarray:
    a = np.array(x, dtype=float).reshape(-1)
    if n is not None and a.size == 1 and n > 1:
        a = np.full(n, float(a[0]))
    return a


@dataclass(frozen=True)
class VectorGains:
    """
    The law's gains, bounds and initial estimates with vector sizes resolved.

    Scalars as in :class:`~arc_force_control.core.config.params.ControllerConfig` (same names and
    units); vectors: ``disturbance_bound`` (n,) per task row [N or N m]; ``gamma_beta``,
    ``beta_min``, ``beta_max``, ``beta_hat0`` (p,); ``gamma_vartheta``, ``vartheta_min``,
    ``vartheta_max``, ``vartheta_hat0`` (p or p + 1,). ``k_z`` and ``k_rs``: K_z and K_rs of
    (44), diagonal (n,) or full symmetric positive definite (n, n).

    ``robust_metric``: None, or Lambda (n, n) symmetric positive definite, the metric of the
    robust term's norm (below); None is the identity (Section IV).

    ``motion_metric``: None, or S (n_p, n_p) symmetric positive definite over the position
    rows: the compensators' Lyapunov matrix is P_xi_p (x) S with Q_xi_p (x) S in (33) (the
    same compensator on every row makes the stacked equation separate so), and
    u_r^l = S (B^T P_xi_p x) row by row. None is the identity (Section IV).
    """

    mode: str
    sample_period: float
    d1: float
    d2: float
    w_f: float
    eps_f: float
    h_f_eps0: float
    delta_e: float
    a_p: float
    b_p: float
    c_p: float
    d_p: float
    q_xi_p: float
    k_z: np.ndarray
    k_rs: np.ndarray
    phi_z: float
    disturbance_bound: np.ndarray
    gamma_theta: float
    gamma_beta: np.ndarray
    gamma_mu: float
    gamma_vartheta: np.ndarray
    theta_min: float
    theta_max: float
    theta_n: float
    w_theta: float
    eps_theta: float
    beta_min: np.ndarray
    beta_max: np.ndarray
    mu_min: float
    mu_max: float
    vartheta_min: np.ndarray
    vartheta_max: np.ndarray
    theta_hat0: float
    beta_hat0: np.ndarray
    mu_hat0: float
    vartheta_hat0: np.ndarray
    filter_omega: float
    null_gain: float = 0.0
    motion_kp: float = 0.0
    motion_kd: float = 0.0
    hybrid_force_kp: float = 0.0
    hybrid_force_ki: float = 0.0
    hybrid_normal_damping: float = 0.0
    admittance_kp: float = 0.0
    admittance_kd: float = 0.0
    admittance_mass: float = 1.0
    admittance_damping: float = 0.0
    admittance_stiffness: float = 0.0
    robust_metric: np.ndarray | None = None
    motion_metric: np.ndarray | None = None
    max_condition: float = math.inf

    @classmethod
    def from_controller(cls, config, **changes) -> 'VectorGains':
        """Return the gains of a SCARA :class:`ControllerConfig` (n = 2, p = 3)."""
        c = config
        names = [f for f in cls.__dataclass_fields__
                 if f not in ('null_gain', 'robust_metric', 'motion_metric')]
        values = {f: getattr(c, f) for f in names}
        for f in ('k_z', 'k_rs', 'gamma_beta', 'gamma_vartheta', 'beta_min', 'beta_max',
                  'vartheta_min', 'vartheta_max', 'beta_hat0', 'vartheta_hat0'):
            values[f] = _array(values[f])
        values['disturbance_bound'] = _array(c.disturbance_bound, 2)
        values.update(changes)
        return cls(**values)

    @property
    def theta_tilde_max(self) -> float:
        """Largest |theta_hat - theta| with theta_hat in Omega'' (62-i), theta in Omega."""
        outer = (1.0 + self.eps_theta) / self.w_theta
        return max(self.theta_n + outer - self.theta_min,
                   self.theta_max - (self.theta_n - outer))


class VectorState(NamedTuple):
    """
    What the law carries from one sample to the next.

    The filtered trajectories f_nr and r_pr (one per position row), started by (57); I_f [N s]
    of (15); z_p the compensator states (29); the estimates; the time of the last sample the
    law computed; q0 the posture at the start (the null-space row's); the admittance
    baseline's normal reference x_a, its rate and its start (0 for the other laws).
    """

    force_filter: FilteredTrajectory
    motion_filters: tuple
    I_f: float
    z_p: np.ndarray
    theta_hat: float
    beta_hat: np.ndarray
    mu_hat: float
    vartheta_hat: np.ndarray
    t: float
    q0: np.ndarray
    x_a: float = 0.0
    v_a: float = 0.0
    x_a0: float = 0.0


class VectorDiagnostics(NamedTuple):
    """Internals of one sample (SI units); vectors over task rows or parameters."""

    t: float
    r: np.ndarray
    rdot: np.ndarray
    f_n: float
    f_nd: float
    f_nr: float
    e_f: float
    xi_f: float
    epsilon: float
    I_f: float
    u_f: float
    u_fs: float
    r_pd: np.ndarray
    r_pr: np.ndarray
    e_p: np.ndarray
    z_p: np.ndarray
    u_p: np.ndarray
    z2: np.ndarray
    Y1: float
    Y2: float
    P_theta: float
    h_f: float
    h_z: float
    u_rs: np.ndarray
    u_r: np.ndarray
    tau: np.ndarray
    theta_hat: float
    beta_hat: np.ndarray
    mu_hat: float
    vartheta_hat: np.ndarray
    V: float


class VectorLaw:
    """
    One sample of the vector-form law: its result is a function of the state and the measurements.

    :meth:`step` never changes its arguments. The object keeps two memos that do not change
    any result: the motion filters' arrays (rebuilt when the filters change) and, in the
    model, pinocchio's workspace and the last gravity regressor. So one law object serves
    one thread.

    Parameters
    ----------
    task : TaskCoordinates
        ``evaluate(t, q, qd)``, ``n``, ``velocity_rows``, ``tangential_rows``.
    dynamics : JointDynamics
        ``regressor``, ``inertia``, ``has_known_part``.
    gains : VectorGains
    force, motion : desired trajectories
        f_nd and one r_pd per position row of r_p (velocity-only rows have none).

    """

    def __init__(self, task, dynamics, gains: VectorGains, force=None, motion=None) -> None:
        if gains.mode not in LAW_MODES:
            raise ValueError(f'mode {gains.mode!r} is not one of {", ".join(LAW_MODES)}')
        self.task, self.dynamics, self.gains = task, dynamics, gains
        n = task.n
        self.n = n
        self._vel = tuple(task.velocity_rows)
        self._pos = tuple(i for i in range(1, n) if i not in self._vel)
        self._tan = tuple(task.tangential_rows)
        self._pos_idx = np.array(self._pos, dtype=int)
        # contiguous position rows (every arm here: 1..5) index as a slice, cheaper
        if self._pos == tuple(range(self._pos[0], self._pos[-1] + 1)):
            self._pos_idx = slice(self._pos[0], self._pos[-1] + 1)
        self._bank_key, self._bank = None, None
        self._jinv_key, self._jinv = None, None   # J_r^-1 of the last sample (inverse_at)
        self._jinv_t = 0.0                        # and its time
        self._pos_u = np.array(self._pos, dtype=int) - 1   # the position rows within u_p
        self._tan_idx = np.array(self._tan, dtype=int)
        if isinstance(self._pos_idx, slice):
            self._pos_u = slice(self._pos[0] - 1, self._pos[-1])
        if self._tan == tuple(range(self._tan[0], self._tan[-1] + 1)):
            self._tan_idx = slice(self._tan[0], self._tan[-1] + 1)
        p = len(gains.beta_hat0)
        pv = p + (1 if dynamics.has_known_part else 0)
        for name in ('k_z', 'k_rs'):
            shape = np.shape(getattr(gains, name))
            if shape not in ((n,), (n, n)):
                raise ValueError(f'{name} has shape {shape}, the law needs ({n},) or ({n}, {n})')
        if gains.robust_metric is not None and np.shape(gains.robust_metric) != (n, n):
            raise ValueError(f'robust_metric has shape {np.shape(gains.robust_metric)}, the law '
                             f'needs ({n}, {n})')
        for name, size in (('disturbance_bound', n),
                           ('gamma_beta', p), ('beta_min', p), ('beta_max', p),
                           ('gamma_vartheta', pv), ('vartheta_min', pv), ('vartheta_max', pv),
                           ('vartheta_hat0', pv)):
            if len(getattr(gains, name)) != size:
                raise ValueError(f'{name} has {len(getattr(gains, name))} entries, the law '
                                 f'needs {size}')
        if force is None:
            force = desired_force(gains)
        if motion is None:
            motion = (desired_motion(gains),)
        if len(motion) != len(self._pos):
            raise ValueError(f'{len(motion)} desired motions for {len(self._pos)} position rows')
        self._fd, self._rd = force, tuple(motion)
        pm = lyapunov_p(gains)
        self._p = (float(pm[1, 0]), float(pm[1, 1]))
        self._theta_bounds = outer_bounds(gains.theta_n, gains.w_theta, gains.eps_theta)
        self._theta_tilde_max = gains.theta_tilde_max
        g = gains
        self._db = g.beta_max - g.beta_min
        self._dmu = g.mu_max - g.mu_min
        self._dv = g.vartheta_max - g.vartheta_min
        self._delta1 = g.delta_e / g.theta_min
        # the ranges of [beta, mu, vartheta] in the order of the stacked regressor H
        self._ranges = np.concatenate((self._db, [self._dmu], self._dv))
        # |beta| <= beta_abs on Omega_beta, and the known part weighs 1: |[beta, 1]|
        self._beta_abs = np.maximum(np.abs(g.beta_min), np.abs(g.beta_max))
        if dynamics.has_known_part:
            self._beta_abs = np.append(self._beta_abs, 1.0)
        # the estimates [beta, mu, vartheta] stacked as H's columns: rates and bounds
        nb, nv = len(g.beta_hat0), len(g.vartheta_hat0)
        self._gamma = np.concatenate((np.broadcast_to(g.gamma_beta, (nb,)), [g.gamma_mu],
                                      np.broadcast_to(g.gamma_vartheta, (nv,))))
        self._est_lo = np.concatenate((np.broadcast_to(g.beta_min, (nb,)), [g.mu_min],
                                       np.broadcast_to(g.vartheta_min, (nv,))))
        self._est_hi = np.concatenate((np.broadcast_to(g.beta_max, (nb,)), [g.mu_max],
                                       np.broadcast_to(g.vartheta_max, (nv,))))
        self._kz = self._gain(gains.k_z)
        self._krs = self._gain(gains.k_rs)
        lam = gains.robust_metric
        self._metric = None if lam is None else np.asarray(lam, dtype=float)
        # |z^T d| <= ||z||_Lambda ||d||_Lambda^-1 and ||d||^2_Lambda^-1 <= r^T |Lambda^-1| r
        # for |d_i| <= r_i: the bound of the robust term in the metric Lambda
        self._metric_inv_abs = None if lam is None else np.abs(np.linalg.inv(self._metric))
        mm = gains.motion_metric
        if mm is not None and np.shape(mm) != (len(self._pos),) * 2:
            raise ValueError(f'motion_metric has shape {np.shape(mm)}, the law needs '
                             f'({len(self._pos)}, {len(self._pos)})')
        if mm is not None and not np.allclose(mm, np.transpose(mm), rtol=1e-12, atol=0.0):
            raise ValueError('motion_metric must be symmetric (a metric of the motion rows)')
        self._S = None if mm is None else np.asarray(mm, dtype=float)
        self._Q = np.kron(pm, np.eye(len(self._pos)) if self._S is None else self._S)
        e1 = np.zeros(n)
        e1[0] = 1.0
        self._e1 = e1

    @staticmethod
    def _gain(k) -> tuple:
        """Return ('diag', k) for a vector gain, ('full', K) for a matrix one."""
        k = np.asarray(k, dtype=float)
        return ('diag', k) if k.ndim == 1 else ('full', k)

    @staticmethod
    def _apply(gain: tuple, z: np.ndarray) -> np.ndarray:
        return gain[1] * z if gain[0] == 'diag' else gain[1] @ z

    # ------------------------------------------------------------------ initialization
    def desired(self, origin: float = 0.0) -> tuple:
        """Return the configured desired trajectories (force, motions), begun at ``origin``."""
        return (self._fd.shifted(origin), tuple(m.shifted(origin) for m in self._rd))

    def initial_state(self, t: float, q, qd, f_n: float, origin: float = 0.0) -> VectorState:
        """State at the first sample by Lemma 4 and (57): V(t) = 0."""
        g = self.gains
        state = VectorState(None, (), 0.0, np.zeros(len(self._pos)), g.theta_hat0,
                            np.array(g.beta_hat0, float), g.mu_hat0,
                            np.array(g.vartheta_hat0, float), t, np.array(q, float))
        return self.restart(state, t, q, qd, f_n, self.desired(origin))

    def restart(self, state: VectorState, t: float, q, qd, f_n: float,
                desired: tuple | None = None) -> VectorState:
        """Re-initialize the filters and integrators by (57), keeping the estimates."""
        g = self.gains
        if desired is None:
            desired = ((state.force_filter.desired,
                        tuple(m.desired for m in state.motion_filters))
                       if state.force_filter is not None else (self._fd, self._rd))
        k = self.task.evaluate(t, q, qd)
        theta = clip(state.theta_hat, *self._theta_bounds)
        force = FilteredTrajectory.start(desired[0], g.filter_omega, t, f_n, k.rdot[0] / theta)
        motion = tuple(FilteredTrajectory.start(d, g.filter_omega, t, k.r[i], k.rdot[i])
                       for d, i in zip(desired[1], self._pos))
        out = state._replace(force_filter=force, motion_filters=motion, I_f=0.0,
                             z_p=np.zeros(len(self._pos)), t=t)
        if g.mode == 'admittance':
            out = out._replace(x_a=float(k.r[0]), v_a=float(k.rdot[0]), x_a0=float(k.r[0]))
        return out

    def retarget(self, state: VectorState, t: float, force=None,
                 motion: dict | None = None) -> VectorState:
        """
        Follow new desired trajectories from time t without a jump (the SCARA law's retarget).

        ``force``: the new f_nd trajectory; ``motion``: {index among the position rows: the
        new r_pd trajectory}. Each filter changed restarts on its new desired trajectory
        with x_r(t) and dx_r/dt(t) kept (its own values), and I_f, z_p are kept: the errors
        and the compensator state are the same just before and after.
        """
        omega = self.gains.filter_omega
        out = state
        if force is not None:
            x, xd, _ = state.force_filter.evaluate(t)
            out = out._replace(force_filter=FilteredTrajectory.start(force, omega, t, x, xd))
        if motion:
            filters = list(out.motion_filters)
            for i, desired in motion.items():
                x, xd, _ = filters[i].evaluate(t)
                filters[i] = FilteredTrajectory.start(desired, omega, t, x, xd)
            out = out._replace(motion_filters=tuple(filters))
        return out

    @staticmethod
    def hold(start: VectorState, new: VectorState) -> VectorState:
        """Return ``new`` with the estimates and integrators of ``start`` (anti-windup)."""
        return new._replace(I_f=start.I_f, z_p=start.z_p, theta_hat=start.theta_hat,
                            beta_hat=start.beta_hat, mu_hat=start.mu_hat,
                            vartheta_hat=start.vartheta_hat, x_a=start.x_a, v_a=start.v_a)

    # ------------------------------------------------------------------ pieces
    def force_control(self, eps: float, xi_f: float, theta: float):
        """Return u_f of Eqs. (20)-(21) and its partials (the SCARA law's function)."""
        return force_control(self.gains, self._theta_tilde_max, eps, xi_f, theta)

    def _filtered_motion(self, filters: tuple, t: float) -> tuple:
        """
        Return r_pr, dr_pr/dt, d2r_pr/dt2 and r_pd (each over the position rows) at t.

        :meth:`FilteredTrajectory.evaluate_with_desired` row by row, in arrays at once when
        every desired motion is a :class:`Harmonic` (the arm's path); the arrays are built
        once per filter set (a restart or a new reference makes a new one).
        """
        if filters is not self._bank_key:
            self._bank_key = filters
            self._bank = None
            # (one row: the filter's own scalar evaluation is cheaper than the arrays)
            if len(filters) > 1 and all(type(m.desired) is Harmonic for m in filters):
                rows = ((m.omega, m.t0, m.delta0, m.delta_dot0, m.desired.offset,
                         m.desired.amplitude, m.desired.omega, m.desired.phase, m.desired.origin)
                        for m in filters)
                w, t0, d0, dd0, off, amp, wd, phase, origin = (np.array(c, dtype=float)
                                                               for c in zip(*rows))
                b = dd0 + w * d0
                # the filter's transient (a + c tau) e^(-w tau) per derivative, stacked:
                # r_pr, dr_pr/dt, d2r_pr/dt2 = harmonic + (C0 + C1 tau) e^(-w tau)
                c0 = np.stack((d0, dd0, -w * (b + dd0)))
                c1 = np.stack((b, -w * b, w * w * b))
                self._bank = (-w, t0, wd, wd * origin - phase, off, amp, amp * wd,
                              amp * wd * wd, c0, c1)
        if self._bank is None:
            ev = np.array([m.evaluate_with_desired(t) for m in filters])
            return ev[:, 0], ev[:, 1], ev[:, 2], ev[:, 3]
        neg_w, t0, wd, shift, off, amp, amp_w, amp_ww, c0, c1 = self._bank
        tau = t - t0
        arg = wd * t - shift
        c = np.cos(arg)
        x = off + amp * c
        out = (c0 + c1 * tau) * np.exp(neg_w * tau)
        out[0] += x
        out[1] -= amp_w * np.sin(arg)
        out[2] -= amp_ww * c
        return out[0], out[1], out[2], x

    def _motion(self, state: VectorState, t: float, k, q: np.ndarray, qd: np.ndarray):
        """Return r_pr, r_pd, e_p, dz_p/dt (29), u_p (34) and du_p/dt over the motion rows."""
        g = self.gains
        r_pr, r_pr_d, r_pr_dd, r_pd = self._filtered_motion(state.motion_filters, t)
        pos = self._pos_idx
        e_p = k.r[pos] - r_pr
        # (29) dz_p/dt = A_p z_p + B_p e_p, y_p = C_p z_p + D_p e_p (each position row)
        z_p_dot = g.a_p * state.z_p + g.b_p * e_p
        y_p = g.c_p * state.z_p + g.d_p * e_p
        # (34) u_p = dr_pr/dt - y_p and its derivative from the measurements
        u = r_pr_d - y_p
        u_dot = r_pr_dd - (g.c_p * z_p_dot + g.d_p * (k.rdot[pos] - r_pr_d))
        if not self._vel:
            return r_pr, r_pd, e_p, z_p_dot, u, u_dot
        u_p, u_p_dot = np.zeros(self.n - 1), np.zeros(self.n - 1)
        u_p[self._pos_u] = u
        u_p_dot[self._pos_u] = u_dot
        for i in self._vel:   # null-space posture: u_n = -k_null z^T (q - q0)
            dq = q - state.q0
            u_p[i - 1] = -g.null_gain * (k.J[i] @ dq)
            u_p_dot[i - 1] = -g.null_gain * (k.Jdot[i] @ dq + k.J[i] @ qd)
        return r_pr, r_pd, e_p, z_p_dot, u_p, u_p_dot

    def _friction_direction(self, rdot: np.ndarray) -> np.ndarray:
        """Return the unit sliding direction on the tangential rows (one row: sign(rdot_p))."""
        d = np.zeros(self.n)
        if len(self._tan) == 1:   # one row: v / |v| is sign(v)
            i = self._tan[0]
            v = float(rdot[i])
            d[i] = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
            return d
        v = rdot[self._tan_idx]
        norm = sqrt(float(v @ v))
        if norm > 0.0:
            d[self._tan_idx] = v / norm
        return d

    def _inertia_image(self, jinv, q, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return J_r^-T Y_M(q, J_r^-1 v) and J_r^-T k_M: M_r v column by parameter."""
        y, known = self.dynamics.inertia(q, jinv @ v)
        jt = jinv.T
        return jt @ y, (jt @ known if self.dynamics.has_known_part else known)

    def inverse_at(self, q: np.ndarray, t: float | None = None) -> np.ndarray:
        """
        Return J_r^-1 (n, n) at the configuration q (float array (n,)) and time t.

        The last sample's own when the law ran at these q (and t: the same bits; the online
        certificate reuses it after the command went out), else computed at t, by default
        the last sample's time (a fixed surface's J_r does not depend on t; the SCARA's
        rotating one does). Read-only. It does not check the posture: a singular J_r gives
        non-finite entries.
        """
        t = self._jinv_t if t is None else t
        if q.tobytes() == self._jinv_key and t == self._jinv_t:
            return self._jinv
        return small_linalg.inv(self.task.evaluate(t, q, np.zeros(self.n)).J)

    # ------------------------------------------------------------------ one sample
    def _inverse(self, jac: np.ndarray) -> np.ndarray:
        """Return J_r^-1; SingularPosture if cond_1(J_r) exceeds ``max_condition``."""
        try:
            jinv = small_linalg.inv(jac)   # non-finite when J_r is singular (numpy may warn)
        except (FloatingPointError, RuntimeWarning) as exc:   # numpy set to raise
            raise SingularPosture(f'J_r is singular: {exc}') from exc
        # the 1-norm condition number, from the inverse the law needs anyway; NaN refused
        sums = np.abs((jac, jinv)).sum(axis=1).max(axis=1)
        cond = sums[0] * sums[1]
        if not cond <= self.gains.max_condition:
            raise SingularPosture(f'cond_1(J_r) = {cond:.4g} exceeds max_condition = '
                                  f'{self.gains.max_condition:g}: too near a singularity')
        return jinv

    def step(self, state: VectorState, t: float, q, qd, f_n: float, freeze: bool = False,
             dt: float | None = None) -> tuple[np.ndarray, VectorState, VectorDiagnostics]:
        """
        Compute the joint torque (n,) for the sample at t and the next state.

        ``state`` is not changed. ValueError for a non-finite measurement or a wrong shape,
        SingularPosture (a ValueError) near a singularity: no result, the caller keeps its
        state and commands its safe torque.
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        if q.shape != (self.n,) or qd.shape != (self.n,):
            raise ValueError(f'expected {self.n} joint positions and velocities, got shapes '
                             f'{q.shape}, {qd.shape}')
        # one product carries any NaN or infinity of q, qd into a non-finite scalar
        if not (math.isfinite(t) and math.isfinite(f_n) and math.isfinite(q @ q + qd @ qd)):
            raise ValueError(f'a non-finite measurement at t = {t!r}: the law does not run')
        if self.gains.mode in ('hybrid', 'admittance'):
            return self._baseline_step(state, t, q, qd, f_n, freeze, dt)
        g = self.gains
        t, f_n = float(t), float(f_n)
        robust = g.mode != 'ac'
        adapt = g.mode != 'drc' and not freeze
        dt = g.sample_period if dt is None else dt
        k = self.task.evaluate(t, q, qd)
        rdot_f = float(k.rdot[0])
        f_nr, f_nr_d, f_nr_dd, f_nd = state.force_filter.evaluate_with_desired(t)
        theta = state.theta_hat

        # --- force, Section 3.3: (15)-(25), (40), (58), (61), as the SCARA's law
        e_f, xi_f, eps, p_theta, u_f, u_fs, h_f, y1, y2 = force_loop(
            g, self._theta_tilde_max, f_n, (f_nr, f_nr_d, f_nr_dd), state.I_f, theta, robust,
            adapt)

        # --- motion, Section 3.4
        r_pr, r_pd, e_p, z_p_dot, u_p, u_p_dot = self._motion(state, t, k, q, qd)

        # --- backstepping, Section 3.5
        u_1d, z_v = np.empty(self.n), np.empty(self.n)
        u_1d[0], u_1d[1:] = u_f, u_p
        z2 = k.rdot - u_1d
        z_v[0], z_v[1:] = y1, u_p_dot              # (42)
        jinv = self._inverse(k.J)
        jinv.setflags(write=False)   # shared with inverse_at's callers: read-only
        self._jinv_key, self._jinv, self._jinv_t = q.tobytes(), jinv, t
        yb, fb = task_regressors(self.dynamics, jinv, k, q, qd, u_1d, z_v)
        d = self._friction_direction(k.rdot)
        sgn = 1.0 if f_n > 0.0 else (-1.0 if f_n < 0.0 else 0.0)
        ym = sgn * f_n * d                              # (6) Y_mu
        fm = f_n * self._e1                             # (6) f_mu
        # M_r e_1 per parameter: J_r^-T Y_M(q, J_r^-1 e_1)
        m1, m1_known = self._inertia_image(jinv, q, self._e1)
        gv = y2 * rdot_f
        mk = (np.concatenate((m1, m1_known[:, None]), axis=1)
              if self.dynamics.has_known_part else m1)   # [M_r e_1 per parameter, known]
        yv = gv * mk
        b, v, mu = state.beta_hat, state.vartheta_hat, state.mu_hat
        # H = [Y_beta, Y_mu, Y_vartheta]: every regressor of an estimate, side by side
        p = len(b)
        H = np.empty((self.n, p + 1 + len(v)))
        H[:, :p], H[:, p], H[:, p + 1:] = yb, ym, yv
        est = np.empty(H.shape[1])
        est[:p], est[p], est[p + 1:] = b, mu, v
        # (44) u_r^l = [w_f xi_f, B^T P x_xi_p per position row, 0 on velocity rows]
        ul = np.zeros(self.n)
        ul[0] = g.w_f * xi_f
        bpx = self._p[0] * state.z_p + self._p[1] * e_p
        ul[self._pos_idx] = bpx if self._S is None else self._S @ bpx
        # (44) u_ra = Y_beta beta_hat + f_beta + f_mu + Y_mu mu_hat + Y_vartheta vartheta_hat
        #             - u_r^l - K_z z_2
        u_ra = H @ est + fb + fm - ul - self._apply(self._kz, z2)
        if robust:
            # (55) h_z >= |Y_beta b~ + Y_mu mu~ + Y_vartheta v~ + Delta~_2| per row, Delta~_2 =
            # -M_r [Y_2, 0]^T Delta_1 + Delta_2, |M_r e_1| <= |M_r^(k) e_1| |beta|_max + known
            m_col = np.abs(mk) @ self._beta_abs
            rows = (np.abs(H) @ self._ranges + m_col * abs(y2) * self._delta1
                    + g.disturbance_bound)
            # u_rs, method 2 of [12] in the metric Lambda (docs: the identity for the SCARA):
            # -K_rs z_2 inside ||z_2||_Lambda <= delta_b = phi_z / (h_z + 1), plus
            # -h_z (1 - delta_b / ||z_2||) Lambda z_2 / ||z_2|| outside it
            u_rs = -self._apply(self._krs, z2)
            if self._metric is None:
                h_z = sqrt(float(rows @ rows))
                lz = z2
            else:
                h_z = sqrt(float(rows @ self._metric_inv_abs @ rows))
                lz = self._metric @ z2
            norm = sqrt(float(z2 @ lz))
            delta_b = g.phi_z / (h_z + 1.0)
            if norm > delta_b:
                u_rs = u_rs - (h_z * (1.0 - delta_b / norm) / norm) * lz
        else:
            h_z, u_rs = 0.0, np.zeros(self.n)
        u_r = u_ra + u_rs
        tau = k.J.T @ u_r

        # V of (38) with the estimates: z2^T M_r z2 / 2 = qz^T M qz / 2, qz = J_r^-1 z2
        ke, ke_known = self.dynamics.kinetic(q, jinv @ z2)
        # V_p = [z_p; e_p]^T (P kron S) [z_p; e_p] / 2, S the motion metric (or I)
        x = np.concatenate((state.z_p, e_p))
        v_p = 0.5 * float(x @ (self._Q @ x))
        lyap = 0.5 * g.w_f * theta * xi_f * xi_f + v_p + float(ke @ b) + ke_known

        # --- adaptation (58), (61), forward Euler over the sample
        if adapt:
            theta_n = theta + dt * p_theta
            grad = z2 @ H      # [Y_beta^T z2, Y_mu^T z2, Y_vartheta^T z2]
            est_n = est - dt * self._gamma * grad
            if robust:     # (61): each estimate projected into its box
                theta_n = clip(theta_n, *self._theta_bounds)
                est_n = np.minimum(np.maximum(est_n, self._est_lo), self._est_hi)
            beta_n, mu_n, vart_n = est_n[:p], float(est_n[p]), est_n[p + 1:]
        else:
            theta_n, beta_n, mu_n, vart_n = theta, b, mu, v
        if freeze:
            i_f, z_p = state.I_f, state.z_p
        else:
            i_f, z_p = state.I_f + dt * e_f, state.z_p + dt * z_p_dot
        new = VectorState(state.force_filter, state.motion_filters, i_f, z_p, theta_n, beta_n,
                          mu_n, vart_n, t, state.q0, state.x_a, state.v_a, state.x_a0)
        diag = VectorDiagnostics(t, k.r, k.rdot, f_n, f_nd, f_nr, e_f, xi_f, eps, state.I_f,
                                 u_f, u_fs, r_pd, r_pr, e_p, state.z_p, u_p, z2, y1, y2,
                                 p_theta, h_f, h_z, u_rs, u_r, tau, theta, b, mu, v, lyap)
        return tau, new, diag

    def _baseline_step(self, state, t, q, qd, f_n, freeze, dt):
        """Compute the hybrid or admittance baseline on the nominal model (beta_hat0, mu_hat0)."""
        g = self.gains
        t, f_n = float(t), float(f_n)
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        dt = g.sample_period if dt is None else dt
        k = self.task.evaluate(t, q, qd)
        r_f, rdot_f = float(k.r[0]), float(k.rdot[0])
        f_nr, f_nr_d, _, f_nd = state.force_filter.evaluate_with_desired(t)
        e_f = f_n - f_nr
        ev = [m.evaluate_with_desired(t) for m in state.motion_filters]
        pos = list(self._pos)
        r_pr = np.array([e[0] for e in ev])
        r_pd = np.array([e[3] for e in ev])
        kp, kd = ((g.motion_kp, g.motion_kd) if g.mode == 'hybrid'
                  else (g.admittance_kp, g.admittance_kd))
        acc = np.zeros(self.n)
        r_pr_d = np.array([e[1] for e in ev])
        r_pr_dd = np.array([e[2] for e in ev])
        acc[pos] = r_pr_dd + kd * (r_pr_d - k.rdot[pos]) + kp * (r_pr - k.r[pos])
        for i in self._vel:   # null-space: track the posture velocity u_n, as the law does
            acc[i] = kd * (-g.null_gain * (k.J[i] @ (q - state.q0)) - k.rdot[i])
        x_a, v_a, i_f = state.x_a, state.v_a, state.I_f
        i_next = i_f if freeze else i_f + dt * e_f
        if g.mode == 'hybrid':
            w_f = f_nr - g.hybrid_force_kp * e_f - g.hybrid_force_ki * i_f
            acc[0] = -g.hybrid_normal_damping * rdot_f
            x_next, v_next = x_a, v_a
        else:
            acc_a = (-e_f - g.admittance_damping * v_a
                     - g.admittance_stiffness * (x_a - state.x_a0)) / g.admittance_mass
            w_f = 0.0
            acc[0] = acc_a + kd * (v_a - rdot_f) + kp * (x_a - r_f)
            v_next = v_a + dt * acc_a
            x_next = x_a + dt * v_next
        yb, fb = task_regressors(self.dynamics, self._inverse(k.J), k, q, qd, k.rdot, acc)
        d = self._friction_direction(k.rdot)
        sgn = 1.0 if f_n > 0.0 else (-1.0 if f_n < 0.0 else 0.0)
        u_r = yb @ g.beta_hat0 + fb + sgn * f_n * d * g.mu_hat0
        u_r[0] += w_f
        tau = k.J.T @ u_r
        new = state._replace(I_f=i_next, x_a=x_next, v_a=v_next, t=t)
        nan = float('nan')
        nn = np.full(self.n, nan)
        diag = VectorDiagnostics(t, k.r, k.rdot, f_n, f_nd, f_nr, e_f, nan, nan, i_f, nan,
                                 0.0, r_pd, r_pr, k.r[pos] - r_pr, np.full(len(pos), nan),
                                 nn[1:], nn, nan, nan, 0.0, nan, nan, np.zeros(self.n), u_r,
                                 tau, g.theta_hat0, g.beta_hat0, g.mu_hat0, g.vartheta_hat0,
                                 nan)
        return tau, new, diag
