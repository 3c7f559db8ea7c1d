"""
Offline closed loop of the law on a general arm: the MuJoCo plant, the sampled law, a log.

The arm's counterpart of :mod:`~arc_force_control.core.plant.scara_simulate`. At each sample t_k =
k T the plant's state and contact force are read, the law
(:mod:`~arc_force_control.core.law.vector_law` assembled by
:mod:`~arc_force_control.core.law.urdf_setup`) computes the joint torque, the torque is limited to
the URDF's effort limits, and the plant integrates over [t_k, t_k + T] with it held. Needs the
optional ``pin`` and ``mujoco`` packages.

The scenario's true plant (:class:`~arc_force_control.core.config.urdf_params.ArmPlantConfig`):

* the table: the plane of the law's task through the tool tip at ``home``, its rest position
  Phi_e(t) = d_0 + a cos(w t) along n with d_0 chosen so that the arm starts at rest pressing
  with the first desired force, f_n(0) = f_nd(0) (the law knows neither d_0 nor a);
* the payload on the tool, unknown to the law;
* the task-space disturbance of a2, the arm's form of Section IV's (-1)^round(t) [a, a]:
  f~(t) = (-1)^round(t / T_d) a (n + t1 + t2) / sqrt(3), in the base frame at the tool tip;
* the joints as built (``config/arms/plant/<robot>.yaml``): each joint's armature and
  friction, which the law's model (the URDF's) lacks; ``ideal_joints`` gives the URDF's.

Measurements: q, qd through the encoder model and f_n = n . F from the contact force F the
tool exerts on the surface through the force sensor model
(:class:`~arc_force_control.core.config.urdf_params.ArmSensorConfig`: exact by default, as in
Section IV); with a command delay the plant holds the command of the sample before. The log's
f_n and errors are the plant's truth. Between law and plant, the arm's safety layer
(:mod:`~arc_force_control.core.safety.guard`): implausible samples refused, the latched stop on
a state that must not go on (a joint limit, overspeed, the force ceiling, a singular
posture), the torque limited with anti-windup, the safe command on a fault with the law's
state unchanged, contact with hysteresis and debounce.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping

import numpy as np

from .mujoco_plant import ArmPlant, JointFriction, Payload
from .scara_simulate import Log
from ..config.params import ApproachConfig, ConfigError, SafetyConfig
from ..config.urdf_params import (ArmConfig, ArmControllerConfig, ArmPlantConfig, ArmSensorConfig,
                                  load_arm_config, load_arm_plant_config)
from ..law.urdf_setup import build_arm_law
from ..models.robot_model import Setup
from ..models.task_coordinates import Plane, rotation_log
from ..models.urdf_model import ArmModel
from ..safety.guard import ArmGuard
from ..safety.safety_layer import SafetyCounters
from ..sensing.encoders import EncoderModel
from ..sensing.ft_sensor import SensorModel
from ..sensing.lag import FirstOrderLag
from ..sensing.tool_wrench import payload_inertia, ToolWrench

__all__ = ['ArmSimulator', 'ArmSimulation', 'simulate_arm', 'payload_inertia_matrix',
           'ARM_ROBOT_FRAMES']

#: Per packaged robot: (tool frame, F/T frame) the plant is built with.
ARM_ROBOT_FRAMES = {'ur5e': ('tool_tip', 'ft_sensor'), 'panda': ('tool_tip', 'ft_sensor')}


def payload_inertia_matrix(entries) -> np.ndarray:
    """Return the 3 x 3 inertia of (I_xx, I_xy, I_yy, I_xz, I_yz, I_zz) [kg m^2]."""
    ixx, ixy, iyy, ixz, iyz, izz = entries
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=float)


class ArmSimulator:
    """
    The arm's plant as a sampled system: read its sensors at t_k, then hold a torque.

    The arm's :class:`~arc_force_control.core.plant.scara_simulate.Simulator`: the offline loop and
    a simulated-robot node are both clocks around it. The table is the plane through the tool tip
    at ``home`` (``arm.plane_normal``, ``arm.plane_tangent``), its rest position offset so that the
    arm starts at rest pressing with ``initial_f_n`` [N] (f_nd(0): the law knows neither the offset
    nor the table's motion), or, with ``initial_gap`` > 0 [m], at rest that far above the table
    (for an approach).

    Parameters
    ----------
    arm : ArmConfig
    plant : ArmPlantConfig
    sample_period : float [s]
    initial_f_n : float [N]
    sensor : ArmSensorConfig, optional
        What the sensors report (default: exact).
    urdf : str, optional
        The URDF text (default: ``arm.load_urdf()``).
    initial_gap : float [m], optional
        > 0: the table's rest position that far below the tool tip at home, no force.

    """

    def __init__(self, arm: ArmConfig, plant: ArmPlantConfig, sample_period: float,
                 initial_f_n: float, sensor: ArmSensorConfig | None = None,
                 urdf: str | None = None, initial_gap: float = 0.0) -> None:
        self.arm, self.config = arm, plant
        self.T = sample_period
        self._period_ns = int(round(sample_period * 1e9))
        urdf = arm.load_urdf() if urdf is None else urdf
        self._urdf = urdf
        self.model = ArmModel.from_urdf(urdf, arm.tool_frame, arm.joint_names)
        self.home = np.array(arm.home, dtype=float)
        self.plane = Plane.make(arm.plane_normal, self.model.forward(self.home)[0],
                                arm.plane_tangent)
        plane = self.plane
        # the rest surface's offset d_0 along n: f_n(0) = k_e (0 - Phi_e(0)) = f_nd(0)
        self.rest_offset = ((-initial_gap if initial_gap > 0.0 else -initial_f_n / plant.k_e)
                            - plant.rest_amplitude)
        point = plane.point + self.rest_offset * plane.normal
        self._dir = (plane.normal + plane.t1 + plane.t2) / math.sqrt(3.0)
        payload = (Payload(plant.payload_mass, plant.payload_com,
                           payload_inertia_matrix(plant.payload_inertia))
                   if plant.payload_mass > 0.0 else None)
        joints = plant.joint_values(self.model.n)   # the joints as built: the plant's alone
        armature = friction = None
        if joints is not None:
            armature = joints.pop('armature')
            friction = JointFriction.make(self.model.n, **joints)
        self.plant = ArmPlant.from_urdf(
            urdf, arm.tool_frame, arm.ft_frame, plane.normal, point, k_e=plant.k_e, mu=plant.mu,
            rest_amplitude=plant.rest_amplitude, rest_omega=plant.rest_omega, payload=payload,
            timestep=plant.timestep, surface=plant.surface, joints=self.model.joint_names,
            disturbance=self.disturbance if plant.disturbance_amplitude > 0.0 else None,
            armature=armature, joint_friction=friction)
        # at rest at home, held by the torque that balances gravity and the table's force (a
        # robot's own controller held it there before the law took over): the sensors' first
        # reading is of an arm at rest, not of one let go
        self.plant.reset(self.home)
        self.plant.output()
        zero = np.zeros(self.model.n)
        self.holding = (self.plant.inverse_dynamics(self.home, zero, zero)
                        - self.plant.applied_joint_force())
        self.plant.reset(self.home, tau=self.holding)
        self.k = 0
        sensor = sensor or ArmSensorConfig()
        self.sensor_config = sensor
        self.force_sensor = SensorModel(sensor, sample_period)    # a sensor at the tip
        self.wrench_sensor = SensorModel(sensor, sample_period)   # the F/T sensor's force
        self.encoders = EncoderModel(sensor, sample_period)
        self._held = self.holding.copy()   # with a command delay: the command held now
        self.tool = (ToolWrench(self.model, arm.ft_frame, urdf)
                     if sensor.force_source != 'tip' else None)
        self._tare = self.free_air_force() if sensor.force_source == 'flange_tared' else None
        self._output = None
        self._joints = None
        self._force = None
        self._wrench = None

    def free_air_force(self) -> np.ndarray:
        """
        Return the F/T sensor's force in free air at home, its own frame [N]: -R^T m g.

        The true tool side at rest (the URDF's probe and the plant's payload): what a tare
        before contact reads, the ``ft_tare`` of a controller on this plant.
        """
        tool = self.tool or ToolWrench(self.model, self.arm.ft_frame, self._urdf)
        side = tool.tool
        if self.config.payload_mass > 0.0:
            side = side + payload_inertia(self.plant.payload_parameters())
        return -tool.sensor_rotation(self.home).T @ (side.mass * tool.gravity)

    @property
    def stamp_ns(self) -> int:
        """Time of the current sample in integer nanoseconds (k T, T in ns: exact)."""
        return self.k * self._period_ns

    @property
    def t(self) -> float:
        """Time of the current sample [s], read from its stamp as a ROS node reads it."""
        return self.stamp_ns * 1e-9

    def disturbance(self, t: float) -> np.ndarray:
        """f~(t) (3,) [N] in the base frame: (-1)^round(t / T_d) a (n + t1 + t2) / sqrt(3)."""
        c = self.config
        sgn = 1.0 if int(math.floor(t / c.disturbance_period + 0.5)) % 2 == 0 else -1.0
        return sgn * c.disturbance_amplitude * self._dir

    def output(self):
        """Return the plant's truth at the current sample (cached until the next advance)."""
        if self._output is None:
            self._output = self.plant.output()
        return self._output

    def measured_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the encoders' (q, qd) of this sample [rad, rad/s]."""
        if self._joints is None:
            y = self.output()
            q, qd = self.encoders.measure(y.q, y.qd)
            self._joints = (np.asarray(q, dtype=float), np.asarray(qd, dtype=float))
        return self._joints

    def measured_force(self, payload=None) -> np.ndarray:
        """
        Return the sensor's reading of the contact force F (3,) [N], the base frame.

        With ``force_source`` tip: the contact force through the sensor model's stages. With
        flange, F as :class:`~arc_force_control.core.sensing.tool_wrench.ToolWrench` takes it out
        of the F/T sensor's wrench (:meth:`measured_wrench`, the stages applied there), ``payload``
        (a pinocchio Inertia in the last joint's frame, or None) the tool side's load beyond the
        URDF's probe; flange_tared: the wrench less its free-air reading at home, in the base
        frame. Read once per sample (the stages advance on each reading).
        """
        if self._force is None:
            y = self.output()
            if self.tool is None:
                force = self.force_sensor.measure(y.force, y.q)
            else:   # from the F/T sensor's reading, at the joints the encoders report
                q = self.measured_joints()[0]
                f_ft, m_ft = self.measured_wrench()
                if self._tare is None:
                    force = self.tool.contact(q, f_ft, m_ft, payload).force
                else:   # tared: what is left is the contact force (and the tool side's m a)
                    force = self.tool.sensor_rotation(q) @ (f_ft - self._tare)
            self._force = np.asarray(force, dtype=float)
        return self._force

    def measured_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """
        Return what the F/T sensor reports: its force (3,) and moment (3,), its own frame.

        The force through the sensor model's stages (bandwidth, bias, delay, noise,
        quantization) in the sensor's frame, where a sensor's bias and noise live; the moment
        as the plant has it. Read once per sample (the stages advance on each reading).
        """
        if self._wrench is None:
            y = self.output()
            force = self.wrench_sensor.measure(y.ft_force, y.q)
            self._wrench = (np.asarray(force, dtype=float), np.asarray(y.ft_torque, dtype=float))
        return self._wrench

    def truth(self) -> tuple:
        """Return the plant's exact values of :func:`~.simulate.truth_names` at this sample."""
        y = self.output()
        return (*y.q, *y.qd, y.f_n, *y.p_tip, y.phi_e)

    def advance(self, tau) -> None:
        """Hold ``tau`` over one sample (the one before, with a command delay; 0 at first)."""
        if self.sensor_config.command_delay_samples:
            tau, self._held = self._held, np.array(tau, dtype=float)
        self.plant.advance(tau, self.T)
        self.k += 1
        self._output = self._joints = self._force = self._wrench = None


class ArmSimulation:
    """
    The arm's plant (:class:`ArmSimulator`) and its guarded law, stepped sample by sample.

    Parameters
    ----------
    arm, controller : ArmConfig, ArmControllerConfig
    plant : ArmPlantConfig
    mode : str, optional
        The law (default: ``controller.mode``).
    sensor : ArmSensorConfig, optional
        What the sensors report (default: exact).
    safety : SafetyConfig, optional
        The safety layer's parameters (default: its defaults).
    approach : ApproachConfig, optional
        The phases around the law (default: it starts in contact).
    initial_gap : float [m], optional
        > 0: the tool starts that far above the table (with ``start_phase: approach``).
    force_lowpass : float [Hz], optional
        The controller's first-order low-pass of the contact force it computes (0: off), as
        the controller node's ``force_lowpass``: it advances on accepted samples only.

    """

    def __init__(self, arm: ArmConfig, controller: ArmControllerConfig, plant: ArmPlantConfig,
                 mode: str | None = None, sensor: ArmSensorConfig | None = None,
                 safety: SafetyConfig | None = None,
                 approach: ApproachConfig | None = None, initial_gap: float = 0.0,
                 force_lowpass: float = 0.0) -> None:
        self.arm, self.controller, self.plant_config = arm, controller, plant
        urdf = arm.load_urdf()
        self.setup: Setup = build_arm_law(arm, controller, urdf, mode)
        s = self.setup
        self.T = controller.sample_period
        if sensor is not None and sensor.force_source == 'flange' and arm.unknown != 'payload':
            raise ConfigError('force_source flange needs unknown = payload: the tool side is '
                              "the URDF's probe and the estimated payload")
        self.sim = ArmSimulator(arm, plant, self.T, s.law.desired()[0].evaluate(0.0)[0], sensor,
                                urdf, initial_gap)
        self.plant = self.sim.plant
        self.force_sensor = self.sim.force_sensor
        self.safety = safety or SafetyConfig()
        if self.sim.tool is None and not self.safety.frozen_zero_exempt:
            # the exact sensor at the tip reads exactly zero in free air: no frozen sensor
            self.safety = dataclasses.replace(self.safety, frozen_zero_exempt=True)
        self.guard = ArmGuard(s, self.safety, self.T,
                              abs(controller.f_nd_offset) + abs(controller.f_nd_amplitude),
                              (arm.payload_mass_min, arm.payload_mass_max,
                               arm.payload_inertia_max),
                              controller.delta_e, approach,
                              sensing_delay=(1.0 / (2.0 * math.pi * force_lowpass)
                                             if force_lowpass > 0.0 else 0.0),
                              certificate_window=controller.certificate_window,
                              armature=arm.armature_min)
        self.limits = np.array(self.guard.limits.torque_limits)
        self.faults: dict = {}
        self._lag = (FirstOrderLag(force_lowpass, self.T) if force_lowpass > 0.0 else None)
        self._lagged = None
        self._last_applied = np.zeros(s.model.n)
        self._last_row: dict | None = None

    @property
    def state(self):
        """Return the law's state, None before its first sample."""
        return self.guard.state

    @property
    def counters(self) -> SafetyCounters:
        """Return what the safety layer did so far."""
        return self.guard.counters

    def sample(self) -> tuple[np.ndarray, dict]:
        """Read the plant, run the guarded law for this sample; return (the torque, row)."""
        s, sim = self.setup, self.sim
        t = sim.t
        y = sim.output()
        q, qd = sim.measured_joints()
        force = sim.measured_force(self._payload_estimate())
        # what the sensor reports, for the frozen-sensor check: the F/T sensor's force in its
        # own frame (what a node receives), or the tip sensor's reading
        reading = sim.measured_wrench()[0] if sim.tool is not None else force
        lagged = self._lagged
        if self._lag is not None:   # the controller's low-pass (the first sample: settled)
            x = tuple(force.tolist())
            y_f = x if lagged is None else self._lag.step(lagged[0], lagged[1], x)
            lagged = (y_f, x)
            force = np.array(y_f)
        f_n = float(s.plane.normal @ force)
        refused = self.guard.counters.rejected_inputs
        cmd = self.guard.certify(self.guard.step(t, q, qd, force, reading))
        if self.guard.counters.rejected_inputs == refused:
            self._lagged = lagged
        self._last_applied = cmd.tau
        if cmd.diag is None:   # the safe command or the stop: the law did not compute
            if cmd.status == 'safe':
                self.faults.setdefault('first', f't = {t:.4f} s: {cmd.reason}')
            elif cmd.status == 'stop' and cmd.event:
                self.faults.setdefault('stop', f't = {t:.4f} s: {cmd.reason}')
            return cmd.tau, self._row_without_law(t, y, f_n, cmd.status)
        diag = cmd.diag
        rot = s.model.forward(y.q)[1]
        uv = s.plane.tangential(y.p_tip)
        row = {'t': t, 'q': y.q, 'qd': y.qd, 'tau': cmd.tau, 'tau_law': cmd.tau_law,
               'f_n': y.f_n, 'f_n_measured': f_n, 'f_nd': diag.f_nd, 'f_nr': diag.f_nr,
               'in_contact': float(y.f_n < 0.0), 'contact': float(cmd.contact),
               'phi_e': y.phi_e, 'tip': y.p_tip, 'path': uv, 'path_d': diag.r_pd[:2],
               'orientation_error': float(np.linalg.norm(rotation_log(s.task.R0.T @ rot))),
               'theta_hat': diag.theta_hat, 'mu_hat': diag.mu_hat, 'beta_hat': diag.beta_hat,
               'V': diag.V, 'h_z': diag.h_z, 'saturated': float(cmd.status == 'saturated'),
               'V_bound': cmd.certificate.bound,
               'certificate_exceeded': float(cmd.certificate.exceeded),
               'r': diag.r, 'fault': 0.0, 'stop': 0.0}
        self._last_row = row
        return cmd.tau, row

    def _payload_estimate(self):
        """
        Return the law's payload estimate as a pinocchio Inertia (None: no payload).

        Only where the force comes from the flange: the estimate of the last sample (the
        nominal one before the law ran), None while its mass is below 1 g.
        """
        if self.sim.tool is None or self.sim._tare is not None:
            return None
        s = self.setup
        beta = s.gains.beta_hat0 if self.state is None else self.state.beta_hat
        params = (s.params.full(beta) - s.params.pi_0)[-10:]
        return payload_inertia(params) if params[0] > 1e-3 else None

    def _row_without_law(self, t: float, y, f_n: float, status: str) -> dict:
        """
        Return the row of a sample without the law: the plant's truth, the law's last values.

        ``status``: 'safe' (a fault: the safe command) or 'stop' (the latched stop).
        """
        s = self.setup
        if self._last_row is None:   # nothing computed yet: the law's columns are NaN
            n, nan = s.model.n, float('nan')
            self._last_row = {
                't': t, 'q': y.q, 'qd': y.qd, 'tau': np.zeros(n), 'tau_law': np.full(n, nan),
                'f_n': y.f_n, 'f_n_measured': f_n, 'f_nd': nan, 'f_nr': nan,
                'in_contact': 0.0, 'contact': nan, 'phi_e': y.phi_e, 'tip': y.p_tip,
                'path': np.zeros(2), 'path_d': np.full(2, nan), 'orientation_error': nan,
                'theta_hat': nan, 'mu_hat': nan, 'beta_hat': np.full(s.params.size, nan),
                'V': nan, 'h_z': nan, 'saturated': 0.0, 'V_bound': nan,
                'certificate_exceeded': 0.0, 'r': np.full(n, nan), 'fault': 0.0,
                'stop': 0.0}
        rot = s.model.forward(y.q)[1]
        row = dict(self._last_row)
        row.update(V_bound=math.nan, certificate_exceeded=0.0)
        row.update(t=t, q=y.q, qd=y.qd, tau=self._last_applied, f_n=y.f_n, f_n_measured=f_n,
                   in_contact=float(y.f_n < 0.0), phi_e=y.phi_e, tip=y.p_tip,
                   path=s.plane.tangential(y.p_tip), saturated=0.0,
                   fault=float(status == 'safe'), stop=float(status == 'stop'),
                   orientation_error=float(np.linalg.norm(rotation_log(s.task.R0.T @ rot))))
        return row

    def advance(self, tau: np.ndarray) -> None:
        """Hold ``tau`` over one sample (see :meth:`ArmSimulator.advance`)."""
        self.sim.advance(tau)


def _columns(rows: list[dict], n: int, p: int) -> dict:
    cols: dict[str, np.ndarray] = {}
    for key in rows[0]:
        data = np.array([r[key] for r in rows], dtype=float)
        if data.ndim == 1:
            cols[key] = data
        else:
            for i in range(data.shape[1]):
                cols[f'{key}{i + 1}'] = data[:, i]
    cols['e_f'] = cols['f_n'] - cols['f_nd']
    cols['path_error'] = np.hypot(cols['path1'] - cols['path_d1'], cols['path2'] - cols['path_d2'])
    return cols


def simulate_arm(robot: str, scenario: str, mode: str | None = None, duration: float = 10.0,
                 overrides: Mapping | None = None, plant_overrides: Mapping | None = None,
                 tuned: bool | None = None, sensor: Mapping | None = None,
                 safety: Mapping | None = None, force_lowpass: float = 0.0) -> Log:
    """
    Run the arm's closed loop for ``duration`` seconds; samples t_k = k T, k = 0..N.

    ``robot`` names ``config/arms/<robot>.yaml`` and the plant's joints
    ``config/arms/plant/<robot>.yaml``, ``scenario`` ``config/arms/scenarios/``;
    ``overrides`` change the arm or law parameters, ``plant_overrides`` the plant's
    (``{'ideal_joints': True}``: the URDF's joints, the law's own model); with
    ``tuned`` the law's tuned gains on this robot are read first, if any (``config/arms/tuned``,
    ARC's for DRC and AC). The default, as on the SCARA's nodes: the baselines run their tuned
    gains, ARC, DRC and AC the reference gains of ``config/arms/law.yaml``. ``sensor``: the
    sensor model's parameters (ArmSensorConfig); ``force_lowpass`` [Hz] the controller's
    low-pass of the force (its node's parameter). Columns:
    t, q<i>, qd<i> (true), tau<i> (commanded, limited), tau_law<i>, f_n (true), f_n_measured,
    f_nd, f_nr, e_f, in_contact, phi_e,
    tip<1-3> (base frame), path<1-2> and path_d<1-2> (t1, t2 on the plane), path_error [m],
    orientation_error [rad] (the angle of R_0^T R), theta_hat, mu_hat, beta_hat<i>, V, h_z,
    saturated, r<i> (task coordinates), fault (1: the safe command went out), stop (1: the
    latched stop commanded; ``meta['stop']`` says why).
    """
    law = mode or 'arc'
    if tuned is None:
        tuned = law not in ('arc', 'drc', 'ac')
    arm, controller = load_arm_config(robot, overrides=overrides, tuned=law if tuned else None)
    plant = load_arm_plant_config(scenario, plant_overrides, robot)
    sim = ArmSimulation(arm, controller, plant, mode,
                        ArmSensorConfig.from_params(dict(sensor or {})),
                        SafetyConfig.from_params(dict(safety or {})),
                        force_lowpass=force_lowpass)
    n = int(round(duration / controller.sample_period))
    rows = []
    for k in range(n + 1):
        tau, row = sim.sample()
        rows.append(row)
        if k < n:
            sim.advance(tau)
    s = sim.setup
    meta = {'robot': robot, 'scenario': scenario, 'controller': s.gains.mode, 'tuned': tuned,
            'duration': duration, 'joints': list(s.model.joint_names),
            'parameters': list(s.params.names), 'counters': dict(vars(sim.counters)),
            'first_fault': sim.faults.get('first', ''), 'stop': sim.faults.get('stop', ''),
            'true_payload_parameters': list(sim.plant.payload_parameters())
            if plant.payload_mass > 0.0 else [0.0] * 10,
            'true_theta': 1.0 / plant.k_e, 'true_mu': plant.mu,
            'gains': dict(vars(controller))}
    return Log(_columns(rows, s.model.n, s.params.size), meta)
