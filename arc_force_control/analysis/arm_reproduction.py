"""
The arm's study through the ROS nodes: ``arc-force-control reproduce --robot ur5e|panda``.

a1 and a2 with ARC, DRC, AC and the two baselines, each a lock-step run of ``arm_sim_node``
and ``arm_controller_node`` as separate processes, recorded to MCAP
(:mod:`~arc_force_control.ros.arm_bringup`); every bag read back into the offline log's
columns and scored by the plant's truth (:mod:`~arc_force_control.analysis.arm_bag`); the
arm study's tables, claims and figures written from them (:mod:`.arm_study`,
:mod:`.arm_plots`). The controller senses as on a real arm: the wrist F/T wrench, tared in
free air, low-passed at 30 Hz.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable, Iterable

from .arm_bag import arm_bag_columns, arm_truth, is_arm_bag, run_meta
from .arm_metrics import arm_metrics, FINAL_SPAN
from .arm_plots import write_arm_figures
from .arm_study import arm_claims, arm_study_markdown
from .bag import BagError, read_bag

__all__ = ['REPRODUCTION_LAWS', 'reproduce_arm', 'analyze_arm_bags', 'stop_reason']

REPRODUCTION_LAWS = ('arc', 'drc', 'ac', 'hybrid', 'admittance')
#: The topics a run is scored from (the rest of the bag is for replay and inspection).
ANALYZED = ('/arc_controller/internals', '/arm_sim/truth', '/effort_controller/commands',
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
             f'bags by the plant\'s truth (/arm_sim/truth); "final" = the last {span:g} s. '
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


def reproduce_arm(robot: str, out: str | Path, duration: float = 10.0, jobs: int = 4,
                  progress: Callable[[str], None] | None = None) -> dict:
    """Run the arm's reproduction (module docstring); return :func:`analyze_arm_bags`'s dict."""
    from ..ros.arm_bringup import ArmRunSpec, REPRODUCTION_LOWPASS, run_arm_many
    out = Path(out)
    runs = [(scenario, law) for scenario in ('a1', 'a2') for law in REPRODUCTION_LAWS]
    bags = [out / f'{robot}_{scenario}_{law}.mcap' for scenario, law in runs]
    specs = [ArmRunSpec(robot, scenario, law, duration=duration, record=str(bag),
                        log_dir=str(out / 'logs' / f'{robot}_{scenario}_{law}'))
             for (scenario, law), bag in zip(runs, bags)]
    run_arm_many(specs, jobs, progress)
    if progress:
        progress('analyzing the bags')
    return analyze_arm_bags(bags, out, f'The law on the {robot.upper()} through the ROS nodes',
                            sensing=f'The controller senses the force as on a real arm: the '
                            f'wrist F/T wrench, tared in free air at the start posture, '
                            f'low-passed at {REPRODUCTION_LOWPASS:g} Hz. ARC, DRC and AC run '
                            'the reference gains, hybrid and admittance their tuned ones.')
