"""
The report of a robustness sweep: heat maps per controller and where each fails first.

Cases are binned over two axes (log bins for an axis that spans more than a decade); each
cell shows, per controller, the fraction of cases that failed and the median final RMS
force error of the cases that did not. A case fails when the plant's tool leaves the
surface on any sample, a torque fault sends the safe command, the safety layer stops the
arm, or the run is not finite. Cases whose task the arm cannot do
(:mod:`~arc_force_control.analysis.feasibility`) are counted apart, never as a law's
failure; the rates are given inside and outside the law's own assumptions, each with its
95 % Wilson interval, and the median force errors with a 95 % bootstrap interval. For the
laws with Theorem 1's online check, the report measures its power: the share of failed cases
it flagged before they failed, and its trips on cases that did not fail. An arm's sweep has
its own report (:func:`arm_sweep_markdown`): failures and final errors per law, inside and
outside the law's sets.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import re
from typing import Sequence

import numpy as np

__all__ = ['write_report', 'bin_edges', 'failure_table', 'wilson', 'split_table',
           'bootstrap_median', 'certificate_table', 'delay_table', 'gains_table',
           'mcnemar', 'paired_table', 'conditions_table', 'arm_sweep_markdown']

BINS = 5
#: Resamples of the bootstrap intervals (seeded: a report is reproducible).
BOOTSTRAP = 2000
#: Fewer cases than this: a median without an interval.
MIN_BOOTSTRAP = 10


def wilson(failed: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Return the Wilson score interval of a proportion failed / n (95 % for z = 1.96)."""
    if n == 0:
        return math.nan, math.nan
    p = failed / n
    mid = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, mid - half), min(1.0, mid + half)


def bootstrap_median(values: Sequence[float], resamples: int = BOOTSTRAP, seed: int = 0
                     ) -> tuple[float, float, float]:
    """Return the median of ``values`` and its 95 % percentile-bootstrap interval."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    medians = np.median(v[rng.integers(0, v.size, size=(resamples, v.size))], axis=1)
    lo, hi = np.percentile(medians, [2.5, 97.5])
    return float(np.median(v)), float(lo), float(hi)


def _median_error(rows: Sequence[dict], column: str = 'rms_e_f') -> str:
    kept = [r.get(column, math.nan) for r in rows if not r['failed']]
    if not any(np.isfinite(kept)):
        return '-'
    m, lo, hi = bootstrap_median(kept)
    n = int(np.count_nonzero(np.isfinite(kept)))
    if n < MIN_BOOTSTRAP:   # too few cases for a percentile bootstrap to mean anything
        return f'{m:.2f} (n = {n})'
    return f'{m:.2f} ({lo:.2f}-{hi:.2f})'


def _rate(rows: Sequence[dict]) -> str:
    n, f = len(rows), int(sum(r['failed'] for r in rows))
    if n == 0:
        return '-'
    lo, hi = wilson(f, n)
    return f'{f} of {n}: {100 * f / n:.0f} % ({100 * lo:.0f}-{100 * hi:.0f} %)'


def split_table(rows: Sequence[dict], controllers: Sequence[str]) -> list[list[str]]:
    """
    Per controller: failures inside and outside the law's assumptions, infeasible apart.

    Also the median RMS e_f [N] of the feasible cases inside the assumptions that did not fail,
    over the whole run and over its final half (the start's transient left out).
    """
    table = []
    for ctl in controllers:
        mine = [r for r in rows if r['controller'] == ctl]
        feasible = [r for r in mine if r.get('feasible', 1)]
        inside = [r for r in feasible if r.get('inside', 0)]
        outside = [r for r in feasible if not r.get('inside', 0)]
        infeasible = [r for r in mine if not r.get('feasible', 1)]
        table.append([ctl, _rate(inside), _rate(outside), _rate(feasible),
                      f'{len(infeasible)} ({int(sum(r["failed"] for r in infeasible))} failed)',
                      _median_error(inside), _median_error(inside, 'rms_e_f_final')])
    return table


def _number(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def mcnemar(only_a: int, only_b: int) -> float:
    """Return the exact two-sided McNemar p-value of discordant pair counts (binomial, 1/2)."""
    n = only_a + only_b
    if n == 0:
        return 1.0
    k = min(only_a, only_b)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0 ** n
    return min(1.0, 2.0 * tail)


def paired_table(rows: Sequence[dict], controllers: Sequence[str], axes: Sequence[str],
                 reference: str = 'arc') -> list[list[str]]:
    """
    Compare each law with ``reference`` on the same feasible points (paired by axis values).

    Per law: the points both failed, those only the reference failed, those only the law
    failed, the exact McNemar p-value of the difference, and on the points both kept, the
    median of the law's RMS e_f minus the reference's with its 95 % bootstrap interval.
    """
    def key(r):
        return tuple(r[a] for a in axes)
    ref = {key(r): r for r in rows if r['controller'] == reference and r.get('feasible', 1)}
    table = []
    for ctl in controllers:
        if ctl == reference:
            continue
        pairs = [(ref[key(r)], r) for r in rows if r['controller'] == ctl
                 and r.get('feasible', 1) and key(r) in ref]
        if not pairs:
            continue
        both = sum(1 for a, b in pairs if a['failed'] and b['failed'])
        only_ref = sum(1 for a, b in pairs if a['failed'] and not b['failed'])
        only_law = sum(1 for a, b in pairs if b['failed'] and not a['failed'])
        diff = [b['rms_e_f'] - a['rms_e_f'] for a, b in pairs
                if not a['failed'] and not b['failed']]
        m, lo, hi = bootstrap_median(diff)
        table.append([ctl, str(len(pairs)), str(both), str(only_ref), str(only_law),
                      f'{mcnemar(only_ref, only_law):.3g}',
                      f'{m:+.2f} ({lo:+.2f} to {hi:+.2f}), {len(diff)} points' if diff
                      else '-'])
    return table


def conditions_table(rows: Sequence[dict], controllers: Sequence[str]
                     ) -> tuple[list[str], list[list[str]]]:
    """
    Tabulate failures of the feasible cases per condition (k_e in its set, command delay).

    Also how many of the failures came within the first 0.1 s. Returns (heads, rows).
    """
    feasible = [r for r in rows if r.get('feasible', 1)]

    def stiffness_outside(r):   # assumptions() names it first: 'k_e 7000 outside [...]'
        return re.search(r'(^|; )k_e [\d.]+ outside', str(r.get('outside_why', ''))) is not None
    conditions = [('k_e in the set', lambda r: not stiffness_outside(r)),
                  ('k_e outside it', stiffness_outside)]
    if feasible and all(isinstance(r.get('command_delay_samples'), float) for r in feasible):
        conditions += [(f'command delay {d}', lambda r, d=d: int(r['command_delay_samples']) == d)
                       for d in sorted({int(r['command_delay_samples']) for r in feasible})]
    heads = [name for name, _ in conditions] + ['failures within 0.1 s']
    table = []
    for ctl in controllers:
        mine = [r for r in feasible if r['controller'] == ctl]
        if not mine:
            continue
        cells = [ctl]
        for _, test in conditions:
            cell = [r for r in mine if test(r)]
            cells.append(_rate(cell) if cell else '-')
        failed = [r for r in mine if r['failed']]
        early = [r for r in failed if _number(r.get('failed_at')) < 0.1]
        cells.append(f'{len(early)} of {len(failed)}' if failed else '-')
        table.append(cells)
    return heads, table


def certificate_table(rows: Sequence[dict], controllers: Sequence[str]) -> list[list[str]]:
    """
    Tabulate the online check's power per controller that has one, over the feasible cases.

    Flagged: of the cases that failed, those where the check tripped before the failure
    (``certificate_first`` < ``failed_at``), with the median lead. Trips without a failure:
    of the cases that did not fail, those where it tripped, inside the law's assumptions
    (where a trip is a false alarm, sensing aside) and outside them.
    """
    table = []
    for ctl in controllers:
        mine = [r for r in rows if r['controller'] == ctl and r.get('feasible', 1)
                and np.isfinite(_number(r.get('certificate_held')))]
        if not mine:
            continue
        failed = [r for r in mine if r['failed']]
        early = [r for r in failed if _number(r.get('certificate_first')) < _number(
            r.get('failed_at'))]
        leads = [_number(r['failed_at']) - _number(r['certificate_first']) for r in early]
        kept = [r for r in mine if not r['failed']]
        inside = [r for r in kept if r.get('inside', 0)]
        outside = [r for r in kept if not r.get('inside', 0)]
        table.append([ctl, _share(early, failed),
                      f'{np.median(leads):.3f}' if leads else '-',
                      _share([r for r in inside if r['certificate_exceeded'] > 0], inside),
                      _share([r for r in outside if r['certificate_exceeded'] > 0], outside)])
    return table


def _share(part: Sequence, whole: Sequence) -> str:
    n, k = len(whole), len(part)
    if n == 0:
        return '-'
    lo, hi = wilson(k, n)
    return f'{k} of {n}: {100 * k / n:.0f} % ({100 * lo:.0f}-{100 * hi:.0f} %)'


def delay_table(rows: Sequence[dict], controllers: Sequence[str]
                ) -> tuple[list[str], list[list[str]]]:
    """
    Failures of the feasible cases inside the assumptions per force and command delay.

    Returns (the column heads, the rows); no columns when the cases have no delay axes.
    """
    keys = ('force_delay_samples', 'command_delay_samples')
    mine = [r for r in rows if r.get('feasible', 1) and r.get('inside', 0)]
    if not mine or any(not all(isinstance(r.get(k), float) for k in keys) for r in mine):
        return [], []
    combos = sorted({(int(r[keys[0]]), int(r[keys[1]])) for r in mine})
    heads = [f'force {fd}, command {cd}' for fd, cd in combos]
    table = []
    for ctl in controllers:
        cells = [ctl]
        for fd, cd in combos:
            cell = [r for r in mine if r['controller'] == ctl and int(r[keys[0]]) == fd
                    and int(r[keys[1]]) == cd]
            cells.append(f'{int(sum(r["failed"] for r in cell))} of {len(cell)}' if cell
                         else '-')
        table.append(cells)
    return heads, table


def gains_table(rows: Sequence[dict], controllers: Sequence[str]) -> list[list[str]]:
    """Per controller, the gains its cases ran with (the tuned ones; ``arc_paper``: none)."""
    import json
    from .laws import law_mode
    from .tuning import format_gain, gains, SPACES
    table = []
    for ctl in controllers:
        row = next((r for r in rows if r['controller'] == ctl), None)
        if row is None:
            continue
        over = json.loads(row['overrides'])
        mode = law_mode(ctl)
        names = list(gains(mode, dict.fromkeys(SPACES[mode], 1.0)))
        shown = {k: over[k] for k in names if k in over}
        text = ', '.join(f'{k} {format_gain(v)}' for k, v in shown.items())
        table.append([ctl, text or "the paper's (Section IV)"])
    return table


def _values(rows: Sequence[dict], axis: str) -> np.ndarray:
    return np.array([float(r[axis]) for r in rows])


def bin_edges(values: np.ndarray, log: bool = False, bins: int = BINS
              ) -> tuple[np.ndarray, bool]:
    """Edges of ``bins`` bins over ``values`` (log-spaced for a log axis); a grid axis's."""
    lo, hi = float(values.min()), float(values.max())
    distinct = np.unique(values)
    if distinct.size <= bins:   # a grid axis: one bin per value
        mids = distinct
        edges = np.concatenate([[mids[0] - 0.5 * _step(mids)],
                                0.5 * (mids[1:] + mids[:-1]), [mids[-1] + 0.5 * _step(mids)]])
        return edges, False
    log = log and lo > 0
    edges = (np.geomspace(lo, hi, bins + 1) if log else np.linspace(lo, hi, bins + 1))
    edges[-1] = np.nextafter(edges[-1], math.inf)
    return edges, log


def _step(mids: np.ndarray) -> float:
    return float(np.min(np.diff(mids))) if mids.size > 1 else 1.0


def _label(edges: np.ndarray, i: int) -> str:
    a, b = edges[i], edges[i + 1]
    return f'{_fmt(a)}-{_fmt(b)}'


def _fmt(x: float) -> str:
    return f'{x:.3g}'


def _grid(rows, x_axis, y_axis, controller, ex, ey):
    fail = np.full((len(ey) - 1, len(ex) - 1), np.nan)
    err = np.full_like(fail, np.nan)
    mine = [r for r in rows if r['controller'] == controller]
    xs, ys = _values(mine, x_axis), _values(mine, y_axis)
    ix = np.clip(np.searchsorted(ex, xs, side='right') - 1, 0, len(ex) - 2)
    iy = np.clip(np.searchsorted(ey, ys, side='right') - 1, 0, len(ey) - 2)
    for j in range(len(ey) - 1):
        for i in range(len(ex) - 1):
            cell = [r for r, a, b in zip(mine, ix, iy) if a == i and b == j]
            if cell:
                fail[j, i] = np.mean([r['failed'] for r in cell])
                ok = [r['rms_e_f_final'] for r in cell if not r['failed']]
                if ok:
                    err[j, i] = float(np.median(ok))
    return fail, err


def failure_table(rows: Sequence[dict], axes: Sequence[str], controllers: Sequence[str],
                  log_axes: Sequence[str] = ()) -> list[list[str]]:
    """
    Tabulate, per controller, its failure rate and where along each axis it fails.

    Per axis (others marginalized): the bin where it fails most and the bin where it fails
    least, with their rates.

    An axis along which the rate barely changes (under 20 points between those bins) shows
    '-': it does not tell where the controller fails.
    """
    table = []
    for ctl in controllers:
        mine = [r for r in rows if r['controller'] == ctl]
        if not mine:
            continue
        cells = [ctl, f'{100 * np.mean([r["failed"] for r in mine]):.0f} %']
        for axis in axes:
            edges, _ = bin_edges(_values(rows, axis), axis in log_axes)
            v = _values(mine, axis)
            idx = np.clip(np.searchsorted(edges, v, side='right') - 1, 0, len(edges) - 2)
            rates = {}
            for i in range(len(edges) - 1):
                f = [r['failed'] for r, k in zip(mine, idx) if k == i]
                if f:
                    rates[i] = float(np.mean(f))
            worst, best = max(rates, key=rates.get), min(rates, key=rates.get)
            if rates[worst] - rates[best] < 0.2:
                cells.append('-')
            else:
                cells.append(f'most {_label(edges, worst)} ({100 * rates[worst]:.0f} %), least '
                             f'{_label(edges, best)} ({100 * rates[best]:.0f} %)')
        table.append(cells)
    return table


def write_report(rows: Sequence[dict], out_dir: str | Path, axes: Sequence[str],
                 controllers: Sequence[str], x_axis: str, y_axis: str,
                 title: str = 'Robustness sweep', log_axes: Sequence[str] = (),
                 report: str | Path | None = None, figures: str | Path | None = None) -> Path:
    """
    Write the heat maps (PNG) and the report (markdown); return the report's path.

    Both go into ``out_dir`` unless ``report`` (a .md path) and ``figures`` (a folder) say
    otherwise; the report links the figures relative to where it is.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig_dir = Path(figures) if figures is not None else out
    fig_dir.mkdir(parents=True, exist_ok=True)
    report_path = Path(report) if report is not None else out / 'report.md'
    report_path.parent.mkdir(parents=True, exist_ok=True)
    controllers = [c for c in controllers if any(r['controller'] == c for r in rows)]
    every = list(rows)
    rows = [r for r in every if r.get('feasible', 1)] or every  # the laws' cases
    ex, logx = bin_edges(_values(rows, x_axis), x_axis in log_axes)
    ey, logy = bin_edges(_values(rows, y_axis), y_axis in log_axes)
    grids = {c: _grid(rows, x_axis, y_axis, c, ex, ey) for c in controllers}
    links = {}
    for which, title_part, cmap, norm in (
            ('failed', 'fraction of feasible cases failed', 'Reds',
             matplotlib.colors.Normalize(0.0, 1.0)),
            ('error', 'median final RMS force error of the cases kept [N]', 'viridis',
             matplotlib.colors.LogNorm(*_error_range(grids)))):
        fig, axs = plt.subplots(1, len(controllers), figsize=(3.1 * len(controllers) + 1.2, 3.4),
                                sharey=True, squeeze=False)
        for ax, ctl in zip(axs[0], controllers):
            data = grids[ctl][0 if which == 'failed' else 1]
            im = ax.imshow(data, origin='lower', cmap=cmap, norm=norm, aspect='auto')
            ax.set_title(ctl)
            ax.set_xticks(range(len(ex) - 1), [_fmt(math.sqrt(ex[i] * ex[i + 1]) if logx
                                                    else 0.5 * (ex[i] + ex[i + 1]))
                                               for i in range(len(ex) - 1)],
                          rotation=45, fontsize=7)
            ax.set_xlabel(x_axis)
            for j in range(data.shape[0]):
                for i in range(data.shape[1]):
                    if np.isfinite(data[j, i]):
                        txt = (f'{100 * data[j, i]:.0f}' if which == 'failed'
                               else f'{data[j, i]:.2g}')
                        ax.text(i, j, txt, ha='center', va='center', fontsize=7,
                                color='black' if which == 'failed' else 'white')
        axs[0][0].set_yticks(range(len(ey) - 1), [_fmt(math.sqrt(ey[j] * ey[j + 1]) if logy
                                                       else 0.5 * (ey[j] + ey[j + 1]))
                                                  for j in range(len(ey) - 1)], fontsize=7)
        axs[0][0].set_ylabel(y_axis)
        fig.colorbar(im, ax=axs[0].tolist(), shrink=0.85)
        fig.suptitle(f'{title}: {title_part}', fontsize=10)
        path = fig_dir / f'heatmap_{which}.png'
        fig.savefig(path, dpi=110, bbox_inches='tight')
        plt.close(fig)
        links[which] = os.path.relpath(path, report_path.parent)
    table = failure_table(rows, axes, controllers, log_axes)
    split = split_table(every, controllers)
    lines = [f'# {title}', '',
             f'{len(every)} cases, {len(every) - len(rows)} of them infeasible (the pressed '
             "tool out of the arm's reach with a 1 cm margin, or the static torque of the "
             'desired force over the limits, at some instant: no law can do them). A case '
             "fails when the plant's tool leaves the surface on any sample, a torque fault "
             'sends the safe command, the safety layer stops the arm, or the run is not '
             'finite; saturated and refused samples are columns of the results. Inside: the '
             'plant lies in every set and bound the law assumes (k_e, beta, mu, vartheta, '
             '|dPhi_e/dt| <= delta_e, |f~| <= disturbance_bound). In brackets: the 95 % Wilson '
             'interval.', '',
             "## Failures of the feasible cases, inside and outside the law's assumptions",
             '',
             '| controller | inside | outside | all feasible | infeasible | median RMS e_f '
             'inside, kept [N] | the same, final half [N] |',
             '| --- | --- | --- | --- | --- | --- | --- |']
    lines += ['| ' + ' | '.join(r) + ' |' for r in split]
    heads, delays = delay_table(every, controllers)
    if heads:
        lines += ['', '## Inside the assumptions, per sensor delay', '',
                  'Feasible cases inside the assumptions that failed, per force delay and '
                  'command delay [samples].', '',
                  '| controller | ' + ' | '.join(heads) + ' |',
                  '| --- | ' + ' | '.join('---' for _ in heads) + ' |']
        lines += ['| ' + ' | '.join(r) + ' |' for r in delays]
    cert = certificate_table(every, controllers)
    if cert:
        lines += ['', "## The online check's power", '',
                  "Theorem 1 checked online on the law's own V (docs/certificate.md), over "
                  'the feasible cases. Flagged: failed cases where it tripped before the '
                  'failure (the first sample off the surface, stopped or answered with the '
                  'safe command); lead: how long before. Trips without a failure: cases '
                  "that did not fail on which it tripped, inside the law's assumptions and "
                  'outside them.', '',
                  '| controller | failed, flagged before | median lead [s] | trips without '
                  'a failure, inside | trips without a failure, outside |',
                  '| --- | --- | --- | --- | --- |']
        lines += ['| ' + ' | '.join(r) + ' |' for r in cert]
    heads, conditions = conditions_table(every, controllers)
    lines += ['', '## Failures by condition', '',
              'Failures of the feasible cases with the surface stiffness inside and outside '
              "the law's set, per command delay [samples], and how many failures came in the "
              'first 0.1 s.', '',
              '| controller | ' + ' | '.join(heads) + ' |',
              '| --- | ' + ' | '.join('---' for _ in heads) + ' |']
    lines += ['| ' + ' | '.join(r) + ' |' for r in conditions]
    paired = paired_table(every, controllers, axes)
    if paired:
        lines += ['', '## Each law against arc, point by point', '',
                  'The same feasible points run by both laws: how many both failed, how many '
                  'only arc failed, how many only the other law failed, and the exact '
                  "McNemar test's p-value of the difference (small: the difference is not "
                  'chance); and on the points both kept, the median of its RMS e_f minus '
                  "arc's, with its 95 % bootstrap interval (negative: it is the more "
                  'accurate).', '',
                  '| controller | points | both failed | only arc | only it | p | RMS e_f '
                  "minus arc's [N] |",
                  '| --- | --- | --- | --- | --- | --- | --- |']
        lines += ['| ' + ' | '.join(r) + ' |' for r in paired]
    lines += ['', '## The laws and their gains', '',
              'Every law but `arc_paper` runs the gains `arc-force-control tune` chose for it '
              'by one procedure and budget over a sensing profile (docs/tuning.md).', '',
              '| controller | gains |', '| --- | --- |']
    lines += ['| ' + ' | '.join(r) + ' |' for r in gains_table(every, controllers)]
    lines += ['', '## Heat maps', '',
              f'The heat maps and the tables below: the {len(rows)} feasible cases; bins '
              f'over {x_axis} (x) and {y_axis} (y), every other axis marginalized.', '',
              f'![fraction failed]({links["failed"]})', '',
              f'![final force error]({links["error"]})', '',
              'Each cell holds the cases whose two values fall in it (white in the error map: '
              'none of them kept contact). With a few cases per cell, differences of a few '
              'tens of percent are within chance: the `seed` axis, which cannot matter, shows '
              'the size of that noise in the table below.', '',
              '## Where each controller fails', '',
              '| controller | failed | ' + ' | '.join(axes) + ' |',
              '| --- | --- | ' + ' | '.join('---' for _ in axes) + ' |']
    lines += ['| ' + ' | '.join(r) + ' |' for r in table]
    lines += ['', '## Per controller', '', 'Errors and chattering: medians over the cases that '
              'did not fail. Certificate: the cases where the online check of Theorem 1 held '
              '(arc and drc only).', '',
              '| controller | cases | failed | contact lost | saturated | median RMS e_p [mm] '
              '| median RMS e_f [N] | median chatter | certificate held |',
              '| --- | --- | --- | --- | --- | --- | --- | --- | --- |']
    for ctl in controllers:
        mine = [r for r in rows if r['controller'] == ctl]
        ok = [r for r in mine if not r['failed']] or mine
        held = [r['certificate_held'] for r in mine
                if isinstance(r.get('certificate_held'), float)
                and np.isfinite(r['certificate_held'])]
        lines.append(f'| {ctl} | {len(mine)} | {sum(r["failed"] for r in mine):.0f} | '
                     f'{sum(1 - r["contact_kept"] for r in mine):.0f} | '
                     f'{sum(1 for r in mine if r.get("saturated", 0) > 0):.0f} | '
                     f'{1e3 * np.nanmedian([r["rms_e_p"] for r in ok]):.2f} | '
                     f'{np.nanmedian([r["rms_e_f"] for r in ok]):.2f} | '
                     f'{np.nanmedian([r["chatter"] for r in ok]):.3f} | '
                     + (f'{sum(held):.0f} of {len(held)}' if held else '-') + ' |')
    report_path.write_text('\n'.join(lines) + '\n')
    return report_path


def _error_range(grids: dict) -> tuple[float, float]:
    vals = np.concatenate([g[1][np.isfinite(g[1])] for g in grids.values()] or [np.ones(1)])
    vals = vals[vals > 0]
    if vals.size == 0:
        return 0.01, 1.0
    lo, hi = float(vals.min()), float(vals.max())
    return lo, max(hi, lo * 1.01)


def _median(values) -> str:
    v = [x for x in values if isinstance(x, (int, float)) and math.isfinite(x)]
    return f'{float(np.median(v)):.3g}' if v else '-'


def arm_sweep_markdown(rows: Sequence[dict], title: str, controllers: Sequence[str]) -> str:
    """Return an arm sweep's report: failures and final errors per law, inside and outside."""
    lines = [f'# {title}', '',
             f'{len(rows)} cases on the {rows[0]["robot"].upper() if rows else "arm"}, scored '
             "by the plant's truth. A case fails when the tool leaves the surface on any "
             'sample, the safe command goes out, or the safety layer stops the arm. Inside: '
             "the plant's k_e, mu and payload mass lie in the law's sets. Errors are the RMS "
             'over the final span of the cases that ran through.', '',
             '| law | cases | failed | failed inside | failed outside | path [mm] | '
             'orientation [deg] | force [N] | certificate held (ARC, DRC) |',
             '| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |']
    for law in controllers:
        mine = [r for r in rows if r['controller'] == law]
        if not mine:
            continue
        inside = [r for r in mine if r['inside']]
        outside = [r for r in mine if not r['inside']]
        kept = [r for r in mine if not r['failed']]
        held = [r['certificate_held'] for r in mine
                if isinstance(r['certificate_held'], (int, float))
                and math.isfinite(r['certificate_held'])]
        lines.append(
            f'| {law} | {len(mine)} | {sum(r["failed"] for r in mine):.0f} | '
            f'{sum(r["failed"] for r in inside):.0f} of {len(inside)} | '
            f'{sum(r["failed"] for r in outside):.0f} of {len(outside)} | '
            f'{_median(r["rms_path_mm_final"] for r in kept)} | '
            f'{_median(r["rms_orientation_deg_final"] for r in kept)} | '
            f'{_median(r["rms_e_f_final"] for r in kept)} | '
            f'{f"{sum(held):.0f} of {len(held)}" if held else "-"} |')
    failed = [r for r in rows if r['failed']]
    if failed:
        lines += ['', 'Why the failed cases failed (the first of each law):', '']
        for law in controllers:
            first = next((r for r in failed if r['controller'] == law), None)
            if first is not None:
                why = first.get('stop_reason') or 'contact lost or a fault'
                lines.append(f'- {law}: `{first["command"]}`: {why}')
    return '\n'.join(lines) + '\n'
