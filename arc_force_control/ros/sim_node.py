"""
The simulated robot ``arc_sim`` of every robot: its plant pressing on its surface, as a node.

The parameter ``robot`` picks the plant: ``scara`` (the SCARA-plus-surface of Section IV,
:class:`~arc_force_control.core.plant.scara_simulate.Simulator`, the code ``simulate()`` runs) or
an arm (``ur5e``, ``panda``: the MuJoCo arm on its table,
:class:`~arc_force_control.core.plant.mujoco_simulate.ArmSimulator`, the offline arm loop's plant,
built by the same parameters). Each sample it publishes, with one stamp:

* ``joint_states``: the robot's joints by name (positions and velocities through the encoder
  model of the sensor section; efforts: the torque held);
* ``ft_sensor/wrench``: what the force sensor reads. The SCARA's: the force the end effector
  exerts on the surface, base frame, in the ``frame_id`` frame (its planar sensor: z and the
  moment zero). An arm's: the wrist F/T sensor in its own frame (``ft_frame``), the force and
  the moment the robot side exerts on the tool side, the probe's and the payload's weight
  and inertia included, as a real sensor at the flange reports it. Both through the sensor
  section's stages (bandwidth, bias, delay, noise, quantization);
* ``/clock`` (rosgraph_msgs/Clock, the simulated time);
* ``~/truth`` (sensor_msgs/JointState by name, as the controller's internals; with
  ``publish_truth``): the plant's exact values
  (:func:`~arc_force_control.core.plant.scara_simulate.truth_names`), what a run is scored by.

An arm's sim also publishes its URDF on ``/robot_description``, latched, as
robot_state_publisher does, and starts held at rest by the torque that balances gravity and
the table. It takes ``effort_controller/commands`` with one torque per joint (the URDF's
order on an arm) and holds it over the next sample.

Timing (parameter ``timing``):

* ``lock_step`` (default): publish sample k, wait for the controller's command, integrate
  [t_k, t_k + T], repeat. A command counts as the reply only if its layout carries the stamp
  of sample k (see :mod:`.conversions`): a retransmitted reply to an earlier sample, or an
  unstamped command from a second publisher, is discarded with a counted warning, so neither
  shifts the run by one sample. A reply that does not come within ``reply_timeout`` ends the
  run with an error (exit status 1). Deterministic and as fast as the two processes allow.
* ``realtime``: the plant advances one sample per sample period of wall time (steady
  clock, absolute deadlines) with the latest command; a command older than
  ``command_timeout`` is no longer applied (zero torque instead), and the sim says so.

The node exits when ``duration`` of simulated time has passed. Topic names are relative
(``__ns`` applies) except ``/clock``, which ROS time always reads from the root.
"""

from __future__ import annotations

import sys
import time

from geometry_msgs.msg import WrenchStamped
import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from . import conversions as cv
from . import runtime
from .parameters import declare_robot, ParameterBridge, refuse_other_robot
from .robot_description import publish_robot_description
from .runtime import make_executor, Phases, QOS, QOS_COMMANDS
from ..cdr import decode_command
from ..core.config.params import (GeometryConfig, NODE_SECTIONS, PlantConfig, ScaraSimConfig,
                                  SensorConfig, SIM_NODE, SimNodeConfig, specs)
from ..core.config.urdf_params import ArmConfig, ArmPlantConfig, ArmSensorConfig, ArmSimConfig
from ..core.plant.scara_simulate import Simulator, truth_names

__all__ = ['SimNode', 'RunError', 'main']

#: The SCARA's parameters fixed while the node runs (the plant's others are live).
SCARA_READ_ONLY = ('l1', 'l2', 'd', 'phi_mean', 'phi_amplitude', 'phi_rate', 'scenario',
                   'sample_period', 'initial_r_p', 'initial_f_n', 'joints', 'frame_id',
                   'timing', 'realtime_priority', 'cpu_affinity', 'seed', 'stamp_epoch')
#: An arm's parameter sections (all read-only: the MuJoCo plant is built once).
ARM_SIM_SECTIONS = (ArmConfig, ArmPlantConfig, ArmSensorConfig, ArmSimConfig, SimNodeConfig)


class RunError(RuntimeError):
    """The run cannot go on: no controller, or a command that did not come in time."""


class SimNode(Node):
    """ROS clock around the plant; see the module docstring."""

    EXECUTABLE = 'sim_node'

    def __init__(self, default_robot: str = 'scara', **kwargs) -> None:
        self._default_robot = default_robot
        super().__init__(SIM_NODE, **kwargs)
        self._build_plant()
        self.epoch_ns = int(round(self.node_config.stamp_epoch * 1e9))
        self.pub_clock = self.create_publisher(ClockMsg, '/clock', QOS)
        self.pub_js = self.create_publisher(JointState, 'joint_states', QOS)
        self.pub_wrench = self.create_publisher(WrenchStamped, 'ft_sensor/wrench', QOS)
        self.sub_cmd = self.create_subscription(Float64MultiArray,
                                                'effort_controller/commands',
                                                self._on_command_data, QOS_COMMANDS,
                                                raw=True)
        self.loop_start = time.monotonic()
        self.wait_s = 0.0         # lock-step: time spent waiting for commands
        # the torque held over the current sample: an arm starts held at rest by the torque
        # that balances gravity and the table (a SCARA's plant by none)
        self.tau = tuple(float(v) for v in self.sim.holding)
        self.reply = None         # the command received for the current sample
        self.reply_time = None    # realtime: when the latest command came (monotonic s)
        self.bad_commands = 0
        self.mismatched = 0       # lock-step: commands that did not answer the current sample
        self.retransmissions = 0  # lock-step: samples published again, their reply late
        self._warn_after = 0.0
        self.phases = Phases()
        self.reply_stamp = None   # the sample stamp the newest command carries
        self.reply_ns = None      # when it came (monotonic ns)
        self.meter = None         # real time: the loop's period statistics
        self.overruns = 0         # real time: sample slots skipped, the loop a period late
        self.late = 0             # real time: samples advanced without their own reply
        self.latency = runtime.Histogram()  # real time: publish to reply
        self.stale_samples = 0    # realtime: samples run with zero torque, the command too old
        self._stale = False
        self.done = False
        runtime.log_os_setting(self, runtime.set_cpu_affinity(self.node_config.cpu_affinity))
        self.get_logger().info(
            f'scenario {self.scenario}, timing {self.node_config.timing}, '
            f'duration {self.node_config.duration:g} s')

    def _build_plant(self) -> None:
        """Build the robot's plant and its messages from the robot's parameter sections."""
        self.robot = declare_robot(self, self._default_robot)
        scara = NODE_SECTIONS[SIM_NODE]
        arm = ARM_SIM_SECTIONS
        refuse_other_robot(self, self.robot, *((scara, arm) if self.robot == 'scara'
                                               else (arm, scara)))
        if self.robot == 'scara':
            self.params = ParameterBridge(self, NODE_SECTIONS[SIM_NODE], SCARA_READ_ONLY,
                                          self._on_change)
            self.sim = Simulator(self.params.get(GeometryConfig), self.params.get(PlantConfig),
                                 self.params.get(SensorConfig))
            ports = self.params.get(ScaraSimConfig)
            joints, frame_id = ports.joints, ports.frame_id
            self.sample_period = self.sim.config.sample_period
            self.pub_description = None
        else:
            self.params = ParameterBridge(self, ARM_SIM_SECTIONS,
                                          [n for cls in ARM_SIM_SECTIONS for n in specs(cls)])
            from ..core.plant.mujoco_simulate import ArmSimulator   # MuJoCo: the arms' extra
            arm, start = self.params.get(ArmConfig), self.params.get(ArmSimConfig)
            urdf = arm.load_urdf()
            self.sim = ArmSimulator(arm, self.params.get(ArmPlantConfig), start.sample_period,
                                    start.initial_f_n, self.params.get(ArmSensorConfig), urdf,
                                    start.initial_gap)
            joints, frame_id = self.sim.model.joint_names, arm.ft_frame
            self.sample_period = start.sample_period
            # the URDF on /robot_description, latched, as robot_state_publisher does
            self.pub_description = publish_robot_description(self, urdf)
        self.node_config = self.params.get(SimNodeConfig)
        self.scenario = self.sim.config.scenario
        self.n_joints = len(joints)
        self.messages = cv.SampleMessages(joints, frame_id)
        self.truth = cv.InternalsMessage(truth_names(self.n_joints))
        self.pub_truth = (self.create_publisher(JointState, '~/truth', QOS)
                          if self.node_config.publish_truth else None)

    def _on_change(self, configs: dict) -> None:
        if PlantConfig in configs:
            self.sim.reconfigure(configs[PlantConfig])
        if SimNodeConfig in configs:
            self.node_config = configs[SimNodeConfig]

    def _on_command_data(self, data: bytes) -> None:
        """Take a command from its CDR bytes (see conversions.decode_raw)."""
        start = time.perf_counter()
        try:
            msg = cv.decode_raw(data, decode_command, Float64MultiArray)
        except cv.InputError as exc:
            self.bad_commands += 1
            self.get_logger().warning(f'command rejected: {exc}', throttle_duration_sec=1.0)
            return
        self._take_command(msg)
        self.phases.add('receive', time.perf_counter() - start)

    def _take_command(self, msg: Float64MultiArray) -> None:
        try:
            tau = cv.effort_command_to_tau(msg, self.n_joints)
        except cv.InputError as exc:
            self.bad_commands += 1
            self.get_logger().warning(f'command rejected: {exc}', throttle_duration_sec=1.0)
            return
        stamp = cv.command_stamp(msg)
        if self.node_config.timing == 'lock_step':
            if stamp != self.stamp_ns:
                self.mismatched += 1
                now = time.monotonic()
                if now >= self._warn_after:  # at most once a second, cheap otherwise
                    self._warn_after = now + 1.0
                    got = 'no stamp' if stamp is None else f'stamp {stamp * 1e-9:.6f} s'
                    self.get_logger().warning(
                        f'command discarded: {got}, not the reply to the sample of '
                        f'{self.sim.t:.6f} s ({self.mismatched} so far)')
                return
        self.reply = tau
        self.reply_stamp = stamp
        self.reply_ns = time.monotonic_ns()
        self.reply_time = self.reply_ns * 1e-9

    @property
    def stamp_ns(self) -> int:
        """Return the current sample's stamp [ns]: stamp_epoch plus the simulated time."""
        return self.epoch_ns + self.sim.stamp_ns

    @property
    def samples(self) -> int:
        """Return the number of the last sample of the run."""
        return int(round(self.node_config.duration / self.sample_period))

    def publish_sample(self) -> None:
        """
        Publish the wrench, /joint_states, /clock and the truth of the current sample.

        The controller's two inputs go first: it computes as soon as both are in, while the
        clock message (which only moves ROS time forward) follows.
        """
        q, qd = self.sim.measured_joints()
        force, torque = self.sim.measured_wrench()
        m = self.messages
        m.fill(q, qd, self.tau, force, torque, self.stamp_ns)
        self.pub_wrench.publish(m.wrench)
        self.pub_js.publish(m.joint_state)
        self.pub_clock.publish(m.clock)
        if self.pub_truth is not None:
            self.pub_truth.publish(self.truth.fill(self.sim.truth(), self.stamp_ns))

    # ------------------------------------------------------------------ lock-step
    def _controller_connected(self) -> bool:
        c = self.node_config
        return (self.pub_js.get_subscription_count() >= c.min_subscribers
                and self.pub_wrench.get_subscription_count() >= c.min_subscribers
                and self.pub_clock.get_subscription_count() >= c.clock_subscribers
                and self.sub_cmd.get_publisher_count() > 0
                and (self.pub_truth is None
                     or self.pub_truth.get_subscription_count() >= c.truth_subscribers))

    def _wait_connected(self, executor) -> None:
        timeout = self.node_config.start_timeout
        deadline = time.monotonic() + timeout
        while not self._controller_connected():
            if not runtime.running():
                raise ExternalShutdownException()
            if time.monotonic() > deadline:
                raise RunError(f'no controller on /joint_states, /ft_sensor/wrench and '
                               f'/effort_controller/commands within {timeout:g} s '
                               '(is arc_controller running with the same ROS_DOMAIN_ID?)')
            executor.spin_once(timeout_sec=0.02)
        self.get_logger().info('controller connected: running')

    def _wait_reply(self, executor, timeout: float, what: str) -> None:
        """
        Spin until the reply to the current sample has come.

        After ``retransmit_after`` without it the sample is published again (the controller
        answers a sample it has seen with the same command): a reply lost among another
        publisher's messages costs time, not the run.
        """
        start = time.perf_counter()
        now = time.monotonic()
        deadline = now + timeout
        every = self.node_config.retransmit_after
        resend = now + every
        while self.reply is None:
            if not runtime.running():
                raise ExternalShutdownException()
            now = time.monotonic()
            if now >= deadline:
                raise RunError(what)
            if now >= resend:
                self.retransmissions += 1
                self.publish_sample()
                resend = now + every
            executor.spin_once(timeout_sec=min(deadline, resend) - now)
        self.wait_s += time.perf_counter() - start

    def run_lock_step(self, executor) -> None:
        """Run every sample in lock-step with the controller; raises RunError on a timeout."""
        cfg = self.node_config
        self._wait_connected(executor)
        self.reply = None
        self.loop_start = time.monotonic()
        self.publish_sample()
        self._wait_reply(executor, cfg.start_timeout,
                         f'no command for the first sample within {cfg.start_timeout:g} s')
        phases, clock = self.phases, time.perf_counter
        phases.start()
        while self.sim.k < self.samples:
            self.tau, self.reply = self.reply, None
            t0 = clock()
            self.sim.advance(self.tau)
            self.sim.output()  # the sample's sensors (cached for publishing)
            t1 = clock()
            self.publish_sample()
            phases.add('integrate', t1 - t0)
            phases.add('publish', clock() - t1)
            self._wait_reply(executor, cfg.reply_timeout,
                             f'no command for sample {self.sim.k} (t = {self.sim.t:.3f} s) '
                             f'within {cfg.reply_timeout:g} s: the controller stopped or '
                             'fell behind')
        self.done = True

    # ------------------------------------------------------------------ real time
    def run_realtime(self, executor) -> None:
        """
        Once the controller is connected, advance one sample per sample_period of wall time.

        A deadline loop on the steady clock (absolute deadlines, no drift). Between deadlines
        the executor takes the commands; as soon as the reply to the current sample is in,
        the plant is integrated over the sample with it, so at the deadline only the next
        sample's publishing is left. A reply still missing at the deadline: the newest
        command is held (zero once older than ``command_timeout``) and the sample counts as
        late. A deadline missed by more than a period is not caught up with a burst of
        samples: the slots are skipped and counted.
        """
        self._wait_connected(executor)
        runtime.log_os_setting(self, runtime.set_realtime_priority(
            self.node_config.realtime_priority))
        period = int(round(self.sample_period * 1e9))
        self.meter = runtime.PeriodMeter(period)
        collector = runtime.RealtimeGC()
        collector.start()
        clock = time.monotonic_ns
        try:
            self.loop_start = time.monotonic()
            self.publish_sample()
            published = clock()
            self.meter.tick(published)
            deadline = published + period
            while runtime.running() and self.sim.k < self.samples:
                advanced = False
                while True:  # until the deadline; integrate once this sample's reply is in
                    if not advanced and self.reply_stamp == self.stamp_ns:
                        self.latency.add(self.reply_ns - published)
                        self.tau = self._realtime_command()
                        self.sim.advance(self.tau)
                        self.sim.output()  # the next sample's sensors, ready to publish
                        advanced = True
                        collector.idle()
                    left = deadline - clock()
                    if left <= 0:
                        break
                    if advanced:
                        time.sleep(left * 1e-9)
                        break
                    executor.spin_once(timeout_sec=left * 1e-9)
                if not advanced:  # the reply did not come in time
                    self.late += 1
                    self.tau = self._realtime_command()
                    self.sim.advance(self.tau)
                now = clock()
                if now - deadline >= period:  # a whole period late: skip the slots, no burst
                    skipped = (now - deadline) // period
                    self.overruns += skipped
                    deadline += skipped * period
                self.publish_sample()
                published = clock()
                self.meter.tick(published)
                deadline += period
        finally:
            collector.stop()
        self.done = self.sim.k >= self.samples

    def _realtime_command(self) -> tuple:
        """Return the latest command, or zero torque once older than ``command_timeout``."""
        age = None if self.reply_time is None else time.monotonic() - self.reply_time
        limit = self.node_config.command_timeout
        if age is not None and age <= limit:
            if self._stale:
                self._stale = False
                self.get_logger().info('commands are back')
            return self.reply
        if self.reply_time is not None:
            self.stale_samples += 1
            if not self._stale:
                self._stale = True
                self.get_logger().warning(
                    f'the last command is {age:.3f} s old (command_timeout {limit:g} s): '
                    'applying zero torque until a new one comes')
        return (0.0,) * self.n_joints

    def flush(self, timeout: float = 2.0) -> None:
        """
        Wait (at most ``timeout`` [s]) until every reliable reader has the samples sent.

        The run's last samples are still on their way when it ends; a process that exits
        drops what it has not delivered, and a recorder that lags (a loaded machine) would
        then miss the run's tail.
        """
        end = time.monotonic() + timeout
        for pub in (self.pub_truth, self.pub_js, self.pub_wrench, self.pub_clock):
            left = end - time.monotonic()
            if pub is not None and left > 0.0:
                pub.wait_for_all_acked(Duration(seconds=left))

    def timing_report(self) -> str:
        """Real time: the loop's period error, its skipped slots and the late replies."""
        loop = self.meter.report() if self.meter is not None else 'not started'
        lat = self.latency
        return (f'real time: {loop}; {self.overruns} slots skipped; {self.late} samples '
                f'advanced without their own reply; {self.stale_samples} with a stale '
                f'command; reply latency median {lat.percentile(50) * 1e3:.3f} ms, p99 '
                f'{lat.percentile(99) * 1e3:.3f} ms, max {lat.max_ns * 1e-6:.3f} ms')


def main(args=None, default_robot: str = 'scara') -> int:
    """Entry point of ``ros2 run arc_force_control sim_node``."""
    name = SimNode.EXECUTABLE
    runtime.init(args)
    node = None
    rc = 0
    try:
        node = SimNode(default_robot)
        executor = make_executor(node)
        if node.node_config.timing == 'lock_step':
            node.run_lock_step(executor)
        else:
            node.run_realtime(executor)
        if node.done:
            node.flush()
            node.get_logger().info(
                f'run complete: {node.sim.k + 1} samples, t = {node.sim.t:.3f} s, '
                f'{time.monotonic() - node.loop_start:.3f} s wall, of which '
                f'{node.wait_s:.3f} s waiting for the controller; {node.mismatched} commands '
                f'discarded, {node.retransmissions} samples retransmitted, '
                f'{node.stale_samples} samples with a stale command')
            if node.node_config.timing == 'lock_step':
                node.get_logger().info(f'time per sample: {node.phases.report(node.sim.k)}')
            else:
                node.get_logger().info(node.timing_report())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RunError as exc:
        print(f'{name}: {exc}', file=sys.stderr)
        rc = 1
    except Exception as exc:  # noqa: BLE001 - configuration errors: a message, no trace
        print(f'{name}: {exc}', file=sys.stderr)
        rc = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


def main_arm(args=None) -> int:
    """Entry point of ``arm_sim_node``, an old name: ``sim_node``, robot ur5e unless set."""
    print('arm_sim_node is an old name of sim_node (robot ur5e unless the robot parameter '
          'says otherwise); run sim_node with -p robot:=ur5e or panda', file=sys.stderr)
    return main(args, default_robot='ur5e')


if __name__ == '__main__':
    sys.exit(main())
