"""
The study on the general arms: a1 and a2 on the UR5e and the Panda with every law, as tables.

The arms' counterpart of Section IV's study (``arc-force-control study``). Each run is the
offline closed loop of :func:`~arc_force_control.core.plant.mujoco_simulate.simulate_arm`; its
metrics come from :mod:`~arc_force_control.analysis.arm_metrics`. As on the SCARA, ARC, DRC
and AC run one set of reference gains (``config/arms/law.yaml``: Section IV's comparison is
between configurations of one law), and beside them ``arc_tuned`` and the two baselines run
the gains the one tuning procedure chose for each (``config/arms/tuned``). The report states
the claims the package makes for the arms and whether each held:

* a1: contact kept throughout (the plant's truth); over the final 2 s, RMS path error
  <= 1 mm, orientation error <= 0.5 degree, force error <= 1 N; ARC's three final errors at
  most a third of DRC's;
* a2: ARC's three final errors the lowest of ARC, DRC and AC.
"""

from __future__ import annotations

import math

from typing import Callable, Iterable, Mapping

from .arm_metrics import arm_metrics

__all__ = ['ARM_LAWS', 'ARM_STUDY_ROBOTS', 'run_arm_study', 'arm_claims',
           'arm_study_markdown']

ARM_LAWS = ('arc', 'drc', 'ac', 'arc_tuned', 'hybrid', 'admittance')
#: Each study label: (the law's mode, whether it runs its tuned gains).
LAW_RUNS = {'arc': ('arc', False), 'drc': ('drc', False), 'ac': ('ac', False),
            'arc_tuned': ('arc', True), 'hybrid': ('hybrid', True),
            'admittance': ('admittance', True)}
ARM_STUDY_ROBOTS = ('ur5e', 'panda')
ERRORS = ('rms_path_mm_final', 'rms_orientation_deg_final', 'rms_e_f_final')
LABEL = {'arc': 'ARC', 'drc': 'DRC', 'ac': 'AC', 'arc_tuned': 'ARC, tuned', 'hybrid': 'hybrid',
         'admittance': 'admittance'}


def run_arm_study(robots: Iterable[str] = ARM_STUDY_ROBOTS, scenarios=('a1', 'a2'),
                  laws: Iterable[str] = ARM_LAWS, duration: float = 10.0,
                  progress: Callable[[str], None] | None = None) -> tuple[dict, dict]:
    """Run every (robot, scenario, law): ({key: metrics}, {key: log columns})."""
    from ..core.plant.mujoco_simulate import simulate_arm
    results, logs = {}, {}
    for robot in robots:
        for scenario in scenarios:
            for law in laws:
                mode, tuned = LAW_RUNS[law]
                log = simulate_arm(robot, scenario, mode, duration, tuned=tuned)
                key = (robot, scenario, law)
                results[key] = arm_metrics(log.columns)
                results[key]['stop_reason'] = log.meta.get('stop', '')
                results[key]['truth'] = {'k_e': 1.0 / log.meta['true_theta'],
                                         'mu': log.meta['true_mu'],
                                         'mass': log.meta['true_payload_parameters'][0]}
                logs[key] = log.columns
                if progress is not None:
                    progress(f'{robot} {scenario} {law} done')
    return results, logs


def _failure(m: Mapping) -> str:
    """Return how a run failed: stopped by the safety layer, faulted or contact lost."""
    if m['stop_samples']:
        return f'stopped by the safety layer ({m["stop_samples"]} samples)'
    if m['faults']:
        return f'{m["faults"]} faults'
    return 'contact lost'


def arm_claims(results: Mapping) -> list[tuple[str, bool, str]]:
    """Return (claim, held, the measured figures) for each robot in ``results``."""
    out = []
    robots = sorted({k[0] for k in results})
    for robot in robots:
        a1 = {law: results.get((robot, 'a1', law)) for law in ('arc', 'drc')}
        if all(a1.values()):
            arc, drc = a1['arc'], a1['drc']
            out.append((f'{robot} a1: ARC keeps contact throughout (plant truth), never '
                        'faulted or stopped', arc['ran_through'],
                        f'max f_n {arc["max_f_n"]:.2f} N, {arc["faults"]} faults, '
                        f'{arc["stop_samples"]} stopped samples'))
            ok = (arc['rms_path_mm_final'] <= 1.0 and arc['rms_orientation_deg_final'] <= 0.5
                  and arc['rms_e_f_final'] <= 1.0)
            out.append((f'{robot} a1: ARC final path <= 1 mm, orientation <= 0.5 deg, '
                        'force <= 1 N', ok,
                        f'{arc["rms_path_mm_final"]:.3f} mm, '
                        f'{arc["rms_orientation_deg_final"]:.3f} deg, '
                        f'{arc["rms_e_f_final"]:.3f} N'))
            # as on a2: a DRC that did not run through tracked worse than ARC did
            if drc['ran_through']:
                ratios = [arc[e] / drc[e] for e in ERRORS]
                held = arc['ran_through'] and all(r <= 1.0 / 3.0 for r in ratios)
                figures = 'ratios ' + ', '.join(f'{r:.3f}' for r in ratios)
            else:
                held, figures = arc['ran_through'], f'DRC {_failure(drc)}'
            out.append((f"{robot} a1: ARC's final errors at most a third of DRC's", held,
                        figures))
        a2 = {law: results.get((robot, 'a2', law)) for law in ('arc', 'drc', 'ac')}
        if all(a2.values()):
            # a law that lost contact, faulted or was stopped tracked worse than any other
            through = [law for law in ('drc', 'ac') if a2[law]['ran_through']]
            best = a2['arc']['ran_through'] and all(
                a2['arc'][e] <= min([a2[law][e] for law in through], default=math.inf)
                for e in ERRORS)
            figures = '; '.join(
                f'{LABEL[law]} ' + (', '.join(f'{a2[law][e]:.3g}' for e in ERRORS)
                                    if a2[law]['ran_through'] else _failure(a2[law]))
                for law in ('arc', 'drc', 'ac'))
            out.append((f'{robot} a2: ARC tracks best of ARC, DRC and AC (path, orientation, '
                        'force)', best, figures))
    return out


def arm_study_markdown(results: Mapping, duration: float, intro: str | None = None,
                       tuning_note: bool = True) -> tuple[str, bool]:
    """
    Return the study as markdown and whether every claim held.

    ``intro``: the first paragraph (default: the offline study's); ``tuning_note``: say how
    the gains were chosen and that these runs sense exactly (the offline study's case).
    """
    lines = [intro or f'Offline closed loop, {duration:g} s per run, the MuJoCo plant with the '
             'surface of Eq. (3); errors from the plant\'s truth; "final" = the last 2 s.', '']
    for robot in sorted({k[0] for k in results}):
        lines += [f'### {robot}', '',
                  '| scenario | law | path RMS final [mm] | orientation RMS final [deg] | '
                  'force RMS final [N] | path max [mm] | force error max [N] | contact | '
                  'saturated / faults / stopped | k_e_hat [N/m] | mu_hat | '
                  'payload mass_hat [kg] |',
                  '| --- | --- | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: '
                  '| ---: |']
        for (r, scenario, law), m in sorted(results.items(),
                                            key=lambda kv: (kv[0][0], kv[0][1],
                                                            ARM_LAWS.index(kv[0][2]))):
            if r != robot:
                continue
            lines.append(
                f'| {scenario} | {LABEL[law]} | {m["rms_path_mm_final"]:.3f} | '
                f'{m["rms_orientation_deg_final"]:.3f} | {m["rms_e_f_final"]:.3f} | '
                f'{m["max_path_mm_all"]:.2f} | {m["max_e_f_all"]:.2f} | '
                f'{"kept" if m["contact_kept"] else "LOST"} | {m["saturated"]} / '
                f'{m.get("faults", 0)} / {m.get("stop_samples", 0)} | '
                f'{m["final_k_e_hat"]:.0f} | {m["final_mu_hat"]:.3f} | '
                f'{m["final_mass_hat"]:.3f} |')
        truth = next(m['truth'] for k, m in results.items() if k[0] == robot)
        note = (' ARC, DRC, AC: the reference gains; ARC tuned, hybrid, admittance: each tuned '
                'by the same procedure (docs/arm_tuning.md), over a noisy, delayed sensing '
                'profile, while these runs sense exactly, as Section IV does.'
                if tuning_note else '')
        lines += ['', f'True values: k_e = {truth["k_e"]:.0f} N/m, mu = {truth["mu"]:g}, '
                  f'payload mass = {truth["mass"]:g} kg. The baselines do not adapt: their '
                  f'columns show the nominal values they run on.{note} The estimates need not '
                  'converge (a2 is not an identification experiment).', '']
        stopped = [(k, m['stop_reason']) for k, m in sorted(results.items())
                   if k[0] == robot and m.get('stop_reason')]
        if stopped:
            lines += ['Stopped by the safety layer (docs/arm.md, Safety), and why: '
                      + '; '.join(f'{k[1]} {LABEL[k[2]]} at {why}' for k, why in stopped)
                      + '.', '']
    claims = arm_claims(results)
    lines += ['### Claims', '', '| claim | held | measured |', '| --- | --- | --- |']
    lines += [f'| {c} | {"yes" if ok else "**no**"} | {fig} |' for c, ok, fig in claims]
    return '\n'.join(lines), all(ok for _, ok, _ in claims)
