"""
Configuration of the law on a general arm: the robot and its surface, the law, the plant.

Three sections, each a frozen dataclass validated on construction (the schema helpers of
:mod:`~arc_force_control.core.config.params`, so every rejection names the field, the value and the
allowed range), read from ROS parameter files:

* :class:`ArmConfig` (``config/arms/<robot>.yaml``, node ``arc_controller``): the URDF, the
  frames, the joints, the plane of the surface, the start posture, and what is unknown
  (``payload`` or ``base``) with the physical ranges its set Omega_beta is built from.
* :class:`ArmControllerConfig` (same file): the law's gains. Per task row group (normal,
  tangential, orientation, null space) for K_z, K_rs and the bound of Delta_2; the adaptation
  rate matrices are Gamma = gamma diag(range^2) over each parameter's range in its box, so
  every parameter crosses its range at the same normalized rate.
* :class:`ArmPlantConfig` (``config/arms/scenarios/<scenario>.yaml`` after
  ``config/arms/plant/<robot>.yaml``, node ``arc_sim``): the true surface (k_e, mu,
  Phi_e(t)), the true payload and the disturbance, the plant's step; and, per robot, its
  joints as built (armature, friction), unknown to the law.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any, Iterable, Mapping

from .params import (_p, _positive, _Section, config_dir, ConfigError, CONTROLLER_NODE,
                     INTERNALS_EVERY, INTERNALS_EVERY_HELP, read_params_files, SafetyConfig,
                     SensorConfig, SIM_NODE, specs)

__all__ = ['ArmConfig', 'ArmControllerConfig', 'ArmPlantConfig', 'ARM_ROBOTS', 'UNKNOWNS',
           'load_arm_config', 'load_arm_plant_config', 'arm_config_dir', 'ARM_SCENARIOS',
           'gain_family', 'ArmSensorConfig', 'split_plant_overrides',
           'load_arm_safety', 'ArmSimConfig', 'ArmControllerNodeConfig', 'CONTROLLER_NODE',
           'ArmDrillConfig', 'FAULT_DRILLS', 'arm_plant_files', 'SIM_NODE', 'ROBOTS']

ARM_ROBOTS = ('ur5e', 'panda')
UNKNOWNS = ('payload', 'base')
ARM_SCENARIOS = ('a1', 'a2')
ARM_MODES = ('arc', 'drc', 'ac', 'hybrid', 'admittance')
#: Every robot of the package: the SCARA's closed form and the arms' URDFs.
ROBOTS = ('scara', *ARM_ROBOTS)


@dataclass(frozen=True)
class ArmConfig(_Section):
    """The arm, its frames and joints, the surface's plane, and what the law does not know."""

    SECTION = 'arm'
    robot: str = _p('ur5e', 'robot of the package (its URDF ships with it)', choices=ARM_ROBOTS)
    urdf: str = _p('', 'URDF file to use instead of the packaged one (empty: packaged)')
    tool_frame: str = _p('tool_tip', 'frame of the contact point (the tool tip)')
    ft_frame: str = _p('ft_sensor', 'frame of the force/torque sensor')
    base_frame: str = _p('base_link', 'frame the plane and the path are given in')
    joints: tuple = _p(('*',), "the arm joints in command order ('*': the URDF's joints on "
                       'the chain from its root to the tool frame, in chain order)')
    home: tuple = _p((0.0,), 'start posture: joint positions (one per joint)', 'rad',
                     lo=-2 * math.pi, hi=2 * math.pi)
    plane_normal: tuple = _p((0.0, 0.0, 1.0), 'outer normal n of the surface plane (base '
                             'frame; normalized)', length=3, lo=-1e3, hi=1e3)
    plane_tangent: tuple = _p((1.0, 0.0, 0.0), 'first tangent t1 of the plane (made normal '
                              'to n)', length=3, lo=-1e3, hi=1e3)
    unknown: str = _p('payload', 'what the law adapts: payload (10 parameters of a load on the '
                      'tool; the arm known from its URDF) or base (every base parameter)',
                      choices=UNKNOWNS)
    payload_mass_min: float = _p(0.0, 'payload mass range: lower end', 'kg', lo=0.0, hi=100.0)
    payload_mass_max: float = _p(4.0, 'payload mass range: upper end', 'kg', lo=0.0, hi=100.0)
    payload_com_min: tuple = _p((-0.05, -0.05, -0.1), 'box of the payload centre of mass in '
                                'the tool frame (z toward the surface): lower corner', 'm',
                                length=3, lo=-1.0, hi=1.0)
    payload_com_max: tuple = _p((0.05, 0.05, 0.0), 'box of the payload centre of mass in the '
                                'tool frame: upper corner', 'm', length=3, lo=-1.0, hi=1.0)
    payload_inertia_max: float = _p(0.02, 'bound of the payload principal inertia about its '
                                    'centre', 'kg m^2', lo=0.0, hi=10.0)
    armature_min: tuple = _p((0.0,), 'the least rotor inertia reflected to each joint '
                             '(armature) the arm has, one value per joint or one for all: the '
                             "safety layer's stop servo and plausibility bounds count on it "
                             "(core/safety/guard.py); the law's model does not (a URDF has none)",
                             'kg m^2', lo=0.0, hi=100.0)
    base_mass_fraction: float = _p(0.2, 'base parameters: link masses within +- this fraction',
                                   lo=0.0, hi=0.99)
    base_com_margin: float = _p(0.02, 'base parameters: centres of mass within +- this per axis',
                                'm', lo=0.0, hi=0.5)
    base_inertia_fraction: float = _p(0.3, 'base parameters: inertia entries within +- this '
                                      'fraction (plus 1e-3 kg m^2)', lo=0.0, hi=10.0)

    def _check(self) -> None:
        self._require(self.payload_mass_min <= self.payload_mass_max,
                      f'payload_mass_min = {self.payload_mass_min!r} must be <= '
                      f'payload_mass_max = {self.payload_mass_max!r}')
        self._require(all(a <= b for a, b in zip(self.payload_com_min, self.payload_com_max)),
                      f'payload_com_min = {list(self.payload_com_min)} must be <= '
                      f'payload_com_max = {list(self.payload_com_max)} on every axis')
        n = math.sqrt(sum(x * x for x in self.plane_normal))
        self._require(n > 0.0, f'plane_normal = {list(self.plane_normal)} must not be zero')

    @property
    def joint_names(self) -> tuple | None:
        """Return the configured joints, or None for the URDF's chain to the tool frame."""
        return None if self.joints == ('*',) else self.joints

    def load_urdf(self) -> str:
        """Return the URDF text: ``urdf`` if set, else the packaged robot's."""
        if self.urdf:
            path = Path(self.urdf).expanduser()
            try:
                return path.read_text()
            except OSError as exc:
                raise ConfigError(f'arm.urdf = {self.urdf!r}: cannot read it: {exc}') from exc
        from ...robots import load_urdf
        return load_urdf(self.robot)


@dataclass(frozen=True)
class ArmControllerConfig(_Section):
    """
    The law's gains on an arm; names and equations as in ControllerConfig.

    The task rows' inertias differ by four orders of magnitude on an arm (a wrist's roll
    against the arm's translation), so the feedback is scaled by the nominal task-space
    inertia M_r0 at ``home``: K_z = omega_z M_r0, K_rs = omega_rs M_r0, the robust term's
    norm in the metric M_r0 and the compensators' Lyapunov matrices weighted by M_r0's
    position block (:class:`~arc_force_control.core.law.vector_law.VectorGains`). The Delta_2 bound
    is per row group (normal, tangential, orientation, null space) in N, N m.
    """

    SECTION = 'arm_controller'
    mode: str = _p('arc', 'control law: arc, drc, ac; baselines hybrid, admittance',
                   choices=ARM_MODES)
    sample_period: float = _p(0.002, 'sample period Delta T of the law', 's', lo=1e-5, hi=0.1)
    # desired trajectories: a force and a circle on the plane through the start point
    f_nd_offset: float = _p(-30.0, 'f_nd(t) = f0 + a cos(2 pi f t): offset f0', 'N',
                            lo=-1000.0, hi=0.0, hi_open=True)
    f_nd_amplitude: float = _p(10.0, 'f_nd(t) amplitude a', 'N', lo=0.0, hi=1000.0)
    f_nd_frequency: float = _p(0.5, 'f_nd(t) frequency f', 'Hz', lo=0.0, hi=20.0)
    path_radius: float = _p(0.05, 'the tool tip follows a circle of this radius on the plane, '
                            'through its start point', 'm', lo=0.0, hi=1.0)
    path_speed: float = _p(0.05, 'speed along the circle', 'm/s', lo=0.0, hi=2.0)
    filter_omega: float = _positive(10.0, 'corner frequency of the filters of (57)', 'rad/s')
    # force loop (15)-(22)
    d1: float = _positive(10.0, 'integral weight D_1 (16)', '1/s')
    d2: float = _positive(0.01, 'force feedback gain D_2 (21)', 'm/(N s)')
    w_f: float = _positive(0.5, 'weight w_f of V_f (19)')
    eps_f: float = _positive(16.7, 'force robust term accuracy epsilon_f (22)', 'N/s')
    h_f_eps0: float = _positive(1.0, 'eps0 of h_f (56)', 'N/s')
    delta_e: float = _p(0.05, 'bound delta_e >= |dPhi_e/dt| (9)', 'm/s', lo=0.0)
    # motion compensator (29), the same on every position row
    a_p: float = _p(0.0, 'compensator A_p (29)', '1/s', lo=-1e4, hi=1e4)
    b_p: float = _p(1.0, 'compensator B_p (29)', '', lo=-1e4, hi=1e4)
    c_p: float = _p(900.0, 'compensator C_p (29)', '1/s^2', lo=-1e6, hi=1e6)
    d_p: float = _p(60.0, 'compensator D_p (29)', '1/s', lo=-1e6, hi=1e6)
    q_xi_p: float = _positive(1000.0, 'Q_xi_p = q S of (33), S the nominal M_r of the position '
                              'rows at home', '1/kg')
    certificate_window: float = _p(0.1, 'the online check of Theorem 1 '
                                   '(core/law/weyl_bound.py): the dissipation inequality (53) '
                                   'over this window and the bound (63); 0: off (it costs a '
                                   'kinematics pass a sample)', 's', lo=0.0, hi=100.0)
    max_condition: float = _p(500.0, 'largest 1-norm condition number of J_r the law runs '
                              'at: beyond, the sample is refused as near a singularity',
                              lo=1.0, hi=1e12)
    null_gain: float = _p(2.0, 'null-space posture gain: u_n = -k z^T (q - q0) (7 joints)',
                          '1/s', lo=0.0, hi=1e3)
    # backstepping (44) and the robust term, per row group
    omega_z: float = _positive(40.0, 'K_z = omega_z M_r at home, nominal model (44)', '1/s')
    omega_rs: float = _p(100.0, 'K_rs = omega_rs M_r at home, nominal model', '1/s', lo=0.0)
    phi_z: float = _positive(1500.0, 'boundary layer scale phi_z of u_rs (its norm in the '
                             'metric of the nominal M_r at home)', 'N m/s')
    disturbance_bound: tuple = _p((20.0, 20.0, 2.0, 2.0), 'bound of |Delta_2| per row group '
                                  '(N; N m for orientation and null space)', length=4, lo=0.0)
    # adaptation: Gamma = gamma diag(range^2)
    gamma_theta: float = _p(1.0e-5, 'adaptation rate of theta = 1/K_e', lo=0.0)
    gamma_beta: float = _p(0.2, 'beta: Gamma_beta = gamma diag((beta_max - beta_min)^2)',
                           lo=0.0)
    gamma_mu: float = _p(0.8, 'adaptation rate of mu', lo=0.0)
    gamma_vartheta: float = _p(0.05, 'vartheta: Gamma = gamma diag(range^2)', lo=0.0)
    theta_min: float = _positive(0.0002, 'lower bound of theta = 1/K_e', 'm/N')
    theta_max: float = _positive(0.004, 'upper bound of theta = 1/K_e', 'm/N')
    eps_theta: float = _positive(0.05, 'boundary eps_theta of the continuous projection (60)')
    mu_min: float = _p(0.0, 'lower bound of mu', lo=0.0, hi=2.0)
    mu_max: float = _p(0.4, 'upper bound of mu', lo=0.0, hi=2.0)
    theta_hat0: float = _positive(0.002, 'initial theta_hat (1 / k_e_hat(0))', 'm/N')
    mu_hat0: float = _p(0.0, 'initial mu_hat', lo=0.0, hi=2.0)
    # classic baselines on the nominal model (beta_hat0 = the set's nominal, mu_hat0)
    motion_kp: float = _p(400.0, 'hybrid: PD motion loop stiffness', '1/s^2', lo=0.0)
    motion_kd: float = _p(40.0, 'hybrid: PD motion loop damping', '1/s', lo=0.0)
    hybrid_force_kp: float = _p(1.0, 'hybrid: PI force gain', lo=0.0)
    hybrid_force_ki: float = _p(40.0, 'hybrid: PI force integral gain', '1/s', lo=0.0)
    hybrid_normal_damping: float = _p(60.0, 'hybrid: normal velocity damping', '1/s', lo=0.0)
    admittance_kp: float = _p(2500.0, 'admittance: its PD loop stiffness', '1/s^2', lo=0.0)
    admittance_kd: float = _p(100.0, 'admittance: its PD loop damping', '1/s', lo=0.0)
    admittance_mass: float = _positive(1.0, 'admittance: virtual mass', 'kg')
    admittance_damping: float = _p(100.0, 'admittance: virtual damping', 'N s/m', lo=0.0)
    admittance_stiffness: float = _p(0.0, 'admittance: virtual stiffness', 'N/m', lo=0.0)

    def _check(self) -> None:
        self._require(self.theta_min < self.theta_max,
                      f'theta_min = {self.theta_min!r} must be < theta_max = '
                      f'{self.theta_max!r}')
        self._require(self.theta_min <= self.theta_hat0 <= self.theta_max,
                      f'theta_hat0 = {self.theta_hat0!r} must lie in [theta_min, theta_max]')
        self._require(self.mu_min <= self.mu_hat0 <= self.mu_max,
                      f'mu_hat0 = {self.mu_hat0!r} must lie in [mu_min, mu_max]')
        self._require(self.path_radius == 0.0 or self.path_speed > 0.0,
                      'path_speed must be > 0 for a circle of nonzero radius')

    @property
    def theta_n(self) -> float:
        """Return the centre of [theta_min, theta_max] (the projection's theta_n)."""
        return 0.5 * (self.theta_min + self.theta_max)

    @property
    def w_theta(self) -> float:
        """Return W_theta = 1 / the half width of [theta_min, theta_max]."""
        return 2.0 / (self.theta_max - self.theta_min)


@dataclass(frozen=True)
class ArmPlantConfig(_Section):
    """The true surface, payload, disturbance and joints of an arm plant, and its step."""

    SECTION = 'arm_plant'
    scenario: str = _p('a1', 'name of the scenario these values describe')
    k_e: float = _positive(2000.0, 'true surface stiffness K_e of Eq. (3)', 'N/m')
    mu: float = _p(0.2, 'true Coulomb friction coefficient', lo=0.0, hi=2.0)
    rest_amplitude: float = _p(0.0, 'amplitude of the rest position Phi_e(t) along n', 'm',
                               lo=0.0, hi=0.1)
    rest_frequency: float = _p(0.0, 'frequency of Phi_e(t)', 'Hz', lo=0.0, hi=50.0)
    payload_mass: float = _p(2.0, 'true payload mass', 'kg', lo=0.0, hi=100.0)
    payload_com: tuple = _p((0.01, -0.02, -0.05), 'true payload centre of mass, tool frame '
                            '(z toward the surface)', 'm', length=3, lo=-1.0, hi=1.0)
    payload_inertia: tuple = _p((0.004, 0.0, 0.004, 0.0, 0.0, 0.002),
                                'true payload inertia about its centre, tool frame (I_xx, I_xy, '
                                'I_yy, I_xz, I_yz, I_zz)', 'kg m^2', length=6, lo=-10.0, hi=10.0)
    disturbance_amplitude: float = _p(0.0, 'task-space disturbance: a force of this size, its '
                                      'direction switching each period', 'N', lo=0.0, hi=500.0)
    disturbance_period: float = _positive(1.0, 'disturbance: time between switches', 's')
    timestep: float = _p(0.001, 'MuJoCo time step (divides the sample period; against 0.5 ms '
                         'the final errors of a1 and a2 agree within 0.2 %)', 's',
                         lo=1e-5, hi=0.01)
    surface: str = _p('eq3', 'surface model: eq3 (Eq. (3) applied as a force) or mujoco '
                      "(MuJoCo's soft contact)", choices=('eq3', 'mujoco'))
    # the joints as built, unknown to the law (config/arms/plant/<robot>.yaml); each array
    # one value (every joint) or one per arm joint, in command order
    ideal_joints: bool = _p(False, "true: the URDF's joints, no armature and no friction "
                            "(the law's own model); false: the values below")
    joint_armature: tuple = _p((0.0,), 'armature b of each joint: rotor inertia reflected '
                               'through the gear, added to the diagonal of M',
                               'kg m^2', lo=0.0, hi=10.0)
    joint_viscous: tuple = _p((0.0,), 'viscous friction f_v of each joint: f_v qd',
                              'N m s/rad', lo=0.0, hi=1000.0)
    joint_coulomb: tuple = _p((0.0,), 'Coulomb friction f_c of each joint, smooth through '
                              'zero: f_c tanh(qd / joint_coulomb_velocity)', 'N m', lo=0.0,
                              hi=1000.0)
    joint_coulomb_velocity: float = _positive(0.02, 'velocity scale v_c of the smooth Coulomb '
                                              'friction (a slope f_c / v_c below it)', 'rad/s',
                                              hi=10.0)
    joint_phi1: tuple = _p((0.0,), 'sigmoid friction of Gaz et al. (2019), phi1 / (1 + '
                           'exp(-phi2 (qd + phi3))) - phi1 / (1 + exp(-phi2 phi3)): its span '
                           'phi1', 'N m', lo=0.0, hi=1000.0)
    joint_phi2: tuple = _p((0.0,), 'sigmoid friction: its steepness phi2', 's/rad', lo=0.0,
                           hi=1000.0)
    joint_phi3: tuple = _p((0.0,), 'sigmoid friction: its offset phi3 (centre at qd = '
                           '-phi3)', 'rad/s', lo=-10.0, hi=10.0)

    @property
    def rest_omega(self) -> float:
        """Return 2 pi rest_frequency [rad/s]."""
        return 2.0 * math.pi * self.rest_frequency

    def joint_values(self, n: int) -> dict | None:
        """
        Return the plant's joints for an arm of ``n`` joints, each array at ``n`` values.

        None with ``ideal_joints``; else {'armature', 'viscous', 'coulomb',
        'coulomb_velocity', 'phi1', 'phi2', 'phi3'} (the arguments of
        :meth:`~arc_force_control.core.plant.mujoco_plant.JointFriction.make`, and the armature).
        ConfigError, naming the field, for an array of neither one value nor ``n``.
        """
        if self.ideal_joints:
            return None
        out: dict = {'coulomb_velocity': self.joint_coulomb_velocity}
        for key in ('armature', 'viscous', 'coulomb', 'phi1', 'phi2', 'phi3'):
            values = getattr(self, f'joint_{key}')
            self._require(len(values) in (1, n), f'joint_{key} = {list(values)}: one value '
                          f'(every joint) or {n} (one per joint of this arm), not '
                          f'{len(values)}')
            out[key] = tuple(values) * n if len(values) == 1 else tuple(values)
        return out


@dataclass(frozen=True)
class ArmSensorConfig(SensorConfig):
    """
    What the arm sim's sensors report and when its command acts: the SCARA's stages, 3-D.

    :class:`~arc_force_control.core.config.params.SensorConfig` with a bias on each of the three
    axes of the base-frame contact force (3,) the tool exerts on the surface, which goes through
    :class:`~arc_force_control.core.sensing.ft_sensor.SensorModel`'s stages (bandwidth, bias,
    delay, noise, quantization); the joints through
    :class:`~arc_force_control.core.sensing.encoders.EncoderModel`. Defaults: exact, as in Section
    IV. The sensor frame is the base frame (the SCARA's planar sensor frame does not apply).
    """

    SECTION = 'arm_sensor'
    force_bias: tuple = _p((0.0, 0.0, 0.0), 'bias added to the base-frame force', 'N',
                           lo=-1000.0, hi=1000.0, length=3)
    force_source: str = _p('tip', 'where the force comes from: tip (the contact force, as a '
                           'sensor at the tool tip reads it); flange (the wrist F/T '
                           "sensor's wrench, the probe and the law's estimate of the payload "
                           'taken out quasi-statically: core/sensing/tool_wrench.py); '
                           'flange_tared (that wrench less its reading in free air at the '
                           "start posture, a tare before contact: the tool side's weight as "
                           'long as the orientation is held). The stages above then act on '
                           'that estimate', choices=('tip', 'flange', 'flange_tared'))

    def _check(self) -> None:
        super()._check()
        self._require(self.sensor_frame == 'base' and self.sensor_angle == 0.0
                      and self.sensor_sign == 'on_surface',
                      f'sensor_frame = {self.sensor_frame!r}, sensor_angle = '
                      f'{self.sensor_angle!r}, sensor_sign = {self.sensor_sign!r}: the arm '
                      'simulation publishes the base-frame force on the surface (no front end '
                      'undoes another frame or sign yet)')


@dataclass(frozen=True)
class ArmSimConfig(_Section):
    """
    An arm's sim: its sample period and how it starts (the sim node is every robot's).

    Its joints are the URDF's arm joints (``joints`` of the arm section) and its wrench is
    the F/T sensor's, in the ``ft_frame`` of the arm section.
    """

    SECTION = 'arm_sim'
    sample_period: float = _p(0.002, 'sample period: the controller computes once per sample',
                              's', lo=1e-5, hi=0.1)
    initial_f_n: float = _p(-20.0, "the table's rest position is set so that the arm starts "
                            "at rest pressing with this f_n: the task's f_nd(0) (-30 + 10 "
                            'N by default)', 'N', lo=-1000.0, hi=0.0)
    initial_gap: float = _p(0.0, '> 0: the tool starts at rest this far above the table (no '
                            'force; for a controller that approaches), else pressing with '
                            'initial_f_n', 'm', lo=0.0, hi=0.1)


@dataclass(frozen=True)
class ArmControllerNodeConfig(_Section):
    """The arm controller node's own parameters: its URDF, its force, its timing."""

    SECTION = 'arm_controller_node'
    timing: str = _p('lock_step', 'lock_step: compute once per sample whose joint state and '
                     'wrench stamps pair within pair_tolerance, a retransmission answered '
                     'again; realtime: the same on each arrival, pairing within '
                     "max_stamp_skew, with a watchdog on the inputs' age",
                     choices=('lock_step', 'realtime'))
    input_qos: str = _p('reliable', 'reliability of the joint state and wrench subscriptions: '
                        'reliable, or best_effort (matches both, e.g. a sensor-data '
                        'broadcaster)', choices=('reliable', 'best_effort'))
    pair_tolerance: float = _p(1e-4, 'lock-step: a joint state and a wrench whose stamps '
                               'differ by at most this make one sample', 's', lo=0.0, hi=0.1)
    realtime_priority: int = _p(0, 'real time: SCHED_FIFO priority of the process (0: '
                                'ordinary scheduling); refused without the right, with a '
                                'warning', lo=0, hi=99)
    hardware_id: str = _p('arm', 'hardware_id of the /diagnostics status')
    tare_samples: int = _p(100, '~/tare averages this many wrenches into ft_tare', lo=1,
                           hi=100000)
    tare_timeout: float = _positive(5.0, '~/tare ends within this long: done, or failed with '
                                    'the reason when fewer than tare_samples usable wrenches '
                                    "came (keep it above tare_samples over the sensor's rate)",
                                    's', hi=3600.0)
    internals_every: int = _p(INTERNALS_EVERY, INTERNALS_EVERY_HELP, lo=1, hi=1_000_000)
    drive_gravity: str = _p('none', 'none: the drive applies the torque sent; arm: it adds '
                            "its own gravity compensation of the arm's links (a UR's "
                            "direct_torque, a Franka's torque interface), so the node sends the "
                            "law's torque less the URDF links' gravity g_0(q) (the payload's "
                            "stays the law's, adapted; needs unknown = payload)",
                            choices=('none', 'arm'))
    drive_stop_service: str = _p('', "a std_srvs/Trigger service of the arm's driver that "
                                 'stops and holds the arm by its own means (its brakes, a '
                                 'protective stop), called once when the controller can no '
                                 'longer hold it: its blind fallback (no joint states) turns '
                                 'to zero torque; empty: none (zero torque must then leave '
                                 'the arm held: drive_gravity arm, or brakes)')
    robot_description: str = _p('', 'the URDF text; empty: wait for it on the latched '
                                'robot_description topic (robot_state_publisher)')
    description_timeout: float = _positive(10.0, 'configure waits this long for '
                                           'robot_description, then fails saying so', 's')
    ft_tare: tuple = _p((0.0, 0.0, 0.0), "the F/T sensor's force in free air at the start "
                        'posture, its own frame: subtracted from every reading (the tool '
                        "side's weight while the orientation is held)", 'N', length=3,
                        lo=-1e4, hi=1e4)
    force_lowpass: float = _p(0.0, 'first-order low-pass of the contact force (0: off)', 'Hz',
                              lo=0.0, hi=1e4)
    ft_sign: str = _p('robot_on_tool', "what the F/T sensor's wrench is: robot_on_tool (the "
                      "force the robot side exerts on the tool side, the sim's) or "
                      'tool_on_robot (its reaction: negated)',
                      choices=('robot_on_tool', 'tool_on_robot'))
    autostart: bool = _p(False, 'configure and activate at start, as a lifecycle manager would')


#: The fault drills of :class:`ArmDrillConfig`.
FAULT_DRILLS = ('none', 'law_exception', 'torque')


@dataclass(frozen=True)
class ArmDrillConfig(_Section):
    """
    A fault drill: the law made to fail on purpose, to check how a cell reacts to it.

    Live: set ``fault_drill`` while the law runs (``ros2 param set /arc_controller
    fault_drill law_exception``) and the next sample the law computes fails as the drill
    says; the safety layer latches the stop as it would on a real failure
    (:mod:`~arc_force_control.core.safety.guard`). Set it back to ``none`` and activate again to
    go on.
    """

    SECTION = 'arm_drill'
    fault_drill: str = _p('none', 'none; law_exception: the law raises at its next sample; '
                          'torque: its torque is replaced by 10 x the torque limits (a torque '
                          'fault)', choices=FAULT_DRILLS)


def arm_config_dir() -> Path:
    """Return the folder of the arm files: config/arms."""
    return config_dir() / 'arms'


def _sections(params: Mapping[str, Any], *classes: type) -> list:
    names = [set(specs(c)) for c in classes]
    known = set().union(*names)
    unknown = sorted(set(params) - known)
    if unknown:
        raise ConfigError(f'unknown arm parameter(s) {", ".join(unknown)}')
    return [c.from_params({k: v for k, v in params.items() if k in n})
            for c, n in zip(classes, names)]


def gain_family(mode: str) -> str:
    """Return whose tuned gains a law runs: ARC's for arc, drc and ac, else its own."""
    return 'arc' if mode in ('arc', 'drc', 'ac') else mode


def load_arm_config(robot: str, files: Iterable[str | Path] | None = None,
                    overrides: Mapping[str, Any] | None = None, tuned: str | None = None
                    ) -> tuple[ArmConfig, ArmControllerConfig]:
    """
    Load ``config/arms/law.yaml`` and ``<robot>.yaml`` (or ``files``), then ``overrides``.

    ``tuned``: a law whose tuned gains on this robot, ``config/arms/tuned/<robot>_<family>.yaml``
    (:func:`gain_family`), are read after the package's files, if that file exists.
    """
    if files is None:
        path = arm_config_dir() / f'{robot}.yaml'
        if not path.is_file():
            raise ConfigError(f'robot {robot!r}: no {path}; known: {", ".join(ARM_ROBOTS)}')
        files = [arm_config_dir() / 'law.yaml', path]
        if tuned is not None:
            extra = arm_config_dir() / 'tuned' / f'{robot}_{gain_family(tuned)}.yaml'
            if extra.is_file():
                files.append(extra)
    params = read_params_files(list(files), CONTROLLER_NODE)
    params.update(overrides or {})
    arm, law = _sections(params, ArmConfig, ArmControllerConfig)
    return arm, law


def load_arm_safety(overrides: Mapping[str, Any] | None = None) -> 'SafetyConfig':
    """Return the arm's safety configuration: its defaults with ``overrides``."""
    return SafetyConfig.from_params(dict(overrides or {}))


def arm_plant_files(scenario: str, robot: str | None = None) -> list[Path]:
    """
    Return the arm sim's plant files: ``plant/<robot>.yaml`` (if a robot), the scenario's.

    The robot's file holds its joints as built (armature, friction); without it the
    plant's joints are the URDF's, ideal. ConfigError for a file that is not there.
    """
    path = arm_config_dir() / 'scenarios' / f'{scenario}.yaml'
    if not path.is_file():
        raise ConfigError(f'arm scenario {scenario!r}: no {path}; known: '
                          f'{", ".join(ARM_SCENARIOS)}')
    if robot is None:
        return [path]
    joints = arm_config_dir() / 'plant' / f'{robot}.yaml'
    if not joints.is_file():
        raise ConfigError(f'robot {robot!r}: no plant file {joints}; known: '
                          f'{", ".join(ARM_ROBOTS)}')
    return [joints, path]


def load_arm_plant_config(scenario: str, overrides: Mapping[str, Any] | None = None,
                          robot: str | None = None) -> ArmPlantConfig:
    """
    Load the plant of ``scenario`` on ``robot`` (:func:`arm_plant_files`), then ``overrides``.

    Without ``robot``, the joints are the URDF's (``ideal_joints`` in effect: no armature,
    no friction).
    """
    params = read_params_files(arm_plant_files(scenario, robot), SIM_NODE)
    params.update(overrides or {})
    return _sections(params, ArmPlantConfig)[0]


def split_plant_overrides(values: Mapping[str, Any]) -> tuple[dict, dict, dict, dict]:
    """Split ``--set`` values into (arm and law, plant, sensor, safety) parameters by name."""
    plant, sensor = set(specs(ArmPlantConfig)), set(specs(ArmSensorConfig))
    safety = set(specs(SafetyConfig))
    return ({k: v for k, v in values.items() if k not in plant | sensor | safety},
            {k: v for k, v in values.items() if k in plant},
            {k: v for k, v in values.items() if k in sensor},
            {k: v for k, v in values.items() if k in safety})
