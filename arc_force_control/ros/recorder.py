"""
Record a run to MCAP the way rosbag2 does, so ``ros2 bag info/play`` and Foxglove open it.

* profile ``ros2``; one schema per type, encoding ``ros2msg`` (:mod:`.schemas`);
* channels with message encoding ``cdr`` and ``offered_qos_profiles`` metadata (the
  publishers' QoS in rosbag2's YAML, every key);
* each message's bytes as they came over DDS (``raw=True`` subscriptions: no re-serialization,
  none of the trailing garbage ``serialize_message`` leaves in these wheels);
* log_time = the sample's stamp in ns (header stamp, Clock time, and for an effort command
  the stamp of the sample it answers, carried in its layout: so also a retransmitted reply,
  a watchdog's safe command or a fallback is logged at its own sample). A message without a
  sample stamp gets the latest sample stamp seen: a command from a foreign publisher, a
  parameter event, whose stamp is its node's clock (wall time in a node without sim time),
  and a reference (stamped by whoever sent it): so each is logged at the sample it came in;
* zstd-compressed chunks, so a file cut short stays readable up to its last complete chunk;
* a metadata record ``arc_force_control`` with the run's scenario, controller mode and every
  parameter value of the nodes (read through their parameter services).

:class:`BagWriter` is the MCAP side; :class:`Recorder` subscribes and feeds it, inside the
``recorder_node`` executable or the ``arc-force-control run`` process.
"""

from __future__ import annotations

import importlib
import struct
import sys
import time
from typing import Iterable

from mcap.writer import CompressionType, Writer
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
import yaml

from .conversions import command_stamp_from_cdr, stamp_to_ns
from .schemas import message_definition
from ..core.config.params import CONTROLLER_NODE, SIM_NODE, TRUTH_TOPIC

__all__ = ['BagWriter', 'Recorder', 'RUN_TOPICS', 'ARM_TOPICS', 'qos_to_rosbag2', 'main',
           'METADATA_NAME', 'PARAMETER_EVENTS']

#: Every topic of a run, with its type.
RUN_TOPICS = {
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/ft_sensor/wrench': 'geometry_msgs/msg/WrenchStamped',
    '/effort_controller/commands': 'std_msgs/msg/Float64MultiArray',
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/arc_controller/internals': 'sensor_msgs/msg/JointState',
    '/parameter_events': 'rcl_interfaces/msg/ParameterEvent',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    '/arc_controller/reference/force': 'geometry_msgs/msg/WrenchStamped',
    '/arc_controller/reference/motion': 'trajectory_msgs/msg/JointTrajectory',
    TRUTH_TOPIC: 'sensor_msgs/msg/JointState',
}
#: The arm's run adds the path reference.
ARM_TOPICS = {
    '/arc_controller/reference/path': 'nav_msgs/msg/Path',
}
#: Topics stamped by their publisher's clock, not by a sample: logged at the latest sample.
PUBLISHER_STAMPED = frozenset({'/arc_controller/reference/force',
                               '/arc_controller/reference/motion',
                               '/arc_controller/reference/path'})
METADATA_NAME = 'arc_force_control'
#: rcl's topic of parameter changes.
PARAMETER_EVENTS = '/parameter_events'
INFINITE_NS = 9223372036854775807


def _duration(d) -> dict:
    ns = d.nanoseconds if hasattr(d, 'nanoseconds') else int(d)
    ns = min(int(ns), INFINITE_NS)
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def qos_to_rosbag2(profiles: Iterable[QoSProfile]) -> str:
    """Offered QoS profiles as rosbag2 writes them in ``offered_qos_profiles`` (YAML list)."""
    out = []
    for p in profiles:
        out.append({
            'history': p.history.name.lower(),
            'depth': int(p.depth),
            'reliability': p.reliability.name.lower(),
            'durability': p.durability.name.lower(),
            'deadline': _duration(p.deadline),
            'lifespan': _duration(p.lifespan),
            'liveliness': p.liveliness.name.lower(),
            'liveliness_lease_duration': _duration(p.liveliness_lease_duration),
            'avoid_ros_namespace_conventions': bool(p.avoid_ros_namespace_conventions),
        })
    return yaml.safe_dump(out, sort_keys=False)


class BagWriter:
    """An MCAP file with the ros2 profile: schemas, channels, messages, metadata."""

    def __init__(self, path: str, chunk_size: int = 1 << 20) -> None:
        self.path = path
        self._file = open(path, 'wb')
        self._writer = Writer(self._file, chunk_size=chunk_size,
                              compression=CompressionType.ZSTD)
        self._writer.start(profile='ros2', library='arc_force_control recorder')
        self._schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}
        self.count = 0
        self._closed = False

    def add_channel(self, topic: str, type_name: str, offered_qos: str) -> int:
        """Register ``topic`` of ``type_name`` ('pkg/msg/Type') once; returns its channel id."""
        if topic in self.channels:
            return self.channels[topic]
        schema = self._schemas.get(type_name)
        if schema is None:
            schema = self._writer.register_schema(
                name=type_name, encoding='ros2msg',
                data=message_definition(type_name).encode())
            self._schemas[type_name] = schema
        cid = self._writer.register_channel(topic=topic, message_encoding='cdr',
                                            schema_id=schema,
                                            metadata={'offered_qos_profiles': offered_qos})
        self.channels[topic] = cid
        return cid

    def write(self, channel_id: int, log_time_ns: int, data: bytes) -> None:
        """Add one message's CDR bytes at ``log_time_ns``."""
        self._writer.add_message(channel_id=channel_id, log_time=log_time_ns, data=data,
                                 publish_time=log_time_ns, sequence=self.count)
        self.count += 1

    def metadata(self, name: str, data: dict) -> None:
        """Add a metadata record (string keys and values)."""
        self._writer.add_metadata(name, {str(k): str(v) for k, v in data.items()})

    def close(self) -> None:
        """Write the summary and footer: the file is complete."""
        if not self._closed:
            self._closed = True
            self._writer.finish()
            self._file.close()


def _msg_class(type_name: str):
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


class Recorder:
    """
    Raw subscriptions to the run's topics, written to a :class:`BagWriter`.

    Parameters
    ----------
    node : rclpy Node
        The node that owns the subscriptions (the recorder node, or the run's monitor).
    writer : BagWriter
    topics : {topic: type name}
    on_message : callable(topic, data, log_time_ns), optional
        Also called for every message (the run's monitor keeps the internals).

    """

    def __init__(self, node: Node, writer: BagWriter, topics: dict | None = None,
                 on_message=None) -> None:
        self.node = node
        self.writer = writer
        self.topics = dict(topics or RUN_TOPICS)
        self.on_message = on_message
        self.last_stamp = 0
        self.subscriptions = {}
        self.add(self.topics)

    def add(self, topics: dict) -> None:
        """Subscribe to more ``topics`` ({topic: type name}) from now on."""
        from .runtime import QOS
        for topic, type_name in topics.items():
            if topic in self.subscriptions:
                continue
            self.topics[topic] = type_name
            cls = _msg_class(type_name)
            self.subscriptions[topic] = self.node.create_subscription(
                cls, topic, self._callback(topic, type_name, cls), QOS, raw=True)

    def matched(self, topics: Iterable[str]) -> bool:
        """Whether each of ``topics`` has a matched publisher."""
        return all(self.subscriptions[t].get_publisher_count() > 0 for t in topics)

    def _callback(self, topic: str, type_name: str, cls):
        stamp_of = (_stamp_reader(type_name) if topic not in PUBLISHER_STAMPED
                    else lambda data, cls: None)

        def on_data(data: bytes) -> None:
            cid = self.writer.channels.get(topic)
            if cid is None:
                infos = self.node.get_publishers_info_by_topic(topic)
                cid = self.writer.add_channel(topic, type_name,
                                              qos_to_rosbag2(i.qos_profile for i in infos))
            stamp = stamp_of(data, cls)
            if stamp is None:
                stamp = self.last_stamp
            self.last_stamp = max(self.last_stamp, stamp)
            self._emit(topic, cid, data, stamp)
        return on_data

    def _emit(self, topic: str, cid: int, data: bytes, stamp: int) -> None:
        self.writer.write(cid, stamp, data)
        if self.on_message is not None:
            self.on_message(topic, data, stamp)

    def record_parameters(self, executor, node_names: Iterable[str],
                          timeout: float = 10.0, attempts: int = 3) -> dict:
        """
        Read every parameter of ``node_names`` through their services.

        Returns {'node.param': value as JSON text}; ``executor`` is the one spinning the node.
        A call without an answer is made again, up to ``attempts`` times: a node whose
        service has not matched this client's reader yet drops its response ("failed to
        send response"), which happens on a loaded machine while the run starts. A node
        that never answers gets ``node.error`` instead of its parameters.
        """
        import json
        from rclpy.parameter import parameter_value_to_python
        from rclpy.parameter_client import AsyncParameterClient

        def call(make):
            for _ in range(attempts):
                future = make()
                executor.spin_until_future_complete(future,
                                                    timeout_sec=max(timeout / attempts, 2.0))
                if future.result() is not None:
                    return future.result()
                future.cancel()
            return None
        values = {}
        for name in node_names:
            client = AsyncParameterClient(self.node, name)
            if not client.wait_for_services(timeout_sec=timeout):
                values[f'{name}.error'] = 'parameter services did not answer'
                continue
            listed = call(client.list_parameters)
            if listed is None:
                values[f'{name}.error'] = 'list_parameters did not answer'
                continue
            names = sorted(listed.result.names)
            got = call(lambda: client.get_parameters(names))
            if got is None:
                values[f'{name}.error'] = 'get_parameters did not answer'
                continue
            for pname, v in zip(names, got.values):
                value = parameter_value_to_python(v)
                if not isinstance(value, (str, bool, int, float)):
                    value = list(value)
                values[f'{name}.{pname}'] = json.dumps(value)
        return values


#: Types whose first field is a builtin_interfaces/Time (directly, or as std_msgs/Header's
#: first field): their stamp is the first 8 bytes after the 4-byte CDR encapsulation header.
TIME_FIRST = frozenset({'sensor_msgs/msg/JointState', 'geometry_msgs/msg/WrenchStamped',
                        'diagnostic_msgs/msg/DiagnosticArray',
                        'rosgraph_msgs/msg/Clock'})
_TIME_LE, _TIME_BE = struct.Struct('<iI'), struct.Struct('>iI')


def _stamp_reader(type_name: str):
    """
    Return a function (data, cls) -> stamp ns, or None for a stampless type.

    Only the leading Time (int32 sec, uint32 nanosec) is read, at its fixed place after the
    encapsulation header whose second byte tells the byte order; the bytes written to the bag
    are the ones received. Any other type is decoded by rclpy.
    """
    if type_name == 'std_msgs/msg/Float64MultiArray':
        return lambda data, cls: command_stamp_from_cdr(data)
    if type_name == 'rcl_interfaces/msg/ParameterEvent':
        return lambda data, cls: None  # stamped by its node's clock, not the sample's
    if type_name in TIME_FIRST:
        def leading_time(data, cls):
            sec, nsec = (_TIME_LE if data[1] == 1 else _TIME_BE).unpack_from(data, 4)
            return sec * 1_000_000_000 + nsec
        return leading_time
    return lambda data, cls: stamp_to_ns(deserialize_message(data, cls).header.stamp)


def main(args=None) -> int:
    """
    Entry point of ``recorder_node``: record the run's topics to the file of ``output``.

    Parameters: ``output`` (the .mcap path), ``topics`` (default: every topic of a run),
    ``chunk_size`` (bytes), ``describe_nodes`` (nodes whose parameters go into the metadata).
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from .runtime import make_executor
    from . import runtime
    runtime.init(args)
    node = rclpy.create_node('arc_recorder')
    writer = None
    try:
        output = node.declare_parameter('output', 'run.mcap').value
        topics = list(node.declare_parameter('topics', list(RUN_TOPICS)).value)
        chunk = int(node.declare_parameter('chunk_size', 1 << 20).value)
        describe = list(node.declare_parameter('describe_nodes',
                                               [CONTROLLER_NODE, SIM_NODE]).value)
        unknown = [t for t in topics if t not in RUN_TOPICS]
        if unknown:
            raise ValueError(f'no known type for topic(s) {unknown}')
        writer = BagWriter(output, chunk)
        recorder = Recorder(node, writer, {t: RUN_TOPICS[t] for t in topics})
        node.get_logger().info(f'recording {len(topics)} topics to {output}')
        executor = make_executor(node)
        described = False
        start = time.monotonic()
        while runtime.running():
            executor.spin_once(timeout_sec=0.1)
            if not described and (writer.count > 0 or time.monotonic() - start > 5.0):
                writer.metadata(METADATA_NAME,
                                recorder.record_parameters(executor, describe, 5.0))
                described = True
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:  # noqa: BLE001
        print(f'recorder_node: {exc}', file=sys.stderr)
        return 1
    finally:
        if writer is not None:
            writer.close()
            print(f'[arc_recorder] {writer.count} messages in {writer.path}', file=sys.stderr)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
