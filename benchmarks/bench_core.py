"""
Benchmark the numerical core: one sample of the ARC law, and the 10 s S1 run offline.

Prints figures; asserts nothing (targets: law step median <= 50 us, 10 s S1 run
<= 0.5 s wall). Usage: python benchmarks/bench_core.py [--repeat N]
"""

import argparse
import statistics
import time

from arc_force_control.core.config.loading import load_run
from arc_force_control.core.law.scara_setup import make_law
from arc_force_control.core.plant.scara_simulate import simulate
from printed import printed_as_markdown


def calibration_ms() -> float:
    """Time a fixed pure-Python float workload: the machine's speed during the benchmark."""
    t0 = time.perf_counter()
    x = 0.0
    for i in range(200_000):
        x = x * 0.999 + i * 1e-6
    return (time.perf_counter() - t0) * 1e3


def bench_law_step(repeat: int) -> list[list[float]]:
    """Time the SCARA's law step on the measurements of a real S1 ARC run (adaptation included)."""
    geometry, plant, ctrl = load_run('s1', 'arc')
    log = simulate(geometry, plant, ctrl, 10.0)
    law = make_law(geometry, ctrl)
    cols = ('t', 'q1', 'q2', 'qd1', 'qd2', 'f_n')
    samples = list(zip(*(log[c].tolist() for c in cols)))
    runs = []
    for _ in range(repeat):
        times = []
        t0, q1, q2, qd1, qd2, f_n = samples[0]
        state = law.initial_state(t0, (q1, q2), (qd1, qd2), f_n)
        clock = time.perf_counter_ns
        for t, q1, q2, qd1, qd2, f_n in samples:
            q, qd = (q1, q2), (qd1, qd2)
            start = clock()
            _, state, _ = law.step(state, t, q, qd, f_n)
            times.append((clock() - start) * 1e-3)
        runs.append(sorted(times))
    return runs


def bench_run(repeat: int) -> list[float]:
    """Wall time of simulate() for the 10 s S1 ARC scenario (plant and controller)."""
    geometry, plant, ctrl = load_run('s1', 'arc')
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        simulate(geometry, plant, ctrl, 10.0)
        walls.append(time.perf_counter() - t0)
    return walls


def main() -> None:
    """Run both benchmarks and print their figures."""
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument('--repeat', type=int, default=5)
    ap.add_argument('--markdown', metavar='FILE',
                    help='also write what is printed to FILE (make bench: docs/bench/)')
    args = ap.parse_args()
    with printed_as_markdown(args.markdown):
        cal = [calibration_ms()]
        runs = bench_law_step(args.repeat)
        cal.append(calibration_ms())
        steps = sorted(x for r in runs for x in r)
        n = len(steps)
        print(f'law step (ARC, adaptation included), {n} samples: median {steps[n // 2]:.1f} us, '
              f'p90 {steps[int(0.9 * n)]:.1f} us, p99 {steps[int(0.99 * n)]:.1f} us, '
              f'max {steps[-1]:.1f} us   [target: median <= 50 us]')
        print('  median of each repeat: ' + ', '.join(f'{r[len(r) // 2]:.1f}' for r in runs)
              + ' us')
        walls = bench_run(args.repeat)
        cal.append(calibration_ms())
        print(f'10 s S1 ARC offline (plant step 2 ms, 5001 samples), {len(walls)} runs: best '
              f'{min(walls):.3f} s, median {statistics.median(walls):.3f} s wall   '
              f'[target: <= 0.5 s]')
        print('  each run: ' + ', '.join(f'{w:.3f}' for w in walls) + ' s')
        print('calibration (fixed pure-Python loop; lower is a faster machine): '
              + ', '.join(f'{c:.1f}' for c in cal) + ' ms')


if __name__ == '__main__':
    main()
