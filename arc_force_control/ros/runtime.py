"""
Process plumbing shared by the nodes: the executor, the spin loop, the DDS environment.

Pitfalls of the Jazzy pip wheels (docs/design.md): ``spin()`` without a timeout can miss
SIGINT/SIGTERM, so the loop is ``spin_once(timeout_sec=...)`` while ``rclpy.ok()``; after a
signal ``rclpy.try_shutdown()`` is the safe call.
"""

from __future__ import annotations

import os
import signal

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy

__all__ = ['make_executor', 'spin', 'ros_environment', 'QOS', 'QOS_LATEST', 'QOS_COMMANDS',
           'init',
           'running']

#: QoS of the publishers and the recorder: reliable, keep-last 1000 samples (2 s). A reader
#: that falls behind for a while (a recorder writing a chunk) catches up without a loss: with
#: reliable keep-last, a writer whose history is full drops its oldest sample even if a reader
#: has not acknowledged it.
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
#: QoS of the control path's subscriptions (the controller's joint states and wrench, the
#: sim's commands): reliable, keep-last 1. The law must act on the newest sample only: a
#: backlog of stale measurements or torques is dropped, never worked through. One is enough:
#: in lock-step one message per topic is outstanding at a time, and in real time only the
#: newest matters.
QOS_LATEST = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
#: QoS of the sim's command subscription: keep-last 10. The sim never works through them
#: (lock-step takes only the reply stamped with its sample, real time only the newest), but
#: with a second publisher on the topic a depth of 1 could let its messages overwrite the
#: reply before the sim takes it, and the run would stall.
QOS_COMMANDS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def make_executor(*nodes):
    """Return the executor holding ``nodes``: EventsExecutor unless ARC_EXECUTOR=single."""
    if os.environ.get('ARC_EXECUTOR', 'events') == 'single':
        executor = SingleThreadedExecutor()
    else:
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    return executor


_stop_requested = False


def init(args=None) -> None:
    """
    rclpy.init, with SIGINT and SIGTERM turned into a stop request the loops check.

    rclpy's own handlers re-raise KeyboardInterrupt wherever the main thread is, often inside
    a callback, which the executor then reports as a fatal callback error. Here a signal only
    sets a flag: the node finishes the callback it is in and leaves its loop at the next
    check (at most one spin_once timeout later), then shuts down.
    """
    global _stop_requested
    from rclpy.signals import SignalHandlerOptions
    _stop_requested = False
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)

    def request_stop(signum, frame):
        global _stop_requested
        _stop_requested = True

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)


def running() -> bool:
    """Whether the node should go on: no stop requested and the context alive."""
    return not _stop_requested and rclpy.ok()


def spin(executor, timeout_sec: float = 0.1) -> None:
    """Spin until a stop request (SIGINT, SIGTERM) or the context shuts down."""
    try:
        while running():
            executor.spin_once(timeout_sec=timeout_sec)
    except ExternalShutdownException:
        pass


def ros_environment(base: dict | None = None, domain_id: int | None = None) -> dict:
    """
    Return an environment whose ROS processes keep DDS on this machine.

    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST always; ROS_DOMAIN_ID from ``domain_id``, else the
    one already set, else a private one derived from this process id.
    """
    env = dict(os.environ if base is None else base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(domain_id)
    elif not env.get('ROS_DOMAIN_ID'):
        env['ROS_DOMAIN_ID'] = str(1 + os.getpid() % 100)
    return env
