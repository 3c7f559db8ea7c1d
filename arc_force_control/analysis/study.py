"""
The offline study of Section IV: the six runs, their tables, claims and readings.

S1, S2 x ARC, DRC, AC, as Markdown: what ``arc-force-control study`` prints and the
results block of docs/results.md (and the README's table) holds.
"""

from __future__ import annotations

from ..core.config.loading import load_run
from ..core.config.params import PAPER_MODES

#: Section IV's scenarios.
SCENARIOS = ('s1', 's2')

__all__ = ['run_study', 'study_markdown', 'readings', 'SCENARIOS']


def run_study(duration: float, overrides: dict | None = None, progress=None):
    """Run the six offline runs: ({(scenario, mode): metrics}, truth, bounds, logs)."""
    from .claims import estimate_bounds, true_estimates
    from .metrics import run_metrics
    from ..core.plant.scara_simulate import simulate
    results, logs = {}, {}
    truth = bounds = None
    for scenario in SCENARIOS:
        for mode in PAPER_MODES:
            geometry, plant, ctrl = load_run(scenario, mode, (), overrides)
            log = simulate(geometry, plant, ctrl, duration)
            logs[scenario, mode] = log
            truth = true_estimates(plant.beta, plant.k_e, plant.mu)
            bounds = estimate_bounds(ctrl)
            results[scenario, mode] = run_metrics(log.columns, bounds=bounds)
            if progress:
                progress(f'{scenario.upper()} {mode.upper()} done')
    return results, truth, bounds, logs


def study_markdown(results, truth, bounds, duration: float) -> tuple[str, bool]:
    """Return the study's markdown (tables, claims) and whether every claim was confirmed."""
    from .claims import check_claims, EXPECTED_CLAIMS
    from .report import BASIS_TEXT, claims_list, errors_table, estimates_table
    claims = check_claims(results, truth, bounds)
    text = '\n\n'.join([
        f'Errors and inputs ({duration:g} s runs; e_p = r_p - r_pd, e_f = f_n - f_nd):',
        errors_table(results),
        'Final estimates (theta = 1/k_e; vartheta = k_e beta):',
        estimates_table(results, truth),
        "The paper's claims and this project's acceptance numbers:",
        BASIS_TEXT,
        claims_list(claims),
        readings(results),
    ])
    return text, len(claims) == EXPECTED_CLAIMS and all(c.confirmed for c in claims)


def readings(results) -> str:
    """Say what the numbers say against the paper, in prose computed from the results."""
    r = results
    a1, d1, c1 = r['s1', 'arc'], r['s1', 'drc'], r['s1', 'ac']
    a2, d2, c2 = r['s2', 'arc'], r['s2', 'drc'], r['s2', 'ac']
    ratio = min(d1['rms_e_p_final'] / a1['rms_e_p_final'],
                d1['rms_e_f_final'] / a1['rms_e_f_final'])
    mm = 1e3
    return '\n\n'.join([
        f'Readings. In S1 ARC ends {ratio:.3g} times or more as accurate as DRC (final RMS '
        f'e_p {a1["rms_e_p_final"] * mm:.3g} against {d1["rms_e_p_final"] * mm:.3g} mm) and '
        f'better than AC ({c1["rms_e_p_final"] * mm:.3g} mm). The first-second peak force '
        f'error is the initial one, {a1["max_e_f_first"]:.3g} N for every law; the transient '
        f'differs after it: the integral of |e_f| over the first second is '
        f'{a1["iae_e_f_first"]:.3g} N s for ARC against {c1["iae_e_f_first"]:.3g} for AC, the '
        f'motion peak {a1["max_e_p_first"] * mm:.3g} against {c1["max_e_p_first"] * mm:.3g} '
        'mm.',
        f'In S2 AC tracks force worst ({c2["rms_e_f_all"]:.3g} N RMS against DRC\'s '
        f'{d2["rms_e_f_all"]:.3g}) but not motion: its RMS e_p, '
        f'{c2["rms_e_p_all"] * mm:.3g} mm, lies between ARC\'s {a2["rms_e_p_all"] * mm:.3g} '
        f'and DRC\'s {d2["rms_e_p_all"] * mm:.3g}, where the paper calls AC\'s tracking the '
        f'worst. AC\'s estimates spend {c2["excursion"] / max(c1["excursion"], 1e-300):.3g} '
        'times as much excursion outside their sets in S2 as in S1.',
        'The estimates do not converge to the true values, in ARC or AC: the trajectories '
        'are not persistently exciting for all eight parameters; the paper only says "some '
        'of the estimated parameters approach their true values".',
    ])
