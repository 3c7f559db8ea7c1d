"""
Benchmark the ROS nodes against the floors of this machine, measured in the same run.

Prints figures; asserts nothing. This VM's speed drifts by up to 2x within minutes, so every
figure is printed beside a floor measured right next to it, over repeats (min / median /
max); ``--markdown FILE`` writes them as a table (``make bench`` writes
docs/performance_ros.md):

* lock-step: the sim's loop over a 10 s run (S1 ARC, S1 DRC, S2 AC) through
  ``arc-force-control run`` with the controller's defaults, unpinned (the default) and on
  one CPU, each against the transport floor measured right before it (``transport_floor.py``:
  the same messages, no law, no plant) in its own placement and unpinned. Targets: loop <=
  1.3x the unpinned floor; overhead = loop - floor - work <= 0.15x the floor, work = the
  plant's integration and the law's compute per sample (the nodes' own phase figures) times
  the samples. Which placement's S1 ARC loop measured faster;
* the sim's share of the overhead: sim_node against the floor's answer;
* start-up: from the call of ``run`` to the sim's first sample of each run above, against
  a bare rclpy process started 2 s after another until matched, measured right before it;
  target <= that + 1.0 s;
* the cost of ~/internals on every sample against the default (every 10th), as pairs,
  unpinned and with the monitor that takes them off the nodes' CPU;
* recording: the same run with and without recording every topic to MCAP (internals on
  every sample in both), as pairs, beside what one more raw reader of every topic costs the
  floor; target <= +10 %;
* real time at 500 Hz: p99 of abs(period - T), missed samples, watchdog trips while the sim
  runs, beside a bare 500 Hz deadline loop's own p99 and misses (targets: bare + 0.1 ms,
  bare + 0.1 %, 0);
* controller_node peak resident memory (target <= 80 MB) beside a bare rclpy node's;
* the arms: a1 ARC 10 s lock-step through ``arm_sim_node`` and ``arm_controller_node`` on
  the UR5e and the Panda (unpinned), each against the floor with its number of joints and
  beside S1 ARC through the SCARA's nodes (target 1.3x), and the arm controller's peak
  resident memory with pinocchio loaded (target <= 150 MB);
* with ``--reproduce``: ``arc-force-control reproduce`` (target 30 s) and ``reproduce --robot
  ur5e`` (target 60 s) end to end, with the CPU their processes used.

    python benchmarks/bench_ros.py [--repeat N] [--realtime-duration S] [--reproduce]
                                   [--skip lockstep internals recording realtime arm]
                                   [--markdown FILE]
"""

import argparse
import os
from pathlib import Path
import re
import statistics
import subprocess
import sys
import tempfile
import time

from arc_force_control.ros.arm_bringup import ArmRunSpec, run_arm
from arc_force_control.ros.bringup import run, RunSpec
from arc_force_control.ros.runtime import ros_environment

HERE = Path(__file__).resolve().parent
SAMPLES = 5001
RUNS = (('s1', 'arc'), ('s1', 'drc'), ('s2', 'ac'))


def spread(values, unit='', scale=1.0, digits=3) -> str:
    """Format min / median / max of values."""
    v = [x * scale for x in values]
    return (f'{min(v):.{digits}g} / {statistics.median(v):.{digits}g} / {max(v):.{digits}g}'
            f'{unit}')


def _role(role: str, cpu: int | None = None) -> subprocess.Popen:
    """Start ``transport_floor.py role`` in the background, on ``cpu`` if given."""
    pin = None if cpu is None else (lambda: os.sched_setaffinity(0, {cpu}))
    return subprocess.Popen([sys.executable, str(HERE / 'transport_floor.py'), role],
                            env=dict(os.environ), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, preexec_fn=pin)


def transport_floor(samples: int = SAMPLES, cpu: int | None = None, joints: int = 2,
                    listener: bool = False, listener_cpu: int | None = None) -> float:
    """
    Time the bare lock-step pattern for ``samples`` samples [s], both on ``cpu`` if given.

    ``listener``: with one more raw reader of every topic (on ``listener_cpu`` if given).
    """
    pin = None if cpu is None else (lambda: os.sched_setaffinity(0, {cpu}))
    background = [_role('answer', cpu)] + ([_role('listen', listener_cpu)] if listener else [])
    try:
        out = subprocess.run([sys.executable, str(HERE / 'transport_floor.py'), 'plant',
                              str(samples), str(joints), str(1 + listener)],
                             env=dict(os.environ), capture_output=True, text=True,
                             timeout=300, preexec_fn=pin).stdout
    finally:
        for p in background:
            p.terminate()
            p.wait(timeout=10)
    return float(re.search(r'samples in ([\d.]+) s', out).group(1))


def bare_node_rss(joints: int = 2) -> float:
    """Peak resident memory [MB] of the floor's plant: a bare rclpy node with these messages."""
    answer = _role('answer')
    try:
        out = subprocess.run([sys.executable, str(HERE / 'transport_floor.py'), 'plant', '500',
                              str(joints)], env=dict(os.environ), capture_output=True,
                             text=True, timeout=120).stdout
    finally:
        answer.terminate()
        answer.wait(timeout=10)
    return float(re.search(r'peak resident memory ([\d.]+) MB', out).group(1))


def _config(*names: str) -> list[str]:
    """Return the package's parameter files of these names."""
    from arc_force_control.core.params import config_dir
    return [str(config_dir() / n) for n in names]


def sim_against_floor() -> dict:
    """Run sim_node's 10 s S1 against the floor's answer: its loop and its integration."""
    from arc_force_control.ros.bringup import node_command
    answer = _role('answer')
    try:
        cmd = node_command('sim_node', _config('robot.yaml', 'sim.yaml', 'scenarios/s1.yaml'),
                           ['-p', 'duration:=10.0'])
        log = subprocess.run(cmd, env=dict(os.environ), capture_output=True, text=True,
                             timeout=300).stderr
    finally:
        answer.terminate()
        answer.wait(timeout=10)
    loop = float(re.search(r', ([\d.]+) s wall', log).group(1))
    return {'loop': loop, 'work': _phase(log, 'integrate') * 1e-6 * (SAMPLES - 1)}


def sim_overhead_figures(table: 'Table', repeat: int) -> None:
    """
    Measure the sim's share of the overhead: sim_node against the floor's answer.

    The other half cannot be had the same way: against the floor's plant, which does not
    move, the law saturates and faults, and the controller takes another path than in a run.
    """
    rs = []
    for _ in range(repeat):
        floor = transport_floor()
        r = sim_against_floor()
        r['floor'] = floor
        rs.append(r)
    table.add("sim_node against the floor's answer, S1 10 s unpinned: (loop - floor - its "
              'integration) / floor', spread([(r['loop'] - r['floor'] - r['work']) / r['floor']
                                              for r in rs]),
              "the sim's share of a run's overhead")


def _phase(log: str, name: str) -> float:
    """Return a node's time per sample [us] of phase ``name`` from its 'time per sample' line."""
    m = re.search(rf'time per sample: [^\n]*?\b{name} (\d+) us', log)
    if m is None:
        raise RuntimeError(f"no {name!r} phase in the node's time per sample: {log[-500:]}")
    return float(m.group(1))


def _first_sample_epoch(sim_log: str) -> float:
    """Return the wall-clock time [s] of the sim's 'controller connected: running' line."""
    m = re.search(r'\[INFO\] \[([\d.]+)\] \[\w+\]: controller connected', sim_log)
    if m is None:   # the default rcutils console format carries the epoch stamp
        raise RuntimeError(f"no stamped 'controller connected' line: {sim_log[-500:]}")
    return float(m.group(1))


def _loop_figures(res, loop_samples: int, t_call: float) -> dict:
    """Loop, work (the plant's integration and the law's compute), start-up, breakdowns."""
    loop = float(re.search(r', ([\d.]+) s wall', res.sim_log).group(1))
    work = (_phase(res.sim_log, 'integrate') + _phase(res.controller_log, 'compute')) \
        * 1e-6 * loop_samples
    sim = re.search(r'time per sample: (.*?) per sample', res.sim_log)
    ctl = re.search(r'time per sample: (.*?) per sample', res.controller_log)
    mem = re.search(r'peak resident memory ([\d.]+) MB', res.controller_log)
    return {'loop': loop, 'work': work, 'startup': _first_sample_epoch(res.sim_log) - t_call,
            'sim': sim.group(1) if sim else '?', 'controller': ctl.group(1) if ctl else '?',
            'rss': float(mem.group(1)) if mem else float('nan')}


def lock_step(scenario: str, mode: str, log_dir: Path, record: str | None = None,
              pin: bool = False, internals_every: int | None = None,
              cpus: tuple[int, int, int] | None = None) -> dict:
    """
    One 10 s lock-step run through ``run``: loop, work, start-up, breakdowns, memory.

    ``internals_every`` None: the controller's default, what ``arc-force-control run`` uses.
    ``cpus``: (sim, controller, monitor) CPUs; None: ``run``'s own placement.
    """
    t_call = time.time()
    res = run(RunSpec(scenario, mode, 10.0, log_dir=str(log_dir), record=record, pin=pin,
                      internals_every=internals_every, cpus=cpus))
    return _loop_figures(res, SAMPLES - 1, t_call)


def late_joiner_floor() -> float:
    """Start-up floor [s]: a bare process started 2 s after another, until both matched."""
    answer = _role('answer')
    try:
        time.sleep(2.0)
        t0 = time.time()
        out = subprocess.run([sys.executable, str(HERE / 'transport_floor.py'), 'late'],
                             env=dict(os.environ), capture_output=True, text=True,
                             timeout=60).stdout
    finally:
        answer.terminate()
        answer.wait(timeout=10)
    return float(re.search(r'matched at ([\d.]+)', out).group(1)) - t0


def deadline_floor(seconds: float, period_ns: int = 2_000_000) -> dict:
    """Measure a bare 500 Hz deadline loop (sleep to each deadline, nothing else)."""
    from arc_force_control.ros.runtime import PeriodMeter
    meter = PeriodMeter(period_ns)
    n = int(seconds * 1e9 / period_ns)
    deadline = time.monotonic_ns() + period_ns
    for _ in range(n):
        left = deadline - time.monotonic_ns()
        if left > 0:
            time.sleep(left * 1e-9)
        meter.tick(time.monotonic_ns())
        deadline += period_ns
    return {'p99': meter.errors.percentile(99), 'max': meter.errors.max_ns * 1e-9,
            'missed': meter.missed, 'periods': meter.errors.n}


def realtime(seconds: float, log_dir: Path) -> dict:
    """Run S1 ARC in real time: the sim's loop, the late replies, the watchdog."""
    res = run(RunSpec('s1', 'arc', seconds, realtime=True, log_dir=str(log_dir),
                      internals_every=None))
    sim = re.search(r'real time: (\d+) periods, \|period - T\| median ([\d.]+) ms, p99 '
                    r'([\d.]+) ms, max ([\d.]+) ms; (\d+) samples missed; (\d+) slots skipped; '
                    r'(\d+) samples advanced without their own reply', res.sim_log)
    ctl = re.search(r'(\d+) watchdog trips \((\d+) with the inputs back', res.controller_log)
    gap = re.search(r'arrivals: .*? max ([\d.]+) ms', res.controller_log)
    periods = int(sim.group(1))
    return {'p99': float(sim.group(3)) * 1e-3, 'max': float(sim.group(4)) * 1e-3,
            'missed': int(sim.group(5)), 'late': int(sim.group(7)), 'periods': periods,
            'trips_mid_run': int(ctl.group(2)) if ctl else -1,
            'max_gap': float(gap.group(1)) * 1e-3 if gap else float('nan')}


#: Where the processes run: (name, pin the run, CPU of the floor's two processes).
PLACEMENTS = (('unpinned', False, None), ('one CPU', True, 0))


class Table:
    """The figures as printed lines and as a Markdown table (``--markdown``)."""

    def __init__(self) -> None:
        self.rows: list[tuple[str, str, str]] = []

    def add(self, figure: str, value: str, target: str = '') -> None:
        """Print one figure and keep it for the table."""
        self.rows.append((figure, value, target))
        print(f'{figure}: {value}' + (f'   [{target}]' if target else ''), flush=True)

    def markdown(self, header: str) -> str:
        """Return the table with a header line."""
        lines = [header, '', '| figure | min / median / max | floor or target |',
                 '| --- | --- | --- |']
        lines += [f'| {f} | {v} | {t} |' for f, v, t in self.rows]
        return '\n'.join(lines) + '\n'


def loop_rows(table: Table, label: str, rs: list, against: str, what: str) -> None:
    """Add a run's loop, its ratio to ``r[against]``, its overhead and its work."""
    table.add(f'{label}: sim loop', spread([r['loop'] for r in rs], ' s'))
    table.add(f'{label}: loop / {what}', spread([r['loop'] / r[against] for r in rs], 'x'),
              '<= 1.3x')
    table.add(f'{label}: overhead (loop - floor - work) / floor of this placement',
              spread([(r['loop'] - r['floor'] - r['work']) / r['floor'] for r in rs]),
              '<= 0.15')
    table.add(f"{label}: work (plant + law, from the nodes' phases)",
              spread([r['work'] for r in rs], ' s'))
    table.add(f'{label}: (floor + work) / {what}, the least the loop can be with no overhead',
              spread([(r['floor'] + r['work']) / r[against] for r in rs], 'x'))


def lock_step_figures(table: Table, repeat: int, log_dir: Path, rss: list) -> str:
    """
    Time the SCARA's lock-step loops against the transport floor, in both placements.

    Each run gets the floor measured right before it in its own placement and the unpinned
    one (the reference). Overhead = loop - floor - work, work = the sim's integration plus
    the controller's compute per sample times the samples, all from the same run. Returns
    the placement whose S1 ARC loop measured faster (median).
    """
    cpu = sorted(os.sched_getaffinity(0))[0]
    floors = {name: [] for name, _, _ in PLACEMENTS}
    figs = {(name, key): [] for name, _, _ in PLACEMENTS for key in RUNS}
    breakdown = {}
    for _ in range(repeat):
        for key in RUNS:
            for name, pin, floor_cpu in PLACEMENTS:
                late = late_joiner_floor()
                floors[name].append(transport_floor(cpu=None if floor_cpu is None else cpu))
                if name != 'unpinned':
                    floors['unpinned'].append(transport_floor())
                r = lock_step(*key, log_dir / 'ls', pin=pin)
                r['floor'], r['reference'] = floors[name][-1], floors['unpinned'][-1]
                r['startup_floor'] = late
                figs[name, key].append(r)
                rss.append(r['rss'])
                breakdown[name, key] = (r['sim'], r['controller'])
    table.add(f'transport floor, {SAMPLES} samples, both processes unpinned',
              spread(floors['unpinned'], ' s'))
    table.add(f'transport floor, both on CPU {cpu}', spread(floors['one CPU'], ' s'))
    for name, _, _ in PLACEMENTS:
        for key in RUNS:
            loop_rows(table, f'lock-step {key[0].upper()} {key[1].upper()} 10 s, {name}',
                      figs[name, key], 'reference', 'unpinned floor')
    every = [r for rs in figs.values() for r in rs]
    table.add('start-up, `run` called to the first sample (every run above)',
              spread([r['startup'] for r in every], ' s'))
    late_floors = [r['startup_floor'] for r in every]
    table.add('start-up floor measured right before each run: a bare rclpy process started '
              '2 s after another, until matched', spread(late_floors, ' s'))
    table.add('start-up - the floor before it', spread([r['startup'] - r['startup_floor']
                                                        for r in every], ' s'), '<= 1.0 s')
    medians = {name: statistics.median(r['loop'] for r in figs[name, RUNS[0]])
               for name, _, _ in PLACEMENTS}
    faster = min(medians, key=medians.get)
    print(f'S1 ARC medians: {medians}; faster here: {faster}')
    for (name, key), (sim, ctl) in breakdown.items():
        print(f'  per sample, last {key[0].upper()} {key[1].upper()} run, {name}: sim {sim}; '
              f'controller {ctl}')
    return faster


def internals_figures(table: Table, repeat: int, log_dir: Path) -> None:
    """
    Time S1 ARC with ~/internals on every sample against the default, as pairs.

    Twice: unpinned (the default), and with the nodes on one CPU and the monitor that takes
    the internals on the other, where what is left is the controller's own cost of
    publishing them, not the monitor's of taking them.
    """
    cpus = sorted(os.sched_getaffinity(0))
    cpu, other = cpus[0], cpus[1 % len(cpus)]
    for where, placed in (('unpinned', None),
                          (f'the nodes on CPU {cpu}, the monitor on CPU {other}',
                           (cpu, cpu, other))):
        ratios = []
        for i in range(repeat):   # pairs, their order alternating: a drift hits both sides
            order = (1, None) if i % 2 == 0 else (None, 1)
            loops = {n: lock_step('s1', 'arc', log_dir / f'i{n}', internals_every=n,
                                  cpus=placed)['loop'] for n in order}
            ratios.append(loops[1] / loops[None] - 1.0)
        table.add(f'~/internals on every sample against the default (every 10th), S1 ARC loop, '
                  f'{where}, pairs', spread(ratios, ' %', 100))


def recording_figures(table: Table, repeat: int, log_dir: Path) -> None:
    """
    Time recording every topic to MCAP against the same run without, as pairs.

    Beside it, what one more reader of every topic costs the bare pattern (the floor with
    ``transport_floor.py listen``, placed as the recorder is): the part of recording's cost
    that lies in the middleware's delivery to one more reader, before any writing.
    """
    pin = RunSpec().pin
    cpus = sorted(os.sched_getaffinity(0))
    cpu, other = (cpus[0], cpus[1 % len(cpus)]) if pin else (None, None)
    runs, floors = [], []
    for i in range(repeat):   # pairs, their order alternating: a drift hits both sides
        loops = {}
        for recorded in ((False, True) if i % 2 == 0 else (True, False)):
            loops[recorded] = lock_step(
                's1', 'arc', log_dir / f'r{int(recorded)}', internals_every=1, pin=pin,
                record=str(log_dir / f'bench_{i}.mcap') if recorded else None)['loop']
        runs.append(loops[True] / loops[False] - 1.0)
        bare = {listener: transport_floor(cpu=cpu, listener=listener, listener_cpu=other)
                for listener in ((False, True) if i % 2 == 0 else (True, False))}
        floors.append(bare[True] / bare[False] - 1.0)
    where = 'the recorder on the next CPU' if pin else 'unpinned'
    table.add(f'recording every topic to MCAP, S1 ARC 10 s, internals on every sample in both, '
              f'{where}, pairs', spread(runs, ' %', 100), '<= +10 %')
    table.add('the transport floor with one more raw reader of every topic (no writing), '
              'placed alike, pairs', spread(floors, ' %', 100))


def arm_figures(table: Table, repeat: int, log_dir: Path) -> None:
    """
    Time the arms' loops (unpinned, their default) against the floor and the SCARA's.

    Each arm's floor is the bare pattern with its number of joints, measured right before it.
    """
    robots = {'ur5e': 6, 'panda': 7}
    figs = {robot: [] for robot in robots}
    rss = []
    for _ in range(repeat):
        scara = lock_step('s1', 'arc', log_dir / 'as', pin=False)['loop']
        for robot, joints in robots.items():
            floor = transport_floor(joints=joints)
            t_call = time.time()
            res = run_arm(ArmRunSpec(robot, 'a1', 'arc', 10.0, log_dir=str(log_dir / robot),
                                     internals_every=None))
            r = _loop_figures(res, SAMPLES - 1, t_call)
            r['floor'], r['scara'] = floor, scara
            figs[robot].append(r)
            rss.append(r['rss'])
    for robot, rs in figs.items():
        table.add(f'transport floor with {robots[robot]} joints, unpinned',
                  spread([r['floor'] for r in rs], ' s'))
        loop_rows(table, f'{robot} a1 ARC 10 s lock-step, unpinned', rs, 'scara',
                  'the SCARA S1 ARC run before it')
    table.add('arm_controller_node peak resident memory (pinocchio loaded)',
              spread(rss, ' MB'), '<= 150 MB')
    table.add('a bare rclpy node with the same messages (the floor, 7 joints): peak resident '
              'memory', spread([bare_node_rss(7) for _ in range(repeat)], ' MB'))


def reproduce_figures(table: Table, robot: str, log_dir: Path) -> None:
    """Time ``reproduce`` end to end, with the CPU its processes used and a calibration."""
    sys.path.insert(0, str(HERE))
    from bench_core import calibration_ms
    before = calibration_ms()
    extra = [] if robot == 'scara' else ['--robot', robot]
    cmd = [sys.executable, '-m', 'arc_force_control.cli', 'reproduce', '--out',
           str(log_dir / f'reproduce_{robot}'), *extra]
    t0 = time.monotonic()
    ru0 = os.times()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - t0
    ru1 = os.times()
    cpu = (ru1.children_user - ru0.children_user) + (ru1.children_system - ru0.children_system)
    after = calibration_ms()
    table.add(f'`reproduce{"" if robot == "scara" else " --robot " + robot}` end to end',
              f'{wall:.1f} s (exit status {p.returncode}; its processes used {cpu:.0f} s of '
              f'CPU on {os.cpu_count()} cores; calibration loop {before:.1f} / {after:.1f} ms)',
              '<= 30 s' if robot == 'scara' else '<= 60 s')


def main() -> None:
    """Run the ROS benchmarks and print their figures."""
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--realtime-duration', type=float, default=60.0)
    ap.add_argument('--reproduce', action='store_true',
                    help='also time arc-force-control reproduce, the SCARA and the UR5e')
    ap.add_argument('--skip', nargs='*', default=[],
                    choices=['lockstep', 'internals', 'recording', 'realtime', 'arm'])
    ap.add_argument('--markdown', metavar='FILE',
                    help='also write the figures as a Markdown table (docs/performance_ros.md)')
    args = ap.parse_args()
    os.environ.update(ros_environment())
    log_dir = Path(tempfile.mkdtemp(prefix='arc_bench_'))
    header = (f'{time.strftime("%Y-%m-%d %H:%M")}, {os.cpu_count()} cores, ROS_DOMAIN_ID '
              f'{os.environ["ROS_DOMAIN_ID"]}; figures: min / median / max of {args.repeat}')
    print(header)
    table = Table()

    rss = []
    if 'lockstep' not in args.skip:
        faster = lock_step_figures(table, args.repeat, log_dir, rss)
        table.add('placement of a SCARA lock-step run measured faster here (S1 ARC median)',
                  faster, 'the default of `run` and `reproduce`: '
                  + ('one CPU' if RunSpec().pin else "unpinned (the scheduler's)"))

    if 'lockstep' not in args.skip:
        sim_overhead_figures(table, args.repeat)

    if 'internals' not in args.skip:
        internals_figures(table, args.repeat, log_dir)

    if 'recording' not in args.skip:
        recording_figures(table, args.repeat, log_dir)

    if 'realtime' not in args.skip:
        p99, missed, trips, bare_p99, bare_missed = [], [], [], [], []
        for _ in range(args.repeat):
            bare = deadline_floor(min(args.realtime_duration, 20.0))
            r = realtime(args.realtime_duration, log_dir / 'rt')
            p99.append(r['p99'] * 1e3)
            missed.append((r['missed'] + r['late']) / r['periods'] * 100)
            trips.append(r['trips_mid_run'])
            bare_p99.append(bare['p99'] * 1e3)
            bare_missed.append(bare['missed'] / bare['periods'] * 100)
        label = f'real time S1 ARC {args.realtime_duration:g} s at 500 Hz'
        table.add(f'{label}: p99 of abs(period - T)', spread(p99, ' ms'),
                  'bare p99 + 0.1 ms')
        table.add('bare 500 Hz deadline loop beside it: p99', spread(bare_p99, ' ms'))
        table.add(f'{label}: samples missed or answered late', spread(missed, ' %'),
                  'bare + 0.1 %')
        table.add('bare loop: slots missed', spread(bare_missed, ' %'))
        table.add(f'{label}: watchdog trips while the sim runs', spread(trips), '0')

    if 'arm' not in args.skip:
        arm_figures(table, args.repeat, log_dir)

    if rss:
        table.add('controller_node peak resident memory', spread(rss, ' MB'), '<= 80 MB')
        table.add('a bare rclpy node with the same messages (the floor): peak resident memory',
                  spread([bare_node_rss() for _ in range(args.repeat)], ' MB'))

    if args.reproduce:
        for robot in ('scara', 'ur5e'):
            reproduce_figures(table, robot, log_dir)

    if args.markdown:
        Path(args.markdown).write_text(table.markdown(f'Measured {header}.'))
        print(f'written: {args.markdown}')


if __name__ == '__main__':
    main()
