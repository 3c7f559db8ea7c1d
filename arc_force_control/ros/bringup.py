"""
Start ``sim_node`` and a robot's controller node as separate processes and watch the run.

What ``arc-force-control run`` and ``reproduce`` call, for every robot (there is no
``launch`` on PyPI). ``RunSpec.robot`` picks the robot: the SCARA of Section IV
(``controller_node``) or an arm (``arm_controller_node``); the one ``sim_node`` serves both,
its ``robot`` parameter from the robot's package files. What differs by robot is data, one
:class:`RobotRun` each in :data:`ROBOT_RUNS`: the package's files each node reads, the
controller's executable and its own values of the run, the bag's metadata, what the run
returns. Starting and watching the processes, the monitor, the recording, the lifecycle and
the shutdown are every robot's.

Both processes get the package's YAML files with ``--ros-args --params-file``, then one more
file read last: each node's parameters as rcl would give them from the package's files and
the caller's (:func:`~arc_force_control.core.config.params.read_params_files`), the run's own
choices over them, keyed by the package's key for the node, so it wins whatever the caller's
files were keyed by. And loopback-only DDS: ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a
private ``ROS_DOMAIN_ID`` unless one is set in the environment, so another tool can join.

An arm's sim publishes the URDF on the latched ``/robot_description`` and the controller
takes it from there in its configure, as on a ros2_control system: that sim starts first.
The arm's controller senses the force at the flange, tared with the sensor's reading in free
air at the start posture (what ``~/tare`` finds before contact; :meth:`~arc_force_control.core.
plant.mujoco_simulate.ArmSimulator.free_air_force`) and low-passed at 30 Hz, so a lock-step
run equals the offline loop with ``force_source = flange_tared``, ``force_lowpass = 30`` bit
for bit.

A monitor node in this process collects ``/arc_controller/internals``; with ``record`` it
records every topic of the run to MCAP, the plant's truth (``/arc_sim/truth``) among them,
with the robot, the scenario, the law and every parameter of both nodes (an arm's URDF too)
in the metadata. No sample is missed: the monitor is matched to the controller before the
sim runs. The SCARA's sim starts only then; a recording subscribes the sim's inputs only
once the metadata is written, and the sim waits for two subscribers of each. An arm's run
without a recording collects nothing: its sim, up before the controller, would not wait for
the monitor.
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
                                  PlantConfig, read_params_files, SensorConfig, SIM_NODE, specs,
                                  TRUTH_TOPIC)
from ..core.config.urdf_params import arm_config_dir, ARM_ROBOTS, ArmSimConfig, gain_family
from ..core.plant.scara_simulate import exact_sensor, log_columns

__all__ = ['RunSpec', 'RunResult', 'RunFailed', 'run', 'run_many', 'RobotRun', 'ROBOT_RUNS',
           'package_files', 'free_air_tare', 'REPRODUCTION_LOWPASS', 'node_command',
           'change_state', 'placement']

#: An arm controller's force low-pass [Hz] in a run (the flange reads the tool's m a).
REPRODUCTION_LOWPASS = 30.0
INTERNALS = '/arc_controller/internals'
COMMANDS = '/effort_controller/commands'


class RunFailed(RuntimeError):
    """A node failed or the run could not complete; the text says which and why."""


@dataclass
class RunSpec:
    """What to run: the robot, the scenario, the law, the timing, extra parameters."""

    #: None: the robot's first (s1 on the SCARA, a1 on an arm)
    scenario: str | None = None
    controller: str = 'arc'
    duration: float = 10.0
    realtime: bool = False
    #: a user's parameter files for both nodes, read after the package's (the run's own
    #: values, timing, duration and the rest, still last)
    params_files: Sequence[str] = ()
    controller_params: dict = field(default_factory=dict)
    sim_params: dict = field(default_factory=dict)
    domain_id: int | None = None
    log_dir: str | None = None
    record: str | None = None
    #: CPUs of the sim, the controller and this process's monitor (the recorder, if any);
    #: None: see :func:`placement`. An arm's controller has no ``cpu_affinity``: it goes
    #: where the scheduler puts it
    cpus: tuple[int, int, int] | None = None
    #: True: pin a lock-step run's processes (see :func:`placement`); False, the default:
    #: leave them wherever the scheduler puts them
    pin: bool = False
    #: the controller's internals_every: 1, every sample (what an exact analysis of the run
    #: needs); None: the node's default
    internals_every: int | None = 1
    #: scara, or an arm (ur5e, panda): :data:`ROBOT_RUNS`
    robot: str = 'scara'
    #: an arm's law with its tuned gains (config/arms/tuned); None: the baselines yes, ARC's
    #: no. The SCARA's nodes take config/controller.yaml's: a tuned file goes in params_files
    tuned: bool | None = None

    def __post_init__(self) -> None:
        if self.scenario is None:
            self.scenario = _robot(self).scenarios[0]


@dataclass
class RunResult:
    """The collected internals, where the bag is, and what the processes reported."""

    #: the SCARA's internals as Log columns; an arm's are not decoded here: its bag's
    #: (:func:`~arc_force_control.analysis.bag.run_columns`, with the plant's truth)
    columns: dict
    #: the internals the monitor took (an arm's run without a recording takes none)
    samples: int
    wall: float
    sim_log: str
    controller_log: str
    env: dict
    interrupted: bool = False
    #: CPU time [s] this process (the monitor or recorder) used once the nodes were matched
    monitor_cpu: float = float('nan')
    #: the controller published its internals on every this-many samples
    internals_every: int = 1
    #: the recording (``RunSpec.record``); None: none
    bag: str | None = None


@dataclass(frozen=True)
class RobotRun:
    """What a robot's run takes from the package and gives back; the rest is every robot's."""

    #: the controller node's executable
    controller: str
    #: the robot's scenarios, the first the default
    scenarios: tuple[str, ...]
    #: spec -> the package's parameter files of (the controller, the sim); RunFailed for a
    #: scenario the robot does not have
    files: Callable[[RunSpec], tuple[list[Path], list[Path]]]
    #: (spec, the sim's parameters, the CPUs) -> the run's own values for this robot's
    #: controller, beyond every robot's (mode, timing, use_sim_time, autostart,
    #: internals_every)
    controller_params: Callable[[RunSpec, dict, tuple | None], dict]
    #: the sim's sample period [s] when no file sets it
    sample_period: float
    #: True: the controller's configure takes the URDF the sim publishes on
    #: /robot_description, so the sim starts first
    urdf_from_sim: bool
    #: {topic: type} of a recording
    topics: Callable[[], dict]
    #: spec -> the bag's metadata beyond every run's
    metadata: Callable[[RunSpec], dict]
    #: (the internals' CDR bytes, spec) -> the run's columns; None: the internals are counted
    columns: Callable[[list, RunSpec], dict] | None
    #: the names of controller_params a user's parameter file may set otherwise (what the
    #: run's sensing takes by default), the others are the run's own
    controller_defaults: tuple[str, ...] = ()


def _scara_files(spec: RunSpec) -> tuple[list[Path], list[Path]]:
    base = config_dir()
    scenario = base / 'scenarios' / f'{spec.scenario}.yaml'
    if not scenario.is_file():
        raise RunFailed(f'unknown scenario {spec.scenario!r}: no {scenario}')
    if spec.tuned:
        raise RunFailed("tuned: the SCARA's nodes take config/controller.yaml's gains (give "
                        'a file of config/tuned/ in params_files)')
    return ([base / 'robot.yaml', base / 'controller.yaml'],
            [base / 'robot.yaml', base / 'sim.yaml', scenario])


def _scara_controller(spec: RunSpec, sim: dict, cpus: tuple | None) -> dict:
    sensor = SensorConfig.from_params({k: v for k, v in sim.items()
                                       if k in specs(SensorConfig)})
    # as simulate(): the sim's exact sensor reads exactly 0 in free air, no frozen sensor
    exempt = {'frozen_zero_exempt': True} if exact_sensor(sensor) else {}
    return {'cpu_affinity': cpus[1] if cpus else -1, **exempt}


def _scara_columns(received: list, spec: RunSpec) -> dict:
    """Return the internals as Log columns, on the law's time."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from .conversions import internals_to_columns
    cols = internals_to_columns([deserialize_message(b, JointState) for b in received])
    if 'task_time' in cols:  # the law's time, whatever the stamps' epoch
        cols['t'] = cols['task_time']
    if spec.realtime:  # the controller runs on until stopped: keep the run's own samples
        keep = [i for i, t in enumerate(cols['t']) if t <= spec.duration + 1e-9]
        cols = {k: [v[i] for i in keep] for k, v in cols.items()}
    return log_columns(cols)


def _arm_files(spec: RunSpec) -> tuple[list[Path], list[Path]]:
    base = arm_config_dir()
    robot, scenario = base / f'{spec.robot}.yaml', base / 'scenarios' / f'{spec.scenario}.yaml'
    joints = base / 'plant' / f'{spec.robot}.yaml'   # the plant's joints as built
    for path in (robot, joints, scenario):
        if not path.is_file():
            raise RunFailed(f'no {path}: robot {spec.robot!r} or scenario {spec.scenario!r} '
                            'is not in config/arms')
    ctrl = [base / 'law.yaml', robot]
    tuned = spec.tuned if spec.tuned is not None else spec.controller not in ('arc', 'drc', 'ac')
    if tuned:
        extra = base / 'tuned' / f'{spec.robot}_{gain_family(spec.controller)}.yaml'
        if extra.is_file():
            ctrl.append(extra)
    return ctrl, [robot, joints, scenario]


def free_air_tare(spec: RunSpec, sim: dict | None = None) -> list[float]:
    """
    Return the arm sim's F/T force in free air at home (the controller's ``ft_tare``).

    ``sim``: the sim's parameters of the run (its files, the user's, ``--set``): the arm and
    the plant they describe (a payload of the user's, a start posture), else the package's.
    """
    from ..core.config.urdf_params import (ArmConfig, ArmPlantConfig, load_arm_config,
                                           load_arm_plant_config)
    from ..core.plant.mujoco_simulate import ArmSimulator
    arm, law = load_arm_config(spec.robot)
    plant = load_arm_plant_config(spec.scenario, robot=spec.robot)
    if sim:
        def given(cls):
            return {k: tuple(v) if isinstance(v, list) else v for k, v in sim.items()
                    if k in specs(cls)}
        arm, plant = arm.replace(**given(ArmConfig)), plant.replace(**given(ArmPlantConfig))
    return [float(v) for v in ArmSimulator(arm, plant, law.sample_period,
                                           -20.0).free_air_force()]


def _arm_controller(spec: RunSpec, sim: dict, cpus: tuple | None) -> dict:
    return {'ft_tare': free_air_tare(spec, sim), 'force_lowpass': REPRODUCTION_LOWPASS}


def _arm_topics() -> dict:
    from .recorder import ARM_TOPICS, RUN_TOPICS
    return {**RUN_TOPICS, **ARM_TOPICS}


def _scara_topics() -> dict:
    from .recorder import RUN_TOPICS
    return dict(RUN_TOPICS)


def _urdf(spec: RunSpec) -> dict:
    from ..core.config.urdf_params import load_arm_config
    return {'urdf': load_arm_config(spec.robot)[0].load_urdf()}


SCARA_RUN = RobotRun(controller='controller_node', scenarios=('s1', 's2'), files=_scara_files,
                     controller_params=_scara_controller,
                     sample_period=PlantConfig().sample_period, urdf_from_sim=False,
                     topics=_scara_topics, metadata=lambda spec: {}, columns=_scara_columns)
ARM_RUN = RobotRun(controller='arm_controller_node', scenarios=('a1', 'a2'), files=_arm_files,
                   controller_params=_arm_controller,
                   sample_period=ArmSimConfig().sample_period, urdf_from_sim=True,
                   topics=_arm_topics, metadata=_urdf, columns=None,
                   controller_defaults=('ft_tare', 'force_lowpass'))
#: How each robot runs.
ROBOT_RUNS = {'scara': SCARA_RUN, **{robot: ARM_RUN for robot in ARM_ROBOTS}}


def _robot(spec: RunSpec) -> RobotRun:
    try:
        return ROBOT_RUNS[spec.robot]
    except KeyError:
        raise RunFailed(f'unknown robot {spec.robot!r}: one of '
                        f'{", ".join(ROBOT_RUNS)}') from None


def package_files(spec: RunSpec) -> tuple[list[Path], list[Path]]:
    """Return the package's parameter files of the run's controller and sim, in order."""
    return _robot(spec).files(spec)


def node_command(executable: str, files: Sequence[Path | str],
                 extra: Sequence[str] = ()) -> list[str]:
    """Command line of a node executable with its parameter files and more ROS arguments."""
    module = {'recorder_node': 'recorder'}.get(executable, executable)
    cmd = [sys.executable, '-m', f'arc_force_control.ros.{module}', '--ros-args']
    for f in files:
        cmd += ['--params-file', str(f)]
    return cmd + list(extra)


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

    Returns what the monitor collected (:class:`RunResult`). The sim and the controller run
    where :func:`placement` puts them; lock-step results do not depend on it.
    """
    cpus = placement(spec)
    with _pinned(cpus[2] if cpus else None):
        return _run(spec, cpus, progress)


def _parameters(spec: RunSpec, robot: RobotRun, cpus: tuple | None,
                timing: str) -> tuple[list[Path], dict, list[Path], dict]:
    """
    Return the controller's package files and parameters, and the sim's, for the run.

    Each node's parameters from the package's files and the caller's, as rcl applies them,
    then what this run sets over them.
    """
    ctrl_package, sim_package = robot.files(spec)
    extra = [Path(f) for f in spec.params_files]
    for path in extra:
        if not path.is_file():
            raise RunFailed(f'no parameter file {path}')
    recording = bool(spec.record)
    sim = read_params_files([*sim_package, *extra, {
        'duration': float(spec.duration), 'timing': timing,
        'min_subscribers': 2 if recording else 1,
        'clock_subscribers': 1 if recording else 0,
        'publish_truth': recording, 'truth_subscribers': 1 if recording else 0,
        'cpu_affinity': cpus[0] if cpus else -1, **spec.sim_params}], SIM_NODE)
    own = robot.controller_params(spec, sim, cpus)
    defaults = {k: own.pop(k) for k in robot.controller_defaults if k in own}
    ctrl = read_params_files([*ctrl_package, defaults, *extra, {
        'mode': spec.controller, 'timing': timing, 'use_sim_time': False, 'autostart': False,
        **own,
        **({} if spec.internals_every is None else
           {'internals_every': int(spec.internals_every)}),
        **spec.controller_params}], CONTROLLER_NODE)
    return ctrl_package, ctrl, sim_package, sim


def _run(spec: RunSpec, cpus: tuple[int, int, int] | None,
         progress: Callable[[str], None] | None) -> RunResult:
    from .runtime import ros_environment, ROS_VARIABLES
    robot = _robot(spec)
    env = ros_environment(domain_id=spec.domain_id)
    os.environ.update({k: env[k] for k in ROS_VARIABLES if k in env})
    timing = 'realtime' if spec.realtime else 'lock_step'
    ctrl_package, ctrl_params, sim_package, sim_params = _parameters(spec, robot, cpus, timing)
    log_dir = Path(spec.log_dir or tempfile.mkdtemp(prefix='arc_run_'))
    log_dir.mkdir(parents=True, exist_ok=True)
    # one section per node under the package files' key (their values updated in place), so
    # no key of the caller's files can outrank the run
    overrides = log_dir / 'run_overrides.yaml'
    overrides.write_text(yaml.safe_dump({
        node_key(CONTROLLER_NODE): {'ros__parameters': ctrl_params},
        node_key(SIM_NODE): {'ros__parameters': sim_params}}))
    ctrl_cmd = node_command(robot.controller, [*ctrl_package, overrides])
    sim_cmd = node_command('sim_node', [*sim_package, overrides])
    period = float(sim_params.get('sample_period', robot.sample_period))
    every = int(ctrl_params.get('internals_every', INTERNALS_EVERY))
    if every < 1:
        raise RunFailed(f'internals_every must be at least 1, got {every}')

    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from .recorder import METADATA_NAME, PARAMETER_EVENTS
    from .runtime import make_executor, QOS

    rclpy.init(args=[])
    monitor = Node('arc_run_monitor')
    received: list = []
    writer = recorder = None
    recording = bool(spec.record)
    # the monitor takes the internals of every sample if the sim waits for it: a recording's
    # subscriptions hold the sim, and the SCARA's sim starts once the monitor is matched
    collecting = recording or not robot.urdf_from_sim
    # the sim's inputs once the metadata is written (the sim runs from then on), parameter
    # events from the run's start on: the nodes' declarations at start-up are not events of
    # the run (their values go into the bag's metadata), and whether any of them reached a
    # subscription already there would depend on discovery's timing
    deferred = ('/joint_states', '/ft_sensor/wrench', PARAMETER_EVENTS)
    watched = []
    if recording:
        from .recorder import BagWriter, Recorder
        Path(spec.record).parent.mkdir(parents=True, exist_ok=True)
        writer = BagWriter(str(spec.record))
        topics = robot.topics()
        recorder = Recorder(monitor, writer,
                            {t: v for t, v in topics.items() if t not in deferred},
                            on_message=lambda topic, data, _: (
                                received.append(data) if topic == INTERNALS else None))
        watched = [recorder.subscriptions[t] for t in (INTERNALS, COMMANDS)]
    elif collecting:
        # raw: keep the bytes as they came over DDS and decode after the run, so the
        # monitor costs the lock-step loop as little as possible.
        watched = [monitor.create_subscription(JointState, INTERNALS, received.append, QOS,
                                               raw=True)]
    executor = make_executor(monitor)
    ctrl_log, sim_log = log_dir / 'controller.log', log_dir / 'sim.log'
    procs: list[tuple[str, subprocess.Popen, Path]] = []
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

    def start(name: str, cmd: list[str], log: Path) -> subprocess.Popen:
        procs.append((name, _start(cmd, env, log), log))
        return procs[-1][1]

    try:
        ctrl = start(robot.controller, ctrl_cmd, ctrl_log)
        sim = start('sim_node', sim_cmd, sim_log) if robot.urdf_from_sim else None
        # a managed node: configure and activate it through its lifecycle services, as a
        # lifecycle manager would on a real arm
        for transition in ('configure', 'activate'):
            change_state(monitor, executor, CONTROLLER_NODE, transition,
                         alive=lambda: ctrl.poll() is None, why=lambda: _tail(ctrl_log))
        if recording and sim is not None:   # the sim's truth, which it sends once it runs
            watched.append(recorder.subscriptions[TRUTH_TOPIC])
        deadline = time.monotonic() + 30.0
        while any(s.get_publisher_count() == 0 for s in watched) and not interrupted:
            for name, p, log in procs:
                if p.poll() is not None:
                    raise RunFailed(f'{name} exited with status {p.returncode} before the '
                                    f'run: {_tail(log)}')
            if time.monotonic() > deadline:
                raise RunFailed(f'{" and ".join(n for n, _, _ in procs)} did not come up '
                                'within 30 s')
            executor.spin_once(timeout_sec=0.05)
        if progress:
            progress(f'{robot.controller} up (ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}); the run '
                     'starts')
        if sim is None:
            sim = start('sim_node', sim_cmd, sim_log)
        cpu0 = time.process_time()
        if recorder is not None:
            meta = {'robot': spec.robot, 'scenario': spec.scenario,
                    'controller': spec.controller, 'duration': repr(float(spec.duration)),
                    'timing': timing, 'ros_domain_id': env['ROS_DOMAIN_ID'],
                    **robot.metadata(spec)}
            meta.update(recorder.record_parameters(executor, [CONTROLLER_NODE, SIM_NODE]))
            writer.metadata(METADATA_NAME, meta)
            recorder.add({t: topics[t] for t in deferred})   # now the sim may start
        # ~/internals on every `every`-th sample, the first included
        n_expected = -(-(int(round(spec.duration / period)) + 1) // every)
        last_report = time.monotonic()
        spin_once, clock = executor.spin_once, time.monotonic
        while sim.poll() is None and not interrupted:
            if ctrl.poll() is not None:
                raise RunFailed(f'{robot.controller} died (status {ctrl.returncode}) during '
                                f'the run: {_tail(ctrl_log)}')
            # the processes are looked at ten times a second, not once per message: the
            # monitor may share its CPU with the nodes, and every call it makes is theirs
            check = clock() + 0.1
            while clock() < check:
                spin_once(timeout_sec=0.05)
            if progress and collecting and clock() - last_report > 1.0:
                last_report = clock()
                done = len(received) * every   # the samples, to within internals_every
                progress(f'{done} samples, t = {done * period:.2f} s')
        if interrupted:
            _stop(sim)
            drain()
        elif sim.returncode != 0:
            raise RunFailed(f'sim_node failed (status {sim.returncode}): {_tail(sim_log)}')
        end = time.monotonic() + 2.0
        while (collecting and len(received) < n_expected and time.monotonic() < end
               and not interrupted):
            executor.spin_once(timeout_sec=0.05)
        wall = time.monotonic() - t0
        monitor_cpu = time.process_time() - cpu0
    finally:
        for _, p, _ in procs:  # a node stopped here may still send (the controller's zero)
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
        raise RunFailed(f'{robot.controller} ended with status {ctrl.returncode}: '
                        f'{_tail(ctrl_log)}')
    if collecting and not received:
        raise RunFailed('no controller internals were received')
    columns = robot.columns(received, spec) if robot.columns is not None else {}
    return RunResult(columns, len(columns['t']) if columns else len(received), wall,
                     sim_log.read_text(), ctrl_log.read_text(), env, bool(interrupted),
                     monitor_cpu, every, spec.record or None)


def _label(spec: RunSpec) -> str:
    """Return a run's name in progress lines: S1 ARC, UR5E A1 ARC."""
    names = (spec.scenario, spec.controller) if spec.robot == 'scara' else (
        spec.robot, spec.scenario, spec.controller)
    return ' '.join(n.upper() for n in names)


def _run_in_worker(spec: RunSpec) -> RunResult:
    """Run one spec in a pool worker; progress lines go to stderr with the run's name."""
    from .runtime import on_worker_domain
    spec = on_worker_domain(spec)
    name = _label(spec)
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
                progress(f'{_label(spec)} done: {results[-1].samples} samples in '
                         f'{results[-1].wall:.1f} s')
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
