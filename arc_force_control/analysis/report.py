"""Markdown tables of a study: errors, inputs and final estimates of each run, and the claims."""

from __future__ import annotations

from typing import Iterable, Mapping

from .claims import Claim

__all__ = ['errors_table', 'estimates_table', 'claims_list', 'analyze_bags', 'interpretation',
           'configs_from_metadata']

RUN_ORDER = [(s, m) for s in ('s1', 's2') for m in ('arc', 'drc', 'ac')]


def _runs(results: Mapping) -> list:
    return [k for k in RUN_ORDER if k in results]


def errors_table(results: Mapping[tuple[str, str], Mapping[str, float]]) -> str:
    """RMS and max of e_p [mm] and e_f [N] over the whole run and its end, max |u_r| [N]."""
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
    """Tabulate the final estimates of each run against the true values."""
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
    """One line per claim: scenario, verdict, what it rests on, claim, evidence."""
    lines = []
    for c in claims:
        verdict = 'confirmed' if c.confirmed else 'NOT confirmed'
        lines.append(f'- {c.scenario.upper()}, **{verdict}** [{c.basis}]: {c.text} '
                     f'({c.evidence})')
    return '\n'.join(lines)


BASIS_TEXT = """\
[paper]: a statement of Section IV, decided by a plain comparison of the laws. [paper,
threshold ours]: a statement of Section IV that needs a number to be decided; the number
is this project's. [project]: an acceptance number of this project, not a claim of the
paper."""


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
    Return the ControllerConfig and PlantConfig of a run from its bag's parameters.

    Raises MissingParameters if a node's parameters were not recorded (the recorder could
    not read them: ``node.error``), rather than filling them with defaults.
    """
    import json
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
    return node('arc_controller', ControllerConfig), node('arc_sim', PlantConfig)


def _truth_and_bounds(run_meta: dict):
    """Truth and the sets Omega from a bag's recorded parameters."""
    from .claims import estimate_bounds, true_estimates
    ctrl, plant = configs_from_metadata(run_meta)
    return true_estimates(plant.beta, plant.k_e, plant.mu), estimate_bounds(ctrl)


def claims_decidable(results: dict, truth, unverified: list) -> bool:
    """
    Return whether a set of bags can decide the claims of Section IV.

    All six runs (S1, S2 x ARC, DRC, AC), the truth from their recorded parameters, and no
    bag whose parameters are missing (``unverified``): what it ran with is unknown.
    """
    return truth is not None and not unverified and all(
        (s, m) in results for s in ('s1', 's2') for m in ('arc', 'drc', 'ac'))


def analyze_bags(paths, out_dir, title: str = 'Runs') -> dict:
    """
    Read bags, compute each run's metrics, write metrics.json, a markdown report and figures.

    Runs are keyed by the (scenario, controller) of their metadata. With all six runs of
    Section IV the report also decides each claim. Returns {'results', 'claims', 'figures',
    'report'} and writes ``out_dir/metrics.json``, ``out_dir/report.md`` and PNGs.
    """
    import json
    from pathlib import Path
    from .bag import read_bag, run_columns
    from .claims import check_claims
    from .metrics import run_metrics
    from .plots import write_study_figures
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results, runs, notes, per_bag = {}, {}, [], {}
    truth = bounds = None
    configs, plants, unverified = None, {}, []
    for path in paths:
        bag = read_bag(path, topics=['/arc_controller/internals', '/joint_states'])
        meta = bag.run
        key = (meta.get('scenario', Path(path).stem), meta.get('controller', '?'))
        cols = run_columns(bag)
        if meta:
            try:
                ctrl, plant = configs_from_metadata(meta)
            except MissingParameters as exc:   # what it ran with is unknown: no claims
                notes.append(f'- {Path(path).name}: {exc}.')
                unverified.append(Path(path).name)
            else:
                plants[plant.scenario] = plant
                if truth is None:
                    truth, bounds = _truth_and_bounds(meta)
                    configs = ctrl
        m = run_metrics(cols, bounds=bounds)
        results[key], runs[key] = m, cols
        per_bag[Path(path).name] = {'scenario': key[0], 'controller': key[1],
                                    'truncated': bag.truncated,
                                    'messages': {t: bag.count(t) for t in bag.messages},
                                    **m}
        if bag.truncated:
            notes.append(f'- {Path(path).name} was cut short: read up to its last complete '
                         f'chunk ({bag.count("/arc_controller/internals")} samples).')
    (out / 'metrics.json').write_text(json.dumps(per_bag, indent=1, sort_keys=True))
    parts = [f'# {title}', '', f'{len(per_bag)} bag(s): ' + ', '.join(sorted(per_bag)), '',
             '## Errors and inputs', '', errors_table(results)]
    if truth is not None:
        parts += ['', '## Final estimates', '', estimates_table(results, truth)]
    claims = []
    if claims_decidable(results, truth, unverified):
        claims = check_claims(results, truth, bounds)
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
    figures = write_study_figures(runs, truth or {}, out)
    parts += ['', '## Figures', ''] + [f'![{p.stem}]({p.name})' for p in figures]
    report = '\n'.join(parts) + '\n'
    (out / 'report.md').write_text(report)
    return {'results': results, 'claims': claims, 'figures': figures, 'report': report}
