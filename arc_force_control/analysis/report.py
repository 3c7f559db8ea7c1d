"""Markdown tables of a study: errors, inputs and final estimates of each run, and the claims."""

from __future__ import annotations

from typing import Iterable, Mapping

from .claims import Claim

__all__ = ['errors_table', 'estimates_table', 'claims_list']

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
                  f'{m["chatter_u_r1"]:.2%}, {m["chatter_u_r2"]:.2%}']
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
    """One line per claim: scenario, verdict, claim, evidence."""
    lines = []
    for c in claims:
        verdict = 'confirmed' if c.confirmed else 'NOT confirmed'
        lines.append(f'- {c.scenario.upper()}, **{verdict}**: {c.text} ({c.evidence})')
    return '\n'.join(lines)
