"""
The law on a 6- or 7-joint arm as a managed (lifecycle) ROS node: ``arc_controller``.

* **configure**: the URDF from the ``robot_description`` parameter or, when it is empty,
  the latched ``robot_description`` topic (waited for up to ``description_timeout``); the
  arm from it (:func:`~arc_force_control.core.models.robot_description.load_description`: a missing
  frame or joint fails the transition with the reason); the law
  (:func:`~arc_force_control.core.law.urdf_setup.build_arm_law`) behind the arm's safety layer
  (:class:`~arc_force_control.core.safety.guard.ArmGuard`).
* **activate**: inputs are taken and torque sent; the law restarts by (57), its estimates
  kept, a latched stop released. **deactivate**, a lifecycle error and exit end with the
  stop for ``end_hold`` on the joint states that still come, then ``end_reaction``'s
  command (zero torque by default), acknowledged: the drive must then hold the arm (its own
  gravity compensation, or brakes); see :mod:`~arc_force_control.core.safety.guard`.

Topics (relative names; remap them to the driver's):

* ``joint_states`` (sensor_msgs/JointState) read by name: other joints (a gripper's) are
  ignored, a missing or repeated arm joint refuses the sample.
* ``ft_sensor/wrench`` (geometry_msgs/WrenchStamped) of the wrist F/T sensor in its own frame
  ``ft_frame``. The law takes the contact force F = s R_ft (f_ft - ``ft_tare``), rotated
  into the base frame, through a first-order low-pass of ``force_lowpass`` Hz (0: off);
  s = 1 for a wrench the robot side exerts on the tool side (``ft_sign: robot_on_tool``,
  the sim's), -1 for its reaction (``tool_on_robot``). A wrong sign or frame is caught by the
  safety layer's wrench check, which latches the stop. The
  sensor's torque is not used: the contact point is the tool frame's origin, from the URDF.
* ``effort_controller/commands`` (std_msgs/Float64MultiArray) out: one torque per arm joint in
  the URDF's order, stamped in its layout with the sample it answers (the SCARA node's
  convention; a forward command controller ignores the label). With ``drive_gravity: arm``
  (a drive that adds its own gravity compensation, as a UR's direct torque and a Franka's
  torque interface do) the URDF links' gravity g_0(q) at the last accepted joints is taken
  off: the drive adds its own instead, the payload's part stays the law's.
* ``~/internals`` (sensor_msgs/JointState): the law's internals by name
  (:func:`~arc_force_control.core.safety.guard.arm_internal_names`), one per sample answered
  (NaN where the law did not compute it: its status says why).
* ``/diagnostics``: the state and every counter, on each event and every 250 samples.
* ``~/reference/force`` (WrenchStamped in frame ``surface``): ``wrench.force.z`` is the new
  f_nd [N], negative while pushing. ``~/reference/path`` (nav_msgs/Path in frame ``surface``:
  x = t1, y = t2, z = the outer normal, its origin the plane's point): a path on the surface
  followed at ``reference_path_speed`` while f_nd holds; the poses' orientations are ignored
  (the tool's is held). Both are checked and taken bumplessly, or refused with the reason
  (:mod:`~arc_force_control.core.law.urdf_references`); a path's inverse-kinematics check goes
  ``reference_path_check_points`` points after each sample's command, so the loop never
  waits for it. References are taken while the law runs (in contact, not stopped); others
  are refused, and none sent before an activation is taken after it.
* ``~/tare`` (std_srvs/Trigger): average the next ``tare_samples`` wrenches into ``ft_tare``;
  refused while the law is active in contact.
* **approach, contact, retract** (:mod:`~arc_force_control.core.safety.supervisor`): with
  ``start_phase: approach`` the tool starts off the surface and a velocity loop moves it in
  at an impact-limited speed until first contact, where the law starts by (57);
  ``~/retract`` (or ``task_duration``) moves it out and holds it ``retract_gap`` beyond where
  the force was released. The phase is on /diagnostics and in the internals.

Timing (``timing``): ``lock_step`` computes once per sample, a joint state and a wrench whose
stamps pair within ``pair_tolerance``; a sample seen again (the sim retransmits one whose
reply is late) gets the same answer. ``realtime`` computes on each arrival, pairing within
``max_stamp_skew``, with a watchdog: past ``input_timeout_samples`` periods without a sample
the stop latches and, without joint states, the blind fallback goes out (the last posture's
gravity for ``blind_hold``, then zero, and ``drive_stop_service`` is asked to stop the arm);
joint states that come without a wrench that pairs for as long latch the stop, which runs on
them. ``lock_step`` has no watchdog (a simulation waits for each command): on a real arm run
``realtime``. The task's time is the sample stamps' time since the first sample computed.
"""

from __future__ import annotations

import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Path
import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from . import conversions as cv
from . import runtime
from .lifecycle import EffortLifecycleNode, ERROR, OK, WARN
from .parameters import ParameterBridge
from .robot_description import DESCRIPTION_TOPIC, DescriptionTimeout, wait_for_robot_description
from .runtime import input_qos, make_executor, peak_rss_mb, QOS
from ..cdr import JointStateDecoder, WrenchRecord
from ..core.config.params import ApproachConfig, ConfigError, SafetyConfig, specs
from ..core.config.urdf_params import (ArmConfig, ArmControllerConfig, ArmControllerNodeConfig,
                                       ArmDrillConfig, CONTROLLER_NODE)
from ..core.law.urdf_references import ArmReferences, ArmTaskConfig, ReferenceRefused
from ..core.law.urdf_setup import build_arm_law
from ..core.models.robot_description import load_description
from ..core.safety.guard import arm_internal_names, arm_internals, ArmGuard, unchecked_joints
from ..core.sensing.lag import FirstOrderLag

__all__ = ['ArmControllerNode', 'main', 'ARM_CONTROLLER_SECTIONS', 'REFERENCE_FRAME',
           'JointSelector']

#: The arm controller's parameter sections; the references', the approach's and the fault
#: drill's are live (the first LIVE_FROM are read-only while the node runs).
ARM_CONTROLLER_SECTIONS = (ArmConfig, ArmControllerConfig, SafetyConfig,
                           ArmControllerNodeConfig, ArmTaskConfig, ApproachConfig,
                           ArmDrillConfig)
LIVE_FROM = 4
#: The frame of the references: the plane's (x = t1, y = t2, z = the outer normal).
REFERENCE_FRAME = 'surface'
#: /diagnostics carries the counters every this many samples.
STATUS_EVERY = 250
#: [rad] a tare taken with the sensor turned further than this from home is warned about.
TARE_TILT = math.radians(2.0)


class ArmControllerNode(EffortLifecycleNode):
    """The guarded vector law on a URDF arm; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(CONTROLLER_NODE, **kwargs)
        read_only = [name for cls in ARM_CONTROLLER_SECTIONS[:LIVE_FROM] for name in specs(cls)]
        self.params = ParameterBridge(self, ARM_CONTROLLER_SECTIONS, read_only,
                                      self._on_change)
        self.node_config = self.params.get(ArmControllerNodeConfig)
        self.guard: ArmGuard | None = None
        self.refs: ArmReferences | None = None
        self.pub_cmd = self.pub_internals = self.pub_status = None
        self._subs, self._task_services = [], []
        self.samples = 0           # samples answered (a refused one too)
        self._internals_due = 0    # samples since the last ~/internals, mod internals_every
        self.computed = 0          # samples the law computed
        self.rejected = 0          # samples refused here (frame, joints, values)
        self.unpaired = 0          # real time: a joint state and a wrench too far apart
        self.stale_count = 0       # real time: safe commands for stale inputs
        self.recoveries = 0        # real time: watchdog trips the inputs came back from
        self.references_taken = self.references_refused = 0
        self.collector = runtime.RealtimeGC()
        self.arrivals = None
        self.compute_s = 0.0
        self.phases = runtime.Phases()   # the loop's time per sample, by phase
        self.origin_ns = None      # the stamp of task time 0: the first sample computed
        self.last_stamp = None
        self.last_cmd = None
        self.get_logger().info(f'mode {self.params.get(ArmControllerConfig).mode}, timing '
                               f'{self.node_config.timing}, the arm from robot_description')

    # ------------------------------------------------------------------ lifecycle
    def on_configure(self, state) -> TransitionCallbackReturn:
        """Take the URDF, build the arm, the law and its safety layer; create the topics."""
        arm, law = self.params.get(ArmConfig), self.params.get(ArmControllerConfig)
        c = self.params.get(ArmControllerNodeConfig)
        try:
            urdf, source = self._description()
            description = load_description(urdf, arm)
            setup = build_arm_law(arm, law, urdf)
            if c.drive_gravity == 'arm' and arm.unknown != 'payload':
                raise ConfigError("drive_gravity = arm needs unknown = payload: the law's "
                                  "gravity of the arm's links is then the URDF's, known")
            if c.force_lowpass >= 0.5 / law.sample_period:
                raise ConfigError(f'force_lowpass = {c.force_lowpass:g} Hz is not below the '
                                  f'Nyquist frequency {0.5 / law.sample_period:g} Hz of the '
                                  'sample period')
        except (ConfigError, DescriptionTimeout, ValueError) as exc:
            self.get_logger().error(f'configure failed: {exc}')
            return TransitionCallbackReturn.FAILURE
        try:   # the limits from the URDF (a wrong armature_min length, say)
            guard = ArmGuard(setup, self.params.get(SafetyConfig), law.sample_period,
                             abs(law.f_nd_offset) + abs(law.f_nd_amplitude),
                             (arm.payload_mass_min, arm.payload_mass_max,
                              arm.payload_inertia_max), law.delta_e,
                             self.params.get(ApproachConfig),
                             sensing_delay=(1.0 / (2.0 * math.pi * c.force_lowpass)
                                            if c.force_lowpass > 0.0 else 0.0),
                             certificate_window=law.certificate_window,
                             armature=arm.armature_min)
        except ValueError as exc:
            self.get_logger().error(f'configure failed: {exc}')
            return TransitionCallbackReturn.FAILURE
        self.node_config = c
        self.setup, self.tool = setup, description.tool
        self.ft_frame = arm.ft_frame
        self.joints = list(setup.model.joint_names)
        self._select_joints = JointSelector(self.joints)
        self.guard = guard
        self.guard.drill = self.params.get(ArmDrillConfig).fault_drill
        self.refs = ArmReferences(self.guard, self.params.get(ArmTaskConfig))
        self.period_ns = int(round(law.sample_period * 1e9))
        self.arrivals = runtime.PeriodMeter(self.period_ns)
        self.tolerance_ns = int(round(1e9 * (c.pair_tolerance if c.timing == 'lock_step'
                                             else self.guard.safety.max_stamp_skew)))
        self._tare = np.array(c.ft_tare, dtype=float)
        self._zero = np.zeros(len(self.joints))
        self._q_read = None    # the newest joints parsed (drive_gravity's fallback)
        self._sign = 1.0 if c.ft_sign == 'robot_on_tool' else -1.0
        self._taring: list | None = None
        self._lag = (FirstOrderLag(c.force_lowpass, law.sample_period)
                     if c.force_lowpass > 0.0 else None)
        self._lagged = None
        self._pending: list = []    # (kind, value) references to take, in order
        self._checks: list = []     # paths being checked, a few points after each sample
        self.command = cv.EffortCommand(len(self.joints))
        self._js_decoder = JointStateDecoder()
        self.internals = cv.InternalsMessage(arm_internal_names(len(self.joints),
                                                                setup.params.size))
        self.pub_cmd = self.create_publisher(Float64MultiArray, 'effort_controller/commands',
                                             QOS)
        self.pub_internals = self.create_publisher(JointState, '~/internals', QOS)
        self.pub_status = self.create_publisher(DiagnosticArray, '/diagnostics', QOS)
        qos = input_qos(c.input_qos)
        ref_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._subs = [
            # raw: the CDR bytes, decoded here (rclpy's message objects cost more)
            self.create_subscription(JointState, 'joint_states', self._on_joint_state_data, qos,
                                     raw=True),
            self.create_subscription(WrenchStamped, 'ft_sensor/wrench', self._on_wrench_data,
                                     qos, raw=True),
            self.create_subscription(WrenchStamped, '~/reference/force', self._on_force_ref,
                                     ref_qos),
            self.create_subscription(Path, '~/reference/path', self._on_path_ref, ref_qos)]
        self._drive_stop = (self.create_client(Trigger, c.drive_stop_service)
                            if c.drive_stop_service else None)
        self._drive_stopped = False
        self._task_services = [self.create_service(Trigger, '~/tare', self._on_tare),
                               self.create_service(Trigger, '~/retract', self._on_retract)]
        self._reset_inputs()
        self.get_logger().info(f'configured: {len(self.joints)} joints {self.joints}, the URDF '
                               f'from {source}')
        unchecked = unchecked_joints(self.guard.limits, law.sample_period)
        if unchecked:
            self.get_logger().warning(
                'velocity-jump check: ' + ', '.join(self.joints[i] for i in unchecked)
                + ' may reach any velocity within its limit in one sample by the URDF and '
                'armature_min: a jump there cannot be told from motion, not checked')
        if c.drive_gravity == 'none' and not c.drive_stop_service:
            self.get_logger().warning(
                'drive_gravity: none and no drive_stop_service: where the controller cannot '
                'hold the arm (no joint states), it ends with zero torque, which lets an arm '
                'without brakes fall (docs/real_arm.md, what the arm must offer)')
        return TransitionCallbackReturn.SUCCESS

    def _reset_inputs(self) -> None:
        """Forget the last inputs, the sample answered and the low-pass's memory."""
        self._js = self._w = None      # (stamp_ns, message)
        self._answered = None          # (stamp, torque sent) of the last sample answered
        self._used_w = None            # the stamp of the wrench last computed on
        self._lagged = None
        self.last_arrival = None
        self._w_arrival = None         # monotonic ns of the newest wrench (real time)
        self._w_paired = None          # monotonic ns of the last wrench computed on
        self._first_js = None          # monotonic ns of the first joint state (real time)
        self._js_arrival = None
        self._since = time.monotonic_ns()   # the inputs are awaited from here
        self._silent_reported = False

    def _description(self) -> tuple[str, str]:
        """Return the URDF and where it came from: the parameter, else the latched topic."""
        c = self.params.get(ArmControllerNodeConfig)
        if c.robot_description.strip():
            return c.robot_description, 'the robot_description parameter'
        # this node's executor is running this callback: wait on a helper node of our own
        # (this node's services wait). The helper takes none of the command line's arguments
        # (not this node's name, nor its parameters): it subscribes the name this node
        # resolves, its namespace and every remap (-r robot_description:=...) applied
        topic = self.resolve_topic_name(DESCRIPTION_TOPIC)
        helper = rclpy.create_node(f'{self.get_name()}_description',
                                   namespace=self.get_namespace(), context=self.context,
                                   use_global_arguments=False, start_parameter_services=False)
        try:
            return wait_for_robot_description(helper, '', topic,
                                              timeout=c.description_timeout)
        finally:
            helper.destroy_node()

    def on_activate(self, state) -> TransitionCallbackReturn:
        """Take inputs and send torque from now on (the law restarts by (57))."""
        self._reset_inputs()
        self._drive_stopped = False
        self._internals_due = 0   # samples since the last ~/internals, mod internals_every
        self.guard.activate()   # the stop released, the law restarted by (57), loops reset
        self._pending, self._checks = [], []   # references sent before are not taken
        if self._taring is not None:   # the law may press from now on: not free air
            self._taring = None
            self._tare_end_timer()
            text = 'tare abandoned: activated before it was done (tare in free air, inactive)'
            self.get_logger().warning(text)
            self._status(WARN, text)
        self.active = True
        self.get_logger().info('active: sending torque')
        self._status(OK, 'active')
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        """End with the stop and the end command (``end_reaction``), then ignore inputs."""
        self.go_safe('deactivated')
        self.active = False
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        """Destroy the topics and the law."""
        self._destroy_topics()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state) -> TransitionCallbackReturn:
        """End as on deactivation after a transition raised, then destroy the topics."""
        self.go_safe('lifecycle error')
        self.active = False
        self._destroy_topics()
        return TransitionCallbackReturn.SUCCESS

    def _destroy_topics(self) -> None:
        for sub in self._subs:
            self.destroy_subscription(sub)
        for srv in self._task_services:
            self.destroy_service(srv)
        self._subs, self._task_services = [], []
        for name in ('pub_cmd', 'pub_internals', 'pub_status'):
            pub = getattr(self, name)
            if pub is not None:
                self.destroy_publisher(pub)
                setattr(self, name, None)
        self.guard = self.refs = None

    def go_safe(self, why: str) -> None:
        """End the activation: the stop for ``end_hold``, then the end command (the base's)."""
        self.end_activation(why)

    def _end_guard(self):
        return self.guard

    def _end_joints(self, msg):
        return self._select_joints(msg)

    # ------------------------------------------------------------------ parameters
    def _on_change(self, configs: dict) -> None:
        drill = configs.get(ArmDrillConfig)
        if drill is not None and self.guard is not None:
            self.guard.drill = drill.fault_drill
            self.get_logger().warning(f'fault drill: {drill.fault_drill}')
        task = configs.get(ArmTaskConfig)
        if task is not None and self.refs is not None:
            self.refs.config = task
            self.get_logger().info('reference parameters changed')
        approach = configs.get(ApproachConfig)
        if approach is not None and self.guard is not None:
            self.guard.supervisor.reconfigure(approach)
            self.guard.set_largest_force(self.guard._largest)   # max_impact_force's floor
            self.get_logger().info('approach parameters changed')

    # ------------------------------------------------------------------ services, references
    def _on_tare(self, request, response):
        """
        ~/tare: average the next tare_samples usable wrenches into ft_tare, within tare_timeout.

        Usable: in ft_frame, or in a frame the URDF fixes to it (rotated into ft_frame), all
        finite. The answer comes at once; the tare's end (done, or failed with the reason: a
        wrench in another frame, too few within tare_timeout) on the log and /diagnostics.
        Refused while a wrench may carry contact force, and when the newest wrench the loop
        took is in a frame it refuses.
        """
        c = self.node_config
        if self.guard is None:
            response.success, response.message = False, 'not configured'
        elif self.active and self.guard.supervisor.phase != 'hold':
            response.success = False
            response.message = ('refused: active and not holding off the surface (phase '
                                f'{self.guard.supervisor.phase}), the wrench may carry contact '
                                'force; tare in free air: inactive, or in the hold after a '
                                'retract')
        else:
            try:
                if self.active and self._w is not None:
                    self._wrench_rotation(self._w[1])
            except cv.InputError as exc:
                response.success, response.message = False, f'refused: {exc}'
                return response
            self._tare_begin()
            response.success = True
            response.message = (
                f'averaging the next {c.tare_samples} wrenches into ft_tare (reported on '
                f'/diagnostics), in {self.ft_frame!r} or a frame the URDF fixes to it; it ends '
                f'within tare_timeout = {c.tare_timeout:g} s, done or failed with the reason')
        return response

    def _tare_begin(self) -> None:
        """Start a tare (a running one starts over), with its deadline tare_timeout away."""
        self._tare_end_timer()
        self._taring = []
        self._tare_js = None
        self._tare_seen = self._tare_skipped = 0
        self._tare_frames = set()
        self._tare_timer = self.create_timer(self.node_config.tare_timeout, self._tare_expired,
                                             clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _tare_end_timer(self) -> None:
        timer = getattr(self, '_tare_timer', None)
        if timer is not None:
            self.destroy_timer(timer)
        self._tare_timer = None

    def _tare_expired(self) -> None:
        """tare_timeout passed: the tare fails, saying what came and where it looked."""
        if self._taring is None:
            self._tare_end_timer()
            return
        c = self.node_config
        topic = self.resolve_topic_name('ft_sensor/wrench')
        if self._tare_seen == 0:
            got = (f'no wrench came on {topic} ({self.count_publishers(topic)} publisher(s)) '
                   f'within tare_timeout = {c.tare_timeout:g} s')
        else:
            got = (f'{len(self._taring)} of {c.tare_samples} usable wrenches came on {topic} '
                   f'within tare_timeout = {c.tare_timeout:g} s ({self._tare_skipped} with a '
                   'force that is not finite)')
        self._tare_failed(got)

    def _tare_failed(self, why: str) -> None:
        self._taring = None
        self._tare_end_timer()
        text = f'tare failed: {why}; ft_tare unchanged'
        self.get_logger().error(text)
        self._status(ERROR, text)

    def _on_retract(self, request, response):
        """~/retract: leave the surface by retract_gap and hold there."""
        g = self.guard
        if g is None or not self.active:
            response.success, response.message = False, 'not active'
        elif g.stop.active:
            response.success, response.message = False, f'stopped: {g.stop.reason}'
        elif g.supervisor.phase not in ('contact', 'lost', 'approach'):
            response.success = False
            response.message = f'nothing to retract from (phase {g.supervisor.phase})'
        else:
            g.supervisor.retract_requested = True
            response.success = True
            response.message = (f'retracting {g.supervisor.config.retract_gap:g} m beyond where '
                                'the force is released')
        return response

    def _tare_sample(self, msg) -> None:
        """Take a wrench while taring (in ft_frame), skip it (not finite), or fail the tare."""
        self._tare_seen += 1
        try:
            rotation = self._wrench_rotation(msg)
        except cv.InputError as exc:   # the driver's frame will not change: say it now
            self._tare_failed(str(exc))
            return
        value = np.array(wrench_force(msg), dtype=float)
        if not np.all(np.isfinite(value)):
            self._tare_skipped += 1
            return
        if rotation is not None:
            value = rotation @ value
            self._tare_frames.add(msg.header.frame_id)
        self._taring.append(value)
        if len(self._taring) >= self.node_config.tare_samples:
            self._tare = np.mean(np.array(self._taring), axis=0)
            self._taring = None
            self._tare_end_timer()
            text = 'tare done: ft_tare = ({:.4g}, {:.4g}, {:.4g}) N'.format(*self._tare)
            if self._tare_frames:
                text += (f' (wrenches in {", ".join(sorted(self._tare_frames))} turned into '
                         f'{self.ft_frame!r} by the URDF)')
            tilt = self._tare_tilt()
            if tilt is None or tilt <= TARE_TILT:
                self.get_logger().info(text)
                self._status(OK, text)
            else:   # the tool side's weight lies otherwise in the sensor at the task's
                text += (f'; taken {math.degrees(tilt):.1f} deg from the orientation at home, '
                         "which the law holds: the tool side's weight m g reads up to m g "
                         f'{2.0 * math.sin(tilt / 2.0):.2f} differently in contact; tare at home')
                self.get_logger().warning(text)
                self._status(WARN, text)

    def _tare_tilt(self) -> float | None:
        """Return the sensor's rotation [rad] between the tare's posture and home (or None)."""
        msg = getattr(self, '_tare_js', None)
        if msg is None:
            return None
        try:
            q, _ = self._select_joints(msg)
        except cv.InputError:
            return None
        r = self.tool.sensor_rotation(self.setup.home).T @ self.tool.sensor_rotation(q)
        return float(np.arccos(np.clip(0.5 * (np.trace(r) - 1.0), -1.0, 1.0)))

    def _wrench_rotation(self, msg):
        """
        Return the rotation that takes a wrench's force into ft_frame (None: it is in it).

        The one frame rule of the samples and the tare: ft_frame as it is, a frame the URDF
        fixes to it turned by the constant rotation between them (the force only: the law
        uses no moment), any other frame refused with the reason (InputError).
        """
        frame = msg.header.frame_id
        try:
            return self.tool.frame_rotation(frame)
        except ValueError as exc:
            raise cv.InputError(f"the wrench is in frame {frame!r}, not the F/T sensor's "
                                f'{self.ft_frame!r} (ft_frame), and {exc}') from None

    def _ft_force(self, msg) -> np.ndarray:
        """Return a sample's force in ft_frame; InputError for a refused frame or a NaN."""
        rotation = self._wrench_rotation(msg)
        f_ft = np.array(wrench_force(msg), dtype=float)
        if not np.all(np.isfinite(f_ft)):
            raise cv.InputError('a wrench force component is not finite')
        return f_ft if rotation is None else rotation @ f_ft

    def _refuse_reference(self, text: str) -> None:
        self.references_refused += 1
        self.get_logger().warning(f'reference refused: {text}')
        self._status(WARN, f'reference refused: {text}; the last valid one is kept')

    def _on_force_ref(self, msg: WrenchStamped) -> None:
        if msg.header.frame_id != REFERENCE_FRAME:
            self._refuse_reference(f"force reference in frame '{msg.header.frame_id}', not "
                                   f"'{REFERENCE_FRAME}'")
            return
        if self._refuse_unless_running():
            return
        self._pending.append(('force', float(msg.wrench.force.z)))

    def _on_path_ref(self, msg: Path) -> None:
        frames = {msg.header.frame_id} | {p.header.frame_id for p in msg.poses} - {''}
        if frames != {REFERENCE_FRAME}:
            self._refuse_reference(f"path in frame(s) {sorted(frames)}, not '{REFERENCE_FRAME}'")
            return
        if self._refuse_unless_running():
            return
        points = np.array([(p.pose.position.x, p.pose.position.y, p.pose.position.z)
                           for p in msg.poses], dtype=float).reshape(-1, 3)
        t = (self.last_stamp - self.origin_ns) * 1e-9
        q = self.guard.last.q if self.guard.last is not None else self.setup.home
        try:
            self._checks.append(self.refs.begin_path_check(points, t, np.array(q)))
        except ReferenceRefused as exc:
            self._refuse_reference(str(exc))

    def _refuse_unless_running(self) -> bool:
        """Refuse a reference (True) unless the law runs: active, in contact, not stopped."""
        g = self.guard
        if not self.active or g is None or g.state is None or self.last_stamp is None:
            why = 'the law is not running (inactive, or before its first sample)'
        elif g.stop.active:
            why = f'the arm is stopped ({g.stop.reason})'
        elif g.supervisor.phase not in ('contact', 'lost'):
            why = f'the law is not running: phase {g.supervisor.phase}'
        else:
            return False
        self._refuse_reference(why)
        return True

    def _advance_checks(self) -> None:
        """After a sample's command: a few more points of the oldest path being checked."""
        check = self._checks[0]
        if check.advance(self.refs.config.reference_path_check_points):
            self._checks.pop(0)
            if check.refusal is not None:
                self._refuse_reference(str(check.refusal))
            else:
                self._pending.append(('path', check.points))

    def _apply_references(self, t: float) -> None:
        """Hand the waiting references to the law at task time t (in the loop's thread)."""
        pending, self._pending = self._pending, []
        for kind, value in pending:   # in the order they came (a path once it is checked)
            try:
                if kind == 'force':
                    text = self.refs.follow_force(value, t)
                else:
                    text = self.refs.follow_path(value, t)
            except ReferenceRefused as exc:
                self._refuse_reference(str(exc))
                continue
            except Exception as exc:  # noqa: BLE001 - a failed check refuses, the loop goes on
                self._refuse_reference(f'the check failed: {type(exc).__name__}: {exc}')
                continue
            self.references_taken += 1
            self.get_logger().info(text)
            self._status(OK, text)

    # ------------------------------------------------------------------ samples
    def _on_joint_state(self, msg) -> None:
        if self._taring is not None:   # the posture the tare is taken at
            self._tare_js = msg
        if not self.active:
            return
        stamp = cv.stamp_to_ns(msg.header.stamp)
        answered = self._answered
        if answered is not None and stamp == answered[0]:
            if self.node_config.timing == 'lock_step':   # a retransmitted sample: the same
                self.pub_cmd.publish(cv.make_effort_command(answered[1], stamp))   # answer
            return
        if self._js is None or stamp != self._js[0]:   # a new stamp: the robot is heard from
            self._js_arrival = time.monotonic_ns()     # (its contents: the guard judges them)
        self._js = (stamp, msg)
        self._pair()

    def _on_wrench(self, msg) -> None:
        if self._taring is not None:
            self._tare_sample(msg)
        if self.active:
            self._w = (cv.stamp_to_ns(msg.header.stamp), msg)
            self._w_arrival = time.monotonic_ns()
            self._pair()

    def _pair(self) -> None:
        """Answer the sample once a joint state and a wrench that pair are in."""
        js, w = self._js, self._w
        if js is None:
            return
        stamp = js[0]
        if self._answered is not None and stamp == self._answered[0]:
            return
        pairs = w is not None and w[0] != self._used_w and abs(stamp - w[0]) <= self.tolerance_ns
        if self.node_config.timing == 'realtime' and not pairs and self._wrench_lost():
            self._arrived()   # joint states: the stop has feedback
            self._compute_joints(stamp, js[1])
            return
        if w is None:
            return
        if abs(stamp - w[0]) > self.tolerance_ns:
            if self.node_config.timing == 'realtime' and w[0] != self._used_w:
                self.unpaired += 1   # the newer half waits for its partner
            return
        if self.node_config.timing == 'realtime':
            if w[0] == self._used_w:
                return
            self._arrived()
        self._compute(stamp, js[1], w[1])
        self._used_w = w[0]
        self._w_paired = time.monotonic_ns()
        self.collector.idle()

    def _no_sample_yet(self) -> None:
        """Say once when no sample came for the input timeout after the activation."""
        timeout = self.guard.safety.input_timeout_samples * self.period_ns
        if self._silent_reported or time.monotonic_ns() - self._since <= timeout:
            return
        self._silent_reported = True
        text = (f'no joint state and wrench since the activation ({timeout * 1e-6:g} ms): '
                'nothing is sent until one comes (nothing is known of the arm)')
        self.get_logger().error(text)
        self._status(ERROR, text)

    def _restart_after_gap(self) -> tuple[str, str]:
        # the stop latched when the inputs stopped: it goes on from the joints that came
        self.guard.request_restart()
        return ('watchdog: inputs are back; the stop goes on from them',
                'inputs are back; the stop goes on from them')

    def _watchdog_layer(self):
        return self.guard.layer

    def _send_safe(self, stamp: int) -> None:
        # no joint state for the timeout: no feedback, the blind fallback (it latches the
        # stop); it answers no sample: the next real one may carry that stamp
        g = self.guard
        timeout = g.safety.input_timeout_samples
        cmd = g.blind((stamp - (self.origin_ns if self.origin_ns is not None else stamp)) * 1e-9,
                      f'watchdog: no joint state and wrench for {timeout} samples '
                      f'({timeout * self.period_ns * 1e-6:g} ms)')
        self._send(stamp, cmd.tau, answer=False)
        self._drive_stop_if_blind()
        self._report(stamp, cmd)
        return True

    def _send(self, stamp: int | None, tau, answer: bool = True) -> None:
        """
        Publish a sample's torque (less the links' gravity when the drive adds it).

        ``stamp`` None: unstamped, it answers no sample (the end command).
        """
        tau = np.asarray(self._finite_torque(tau), dtype=float)
        if self.node_config.drive_gravity == 'arm' and np.any(tau != 0.0):
            # the drive adds g_0 itself (a zero command stays zero: the drive's own hold),
            # at the last accepted joints, else the newest ones read
            last = self.guard.last
            q = np.array(last.q) if last is not None else self._q_read
            if q is None:
                tau = np.zeros_like(tau)
            else:
                tau = tau - self.setup.dynamics.regressor(q, self._zero, self._zero,
                                                          self._zero)[1]
        if stamp is None:
            self.pub_cmd.publish(cv.make_effort_command(tuple(float(v) for v in tau)))
            return
        msg = self.command.fill(tau, stamp)
        self.pub_cmd.publish(msg)
        self.last_stamp, self.last_cmd = stamp, msg
        if answer:   # the torque: the message is refilled next sample
            self._answered = (stamp, tuple(float(v) for v in tau))

    def _drive_stop_if_blind(self) -> None:
        """Once the blind fallback sends zero, ask the driver to stop the arm (if it can)."""
        if self._drive_stop is None or self._drive_stopped or not self.guard.blind_ended:
            return
        self._drive_stopped = True
        name = self.node_config.drive_stop_service
        if not self._drive_stop.service_is_ready():
            text = f'no feedback and zero torque: {name} is not available to stop the arm'
            self.get_logger().error(text)
            self._status(ERROR, text)
            return
        future = self._drive_stop.call_async(Trigger.Request())

        def answered(done) -> None:
            result = done.result()
            text = (f'no feedback and zero torque: {name} asked to stop the arm: '
                    + ('done' if result is not None and result.success else 'refused')
                    + (f' ({result.message})' if result is not None and result.message
                       else ''))
            self.get_logger().warning(text)
            self._status(WARN, text)
        future.add_done_callback(answered)

    def _compute_joints(self, stamp: int, js) -> None:
        """Answer a joint state that came without a wrench for the timeout: the stop."""
        g = self.guard
        if self.origin_ns is None:
            self.origin_ns = stamp
        t = (stamp - self.origin_ns) * 1e-9
        reason = self._silent_reason()
        try:
            q, qd = self._select_joints(js)
            cmd = g.step_joints(t, q, qd, reason)
        except cv.InputError as exc:
            self.rejected += 1
            cmd = g.blind(t, f'{reason}; the joint state refused: {exc}')
        self.samples += 1
        self._send(stamp, cmd.tau)
        self._report(stamp, cmd)

    def _compute(self, stamp: int, js, w) -> None:
        clock = time.perf_counter
        start = clock()
        self.phases.start()
        g = self.guard
        if self.origin_ns is None:
            self.origin_ns = stamp
        t = (stamp - self.origin_ns) * 1e-9
        refused_before = g.counters.rejected_inputs
        lagged = self._lagged
        q = qd = None
        try:
            q, qd = self._select_joints(js)
            self._q_read = q
            f_ft = self._ft_force(w)
        except cv.InputError as exc:
            self.rejected += 1
            self.get_logger().warning(f'sample refused: {exc}', throttle_duration_sec=1.0)
            cmd = g.refuse(str(exc), t, q, qd)   # counted; a run of them latches the stop
        else:
            force = self.tool.sensor_rotation(q) @ (self._sign * (f_ft - self._tare))
            if self._lag is not None:   # the first sample: the filter has settled
                x = tuple(force.tolist())
                y = x if lagged is None else self._lag.step(lagged[0], lagged[1], x)
                lagged = (y, x)
                force = np.array(y)
            if self._pending and g.state is not None:
                self._apply_references(t)
            cmd = g.step(t, q, qd, force, f_ft)
            if g.counters.rejected_inputs == refused_before:
                self._lagged = lagged   # the low-pass advances on accepted samples only
        self.samples += 1
        computed = clock()
        self._send(stamp, cmd.tau)
        sent = clock()
        self._drive_stop_if_blind()   # refused joint states: the blind fallback's end
        cmd = g.certify(cmd)   # after the command went out: it changes no torque
        certified = clock()
        if cmd.diag is not None:
            self.computed += 1
        if self._internals_due == 0:   # the first sample of an activation, then every N-th
            self.pub_internals.publish(self.internals.fill(
                arm_internals(cmd, len(self.internals.names)), stamp))
        self._internals_due = (self._internals_due + 1) % self.node_config.internals_every
        self._report(stamp, cmd)
        if self._checks:   # after the command went out: the loop does not wait for it
            self._advance_checks()
        end = clock()
        phases = self.phases
        phases.add('compute', computed - start)
        phases.add('send', sent - computed)
        phases.add('certificate', certified - sent)
        phases.add('internals', end - certified)
        self.compute_s += end - start

    def _report(self, stamp: int, cmd) -> None:
        """Log and publish on /diagnostics what a sample changed."""
        if cmd.event:
            level = ERROR if cmd.status == 'stop' else WARN
            text = f't = {(stamp - self.origin_ns) * 1e-9:.3f} s: {cmd.event}'
            runtime.log_at(self.get_logger(), 'error' if level == ERROR else 'warning', text)
            self._status(level, text)
        elif cmd.certificate.exceeded and self.guard.counters.certificate_exceeded in (1, 250):
            text = ('the bound (63) of Theorem 1 is exceeded: an assumption no longer holds '
                    '(disturbance above disturbance_bound, parameters outside their sets, '
                    'surface faster than delta_e); the tracking guarantee is void')
            self.get_logger().warning(text)
            self._status(WARN, text)
        elif cmd.status == 'safe':
            self.get_logger().warning(f'safe command sent: {cmd.reason}',
                                      throttle_duration_sec=1.0)
            if self.guard.counters.rejected_inputs % STATUS_EVERY == 1:
                self._status(ERROR, f'{cmd.reason}; safe command sent')
        elif self.samples % STATUS_EVERY == 0:
            if cmd.status == 'stop':
                self._status(ERROR, f'stopped: {cmd.reason}')
            else:
                self._status(WARN if cmd.status == 'saturated' or cmd.phase == 'lost' else OK,
                             'torque saturated' if cmd.status == 'saturated' else
                             f'running: {cmd.phase}')

    def counters(self) -> dict:
        """Every counter of the node and its safety layer."""
        values = {'samples': self.samples, 'computed': self.computed,
                  'inputs_rejected': self.rejected, 'unpaired_inputs': self.unpaired,
                  'references_taken': self.references_taken,
                  'references_refused': self.references_refused}
        g = self.guard
        if g is not None:
            c = g.counters
            values.update({'phase': g.supervisor.phase,
                           'stop': g.stop.reason or 'none', 'in_contact': g.contact.in_contact,
                           'ft_tare': ' '.join(f'{v:.4g}' for v in self._tare),
                           'refused_samples': c.rejected_inputs, 'saturated_samples': c.saturated,
                           'output_faults': c.output_faults, 'watchdog_trips': c.watchdog_trips,
                           'stale_samples': c.stale_samples, 'contact_losses': c.contact_losses,
                           'restarts': c.restarts, 'stops': c.stops,
                           'certificate_exceeded_samples': c.certificate_exceeded,
                           'V_bound': f'{g.certificate.bound:.6g}',
                           'V_slack': f'{g.certificate.slack:.6g}',
                           'watchdog_tripped': g.layer.tripped})
            if g.state is not None:
                values.update({'theta_hat': f'{g.state.theta_hat:.6g}',
                               'mu_hat': f'{g.state.mu_hat:.6g}'})
        return values

    def summary(self) -> str:
        """One line of counters for the end of the run."""
        v = self.counters()
        return (f'{v["samples"]} samples answered, {v["computed"]} computed in '
                f'{self.compute_s:.3f} s, {v["inputs_rejected"]} refused here, '
                f'{v.get("refused_samples", 0)} refused in all, {v.get("watchdog_trips", 0)} '
                f'watchdog trips, {v.get("stops", 0)} stops; peak resident memory '
                f'{peak_rss_mb():.1f} MB')

    def timing_report(self) -> str:
        """Real-time mode: the period between sample arrivals and the watchdog's doing."""
        arrivals = self.arrivals.report() if self.arrivals is not None else 'none'
        trips = self.guard.counters.watchdog_trips if self.guard is not None else 0
        return (f'arrivals: {arrivals}; {trips} watchdog trips ({self.recoveries} with the '
                f'inputs back after it, mid-run), {self.stale_count} safe commands for stale '
                f'inputs, {self.unpaired} unpaired inputs')


def wrench_force(msg) -> tuple:
    """Return (fx, fy, fz) of a WrenchStamped, or of the raw decoder's record of one."""
    if isinstance(msg, WrenchRecord):
        return tuple(msg.force)
    f = msg.wrench.force
    return (f.x, f.y, f.z)


class JointSelector:
    """
    (q, qd) of the configured joints from a JointState, by name; other joints are ignored.

    The names are checked (each joint present, none twice) when they change, so a topic
    whose names stay the same costs a comparison a sample. InputError for a missing or
    repeated joint (named), arrays whose lengths differ from the names, or a non-finite value.
    """

    def __init__(self, joints) -> None:
        self.joints = tuple(joints)
        self._names = None
        self._index = None

    def __call__(self, msg) -> tuple[np.ndarray, np.ndarray]:
        names = tuple(msg.name)
        if len(msg.position) != len(names) or len(msg.velocity) != len(names):
            raise cv.InputError(f'JointState arrays do not match its {len(names)} names')
        if names != self._names:
            joints = self.joints
            missing = [j for j in joints if j not in names]
            if missing:
                raise cv.InputError(f'JointState lacks joint(s) {missing} of {list(joints)}')
            twice = sorted({j for j in joints if names.count(j) > 1})
            if twice:
                raise cv.InputError(f'JointState names joint(s) {twice} more than once')
            self._names, self._index = names, np.array([names.index(j) for j in joints])
        q = np.array(msg.position, dtype=float)[self._index]
        qd = np.array(msg.velocity, dtype=float)[self._index]
        if not (np.isfinite(q).all() and np.isfinite(qd).all()):
            raise cv.InputError('a joint position or velocity is not finite')
        return q, qd


def main(args=None) -> int:
    """Entry point of ``ros2 run arc_force_control arm_controller_node``."""
    runtime.init(args)
    node = None
    rc = 0
    try:
        node = ArmControllerNode()
        executor = make_executor(node)
        if node.node_config.autostart:
            runtime.autostart(node)
        if node.node_config.timing == 'realtime':
            node.run_realtime(executor)
        else:
            runtime.spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: BLE001 - any failure: a message, zero torque, status 1
        print(f'arm_controller_node: {type(exc).__name__}: {exc}', file=sys.stderr)
        rc = 1
    finally:
        if node is not None:
            if node.active:
                node.go_safe('exit')
            print(f'[arm_controller] {node.summary()}', file=sys.stderr)
            print(f'[arm_controller] time per sample: {node.phases.report(node.samples)}',
                  file=sys.stderr)
            if node.node_config.timing == 'realtime':
                print(f'[arm_controller] {node.timing_report()}', file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    sys.exit(main())
