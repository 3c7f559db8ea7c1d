"""
Benchmark the law on the general arms: one sample of the law, and 10 s of a1 offline.

Prints figures beside a floor measured in the same run; asserts nothing. Targets: one law
step median <= 150 us on the UR5e and <= 200 us on the Panda (a tenth of the 2 ms sample),
10 s of a1 offline <= 5 s of wall time. The law is timed on the measurements of a real a1
ARC run (adaptation, projection and the robust term included). Each figure is min / median /
max over the repeats; the floor is a fixed pure-Python float loop
(:func:`calibration_ms`), so a slow moment of the machine shows in both.

Usage: python benchmarks/bench_arm.py [--repeat N] [--robots ur5e panda]
"""

import argparse
import os
import statistics
import sys
import time

# small matrices: a BLAS thread pool only adds hand-over cost (see the printed note)
BLAS_THREADS = os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

from arc_force_control.core.config.urdf_params import load_arm_config  # noqa: E402
from arc_force_control.core.law.urdf_setup import build_arm_law  # noqa: E402
from arc_force_control.core.plant.mujoco_simulate import simulate_arm  # noqa: E402
from bench_core import calibration_ms  # noqa: E402  (the same floor as the SCARA's)
import numpy as np  # noqa: E402
from printed import printed_as_markdown  # noqa: E402


def law_step_us(robot: str, log) -> float:
    """Return the median time [us] of the law's step over the samples of ``log``."""
    arm, controller = load_arm_config(robot)
    law = build_arm_law(arm, controller).law
    n = len(log.meta['joints'])
    q = np.column_stack([log[f'q{i + 1}'] for i in range(n)])
    qd = np.column_stack([log[f'qd{i + 1}'] for i in range(n)])
    t, f_n = log['t'], log['f_n']
    state = law.initial_state(t[0], q[0], qd[0], f_n[0])
    times = []
    clock = time.perf_counter_ns
    for k in range(len(t)):
        start = clock()
        _, state, _ = law.step(state, t[k], q[k], qd[k], f_n[k])
        times.append((clock() - start) * 1e-3)
    return statistics.median(times)


def spread(values) -> str:
    """Return 'min / median / max' of ``values``."""
    return (f'{min(values):.4g} / {statistics.median(values):.4g} / '
            f'{max(values):.4g}')


def main() -> None:
    """Run the benchmarks and print their figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=3, help='repeats of each figure')
    parser.add_argument('--robots', nargs='+', default=['ur5e', 'panda'],
                        choices=['ur5e', 'panda'])
    parser.add_argument('--markdown', metavar='FILE',
                        help='also write what is printed to FILE (make bench: docs/bench/)')
    args = parser.parse_args()
    with printed_as_markdown(args.markdown):
        print(f'python {sys.version.split()[0]}, OPENBLAS_NUM_THREADS={BLAS_THREADS}')
        for robot in args.robots:
            target = {'ur5e': 150.0, 'panda': 200.0}[robot]
            steps, walls, floors = [], [], []
            log = None
            for _ in range(args.repeat):
                floors.append(calibration_ms())
                t0 = time.perf_counter()
                log = simulate_arm(robot, 'a1', 'arc', 10.0)
                walls.append(time.perf_counter() - t0)
                steps.append(law_step_us(robot, log))
                floors.append(calibration_ms())
            print(f'{robot}: law step median [us]        {spread(steps)}   (target <= {target:g})')
            print(f'{robot}: 10 s of a1 offline, wall [s] {spread(walls)}   (target <= 5)')
            print(f'{robot}: floor, calibration loop [ms] {spread(floors)}')


if __name__ == '__main__':
    main()
