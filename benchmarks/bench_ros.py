"""
Benchmark the ROS nodes: lock-step speed, real-time period error, controller memory.

Prints figures; asserts nothing. Targets: lock-step S1 10 s in <= 3.3 s wall (3x
real time), real-time 60 s with p99 |period - T| <= 0.5 ms (every missed sample counted),
controller node resident memory <= 100 MB.

    python benchmarks/bench_ros.py [--repeat N] [--realtime-duration S]
"""

import argparse
import os
from pathlib import Path
import re
import signal
import subprocess
import tempfile
import time

from arc_force_control.core.params import config_dir
from arc_force_control.ros.bringup import node_command, run, RunSpec
from arc_force_control.ros.runtime import ros_environment

CFG = config_dir()


def peak_rss_mb(pid: int) -> float:
    """Peak resident set size (VmHWM) of a live process [MB]."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmHWM:'):
            return int(line.split()[1]) / 1024
    return float('nan')


def lock_step_pair(log_dir: Path, duration: float) -> tuple[float, float, float]:
    """Both nodes alone (no other subscriber): (sim loop wall [s], end-to-end [s], RSS MB)."""
    env = ros_environment()
    override = log_dir / 'dur.yaml'
    override.write_text(f'scara_sim:\n  ros__parameters:\n    duration: {duration}\n'
                        'arc_controller:\n  ros__parameters:\n    use_sim_time: true\n')
    t0 = time.monotonic()
    ctl = subprocess.Popen(node_command('controller_node', [CFG / 'robot.yaml',
                                                            CFG / 'controller.yaml', override]),
                           env=env, stdout=open(log_dir / 'c.log', 'w'),
                           stderr=subprocess.STDOUT)
    sim = subprocess.run(node_command('sim_node', [CFG / 'robot.yaml', CFG / 'sim.yaml',
                                                   CFG / 'scenarios' / 's1.yaml', override]),
                         env=env, capture_output=True, text=True, timeout=120)
    wall = time.monotonic() - t0
    rss = peak_rss_mb(ctl.pid)
    ctl.send_signal(signal.SIGINT)
    ctl.wait(timeout=20)
    m = re.search(r'run complete: (\d+) samples.*?, ([\d.]+) s wall', sim.stdout + sim.stderr)
    if sim.returncode != 0 or not m:
        raise RuntimeError(f'lock-step run failed: {sim.stdout}{sim.stderr}')
    return float(m.group(2)), wall, rss


def main() -> None:
    """Run the ROS benchmarks and print their figures."""
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--realtime-duration', type=float, default=60.0)
    args = ap.parse_args()
    os.environ.update(ros_environment())
    log_dir = Path(tempfile.mkdtemp(prefix='arc_bench_'))

    loops, walls, rss = [], [], []
    for _ in range(args.repeat):
        loop, wall, mem = lock_step_pair(log_dir, 10.0)
        loops.append(loop)
        walls.append(wall)
        rss.append(mem)
    print(f'lock-step S1 10 s, the two nodes alone: sim loop {min(loops):.2f} s best, '
          f'{sorted(loops)[len(loops) // 2]:.2f} s median ({10.0 / min(loops):.1f}x real time); '
          f'end to end with start-up {min(walls):.2f} s   [target: loop <= 3.3 s]')
    print('  each loop: ' + ', '.join(f'{x:.2f}' for x in loops) + ' s')
    print(f'controller_node peak resident memory: {max(rss):.1f} MB   [target: <= 100 MB]')

    plain, recorded = [], []
    for i in range(args.repeat):  # interleaved, so drifts of the VM's speed hit both alike
        for record, out in ((None, plain), (str(log_dir / f'bench_{i}.mcap'), recorded)):
            t0 = time.monotonic()
            res = run(RunSpec('s1', 'arc', 10.0, log_dir=str(log_dir / 'run'), record=record))
            m = re.search(r', ([\d.]+) s wall', res.sim_log)
            out.append((float(m.group(1)), time.monotonic() - t0))
    best_plain = min(x for x, _ in plain)
    best_rec = min(x for x, _ in recorded)
    print(f'arc-force-control run, S1 10 s: sim loop {best_plain:.2f} s best without recording '
          f'(its monitor takes the internals), {best_rec:.2f} s recording every topic to MCAP: '
          f'{100 * (best_rec / best_plain - 1):+.0f} %   [target: <= +15 %]')
    print('  loops without / with recording: '
          + ', '.join(f'{a:.2f}/{b:.2f}' for (a, _), (b, _) in zip(plain, recorded)) + ' s')

    res = run(RunSpec('s1', 'arc', args.realtime_duration, realtime=True,
                      log_dir=str(log_dir / 'rt')))
    timer = re.search(r'timer: .*', res.controller_log)
    print(f'real time S1 {args.realtime_duration:g} s at 500 Hz: '
          f'{timer.group(0) if timer else "no timer report"}   [target: p99 <= 0.5 ms]')


if __name__ == '__main__':
    main()
