"""
The report of a run's bags, on any robot: what ``analyze`` and ``reproduce`` write.

:func:`analyze_bags` reads the bags back into the offline log's columns (:mod:`.bag`),
scores them as the robot's offline runs are (:mod:`.metrics`) and writes ``metrics.json``,
``report.md`` (the study's tables and claims, :mod:`.study`) and the figures. On the SCARA
the truth and the sets Omega come from the parameters the bags recorded, and the report says
how the runs read the paper where it leaves a choice (:func:`interpretation`).
"""

from __future__ import annotations

import json
from pathlib import Path

from .bag import BagError, read_bag, robot_of, sim_node_of
from .robots import robot as robot_table
from .study import (BASIS_TEXT, claims_list, errors_table, estimates_table, study_claims,
                    study_markdown)

__all__ = ['analyze_bags', 'interpretation', 'configs_from_metadata', 'MissingParameters',
           'claims_decidable', 'REPRODUCTION_LAWS']

#: The laws an arm's reproduction through the nodes runs (its nodes' modes).
REPRODUCTION_LAWS = ('arc', 'drc', 'ac', 'hybrid', 'admittance')


def interpretation(ctrl, plants, final_span: float | None = None) -> str:
    """
    Say how these runs read the paper where it leaves a choice, with the runs' own numbers.

    ``ctrl`` is the ControllerConfig the runs used, ``plants`` their PlantConfig or a
    mapping scenario -> PlantConfig (for bags, from their recorded parameters:
    :func:`configs_from_metadata`).
    """
    from .metrics import FINAL_SPAN
    if not isinstance(plants, dict):
        plants = {plants.scenario: plants}
    c, p = ctrl, next(iter(plants.values()))
    disturbances = ', '.join(f'{name.upper()} {pl.disturbance_amplitude:g} N'
                             for name, pl in sorted(plants.items()))
    span = FINAL_SPAN if final_span is None else final_span
    ms = 1e3
    z_arc = [kz + krs for kz, krs in zip(c.k_z, c.k_rs)]
    return '\n'.join([
        f'- Filtered desired trajectories: a critically damped filter ({c.filter_omega:g} '
        'rad/s) on the error x_r - x_d, started by (57); r_pr = r_pd exactly when r_p(0) = '
        'r_pd(0).',
        f'- h_f = theta_tilde_max sqrt(eps^2 + eps0^2) + delta_e (56), theta_tilde_max = '
        f'{c.theta_tilde_max:.4g} m/N, eps0 = {c.h_f_eps0:g} N/s, delta_e = {c.delta_e:g} m/s; '
        f'u_rs: -K_rs z2 in the boundary layer phi_z / (h_z + 1) (phi_z = {c.phi_z:g}), a '
        'continuous switching term outside; h_z from the parameter ranges and a '
        f'{c.disturbance_bound:g} N disturbance bound.',
        '- DRC: the same law with every estimate frozen; AC: u_fs = u_rs = 0, no projection.',
        f'- Caveat on AC: u_rs = 0 also drops its -K_rs z2 part, so AC feeds z2 back with K_z '
        f'= {list(c.k_z)} N s/m alone where ARC and DRC have K_z + K_rs = {z_arc} inside the '
        "boundary layer: part of AC's larger errors comes from these lower gains, not only "
        'from adapting without robust terms.',
        f'- Discretization: the joint torque held over each {c.sample_period * ms:g} ms sample; '
        'I_f, z_p and the estimates advance by forward Euler; the discontinuous projection '
        "clips after the step and theta_hat is kept in Omega'' of (62-i).",
        f'- Plant: RK4 at {p.plant_step * ms:g} ms with friction switches located inside '
        f'steps; the disturbance (-1)^round(t) [a, a] ({disturbances}) held per sample.',
        f'- e_p = r_p - r_pd and e_f = f_n - f_nd (against the desired trajectories); final '
        f'window = the last {span:g} s; chattering = RMS of u_r above 50 Hz over its peak, '
        'with the line through the end points removed before the FFT.',
        "- \"AC's estimates go wrong\": measured by their excursion outside the sets Omega "
        '(integral over time of the distance outside, in widths of Omega), S2 against S1.',
    ])


class MissingParameters(ValueError):
    """A bag whose metadata lacks a node's parameters: its truth and sets are unknown."""


def configs_from_metadata(run_meta: dict):
    """
    Return the ControllerConfig and PlantConfig of a SCARA run from its bag's parameters.

    Raises MissingParameters if a node's parameters were not recorded (the recorder could
    not read them: ``node.error``), rather than filling them with defaults.
    """
    from ..core.config.params import ControllerConfig, PlantConfig, specs

    def node(prefix, cls):
        recorded = any(k.startswith(prefix + '.') for k in run_meta)
        if f'{prefix}.error' in run_meta or not recorded:
            why = run_meta.get(prefix + '.error', 'none in the bag')
            raise MissingParameters(f'no parameters of {prefix} recorded ({why})')
        values = {k.split('.', 1)[1]: json.loads(v) for k, v in run_meta.items()
                  if k.startswith(prefix + '.')}
        fields = specs(cls)
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()
                      if k in fields})
    return node('arc_controller', ControllerConfig), node(sim_node_of(run_meta), PlantConfig)


def _scara_truth(bag) -> tuple:
    """Return the SCARA's truth and sets Omega from a bag; (None, None) without them."""
    from .claims import estimate_bounds, true_estimates
    try:
        ctrl, plant = configs_from_metadata(bag.run)
    except MissingParameters:
        return None, None
    return true_estimates(plant.beta, plant.k_e, plant.mu), estimate_bounds(ctrl)


def _arm_truth(bag) -> tuple:
    """Return an arm's truth from a bag's parameters (no sets Omega to score)."""
    from .bag import arm_truth
    return arm_truth(bag), None


#: Each kind of robot's truth (and sets Omega) from a bag.
_TRUTH = {'scara': _scara_truth, 'arm': _arm_truth}


def claims_decidable(results: dict, truth, unverified: list) -> bool:
    """
    Return whether a set of bags can decide the claims of Section IV.

    All six runs (S1, S2 x ARC, DRC, AC), the truth from their recorded parameters, and no
    bag whose parameters are missing (``unverified``): what it ran with is unknown.
    """
    return truth is not None and not unverified and all(
        (s, m) in results for s in ('s1', 's2') for m in ('arc', 'drc', 'ac'))


def analyze_bags(paths, out_dir, title: str = 'Runs', sensing: str = '') -> dict:
    """
    Read bags of one kind of robot, score each run, write metrics.json, a report and figures.

    Each run is read back into the offline log's columns (:func:`~.bag.run_columns`), keyed
    by the (scenario, controller) of its metadata and scored as the robot's offline runs
    are, with the truth (and on the SCARA the sets Omega) of the first bag that recorded its
    parameters. The SCARA's report gives the paper's tables and, with all six runs of
    Section IV, decides each claim; an arm's is its study's (``sensing``: a sentence on how
    the runs sensed the force). Returns {'studies' (robot -> :class:`~.study.Study`),
    'claims', 'figures', 'report', 'summary' (the report's tables and claims, what the
    command line prints), 'held' (every claim decided held)} and writes
    ``out_dir/metrics.json``, ``out_dir/report.md`` and PNGs.
    """
    from .bag import run_columns, run_meta, stop_reason
    from .metrics import final_span_of, run_metrics
    from .plots import write_study_figures
    from .study import Study
    from ..core.plant.scara_simulate import Log
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    robots = [robot_of(read_bag(path, topics=())) for path in paths]   # the metadata alone
    kinds = {robot_table(robot).family for robot in robots}
    if len(kinds) > 1:
        raise BagError('the bags mix SCARA and arm runs: analyze each kind apart')
    kind = kinds.pop()
    runs, truths = [], {}   # truths: robot -> (truth, bounds), the first bag's that has them
    for path, robot in zip(paths, robots):
        table = robot_table(robot)
        bag = read_bag(path, topics=table.topics, in_file_order=table.in_file_order)
        meta = run_meta(bag)
        own = _TRUTH[kind](bag)   # this bag's plant: its record in metrics.json says it
        if truths.get(robot, (None,))[0] is None:
            truths[robot] = own
        truth, bounds = truths[robot]
        columns = run_columns(bag)
        metrics = run_metrics(columns, bounds=bounds, robot=robot,
                              final_span=final_span_of(robot, meta['duration']))
        runs.append((path, bag, (meta['scenario'], meta['controller']), metrics,
                     Log(columns, {'robot': robot, 'stop': stop_reason(bag), 'bag': str(path),
                                   'duration': meta['duration'], 'truth': own[0]})))
    studies = {}
    for _, _, key, metrics, log in runs:
        robot = log.meta['robot']
        study = studies.setdefault(robot, Study({}, truths[robot][0], truths[robot][1], {}))
        study.results[key], study.logs[key] = metrics, log
    figures = [p for robot, study in sorted(studies.items())
               for p in write_study_figures({k: v.columns for k, v in study.logs.items()},
                                            study.truth or {}, out, robot)]
    done = _REPORTS[kind](runs, studies, title, sensing, figures)
    (out / 'metrics.json').write_text(done.pop('metrics'))
    (out / 'report.md').write_text(done['report'])
    return {'studies': studies, 'figures': figures, **done}


def _section_iv_report(runs, studies, title, sensing, figures) -> tuple:
    """Return the SCARA's report of its bags: the paper's tables, claims and notes."""
    from .claims import check_claims
    study = studies['scara']
    results, truth = study.results, study.truth
    notes, unverified, configs, plants, per_bag = [], [], None, {}, {}
    for path, bag, key, metrics, _ in runs:
        name = Path(path).name
        if bag.run:
            try:
                ctrl, plant = configs_from_metadata(bag.run)
            except MissingParameters as exc:   # what it ran with is unknown: no claims
                notes.append(f'- {name}: {exc}.')
                unverified.append(name)
            else:
                plants[plant.scenario] = plant
                configs = ctrl if configs is None else configs
        per_bag[name] = {'scenario': key[0], 'controller': key[1], 'truncated': bag.truncated,
                         'messages': {t: bag.count(t) for t in bag.messages}, **metrics}
        if bag.truncated:
            notes.append(f'- {name} was cut short: read up to its last complete chunk '
                         f'({bag.count("/arc_controller/internals")} samples).')
    parts = [f'# {title}', '', f'{len(per_bag)} bag(s): ' + ', '.join(sorted(per_bag)), '',
             '## Errors and inputs', '', errors_table(results)]
    if truth is not None:
        parts += ['', '## Final estimates', '', estimates_table(results, truth)]
    claims = []
    if claims_decidable(results, truth, unverified):
        claims = check_claims(results, truth, study.bounds)
        n_ok = sum(c.confirmed for c in claims)
        parts += ['', f"## The paper's claims and the acceptance numbers: {n_ok} of "
                  f'{len(claims)} confirmed', '', BASIS_TEXT, '', claims_list(claims)]
    else:
        notes.append('- Not the six runs of Section IV with their parameters recorded: no '
                     'claims decided.')
    if configs is not None:
        parts += ['', '## Interpretation choices', '', interpretation(configs, plants)]
    if notes:
        parts += ['', '## Notes', ''] + notes
    parts += ['', '## Figures', ''] + [f'![{p.stem}]({p.name})' for p in figures]
    report = '\n'.join(parts) + '\n'
    return {'report': report, 'summary': report.split('## Interpretation choices')[0].rstrip(),
            'metrics': json.dumps(per_bag, indent=1, sort_keys=True), 'claims': claims,
            'held': bool(claims) and all(c.confirmed for c in claims)}


def _arm_report(runs, studies, title, sensing, figures) -> tuple:
    """Return an arm's report of its bags: its study's tables and claims."""
    from .metrics import final_span_of
    duration = max(log.meta['duration'] for *_, log in runs)
    intro = (f'{title}. Lock-step runs of the arm sim and the arm controller as separate '
             f'ROS processes, {duration:g} s each, recorded to MCAP and scored from the '
             f'bags by the plant\'s truth (/arc_sim/truth); "final" = the last '
             f'{final_span_of(next(iter(studies)), duration):g} s. {sensing}')
    text, held = study_markdown(studies, duration, intro=intro, tuning_note=False)
    report = f'# {title}\n\n{text}\n\nFigures: ' + ', '.join(
        f'[{p.name}]({p.name})' for p in figures) + '\n'
    records = {}
    for _, _, key, metrics, log in runs:
        records['/'.join((log.meta['robot'], *key))] = {
            **metrics, 'stop_reason': log.meta['stop'], 'truth': log.meta['truth'],
            'bag': log.meta['bag']}
    return {'report': report, 'summary': report.split('Figures:')[0].rstrip(),
            'metrics': json.dumps(records, indent=1, default=str),
            'claims': study_claims(studies), 'held': held}


#: Each kind of robot's report of its bags: report.md and its summary, metrics.json, the
#: claims and whether they held.
_REPORTS = {'scara': _section_iv_report, 'arm': _arm_report}
