"""
The ARC controller node ``arc_controller``: joint states and wrench in, joint efforts out.

A managed (lifecycle) node, like a ros2_control controller:

* unconfigured: parameters declared and changeable, nothing subscribed or published;
* configure: the parameters are validated into the law and its safety layer, topics created;
* activate: inputs are taken and torque may be sent;
* deactivate: the end sequence (below) and inputs are ignored; the law's state is kept and
  restarts by (57) at the first sample after the next activation;
* cleanup / shutdown: topics destroyed (shutdown from active runs the end sequence first).

With ``autostart`` (the default, for ``ros2 run``) the node configures and activates itself.

Subscribes ``/joint_states`` (sensor_msgs/JointState) and ``/ft_sensor/wrench``
(geometry_msgs/WrenchStamped, the force on the surface in the base frame), each keep-last 1 so
only the newest sample is ever acted on; publishes ``/effort_controller/commands``
(std_msgs/Float64MultiArray, joint torques [N m] in the order of the ``joints`` parameter,
stamped in their layout with the sample they answer), ``/arc_controller/internals`` (see
:class:`~arc_force_control.ros.conversions.InternalsMessage`) and ``/diagnostics``.

Timing (parameter ``timing``):

* ``lock_step``: the law computes once per sample, when it holds a joint state and a wrench
  whose stamps are within ``pair_tolerance``, at the joint state's stamp. A sample it has
  already answered (a retransmission) gets the same command again without stepping the law;
  a sample it refuses gets the safe command.
* ``realtime``: the same, on the arrival of each sample (the plant, or a real arm's driver,
  is the clock), with a watchdog on the age of the newest sample: past
  ``input_timeout_samples`` periods without one, the stop latches blind (no feedback).
  Joint states that come without a wrench that pairs for as long latch the stop, which
  runs on them (the F/T sensor is silent).

Whatever ends an activation (SIGINT, SIGTERM, an unhandled exception, a deactivation, a
shutdown transition) ends it as an arm's does (``end_reaction``, :meth:`end_activation`): the
stop for ``end_hold`` on the joint states that still come, then zero torque (by default),
acknowledged: a forward command controller holds the last command it got forever.

The node only converts messages, holds parameters and calls
:class:`~arc_force_control.core.safety.scara_guarded.GuardedController`.
"""

from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
import rclpy
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException
from rclpy.lifecycle import TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from . import conversions as cv
from . import runtime
from .lifecycle import EffortLifecycleNode, ERROR, OK, WARN
from .parameters import ParameterBridge
from .references import ReferenceInput
from .runtime import autostart, input_qos, make_executor, peak_rss_mb, Phases, QOS, spin
from ..cdr import JointStateDecoder
from ..core.config.params import (ApproachConfig, ConfigError, CONTROLLER_NODE, ControllerConfig,
                                  ControllerNodeConfig, ForceSensorConfig, GeometryConfig,
                                  NODE_SECTIONS, SafetyConfig, ScaraLimitsConfig, specs,
                                  TaskConfig)
from ..core.safety.scara_guarded import (Command, GuardedController, INTERNAL_NAMES,
                                         internals_values)
from ..core.safety.timeline import StampTimeline

__all__ = ['ControllerNode', 'main', 'INTERNAL_NAMES']

#: Parameters fixed while the node runs: the robot, the sample period and the wiring.
READ_ONLY = (*specs(GeometryConfig), 'sample_period', *specs(ControllerNodeConfig),
             *specs(ScaraLimitsConfig), 'theta_hat0', 'beta_hat0', 'mu_hat0', 'vartheta_hat0')
#: The other input topic of a sample.
OTHER = {'/joint_states': '/ft_sensor/wrench', '/ft_sensor/wrench': '/joint_states'}


class ControllerNode(EffortLifecycleNode):
    """ROS wrapper of the guarded ARC law; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(CONTROLLER_NODE, **kwargs)
        self.params = ParameterBridge(self, NODE_SECTIONS[CONTROLLER_NODE], READ_ONLY,
                                      self._on_change)
        self.node_config = self.params.get(ControllerNodeConfig)
        runtime.log_os_setting(self, runtime.set_cpu_affinity(self.node_config.cpu_affinity))
        self.joints = self.node_config.joints
        self.guarded: GuardedController | None = None
        self.active = False
        self.pub_cmd = self.pub_internals = self.pub_status = None
        self._subs = []
        self.rejected = 0          # messages refused at the edge
        self.refused_answers = 0   # samples of those answered through the layer (it counts)
        self.timeline = None       # the stamps' timeline (clock jumps), from configure on
        self.skew = None           # Histogram of the stamp skew of computed samples
        self.compute_s = 0.0
        self.arrivals = None       # real time: PeriodMeter of the sample arrivals
        self.collector = runtime.RealtimeGC()
        self.last_arrival = None
        self.stale_count = 0
        self.unpaired = 0
        self.recoveries = 0       # real time: watchdog trips the inputs came back from
        self.last_stamp = None     # stamp of the last command sent (a watchdog's too)
        self.last_cmd = None
        self._taring = False
        self.phases = Phases()
        self._internals_due = 0    # samples since the last ~/internals, mod internals_every
        self._reset_inputs()
        self.get_logger().info(
            f'mode {self.params.get(ControllerConfig).mode}, timing {self.node_config.timing}, '
            f'joints {list(self.joints)}')

    def _reset_inputs(self) -> None:
        self.joint_state = None    # (stamp_ns, q, qd)
        self.wrench = None         # (stamp_ns, force_xy)
        self.refused = {}          # lock-step: topic -> (stamp, reason) last refused
        self._unpaired_js = None   # the last joint state counted as unpaired
        self._waiting_js = None    # the last joint state that waited for its wrench
        if getattr(self, 'timeline', None) is not None:
            self.timeline.clear()  # a clock jump waiting for confirmation
        self.answered = None       # stamp of the last sample answered (a real one)
        self.used = (None, None)   # stamps of the joint state and wrench last computed on
        self.last_input_stamp = None  # the newest of those (inputs older than it are stale)
        self.last_arrival = None
        self._w_paired = None      # real time: monotonic ns of the last wrench computed on
        self._first_js = None      # real time: monotonic ns of the first joint state
        self._js_arrival = None

    # ------------------------------------------------------------------ lifecycle
    def on_configure(self, state) -> TransitionCallbackReturn:
        """Validate the parameters into the law and its safety layer; create the topics."""
        try:
            self.guarded = GuardedController(self.params.get(GeometryConfig),
                                             self.params.get(ControllerConfig),
                                             self.params.get(SafetyConfig),
                                             self.params.get(ForceSensorConfig),
                                             self.params.get(TaskConfig),
                                             self.params.get(ApproachConfig),
                                             self.params.get(ScaraLimitsConfig))
        except (ConfigError, ValueError) as exc:
            self.get_logger().error(f'configure failed: {exc}')
            return TransitionCallbackReturn.FAILURE
        self.node_config = self.params.get(ControllerNodeConfig)
        self.period_ns = int(round(self.guarded.config.sample_period * 1e9))
        self.arrivals = runtime.PeriodMeter(self.period_ns)
        self.timeline = self._timeline(self.node_config)
        self.skew = runtime.Histogram()  # |joint state - wrench| stamps of computed samples
        self._skew_warned = False
        self.origin_ns = None  # the stamp of task time 0: the first sample computed
        self.references = ReferenceInput(self)
        self.pub_cmd = self.create_publisher(Float64MultiArray, 'effort_controller/commands',
                                             QOS)
        self.pub_internals = self.create_publisher(JointState, '~/internals', QOS)
        self.pub_status = self.create_publisher(DiagnosticArray, '/diagnostics', QOS)
        self.internals = cv.InternalsMessage(INTERNAL_NAMES)
        self._js_decoder = JointStateDecoder()
        self.command = cv.EffortCommand()
        qos = input_qos(self.node_config.input_qos)
        events = lambda topic: SubscriptionEventCallbacks(  # noqa: E731
            incompatible_qos=lambda info: self.get_logger().warning(
                f'{topic}: a publisher with an incompatible QoS cannot connect (its '
                f'{info.last_policy_kind.name.lower()} policy); the subscription is '
                f'{self.node_config.input_qos} (parameter input_qos)'))
        self._subs = [
            self.create_subscription(JointState, 'joint_states', self._on_joint_state_data,
                                     qos, event_callbacks=events('/joint_states'), raw=True),
            self.create_subscription(WrenchStamped, 'ft_sensor/wrench', self._on_wrench_data,
                                     qos, event_callbacks=events('/ft_sensor/wrench'),
                                     raw=True),
            *self.references.subscriptions()]
        self._task_services = [
            self.create_service(Trigger, '~/tare', self._on_tare),
            self.create_service(Trigger, '~/retract', self._on_retract)]
        self.get_logger().info('configured')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state) -> TransitionCallbackReturn:
        """Take inputs and send torque from now on (the law restarts by (57))."""
        self._reset_inputs()
        self._internals_due = 0   # the first sample of an activation has its internals
        self.guarded.reset_faults()
        self.guarded.request_restart()
        self.active = True
        self.get_logger().info('active: sending torque')
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        """Run the end sequence (``end_reaction``), then ignore inputs; the law's state is kept."""
        self.go_safe('deactivated')
        self.active = False
        self.get_logger().info('inactive: the end sequence sent, inputs ignored')
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        """Destroy the topics and the law."""
        self._destroy_topics()
        self.guarded = None
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state) -> TransitionCallbackReturn:
        """Run the end sequence after a transition raised, and go back to unconfigured."""
        self.go_safe('lifecycle error')
        self.active = False
        return TransitionCallbackReturn.SUCCESS

    def _destroy_topics(self) -> None:
        for sub in self._subs:
            self.destroy_subscription(sub)
        self._subs = []
        for srv in getattr(self, '_task_services', []):
            self.destroy_service(srv)
        self._task_services = []
        for name in ('pub_cmd', 'pub_internals', 'pub_status'):
            pub = getattr(self, name)
            if pub is not None:
                self.destroy_publisher(pub)
                setattr(self, name, None)

    def go_safe(self, why: str) -> None:
        """End the activation: the stop for ``end_hold``, then the end command (the base's)."""
        self.end_activation(why)

    def _end_guard(self):
        return self.guarded.layer_guard if self.guarded is not None else None

    def _end_joints(self, msg):
        return cv.joint_state_to_arrays(msg, self.joints)

    def _send(self, stamp, tau, answer: bool = True) -> None:
        tau = tuple(float(v) for v in self._finite_torque(tau))
        if stamp is None:   # the end command: it answers no sample
            self.last_cmd = cv.make_effort_command(tau)
            self.pub_cmd.publish(self.last_cmd)
            return
        msg = self.command.fill(tau, stamp)
        self.pub_cmd.publish(msg)
        self.last_stamp, self.last_cmd = stamp, msg

    # ------------------------------------------------------------------ parameters
    def _on_change(self, configs: dict) -> None:
        if self.guarded is None:
            return
        new = configs.get(ControllerConfig)
        if new is not None:
            self.guarded.reconfigure(new)
            self.get_logger().info(f'parameters changed; mode {new.mode}')
        safety = configs.get(SafetyConfig)
        if safety is not None:
            self.guarded.configure_safety(safety)
            self.get_logger().info('safety parameters changed')
        if TaskConfig in configs or ForceSensorConfig in configs or ApproachConfig in configs:
            self.guarded.configure_task(configs.get(TaskConfig), configs.get(ForceSensorConfig),
                                        configs.get(ApproachConfig))
            self.get_logger().info('task, approach or force sensor parameters changed')

    # ------------------------------------------------------------------ services
    def _on_tare(self, request, response):
        """~/tare: average the next tare_samples wrenches into the sensor's bias."""
        g = self.guarded
        if g is None:
            response.success, response.message = False, 'not configured'
        elif self.active and g.supervisor.phase in ('contact', 'lost'):
            response.success = False
            response.message = ('refused: the law is active in contact, so the wrench carries '
                                'the contact force; tare off the surface (inactive, or in '
                                'the approach, retract or hold phase)')
        else:
            g.front.start_tare()
            response.success = True
            response.message = (f'averaging the next {g.front.config.tare_samples} wrenches '
                                'into the bias (reported on /diagnostics)')
        return response

    def _on_retract(self, request, response):
        """~/retract: leave the surface by retract_gap and hold there."""
        g = self.guarded
        if g is None or not self.active:
            response.success, response.message = False, 'not active'
        else:
            g.supervisor.retract_requested = True
            response.success = True
            response.message = (f'retracting {g.supervisor.config.retract_gap:g} m from the '
                                f'surface (phase {g.supervisor.phase})')
        return response

    # ------------------------------------------------------------------ inputs
    def _on_joint_state(self, msg: JointState) -> None:
        if not self.active:
            return
        start = time.perf_counter()
        stamp = cv.stamp_to_ns(msg.header.stamp)
        try:
            q, qd = cv.joint_state_to_arrays(msg, self.joints)
            self.guarded.guard.check_joints(q, qd)
            self._check_stamp('/joint_states', stamp)
            previous = self._previous(stamp)
            if previous is not None:
                self.guarded.guard.check_joint_jumps(previous[0], q, qd, previous[1])
            # a first sample in danger is the layer's: refused, and the stop latched at the
            # next one that follows it (a SCARA activated where it must not run is held)
        except ValueError as exc:
            self._reject('/joint_states', exc, stamp)
            return
        if stamp != self.used[0]:   # accepted and new: the robot is heard from
            self._js_arrival = time.monotonic_ns()
        self.joint_state = (stamp, q, qd)
        self.phases.add('receive', time.perf_counter() - start)
        self._lock_step()

    def _on_wrench(self, msg: WrenchStamped) -> None:
        if not self.active:
            if self.guarded is not None and self.guarded.front.taring:
                self._tare_inactive(msg)
            return
        start = time.perf_counter()
        stamp = cv.stamp_to_ns(msg.header.stamp)
        try:
            expected = self.guarded.front.config.wrench_frame_id
            if msg.header.frame_id != expected:
                raise cv.InputError(
                    f"frame_id '{msg.header.frame_id}' is not the configured '{expected}' "
                    '(force_sensor.wrench_frame_id; the frame and sign are set by '
                    'force_sensor.wrench_frame and wrench_sign)')
            force = cv.wrench_to_force_xy(msg)
            self.guarded.guard.check_force(force)
            self._check_stamp('/ft_sensor/wrench', stamp)
            previous = self._previous(stamp)
            if previous is not None:
                self.guarded.guard.check_force_jump(previous[0], force, previous[1])
        except ValueError as exc:
            self._reject('/ft_sensor/wrench', exc, stamp)
            return
        self.wrench = (stamp, force)
        self.phases.add('receive', time.perf_counter() - start)
        self._lock_step()

    def _tare_inactive(self, msg: WrenchStamped) -> None:
        """Inactive: a running tare still takes the wrenches (nothing else does)."""
        front = self.guarded.front
        try:
            if msg.header.frame_id != front.config.wrench_frame_id:
                return
            force = cv.wrench_to_force_xy(msg)
        except ValueError:
            return
        if front.tare_sample(force):
            self.get_logger().info(f'tare done: bias ({front.bias[0]:.4g}, {front.bias[1]:.4g}) N')
            self._status(OK, f'tare done: bias ({front.bias[0]:.4g}, {front.bias[1]:.4g}) N')

    @staticmethod
    def _timeline(config: ControllerNodeConfig) -> StampTimeline:
        """Return the stamps' timeline of the node's parameters (no jump pending)."""
        return StampTimeline(int(round(config.max_stamp_lead * 1e9)), config.clock_jump_samples)

    def _check_stamp(self, topic: str, stamp: int) -> None:
        """
        Refuse a message older than its topic's last computed on or the last sample answered.

        Or far ahead of both. A wrench may be older than the last sample answered by the
        pairing skew (``pair_tolerance`` in lock-step, ``max_stamp_skew`` in real time), as a
        driver's lagging sensor is.

        A stamp more than ``max_stamp_lead`` ahead or behind (in real time, ahead by more than
        the wall time since the last sample arrived plus the watchdog's timeout) is a clock
        jump, forward or backward, taken once
        ``clock_jump_samples`` consecutive samples confirm it (:class:`StampTimeline`):
        a lone jumped pair is refused and locks nothing out. A confirmed jump moves the task
        time's origin, so the law's time goes on by one sample period across it.
        """
        last = self.last_input_stamp
        lead = None
        if self.node_config.timing != 'lock_step' and self.last_arrival is not None:
            # stamps and arrivals advance alike: a stamp further ahead than the wall time
            # since the last sample came, plus the watchdog's timeout (a delivery later
            # than that trips it anyway), is a jump, however small; a glitch within that
            # costs at most the timeout's samples
            lead = time.monotonic_ns() - self.last_arrival + \
                self.guarded.layer.timeout_samples * self.period_ns
        first = self.timeline.check(stamp, last, lead)
        if first is None:
            self._check_order(topic, stamp)
            return
        if self.origin_ns is not None:
            self.origin_ns += first - last - self.period_ns
        self.last_input_stamp = stamp
        self.used, self.answered = (None, None), None  # the old timeline's order is gone
        text = (f'{topic}: the stamps jumped {abs(first - last) * 1e-9:.6f} s '
                f'{"ahead" if first > last else "back"}, confirmed by '
                f'{self.timeline.confirm} consecutive samples: the new timeline is taken, the '
                'task time goes on')
        self.get_logger().warning(text)
        self._status(WARN, text)

    def _check_order(self, topic: str, stamp: int) -> None:
        """Refuse a stamp older than its topic's last computed on or the last answered."""
        joints = topic == '/joint_states'
        floor = self.used[0 if joints else 1]
        if self.answered is not None:  # the last sample answered (a safe answer too)
            # a wrench may lag its joint state by the pairing skew, no more
            skew = (self.node_config.pair_tolerance if self.node_config.timing == 'lock_step'
                    else self.guarded.safety.max_stamp_skew)
            lag = 0 if joints else int(1e9 * skew)
            floor = max(floor or 0, self.answered - lag)
        if floor is not None and stamp < floor:
            raise cv.InputError(f'stamp {stamp * 1e-9:.6f} s is older than the last {topic} '
                                f'computed on or the last sample answered, '
                                f'{floor * 1e-9:.6f} s')

    def _previous(self, stamp: int):
        """
        (task time of ``stamp``, the last accepted measurement) for the jump checks, or None.

        None before the first sample, and for a retransmitted sample (the one answered last).
        """
        g = self.guarded
        if g.last is None or self.origin_ns is None or stamp == self.last_stamp:
            return None
        return (stamp - self.origin_ns) * 1e-9, g.last

    def _reject(self, topic: str, exc: Exception, stamp: int) -> None:
        self.rejected += 1
        self.get_logger().warning(f'{topic} rejected: {exc}', throttle_duration_sec=1.0)
        if self.node_config.timing == 'lock_step':
            self.refused[topic] = (stamp, f'{topic} refused: {exc}')
            self._answer_refused()

    def _answer_refused(self) -> None:
        """
        Lock-step: answer a sample that cannot be computed with the safe command.

        A sample is refused when one of its two messages was refused and the other came
        valid with the same stamp: the plant then gets the safe command stamped with the
        sample, so it does not wait for a reply that never comes. No state advances.
        """
        have = {'/joint_states': self.joint_state, '/ft_sensor/wrench': self.wrench}
        for topic, (stamp, reason) in list(self.refused.items()):
            if self.answered is not None and stamp <= self.answered:
                del self.refused[topic]
                continue
            other = have[OTHER[topic]]
            if other is not None and other[0] == stamp:
                self.last_input_stamp = stamp
                origin = self.origin_ns if self.origin_ns is not None else stamp
                joints = other[1:] if topic == '/ft_sensor/wrench' else (None, None)
                # counted by the layer: a run of refused samples latches the stop
                self._publish(stamp, stamp, self.guarded.refuse(
                    reason, (stamp - origin) * 1e-9, *joints))
                self.refused_answers += 1   # its message is counted in rejected already
                self.answered = stamp
                return

    # ------------------------------------------------------------------ the law
    def _lock_step(self) -> None:
        """Compute when a new sample is complete (both modes: the plant is the clock)."""
        js, w = self.joint_state, self.wrench
        if self.node_config.timing != 'lock_step':
            pairs = (js is not None and w is not None and w[0] != self.used[1]
                     and abs(js[0] - w[0]) * 1e-9 <= self.guarded.safety.max_stamp_skew)
            if js is not None and js[0] != self.used[0] and not pairs and self._wrench_lost():
                self._arrived()   # joint states: the stop has feedback
                self._compute_joints(js)
                self.collector.idle()
                return
            if js is None or w is None or js[0] == self.used[0] or w[0] == self.used[1]:
                return
            if abs(js[0] - w[0]) * 1e-9 > self.guarded.safety.max_stamp_skew:
                self.unpaired += 1  # the newer half waits for its partner
                return
            self._arrived()
            self._compute(js[0], js[0])
            self._w_paired = time.monotonic_ns()
            self.collector.idle()
            return
        tolerance = int(self.node_config.pair_tolerance * 1e9)
        if js is None or w is None or abs(js[0] - w[0]) > tolerance:
            if js is not None and w is not None and js[0] != self.last_stamp:
                self._note_waiting(js[0], w[0], tolerance)
            if self.refused:
                self._answer_refused()
            return
        stamp = js[0]  # the sample is the joint state's stamp; its reply carries it
        if stamp == self.last_stamp:  # a retransmitted sample: answer it again
            self.pub_cmd.publish(self.last_cmd)
            return
        self._compute(stamp, stamp)

    def _note_skew(self, skew_ns: int) -> None:
        """Count a computed sample's stamp skew [ns]; WARN once above one sample."""
        self.skew.add(skew_ns)
        if skew_ns > self.period_ns and not self._skew_warned:
            self._skew_warned = True
            text = (f'the joint state and the wrench of a sample are {skew_ns * 1e-6:.3f} ms '
                    f'apart, more than one sample ({self.period_ns * 1e-6:g} ms): the force is '
                    'that much older than the joints (max_stamp_skew '
                    f'{self.guarded.safety.max_stamp_skew * 1e3:g} ms)')
            self.get_logger().warning(text)
            self._status(WARN, text)

    def _note_waiting(self, js_stamp: int, w_stamp: int, tolerance: int) -> None:
        """
        Lock-step: a joint state waits for its wrench; count it unpaired once it cannot pair.

        Waiting is the normal order of arrival. A joint state goes unpaired when a newer one
        replaces it before its wrench came, or when the wrench is already past it.
        """
        prev = self._waiting_js
        if prev is not None and prev != js_stamp and prev != self.last_stamp \
                and prev != self._unpaired_js:
            self._note_unpaired(prev, w_stamp)
        self._waiting_js = js_stamp
        if w_stamp > js_stamp + tolerance and js_stamp != self._unpaired_js:
            self._note_unpaired(js_stamp, w_stamp)

    def _note_unpaired(self, js_stamp: int, w_stamp: int) -> None:
        """Lock-step: a joint state and a wrench that do not pair within pair_tolerance."""
        self._unpaired_js = js_stamp
        self.unpaired += 1
        self.get_logger().warning(
            f'joint state {js_stamp * 1e-9:.6f} s and wrench {w_stamp * 1e-9:.6f} s do not '
            f'pair within pair_tolerance {self.node_config.pair_tolerance:g} s '
            f'({self.unpaired} so far): no sample computed', throttle_duration_sec=1.0)

    def _restart_after_gap(self) -> tuple[str, str]:
        # the stop latched when the inputs stopped: it goes on from the joints that came
        self.guarded.request_restart()
        return ('watchdog: inputs are back; the stop goes on from them',
                'inputs are back; the stop goes on from them')

    def _watchdog_layer(self):
        """Return the safety layer whose watchdog the real-time loop runs."""
        return self.guarded.layer

    def _send_safe(self, stamp: int) -> bool:
        # no joint state for the timeout: no feedback, the blind fallback (it latches the stop)
        timeout = self.guarded.safety.input_timeout_samples
        origin = self.origin_ns if self.origin_ns is not None else stamp
        self._publish(stamp, stamp, self.guarded.blind(
            (stamp - origin) * 1e-9, f'watchdog: no joint state and wrench for {timeout} '
                                     f'samples ({timeout * self.period_ns * 1e-6:g} ms)'))
        return False

    def timing_report(self) -> str:
        """Real-time mode: the period between sample arrivals and the watchdog's doing."""
        c = self.guarded.counters if self.guarded is not None else None
        arrivals = self.arrivals.report() if self.arrivals is not None else 'none'
        return (f'arrivals: {arrivals}; {c.watchdog_trips if c else 0} watchdog trips '
                f'({self.recoveries} with the inputs back after it, mid-run), '
                f'{self.stale_count} safe commands for stale inputs, {self.unpaired} unpaired '
                'inputs')

    def _compute_joints(self, js) -> None:
        """Real time: answer a joint state that came without a wrench for the timeout: the stop."""
        stamp, q, qd = js
        if self.origin_ns is None:
            self.origin_ns = stamp
        self.used = (stamp, self.used[1])
        self.last_input_stamp = stamp if self.last_input_stamp is None else \
            max(self.last_input_stamp, stamp)
        cmd = self.guarded.step_joints((stamp - self.origin_ns) * 1e-9, q, qd,
                                       self._silent_reason())
        self._publish(stamp, stamp, cmd)
        self.answered = stamp

    def _compute(self, t_ns: int, stamp_ns: int) -> None:
        clock = time.perf_counter
        start = clock()
        self.phases.start()
        _, q, qd = self.joint_state
        self.used = (self.joint_state[0], self.wrench[0])
        self.last_input_stamp = max(self.used)
        self._note_skew(abs(self.used[0] - self.used[1]))
        if self.origin_ns is None:  # task time 0: stamps only order and pair samples
            self.origin_ns = stamp_ns
        t = (t_ns - self.origin_ns) * 1e-9
        self.references.apply(t)
        cmd = self.guarded.step(t, q, qd, self.wrench[1], contents_checked=True)
        computed = clock()
        self._publish(stamp_ns, t_ns, cmd)
        self.answered = stamp_ns
        end = clock()
        self.phases.add('compute', computed - start)
        self.phases.add('publish', end - computed)
        self.compute_s += end - start

    def _publish(self, stamp_ns: int, t_ns: int, cmd: Command) -> None:
        """Send a sample's command (stamped), its internals, and what changed on the status."""
        tau = self._finite_torque(cmd.tau)
        if tau is not cmd.tau:   # (rare: no copy of the command on every sample)
            cmd = cmd._replace(tau=tau)
        msg = self.command.fill(cmd.tau, stamp_ns)
        self.pub_cmd.publish(msg)
        self.last_stamp, self.last_cmd = stamp_ns, msg
        if cmd.status != 'safe':   # a safe command (a refusal, the watchdog) has none: the
            if self._internals_due == 0:   # next computed sample takes the slot
                self.pub_internals.publish(self.internals.fill(internals_values(cmd), t_ns))
            self._internals_due = (self._internals_due + 1) % self.node_config.internals_every
        c = self.guarded.counters
        if cmd.status == 'stop':
            if cmd.event:
                text = f'{cmd.event}; latched until the controller is activated again'
                self.get_logger().error(text)
                self._status(ERROR, text)
            elif c.stop_samples % 250 == 0:
                self._status(ERROR, f'stopped ({self.guarded.safety.safe_reaction}): '
                                    f'{cmd.reason}')
        elif cmd.status == 'safe':
            if cmd.reason != 'watchdog':
                self.get_logger().warning(f'safe command sent: {cmd.reason}',
                                          throttle_duration_sec=1.0)
                self._status(ERROR, f'{cmd.reason}; safe command sent')
        elif cmd.event.startswith('contact lost'):
            text = 'contact lost (f_n >= contact_lost_force): adaptation frozen until it returns'
            self.get_logger().warning(text)
            self._status(WARN, text)
        elif cmd.event.startswith('contact regained'):
            self._status(OK, 'contact regained: the law restarts by (57)')
        elif cmd.event.startswith('restart'):
            self._status(WARN, f'{cmd.event}: the law restarts by (57)')
        elif cmd.event:
            self.get_logger().info(cmd.event)
            self._status(OK, cmd.event)
        elif cmd.certificate.exceeded and c.certificate_exceeded == 1 or (
                cmd.certificate.exceeded and c.samples % 250 == 0):
            text = ('the bound (63) of Theorem 1 is exceeded: an assumption no longer holds '
                    '(disturbance above disturbance_bound, parameters outside their sets, '
                    'surface faster than delta_e); the tracking guarantee is void')
            self.get_logger().warning(text, throttle_duration_sec=1.0)
            self._status(WARN, text)
        elif c.samples % 250 == 0 or (cmd.status == 'saturated' and c.saturated == 1):
            saturated = cmd.status == 'saturated'
            self._status(WARN if saturated or cmd.phase == 'lost' else OK,
                         'torque saturated' if saturated else f'running: {cmd.phase}')
        front = self.guarded.front
        if self._taring and not front.taring:
            self._status(OK, f'tare done: bias ({front.bias[0]:.4g}, {front.bias[1]:.4g}) N')
        self._taring = front.taring

    def counters(self) -> dict:
        """Every counter of the node and its safety layer."""
        c = self.guarded.counters if self.guarded is not None else None
        values = {'samples': c.samples if c else 0,
                  'inputs_rejected': self.rejected + (c.rejected_inputs - self.refused_answers
                                                      if c else 0)}
        if c is not None:
            g = self.guarded
            values.update({'phase': g.supervisor.phase,
                           'force_bias': f'{g.front.bias[0]:.4g} {g.front.bias[1]:.4g}',
                           'sign_fault': 'wrench has the wrong sign' in g.stop.reason,
                           'stop': g.stop.reason or 'none',
                           'unpaired_inputs': self.unpaired})
            if self.skew is not None and self.skew.n:
                values.update({'stamp_skew_median_ms': f'{self.skew.percentile(50) * 1e3:.3f}',
                               'stamp_skew_max_ms': f'{self.skew.max_ns * 1e-6:.3f}'})
            values.update({'saturated_samples': c.saturated, 'output_faults': c.output_faults,
                           'watchdog_trips': c.watchdog_trips, 'stale_samples': c.stale_samples,
                           'contact_losses': c.contact_losses,
                           'contact_lost_samples': c.contact_lost_samples,
                           'restarts': c.restarts, 'stops': c.stops,
                           'certificate_exceeded_samples': c.certificate_exceeded,
                           'V_bound': f'{g.certificate.bound:.6g}',
                           'V_slack': f'{g.certificate.slack:.6g}',
                           'in_contact': self.guarded.contact.in_contact,
                           'watchdog_tripped': self.guarded.layer.tripped})
        return values

    def summary(self) -> str:
        """One line of counters for the end of the run."""
        v = self.counters()
        return (f'{v["samples"]} samples computed in {self.compute_s:.3f} s, '
                f'{v["inputs_rejected"]} inputs rejected, {v.get("saturated_samples", 0)} '
                f'saturated, {v.get("watchdog_trips", 0)} watchdog trips, '
                f'{v.get("contact_losses", 0)} contact losses, {v.get("output_faults", 0)} '
                'output faults')


def main(args=None) -> int:
    """Entry point of ``ros2 run arc_force_control controller_node``."""
    runtime.init(args)
    node = None
    rc = 0
    try:
        node = ControllerNode()
        executor = make_executor(node)
        if node.node_config.autostart:
            autostart(node)
        if node.node_config.timing == 'realtime':
            node.run_realtime(executor)
        else:
            spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: BLE001 - any failure: a message, zero torque, status 1
        print(f'controller_node: {type(exc).__name__}: {exc}', file=sys.stderr)
        rc = 1
    finally:
        if node is not None:
            if node.active:
                node.go_safe('exit')
            print(f'[arc_controller] {node.summary()}', file=sys.stderr)
            print(f'[arc_controller] time per sample: '
                  f'{node.phases.report(node.counters()["samples"])}; peak resident memory '
                  f'{peak_rss_mb():.1f} MB', file=sys.stderr)
            if node.node_config.timing == 'realtime':
                print(f'[arc_controller] {node.timing_report()}', file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    sys.exit(main())
