"""
The paper's Section IV claims, checked against the metrics of the six runs.

Each claim is a pure function of ``results[(scenario, controller)] -> run_metrics(...)`` and
returns a :class:`Claim` with the numbers it was decided on, so the report says why.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

__all__ = ['Claim', 'check_claims', 'true_estimates', 'estimate_bounds', 'CHATTER_LIMIT',
           'RATIO_DRC_ARC']

CHATTER_LIMIT = 0.02  # RMS above 50 Hz / peak
RATIO_DRC_ARC = 3.0   # DRC's final RMS errors are at least this many times ARC's (S1)
MODES = ('arc', 'drc', 'ac')


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, its verdict and the evidence."""

    scenario: str
    text: str
    confirmed: bool
    evidence: str


def true_estimates(beta, k_e: float, mu: float) -> dict[str, float]:
    """Return the true values of the estimates: theta = 1/K_e, beta, mu, vartheta = K_e beta."""
    out = {'theta_hat': 1.0 / k_e, 'mu_hat': mu}
    for i, b in enumerate(beta, start=1):
        out[f'beta_hat{i}'] = b
        out[f'vartheta_hat{i}'] = k_e * b
    return out


def estimate_bounds(config) -> dict[str, tuple[float, float]]:
    """Return the sets Omega of Section IV from a ControllerConfig: estimate name -> (min, max)."""
    out = {'theta_hat': (config.theta_min, config.theta_max),
           'mu_hat': (config.mu_min, config.mu_max)}
    for i in range(3):
        out[f'beta_hat{i + 1}'] = (config.beta_min[i], config.beta_max[i])
        out[f'vartheta_hat{i + 1}'] = (config.vartheta_min[i], config.vartheta_max[i])
    return out


def _fmt_mm(x: float) -> str:
    return f'{x * 1e3:.3g} mm'


def check_claims(results: Mapping[tuple[str, str], Mapping[str, float]],
                 truth: Mapping[str, float], bounds: Mapping[str, tuple[float, float]]
                 ) -> list[Claim]:
    """
    Decide each claim of Section IV from the run metrics.

    Parameters
    ----------
    results : {(scenario, controller): metrics}
        Metrics of :func:`~arc_force_control.analysis.metrics.run_metrics` for s1, s2 x
        arc, drc, ac.
    truth : {estimate name: true value}
        From :func:`true_estimates`.
    bounds : {estimate name: (min, max)}
        The parameter sets Omega of Section IV; an estimate outside is one no true value has.

    """
    r = results
    claims = []

    def add(scenario: str, text: str, ok: bool, evidence: str) -> None:
        claims.append(Claim(scenario, text, bool(ok), evidence))

    # ---- S1: parametric uncertainties only
    margins = {m: r['s1', m]['max_f_n'] for m in MODES}
    add('s1', 'All three controllers keep contact (f_n < 0 throughout).',
        all(v < 0 for v in margins.values()),
        ', '.join(f'{m.upper()} max f_n = {v:.3g} N' for m, v in margins.items()))
    a = r['s1', 'arc']
    add('s1', 'ARC tracks accurately: final RMS e_p <= 1 mm and RMS e_f <= 1 N '
        f'({a["final_from"]:g}-{a["t_end"]:g} s).',
        a['rms_e_p_final'] <= 1e-3 and a['rms_e_f_final'] <= 1.0,
        f'ARC RMS e_p = {_fmt_mm(a["rms_e_p_final"])}, RMS e_f = {a["rms_e_f_final"]:.3g} N')
    d = r['s1', 'drc']
    rp, rf = d['rms_e_p_final'] / a['rms_e_p_final'], d['rms_e_f_final'] / a['rms_e_f_final']
    add('s1', f'ARC ends more accurate than DRC: DRC final RMS errors >= {RATIO_DRC_ARC:g} x '
        "ARC's, in motion and force.", rp >= RATIO_DRC_ARC and rf >= RATIO_DRC_ARC,
        f'DRC/ARC = {rp:.3g} (e_p), {rf:.3g} (e_f)')
    c = r['s1', 'ac']
    add('s1', "AC ends more accurate than DRC (final RMS e_p and e_f below DRC's).",
        c['rms_e_p_final'] < d['rms_e_p_final'] and c['rms_e_f_final'] < d['rms_e_f_final'],
        f'AC {_fmt_mm(c["rms_e_p_final"])}, {c["rms_e_f_final"]:.3g} N; DRC '
        f'{_fmt_mm(d["rms_e_p_final"])}, {d["rms_e_f_final"]:.3g} N')
    # The first-second peak of e_f is the initial error (-5 N preload against f_nd(0) = -20 N),
    # the same for every law: compare to within 1e-9 N.
    add('s1', 'ARC has the better transient than AC: first-second peak errors no worse.',
        a['max_e_p_first'] <= c['max_e_p_first']
        and a['max_e_f_first'] <= c['max_e_f_first'] + 1e-9,
        f'peak e_p ARC {_fmt_mm(a["max_e_p_first"])} vs AC {_fmt_mm(c["max_e_p_first"])}; '
        f'peak e_f ARC {a["max_e_f_first"]:.3g} N vs AC {c["max_e_f_first"]:.3g} N')
    worst = max(r['s1', m][f'chatter_{u}'] for m in MODES for u in ('u_r1', 'u_r2'))
    add('s1', f'No chattering: RMS of u_r above 50 Hz < {CHATTER_LIMIT:.0%} of its peak.',
        worst < CHATTER_LIMIT, f'worst ratio {worst:.2%}')

    # ---- S2: time-varying Phi_e and large disturbances
    margins = {m: r['s2', m]['max_f_n'] for m in MODES}
    add('s2', 'All three controllers keep contact (f_n < 0 throughout).',
        all(v < 0 for v in margins.values()),
        ', '.join(f'{m.upper()} max f_n = {v:.3g} N' for m, v in margins.items()))
    for err, unit in (('e_p', 'mm'), ('e_f', 'N')):
        m0 = r['s2', 'arc']
        for win, label in (('all', f'0-{m0["t_end"]:g} s'),
                           ('final', f'{m0["final_from"]:g}-{m0["t_end"]:g} s')):
            key = f'rms_{err}_{win}'
            vals = {m: r['s2', m][key] for m in MODES}
            scale = 1e3 if unit == 'mm' else 1.0
            add('s2', f'ARC tracks best: smallest RMS {err} ({label}).',
                vals['arc'] < min(vals['drc'], vals['ac']),
                ', '.join(f'{m.upper()} {v * scale:.3g} {unit}' for m, v in vals.items()))
    ac = r['s2', 'ac']
    arc = r['s2', 'arc']
    # "Unbearably wrong": an estimate that leaves Omega takes a value no true parameter has
    # (a negative compliance or friction coefficient, say). ARC's projection keeps it inside.
    wrong = []
    for name, true in truth.items():
        lo, hi = bounds[name]
        vmin, vmax = ac[f'min_{name}'], ac[f'max_{name}']
        if vmin < lo or vmax > hi:
            wrong.append(f'{name} in [{vmin:.3g}, {vmax:.3g}] (true {true:.3g}, Omega '
                         f'[{lo:.3g}, {hi:.3g}])')
    rel = {n: abs(ac[f'final_{n}'] - t) / abs(t) for n, t in truth.items()}
    rel_arc = {n: abs(arc[f'final_{n}'] - t) / abs(t) for n, t in truth.items()}
    detail = ', '.join(f'{n} {rel[n]:.0%} (ARC {rel_arc[n]:.0%})' for n in truth)
    add('s2', "AC's estimates go wrong: they leave the set Omega of possible true values "
        "during the run (ARC's are projected into it).", bool(wrong),
        ('AC: ' + '; '.join(wrong) if wrong else 'none left Omega')
        + f'. Final relative errors AC (ARC): {detail}')
    peaks1 = {m: r['s2', m]['max_u_r1'] for m in MODES}
    add('s2', 'AC needs the largest control effort (peak |u_r| of each component).',
        all(r['s2', 'ac'][f'max_{u}'] > max(r['s2', m][f'max_{u}'] for m in ('arc', 'drc'))
            for u in ('u_r1', 'u_r2')),
        ', '.join(f'{m.upper()} {peaks1[m]:.4g} / {r["s2", m]["max_u_r2"]:.4g} N'
                  for m in MODES))
    worst = max(r['s2', 'arc'][f'chatter_{u}'] for u in ('u_r1', 'u_r2'))
    add('s2', f'ARC does not chatter: RMS of u_r above 50 Hz < {CHATTER_LIMIT:.0%} of its peak.',
        worst < CHATTER_LIMIT, f'worst ARC ratio {worst:.2%}')
    return claims
