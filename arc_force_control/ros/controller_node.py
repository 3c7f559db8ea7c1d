"""
The ARC controller node ``arc_controller``: joint states and wrench in, joint efforts out.

Subscribes ``/joint_states`` (sensor_msgs/JointState) and ``/ft_sensor/wrench``
(geometry_msgs/WrenchStamped, the force on the surface in the base frame); publishes
``/effort_controller/commands`` (std_msgs/Float64MultiArray, joint torques [N m] in the order
of the ``joints`` parameter) and ``/arc_controller/internals`` (see
:class:`~arc_force_control.ros.conversions.InternalsMessage`).

Timing (parameter ``timing``):

* ``lock_step``: the law computes once per sample, when it holds a joint state and a wrench
  with the same stamp, and uses that stamp as the sample's time. A sample it has already
  answered (a retransmission) gets the same command again without stepping the law.
* ``realtime``: a 500 Hz (``sample_period``) wall-clock timer runs the law on the latest
  inputs; the sample time advances by ``sample_period`` per tick from the first input's stamp.

Topic names are relative, so ``--ros-args -r __ns:=/robot1`` moves them all under /robot1;
in the root namespace they are the absolute names above.

The node only converts messages, holds parameters and calls
:class:`~arc_force_control.core.arc.ArcController`.
"""

from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from . import conversions as cv
from . import runtime
from .parameters import ParameterBridge
from .runtime import make_executor, QOS, spin
from ..core.arc import ArcController, ArcDiagnostics
from ..core.params import (CONTROLLER_NODE, ControllerConfig, ControllerNodeConfig,
                           GeometryConfig, NODE_SECTIONS, specs)
from ..core.safety import SafetyLayer

__all__ = ['ControllerNode', 'main', 'INTERNAL_NAMES', 'QOS']

#: Names of the values on /arc_controller/internals (the stamp carries t).
INTERNAL_NAMES = tuple(n for n in ArcDiagnostics._fields if n != 't')
#: Parameters fixed while the node runs: the robot, the sample period and the wiring.
READ_ONLY = (*specs(GeometryConfig), 'sample_period', *specs(ControllerNodeConfig),
             'theta_hat0', 'beta_hat0', 'mu_hat0', 'vartheta_hat0')


class ControllerNode(Node):
    """ROS wrapper of the ARC law; see the module docstring."""

    def __init__(self, **kwargs) -> None:
        super().__init__(CONTROLLER_NODE, **kwargs)
        self.params = ParameterBridge(self, NODE_SECTIONS[CONTROLLER_NODE], READ_ONLY,
                                      self._on_change)
        geometry = self.params.get(GeometryConfig)
        self.node_config = self.params.get(ControllerNodeConfig)
        self.controller = ArcController(geometry, self.params.get(ControllerConfig))
        self.joints = self.node_config.joints
        self.period_ns = int(round(self.controller.config.sample_period * 1e9))
        self.pub_cmd = self.create_publisher(Float64MultiArray, 'effort_controller/commands',
                                             QOS)
        self.pub_internals = self.create_publisher(JointState, '~/internals', QOS)
        self.internals = cv.InternalsMessage(INTERNAL_NAMES)
        self.create_subscription(JointState, 'joint_states', self._on_joint_state, QOS)
        self.create_subscription(WrenchStamped, 'ft_sensor/wrench', self._on_wrench, QOS)
        self.joint_state = None   # (stamp_ns, q, qd)
        self.wrench = None        # (stamp_ns, force_xy)
        self.last_stamp = None
        self.last_cmd = None
        self.samples = 0
        self.rejected = 0
        self.compute_s = 0.0
        self.tick_ns: list[int] = []
        self.stale = 0
        nc = self.node_config
        self.safety = SafetyLayer(nc.torque_limits, nc.input_timeout_samples, nc.safe_command)
        self.pub_status = self.create_publisher(DiagnosticArray, '~/status', QOS)
        self.used = (None, None)  # stamps of the joint state and wrench last computed on
        self.tick = 0
        self.t0_ns = None
        self.get_logger().info(
            f'mode {self.controller.config.mode}, timing {self.node_config.timing}, joints '
            f'{list(self.joints)}')

    # ------------------------------------------------------------------ parameters
    def _on_change(self, configs: dict) -> None:
        new = configs.get(ControllerConfig)
        if new is not None:
            self.controller.reconfigure(new)
            self.get_logger().info(f'parameters changed; mode {new.mode}')

    # ------------------------------------------------------------------ inputs
    def _on_joint_state(self, msg: JointState) -> None:
        try:
            q, qd = cv.joint_state_to_arrays(msg, self.joints)
            stamp = self._check_stamp(msg, self.joint_state)
        except cv.InputError as exc:
            self._reject(f'/joint_states rejected: {exc}')
            return
        self.joint_state = (stamp, q, qd)
        self._lock_step()

    def _on_wrench(self, msg: WrenchStamped) -> None:
        try:
            force = cv.wrench_to_force_xy(msg)
            stamp = self._check_stamp(msg, self.wrench)
        except cv.InputError as exc:
            self._reject(f'/ft_sensor/wrench rejected: {exc}')
            return
        self.wrench = (stamp, force)
        self._lock_step()

    @staticmethod
    def _check_stamp(msg, previous) -> int:
        stamp = cv.stamp_to_ns(msg.header.stamp)
        if previous is not None and stamp < previous[0]:
            raise cv.InputError(f'stamp goes backwards: {stamp * 1e-9:.6f} s after '
                                f'{previous[0] * 1e-9:.6f} s')
        return stamp

    def _reject(self, text: str) -> None:
        self.rejected += 1
        self.get_logger().warning(text, throttle_duration_sec=1.0)

    # ------------------------------------------------------------------ the law
    def _lock_step(self) -> None:
        if self.node_config.timing != 'lock_step' or self.joint_state is None \
                or self.wrench is None:
            return
        stamp = self.joint_state[0]
        if stamp != self.wrench[0]:
            return
        if stamp == self.last_stamp:  # a retransmitted sample: answer it again
            self.pub_cmd.publish(self.last_cmd)
            return
        if self.last_stamp is not None and \
                stamp - self.last_stamp > self.safety.timeout_samples * self.period_ns:
            # inputs were missing for longer than the watchdog allows: restart by (57)
            self.controller.request_restart()
            self._status(1, 'inputs resumed after a gap: the law restarts by (57)')
        self._compute(stamp, stamp)

    def _on_timer(self) -> None:
        if self.joint_state is None or self.wrench is None:
            return
        self.tick_ns.append(time.monotonic_ns())
        if self.t0_ns is None:
            self.t0_ns = self.joint_state[0]
        stamps = (self.joint_state[0], self.wrench[0])
        fresh = stamps[0] != self.used[0] and stamps[1] != self.used[1]
        if not fresh:
            self.stale += 1  # no new sample since the last tick
        t_ns = self.t0_ns + self.tick * self.period_ns
        self.tick += 1
        watch = self.safety.input_tick(fresh)
        if watch in ('trip', 'stale'):
            cmd = cv.make_effort_command(self.safety.safe())
            self.pub_cmd.publish(cmd)
            self.last_cmd = cmd
            if watch == 'trip':
                text = (f'watchdog: no new joint state and wrench for '
                        f'{self.safety.timeout_samples} samples; sending the safe command '
                        f'({self.safety.safe_command})')
                self.get_logger().warning(text)
                self._status(2, text)
            return
        if watch == 'recover':
            self.controller.request_restart()
            self.get_logger().info('watchdog: inputs are back; the law restarts by (57)')
            self._status(0, 'inputs are back; the law restarted by (57)')
        self._compute(t_ns, stamps[0])

    def run_realtime(self, executor) -> None:
        """
        Real-time mode: run the law every sample_period on the steady clock.

        A deadline loop rather than an rclpy timer: between deadlines the executor handles
        incoming messages (spin_once with the time left), the deadlines are absolute so the
        period does not drift, and a deadline missed altogether is skipped and counted.
        """
        period = self.period_ns
        deadline = None
        while runtime.running():
            if self.joint_state is None or self.wrench is None:
                executor.spin_once(timeout_sec=0.01)
                continue
            now = time.monotonic_ns()
            if deadline is None:
                deadline = now
            if now >= deadline:
                self._on_timer()
                deadline += period
                while deadline <= time.monotonic_ns():
                    deadline += period
                    self.tick += 1  # a slot missed: the sample time keeps the wall clock
            else:
                executor.spin_once(timeout_sec=(deadline - now) * 1e-9)

    def timing_report(self) -> str:
        """Real-time mode: the timer's period error and the samples it missed."""
        from ..analysis.metrics import period_statistics
        s = period_statistics(self.tick_ns, self.period_ns)
        return (f'timer: {s["periods"]} periods, |period - T| median {s["p50_error"] * 1e3:.3f}'
                f' ms, p99 {s["p99_error"] * 1e3:.3f} ms, max {s["max_error"] * 1e3:.3f} ms; '
                f'{s["missed"]} samples missed, {self.stale} ticks without a new input')

    def _compute(self, t_ns: int, stamp_ns: int) -> None:
        start = time.perf_counter()
        _, q, qd = self.joint_state
        t = t_ns * 1e-9
        force = self.wrench[1]
        contact = self.safety.contact(self.controller.normal_force(t, force))
        if contact == 'lost':
            text = 'contact lost (f_n >= 0): adaptation frozen until contact returns'
            self.get_logger().warning(text)
            self._status(1, text)
        elif contact == 'regained':
            self.controller.request_restart()
            self._status(0, 'contact regained: the law restarts by (57)')
        self.used = (self.joint_state[0], self.wrench[0])
        try:
            tau, diag = self.controller.step(t, q, qd, force, freeze=not self.safety.in_contact)
        except ValueError as exc:  # a non-finite torque: never sent
            self.safety.counters.non_finite_outputs += 1
            cmd = cv.make_effort_command(self.safety.safe())
            self.pub_cmd.publish(cmd)
            self.last_stamp, self.last_cmd = stamp_ns, cmd
            self._status(2, f'{exc}; safe command sent')
            return
        tau, clipped = self.safety.saturate(tau)
        cmd = cv.make_effort_command(tau)
        self.pub_cmd.publish(cmd)
        self.pub_internals.publish(self.internals.fill(diag[1:], t_ns))
        self.last_stamp, self.last_cmd = stamp_ns, cmd
        self.samples += 1
        if self.samples % 250 == 0 or (clipped and self.safety.counters.saturated == 1):
            self._status(1 if clipped else 0, 'torque saturated' if clipped else 'running')
        self.compute_s += time.perf_counter() - start

    def _status(self, level: int, message: str) -> None:
        """Publish the safety state on ~/status (diagnostic_msgs/DiagnosticArray)."""
        c = self.safety.counters
        values = {'samples': self.samples, 'inputs_rejected': self.rejected,
                  'saturated_samples': c.saturated, 'watchdog_trips': c.watchdog_trips,
                  'stale_samples': c.stale_samples, 'contact_losses': c.contact_losses,
                  'contact_lost_samples': c.contact_lost_samples,
                  'non_finite_outputs': c.non_finite_outputs,
                  'in_contact': self.safety.in_contact, 'watchdog_tripped': self.safety.tripped}
        status = DiagnosticStatus(level=bytes([level]), name='arc_controller', message=message,
                                  hardware_id='scara',
                                  values=[KeyValue(key=k, value=str(v)) for k, v in
                                          values.items()])
        arr = DiagnosticArray(status=[status])
        if self.joint_state is not None:
            arr.header.stamp = cv.ns_to_stamp(self.joint_state[0])
        self.pub_status.publish(arr)


def main(args=None) -> int:
    """Entry point of ``ros2 run arc_force_control controller_node``."""
    runtime.init(args)
    node = None
    try:
        node = ControllerNode()
        executor = make_executor(node)
        if node.node_config.timing == 'realtime':
            node.run_realtime(executor)
        else:
            spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: BLE001 - report configuration errors without a trace
        print(f'controller_node: {exc}', file=sys.stderr)
        return 1
    finally:
        if node is not None:
            c = node.safety.counters
            print(f'[arc_controller] {node.samples} samples computed in '
                  f'{node.compute_s:.3f} s, {node.rejected} inputs rejected, '
                  f'{c.saturated} saturated, {c.watchdog_trips} watchdog trips, '
                  f'{c.contact_losses} contact losses, {c.non_finite_outputs} non-finite '
                  'outputs', file=sys.stderr)
            if node.node_config.timing == 'realtime':
                print(f'[arc_controller] {node.timing_report()}', file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
