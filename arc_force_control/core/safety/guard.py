"""
The safety layer around the law, for every robot: measurements in, the torque to send out.

One layer for the SCARA's two joints and an arm's six or seven, its limits read from the
robot's description (a URDF's, the SCARA's
:class:`~arc_force_control.core.config.params.ScaraLimitsConfig`) and its parameters from
:class:`~arc_force_control.core.config.params.SafetyConfig`. Every way computing can end ends in a
stop that holds the robot where it is, up against gravity on an
arm (zero torque lets an arm fall). Each sample, in this order:

1. **Plausibility** (:class:`~arc_force_control.core.safety.input_guard.InputGuard`), the joints
   and the force apart: finite values and no jump from the last accepted sample larger than the
   dynamics allow (the measured velocities, the acceleration the joint's torque, gravity and the
   largest force give it anywhere in the workspace, ``max_force_rate``, each plus its noise
   allowance). A refused sample advances no state and gets the safe command (the last torque: a
   glitch); ``refusal_stop_samples`` in a row latch the stop, so a held torque never outlives
   ``input_timeout_samples``. Before the first accepted sample the safe command is the gravity
   torque of the posture read (nothing else is known yet).
2. **Danger**: a joint outside its URDF limits, faster than its URDF velocity limit times
   ``velocity_limit_scale``, or heading to a limit faster than the stop can stop it
   ``stop_margin`` before it; |F| above the sensor's range or the force ceiling; the tool
   farther than ``max_surface_distance`` from the law's plane; a posture where the law
   refuses J_r as singular; the evidence that the wrench has the wrong sign or
   frame (:class:`~arc_force_control.core.safety.wrench_check.WrenchCheck`: a pull, a force outside
   the friction cone, a force that falls as the tool moves in); a frozen wrench or joint
   state (:mod:`~arc_force_control.core.safety.frozen`). Each latches the stop
   (:class:`~arc_force_control.core.safety.stop.StopReaction`) for the rest of the activation:
   ``hold`` decelerates every joint to rest and holds it there with a critically damped
   joint servo of bandwidth ``stop_bandwidth`` plus the gravity torque of the law's current
   estimates, whatever pushes on the tool: a push is shared between the servo and the
   surface by their stiffnesses, and beyond the torque limits the arm gives way at them. A
   first sample in danger is refused unless the next follows it plausibly (nothing before
   it tells a glitch from a state); the law's refusal of a singular posture latches the stop
   at once, first sample or not (the posture is what was measured, whatever came before).
3. **Contact** with hysteresis and debounce (:class:`ContactMonitor`): adaptation and the
   integrators are frozen while contact is lost, and the law restarts by (57) when it is
   regained.
4. **The law and its output** (:class:`SafetyLayer`): any exception of the law (or of the
   approach's loop), or a torque that is non-finite or beyond ``torque_fault_factor`` times
   its limit, latches the stop on this sample's joints, the law's state unchanged; a torque
   beyond its limit is sent clipped and neither adapts nor integrates (anti-windup). The
   next accepted sample integrates over the time since the last one (at most 5 samples).

What is still measured decides the stop's command:

* **joint states** (the wrench lost, refused or frozen; a law fault; a force out of range):
  the joint-space stop above, on every joint state that comes (:meth:`ArmGuard.step_joints`
  for a sample without a usable wrench);
* **no joint states** (none for ``input_timeout_samples``, or refused while the stop is
  latched): no feedback is possible. :meth:`ArmGuard.blind` sends the gravity torque of the
  last accepted posture for ``blind_hold``, then zero torque: a constant torque without
  feedback holds an arm only near the posture it was computed at (its gravity torque there
  is an equilibrium, unstable for a joint that carries the arm above it), so it is sent no
  longer than it takes a drive's own reaction to engage; the cell must then hold the arm
  (brakes that engage on zero torque, a drive that compensates gravity itself, or its own
  watchdog on the joint states). When joint states come back, the stop goes on from them.

Deactivation, a lifecycle error and exit end the same way (``end_reaction``): the stop for
``end_hold`` on the joint states that still come (:meth:`ArmGuard.begin_end`), then the end command
(:meth:`ArmGuard.end_command`): zero, or the gravity torque of the posture reached. A fault drill
(:class:`~arc_force_control.core.config.urdf_params.ArmDrillConfig`) makes the law fail on purpose,
to check all of this on a cell.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple, Sequence

import numpy as np

from .frozen import FrozenRun
from .input_guard import InputGuard, Measurement, RejectedInput
from .safety_layer import CEILING_FACTOR, ContactMonitor, SafetyCounters, SafetyLayer
from .stop import StopReaction
from .supervisor import ArmTaskSupervisor, PHASE_CODES
from .wrench_check import WrenchCheck
from ..config.params import ApproachConfig, SafetyConfig
from ..law.certificate import CertificateSample, law_certificate
from ..law.vector_law import SingularPosture

__all__ = ['ArmLimits', 'arm_limits', 'ArmCommand', 'ArmGuard',
           'arm_internal_names', 'arm_internals', 'STATUS_CODES', 'workspace_postures',
           'unchecked_joints']


class ArmLimits(NamedTuple):
    """Per-joint limits and the guards' scalars: what the input guard and the stop read."""

    torque_limits: tuple
    joint_position_min: tuple
    joint_position_max: tuple
    max_joint_velocity: tuple
    max_joint_acceleration: tuple
    stop_deceleration: tuple
    brake_damping: tuple
    hold_stiffness: tuple
    stop_margin: float
    safe_reaction: str
    jump_tolerance_position: float
    jump_tolerance_velocity: float
    jump_tolerance_force: float
    max_force: float
    max_force_rate: float
    max_surface_distance: float
    #: the stop's joint servo at any posture (:class:`StopServo`)
    servo: object = None


#: The acceleration of gravity [m/s^2] (the URDF's base z up, as pinocchio's default).
GRAVITY = 9.81
#: Postures drawn (seeded) inside the joint limits for the workspace-wide bounds of
#: :func:`arm_limits`, besides the start posture.
WORKSPACE_SAMPLES = 256


def workspace_postures(model, home: np.ndarray, count: int = WORKSPACE_SAMPLES,
                       seed: int = 0) -> np.ndarray:
    """
    Return ``home`` and ``count`` postures drawn uniformly inside the URDF's joint limits.

    A revolute joint's limits are taken within [-pi, pi] around 0 (a wider range repeats
    the same configurations of the arm's links). Seeded: the same model gives the same set.
    """
    n = model.n
    limits = model.limits()
    lo = np.maximum(limits.lower, -math.pi)
    hi = np.minimum(limits.upper, math.pi)
    hi = np.maximum(hi, lo)
    rng = np.random.default_rng(seed)
    return np.vstack([np.asarray(home, dtype=float)[None, :],
                      lo + (hi - lo) * rng.random((count, n))])


def arm_limits(model, home: np.ndarray, safety: SafetyConfig, sample_period: float,
               payload: tuple[float, float, float] = (0.0, 0.0, 0.0),
               armature: Sequence[float] | None = None) -> ArmLimits:
    """
    Return the limits of an arm (:class:`~arc_force_control.core.models.urdf_model.ArmModel`).

    Position, velocity and effort limits from its URDF. With the URDF's inertias, the least
    armature (rotor inertia reflected to the joint) the arm has, ``armature`` (one value per
    joint or one for all, [kg m^2]; the arm config's ``armature_min``: a URDF has none, a
    geared joint's is often larger than its link's own inertia about its axis), and the
    payload the law allows, ``payload`` = (lightest mass, heaviest mass, inertia bound),
    taken as a point mass at the tool plus its inertia:

    * the largest plausible acceleration of each joint, ``acceleration_factor`` times the
      largest over the workspace (:func:`workspace_postures`) of what the effort limits,
      gravity and the largest force the sensor reads, ``max_force`` in any direction at the
      tool, give it through the lightest arm's M^-1:
      sum_j |M^-1_ij| (tau_max,j + |g_j|) + max_force |row i of M^-1 J_v^T|. Where that
      bound times the sample period exceeds twice the joint's velocity limit, any velocity
      the joint may have can follow any other in one sample: the check cannot refuse a
      jump there and does nothing (:func:`unchecked_joints`); a real joint's rotor inertia
      (armature), which the URDF lacks, makes its true acceleration far smaller;
    * the stop's deceleration of each joint, ``stop_deceleration`` or less where half the
      joint's torque margin over gravity (the heaviest payload at the start posture) does
      not give its heaviest inertia that much: the reference stays one the servo can follow;
    * the stop's joint servo (:func:`stop_servo`), critically damped at ``stop_bandwidth``
      w for the heaviest payload at the start posture, K_i = w^2 M+_ii and D_i = 2 w M+_ii,
      its w lowered where the sampled servo with ``stop_delay_samples`` of command delay
      would not be stable with margin at every inertia down to the lightest anywhere in the
      workspace (the lightest payload, ``armature`` included). A wrist whose own inertia is
      a hundredth of what it may carry gets a slow servo, stable at both ends, not an
      unstable one.
    """
    limits = model.limits()
    n = model.n
    T = sample_period

    def per_joint(values, scale=1.0) -> tuple:
        return tuple(float(v) * scale for v in np.asarray(values, dtype=float)[:n])
    extra = np.zeros(n) if armature is None else np.asarray(armature, dtype=float)
    if extra.size not in (1, n):
        raise ValueError(f'armature_min has {extra.size} values: give one per joint ({n}) '
                         'or one for all')
    armature = np.diag(model.armature + extra)
    effort = limits.effort
    accel = np.zeros(n)
    for k, q in enumerate(workspace_postures(model, home)):
        mass = model.mass(q) + armature
        jv = model.jacobian(q)[:3]
        lever2 = np.sum(jv * jv, axis=0)
        inverse = np.linalg.inv(mass + payload[0] * (jv.T @ jv))
        gravity = np.abs(model.gravity(q))
        accel = np.maximum(accel, np.abs(inverse) @ (effort + gravity)
                           + safety.max_force * np.linalg.norm(inverse @ jv.T, axis=1))
        if k == 0:   # the start posture: where the task and its stops happen
            heavy = np.diag(mass) + payload[1] * lever2 + payload[2]
    accel *= safety.acceleration_factor
    # the stop's deceleration: what half of each joint's torque margin over gravity (with
    # the heaviest payload, at home) gives its heaviest inertia there, stop_deceleration at most
    jv0 = model.jacobian(home)[:3]
    load = np.abs(model.gravity(home)) + payload[1] * GRAVITY * np.abs(jv0[2])
    margin = effort - load
    if np.any(margin <= 0.0):
        weak = [model.joint_names[i] for i in np.flatnonzero(margin <= 0.0)]
        raise ValueError(f'joint(s) {weak} cannot hold the arm with the heaviest payload '
                         f'({payload[1]:g} kg) at home within their effort limits: the stop '
                         'could not hold it; lower payload_mass_max or move home')
    decel = np.minimum(safety.stop_deceleration, 0.5 * margin / heavy)
    servo = StopServo(model, safety, T, payload, np.diag(armature))
    stiffness, damping = (np.diag(g) for g in servo.gains(home))   # each joint's own
    return ArmLimits(
        torque_limits=per_joint(limits.effort, safety.torque_limit_scale),
        joint_position_min=per_joint(limits.lower),
        joint_position_max=per_joint(limits.upper),
        max_joint_velocity=per_joint(limits.velocity, safety.velocity_limit_scale),
        max_joint_acceleration=per_joint(accel),
        stop_deceleration=per_joint(decel),
        brake_damping=per_joint(damping), hold_stiffness=per_joint(stiffness),
        stop_margin=safety.stop_margin, safe_reaction=safety.safe_reaction,
        jump_tolerance_position=safety.jump_tolerance_position,
        jump_tolerance_velocity=safety.jump_tolerance_velocity,
        jump_tolerance_force=safety.jump_tolerance_force, max_force=safety.max_force,
        max_force_rate=safety.max_force_rate, max_surface_distance=safety.max_surface_distance,
        servo=servo)


#: The largest spectral radius the stop's sampled servo may have, at every inertia.
STOP_RADIUS = 0.98


def servo_radius(stiffness: float, damping: float, inertia: float, period: float,
                 delay: int) -> float:
    """
    Return the spectral radius of a joint's sampled servo with ``delay`` samples of delay.

    The joint: a rigid inertia [kg m^2] under a torque held over each sample (zero-order
    hold); the servo u_k = -K e_k - D v_k from its position error e and velocity v, applied
    ``delay`` samples later (a driver's cycle, a topic's). Below 1: the servo is stable.
    """
    T, d = period, delay
    b1, b2 = T * T / (2.0 * inertia), T / inertia
    a = np.zeros((2 + d, 2 + d))
    a[0, :2] = (1.0, T)
    a[1, :2] = (0.0, 1.0)
    if d == 0:
        a[0, :2] -= b1 * np.array([stiffness, damping])
        a[1, :2] -= b2 * np.array([stiffness, damping])
        a = a[:2, :2]
    else:
        a[0, 1 + d], a[1, 1 + d] = b1, b2     # the command of d samples ago acts now
        a[2, :2] = (-stiffness, -damping)     # this sample's command
        for i in range(3, 2 + d):             # the older ones shift
            a[i, i - 1] = 1.0
    return float(np.max(np.abs(np.linalg.eigvals(a))))


class StopServo:
    """
    The stop's joint servo at a posture: :meth:`gains`, two n x n matrices (K, D).

    The arm's inertia there is at least M- (the URDF's, ``armature`` on each joint, the
    lightest payload), and the servo's command acts ``delay`` samples after the joint state
    it answers. The servo is K = w^2 M-, D = 2 w M- (in the matrix sense: the joints
    coupled as the arm's inertia couples them): on an arm of inertia M >= M-, its modes are
    a unit servo (w^2, 2 w) on the eigenvalues nu >= 1 of M-^(-1) M, critically damped at
    nu = 1 and underdamped where a joint carries more (a wrist with the heaviest payload).
    w is ``bandwidth``, or less where the sampled servo at nu = 1 with the delay would not
    keep a spectral radius of at most :data:`STOP_RADIUS` (:func:`servo_radius`). In the
    dimensionless gains (w^2 T^2 / nu, 2 w T / nu) a heavier mode moves along a ray to the
    origin, inside the stable region: stable on M-, the servo is stable on every arm
    heavier than it (a payload, a rotor inertia beyond ``armature``; a test checks the ray).
    Its stiffness is w^2 M-: a joint whose lightest inertia is small (a wrist without its
    rotor inertia known) holds softly, whatever the gains, for the sampled servo cannot be
    stiffer than its inertia allows.
    """

    def __init__(self, model, safety: SafetyConfig, sample_period: float,
                 payload: tuple[float, float, float], armature: np.ndarray) -> None:
        self.model, self.T = model, sample_period
        self.payload, self.armature = payload, armature
        self.w = _largest_bandwidth(sample_period, safety.stop_delay_samples,
                                    safety.stop_bandwidth)

    def inertia(self, q) -> np.ndarray:
        """Return the lightest arm's joint inertia matrix M- at q [kg m^2]."""
        jv = self.model.jacobian(q)[:3]
        return self.model.mass(q) + np.diag(self.armature) + self.payload[0] * (jv.T @ jv)

    def gains(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Return the servo (K, D) [N m/rad, N m s/rad] at posture q (:class:`StopServo`)."""
        mass = self.inertia(q)
        mass = 0.5 * (mass + mass.T)
        return self.w * self.w * mass, 2.0 * self.w * mass


@functools.lru_cache(maxsize=64)
def _largest_bandwidth(period: float, delay: int, bandwidth: float) -> float:
    """Return the largest w <= bandwidth with (w^2, 2 w) stable with margin on unit inertia."""
    def stable(w: float) -> bool:
        return servo_radius(w * w, 2.0 * w, 1.0, period, delay) <= STOP_RADIUS
    if stable(bandwidth):
        return bandwidth
    lo, hi = 0.0, bandwidth
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def _not_finite(state) -> str:
    """Return which of the law's state's numbers is not finite ('' if all are)."""
    # one sum first: finite numbers sum to a finite one (short of overflow, which the exact
    # walk below then tells apart); the walk names the first that is not
    total = 0.0
    for value in state:
        if isinstance(value, float):
            total += value
        elif isinstance(value, np.ndarray):
            total += sum(value.ravel().tolist())
    if math.isfinite(total):
        return ''
    for name, value in zip(type(state)._fields, state):
        if isinstance(value, float):
            if not math.isfinite(value):
                return f'its state {name} is not finite'
        elif isinstance(value, np.ndarray) and not np.isfinite(value).all():
            return f'its state {name} is not finite'
    return ''


def unchecked_joints(limits: ArmLimits, sample_period: float) -> list[int]:
    """
    Return the joints whose velocity-jump check cannot refuse anything (0-based).

    Those whose acceleration bound times the sample period exceeds twice their velocity
    limit: every velocity within the limit may follow every other in one sample.
    """
    pairs = zip(limits.max_joint_acceleration, limits.max_joint_velocity)
    return [i for i, (a, v) in enumerate(pairs) if a * sample_period > 2.0 * v]


class _Bound(NamedTuple):
    """What the wrench check reads of the law: the surface speed bound and the period."""

    delta_e: float
    sample_period: float


class ArmCommand(NamedTuple):
    """
    What the arm's safety layer decided for one sample.

    ``status``: 'ok', 'saturated' (clipped), 'safe' (the safe command: ``reason`` says why)
    or 'stop' (the latched stop: ``reason``). ``event``: 'contact lost', 'contact regained',
    the stop's start, or ''. ``diag``: the law's internals (None when it did not compute).
    ``tau_law``: the torque the law asked for (NaN when it did not compute). ``phase``: the
    task's (:mod:`~arc_force_control.core.safety.supervisor`) after the sample. ``certificate``:
    the online check of Theorem 1 at this sample (NaN where the law did not compute or the
    check does not apply).
    """

    tau: np.ndarray
    status: str
    reason: str
    event: str
    diag: object
    contact: bool
    frozen: bool
    restarted: bool
    tau_law: np.ndarray
    phase: str = 'contact'
    certificate: CertificateSample = CertificateSample(math.nan, math.nan, False)


class ArmGuard:
    """
    The vector law behind the safety layer of the module docstring.

    ``setup``: the law and its arm (:class:`~arc_force_control.core.models.robot_model.Setup`).
    ``largest_force`` [N]: the largest |f_nd| of the task (the default force ceiling is
    CEILING_FACTOR times it); ``payload``: (lightest mass [kg], heaviest mass [kg], inertia
    bound [kg m^2]) of the payload the law allows (:func:`arm_limits`); ``delta_e`` [m/s]:
    the law's bound on the surface's speed, for the wrench check's contact-model test;
    ``armature`` [kg m^2]: the least rotor inertia of each joint (:func:`arm_limits`);
    ``wrench_parameters``: the parameters that set the wrench's frame and sign, named in the
    stop's reason when the wrench check finds it wrong.
    """

    def __init__(self, setup, safety: SafetyConfig, sample_period: float,
                 largest_force: float, payload: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 delta_e: float = 0.05, approach: ApproachConfig | None = None,
                 sensing_delay: float = 0.0, certificate_window: float = 0.0,
                 armature: Sequence[float] | None = None,
                 wrench_parameters: str = 'ft_frame, ft_sign') -> None:
        self.setup = setup
        self.T = sample_period
        self.n = setup.model.n
        self._payload, self._armature = payload, armature
        self._delta_e = delta_e
        self._certificate_window = certificate_window
        self.wrench_parameters = wrench_parameters
        self.counters = SafetyCounters()
        self.contact = ContactMonitor(safety, self.counters)
        self.wrench = WrenchCheck(safety, _Bound(delta_e, sample_period))
        self.supervisor = ArmTaskSupervisor(setup, approach or ApproachConfig(),
                                            setup.gains.theta_min, sensing_delay)
        self.layer = self.stop = None
        self._largest = largest_force
        self.configure_safety(safety)   # the limits, guards, output stage, stop, ceiling
        self._handoff = None            # (the approach's integral torque, first contact's t)
        self.certificate = law_certificate(setup, certificate_window)
        self._uncertified = None        # the last law sample, until certify() checks it
        if self.supervisor.phase == 'approach':
            self.contact.in_contact = False
        self.origin = 0.0               # the task's time 0: the start, or first contact
        self.state = None               # the law's state (None before its first sample)
        self.last: Measurement | None = None   # the last accepted sample
        self._suspect: Measurement | None = None
        self._refused_run = 0           # consecutive refused samples
        self._restart = False           # restart the law by (57) at the next sample
        self.restart_desired = None     # the desired trajectories of that restart (None: kept)
        self._blind_since: float | None = None   # the first sample without joint states
        self.blind_ended = False        # the blind fallback has turned to zero torque
        self._read_q: np.ndarray | None = None   # the newest finite posture read (refused)
        self.frozen_joints = FrozenRun(0.0)   # (the wrench's: configure_safety)
        self._frozen_from: np.ndarray | None = None   # the tip where the wrench froze
        self._r_pd_last: np.ndarray | None = None     # the law's last desired path point
        self.drill = 'none'             # a fault drill (ArmDrillConfig): the law fails
        self._path_speed = 0.0          # the law's desired tool speed along the plane [m/s]
        self._approach_from: float | None = None   # r_f [m] where the approach started
        self._relieved = 0.0            # [m] the stop's reference moved out along the normal
        self._yielding = False          # the stop gives way: |F| above the ceiling
        self._e1 = np.zeros(self.n)
        self._e1[0] = 1.0               # the task's normal row
        self._nan = np.full(self.n, math.nan)
        self._zero = np.zeros(self.n)

    # ------------------------------------------------------------------ live changes
    def replace_law(self, setup, delta_e: float | None = None) -> None:
        """
        Run the law of ``setup`` from the next sample on: new gains, mode or trajectories.

        The robot is the same (its model and limits stay); the law's state and estimates
        are kept (a change that needs it asks for a restart: :attr:`restart_desired`,
        :meth:`request_restart`). The online check of Theorem 1 starts afresh on the new
        gains. ``delta_e`` [m/s]: the new law's bound on the surface's speed.
        """
        self.setup = setup
        self.supervisor.setup = setup
        self.supervisor.theta_min = setup.gains.theta_min
        self.certificate = law_certificate(setup, self._certificate_window)
        if delta_e is not None:
            self._delta_e = delta_e
            self.wrench.configure(self.safety, _Bound(delta_e, self.T))

    def ceiling_for(self, largest_force: float) -> float:
        """
        Return the force ceiling [N] of a task whose largest |f_nd| is ``largest_force``.

        ``max_contact_force``, or by default CEILING_FACTOR times the largest |f_nd|, at
        least that plus twice ``max_impact_force`` (room for the impact of a first or
        regained contact on a light task), and never above the sensor's range ``max_force``.
        """
        safety = self.safety
        if safety.max_contact_force > 0.0:
            return safety.max_contact_force
        impact = self.supervisor.config.max_impact_force
        return min(max(CEILING_FACTOR * largest_force, largest_force + 2.0 * impact),
                   safety.max_force)

    def set_largest_force(self, largest_force: float) -> None:
        """Take a new largest |f_nd| [N] of the task: the ceiling and relief follow it."""
        self._largest = largest_force
        self.ceiling = self.ceiling_for(largest_force)
        self.relief_force = (self.safety.stop_relief_force
                             if self.safety.stop_relief_force > 0.0 else largest_force)

    def configure_safety(self, safety: SafetyConfig) -> None:
        """
        Use new safety parameters from the next sample on (also how the layer is built).

        The limits are derived again; the law's state, the counters, the contact state, a
        latched stop (its reason; its reference too while the reaction stays the same) and
        the watchdog's state are kept.
        """
        limits = arm_limits(self.setup.model, self.setup.home, safety, self.T, self._payload,
                            self._armature)
        old_layer, old_stop = self.layer, self.stop
        self.safety, self.limits = safety, limits
        self.guard = InputGuard(limits, getattr(self.setup.model, 'singularity', None))
        self.layer = SafetyLayer(limits.torque_limits,
                                 timeout_samples=safety.input_timeout_samples,
                                 safe_command=safety.safe_command,
                                 fault_factor=safety.torque_fault_factor,
                                 counters=self.counters)
        self.contact.config = safety
        self.stop = StopReaction(limits, self.T, limits.servo.gains)
        self.wrench.configure(safety, _Bound(self._delta_e, self.T))
        self.frozen_wrench = FrozenRun(safety.frozen_force_tolerance)
        self.set_largest_force(self._largest)
        if old_layer is None:   # being built: nothing to keep
            return
        self.layer.tripped, self.layer.last_command = old_layer.tripped, old_layer.last_command
        self.layer._since_input = old_layer._since_input
        self.stop.reason = old_stop.reason
        if old_stop.config.safe_reaction == safety.safe_reaction:
            self.stop.anchor, self.stop.last_t = old_stop.anchor, old_stop.last_t

    # ------------------------------------------------------------------ pieces
    def integration_step(self, t: float) -> float:
        """
        Return the time the law integrates over: since the last accepted sample.

        T exactly within 1 ns of it, at most ``max_integration_samples`` T.
        """
        if self.last is None:
            return self.T
        dt = t - self.last.t
        if abs(dt - self.T) <= 1e-9:
            return self.T
        return min(dt, self.safety.max_integration_samples * self.T)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """
        Return g(q) [N m] with the law's current estimates (its nominal ones before it ran).

        With the nominal ones also where the estimates give a non-finite torque.
        """
        s = self.setup
        y, known = s.dynamics.regressor(q, self._zero, self._zero, self._zero)
        if self.state is not None:
            g = y @ self.state.beta_hat + known
            if np.all(np.isfinite(g)):
                return g
        return y @ s.gains.beta_hat0 + known

    def _command(self, tau, status: str, reason: str = '', event: str = '', diag=None,
                 frozen: bool = True, restarted: bool = False, tau_law=None) -> ArmCommand:
        tau = np.array(tau, dtype=float)
        if not math.isfinite(sum(tau.tolist())):   # never sent: the nominal gravity hold, the stop
            self.counters.output_faults += 1
            event = self._latch('a non-finite torque was about to go out') or event
            q = self.last.q if self.last is not None else self._read_q
            tau = self._zero.copy()
            if q is not None:
                y, known = self.setup.dynamics.regressor(np.asarray(q, dtype=float),
                                                         self._zero, self._zero, self._zero)
                nominal = y @ self.setup.gains.beta_hat0 + known
                if np.all(np.isfinite(nominal)):
                    tau = self._gravity_hold(nominal=nominal)
            status, reason = 'stop', self.stop.reason
            self.layer.last_command = tuple(tau.tolist())
        return ArmCommand(tau, status, reason, event, diag, self.contact.in_contact, frozen,
                          restarted, self._nan if tau_law is None else tau_law,
                          self.supervisor.phase)

    def safe_command(self, reason: str, q=None) -> ArmCommand:
        """
        Return the safe command of a sample that cannot be computed (nothing advances).

        The last torque sent (``safe_command: hold``: a glitch, at most
        ``refusal_stop_samples`` in a row) or zero; before the first accepted sample, the
        gravity torque of the posture ``q`` read, if it is finite (nothing else is known).
        """
        if self.last is None and self.safety.safe_command == 'hold':
            q = self._read_q if q is None else q
            tau = self._gravity_hold(q) if q is not None else self._zero
            return self._command(tau, 'safe', reason)
        return self._command(self.layer.safe(), 'safe', reason)

    def refuse(self, reason: str, t: float | None = None, q=None, qd=None) -> ArmCommand:
        """
        Answer a sample its caller refused as the guard answers its own refusals.

        A wrench that does not parse or is in another frame, say: counted as a refused
        sample, and a run of them latches the stop. ``t`` [s]: the sample's time
        (default: a period after the last accepted one); ``q``, ``qd``: its joints if they
        parsed (the stop then goes on from them), else None (without them the stop is
        :meth:`blind`).
        """
        if t is None:
            t = (self.last.t if self.last is not None else 0.0) + self.T
        m = None
        if q is not None and qd is not None:
            q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
            if q.shape == (self.n,) and qd.shape == (self.n,) \
                    and np.all(np.isfinite(q)) and np.all(np.isfinite(qd)):
                self._read_q = q
                m = self._joints_only(t, q, qd)
                if not self._joints_plausible(m):
                    m = None
        return self._refused(f'input refused: {reason}', m, t)

    def request_restart(self) -> None:
        """
        Restart the law by (57) at the next accepted sample (a new activation).

        Its estimates are kept; the next sample is integrated over one period, as the first.
        The approach / retract loop holds where the tool is then; until that sample the safe
        command is the gravity torque of the posture read (nothing else is known of the arm).
        """
        self._restart = self.state is not None
        self.last = None
        self._read_q = None
        self.layer.last_command = tuple(0.0 for _ in range(self.n))
        self.supervisor.reset_loop()
        self._handoff = None
        self.frozen_wrench.reset()
        self.frozen_joints.reset()
        self._frozen_from = None
        self._approach_from = None

    def reset_faults(self) -> None:
        """Release the latched stop and forget the wrench evidence and refusals."""
        self.stop.reset()
        self._relieved = 0.0
        self._yielding = False
        self.wrench.reset()
        self._suspect = None
        self._refused_run = 0
        self._blind_since = None
        self.blind_ended = False

    def activate(self) -> None:
        """Start a new activation: the faults released (:meth:`reset_faults`), a restart."""
        self.reset_faults()
        self.request_restart()

    def _gravity_hold(self, q=None, nominal=None) -> np.ndarray:
        """
        Return the gravity torque at q with the law's estimates, clipped to the limits.

        ``nominal``: that torque already computed (the nominal parameters'), to clip only.
        """
        g = self.gravity(np.asarray(q, dtype=float)) if nominal is None else nominal
        limits = np.asarray(self.limits.torque_limits, dtype=float)
        return np.clip(np.asarray(g, dtype=float), -limits, limits)

    def _latch(self, reason: str, fault: bool = True) -> str:
        """Latch the stop (a fault's counted once); return the event that says so."""
        if self.stop.active:
            return ''
        self.stop.start(reason)
        if fault:
            self.counters.stops += 1
        return f'stop ({self.safety.safe_reaction}): {reason}'

    def _refused(self, reason: str, joints: Measurement | None = None,
                 t: float | None = None) -> ArmCommand:
        """
        Answer a refused sample: the safe command, or the stop once latched.

        ``refusal_stop_samples`` refusals in a row latch the stop, so a held torque never
        outlives them. Latched, the stop goes on from ``joints`` (the sample's joint state,
        when only its wrench was refused), else without feedback (:meth:`blind`).
        """
        self.counters.rejected_inputs += 1
        self._refused_run += 1
        event = ''
        if not self.stop.active and self._refused_run >= self.safety.refusal_stop_samples:
            event = self._latch(f'{self._refused_run} consecutive samples refused (the last: '
                                f'{reason})')
        if self.stop.active:
            if joints is not None:
                return self._stopping(joints, event)
            if t is None:
                t = (self.last.t if self.last is not None else 0.0) + self.T
            return self.blind(t, event=event)
        return self.safe_command(reason)

    def _start_stop(self, m: Measurement, reason: str, force_ok: bool = True) -> ArmCommand:
        return self._stopping(m, self._latch(reason), force_ok)

    def _stopping(self, m: Measurement, event: str = '',
                  force_ok: bool = False) -> ArmCommand:
        """
        Command a sample of the latched stop from the joint state of ``m``.

        The joint servo of :class:`~arc_force_control.core.safety.stop.StopReaction` and the
        gravity torque of the law's estimates; it holds whatever pushes on the tool (no
        yielding to the force it reads: a wrist sensor reads a push on the tool as contact
        force, and giving way to it would hand the arm to whoever pushes). Along the
        surface's normal alone it relieves a clamp: while the tool presses on the surface
        harder than ``stop_relief_force`` (``force_ok``: ``m`` carries an accepted force),
        the reference's end moves out along the normal at ``stop_relief_speed``, at most
        ``stop_relief_travel`` in all.
        """
        self._blind_since = None
        self.blind_ended = False
        q = np.asarray(m.q)
        if self.safety.stop_yields:   # |F| above the ceiling: give way, 0.9 of it to hold again
            norm = math.hypot(*m.force_xy)
            self._yielding = norm > (0.9 if self._yielding else 1.0) * self.ceiling
        if force_ok and self.stop.anchor is not None:
            self._relieve(m, q)
        tau = self.stop.command(m.t, m.q, m.qd, tuple(self.gravity(q)), self._yielding)
        self.layer.last_command = tau
        self.last = m
        self.counters.samples += 1
        self.counters.stop_samples += 1
        return self._command(tau, 'stop', self.stop.reason, event)

    def _relieve(self, m: Measurement, q: np.ndarray) -> None:
        """Move the stop's reference out along the normal while the tool clamps (above)."""
        c, s = self.safety, self.setup
        pressing = -float(s.task.plane_at(m.t).normal @ np.asarray(m.force_xy, dtype=float))
        if pressing <= self.relief_force or self._relieved >= c.stop_relief_travel:
            return
        step = min(c.stop_relief_speed * self.T, c.stop_relief_travel - self._relieved)
        jac = s.task.evaluate(m.t, q, np.asarray(m.qd, dtype=float)).J
        try:
            dq = np.linalg.solve(jac, step * self._e1)
        except np.linalg.LinAlgError:
            return
        if np.all(np.isfinite(dq)):
            self.stop.shift(dq)
            self._relieved += step

    def blind(self, t: float, reason: str = 'no joint state', event: str = '') -> ArmCommand:
        """
        Return the command of a period without a usable joint state: no feedback possible.

        Latches the stop (``reason``). The gravity torque of the last accepted posture (with
        the law's estimates) for ``blind_hold`` from the first such period, then zero torque,
        for the drive to hold the arm (module docstring). Nothing known of the arm at all:
        zero. ``t`` [s]: the period's time on the samples' timeline.
        """
        event = self._latch(reason) or event
        if self._blind_since is None:
            self._blind_since = t
        q = self.last.q if self.last is not None else self._read_q
        if q is not None and t - self._blind_since < self.safety.blind_hold - 1e-9:
            tau = self._gravity_hold(q)
            why = f'{self.stop.reason}; no joint state: the gravity torque of the last posture'
        else:
            tau = self._zero.copy()
            self.blind_ended = True
            why = (f'{self.stop.reason}; no joint state: zero torque (the drive must hold the '
                   'arm)')
        self.layer.last_command = tuple(float(v) for v in tau)
        self.counters.stop_samples += 1
        return self._command(tau, 'stop', why, event)

    def step_joints(self, t: float, q, qd, reason: str) -> ArmCommand:
        """
        Return the command of a sample with joint states but no usable wrench.

        The wrench stopped, say, while the joint states go on: the stop latches (``reason``)
        and runs on the joints (a refused joint state goes :meth:`blind`).
        """
        q, qd = np.array(q, dtype=float), np.array(qd, dtype=float)
        if q.shape != (self.n,) or qd.shape != (self.n,) or not (
                np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            return self.blind(t, reason)
        m = self._joints_only(t, q, qd)
        if not self._joints_plausible(m):
            return self.blind(t, reason)
        self._read_q = q
        return self._stopping(m, self._latch(reason))

    def begin_end(self, reason: str) -> None:
        """
        Deactivation, a lifecycle error or exit: latch the stop (``reason``).

        The caller then commands the stop on the joint states that still come
        (:meth:`step_joints`, :meth:`blind`) for ``end_hold``, and last
        :meth:`end_command`.
        """
        self._latch(reason, fault=False)

    def end_command(self) -> np.ndarray:
        """
        Return the last command of an activation, per ``end_reaction``.

        Zero; or (``stop_then_gravity``) the gravity torque of the last posture accepted
        (zero if none is known).
        """
        if self.safety.end_reaction == 'stop_then_gravity':
            q = self.last.q if self.last is not None else self._read_q
            if q is not None:
                return self._gravity_hold(q)
        return self._zero.copy()

    def _joints_only(self, t: float, q: np.ndarray, qd: np.ndarray) -> Measurement:
        """Return a measurement of the joints with the last accepted force (or zero)."""
        force = self.last.force_xy if self.last is not None else (0.0, 0.0, 0.0)
        if self.last is not None and t <= self.last.t:
            t = self.last.t + self.T
        return Measurement(float(t), tuple(q.tolist()), tuple(qd.tolist()), force)

    def _joints_plausible(self, m: Measurement) -> bool:
        """Whether the joints of ``m`` follow the last accepted sample plausibly."""
        if self.last is None:
            return True
        try:
            self.guard.check_joint_jumps(m.t, m.q, m.qd, self.last)
        except RejectedInput:
            return False
        return True

    def _danger(self, m: Measurement, q: np.ndarray) -> tuple[str, float, np.ndarray]:
        """Return (why the state must not go on, '' if it may; r_f [m]; the tool tip [m])."""
        s = self.setup
        tip = s.model.forward(q)[0]
        r_f = s.task.plane_at(m.t).distance(tip)
        why = self.guard.danger(m, r_f)
        if why:
            return why, r_f, tip
        norm = math.hypot(*m.force_xy)
        if norm > self.ceiling:
            return (f'|F| = {norm:.4g} N exceeds the force ceiling {self.ceiling:.4g} N '
                    '(max_contact_force)'), r_f, tip
        return '', r_f, tip

    def _frozen(self, m: Measurement, reading, tip: np.ndarray) -> str:
        """Return why a sensor stream is frozen ('' if not): :mod:`.frozen`."""
        c = self.safety
        why = ''
        if c.frozen_wrench_samples > 0:
            reading = m.force_xy if reading is None else tuple(float(v) for v in reading)
            if c.frozen_zero_exempt and not any(v != 0.0 for v in reading):
                self.frozen_wrench.reset()   # a simulated exact sensor in free air
                run = 0
            else:
                run = self.frozen_wrench.update(reading)
            if run == 0 or self._frozen_from is None:
                self._frozen_from = tip
            travel = math.dist(tip.tolist(), self._frozen_from.tolist())
            if run >= c.frozen_wrench_samples and travel > c.frozen_travel:
                why = (f'the F/T reading has not changed for {run} samples while the tool '
                       f'moved {travel * 1e3:.2f} mm: a frozen sensor')
        if c.frozen_joint_samples > 0:
            run = self.frozen_joints.update(m.q + m.qd)
            if run >= c.frozen_joint_samples and not why and (
                    any(v != 0.0 for v in m.qd) or self._task_moves()):
                why = (f'the joint state has not changed for {run} samples while the '
                       'arm is to move: a frozen joint state')
        return why

    def _task_moves(self) -> bool:
        """Whether the task moves the tool now: an approach, a retract, a moving path."""
        phase = self.supervisor.phase
        if phase == 'approach':   # moving in once the settle has taken its tare
            return self.supervisor.tare is not None
        if phase == 'retract':
            return True
        return phase in ('contact', 'lost') and self._path_speed > 1e-4

    # ------------------------------------------------------------------ one sample
    def step(self, t: float, q, qd, force, reading=None, unfiltered=None) -> ArmCommand:
        """
        Return the command for the sample at time t [s].

        q [rad], qd [rad/s] (n,); ``force``: the measured contact force F (3,) [N] in the
        base frame, the tool's on the surface, as the law takes it; ``reading``: the force
        as the sensor reported it (its own frame, before the tare and the rotation), for the
        frozen-sensor check (default: ``force``); ``unfiltered``: F before a low-pass that
        ``force`` went through, for the guards (plausibility, the sensor's range, the force
        ceiling, the wrench check: a spike is judged as it came; default: ``force``).
        """
        law = self.setup.law
        q = np.array(q, dtype=float)
        qd = np.array(qd, dtype=float)
        force = np.array(force, dtype=float)
        raw = force if unfiltered is None else np.array(unfiltered, dtype=float)
        if q.shape != (self.n,) or qd.shape != (self.n,) or force.shape != (3,) or \
                raw.shape != (3,):
            return self._refused(f'input refused: expected {self.n} joint positions and '
                                 f'velocities and 3 forces, got {q.size}, {qd.size}, '
                                 f'{force.size}')
        m = Measurement(float(t), tuple(q.tolist()), tuple(qd.tolist()),
                        tuple(raw.tolist()))
        try:   # the joints first: without them nothing can be commanded
            self.guard.check_joints(m.q, m.qd)
            self._read_q = q
            if self.last is not None:
                self.guard.check_joint_jumps(m.t, m.q, m.qd, self.last)
        except RejectedInput as exc:
            return self._refused(f'input refused: {exc}', t=m.t)
        try:   # the force: a stop can go on from the joints alone
            self.guard.check_force(m.force_xy)
            if self.last is not None:
                self.guard.check_force_jump(m.t, m.force_xy, self.last)
        except RejectedInput as exc:
            return self._refused(f'input refused: {exc}', self._joints_only(m.t, q, qd))
        self._refused_run = 0
        if self.stop.active:
            return self._stopping(m, force_ok=True)
        danger, r_f, tip = self._danger(m, q)
        if danger and self.last is None:   # confirmed by a next sample, or refused
            suspect, self._suspect = self._suspect, m
            if not self.guard.follows(m, suspect):
                return self._refused(f'input refused: {danger}', t=m.t)
        self._suspect = None
        if danger:
            return self._start_stop(m, danger)
        normal = self.setup.task.plane_at(m.t).normal
        f_n = float(normal @ force)   # the law's
        # a property of the measurements: counted whatever the law does
        wrong = self.wrench.update(f_n if raw is force else float(normal @ raw), m.force_xy,
                                   r_f, m.t)
        if wrong:
            return self._start_stop(m, f'{wrong}: the wrench has the wrong sign or frame '
                                       f'(check {self.wrench_parameters})')
        frozen = self._frozen(m, reading, tip)
        if frozen:
            return self._start_stop(m, frozen)
        sup = self.supervisor
        if sup.phase == 'approach':
            if self._approach_from is None:
                self._approach_from = r_f
            travel = self._approach_from - r_f
            if travel > sup.config.approach_max_travel:
                return self._start_stop(m, f'the approach moved {travel * 1e3:.1f} mm in '
                                           'without contact (approach_max_travel '
                                           f'{sup.config.approach_max_travel * 1e3:g} mm): a '
                                           'dead sensor, or no surface where it should be')
        event = ''
        if sup.phase == 'approach':
            if sup.retract_requested:   # an approach called off: back out, then hold
                sup.start_retract(q, m.t)
                return self._supervised(m, q, qd, f_n, event='retract')
            detection, touched = sup.propose_contact(m.t, f_n)
            if not touched:   # judged against the free-air tare: arm_supervisor's 2.-4.
                return self._supervised(m, q, qd, f_n, detection)
            # first contact: the law starts here by (57), the task's time too
            self.origin = m.t
            sup.start_contact(m.t)
            self.contact.in_contact, self.contact.run = True, 0
            self._restart = self.state is not None
            fade = sup.config.handoff_fade
            self._handoff = (sup.handoff_torque.copy(), m.t, fade) if fade > 0.0 else None
            event = 'contact made: the law starts by (57)'
        elif sup.phase in ('retract', 'hold'):
            return self._supervised(m, q, qd, f_n)
        elif sup.retract_due(m.t):
            sup.start_retract(q, m.t)
            return self._supervised(m, q, qd, f_n, event='retract')
        proposal = self.contact.propose(f_n)
        freeze = not proposal[0] or f_n >= self.safety.contact_lost_force
        start = self.state
        # inputs missing for longer than the watchdog allows (lock-step has no watchdog):
        # the law's filters and integrators start afresh by (57), its estimates kept
        gap = self.last is not None and m.t - self.last.t > \
            (self.safety.input_timeout_samples + 0.5) * self.T
        restarted = start is None or proposal[2] == 'regained' or self._restart or gap
        try:
            if self.drill == 'law_exception':
                raise RuntimeError('a fault drill (fault_drill: law_exception)')
            if start is None:
                start = law.initial_state(m.t, q, qd, f_n, origin=self.origin)
            elif restarted:
                start = law.restart(start, m.t, q, qd, f_n, self.restart_desired)
            tau, new, diag = law.step(start, m.t, q, qd, f_n, freeze=freeze,
                                      dt=None if restarted else self.integration_step(m.t))
            tau_law = tau
            if self._handoff is not None:   # the approach's integral, fading into the law
                tau = tau + self._handoff_torque(m.t)
            if self.drill == 'torque':
                tau = 10.0 * np.asarray(self.limits.torque_limits)
        except SingularPosture as exc:
            return self._start_stop(m, str(exc))
        except Exception as exc:  # noqa: BLE001 - any failure of the law: the stop
            self.counters.output_faults += 1
            return self._start_stop(m, f'the law failed: {type(exc).__name__}: {exc}')
        fault = self.layer.fault(tau) or _not_finite(new)
        if fault:
            self.counters.output_faults += 1
            return self._start_stop(m, f"the law's output: {fault}")
        tau_sat, saturated = self.layer.saturate(tau, checked=True)
        if saturated and not freeze:   # the law's torque was not applied: anti-windup
            new = law.hold(start, new)
        self.contact.accept(proposal)
        self.counters.samples += 1
        if restarted and self.state is not None:
            self.counters.restarts += 1
        self.state = new
        self.last = m
        self._restart = False
        self.restart_desired = None
        if sup.contact_since is None:
            sup.contact_since = m.t
        sup.phase = 'contact' if proposal[0] else 'lost'
        if proposal[2]:
            event = f'contact {proposal[2]}'
        elif gap and start is not None:
            event = event or 'restart after a gap'
        r_pd = np.asarray(diag.r_pd[:2], dtype=float)   # how fast the task moves the tool
        if self._r_pd_last is not None and not restarted:
            self._path_speed = math.dist(r_pd.tolist(), self._r_pd_last.tolist()) / self.T
        self._r_pd_last = r_pd
        self._uncertified = (m.t, q, diag, restarted)   # for certify(), after the command
        return self._command(tau_sat, 'saturated' if saturated else 'ok', '', event, diag,
                             freeze or saturated, restarted, tau_law)

    def certify(self, cmd: ArmCommand) -> ArmCommand:
        """
        Return ``cmd`` with the online check of Theorem 1 of its sample.

        Called once the command is sent: the check does not change the torque, and a node
        keeps its work (a kinematics pass and small products) off the loop's critical path.
        A sample the law did not compute leaves the check as it was.
        """
        pending, self._uncertified = self._uncertified, None
        if pending is None or cmd.diag is None:
            return cmd
        t, q, diag, restarted = pending
        sample = self.certificate.update(t, q, diag, diag.V, restarted, True)
        if sample.exceeded:
            self.counters.certificate_exceeded += 1
        return cmd._replace(certificate=sample)

    def _handoff_torque(self, t: float) -> np.ndarray:
        """Return the approach's integral torque at t, faded by a minimum-jerk ramp to 0."""
        torque, t0, fade = self._handoff
        s = (t - t0) / fade
        if s >= 1.0:
            self._handoff = None
            return self._zero
        s = max(s, 0.0)
        return torque * (1.0 - s * s * s * (10.0 - 15.0 * s + 6.0 * s * s))

    def _supervised(self, m: Measurement, q: np.ndarray, qd: np.ndarray, f_n: float,
                    detection=None, event: str = '') -> ArmCommand:
        """Run an approach, retract or hold sample: the supervisor's loop, no law."""
        sup = self.supervisor
        beta = self.setup.gains.beta_hat0 if self.state is None else self.state.beta_hat
        try:
            tau, phase = sup.command(m.t, q, qd, f_n, beta, self.integration_step(m.t))
        except Exception as exc:  # noqa: BLE001 - any failure of the loop: the stop
            self.counters.output_faults += 1
            return self._start_stop(m, f'the {sup.phase} loop failed: '
                                       f'{type(exc).__name__}: {exc}')
        fault = self.layer.fault(tau)
        if fault:
            self.counters.output_faults += 1
            return self._start_stop(m, f"the {sup.phase} loop's output: {fault}")
        tau, clipped = self.layer.saturate(tau, checked=True)
        sup.commit(detection, integrate=not clipped)
        if phase == 'hold' and sup.phase == 'retract':
            event = 'holding off the surface'
        sup.phase = phase
        self.contact.in_contact = f_n < self.safety.contact_lost_force
        self.last = m
        self.counters.samples += 1
        return self._command(tau, 'saturated' if clipped else 'ok', '', event)


#: The numbers of a command's status on the internals (``status``).
STATUS_CODES = {'ok': 0.0, 'saturated': 1.0, 'safe': 2.0, 'stop': 3.0}


def arm_internal_names(n: int, p: int) -> list[str]:
    """
    Return the names of the arm law's internals, n joints and p estimated parameters.

    status (:data:`STATUS_CODES`), contact, frozen, phase (:data:`~arc_force_control.core.
    arm_supervisor.PHASE_CODES`), f_n, f_nd, f_nr, e_f, xi_f, r1..rn (the
    task coordinates: r_f, t1, t2, the orientation's three, [null]), r_pd1, r_pd2 and r_pr1,
    r_pr2 (desired and filtered, the tangential rows), theta_hat, mu_hat, V, h_z,
    tau_law1..n, beta_hat1..p, V_bound, V_slack, certificate_exceeded (the online check of
    Theorem 1: :mod:`~arc_force_control.core.law.weyl_bound`).
    """
    return (['status', 'contact', 'frozen', 'phase', 'f_n', 'f_nd', 'f_nr', 'e_f', 'xi_f']
            + [f'r{i + 1}' for i in range(n)]
            + ['r_pd1', 'r_pd2', 'r_pr1', 'r_pr2', 'theta_hat', 'mu_hat', 'V', 'h_z']
            + [f'tau_law{i + 1}' for i in range(n)] + [f'beta_hat{i + 1}' for i in range(p)]
            + ['V_bound', 'V_slack', 'certificate_exceeded'])


def arm_internals(cmd: ArmCommand, size: int) -> list[float]:
    """
    Return a command's internals in the order of :func:`arm_internal_names` (``size`` long).

    A sample the law did not compute (``cmd.diag`` None: refused, a fault, the stop) has its
    status, contact and frozen flags, and NaN for the rest.
    """
    d = cmd.diag
    head = [STATUS_CODES[cmd.status], float(cmd.contact), float(cmd.frozen),
            PHASE_CODES[cmd.phase]]
    if d is None:
        return head + [math.nan] * (size - len(head))
    return head + [d.f_n, d.f_nd, d.f_nr, d.e_f, d.xi_f, *d.r.tolist(),
                   *d.r_pd[:2].tolist(), *d.r_pr[:2].tolist(), d.theta_hat, d.mu_hat, d.V,
                   d.h_z, *cmd.tau_law.tolist(), *np.asarray(d.beta_hat, dtype=float).tolist(),
                   cmd.certificate.bound, cmd.certificate.margin,
                   float(cmd.certificate.exceeded)]
