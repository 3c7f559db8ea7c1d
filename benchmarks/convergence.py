"""
Plant-step convergence study: which RK4 step gives the run metrics to 3 significant digits.

For each candidate plant step h, all six runs (S1, S2 x ARC, DRC, AC) are simulated with h and
with h / 4; a metric "agrees" when both round to the same 3 significant digits (or differ by
less than half a unit in the third digit). Prints one line per step and the metrics that
disagree. Usage: python benchmarks/convergence.py [--steps 0.002 0.001 ...] [--duration 10]
"""

from __future__ import annotations

import argparse
import math
import time

from arc_force_control.analysis.metrics import run_metrics
from arc_force_control.core.config.params import (ConfigError, load_controller_config,
                                                  load_plant_config)
from arc_force_control.core.plant.scara_simulate import simulate
from printed import printed_as_markdown

TABLE = ('rms_e_p_all', 'max_e_p_all', 'rms_e_f_all', 'max_e_f_all', 'rms_e_p_final',
         'max_e_p_final', 'rms_e_f_final', 'max_e_f_final', 'max_u_r1', 'max_u_r2',
         'final_theta_hat', 'final_beta_hat1', 'final_beta_hat2', 'final_beta_hat3',
         'final_mu_hat', 'final_vartheta_hat1', 'final_vartheta_hat2', 'final_vartheta_hat3')


def same_3_digits(a: float, b: float) -> bool:
    """Tell whether a and b differ by at most half a unit in their third significant digit."""
    scale = max(abs(a), abs(b))
    if scale == 0.0:
        return True
    unit = 10.0 ** (math.floor(math.log10(scale)) - 2)
    return abs(a - b) <= 0.5 * unit


def metrics(scenario: str, mode: str, step: float, duration: float) -> dict:
    """Run one simulation and return its metrics."""
    geometry, plant = load_plant_config(scenario, overrides={'plant_step': step})
    _, controller = load_controller_config(overrides={'mode': mode})
    return run_metrics(simulate(geometry, plant, controller, duration).columns)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--steps', type=float, nargs='+', default=[0.002, 0.001, 0.0005])
    ap.add_argument('--duration', type=float, default=10.0)
    ap.add_argument('--markdown', metavar='FILE',
                    help='also write what is printed to FILE (make bench: docs/bench/)')
    args = ap.parse_args()
    with printed_as_markdown(args.markdown):
        for step in args.steps:
            t0 = time.perf_counter()
            bad = []
            worst = 0.0
            for scenario in ('s1', 's2'):
                for mode in ('arc', 'drc', 'ac'):
                    a = metrics(scenario, mode, step, args.duration)
                    b = metrics(scenario, mode, step / 4, args.duration)
                    for k in TABLE:
                        rel = abs(a[k] - b[k]) / max(abs(b[k]), 1e-300)
                        worst = max(worst, rel)
                        if not same_3_digits(a[k], b[k]):
                            bad.append(f'{scenario}/{mode}/{k}: {a[k]:.5g} vs {b[k]:.5g}')
            print(f'step {step * 1e3:g} ms vs {step * 250:g} ms: worst relative difference '
                  f'{worst:.2e}, {len(bad)} of {6 * len(TABLE)} metrics differ in 3 digits '
                  f'({time.perf_counter() - t0:.0f} s)', flush=True)
            for line in bad:
                print('   ', line, flush=True)


if __name__ == '__main__':
    try:
        main()
    except ConfigError as exc:
        raise SystemExit(f'convergence.py: {exc}')
