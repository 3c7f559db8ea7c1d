"""
The MuJoCo plant of a serial arm pressing on a compliant plane: the general arm's true plant.

The counterpart of :mod:`~arc_force_control.core.plant.scara_plant` (the SCARA of Section IV) for
any arm described by a URDF. It needs the optional ``mujoco`` package (``pip install .[arm]``);
nothing on the SCARA path imports it. The MuJoCo model is built in code with :class:`mujoco.MjSpec`
from the URDF string, then extended with one torque motor per arm joint (gear 1, no control or
force limit: torque limits are the controller's safety layer's job), a site at the F/T frame
carrying MuJoCo ``force`` and ``torque`` sensors, a site at the tool tip, gravity (0, 0, -9.81) and
a fixed time step.

The surface is the plane through ``p0`` with outer unit normal ``n`` (from the surface into
free space). With ``surface='eq3'`` (default) it is the model of Yao and Tomizuka's paper
(Eqs. (3) and (70), as in the SCARA plant), applied as an external force so that the true
k_e, mu and Phi_e are known exactly::

    r_f = n . (p_tip - p0)                         normal distance, > 0 off the surface
    Phi_e(t) = a cos(w t)                           rest position along n
    f_n = k_e (r_f - Phi_e)  if negative, else 0    Eq. (3), negative while pushing
    F = f_n n + mu |f_n| v_t / |v_t|                force the tool exerts on the surface

with v_t the tip's velocity in the plane: Coulomb friction as in Eq. (70), mu |f_n| against
the sliding velocity on the tool, zero when v_t is exactly zero. The tool receives -F at the
tip point, as the tool body's ``xfrc_applied``: the force and its moment about the body's
centre of mass, (p_tip - x_com) x (-F). MuJoCo maps that to the joints as J_tip^T (-F)
(:meth:`ArmPlant.applied_joint_force`). ``xfrc_applied`` and not ``qfrc_applied``, because
the F/T sensor (MuJoCo's ``cfrc_int``) only sees body wrenches. With
``surface='mujoco'`` MuJoCo's own soft contact is used instead (see :class:`ArmPlant`).

Joint dynamics, with f~ the task-space disturbance of Eq. (4) in the base frame::

    (M(q) + B) qdd + C(q, qd) qd + g(q) + tau_f(qd) + J_tip^T (F + f~) = tau

B = diag(b) the joints' armature (the rotor inertia reflected through the gear, MuJoCo's
joint ``armature``) and tau_f the joints' friction (:class:`JointFriction`), both the
plant's alone: the law's model is the URDF's, B = 0 and tau_f = 0. Without either (the
default) the plant is the law's own model.

Joint friction, per joint i, smooth through qd_i = 0 and dissipative (qd_i tau_f,i >= 0)::

    tau_f,i = f_v,i qd_i + f_c,i tanh(qd_i / v_c)                     viscous, Coulomb
              + phi1_i / (1 + exp(-phi2_i (qd_i + phi3_i)))
              - phi1_i / (1 + exp(-phi2_i phi3_i))                     the sigmoid of Gaz et al.

The sigmoid is the friction model C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano and
A. De Luca identified on the Franka Emika Panda ("Dynamic Identification of the Franka Emika
Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based Optimization", IEEE
RA-L 4(4), 2019), zero at rest by its second term. The smooth Coulomb term tanh(qd / v_c)
keeps the right-hand side smooth for RK4; it acts as a viscous slope f_c / v_c below v_c,
and :meth:`ArmPlant.from_urdf` refuses a slope the step cannot integrate stably.

Sign conventions
----------------
``output().force`` and ``f_n`` are what the tool exerts on the surface (as in the SCARA
plant's ``force_xy``): pushing gives f_n < 0 and a force along -n. The disturbance f~ enters
like F (the SCARA plant's u[2:4]): the tool receives -f~. The F/T wrench is MuJoCo's sensors'
reading unchanged: the wrench the robot side (the F/T link's parent) exerts on the tool side
(the subtree of the F/T link: the sensor link, the tool and the payload), the force and the
moment about the F/T frame's origin, both in the F/T frame. It is the wrench the tool exerts
on the environment as the sensor measures it, gravity and inertia of the tool side included:
held still in contact, R_ft f_ft = F + m_tool (0, 0, 9.81) in the base frame.

Integration
-----------
Classical RK4 with fixed step, the surface force re-evaluated at each of the four stages
from that stage's state, and so is the joint friction (``qfrc_applied``). MuJoCo's own
RK4 (``mj_step``) holds ``xfrc_applied`` over the step. With that zero-order hold, a
spring of frequency w integrates with the amplification det = 1 + (h w)^2 / 2 > 1 per
step, so the contact gains energy. Re-evaluating at the stages makes the contact part of
the right-hand side, as in the SCARA plant. One
frictionless bounce of a 2R arm on k_e = 4000 N/m at h = 0.5 ms, its energy's largest
relative error: 1.4e-5 here, 5.8e-2 with the force held under MuJoCo's RK4, 1.2e-2 held
under implicitfast. The stages use
``mj_fwdPosition``, ``mj_fwdVelocity``, the force, then ``mj_forwardSkip`` from the
acceleration stage (MuJoCo's tableau, time and state update; hinge and slide joints only, so
qpos + h qvel is exact). With ``surface='mujoco'`` nothing is applied at the stages and
``mj_step`` with ``mjINT_RK4`` is used directly; the joint friction is then held over the
step from its start, as the disturbance is. Both paths are deterministic: the same
state and torques give the same bits.

The friction's stick/slip discontinuity: by default the exact direction v_t / |v_t| at every
stage, like the SCARA plant's sign(). While the tool sticks, the tangential velocity then
chatters about zero, by about h mu |f_n| / m_eff per step (h = 0.5 ms, mu |f_n| = 12 N, an
effective mass of 2 kg: 3 mm/s). ``friction_smoothing = v_s > 0`` [m/s] replaces the
direction by tanh(|v_t| / v_s) v_t / |v_t|, smooth through zero (a viscous slope mu |f_n| /
v_s below v_s). Friction switches are not located within a step as in the SCARA plant: in the
plane the switching set is a point (v_t = 0), not a sign change.

Payload: an extra body, child of the tool body at the tool frame, with the payload's mass,
centre and inertia as its explicit inertial. It is not merged into the tool link's inertia,
so the URDF's links stay as written. It lies below the F/T link, so the sensor sees it.
:meth:`ArmPlant.payload_parameters` gives its 10 parameters in the last joint's body, which
the controller's regressor estimates.

Inertias: the compiler keeps the URDF's inertias exactly as they are: ``balanceinertia``
false, ``inertiafromgeom`` false (no geom adds mass), ``discardvisual`` true,
``fusestatic`` false. Without ``fusestatic`` false the F/T and tool links would be merged
into their parent, leaving no body for the force sensor. ``boundmass`` and ``boundinertia``
are 0. The URDF's collision geoms stay, for viewing only, with ``contype`` and
``conaffinity`` 0: no link touches another or the table. Mesh geoms and mesh assets are
dropped because their files are not needed. URDF damping and friction, if present, become
MuJoCo's joint damping and frictionloss (the packaged URDFs have none); armature is the
``armature`` given, 0 by default. The URDF's effort limits are not
applied (``actfrclimited`` false). Joint position limits stay, as hard stops, unless
``joint_limits=False``.
"""

from __future__ import annotations

import copy
from math import cos, isfinite, sqrt, tanh
from typing import Callable, NamedTuple, Sequence
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

__all__ = ['ArmPlant', 'ArmPlantOutput', 'JointFriction', 'Payload', 'payload_parameters']

#: Compiler settings forced into the URDF's ``<mujoco>`` element (see the module docstring).
_COMPILER = {'discardvisual': 'true', 'fusestatic': 'false', 'balanceinertia': 'false',
             'inertiafromgeom': 'false', 'boundmass': '0', 'boundinertia': '0'}
#: Impedance of the 'mujoco' contact: flat solimp d0 = dwidth = d.
_IMPEDANCE = 0.01
#: Default normal damping of the 'mujoco' contact [N s/m].
_MUJOCO_DAMPING = 20.0
#: The 'mujoco' table box: half extent in the plane and half thickness [m].
_TABLE_HALF = (2.0, 0.05)


class Payload(NamedTuple):
    """
    A load rigidly fixed to the tool, unknown to the controller.

    Attributes
    ----------
    mass : float [kg]
    com : (3,) [m]
        Centre of mass in the tool frame.
    inertia : (3, 3) [kg m^2]
        Inertia about the centre of mass, tool frame axes; symmetric, physically valid
        (principal moments satisfy A + B >= C) since MuJoCo checks it.

    """

    mass: float
    com: Sequence[float] = (0.0, 0.0, 0.0)
    inertia: Sequence[Sequence[float]] = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


class JointFriction(NamedTuple):
    """
    The friction torque tau_f(qd) of each arm joint (see the module docstring), (n,) each.

    Attributes
    ----------
    viscous : (n,) [N m s/rad]
        f_v >= 0.
    coulomb : (n,) [N m]
        f_c >= 0, the level of f_c tanh(qd / v_c).
    coulomb_velocity : float [rad/s]
        v_c > 0.
    phi1, phi2, phi3 : (n,) [N m, s/rad, rad/s]
        The sigmoid of Gaz et al. (2019): phi1 >= 0 its span, phi2 >= 0 its steepness,
        phi3 its offset (the sigmoid's centre at qd = -phi3).

    """

    viscous: Sequence[float]
    coulomb: Sequence[float]
    coulomb_velocity: float
    phi1: Sequence[float]
    phi2: Sequence[float]
    phi3: Sequence[float]

    @classmethod
    def make(cls, n: int, viscous: Sequence[float] = (0.0,), coulomb: Sequence[float] = (0.0,),
             coulomb_velocity: float = 0.02, phi1: Sequence[float] = (0.0,),
             phi2: Sequence[float] = (0.0,), phi3: Sequence[float] = (0.0,)
             ) -> 'JointFriction':
        """
        Return the friction of ``n`` joints: each field one value (every joint) or ``n``.

        Raises
        ------
        ValueError
            A field of another length, a value that is not finite, a negative f_v, f_c,
            phi1 or phi2 (friction that would feed energy in), v_c <= 0.

        """
        def per_joint(name: str, value: Sequence[float]) -> np.ndarray:
            x = np.atleast_1d(np.asarray(value, dtype=float))
            if x.ndim != 1 or x.size not in (1, n) or not np.all(np.isfinite(x)):
                raise ValueError(f'joint friction {name}: one finite value or {n} (one per '
                                 f'joint), got {value!r}')
            if name != 'phi3' and np.any(x < 0.0):
                raise ValueError(f'joint friction {name} must be >= 0 (friction dissipates), '
                                 f'got {value!r}')
            return np.broadcast_to(x, (n,)).copy()
        if not (isfinite(coulomb_velocity) and coulomb_velocity > 0.0):
            raise ValueError(f'joint friction coulomb_velocity must be > 0, got '
                             f'{coulomb_velocity!r}')
        return cls(per_joint('viscous', viscous), per_joint('coulomb', coulomb),
                   float(coulomb_velocity), per_joint('phi1', phi1), per_joint('phi2', phi2),
                   per_joint('phi3', phi3))

    def torque(self, qd: Sequence[float]) -> np.ndarray:
        """
        Return tau_f(qd) (n,) [N m]: the torque each joint loses to friction at qd.

        The sigmoid as 1 / (1 + exp(-x)) = (1 + tanh(x / 2)) / 2, which cannot overflow.
        """
        return np.array(self.evaluator()(np.asarray(qd, dtype=float)))

    def evaluator(self) -> Callable[[np.ndarray], list]:
        """
        Return a function of qd (n,) giving tau_f(qd) as a list, for the plant's stages.

        Scalar arithmetic over the joints, the terms that are zero on every joint left out:
        it runs at every RK4 stage, where numpy's per-call cost on 7-vectors would be ten
        times the arithmetic's.
        """
        f_v, f_c = self.viscous.tolist(), self.coulomb.tolist()
        inv_vc = 1.0 / self.coulomb_velocity
        half = [0.5 * p for p in self.phi1.tolist()]
        rate = [0.5 * p for p in self.phi2.tolist()]
        shift = self.phi3.tolist()
        rest = [h + h * tanh(r * c) for h, r, c in zip(half, rate, shift)]   # the value at 0
        linear, sigmoid = bool(any(f_v) or any(f_c)), bool(any(half) and any(rate))
        if linear and not sigmoid:
            return lambda v: [a * x + b * tanh(x * inv_vc)
                              for a, b, x in zip(f_v, f_c, v.tolist())]
        if sigmoid and not linear:
            return lambda v: [h + h * tanh(r * (x + c)) - z
                              for h, r, c, z, x in zip(half, rate, shift, rest, v.tolist())]
        return lambda v: [a * x + b * tanh(x * inv_vc) + h + h * tanh(r * (x + c)) - z
                          for a, b, h, r, c, z, x in zip(f_v, f_c, half, rate, shift, rest,
                                                         v.tolist())]

    def slope(self) -> np.ndarray:
        """Return the largest d tau_f,i / d qd_i over all qd (n,) [N m s/rad]."""
        return self.viscous + self.coulomb / self.coulomb_velocity + self.phi1 * self.phi2 / 4.0

    def is_zero(self) -> bool:
        """Return whether every joint's friction is zero at every velocity."""
        return not (np.any(self.viscous) or np.any(self.coulomb)
                    or np.any(self.phi1 * self.phi2))


class ArmPlantOutput(NamedTuple):
    """
    The plant's true state and sensor readings at one instant.

    Attributes
    ----------
    time : float [s]
    q, qd : (n,) [rad or m, rad/s or m/s]
    p_tip, v_tip : (3,) [m, m/s]
        Tool tip position and velocity, base frame.
    r_f : float [m]
        n . (p_tip - p0), > 0 off the surface.
    f_n : float [N]
        Normal force the tool exerts on the surface (along n), negative while pushing, 0
        without contact.
    force : (3,) [N]
        Contact force the tool exerts on the surface, base frame: normal and friction (the
        disturbance is not included).
    in_contact : bool
        f_n < 0.
    phi_e : float [m]
        The surface's rest position Phi_e(t) along n (0 with ``surface='mujoco'``).
    ft_force, ft_torque : (3,) [N, N m]
        The F/T sensor's wrench in the F/T frame: what the robot side exerts on the tool side,
        moment about the F/T frame's origin (see the module docstring).

    """

    time: float
    q: np.ndarray
    qd: np.ndarray
    p_tip: np.ndarray
    v_tip: np.ndarray
    r_f: float
    f_n: float
    force: np.ndarray
    in_contact: bool
    phi_e: float
    ft_force: np.ndarray
    ft_torque: np.ndarray


def payload_parameters(payload: Payload, rotation: Sequence[Sequence[float]] = np.eye(3),
                       translation: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """
    Return the payload's 10 inertial parameters in a body frame, pinocchio's order.

    Parameters
    ----------
    payload : Payload
        Mass, centre and inertia in the tool frame.
    rotation : (3, 3)
        Rotation of the tool frame in the body frame (columns: tool axes in body axes).
    translation : (3,) [m]
        Position of the tool frame's origin in the body frame.

    Returns
    -------
    (10,) ndarray
        [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]: c the centre and I the
        inertia about the body frame's origin, body axes; equal to pinocchio's
        ``Inertia(m, c, I_c).toDynamicParameters()`` in that frame.

    """
    m = float(payload.mass)
    r = np.asarray(rotation, dtype=float)
    c = r @ np.asarray(payload.com, dtype=float) + np.asarray(translation, dtype=float)
    i_c = r @ np.asarray(payload.inertia, dtype=float) @ r.T
    i_o = i_c + m * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([m, *(m * c), i_o[0, 0], i_o[0, 1], i_o[1, 1], i_o[0, 2], i_o[1, 2],
                     i_o[2, 2]])


def _force_compiler(urdf: str) -> str:
    """Return the URDF with the compiler settings of :data:`_COMPILER` in ``<mujoco>``."""
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise ValueError(f'the URDF does not parse: {exc}') from exc
    ext = root.find('mujoco')
    if ext is None:
        ext = ET.SubElement(root, 'mujoco')
    compiler = ext.find('compiler')
    if compiler is None:
        compiler = ET.SubElement(ext, 'compiler')
    for key, value in _COMPILER.items():
        compiler.set(key, value)
    return ET.tostring(root, encoding='unicode')


def _unit(v: Sequence[float], what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f'{what} must be 3 finite numbers, got {v!r}')
    norm = np.linalg.norm(v)
    if norm == 0.0:
        raise ValueError(f'{what} must not be zero')
    return v / norm


class ArmPlant:
    """
    A serial arm in MuJoCo, its tool on a compliant plane; build it with :meth:`from_urdf`.

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The compiled model and its state. After :meth:`output`, ``data`` holds the forward
        pass at the current state (``xfrc_applied``: the surface and disturbance forces).
    n : int
        Number of arm joints (actuators), in ``joint_names`` order.
    joint_names : tuple of str
    normal, point : (3,)
        The plane's outer unit normal and a point on it, base frame [m].
    k_e, mu : float [N/m, -]
        The true surface stiffness of Eq. (3) and friction coefficient of Eq. (70).
    contact_diagonal, contact_damping : float or None
        ``surface='mujoco'``: MuJoCo's diagonal A of the contact's normal row [1/kg] and the
        normal damping D [N s/m] in the pair's solref. None otherwise.
    joint_friction : JointFriction or None
        The joints' friction tau_f (None: none).
    armature : (n,) [kg m^2]
        The joints' armature b (MuJoCo's ``dof_armature``).

    """

    def __init__(self, model: 'mujoco.MjModel', *, tool_frame: str, ft_frame: str,
                 normal: np.ndarray, point: np.ndarray, k_e: float, mu: float,
                 rest_amplitude: float, rest_omega: float, payload: Payload | None,
                 surface: str, friction_smoothing: float,
                 disturbance: Callable[[float], Sequence[float]] | None,
                 contact_damping: float | None,
                 joint_friction: JointFriction | None = None) -> None:
        """Wrap a compiled model; use :meth:`from_urdf`, which builds it."""
        self.model = model
        self.data = mujoco.MjData(model)
        self.n = model.nu
        self.joint_friction = joint_friction
        self._friction = (None if joint_friction is None or joint_friction.is_zero()
                          else joint_friction.evaluator())
        self.armature = model.dof_armature.copy()
        self.joint_names = tuple(model.joint(model.actuator_trnid[i, 0]).name
                                 for i in range(model.nu))
        self.tool_frame, self.ft_frame = tool_frame, ft_frame
        self.normal, self.point = normal, point
        self._n, self._p0 = tuple(normal.tolist()), tuple(point.tolist())
        self.k_e, self.mu = float(k_e), float(mu)
        self.rest_amplitude, self.rest_omega = float(rest_amplitude), float(rest_omega)
        self.payload = payload
        self.surface = surface
        self.friction_smoothing = float(friction_smoothing)
        self.disturbance = disturbance
        self.timestep = float(model.opt.timestep)
        self._tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, 'tool_tip_site')
        self._ft = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, 'ft_site')
        self._tool_body = int(model.site_bodyid[self._tip])
        self._ft_sensors = (int(model.sensor('ft_force').adr[0]),
                            int(model.sensor('ft_torque').adr[0]))
        self._jacp = np.zeros((3, model.nv))
        self._f_dist = (0.0, 0.0, 0.0)
        # inverse dynamics: a copy of the model without constraints (contacts, limits)
        self._inv_model = copy.copy(model)
        self._inv_model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        self._inv_data = mujoco.MjData(self._inv_model)
        self.contact_diagonal = self.contact_damping = None
        if surface == 'mujoco':
            self._table = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, 'table')
            self._sphere = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, 'tool_tip_sphere')
            self._calibrate(contact_damping)
        self.reset(np.zeros(self.n))

    # -- construction -----------------------------------------------------------------------

    @classmethod
    def from_urdf(cls, urdf: str, tool_frame: str, ft_frame: str, plane_normal: Sequence[float],
                  plane_point: Sequence[float], *, k_e: float, mu: float,
                  rest_amplitude: float = 0.0, rest_omega: float = 0.0,
                  payload: Payload | None = None, timestep: float = 0.0005,
                  surface: str = 'eq3', joints: Sequence[str] | None = None,
                  friction_smoothing: float = 0.0,
                  disturbance: Callable[[float], Sequence[float]] | None = None,
                  contact_damping: float | None = None, tip_radius: float = 0.005,
                  joint_limits: bool = True, armature: Sequence[float] | None = None,
                  joint_friction: JointFriction | None = None) -> 'ArmPlant':
        """
        Build the plant from a URDF string.

        Parameters
        ----------
        urdf : str
            The robot description. Its root link is the base frame, fixed to the world.
        tool_frame, ft_frame : str
            Links (bodies) of the tool tip and of the F/T sensor; fixed links, the tool at or
            below the sensor.
        plane_normal : (3,)
            Outer normal of the surface, base frame (normalized here).
        plane_point : (3,) [m]
            A point p0 of the undeformed surface at rest (Phi_e = 0), base frame.
        k_e : float [N/m]
            Surface stiffness of Eq. (3), > 0.
        mu : float
            Coulomb friction coefficient of Eq. (70), >= 0.
        rest_amplitude, rest_omega : float [m, rad/s]
            Phi_e(t) = rest_amplitude cos(rest_omega t) (``surface='eq3'`` only).
        payload : Payload, optional
            A load welded to the tool, in the plant only: an extra body child of the tool
            body at the tool frame, with the payload's explicit inertial.
        timestep : float [s]
            MuJoCo's fixed step h.
        surface : {'eq3', 'mujoco'}
            'eq3': Eq. (3) and Coulomb friction applied as an external force at the tip.
            'mujoco': MuJoCo's soft contact between a box table whose top face is
            ``tip_radius`` below the plane and a sphere of that radius at the tip (so the
            contact's distance is r_f); an explicit pair with flat solimp (d0 = dwidth = d =
            0.01), solref = (-k_e (1 - d) A, -D (1 - d) A), so that the static stiffness is
            k_e and the normal damping D; friction mu, elliptic cone, impratio 100.
        joints : sequence of str, optional
            The arm's joints in command order (tree order); other movable joints are locked
            at 0. Default: every movable joint.
        friction_smoothing : float [m/s]
            0: the exact friction direction; v_s > 0: tanh(|v_t| / v_s) v_t / |v_t|.
        disturbance : callable, optional
            f~(t) -> (3,) [N], base frame, Eq. (4): sampled at the middle of each MuJoCo step
            and held over it (a square wave switching on step boundaries stays exact).
        contact_damping : float [N s/m], optional
            D of ``surface='mujoco'`` (default 20). With the soft cone's friction rows it also
            sets the creep: sticking tangential loads slide at about mu |f_n| / (100 D).
        tip_radius : float [m]
            Radius of the 'mujoco' tip sphere.
        joint_limits : bool
            Keep the URDF's position limits as MuJoCo joint limits (hard stops).
        armature : sequence of float [kg m^2], optional
            b >= 0 of each arm joint (one value: every joint), MuJoCo's joint ``armature``:
            added to the diagonal of M in the plant only. Default: 0.
        joint_friction : JointFriction, optional
            The joints' friction tau_f(qd), in the plant only; its largest slope must
            satisfy h lambda_max(M^-1 diag(slope)) <= 2 at q = 0 (RK4 is stable on a
            decaying mode up to 2.79), else ValueError. Default: none.

        Returns
        -------
        ArmPlant
            At q = 0, qd = 0, t = 0, zero torque.

        Raises
        ------
        ValueError
            A URDF that does not parse or compile, a missing link or joint, joints out of the
            tree order, a bad surface or parameter, an armature or friction that does not fit
            the joints, a friction too steep for the step.

        """
        normal = _unit(plane_normal, 'plane_normal')
        point = np.asarray(plane_point, dtype=float)
        if point.shape != (3,):
            raise ValueError(f'plane_point must be 3 numbers, got {plane_point!r}')
        if surface not in ('eq3', 'mujoco'):
            raise ValueError(f"surface must be 'eq3' or 'mujoco', got {surface!r}")
        if not (isfinite(k_e) and k_e > 0.0) or not (isfinite(mu) and mu >= 0.0):
            raise ValueError(f'need k_e > 0 and mu >= 0, got k_e={k_e}, mu={mu}')
        if not (isfinite(timestep) and timestep > 0.0):
            raise ValueError(f'timestep must be positive, got {timestep}')
        if friction_smoothing < 0.0:
            raise ValueError('friction_smoothing must be >= 0')
        if surface == 'mujoco':
            if rest_amplitude != 0.0:
                raise ValueError("a moving rest position Phi_e needs surface='eq3'")
            if friction_smoothing:
                raise ValueError("friction_smoothing applies to surface='eq3' only")
        elif contact_damping is not None:
            raise ValueError("contact_damping applies to surface='mujoco' only (Eq. (3) has "
                             'no damping)')
        try:
            spec = mujoco.MjSpec.from_string(_force_compiler(urdf))
        except Exception as exc:  # noqa: BLE001 - mujoco raises plain ValueError
            raise ValueError(f'the URDF does not parse: {exc}') from exc
        c = spec.compiler
        c.discardvisual, c.fusestatic, c.balanceinertia = True, False, False
        c.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        bodies = [b.name for b in spec.bodies]
        for frame in (tool_frame, ft_frame):
            if frame not in bodies:
                raise ValueError(f'link {frame!r} is not in the URDF (links: '
                                 f'{", ".join(bodies[1:])})')
        cls._arm_joints(spec, joints)
        for g in list(spec.geoms):
            if g.type == mujoco.mjtGeom.mjGEOM_MESH:
                spec.delete(g)
            else:
                g.contype, g.conaffinity = 0, 0
        for mesh in list(spec.meshes):
            spec.delete(mesh)
        off = mujoco.mjtLimited.mjLIMITED_FALSE
        n = len(spec.joints)
        if armature is not None:
            b = np.atleast_1d(np.asarray(armature, dtype=float))
            if b.ndim != 1 or b.size not in (1, n) or not np.all(np.isfinite(b)) \
                    or np.any(b < 0.0):
                raise ValueError(f'armature: one value >= 0 or {n} (one per joint), got '
                                 f'{armature!r}')
            for j, value in zip(spec.joints, np.broadcast_to(b, (n,))):
                j.armature = float(value)
        if joint_friction is not None and any(
                len(x) != n for x in (joint_friction.viscous, joint_friction.coulomb,
                                      joint_friction.phi1, joint_friction.phi2,
                                      joint_friction.phi3)):
            raise ValueError(f'joint_friction: {n} values per field, one per joint (use '
                             'JointFriction.make)')
        for j in spec.joints:
            j.actfrclimited = off
            if not joint_limits:
                j.limited = off
            spec.add_actuator(name=f'{j.name}_motor', target=j.name,
                              trntype=mujoco.mjtTrn.mjTRN_JOINT, gear=[1, 0, 0, 0, 0, 0],
                              ctrllimited=off, forcelimited=off)
        ft, tool = spec.body(ft_frame), spec.body(tool_frame)
        ft.add_site(name='ft_site')
        tool.add_site(name='tool_tip_site')
        spec.add_sensor(name='ft_force', type=mujoco.mjtSensor.mjSENS_FORCE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname='ft_site')
        spec.add_sensor(name='ft_torque', type=mujoco.mjtSensor.mjSENS_TORQUE,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname='ft_site')
        if payload is not None:
            payload = Payload(float(payload.mass), tuple(np.asarray(payload.com, float)),
                              np.asarray(payload.inertia, float))
            body = tool.add_body(name='payload')
            body.explicitinertial = True
            body.mass, body.ipos = payload.mass, payload.com
            i = payload.inertia
            if i[0, 1] == i[0, 2] == i[1, 2] == 0.0:   # diagonal: a point mass allowed
                body.inertia = np.diag(i)
            else:
                body.fullinertia = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
        opt = spec.option
        opt.timestep = timestep
        opt.gravity = [0.0, 0.0, -9.81]
        opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        if surface == 'eq3':
            opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        else:
            cls._add_table(spec, tool, normal, point, mu, tip_radius)
        try:
            model = spec.compile()
        except Exception as exc:  # noqa: BLE001
            raise ValueError(f'MuJoCo does not compile the model: {exc}') from exc
        ids = [model.body(b).id for b in (ft_frame, tool_frame)]
        b = ids[1]
        while b not in (ids[0], 0):
            b = model.body_parentid[b]
        if b != ids[0]:
            raise ValueError(f'the tool link {tool_frame!r} is not at or below the F/T link '
                             f'{ft_frame!r}')
        if model.body_dofnum[ids[0]] or model.nq != model.nv:
            raise ValueError('the F/T link must be fixed to its parent, and the arm joints '
                             'revolute or prismatic')
        if joint_friction is not None:
            cls._check_friction_step(model, joint_friction)
        return cls(model, tool_frame=tool_frame, ft_frame=ft_frame, normal=normal,
                   point=point, k_e=k_e, mu=mu, rest_amplitude=rest_amplitude,
                   rest_omega=rest_omega, payload=payload, surface=surface,
                   friction_smoothing=friction_smoothing, disturbance=disturbance,
                   contact_damping=contact_damping, joint_friction=joint_friction)

    @staticmethod
    def _check_friction_step(model: 'mujoco.MjModel', friction: JointFriction) -> None:
        """
        Refuse a friction whose steepest slope RK4 cannot integrate at the step.

        The friction's largest slopes S = diag(d tau_f / d qd) act as damping: a mode
        decays at the rates lambda of M^-1 S, which RK4 integrates stably while
        h lambda <= 2.79; 2 is required, at q = 0 (M of the distal joints, the binding ones,
        hardly changes with q).
        """
        d = mujoco.MjData(model)
        mujoco.mj_fwdPosition(model, d)   # factorizes M at q = 0
        rates = np.zeros((model.nv, model.nv))
        mujoco.mj_solveM(model, d, rates, np.diag(friction.slope()))   # (M^-1 S)^T
        rates = np.linalg.eigvals(rates).real
        worst = float(model.opt.timestep * rates.max())
        if worst > 2.0:
            raise ValueError(f'joint friction too steep for the step: h lambda = {worst:.3g} '
                             '> 2 (RK4 diverges beyond 2.79); raise coulomb_velocity or the '
                             'armature, or shorten the timestep')

    @staticmethod
    def _arm_joints(spec: 'mujoco.MjSpec', joints: Sequence[str] | None) -> None:
        """Delete the joints not in ``joints`` (locked at 0); check the order."""
        names = [j.name for j in spec.joints]
        if joints is None:
            return
        missing = [j for j in joints if j not in names]
        if missing:
            raise ValueError(f'joint(s) {", ".join(missing)} not in the URDF (its joints: '
                             f'{", ".join(names)})')
        for j in list(spec.joints):
            if j.name not in joints:
                spec.delete(j)
        chain = [j.name for j in spec.joints]
        if chain != list(joints):
            raise ValueError(f'joints {list(joints)} are not in the tree order of the URDF '
                             f'({", ".join(chain)})')

    @staticmethod
    def _add_table(spec: 'mujoco.MjSpec', tool: 'mujoco.MjsBody', normal: np.ndarray,
                   point: np.ndarray, mu: float, radius: float) -> None:
        """Add the 'mujoco' surface: table box, tip sphere, their pair, elliptic cone."""
        half, thick = _TABLE_HALF
        quat = np.zeros(4)
        mujoco.mju_quatZ2Vec(quat, normal)
        spec.worldbody.add_geom(name='table', type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=[half, half, thick], pos=point - (radius + thick) * normal,
                                quat=quat, contype=0, conaffinity=0, rgba=[0.6, 0.6, 0.6, 1])
        tool.add_geom(name='tool_tip_sphere', type=mujoco.mjtGeom.mjGEOM_SPHERE,
                      size=[radius, 0, 0], contype=0, conaffinity=0)
        d = _IMPEDANCE
        spec.add_pair(name='surface', geomname1='table', geomname2='tool_tip_sphere',
                      condim=3, friction=[mu, mu, 0.0, 0.0, 0.0], margin=0.0, gap=0.0,
                      solref=[-1.0, -1.0], solimp=[d, d, 0.001, 0.5, 2.0])
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        spec.option.impratio = 100.0

    def _calibrate(self, damping: float | None) -> None:
        """
        Set the pair's solref from MuJoCo's diagonal A of the contact's normal row.

        A (``efc_diagA``) comes from the bodies' inverse weights at qpos0
        (``mj_setConst``), not from the pose: one forward pass with the table moved under
        the tip at q = 0 gives it for every pose (the tests check two).
        """
        m = self.model
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        saved = m.geom_pos[self._table].copy()
        _, thick = _TABLE_HALF
        radius = m.geom_size[self._sphere, 0]
        m.geom_pos[self._table] = d.site_xpos[self._tip] - (radius + thick - 1e-3) * self.normal
        try:
            mujoco.mj_forward(m, d)
            if d.ncon != 1:
                raise RuntimeError(f'calibration found {d.ncon} contacts, expected 1')
            a = float(d.efc_diagA[d.contact.efc_address[0]])
        finally:
            m.geom_pos[self._table] = saved
        damping = _MUJOCO_DAMPING if damping is None else float(damping)
        scale = (1.0 - _IMPEDANCE) * a
        m.pair_solref[0] = [-self.k_e * scale, -damping * scale]
        self.contact_diagonal = a
        self.contact_damping = damping

    # -- state ------------------------------------------------------------------------------

    def _vec(self, x: Sequence[float] | None, what: str) -> np.ndarray:
        if x is None:
            return np.zeros(self.n)
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n,) or not np.isfinite(x).all():
            raise ValueError(f'{what}: expected {self.n} finite values, got {x!r}')
        return x

    def reset(self, q: Sequence[float], qd: Sequence[float] | None = None,
              tau: Sequence[float] | None = None, time: float = 0.0) -> None:
        """
        Put the arm at (q, qd) [rad, rad/s] at ``time`` [s], torque ``tau`` [N m] (default 0).

        ``tau`` is the torque :meth:`output`'s sensor reading assumes as currently applied.
        """
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self._vec(q, 'q')
        self.data.qvel[:] = self._vec(qd, 'qd')
        self.data.ctrl[:] = self._vec(tau, 'tau')
        self._t0, self._steps = float(time), 0
        self.data.time = self._t0
        self._f_dist = self._disturbance(self._t0)

    @property
    def time(self) -> float:
        """Return the simulated time [s] (start + steps x h, without accumulated rounding)."""
        return self._t0 + self._steps * self.timestep

    @property
    def q(self) -> np.ndarray:
        """Return the joint positions (n,) [rad or m] (a copy)."""
        return self.data.qpos.copy()

    @property
    def qd(self) -> np.ndarray:
        """Return the joint velocities (n,) [rad/s or m/s] (a copy)."""
        return self.data.qvel.copy()

    def rest_position(self, t: float) -> float:
        """Return Phi_e(t) = rest_amplitude cos(rest_omega t) [m] (0 for 'mujoco')."""
        return self.rest_amplitude * cos(self.rest_omega * t) if self.rest_amplitude else 0.0

    def _disturbance(self, t: float) -> tuple[float, float, float]:
        if self.disturbance is None:
            return (0.0, 0.0, 0.0)
        f = np.asarray(self.disturbance(t), dtype=float)
        if f.shape != (3,) or not np.all(np.isfinite(f)):
            raise ValueError(f'the disturbance must return 3 finite numbers, got {f!r}')
        return tuple(f.tolist())

    # -- the surface ------------------------------------------------------------------------

    def _surface(self, t: float, readings: bool = True
                 ) -> tuple[float, float, np.ndarray, np.ndarray, np.ndarray] | None:
        """
        Apply the forces at the current kinematics (position and velocity stages done).

        Returns r_f, f_n, the force on the surface F (3,), p_tip, v_tip (None at an RK4
        stage, ``readings`` False, which needs only the applied force). Scalar arithmetic
        on the 3-vectors: this runs at every RK4 stage, where numpy's per-call cost on
        3-vectors would dominate.
        """
        m, d = self.model, self.data
        p = d.site_xpos[self._tip]
        mujoco.mj_jacSite(m, d, self._jacp, None, self._tip)
        v = self._jacp @ d.qvel
        nx, ny, nz = self._n
        px, py, pz = p.tolist()
        vx, vy, vz = v.tolist()
        ox, oy, oz = self._p0
        r_f = nx * (px - ox) + ny * (py - oy) + nz * (pz - oz)
        f = self.k_e * (r_f - self.rest_position(t))
        f_n = f if f < 0.0 else 0.0
        fx, fy, fz = f_n * nx, f_n * ny, f_n * nz
        if f_n < 0.0 and self.mu > 0.0:
            vn = nx * vx + ny * vy + nz * vz
            tx, ty, tz = vx - vn * nx, vy - vn * ny, vz - vn * nz
            speed = sqrt(tx * tx + ty * ty + tz * tz)
            if speed > 0.0:
                scale = self.mu * -f_n / speed
                if self.friction_smoothing > 0.0:
                    scale *= tanh(speed / self.friction_smoothing)
                fx, fy, fz = fx + scale * tx, fy + scale * ty, fz + scale * tz
        ex, ey, ez = self._f_dist
        self._apply_at_tip((-fx - ex, -fy - ey, -fz - ez), (px, py, pz))
        return (r_f, f_n, np.array([fx, fy, fz]), p.copy(), v) if readings else None

    def _apply_at_tip(self, f: Sequence[float], p: Sequence[float] | None = None) -> None:
        """Apply the force f (3,) [N] at the tip point p: the tool body's xfrc_applied."""
        d, b = self.data, self._tool_body
        fx, fy, fz = f
        px, py, pz = d.site_xpos[self._tip].tolist() if p is None else p
        cx, cy, cz = d.xipos[b].tolist()
        rx, ry, rz = px - cx, py - cy, pz - cz
        d.xfrc_applied[b] = (fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx)

    def _apply_joint_friction(self) -> None:
        """Put -tau_f at the current velocity into ``qfrc_applied`` (nothing without it)."""
        if self._friction is not None:
            d = self.data
            d.qfrc_applied[:] = self._friction(d.qvel)
            np.negative(d.qfrc_applied, out=d.qfrc_applied)

    def applied_joint_force(self) -> np.ndarray:
        """
        Return the joint torques (n,) [N m] of the forces applied at the tip: J_tip^T f.

        The generalized force of ``xfrc_applied`` (surface and disturbance) at the state of
        the last forward pass (after :meth:`output`: the current state), through
        ``mj_applyFT`` at the body's centre of mass, as MuJoCo's forward dynamics maps it.
        """
        m, d, b = self.model, self.data, self._tool_body
        qfrc = np.zeros(m.nv)
        mujoco.mj_applyFT(m, d, d.xfrc_applied[b, :3].copy(), d.xfrc_applied[b, 3:].copy(),
                          d.xipos[b].copy(), b, qfrc)
        return qfrc

    def _acceleration(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Return qdd at (t, q, v) with the held torque and disturbance (eq3 path)."""
        m, d = self.model, self.data
        d.time = t
        d.qpos[:] = q
        d.qvel[:] = v
        if self._friction is not None:
            d.qfrc_applied[:] = self._friction(v)
            np.negative(d.qfrc_applied, out=d.qfrc_applied)
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)
        self._surface(t, readings=False)
        mujoco.mj_forwardSkip(m, d, mujoco.mjtStage.mjSTAGE_VEL, 1)
        return d.qacc.copy()

    # -- stepping ---------------------------------------------------------------------------

    def step(self, tau: Sequence[float], n_substeps: int = 1) -> None:
        """
        Hold ``tau`` (n,) [N m] over ``n_substeps`` MuJoCo steps of ``timestep``.

        Raises
        ------
        FloatingPointError
            The state is no longer finite (the simulation diverged).

        """
        tau = self._vec(tau, 'tau')
        if int(n_substeps) != n_substeps or n_substeps < 0:
            raise ValueError(f'n_substeps must be a non-negative integer, got {n_substeps}')
        d = self.data
        d.ctrl[:] = tau
        h = self.timestep
        for _ in range(int(n_substeps)):
            t0 = self.time
            self._f_dist = self._disturbance(t0 + 0.5 * h)
            if self.surface == 'mujoco':
                self._mujoco_step(t0)
            else:
                self._rk4(t0, h)
            self._steps += 1
            d.time = self.time
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            raise FloatingPointError(f'the arm plant diverged at t = {self.time:.6f} s')

    def _mujoco_step(self, t0: float) -> None:
        """One mj_step (RK4), the disturbance and the joint friction held from its start."""
        m, d = self.model, self.data
        d.time = t0
        if self.disturbance is not None:
            mujoco.mj_kinematics(m, d)
            self._apply_at_tip(tuple(-x for x in self._f_dist))
        self._apply_joint_friction()
        mujoco.mj_step(m, d)
        bad = d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
        if bad:
            raise FloatingPointError(f'MuJoCo reset a bad acceleration at t = {t0:.6f} s')

    def _rk4(self, t0: float, h: float) -> None:
        """One classical RK4 step with the surface force evaluated at each stage."""
        d = self.data
        q0, v0 = d.qpos.copy(), d.qvel.copy()
        a1 = self._acceleration(t0, q0, v0)
        v2 = v0 + 0.5 * h * a1
        a2 = self._acceleration(t0 + 0.5 * h, q0 + 0.5 * h * v0, v2)
        v3 = v0 + 0.5 * h * a2
        a3 = self._acceleration(t0 + 0.5 * h, q0 + 0.5 * h * v2, v3)
        v4 = v0 + h * a3
        a4 = self._acceleration(t0 + h, q0 + h * v3, v4)
        d.qpos[:] = q0 + (h / 6.0) * (v0 + 2.0 * v2 + 2.0 * v3 + v4)
        d.qvel[:] = v0 + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)

    def substeps(self, duration: float) -> int:
        """Return round(duration / timestep); ValueError unless that is exact to 1e-9 s."""
        n = round(duration / self.timestep)
        if n < 0 or abs(n * self.timestep - duration) > 1e-9:
            raise ValueError(f'duration {duration} s is not a whole number of time steps of '
                             f'{self.timestep} s')
        return n

    def advance(self, tau: Sequence[float], duration: float) -> None:
        """Hold ``tau`` (n,) [N m] over ``duration`` [s] (a control sample, say 2 ms)."""
        self.step(tau, self.substeps(duration))

    # -- readings ---------------------------------------------------------------------------

    def output(self) -> ArmPlantOutput:
        """
        Return the true state and the sensor readings at the current instant.

        A forward pass at the current state with the torque and disturbance last held (the
        left limit at a sample boundary, where the next torque is not yet applied) and the
        joint friction at the current velocity, sensors included. The F/T wrench depends on
        the acceleration, hence on that torque.
        """
        m, d = self.model, self.data
        t = self.time
        d.time = t
        self._apply_joint_friction()
        if self.surface == 'eq3':
            mujoco.mj_fwdPosition(m, d)
            mujoco.mj_fwdVelocity(m, d)
            r_f, f_n, force, p, v = self._surface(t)
            mujoco.mj_forwardSkip(m, d, mujoco.mjtStage.mjSTAGE_VEL, 0)
            phi_e = self.rest_position(t)
        else:
            mujoco.mj_kinematics(m, d)
            self._apply_at_tip(tuple(-x for x in self._f_dist))
            mujoco.mj_forward(m, d)
            p = d.site_xpos[self._tip].copy()
            mujoco.mj_jacSite(m, d, self._jacp, None, self._tip)
            v = self._jacp @ d.qvel
            r_f = float(self.normal @ (p - self.point))
            force = self._contact_force()
            f_n = float(self.normal @ force)
            phi_e = 0.0
        a, b = self._ft_sensors
        return ArmPlantOutput(t, d.qpos.copy(), d.qvel.copy(), p, v, r_f, f_n, force,
                              f_n < 0.0, phi_e, d.sensordata[a:a + 3].copy(),
                              d.sensordata[b:b + 3].copy())

    def _contact_force(self) -> np.ndarray:
        """Return the force the tip sphere exerts on the table (base frame), 'mujoco' path."""
        m, d = self.model, self.data
        total = np.zeros(3)
        f6 = np.zeros(6)
        for i in range(d.ncon):
            con = d.contact[i]
            pair = {int(con.geom[0]), int(con.geom[1])}
            if pair != {self._table, self._sphere}:
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            on_geom2 = con.frame.reshape(3, 3).T @ f6[:3]   # geom1 on geom2, base frame
            total += on_geom2 if con.geom[1] == self._table else -on_geom2
        return total

    def ft_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the F/T frame's position (3,) [m] and rotation (3, 3) in the base frame."""
        mujoco.mj_kinematics(self.model, self.data)
        return (self.data.site_xpos[self._ft].copy(),
                self.data.site_xmat[self._ft].reshape(3, 3).copy())

    # -- models for the tests and the controller --------------------------------------------

    def inverse_dynamics(self, q: Sequence[float], qd: Sequence[float],
                         qdd: Sequence[float]) -> np.ndarray:
        """
        Return tau = (M(q) + B) qdd + C(q, qd) qd + g(q) + tau_f(qd) (n,) [N m].

        The plant's own torque balance, payload, armature and joint friction included:
        ``mj_inverse`` on a separate copy of the state, constraints (contacts, joint limits)
        disabled and no surface or disturbance force, plus :meth:`joint_friction_torque`.
        """
        m, d = self._inv_model, self._inv_data
        d.qpos[:] = self._vec(q, 'q')
        d.qvel[:] = self._vec(qd, 'qd')
        d.qacc[:] = self._vec(qdd, 'qdd')
        mujoco.mj_inverse(m, d)
        return d.qfrc_inverse + self.joint_friction_torque(d.qvel)

    def joint_friction_torque(self, qd: Sequence[float]) -> np.ndarray:
        """Return the joints' friction tau_f(qd) (n,) [N m] (zeros without friction)."""
        qd = self._vec(qd, 'qd')
        return np.zeros(self.n) if self._friction is None else np.array(self._friction(qd))

    def last_joint_body(self) -> int:
        """Return the MuJoCo id of the body the last arm joint moves (its child link)."""
        return int(self.model.jnt_bodyid[self.model.actuator_trnid[self.n - 1, 0]])

    def tool_in_last_body(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the tool frame's rotation (3, 3) and position (3,) [m] in the last body."""
        m = self.model
        last = self.last_joint_body()
        rot, pos = np.eye(3), np.zeros(3)
        b = self._tool_body
        mat = np.zeros(9)
        while b != last:
            if b == 0:
                raise ValueError('the tool link is not below the last arm joint')
            mujoco.mju_quat2Mat(mat, m.body_quat[b])
            r_b = mat.reshape(3, 3)
            rot, pos = r_b @ rot, r_b @ pos + m.body_pos[b]
            b = m.body_parentid[b]
        return rot, pos

    def payload_parameters(self, payload: Payload | None = None) -> np.ndarray:
        """
        Return a payload's 10 inertial parameters in the last joint's body frame (10,).

        Pinocchio's order (:func:`payload_parameters`), in the frame of the child link of the
        last arm joint: what the controller's regressor estimates for that body. Default: the
        plant's own payload (zeros without one).
        """
        payload = self.payload if payload is None else payload
        if payload is None:
            return np.zeros(10)
        rot, pos = self.tool_in_last_body()
        return payload_parameters(payload, rot, pos)
