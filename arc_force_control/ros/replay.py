"""
Republish a bag on its topics, like ``ros2 bag play``: ``arc-force-control replay BAG``.

Each channel gets a publisher of its schema's type with the reliability and durability of its
``offered_qos_profiles``; messages go out as recorded (their CDR bytes, no re-serialization) at
their log times scaled by ``rate``. A bag with a ``/clock`` channel replays it; one without
gets ``/clock`` from the log times.

Before it exits it waits (2 s at most per topic) until every reliable reader acknowledged
what was published, so the bag's last messages are not lost on the way out.

Command topics (:data:`COMMAND_TOPICS`, the joint efforts) are not republished unless named
in ``topics``: replayed torques reaching a live robot's forward command controller would move
it.
"""

from __future__ import annotations

import importlib
import time

from mcap.reader import make_reader
import yaml

__all__ = ['replay', 'COMMAND_TOPICS']

#: Topics that command a robot: left out of a replay unless asked for by name.
COMMAND_TOPICS = ('/effort_controller/commands',)


def _msg_class(type_name: str):
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def _qos(metadata: dict):
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    qos = QoSProfile(depth=1000)
    try:
        profiles = yaml.safe_load(metadata.get('offered_qos_profiles', '')) or []
    except yaml.YAMLError:
        profiles = []
    if profiles:
        p = profiles[0]
        if p.get('reliability') == 'best_effort':
            qos.reliability = ReliabilityPolicy.BEST_EFFORT
        if p.get('durability') == 'transient_local':
            qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    return qos


def select_topics(available, topics=None) -> list:
    """
    Return the topics of a bag to republish.

    ``topics`` None: every topic but :data:`COMMAND_TOPICS`; else exactly those named (a
    name the bag does not have is an error).
    """
    available = list(available)
    if topics is None:
        return [t for t in available if t not in COMMAND_TOPICS]
    missing = sorted(set(topics) - set(available))
    if missing:
        raise ValueError(f'the bag has no topic(s) {", ".join(missing)}; it has '
                         f'{", ".join(sorted(available))}')
    return [t for t in available if t in topics]


def replay(path: str, rate: float = 1.0, progress=None, wait_for_subscribers: int = 0,
           wait_timeout: float = 30.0, topics=None) -> int:
    """
    Publish the messages of the bag at ``path``; returns the number published.

    ``rate`` scales time: 2.0 plays twice as fast, 0 or inf as fast as possible. ``topics``
    selects what is published (see :func:`select_topics`: by default everything but the
    command topics). With ``wait_for_subscribers`` = N, playing starts once the bag's
    publishers have N matched subscriptions in all (counted by the publishers, so the first
    message reaches them), or fails after ``wait_timeout`` seconds.
    """
    import rclpy
    from rosgraph_msgs.msg import Clock

    from .conversions import make_clock
    rclpy.init(args=[])
    node = rclpy.create_node('arc_replay')
    published = 0
    try:
        with open(path, 'rb') as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                raise ValueError(f'{path}: no summary (a bag cut short); analyze reads it, '
                                 'replay needs a complete bag')
            chosen = set(select_topics({ch.topic for ch in summary.channels.values()},
                                       topics))
            pubs = {}
            for cid, ch in summary.channels.items():
                if ch.topic not in chosen:
                    continue
                schema = summary.schemas[ch.schema_id]
                pubs[cid] = node.create_publisher(_msg_class(schema.name), ch.topic,
                                                  _qos(ch.metadata))
            has_clock = '/clock' in chosen
            clock_pub = None if has_clock else node.create_publisher(Clock, '/clock', 10)
            deadline = time.monotonic() + wait_timeout
            while sum(p.get_subscription_count() for p in pubs.values()) < wait_for_subscribers:
                if time.monotonic() > deadline:
                    raise ValueError(f'fewer than {wait_for_subscribers} subscriber(s) on the '
                                     f'topics of {path} after {wait_timeout:g} s')
                time.sleep(0.02)
            time.sleep(0.5)  # let subscribers that are starting match before the first message
            t0_wall, t0_log = time.monotonic(), None
            for _, channel, message in reader.iter_messages(topics=sorted(chosen),
                                                            log_time_order=True):
                if t0_log is None:
                    t0_log = message.log_time
                if rate and rate != float('inf'):
                    due = t0_wall + (message.log_time - t0_log) * 1e-9 / rate
                    delay = due - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                if clock_pub is not None:
                    clock_pub.publish(make_clock(message.log_time))
                pubs[channel.id].publish(bytes(message.data))
                published += 1
                if progress and published % 5000 == 0:
                    t = (message.log_time - t0_log) * 1e-9
                    progress(f'{published} messages, t = {t:.2f} s')
                if not rclpy.ok():
                    break
            # reliable readers get the tail too: the last messages may still be in flight
            # when the loop ends, and destroying the node would drop them
            from rclpy.duration import Duration
            for pub in [*pubs.values(), *([clock_pub] if clock_pub is not None else [])]:
                pub.wait_for_all_acked(Duration(seconds=2.0))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return published
