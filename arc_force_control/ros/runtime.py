"""
Process plumbing shared by the nodes: the executor, the spin loop, the DDS environment.

Pitfalls of the Jazzy pip wheels (docs/design.md): ``spin()`` without a timeout can miss
SIGINT/SIGTERM, so the loop is ``spin_once(timeout_sec=...)`` while ``rclpy.ok()``; after a
signal ``rclpy.try_shutdown()`` is the safe call.
"""

from __future__ import annotations

import os
import signal
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy

__all__ = ['make_executor', 'spin', 'autostart', 'ros_environment', 'dds_profile',
           'DDS_PROFILE_VARIABLE', 'ROS_VARIABLES', 'QOS', 'QOS_LATEST',
           'QOS_COMMANDS', 'input_qos', 'Phases', 'peak_rss_mb', 'set_realtime_priority',
           'set_cpu_affinity', 'log_at', 'log_os_setting', 'wait_until',
           'Histogram',
           'PeriodMeter', 'RealtimeGC', 'init',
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


def input_qos(reliability: str) -> QoSProfile:
    """
    Return the QoS of the controller's joint state and wrench subscriptions: keep-last 1.

    ``reliable`` matches reliable publishers only; ``best_effort`` matches both kinds (a
    driver publishing with the sensor-data profile), at the price of a lost sample now and
    then (lock-step recovers: the plant retransmits a sample whose reply is late).
    """
    policy = ReliabilityPolicy.BEST_EFFORT if reliability == 'best_effort' else \
        ReliabilityPolicy.RELIABLE
    return QoSProfile(depth=1, reliability=policy)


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


def autostart(node) -> None:
    """Configure and activate a lifecycle node, as a manager would; ConfigError if it fails."""
    from lifecycle_msgs.msg import State

    from ..core.config.params import ConfigError
    node.trigger_configure()
    if node._state_machine.current_state[0] != State.PRIMARY_STATE_INACTIVE:
        raise ConfigError('configure failed (see the log above)')
    node.trigger_activate()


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
    one already set, else a private one derived from this process id; the package's discovery
    profile (:func:`dds_profile`) in FASTRTPS_DEFAULT_PROFILES_FILE unless one is set.
    """
    env = dict(os.environ if base is None else base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    profile = dds_profile(env)
    if profile and not env.get(DDS_PROFILE_VARIABLE):
        env[DDS_PROFILE_VARIABLE] = profile
    if domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(domain_id)
    elif not env.get('ROS_DOMAIN_ID'):
        env['ROS_DOMAIN_ID'] = str(1 + os.getpid() % 100)
    return env


#: The ROS_DOMAIN_ID this pool worker holds for every run it makes (see side_by_side_pool).
WORKER_DOMAIN: int | None = None


def _hold_domain(counter, base: int) -> None:
    """Pool initializer: take the next free domain id, and keep it for the worker's life."""
    global WORKER_DOMAIN
    with counter.get_lock():
        k = counter.value
        counter.value += 1
    WORKER_DOMAIN = 1 + (base + k) % 100


def on_worker_domain(spec):
    """Return ``spec`` with this pool worker's domain id, unless it names its own."""
    import dataclasses
    if spec.domain_id is None:
        return dataclasses.replace(spec, domain_id=WORKER_DOMAIN)
    return spec


def side_by_side_pool(jobs: int):
    """
    Return a pool of ``jobs`` processes for runs side by side, each on its own ROS_DOMAIN_ID.

    Worker k holds domain ``1 + (base + k) % 100`` (base: this process's; so base + 1 + k
    below 100) for all the runs it makes,
    one after another, so a batch of any length takes ``jobs`` ids next to this process's
    and no more: a batch of 40 runs does not walk into the domains of other processes on
    the machine (another test worker's, say) while runs go on there. A run's spec that
    names a domain keeps it. Spawned, not forked: rclpy has one context per process.
    """
    import concurrent.futures
    import multiprocessing
    ctx = multiprocessing.get_context('spawn')
    base = int(ros_environment()['ROS_DOMAIN_ID'])
    return concurrent.futures.ProcessPoolExecutor(
        max_workers=jobs, mp_context=ctx, initializer=_hold_domain,
        initargs=(ctx.Value('i', 0), base))


#: The variable Fast DDS 2 (ROS 2 Jazzy's) reads its default XML profiles from.
DDS_PROFILE_VARIABLE = 'FASTRTPS_DEFAULT_PROFILES_FILE'
#: The variables a process applies to itself before rclpy starts (see ros_environment).
ROS_VARIABLES = ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_DOMAIN_ID', DDS_PROFILE_VARIABLE)


def dds_profile(env=None) -> str:
    """
    Return the package's Fast DDS discovery profile (config/fastdds_profile.xml), or ''.

    '' with ARC_DDS_PROFILE=off: Fast DDS keeps its own defaults. The file says what it
    changes and why (start-up waits of 3 s for a late joiner).
    """
    env = os.environ if env is None else env
    if env.get('ARC_DDS_PROFILE', '').lower() in ('off', '0', 'false', 'no'):
        return ''
    from ..core.config.params import config_dir
    path = config_dir() / 'fastdds_profile.xml'
    return str(path) if path.is_file() else ''


class Phases:
    """
    Wall time a node's loop spends in each phase, for the per-sample breakdown it prints.

    ``start()`` marks the loop's beginning; ``add(name, seconds)`` accumulates; the phases
    not timed make up ``other`` (spinning, waiting, the executor) in :meth:`report`.
    """

    def __init__(self) -> None:
        self.total: dict[str, float] = {}
        self.t0 = None
        self.cpu0 = None

    def start(self) -> None:
        """Mark the loop's start at the first sample."""
        if self.t0 is None:
            self.t0 = time.perf_counter()
            self.cpu0 = time.process_time()

    def add(self, name: str, seconds: float) -> None:
        """Add ``seconds`` to phase ``name``."""
        self.total[name] = self.total.get(name, 0.0) + seconds

    def report(self, samples: int) -> str:
        """Each phase's time per sample [us], and the rest as ``other``."""
        if self.t0 is None or samples <= 0:
            return 'no samples'
        wall = time.perf_counter() - self.t0
        parts = dict(self.total)
        parts['other'] = wall - sum(self.total.values())
        cpu = time.process_time() - self.cpu0
        return ', '.join(f'{k} {v / samples * 1e6:.1f} us' for k, v in parts.items()) + \
            f' per sample ({samples} samples, {wall:.3f} s); the process (all its threads) ' \
            f'used the CPU {cpu / samples * 1e6:.0f} us per sample'


def peak_rss_mb() -> float:
    """Return this process's peak resident memory (VmHWM) [MB]; NaN without /proc."""
    try:
        with open('/proc/self/status') as f:
            for line in f:
                if line.startswith('VmHWM:'):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float('nan')


def _threads() -> list[int]:
    """Return the ids of this process's threads (empty without /proc)."""
    try:
        return [int(t) for t in os.listdir('/proc/self/task')]
    except OSError:
        return []


def set_realtime_priority(priority: int) -> str:
    """
    Put this process in the SCHED_FIFO class at ``priority`` (1-99); 0 leaves it as it is.

    What ros2_control's controller manager asks for: the loop then preempts ordinary work,
    which cuts the scheduling jitter a real-time loop sees. Returns what happened, for the
    log (a process without the right gets a warning text, not an error).
    """
    if priority <= 0:
        return 'scheduling left as it is'
    # Every thread: the middleware's receive threads, created before this call, deliver the
    # messages the loop waits for; threads created later inherit the class.
    threads = _threads() or [0]
    try:
        for tid in threads:
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, PermissionError, OSError) as exc:
        return f'SCHED_FIFO {priority} refused ({exc}): ordinary scheduling'
    return f'SCHED_FIFO priority {priority} for {len(threads)} threads'


def set_cpu_affinity(cpu: int) -> str:
    """
    Run this whole process on CPU ``cpu`` from now on; -1 leaves it where it is.

    Every thread, as for :func:`set_realtime_priority`: the middleware's receive threads wake
    for each message, and on a small machine a node whose threads wander onto the other
    node's CPU delays the very sample it waits for. Returns what happened, for the log (a
    CPU this process may not use gets a warning text, not an error).
    """
    if cpu < 0:
        return 'CPU affinity left as it is'
    try:
        os.sched_setaffinity(0, {cpu})
    except (AttributeError, OSError) as exc:
        return f'CPU affinity {cpu} refused ({exc}): not pinned'
    done = 1
    for tid in _threads():
        if tid != threading.get_native_id():
            try:
                os.sched_setaffinity(tid, {cpu})
                done += 1
            except OSError:  # a thread that ended meanwhile
                pass
    return f'pinned to CPU {cpu} ({done} threads)'


def log_at(logger, level: str, text: str) -> None:
    """
    Log ``text`` at ``level`` ('info', 'warning' or 'error'), each from a call site of its own.

    rclpy keeps one severity per call site (file, line, bytecode offset) and raises
    "Logger severity cannot be changed between calls" when one site logs at another level:
    a site that picks its level at run time kills the node the second time it changes.
    """
    if level == 'error':
        logger.error(text)
    elif level == 'warning':
        logger.warning(text)
    else:
        logger.info(text)


def log_os_setting(node, text: str) -> None:
    """Log what :func:`set_cpu_affinity` or :func:`set_realtime_priority` did (refusals warn)."""
    log_at(node.get_logger(), 'warning' if 'refused' in text else 'info', text)


#: How long before a deadline a loop stops spinning and sleeps the rest [s]: the executor's
#: timed wait overshoots more than a plain sleep does on this kind of machine.
SPIN_MARGIN = 0.0003


def wait_until(executor, deadline_ns: int) -> None:
    """Handle messages until shortly before ``deadline_ns`` (monotonic), then sleep to it."""
    while True:
        left = (deadline_ns - time.monotonic_ns()) * 1e-9
        if left <= SPIN_MARGIN:
            break
        executor.spin_once(timeout_sec=left - SPIN_MARGIN)
    left = (deadline_ns - time.monotonic_ns()) * 1e-9
    if left > 0:
        time.sleep(left)


class Histogram:
    """
    A distribution of durations in fixed memory: 10 us bins up to 100 ms, and the maximum.

    For the statistics of loops that run for hours: percentiles exact to a bin.
    """

    BIN_NS = 10_000
    BINS = 10_000

    def __init__(self) -> None:
        self.counts = [0] * (self.BINS + 1)
        self.n = 0
        self.max_ns = 0

    def add(self, ns: int) -> None:
        """Count one duration [ns]."""
        self.counts[min(ns // self.BIN_NS, self.BINS)] += 1
        self.n += 1
        if ns > self.max_ns:
            self.max_ns = ns

    def percentile(self, q: float) -> float:
        """Return the q-th quantile (q in 0-100) [s], at its bin's upper edge; NaN if empty."""
        if self.n == 0:
            return float('nan')
        rank, seen = q / 100.0 * self.n, 0
        for i, c in enumerate(self.counts):
            seen += c
            if seen >= rank and c:
                return min((i + 1) * self.BIN_NS, self.max_ns) * 1e-9
        return self.max_ns * 1e-9


class PeriodMeter:
    """|period - T| of a periodic loop and the slots it missed, in fixed memory."""

    def __init__(self, period_ns: int) -> None:
        self.period_ns = period_ns
        self.errors = Histogram()
        self.missed = 0
        self.last = None

    def tick(self, now_ns: int) -> None:
        """Record that the loop ran at ``now_ns`` (monotonic)."""
        if self.last is not None:
            d = now_ns - self.last
            self.errors.add(abs(d - self.period_ns))
            self.missed += max(0, round(d / self.period_ns) - 1)
        self.last = now_ns

    def report(self) -> str:
        """One line: periods, median / p99 / max |period - T| [ms], slots missed."""
        e = self.errors
        return (f'{e.n} periods, |period - T| median {e.percentile(50) * 1e3:.3f} ms, p99 '
                f'{e.percentile(99) * 1e3:.3f} ms, max {e.max_ns * 1e-6:.3f} ms; {self.missed} '
                'samples missed')


class RealtimeGC:
    """
    The cyclic garbage collector kept out of a real-time loop's way.

    Its automatic runs traverse young objects at arbitrary moments, taking up to 2.5 ms
    here; during real time it is off (after freezing everything made at start-up) and the
    young generation is collected every ``every`` samples, in the idle time after a sample's
    work, where a pause costs no deadline. Older generations wait for the end of the run:
    the loop makes few reference cycles (about 300 objects in 20 s here).
    """

    def __init__(self, every: int = 500) -> None:
        self.every = every
        self.count = 0
        self.on = False

    def start(self) -> None:
        """Freeze what exists and turn the automatic collector off."""
        import gc
        gc.collect()
        gc.freeze()
        gc.disable()
        self.on = True

    def idle(self) -> None:
        """Call after a sample's work: now and then collect the young generation."""
        if self.on:
            self.count += 1
            if self.count % self.every == 0:
                import gc
                gc.collect(0)

    def stop(self) -> None:
        """Turn the automatic collector back on."""
        if self.on:
            import gc
            gc.enable()
            self.on = False
