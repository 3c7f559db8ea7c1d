"""
The report of arm runs from their bags: what ``reproduce --robot`` and ``analyze`` write.

Every bag is read back into the offline log's columns and scored by the plant's truth
(:mod:`~arc_force_control.analysis.arm_bag`); the arm study's tables, claims and figures are
written from them (:mod:`.arm_study`, :mod:`.arm_plots`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Iterable

from .arm_bag import arm_bag_columns, arm_truth, is_arm_bag, run_meta
from .arm_metrics import arm_metrics, FINAL_SPAN
from .arm_plots import write_arm_figures
from .arm_study import arm_claims, arm_study_markdown
from .bag import BagError, read_bag

__all__ = ['REPRODUCTION_LAWS', 'analyze_arm_bags', 'stop_reason']

REPRODUCTION_LAWS = ('arc', 'drc', 'ac', 'hybrid', 'admittance')
#: The topics a run is scored from (the rest of the bag is for replay and inspection).
ANALYZED = ('/arc_controller/internals', '/arc_sim/truth', '/effort_controller/commands',
            '/diagnostics')


def stop_reason(bag) -> str:
    """Return the controller's reason for a latched stop from /diagnostics, '' if none."""
    for _, arr in bag.messages.get('/diagnostics', []):
        for status in arr.status:
            if ': stop (' in status.message:
                return status.message
    return ''


def analyze_arm_bags(paths: Iterable[str | Path], out: str | Path, title: str,
                     sensing: str = '') -> dict:
    """
    Score arm bags by the plant's truth and write report.md, metrics.json and the figures.

    Returns {'results', 'report', 'figures', 'held'} (held: every claim the runs decide).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results, logs, truths, durations = {}, {}, {}, set()
    for path in paths:
        bag = read_bag(path, topics=ANALYZED, in_file_order=True)
        if not is_arm_bag(bag):
            raise BagError(f'{path}: not an arm run (analyze reads the SCARA runs apart)')
        cols = arm_bag_columns(bag)
        meta = run_meta(bag)
        key = (meta['robot'], meta['scenario'], meta['controller'])
        span = min(FINAL_SPAN, 0.5 * meta['duration'])
        results[key] = arm_metrics(cols, span)
        results[key]['stop_reason'] = stop_reason(bag)
        results[key]['truth'] = truths[meta['robot']] = arm_truth(bag)
        results[key]['bag'] = str(path)
        logs[key] = cols
        durations.add(meta['duration'])
    duration = max(durations)
    span = min(FINAL_SPAN, 0.5 * duration)
    intro = (f'{title}. Lock-step runs of the arm sim and the arm controller as separate '
             f'ROS processes, {duration:g} s each, recorded to MCAP and scored from the '
             f'bags by the plant\'s truth (/arc_sim/truth); "final" = the last {span:g} s. '
             f'{sensing}')
    text, held = arm_study_markdown(results, duration, intro=intro, tuning_note=False)
    figures = write_arm_figures(logs, truths, out)
    report = f'# {title}\n\n{text}\n\nFigures: ' + ', '.join(
        f'[{p.name}]({p.name})' for p in figures) + '\n'
    (out / 'report.md').write_text(report)
    (out / 'metrics.json').write_text(json.dumps(
        {'/'.join(k): v for k, v in results.items()}, indent=1, default=str))
    return {'results': results, 'report': report, 'figures': figures, 'held': held,
            'claims': arm_claims(results)}
