"""
``arc-force-control``: the package's command line.

Subcommands
-----------
simulate
    One offline closed-loop run (no ROS): prints its metrics, optionally writes a CSV trace.
run
    The same run through the ROS nodes, as two processes (lock-step or real time).
study
    The six offline runs of Section IV (S1, S2 x ARC, DRC, AC): the metrics tables and each of
    the paper's claims, confirmed or not, as markdown.
arm-study, arm-tune
    ``study --robot`` and ``tune --robot`` on the arms, by their older names.

Every verb takes ``--robot scara|ur5e|panda`` (``analyze`` and ``replay`` read it from the
bag) and ``--set`` where it runs a law.

"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import re
import sys
import time
from typing import Any, Sequence

import numpy as np
import yaml

from .analysis.study import SCENARIOS
from .core.config.loading import load_run, load_safety, load_section, load_sensor, split_overrides
from .core.config.params import (ApproachConfig, config_dir, ConfigError, INTERNALS_EVERY, MODES,
                                 PAPER_MODES, ScaraLimitsConfig, SensorConfig, specs)

#: The robots ``simulate --robot`` takes: Section IV's SCARA, and the general arms.
ROBOTS = ('scara', 'ur5e', 'panda')
ARM_SCENARIOS = ('a1', 'a2')
#: Seconds per run of the arm's reproduction through the nodes (its final span: the last 2 s).
ARM_REPRODUCTION_DURATION = 10.0
#: The arm nodes' parameters a run through the command line sets itself, and the option
#: that says them (a --set value would relabel the run, or take what it is scored from).
ARM_RUN_OWNED = {
    'robot': 'the arm is --robot', 'urdf': 'the arm is --robot (its packaged URDF)',
    'robot_description': "the sim publishes the robot's description",
    'mode': 'the law is --controller', 'timing': 'lock-step unless --realtime',
    'duration': 'the run lasts --duration', 'internals_every': 'see --internals-every',
    'autostart': 'the run drives the lifecycle', 'publish_truth': "the run's bag needs it",
    'truth_subscribers': 'the run sets it', 'min_subscribers': 'the run sets it',
    'clock_subscribers': 'the run sets it', 'cpu_affinity': 'see --pin',
    'ft_tare': 'the run tares in free air at home'}


def _parse_set(items: Sequence[str]) -> dict[str, Any]:
    """
    ``NAME=VALUE`` pairs, VALUE parsed as YAML (numbers, lists, strings).

    YAML 1.1 reads ``1e-05`` (no dot, what Python and JSON write) as a string: a string that
    Python reads as a number is taken as that number, in lists too.
    """
    out = {}
    for item in items:
        name, sep, value = item.partition('=')
        if not sep or not name:
            raise ConfigError(f'--set {item!r}: expected NAME=VALUE')
        out[name.strip()] = _number_or_text(yaml.safe_load(value))
    return out


def _number_or_text(value: Any) -> Any:
    """Return ``value`` with number-like strings (``1e-05``) as floats, lists element-wise."""
    if isinstance(value, list):
        return [_number_or_text(v) for v in value]
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _stop_line(columns, reason: str = '') -> list[str]:
    """
    Return the line that says a run was stopped (none if it was not): when, and why.

    A stopped run's figures after the stop are the stop's (the arm held where it was), not
    the law's: every summary says so, whatever its other lines read.
    """
    stop = np.asarray(columns.get('stop', ()), dtype=float)
    hit = np.flatnonzero(np.nan_to_num(stop) > 0.0)
    if hit.size == 0:
        return []
    t = float(np.asarray(columns['t'], dtype=float)[hit[0]])
    reason = re.sub(r'^t = [0-9.]+ s: ', '', reason)
    why = f': {reason}' if reason else ''
    return [f'  STOPPED            at t = {t:.3f} s by the safety layer{why}; the figures '
            'below include the stop, not the law alone']


def _summary(m: dict, robot: str, scenario: str, mode: str, wall: float, samples: int,
             stopped: list[str] | None = None) -> str:
    """Return a run's summary: its tracking errors, contact, inputs and final estimates."""
    from .analysis.robots import robot as robot_table
    table = robot_table(robot)
    full = f'0-{m["t_end"]:g} s'
    end = f'{m["final_from"]:g}-{m["t_end"]:g} s'
    name = '' if robot == 'scara' else f'{robot.upper()} '   # the default robot's unnamed
    lines = [f'{name}{scenario.upper()} {mode.upper()}: {samples} samples in {wall:.2f} s wall'
             + (f'; the law computed {m["law_samples"]:.0f} of them (the errors are theirs)'
                if m.get('law_samples', samples) < samples else ''), *(stopped or [])]
    for e in table.errors:
        rms_all, max_all, rms_end, max_end = (m[f'{k}_{e.key}_{w}'] * e.shown for w in
                                              ('all', 'final') for k in ('rms', 'max'))
        lines.append(f'  {e.label:<19}RMS {full:>8} {rms_all:8.3f} {e.unit:<3}  max '
                     f'{max_all:8.3f} {e.unit:<3}  RMS {end:>8} {rms_end:8.3f} {e.unit:<3}  '
                     f'max {max_end:8.3f} {e.unit}')
    lines.append(f'  contact            max f_n {m["max_f_n"]:.3f} N '
                 f'({"kept" if m["contact_kept"] else "LOST"})')
    if table.family == 'scara':
        lines += [f'  input u_r          max |u_r1| {m["max_u_r1"]:.1f} N, max |u_r2| '
                  f'{m["max_u_r2"]:.1f} N; RMS above 50 Hz / peak {m["chatter_u_r1"]:.2%}, '
                  f'{m["chatter_u_r2"]:.2%}',
                  '  final estimates    theta {:.4g} m/N, mu {:.4g}, beta [{:.4g}, {:.4g}, '
                  '{:.4g}], vartheta [{:.4g}, {:.4g}, {:.4g}]'.format(
                      m['final_theta_hat'], m['final_mu_hat'], m['final_beta_hat1'],
                      m['final_beta_hat2'], m['final_beta_hat3'], m['final_vartheta_hat1'],
                      m['final_vartheta_hat2'], m['final_vartheta_hat3'])]
    else:
        taus = [m[k] for k in sorted((k for k in m if k.startswith('max_tau')),
                                     key=lambda k: int(k[7:]))]
        lines += ['  torque             max |tau| per joint [N m] '
                  + ', '.join(f'{x:.1f}' for x in taus) + f'; saturated samples {m["saturated"]}',
                  f'  final estimates    k_e {m["final_k_e_hat"]:.0f} N/m, mu '
                  f'{m["final_mu_hat"]:.3f}, payload mass {m["final_mass_hat"]:.3f} kg']
    return '\n'.join(lines)


def _simulate_arm(args: argparse.Namespace) -> int:
    """``simulate --robot ur5e|panda``: the general arm's offline run."""
    from .analysis.metrics import final_span_of, run_metrics
    from .core.config.urdf_params import split_plant_overrides
    from .core.plant.mujoco_simulate import simulate_arm
    scenario = args.scenario or 'a1'
    if scenario not in ARM_SCENARIOS:
        raise ConfigError(f"scenario {scenario!r} is the SCARA's; the arms run "
                          f'{", ".join(ARM_SCENARIOS)}')
    if args.params_file or args.plant_step is not None:
        raise ConfigError("--params-file and --plant-step are the SCARA's; on an arm use "
                          '--set (the arm, law, plant, sensor and safety parameters)')
    law, plant, sensor, safety = split_plant_overrides(_parse_set(args.set))
    lowpass = float(law.pop('force_lowpass', 0.0))   # the controller node's low-pass
    t0 = time.perf_counter()
    log = simulate_arm(args.robot, scenario, args.controller, args.duration, law, plant,
                       tuned=True if args.tuned_gains else None, sensor=sensor, safety=safety,
                       force_lowpass=lowpass)
    wall = time.perf_counter() - t0
    span = final_span_of(args.robot, args.duration)   # the last 2 s, or the second half
    print(_summary(run_metrics(log.columns, robot=args.robot, final_span=span), args.robot,
                   scenario, args.controller, wall, len(log),
                   _stop_line(log.columns, log.meta.get('stop', ''))))
    if args.trace:
        Path(args.trace).parent.mkdir(parents=True, exist_ok=True)
        names = list(log.columns)
        log.to_csv(args.trace, names)
        print(f'  trace              {args.trace} ({len(log)} rows, {len(names)} columns)')
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    if args.robot != 'scara':
        return _simulate_arm(args)
    if args.scenario is None:
        args.scenario = 's1'
    elif args.scenario not in SCENARIOS:
        raise ConfigError(f"scenario {args.scenario!r} is an arm's; the SCARA runs "
                          f'{", ".join(SCENARIOS)}')
    from .analysis.metrics import run_metrics
    from .core.plant.scara_simulate import simulate
    overrides = _parse_set(args.set)
    if args.plant_step is not None:
        overrides['plant_step'] = args.plant_step
    geometry, plant, ctrl = load_run(args.scenario, args.controller, args.params_file,
                                     overrides)
    safety = load_safety(args.params_file, overrides)
    sensor = load_sensor(args.params_file, overrides)
    approach = load_section(ApproachConfig, args.params_file, overrides)
    limits = load_section(ScaraLimitsConfig, args.params_file, overrides)
    t0 = time.perf_counter()
    log = simulate(geometry, plant, ctrl, args.duration, safety, sensor, approach=approach,
                   limits=limits)
    wall = time.perf_counter() - t0
    print(_summary(run_metrics(log.columns), 'scara', args.scenario, args.controller, wall,
                   len(log), _stop_line(log.columns, log.meta.get('stop', ''))))
    if args.trace:
        Path(args.trace).parent.mkdir(parents=True, exist_ok=True)
        log.to_csv(args.trace)
        print(f'  trace              {args.trace} ({len(log)} rows)')
    return 0


def _positive_int(text: str) -> int:
    """Parse an integer >= 1 (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'{value} is below 1')
    return value


def _node_overrides(items) -> tuple[dict, dict]:
    """Route ``--set`` values to the controller's and the sim's ROS parameters."""
    from .core.config.loading import GUARD_SECTIONS
    from .core.config.params import coerce_param, ControllerConfig, GeometryConfig, PlantConfig
    values = _parse_set(items)
    ctrl_over, sim_over, safety_over = split_overrides(values)
    sim_over.update({k: v for k, v in values.items() if k in specs(SensorConfig)})
    # each value as its node declares it (--set k_z=[300,500] is a double array there)
    owner = {name: cls for cls in (SensorConfig, *GUARD_SECTIONS, PlantConfig, ControllerConfig,
                                   GeometryConfig) for name in specs(cls)}
    return ({k: coerce_param(owner[k], k, v) for k, v in {**ctrl_over, **safety_over}.items()},
            {k: coerce_param(owner[k], k, v) for k, v in sim_over.items()})


def _arm_node_overrides(items) -> tuple[dict, dict]:
    """Route ``--set`` values to the arm controller's and the arm sim's ROS parameters."""
    from .core.config.params import ApproachConfig, coerce_param, SafetyConfig, SimNodeConfig
    from .core.config.urdf_params import (ArmConfig, ArmControllerConfig,
                                          ArmControllerNodeConfig, ArmDrillConfig,
                                          ArmPlantConfig, ArmSensorConfig, ArmSimConfig)
    from .core.law.urdf_references import ArmTaskConfig
    controller = {name: cls for cls in (ArmConfig, ArmControllerConfig, SafetyConfig,
                                        ArmControllerNodeConfig, ArmTaskConfig,
                                        ApproachConfig, ArmDrillConfig) for name in specs(cls)}
    sim = {name: cls for cls in (ArmConfig, ArmPlantConfig, ArmSensorConfig, ArmSimConfig,
                                 SimNodeConfig) for name in specs(cls)}
    values = _parse_set(items)
    unknown = sorted(set(values) - set(controller) - set(sim))
    if unknown:
        raise ConfigError(f'--set {", ".join(unknown)}: no parameter of the arm controller or '
                          'the arm sim has this name (docs/nodes.md lists them)')
    owned = sorted(set(values) & set(ARM_RUN_OWNED))
    if owned:
        raise ConfigError('--set ' + '; '.join(f'{k}: {ARM_RUN_OWNED[k]}' for k in owned))
    # each value as its node declares it (a double stays a double: --set k_e=2500)
    return ({k: coerce_param(controller[k], k, v) for k, v in values.items() if k in controller},
            {k: coerce_param(sim[k], k, v) for k, v in values.items() if k in sim})


def _scenario_of(robot: str, scenario: str | None) -> str:
    """Return the robot's scenario (its first by default); ConfigError for another robot's."""
    own = SCENARIOS if robot == 'scara' else ARM_SCENARIOS
    if scenario is None:
        return own[0]
    if scenario not in own:
        raise ConfigError(f"scenario {scenario!r} is not the {robot}'s: it runs "
                          f'{", ".join(own)}')
    return scenario


def _nodes_run(start, spec):
    """Run ``start(spec)`` (a robot's nodes) with progress on stderr; None if it failed."""
    from .ros.bringup import RunFailed
    t0 = time.perf_counter()
    try:
        return start(spec, progress=lambda s: print(f'[{time.perf_counter() - t0:5.1f} s] {s}',
                                                    file=sys.stderr))
    except RunFailed as exc:
        print(f'arc-force-control run: {exc}', file=sys.stderr)
        return None


def _run_arm(args: argparse.Namespace) -> int:
    """``run --robot ur5e|panda``: the arm's nodes as processes, metrics from their bag."""
    import tempfile

    from .analysis.bag import BagError, read_bag, run_columns, stop_reason
    from .analysis.metrics import final_span_of, run_metrics
    from .ros.bringup import run, RunSpec
    scenario = _scenario_of(args.robot, args.scenario)
    ctrl_over, sim_over = _arm_node_overrides(args.set)
    scratch = None
    record = args.record
    if record is None:   # the metrics come from the plant's truth in the run's bag
        scratch = tempfile.TemporaryDirectory(prefix='arc_run_')
        record = str(Path(scratch.name) / 'run.mcap')
    every = args.internals_every or 1
    spec = RunSpec(scenario, args.controller, args.duration, args.realtime,
                   tuple(args.params_file), ctrl_over, sim_over, log_dir=args.log_dir,
                   record=record, pin=args.pin, internals_every=every, robot=args.robot)
    try:
        result = _nodes_run(run, spec)
        if result is None:
            return 1
        try:
            bag = read_bag(record)
            columns = run_columns(bag)
        except BagError as exc:
            print(f'arc-force-control run: {exc}', file=sys.stderr)
            return 1
        span = final_span_of(args.robot, args.duration)
        label = 'realtime' if args.realtime else 'lock-step'
        metrics = run_metrics(columns, robot=args.robot, final_span=span)
        print(_summary(metrics, args.robot, scenario, f'{args.controller} ({label}, ROS)',
                       result.wall, result.samples, _stop_line(columns, stop_reason(bag))))
        if every != 1:
            print(f'  the metrics are those of the samples ~/internals came with (one in '
                  f'{every}: internals_every)')
        if args.record:
            print(f'  recorded           {args.record}')
        if result.interrupted:
            print(f'  interrupted after {len(columns.get("t", ()))} samples; the metrics are '
                  'of those (the bag is complete up to there)')
    finally:
        if scratch is not None:
            scratch.cleanup()
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    if args.robot != 'scara':
        return _run_arm(args)
    args.scenario = _scenario_of('scara', args.scenario)
    from .analysis.metrics import run_metrics
    from .ros.bringup import run, RunSpec
    ctrl_over, sim_over = _node_overrides(args.set)
    # the node's default internals rate, unless a recording (analyzed later) wants them all
    every = args.internals_every if args.internals_every else (1 if args.record else None)
    spec = RunSpec(args.scenario, args.controller, args.duration, args.realtime,
                   args.params_file, ctrl_over, sim_over,
                   log_dir=args.log_dir,
                   record=args.record, pin=args.pin, internals_every=every)
    result = _nodes_run(run, spec)
    if result is None:
        return 1
    label = 'realtime' if args.realtime else 'lock-step'
    done = re.search(r'run complete: (\d+) samples', result.sim_log)
    print(_summary(run_metrics(result.columns), 'scara', args.scenario,
                   f'{args.controller} ({label}, ROS)', result.wall,
                   int(done.group(1)) if done else result.samples, _stop_line(result.columns)))
    if result.internals_every != 1:
        print(f'  the metrics are those of the {result.samples} samples ~/internals came with '
              f'(one in {result.internals_every}: internals_every; chattering needs more); '
              '--internals-every 1 for all')
    if args.record:
        print(f'  recorded           {args.record}')
    if result.interrupted:
        about = '' if result.internals_every == 1 else 'about '
        print(f'  interrupted after {about}{result.samples * result.internals_every} samples; '
              'the bag is complete up to there')
    return 0


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis.bag import BagError
    from .analysis.report import analyze_bags
    try:
        out = analyze_bags(args.bags, args.out, title='Analysis of ' + ', '.join(
            Path(b).name for b in args.bags))
    except BagError as exc:
        print(f'arc-force-control analyze: {exc}', file=sys.stderr)
        return 1
    print(out['summary'])
    print(f'\nwritten: {args.out}/metrics.json, {args.out}/report.md and '
          f'{len(out["figures"])} figures', file=sys.stderr)
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    from .ros.replay import replay
    from .ros.runtime import ros_environment
    import os
    os.environ.update(ros_environment())
    try:
        n = replay(args.bag, args.rate, progress=lambda s: print(s, file=sys.stderr),
                   wait_for_subscribers=args.wait_for_subscribers, topics=args.topics)
    except (OSError, ValueError) as exc:
        print(f'arc-force-control replay: {exc}', file=sys.stderr)
        return 1
    print(f'{n} messages published from {args.bag} (ROS_DOMAIN_ID='
          f'{os.environ["ROS_DOMAIN_ID"]})')
    return 0


def cmd_reproduce_arm(args: argparse.Namespace) -> int:
    """
    Run reproduce --robot: the arm's study through the ROS nodes (ros/bringup).

    a1 and a2 with ARC, DRC, AC and the two baselines, each a lock-step run recorded to
    ``out/<robot>_<scenario>_<law>.mcap`` (``--set``: the nodes' parameters changed in every
    run), then scored from the bags (:func:`~.analysis.report.analyze_bags`).
    """
    from .analysis.report import analyze_bags, REPRODUCTION_LAWS
    from .ros.bringup import REPRODUCTION_LOWPASS, run_many, RunFailed, RunSpec
    if 'mode' in _parse_set(args.set):   # the ten runs are a1, a2 x the five laws
        raise ConfigError('reproduce --set cannot change mode: the ten runs are a1, a2 x '
                          'ARC, DRC, AC, hybrid, admittance (use run --set for one run)')
    ctrl_over, sim_over = _arm_node_overrides(args.set)
    t0 = time.perf_counter()
    duration = args.duration if args.duration is not None else ARM_REPRODUCTION_DURATION
    out = Path(args.out if args.out is not None else f'runs/reproduce_{args.robot}')
    jobs = args.jobs or min(10, 2 * (os.cpu_count() or 1))   # two per core, ten runs
    print(f'[{time.perf_counter() - t0:5.1f} s] {args.robot}: 10 runs of {duration:g} s, '
          f'{jobs} at a time', file=sys.stderr)

    def progress(s):
        print(f'[{time.perf_counter() - t0:5.1f} s] {s}', file=sys.stderr)

    runs = [(scenario, law) for scenario in ARM_SCENARIOS for law in REPRODUCTION_LAWS]
    bags = [out / f'{args.robot}_{scenario}_{law}.mcap' for scenario, law in runs]
    specs = [RunSpec(scenario, law, duration, controller_params=dict(ctrl_over),
                     sim_params=dict(sim_over), record=str(bag),
                     log_dir=str(out / 'logs' / f'{args.robot}_{scenario}_{law}'),
                     robot=args.robot, pin=args.pin)
             for (scenario, law), bag in zip(runs, bags)]
    try:
        run_many(specs, jobs, progress)
    except RunFailed as exc:
        print(f'arc-force-control reproduce: {exc}', file=sys.stderr)
        return 1
    progress('analyzing the bags')
    report = analyze_bags(
        bags, out, f'The law on the {args.robot.upper()} through the ROS nodes',
        sensing='The controller senses the force as on a real arm: the wrist F/T wrench, '
        f'tared in free air at the start posture, low-passed at {REPRODUCTION_LOWPASS:g} Hz. '
        'ARC, DRC and AC run the reference gains, hybrid and admittance their tuned ones.')
    print(report['summary'])
    held = sum(c.confirmed for c in report['claims'])
    print(f'\n[{time.perf_counter() - t0:5.1f} s] {held} of {len(report["claims"])} claims held; '
          f'{out}/report.md, metrics.json, {len(report["figures"])} figures, 10 bags',
          file=sys.stderr)
    return 0 if report['held'] else 1


def cmd_reproduce(args: argparse.Namespace) -> int:
    if args.robot != 'scara':
        return cmd_reproduce_arm(args)
    ctrl_over, sim_over = _node_overrides(args.set)
    fixed = sorted({'mode', 'scenario'} & {*ctrl_over, *sim_over})
    if fixed:   # the six runs are S1, S2 x ARC, DRC, AC: their bags are labelled so
        raise ConfigError(f'reproduce --set cannot change {", ".join(fixed)}: the six runs '
                          'are S1, S2 x ARC, DRC, AC (use run --set for one run)')
    if args.duration is None:
        args.duration = 10.0
    if args.out is None:
        args.out = 'runs/reproduce'
    from .analysis.report import analyze_bags
    from .ros.bringup import run_many, RunFailed, RunSpec
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    runs = [(s, m) for s in SCENARIOS for m in PAPER_MODES]
    bags = [out / f'{scenario}_{mode}.mcap' for scenario, mode in runs]
    specs = [RunSpec(scenario, mode, args.duration, controller_params=ctrl_over,
                     sim_params=sim_over, record=str(bag),
                     log_dir=str(out / 'logs' / f'{scenario}_{mode}'), pin=args.pin)
             for (scenario, mode), bag in zip(runs, bags)]
    # lock-step loops are latency-bound and discovery waits idle: two runs per core
    jobs = args.jobs or min(len(specs), 2 * (os.cpu_count() or 1))
    print(f'[{time.perf_counter() - t0:5.1f} s] {len(specs)} runs, {jobs} at a time',
          file=sys.stderr)
    try:
        run_many(specs, jobs, progress=lambda s: print(
            f'[{time.perf_counter() - t0:5.1f} s] {s}', file=sys.stderr))
    except RunFailed as exc:
        print(f'arc-force-control reproduce: {exc}', file=sys.stderr)
        return 1
    print(f'[{time.perf_counter() - t0:5.1f} s] analyzing the bags', file=sys.stderr)
    report = analyze_bags([str(b) for b in bags], out,
                          title='Reproduction of Section IV through the ROS nodes')
    return _report_verdict(report, out, len(bags), t0)


def _report_verdict(report: dict, out: Path, n_bags: int, t0: float) -> int:
    """Print the report's summary; 0 only if every one of the expected claims is confirmed."""
    from .analysis.claims import EXPECTED_CLAIMS
    claims = report['claims']
    n_ok = sum(c.confirmed for c in claims)
    print(report['summary'])
    print(f'\n[{time.perf_counter() - t0:5.1f} s] {n_ok} of {len(claims)} claims confirmed; '
          f'{out}/report.md, metrics.json, {len(report["figures"])} figures, {n_bags} bags',
          file=sys.stderr)
    if len(claims) != EXPECTED_CLAIMS:
        print(f'arc-force-control reproduce: {len(claims)} claims decided, '
              f'{EXPECTED_CLAIMS} expected (are the bags complete, with their parameters?)',
              file=sys.stderr)
        return 1
    return 0 if n_ok == len(claims) else 1


def _write_report(text: str, out: str | None) -> None:
    """Write a study's markdown to ``out`` (if given), saying so on stderr."""
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(text + '\n')
        print(f'\nwritten to {out}', file=sys.stderr)


def _one_family(robots: Sequence[str], verb: str) -> bool:
    """Return whether ``robots`` are the arms (False: the SCARA); ConfigError for a mix."""
    arms = [r != 'scara' for r in robots]
    if any(arms) and not all(arms):
        raise ConfigError(f'{verb} --robot: the SCARA and the arms are studied apart (their '
                          'scenarios and claims differ): give scara, or one or both arms')
    return all(arms)


def cmd_study(args: argparse.Namespace) -> int:
    """``study`` (and ``arm-study``): each robot's offline study, its tables and claims."""
    from .analysis.plots import write_study_figures
    from .analysis.study import run_study, study_markdown
    if _one_family(args.robot, 'study') and args.set:
        raise ConfigError('study --robot ur5e|panda takes no --set: the study runs each '
                          'law on its reference or tuned gains (config/arms/); use '
                          'simulate --robot ... --set for one run')
    t0 = time.perf_counter()
    studies = {robot: run_study(
        args.duration, _parse_set(args.set) or None, robot=robot,
        progress=lambda s: print(f'[{time.perf_counter() - t0:5.1f} s] {s}', file=sys.stderr))
        for robot in args.robot}
    text, ok = study_markdown(studies, args.duration)
    print(text)
    if args.figures:
        paths = [p for robot, s in studies.items() for p in write_study_figures(
            {k: v.columns for k, v in s.logs.items()}, s.truth, args.figures, robot)]
        print(f'\n{len(paths)} figures written to {args.figures}', file=sys.stderr)
    _write_report(text, args.out)
    return 0 if (ok or not args.check) else 1


def cmd_tune(args: argparse.Namespace) -> int:
    """``tune`` (and ``arm-tune``): every law's gains on each robot, by the one procedure."""
    from .analysis.tuning import spaces, tune, tuning_markdown, write_gains
    arms = _one_family(args.robot, 'tune')
    laws = args.controller
    for robot in args.robot:
        wrong = sorted(set(laws or ()) - set(spaces(robot)))
        if wrong:
            raise ConfigError(f'tune --robot {" ".join(args.robot)}: the arms tune '
                              f'{", ".join(spaces(robot))} (DRC and AC run ARC\'s gains), not '
                              f'{", ".join(wrong)}')
    out = args.out or ('runs/arm_tune' if arms else 'runs/tune')
    t0 = time.perf_counter()
    results = {}
    for robot in args.robot:
        for law in [m for m in spaces(robot) if m in (laws or spaces(robot))]:
            results[robot, law] = tune(law, out, args.workers, progress=not args.quiet,
                                       robot=robot, fixed=_parse_set(args.set))
            best, _, cands = results[robot, law]
            print(f'[{time.perf_counter() - t0:6.1f} s] {robot} {law}: candidate '
                  f'{best["candidate"]}, passed {best["passed"]}/{best["cases"]}, worst '
                  f'{best["worst"]:.3f}', file=sys.stderr)
            if args.write_gains:
                path = write_gains(law, cands[best['candidate']], robot=robot)
                print(f'  gains written to {path}', file=sys.stderr)
    text = tuning_markdown(results)
    print(text.rstrip('\n'))
    if args.markdown:
        Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(args.markdown).write_text(text)
        print(f'written to {args.markdown}', file=sys.stderr)
    # 1 if a chosen candidate does not pass every case
    return 0 if all(b['passed'] == b['cases'] for b, _, _ in results.values()) else 1


def cmd_demos(args: argparse.Namespace) -> int:
    from .analysis.demos import demos_markdown, DEMO_FIGURES, write_demos
    numbers = write_demos(args.out)
    text = demos_markdown(numbers)
    print(text)
    print(f'\n{len(DEMO_FIGURES)} figures written to {args.out}', file=sys.stderr)
    if args.markdown:
        Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(args.markdown).write_text(text + '\n')
        print(f'written to {args.markdown}', file=sys.stderr)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .analysis.sweep import load_spec, run_sweep, with_fixed
    from .analysis.sweep_report import write_report
    from .analysis.robots import robot as robot_table
    path = args.spec
    if path is None:   # the robot's default spec
        path = str(config_dir() / 'sweeps' / robot_table(args.robot or 'scara').sweep_spec)
    spec = load_spec(path)
    if args.robot is not None and args.robot != spec.robot:
        if robot_table(args.robot).family != robot_table(spec.robot).family:
            raise ConfigError(f'sweep --robot {args.robot}: {path} is a sweep of the '
                              f"{spec.robot}'s parameters; give a spec of the "
                              f"{'SCARA' if args.robot == 'scara' else 'arms'} (config/sweeps/)")
        import dataclasses
        spec = dataclasses.replace(spec, robot=args.robot)
    if args.set:   # fixed in every case, as the spec's own fixed values are
        spec = with_fixed(spec, _parse_set(args.set))
    args.spec = path
    out = Path(args.out)
    results = out / 'results.csv'
    if args.fresh and results.exists():
        results.unlink()
    t0 = time.perf_counter()
    try:
        rows = run_sweep(spec, results, workers=args.workers, dask_address=args.dask,
                         progress=not args.quiet)
    except KeyboardInterrupt:
        print(f'\ninterrupted: finished cases are in {results}; run the same command again '
              'to resume', file=sys.stderr)
        return 130
    wall = time.perf_counter() - t0
    names = [a.name for a in spec.axes]
    if robot_table(spec.robot).family == 'arm':   # the arm's report: failures per law
        from .analysis.sweep_report import arm_sweep_markdown
        report = Path(args.report) if args.report else out / 'report.md'
        report.parent.mkdir(parents=True, exist_ok=True)
        report.write_text(arm_sweep_markdown(rows, f'Sweep {spec.name}', spec.controllers))
        print(f'{len(rows)} cases in {results} ({wall:.1f} s wall this time)\nreport: {report}')
        return 0
    default_xy = spec.heatmap or tuple(names[:2])
    x_axis = args.x or (default_xy[0] if default_xy else None)
    y_axis = args.y or (default_xy[1] if len(default_xy) > 1 else None)
    print(f'{len(rows)} cases in {results} ({wall:.1f} s wall this time)')
    if x_axis and y_axis:
        for axis in (x_axis, y_axis):
            if axis not in names:
                raise ConfigError(f'--x/--y: {axis!r} is not an axis of {args.spec} '
                                  f'({", ".join(names)})')
        report = write_report(rows, out, names, spec.controllers, x_axis, y_axis,
                              f'Sweep {spec.name}',
                              [a.name for a in spec.axes if a.scale == 'log'],
                              report=args.report, figures=args.figures)
        print(f'report: {report}')
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog='arc-force-control',
        description="Adaptive robust motion and force control (Yao & Tomizuka): the paper's "
                    'SCARA on its rotating compliant surface, and the same law on a UR5e or a '
                    'Franka Panda pressing on a compliant table.')
    sub = ap.add_subparsers(dest='command', required=True, metavar='COMMAND')

    def common() -> argparse.ArgumentParser:
        """Return a parent of --duration and --set, a new one per verb: each may set a default."""
        parent = argparse.ArgumentParser(add_help=False)
        parent.add_argument('--duration', type=float, default=10.0, metavar='S',
                            help='simulated time in seconds (default 10)')
        parent.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                            help='override a parameter of config/*.yaml, e.g. --set '
                                 'k_z=[300,400] (repeatable)')
        return parent

    s = sub.add_parser('simulate', parents=[common()],
                       help='one offline closed-loop run (no ROS), metrics printed',
                       description='Run the plant and the sampled law offline and print the '
                                   'metrics of the run.')
    s.add_argument('--robot', choices=ROBOTS, default='scara',
                   help="scara: Section IV's 2-DOF SCARA; ur5e, panda: the general law on a "
                        '6- or 7-DOF arm, MuJoCo plant (needs the arm extra) (default scara)')
    s.add_argument('--scenario', choices=SCENARIOS + ARM_SCENARIOS, default=None,
                   help='SCARA: s1 parametric uncertainty only, s2 moving surface and 30 N '
                        'disturbances (default s1); arm: a1 unknown payload, stiffness and '
                        'friction, a2 as a1 with a moving table and switching disturbances '
                        '(default a1)')
    s.add_argument('--controller', choices=MODES, default='arc',
                   help='control law (default arc)')
    s.add_argument('--trace', metavar='FILE.csv', help='write one CSV row per 2 ms sample')
    s.add_argument('--tuned-gains', action='store_true',
                   help='arm: ARC, DRC and AC run the gains `make arm-tune` chose for ARC '
                        '(default: the reference gains of config/arms/law.yaml; the '
                        'baselines always run their tuned gains)')
    s.add_argument('--params-file', action='append', default=[], metavar='FILE.yaml',
                   help="extra ROS parameter file read after the package's (repeatable)")
    s.add_argument('--plant-step', type=float, metavar='S',
                   help='RK4 step of the plant in seconds (default from sim.yaml)')
    s.set_defaults(func=cmd_simulate)

    r = sub.add_parser('run', parents=[common()],
                       help='run sim_node and controller_node as ROS processes, metrics printed',
                       description='Start the simulated robot and the controller as two ROS 2 '
                                   'processes on loopback-only DDS (a private ROS_DOMAIN_ID '
                                   'unless one is set), wait for the run to end and print its '
                                   'metrics.')
    r.add_argument('--robot', choices=ROBOTS, default='scara',
                   help='scara (default): Section IV through sim_node and controller_node; '
                        'ur5e or panda: through sim_node and arm_controller_node, the '
                        "metrics scored from the plant's truth in the run's bag")
    r.add_argument('--scenario', choices=SCENARIOS + ARM_SCENARIOS,
                   help='s1 or s2 on the SCARA (default s1), a1 or a2 on an arm (default a1)')
    r.add_argument('--controller', choices=MODES, default='arc')
    r.add_argument('--realtime', action='store_true',
                   help='advance with the wall clock (controller on a 500 Hz timer) instead '
                        'of lock-step')
    r.add_argument('--params-file', action='append', default=[], metavar='FILE.yaml',
                   help='extra ROS parameter file for both nodes (repeatable)')
    r.add_argument('--record', metavar='FILE.mcap',
                   help='record every topic of the run to an MCAP bag (rosbag2 conventions)')
    r.add_argument('--internals-every', type=_positive_int, metavar='N',
                   help='the controller publishes ~/internals on every N-th sample (default: 1 '
                        "with --record, for an exact analysis; else the node's "
                        f'{INTERNALS_EVERY}, a 50 Hz monitor; on an arm 1, whose metrics come '
                        "from the run's bag)")
    r.add_argument('--log-dir', metavar='DIR', help="keep the nodes' output in DIR")
    r.add_argument('--pin', action=argparse.BooleanOptionalAction, default=False,
                   help="put a lock-step run's nodes on one CPU (a recorder on the next); "
                        'default: wherever the scheduler puts them. Which is faster depends '
                        'on the machine: benchmarks/bench_ros.py measures both. A real-time '
                        'run stays unpinned (both nodes work at once)')
    r.set_defaults(func=cmd_run)

    a = sub.add_parser('analyze', help='metrics, a report and figures from recorded bags',
                       description='Read MCAP bags (mcap reader, ROS 2 decoder), compute each '
                                   "run's metrics and write metrics.json, report.md and "
                                   "figures; with all six runs, the paper's claims too.")
    a.add_argument('bags', nargs='+', metavar='BAG')
    a.add_argument('--out', default='runs/analysis', metavar='DIR',
                   help='output folder (default runs/analysis)')
    a.set_defaults(func=cmd_analyze)

    rp = sub.add_parser('replay', help='republish a bag on its topics with /clock',
                        description='Republish a bag on its topics at its log times, like '
                                    'ros2 bag play (loopback DDS, ROS_DOMAIN_ID from the '
                                    'environment or a private one).')
    rp.add_argument('bag', metavar='BAG')
    rp.add_argument('--rate', type=float, default=1.0,
                    help='time scale: 2 plays twice as fast, 0 as fast as possible')
    rp.add_argument('--wait-for-subscribers', type=int, default=0, metavar='N',
                    help='start once the topics have N matched subscribers in all (default 0: '
                         'at once)')
    rp.add_argument('--topics', nargs='+', metavar='TOPIC',
                    help='publish only these topics (default: every topic of the bag except '
                         'the command topic /effort_controller/commands, which a live robot '
                         'would act on; name it here to replay it)')
    rp.set_defaults(func=cmd_replay)

    rr = sub.add_parser('reproduce', parents=[common()],
                        help='the main job: Section IV through the ROS nodes, recorded and '
                             'analyzed',
                        description='Run all six runs (ARC, DRC, AC x S1, S2) through '
                                    'sim_node and controller_node in lock-step, record each '
                                    'to DIR/<scenario>_<controller>.mcap, analyze the bags '
                                    'and write report.md, metrics.json and the figures.')
    rr.add_argument('--robot', default='scara', choices=('scara', 'ur5e', 'panda'),
                    help='scara (default): Section IV; ur5e or panda: a1 and a2 with ARC, DRC, '
                         'AC, hybrid and admittance through sim_node and '
                         'arm_controller_node, recorded to DIR/<robot>_<scenario>_<law>.mcap, '
                         f'{ARM_REPRODUCTION_DURATION:g} s each unless --duration says')
    rr.add_argument('--out', default=None, metavar='DIR',
                    help='output folder (default runs/reproduce, runs/reproduce_<robot>)')
    rr.add_argument('--jobs', type=int, default=0, metavar='N',
                    help='runs at a time, each on its own ROS_DOMAIN_ID (default: two per '
                         'core; 1: one after the other)')
    rr.add_argument('--pin', action=argparse.BooleanOptionalAction, default=False,
                    help='put each run on one CPU, the runs spread over the CPUs; default: '
                         'wherever the scheduler puts them')
    rr.set_defaults(func=cmd_reproduce, duration=None)   # by robot: 10 s, or the arm's

    st = sub.add_parser('study', parents=[common()],
                        help='the six offline runs of Section IV: tables and claims',
                        description='Run S1 and S2 with ARC, DRC and AC offline and print the '
                                    'metrics tables and each claim of the paper as markdown.')
    st.add_argument('--robot', nargs='+', choices=ROBOTS, default=['scara'],
                    help='scara (default): Section IV; ur5e and/or panda: a1 and a2 with every '
                         'law on each arm (what arm-study runs)')
    st.add_argument('--out', metavar='FILE.md', help='also write the markdown to FILE.md')
    st.add_argument('--figures', metavar='DIR',
                    help='write the paper-like figures (PNG) into DIR')
    st.add_argument('--check', action='store_true',
                    help='exit with status 1 when a claim is not confirmed')
    st.set_defaults(func=cmd_study)

    asd = sub.add_parser('arm-study',
                         help='study --robot ur5e panda, by its older name: a1 and a2 with '
                              'every law on the arms (needs the arm extra)',
                         description='Run a1 and a2 offline on each arm: ARC, DRC and AC on '
                                     'the reference gains (config/arms/law.yaml), ARC tuned '
                                     'and the hybrid and admittance baselines on their tuned '
                                     'gains (config/arms/tuned); print the metrics tables and '
                                     'the claims as markdown.')
    asd.add_argument('--robot', nargs='+', choices=ROBOTS[1:], default=list(ROBOTS[1:]),
                     help='the arms to run (default both)')
    asd.add_argument('--duration', type=float, default=10.0, metavar='S',
                     help='simulated time per run in seconds (default 10)')
    asd.add_argument('--figures', metavar='DIR', help='write the figures into DIR')
    asd.add_argument('--out', metavar='FILE.md', help='also write the markdown to FILE.md')
    asd.add_argument('--check', action='store_true',
                     help='exit 1 if a claim did not hold')
    asd.set_defaults(func=cmd_study, set=[])

    at = sub.add_parser('arm-tune',
                        help='tune --robot ur5e panda, by its older name: ARC and the '
                             'baselines tuned on the arms (needs the arm extra)',
                        description='The tuning procedure of `tune` on the UR5e and the Panda: '
                                    'incumbent, Latin hypercube, local search; profile a1 and '
                                    'a2; report as markdown.')
    at.add_argument('--robot', nargs='+', choices=ROBOTS[1:], default=list(ROBOTS[1:]),
                    help='the arms to tune on (default both)')
    at.add_argument('--law', nargs='+', choices=('arc', 'hybrid', 'admittance'),
                    dest='controller', help='the laws to tune (default all three)')
    at.add_argument('--out', default='runs/arm_tune', metavar='DIR',
                    help="folder of the cases' results (default runs/arm_tune; resumable)")
    at.add_argument('--workers', type=int, default=2, help='processes (default 2)')
    at.add_argument('--markdown', metavar='FILE.md', help='also write the report to FILE.md')
    at.add_argument('--write-gains', action='store_true',
                    help='write each choice to config/arms/tuned/<robot>_<law>.yaml')
    at.add_argument('--verbose', action='store_false', dest='quiet',
                    help='show the progress of the cases')
    at.set_defaults(func=cmd_tune)

    dm = sub.add_parser('demos', help='offline runs of what a real arm needs: approach, '
                                      'references, gain change, force low-pass',
                        description='Run the demonstrations offline (each equals the run '
                                    'through the nodes): approach-contact-track-retract, '
                                    'live references, a gain change mid-run, the force '
                                    'low-pass on a noisy sensor, and the first-contact peak '
                                    'over surface stiffness, and Theorem 1 checked online. '
                                    'Writes five figures and prints the numbers as markdown.')
    dm.add_argument('--out', default='runs/demos', metavar='DIR',
                    help='folder for the figures (default runs/demos)')
    dm.add_argument('--markdown', metavar='FILE.md', help='also write the numbers to FILE.md')
    dm.set_defaults(func=cmd_demos)

    pool = argparse.ArgumentParser(add_help=False)   # how sweep and tune run their cases
    pool.add_argument('--workers', type=int, metavar='N',
                      help='local worker processes (default: all cores)')
    pool.add_argument('--quiet', action='store_true', help='no progress bar')

    sw = sub.add_parser('sweep', parents=[pool],
                        help='a robustness study: many offline runs over surfaces, sensing '
                             'and controllers, a table and heat maps',
                        description='Run every case of a sweep spec (YAML: base scenario, '
                                    'controllers, axes; grid or Latin hypercube) offline, '
                                    'on all local cores or a Dask cluster. Each finished case '
                                    'is appended to OUT/results.csv with the command that '
                                    'reruns it; running again resumes. Writes OUT/report.md '
                                    'with heat maps.')
    sw.add_argument('spec', nargs='?', metavar='SPEC.yaml',
                    help="sweep spec (default config/sweeps/default.yaml, or an arm's "
                         'config/sweeps/arm.yaml with --robot ur5e|panda)')
    sw.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                    help="fix a parameter in every case, over the spec's own fixed values "
                         '(not one of its axes), e.g. --set force_noise=1.0 (repeatable)')
    sw.add_argument('--robot', choices=ROBOTS,
                    help="run the spec on this robot (default: the spec's own); an arm's "
                         "spec runs on either arm, the SCARA's on the SCARA")
    sw.add_argument('--out', default='runs/sweep', metavar='DIR',
                    help='results and report folder (default runs/sweep)')
    sw.add_argument('--dask', metavar='ADDRESS',
                    help='run on this Dask distributed scheduler (e.g. tcp://host:8786)')
    sw.add_argument('--x', metavar='AXIS',
                    help="heat map x axis (default: the spec's heatmap, else its first axis)")
    sw.add_argument('--y', metavar='AXIS',
                    help="heat map y axis (default: the spec's heatmap, else its second axis)")
    sw.add_argument('--report', metavar='FILE.md',
                    help='write the report here (default OUT/report.md)')
    sw.add_argument('--figures', metavar='DIR', help='write the heat maps here (default OUT)')
    sw.add_argument('--fresh', action='store_true',
                    help='discard earlier results in OUT instead of resuming')
    sw.set_defaults(func=cmd_sweep)

    tu = sub.add_parser('tune', parents=[pool],
                        help="every law's gains by one procedure: the same budget, a robust "
                             'objective over a sensing profile',
                        description='Tune each law (arc, drc, ac, hybrid, admittance) the same '
                                    'way: its incumbent gains and 24 Latin-hypercube points '
                                    'over its ranges, each run on S1 and S2 (4 s) under force '
                                    'delay 0-2 samples, command delay 0-1, 1 N noise and bias. '
                                    'The candidate that fails the fewest of these cases, then '
                                    'has the least worst RMS e_p [mm] + RMS e_f [N], is '
                                    'chosen. Prints (and writes) the report; exits 1 if a '
                                    'chosen candidate does not pass every case.')
    tu.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                    help='a parameter every case runs with, e.g. --set k_e=6000 (not a tuned '
                         'gain or the sensing profile; repeatable)')
    tu.add_argument('--robot', nargs='+', choices=ROBOTS, default=['scara'],
                    help='scara (default): every law on S1 and S2; ur5e and/or panda: ARC, '
                         'hybrid and admittance on a1 and a2 (what arm-tune runs; DRC and AC '
                         "run ARC's gains there)")
    tu.add_argument('--controller', action='append', choices=['arc', 'drc', 'ac', 'hybrid',
                                                              'admittance'],
                    help='tune only this law (repeatable; default every law the robot tunes)')
    tu.add_argument('--out', metavar='DIR',
                    help="folder of the cases' results (default runs/tune, runs/arm_tune on "
                         'an arm; resumable)')
    tu.add_argument('--markdown', metavar='FILE.md', help='also write the report to FILE.md')
    tu.add_argument('--write-gains', action='store_true',
                    help="write each chosen law's gains to config/tuned/<law>.yaml (what the "
                         'sweeps run), on an arm to config/arms/tuned/<robot>_<law>.yaml')
    tu.set_defaults(func=cmd_tune)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``arc-force-control`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f'arc-force-control: configuration error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
