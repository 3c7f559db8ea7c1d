"""
The offline study of a robot: its scenarios with every law, their tables, claims and readings.

On the SCARA, Section IV's six runs (S1, S2 x ARC, DRC, AC) as Markdown: what
``arc-force-control study`` prints and the results block of docs/results.md (and the
README's table) holds. On an arm (the UR5e, the Panda), a1 and a2 with every law of its
table (:mod:`.robots`): as on the SCARA, ARC, DRC and AC run one set of reference gains
(``config/arms/law.yaml``: Section IV's comparison is between configurations of one law),
and beside them ``arc_tuned`` and the two baselines run the gains the one tuning procedure
chose for each (``config/arms/tuned``); the runs are the offline closed loop of
:func:`~arc_force_control.core.plant.mujoco_simulate.simulate_arm`, scored from the plant's truth.
Each claim (:mod:`.claims`) is stated with whether it held.
"""

from __future__ import annotations

from typing import Callable, Iterable, Mapping, NamedTuple

from .claims import arm_claims, check_claims, Claim, EXPECTED_CLAIMS
from .robots import LABELS, robot as robot_table

#: Section IV's scenarios.
SCENARIOS = robot_table('scara').scenarios

__all__ = ['Study', 'run_study', 'study_markdown', 'study_claims', 'readings', 'SCENARIOS',
           'errors_table', 'estimates_table', 'claims_list', 'claims_table', 'arm_table',
           'BASIS_TEXT']


class Study(NamedTuple):
    """
    A robot's runs: their metrics, the truth, the sets Omega (None on an arm) and the logs.

    ``results`` and ``logs`` are keyed by (scenario, law label); each log's ``meta['stop']``
    is the safety layer's reason for the stop of a run it stopped.
    """

    results: dict
    truth: dict
    bounds: dict | None
    logs: dict


def _runs(results: Mapping, robot: str = 'scara') -> list:
    """Return the keys of ``results`` in table order: the robot's scenarios x its study's laws."""
    table = robot_table(robot)
    return [(s, law) for s in table.scenarios for law in table.study_laws
            if (s, law) in results]


def errors_table(results: Mapping[tuple[str, str], Mapping[str, float]]) -> str:
    """Tabulate the SCARA's RMS and max e_p [mm], e_f [N] over the run and its end, max |u_r|."""
    first = results[_runs(results)[0]]
    full = f'0-{first["t_end"]:g}'
    end = f'{first["final_from"]:g}-{first["t_end"]:g}'
    cols = [f'{k} {e} {w}' for e in ('e_p', 'e_f') for w in (full, end) for k in ('RMS', 'max')]
    head = ('| run | ' + ' | '.join(cols) + ' | max abs u_r1 | max abs u_r2 | max f_n '
            '| chatter u_r1, u_r2 |\n|---|' + '---:|' * 12)
    unit = ('| | mm | mm | mm | mm | N | N | N | N | N | N | N | RMS>50 Hz / peak |')
    rows = [head, unit]
    for key in _runs(results):
        m = results[key]
        cells = [f'{key[0].upper()} {key[1].upper()}']
        for err, scale in (('e_p', 1e3), ('e_f', 1.0)):
            for win in ('all', 'final'):
                cells += [f'{m[f"rms_{err}_{win}"] * scale:.3g}',
                          f'{m[f"max_{err}_{win}"] * scale:.3g}']
        cells += [f'{m["max_u_r1"]:.4g}', f'{m["max_u_r2"]:.4g}', f'{m["max_f_n"]:.3g}',
                  ', '.join('not measured' if m[f'chatter_{u}'] != m[f'chatter_{u}'] else
                            f'{m[f"chatter_{u}"]:.2%}' for u in ('u_r1', 'u_r2'))]
        rows.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(rows)


def estimates_table(results: Mapping[tuple[str, str], Mapping[str, float]],
                    truth: Mapping[str, float]) -> str:
    """Tabulate the final estimates of each of the SCARA's runs against the true values."""
    names = ('theta_hat', 'mu_hat', 'beta_hat1', 'beta_hat2', 'beta_hat3', 'vartheta_hat1',
             'vartheta_hat2', 'vartheta_hat3')
    labels = ('theta [mm/N]', 'mu', 'beta1', 'beta2', 'beta3', 'vartheta1', 'vartheta2',
              'vartheta3')
    scale = {'theta_hat': 1e3}
    rows = ['| run | ' + ' | '.join(labels) + ' |', '|---|' + '---:|' * len(names)]
    rows.append('| true | ' + ' | '.join(f'{truth[n] * scale.get(n, 1.0):.4g}' for n in names)
                + ' |')
    for key in _runs(results):
        m = results[key]
        rows.append(f'| {key[0].upper()} {key[1].upper()} | ' + ' | '.join(
            f'{m[f"final_{n}"] * scale.get(n, 1.0):.4g}' for n in names) + ' |')
    return '\n'.join(rows)


def claims_list(claims: Iterable[Claim]) -> str:
    """One line per claim (the SCARA's): scenario, verdict, what it rests on, claim, evidence."""
    lines = []
    for c in claims:
        verdict = 'confirmed' if c.confirmed else 'NOT confirmed'
        lines.append(f'- {c.scenario.upper()}, **{verdict}** [{c.basis}]: {c.text} '
                     f'({c.evidence})')
    return '\n'.join(lines)


def claims_table(claims: Iterable[Claim]) -> str:
    """One row per claim (an arm's): the claim, whether it held, what was measured."""
    return '\n'.join(['| claim | held | measured |', '| --- | --- | --- |'] + [
        f'| {c.text} | {"yes" if c.confirmed else "**no**"} | {c.evidence} |' for c in claims])


#: An arm's table: (header, alignment, cell of a run's metrics).
ARM_COLUMNS = (
    ('path RMS final [mm]', '---:', lambda m: f'{m["rms_path_mm_final"]:.3f}'),
    ('orientation RMS final [deg]', '---:', lambda m: f'{m["rms_orientation_deg_final"]:.3f}'),
    ('force RMS final [N]', '---:', lambda m: f'{m["rms_e_f_final"]:.3f}'),
    ('path max [mm]', '---:', lambda m: f'{m["max_path_mm_all"]:.2f}'),
    ('force error max [N]', '---:', lambda m: f'{m["max_e_f_all"]:.2f}'),
    ('contact', '---', lambda m: 'kept' if m['contact_kept'] else 'LOST'),
    ('saturated / faults / stopped', '---:',
     lambda m: f'{m["saturated"]} / {m.get("faults", 0)} / {m.get("stop_samples", 0)}'),
    ('k_e_hat [N/m]', '---:', lambda m: f'{m["final_k_e_hat"]:.0f}'),
    ('mu_hat', '---:', lambda m: f'{m["final_mu_hat"]:.3f}'),
    ('payload mass_hat [kg]', '---:', lambda m: f'{m["final_mass_hat"]:.3f}'),
)


def arm_table(results: Mapping[tuple[str, str], Mapping]) -> str:
    """Tabulate an arm's runs: one row per scenario and law (:data:`ARM_COLUMNS`)."""
    rows = ['| scenario | law | ' + ' | '.join(h for h, _, _ in ARM_COLUMNS) + ' |',
            '| --- | --- | ' + ' | '.join(a for _, a, _ in ARM_COLUMNS) + ' |']
    for scenario, law in _runs(results, 'ur5e'):
        m = results[scenario, law]
        rows.append(f'| {scenario} | {LABELS[law]} | '
                    + ' | '.join(cell(m) for _, _, cell in ARM_COLUMNS) + ' |')
    return '\n'.join(rows)


BASIS_TEXT = """\
[paper]: a statement of Section IV, decided by a plain comparison of the laws. [paper,
threshold ours]: a statement of Section IV that needs a number to be decided; the number
is this project's. [project]: an acceptance number of this project, not a claim of the
paper."""


def _run_scara(robot, scenario, mode, tuned, duration, overrides):
    """Run one of the SCARA's runs offline: (log, truth, bounds)."""
    from .claims import estimate_bounds, true_estimates
    from ..core.config.loading import load_run
    from ..core.plant.scara_simulate import simulate
    geometry, plant, ctrl = load_run(scenario, mode, (), overrides)
    log = simulate(geometry, plant, ctrl, duration)
    return log, true_estimates(plant.beta, plant.k_e, plant.mu), estimate_bounds(ctrl)


def _run_arm(robot, scenario, mode, tuned, duration, overrides):
    """Run one of an arm's runs offline: (log, truth, no bounds)."""
    from ..core.plant.mujoco_simulate import simulate_arm
    log = simulate_arm(robot, scenario, mode, duration, overrides, tuned=tuned)
    truth = {'k_e': 1.0 / log.meta['true_theta'], 'mu': log.meta['true_mu'],
             'mass': log.meta['true_payload_parameters'][0]}
    return log, truth, None


#: How each kind of robot's runs are run offline.
_RUN = {'scara': _run_scara, 'arm': _run_arm}


def run_study(duration: float = 10.0, overrides: dict | None = None,
              progress: Callable[[str], None] | None = None, robot: str = 'scara') -> Study:
    """Run every scenario of ``robot`` with every law of its study, offline."""
    from .metrics import final_span_of, run_metrics
    table = robot_table(robot)
    span = final_span_of(robot, duration)
    results, logs = {}, {}
    truth = bounds = None
    for scenario in table.scenarios:
        for law, (mode, tuned) in table.study_laws.items():
            log, truth, bounds = _RUN[table.family](robot, scenario, mode, tuned, duration,
                                                    overrides)
            logs[scenario, law] = log
            results[scenario, law] = run_metrics(log.columns, bounds=bounds, robot=robot,
                                                 final_span=span)
            if progress:
                progress(f'{robot} {scenario} {law} done')
    return Study(results, truth, bounds, logs)


#: Each kind of robot's claims, decided from its study.
_CLAIMS = {'scara': lambda robot, s: check_claims(s.results, s.truth, s.bounds),
           'arm': lambda robot, s: arm_claims(robot, s.results)}


def study_claims(studies: Mapping[str, Study]) -> list[Claim]:
    """Decide the claims of each robot's study, robot by robot (in name order)."""
    return [c for robot in sorted(studies)
            for c in _CLAIMS[robot_table(robot).family](robot, studies[robot])]


def study_markdown(studies: Mapping[str, Study], duration: float, intro: str | None = None,
                   tuning_note: bool = True) -> tuple[str, bool]:
    """
    Return the study of one kind of robot as markdown, and whether every claim held.

    ``studies``: robot -> its :class:`Study` (the SCARA alone, or one or more arms). On an
    arm, ``intro``: the first paragraph (default: the offline study's); ``tuning_note``: say
    how the gains were chosen and that these runs sense exactly (the offline study's case).
    """
    families = {robot_table(r).family for r in studies}
    if len(families) != 1:
        raise ValueError('a study is of the SCARA or of the arms, not both')
    return _MARKDOWN[families.pop()](studies, study_claims(studies), duration, intro,
                                     tuning_note)


def _section_iv_markdown(studies: Mapping[str, Study], claims: list[Claim], duration: float,
                         intro: None, tuning_note: bool) -> tuple[str, bool]:
    """Section IV's tables, claims and readings: the SCARA's study (it has no intro)."""
    study = studies['scara']
    text = '\n\n'.join([
        f'Errors and inputs ({duration:g} s runs; e_p = r_p - r_pd, e_f = f_n - f_nd):',
        errors_table(study.results),
        'Final estimates (theta = 1/k_e; vartheta = k_e beta):',
        estimates_table(study.results, study.truth),
        "The paper's claims and this project's acceptance numbers:",
        BASIS_TEXT,
        claims_list(claims),
        readings(study.results),
    ])
    return text, len(claims) == EXPECTED_CLAIMS and all(c.confirmed for c in claims)


def _arm_markdown(studies: Mapping[str, Study], claims: list[Claim], duration: float,
                  intro: str | None, tuning_note: bool) -> tuple[str, bool]:
    """Each arm's table, the truth and the stops, then the claims: the arms' study."""
    from .metrics import final_span_of
    span = final_span_of(next(iter(studies)), duration)
    lines = [intro or f'Offline closed loop, {duration:g} s per run, the MuJoCo plant with the '
             'surface of Eq. (3); errors from the plant\'s truth; "final" = the last '
             f'{span:g} s.', '']
    for robot in sorted(studies):
        study = studies[robot]
        truth = study.truth
        note = (' ARC, DRC, AC: the reference gains; ARC tuned, hybrid, admittance: each tuned '
                'by the same procedure (docs/arm_tuning.md), over a noisy, delayed sensing '
                'profile, while these runs sense exactly, as Section IV does.'
                if tuning_note else '')
        lines += [f'### {robot}', '', arm_table(study.results), '',
                  f'True values: k_e = {truth["k_e"]:.0f} N/m, mu = {truth["mu"]:g}, '
                  f'payload mass = {truth["mass"]:g} kg. The baselines do not adapt: their '
                  f'columns show the nominal values they run on.{note} The estimates need not '
                  'converge (a2 is not an identification experiment).', '']
        stopped = [(k, log.meta.get('stop')) for k, log in sorted(study.logs.items())
                   if log.meta.get('stop')]
        if stopped:
            lines += ['Stopped by the safety layer (docs/arm.md, Safety), and why: '
                      + '; '.join(f'{k[0]} {LABELS[k[1]]} at {why}' for k, why in stopped)
                      + '.', '']
    lines += ['### Claims', '', claims_table(claims)]
    return '\n'.join(lines), all(c.confirmed for c in claims)


#: Each kind of robot's study document.
_MARKDOWN = {'scara': _section_iv_markdown, 'arm': _arm_markdown}


def readings(results) -> str:
    """Say what the SCARA's numbers say against the paper, in prose computed from the results."""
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
