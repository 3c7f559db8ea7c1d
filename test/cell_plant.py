"""
The physics of a real cell: a MuJoCo arm, not the controller's model, pressing on a table.

What a UR5e or a Panda on a bench is to the arm controller, built here apart from the
package's own plant (nothing of ``arc_force_control.core`` is used; the URDF text comes from
:func:`arc_force_control.robots.load_urdf`, the start posture from
``config/arms/<robot>.yaml``). The controller's model is the URDF alone; this arm adds:

* **joint armature** (the motors' rotor inertia through the gear), from MuJoCo Menagerie:
  ``universal_robots_ur5e/ur5e.xml`` gives ``armature="0.1"`` to both joint classes
  (size3, size1), ``franka_emika_panda/panda.xml`` ``armature="0.1"`` to every panda joint
  (google-deepmind/mujoco_menagerie, Apache-2.0);
* **joint friction**, smooth, viscous and Coulomb (:class:`PandaFriction`,
  :class:`UrFriction`: the sources are named there);
* **a 2 kg payload** on the tool, off its axis (:data:`PAYLOAD`), inside the law's box;
* **a compliant table**: a penalty spring-damper along the plane's normal with Coulomb
  friction along it (:class:`Table`), its rest surface set so that the tool tip at
  ``home`` presses with 20 N (the task's first desired force, f_nd(0) = -30 + 10 N);
* **a wrist F/T sensor**: MuJoCo's force and torque sensors on a site at the URDF's
  ``ft_sensor`` frame, which read the force and moment the robot side exerts on the tool
  side (the probe, the payload), the tool side's weight and inertia in them, in the
  sensor's frame.

The arm starts at rest at ``home``, held by the torque that balances gravity and the table
(:meth:`CellArm.holding_torque`), as the cell's previous controller held it. It is
integrated in MuJoCo steps (semi-implicit Euler) of at most ``max_step`` (1 ms), the last
one of a stretch shorter, so a new torque takes effect at the very time it is set; the
table, the friction and a push are recomputed at each step. 1 ms is fine enough: 3 s of
a1 under the law agree with 0.5 ms steps within 0.1 N and 0.1 mm on both arms (measured).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
import math
from pathlib import Path
import xml.etree.ElementTree as ET

from arc_force_control.robots import load_urdf
import mujoco
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
#: The gravity MuJoCo applies [m/s^2].
GRAVITY = 9.81


@dataclass(frozen=True)
class UrFriction:
    """
    A UR5e joint's friction, smooth: tau = -(f_c tanh(qd / v_s) + f_v qd).

    UR publishes no friction, so a stated physical range: harmonic-drive joints lose about
    0.3 to 3.5 % of their peak torque to Coulomb friction (the Panda's identified levels,
    :class:`PandaFriction`: 0.27-0.64 N m on joints 1-4, 0.3-0.7 % of 87 N m, and
    0.15-0.42 N m on joints 5-7, 1.3-3.5 % of 12 N m). Here 1.5 % of UR's peak torques (150
    and 28 N m, the URDF's efforts): f_c = 2.25 and 0.42 N m, with viscous friction f_v of
    0.5 % of the peak torque per rad/s (0.75 and 0.14 N m s/rad), smoothed over
    v_s = 0.02 rad/s.
    """

    coulomb: tuple = (2.25, 2.25, 2.25, 0.42, 0.42, 0.42)
    viscous: tuple = (0.75, 0.75, 0.75, 0.14, 0.14, 0.14)
    smoothing: float = 0.02

    @cached_property
    def _arrays(self) -> tuple:
        return np.array(self.coulomb), np.array(self.viscous)

    def __call__(self, qd: np.ndarray) -> np.ndarray:
        """Return the friction torque on each joint [N m] at velocities ``qd``."""
        f_c, f_v = self._arrays
        return -(f_c * np.tanh(qd / self.smoothing) + f_v * qd)


@dataclass(frozen=True)
class PandaFriction:
    """
    The Panda's joint friction as identified by Gaz et al., smooth.

    Source: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic
    Identification of the Franka Emika Panda Robot With Retrieval of Feasible Parameters
    Using Penalty-Based Optimization", IEEE RA-L 4(4), 2019. Their friction torque, per
    joint, is a sigmoid that is zero at rest:
    tau_f = phi1 / (1 + exp(-phi2 (qd + phi3))) - phi1 / (1 + exp(-phi2 phi3)), with a
    viscous slope of about phi1 phi2 / 4 near rest and a Coulomb level near phi1 / 2 at
    speed. The constants (phi1, phi2, phi3 of joints 1-7) are those of the authors' public
    repository marcocognetti/FrankaEmikaPandaDynModel, matlab/dyn_model_panda/
    get_FrictionTorque.m. The friction on the joint opposes: -tau_f.
    """

    phi1: tuple = (0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489)
    phi2: tuple = (5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336)
    phi3: tuple = (0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526)

    @cached_property
    def _arrays(self) -> tuple:
        a, b, c = np.array(self.phi1), np.array(self.phi2), np.array(self.phi3)
        return a, -b, c, a / (1.0 + np.exp(-b * c))

    def __call__(self, qd: np.ndarray) -> np.ndarray:
        """Return the friction torque on each joint [N m] at velocities ``qd``."""
        a, minus_b, c, at_rest = self._arrays
        return at_rest - a / (1.0 + np.exp(minus_b * (qd + c)))


@dataclass(frozen=True)
class Payload:
    """A rigid load fixed to the tool: mass, centre and principal inertia in the tip's frame."""

    mass: float = 2.0
    # [m] in tool_tip's frame (z away from the flange): 4 cm up the probe, 2.5 cm off its
    # axis; inside the law's box (+-5 cm across, 0 to 10 cm up the probe)
    com: tuple = (0.02, 0.015, -0.04)
    # [kg m^2] a solid steel-like cylinder 6 cm across and 4 cm long about its centre,
    # m (3 r^2 + h^2) / 12 and m r^2 / 2; below the law's bound of 0.02
    inertia: tuple = (7.2e-4, 7.2e-4, 9.0e-4)


#: The payload of every cell run.
PAYLOAD = Payload()


@dataclass(frozen=True)
class Table:
    """
    The compliant table: a penalty spring-damper along its outer normal, Coulomb friction.

    Unilateral: it pushes only while the tip is below its rest surface, never pulls. Its
    friction is mu times the normal force against the tip's sliding velocity on it,
    smoothed over ``slip`` (a regularized Coulomb law). Inside the law's assumptions:
    1 / stiffness in [theta_min, theta_max] = [2e-4, 4e-3] m/N and mu in [0, 0.4].
    """

    stiffness: float = 3000.0     # [N/m]
    damping: float = 10.0         # [N s/m]
    mu: float = 0.25
    slip: float = 0.005           # [m/s]

    def force_on_tool(self, normal: np.ndarray, depth: float, v: np.ndarray) -> np.ndarray:
        """Return the table's force on the tip [N]: ``depth`` below its rest surface, at ``v``."""
        if depth <= 0.0:
            return np.zeros(3)
        v_n = float(normal @ v)
        f_n = self.stiffness * depth - self.damping * v_n
        if f_n <= 0.0:
            return np.zeros(3)
        v_t = v - v_n * normal
        speed = math.sqrt(float(v_t @ v_t) + self.slip * self.slip)
        return f_n * normal - (self.mu * f_n / speed) * v_t


@dataclass(frozen=True)
class ArmSpec:
    """What the cell needs of a robot: its URDF, joints, frames and the plant's extras."""

    robot: str
    joints: tuple
    tool_frame: str
    ft_frame: str
    base_frame: str
    armature: tuple
    friction: object
    home: tuple = ()
    plane_normal: tuple = (0.0, 0.0, 1.0)
    limits: dict = field(default_factory=dict)


def read_arm_file(robot: str) -> dict:
    """Return the arm's parameters of ``config/arms/<robot>.yaml`` (its arm sim's section)."""
    data = yaml.safe_load((ROOT / 'config' / 'arms' / f'{robot}.yaml').read_text())
    return data['/**/arc_sim']['ros__parameters']


def urdf_limits(urdf: str) -> dict:
    """Return {joint: (lower, upper, velocity, effort)} of the URDF's revolute joints."""
    out = {}
    for joint in ET.fromstring(urdf).iter('joint'):
        limit = joint.find('limit')
        if joint.get('type') in ('revolute', 'prismatic') and limit is not None:
            out[joint.get('name')] = tuple(float(limit.get(k)) for k in
                                           ('lower', 'upper', 'velocity', 'effort'))
    return out


def arm_spec(robot: str) -> ArmSpec:
    """Return the cell's description of ``robot`` (``ur5e`` or ``panda``)."""
    params = read_arm_file(robot)
    limits = urdf_limits(load_urdf(robot))
    joints = tuple(limits)
    if robot == 'ur5e':
        armature, friction = (0.1,) * 6, UrFriction()   # Menagerie's ur5e.xml
    elif robot == 'panda':
        armature, friction = (0.1,) * 7, PandaFriction()   # Menagerie's panda.xml
    else:
        raise ValueError(f'no cell for robot {robot!r}')
    return ArmSpec(robot, joints, params['tool_frame'], params['ft_frame'],
                   params['base_frame'], armature, friction, tuple(params['home']),
                   tuple(params['plane_normal']), limits)


def build_model(spec: ArmSpec, payload: Payload = PAYLOAD, timestep: float = 0.001):
    """
    Return the MuJoCo model of the arm: the URDF, armature, the payload, the F/T sensor.

    A torque motor on each arm joint (gear 1, its control range the URDF's effort limit:
    a drive gives no more); no contacts between the arm's own geometry (the table is
    :class:`Table`, applied in code); friction applied in code as a joint force.
    """
    s = mujoco.MjSpec.from_string(load_urdf(spec.robot))
    s.option.timestep = timestep
    s.option.gravity = [0.0, 0.0, -GRAVITY]
    s.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    for name, armature in zip(spec.joints, spec.armature):
        s.joint(name).armature = armature
        motor = s.add_actuator(name=f'cell_motor_{name}', target=name,
                               trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.set_to_motor()
        effort = spec.limits[name][3]
        motor.ctrlrange, motor.ctrllimited = [-effort, effort], True
    load = s.body(spec.tool_frame).add_body(name='cell_payload', pos=list(payload.com))
    load.mass, load.inertia = payload.mass, list(payload.inertia)
    load.ipos, load.explicitinertial = [0.0, 0.0, 0.0], True
    s.body(spec.ft_frame).add_site(name='cell_ft')
    for kind, name in ((mujoco.mjtSensor.mjSENS_FORCE, 'cell_force'),
                       (mujoco.mjtSensor.mjSENS_TORQUE, 'cell_torque')):
        s.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname='cell_ft')
    return s.compile()


#: [N m s/rad] the joints' brakes, engaged: a drag that holds the payload's weight to a
#: creep of a few mrad/s (MuJoCo integrates joint damping implicitly: stable at any value)
BRAKE_DAMPING = 5000.0


class CellArm:
    """
    The arm on its table, advanced one sample period at a time under a held torque.

    ``tau`` drives the motors, clipped to the URDF's effort limits (a drive gives no
    more); a push is a force [N] on the probe's centre of mass, in the base frame, which the
    F/T sensor reads as it reads the table. Truth: :attr:`contact` is the force the tool
    exerts on the table, ``-`` the table's force on the tool. ``drive_gravity``: the drive
    adds its own gravity compensation of the arm's links (those of the URDF, the probe
    included; not the payload, which it is not told of) to the torque it is sent, as a UR's
    direct torque and a Franka's torque interface do.
    """

    def __init__(self, robot: str, period: float = 0.002, max_step: float = 0.001,
                 table: Table = Table(), preload: float = 20.0,
                 payload: Payload = PAYLOAD, drive_gravity: bool = False) -> None:
        self.spec = arm_spec(robot)
        self.table, self.period, self.payload = table, period, payload
        self.model = build_model(self.spec, payload, max_step)
        # the drive's own model of its links: the arm without the payload, at rest
        self.links = build_model(self.spec, Payload(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
                                 max_step) if drive_gravity else None
        self.links_data = mujoco.MjData(self.links) if drive_gravity else None
        self.max_step = max_step
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.n = len(self.spec.joints)
        self.dofs = np.array([m.jnt_dofadr[m.joint(j).id] for j in self.spec.joints])
        self.qpos = np.array([m.jnt_qposadr[m.joint(j).id] for j in self.spec.joints])
        self.tip_body = m.body(self.spec.tool_frame).id
        self.probe_body = m.body_parentid[self.tip_body]
        self.site = m.site('cell_ft').id
        self.effort = np.array([self.spec.limits[j][3] for j in self.spec.joints])
        self.normal = np.asarray(self.spec.plane_normal, dtype=float)
        self.normal = self.normal / np.linalg.norm(self.normal)
        self._jacp = np.zeros((3, m.nv))
        self.push = np.zeros(3)
        self.tau = np.zeros(self.n)
        self.data.qpos[self.qpos] = self.spec.home
        mujoco.mj_forward(m, self.data)
        self.home_tip = self.tip().copy()
        # the rest surface: preload / k above the tip at home, so it presses with preload
        self.rest = self.home_tip + self.normal * (preload / table.stiffness)
        self.contact = np.zeros(3)
        self.tau = self.holding_torque()
        self._forces()
        mujoco.mj_forward(m, self.data)

    # ------------------------------------------------------------------ state
    def q(self) -> np.ndarray:
        """Return the arm joints' positions [rad]."""
        return self.data.qpos[self.qpos].copy()

    def qd(self) -> np.ndarray:
        """Return the arm joints' velocities [rad/s]."""
        return self.data.qvel[self.dofs].copy()

    def tip(self) -> np.ndarray:
        """Return the tool tip's position in the base frame [m]."""
        return self.data.xpos[self.tip_body]

    def tip_quat(self) -> np.ndarray:
        """Return the tool tip's orientation as a unit quaternion (w, x, y, z)."""
        return self.data.xquat[self.tip_body].copy()

    def tip_velocity(self) -> np.ndarray:
        """Return the tool tip's linear velocity in the base frame [m/s]."""
        mujoco.mj_jac(self.model, self.data, self._jacp, None, self.tip(), self.tip_body)
        return self._jacp @ self.data.qvel

    def wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """Return (force, moment) the robot side exerts on the tool side, sensor frame."""
        s = self.data.sensordata
        return s[0:3].copy(), s[3:6].copy()

    # ------------------------------------------------------------------ forces
    def _forces(self) -> None:
        """Write the torque, the friction, the table's and the push's forces for this state."""
        d = self.data
        d.ctrl[:] = self.tau + self.drive_compensation()
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[self.dofs] = self.spec.friction(d.qvel[self.dofs])
        tip = self.tip()
        depth = float(self.normal @ (self.rest - tip))
        on_tool = self.table.force_on_tool(self.normal, depth, self.tip_velocity())
        self.contact = -on_tool
        com = d.xipos[self.probe_body]
        d.xfrc_applied[:] = 0.0
        # the table's force at the tip, moved to the probe's centre of mass; the push there
        d.xfrc_applied[self.probe_body, :3] = on_tool + self.push
        r = tip - com
        f = on_tool
        d.xfrc_applied[self.probe_body, 3:] = (r[1] * f[2] - r[2] * f[1],
                                               r[2] * f[0] - r[0] * f[2],
                                               r[0] * f[1] - r[1] * f[0])

    def engage_brakes(self) -> None:
        """Engage the joints' brakes: a joint damping of BRAKE_DAMPING, integrated implicitly."""
        self.model.dof_damping[self.dofs] = BRAKE_DAMPING

    def drive_compensation(self) -> np.ndarray:
        """Return the gravity torque the drive adds of its links at this posture (or 0)."""
        if self.links is None:
            return np.zeros(self.n)
        ld = self.links_data
        ld.qpos[:] = self.data.qpos
        ld.qvel[:] = 0.0
        mujoco.mj_forward(self.links, ld)
        return ld.qfrc_bias[self.dofs].copy()

    def holding_torque(self) -> np.ndarray:
        """Return the torque that holds the arm at rest where it is against gravity and table."""
        m, d = self.model, self.data
        saved = d.qvel.copy()
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        depth = float(self.normal @ (self.rest - self.tip()))
        on_tool = self.table.force_on_tool(self.normal, depth, np.zeros(3))
        mujoco.mj_jac(m, d, self._jacp, None, self.tip(), self.tip_body)
        tau = d.qfrc_bias[self.dofs] - self._jacp[:, self.dofs].T @ on_tool
        d.qvel[:] = saved
        mujoco.mj_forward(m, d)
        return tau - self.drive_compensation()

    def set_torque(self, tau) -> None:
        """Apply ``tau`` from now on, clipped to the URDF's effort limits."""
        self.tau = np.clip(np.asarray(tau, dtype=float), -self.effort, self.effort)

    def advance(self, seconds: float) -> None:
        """Integrate ``seconds`` under the torque and the push held, in steps of at most h."""
        opt = self.model.opt
        while seconds > 1e-9:
            h = min(self.max_step, seconds)
            opt.timestep = h
            self._forces()
            mujoco.mj_step(self.model, self.data)
            seconds -= h
        opt.timestep = self.max_step

    def sample(self) -> None:
        """Compute the sensors and the contact at this instant, under the torque held."""
        self._forces()
        mujoco.mj_forward(self.model, self.data)

    def step(self, tau) -> None:
        """Advance one sample period under ``tau`` (clipped to the efforts), the push held."""
        self.set_torque(tau)
        self.advance(self.period)
        self.sample()

    def free_air_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the F/T reading (robot on tool) at rest at ``home`` with the tool in free air."""
        # preload 0: the rest surface through the tip, no force; held by gravity's torque alone
        return CellArm(self.spec.robot, self.period, self.max_step, self.table, 0.0,
                       self.payload).wrench()
