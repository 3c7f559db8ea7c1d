"""
The ARC motion and force tracking law, Eqs. (15)-(61), with DRC and AC as configurations.

One sample of the law, :meth:`ArcLaw.step`, is a pure function of the law's state and the
measurements (t, q, qd, f_n): it returns the joint torque, the next state and diagnostics, and
never changes its arguments, so a rejected sample leaves the state as it was.

Symbols (Section III): e_f = f_n - f_nr, I_f = int e_f, xi_f = e_f + D_1 I_f (16),
epsilon = df_nr/dt - D_1 e_f (18), u_f = u_fa + u_fs (20)-(21) the force control function for
rdot_f; e_p = r_p - r_pr, z_p the compensator state (29), u_p = dr_pr/dt - y_p (34);
u_1d = [u_f, u_p], z_2 = rdot - u_1d; u_r = u_ra + u_rs (44) the task-space input;
tau = J^T u_r the joint torque. theta = K_f = 1/K_e, beta the robot parameters, mu the surface
friction, vartheta = K_e beta (43).

Modes (Section IV):
* ``arc``: the full law, discontinuous projection for beta, mu, vartheta and the continuous
  projection (61) for theta.
* ``drc``: the same law with every estimate frozen at its initial value (P_theta = 0).
* ``ac``: u_fs = u_rs = 0, no projection and no modification (P_theta = -Gamma_theta tau_f).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import sqrt, tanh
from typing import NamedTuple, Sequence

import numpy as np

from .params import ControllerConfig, GeometryConfig
from .projection import clip, clip_vector, continuous_projection, outer_bounds
from .surface import task_map
from .task_space import f_mu, task_model, y_beta, y_mu, y_vartheta
from .trajectories import desired_force, desired_motion, FilteredTrajectory

__all__ = ['ArcState', 'ArcDiagnostics', 'ArcLaw', 'ForceControl', 'lyapunov_p', 'TANH_GAIN',
           'ForceLoop', 'force_loop', 'force_control', 'y1_y2']

#: The factor of the smooth approximation of [14]: u_fs = -h_f tanh(0.2785 h_f xi_f / eps_f).
TANH_GAIN = 0.2785


class ArcState(NamedTuple):
    """
    Everything the law carries from one sample to the next.

    Attributes
    ----------
    force_filter, motion_filter : FilteredTrajectory
        f_nr [N] and r_pr [m], started by Eq. (57).
    I_f : float [N s]
        Integral of the force error, Eq. (15).
    z_p : float [m s]
        State of the motion compensator, Eq. (29).
    theta_hat : float [m/N]
    beta_hat : (3,) [kg m^2]
    mu_hat : float
    vartheta_hat : (3,) [N/m kg m^2]
    t : float [s]
        Time of the last sample the law computed.

    """

    force_filter: FilteredTrajectory
    motion_filter: FilteredTrajectory
    I_f: float
    z_p: float
    theta_hat: float
    beta_hat: tuple
    mu_hat: float
    vartheta_hat: tuple
    t: float
    # the admittance baseline's normal reference x_a [m], its rate [m/s] and its start [m]
    # (arc_force_control.core.baselines; the ARC law leaves them at 0)
    x_a: float = 0.0
    v_a: float = 0.0
    x_a0: float = 0.0


class ArcDiagnostics(NamedTuple):
    """Internals of one sample (SI units), for logs, topics and tests."""

    t: float
    r_f: float
    r_p: float
    rdot_f: float
    rdot_p: float
    f_n: float
    r_pd: float
    r_pr: float
    f_nd: float
    f_nr: float
    e_p: float
    e_f: float
    xi_f: float
    epsilon: float
    I_f: float
    z_p: float
    u_f: float
    u_fs: float
    u_p: float
    z2_f: float
    z2_p: float
    Y1: float
    Y2: float
    P_theta: float
    h_f: float
    h_z: float
    u_rs1: float
    u_rs2: float
    u_r1: float
    u_r2: float
    tau1: float
    tau2: float
    theta_hat: float
    beta_hat1: float
    beta_hat2: float
    beta_hat3: float
    mu_hat: float
    vartheta_hat1: float
    vartheta_hat2: float
    vartheta_hat3: float
    V: float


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


def lyapunov_p(config: ControllerConfig) -> np.ndarray:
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


@dataclass(frozen=True)
class ArcLaw:
    """
    The law of Section III for the Section IV SCARA on the rotating surface.

    Parameters
    ----------
    geometry : GeometryConfig
        Known kinematics and surface rotation phi(t).
    config : ControllerConfig
        Gains, bounds, rates, initial estimates and the mode.

    """

    geometry: GeometryConfig
    config: ControllerConfig

    def __post_init__(self) -> None:
        c = self.config
        p = lyapunov_p(c)
        object.__setattr__(self, '_p', (float(p[1, 0]), float(p[1, 1])))
        object.__setattr__(self, '_p_full', (float(p[0, 0]), float(p[0, 1]), float(p[1, 1])))
        object.__setattr__(self, '_theta_bounds', outer_bounds(c.theta_n, c.w_theta,
                                                               c.eps_theta))
        object.__setattr__(self, '_theta_tilde_max', c.theta_tilde_max)
        object.__setattr__(self, '_fd', desired_force(c))
        object.__setattr__(self, '_rd', desired_motion(c))
        # Constants of h_z (55): parameter ranges and the bound of Delta_1 = -K_e dPhi_e/dt.
        ranges = (tuple(hi - lo for lo, hi in zip(c.beta_min, c.beta_max)),
                  c.mu_max - c.mu_min,
                  tuple(hi - lo for lo, hi in zip(c.vartheta_min, c.vartheta_max)),
                  c.delta_e / c.theta_min)
        object.__setattr__(self, '_ranges', ranges)

    # ------------------------------------------------------------------ initialization
    def initial_state(self, t: float, q: Sequence[float], qd: Sequence[float],
                      f_n: float, origin: float = 0.0) -> ArcState:
        """
        State at the first sample, Lemma 4: V(t) = 0 with I_f = 0, z_p = 0 and (57).

        f_nr(t) = f_n(t), df_nr/dt(t) = theta_hat^-1 rdot_f(t);
        r_pr(t) = r_p(t), dr_pr/dt(t) = rdot_p(t). The desired trajectories begin at
        ``origin`` (the task's start: the first sample, or first contact after an approach).
        """
        c = self.config
        return self.restart(ArcState(None, None, 0.0, 0.0, c.theta_hat0, tuple(c.beta_hat0),
                                     c.mu_hat0, tuple(c.vartheta_hat0), t), t, q, qd, f_n,
                            self.desired(origin))

    def retarget(self, state: ArcState, t: float, force=None, motion=None) -> ArcState:
        """
        Follow new desired trajectories from time t, without a jump.

        Each filtered trajectory restarts on its new desired one with x_r(t) and dx_r/dt(t)
        kept (the filter's own values, not the measurements), and I_f, z_p are kept: e_f,
        e_p, xi_f and the compensator state are the same just before and after, so the torque
        does not jump. The filter then brings x_r to the new x_d, critically damped.
        """
        c = self.config
        out = state
        for name, desired in (('force_filter', force), ('motion_filter', motion)):
            if desired is not None:
                old = getattr(out, name)
                x, xd, _ = old.evaluate(t)
                out = out._replace(**{name: FilteredTrajectory.start(desired, c.filter_omega, t,
                                                                     x, xd)})
        return out

    def desired(self, origin: float = 0.0) -> tuple:
        """Return the configured desired trajectories (force, motion), begun at ``origin``."""
        return (self._fd.shifted(origin), self._rd.shifted(origin))

    def restart(self, state: ArcState, t: float, q: Sequence[float], qd: Sequence[float],
                f_n: float, desired: tuple | None = None) -> ArcState:
        """
        Re-initialize filters and integrators by (57) at time t, keeping the estimates.

        Used at start-up and whenever the tracking error jumps (Section 3.1): the trajectory
        initialization removes the transient that stale filter and integrator state would cause.
        The desired trajectories are ``desired`` = (force, motion) if given, else those the
        state follows (a reference from a topic survives a restart), else the configured ones.
        """
        c = self.config
        if desired is None:
            desired = ((state.force_filter.desired, state.motion_filter.desired)
                       if state.force_filter is not None else (self._fd, self._rd))
        task = task_map(t, q, qd, self.geometry)
        # (57) df_nr/dt(t) = theta_hat^-1 rdot_f(t), with theta_hat taken in Omega'' of (62-i):
        # AC's unprojected estimate may be zero or negative, and 1/theta_hat must stay a
        # compliance the surface can have.
        theta = clip(state.theta_hat, *self._theta_bounds)
        force = FilteredTrajectory.start(desired[0], c.filter_omega, t, f_n,
                                         task.rdot[0] / theta)
        motion = FilteredTrajectory.start(desired[1], c.filter_omega, t, task.r[1],
                                          task.rdot[1])
        return state._replace(force_filter=force, motion_filter=motion, I_f=0.0, z_p=0.0, t=t)

    # ------------------------------------------------------------------ one sample
    def step(self, state: ArcState, t: float, q: Sequence[float], qd: Sequence[float],
             f_n: float, freeze: bool = False, dt: float | None = None
             ) -> tuple[tuple[float, float], ArcState, ArcDiagnostics]:
        """
        Compute the joint torque for the sample at time t and advance the law's state.

        Parameters
        ----------
        state : ArcState
            The law's state after the previous sample (or from :meth:`initial_state`).
        t : float [s]
            Time of the sample.
        q, qd : (2,) [rad, rad/s]
            Measured joint positions and velocities.
        f_n : float [N]
            Measured normal contact force (negative while pushing).
        freeze : bool
            Keep every estimate and the integrators I_f, z_p as they are this sample
            (contact lost: the model (3) the adaptation rests on does not hold; P_theta = 0).
        dt : float [s], optional
            The time this sample's rates are integrated over: the time since the previous
            sample (default: the sample period T). Each state x advances as
            x + dt * dx/dt(t_k), forward Euler over the sample's own interval, so the states
            keep pace with real time when samples are missed or come late.

        Returns
        -------
        tau : (2,) [N m]
            Joint torque tau = J^T u_r to hold over the sample.
        state : ArcState
            The state for the next sample (I_f, z_p and estimates advanced by forward Euler).
        diagnostics : ArcDiagnostics

        """
        # Plain floats: numpy scalars would make every operation below several times slower.
        t, f_n = float(t), float(f_n)
        q, qd = (float(q[0]), float(q[1])), (float(qd[0]), float(qd[1]))
        c = self.config
        mode = c.mode
        robust = mode != 'ac'
        adapt = mode != 'drc' and not freeze
        dt = c.sample_period if dt is None else dt
        task = task_map(t, q, qd, self.geometry)
        model = task_model(task, q, qd)
        rdot_f, rdot_p = task.rdot
        r_p = task.r[1]
        f_nr, f_nr_d, f_nr_dd, f_nd = state.force_filter.evaluate_with_desired(t)
        r_pr, r_pr_d, r_pr_dd, r_pd = state.motion_filter.evaluate_with_desired(t)
        theta = state.theta_hat

        # --- force ARC Lyapunov function, Section 3.3
        e_f, xi_f, eps, p_theta, u_f, u_fs, h_f, y1, y2 = force_loop(
            c, self._theta_tilde_max, f_n, (f_nr, f_nr_d, f_nr_dd), state.I_f, theta, robust,
            adapt)

        # --- motion ARC Lyapunov function, Section 3.4
        e_p = r_p - r_pr
        # (29) dz_p/dt = A_p z_p + B_p e_p, y_p = C_p z_p + D_p e_p
        z_p_dot = c.a_p * state.z_p + c.b_p * e_p
        y_p = c.c_p * state.z_p + c.d_p * e_p
        # (34) u_p = dr_pr/dt - y_p, and its derivative from the measurements
        u_p = r_pr_d - y_p
        u_p_dot = r_pr_dd - (c.c_p * z_p_dot + c.d_p * (rdot_p - r_pr_d))

        # --- backstepping, Section 3.5
        u_1d = (u_f, u_p)
        z2 = (rdot_f - u_f, rdot_p - u_p)
        # (42) z_v = [Y_1, du_p/dt]
        z_v = (y1, u_p_dot)
        yb = y_beta(model, z_v, u_1d)
        ym = y_mu(f_n, rdot_p)
        fm = f_mu(f_n)
        yv = y_vartheta(model, y2, rdot_f)
        b, v, mu = state.beta_hat, state.vartheta_hat, state.mu_hat
        # (44) u_r^l = [w_f xi_f, B_xi_p^T P_xi_p x_xi_p]
        ul = (c.w_f * xi_f, self._p[0] * state.z_p + self._p[1] * e_p)
        # (44) u_ra = Y_beta beta_hat + f_mu + Y_mu mu_hat + Y_vartheta vartheta_hat
        #             - u_r^l - K_z z_2
        u_ra = [yb[i][0] * b[0] + yb[i][1] * b[1] + yb[i][2] * b[2] + fm[i] + ym[i] * mu
                + yv[i][0] * v[0] + yv[i][1] * v[1] + yv[i][2] * v[2] - ul[i] - c.k_z[i] * z2[i]
                for i in (0, 1)]
        if robust:
            h_z = self._h_z(model, yb, ym, yv, y2)
            u_rs = self._u_rs(z2, h_z)
        else:
            h_z = 0.0
            u_rs = (0.0, 0.0)
        u_r = (u_ra[0] + u_rs[0], u_ra[1] + u_rs[1])
        # tau = J^T u_r
        (j11, j12), (j21, j22) = task.J
        tau = (j11 * u_r[0] + j21 * u_r[1], j12 * u_r[0] + j22 * u_r[1])

        # V of (38) with the estimates in place of the unknown K_f and beta
        m_r = model.M_r(b)
        x_xi = (state.z_p, e_p)
        p11, p12, p22 = self._p_full
        v_p = 0.5 * (p11 * x_xi[0] ** 2 + 2.0 * p12 * x_xi[0] * x_xi[1] + p22 * x_xi[1] ** 2)
        lyap = (0.5 * c.w_f * theta * xi_f * xi_f + v_p
                + 0.5 * (z2[0] * (m_r[0][0] * z2[0] + m_r[0][1] * z2[1])
                         + z2[1] * (m_r[1][0] * z2[0] + m_r[1][1] * z2[1])))

        # --- adaptation (58), (61), forward Euler over the sample
        if adapt:
            theta_n = theta + dt * p_theta
            beta_n = tuple(b[k] - dt * c.gamma_beta[k] * (yb[0][k] * z2[0] + yb[1][k] * z2[1])
                           for k in range(3))
            mu_n = mu - dt * c.gamma_mu * (ym[0] * z2[0] + ym[1] * z2[1])
            vart_n = tuple(
                v[k] - dt * c.gamma_vartheta[k] * (yv[0][k] * z2[0] + yv[1][k] * z2[1])
                for k in range(3))
            if robust:
                # Discontinuous projection after the step; theta is kept in Omega'' of (62-i),
                # which the continuous-time law guarantees and the Euler step could overshoot.
                theta_n = clip(theta_n, *self._theta_bounds)
                beta_n = clip_vector(beta_n, c.beta_min, c.beta_max)
                mu_n = clip(mu_n, c.mu_min, c.mu_max)
                vart_n = clip_vector(vart_n, c.vartheta_min, c.vartheta_max)
        else:
            theta_n, beta_n, mu_n, vart_n = theta, b, mu, v
        if freeze:
            i_f, z_p = state.I_f, state.z_p
        else:
            i_f, z_p = state.I_f + dt * e_f, state.z_p + dt * z_p_dot
        new_state = ArcState(state.force_filter, state.motion_filter, i_f, z_p,
                             theta_n, beta_n, mu_n, vart_n, t)
        diag = ArcDiagnostics(
            t, task.r[0], r_p, rdot_f, rdot_p, f_n, r_pd, r_pr, f_nd, f_nr, e_p, e_f, xi_f, eps,
            state.I_f, state.z_p, u_f, u_fs, u_p, z2[0], z2[1], y1, y2, p_theta, h_f, h_z,
            u_rs[0], u_rs[1], u_r[0], u_r[1], tau[0], tau[1], theta, b[0], b[1], b[2], mu,
            v[0], v[1], v[2], lyap)
        return tau, new_state, diag

    @staticmethod
    def hold(start: ArcState, new: ArcState) -> ArcState:
        """
        Return ``new`` with the estimates and the integrators I_f, z_p of ``start``.

        For a sample whose torque was saturated: the law's input was not applied, so neither
        adaptation nor the integrators may act on its errors (anti-windup).
        """
        return new._replace(I_f=start.I_f, z_p=start.z_p, theta_hat=start.theta_hat,
                            beta_hat=start.beta_hat, mu_hat=start.mu_hat,
                            vartheta_hat=start.vartheta_hat)

    # ------------------------------------------------------------------ force control function
    def force_control(self, eps: float, xi_f: float, theta: float) -> ForceControl:
        """Return u_f of Eqs. (20)-(21) and its partials: :func:`force_control`."""
        return force_control(self.config, self._theta_tilde_max, eps, xi_f, theta)

    def y1_y2(self, du_deps: float, du_dxi: float, eps: float, f_nr_d: float, f_nr_dd: float,
              p_theta: float) -> tuple[float, float]:
        """Return Y_1 and Y_2 of Eq. (40): :func:`y1_y2`."""
        return y1_y2(self.config.d1, du_deps, du_dxi, eps, f_nr_d, f_nr_dd, p_theta)

    # ------------------------------------------------------------------ robust term
    def _h_z(self, model, yb, ym, yv, y2) -> float:
        """
        Bounding function h_z of (55), componentwise from the parameter ranges.

        h_z >= ||Y_beta beta~ + Y_mu mu~ + Y_vartheta vartheta~ + Delta~_2|| with
        Delta~_2 = -M_r [Y_2, 0]^T Delta_1 + Delta_2 (46), |Delta_1| <= K_e,max delta_e and
        |Delta_2| <= the assumed disturbance bound.
        """
        c = self.config
        db, dmu, dv, delta1 = self._ranges
        bmax = c.beta_max
        mb = model.M_r_basis
        total = 0.0
        for i in (0, 1):
            m_col = bmax[0] * abs(mb[0][i][0]) + bmax[1] * abs(mb[1][i][0]) \
                + bmax[2] * abs(mb[2][i][0])
            ybi, yvi = yb[i], yv[i]
            h = (abs(ybi[0]) * db[0] + abs(ybi[1]) * db[1] + abs(ybi[2]) * db[2]
                 + abs(ym[i]) * dmu
                 + abs(yvi[0]) * dv[0] + abs(yvi[1]) * dv[1] + abs(yvi[2]) * dv[2]
                 + m_col * abs(y2) * delta1 + c.disturbance_bound)
            total += h * h
        return sqrt(total)

    def _u_rs(self, z2: tuple, h_z: float) -> tuple[float, float]:
        """
        Robust term u_rs, method 2 of the paper's [12] (docs/design.md, section 3).

        -K_rs z_2 inside the boundary layer ||z_2|| <= delta_b = phi_z / (h_z + 1), plus
        -h_z (1 - delta_b / ||z_2||) z_2 / ||z_2|| outside it (continuous at the layer).
        """
        c = self.config
        k = c.k_rs
        u = (-k[0] * z2[0], -k[1] * z2[1])
        norm = sqrt(z2[0] * z2[0] + z2[1] * z2[1])
        delta_b = c.phi_z / (h_z + 1.0)
        if norm > delta_b:
            g = h_z * (1.0 - delta_b / norm) / norm
            u = (u[0] - g * z2[0], u[1] - g * z2[1])
        return u
