"""
What a robot model gives the law, the safety layer and the certificate: one interface.

Two peers implement it: the SCARA of Section IV in closed form
(:class:`~arc_force_control.core.models.scara.ScaraModel`) and any serial arm from its URDF through
pinocchio (:class:`~arc_force_control.core.models.urdf_model.ArmModel`). Kinematics are those of
the tool frame in the base frame's axes: the position p (3,), the rotation R (3, 3), the 6 x n
Jacobian J = [J_v; J_w] (linear, then angular) and its rate along the motion; dynamics are M(q)
(without the armature, which the model gives apart), the Christoffel C(q, qd) and g(q); the limits
are the joints'. A planar robot lives in the base frame's x-y plane: z, and the rotations about x
and y, are 0.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol, runtime_checkable, Sequence

import numpy as np

__all__ = ['JointLimits', 'RobotModel', 'Setup']


class JointLimits(NamedTuple):
    """Per joint (n,): position [rad or m] lower and upper, |velocity| and |effort|."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@runtime_checkable
class RobotModel(Protocol):
    """The interface of a robot model; see the module docstring."""

    n: int
    joint_names: tuple
    #: the joints' reflected rotor inertia (n,) [kg m^2] the model knows (M excludes it)
    armature: np.ndarray

    def forward(self, q: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Return the tool's position p (3,) and rotation R (3, 3)."""

    def jacobian(self, q: Sequence[float]) -> np.ndarray:
        """Return J (6, n)."""

    def jacobian_dot(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Return dJ/dt (6, n) along the motion qd."""

    def jacobian_dot_times(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Return dJ/dt qd (6,)."""

    def kinematics(self, q: Sequence[float], qd: Sequence[float]) -> tuple:
        """Return p, R, J and dJ/dt at once."""

    def mass(self, q: Sequence[float]) -> np.ndarray:
        """Return M(q) (n, n), symmetric, without armature."""

    def coriolis(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Return the Christoffel C(q, qd) (n, n)."""

    def gravity(self, q: Sequence[float]) -> np.ndarray:
        """Return g(q) (n,)."""

    def limits(self) -> JointLimits:
        """Return the joints' limits."""

    def inertia_bound(self, setup):
        """Return k_r(q) >= lambda_max(K_z^-1/2 M_r K_z^-1/2) over the law's parameter box."""


class Setup(NamedTuple):
    """
    The law on a robot, assembled: what the safety layer, supervisor and certificate run on.

    The same for every robot. ``model`` a :class:`RobotModel`; ``task`` its task
    coordinates (``evaluate``, ``plane_at``); ``params`` the adapted parameters' set (a
    ParameterSet: names, lower, upper, nominal); ``dynamics`` the law's joint dynamics;
    ``gains`` and ``law`` the vector law's; ``home`` the start posture (n,); ``plane`` the
    surface at the start.
    """

    model: object
    task: object
    params: object
    dynamics: object
    gains: object
    law: object
    home: np.ndarray
    plane: object
