"""
The SCARA-plus-surface plant of Section IV: ``derivatives(t, x, u)`` and ``output(t, x)``.

State x = (q1, q2, qd1, qd2) [rad, rad/s]. Input u = (tau1, tau2, f1, f2): the joint torque
[N m] and the task-space disturbance f~ [N] of Eq. (4), both held over a control sample. An
optional fifth element of u freezes sign(rdot_p) of the friction term, which
:meth:`Plant.advance` uses to integrate each side of a friction switch with a smooth
right-hand side.
Joint dynamics, with F_r = L_r f_n the interaction force of Eqs. (3), (5), (70)::

    M(q) qdd + C(q, qd) qd + J^T (F_r + f~) = tau

i.e. Eq. (4) mapped to joint space through the task Jacobian J = dr/dq (r depends on q and
on t through phi(t)). The contact is unilateral; friction uses the true sign().
"""

from __future__ import annotations

from dataclasses import dataclass
from math import cos, floor
from typing import NamedTuple, Sequence

from .integrators import locate_switch, rk4_step
from ..config.params import GeometryConfig, PlantConfig
from ..models.scara import coriolis_matrix, forward_kinematics, inverse_kinematics, mass_matrix
from ..models.surface import (contact_force, interaction_force, rest_position, sign, SurfaceAngle,
                              task_map, task_to_base)

__all__ = ['Plant', 'PlantOutput']


class PlantOutput(NamedTuple):
    """
    What the plant's sensors report at one instant.

    Attributes
    ----------
    q, qd : (2,) [rad, rad/s]
    force_xy : (2,) [N]
        Force the end effector exerts on the surface, base frame (contact and friction).
    f_n : float [N]
        Normal contact force, negative while pushing, 0 without contact.
    in_contact : bool
    r, rdot : (2,) [m, m/s]
        True task coordinates (69).
    phi_e : float [m]
        True surface rest position Phi_e(t).

    """

    q: tuple
    qd: tuple
    force_xy: tuple
    f_n: float
    in_contact: bool
    r: tuple
    rdot: tuple
    phi_e: float


@dataclass(frozen=True)
class Plant:
    """SCARA in contact with the rotating compliant surface."""

    geometry: GeometryConfig
    config: PlantConfig

    def disturbance(self, t: float) -> tuple[float, float]:
        """
        f~(t) = (-1)^round(t) [a, a] [N] (Section IV, S2); round half up at t = k + 0.5.

        Zero before ``disturbance_start`` (0 in Section IV).

        The simulator samples it at the middle of each control sample and holds it, like the
        torque: the switching instants k + 0.5 s fall on sample boundaries.
        """
        a = self.config.disturbance_amplitude
        if a == 0.0 or t < self.config.disturbance_start:
            return (0.0, 0.0)
        sgn = 1.0 if int(floor(t + 0.5)) % 2 == 0 else -1.0
        return (sgn * a, sgn * a)

    def initial_state(self) -> tuple[float, float, float, float]:
        """
        Return the state at rest: r_p(0) = initial_r_p, f_n(0) = initial_f_n (q2 > 0).

        With initial_gap > 0, that far off the surface along its normal instead (no contact).
        """
        g, c = self.geometry, self.config
        phi0 = SurfaceAngle.at(0.0, g).phi
        phi_e0, _ = rest_position(0.0, c.phi_e_amplitude, c.w_e)
        depth = c.initial_gap if c.initial_gap > 0.0 else c.initial_f_n / c.k_e
        r = (phi_e0 + depth, c.initial_r_p)
        x, y = task_to_base(r, phi0)
        q = inverse_kinematics(x + g.d, y, g.l1, g.l2)
        return (q[0], q[1], 0.0, 0.0)

    def derivatives(self, t: float, x: Sequence[float],
                    u: Sequence[float]) -> tuple[float, float, float, float]:
        """dx/dt at time t under the held input u = (tau1, tau2, f1, f2)."""
        c = self.config
        q, qd = x[:2], x[2:]
        task = task_map(t, q, qd, self.geometry, full=False)
        phi_e = c.phi_e_amplitude * cos(c.w_e * t)
        f_n = contact_force(task.r[0], phi_e, c.k_e)
        s_p = u[4] if len(u) > 4 else sign(task.rdot[1])
        # F_r + f~ with F_r = [f_n, mu sign(f_n) sign(rdot_p) f_n] (70)
        fx = f_n + u[2]
        fy = c.mu * sign(f_n) * s_p * f_n + u[3]
        (j11, j12), (j21, j22) = task.J
        # M qdd = tau - C qd - J^T (F_r + f~)
        (m11, m12), (m21, m22) = mass_matrix(q, c.beta)
        (c11, c12), (c21, c22) = coriolis_matrix(q, qd, c.beta)
        b1 = u[0] - c11 * qd[0] - c12 * qd[1] - (j11 * fx + j21 * fy)
        b2 = u[1] - c21 * qd[0] - c22 * qd[1] - (j12 * fx + j22 * fy)
        det = m11 * m22 - m12 * m21
        return (qd[0], qd[1], (m22 * b1 - m12 * b2) / det, (m11 * b2 - m21 * b1) / det)

    def sliding_velocity(self, t: float, x: Sequence[float]) -> float:
        """rdot_p [m/s], whose sign switches the friction force (the switching function)."""
        return task_map(t, x[:2], x[2:], self.geometry, full=False).rdot[1]

    def advance(self, t: float, x: Sequence[float], u: Sequence[float], h: float,
                steps: int, rdot_p: float | None = None) -> tuple:
        """
        Integrate ``steps`` RK4 steps of size h with u held, splitting at friction switches.

        Each step is integrated with sign(rdot_p) frozen at its value at the step's start; if
        rdot_p changes sign within the step, the switching instant is located
        (:func:`~arc_force_control.core.plant.integrators.locate_switch`) and the rest of the step
        is integrated with the new sign. From rest (rdot_p = 0) or when the new sign does not
        hold (sticking) the step keeps the true sign() at every stage. This keeps RK4's order
        (see the convergence study in docs/performance.md). ``rdot_p`` is the switching function at
        (t, x) when the caller already has it (:meth:`output` computes it).
        """
        f = self.derivatives
        g = self.sliding_velocity
        x = tuple(x)
        g0 = g(t, x) if rdot_p is None else rdot_p
        u = tuple(u[:4])
        for i in range(steps):
            t0 = t + i * h
            s0 = sign(g0)
            if s0 == 0.0:
                x = rk4_step(f, t0, x, u, h)
                g0 = g(t0 + h, x)
                continue
            x1 = rk4_step(f, t0, x, u + (s0,), h)
            g1 = g(t0 + h, x1)
            if sign(g1) != -s0:
                x, g0 = x1, g1
                continue
            s, xs = locate_switch(f, g, t0, x, u + (s0,), h, g0, g1)
            rest = h - s
            x2 = rk4_step(f, t0 + s, xs, u + (-s0,), rest) if rest > 0.0 else xs
            g2 = g(t0 + h, x2)
            if sign(g2) == s0:  # the new sign does not hold: sticking; use the true sign()
                x2 = rk4_step(f, t0 + s, xs, u, rest)
                g2 = g(t0 + h, x2)
            x, g0 = x2, g2
        return x

    def output(self, t: float, x: Sequence[float]) -> PlantOutput:
        """Sensor readings at time t: joint state and the contact force on the surface."""
        c = self.config
        q, qd = (x[0], x[1]), (x[2], x[3])
        task = task_map(t, q, qd, self.geometry, full=False)
        phi_e, _ = rest_position(t, c.phi_e_amplitude, c.w_e)
        f_n = contact_force(task.r[0], phi_e, c.k_e)
        f_r = interaction_force(f_n, task.rdot[1], c.mu)
        return PlantOutput(q, qd, task_to_base(f_r, task.phi.phi), f_n, f_n < 0.0, task.r,
                           task.rdot, phi_e)

    def end_effector(self, x: Sequence[float]) -> tuple[float, float]:
        """End-effector position in the base frame [m]."""
        return forward_kinematics(x[:2], self.geometry.l1, self.geometry.l2)
