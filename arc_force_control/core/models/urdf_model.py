"""
A serial arm's model from its URDF through pinocchio: what the law needs at a tool frame.

A :class:`~arc_force_control.core.models.robot_model.RobotModel`, the peer of the SCARA's closed
form (:class:`~arc_force_control.core.models.scara.ScaraModel`). It needs the optional ``pin``
package (``pip install .[arm]``); nothing on the SCARA path imports it.

Dynamics, n joints, pi the 10 inertial parameters of every body (pinocchio's order: m,
m c, the inertia about the joint frame's origin)::

    M(q) qr_dd + C(q, qd) qr_d + g(q) = Y_SL(q, qd, qr_d, qr_dd) pi      (Property 3)

pinocchio gives the joint-torque regressor Y(q, v, a) with Y pi = M a + C(q, v) v + g, not
the Slotine-Li one. Its C is the Christoffel one, so C(q, v) w is a symmetric bilinear form
in (v, w), and polarization gives Y_SL exactly from two calls and the gravity regressor
(the two calls' gravities cancel; the law asks for Y(q, 0, 0) at that q anyway, for its
inertia regressors)::

    Y_SL(q, qd, w, a) = 1/4 [Y(q, qd + w, 4 a) - Y(q, qd - w, 0)] + Y(q, 0, 0)

The inertia-only regressor (M a = Y_M pi) is Y(q, 0, a) - Y(q, 0, 0). Joint armature,
viscous and Coulomb friction are not in pi: :meth:`ArmModel.joint_columns` gives their
columns, diag(qr_dd), diag(qd) and diag(sign qd).

Kinematics at the tool frame, in the base frame's axes (pinocchio's LOCAL_WORLD_ALIGNED):
the position p, the rotation R, the 6 x n Jacobian J = [J_v; J_w] (linear, then angular),
and dJ/dt qd (the frame's classical acceleration at zero joint acceleration).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin

from .robot_model import JointLimits

__all__ = ['ArmModel']


class ArmModel:
    """The rigid-body model of a serial arm at a tool frame; see the module docstring."""

    def __init__(self, model: 'pin.Model', tool_frame: str) -> None:
        if not model.existFrame(tool_frame):
            frames = ', '.join(f.name for f in model.frames)
            raise ValueError(f'tool frame {tool_frame!r} is not in the model (frames: {frames})')
        self.model = model
        self.data = model.createData()
        self.tool_frame = tool_frame
        self._frame = model.getFrameId(tool_frame)
        self.n = model.nv
        self.joint_names = tuple(model.names[1:])
        if model.nq != model.nv:
            raise ValueError('only revolute and prismatic joints are supported (nq != nv)')
        self._zero = np.zeros(self.n)
        self._zero.setflags(write=False)
        self._g_key: bytes | None = None   # the bytes of the q the gravity regressor is of
        self._g: np.ndarray | None = None

    @classmethod
    def from_urdf(cls, urdf: str, tool_frame: str, joints: Sequence[str] | None = None
                  ) -> 'ArmModel':
        """
        Build the model from a URDF string (``robot_description``) at ``tool_frame``.

        ``joints``: the arm's joints, in command order (default: every joint on the chain
        from the root to the tool frame); every other movable joint (a gripper's fingers)
        is locked at 0. ValueError names what is wrong: a URDF that does not parse, a joint
        or the tool frame that is not in it.
        """
        try:
            model = pin.buildModelFromXML(urdf)
        except Exception as exc:  # noqa: BLE001 - pinocchio raises plain RuntimeError
            raise ValueError(f'the URDF does not parse: {exc}') from exc
        if joints is None and model.existFrame(tool_frame):
            chain = model.supports[model.frames[model.getFrameId(tool_frame)].parentJoint]
            joints = [model.names[j] for j in chain if j != 0]
        if joints is not None:
            names = list(model.names[1:])
            missing = [j for j in joints if j not in names]
            if missing:
                raise ValueError(f'joint(s) {", ".join(missing)} not in the URDF '
                                 f'(its joints: {", ".join(names)})')
            locked = [model.getJointId(j) for j in names if j not in joints]
            if locked:
                model = pin.buildReducedModel(model, locked, pin.neutral(model))
            chain = list(model.names)[1:]
            if [chain.index(j) for j in joints] != list(range(len(joints))):
                raise ValueError(f'joints {list(joints)} are not in the chain order of the '
                                 f'URDF ({", ".join(chain)})')
        return cls(model, tool_frame)

    def tool_placement(self) -> tuple[np.ndarray, np.ndarray]:
        """
        Return the tool frame's rotation (3, 3) and position (3,) in the last joint's frame.

        ValueError if the tool frame is not on the last joint's body (a payload on it would
        not be the last body's parameters).
        """
        frame = self.model.frames[self._frame]
        if frame.parentJoint != self.model.njoints - 1:
            last = self.model.names[self.model.njoints - 1]
            raise ValueError(f"the tool frame {self.tool_frame!r} is not on the last joint's "
                             f'body ({last})')
        return frame.placement.rotation.copy(), frame.placement.translation.copy()

    def _q(self, q: Sequence[float]) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise ValueError(f'expected {self.n} joint values, got shape {q.shape}')
        return q

    def forward(self, q: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Return the tool frame's position p (3,) [m] and rotation R (3, 3) in the base."""
        q = self._q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        placement = self.data.oMf[self._frame]
        return placement.translation.copy(), placement.rotation.copy()

    def jacobian(self, q: Sequence[float]) -> np.ndarray:
        """Return J (6, n): the tool frame's linear and angular velocity, base axes."""
        q = self._q(q)
        return pin.computeFrameJacobian(self.model, self.data, q, self._frame,
                                        pin.LOCAL_WORLD_ALIGNED).copy()

    def jacobian_dot(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Return dJ/dt (6, n) along the motion qd, base axes (the rate of :meth:`jacobian`)."""
        q, qd = self._q(q), self._q(qd)
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, qd)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobianTimeVariation(self.model, self.data, self._frame,
                                                 pin.LOCAL_WORLD_ALIGNED).copy()

    def kinematics(self, q: Sequence[float], qd: Sequence[float]
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return p (3,), R (3, 3), J (6, n) and dJ/dt (6, n) at once (one kinematics pass)."""
        q, qd = self._q(q), self._q(qd)
        model, data, frame = self.model, self.data, self._frame
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        pin.updateFramePlacements(model, data)
        placement = data.oMf[frame]
        jac = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        jdot = pin.getFrameJacobianTimeVariation(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
        return placement.translation.copy(), placement.rotation.copy(), jac.copy(), jdot.copy()

    def jacobian_dot_times(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Return dJ/dt qd (6,): the frame's classical acceleration at zero joint acceleration."""
        q, qd = self._q(q), self._q(qd)
        pin.forwardKinematics(self.model, self.data, q, qd, np.zeros(self.n))
        acc = pin.getFrameClassicalAcceleration(self.model, self.data, self._frame,
                                                pin.LOCAL_WORLD_ALIGNED)
        return np.concatenate([acc.linear, acc.angular])

    @property
    def armature(self) -> np.ndarray:
        """Return the armature the model holds, per joint [kg m^2] (a URDF gives none: 0)."""
        return np.asarray(self.model.armature, dtype=float)[:self.n].copy()

    def inertia_bound(self, setup):
        """Return k_r(q) of Theorem 1's rate for the law of ``setup``: the Weyl bound [s]."""
        from ..law.weyl_bound import WeylBound
        return WeylBound(setup)

    def limits(self) -> JointLimits:
        """Return the URDF's joint limits: position, velocity and effort, per joint."""
        m, n = self.model, self.n
        return JointLimits(*(np.array(v, dtype=float)[:n].copy() for v in (
            m.lowerPositionLimit, m.upperPositionLimit, m.velocityLimit, m.effortLimit)))

    def mass(self, q: Sequence[float]) -> np.ndarray:
        """Return M(q) (n, n), symmetric, without joint armature."""
        m = pin.crba(self.model, self.data, self._q(q)).copy()
        m = np.triu(m) + np.triu(m, 1).T   # crba fills the upper triangle
        return m - np.diag(np.asarray(self.model.armature))

    def coriolis(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Return the Christoffel C(q, qd) (n, n): dM/dt - 2 C is skew (Property 2)."""
        return pin.computeCoriolisMatrix(self.model, self.data, self._q(q),
                                         self._q(qd)).copy()

    def gravity(self, q: Sequence[float]) -> np.ndarray:
        """Return g(q) (n,) [N m]."""
        return pin.computeGeneralizedGravity(self.model, self.data, self._q(q)).copy()

    def parameters(self) -> np.ndarray:
        """Return pi (10 x bodies): the model's inertial parameters, pinocchio's order."""
        return np.concatenate([self.model.inertias[i].toDynamicParameters()
                               for i in range(1, self.model.njoints)])

    def _y(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        return pin.computeJointTorqueRegressor(self.model, self.data, q, v, a).copy()

    def regressor(self, q: Sequence[float], qd: Sequence[float], qr_d: Sequence[float],
                  qr_dd: Sequence[float]) -> np.ndarray:
        """Return Y_SL (n, 10 x bodies): Y pi = M qr_dd + C(q, qd) qr_d + g (polarization)."""
        q, qd, w, a = self._q(q), self._q(qd), self._q(qr_d), self._q(qr_dd)
        return self.regressor_of_arrays(q, qd, w, a)

    def regressor_of_arrays(self, q: np.ndarray, qd: np.ndarray, w: np.ndarray,
                            a: np.ndarray) -> np.ndarray:
        """:meth:`regressor` for float arrays of shape (n,), unchecked (the law's hot path)."""
        # Y(q, v, a) pi = M a + B(v, v) + g with B(v, v) = C(q, v) v quadratic in v, so
        # (Y(q, qd + w, 4 a) - Y(q, qd - w, 0)) / 4 = M a + (B(qd + w) - B(qd - w)) / 4
        # = M a + C(q, qd) w (Slotine-Li's), the two gravities cancelling: g added back
        m, d = self.model, self.data
        y = 0.25 * pin.computeJointTorqueRegressor(m, d, q, qd + w, 4.0 * a)
        y -= 0.25 * pin.computeJointTorqueRegressor(m, d, q, qd - w, self._zero)
        y += self._gravity_regressor_of_array(q)
        return y

    def inertia_regressor_of_arrays(self, q: np.ndarray, a: np.ndarray) -> np.ndarray:
        """:meth:`inertia_regressor` for float arrays of shape (n,), unchecked."""
        y = pin.computeJointTorqueRegressor(self.model, self.data, q, self._zero, a).copy()
        y -= self._gravity_regressor_of_array(q)
        return y

    def kinetic_energy_regressor(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Return y (10 x bodies) with y pi = v^T M(q) v / 2; float arrays (n,), unchecked."""
        return pin.computeKineticEnergyRegressor(self.model, self.data, q, v).copy()

    def inertia_regressor(self, q: Sequence[float], a: Sequence[float]) -> np.ndarray:
        """Return Y_M (n, 10 x bodies) with Y_M pi = M(q) a."""
        q, a = self._q(q), self._q(a)
        return self._y(q, self._zero, a) - self.gravity_regressor(q)

    def gravity_regressor(self, q: Sequence[float]) -> np.ndarray:
        """
        Return Y(q, 0, 0) (n, 10 x bodies), Y pi = g(q); kept for the last q asked.

        The law asks for it several times a sample at one q (each inertia image): a repeated
        q costs a comparison, not a pass of the algorithm. The result is read-only.
        """
        return self._gravity_regressor_of_array(self._q(q))

    def _gravity_regressor_of_array(self, q: np.ndarray) -> np.ndarray:
        """:meth:`gravity_regressor` of a float array (n,), unchecked."""
        key = q.tobytes()   # exact: the same bits, the same regressor
        if key != self._g_key:
            self._g = self._y(q, self._zero, self._zero)
            self._g.setflags(write=False)
            self._g_key = key
        return self._g

    def joint_columns(self, qd: Sequence[float], qr_dd: Sequence[float]) -> np.ndarray:
        """Return [diag(qr_dd), diag(qd), diag(sign qd)] (n, 3n): armature, viscous, Coulomb."""
        qd, a = self._q(qd), self._q(qr_dd)
        return np.hstack([np.diag(a), np.diag(qd), np.diag(np.sign(qd))])
