"""
What a sweep case asks of the arm, and whether it lies inside the law's own assumptions.

A case is **feasible** when its task can be done by the arm at all, whatever the law: at
every instant of the run (every 10 ms) the desired tool position, pressed into the surface
by f_nd / k_e (Eq. 3: r_f = Phi_e + f_nd / k_e, r_p = r_pd), lies within the arm's reach
with a ``REACH_MARGIN``, and the static joint torque that holds the desired force, its
largest friction and the disturbance there, |J^T (f_nd, mu f_nd)| + |J^T (a, a)| per
joint, is within the torque limits. An infeasible case says nothing about a law.

A case is **inside the assumptions** when the plant lies in the sets and bounds the ARC law
is designed for (Section III): k_e in [1 / theta_max, 1 / theta_min], beta in
[beta_min, beta_max], mu in [mu_min, mu_max], vartheta = k_e beta in its set,
|dPhi_e/dt| <= delta_e (9), |f~| <= disturbance_bound (55). Sensing (noise, bias, delay) is
not among the paper's assumptions and is reported as an axis, not here.
"""

from __future__ import annotations

from math import ceil, cos, hypot, sin, sqrt

from ..core.config.params import ControllerConfig, GeometryConfig, PlantConfig, ScaraLimitsConfig
from ..core.law.trajectories import desired_force, desired_motion
from ..core.models.scara import inverse_kinematics
from ..core.models.surface import rest_position, SurfaceAngle, task_map

__all__ = ['feasibility', 'assumptions', 'REACH_MARGIN']

#: How far inside the arm's reach (l1 + l2, and |l1 - l2| at the base) the task must stay [m].
REACH_MARGIN = 0.01


def feasibility(geometry: GeometryConfig, plant: PlantConfig, ctrl: ControllerConfig,
                limits: ScaraLimitsConfig, duration: float) -> str:
    """Return why the case's task cannot be done by the arm ('' if it can): see the module."""
    motion, force = desired_motion(ctrl), desired_force(ctrl)
    l1, l2 = geometry.l1, geometry.l2
    outer, inner = l1 + l2 - REACH_MARGIN, abs(l1 - l2) + REACH_MARGIN
    dist = plant.disturbance_amplitude
    for k in range(int(ceil(duration / 0.01)) + 1):
        t = min(k * 0.01, duration)
        r_p = motion.evaluate(t)[0]
        f_nd = force.evaluate(t)[0]
        r_f = rest_position(t, plant.phi_e_amplitude, plant.w_e)[0] + f_nd / plant.k_e
        phi = SurfaceAngle.at(t, geometry).phi
        s, c = sin(phi), cos(phi)
        x, y = -s * r_f + c * r_p + geometry.d, c * r_f + s * r_p  # p = R r, R = R^-1
        reach = hypot(x, y)
        if not inner <= reach <= outer:
            return (f'at t = {t:.2f} s the pressed tool (r_f = {1e3 * r_f:.1f} mm, r_p = '
                    f'{1e3 * r_p:.1f} mm) is {reach:.3f} m from the base, outside '
                    f'[{inner:.3f}, {outer:.3f}] m')
        q = inverse_kinematics(x, y, l1, l2)
        (j11, j12), (j21, j22) = task_map(t, q, (0.0, 0.0), geometry, full=False).J
        for i, (jf, jp) in enumerate(((j11, j21), (j12, j22))):
            tau = abs(jf * f_nd) + abs(jp * plant.mu * f_nd) + dist * (abs(jf) + abs(jp))
            if tau > limits.torque_limits[i]:
                return (f'at t = {t:.2f} s holding f_nd = {f_nd:.1f} N takes {tau:.0f} N m '
                        f'on joint {i + 1}, over its limit {limits.torque_limits[i]:g}')
    return ''


def assumptions(plant: PlantConfig, ctrl: ControllerConfig) -> str:
    """Return which of the law's sets and bounds the plant is outside ('' if none)."""
    out = []
    k_lo, k_hi = 1.0 / ctrl.theta_max, 1.0 / ctrl.theta_min
    if not k_lo <= plant.k_e <= k_hi:
        out.append(f'k_e {plant.k_e:.0f} outside [{k_lo:.0f}, {k_hi:.0f}]')
    if not all(lo <= b <= hi for b, lo, hi in zip(plant.beta, ctrl.beta_min, ctrl.beta_max)):
        out.append('beta outside its set')
    if not ctrl.mu_min <= plant.mu <= ctrl.mu_max:
        out.append(f'mu {plant.mu:.2f} outside [{ctrl.mu_min:g}, {ctrl.mu_max:g}]')
    vartheta = [plant.k_e * b for b in plant.beta]
    if not all(lo <= v <= hi for v, lo, hi in zip(vartheta, ctrl.vartheta_min,
                                                  ctrl.vartheta_max)):
        out.append('vartheta = k_e beta outside its set')
    rate = plant.phi_e_amplitude * plant.w_e
    if rate > ctrl.delta_e:
        out.append(f'|dPhi_e/dt| {rate:.3f} m/s over delta_e {ctrl.delta_e:g}')
    disturbance = sqrt(2.0) * plant.disturbance_amplitude  # |(a, a)|
    if disturbance > ctrl.disturbance_bound:
        out.append(f'|f~| {disturbance:.1f} N over disturbance_bound '
                   f'{ctrl.disturbance_bound:g}')
    return '; '.join(out)
