"""
The law on an arm, assembled from its configuration: model, task, unknowns, gains, references.

:func:`build_arm_law` turns an :class:`~arc_force_control.core.config.urdf_params.ArmConfig` and an
:class:`~arc_force_control.core.config.urdf_params.ArmControllerConfig` into the
:class:`~arc_force_control.core.law.vector_law.VectorLaw` that runs on it:

* the model from the URDF at the tool frame, the joints in command order;
* the plane through the tool tip at ``home``, normal n, tangents t1, t2; R_0 = the tool's
  orientation at ``home``; task rows (normal, t1, t2, three orientation rows [, null space]);
* Omega_beta from the physical ranges (:mod:`~arc_force_control.core.models.parameter_sets`);
  vartheta = K_e beta, plus K_e alone when part of the model is known, its box the interval
  product of [1/theta_max, 1/theta_min] and the box of beta;
* Gamma = gamma diag(range^2) per parameter; M_r0 = J_r^-T M J_r^-1 at ``home`` with the
  nominal parameters (pi_0 + P beta_hat0): K_z = omega_z M_r0, K_rs = omega_rs M_r0, the
  robust metric Lambda = M_r0, the motion metric S = M_r0's position block; the Delta_2
  bound per row from the row groups;
* f_nd = f0 + a cos(2 pi f t) and a circle of radius R at speed v through the start point:
  (t1, t2) = (R sin(w t), R (1 - cos(w t))), w = v / R; the orientation held at R_0.
"""

from __future__ import annotations

from math import pi

import numpy as np

from .trajectories import Harmonic
from .vector_law import nominal_task_inertia, VectorGains, VectorLaw
from ..config.params import ConfigError
from ..config.urdf_params import ArmConfig, ArmControllerConfig
from ..models.joint_dynamics import ArmDynamics
from ..models.parameter_sets import base_set, ParameterSet, payload_set
from ..models.robot_model import Setup
from ..models.task_coordinates import Plane, PlaneTask
from ..models.urdf_model import ArmModel

__all__ = ['build_arm_law', 'row_groups', 'desired_path']


def row_groups(n: int) -> list[int]:
    """Return the group (0 normal, 1 tangential, 2 orientation, 3 null) of each task row."""
    return [0, 1, 1, 2, 2, 2] + ([3] if n == 7 else [])


def desired_path(config: ArmControllerConfig) -> tuple:
    """Return the desired motions of the rows t1, t2, orientation x3: the circle, then 0."""
    r, v = config.path_radius, config.path_speed
    w = v / r if r > 0.0 else 0.0
    still = Harmonic(0.0, 0.0, 0.0)
    return (Harmonic(0.0, r, w, -0.5 * pi), Harmonic(r, -r, w), still, still, still)


def _vartheta_box(params: ParameterSet, config: ArmControllerConfig):
    ke = (1.0 / config.theta_max, 1.0 / config.theta_min)
    lo, hi = list(params.lower), list(params.upper)
    if params.has_known_part:
        lo.append(1.0)
        hi.append(1.0)
    pairs = [sorted((ke[0] * a, ke[0] * b, ke[1] * a, ke[1] * b)) for a, b in zip(lo, hi)]
    return np.array([p[0] for p in pairs]), np.array([p[-1] for p in pairs])


def build_arm_law(arm: ArmConfig, config: ArmControllerConfig, urdf: str | None = None,
                  mode: str | None = None) -> Setup:
    """
    Assemble the law of ``config`` on the arm of ``arm`` (see the module docstring).

    ``urdf``: the URDF text (default: ``arm.load_urdf()``); ``mode`` overrides
    ``config.mode``. ConfigError names what does not fit (home's length, a frame).
    """
    text = arm.load_urdf() if urdf is None else urdf
    try:
        model = ArmModel.from_urdf(text, arm.tool_frame, arm.joint_names)
    except ValueError as exc:
        raise ConfigError(f'arm: {exc}') from exc
    home = np.array(arm.home, dtype=float)
    if home.shape != (model.n,):
        raise ConfigError(f'arm.home has {home.size} values, the arm has {model.n} joints '
                          f'({", ".join(model.joint_names)})')
    if model.n not in (6, 7):
        raise ConfigError(f'arm: the plane task needs 6 or 7 joints, not {model.n}')
    p_home, r_home = model.forward(home)
    plane = Plane.make(arm.plane_normal, p_home, arm.plane_tangent)
    task = PlaneTask(model, plane, r_home)
    payload = payload_set(model, (arm.payload_mass_min, arm.payload_mass_max),
                          arm.payload_com_min, arm.payload_com_max, arm.payload_inertia_max,
                          nominal=np.zeros(10))
    if arm.unknown == 'payload':
        params = payload
    else:   # every base parameter, the payload's ranges added to the last body's
        params = base_set(model, arm.base_mass_fraction, arm.base_com_margin,
                          arm.base_inertia_fraction, payload=(payload.lower, payload.upper))
    dynamics = ArmDynamics(model, params)
    groups = row_groups(model.n)

    def per_row(values):
        return np.array([values[g] for g in groups], dtype=float)
    m_r0 = nominal_task_inertia(task, dynamics, home, params.nominal)
    pos = [i for i in range(model.n) if i != 0 and i not in task.velocity_rows]
    v_lo, v_hi = _vartheta_box(params, config)
    ke0 = 1.0 / config.theta_hat0
    v0 = ke0 * np.concatenate([params.nominal, [1.0] if params.has_known_part else []])
    c = config
    gains = VectorGains(
        mode=mode or c.mode, sample_period=c.sample_period, d1=c.d1, d2=c.d2, w_f=c.w_f,
        eps_f=c.eps_f, h_f_eps0=c.h_f_eps0, delta_e=c.delta_e, a_p=c.a_p, b_p=c.b_p,
        c_p=c.c_p, d_p=c.d_p, q_xi_p=c.q_xi_p, k_z=c.omega_z * m_r0, k_rs=c.omega_rs * m_r0,
        robust_metric=m_r0, motion_metric=m_r0[np.ix_(pos, pos)],
        phi_z=c.phi_z, disturbance_bound=per_row(c.disturbance_bound),
        gamma_theta=c.gamma_theta,
        gamma_beta=c.gamma_beta * (params.upper - params.lower) ** 2, gamma_mu=c.gamma_mu,
        gamma_vartheta=c.gamma_vartheta * (v_hi - v_lo) ** 2, theta_min=c.theta_min,
        theta_max=c.theta_max, theta_n=c.theta_n, w_theta=c.w_theta, eps_theta=c.eps_theta,
        beta_min=params.lower, beta_max=params.upper, mu_min=c.mu_min, mu_max=c.mu_max,
        vartheta_min=v_lo, vartheta_max=v_hi, theta_hat0=c.theta_hat0,
        beta_hat0=params.nominal, mu_hat0=c.mu_hat0, vartheta_hat0=np.clip(v0, v_lo, v_hi),
        filter_omega=c.filter_omega, null_gain=c.null_gain, motion_kp=c.motion_kp,
        motion_kd=c.motion_kd, hybrid_force_kp=c.hybrid_force_kp,
        hybrid_force_ki=c.hybrid_force_ki, hybrid_normal_damping=c.hybrid_normal_damping,
        admittance_kp=c.admittance_kp, admittance_kd=c.admittance_kd,
        admittance_mass=c.admittance_mass, admittance_damping=c.admittance_damping,
        admittance_stiffness=c.admittance_stiffness, max_condition=c.max_condition)
    force = Harmonic(c.f_nd_offset, c.f_nd_amplitude, 2.0 * pi * c.f_nd_frequency)
    law = VectorLaw(task, dynamics, gains, force, desired_path(c))
    return Setup(model, task, params, dynamics, gains, law, home, plane)
