"""
The SCARA's controller: the one law on Section IV's robot, driven from its sensors.

:func:`make_law` builds :class:`~.arm_law.VectorLaw`, the law every robot runs, for the
SCARA: its task coordinates (:class:`~.task_coordinates.ScaraTask`, the rotating line of
Eq. (69)) and joint dynamics (:class:`~.joint_dynamics.ScaraDynamics`) in closed form, the
gains of a :class:`~.params.ControllerConfig`, for every mode (ARC, DRC, AC and the hybrid and
admittance baselines). :class:`ArcController` holds its state: it starts the law by (57) at
the first sample, restarts it on a change of mode between the ARC family and a baseline, and
takes new desired trajectories bumplessly. Its internals come out flat, under the paper's
scalar names (:class:`ArcDiagnostics`), for the SCARA's logs, topics and certificate.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np

from .arm_law import VectorGains, VectorLaw, VectorState
from .joint_dynamics import ScaraDynamics
from .params import ControllerConfig, GeometryConfig, SafetyConfig
from .robot_model import JointLimits, Setup
from .surface import normal_force, SurfaceAngle
from .task_coordinates import ScaraTask
from .trajectories import desired_force, desired_motion

__all__ = ['make_law', 'ArcController', 'ArcDiagnostics', 'LawStep', 'BASELINE_MODES',
           'scara_setup']

#: The modes that are classic baselines on the nominal model, not the ARC family.
BASELINE_MODES = ('hybrid', 'admittance')


class ArcDiagnostics(NamedTuple):
    """
    The vector law's internals of one SCARA sample, flat (SI units): logs, topics and tests.

    The paper's scalar names for n = 2: r = [r_f, r_p], z_2 = [z2_f, z2_p], u_rs, u_r and tau
    per row or joint, beta_hat (3) and vartheta_hat (3) per parameter; V of (38).
    """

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


def flat_diagnostics(d) -> ArcDiagnostics:
    """Return the vector law's internals ``d`` (VectorDiagnostics, n = 2) flat."""
    r, rdot, z2 = d.r.tolist(), d.rdot.tolist(), d.z2.tolist()
    u_rs, u_r, tau = d.u_rs.tolist(), d.u_r.tolist(), d.tau.tolist()
    b, v = d.beta_hat.tolist(), d.vartheta_hat.tolist()
    return ArcDiagnostics(
        d.t, r[0], r[1], rdot[0], rdot[1], d.f_n, float(d.r_pd[0]), float(d.r_pr[0]),
        d.f_nd, d.f_nr, float(d.e_p[0]), d.e_f, d.xi_f, d.epsilon, d.I_f, float(d.z_p[0]),
        d.u_f, d.u_fs, float(d.u_p[0]), z2[0], z2[1], d.Y1, d.Y2, d.P_theta, d.h_f, d.h_z,
        u_rs[0], u_rs[1], u_r[0], u_r[1], tau[0], tau[1], d.theta_hat, b[0], b[1], b[2],
        d.mu_hat, v[0], v[1], v[2], d.V)


def make_law(geometry: GeometryConfig, config: ControllerConfig, task: ScaraTask | None = None,
             dynamics: ScaraDynamics | None = None) -> VectorLaw:
    """Return the law of ``config.mode`` on the SCARA of ``geometry``."""
    return VectorLaw(task or ScaraTask(geometry), dynamics or ScaraDynamics(),
                     VectorGains.from_controller(config), desired_force(config),
                     (desired_motion(config),))


def scara_setup(geometry: GeometryConfig, config: ControllerConfig, safety: SafetyConfig,
                home) -> Setup:
    """
    Return the SCARA as a :class:`~arc_force_control.core.robot_model.Setup`: the law on it.

    The closed-form model (:class:`~arc_force_control.core.scara.ScaraModel`) with the law's
    initial estimate beta_hat0 and the joint limits of ``safety``; its parameters beta are
    the model's own (P = I, no known part), in the box of ``config``; ``home`` the start
    posture. What the arms' safety layer, supervisor and certificate take.
    """
    from .parameter_sets import ParameterSet
    from .scara import ScaraModel
    velocity = np.broadcast_to(np.asarray(safety.max_joint_velocity, dtype=float), (2,))
    limits = JointLimits(safety.joint_position_min, safety.joint_position_max, velocity,
                         safety.torque_limits)
    task = ScaraTask(geometry)
    law = make_law(geometry, config, task)
    params = ParameterSet(('p1', 'p2', 'p3'), np.eye(3), np.zeros(3), np.array(config.beta_min),
                          np.array(config.beta_max), np.array(config.beta_hat0))
    return Setup(ScaraModel(geometry.l1, geometry.l2, config.beta_hat0, limits), task, params,
                 law.dynamics, law.gains, law, np.array(home, dtype=float), task.plane_at(0.0))


class ArcController:
    """
    The law around the sensor interface of the SCARA.

    Takes what a robot's sensors give: joint positions and velocities, and the base-frame
    force the end effector exerts on the surface. Initializes itself by (57) at the first
    sample. The ROS controller node and the offline simulation both drive this class.
    """

    #: Parameters whose change re-initializes the filtered trajectories by (57).
    RESTART_FIELDS = ('r_pd_amplitude', 'r_pd_frequency', 'f_nd_offset', 'f_nd_amplitude',
                      'f_nd_frequency', 'filter_omega')

    def __init__(self, geometry: GeometryConfig, config: ControllerConfig) -> None:
        self.geometry = geometry
        self._task, self._dynamics = ScaraTask(geometry), ScaraDynamics()
        self.config = config
        self.law = make_law(geometry, config, self._task, self._dynamics)
        self.state: VectorState | None = None
        self._restart = False
        self.origin = 0.0          # when the task began: the desired trajectories start there
        self._desired = None       # desired trajectories (force, motions) for the next restart
        self._retarget = None      # desired trajectories (force, motion) from the next sample

    def reconfigure(self, config: ControllerConfig) -> None:
        """
        Use ``config`` from the next sample on, keeping the estimates and the law's state.

        A change of the desired trajectories retargets the filtered trajectories
        (:meth:`set_desired`): no jump. A change of the filter corner re-initializes
        them, I_f and z_p by (57) at the next sample. A change of ``mode`` keeps the
        estimates: DRC freezes them where they are, AC continues from them unprojected, ARC
        projects them back into their sets at its next adaptation step. A change to or from
        a baseline law, or between the two, restarts by (57).
        """
        old = self.config
        if config.sample_period != old.sample_period:
            raise ValueError('sample_period cannot change while the controller runs')
        self.law = make_law(self.geometry, config, self._task, self._dynamics)
        self.config = config
        if self.state is None:
            return
        switched = (config.mode in BASELINE_MODES) != (old.mode in BASELINE_MODES) or (
            config.mode != old.mode and config.mode in BASELINE_MODES)
        if switched:  # another law's state: start it by (57), the desired trajectories kept
            self._restart = True
        if config.filter_omega != old.filter_omega:  # new filter dynamics: restart by (57)
            self._restart = True
            self._desired = self.law.desired(self.origin)
        elif any(getattr(old, f) != getattr(config, f) for f in self.RESTART_FIELDS):
            force, motion = self.law.desired(self.origin)
            self.set_desired(force, motion[0])

    def set_desired(self, force=None, motion=None) -> None:
        """
        Follow new desired trajectories from the next sample on (a live reference).

        The filtered trajectories take them with x_r and its rate kept, and I_f, z_p kept
        (:meth:`VectorLaw.retarget`), so the change makes no jump.
        """
        if self.state is None:
            return
        pending = self._retarget or (None, None)
        self._retarget = (force or pending[0], motion or pending[1])

    def pending_desired(self, kind: str):
        """Return the desired trajectory ('force' or 'motion') set for the next sample, or None."""
        if self._retarget is None:
            return None
        return self._retarget[0 if kind == 'force' else 1]

    def desired(self, kind: str):
        """Return the desired trajectory ('force' or 'motion') the law follows now."""
        state = self.state
        return (state.force_filter if kind == 'force' else state.motion_filters[0]).desired

    def normal_force(self, t: float, force_xy: Sequence[float]) -> float:
        """f_n from the measured base-frame force: its component on the outer normal n(phi(t))."""
        return normal_force(force_xy, SurfaceAngle.at(t, self.geometry).phi)

    def request_restart(self) -> None:
        """Re-initialize by (57) at the next sample (after stale inputs or regained contact)."""
        self._restart = self.state is not None

    def compute(self, t: float, q: Sequence[float], qd: Sequence[float],
                force_xy: Sequence[float], freeze: bool = False, restart: bool = False,
                dt: float | None = None) -> 'LawStep':
        """
        One sample of the law without changing this object: see :class:`LawStep`.

        The law starts from its first state by (57) at the first sample, and restarts by (57)
        (keeping the estimates) when ``restart`` is set or a restart was requested.
        ``freeze`` holds the estimates and integrators this sample. ``dt`` [s]: the time
        since the previous sample, which the states integrate over (see
        :meth:`VectorLaw.step`); a sample that starts or restarts the law integrates over T.
        """
        f_n = self.normal_force(t, force_xy)
        start = self.state
        restarted = start is None or restart or self._restart
        if start is None:
            start = self.law.initial_state(t, q, qd, f_n, self.origin)
        elif restarted:
            start = self.law.restart(start, t, q, qd, f_n, self._desired)
        if self._retarget is not None and not (restarted and self._desired is not None):
            force, motion = self._retarget
            start = self.law.retarget(start, t, force, {0: motion} if motion else None)
        tau, state, diag = self.law.step(start, t, q, qd, f_n, freeze,
                                         None if restarted else dt)
        tau = tau.tolist()
        return LawStep((tau[0], tau[1]), start, state, flat_diagnostics(diag), restarted, diag)

    def commit(self, state: VectorState) -> None:
        """Make ``state`` (from :meth:`compute`) the law's state; a pending restart is done."""
        self.state = state
        self._restart = False
        self._desired = None
        self._retarget = None

    def step(self, t: float, q: Sequence[float], qd: Sequence[float],
             force_xy: Sequence[float], freeze: bool = False
             ) -> tuple[tuple[float, float], ArcDiagnostics]:
        """
        Joint torque [N m] for the sample at t, advancing the law.

        The law's state advances only if the torque is finite; otherwise ValueError is raised
        and the state is as before the call. ``freeze`` holds the estimates and integrators.
        The safety layer (:class:`~arc_force_control.core.safety.GuardedController`) uses
        :meth:`compute` and :meth:`commit` instead.
        """
        step = self.compute(t, q, qd, force_xy, freeze)
        if not (math.isfinite(step.tau[0]) and math.isfinite(step.tau[1])):
            raise ValueError(f'the law gave a non-finite torque {step.tau} at t = {t!r}')
        self.commit(step.state)
        return step.tau, step.diag


class LawStep(NamedTuple):
    """
    One computed sample of the law.

    The torque [N m], the state it started from (after a (57) restart, if any), the state it
    leads to, the internals flat, whether it restarted, and the internals as the law gives
    them (VectorDiagnostics: what the certificate reads).
    """

    tau: tuple
    start: VectorState
    state: VectorState
    diag: ArcDiagnostics
    restarted: bool
    vector: object = None
