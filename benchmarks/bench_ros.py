"""
Benchmark the ROS nodes against the floors of this machine, measured in the same run.

Prints figures; asserts nothing. This VM's speed drifts by up to 2x within minutes, so every
figure is printed beside a floor measured right next to it, as a ratio, over repeats
(min / median / max):

* lock-step: the sim's loop over a 10 s run (S1 ARC, S1 DRC, S2 AC) through
  ``arc-force-control run`` (its monitor takes the internals, the status is published),
  against the bare transport floor (``transport_floor.py``: the same messages, no law, no
  plant), alternating; target <= 1.3x; the per-sample time breakdown of both nodes;
* recording: the same run with and without recording every topic to MCAP, as pairs;
  target <= +10 %;
* real time at 500 Hz: p99 of |period - T| (target <= 0.5 ms), missed samples (target <=
  0.1 %), watchdog trips mid-run (target 0), beside a bare 500 Hz deadline loop's own p99
  and misses;
* controller_node peak resident memory (target <= 80 MB);
* the arms: a1 ARC 10 s lock-step through ``arm_sim_node`` and ``arm_controller_node`` on
  the UR5e and the Panda, each beside S1 ARC through the SCARA's nodes in the same
  placement (both left to the scheduler), as pairs (target: the arm's loop <= 1.3x the
  SCARA's), and the arm controller's peak resident memory with pinocchio loaded (target
  <= 150 MB);
* with ``--reproduce``: ``arc-force-control reproduce`` end to end (target <= 30 s).

    python benchmarks/bench_ros.py [--repeat N] [--realtime-duration S] [--reproduce]
                                   [--skip lockstep recording realtime arm]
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


def transport_floor(samples: int = SAMPLES, cpu: int | None = None) -> float:
    """Time the bare lock-step pattern for ``samples`` samples [s], both on ``cpu`` if given."""
    env = dict(os.environ)
    pin = None if cpu is None else (lambda: os.sched_setaffinity(0, {cpu}))
    answer = subprocess.Popen([sys.executable, str(HERE / 'transport_floor.py'), 'answer'],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              preexec_fn=pin)
    try:
        out = subprocess.run([sys.executable, str(HERE / 'transport_floor.py'), 'plant',
                              str(samples)], env=env, capture_output=True, text=True,
                             timeout=300, preexec_fn=pin).stdout
    finally:
        answer.terminate()
        answer.wait(timeout=10)
    return float(re.search(r'samples in ([\d.]+) s', out).group(1))


def lock_step(scenario: str, mode: str, log_dir: Path, record: str | None = None,
              pin: bool = True) -> dict:
    """One 10 s lock-step run through ``run``: loop time, breakdowns, memory."""
    res = run(RunSpec(scenario, mode, 10.0, log_dir=str(log_dir), record=record, pin=pin))
    loop = float(re.search(r', ([\d.]+) s wall', res.sim_log).group(1))
    sim = re.search(r'time per sample: (.*?) per sample', res.sim_log)
    ctl = re.search(r'time per sample: (.*?) per sample', res.controller_log)
    mem = re.search(r'peak resident memory ([\d.]+) MB', res.controller_log)
    cpu = [re.search(r'used the CPU (\d+) us per sample', log) for log in
           (res.sim_log, res.controller_log)]
    cpu = [f'{m.group(1)} us' if m else '?' for m in cpu]
    return {'loop': loop, 'sim': sim.group(1) if sim else '?',
            'controller': ctl.group(1) if ctl else '?',
            'rss': float(mem.group(1)) if mem else float('nan'),
            'cpu': f'sim {cpu[0]}, controller {cpu[1]}, monitor '
                   f'{res.monitor_cpu / SAMPLES * 1e6:.0f} us'}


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
    res = run(RunSpec('s1', 'arc', seconds, realtime=True, log_dir=str(log_dir)))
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


def lock_step_figures(repeat: int, log_dir: Path, rss: list) -> None:
    """
    Lock-step loops beside their floors, unpinned and with each run on one CPU.

    Each run gets the floor measured right before it with the same placement (the ratio sees
    one machine speed and one placement); the one-CPU runs are also given against the
    unpinned floor, the pattern as first measured.
    """
    cpu = sorted(os.sched_getaffinity(0))[0]
    floors = {name: [] for name, _, _ in PLACEMENTS}
    loops = {(name, key): [] for name, _, _ in PLACEMENTS for key in RUNS}
    ratios = {k: [] for k in loops}
    across = {key: [] for key in RUNS}
    breakdown = {}
    for _ in range(repeat):
        for key in RUNS:
            for name, pin, floor_cpu in PLACEMENTS:
                floor = transport_floor(cpu=None if floor_cpu is None else cpu)
                r = lock_step(*key, log_dir / 'ls', pin=pin)
                floors[name].append(floor)
                loops[name, key].append(r['loop'])
                ratios[name, key].append(r['loop'] / floor)
                rss.append(r['rss'])
                breakdown[name, key] = (r['sim'], r['controller'], r['cpu'])
            across[key].append(loops['one CPU', key][-1] / floors['unpinned'][-1])
    for name, _, floor_cpu in PLACEMENTS:
        where = 'both processes unpinned' if floor_cpu is None else f'both on CPU {cpu}'
        print(f'\ntransport floor, {SAMPLES} samples, {where}: {spread(floors[name], " s")}')
        for key in RUNS:
            print(f'lock-step {key[0].upper()} {key[1].upper()} 10 s, {name}, sim loop: '
                  f'{spread(loops[name, key], " s")}; ratio to this floor '
                  f'{spread(ratios[name, key], "x")}   [target: <= 1.3x]')
    print('\nthe runs on one CPU against the unpinned floor (the pattern as first measured):')
    for key in RUNS:
        print(f'  {key[0].upper()} {key[1].upper()}: {spread(across[key], "x")}')
    for (name, key), (sim, ctl, cpu) in breakdown.items():
        print(f'  per sample, last {key[0].upper()} {key[1].upper()} run, {name}: sim {sim}; '
              f'controller {ctl}; CPU used: {cpu}')


def arm_figures(repeat: int, log_dir: Path) -> None:
    """Time the arms' lock-step loops beside the SCARA's, as pairs; the arm controller's RSS."""
    ratios = {robot: [] for robot in ('ur5e', 'panda')}
    loops = {robot: [] for robot in ('scara', 'ur5e', 'panda')}
    rss = []
    for _ in range(repeat):
        scara = lock_step('s1', 'arc', log_dir / 'as', pin=False)['loop']
        loops['scara'].append(scara)
        for robot in ratios:
            res = run_arm(ArmRunSpec(robot, 'a1', 'arc', 10.0, log_dir=str(log_dir / robot)))
            loop = float(re.search(r', ([\d.]+) s wall', res.sim_log).group(1))
            loops[robot].append(loop)
            ratios[robot].append(loop / scara)
            mem = re.search(r'peak resident memory ([\d.]+) MB', res.controller_log)
            if mem:
                rss.append(float(mem.group(1)))
    print(f'\nlock-step 10 s, both processes left to the scheduler, sim loop: SCARA S1 ARC '
          f'{spread(loops["scara"], " s")}')
    for robot, r in ratios.items():
        print(f'  {robot} a1 ARC: {spread(loops[robot], " s")}; ratio to the SCARA run before '
              f'it {spread(r, "x")}   [target: <= 1.3x]')
    print(f'arm_controller_node peak resident memory (pinocchio loaded): {spread(rss, " MB")}'
          '   [target: <= 150 MB]')


def main() -> None:
    """Run the ROS benchmarks and print their figures."""
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--realtime-duration', type=float, default=60.0)
    ap.add_argument('--reproduce', action='store_true',
                    help='also time arc-force-control reproduce (about a minute)')
    ap.add_argument('--skip', nargs='*', default=[],
                    choices=['lockstep', 'recording', 'realtime', 'arm'])
    args = ap.parse_args()
    os.environ.update(ros_environment())
    log_dir = Path(tempfile.mkdtemp(prefix='arc_bench_'))
    print(f'{time.strftime("%Y-%m-%d %H:%M")}, {os.cpu_count()} cores, ROS_DOMAIN_ID '
          f'{os.environ["ROS_DOMAIN_ID"]}; figures: min / median / max of {args.repeat}')

    rss = []
    if 'lockstep' not in args.skip:
        lock_step_figures(args.repeat, log_dir, rss)

    if 'recording' not in args.skip:
        overhead, pairs = [], []
        for i in range(args.repeat):  # pairs: the machine's drift hits both alike
            plain = lock_step('s1', 'arc', log_dir / 'rp')['loop']
            recorded = lock_step('s1', 'arc', log_dir / 'rr',
                                 record=str(log_dir / f'bench_{i}.mcap'))['loop']
            overhead.append(recorded / plain - 1)
            pairs.append(f'{plain:.2f}/{recorded:.2f}')
        print(f'\nrecording every topic to MCAP, S1 ARC 10 s: overhead '
              f'{spread(overhead, " %", 100)} (loops without/with: {", ".join(pairs)} s)'
              '   [target: <= +10 %]')

    if 'realtime' not in args.skip:
        print(f'\nreal time, S1 ARC {args.realtime_duration:g} s at 500 Hz, each beside a bare '
              f'500 Hz deadline loop of {min(args.realtime_duration, 20.0):g} s:')
        for _ in range(args.repeat):
            bare = deadline_floor(min(args.realtime_duration, 20.0))
            r = realtime(args.realtime_duration, log_dir / 'rt')
            missed = r['missed'] + r['late']
            print(f'  nodes: p99 |period - T| {r["p99"] * 1e3:.3f} ms (max {r["max"] * 1e3:.2f}),'
                  f' missed {missed} of {r["periods"]} ({missed / r["periods"]:.2%}: '
                  f'{r["missed"]} loop slots, {r["late"]} replies late), watchdog trips mid-run '
                  f'{r["trips_mid_run"]}, largest gap between samples '
                  f'{r["max_gap"] * 1e3:.1f} ms | bare loop: p99 {bare["p99"] * 1e3:.3f} ms '
                  f'(max {bare["max"] * 1e3:.2f}), missed {bare["missed"]} of {bare["periods"]} '
                  f'({bare["missed"] / bare["periods"]:.2%})')
        print('  [targets: p99 <= 0.5 ms, missed <= 0.1 %, no watchdog trip mid-run]')

    if 'arm' not in args.skip:
        arm_figures(args.repeat, log_dir)

    if rss:
        print(f'\ncontroller_node peak resident memory: {spread(rss, " MB")}   '
              '[target: <= 80 MB]')

    if args.reproduce:
        t0 = time.monotonic()
        p = subprocess.run([sys.executable, '-m', 'arc_force_control.cli', 'reproduce',
                            '--out', str(log_dir / 'reproduce')], capture_output=True,
                           text=True)
        print(f'\narc-force-control reproduce: {time.monotonic() - t0:.1f} s, exit status '
              f'{p.returncode}   [target: <= 30 s]')


if __name__ == '__main__':
    main()
