"""
Start ``sim_node`` and ``arm_controller_node`` as separate processes, record the run.

The arm's counterpart of :mod:`.bringup` (its helpers, its loopback-only DDS on a private
domain): the sim publishes the URDF on the latched ``/robot_description`` and the controller
takes it from there in its configure, as on a ros2_control system. The controller senses the
force at the flange, tared with the sensor's reading in free air at the start posture (what
``~/tare`` finds before contact; :meth:`~arc_force_control.core.plant.mujoco_simulate.ArmSimulator.
free_air_force`) and low-passed at 30 Hz, so a lock-step run equals the offline loop with
``force_source = flange_tared``, ``force_lowpass = 30`` bit for bit.

A monitor node in this process records every topic of the run to MCAP, the plant's truth
(``/arc_sim/truth``) among them, with the robot, the scenario, the law, the URDF and every
parameter of both nodes in the metadata. The sim starts once the monitor has matched the
controller's internals and commands: it subscribes the sim's joint states and wrench only
then, and the sim waits for two subscribers of each.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import signal
import tempfile
import time
from typing import Callable, Sequence

import yaml

from .bringup import (_environment, _pinned, _start, _stop, _tail, change_state, node_command,
                      placement, RunFailed)
from ..core.config.params import node_key, TRUTH_TOPIC
from ..core.config.urdf_params import arm_config_dir, CONTROLLER_NODE, gain_family, SIM_NODE

__all__ = ['ArmRunSpec', 'ArmRunResult', 'run_arm', 'run_arm_many', 'REPRODUCTION_LOWPASS',
           'free_air_tare']

#: The controller's force low-pass [Hz] in a reproduction (the flange reads the tool's m a).
REPRODUCTION_LOWPASS = 30.0


@dataclass
class ArmRunSpec:
    """What to run on an arm: the robot, the scenario, the law, the timing, the bag."""

    robot: str = 'ur5e'
    scenario: str = 'a1'
    controller: str = 'arc'
    duration: float = 10.0
    #: the law's tuned gains (config/arms/tuned); None: the baselines' yes, ARC's no
    tuned: bool | None = None
    realtime: bool = False
    controller_params: dict = field(default_factory=dict)
    sim_params: dict = field(default_factory=dict)
    domain_id: int | None = None
    log_dir: str | None = None
    record: str | None = None
    cpus: tuple[int, int, int] | None = None
    #: the sim and this process's monitor on ``cpus`` (the controller goes where the
    #: scheduler puts it); False: both left to the scheduler
    pin: bool = False
    #: the controller's internals_every: 1, every sample (what an exact analysis of the run
    #: needs); None: the node's default
    internals_every: int | None = 1
    #: a user's parameter files for both nodes, read after the package's (the run's own
    #: values, timing, duration and the rest, still last)
    params_files: Sequence[str] = ()


@dataclass
class ArmRunResult:
    """Where the bag is, how long the run took, and what the processes reported."""

    spec: ArmRunSpec
    bag: str | None
    samples: int
    wall: float
    sim_log: str
    controller_log: str


def _files(spec: ArmRunSpec) -> tuple[list[Path], list[Path]]:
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


def free_air_tare(spec: ArmRunSpec) -> list[float]:
    """Return the sim's F/T force in free air at home (the controller's ``ft_tare``)."""
    from ..core.config.urdf_params import load_arm_config, load_arm_plant_config
    from ..core.plant.mujoco_simulate import ArmSimulator
    arm, law = load_arm_config(spec.robot)
    plant = load_arm_plant_config(spec.scenario, robot=spec.robot)
    sim = ArmSimulator(arm, plant, law.sample_period, -20.0)
    return [float(v) for v in sim.free_air_force()]


def run_arm(spec: ArmRunSpec, progress: Callable[[str], None] | None = None) -> ArmRunResult:
    """Run the two arm nodes until the sim ends; RunFailed with the reason if anything fails."""
    cpus = placement(spec)
    with _pinned(cpus[2] if cpus else None):
        return _run(spec, cpus, progress)


def _run(spec: ArmRunSpec, cpus, progress) -> ArmRunResult:
    from .runtime import ROS_VARIABLES
    env = _environment(spec)
    os.environ.update({k: env[k] for k in ROS_VARIABLES if k in env})
    ctrl_files, sim_files = _files(spec)
    timing = 'realtime' if spec.realtime else 'lock_step'
    log_dir = Path(spec.log_dir or tempfile.mkdtemp(prefix='arc_arm_run_'))
    log_dir.mkdir(parents=True, exist_ok=True)
    overrides = log_dir / f'{spec.robot}_{spec.scenario}_{spec.controller}_overrides.yaml'
    recording = spec.record is not None
    # the run's own values, under the package files' keys: they update those in place
    overrides.write_text(yaml.safe_dump({
        node_key(CONTROLLER_NODE): {'ros__parameters': {
            'mode': spec.controller, 'timing': timing, 'autostart': False,
            'ft_tare': free_air_tare(spec), 'force_lowpass': REPRODUCTION_LOWPASS,
            **({} if spec.internals_every is None else
               {'internals_every': int(spec.internals_every)}),
            **spec.controller_params}},
        node_key(SIM_NODE): {'ros__parameters': {
            'duration': float(spec.duration), 'timing': timing,
            'min_subscribers': 2 if recording else 1,
            'clock_subscribers': 1 if recording else 0,
            'cpu_affinity': cpus[0] if cpus else -1, 'publish_truth': recording,
            'truth_subscribers': 1 if recording else 0,
            **spec.sim_params}},
    }))
    extra = [Path(f) for f in spec.params_files]
    for path in extra:
        if not path.is_file():
            raise RunFailed(f'no parameter file {path}')
    ctrl_cmd = node_command('arm_controller_node', [*ctrl_files, *extra, overrides])
    sim_cmd = node_command('sim_node', [*sim_files, *extra, overrides])

    import rclpy
    from rclpy.node import Node

    from .recorder import (ARM_TOPICS, BagWriter, METADATA_NAME, PARAMETER_EVENTS, Recorder,
                           RUN_TOPICS)
    from .runtime import make_executor

    rclpy.init(args=[])
    monitor = Node('arc_arm_run_monitor')
    executor = make_executor(monitor)
    counts = {'internals': 0}
    writer = recorder = None
    # the inputs once the metadata is written (the sim may start then), parameter events
    # from the run's start on (the declarations at start-up are in the metadata)
    inputs = ('/joint_states', '/ft_sensor/wrench', PARAMETER_EVENTS)
    if recording:
        Path(spec.record).parent.mkdir(parents=True, exist_ok=True)
        writer = BagWriter(str(spec.record))
        topics = {**RUN_TOPICS, **ARM_TOPICS}
        recorder = Recorder(monitor, writer, {t: v for t, v in topics.items() if t not in inputs},
                            on_message=lambda topic, data, _: counts.__setitem__(
                                'internals', counts['internals']
                                + (topic == '/arc_controller/internals')))
    ctrl_log, sim_log = log_dir / 'controller.log', log_dir / 'sim.log'
    procs = []
    interrupted = []
    previous = {s: signal.signal(s, lambda signum, frame: interrupted.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    t0 = time.monotonic()
    try:
        ctrl = _start(ctrl_cmd, env, ctrl_log)
        procs.append(ctrl)
        sim = _start(sim_cmd, env, sim_log)   # publishes /robot_description, latched
        procs.append(sim)
        for transition in ('configure', 'activate'):
            change_state(monitor, executor, CONTROLLER_NODE, transition,
                         alive=lambda: ctrl.poll() is None, why=lambda: _tail(ctrl_log))
        if recorder is not None:
            watched = ('/arc_controller/internals', '/effort_controller/commands', TRUTH_TOPIC)
            deadline = time.monotonic() + 30.0
            while not recorder.matched(watched) and not interrupted:
                for name, p, log in (('arm_controller_node', ctrl, ctrl_log),
                                     ('sim_node', sim, sim_log)):
                    if p.poll() is not None:
                        raise RunFailed(f'{name} exited with status {p.returncode} before the '
                                        f'run: {_tail(log)}')
                if time.monotonic() > deadline:
                    raise RunFailed('the nodes did not come up within 30 s')
                executor.spin_once(timeout_sec=0.05)
            meta = {'robot': spec.robot, 'scenario': spec.scenario,
                    'controller': spec.controller, 'duration': repr(float(spec.duration)),
                    'timing': timing, 'ros_domain_id': env['ROS_DOMAIN_ID'],
                    'urdf': _urdf(spec)}
            meta.update(recorder.record_parameters(executor, [CONTROLLER_NODE, SIM_NODE]))
            writer.metadata(METADATA_NAME, meta)
            recorder.add({t: RUN_TOPICS[t] for t in inputs})   # now the sim may start
        if progress:
            progress(f'nodes up (ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]})')
        last = time.monotonic()
        while sim.poll() is None and not interrupted:
            if ctrl.poll() is not None:
                raise RunFailed(f'arm_controller_node died (status {ctrl.returncode}) during '
                                f'the run: {_tail(ctrl_log)}')
            check = time.monotonic() + 0.1
            while time.monotonic() < check:
                executor.spin_once(timeout_sec=0.05)
            if progress and time.monotonic() - last > 2.0:
                last = time.monotonic()
                progress(f'{counts["internals"]} samples')
        if not interrupted and sim.returncode != 0:
            raise RunFailed(f'sim_node failed (status {sim.returncode}): {_tail(sim_log)}')
        every = int(spec.controller_params.get('internals_every', spec.internals_every
                                               or _internals_every(spec)))
        n_expected = -(-(int(round(spec.duration / _sample_period(spec))) + 1) // every)
        end = time.monotonic() + 2.0
        while recording and counts['internals'] < n_expected and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        wall = time.monotonic() - t0
    finally:
        for p in procs:
            if p.poll() is None:
                _stop(p)
        end = time.monotonic() + 0.5   # the controller's zero on its way out
        while recording and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        if writer is not None:
            writer.close()
        for s, handler in previous.items():
            signal.signal(s, handler)
        monitor.destroy_node()
        rclpy.try_shutdown()
    if ctrl.returncode not in (0, -signal.SIGINT):
        raise RunFailed(f'arm_controller_node ended with status {ctrl.returncode}: '
                        f'{_tail(ctrl_log)}')
    return ArmRunResult(spec, spec.record, counts['internals'], wall, sim_log.read_text(),
                        ctrl_log.read_text())


def _sample_period(spec: ArmRunSpec) -> float:
    from ..core.config.urdf_params import load_arm_config
    return load_arm_config(spec.robot)[1].sample_period


def _internals_every(spec: ArmRunSpec) -> int:
    from ..core.config.urdf_params import ArmControllerNodeConfig
    from ..core.config.params import read_params_files
    return int(read_params_files(_files(spec)[0], CONTROLLER_NODE).get(
        'internals_every', ArmControllerNodeConfig().internals_every))


def _urdf(spec: ArmRunSpec) -> str:
    from ..core.config.urdf_params import load_arm_config
    return load_arm_config(spec.robot)[0].load_urdf()


def _run_in_worker(spec: ArmRunSpec) -> ArmRunResult:
    from .runtime import on_worker_domain
    return run_arm(on_worker_domain(spec))


def run_arm_many(specs: Sequence[ArmRunSpec], jobs: int = 1,
                 progress: Callable[[str], None] | None = None) -> list[ArmRunResult]:
    """
    Run independent arm runs, ``jobs`` at a time, each on its own ROS_DOMAIN_ID.

    One at a time they run on this process's domain; side by side each on its pool worker's
    (:func:`.runtime.side_by_side_pool`).
    """
    import dataclasses

    from .runtime import side_by_side_pool
    if jobs <= 1:
        return [run_arm(s, progress) for s in specs]
    specs = [s if s.cpus else dataclasses.replace(s, cpus=placement(s, i % jobs))
             for i, s in enumerate(specs)]
    results = []
    with side_by_side_pool(jobs) as pool:
        futures = [pool.submit(_run_in_worker, s) for s in specs]
        for s, future in zip(specs, futures):
            results.append(future.result())
            if progress:
                progress(f'{s.robot} {s.scenario} {s.controller} done: '
                         f'{results[-1].samples} samples in {results[-1].wall:.1f} s')
    return results
