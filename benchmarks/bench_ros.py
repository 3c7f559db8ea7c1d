"""
Benchmark the ROS nodes against the floors of this machine, measured in the same run.

Prints figures; asserts nothing. A small VM's speed drifts by up to 2x within minutes, so
every figure is printed beside a floor measured right next to it, over repeats (min / median
/ max, and the count where a row spans more or fewer values); ``--markdown FILE`` writes
them as a table (``make bench`` writes docs/bench/ros.md):

* start-up: the command ``arc-force-control run`` (a new process, as a user starts it) to
  the sim's first sample, against a bare rclpy process that joins a running one, measured
  right before it; target <= that + 1.0 s;
* lock-step: the sim's loop over a 10 s run (S1 ARC, S1 DRC, S2 AC) through ``run`` with
  the controller's defaults, unpinned (the default) and on one CPU as pairs in alternating
  order, each against the transport floor measured right before it (``transport_floor.py``:
  the same messages on the cheapest paths rclpy has, no law, no plant) in its own
  placement and unpinned. Targets: loop <= 1.3x the unpinned floor; overhead = loop - floor
  - work <= 0.15x the floor, work = the plant's integration and the law's compute per
  sample (the nodes' own phase figures) times the samples; and the least the loop can be,
  (floor + work) / floor. Which placement measured faster, and each node's per-sample
  breakdown;
* the sim's share of the overhead: sim_node against the floor's answer;
* the cost of ~/internals on every sample against the default (every 10th), as pairs,
  unpinned and with the monitor that takes them off the nodes' CPU;
* recording: the same run with and without recording every topic to MCAP (internals on
  every sample in both), as pairs, beside the same pair on the bare pattern (a third
  process reading every topic against one reading the commands); target <= +10 %;
* real time at 500 Hz: p99 of abs(period - T), missed samples, watchdog trips while the sim
  runs, beside a bare 500 Hz deadline loop of the same length that sleeps to its deadlines
  as the sim does (skipping whole late periods, GC off, SCHED_FIFO where allowed); targets:
  bare + 0.1 ms, bare + 0.1 %, 0;
* the arms: a1 ARC 10 s lock-step through ``sim_node`` and ``arm_controller_node`` on
  the UR5e and the Panda (unpinned), each against the floor with its number of joints and
  an S1 ARC run through the SCARA's nodes right before it (target 1.3x);
* memory: each controller's peak resident memory (targets 80 MB, 150 MB with pinocchio)
  beside the floor's answer, a bare rclpy node taking the same messages;
* with ``--reproduce``: ``arc-force-control reproduce`` unpinned and with ``--pin``
  (target 30 s) and ``reproduce --robot ur5e`` (target 60 s) end to end, with the CPU their
  processes used.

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

from arc_force_control.ros.bringup import run, RunSpec
from arc_force_control.ros.runtime import ros_environment

HERE = Path(__file__).resolve().parent
SAMPLES = 5001
RUNS = (('s1', 'arc'), ('s1', 'drc'), ('s2', 'ac'))


#: How many repeats a figure has when it has one per repeat (main sets it); a row with
#: another count says how many values it spans.
REPEATS = [3]


def spread(values, unit='', scale=1.0, digits=3) -> str:
    """Format min / median / max of values, and their count if it is not one per repeat."""
    v = [x * scale for x in values]
    n = '' if len(v) == REPEATS[0] else f' (n = {len(v)})'
    return (f'{min(v):.{digits}g} / {statistics.median(v):.{digits}g} / {max(v):.{digits}g}'
            f'{unit}{n}')


def _role(role: str, cpu: int | None = None, *args: str) -> subprocess.Popen:
    """Start ``transport_floor.py role args`` in the background, on ``cpu`` if given."""
    pin = None if cpu is None else (lambda: os.sched_setaffinity(0, {cpu}))
    return subprocess.Popen([sys.executable, str(HERE / 'transport_floor.py'), role, *args],
                            env=dict(os.environ), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, preexec_fn=pin)


def _vm_hwm_mb(pid: int) -> float:
    """Return a live process's own peak resident memory (VmHWM) [MB]."""
    with open(f'/proc/{pid}/status') as f:
        return next(int(line.split()[1]) for line in f if line.startswith('VmHWM:')) / 1024


def transport_floor(samples: int = SAMPLES, cpu: int | None = None, joints: int = 2,
                    listener: str | None = None, listener_cpu: int | None = None,
                    memory: list | None = None) -> float:
    """
    Time the bare lock-step pattern for ``samples`` samples [s], both on ``cpu`` if given.

    ``listener``: a third process reading the topics (``'all'``, or ``'none'``: only the
    commands), on ``listener_cpu`` if given. ``memory``: append the answer's peak resident
    memory (the controller's counterpart) after the run.
    """
    pin = None if cpu is None else (lambda: os.sched_setaffinity(0, {cpu}))
    answer = _role('answer', cpu)
    background = [answer] + ([_role('listen', listener_cpu, listener)] if listener else [])
    readers = 2 if listener == 'all' else 1
    try:
        out = subprocess.run([sys.executable, str(HERE / 'transport_floor.py'), 'plant',
                              str(samples), str(joints), str(readers)],
                             env=dict(os.environ), capture_output=True, text=True,
                             timeout=300, preexec_fn=pin).stdout
        if memory is not None:
            memory.append(_vm_hwm_mb(answer.pid))
    finally:
        for p in background:
            p.terminate()
            p.wait(timeout=10)
    return float(re.search(r'samples in ([\d.]+) s', out).group(1))


def _config(*names: str) -> list[str]:
    """Return the package's parameter files of these names."""
    from arc_force_control.core.config.params import config_dir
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
    m = re.search(rf'time per sample: [^\n]*?\b{name} ([\d.]+) us', log)
    if m is None:
        raise RuntimeError(f"no {name!r} phase in the node's time per sample: {log[-500:]}")
    return float(m.group(1))


def _first_sample_epoch(sim_log: str) -> float:
    """Return the wall-clock time [s] of the sim's 'controller connected: running' line."""
    m = re.search(r'\[INFO\] \[([\d.]+)\] \[\w+\]: controller connected', sim_log)
    if m is None:   # the default rcutils console format carries the epoch stamp
        raise RuntimeError(f"no stamped 'controller connected' line: {sim_log[-500:]}")
    return float(m.group(1))


def _loop_figures(res, loop_samples: int) -> dict:
    """Loop, work (the plant's integration and the law's compute), breakdowns, memory."""
    loop = float(re.search(r', ([\d.]+) s wall', res.sim_log).group(1))
    work = (_phase(res.sim_log, 'integrate') + _phase(res.controller_log, 'compute')) \
        * 1e-6 * loop_samples
    sim = re.search(r'time per sample: (.*?) per sample', res.sim_log)
    ctl = re.search(r'time per sample: (.*?) per sample', res.controller_log)
    mem = re.search(r'peak resident memory ([\d.]+) MB', res.controller_log)
    return {'loop': loop, 'work': work, 'sim': sim.group(1) if sim else '?',
            'controller': ctl.group(1) if ctl else '?',
            'rss': float(mem.group(1)) if mem else float('nan')}


def lock_step(scenario: str, mode: str, log_dir: Path, record: str | None = None,
              pin: bool = False, internals_every: int | None = None,
              cpus: tuple[int, int, int] | None = None) -> dict:
    """
    One 10 s lock-step run through ``run``: loop, work, breakdowns, memory.

    ``internals_every`` None: the controller's default, what ``arc-force-control run`` uses.
    ``cpus``: (sim, controller, monitor) CPUs; None: ``run``'s own placement.
    """
    res = run(RunSpec(scenario, mode, 10.0, log_dir=str(log_dir), record=record, pin=pin,
                      internals_every=internals_every, cpus=cpus))
    return _loop_figures(res, SAMPLES - 1)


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


def deadline_floor(seconds: float, period_ns: int = 2_000_000, priority: int = 50) -> dict:
    """
    Measure a bare 500 Hz deadline loop: sleep to each deadline, nothing else.

    As the sim's real-time loop does: absolute deadlines, whole periods late skipped (no
    burst), the cyclic garbage collector off, and SCHED_FIFO at ``priority`` where this
    process may have it (the nodes' ``realtime_priority``); ``fifo`` says whether it got it.
    """
    import gc
    from arc_force_control.ros.runtime import PeriodMeter
    meter = PeriodMeter(period_ns)
    n = int(seconds * 1e9 / period_ns)
    try:
        saved = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        fifo = True
    except (AttributeError, OSError):
        saved, fifo = None, False
    gc_was = gc.isenabled()
    gc.disable()
    try:
        deadline = time.monotonic_ns() + period_ns
        for _ in range(n):
            left = deadline - time.monotonic_ns()
            if left > 0:
                time.sleep(left * 1e-9)
            now = time.monotonic_ns()
            meter.tick(now)
            if now - deadline >= period_ns:   # a whole period late: skip the slots
                deadline += (now - deadline) // period_ns * period_ns
            deadline += period_ns
    finally:
        if gc_was:
            gc.enable()
        if saved is not None:
            os.sched_setscheduler(0, saved[0], saved[1])
    return {'p99': meter.errors.percentile(99), 'max': meter.errors.max_ns * 1e-9,
            'missed': meter.missed, 'periods': meter.errors.n, 'fifo': fifo}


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
    the controller's compute per sample times the samples, all from the same run. The two
    placements of a run go as a pair, their order alternating. Returns 'one CPU' only if its
    S1 ARC loop was faster in every pair, else 'unpinned' (the scheduler's).
    """
    cpu = sorted(os.sched_getaffinity(0))[0]
    floors = {name: [] for name, _, _ in PLACEMENTS}
    figs = {(name, key): [] for name, _, _ in PLACEMENTS for key in RUNS}
    breakdown = {}
    for i in range(repeat):
        for key in RUNS:
            for name, pin, floor_cpu in (PLACEMENTS if i % 2 == 0 else PLACEMENTS[::-1]):
                floors[name].append(transport_floor(cpu=None if floor_cpu is None else cpu))
                if name != 'unpinned':
                    floors['unpinned'].append(transport_floor())
                r = lock_step(*key, log_dir / 'ls', pin=pin)
                r['floor'], r['reference'] = floors[name][-1], floors['unpinned'][-1]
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
    pairs = zip(figs['unpinned', RUNS[0]], figs['one CPU', RUNS[0]])
    ratios = [pinned['loop'] / free['loop'] for free, pinned in pairs]
    table.add('S1 ARC loop, one CPU / unpinned, pairs in alternating order', spread(ratios, 'x'))
    # the scheduler's unless one CPU was faster in every pair: a fixed pinning must earn it
    faster = 'one CPU' if max(ratios) < 1.0 else 'unpinned'
    for (name, key), (sim, ctl) in breakdown.items():
        table.add(f'per sample, the last {key[0].upper()} {key[1].upper()} run, {name}',
                  f'sim: {sim}; controller: {ctl}')
    return faster


def startup_figures(table: Table, repeat: int, log_dir: Path) -> None:
    """
    Time ``arc-force-control run`` from its command to the sim's first sample.

    The command is started as a user starts it (a new process: the interpreter, the imports,
    the CLI), right after the late-joiner floor is measured; the first sample is the sim's
    stamped "controller connected" line in the run's log. A 1 s run each.
    """
    starts, floors = [], []
    for i in range(max(repeat, 3)):
        floors.append(late_joiner_floor())
        out = log_dir / f'startup_{i}'
        t0 = time.time()
        p = subprocess.run([sys.executable, '-m', 'arc_force_control.cli', 'run',
                            '--scenario', 's1', '--controller', 'arc', '--duration', '1',
                            '--log-dir', str(out)], env=dict(os.environ), capture_output=True,
                           text=True, timeout=120)
        if p.returncode != 0:
            raise RuntimeError(f'run failed: {p.stdout[-500:]} {p.stderr[-500:]}')
        starts.append(_first_sample_epoch((out / 'sim.log').read_text()) - t0)
    table.add('start-up, the command `arc-force-control run` to the first sample',
              spread(starts, ' s'))
    table.add('start-up floor measured right before each: a bare rclpy process started 2 s '
              'after another, until matched', spread(floors, ' s'))
    table.add('start-up - the floor before it', spread([a - b for a, b in zip(starts, floors)],
                                                       ' s'), '<= 1.0 s')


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

    Beside it, the same pair on the bare pattern: a third process that reads only the
    commands (as the run's monitor does) against one that reads every topic as bytes (as a
    recorder's subscriptions do), placed as the recorder is: what delivering the sample's
    messages to one more reader costs, before any writing.
    """
    pin = RunSpec().pin
    cpus = sorted(os.sched_getaffinity(0))
    cpu, other = (cpus[0], cpus[1 % len(cpus)]) if pin else (None, None)
    runs, floors = [], []
    for i in range(repeat):   # pairs, their order alternating: a drift hits both sides
        order = (False, True) if i % 2 == 0 else (True, False)
        loops = {recorded: lock_step(
            's1', 'arc', log_dir / f'r{int(recorded)}', internals_every=1, pin=pin,
            record=str(log_dir / f'bench_{i}.mcap') if recorded else None)['loop']
            for recorded in order}
        runs.append(loops[True] / loops[False] - 1.0)
        bare = {every: transport_floor(cpu=cpu, listener='all' if every else 'none',
                                       listener_cpu=other) for every in order}
        floors.append(bare[True] / bare[False] - 1.0)
    where = 'the recorder on the next CPU' if pin else 'unpinned'
    table.add(f'recording every topic to MCAP, S1 ARC 10 s, internals on every sample in both, '
              f'{where}, pairs', spread(runs, ' %', 100), '<= +10 %')
    table.add('the transport floor with a third process reading every topic against one '
              'reading the commands only (no writing), placed alike, pairs',
              spread(floors, ' %', 100), 'what one more reader costs the bare pattern')


def realtime_figures(table: Table, repeat: int, seconds: float, log_dir: Path) -> None:
    """Time S1 ARC in real time beside a bare deadline loop of the same length, in pairs."""
    p99, missed, trips, bare_p99, bare_missed, fifo = [], [], [], [], [], []
    for _ in range(repeat):
        bare = deadline_floor(seconds)
        r = realtime(seconds, log_dir / 'rt')
        p99.append(r['p99'] * 1e3)
        missed.append((r['missed'] + r['late']) / r['periods'] * 100)
        trips.append(r['trips_mid_run'])
        bare_p99.append(bare['p99'] * 1e3)
        bare_missed.append(bare['missed'] / bare['periods'] * 100)
        fifo.append(bare['fifo'])
    label = f'real time S1 ARC {seconds:g} s at 500 Hz'
    table.add(f'{label}: p99 of abs(period - T)', spread(p99, ' ms'), 'bare p99 + 0.1 ms')
    table.add(f'bare 500 Hz deadline loop beside it, {seconds:g} s'
              + (', at SCHED_FIFO 50 (what the nodes ask for)' if all(fifo)
                 else ', without SCHED_FIFO')
              + ': p99', spread(bare_p99, ' ms'))
    table.add(f'{label}: samples missed or answered late', spread(missed, ' %'), 'bare + 0.1 %')
    table.add('bare loop: slots missed', spread(bare_missed, ' %'))
    table.add(f'{label}: watchdog trips while the sim runs', spread(trips), '0')


def arm_figures(table: Table, repeat: int, log_dir: Path) -> None:
    """
    Time the arms' loops (unpinned, their default) against the floor and the SCARA's.

    Each arm's run has its floor (the bare pattern with its number of joints) and an S1 ARC
    run through the SCARA's nodes right before it; the arms' order alternates.
    """
    robots = {'ur5e': 6, 'panda': 7}
    figs = {robot: [] for robot in robots}
    rss, memory = [], []
    for i in range(repeat):
        for robot in (list(robots) if i % 2 == 0 else list(robots)[::-1]):
            scara = lock_step('s1', 'arc', log_dir / 'as')['loop']
            floor = transport_floor(joints=robots[robot], memory=memory)
            res = run(RunSpec('a1', 'arc', 10.0, log_dir=str(log_dir / robot),
                              internals_every=None, robot=robot))
            r = _loop_figures(res, SAMPLES - 1)
            r['floor'], r['scara'] = floor, scara
            figs[robot].append(r)
            rss.append(r['rss'])
    for robot, rs in figs.items():
        table.add(f'transport floor with {robots[robot]} joints, unpinned',
                  spread([r['floor'] for r in rs], ' s'))
        loop_rows(table, f'{robot} a1 ARC 10 s lock-step, unpinned', rs, 'scara',
                  'the SCARA S1 ARC run right before it')
    table.add('arm_controller_node peak resident memory (pinocchio loaded)',
              spread(rss, ' MB'), '<= 150 MB')
    table.add("the floor's answer with 6 and 7 joints (a bare rclpy node taking the same "
              'messages): peak resident memory', spread(memory, ' MB'))


def reproduce_figures(table: Table, robot: str, log_dir: Path, pin: bool = False) -> None:
    """Time ``reproduce`` end to end, with the CPU its processes used and a calibration."""
    sys.path.insert(0, str(HERE))
    from bench_core import calibration_ms
    before = calibration_ms()
    extra = ([] if robot == 'scara' else ['--robot', robot]) + (['--pin'] if pin else [])
    cmd = [sys.executable, '-m', 'arc_force_control.cli', 'reproduce', '--out',
           str(log_dir / f'reproduce_{robot}_{pin}'), *extra]
    t0 = time.monotonic()
    ru0 = os.times()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - t0
    ru1 = os.times()
    cpu = (ru1.children_user - ru0.children_user) + (ru1.children_system - ru0.children_system)
    after = calibration_ms()
    table.add(f'`reproduce{"".join(" " + e for e in extra)}` end to end',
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
                    help='also write the figures as a Markdown table (make bench: '
                         'docs/bench/ros.md)')
    args = ap.parse_args()
    os.environ.update(ros_environment())
    log_dir = Path(tempfile.mkdtemp(prefix='arc_bench_'))
    header = (f'{time.strftime("%Y-%m-%d %H:%M")}, {os.cpu_count()} cores, ROS_DOMAIN_ID '
              f'{os.environ["ROS_DOMAIN_ID"]}; figures: min / median / max of {args.repeat}')
    print(header)
    table = Table()

    REPEATS[0] = args.repeat
    rss = []
    if 'lockstep' not in args.skip:
        startup_figures(table, args.repeat, log_dir)
        faster = lock_step_figures(table, args.repeat, log_dir, rss)
        table.add('placement of a SCARA lock-step run measured faster here (one CPU only if '
                  'faster in every S1 ARC pair)',
                  faster, 'the default of `run` and `reproduce`: '
                  + ('one CPU' if RunSpec().pin else "unpinned (the scheduler's)"))

    if 'lockstep' not in args.skip:
        sim_overhead_figures(table, args.repeat)

    if 'internals' not in args.skip:
        internals_figures(table, args.repeat, log_dir)

    if 'recording' not in args.skip:
        recording_figures(table, args.repeat, log_dir)

    if 'realtime' not in args.skip:
        realtime_figures(table, args.repeat, args.realtime_duration, log_dir)

    if 'arm' not in args.skip:
        arm_figures(table, args.repeat, log_dir)

    if rss:
        memory = []
        for _ in range(args.repeat):
            transport_floor(memory=memory)
        table.add('controller_node peak resident memory', spread(rss, ' MB'), '<= 80 MB')
        table.add("the floor's answer (a bare rclpy node taking the same messages): peak "
                  'resident memory', spread(memory, ' MB'))

    if args.reproduce:
        reproduce_figures(table, 'scara', log_dir)
        reproduce_figures(table, 'scara', log_dir, pin=True)
        reproduce_figures(table, 'ur5e', log_dir)

    if args.markdown:
        Path(args.markdown).write_text(table.markdown(f'Measured {header}.'))
        print(f'written: {args.markdown}')


if __name__ == '__main__':
    main()
