"""
Start ``sim_node`` and ``controller_node`` as separate processes and watch the run.

What ``arc-force-control run`` calls (there is no ``launch`` on PyPI). Both processes get the
package's YAML files with ``--ros-args --params-file``, then one more file read last: each
node's parameters as rcl would give them from the package's files and the caller's
(:func:`~arc_force_control.core.config.params.read_params_files`), the run's own choices over them,
keyed by the package's key for the node, so it wins whatever the caller's files were keyed
by. And loopback-only DDS: ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a private
``ROS_DOMAIN_ID`` unless one is set in the environment, so another tool can join.

A monitor node in this process collects ``/arc_controller/internals``; the sim starts only
once the monitor is matched to the controller, so no sample is missed.
"""

from __future__ import annotations

import contextlib
import dataclasses
from dataclasses import dataclass, field
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time
from typing import Callable, Sequence

import yaml

from ..core.config.params import (config_dir, CONTROLLER_NODE, INTERNALS_EVERY, node_key,
                                  PlantConfig, read_params_files, SensorConfig, SIM_NODE, specs)
from ..core.plant.scara_simulate import exact_sensor, log_columns

__all__ = ['RunSpec', 'RunResult', 'RunFailed', 'run', 'run_many', 'node_command',
           'change_state', 'placement']


class RunFailed(RuntimeError):
    """A node failed or the run could not complete; the text says which and why."""


@dataclass
class RunSpec:
    """What to run: the scenario, the law, the timing, extra parameters."""

    scenario: str = 's1'
    controller: str = 'arc'
    duration: float = 10.0
    realtime: bool = False
    params_files: Sequence[str] = ()
    controller_params: dict = field(default_factory=dict)
    sim_params: dict = field(default_factory=dict)
    domain_id: int | None = None
    log_dir: str | None = None
    record: str | None = None
    #: CPUs of the sim, the controller and this process's monitor (the recorder, if any);
    #: None: see :func:`placement`.
    cpus: tuple[int, int, int] | None = None
    #: True: pin a lock-step run's processes (see :func:`placement`); False, the default:
    #: leave them wherever the scheduler puts them
    pin: bool = False
    #: the controller's internals_every: 1, every sample (what an exact analysis of the run
    #: needs); None: the node's default
    internals_every: int | None = 1


@dataclass
class RunResult:
    """The collected internals as Log columns, and what the processes reported."""

    columns: dict
    samples: int
    wall: float
    sim_log: str
    controller_log: str
    env: dict
    interrupted: bool = False
    #: CPU time [s] this process (the monitor or recorder) used from the sim's start on
    monitor_cpu: float = float('nan')
    #: the controller published its internals on every this-many samples
    internals_every: int = 1


def node_command(executable: str, files: Sequence[Path | str],
                 extra: Sequence[str] = ()) -> list[str]:
    """Command line of a node executable with its parameter files and more ROS arguments."""
    module = {'recorder_node': 'recorder'}.get(executable, executable)
    cmd = [sys.executable, '-m', f'arc_force_control.ros.{module}', '--ros-args']
    for f in files:
        cmd += ['--params-file', str(f)]
    return cmd + list(extra)


def _environment(spec: RunSpec) -> dict:
    from .runtime import ros_environment
    return ros_environment(domain_id=spec.domain_id)


def placement(spec: RunSpec, index: int = 0) -> tuple[int, int, int] | None:
    """
    Return the CPUs (sim, controller, monitor) of a run, or None to leave them unpinned.

    Unpinned unless ``spec.pin``: which placement is faster depends on the machine, and
    ``benchmarks/bench_ros.py`` measures both. Pinned, one CPU holds the sim and the controller: in
    lock-step only one of them works at a time, and a message that wakes a process on
    another CPU costs a cross-CPU wake-up (on a VM an interrupt through the hypervisor).
    The monitor joins them, except that a recorder, which takes every message of the run
    while the nodes work, gets the next CPU. ``index`` spreads runs that go side by side
    over the CPUs this process may use. A real-time run is left unpinned: there the two
    nodes run against the wall clock at once, and one CPU would queue the sim's deadline
    behind the controller's work. ``spec.cpus``, if given, is the placement, whatever else.
    """
    if spec.cpus is not None:
        return tuple(int(c) for c in spec.cpus)
    if not spec.pin or spec.realtime:
        return None
    try:
        cpus = sorted(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return None
    cpu = cpus[index % len(cpus)]
    return cpu, cpu, cpus[(index + 1) % len(cpus)] if spec.record else cpu


@contextlib.contextmanager
def _pinned(cpu: int | None):
    """Run this thread, and the threads it starts meanwhile, on ``cpu``; restore after."""
    if cpu is None:
        yield
        return
    saved = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {cpu})
    try:
        yield
    finally:
        os.sched_setaffinity(0, saved)


def run(spec: RunSpec, progress: Callable[[str], None] | None = None) -> RunResult:
    """
    Run the two nodes until the sim ends; raise RunFailed with a reason if anything fails.

    Returns the controller's internals of every sample as Log columns. The sim and the
    controller run where :func:`placement` puts them; lock-step results do not depend on
    it.
    """
    cpus = placement(spec)
    with _pinned(cpus[2] if cpus else None):
        return _run(spec, cpus, progress)


def _run(spec: RunSpec, cpus: tuple[int, int, int] | None,
         progress: Callable[[str], None] | None) -> RunResult:
    from .runtime import ROS_VARIABLES
    env = _environment(spec)
    os.environ.update({k: env[k] for k in ROS_VARIABLES if k in env})
    base = config_dir()
    scenario_file = base / 'scenarios' / f'{spec.scenario}.yaml'
    if not scenario_file.is_file():
        raise RunFailed(f'unknown scenario {spec.scenario!r}: no {scenario_file}')
    timing = 'realtime' if spec.realtime else 'lock_step'
    log_dir = Path(spec.log_dir or tempfile.mkdtemp(prefix='arc_run_'))
    log_dir.mkdir(parents=True, exist_ok=True)
    overrides = log_dir / 'run_overrides.yaml'
    ctrl_package = [base / 'robot.yaml', base / 'controller.yaml']
    sim_package = [base / 'robot.yaml', base / 'sim.yaml', scenario_file]
    # each node's parameters from the package's files and the caller's, as rcl applies them,
    # then what this run sets over them: one section per node, under the package files' key
    # (their values updated in place), so no key of the caller's files can outrank the run
    extra = [str(f) for f in spec.params_files]
    sim_given = read_params_files([*sim_package, *extra, spec.sim_params], SIM_NODE)
    sensor = SensorConfig.from_params({k: v for k, v in sim_given.items()
                                       if k in specs(SensorConfig)})
    # as simulate(): the sim's exact sensor reads exactly 0 in free air, no frozen sensor
    exempt = {'frozen_zero_exempt': True} if exact_sensor(sensor) else {}
    overrides.write_text(yaml.safe_dump({
        node_key(CONTROLLER_NODE): {'ros__parameters': read_params_files([
            *ctrl_package, *extra, {
                'mode': spec.controller, 'timing': timing, 'use_sim_time': False,
                'autostart': False, 'cpu_affinity': cpus[1] if cpus else -1, **exempt,
                **({} if spec.internals_every is None else
                   {'internals_every': int(spec.internals_every)}),
                **spec.controller_params}], CONTROLLER_NODE)},
        node_key(SIM_NODE): {'ros__parameters': read_params_files([
            *sim_package, *extra, {
                'duration': float(spec.duration), 'timing': timing,
                'min_subscribers': 2 if spec.record else 1,
                'clock_subscribers': 1 if spec.record else 0,
                'publish_truth': bool(spec.record),
                'truth_subscribers': 1 if spec.record else 0,
                'cpu_affinity': cpus[0] if cpus else -1, **spec.sim_params}], SIM_NODE)},
    }))
    ctrl_files = [*ctrl_package, overrides]
    ctrl_cmd = node_command('controller_node', ctrl_files)
    sim_files = [*sim_package, overrides]
    sim_cmd = node_command('sim_node', sim_files)
    period = float(read_params_files(sim_files, SIM_NODE).get(
        'sample_period', PlantConfig().sample_period))
    every = int(read_params_files(ctrl_files, CONTROLLER_NODE).get('internals_every',
                                                                   INTERNALS_EVERY))
    if every < 1:
        raise RunFailed(f'internals_every must be at least 1, got {every}')
    # (the override file is the last: spec.internals_every, or controller_params, wins)

    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from .runtime import QOS
    from .conversions import internals_to_columns
    from .recorder import METADATA_NAME
    from .runtime import make_executor

    rclpy.init(args=[])
    monitor = Node('arc_run_monitor')
    received: list = []
    writer = recorder = None
    if spec.record:
        from .recorder import BagWriter, PARAMETER_EVENTS, Recorder, RUN_TOPICS
        Path(spec.record).parent.mkdir(parents=True, exist_ok=True)
        writer = BagWriter(str(spec.record))
        # parameter events from the run's start on: the nodes' declarations at start-up
        # are not events of the run (their values go into the bag's metadata), and whether
        # any of them reached a subscription already there would depend on discovery's timing
        recorder = Recorder(monitor, writer, {t: v for t, v in RUN_TOPICS.items()
                                              if t != PARAMETER_EVENTS},
                            on_message=lambda topic, data, _: (
                                received.append(data) if topic == '/arc_controller/internals'
                                else None))
        sub = recorder.subscriptions['/arc_controller/internals']
    else:
        # raw: keep the bytes as they came over DDS and decode after the run, so the
        # monitor costs the lock-step loop as little as possible.
        sub = monitor.create_subscription(JointState, '/arc_controller/internals',
                                          received.append, QOS, raw=True)
    executor = make_executor(monitor)
    ctrl_log, sim_log = log_dir / 'controller.log', log_dir / 'sim.log'
    procs: list[subprocess.Popen] = []
    t0 = time.monotonic()
    # SIGINT / SIGTERM end the run gracefully: stop the sim, take what is still on its way,
    # then stop the controller and finish the bag.
    interrupted = []
    previous = {s: signal.signal(s, lambda signum, frame: interrupted.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}

    def taken() -> int:
        return len(received) + (writer.count if writer is not None else 0)

    def drain(quiet: float = 0.3, longest: float = 3.0) -> None:
        """Spin until nothing new has come for ``quiet`` seconds (at most ``longest``)."""
        end = time.monotonic() + longest
        last, seen = time.monotonic(), taken()
        while time.monotonic() < end and time.monotonic() - last < quiet:
            executor.spin_once(timeout_sec=0.02)
            if taken() != seen:
                last, seen = time.monotonic(), taken()

    try:
        ctrl = _start(ctrl_cmd, env, ctrl_log)
        procs.append(ctrl)
        # a managed node: configure and activate it through its lifecycle services, as a
        # lifecycle manager would on a real arm
        for transition in ('configure', 'activate'):
            change_state(monitor, executor, CONTROLLER_NODE, transition,
                         alive=lambda: ctrl.poll() is None,
                         why=lambda: _tail(ctrl_log))
        deadline = time.monotonic() + 30.0
        watched = [sub] if recorder is None else [
            recorder.subscriptions[t] for t in ('/arc_controller/internals',
                                                '/effort_controller/commands')]
        while any(s.get_publisher_count() == 0 for s in watched) and not interrupted:
            if ctrl.poll() is not None:
                raise RunFailed(f'controller_node exited with status {ctrl.returncode} before '
                                f'the run: {_tail(ctrl_log)}')
            if time.monotonic() > deadline:
                raise RunFailed('controller_node did not come up within 30 s')
            executor.spin_once(timeout_sec=0.05)
        if progress:
            progress(f'controller up (ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}); starting the sim')
        sim = _start(sim_cmd, env, sim_log)
        cpu0 = time.process_time()
        procs.append(sim)
        if recorder is not None:
            meta = {'scenario': spec.scenario, 'controller': spec.controller,
                    'duration': repr(float(spec.duration)), 'timing': timing,
                    'ros_domain_id': env['ROS_DOMAIN_ID']}
            meta.update(recorder.record_parameters(executor, [CONTROLLER_NODE, SIM_NODE]))
            writer.metadata(METADATA_NAME, meta)
            recorder.add({PARAMETER_EVENTS: RUN_TOPICS[PARAMETER_EVENTS]})
        # ~/internals on every `every`-th sample, the first included
        n_expected = -(-(int(round(spec.duration / period)) + 1) // every)
        last_report = time.monotonic()
        spin_once, clock = executor.spin_once, time.monotonic
        while sim.poll() is None and not interrupted:
            if ctrl.poll() is not None:
                raise RunFailed(f'controller_node died (status {ctrl.returncode}) during the '
                                f'run: {_tail(ctrl_log)}')
            # the processes are looked at ten times a second, not once per message: the
            # monitor may share its CPU with the nodes, and every call it makes is theirs
            check = clock() + 0.1
            while clock() < check:
                spin_once(timeout_sec=0.05)
            if progress and clock() - last_report > 1.0:
                last_report = clock()
                done = len(received) * every   # the samples, to within internals_every
                progress(f'{done} samples, t = {done * period:.2f} s')
        if interrupted:
            _stop(sim)
            drain()
        elif sim.returncode != 0:
            raise RunFailed(f'sim_node failed (status {sim.returncode}): {_tail(sim_log)}')
        end = time.monotonic() + 2.0
        while len(received) < n_expected and time.monotonic() < end and not interrupted:
            executor.spin_once(timeout_sec=0.05)
        wall = time.monotonic() - t0
        monitor_cpu = time.process_time() - cpu0
    finally:
        for p in procs:  # a node stopped here may still send (the controller's zero)
            if p.poll() is None:
                _stop(p)
                drain(quiet=0.2, longest=1.0)
        if writer is not None:
            writer.close()
        for s, handler in previous.items():
            signal.signal(s, handler)
        monitor.destroy_node()
        rclpy.try_shutdown()
    if ctrl.returncode not in (0, -signal.SIGINT):
        raise RunFailed(f'controller_node ended with status {ctrl.returncode}: '
                        f'{_tail(ctrl_log)}')
    if not received:
        raise RunFailed('no controller internals were received')
    from rclpy.serialization import deserialize_message
    cols = internals_to_columns([deserialize_message(b, JointState) for b in received])
    if 'task_time' in cols:  # the law's time, whatever the stamps' epoch
        cols['t'] = cols['task_time']
    if spec.realtime:  # the controller runs on until stopped: keep the run's own samples
        keep = [i for i, t in enumerate(cols['t']) if t <= spec.duration + 1e-9]
        cols = {k: [v[i] for i in keep] for k, v in cols.items()}
    out = log_columns(cols)
    return RunResult(out, len(cols['t']), wall, sim_log.read_text(), ctrl_log.read_text(),
                     env, bool(interrupted), monitor_cpu, every)


def _run_in_worker(spec: RunSpec) -> RunResult:
    """Run one spec in a pool worker; progress lines go to stderr with the run's name."""
    from .runtime import on_worker_domain
    spec = on_worker_domain(spec)
    name = f'{spec.scenario.upper()} {spec.controller.upper()}'
    t0 = time.monotonic()
    return run(spec, progress=lambda s: print(f'  [{time.monotonic() - t0:5.1f} s] {name}: {s}',
                                              file=sys.stderr, flush=True))


def run_many(specs: Sequence[RunSpec], jobs: int = 1,
             progress: Callable[[str], None] | None = None) -> list[RunResult]:
    """
    Run independent runs, ``jobs`` at a time, each on its own ROS_DOMAIN_ID.

    One at a time they run on this process's domain; side by side each on its pool worker's
    (:func:`.runtime.side_by_side_pool`).

    With jobs > 1 every run goes to a worker process (rclpy has one context per process):
    the lock-step loops are latency-bound, so on two cores two runs at once take little
    longer than one, and their discovery waits overlap. A lock-step run is deterministic,
    so its results are the same run alone or beside others (a test compares them).
    Results come back in the order of ``specs``; the first failure raises RunFailed.
    """
    from .runtime import side_by_side_pool
    if jobs <= 1:
        results = []
        for spec in specs:
            results.append(run(spec, progress=progress))
        return results
    specs = [s if s.cpus else dataclasses.replace(s, cpus=placement(s, i % jobs))
             for i, s in enumerate(specs)]
    with side_by_side_pool(jobs) as pool:
        futures = [pool.submit(_run_in_worker, spec) for spec in specs]
        results = []
        for spec, future in zip(specs, futures):
            results.append(future.result())
            if progress:
                progress(f'{spec.scenario.upper()} {spec.controller.upper()} done: '
                         f'{results[-1].samples} samples in {results[-1].wall:.1f} s')
    return results


def change_state(node, executor, target: str, transition: str, timeout: float = 30.0,
                 alive=lambda: True, why=lambda: '') -> None:
    """
    Drive a managed node's transition through its ``change_state`` service.

    Raises RunFailed if the service does not come, the node dies, or the transition fails.
    """
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    client = node.create_client(ChangeState, f'/{target}/change_state')
    try:
        deadline = time.monotonic() + timeout
        while not client.service_is_ready():
            if not alive():
                raise RunFailed(f'{target} exited before {transition}: {why()}')
            if time.monotonic() > deadline:
                raise RunFailed(f'{target}: no lifecycle service within {timeout:g} s')
            executor.spin_once(timeout_sec=0.05)
        request = ChangeState.Request()
        request.transition.id = getattr(Transition, f'TRANSITION_{transition.upper()}')
        future = client.call_async(request)
        while not future.done():
            if not alive():
                raise RunFailed(f'{target} exited during {transition}: {why()}')
            if time.monotonic() > deadline:
                names = [n for n, _ in node.get_node_names_and_namespaces()]
                raise RunFailed(f'{target}: {transition} did not answer within {timeout:g} s '
                                f'({names.count(target)} node(s) named {target} on this '
                                f'domain; nodes seen: {sorted(set(names))})')
            executor.spin_once(timeout_sec=0.05)
        if not future.result().success:
            raise RunFailed(f'{target}: {transition} failed: {why()}')
    finally:
        node.destroy_client(client)


def _start(cmd: list[str], env: dict, log: Path) -> subprocess.Popen:
    f = open(log, 'w')
    return subprocess.Popen(cmd, env=env, stdout=f, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL)


def _stop(p: subprocess.Popen, timeout: float = 10.0) -> None:
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def _tail(path: Path, lines: int = 8) -> str:
    try:
        text = path.read_text().strip().splitlines()
    except OSError:
        return '(no output)'
    return ' | '.join(text[-lines:]) or '(no output)'
