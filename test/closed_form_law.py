"""
Section IV's law written out in scalars for the 2-DOF SCARA: the test oracle of the vector law.

The package runs one law for every robot,
:class:`~arc_force_control.core.law.vector_law.VectorLaw`; on the SCARA it takes the task
coordinates and the joint dynamics in closed form (``ScaraTask``, ``ScaraDynamics``). This module
is the same law of Eqs. (15)-(61) computed another way: every term of (44) from the closed-form
task-space model M_r, C_r, G_r of (4), Eqs. (6), (7), (43) (``core/models/task_space.py``), the
baselines from the same model. The tests check it against the paper (the partials, (22), (33),
(39), (53), Lemma 4) and the vector law against it on every sample of Section IV's runs.

Modes (Section IV): ``arc``; ``drc`` (every estimate frozen, P_theta = 0); ``ac`` (u_fs = u_rs
= 0, no projection, P_theta = -Gamma_theta tau_f); the baselines ``hybrid`` and ``admittance``
(:class:`BaselineLaw`: the nominal model beta_hat0, mu_hat0 held fixed, a PD loop along the
surface; hybrid PI force control along the normal, admittance a mass-damper-spring moving a
normal position reference).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from math import sqrt
from typing import NamedTuple, Sequence

from arc_force_control.core.config.params import ControllerConfig, GeometryConfig
from arc_force_control.core.law.force_loop import (force_control, force_loop, ForceControl,
                                                   lyapunov_p, y1_y2)
from arc_force_control.core.law.projection import clip, clip_vector, outer_bounds
from arc_force_control.core.law.scara_setup import ArcDiagnostics
from arc_force_control.core.law.trajectories import (desired_force, desired_motion,
                                                     FilteredTrajectory)
from arc_force_control.core.models.surface import task_map
from arc_force_control.core.models.task_space import f_mu, task_model, y_beta, y_mu, y_vartheta

__all__ = ['ArcState', 'ArcLaw', 'BaselineLaw', 'BASELINE_MODES']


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
