"""
The claims a study decides from run metrics: Section IV's on the SCARA, the package's on an arm.

Each claim is a pure function of ``results[(scenario, controller)] -> run_metrics(...)`` and
returns a :class:`Claim` with the numbers it was decided on, so the report says why. Each
says what it rests on (:data:`BASES`):

* ``paper``: a statement of Section IV, decided by a plain comparison between the laws;
* ``paper, threshold ours``: a statement of Section IV that needs a number to be decided
  (what "no chattering" or "unbearably wrong" means), the number being this project's;
* ``project``: an acceptance number this project set for itself, not the paper's.

On the SCARA, :func:`check_claims` decides Section IV's on its six runs (S1, S2 x ARC, DRC,
AC); on an arm, :func:`arm_claims` the package's, from the plant's truth.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import inf, isnan
from typing import Mapping

from .robots import LABELS

__all__ = ['Claim', 'check_claims', 'true_estimates', 'estimate_bounds', 'CHATTER_LIMIT',
           'RATIO_DRC_ARC', 'EXCURSION_S2_OVER_S1', 'EXCURSION_ARC_OVER_AC', 'BASES',
           'EXPECTED_CLAIMS', 'arm_claims', 'ARM_ERRORS']

CHATTER_LIMIT = 0.02        # RMS above 50 Hz / peak: below it, no chattering
RATIO_DRC_ARC = 3.0         # S1: DRC's final RMS errors at least this many times ARC's
EXCURSION_S2_OVER_S1 = 3.0  # "unbearably wrong": AC's excursion in S2 at least this x S1's
EXCURSION_ARC_OVER_AC = 0.1  # ... while ARC's in S2 stays below this x AC's
MODES = ('arc', 'drc', 'ac')
PAPER, PAPER_THRESHOLD, PROJECT = 'paper', 'paper, threshold ours', 'project'
BASES = (PAPER, PAPER_THRESHOLD, PROJECT)
#: How many claims check_claims decides: a report with fewer is incomplete.
EXPECTED_CLAIMS = 16


@dataclass(frozen=True)
class Claim:
    """One claim, its verdict, the evidence, and what it rests on (one of BASES)."""

    scenario: str
    text: str
    confirmed: bool
    evidence: str
    basis: str = PAPER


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


def _worst(ratios) -> float:
    """Return the largest ratio, NaN if any is NaN (not measured)."""
    ratios = list(ratios)
    return float('nan') if any(isnan(x) for x in ratios) else max(ratios)


def _chatter_evidence(worst: float, what: str = 'worst ratio') -> str:
    """Say the worst chattering ratio, or that the internals were too sparse to tell."""
    if isnan(worst):
        return ('not measured: the internals were recorded too sparsely to see above 50 Hz '
                '(internals_every > 1); the claim is not confirmed')
    return f'{what} {worst:.2%}'


def _fmt_mm(x: float) -> str:
    return f'{x * 1e3:.3g} mm'


def check_claims(results: Mapping[tuple[str, str], Mapping[str, float]],
                 truth: Mapping[str, float], bounds: Mapping[str, tuple[float, float]]
                 ) -> list[Claim]:
    """
    Decide each claim of Section IV, and the project's acceptance numbers, from run metrics.

    Parameters
    ----------
    results : {(scenario, controller): metrics}
        Metrics of :func:`~arc_force_control.analysis.metrics.run_metrics` for s1, s2 x
        arc, drc, ac, computed with ``bounds`` (for the ``excursion`` metrics).
    truth : {estimate name: true value}
        From :func:`true_estimates`.
    bounds : {estimate name: (min, max)}
        The parameter sets Omega of Section IV; an estimate outside is one no true value has.

    """
    r = results
    claims = []

    def add(scenario: str, text: str, ok: bool, evidence: str, basis: str = PAPER) -> None:
        claims.append(Claim(scenario, text, bool(ok), evidence, basis))

    # ---- S1: parametric uncertainties only
    margins = {m: r['s1', m]['max_f_n'] for m in MODES}
    add('s1', 'All three controllers keep contact (f_n < 0 throughout).',
        all(v < 0 for v in margins.values()),
        ', '.join(f'{m.upper()} max f_n = {v:.3g} N' for m, v in margins.items()))
    a, d, c = r['s1', 'arc'], r['s1', 'drc'], r['s1', 'ac']
    window = f'{a["final_from"]:g}-{a["t_end"]:g} s'
    for mode, law in (('arc', a), ('ac', c)):
        add('s1', f'{mode.upper()} ends more accurate than DRC: smaller final RMS e_p and e_f '
            f'({window}).',
            law['rms_e_p_final'] < d['rms_e_p_final']
            and law['rms_e_f_final'] < d['rms_e_f_final'],
            f'{mode.upper()} {_fmt_mm(law["rms_e_p_final"])}, {law["rms_e_f_final"]:.3g} N; '
            f'DRC {_fmt_mm(d["rms_e_p_final"])}, {d["rms_e_f_final"]:.3g} N')
    add('s1', f'ARC tracks accurately: final RMS e_p <= 1 mm and RMS e_f <= 1 N ({window}).',
        a['rms_e_p_final'] <= 1e-3 and a['rms_e_f_final'] <= 1.0,
        f'ARC RMS e_p = {_fmt_mm(a["rms_e_p_final"])}, RMS e_f = {a["rms_e_f_final"]:.3g} N',
        PROJECT)
    rp, rf = d['rms_e_p_final'] / a['rms_e_p_final'], d['rms_e_f_final'] / a['rms_e_f_final']
    add('s1', f"DRC's final RMS errors are at least {RATIO_DRC_ARC:g} x ARC's, in motion and "
        'force.', rp >= RATIO_DRC_ARC and rf >= RATIO_DRC_ARC,
        f'DRC/ARC = {rp:.3g} (e_p), {rf:.3g} (e_f)', PROJECT)
    # The first-second peak of e_f is the initial error (-5 N preload against f_nd(0) = -20 N),
    # the same for every law; the integral of |e| over the first second tells them apart.
    add('s1', 'ARC has the better transient than AC: smaller integral of |e_p| and of |e_f| '
        'over the first second (the peak force error there is the initial one, the same for '
        'all laws).',
        a['iae_e_p_first'] < c['iae_e_p_first'] and a['iae_e_f_first'] < c['iae_e_f_first'],
        f'IAE e_p ARC {a["iae_e_p_first"] * 1e3:.3g} vs AC {c["iae_e_p_first"] * 1e3:.3g} '
        f'mm s; IAE e_f ARC {a["iae_e_f_first"]:.3g} vs AC {c["iae_e_f_first"]:.3g} N s '
        f'(peak e_p ARC {_fmt_mm(a["max_e_p_first"])} vs AC {_fmt_mm(c["max_e_p_first"])})')
    worst = _worst(r['s1', m][f'chatter_{u}'] for m in MODES for u in ('u_r1', 'u_r2'))
    add('s1', f'No chattering: RMS of u_r above 50 Hz < {CHATTER_LIMIT:.0%} of its peak, every '
        'law.', worst < CHATTER_LIMIT, _chatter_evidence(worst), PAPER_THRESHOLD)

    # ---- S2: time-varying Phi_e and large disturbances
    margins = {m: r['s2', m]['max_f_n'] for m in MODES}
    add('s2', 'All three controllers keep contact (f_n < 0 throughout).',
        all(v < 0 for v in margins.values()),
        ', '.join(f'{m.upper()} max f_n = {v:.3g} N' for m, v in margins.items()), PROJECT)
    m0 = r['s2', 'arc']
    for err, unit in (('e_p', 'mm'), ('e_f', 'N')):
        for win, label in (('all', f'0-{m0["t_end"]:g} s'),
                           ('final', f'{m0["final_from"]:g}-{m0["t_end"]:g} s')):
            key = f'rms_{err}_{win}'
            vals = {m: r['s2', m][key] for m in MODES}
            scale = 1e3 if unit == 'mm' else 1.0
            add('s2', f'ARC tracks best: smallest RMS {err} ({label}).',
                vals['arc'] < min(vals['drc'], vals['ac']),
                ', '.join(f'{m.upper()} {v * scale:.3g} {unit}' for m, v in vals.items()))
    f_all = {m: r['s2', m]['rms_e_f_all'] for m in MODES}
    p_all = {m: r['s2', m]['rms_e_p_all'] for m in MODES}
    add('s2', f'AC has the worst force tracking: largest RMS e_f (0-{m0["t_end"]:g} s).',
        f_all['ac'] > max(f_all['arc'], f_all['drc']),
        ', '.join(f'{m.upper()} {v:.3g} N' for m, v in f_all.items())
        + '; in motion (RMS e_p) '
        + ', '.join(f'{m.upper()} {v * 1e3:.3g} mm' for m, v in p_all.items()))
    # "Unbearably wrong due to the disturbances": AC's estimates wander outside the sets Omega
    # of possible true values far more in S2 than without the disturbances (S1), where they
    # leave them a little too, while ARC's projection keeps its own (theta in Omega'').
    ex = {k: r[k].get('excursion') for k in (('s1', 'ac'), ('s2', 'ac'), ('s2', 'arc'))}
    if None in ex.values():
        add('s2', "AC's estimates go wrong.", False, 'no excursion metrics (no sets Omega)',
            PAPER_THRESHOLD)
    else:
        ac2, ac1, arc2 = ex['s2', 'ac'], ex['s1', 'ac'], ex['s2', 'arc']
        ac = r['s2', 'ac']
        worst_est = sorted(truth, key=lambda n: -ac.get(f'excursion_{n}', 0.0))[:2]
        detail = '; '.join(
            f'{n} in [{ac[f"min_{n}"]:.3g}, {ac[f"max_{n}"]:.3g}] (true {truth[n]:.3g}, Omega '
            f'[{bounds[n][0]:.3g}, {bounds[n][1]:.3g}])' for n in worst_est)
        add('s2', "AC's estimates go wrong due to the disturbances: their excursion outside the "
            'sets Omega of possible true values (the integral over time of the distance '
            f'outside, in widths of Omega) is at least {EXCURSION_S2_OVER_S1:g} x that of AC '
            f"in S1, and ARC's stays below {EXCURSION_ARC_OVER_AC:g} x AC's.",
            ac2 >= EXCURSION_S2_OVER_S1 * ac1 and arc2 <= EXCURSION_ARC_OVER_AC * ac2,
            f'excursion AC S2 {ac2:.3g} s, AC S1 {ac1:.3g} s (x{ac2 / max(ac1, 1e-300):.3g}), '
            f'ARC S2 {arc2:.3g} s; AC S2: {detail}', PAPER_THRESHOLD)
    peaks1 = {m: r['s2', m]['max_u_r1'] for m in MODES}
    add('s2', 'AC needs the largest control effort (peak |u_r| of each component).',
        all(r['s2', 'ac'][f'max_{u}'] > max(r['s2', m][f'max_{u}'] for m in ('arc', 'drc'))
            for u in ('u_r1', 'u_r2')),
        ', '.join(f'{m.upper()} {peaks1[m]:.4g} / {r["s2", m]["max_u_r2"]:.4g} N'
                  for m in MODES))
    worst = _worst(r['s2', 'arc'][f'chatter_{u}'] for u in ('u_r1', 'u_r2'))
    add('s2', f'ARC does not chatter: RMS of u_r above 50 Hz < {CHATTER_LIMIT:.0%} of its peak.',
        worst < CHATTER_LIMIT, _chatter_evidence(worst, 'worst ARC ratio'), PAPER_THRESHOLD)
    return claims


#: An arm's final errors the claims compare: path [mm], orientation [deg], force [N].
ARM_ERRORS = ('rms_path_mm_final', 'rms_orientation_deg_final', 'rms_e_f_final')


def _failure(m: Mapping) -> str:
    """Return how an arm's run failed: stopped by the safety layer, faulted or contact lost."""
    if m['stop_samples']:
        return f'stopped by the safety layer ({m["stop_samples"]} samples)'
    if m['faults']:
        return f'{m["faults"]} faults'
    return 'contact lost'


def arm_claims(robot: str, results: Mapping[tuple[str, str], Mapping]) -> list[Claim]:
    """
    Decide the package's claims on an arm from its runs' metrics.

    a1: contact kept throughout, never faulted or stopped; over the final 2 s, RMS path error
    <= 1 mm, orientation error <= 0.5 degree, force error <= 1 N; ARC's three final errors at
    most a third of DRC's. a2: ARC's three final errors the lowest of ARC, DRC and AC.
    """
    out = []

    def add(scenario: str, text: str, ok: bool, evidence: str) -> None:
        out.append(Claim(scenario, f'{robot} {scenario}: {text}', bool(ok), evidence, PROJECT))

    a1 = {law: results.get(('a1', law)) for law in ('arc', 'drc')}
    if all(a1.values()):
        arc, drc = a1['arc'], a1['drc']
        add('a1', 'ARC keeps contact throughout (plant truth), never faulted or stopped',
            arc['ran_through'], f'max f_n {arc["max_f_n"]:.2f} N, {arc["faults"]} faults, '
            f'{arc["stop_samples"]} stopped samples')
        ok = (arc['rms_path_mm_final'] <= 1.0 and arc['rms_orientation_deg_final'] <= 0.5
              and arc['rms_e_f_final'] <= 1.0)
        add('a1', 'ARC final path <= 1 mm, orientation <= 0.5 deg, force <= 1 N', ok,
            f'{arc["rms_path_mm_final"]:.3f} mm, {arc["rms_orientation_deg_final"]:.3f} deg, '
            f'{arc["rms_e_f_final"]:.3f} N')
        # as on a2: a DRC that did not run through tracked worse than ARC did
        if drc['ran_through']:
            ratios = [arc[e] / drc[e] for e in ARM_ERRORS]
            held = arc['ran_through'] and all(r <= 1.0 / 3.0 for r in ratios)
            figures = 'ratios ' + ', '.join(f'{r:.3f}' for r in ratios)
        else:
            held, figures = arc['ran_through'], f'DRC {_failure(drc)}'
        add('a1', "ARC's final errors at most a third of DRC's", held, figures)
    a2 = {law: results.get(('a2', law)) for law in ('arc', 'drc', 'ac')}
    if all(a2.values()):
        # a law that lost contact, faulted or was stopped tracked worse than any other
        through = [law for law in ('drc', 'ac') if a2[law]['ran_through']]
        best = a2['arc']['ran_through'] and all(
            a2['arc'][e] <= min([a2[law][e] for law in through], default=inf)
            for e in ARM_ERRORS)
        figures = '; '.join(
            f'{LABELS[law]} ' + (', '.join(f'{a2[law][e]:.3g}' for e in ARM_ERRORS)
                                 if a2[law]['ran_through'] else _failure(a2[law]))
            for law in ('arc', 'drc', 'ac'))
        add('a2', 'ARC tracks best of ARC, DRC and AC (path, orientation, force)', best,
            figures)
    return out
