"""
What every node that drives effort shares: the way out of its lifecycle, and real time.

:class:`EffortLifecycleNode` is a managed node whose subclasses say how to make the robot
safe (``go_safe``) and how to drop their topics (``_destroy_topics``); shutting down from any
state does both, and destroying the node destroys its lifecycle state machine too (which
otherwise keeps the node alive).

Both take their joint states and wrench as raw CDR (decoded here, :mod:`~arc_force_control.cdr`;
rclpy building message objects cost more than the law). In real time
(:meth:`EffortLifecycleNode.run_realtime`) the plant, or a real arm's driver,
is the clock: a subclass computes on the arrival of each sample, and this loop waits for
messages until the watchdog's deadline, calling the subclass's ``_watchdog_expired`` once a
period while no sample comes.
"""

from __future__ import annotations

import math
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
import numpy as np
from rclpy.duration import Duration
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from sensor_msgs.msg import JointState

from . import conversions as cv
from . import runtime
from ..cdr import decode_wrench

__all__ = ['EffortLifecycleNode', 'OK', 'WARN', 'ERROR']

#: Diagnostic levels (diagnostic_msgs/DiagnosticStatus).
OK, WARN, ERROR = 0, 1, 2


class EffortLifecycleNode(LifecycleNode):
    """A lifecycle node that sends joint torque; see the module docstring."""

    active = False
    #: monotonic ns of the last sample's arrival (real time), None before one
    last_arrival = None
    #: the sample period [ns]
    period_ns = 0
    #: the stamp of the last command sent [ns]
    last_stamp = None
    #: real time: safe commands for stale inputs, and trips the inputs came back from
    stale_count = 0
    recoveries = 0

    def go_safe(self, why: str) -> None:
        """Send the safe command and say why (the subclass's)."""
        raise NotImplementedError

    def _destroy_topics(self) -> None:
        """Destroy the node's publishers, subscriptions and services (the subclass's)."""
        raise NotImplementedError

    def _watchdog_layer(self):
        """Return the SafetyLayer whose ``timeout_samples`` the watchdog waits (subclass's)."""
        raise NotImplementedError

    #: inputs refused before they reached the law (undecodable, or the subclass's checks)
    rejected = 0

    def _decoded(self, data: bytes, decode, msg_type, topic: str):
        """Decode an input's CDR bytes (see conversions.decode_raw); None if undecodable."""
        try:
            return cv.decode_raw(data, decode, msg_type)
        except cv.InputError as exc:
            self.rejected += 1
            self.get_logger().warning(f'{topic} rejected: {exc}', throttle_duration_sec=1.0)
            return None

    #: the loop's time per sample by phase (a runtime.Phases the subclass makes in __init__)
    phases = None

    #: real time: monotonic ns of the newest joint state accepted with a new stamp (the
    #: subclass sets it): the watchdog waits for those too, which without a wrench still
    #: give the stop its feedback; a refused or repeated one does not count
    _js_arrival = None

    def _on_joint_state_data(self, data: bytes) -> None:
        """Take a raw joint state (the subclass's ``_js_decoder``, ``_on_joint_state``)."""
        start = time.perf_counter()
        msg = self._decoded(data, self._js_decoder, JointState, '/joint_states')
        if self.active:   # the loop's time: what an inactive node decodes is not in it
            self.phases.add('decode', time.perf_counter() - start)
        if msg is not None:
            self._on_joint_state(msg)

    def _on_wrench_data(self, data: bytes) -> None:
        """Take a raw wrench (the subclass's ``_on_wrench``)."""
        start = time.perf_counter()
        msg = self._decoded(data, decode_wrench, WrenchStamped, '/ft_sensor/wrench')
        if self.active:
            self.phases.add('decode', time.perf_counter() - start)
        if msg is not None:
            self._on_wrench(msg)

    def _restart_after_gap(self) -> tuple[str, str]:
        """
        Take the inputs back after the watchdog tripped (the subclass's); return what to say.

        (the log's line, the /diagnostics status message)

        The SCARA's law restarts by (57); the arm's stop, latched by the trip, goes on.
        """
        raise NotImplementedError

    def _send_safe(self, stamp: int) -> bool:
        """
        Send the watchdog's command stamped ``stamp``, answering no sample (the subclass's).

        Returns whether it reported the trip itself (else the watchdog says it here).
        """
        raise NotImplementedError

    #: the /diagnostics publisher (the subclass creates it at configure)
    pub_status = None

    def counters(self) -> dict:
        """Return every counter of the node and its safety layer (the subclass's)."""
        raise NotImplementedError

    def _status(self, level: int, message: str) -> None:
        """Publish the state on /diagnostics (what diagnostic_aggregator reads)."""
        if self.pub_status is None:
            return
        status = DiagnosticStatus(level=bytes([level]), name=f'{self.get_name()}: control',
                                  message=message, hardware_id=self.node_config.hardware_id,
                                  values=[KeyValue(key=k, value=str(v)) for k, v in
                                          self.counters().items()])
        arr = DiagnosticArray(status=[status])
        if self.last_stamp is not None:
            arr.header.stamp = cv.ns_to_stamp(self.last_stamp)
        self.pub_status.publish(arr)

    def _arrived(self) -> None:
        """Real time: a new sample came; the watchdog recovers if it had tripped."""
        now = time.monotonic_ns()
        self.arrivals.tick(now)
        self.last_arrival = now
        if self._watchdog_layer().input_tick(True) == 'recover':
            self.recoveries += 1
            text, status = self._restart_after_gap()
            self.get_logger().info(text)
            self._status(OK, status)

    def _wrench_lost(self) -> bool:
        """
        Real time: whether no wrench paired for the input timeout (the joint states come).

        From the last wrench computed on (``_w_paired``, monotonic ns), not from the last
        that arrived: a wrench stream that goes on but never pairs (its stamps stuck, or off
        by more than max_stamp_skew) is as good as none. Before the first, from the first
        joint state of the activation (``_first_js``): a sensor's driver that starts a
        little after the robot's is no fault, one that stays silent is.
        """
        now = time.monotonic_ns()
        since = self._w_paired
        if since is None:
            if self._first_js is None:
                self._first_js = now
            since = self._first_js
        return now - since > self._watchdog_layer().timeout_samples * self.period_ns

    def _silent_reason(self) -> str:
        """Return why the stop latches when the joint states come without a wrench."""
        timeout = self._watchdog_layer().timeout_samples
        return (f'the F/T sensor is silent: no wrench that pairs with the joint states for '
                f'{timeout} samples ({timeout * self.period_ns * 1e-6:g} ms)')

    def _watchdog_expired(self, now: int) -> None:
        """Send the safe command for one more period without inputs."""
        layer = self._watchdog_layer()
        watch = layer.expire()
        self.stale_count += 1
        reported = self._send_safe((self.last_stamp or 0) + self.period_ns)
        if watch == 'trip' and not reported:
            text = (f'watchdog: no new joint state and wrench for {layer.timeout_samples} '
                    f'samples ({layer.timeout_samples * self.period_ns * 1e-6:g} ms): the stop '
                    'latches, without feedback (the blind fallback)')
            self.get_logger().warning(text)
            self._status(ERROR, text)

    # ------------------------------------------------------------------ the end of an activation
    def _end_guard(self):
        """Return the safety layer (ArmGuard) the end sequence commands (the subclass's)."""
        raise NotImplementedError

    def _end_joints(self, msg) -> tuple:
        """Return (q, qd) of a JointState in the command's order (the subclass's)."""
        raise NotImplementedError

    def _send(self, stamp, tau, answer: bool = True) -> None:
        """Publish a torque stamped ``stamp`` (None: unstamped) (the subclass's)."""
        raise NotImplementedError

    def _finite_torque(self, tau):
        """
        Return ``tau``, or zero torque if any value is not finite, said on the log.

        The safety layer never gives one: this is the last line of defence before a drive.
        """
        if all(math.isfinite(v) for v in tau):
            return tau
        self.get_logger().error(f'a non-finite torque {[float(v) for v in tau]} replaced by '
                                'zero')
        return (0.0,) * len(tau)

    def end_activation(self, why: str) -> None:
        """
        End the activation with a holding stop, then the end command; say why.

        ``end_reaction`` (:class:`~arc_force_control.core.config.params.SafetyConfig`): the
        stop for ``end_hold`` on the joint states that still come (without them, the blind
        fallback), then zero torque or the gravity torque of the posture reached, unstamped
        (it answers no sample) and acknowledged (0.25 s at most). ``zero`` sends zero at
        once: the ros2_control convention, for a drive that holds the arm itself.
        """
        g = self._end_guard()
        if self.pub_cmd is None or g is None:
            return
        try:
            text = why
            if g.safety.end_reaction != 'zero' and g.safety.end_hold > 0.0:
                g.begin_end(f'{why}: the end of the activation')
                held, blind = self._hold_to_end(g.safety.end_hold)
                text += (f': the stop for {g.safety.end_hold:g} s ({held} samples on joint '
                         f'states, {blind} periods without)')
            tau = g.end_command()
            self._send(None, tau, answer=False)
            self.pub_cmd.wait_for_all_acked(Duration(seconds=0.25))
            end = 'zero torque' if not np.any(tau) else 'the gravity torque of the posture'
            # on stderr: at exit the context (and its logging) may be gone already
            print(f'[{self.get_name()}] {text}, then {end} sent', file=sys.stderr)
        except Exception as exc:  # noqa: BLE001 - on the way out: say it, do not raise
            print(f'[{self.get_name()}] {why}: the end sequence failed: {exc}; zero torque '
                  'sent', file=sys.stderr)
            try:   # whatever failed, the last command is not the servo's
                self.pub_cmd.publish(cv.make_effort_command((0.0,) * len(self.joints)))
            except Exception as again:  # noqa: BLE001 - the context is going away
                print(f'[{self.get_name()}] {why}: the zero command failed too: {again}',
                      file=sys.stderr)

    def _hold_to_end(self, duration: float) -> tuple[int, int]:
        """
        Command the latched stop on the joint states that come for ``duration`` [s].

        The node's executor may be inside a callback (a deactivation), so the samples are
        taken from the joint-state subscription directly. Returns the samples answered and
        the periods of the blind fallback.
        """
        sub = self._subs[0] if self._subs else None
        deadline = time.monotonic_ns() + int(duration * 1e9)
        g = self._end_guard()
        timeout = g.safety.input_timeout_samples * self.period_ns
        last_sample = time.monotonic_ns()
        stamp = self.last_stamp or 0
        answered = blind = 0
        while time.monotonic_ns() < deadline and sub is not None:
            msg = None
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is not None:
                msg = self._decoded(taken[0], self._js_decoder, JointState, '/joint_states')
            now = time.monotonic_ns()
            if msg is not None:
                stamp = cv.stamp_to_ns(msg.header.stamp)
                if self.origin_ns is None:
                    self.origin_ns = stamp
                t = (stamp - self.origin_ns) * 1e-9
                try:
                    q, qd = self._end_joints(msg)
                    cmd = g.step_joints(t, q, qd, g.stop.reason)
                except (cv.InputError, ValueError) as exc:
                    cmd = g.blind(t, f'joint state refused: {exc}')
                self._send(stamp, cmd.tau)
                last_sample, answered = now, answered + 1
            elif now - last_sample > timeout:   # no feedback: a period of the fallback
                stamp += self.period_ns   # the fallback's own clock; the command answers
                self._send(None, g.blind((stamp - (self.origin_ns or 0)) * 1e-9).tau)
                last_sample = now - timeout + self.period_ns
                blind += 1
            else:
                time.sleep(0.0002)
        return answered, blind

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        """From any state: the safe command if active, then destroy the topics."""
        if self.active:
            self.go_safe('shut down')
            self.active = False
        self._destroy_topics()
        return TransitionCallbackReturn.SUCCESS

    def destroy_node(self) -> None:
        """Destroy the node and its lifecycle state machine (which else keeps it alive)."""
        super().destroy_node()
        self._state_machine.destroy_when_not_in_use()

    def run_realtime(self, executor) -> None:
        """
        Real-time mode: compute on the arrival of each sample, with a watchdog on its age.

        The plant (on a real arm, its driver) is the clock: the law runs as soon as a joint
        state and a wrench of the same sample are in, as in lock-step. Between samples the
        executor waits for messages until the watchdog's deadline, the last arrival plus
        ``input_timeout_samples`` sample periods; past it the safe command goes out once per
        period until a sample comes again.
        """
        runtime.log_os_setting(self, runtime.set_realtime_priority(
            self.node_config.realtime_priority))
        self.collector.start()
        try:
            self._realtime_loop(executor)
        finally:
            self.collector.stop()

    def _no_sample_yet(self) -> None:
        """Real time: active, and no sample has come yet (the subclass may say so)."""

    def _heard(self) -> int:
        """Return when the robot was last heard from: a sample, or a joint state alone."""
        js = self._js_arrival
        return self.last_arrival if js is None else max(self.last_arrival, js)

    def _realtime_loop(self, executor) -> None:
        while runtime.running():
            if not self.active or self.last_arrival is None:
                executor.spin_once(timeout_sec=0.01)
                if self.active and self.last_arrival is None:
                    self._no_sample_yet()
                continue
            layer = self._watchdog_layer()
            now = time.monotonic_ns()
            limit = self._heard() + layer.timeout_samples * self.period_ns
            if now < limit:
                executor.spin_once(timeout_sec=(limit - now) * 1e-9)
                continue
            # late, perhaps only because this process was not scheduled: take what is
            # waiting before calling the inputs stale
            before = self._heard()
            executor.spin_once(timeout_sec=0.0)
            if self._heard() != before:
                continue
            self._watchdog_expired(now)
            next_check = now + self.period_ns
            while runtime.running() and self.last_arrival is not None \
                    and self.last_arrival < now and time.monotonic_ns() < next_check:
                executor.spin_once(timeout_sec=max(0.0, (next_check - time.monotonic_ns())
                                                   * 1e-9))
