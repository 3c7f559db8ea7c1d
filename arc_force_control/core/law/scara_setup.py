"""
The SCARA's controller: the one law on Section IV's robot, driven from its sensors.

:func:`make_law` builds :class:`~.arm_law.VectorLaw`, the law every robot runs, for the
SCARA: its task coordinates (:class:`~.task_coordinates.ScaraTask`, the rotating line of
Eq. (69)) and joint dynamics (:class:`~.joint_dynamics.ScaraDynamics`) in closed form, the
gains of a :class:`~.params.ControllerConfig`, for every mode (ARC, DRC, AC and the hybrid and
admittance baselines). :func:`scara_setup` makes it a
:class:`~arc_force_control.core.models.robot_model.Setup`, what the one safety layer runs
(:class:`~arc_force_control.core.safety.guard.ArmGuard`). Its internals come out flat, under the
paper's scalar names (:class:`ArcDiagnostics`), for the SCARA's logs and topics.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .trajectories import desired_force, desired_motion
from .vector_law import VectorGains, VectorLaw
from ..config.params import ControllerConfig, GeometryConfig, ScaraLimitsConfig
from ..models.joint_dynamics import ScaraDynamics
from ..models.robot_model import JointLimits, Setup
from ..models.surface import SurfaceAngle
from ..models.task_coordinates import ScaraTask

__all__ = ['make_law', 'ArcDiagnostics', 'BASELINE_MODES', 'scara_setup', 'scara_home',
           'flat_diagnostics']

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


def scara_home(geometry: GeometryConfig) -> np.ndarray:
    """
    Return the SCARA's nominal posture [rad]: the tool on the surface at r_p = 0, t = 0.

    Where Section IV starts (to the preload's depth), elbow up (q2 > 0) as its plant; what
    an arm's ``home`` is to its safety layer and supervisor.
    """
    from ..models.scara import inverse_kinematics
    from ..models.surface import task_to_base
    x, y = task_to_base((0.0, 0.0), SurfaceAngle.at(0.0, geometry).phi)
    return np.array(inverse_kinematics(x + geometry.d, y, geometry.l1, geometry.l2))


def scara_setup(geometry: GeometryConfig, config: ControllerConfig,
                limits: ScaraLimitsConfig | None = None, home=None) -> Setup:
    """
    Return the SCARA as a :class:`~arc_force_control.core.models.robot_model.Setup`: the law on it.

    The closed-form model (:class:`~arc_force_control.core.models.scara.ScaraModel`) with the law's
    initial estimate beta_hat0 and the joint limits ``limits``; its parameters beta are the
    model's own (P = I, no known part), in the box of ``config``; ``home`` the nominal
    posture (default :func:`scara_home`). What the safety layer, supervisor and certificate
    take, as an arm's.
    """
    from ..models.parameter_sets import ParameterSet
    from ..models.scara import ScaraModel
    c = limits or ScaraLimitsConfig()
    joints = JointLimits(np.array(c.joint_position_min, dtype=float),
                         np.array(c.joint_position_max, dtype=float),
                         np.array(c.max_joint_velocity, dtype=float),
                         np.array(c.torque_limits, dtype=float))
    home = scara_home(geometry) if home is None else home
    task = ScaraTask(geometry)
    law = make_law(geometry, config, task)
    params = ParameterSet(('p1', 'p2', 'p3'), np.eye(3), np.zeros(3), np.array(config.beta_min),
                          np.array(config.beta_max), np.array(config.beta_hat0))
    return Setup(ScaraModel(geometry.l1, geometry.l2, config.beta_hat0, joints,
                            c.singularity_margin), task, params,
                 law.dynamics, law.gains, law, np.array(home, dtype=float), task.plane_at(0.0))
