"""
Benchmark sweep throughput: 1 local worker against 2, side by side, and the per-case overhead.

Each repeat runs the same fixed sweep (Latin hypercube over the default axes, 4 s of S1 per
case) with 1 worker and with 2, alternating, into fresh result files. Prints, over the
repeats (min / median / max): cases per second for each, their ratio (target >= 1.8 on
2 cores), and the overhead per case: wall time x workers not spent inside the cases' own
runs (pool start, pickling, result writing), as a share of the runs (target < 5 %).
Asserts nothing. Usage: python benchmarks/bench_sweep.py [--repeat N] [--cases N]
"""

import argparse
import os
from pathlib import Path
import statistics
import tempfile
import time

from arc_force_control.analysis.sweep import load_spec, run_sweep, spec_from_dict
from arc_force_control.core.config.params import config_dir
from printed import printed_as_markdown
import yaml


def bench_spec(cases: int):
    """Return the default sweep's axes with ``cases`` points of ARC and the hybrid law."""
    raw = yaml.safe_load((config_dir() / 'sweeps' / 'default.yaml').read_text())
    load_spec(config_dir() / 'sweeps' / 'default.yaml')  # it is valid as shipped
    return spec_from_dict({**raw, 'name': 'bench', 'cases': cases,
                           'controllers': ['arc', 'hybrid']})


def one(spec, workers: int, folder: Path) -> tuple[float, float, int]:
    """Run the sweep once; return (wall, sum of the cases' own run times, cases)."""
    out = folder / f'w{workers}_{time.monotonic_ns()}.csv'
    t0 = time.perf_counter()
    rows = run_sweep(spec, out, workers=workers, progress=False)
    wall = time.perf_counter() - t0
    return wall, sum(r['wall'] for r in rows), len(rows)


def stats(xs) -> str:
    return f'{min(xs):7.3f} / {statistics.median(xs):7.3f} / {max(xs):7.3f}'


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--cases', type=int, default=30, help='points (x2 controllers)')
    ap.add_argument('--markdown', metavar='FILE',
                    help='also write what is printed to FILE (make bench: docs/bench/)')
    args = ap.parse_args()
    with printed_as_markdown(args.markdown):
        spec = bench_spec(args.cases)
        print(f'sweep throughput: {2 * args.cases} cases of 4 s S1, {os.cpu_count()} cores, '
              f'{args.repeat} repeats (min / median / max)')
        rate = {1: [], 2: []}
        overhead = {1: [], 2: []}
        ratios = []
        with tempfile.TemporaryDirectory() as tmp:
            for _ in range(args.repeat):
                pair = {}
                for workers in (1, 2):
                    wall, inside, n = one(spec, workers, Path(tmp))
                    rate[workers].append(n / wall)
                    overhead[workers].append(100.0 * (wall * workers - inside) / inside)
                    pair[workers] = n / wall
                ratios.append(pair[2] / pair[1])
        for workers in (1, 2):
            label = f'{workers} worker{"s" if workers > 1 else " "}'
            print(f'  {label}   cases/s   {stats(rate[workers])}'
                  f'    overhead per case [% of its run] {stats(overhead[workers])}')
        print(f'  speed-up 2 / 1 workers  {stats(ratios)}   (target >= 1.8)')
        print('  overhead target < 5 % (2 workers: pool, pickling, writing)')


if __name__ == '__main__':
    main()
